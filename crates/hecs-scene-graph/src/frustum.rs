//! A view frustum made from a camera's view-projection matrix, for the
//! render-list query (docs/SEMANTICS.md §7).

use crate::Aabb;
use glam::{Mat4, Vec3A, Vec4};
use std::fmt;

/// The depth range a projection maps the near and far planes to.
///
/// # Examples
///
/// ```
/// use glam::camera::rh::{proj::opengl::perspective, view::look_at_mat4};
/// use glam::Vec3;
/// use hecs_scene_graph::{Aabb, DepthRange, Frustum};
///
/// // An OpenGL projection, near plane 0.1: a box 0.15 in front of the camera.
/// let view = look_at_mat4(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
/// let m = perspective(1.0, 1.0, 0.1, 100.0) * view;
/// let close = Aabb::from_center(Vec3::new(0.0, 0.0, 9.85), Vec3::splat(0.01))?;
/// assert!(Frustum::new(m, DepthRange::MinusOneToOne)?.intersects(&close));
/// // Read as 0 .. 1, the near plane would sit farther out and cut it.
/// assert!(!Frustum::new(m, DepthRange::ZeroToOne)?.intersects(&close));
/// assert_eq!(DepthRange::default(), DepthRange::ZeroToOne);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DepthRange {
    /// `0 .. 1` (Direct3D, Vulkan, wgpu, Metal; glam's
    /// `camera::rh::proj::directx::perspective`).
    #[default]
    ZeroToOne,
    /// `−1 .. 1` (OpenGL; glam's `camera::rh::proj::opengl::perspective`).
    MinusOneToOne,
}

/// Why a frustum was refused.
///
/// # Examples
///
/// ```
/// use glam::Mat4;
/// use hecs_scene_graph::{Frustum, FrustumError};
///
/// assert_eq!(Frustum::from_view_projection(Mat4::NAN), Err(FrustumError::NonFinite));
/// assert!(Frustum::from_view_projection(Mat4::IDENTITY).is_ok());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum FrustumError {
    /// The matrix has a NaN or infinite element.
    NonFinite,
}

impl fmt::Display for FrustumError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite => write!(f, "the view-projection matrix is not finite"),
        }
    }
}

impl std::error::Error for FrustumError {}

/// The six planes of a view frustum (left, right, bottom, top, near, far),
/// each `(a, b, c, d)` with the inside where `a·x + b·y + c·z + d ≥ 0`,
/// taken from the rows of a view-projection matrix (Gribb and Hartmann).
///
/// # Examples
///
/// ```
/// use glam::camera::rh::{proj::directx::perspective, view::look_at_mat4};
/// use glam::Vec3;
/// use hecs_scene_graph::{Aabb, Frustum};
///
/// let view = look_at_mat4(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
/// let proj = perspective(60f32.to_radians(), 1.0, 0.1, 100.0);
/// let frustum = Frustum::from_view_projection(proj * view)?;
/// assert!(frustum.intersects(&Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?));
/// assert!(!frustum.intersects(&Aabb::new(Vec3::new(0.0, 0.0, 20.0), Vec3::new(1.0, 1.0, 21.0))?));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frustum {
    planes: [Vec4; 6],
}

