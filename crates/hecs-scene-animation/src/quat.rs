//! Quaternion helpers with OGRE 1.12's exact formulas (`Quaternion::Slerp`,
//! `nlerp`, `Log`, `Exp`, `Squad`), so sampled values match OGRE's.
//!
//! # Examples
//!
//! ```
//! use glam::Quat;
//! use hecs_scene_animation::quat::{nlerp, slerp};
//!
//! let (a, b) = (Quat::IDENTITY, Quat::from_rotation_y(1.0));
//! // Half way, nlerp and slerp agree; elsewhere only slerp keeps a constant rate.
//! assert!(nlerp(0.5, a, b, true).abs_diff_eq(slerp(0.5, a, b, true), 1e-5));
//! assert!(slerp(0.25, a, b, true).abs_diff_eq(Quat::from_rotation_y(0.25), 1e-5));
//! ```

use glam::{Quat, Vec4};

/// OGRE's `msEpsilon`.
const EPSILON: f32 = 1e-3;

fn v(q: Quat) -> Vec4 {
    Vec4::from(q)
}

fn q(v: Vec4) -> Quat {
    Quat::from_vec4(v)
}

/// Normalised linear interpolation (OGRE `Quaternion::nlerp`); with
/// `shortest`, `b` is negated when `a · b < 0`.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::nlerp;
///
/// let q = Quat::from_rotation_z(1.0);
/// let half = Quat::from_rotation_z(0.5);
/// assert!(nlerp(0.5, Quat::IDENTITY, q, true).abs_diff_eq(half, 1e-5));
/// // `-q` is the same rotation: the shortest path takes it the same way.
/// assert!(nlerp(0.5, Quat::IDENTITY, -q, true).abs_diff_eq(half, 1e-5));
/// assert!(!nlerp(0.5, Quat::IDENTITY, -q, false).abs_diff_eq(half, 1e-3));
/// ```
#[must_use]
#[inline]
pub fn nlerp(t: f32, a: Quat, b: Quat, shortest: bool) -> Quat {
    let (a, mut b) = (v(a), v(b));
    if shortest && a.dot(b) < 0.0 {
        b = -b;
    }
    q((a + (b - a) * t).normalize_or(Vec4::W))
}

/// Spherical linear interpolation (OGRE `Quaternion::Slerp`): falls back to
/// normalised lerp when `|a · b| > 1 − 1e−3`; with `shortest`, `b` is negated
/// when `a · b < 0`.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::slerp;
///
/// let q = Quat::from_rotation_z(2.0);
/// // A constant rate: a quarter of the way, a quarter of the angle.
/// assert!(slerp(0.25, Quat::IDENTITY, q, true).abs_diff_eq(Quat::from_rotation_z(0.5), 1e-5));
/// assert!(slerp(0.25, Quat::IDENTITY, -q, true).abs_diff_eq(Quat::from_rotation_z(0.5), 1e-5));
/// ```
#[must_use]
#[inline]
pub fn slerp(t: f32, a: Quat, b: Quat, shortest: bool) -> Quat {
    let a = v(a);
    let mut b = v(b);
    let mut cos = a.dot(b);
    if cos < 0.0 && shortest {
        cos = -cos;
        b = -b;
    }
    if cos.abs() < 1.0 - EPSILON {
        let sin = (1.0 - cos * cos).sqrt();
        let angle = sin.atan2(cos);
        let inv_sin = 1.0 / sin;
        let c0 = ((1.0 - t) * angle).sin() * inv_sin;
        let c1 = (t * angle).sin() * inv_sin;
        q(a * c0 + b * c1)
    } else {
        q((a * (1.0 - t) + b * t).normalize_or(Vec4::W))
    }
}

/// OGRE `Quaternion::Log` (a pure quaternion, `w = 0`).
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::log;
///
/// // A turn of 1 radian about z: half the angle times the axis.
/// let l = log(Quat::from_rotation_z(1.0));
/// assert!(l.abs_diff_eq(Quat::from_xyzw(0.0, 0.0, 0.5, 0.0), 1e-5));
/// ```
#[must_use]
pub fn log(x: Quat) -> Quat {
    if x.w.abs() < 1.0 {
        let angle = x.w.acos();
        let sin = angle.sin();
        if sin.abs() >= EPSILON {
            let c = angle / sin;
            return Quat::from_xyzw(c * x.x, c * x.y, c * x.z, 0.0);
        }
    }
    Quat::from_xyzw(x.x, x.y, x.z, 0.0)
}

