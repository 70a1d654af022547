use glam::{Affine3A, Mat4, Quat, Vec3, Vec3A, Vec4};
use hecs::Entity;
use smallvec::SmallVec;

/// The local transform of a node, relative to its parent (docs/SEMANTICS.md §1).
///
/// This is the component users and animation write. Writing it through any
/// path — a [`NodeMut`](crate::NodeMut) operation, a plain `hecs` query, a
/// component replacement — is picked up by the next
/// [`propagate_transforms`](crate::propagate_transforms).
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
    pub const IDENTITY: Self = Self {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// A transform from its three parts.
    #[must_use]
    pub const fn new(translation: Vec3, rotation: Quat, scale: Vec3) -> Self {
        Self {
            translation,
            rotation,
            scale,
        }
    }

    /// A pure translation.
    #[must_use]
    pub const fn from_translation(translation: Vec3) -> Self {
        Self {
            translation,
            ..Self::IDENTITY
        }
    }

    /// A pure rotation.
    #[must_use]
    pub const fn from_rotation(rotation: Quat) -> Self {
        Self {
            rotation,
            ..Self::IDENTITY
        }
    }

    /// A pure scale.
    #[must_use]
    pub const fn from_scale(scale: Vec3) -> Self {
        Self {
            scale,
            ..Self::IDENTITY
        }
    }

    /// This transform with another translation.
    #[must_use]
    pub const fn with_translation(mut self, translation: Vec3) -> Self {
        self.translation = translation;
        self
    }

    /// This transform with another rotation.
    #[must_use]
    pub const fn with_rotation(mut self, rotation: Quat) -> Self {
        self.rotation = rotation;
        self
    }

    /// This transform with another scale.
    #[must_use]
    pub const fn with_scale(mut self, scale: Vec3) -> Self {
        self.scale = scale;
        self
    }

    /// Whether every component is finite.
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
    #[must_use]
    #[inline]
    pub fn compose(&self, local: &LocalTransform, inherit: Inherit) -> Self {
        WorldTransformA::from(*self).compose(local, inherit).into()
    }

    /// The world matrix `T(Dp) · R(Dq) · S(Ds)`.
    #[must_use]
    #[inline]
    pub fn matrix(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// The world matrix as a `Mat4`.
    #[must_use]
    pub fn to_mat4(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// Maps a point of the node's local space to world space:
    /// `Dp + Dq * (Ds ∘ l)`.
    #[must_use]
    pub fn transform_point(&self, local: Vec3) -> Vec3 {
        self.translation + self.rotation * (self.scale * local)
    }

    /// Maps a world-space point into the node's local space:
    /// `Dq⁻¹ * (w − Dp) ⊘ Ds`. Axes of zero scale give non-finite components.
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
    pub const ALL: Self = Self {
        orientation: true,
        scale: true,
    };
    /// Inherit neither orientation nor scale.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct InitialTransform(pub LocalTransform);

/// A fixed yaw axis for [`NodeMut::set_direction`](crate::NodeMut::set_direction),
/// [`NodeMut::look_at`](crate::NodeMut::look_at) and
/// [`NodeMut::yaw`](crate::NodeMut::yaw), in parent space (OGRE's
/// `SceneNode::setFixedYawAxis`). Nodes without it have none.
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedYawAxis(pub Vec3);

/// The parent of a node.
///
/// Only the hierarchy API ([`SceneGraphExt`](crate::SceneGraphExt)) creates
/// or changes it, which keeps [`Children`] in step; the type has no public
/// constructor and is not `Clone`.
#[derive(Debug, PartialEq, Eq, Hash)]
pub struct Parent(pub(crate) Entity, pub(crate) Link);

impl Parent {
    /// The parent entity.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Debug, PartialEq, Eq, Default)]
pub struct Children(pub(crate) SmallVec<[Entity; 4]>);

impl Children {
    /// The children as a slice, in insertion order.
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Debug, PartialEq, Eq, Hash, Default)]
pub struct Name(pub String);

impl Name {
    /// The name as a string slice.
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
pub const UNIT_TOLERANCE: f32 = 1e-3;

impl WorldTransformA {
    /// The transform of the world origin.
    pub const IDENTITY: Self = Self {
        translation: Vec3A::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3A::ONE,
    };

    /// Whether every component is finite.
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
    #[must_use]
    #[inline(always)]
    pub fn has_unit_rotation(&self) -> bool {
        (self.rotation.length_squared() - 1.0).abs() <= UNIT_TOLERANCE
    }

    /// The derived transform of a child (docs/SEMANTICS.md §2); see
    /// [`WorldTransform::compose`]. This is the one implementation of the
    /// rule.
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
