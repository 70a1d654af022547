use glam::{Affine3A, Mat4, Quat, Vec3, Vec3A, Vec4};
use hecs::Entity;
use smallvec::SmallVec;

/// The local transform of a node, relative to its parent (docs/SEMANTICS.md §1).
///
/// This is the component users and animation write. Writing it through any
/// path — a [`NodeMut`](crate::NodeMut) operation, a plain `hecs` query, a
/// component replacement — is picked up by the next
/// [`propagate_transforms`](crate::propagate_transforms).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let e = world.spawn_node(LocalTransform::IDENTITY);
/// // A plain query write is seen by the next pass.
/// for local in world.query_mut::<&mut LocalTransform>() {
///     local.translation.y += 2.0;
/// }
/// propagate_transforms(&mut world, &mut cache);
/// assert_eq!(world.get::<&WorldTransform>(e)?.translation, Vec3::new(0.0, 2.0, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalTransform {
    /// Position relative to the parent, in the parent's (scaled) space.
    pub translation: Vec3,
    /// Orientation relative to the parent. Keep it normalised; the node
    /// operations do.
    pub rotation: Quat,
    /// Per-axis scale.
    pub scale: Vec3,
}

impl LocalTransform {
    /// Translation 0, rotation identity, scale 1.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// assert_eq!(LocalTransform::IDENTITY, LocalTransform::default());
    /// assert_eq!(LocalTransform::IDENTITY.translation, Vec3::ZERO);
    /// assert_eq!(LocalTransform::IDENTITY.rotation, Quat::IDENTITY);
    /// assert_eq!(LocalTransform::IDENTITY.scale, Vec3::ONE);
    /// ```
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// A transform from its three parts.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::new(Vec3::X, Quat::from_rotation_y(0.5), Vec3::splat(2.0));
    /// assert_eq!(t.translation, Vec3::X);
    /// assert_eq!(t.rotation, Quat::from_rotation_y(0.5));
    /// assert_eq!(t.scale, Vec3::splat(2.0));
    /// ```
    #[must_use]
    pub const fn new(translation: Vec3, rotation: Quat, scale: Vec3) -> Self {
        Self {
            translation,
            rotation,
            scale,
        }
    }

    /// A pure translation.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::from_translation(Vec3::new(1.0, 2.0, 3.0));
    /// assert_eq!(t, LocalTransform::new(Vec3::new(1.0, 2.0, 3.0), Quat::IDENTITY, Vec3::ONE));
    /// ```
    #[must_use]
    pub const fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// A pure rotation.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::from_rotation(Quat::from_rotation_z(0.5));
    /// assert_eq!(t, LocalTransform::new(Vec3::ZERO, Quat::from_rotation_z(0.5), Vec3::ONE));
    /// ```
    #[must_use]
    pub const fn from_rotation(rotation: Quat) -> Self {
        Self {
            rotation,
            ..Self::IDENTITY
        }
    }

    /// A pure scale.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::from_scale(Vec3::splat(3.0));
    /// assert_eq!(t, LocalTransform::new(Vec3::ZERO, Quat::IDENTITY, Vec3::splat(3.0)));
    /// ```
    #[must_use]
    pub const fn from_scale(scale: Vec3) -> Self {
        Self {
            scale,
            ..Self::IDENTITY
        }
    }

    /// This transform with another translation.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::from_scale(Vec3::splat(2.0)).with_translation(Vec3::X);
    /// assert_eq!(t.translation, Vec3::X);
    /// assert_eq!(t.scale, Vec3::splat(2.0)); // the rest is kept
    /// ```
    #[must_use]
    pub const fn with_translation(mut self, translation: Vec3) -> Self {
        self.translation = translation;
        self
    }

    /// This transform with another rotation.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::from_translation(Vec3::X).with_rotation(Quat::from_rotation_y(1.0));
    /// assert_eq!(t.rotation, Quat::from_rotation_y(1.0));
    /// assert_eq!(t.translation, Vec3::X);
    /// ```
    #[must_use]
    pub const fn with_rotation(mut self, rotation: Quat) -> Self {
        self.rotation = rotation;
        self
    }

