//! Axis-aligned boxes (OGRE's `AxisAlignedBox`, finite boxes only) and an
//! object's local box.

use crate::{WorldTransform, WorldTransformA};
use glam::{Mat3A, Vec3, Vec3A};
use std::fmt;

/// An axis-aligned box `{min, max}` with `min ≤ max` on every axis (a point
/// is a box). Made by [`Aabb::new`], which checks that.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::Aabb;
///
/// let b = Aabb::new(Vec3::ZERO, Vec3::new(2.0, 4.0, 6.0))?;
/// assert_eq!(b.center(), Vec3::new(1.0, 2.0, 3.0));
/// assert!(b.contains_point(Vec3::new(2.0, 0.0, 6.0))); // the surface counts
/// assert!(Aabb::new(Vec3::ONE, Vec3::ZERO).is_err()); // min above max
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_impls::AabbData",
        into = "crate::serde_impls::AabbData"
    )
)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    min: Vec3,
    max: Vec3,
}

/// Why a box was refused.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{Aabb, AabbError};
///
/// let (min, max) = (Vec3::new(0.0, 2.0, 0.0), Vec3::ONE);
/// assert_eq!(Aabb::new(min, max), Err(AabbError::Inverted { axis: 1, min, max }));
/// let nan = Vec3::new(f32::NAN, 0.0, 0.0);
/// assert!(matches!(Aabb::new(nan, max), Err(AabbError::NonFinite { .. })));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum AabbError {
    /// A corner has a NaN or infinite component.
    NonFinite {
        /// The corner given.
        min: Vec3,
        /// The other corner.
        max: Vec3,
    },
    /// `min` exceeds `max` on this axis (0, 1, 2 for x, y, z).
    Inverted {
        /// The axis.
        axis: usize,
        /// The corner given as the minimum.
        min: Vec3,
        /// The corner given as the maximum.
        max: Vec3,
    },
}

impl fmt::Display for AabbError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { min, max } => {
                write!(f, "box {min} .. {max} has a non-finite corner")
            }
            Self::Inverted { axis, min, max } => write!(
                f,
                "box {min} .. {max}: min exceeds max on the {} axis",
                ["x", "y", "z"][*axis]
            ),
        }
    }
}

impl std::error::Error for AabbError {}

