use crate::library::{ClipId, ClipLibrary};
use crate::playback::Playback;
use hecs::{Entity, World};
use hecs_scene_graph::{Children, Name, SceneGraphExt};
use std::collections::{HashMap, HashSet};
use std::fmt;

/// Marks a node as driven by the animation player on entity `.get()`.
///
/// Inserted by [`bind_clip`], removed by [`unbind_clip`], [`remove_player`]
/// and [`release_stale_claims`]. A node carries at most one, so at most one
/// player drives it (the seed's rule: two players on one node would each
/// start from the initial state and one's effect would be lost).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, AnimatedBy, ApplyMode, BindError, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// assert_eq!(world.get::<&AnimatedBy>(node)?.get(), player);
/// // Another player cannot take the node.
/// let other = world.spawn(());
/// let err = bind_clip(&mut world, other, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative);
/// assert_eq!(err, Err(BindError::AlreadyAnimated { node, by: player }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct AnimatedBy(pub(crate) Entity);

impl AnimatedBy {
    /// The player entity.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimatedBy, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert_eq!(world.get::<&AnimatedBy>(node)?.get(), player);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn get(&self) -> Entity {
        self.0
    }
}

/// How a clip state's samples reach the node (docs/SEMANTICS.md §5).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, sample_animations, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let (mut world, mut library) = (hecs::World::new(), ClipLibrary::new());
/// let clip = library.add(Clip::builder("up", 1.0).translation("n", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
/// let mut pose = |mode| -> Result<Vec3, Box<dyn std::error::Error>> {
///     let node = world.spawn_node(LocalTransform::from_translation(Vec3::X));
///     world.node_mut(node)?.set_initial_state();
///     let player = world.spawn(());
///     bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), mode)?;
///     sample_animations(&mut world, &library, &mut SampleScratch::new());
///     Ok(world.get::<&LocalTransform>(node)?.translation)
/// };
/// assert_eq!(pose(ApplyMode::Relative)?, Vec3::new(1.0, 1.0, 0.0)); // added to the initial state
/// assert_eq!(pose(ApplyMode::Absolute)?, Vec3::Y); // replaces it
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ApplyMode {
    /// OGRE's model: the node is reset to its initial state, then each
    /// enabled state adds its weighted delta, in enable order.
    #[default]
    Relative,
    /// glTF's model: sampled values replace the local TRS of the channels
    /// present, blended from the rest pose (the initial state) when the
    /// weight is below 1.
    Absolute,
}

/// How several enabled states of one player combine their weights.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, sample_animations, AnimationPlayer, ApplyMode, Binding, BlendMode, Clip, ClipLibrary, Interpolation, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let (mut world, mut library) = (hecs::World::new(), ClipLibrary::new());
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let to = |v: Vec3| Clip::builder("to", 1.0).translation("n", Interpolation::Step, [(0.0, v)]).build();
/// let (a, b) = (library.add(to(Vec3::X)?), library.add(to(Vec3::Y)?));
/// let player = world.spawn(());
/// for clip in [a, b] { bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Absolute)?; }
/// // Two full weights: `Cumulative` would give (1, 1, 0), `Average` halves them.
/// world.get::<&mut AnimationPlayer>(player)?.blend = BlendMode::Average;
/// sample_animations(&mut world, &library, &mut SampleScratch::new());
/// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(0.5, 0.5, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BlendMode {
    /// Weights are used as given.
    #[default]
    Cumulative,
    /// Per node and channel, weights are divided by their sum when it
    /// exceeds 1.
    Average,
}

/// Identifies a clip state within its player. Ids are never reused by
/// the same player.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, unbind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// unbind_clip(&mut world, player, state);
/// let again = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// assert_ne!(again, state); // ids are not reused
/// assert!(world.get::<&AnimationPlayer>(player)?.state(state).is_none());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct StateId(pub(crate) u32);

/// No slot: a track whose target is unbound.
pub(crate) const NO_SLOT: u32 = u32::MAX;