impl Frustum {
    /// The frustum of `view_projection` (projection × view), depth `0 .. 1`.
    ///
    /// # Errors
    ///
    /// [`FrustumError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Mat4, Vec4};
    /// use hecs_scene_graph::Frustum;
    ///
    /// // The identity keeps the clip box: the near plane is z ≥ 0, the far z ≤ 1.
    /// let frustum = Frustum::from_view_projection(Mat4::IDENTITY)?;
    /// assert_eq!(frustum.planes()[4], Vec4::new(0.0, 0.0, 1.0, 0.0));
    /// assert_eq!(frustum.planes()[5], Vec4::new(0.0, 0.0, -1.0, 1.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_view_projection(view_projection: Mat4) -> Result<Self, FrustumError> {
        Self::new(view_projection, DepthRange::ZeroToOne)
    }

    /// The frustum of `view_projection` with the given depth range.
    ///
    /// # Errors
    ///
    /// [`FrustumError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Mat4, Vec3};
    /// use hecs_scene_graph::{Aabb, DepthRange, Frustum};
    ///
    /// let b = Aabb::from_center(Vec3::new(0.0, 0.0, -0.5), Vec3::splat(0.1))?;
    /// // With depth −1 .. 1 the clip box reaches z = −1; with 0 .. 1 it stops at 0.
    /// assert!(Frustum::new(Mat4::IDENTITY, DepthRange::MinusOneToOne)?.intersects(&b));
    /// assert!(!Frustum::new(Mat4::IDENTITY, DepthRange::ZeroToOne)?.intersects(&b));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn new(view_projection: Mat4, depth: DepthRange) -> Result<Self, FrustumError> {
        if !view_projection.is_finite() {
            return Err(FrustumError::NonFinite);
        }
        let m = view_projection;
        let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
        let near = match depth {
            DepthRange::ZeroToOne => r2,
            DepthRange::MinusOneToOne => r3 + r2,
        };
        Ok(Self {
            planes: [r3 + r0, r3 - r0, r3 + r1, r3 - r1, near, r3 - r2],
        })
    }

    /// The planes: left, right, bottom, top, near, far.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Mat4, Vec4};
    /// use hecs_scene_graph::Frustum;
    ///
    /// let planes = Frustum::from_view_projection(Mat4::IDENTITY)?.planes().to_owned();
    /// assert_eq!(planes[0], Vec4::new(1.0, 0.0, 0.0, 1.0)); // left: x ≥ −1
    /// assert_eq!(planes[1], Vec4::new(-1.0, 0.0, 0.0, 1.0)); // right: x ≤ 1
    /// assert_eq!(planes[2], Vec4::new(0.0, 1.0, 0.0, 1.0)); // bottom: y ≥ −1
    /// assert_eq!(planes[3], Vec4::new(0.0, -1.0, 0.0, 1.0)); // top: y ≤ 1
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn planes(&self) -> &[Vec4; 6] {
        &self.planes
    }

    /// Whether `b` is not entirely outside any plane (conservative, as
    /// OGRE's `Frustum::isVisible(AxisAlignedBox)`: a box is out when its
    /// centre is farther behind a plane than the box reaches towards it).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Mat4, Vec3};
    /// use hecs_scene_graph::{Aabb, Frustum};
    ///
    /// let frustum = Frustum::from_view_projection(Mat4::IDENTITY)?;
    /// let partly = Aabb::new(Vec3::new(0.5, 0.0, 0.5), Vec3::new(2.0, 0.5, 0.6))?;
    /// let outside = Aabb::new(Vec3::new(2.0, 0.0, 0.5), Vec3::new(3.0, 0.5, 0.6))?;
    /// assert!(frustum.intersects(&partly));
    /// assert!(!frustum.intersects(&outside));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn intersects(&self, b: &Aabb) -> bool {
        self.meets_box(b.center().into(), b.half_extents().into()) != Meets::Not
    }

    /// How the box `center ± half` meets the frustum: outside a plane (its
    /// centre farther behind it than the box reaches towards it), or inside
    /// every plane by a margin (a millionth of the plane distance's terms,
    /// well above their rounding), so that every box within it is in too,
    /// or neither.
    #[inline]
    pub(crate) fn meets_box(&self, center: Vec3A, half: Vec3A) -> Meets {
        let mut within = true;
        for p in &self.planes {
            let n = Vec3A::from_vec4(*p);
            let (d, r) = (n.dot(center) + p.w, n.abs().dot(half));
            if d < -r {
                return Meets::Not;
            }
            let scale = n.abs().dot(center.abs()) + p.w.abs() + r;
            within &= d - r > 1e-6 * scale;
        }
        if within { Meets::Within } else { Meets::Partly }
    }
}

/// How a box meets a query's region.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Meets {
    /// Not at all: the box, and every box within it, is out.
    Not,
    /// The box is in reach, but a box within it may not be.
    Partly,
    /// Every box within the box is in reach too.
    Within,
}