impl Aabb {
    /// The box from `min` to `max`.
    ///
    /// # Errors
    ///
    /// [`AabbError::NonFinite`] or [`AabbError::Inverted`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{Aabb, AabbError};
    ///
    /// let b = Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?;
    /// assert_eq!((b.min(), b.max()), (Vec3::splat(-1.0), Vec3::ONE));
    /// assert!(Aabb::new(Vec3::ONE, Vec3::ONE).is_ok()); // a point is a box
    /// let far = Vec3::splat(f32::INFINITY);
    /// assert!(matches!(Aabb::new(Vec3::ZERO, far), Err(AabbError::NonFinite { .. })));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(min: Vec3, max: Vec3) -> Result<Self, AabbError> {
        if !(min.is_finite() && max.is_finite()) {
            return Err(AabbError::NonFinite { min, max });
        }
        if let Some(axis) = (0..3).find(|&a| min[a] > max[a]) {
            return Err(AabbError::Inverted { axis, min, max });
        }
        Ok(Self { min, max })
    }

    /// The box of centre `center` and half-extents `|half|`.
    ///
    /// # Errors
    ///
    /// [`AabbError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// // Negative half-extents are taken by their absolute value.
    /// let b = Aabb::from_center(Vec3::new(5.0, 0.0, 0.0), Vec3::new(-1.0, 2.0, 3.0))?;
    /// assert_eq!(b, Aabb::new(Vec3::new(4.0, -2.0, -3.0), Vec3::new(6.0, 2.0, 3.0))?);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_center(center: Vec3, half: Vec3) -> Result<Self, AabbError> {
        let half = half.abs();
        Self::new(center - half, center + half)
    }

    /// The minimum corner.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::from_center(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0))?;
    /// assert_eq!(b.min(), Vec3::new(-1.0, -2.0, -3.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn min(&self) -> Vec3 {
        self.min
    }

    /// The maximum corner.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::from_center(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0))?;
    /// assert_eq!(b.max(), Vec3::new(1.0, 2.0, 3.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn max(&self) -> Vec3 {
        self.max
    }

    /// The centre.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::new(Vec3::new(2.0, 0.0, -4.0), Vec3::new(4.0, 2.0, 0.0))?;
    /// assert_eq!(b.center(), Vec3::new(3.0, 1.0, -2.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the size on each axis.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::new(Vec3::new(2.0, 0.0, -4.0), Vec3::new(4.0, 2.0, 0.0))?;
    /// assert_eq!(b.half_extents(), Vec3::new(1.0, 1.0, 2.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn half_extents(&self) -> Vec3 {
        (self.max - self.min) * 0.5
    }

    /// The smallest box holding both.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let a = Aabb::new(Vec3::ZERO, Vec3::ONE)?;
    /// let b = Aabb::new(Vec3::new(3.0, -1.0, 0.5), Vec3::new(4.0, 0.5, 0.5))?;
    /// assert_eq!(a.union(&b), Aabb::new(Vec3::new(0.0, -1.0, 0.0), Vec3::new(4.0, 1.0, 1.0))?);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn union(&self, other: &Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Whether the boxes overlap; touching counts.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let a = Aabb::new(Vec3::ZERO, Vec3::ONE)?;
    /// let touching = Aabb::new(Vec3::new(1.0, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0))?;
    /// let apart = Aabb::new(Vec3::new(1.5, 0.0, 0.0), Vec3::new(2.0, 1.0, 1.0))?;
    /// assert!(a.intersects(&touching));
    /// assert!(!a.intersects(&apart));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn intersects(&self, other: &Self) -> bool {
        self.min.cmple(other.max).all() && other.min.cmple(self.max).all()
    }

    /// Whether `p` is inside or on the box.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::new(Vec3::ZERO, Vec3::ONE)?;
    /// assert!(b.contains_point(Vec3::splat(0.5)));
    /// assert!(b.contains_point(Vec3::ONE)); // a corner is on the box
    /// assert!(!b.contains_point(Vec3::new(0.5, 1.5, 0.5)));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn contains_point(&self, p: Vec3) -> bool {
        self.min.cmple(p).all() && p.cmple(self.max).all()
    }

    /// The squared distance from `p` to the closest point of the box (0
    /// inside).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::new(Vec3::ZERO, Vec3::ONE)?;
    /// assert_eq!(b.distance_squared_to(Vec3::new(3.0, 0.5, 0.5)), 4.0);
    /// assert_eq!(b.distance_squared_to(Vec3::new(2.0, 2.0, 0.0)), 2.0); // to the edge
    /// assert_eq!(b.distance_squared_to(Vec3::splat(0.5)), 0.0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn distance_squared_to(&self, p: Vec3) -> f32 {
        (p.clamp(self.min, self.max) - p).length_squared()
    }

    /// Where the ray `origin + d · direction` (`direction` unit length)
    /// enters the box: the smallest `d ≥ 0` on it (0 when `origin` is
    /// inside), or `None` when the ray misses it (slab test).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::Aabb;
    ///
    /// let b = Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?;
    /// assert_eq!(b.ray_entry(Vec3::new(-5.0, 0.0, 0.0), Vec3::X), Some(4.0));
    /// assert_eq!(b.ray_entry(Vec3::ZERO, Vec3::X), Some(0.0)); // from inside
    /// assert_eq!(b.ray_entry(Vec3::new(-5.0, 3.0, 0.0), Vec3::X), None); // passes above
    /// assert_eq!(b.ray_entry(Vec3::new(-5.0, 0.0, 0.0), Vec3::NEG_X), None); // points away
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn ray_entry(&self, origin: Vec3, direction: Vec3) -> Option<f32> {
        let mut near = 0.0f32;
        let mut far = f32::INFINITY;
        for a in 0..3 {
            let (o, d) = (origin[a], direction[a]);
            if d == 0.0 {
                if o < self.min[a] || o > self.max[a] {
                    return None;
                }
                continue;
            }
            let (t0, t1) = ((self.min[a] - o) / d, (self.max[a] - o) / d);
            near = near.max(t0.min(t1));
            far = far.min(t0.max(t1));
            if near > far {
                return None;
            }
        }
        Some(near)
    }

    /// The box around the 8 corners of this box transformed by the world
    /// matrix `T(Dp) · R(Dq) · S(Ds)` of `world` (OGRE's
    /// `AxisAlignedBox::transform`: centre transformed, half-extents by
    /// the absolute values of the matrix). The same arithmetic as the
    /// bounds pass, so the same bits.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{Aabb, WorldTransform};
    ///
    /// let b = Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?;
    /// let world = WorldTransform {
    ///     translation: Vec3::new(0.0, 0.0, 5.0),
    ///     rotation: Quat::from_rotation_z(std::f32::consts::FRAC_PI_2),
    ///     scale: Vec3::new(2.0, 1.0, 1.0),
    /// };
    /// // The long x side is turned onto y.
    /// let t = b.transformed(&world);
    /// assert!(t.min().abs_diff_eq(Vec3::new(-1.0, -2.0, 4.0), 1e-5));
    /// assert!(t.max().abs_diff_eq(Vec3::new(1.0, 2.0, 6.0), 1e-5));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn transformed(&self, world: &WorldTransform) -> Self {
        match Bounds::of(Some(self))
            .transformed(&WorldTransformA::from(*world))
            .get()
        {
            Some(b) => b,
            // A finite box stays a box; `Aabb`'s corners are finite.
            None => *self,
        }
    }
}