/// One clip played by a player: its playback state and its bindings.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// let p = world.get::<&AnimationPlayer>(player)?;
/// let s = &p.states()[0];
/// assert_eq!((s.id(), s.clip(), s.mode), (state, clip, ApplyMode::Relative));
/// assert_eq!((s.playback.time(), s.playback.length()), (0.0, 1.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Debug)]
pub struct ClipState {
    pub(crate) id: StateId,
    pub(crate) clip: ClipId,
    /// Time, length, loop mode, weight, speed.
    pub playback: Playback,
    /// How samples are applied.
    pub mode: ApplyMode,
    pub(crate) enabled: bool,
    pub(crate) enable_stamp: u64,
    /// Target node per track.
    pub(crate) targets: Vec<Option<Entity>>,
    /// Player slot (index into `AnimationPlayer::targets`) per track
    /// (not saved: rebuilt when a player is restored).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub(crate) slots: Vec<u32>,
    /// Key cursors per track: translation, rotation, scale (search hints,
    /// not saved).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub(crate) cursors: Vec<[u32; 3]>,
}

impl ClipState {
    /// This state's id.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.states()[0].id(), state);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn id(&self) -> StateId {
        self.id
    }

    /// The clip it plays.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().clip(), clip);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn clip(&self) -> ClipId {
        self.clip
    }

    /// Whether it contributes to the pose (and advances).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// let mut p = world.get::<&mut AnimationPlayer>(player)?;
    /// assert!(p.state(state).unwrap().is_enabled()); // bound states start enabled
    /// p.set_enabled(state, false);
    /// assert!(!p.state(state).unwrap().is_enabled());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn is_enabled(&self) -> bool {
        self.enabled
    }

    /// The node bound to each track (`None` once a node has disappeared).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, sample_animations, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().targets(), [Some(node)]);
    /// world.despawn(node)?;
    /// sample_animations(&mut world, &library, &mut SampleScratch::new());
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().targets(), [None]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn targets(&self) -> &[Option<Entity>] {
        &self.targets
    }
}

#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Debug)]
pub(crate) struct Fade {
    pub(crate) from: StateId,
    pub(crate) to: StateId,
    pub(crate) from_weight: f32,
    pub(crate) to_weight: f32,
    pub(crate) elapsed: f32,
    pub(crate) duration: f32,
}

/// The component that plays clips on nodes: its clip states, how they
/// blend, and the union of the nodes they drive.
///
/// States are added by [`bind_clip`]; everything else (time, weight,
/// speed, enabling, cross-fades) is edited here.
///
/// Cloning a player copies its bindings, so the copy drives the same nodes
/// without holding their claims. A node driven by two players gets the
/// pose of the one sampled last, in `hecs` query order, on any number of
/// threads. To play the same clips on other nodes, bind a fresh player:
/// [`bind_clip`] checks the claims.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{advance_players, bind_clip, sample_animations, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// world.get::<&mut AnimationPlayer>(player)?.state_mut(state).unwrap().playback.speed = 2.0;
/// advance_players(&mut world, &library, 0.25, &mut Vec::new());
/// sample_animations(&mut world, &library, &mut SampleScratch::new());
/// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(0.5, 0.0, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct AnimationPlayer {
    pub(crate) states: Vec<ClipState>,
    /// How enabled states combine.
    pub blend: BlendMode,
    pub(crate) targets: Vec<Entity>,
    pub(crate) next_id: u32,
    pub(crate) next_stamp: u64,
    pub(crate) fades: Vec<Fade>,
    /// Changes whenever `targets` or a state's slots change, to a value no
    /// other player has had (a clone copies it, with the same targets):
    /// lets a cached plan of the targets' storage places tell it is still
    /// current (0: never bound).
    pub(crate) revision: u64,
}

/// Source of [`AnimationPlayer::revision`] values.
static NEXT_REVISION: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