/// OGRE `Quaternion::Exp` of a pure quaternion.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::{exp, log};
///
/// let q = exp(Quat::from_xyzw(0.0, 0.0, 0.5, 0.0));
/// assert!(q.abs_diff_eq(Quat::from_rotation_z(1.0), 1e-5));
/// let r = Quat::from_rotation_x(0.7);
/// assert!(exp(log(r)).abs_diff_eq(r, 1e-5));
/// ```
#[must_use]
pub fn exp(x: Quat) -> Quat {
    let angle = (x.x * x.x + x.y * x.y + x.z * x.z).sqrt();
    let sin = angle.sin();
    let w = angle.cos();
    if sin.abs() >= EPSILON {
        let c = sin / angle;
        Quat::from_xyzw(c * x.x, c * x.y, c * x.z, w)
    } else {
        Quat::from_xyzw(x.x, x.y, x.z, w)
    }
}

/// OGRE `Quaternion::Squad`: `slerp(2u(1−u), slerp_shortest(u, p, q),
/// slerp(u, a, b))`, the outer and tangent slerps without the shortest-path
/// flip.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::{squad, squad_tangents};
///
/// let keys = [Quat::IDENTITY, Quat::from_rotation_y(1.0), Quat::from_rotation_x(1.0)];
/// let a = squad_tangents(&keys);
/// // The curve runs from key 0 at u = 0 to key 1 at u = 1.
/// assert!(squad(0.0, keys[0], a[0], a[1], keys[1]).abs_diff_eq(keys[0], 1e-5));
/// assert!(squad(1.0, keys[0], a[0], a[1], keys[1]).abs_diff_eq(keys[1], 1e-5));
/// ```
#[must_use]
pub fn squad(u: f32, p: Quat, a: Quat, b: Quat, qq: Quat) -> Quat {
    let s = 2.0 * u * (1.0 - u);
    let pq = slerp(u, p, qq, true);
    let ab = slerp(u, a, b, false);
    slerp(s, pq, ab, false)
}

/// The squad tangents of OGRE's `RotationalSpline::recalcTangents`:
/// `aᵢ = qᵢ · exp(−¼(log(qᵢ⁻¹ qᵢ₊₁) + log(qᵢ⁻¹ qᵢ₋₁)))`, with the end rules
/// (a missing neighbour is the point itself) and the closed rule (first ==
/// last: the neighbours wrap, skipping the duplicate).
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::squad_tangents;
///
/// // Even turns about one axis: the inner tangent is the key itself.
/// let keys = [Quat::IDENTITY, Quat::from_rotation_y(1.0), Quat::from_rotation_y(2.0)];
/// let a = squad_tangents(&keys);
/// assert_eq!(a.len(), 3);
/// assert!(a[1].abs_diff_eq(keys[1], 1e-5));
/// ```
#[must_use]
pub fn squad_tangents(points: &[Quat]) -> Vec<Quat> {
    let n = points.len();
    if n < 2 {
        return points.to_vec();
    }
    let closed = points[0] == points[n - 1];
    (0..n)
        .map(|i| {
            let p = points[i];
            let inv = p.inverse();
            let (next, prev) = if i == 0 {
                (points[1], if closed { points[n - 2] } else { p })
            } else if i == n - 1 {
                (if closed { points[1] } else { p }, points[i - 1])
            } else {
                (points[i + 1], points[i - 1])
            };
            let part1 = v(log(inv * next));
            let part2 = v(log(inv * prev));
            p * exp(q((part1 + part2) * -0.25))
        })
        .collect()
}

/// Weighted rotation `slerp(w, I, r)` or `nlerp(w, I, r)` along the shortest
/// path, as OGRE applies a key with a weight.
///
/// # Examples
///
/// ```
/// use glam::Quat;
/// use hecs_scene_animation::quat::weighted;
///
/// let r = Quat::from_rotation_z(1.0);
/// assert_eq!(weighted(r, 1.0, false), r);
/// assert!(weighted(r, 0.5, true).abs_diff_eq(Quat::from_rotation_z(0.5), 1e-5));
/// assert!(weighted(r, 0.0, false).abs_diff_eq(Quat::IDENTITY, 1e-5));
/// ```
#[must_use]
#[inline]
pub fn weighted(r: Quat, w: f32, spherical: bool) -> Quat {
    if w == 1.0 {
        r
    } else if spherical {
        slerp(w, Quat::IDENTITY, r, true)
    } else {
        nlerp(w, Quat::IDENTITY, r, true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_then_exp_round_trips() {
        let r = Quat::from_axis_angle(glam::Vec3::new(1.0, 2.0, 3.0).normalize(), 1.2);
        let back = exp(log(r));
        assert!(back.abs_diff_eq(r, 1e-6));
    }
}
