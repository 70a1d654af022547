//! Axis-aligned boxes (OGRE's `AxisAlignedBox`, finite boxes only) and an
//! object's local box.

use crate::{WorldTransform, WorldTransformA};
use glam::{Mat3A, Vec3, Vec3A};
use std::fmt;

/// An axis-aligned box `{min, max}` with `min ≤ max` on every axis (a point
/// is a box). Made by [`Aabb::new`], which checks that.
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
    pub fn from_center(center: Vec3, half: Vec3) -> Result<Self, AabbError> {
        let half = half.abs();
        Self::new(center - half, center + half)
    }

    /// The minimum corner.
    #[must_use]
    pub fn min(&self) -> Vec3 {
        self.min
    }

    /// The maximum corner.
    #[must_use]
    pub fn max(&self) -> Vec3 {
        self.max
    }

    /// The centre.
    #[must_use]
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// Half the size on each axis.
    #[must_use]
    pub fn half_extents(&self) -> Vec3 {
        (self.max - self.min) * 0.5
    }

    /// The smallest box holding both.
    #[must_use]
    pub fn union(&self, other: &Self) -> Self {
        Self {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// Whether the boxes overlap; touching counts.
    #[must_use]
    pub fn intersects(&self, other: &Self) -> bool {
        self.min.cmple(other.max).all() && other.min.cmple(self.max).all()
    }

    /// Whether `p` is inside or on the box.
    #[must_use]
    pub fn contains_point(&self, p: Vec3) -> bool {
        self.min.cmple(p).all() && p.cmple(self.max).all()
    }

    /// The squared distance from `p` to the closest point of the box (0
    /// inside).
    #[must_use]
    pub fn distance_squared_to(&self, p: Vec3) -> f32 {
        (p.clamp(self.min, self.max) - p).length_squared()
    }

    /// Where the ray `origin + d · direction` (`direction` unit length)
    /// enters the box: the smallest `d ≥ 0` on it (0 when `origin` is
    /// inside), or `None` when the ray misses it (slab test).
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