impl AnimationPlayer {
    /// A player with no states.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, BlendMode, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Step, [(0.0, Vec3::X)]).build()?);
    /// let mut player = AnimationPlayer::new();
    /// player.blend = BlendMode::Average;
    /// let player = world.spawn((player,));
    /// bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// let p = world.get::<&AnimationPlayer>(player)?; // the same player, with one state
    /// assert_eq!((p.blend, p.states().len()), (BlendMode::Average, 1));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// The states, in the order they were bound.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// let other = library.add(Clip::builder("still", 1.0).build()?);
    /// bind_clip(&mut world, player, &library, other, &Binding::Entities(vec![]), ApplyMode::Relative)?;
    /// let p = world.get::<&AnimationPlayer>(player)?;
    /// let clips: Vec<_> = p.states().iter().map(|s| s.clip()).collect();
    /// assert_eq!(clips, [clip, other]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn states(&self) -> &[ClipState] {
        &self.states
    }

    /// A state by id.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, unbind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().clip(), clip);
    /// unbind_clip(&mut world, player, state);
    /// assert!(world.get::<&AnimationPlayer>(player)?.state(state).is_none());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn state(&self, id: StateId) -> Option<&ClipState> {
        self.states.iter().find(|s| s.id == id)
    }

    /// A state by id, to edit its playback or mode.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, sample_animations, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, SampleScratch};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// world.get::<&mut AnimationPlayer>(player)?.state_mut(state).unwrap().playback.set_time(0.5);
    /// sample_animations(&mut world, &library, &mut SampleScratch::new());
    /// assert_eq!(world.get::<&LocalTransform>(node)?.translation, Vec3::new(0.5, 0.0, 0.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn state_mut(&mut self, id: StateId) -> Option<&mut ClipState> {
        self.states.iter_mut().find(|s| s.id == id)
    }

    /// Every node this player drives.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let (a, b) = (world.spawn_node(LocalTransform::IDENTITY), world.spawn_node(LocalTransform::IDENTITY));
    /// let mut library = ClipLibrary::new();
    /// let keys = [(0.0, Vec3::ONE)];
    /// let clip = library.add(Clip::builder("pulse", 1.0).scale("a", Interpolation::Step, keys).scale("b", Interpolation::Step, keys).build()?);
    /// let player = world.spawn(());
    /// bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![a, b]), ApplyMode::Relative)?;
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.targets(), [a, b]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn targets(&self) -> &[Entity] {
        &self.targets
    }

    /// Enables or disables a state; enabling puts it last in the order in
    /// which relative deltas are applied. Returns `false` for an unknown id.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{advance_players, bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert!(world.get::<&mut AnimationPlayer>(player)?.set_enabled(state, false));
    /// advance_players(&mut world, &library, 0.5, &mut Vec::new());
    /// // A disabled state keeps its time.
    /// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().playback.time(), 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_enabled(&mut self, id: StateId, enabled: bool) -> bool {
        let stamp = self.next_stamp;
        let Some(s) = self.states.iter_mut().find(|s| s.id == id) else {
            return false;
        };
        let newly = enabled && !s.enabled;
        if newly {
            s.enable_stamp = stamp;
        }
        s.enabled = enabled;
        if newly {
            self.next_stamp += 1;
        }
        true
    }

    /// Moves the weight from state `from` to state `to` over `duration`
    /// seconds of [`advance_players`](crate::advance_players) time: `to` is
    /// enabled at weight 0 and rises linearly to `from`'s current weight,
    /// which falls to 0; then `from` is disabled and its weight restored.
    /// A fade already running on either state is first finished (jumped to
    /// its end). Unbinding a state mid-fade gives the other state its end
    /// weight (the source's own, if the target went away).
    /// A zero (or negative) duration switches at once. Returns `false` if
    /// either id is unknown or they are the same.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{advance_players, bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// let run = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert!(world.get::<&mut AnimationPlayer>(player)?.cross_fade(state, run, 1.0));
    /// advance_players(&mut world, &library, 0.25, &mut Vec::new());
    /// let p = world.get::<&AnimationPlayer>(player)?;
    /// assert_eq!([state, run].map(|s| p.state(s).unwrap().playback.weight), [0.75, 0.25]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn cross_fade(&mut self, from: StateId, to: StateId, duration: f32) -> bool {
        if from == to || self.state(from).is_none() || self.state(to).is_none() {
            return false;
        }
        // A running fade that involves either state is finished first (its
        // source disabled, both weights at their end values).
        let (done, keep): (Vec<Fade>, Vec<Fade>) = std::mem::take(&mut self.fades)
            .into_iter()
            .partition(|f| [f.from, f.to].iter().any(|s| *s == from || *s == to));
        self.fades = keep;
        for f in done {
            self.finish_fade(&f);
        }
        let from_weight = self.state(from).map_or(1.0, |s| s.playback.weight);
        self.set_enabled(to, true);
        let duration = if duration.is_finite() {
            duration.max(0.0)
        } else {
            0.0
        };
        let fade = Fade {
            from,
            to,
            from_weight,
            to_weight: from_weight,
            elapsed: 0.0,
            duration,
        };
        if let Some(s) = self.state_mut(to) {
            s.playback.weight = 0.0;
        }
        self.fades.push(fade);
        self.step_fades(0.0);
        true
    }

    /// Whether a cross-fade involving `id` is running.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{advance_players, bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// let run = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// world.get::<&mut AnimationPlayer>(player)?.cross_fade(state, run, 0.5);
    /// assert!(world.get::<&AnimationPlayer>(player)?.is_fading(run));
    /// advance_players(&mut world, &library, 0.5, &mut Vec::new());
    /// assert!(!world.get::<&AnimationPlayer>(player)?.is_fading(run));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn is_fading(&self, id: StateId) -> bool {
        self.fades.iter().any(|f| f.from == id || f.to == id)
    }

    /// Jumps a fade to its end: `to` at its target weight, `from` disabled
    /// with its weight restored.
    fn finish_fade(&mut self, f: &Fade) {
        if let Some(s) = self.state_mut(f.to) {
            s.playback.weight = f.to_weight;
        }
        if let Some(s) = self.state_mut(f.from) {
            s.playback.weight = f.from_weight;
        }
        self.set_enabled(f.from, false);
    }

    /// Drops the fades that involve `state`, which is going away: if it was
    /// the target, the source gets its weight back and keeps playing; if it
    /// was the source, the target gets its full weight.
    fn drop_fades_of(&mut self, state: StateId) {
        let (gone, keep): (Vec<Fade>, Vec<Fade>) = std::mem::take(&mut self.fades)
            .into_iter()
            .partition(|f| f.from == state || f.to == state);
        self.fades = keep;
        for f in gone {
            let (other, weight) = if f.to == state {
                (f.from, f.from_weight)
            } else {
                (f.to, f.to_weight)
            };
            if let Some(s) = self.state_mut(other) {
                s.playback.weight = weight;
            }
        }
    }

    pub(crate) fn step_fades(&mut self, dt: f32) {
        let mut fades = std::mem::take(&mut self.fades);
        fades.retain_mut(|f| {
            f.elapsed += dt.max(0.0);
            let k = if f.duration > 0.0 {
                (f.elapsed / f.duration).min(1.0)
            } else {
                1.0
            };
            if let Some(s) = self.state_mut(f.to) {
                s.playback.weight = f.to_weight * k;
            }
            let done = k >= 1.0;
            if let Some(s) = self.state_mut(f.from) {
                s.playback.weight = if done {
                    f.from_weight
                } else {
                    f.from_weight * (1.0 - k)
                };
            }
            if done {
                self.set_enabled(f.from, false);
            }
            !done
        });
        self.fades = fades;
    }

    /// Recomputes the union of targets and each track's slot.
    pub(crate) fn reindex(&mut self) {
        self.revision = NEXT_REVISION.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut slot_of: HashMap<Entity, u32> = HashMap::new();
        self.targets.clear();
        for s in &mut self.states {
            s.slots.clear();
            for t in &s.targets {
                let slot = match t {
                    Some(e) => *slot_of.entry(*e).or_insert_with(|| {
                        self.targets.push(*e);
                        (self.targets.len() - 1) as u32
                    }),
                    None => NO_SLOT,
                };
                s.slots.push(slot);
            }
        }
    }
}