    /// This transform with another scale.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// let t = LocalTransform::from_translation(Vec3::X).with_scale(Vec3::new(1.0, 2.0, 3.0));
    /// assert_eq!(t.scale, Vec3::new(1.0, 2.0, 3.0));
    /// assert_eq!(t.translation, Vec3::X);
    /// ```
    #[must_use]
    pub const fn with_scale(mut self, scale: Vec3) -> Self {
        self.scale = scale;
        self
    }

    /// Whether every component is finite.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::LocalTransform;
    ///
    /// assert!(LocalTransform::IDENTITY.is_finite());
    /// assert!(!LocalTransform::from_scale(Vec3::new(1.0, f32::NAN, 1.0)).is_finite());
    /// assert!(!LocalTransform::from_translation(Vec3::splat(f32::INFINITY)).is_finite());
    /// ```
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.translation.is_finite() && self.rotation.is_finite() && self.scale.is_finite()
    }
}

impl Default for LocalTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

/// The derived (world) transform of a node (docs/SEMANTICS.md §2).
///
/// Written by [`propagate_transforms`](crate::propagate_transforms); read it,
/// do not write it: a hand-written value is replaced by the next pass. For a
/// value that is current even between passes,
/// use [`NodeRef::world_transform`](crate::NodeRef::world_transform).
///
/// Translation, rotation and scale are stored; the matrix is built on demand
/// by [`matrix`](Self::matrix) (see `docs/PERFORMANCE.md` for why).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{propagate_transforms, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::Y))?;
/// propagate_transforms(&mut world, &mut cache);
/// let w = *world.get::<&WorldTransform>(child)?;
/// assert_eq!(w.translation, Vec3::new(1.0, 1.0, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldTransform {
    /// Derived position.
    pub translation: Vec3,
    /// Derived orientation.
    pub rotation: Quat,
    /// Derived per-axis scale.
    pub scale: Vec3,
}

impl WorldTransform {
    /// The transform of the world origin.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::WorldTransform;
    ///
    /// assert_eq!(WorldTransform::IDENTITY, WorldTransform::default());
    /// assert_eq!(WorldTransform::IDENTITY.transform_point(Vec3::new(1.0, 2.0, 3.0)), Vec3::new(1.0, 2.0, 3.0));
    /// ```
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// The derived transform of a child with local transform `local` under a
    /// parent whose derived transform is `self` (docs/SEMANTICS.md §2):
    ///
    /// - rotation `Pq * q` when orientation is inherited, else `q`;
    /// - scale `Ps ∘ s` when scale is inherited, else `s`;
    /// - translation `Pq * (Ps ∘ p) + Pp`, whatever the flags.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{Inherit, LocalTransform, WorldTransform};
    ///
    /// let parent = WorldTransform { translation: Vec3::new(10.0, 0.0, 0.0), rotation: Quat::IDENTITY, scale: Vec3::splat(2.0) };
    /// let local = LocalTransform::from_translation(Vec3::X);
    /// let child = parent.compose(&local, Inherit::ALL);
    /// assert_eq!(child.translation, Vec3::new(12.0, 0.0, 0.0));
    /// assert_eq!(child.scale, Vec3::splat(2.0));
    /// // Without inheriting scale the position is still scaled by the parent.
    /// let free = parent.compose(&local, Inherit { orientation: true, scale: false });
    /// assert_eq!((free.translation, free.scale), (Vec3::new(12.0, 0.0, 0.0), Vec3::ONE));
    /// ```
    #[must_use]
    #[inline]
    pub fn compose(&self, local: &LocalTransform, inherit: Inherit) -> Self {
        WorldTransformA::from(*self).compose(local, inherit).into()
    }