impl fmt::Display for Aabb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} .. {}", self.min, self.max)
    }
}

/// An object's axis-aligned box in its node's space (OGRE's
/// `MovableObject::getBoundingBox`). An object without one has no world
/// box and is never a query hit (docs/SEMANTICS.md §7).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
/// let mesh = world.spawn((LocalBounds(Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?),));
/// world.attach_object(node, mesh)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// let expected = Aabb::new(Vec3::new(9.0, -1.0, -1.0), Vec3::new(11.0, 1.0, 1.0))?;
/// assert_eq!(bounds.object_bounds(mesh), Some(expected));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(transparent))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalBounds(pub Aabb);

/// A possibly empty box as the bounds pass keeps it, in lane-aligned
/// vectors (the pass reads back what it just wrote; `Vec3` fields would
/// straddle lanes and stall on store forwarding, as in propagation):
/// `min > max` (the empty box) unions as nothing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Bounds {
    pub(crate) min: Vec3A,
    pub(crate) max: Vec3A,
}

impl Bounds {
    /// No box (OGRE's null box).
    pub(crate) const NULL: Self = Self {
        min: Vec3A::INFINITY,
        max: Vec3A::NEG_INFINITY,
    };

    pub(crate) fn of(b: Option<&Aabb>) -> Self {
        b.map_or(Self::NULL, |b| Self {
            min: b.min.into(),
            max: b.max.into(),
        })
    }

    #[inline(always)]
    pub(crate) fn is_null(&self) -> bool {
        self.min.x > self.max.x
    }

    pub(crate) fn get(&self) -> Option<Aabb> {
        (!self.is_null()).then_some(Aabb {
            min: self.min.into(),
            max: self.max.into(),
        })
    }

    #[inline(always)]
    pub(crate) fn union(&self, other: &Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// [`Aabb::transformed`] by a node's world transform: the centre
    /// transformed, the half-extents by the absolute values of `R · S`; the
    /// null box stays null, and so does a box that comes out not finite (a
    /// NaN or an infinity in the node's world transform): it would make
    /// every box above it NaN, since `min`/`max` pass a NaN on.
    #[inline(always)]
    pub(crate) fn transformed(&self, world: &WorldTransformA) -> Self {
        if self.is_null() {
            return Self::NULL;
        }
        let r = Mat3A::from_quat(world.rotation);
        let (x, y, z) = (
            r.x_axis * world.scale.x,
            r.y_axis * world.scale.y,
            r.z_axis * world.scale.z,
        );
        let c = (self.min + self.max) * 0.5;
        let h = (self.max - self.min) * 0.5;
        let center = world.translation + x * c.x + y * c.y + z * c.z;
        let half = x.abs() * h.x + y.abs() * h.y + z.abs() * h.z;
        let (min, max) = (center - half, center + half);
        if (min - max).is_finite() {
            Self { min, max }
        } else {
            Self::NULL
        }
    }

    /// Same bits (so `-0.0` differs from `0.0`, and the comparison is
    /// cheap and exact).
    #[inline(always)]
    pub(crate) fn same(&self, other: &Self) -> bool {
        let bits = |v: Vec3A| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        bits(self.min) == bits(other.min) && bits(self.max) == bits(other.max)
    }
}

/// A [`Bounds`] as the bounds cache keeps it: 24 bytes instead of 32, so
/// that a node's record and an object's take fewer cache lines; loaded
/// into lanes for the arithmetic. Always written whole and read whole (the
/// same two halves), so a read right after a write forwards from the store.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct PackedBounds {
    min: Vec3,
    max: Vec3,
}

impl PackedBounds {
    /// No box.
    pub(crate) const NULL: Self = Self {
        min: Vec3::INFINITY,
        max: Vec3::NEG_INFINITY,
    };

    #[inline(always)]
    pub(crate) fn load(&self) -> Bounds {
        Bounds {
            min: self.min.into(),
            max: self.max.into(),
        }
    }

    #[inline(always)]
    pub(crate) fn store(b: &Bounds) -> Self {
        Self {
            min: b.min.into(),
            max: b.max.into(),
        }
    }

    pub(crate) fn get(&self) -> Option<Aabb> {
        self.load().get()
    }
}
