//! A clip that a loader added to the library, with what it drives and how
//! to play it: the one type both the scene-file loader and the glTF
//! importer return.

use crate::{ApplyMode, BindError, Binding, ClipId, ClipLibrary, StateId, bind_clip};
use hecs::{Entity, World};

/// A clip a loader added to a [`ClipLibrary`], with the mode its file asks
/// for and the node each of its tracks drives.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_animation::{ApplyMode, AnimationPlayer, Clip, ClipLibrary, Interpolation, LoadedClip};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let mut library = ClipLibrary::new();
/// let id = library.add(Clip::builder("bob", 1.0).translation("hips", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
/// let loaded = LoadedClip { id, name: "bob".into(), mode: ApplyMode::Absolute, targets: vec![node], target_nodes: vec![0] };
/// let player = world.spawn(());
/// let state = loaded.play(&mut world, &library, player)?;
/// assert_eq!(world.get::<&AnimationPlayer>(player)?.state(state).unwrap().mode, ApplyMode::Absolute);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LoadedClip {
    /// The clip in the library.
    pub id: ClipId,
    /// Its name.
    pub name: String,
    /// The mode the file asks it to be played in (scene files say;
    /// glTF is always [`ApplyMode::Absolute`]).
    pub mode: ApplyMode,
    /// The node entity of each track, in track order.
    pub targets: Vec<Entity>,
    /// The file's index of each track's node, in track order (the node's
    /// place in a scene file's `nodes`, or its glTF node index).
    pub target_nodes: Vec<usize>,
}

impl LoadedClip {
    /// The binding that puts each track on its loaded node.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{ApplyMode, Binding, Clip, ClipLibrary, Interpolation, LoadedClip};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let id = library.add(Clip::builder("bob", 1.0).translation("hips", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
    /// let loaded = LoadedClip { id, name: "bob".into(), mode: ApplyMode::Absolute, targets: vec![node], target_nodes: vec![0] };
    /// assert!(matches!(loaded.binding(), Binding::Entities(nodes) if nodes == [node]));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn binding(&self) -> Binding {
        Binding::Entities(self.targets.clone())
    }

    /// Binds the clip to the player entity `player` on its loaded nodes, in
    /// its mode (see [`bind_clip`]); the state starts enabled and looping,
    /// at time 0.
    ///
    /// # Errors
    ///
    /// As [`bind_clip`]: for example [`BindError::AlreadyAnimated`] when
    /// another player drives one of the nodes, [`BindError::NotANode`] when
    /// a node was despawned, [`BindError::UnknownClip`] when the clip was
    /// removed from the library.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_animation::{ApplyMode, AnimatedBy, BindError, Clip, ClipLibrary, Interpolation, LoadedClip};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let node = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut library = ClipLibrary::new();
    /// let id = library.add(Clip::builder("bob", 1.0).translation("hips", Interpolation::Step, [(0.0, Vec3::Y)]).build()?);
    /// let loaded = LoadedClip { id, name: "bob".into(), mode: ApplyMode::Absolute, targets: vec![node], target_nodes: vec![0] };
    /// let player = world.spawn(());
    /// loaded.play(&mut world, &library, player)?;
    /// assert_eq!(world.get::<&AnimatedBy>(node)?.get(), player);
    /// // A second player cannot take the same nodes.
    /// let other = world.spawn(());
    /// assert_eq!(loaded.play(&mut world, &library, other), Err(BindError::AlreadyAnimated { node, by: player }));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn play(
        &self,
        world: &mut World,
        library: &ClipLibrary,
        player: Entity,
    ) -> Result<StateId, BindError> {
        bind_clip(world, player, library, self.id, &self.binding(), self.mode)
    }

    /// The clip at `index` of `clips`, or the error that names the index.
    ///
    /// # Errors
    ///
    /// [`BindError::NoSuchClipIndex`] for an index past the end.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{ApplyMode, BindError, Clip, ClipLibrary, LoadedClip};
    ///
    /// let mut library = ClipLibrary::new();
    /// let mut loaded = |name: &str| -> Result<LoadedClip, Box<dyn std::error::Error>> {
    ///     let id = library.add(Clip::builder(name, 1.0).build()?);
    ///     Ok(LoadedClip { id, name: name.into(), mode: ApplyMode::Relative, targets: vec![], target_nodes: vec![] })
    /// };
    /// let clips = [loaded("walk")?, loaded("1")?];
    /// assert_eq!(LoadedClip::at(&clips, 0)?.name, "walk");
    /// assert_eq!(LoadedClip::at(&clips, 2), Err(BindError::NoSuchClipIndex { index: 2, clips: 2 }));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn at(clips: &[Self], index: usize) -> Result<&Self, BindError> {
        clips.get(index).ok_or(BindError::NoSuchClipIndex {
            index,
            clips: clips.len(),
        })
    }

    /// The index of the clip named `name_or_index`, or else, if it is a
    /// number below the clip count, that index (a name wins: a clip may be
    /// called `"1"`).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_animation::{ApplyMode, Clip, ClipLibrary, LoadedClip};
    ///
    /// let mut library = ClipLibrary::new();
    /// let mut loaded = |name: &str| -> Result<LoadedClip, Box<dyn std::error::Error>> {
    ///     let id = library.add(Clip::builder(name, 1.0).build()?);
    ///     Ok(LoadedClip { id, name: name.into(), mode: ApplyMode::Relative, targets: vec![], target_nodes: vec![] })
    /// };
    /// let clips = [loaded("walk")?, loaded("1")?];
    /// assert_eq!(LoadedClip::find(&clips, "walk"), Some(0));
    /// assert_eq!(LoadedClip::find(&clips, "1"), Some(1)); // a name wins
    /// assert_eq!(LoadedClip::find(&clips, "0"), Some(0)); // else an index
    /// assert_eq!(LoadedClip::find(&clips, "2"), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn find(clips: &[Self], name_or_index: &str) -> Option<usize> {
        clips
            .iter()
            .position(|c| c.name == name_or_index)
            .or_else(|| {
                name_or_index
                    .parse::<usize>()
                    .ok()
                    .filter(|&i| i < clips.len())
            })
    }
}