    /// The world matrix `T(Dp) · R(Dq) · S(Ds)`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::WorldTransform;
    ///
    /// let w = WorldTransform { translation: Vec3::X, rotation: Quat::from_rotation_z(0.7), scale: Vec3::new(2.0, 1.0, 3.0) };
    /// let p = Vec3::new(0.5, -1.0, 2.0);
    /// assert!(w.matrix().transform_point3(p).abs_diff_eq(w.transform_point(p), 1e-5));
    /// ```
    #[must_use]
    #[inline]
    pub fn matrix(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// The world matrix as a `Mat4`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::WorldTransform;
    ///
    /// let w = WorldTransform { translation: Vec3::new(1.0, 2.0, 3.0), rotation: Quat::IDENTITY, scale: Vec3::splat(2.0) };
    /// let m = w.to_mat4();
    /// assert!(m.transform_point3(Vec3::X).abs_diff_eq(Vec3::new(3.0, 2.0, 3.0), 1e-6));
    /// ```
    #[must_use]
    pub fn to_mat4(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// Maps a point of the node's local space to world space:
    /// `Dp + Dq * (Ds ∘ l)`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::WorldTransform;
    ///
    /// let w = WorldTransform {
    ///     translation: Vec3::new(10.0, 0.0, 0.0),
    ///     rotation: Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
    ///     scale: Vec3::splat(2.0),
    /// };
    /// // Scaled to (0, 0, 2), turned to (2, 0, 0), moved to (12, 0, 0).
    /// assert!(w.transform_point(Vec3::Z).abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5));
    /// ```
    #[must_use]
    pub fn transform_point(&self, local: Vec3) -> Vec3 {
        self.translation + self.rotation * (self.scale * local)
    }

    /// Maps a world-space point into the node's local space:
    /// `Dq⁻¹ * (w − Dp) ⊘ Ds`. Axes of zero scale give non-finite components.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::WorldTransform;
    ///
    /// let w = WorldTransform { translation: Vec3::X, rotation: Quat::from_rotation_x(0.4), scale: Vec3::new(2.0, 4.0, 0.5) };
    /// let p = Vec3::new(0.3, -2.0, 1.5);
    /// assert!(w.inverse_transform_point(w.transform_point(p)).abs_diff_eq(p, 1e-5));
    /// // A zero scale axis cannot be inverted.
    /// let flat = WorldTransform { scale: Vec3::new(1.0, 0.0, 1.0), ..WorldTransform::IDENTITY };
    /// assert!(!flat.inverse_transform_point(Vec3::Y).is_finite());
    /// ```
    #[must_use]
    pub fn inverse_transform_point(&self, world: Vec3) -> Vec3 {
        (self.rotation.inverse() * (world - self.translation)) / self.scale
    }
}

impl Default for WorldTransform {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl From<LocalTransform> for WorldTransform {
    /// The derived transform of a root node: its local transform.
    fn from(local: LocalTransform) -> Self {
        Self {
            translation: local.translation,
            rotation: local.rotation,
            scale: local.scale,
        }
    }
}

impl From<WorldTransform> for LocalTransform {
    fn from(world: WorldTransform) -> Self {
        Self {
            translation: world.translation,
            rotation: world.rotation,
            scale: world.scale,
        }
    }
}

/// Which parts of the parent's derived transform a node inherits
/// (OGRE's `setInheritOrientation` / `setInheritScale`). Both default to
/// `true`; an entity without this component inherits both.
///
/// The position is always transformed by the parent's full transform.
///
/// # Examples
///
/// ```
/// use glam::{Quat, Vec3};
/// use hecs_scene_graph::{propagate_transforms, Inherit, LocalTransform, SceneGraphExt, TransformCache, WorldTransform};
///
/// let mut world = hecs::World::new();
/// let mut cache = TransformCache::new();
/// let parent = world.spawn_node(LocalTransform::new(Vec3::ZERO, Quat::from_rotation_y(0.5), Vec3::splat(2.0)));
/// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
/// world.insert_one(child, Inherit { orientation: false, scale: true })?;
/// propagate_transforms(&mut world, &mut cache);
/// let w = *world.get::<&WorldTransform>(child)?;
/// assert_eq!((w.rotation, w.scale), (Quat::IDENTITY, Vec3::splat(2.0)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Inherit {
    /// Derived rotation is `Pq * q` when set, `q` when not.
    pub orientation: bool,
    /// Derived scale is `Ps ∘ s` when set, `s` when not.
    pub scale: bool,
}

impl Inherit {
    /// Inherit orientation and scale (the default).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::Inherit;
    ///
    /// assert_eq!(Inherit::ALL, Inherit::default());
    /// assert!(Inherit::ALL.orientation && Inherit::ALL.scale);
    /// ```
    pub const ALL: Self = Self {
        orientation: true,
        scale: true,
    };
    /// Inherit neither orientation nor scale.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Inherit, LocalTransform, SceneGraphExt};
    /// use glam::Vec3;
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::from_scale(Vec3::splat(3.0)));
    /// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
    /// world.node_mut(child)?.set_inherit(Inherit::NONE);
    /// assert_eq!(world.node(child)?.world_scale(), Vec3::ONE);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub const NONE: Self = Self {
        orientation: false,
        scale: false,
    };
}