/// How [`bind_clip`] finds the node of each track.
///
/// # Examples
///
/// ```
/// use std::collections::HashMap;
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, AnimatedBy, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let hand = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let wave = library.add(Clip::builder("wave", 1.0).translation("hand", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
/// let player = world.spawn(());
/// let binding = Binding::Map(HashMap::from([("hand".to_string(), hand)]));
/// bind_clip(&mut world, player, &library, wave, &binding, ApplyMode::Relative)?;
/// assert_eq!(world.get::<&AnimatedBy>(hand)?.get(), player);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub enum Binding {
    /// By [`Name`], among `root` and its descendants.
    Names {
        /// The subtree to search.
        root: Entity,
    },
    /// From track target name to node.
    Map(HashMap<String, Entity>),
    /// One node per track, in track order (as the glTF importer returns).
    Entities(Vec<Entity>),
}

/// Why [`bind_clip`] refused; nothing was claimed or changed.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, BindError, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let wave = library.add(Clip::builder("wave", 1.0).translation("hand", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
/// let player = world.spawn(());
/// let err = bind_clip(&mut world, player, &library, wave, &Binding::Names { root }, ApplyMode::Relative).unwrap_err();
/// assert_eq!(err, BindError::MissingTarget { clip: "wave".into(), track: 0, target: "hand".into() });
/// assert_eq!(err.to_string(), "clip `wave`, track 0: no node named `hand` to bind");
/// assert!(world.get::<&AnimationPlayer>(player).is_err()); // nothing changed
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum BindError {
    /// The player entity does not exist.
    NoSuchPlayer(Entity),
    /// The clip is not in the library.
    UnknownClip(ClipId),
    /// No node was found for a track.
    MissingTarget {
        /// The clip's name.
        clip: String,
        /// The track index.
        track: usize,
        /// The track's target name.
        target: String,
    },
    /// Two nodes under the root carry the track's target name.
    AmbiguousName {
        /// The name.
        name: String,
        /// Two of the nodes carrying it.
        nodes: [Entity; 2],
    },
    /// The entity given for a track is dead or not a scene node.
    NotANode(Entity),
    /// Two tracks were bound to the same node.
    SharedTarget {
        /// The node.
        node: Entity,
        /// The two track indices.
        tracks: [usize; 2],
    },
    /// The node is already driven by another player.
    AlreadyAnimated {
        /// The node.
        node: Entity,
        /// The player that drives it.
        by: Entity,
    },
    /// A clip was asked for by its index in a loaded file, and the file
    /// has fewer clips.
    NoSuchClipIndex {
        /// The index asked for.
        index: usize,
        /// How many clips there are.
        clips: usize,
    },
    /// [`Binding::Entities`] has another length than the clip has tracks.
    TrackCount {
        /// Tracks in the clip.
        tracks: usize,
        /// Entities given.
        given: usize,
    },
}

impl fmt::Display for BindError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoSuchPlayer(e) => write!(f, "player entity {e:?} does not exist"),
            Self::UnknownClip(id) => write!(f, "clip {id:?} is not in the library"),
            Self::MissingTarget {
                clip,
                track,
                target,
            } => write!(
                f,
                "clip `{clip}`, track {track}: no node named `{target}` to bind"
            ),
            Self::AmbiguousName { name, nodes } => write!(
                f,
                "two nodes are named `{name}` ({:?} and {:?})",
                nodes[0], nodes[1]
            ),
            Self::NotANode(e) => write!(f, "entity {e:?} is dead or not a scene node"),
            Self::SharedTarget { node, tracks } => write!(
                f,
                "tracks {} and {} would both drive node {node:?}",
                tracks[0], tracks[1]
            ),
            Self::AlreadyAnimated { node, by } => {
                write!(f, "node {node:?} is already animated by player {by:?}")
            }
            Self::NoSuchClipIndex { index, clips } => {
                write!(f, "there is no clip {index}: the file has {clips}")
            }
            Self::TrackCount { tracks, given } => {
                write!(
                    f,
                    "the clip has {tracks} tracks but {given} entities were given"
                )
            }
        }
    }
}