impl Default for Inherit {
    fn default() -> Self {
        Self::ALL
    }
}

/// A node's initial state (OGRE's `setInitialState`): the pose that
/// [`NodeMut::reset_to_initial_state`](crate::NodeMut::reset_to_initial_state)
/// restores and that relative-mode animation starts every frame from.
///
/// Defaults to the identity (translation 0, rotation identity, scale 1), as
/// in OGRE, not to the node's transform at spawn time.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{InitialTransform, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let e = world.spawn_node(LocalTransform::IDENTITY);
/// assert_eq!(*world.get::<&InitialTransform>(e)?, InitialTransform::default());
/// world.insert_one(e, InitialTransform(LocalTransform::from_translation(Vec3::X)))?;
/// world.node_mut(e)?.reset_to_initial_state();
/// assert_eq!(world.node(e)?.local().translation, Vec3::X);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct InitialTransform(pub LocalTransform);

/// A fixed yaw axis for [`NodeMut::set_direction`](crate::NodeMut::set_direction),
/// [`NodeMut::look_at`](crate::NodeMut::look_at) and
/// [`NodeMut::yaw`](crate::NodeMut::yaw), in parent space (OGRE's
/// `SceneNode::setFixedYawAxis`). Nodes without it have none.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{FixedYawAxis, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let camera = world.spawn_node(LocalTransform::IDENTITY);
/// assert!(world.get::<&FixedYawAxis>(camera).is_err()); // none by default
/// world.node_mut(camera)?.set_fixed_yaw_axis(Some(Vec3::new(0.0, 2.0, 0.0)))?;
/// assert_eq!(*world.get::<&FixedYawAxis>(camera)?, FixedYawAxis(Vec3::Y));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedYawAxis(pub Vec3);

/// The parent of a node.
///
/// Only the hierarchy API ([`SceneGraphExt`](crate::SceneGraphExt)) creates
/// or changes it, which keeps [`Children`] in step; the type has no public
/// constructor and is not `Clone`.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{LocalTransform, Parent, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let child = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// assert_eq!(world.get::<&Parent>(child)?.get(), root);
/// assert!(world.get::<&Parent>(root).is_err()); // a root has none
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct Parent(pub(crate) Entity, pub(crate) Link);

impl Parent {
    /// The parent entity.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, Parent, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let a = world.spawn_node(LocalTransform::IDENTITY);
    /// let b = world.spawn_node(LocalTransform::IDENTITY);
    /// let child = world.spawn_child(a, LocalTransform::IDENTITY)?;
    /// world.set_parent(child, b)?;
    /// assert_eq!(world.get::<&Parent>(child)?.get(), b);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn get(&self) -> Entity {
        self.0
    }

    /// A new link to `parent`, with a stamp no other link has.
    pub(crate) fn link(parent: Entity) -> Self {
        Self(parent, Link::new())
    }

    /// What the caches compare: the parent and the link's stamp.
    pub(crate) fn key(&self) -> (Entity, Link) {
        (self.0, self.1)
    }
}

/// A stamp that tells one link (a `Parent`, an `AttachedTo`) from every
/// other, even one to the same entity made after it: unlinking and
/// relinking a child or an object can reorder its siblings without
/// changing what storage holds, and the caches see it by this stamp. Only
/// equality matters; the values come from a process-wide counter.
/// Never zero, so that an `Option<Link>` is 8 bytes (the caches keep one
/// per node).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Link(std::num::NonZeroU64);