impl std::error::Error for BindError {}

/// Whether `e` is a live scene node (the graph crate's own test).
fn is_node(world: &World, e: Entity) -> bool {
    world.node(e).is_ok()
}

/// Whether the claim of `by` on `node` is live: `by` is a player whose
/// states still drive `node` (a claim by anything else is stale, e.g. left
/// by a player despawned or replaced with plain `hecs`).
fn is_live_claim(world: &World, by: Entity, node: Entity) -> bool {
    world
        .get::<&AnimationPlayer>(by)
        .is_ok_and(|p| p.targets.contains(&node))
}

/// Every named node under `root` (inclusive), by name; a name carried by
/// several nodes maps to all of them.
fn names_under(world: &World, root: Entity) -> HashMap<String, Vec<Entity>> {
    let mut names: HashMap<String, Vec<Entity>> = HashMap::new();
    let mut seen = HashSet::from([root]);
    let mut todo = vec![root];
    while let Some(e) = todo.pop() {
        if let Ok(name) = world.get::<&Name>(e) {
            names.entry(name.0.clone()).or_default().push(e);
        }
        if let Ok(children) = world.get::<&Children>(e) {
            todo.extend(children.iter().copied().filter(|c| seen.insert(*c)));
        }
    }
    names
}

/// Adds a state playing `clip` to the player on `player` (inserting an
/// [`AnimationPlayer`] if the entity has none) and claims every target node
/// with [`AnimatedBy`]. The state starts enabled, at time 0, looping,
/// weight 1, speed 1, and is last in the enable order.
///
/// Binding is atomic: all targets are resolved and checked before anything
/// changes. A node already claimed by this player (through another state)
/// is fine; a claim by an entity that is no longer a player is stale and is
/// taken over.
///
/// # Errors
///
/// [`BindError::AlreadyAnimated`] when a target is driven by another live
/// player; [`BindError::MissingTarget`], [`BindError::AmbiguousName`],
/// [`BindError::NotANode`], [`BindError::SharedTarget`],
/// [`BindError::TrackCount`] when the targets cannot be resolved;
/// [`BindError::NoSuchPlayer`], [`BindError::UnknownClip`].
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, Name, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let hand = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// world.insert_one(hand, Name::from("hand"))?;
/// let mut library = ClipLibrary::new();
/// let wave = library.add(Clip::builder("wave", 1.0).translation("hand", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, wave, &Binding::Names { root }, ApplyMode::Relative)?;
/// let p = world.get::<&AnimationPlayer>(player)?; // inserted by the binding
/// assert_eq!(p.state(state).unwrap().targets(), [Some(hand)]);
/// assert!(p.state(state).unwrap().is_enabled());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn bind_clip(
    world: &mut World,
    player: Entity,
    library: &ClipLibrary,
    clip_id: ClipId,
    binding: &Binding,
    mode: ApplyMode,
) -> Result<StateId, BindError> {
    if !world.contains(player) {
        return Err(BindError::NoSuchPlayer(player));
    }
    let clip = library
        .get(clip_id)
        .ok_or(BindError::UnknownClip(clip_id))?;
    let tracks = clip.tracks();
    let names = match binding {
        Binding::Names { root } => {
            if !is_node(world, *root) {
                return Err(BindError::NotANode(*root));
            }
            Some(names_under(world, *root))
        }
        Binding::Entities(v) if v.len() != tracks.len() => {
            return Err(BindError::TrackCount {
                tracks: tracks.len(),
                given: v.len(),
            });
        }
        _ => None,
    };
    let resolve = |i: usize, target: &str| -> Result<Entity, BindError> {
        let found = match (binding, &names) {
            (Binding::Map(map), _) => map.get(target).copied(),
            (Binding::Names { .. }, Some(names)) => match names.get(target).map(Vec::as_slice) {
                Some([only]) => Some(*only),
                Some([a, b, ..]) => {
                    return Err(BindError::AmbiguousName {
                        name: target.to_owned(),
                        nodes: [*a, *b],
                    });
                }
                _ => None,
            },
            (Binding::Entities(v), _) => v.get(i).copied(),
            (Binding::Names { .. }, None) => None,
        };
        found.ok_or_else(|| BindError::MissingTarget {
            clip: clip.name().to_owned(),
            track: i,
            target: target.to_owned(),
        })
    };
    let mut targets = Vec::with_capacity(tracks.len());
    let mut track_of: HashMap<Entity, usize> = HashMap::with_capacity(tracks.len());
    for (i, track) in tracks.iter().enumerate() {
        let node = resolve(i, track.target())?;
        if !is_node(world, node) {
            return Err(BindError::NotANode(node));
        }
        if let Some(&first) = track_of.get(&node) {
            return Err(BindError::SharedTarget {
                node,
                tracks: [first, i],
            });
        }
        track_of.insert(node, i);
        if let Ok(by) = world.get::<&AnimatedBy>(node)
            && by.0 != player
            && is_live_claim(world, by.0, node)
        {
            return Err(BindError::AlreadyAnimated { node, by: by.0 });
        }
        targets.push(Some(node));
    }

    // Checked: now change.
    for node in targets.iter().flatten() {
        let _ = world.insert_one(*node, AnimatedBy(player));
    }
    if world.get::<&AnimationPlayer>(player).is_err() {
        let _ = world.insert_one(player, AnimationPlayer::new());
    }
    let mut p = world
        .get::<&mut AnimationPlayer>(player)
        .map_err(|_| BindError::NoSuchPlayer(player))?;
    let id = StateId(p.next_id);
    p.next_id += 1;
    let stamp = p.next_stamp;
    p.next_stamp += 1;
    p.states.push(ClipState {
        id,
        clip: clip_id,
        playback: Playback::new(clip.length()),
        mode,
        enabled: true,
        enable_stamp: stamp,
        cursors: vec![[0; 3]; targets.len()],
        slots: Vec::new(),
        targets,
    });
    p.reindex();
    Ok(id)
}