impl Link {
    pub(crate) fn new() -> Self {
        static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        // The counter starts at 1 and would take centuries to wrap.
        Self(std::num::NonZeroU64::new(n).unwrap_or(std::num::NonZeroU64::MIN))
    }

    /// A fresh stamp, unique in the process (never 0).
    pub(crate) fn stamp() -> u64 {
        Self::new().get()
    }

    /// The stamp.
    pub(crate) fn get(self) -> u64 {
        self.0.get()
    }
}

/// The children of a node, in the order they were added.
///
/// Read-only: only the hierarchy API ([`SceneGraphExt`](crate::SceneGraphExt))
/// changes it. Nodes made by the API always carry one, empty when they
/// have no children.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{Children, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::IDENTITY);
/// let a = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// let b = world.spawn_child(root, LocalTransform::IDENTITY)?;
/// let children = world.get::<&Children>(root)?;
/// assert_eq!(children.len(), 2);
/// assert_eq!(children.iter().copied().collect::<Vec<_>>(), vec![a, b]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Debug, PartialEq, Eq, Default)]
pub struct Children(pub(crate) SmallVec<[Entity; 4]>);

impl Children {
    /// The children as a slice, in insertion order.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{Children, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let root = world.spawn_node(LocalTransform::IDENTITY);
    /// let a = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// let b = world.spawn_child(root, LocalTransform::IDENTITY)?;
    /// world.detach(a)?;
    /// assert_eq!(world.get::<&Children>(root)?.as_slice(), &[b]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn as_slice(&self) -> &[Entity] {
        &self.0
    }
}

impl std::ops::Deref for Children {
    type Target = [Entity];
    fn deref(&self) -> &[Entity] {
        &self.0
    }
}

impl<'a> IntoIterator for &'a Children {
    type Item = &'a Entity;
    type IntoIter = std::slice::Iter<'a, Entity>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

/// The space a node operation's argument is given in (OGRE's
/// `Node::TransformSpace`).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
///
/// let mut world = hecs::World::new();
/// let parent = world.spawn_node(LocalTransform::from_scale(Vec3::splat(2.0)));
/// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
/// let mut node = world.node_mut(child)?;
/// node.translate(Vec3::X, TransformSpace::Parent)?; // one parent unit: two world units
/// assert!(node.world_position().abs_diff_eq(Vec3::new(2.0, 0.0, 0.0), 1e-6));
/// node.translate(Vec3::X, TransformSpace::World)?; // exactly one world unit
/// assert!(node.world_position().abs_diff_eq(Vec3::new(3.0, 0.0, 0.0), 1e-6));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TransformSpace {
    /// The node's own space (after its rotation).
    Local,
    /// The parent's space (the space the local transform lives in).
    Parent,
    /// World space.
    World,
}

/// A node's name: what animation tracks and scene files refer to it by.
/// Names are not required to be unique in a `World`; binding by name looks
/// only under one root and refuses ambiguous names.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{LocalTransform, Name, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let hips = world.spawn_node(LocalTransform::IDENTITY);
/// world.insert_one(hips, Name::from("hips"))?;
/// let name = world.get::<&Name>(hips)?;
/// assert_eq!(*name, Name("hips".to_owned()));
/// assert_eq!(name.to_string(), "hips");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct Name(pub String);

impl Name {
    /// The name as a string slice.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::Name;
    ///
    /// let name = Name::from("left_hand");
    /// assert_eq!(name.as_str(), "left_hand");
    /// ```
    #[must_use]
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

impl From<&str> for Name {
    fn from(s: &str) -> Self {
        Self(s.to_owned())
    }
}

impl std::fmt::Display for Name {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

/// A world transform with every part in its own 16-byte SIMD lane
/// (`Vec3A`, as glam's `Vec3`/`Vec3A` pair): the layout the propagation
/// kernel computes in and [`propagate_slices`](crate::propagate_slices)
/// writes.
///
/// Reading back a [`WorldTransform`] (whose `Vec3`s straddle 16-byte lanes)
/// right after storing it stalls the CPU on store forwarding; a parent is
/// read right after it is written in a parents-first pass, so the kernel
/// keeps its parents in this layout (measured: 1.7× faster on `humanoids`).
/// The results are bit-identical to [`WorldTransform::compose`].
///
/// # Examples
///
/// ```
/// use glam::{Quat, Vec3, Vec3A};
/// use hecs_scene_graph::{WorldTransform, WorldTransformA};
///
/// let w = WorldTransform { translation: Vec3::X, rotation: Quat::from_rotation_y(0.5), scale: Vec3::splat(2.0) };
/// let a = WorldTransformA::from(w);
/// assert_eq!(a.translation, Vec3A::X);
/// assert_eq!(WorldTransform::from(a), w); // converts back bit for bit
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldTransformA {
    /// Derived position.
    pub translation: Vec3A,
    /// Derived orientation.
    pub rotation: Quat,
    /// Derived per-axis scale.
    pub scale: Vec3A,
}

/// How far `|q|²` of a world rotation may be from 1 before the pass
/// reports it ([`PropagationStats::non_unit`](crate::PropagationStats::non_unit)):
/// rounding over a deep hierarchy stays far below it.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_graph::{WorldTransformA, UNIT_TOLERANCE};
///
/// let near = WorldTransformA { rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 1.0 + UNIT_TOLERANCE / 4.0), ..WorldTransformA::IDENTITY };
/// assert!(near.has_unit_rotation());
/// let off = WorldTransformA { rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 1.0 + UNIT_TOLERANCE), ..WorldTransformA::IDENTITY };
/// assert!(!off.has_unit_rotation());
/// ```
pub const UNIT_TOLERANCE: f32 = 1e-3;

impl WorldTransformA {
    /// The transform of the world origin.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3A};
    /// use hecs_scene_graph::{WorldTransform, WorldTransformA};
    ///
    /// assert_eq!(WorldTransformA::IDENTITY, WorldTransformA::default());
    /// assert_eq!(WorldTransformA::IDENTITY.scale, Vec3A::ONE);
    /// assert_eq!(WorldTransformA::IDENTITY.rotation, Quat::IDENTITY);
    /// assert_eq!(WorldTransform::from(WorldTransformA::IDENTITY), WorldTransform::IDENTITY);
    /// ```
    pub const IDENTITY: Self = Self {
        translation: Vec3A::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3A::ONE,
    };

    /// Whether every component is finite.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3A;
    /// use hecs_scene_graph::WorldTransformA;
    ///
    /// assert!(WorldTransformA::IDENTITY.is_finite());
    /// let bad = WorldTransformA { translation: Vec3A::new(0.0, f32::NAN, 0.0), ..WorldTransformA::IDENTITY };
    /// assert!(!bad.is_finite());
    /// ```
    #[must_use]
    #[inline(always)]
    pub fn is_finite(&self) -> bool {
        // Not `&&`: three vector checks, no branch between them.
        self.translation.is_finite() & self.rotation.is_finite() & self.scale.is_finite()
    }

    /// The components summed into four lanes, plus an infinity when the
    /// rotation is not a unit quaternion ([`Self::has_unit_rotation`]): a
    /// NaN or an infinity in any of them, or a rotation off unit, makes
    /// the sum not finite, so a pass adds one probe per node it writes and
    /// checks the total once at the end. Finite values can add up past
    /// `f32::MAX`; that only sends the pass to a scan that finds nothing.
    #[must_use]
    #[inline(always)]
    pub(crate) fn finite_probe(&self) -> Vec4 {
        let off_unit = if self.has_unit_rotation() {
            0.0
        } else {
            f32::INFINITY
        };
        Vec4::from(self.rotation) + (self.translation + self.scale).extend(off_unit)
    }

    /// Whether the rotation is a unit quaternion, within rounding:
    /// `|q|²` within [`UNIT_TOLERANCE`] of 1 (a NaN rotation is not).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_graph::WorldTransformA;
    ///
    /// assert!(WorldTransformA::IDENTITY.has_unit_rotation());
    /// let doubled = WorldTransformA { rotation: Quat::from_xyzw(0.0, 0.0, 0.0, 2.0), ..WorldTransformA::IDENTITY };
    /// assert!(!doubled.has_unit_rotation());
    /// let nan = WorldTransformA { rotation: Quat::from_xyzw(f32::NAN, 0.0, 0.0, 1.0), ..WorldTransformA::IDENTITY };
    /// assert!(!nan.has_unit_rotation());
    /// ```
    #[must_use]
    #[inline(always)]
    pub fn has_unit_rotation(&self) -> bool {
        (self.rotation.length_squared() - 1.0).abs() <= UNIT_TOLERANCE
    }