/// Releases the claims of `player` on nodes that none of its states drive
/// any more.
fn release_unused(world: &mut World, player: Entity, before: &[Entity]) {
    let still: HashSet<Entity> = world
        .get::<&AnimationPlayer>(player)
        .map(|p| p.targets.iter().copied().collect())
        .unwrap_or_default();
    for &node in before {
        if !still.contains(&node) {
            release_claim(world, player, node);
        }
    }
}

/// Removes `node`'s claim if it is `player`'s.
pub(crate) fn release_claim(world: &mut World, player: Entity, node: Entity) {
    let ours = world.get::<&AnimatedBy>(node).is_ok_and(|a| a.0 == player);
    if ours {
        let _ = world.remove_one::<AnimatedBy>(node);
    }
}

/// Removes state `state` from the player on `player` and releases the nodes
/// no other state of that player drives. Returns the removed state, or
/// `None` if there is no such player or state (nothing changes then).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, unbind_clip, AnimatedBy, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// let removed = unbind_clip(&mut world, player, state).unwrap();
/// assert_eq!(removed.id(), state);
/// assert!(world.get::<&AnimatedBy>(node).is_err()); // the claim is released
/// assert!(unbind_clip(&mut world, player, state).is_none());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn unbind_clip(world: &mut World, player: Entity, state: StateId) -> Option<ClipState> {
    let (removed, before) = {
        let mut p = world.get::<&mut AnimationPlayer>(player).ok()?;
        let i = p.states.iter().position(|s| s.id == state)?;
        let before = p.targets.clone();
        p.drop_fades_of(state);
        let removed = p.states.remove(i);
        p.reindex();
        (removed, before)
    };
    release_unused(world, player, &before);
    Some(removed)
}