    /// The derived transform of a child (docs/SEMANTICS.md §2); see
    /// [`WorldTransform::compose`]. This is the one implementation of the
    /// rule.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{Inherit, LocalTransform, WorldTransform, WorldTransformA};
    ///
    /// let parent = WorldTransform { translation: Vec3::X, rotation: Quat::from_rotation_z(0.3), scale: Vec3::new(2.0, 1.0, 1.0) };
    /// let local = LocalTransform::new(Vec3::Y, Quat::from_rotation_x(0.2), Vec3::splat(0.5));
    /// let a = WorldTransformA::from(parent).compose(&local, Inherit::ALL);
    /// // Bit-identical to the `WorldTransform` rule.
    /// assert_eq!(WorldTransform::from(a), parent.compose(&local, Inherit::ALL));
    /// ```
    #[must_use]
    #[inline(always)]
    pub fn compose(&self, local: &LocalTransform, inherit: Inherit) -> Self {
        let ps = self.scale;
        let translation = self.rotation * (ps * Vec3A::from(local.translation)) + self.translation;
        let rotation = if inherit.orientation {
            self.rotation * local.rotation
        } else {
            local.rotation
        };
        let scale = if inherit.scale {
            ps * Vec3A::from(local.scale)
        } else {
            Vec3A::from(local.scale)
        };
        Self {
            translation,
            rotation,
            scale,
        }
    }
}

impl Default for WorldTransformA {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl From<LocalTransform> for WorldTransformA {
    /// The derived transform of a root node: its local transform.
    #[inline(always)]
    fn from(local: LocalTransform) -> Self {
        Self {
            translation: local.translation.into(),
            rotation: local.rotation,
            scale: local.scale.into(),
        }
    }
}

impl From<WorldTransform> for WorldTransformA {
    #[inline(always)]
    fn from(w: WorldTransform) -> Self {
        Self {
            translation: w.translation.into(),
            rotation: w.rotation,
            scale: w.scale.into(),
        }
    }
}

impl From<WorldTransformA> for WorldTransform {
    #[inline(always)]
    fn from(w: WorldTransformA) -> Self {
        Self {
            translation: w.translation.into(),
            rotation: w.rotation,
            scale: w.scale.into(),
        }
    }
}

/// `v` at unit length, for values read back from a file or a save: `v`
/// itself, bit for bit, when it is already unit to `f32` rounding (`|v|²`
/// within 1e-6 of 1, summed in `f64`), else `v / |v|` computed in `f64`
/// (so huge and tiny vectors stay finite); `None` for a zero or non-finite
/// `v`. Normalising twice gives the same bits as once, which makes load →
/// save → load the identity. The scene-file loader, auto-tracking
/// directions (set or restored) and clip keys all normalise with it.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::normalised;
///
/// assert_eq!(normalised([0.0, 3.0, 4.0]), Some([0.0, 0.6, 0.8]));
/// let q = [0.0, 0.70710677, 0.0, 0.70710677];
/// assert_eq!(normalised(q), Some(q)); // already unit: kept bit for bit
/// let once = normalised([1.0, 2.0, 3.0]).unwrap();
/// assert_eq!(normalised(once), Some(once));
/// assert_eq!(normalised([0.0; 3]), None);
/// assert_eq!(normalised([f32::NAN, 0.0, 1.0]), None);
/// ```
#[must_use]
pub fn normalised<const N: usize>(v: [f32; N]) -> Option<[f32; N]> {
    let len2: f64 = v.iter().map(|&c| f64::from(c) * f64::from(c)).sum();
    if len2 <= 0.0 || !len2.is_finite() {
        return None;
    }
    if (len2 - 1.0).abs() <= 1e-6 {
        return Some(v);
    }
    let len = len2.sqrt();
    Some(v.map(|c| (f64::from(c) / len) as f32))
}