/// Removes the [`AnimationPlayer`] from `player` and releases all its
/// claims. Returns the player, or `None` if the entity had none.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, remove_player, AnimatedBy, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// let removed = remove_player(&mut world, player).unwrap();
/// assert_eq!(removed.states()[0].id(), state);
/// assert!(world.get::<&AnimationPlayer>(player).is_err());
/// assert!(world.get::<&AnimatedBy>(node).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn remove_player(world: &mut World, player: Entity) -> Option<AnimationPlayer> {
    let removed = world.remove_one::<AnimationPlayer>(player).ok()?;
    release_unused(world, player, &removed.targets);
    Some(removed)
}

/// Tells when [`release_stale_claims`] may have work, without looking at
/// the claims: a stale claim is left by a player that died or changed its
/// bindings, and every such player either was seen by the last call (its
/// entity and bindings revision are compared) or was bound after it (the
/// process-wide revision counter moved).
///
/// # Examples
///
/// ```
/// use hecs_scene_animation::StaleClaimWatch;
///
/// let mut world = hecs::World::new();
/// let mut watch = StaleClaimWatch::new();
/// watch.changed(&mut world); // the first call takes everything as new
/// assert!(!watch.changed(&mut world), "nothing happened since");
/// ```
#[derive(Debug, Default)]
pub struct StaleClaimWatch {
    /// The players seen by the last call, with their revisions.
    players: Vec<(Entity, u64)>,
    /// The revision counter then.
    issued: u64,
}

impl StaleClaimWatch {
    /// A watch that has seen no player yet.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::StaleClaimWatch;
    ///
    /// let mut world = hecs::World::new();
    /// let mut watch = StaleClaimWatch::new();
    /// assert!(watch.changed(&mut world)); // it has seen nothing yet
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether a player appeared, disappeared or changed its bindings
    /// since the last call, or any player of the process was bound or
    /// rebound (the one way a player born and despawned between two calls
    /// shows). O(players); allocates only when the players grow in number.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{bind_clip, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, StaleClaimWatch};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let mut watch = StaleClaimWatch::new();
    /// watch.changed(&mut world);
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Step, [(0.0, Vec3::X)]).build()?);
    /// let player = world.spawn(());
    /// bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
    /// assert!(watch.changed(&mut world)); // a player was bound
    /// assert!(!watch.changed(&mut world));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn changed(&mut self, world: &mut World) -> bool {
        let issued = NEXT_REVISION.load(std::sync::atomic::Ordering::Relaxed);
        let mut changed = std::mem::replace(&mut self.issued, issued) != issued;
        let mut k = 0;
        for (e, p) in world.query_mut::<(Entity, &AnimationPlayer)>() {
            let now = (e, p.revision);
            match self.players.get_mut(k) {
                Some(seen) if *seen == now => {}
                Some(seen) => {
                    *seen = now;
                    changed = true;
                }
                None => {
                    self.players.push(now);
                    changed = true;
                }
            }
            k += 1;
        }
        if k != self.players.len() {
            self.players.truncate(k);
            changed = true;
        }
        changed
    }
}

/// Removes every [`AnimatedBy`] that no live player backs: its player
/// entity is dead, has no [`AnimationPlayer`] any more, or its player's
/// states no longer drive the node (a player despawned or replaced with
/// plain `hecs`). Returns how many claims were released.
///
/// [`bind_clip`] already ignores such stale claims; this sweep makes
/// `AnimatedBy` tell the truth again. The facade's per-frame update runs it
/// whenever a [`StaleClaimWatch`] says the players changed.
///
/// # Reads and writes
///
/// Reads `AnimatedBy`, `AnimationPlayer`; removes `AnimatedBy`.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{bind_clip, release_stale_claims, AnimatedBy, ApplyMode, Binding, Clip, ClipLibrary, Interpolation};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let clip = library.add(Clip::builder("sway", 1.0).translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO), (1.0, Vec3::X)]).build()?);
/// let player = world.spawn(());
/// let state = bind_clip(&mut world, player, &library, clip, &Binding::Entities(vec![node]), ApplyMode::Relative)?;
/// world.despawn(player)?; // plain hecs: the claim stays behind
/// assert!(world.get::<&AnimatedBy>(node).is_ok());
/// assert_eq!(release_stale_claims(&mut world), 1);
/// assert!(world.get::<&AnimatedBy>(node).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn release_stale_claims(world: &mut World) -> usize {
    let mut driven: HashMap<Entity, HashSet<Entity>> = HashMap::new();
    let stale: Vec<Entity> = world
        .query::<(Entity, &AnimatedBy)>()
        .iter()
        .filter(|(node, by)| {
            let targets = driven.entry(by.0).or_insert_with(|| {
                world
                    .get::<&AnimationPlayer>(by.0)
                    .map(|p| p.targets.iter().copied().collect())
                    .unwrap_or_default()
            });
            !targets.contains(node)
        })
        .map(|(e, _)| e)
        .collect();
    for &e in &stale {
        let _ = world.remove_one::<AnimatedBy>(e);
    }
    stale.len()
}
