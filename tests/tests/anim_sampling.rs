//! Behaviour tests of the sampling kernels (docs/SEMANTICS.md §5, "Key lookup" and
//! "Interpolation"): `locate`, `sample_vec3`, `sample_quat`, `sample_track`
//! and the OGRE quaternion helpers.
//!
//! Every expected value is computed in the test from the contract's formulas
//! (in `f64` where that makes the reference independent of the library's
//! `f32` arithmetic), or is an outside oracle's number:
//!
//! - OGRE 1.12: `Quaternion::nlerp` / `Slerp`, and the `IM_SPLINE` camera
//!   track of OGRE's animation tutorial (a closed `SimpleSpline`);
//! - three.js r150: `Quaternion.slerpQuaternions` test values.
//!
//! Quaternions are written `x, y, z, w` and compared up to sign where the
//! contract makes no promise about the sign.

use glam::{EulerRot, Quat, Vec3, Vec4};
use hecs_scene::animation::{
    AfterLastKey, Clip, ClipEnd, Interpolation, RawChannel, RawClip, RawTrack, RotationMode,
    TrackSample, locate, quat, sample_quat, sample_track, sample_vec3,
};
use hecs_scene_tests::{assert_quat_near, assert_vec3_near, deg};
use proptest::prelude::*;

const ALL_MODES: [Interpolation; 4] = [
    Interpolation::Step,
    Interpolation::Linear,
    Interpolation::Spline,
    Interpolation::Cubic,
];

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// A clip of `length` with one translation channel on node `n`. A `Cubic`
/// channel gets the tangents `(in, out) = (−v, 2v)` for each key value `v`.
fn vec_clip(interpolation: Interpolation, length: f32, keys: &[(f32, Vec3)]) -> Clip {
    let channel = if interpolation == Interpolation::Cubic {
        RawChannel::cubic(keys.iter().map(|&(t, v)| (t, -v, v, 2.0 * v)))
    } else {
        RawChannel::new(interpolation, keys.iter().copied())
    };
    Clip::builder("c", length)
        .translation_channel("n", channel)
        .build()
        .expect("valid clip")
}

/// A clip of `length` with one rotation channel on node `n`. A `Cubic`
/// channel gets zero tangents.
fn quat_clip(
    interpolation: Interpolation,
    mode: RotationMode,
    length: f32,
    keys: &[(f32, Quat)],
) -> Clip {
    let channel = if interpolation == Interpolation::Cubic {
        let zero = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
        RawChannel::cubic(keys.iter().map(|&(t, q)| (t, zero, q, zero)))
    } else {
        RawChannel::new(interpolation, keys.iter().copied())
    };
    Clip::builder("c", length)
        .rotation_channel("n", mode, channel)
        .build()
        .expect("valid clip")
}

/// The translation of `clip`'s first track at `t`, with a fresh cursor,
/// holding the last key (the after-last-key rule has tests of its own).
fn at_t(clip: &Clip, t: f32) -> Vec3 {
    let channel = clip.tracks()[0].translation().unwrap();
    sample_vec3(channel, t, ClipEnd::HOLD, &mut 0)
}

/// The rotation of `clip`'s first track at `t`, with a fresh cursor,
/// holding the last key.
fn at_r(clip: &Clip, t: f32) -> Quat {
    let track = &clip.tracks()[0];
    let channel = track.rotation().unwrap();
    sample_quat(channel, track.rotation_mode(), t, ClipEnd::HOLD, &mut 0)
}

/// The rotation angle of a unit quaternion, in degrees, in `[0, 180]`.
fn angle_deg(q: Quat) -> f32 {
    (2.0 * q.w.abs().min(1.0).acos()).to_degrees()
}

// ---------------------------------------------------------------------------
// An independent f64 quaternion and OGRE 1.12's formulas, written from
// OgreQuaternion.cpp and OgreRotationalSpline.cpp
// ---------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
struct Q {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

/// OGRE's `Quaternion::msEpsilon`.
const OGRE_EPSILON: f64 = 1e-3;

impl Q {
    fn of(q: Quat) -> Self {
        Self {
            x: f64::from(q.x),
            y: f64::from(q.y),
            z: f64::from(q.z),
            w: f64::from(q.w),
        }
    }
    fn to_quat(self) -> Quat {
        Quat::from_xyzw(self.x as f32, self.y as f32, self.z as f32, self.w as f32)
    }
    fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y + self.z * o.z + self.w * o.w
    }
    fn add(self, o: Self) -> Self {
        Self {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
            w: self.w + o.w,
        }
    }
    fn scale(self, k: f64) -> Self {
        Self {
            x: self.x * k,
            y: self.y * k,
            z: self.z * k,
            w: self.w * k,
        }
    }
    fn normalised(self) -> Self {
        self.scale(1.0 / self.dot(self).sqrt())
    }
    /// Hamilton product `self * o`.
    fn mul(self, o: Self) -> Self {
        Self {
            x: self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            y: self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            z: self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
            w: self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
        }
    }
    /// `Quaternion::Inverse`: conjugate over the squared norm.
    fn inverse(self) -> Self {
        let n = self.dot(self);
        Self {
            x: -self.x / n,
            y: -self.y / n,
            z: -self.z / n,
            w: self.w / n,
        }
    }
    /// `Quaternion::Log`.
    fn log(self) -> Self {
        if self.w.abs() < 1.0 {
            let angle = self.w.acos();
            let sin = angle.sin();
            if sin.abs() >= OGRE_EPSILON {
                let c = angle / sin;
                return Self {
                    x: c * self.x,
                    y: c * self.y,
                    z: c * self.z,
                    w: 0.0,
                };
            }
        }
        Self { w: 0.0, ..self }
    }
    /// `Quaternion::Exp` of a pure quaternion.
    fn exp(self) -> Self {
        let angle = (self.x * self.x + self.y * self.y + self.z * self.z).sqrt();
        let sin = angle.sin();
        let c = if sin.abs() >= OGRE_EPSILON {
            sin / angle
        } else {
            1.0
        };
        Self {
            x: c * self.x,
            y: c * self.y,
            z: c * self.z,
            w: angle.cos(),
        }
    }
}

/// `Quaternion::Slerp(t, p, q, shortest)`.
fn ogre_slerp(t: f64, p: Q, q: Q, shortest: bool) -> Q {
    let mut cos = p.dot(q);
    let mut r = q;
    if cos < 0.0 && shortest {
        cos = -cos;
        r = q.scale(-1.0);
    }
    if cos.abs() < 1.0 - OGRE_EPSILON {
        let sin = (1.0 - cos * cos).sqrt();
        let angle = sin.atan2(cos);
        let c0 = ((1.0 - t) * angle).sin() / sin;
        let c1 = (t * angle).sin() / sin;
        p.scale(c0).add(r.scale(c1))
    } else {
        p.scale(1.0 - t).add(r.scale(t)).normalised()
    }
}

/// `Quaternion::nlerp(t, p, q, shortest)`.
fn ogre_nlerp(t: f64, p: Q, q: Q, shortest: bool) -> Q {
    let r = if p.dot(q) < 0.0 && shortest {
        q.scale(-1.0)
    } else {
        q
    };
    p.add(r.add(p.scale(-1.0)).scale(t)).normalised()
}

/// `Quaternion::Squad(t, p, a, b, q, shortest = true)` as
/// `RotationalSpline::interpolate` calls it.
fn ogre_squad(t: f64, p: Q, a: Q, b: Q, q: Q) -> Q {
    let slerp_t = 2.0 * t * (1.0 - t);
    let slerp_p = ogre_slerp(t, p, q, true);
    let slerp_q = ogre_slerp(t, a, b, false);
    ogre_slerp(slerp_t, slerp_p, slerp_q, false)
}

/// `RotationalSpline::recalcTangents`.
fn ogre_squad_tangents(points: &[Q], closed: bool) -> Vec<Q> {
    let n = points.len();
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
            let part1 = inv.mul(next).log();
            let part2 = inv.mul(prev).log();
            p.mul(part1.add(part2).scale(-0.25).exp())
        })
        .collect()
}

/// Key lookup written from the contract (docs/SEMANTICS.md §5), holding
/// the last key.
fn reference_locate(times: &[f32], t: f32) -> (usize, f32) {
    reference_locate_in(times, t, ClipEnd::HOLD)
}

/// Key lookup written from the contract: `t ≤ first` → key 0; past the
/// last key, the last key and 0 (hold) or the fraction towards the first
/// key at `length + first`, at most 1 (wrap; a single key is constant);
/// otherwise the last key with time ≤ `t` and the fraction.
fn reference_locate_in(times: &[f32], t: f32, end: ClipEnd) -> (usize, f32) {
    let n = times.len();
    if t <= times[0] {
        return (0, 0.0);
    }
    if t > times[n - 1] && end.rule() == AfterLastKey::Wrap && n > 1 {
        let (first, last) = (times[0], times[n - 1]);
        return (n - 1, ((t - last) / (end.length() + first - last)).min(1.0));
    }
    if t >= times[n - 1] {
        return (n - 1, 0.0);
    }
    let k = (0..n).rev().find(|&i| times[i] <= t).unwrap();
    (k, (t - times[k]) / (times[k + 1] - times[k]))
}

/// The segment and fraction of `t` in `f64`, for the f64 references.
fn reference_segment(times: &[f32], t: f32) -> (usize, f64) {
    let (k, _) = reference_locate(times, t);
    if k + 1 >= times.len() || t <= times[0] {
        return (k, 0.0);
    }
    let (t1, t2) = (f64::from(times[k]), f64::from(times[k + 1]));
    (k, (f64::from(t) - t1) / (t2 - t1))
}

/// Hermite basis `(h00, h10, h01, h11)` in `f64`, from the contract.
fn hermite(u: f64) -> [f64; 4] {
    [
        2.0 * u.powi(3) - 3.0 * u * u + 1.0,
        u.powi(3) - 2.0 * u * u + u,
        -2.0 * u.powi(3) + 3.0 * u * u,
        u.powi(3) - u * u,
    ]
}

fn v64(v: Vec3) -> [f64; 3] {
    [f64::from(v.x), f64::from(v.y), f64::from(v.z)]
}

fn vec_of(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32)
}

/// `Σ cᵢ · vᵢ` in f64.
fn combine(terms: &[(f64, [f64; 3])]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (c, v) in terms {
        for i in 0..3 {
            out[i] += c * v[i];
        }
    }
    out
}

/// OGRE `SimpleSpline` (Catmull-Rom by key index) sampled at clip time `t`
/// over keys at `times`, written from the contract.
fn reference_catmull_rom(times: &[f32], points: &[Vec3], t: f32) -> Vec3 {
    let p: Vec<[f64; 3]> = points.iter().map(|&v| v64(v)).collect();
    let n = p.len();
    let half = |a: [f64; 3], b: [f64; 3]| combine(&[(0.5, a), (-0.5, b)]);
    let closed = points[0] == points[n - 1];
    let tangent = |i: usize| -> [f64; 3] {
        if n < 2 {
            return [0.0; 3];
        }
        if closed && (i == 0 || i == n - 1) {
            half(p[1], p[n - 2])
        } else if i == 0 {
            half(p[1], p[0])
        } else if i == n - 1 {
            half(p[n - 1], p[n - 2])
        } else {
            half(p[i + 1], p[i - 1])
        }
    };
    let (k, u) = reference_segment(times, t);
    if u == 0.0 {
        return points[k];
    }
    let [h00, h10, h01, h11] = hermite(u);
    vec_of(combine(&[
        (h00, p[k]),
        (h10, tangent(k)),
        (h01, p[k + 1]),
        (h11, tangent(k + 1)),
    ]))
}

// ---------------------------------------------------------------------------
// Key lookup
// ---------------------------------------------------------------------------

#[test]
fn locate_returns_the_last_key_at_or_before_t_and_the_fraction() {
    let times = [0.5, 1.0, 3.0, 4.0];
    for (t, expected) in [
        (-1.0, (0, 0.0)),
        (0.0, (0, 0.0)),
        (0.5, (0, 0.0)),
        (0.75, (0, 0.5)),
        (1.0, (1, 0.0)),
        (1.5, (1, 0.25)),
        (2.0, (1, 0.5)),
        (3.0, (2, 0.0)),
        (3.5, (2, 0.5)),
        (4.0, (3, 0.0)),
        (9.0, (3, 0.0)),
    ] {
        for start in [0, 1, 2, 3, 7, u32::MAX] {
            let mut cursor = start;
            assert_eq!(
                locate(&times, t, ClipEnd::HOLD, &mut cursor),
                expected,
                "t = {t}, cursor {start}"
            );
        }
    }
}

#[test]
fn locate_on_a_single_key_always_returns_that_key() {
    for t in [-5.0, 0.0, 2.0, 2.5, 100.0] {
        for end in [ClipEnd::HOLD, ClipEnd::new(4.0, AfterLastKey::Wrap)] {
            assert_eq!(locate(&[2.0], t, end, &mut 0), (0, 0.0), "t = {t}, {end:?}");
        }
    }
}

#[test]
fn times_before_the_first_key_read_the_first_key_in_every_mode() {
    let keys = [
        (0.5, Vec3::new(1.0, 2.0, 3.0)),
        (1.0, Vec3::new(-4.0, 0.0, 2.0)),
        (2.0, Vec3::new(0.0, 7.0, -1.0)),
    ];
    let rots = [
        (0.5, Quat::from_rotation_x(0.4)),
        (1.0, Quat::from_rotation_y(1.1)),
        (2.0, Quat::from_rotation_z(-0.7)),
    ];
    for mode in ALL_MODES {
        let clip = vec_clip(mode, 3.0, &keys);
        let rclip = quat_clip(mode, RotationMode::Slerp, 3.0, &rots);
        for t in [0.0, 0.25, 0.5] {
            assert_eq!(at_t(&clip, t), keys[0].1, "{mode:?} at {t}");
            assert_quat_near(
                at_r(&rclip, t),
                rots[0].1,
                1e-6,
                &format!("{mode:?} at {t}"),
            );
        }
        for t in [2.0, 2.5, 3.0] {
            assert_eq!(at_t(&clip, t), keys[2].1, "{mode:?} at {t}");
            assert_quat_near(
                at_r(&rclip, t),
                rots[2].1,
                1e-6,
                &format!("{mode:?} at {t}"),
            );
        }
        // At an inner key time the value is that key's.
        assert_eq!(at_t(&clip, 1.0), keys[1].1, "{mode:?} at the middle key");
        assert_quat_near(
            at_r(&rclip, 1.0),
            rots[1].1,
            1e-6,
            &format!("{mode:?} middle"),
        );
    }
}

#[test]
fn single_key_channel_is_constant_in_every_mode() {
    let v = Vec3::new(3.0, -1.0, 0.5);
    let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 2.0).normalize(), 0.9);
    for mode in ALL_MODES {
        let clip = vec_clip(mode, 2.0, &[(1.0, v)]);
        let rclip = quat_clip(mode, RotationMode::Nlerp, 2.0, &[(1.0, q)]);
        for t in [0.0, 0.5, 1.0, 1.5, 2.0, -3.0, 9.0] {
            assert_eq!(at_t(&clip, t), v, "{mode:?} at {t}");
            assert_quat_near(at_r(&rclip, t), q, 1e-6, &format!("{mode:?} at {t}"));
        }
    }
}

// ---------------------------------------------------------------------------
// Step and linear
// ---------------------------------------------------------------------------

#[test]
fn step_holds_the_value_of_the_key_at_or_before_t() {
    let keys = [(0.0, Vec3::X), (1.0, Vec3::Y), (3.0, Vec3::Z)];
    let clip = vec_clip(Interpolation::Step, 3.0, &keys);
    for (t, expected) in [
        (0.0, Vec3::X),
        (0.999, Vec3::X),
        (1.0, Vec3::Y),
        (2.9, Vec3::Y),
        (3.0, Vec3::Z),
    ] {
        assert_eq!(at_t(&clip, t), expected, "t = {t}");
    }
    let a = Quat::from_rotation_x(0.5);
    let b = Quat::from_rotation_y(-1.0);
    let rclip = quat_clip(
        Interpolation::Step,
        RotationMode::Slerp,
        2.0,
        &[(0.0, a), (1.0, b)],
    );
    assert_quat_near(at_r(&rclip, 0.99), a, 1e-7, "step rotation before key 1");
    assert_quat_near(at_r(&rclip, 1.5), b, 1e-7, "step rotation after key 1");
}

#[test]
fn linear_translation_and_scale_lerp_between_keys() {
    let a = Vec3::new(1.0, -2.0, 4.0);
    let b = Vec3::new(5.0, 6.0, -4.0);
    let c = Vec3::new(-1.0, 0.0, 2.0);
    let keys = [(0.0, a), (2.0, b), (3.0, c)];
    let clip = vec_clip(Interpolation::Linear, 3.0, &keys);
    let scale_clip = Clip::builder("s", 3.0)
        .scale("n", Interpolation::Linear, keys)
        .build()
        .unwrap();
    for t in [0.1, 0.5, 1.0, 1.9, 2.25, 2.6, 2.99] {
        let (p, q, t1, t2) = if t < 2.0 {
            (a, b, 0.0, 2.0)
        } else {
            (b, c, 2.0, 3.0)
        };
        let u = (t - t1) / (t2 - t1);
        let expected = p * (1.0 - u) + q * u;
        assert_vec3_near(at_t(&clip, t), expected, 1e-6, &format!("translation {t}"));
        let s = sample_vec3(
            scale_clip.tracks()[0].scale().unwrap(),
            t,
            ClipEnd::HOLD,
            &mut 0,
        );
        assert_vec3_near(s, expected, 1e-6, &format!("scale {t}"));
    }
}

#[test]
fn nlerp_halfway_to_a_quarter_turn_is_exactly_an_eighth_turn() {
    // OGRE 1.12 Quaternion::nlerp(0.5, IDENTITY, 90° about Y).
    let target = Quat::from_rotation_y(deg(90.0));
    let expected = Quat::from_rotation_y(deg(45.0));
    let direct = quat::nlerp(0.5, Quat::IDENTITY, target, true);
    assert_quat_near(direct, expected, 1e-6, "quat::nlerp");
    let clip = quat_clip(
        Interpolation::Linear,
        RotationMode::Nlerp,
        1.0,
        &[(0.0, Quat::IDENTITY), (1.0, target)],
    );
    assert_quat_near(at_r(&clip, 0.5), expected, 1e-6, "sampled nlerp");
}

#[test]
fn nlerp_and_slerp_at_a_quarter_match_ogre() {
    // nlerp is not constant-speed: 21.598° at u = 0.25; slerp is: 22.5°.
    let target = Quat::from_rotation_y(deg(90.0));
    let keys = [(0.0, Quat::IDENTITY), (1.0, target)];
    let n = at_r(
        &quat_clip(Interpolation::Linear, RotationMode::Nlerp, 1.0, &keys),
        0.25,
    );
    let s = at_r(
        &quat_clip(Interpolation::Linear, RotationMode::Slerp, 1.0, &keys),
        0.25,
    );
    assert!(
        (angle_deg(n) - 21.598).abs() < 1e-3,
        "nlerp angle {}",
        angle_deg(n)
    );
    assert!(
        (angle_deg(s) - 22.5).abs() < 1e-3,
        "slerp angle {}",
        angle_deg(s)
    );
    // Both about +Y.
    assert_quat_near(n, Quat::from_rotation_y(deg(21.598)), 1e-5, "nlerp axis");
    assert_quat_near(s, Quat::from_rotation_y(deg(22.5)), 1e-6, "slerp axis");
    assert_quat_near(
        quat::slerp(0.25, Quat::IDENTITY, target, true),
        Quat::from_rotation_y(deg(22.5)),
        1e-6,
        "quat::slerp",
    );
}

#[test]
fn slerp_matches_three_js_values() {
    // three.js r150 test/unit/src/math/Quaternion.tests.js, "slerp".
    let a = Quat::from_xyzw(1.0, 0.0, 0.0, 0.0);
    let b = Quat::from_xyzw(0.0, 0.0, 1.0, 0.0);
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let expected = Quat::from_xyzw(h, 0.0, h, 0.0);
    assert_quat_near(
        quat::slerp(0.5, a, b, true),
        expected,
        1e-6,
        "quat::slerp a b",
    );
    let clip = quat_clip(
        Interpolation::Linear,
        RotationMode::Slerp,
        1.0,
        &[(0.0, a), (1.0, b)],
    );
    assert_quat_near(at_r(&clip, 0.5), expected, 1e-6, "sampled slerp a b");

    let c = Quat::from_xyzw(0.0, h, 0.0, h);
    let d = Quat::from_xyzw(0.0, -h, 0.0, h);
    assert_quat_near(
        quat::slerp(0.5, c, d, true),
        Quat::IDENTITY,
        1e-6,
        "quat::slerp c d",
    );
    let clip = quat_clip(
        Interpolation::Linear,
        RotationMode::Slerp,
        1.0,
        &[(0.0, c), (1.0, d)],
    );
    assert_quat_near(at_r(&clip, 0.5), Quat::IDENTITY, 1e-6, "sampled slerp c d");
}

#[test]
fn linear_rotations_follow_the_nlerp_and_slerp_formulas() {
    let a = Quat::from_axis_angle(Vec3::new(1.0, 0.5, -0.25).normalize(), 0.3);
    let b = Quat::from_axis_angle(Vec3::new(-0.5, 1.0, 0.75).normalize(), 2.6);
    let c = Quat::from_axis_angle(Vec3::new(0.0, -1.0, 1.0).normalize(), -1.2);
    let keys = [(0.0, a), (1.0, b), (2.5, c)];
    let times = [0.0, 1.0, 2.5];
    for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
        let clip = quat_clip(Interpolation::Linear, mode, 2.5, &keys);
        for i in 0..=40 {
            let t = 2.5 * i as f32 / 40.0;
            let (k, u) = reference_segment(&times, t);
            let p = Q::of(keys[k].1);
            let expected = if u == 0.0 {
                p
            } else {
                let q = Q::of(keys[k + 1].1);
                match mode {
                    RotationMode::Nlerp => ogre_nlerp(u, p, q, true),
                    RotationMode::Slerp => ogre_slerp(u, p, q, true),
                }
            };
            let got = at_r(&clip, t);
            assert_quat_near(got, expected.to_quat(), 2e-6, &format!("{mode:?} at {t}"));
            assert!((got.length() - 1.0).abs() < 1e-6, "{mode:?} unit at {t}");
        }
    }
}

#[test]
fn linear_rotations_take_the_shortest_path() {
    // The second key is −(90° about Y): the same rotation, other hemisphere.
    let far = -Quat::from_rotation_y(deg(90.0));
    let keys = [(0.0, Quat::IDENTITY), (1.0, far)];
    for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
        let clip = quat_clip(Interpolation::Linear, mode, 1.0, &keys);
        let mid = at_r(&clip, 0.5);
        assert_quat_near(
            mid,
            Quat::from_rotation_y(deg(45.0)),
            1e-6,
            &format!("{mode:?} midpoint"),
        );
        assert!(
            (angle_deg(mid) - 45.0).abs() < 1e-3,
            "{mode:?}: not the long way"
        );
    }
    assert_quat_near(
        quat::nlerp(0.5, Quat::IDENTITY, far, true),
        Quat::from_rotation_y(deg(45.0)),
        1e-6,
        "quat::nlerp shortest",
    );
    assert_quat_near(
        quat::slerp(0.5, Quat::IDENTITY, far, true),
        Quat::from_rotation_y(deg(45.0)),
        1e-6,
        "quat::slerp shortest",
    );
    // Without the flip the long way round is taken: 135° about −Y.
    let long = quat::slerp(0.5, Quat::IDENTITY, far, false);
    assert!((angle_deg(long) - 135.0).abs() < 1e-3, "long way {long:?}");
}

#[test]
fn slerp_of_nearly_equal_keys_falls_back_to_nlerp() {
    // |q1·q2| > 1 − 1e−3: slerp divides by sin(angle) ≈ 0 unless it falls
    // back, so equal keys are the real test.
    let q = Quat::from_axis_angle(Vec3::new(0.2, 0.9, -0.4).normalize(), 1.3);
    let clip = quat_clip(
        Interpolation::Linear,
        RotationMode::Slerp,
        1.0,
        &[(0.0, q), (1.0, q)],
    );
    for t in [0.1, 0.5, 0.9] {
        let got = at_r(&clip, t);
        assert!(got.is_finite(), "finite at {t}: {got:?}");
        assert_quat_near(got, q, 1e-6, &format!("equal keys at {t}"));
    }
    let r = q * Quat::from_rotation_x(0.04); // cos(0.02) > 0.999
    for u in [0.25f32, 0.5, 0.75] {
        let expected = ogre_nlerp(f64::from(u), Q::of(q), Q::of(r), true).to_quat();
        let got = quat::slerp(u, q, r, true);
        assert!(got.is_finite());
        assert_quat_near(got, expected, 1e-6, &format!("near keys at {u}"));
    }
}

// ---------------------------------------------------------------------------
// Spline (OGRE IM_SPLINE)
// ---------------------------------------------------------------------------

#[test]
fn closed_spline_camera_track_matches_ogre() {
    // OGRE 1.12, the camera track of the animation tutorial: length 10,
    // IM_SPLINE, keys every 2.5 s, first and last key equal (closed).
    let keys = [
        (0.0, Vec3::new(200.0, 0.0, 0.0)),
        (2.5, Vec3::new(0.0, -50.0, 100.0)),
        (5.0, Vec3::new(-500.0, 100.0, 0.0)),
        (7.5, Vec3::new(0.0, 200.0, -300.0)),
        (10.0, Vec3::new(200.0, 0.0, 0.0)),
    ];
    let clip = vec_clip(Interpolation::Spline, 10.0, &keys);
    for (t, expected) in [
        (0.5, Vec3::new(190.4, -22.8, 36.0)),
        (1.25, Vec3::new(143.75, -46.875, 75.0)),
        (3.75, Vec3::new(-293.75, 15.625, 75.0)),
        (6.25, Vec3::new(-293.75, 171.875, -175.0)),
        (8.75, Vec3::new(143.75, 109.375, -175.0)),
    ] {
        assert_vec3_near(at_t(&clip, t), expected, 1e-5, &format!("OGRE at {t}"));
    }
    for (t, v) in keys {
        assert_eq!(at_t(&clip, t), v, "passes through the key at {t}");
    }
    // The whole curve against the contract's formula.
    let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
    let points: Vec<Vec3> = keys.iter().map(|k| k.1).collect();
    for i in 0..=200 {
        let t = 10.0 * i as f32 / 200.0;
        assert_vec3_near(
            at_t(&clip, t),
            reference_catmull_rom(&times, &points, t),
            1e-5,
            &format!("closed curve at {t}"),
        );
    }
}

#[test]
fn open_spline_uses_one_sided_end_tangents() {
    let keys = [
        (0.0, Vec3::new(0.0, 0.0, 0.0)),
        (1.0, Vec3::new(4.0, 2.0, -1.0)),
        (2.0, Vec3::new(6.0, -3.0, 2.0)),
        (3.0, Vec3::new(1.0, 1.0, 5.0)),
    ];
    let clip = vec_clip(Interpolation::Spline, 3.0, &keys);
    // First segment at u = 0.5 by hand: T₀ = ½(p₁ − p₀), T₁ = ½(p₂ − p₀),
    // value = ½p₀ + ⅛T₀ + ½p₁ − ⅛T₁.
    let (p0, p1, p2) = (keys[0].1, keys[1].1, keys[2].1);
    let by_hand = 0.5 * p0 + 0.125 * (0.5 * (p1 - p0)) + 0.5 * p1 - 0.125 * (0.5 * (p2 - p0));
    assert_vec3_near(at_t(&clip, 0.5), by_hand, 1e-6, "first segment midpoint");
    let times: Vec<f32> = keys.iter().map(|k| k.0).collect();
    let points: Vec<Vec3> = keys.iter().map(|k| k.1).collect();
    for i in 0..=90 {
        let t = 3.0 * i as f32 / 90.0;
        assert_vec3_near(
            at_t(&clip, t),
            reference_catmull_rom(&times, &points, t),
            1e-5,
            &format!("open curve at {t}"),
        );
    }
}

#[test]
fn spline_ignores_key_spacing() {
    // Catmull-Rom by key index: the same points at other times give the
    // same value at the same segment fraction.
    let points = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.0, 3.0, 1.0),
        Vec3::new(-2.0, 1.0, 4.0),
        Vec3::new(5.0, -1.0, 0.0),
    ];
    let even = [0.0, 1.0, 2.0, 3.0];
    let uneven = [0.0, 0.25, 3.0, 3.5];
    let clip_even = vec_clip(
        Interpolation::Spline,
        3.0,
        &std::array::from_fn::<_, 4, _>(|i| (even[i], points[i])),
    );
    let clip_uneven = vec_clip(
        Interpolation::Spline,
        3.5,
        &std::array::from_fn::<_, 4, _>(|i| (uneven[i], points[i])),
    );
    for k in 0..3 {
        for u in [0.1f32, 0.5, 0.8] {
            let te = even[k] + u * (even[k + 1] - even[k]);
            let tu = uneven[k] + u * (uneven[k + 1] - uneven[k]);
            assert_vec3_near(
                at_t(&clip_uneven, tu),
                at_t(&clip_even, te),
                1e-5,
                &format!("segment {k} at u = {u}"),
            );
            assert_vec3_near(
                at_t(&clip_uneven, tu),
                reference_catmull_rom(&uneven, &points, tu),
                1e-5,
                &format!("reference, segment {k} at u = {u}"),
            );
        }
    }
}

#[test]
fn two_key_spline_is_a_hermite_segment_with_chord_tangents() {
    let a = Vec3::new(1.0, 2.0, 3.0);
    let b = Vec3::new(-3.0, 0.0, 7.0);
    let clip = vec_clip(Interpolation::Spline, 1.0, &[(0.0, a), (1.0, b)]);
    // T₀ = T₁ = ½(b − a): h00 a + h01 b + (h10 + h11) ½(b − a).
    for u in [0.2f64, 0.5, 0.9] {
        let [h00, h10, h01, h11] = hermite(u);
        let expected = combine(&[
            (h00, v64(a)),
            (h01, v64(b)),
            ((h10 + h11) * 0.5, v64(b - a)),
        ]);
        assert_vec3_near(
            at_t(&clip, u as f32),
            vec_of(expected),
            1e-6,
            &format!("u = {u}"),
        );
    }
}

#[test]
fn spline_rotations_are_ogre_squad() {
    let open = [
        Quat::from_axis_angle(Vec3::Y, 0.0),
        Quat::from_axis_angle(Vec3::new(1.0, 1.0, 0.0).normalize(), 0.9),
        Quat::from_axis_angle(Vec3::new(0.0, 1.0, 1.0).normalize(), 2.0),
        Quat::from_axis_angle(Vec3::new(-1.0, 0.0, 0.5).normalize(), 1.4),
        Quat::from_axis_angle(Vec3::Z, -0.8),
    ];
    let first = Quat::from_axis_angle(Vec3::new(0.3, 1.0, 0.0).normalize(), 0.5);
    let closed = [
        first,
        Quat::from_rotation_x(1.2),
        Quat::from_rotation_y(-1.5) * Quat::from_rotation_z(0.4),
        Quat::from_rotation_z(2.2),
        first,
    ];
    // Neighbours in opposite hemispheres (q and −q are the same rotation);
    // the tangents get no hemisphere correction.
    let hemispheres = [
        Quat::from_rotation_y(0.2),
        -Quat::from_rotation_y(1.0),
        Quat::from_rotation_x(0.7) * Quat::from_rotation_y(1.3),
        -Quat::from_rotation_z(0.6),
    ];
    let cases: [(&str, &[Quat], &[f32]); 3] = [
        ("open", &open, &[0.0, 1.0, 2.5, 3.0, 5.0]),
        ("closed", &closed, &[0.0, 0.5, 1.0, 2.0, 4.0]),
        ("hemispheres", &hemispheres, &[0.0, 1.0, 2.0, 3.0]),
    ];
    for (name, points, times) in cases {
        let length = *times.last().unwrap();
        let keys: Vec<(f32, Quat)> = times.iter().copied().zip(points.iter().copied()).collect();
        let is_closed = points[0] == points[points.len() - 1];
        assert_eq!(is_closed, name == "closed");
        let q: Vec<Q> = points.iter().map(|&p| Q::of(p).normalised()).collect();
        let a = ogre_squad_tangents(&q, is_closed);
        for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
            let clip = quat_clip(Interpolation::Spline, mode, length, &keys);
            for i in 0..=100 {
                let t = length * i as f32 / 100.0;
                let (k, u) = reference_segment(times, t);
                let expected = if u == 0.0 {
                    q[k]
                } else {
                    ogre_squad(u, q[k], a[k], a[k + 1], q[k + 1])
                };
                let got = at_r(&clip, t);
                // Squad of unit quaternions is unit; its sign is the formula's.
                let e = Vec4::from(expected.to_quat());
                assert!(
                    (Vec4::from(got) - e).abs().max_element() < 2e-5,
                    "{name} {mode:?} at {t}: got {got:?}, expected {e:?}"
                );
            }
        }
    }
}

#[test]
fn spline_rotation_ignores_the_rotation_mode() {
    let keys = [
        (0.0, Quat::IDENTITY),
        (1.0, Quat::from_rotation_x(1.0)),
        (2.0, Quat::from_rotation_y(2.0)),
    ];
    let nlerp = quat_clip(Interpolation::Spline, RotationMode::Nlerp, 2.0, &keys);
    let slerp = quat_clip(Interpolation::Spline, RotationMode::Slerp, 2.0, &keys);
    for i in 0..=20 {
        let t = i as f32 / 10.0;
        assert_eq!(at_r(&nlerp, t), at_r(&slerp, t), "t = {t}");
    }
}

// ---------------------------------------------------------------------------
// Cubic (glTF CUBICSPLINE)
// ---------------------------------------------------------------------------

#[test]
fn cubic_translation_is_hermite_with_tangents_scaled_by_key_spacing() {
    // glTF 2.0 Appendix C: p(u) = h00 v_k + h10 (t_{k+1} − t_k) b_k
    //                            + h01 v_{k+1} + h11 (t_{k+1} − t_k) a_{k+1}.
    let keys = [
        (
            0.0,
            Vec3::new(1.0, 0.0, -1.0),
            Vec3::ZERO,
            Vec3::new(2.0, 1.0, 0.0),
        ),
        (
            0.5,
            Vec3::new(0.5, -1.0, 3.0),
            Vec3::new(4.0, 0.0, 1.0),
            Vec3::new(-1.0, 2.0, 2.0),
        ),
        (
            2.0,
            Vec3::new(-2.0, 1.0, 0.0),
            Vec3::new(0.0, 5.0, -3.0),
            Vec3::ONE,
        ),
    ];
    let clip = Clip::builder("c", 2.0)
        .translation_channel("n", RawChannel::cubic(keys))
        .build()
        .unwrap();
    let times = [0.0, 0.5, 2.0];
    for i in 0..=80 {
        let t = 2.0 * i as f32 / 80.0;
        let (k, u) = reference_segment(&times, t);
        let expected = if u == 0.0 {
            keys[k].2
        } else {
            let dt = f64::from(times[k + 1] - times[k]);
            let [h00, h10, h01, h11] = hermite(u);
            vec_of(combine(&[
                (h00, v64(keys[k].2)),
                (h10 * dt, v64(keys[k].3)),
                (h01, v64(keys[k + 1].2)),
                (h11 * dt, v64(keys[k + 1].1)),
            ]))
        };
        assert_vec3_near(at_t(&clip, t), expected, 1e-5, &format!("t = {t}"));
    }
}

#[test]
fn cubic_rotations_are_hermite_then_normalised() {
    let q = |axis: Vec3, angle: f32| Quat::from_axis_angle(axis.normalize(), angle);
    let t4 = |x: f32, y: f32, z: f32, w: f32| Quat::from_xyzw(x, y, z, w);
    let keys = [
        (
            0.0,
            t4(0.0, 0.0, 0.0, 0.0),
            q(Vec3::Y, 0.2),
            t4(0.5, 0.1, 0.0, -0.2),
        ),
        (
            1.5,
            t4(-0.3, 0.2, 0.4, 0.0),
            q(Vec3::new(1.0, 1.0, 0.0), 1.4),
            t4(0.0, 0.6, -0.2, 0.1),
        ),
        (
            2.0,
            t4(0.2, 0.0, 0.3, 0.3),
            q(Vec3::new(0.0, -1.0, 2.0), 2.4),
            t4(0.0, 0.0, 0.0, 0.0),
        ),
    ];
    let clip = Clip::builder("c", 2.0)
        .rotation_channel("n", RotationMode::Slerp, RawChannel::cubic(keys))
        .build()
        .unwrap();
    let times = [0.0, 1.5, 2.0];
    for i in 0..=80 {
        let t = 2.0 * i as f32 / 80.0;
        let (k, u) = reference_segment(&times, t);
        let expected = if u == 0.0 {
            Q::of(keys[k].2)
        } else {
            let dt = f64::from(times[k + 1] - times[k]);
            let [h00, h10, h01, h11] = hermite(u);
            Q::of(keys[k].2)
                .scale(h00)
                .add(Q::of(keys[k].3).scale(h10 * dt))
                .add(Q::of(keys[k + 1].2).scale(h01))
                .add(Q::of(keys[k + 1].1).scale(h11 * dt))
                .normalised()
        };
        let got = at_r(&clip, t);
        assert!(
            (got.length() - 1.0).abs() < 1e-6,
            "normalised at {t}: |q| = {}",
            got.length()
        );
        let e = Vec4::from(expected.to_quat());
        assert!(
            (Vec4::from(got) - e).abs().max_element() < 1e-5,
            "t = {t}: got {got:?}, expected {e:?}"
        );
    }
}

// ---------------------------------------------------------------------------
// sample_track
// ---------------------------------------------------------------------------

#[test]
fn sample_track_samples_exactly_the_channels_the_track_has() {
    let clip = Clip::builder("c", 2.0)
        .translation(
            "a",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (2.0, Vec3::new(2.0, 4.0, 6.0))],
        )
        .scale(
            "b",
            Interpolation::Step,
            [(0.0, Vec3::ONE), (1.0, Vec3::splat(3.0))],
        )
        .rotation(
            "b",
            Interpolation::Linear,
            RotationMode::Slerp,
            [
                (0.0, Quat::IDENTITY),
                (2.0, Quat::from_rotation_z(deg(90.0))),
            ],
        )
        .build()
        .unwrap();
    let a = sample_track(&clip.tracks()[0], 1.0, ClipEnd::HOLD, &mut [0; 3]);
    assert_eq!(
        a,
        TrackSample {
            translation: Some(Vec3::new(1.0, 2.0, 3.0)),
            rotation: None,
            scale: None,
        }
    );
    let b = sample_track(&clip.tracks()[1], 1.0, ClipEnd::HOLD, &mut [0; 3]);
    assert_eq!(b.translation, None);
    assert_eq!(b.scale, Some(Vec3::splat(3.0)));
    assert_quat_near(
        b.rotation.unwrap(),
        Quat::from_rotation_z(deg(45.0)),
        1e-6,
        "b rotation",
    );
}

// ---------------------------------------------------------------------------
// Cursors: carried across calls they change nothing but speed
// ---------------------------------------------------------------------------

#[derive(Clone, Debug)]
enum Move {
    /// Small step forward.
    Forward(f32),
    /// Small step backward.
    Backward(f32),
    /// Jump to this fraction of the length (outside `[0, 1]` too).
    Jump(f32),
    /// Advance by this much and wrap into `[0, L)`, as a looping clip does.
    Wrap(f32),
    /// Land exactly on a key time (index modulo the key count).
    OnKey(usize),
    /// Stay.
    Stay,
}

fn moves() -> impl Strategy<Value = Vec<Move>> {
    proptest::collection::vec(
        prop_oneof![
            3 => (0.0f32..0.4).prop_map(Move::Forward),
            2 => (0.0f32..0.4).prop_map(Move::Backward),
            1 => (-0.3f32..1.3).prop_map(Move::Jump),
            1 => (0.0f32..60.0).prop_map(Move::Wrap),
            1 => (0usize..64).prop_map(Move::OnKey),
            1 => Just(Move::Stay),
        ],
        1..80,
    )
}

/// Strictly increasing key times from an offset and positive gaps.
fn key_times() -> impl Strategy<Value = Vec<f32>> {
    (0.0f32..1.0, proptest::collection::vec(0.002f32..1.0, 0..24)).prop_map(|(start, gaps)| {
        let mut t = start;
        let mut out = vec![t];
        for g in gaps {
            t += g;
            out.push(t);
        }
        out
    })
}

/// The clip times a sequence of moves visits.
fn visit(moves: &[Move], length: f32, keys: &[f32]) -> Vec<f32> {
    let mut t = 0.0f32;
    moves
        .iter()
        .map(|m| {
            t = match *m {
                Move::Forward(d) => t + d,
                Move::Backward(d) => t - d,
                Move::Jump(f) => f * length,
                Move::Wrap(d) if length > 0.0 => (t + d).rem_euclid(length),
                Move::Wrap(_) => 0.0,
                Move::OnKey(i) => keys[i % keys.len()],
                Move::Stay => t,
            };
            t
        })
        .collect()
}

fn interpolation() -> impl Strategy<Value = Interpolation> {
    prop_oneof![
        Just(Interpolation::Step),
        Just(Interpolation::Linear),
        Just(Interpolation::Spline),
        Just(Interpolation::Cubic),
    ]
}

fn vec3() -> impl Strategy<Value = Vec3> {
    (-10.0f32..10.0, -10.0f32..10.0, -10.0f32..10.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn rotation() -> impl Strategy<Value = Quat> {
    (-3.1f32..3.1, -1.5f32..1.5, -3.1f32..3.1)
        .prop_map(|(a, b, c)| Quat::from_euler(EulerRot::YXZ, a, b, c))
}

fn vec_channel(times: Vec<f32>, mode: Interpolation, values: Vec<Vec3>) -> RawChannel<Vec3> {
    let n = times.len();
    let values: Vec<Vec3> = values.into_iter().cycle().take(n).collect();
    let tangents = if mode == Interpolation::Cubic {
        values.iter().map(|&v| (v * 0.5, -v)).collect()
    } else {
        Vec::new()
    };
    RawChannel {
        interpolation: mode,
        times,
        values,
        tangents,
    }
}

fn track_clip() -> impl Strategy<Value = Clip> {
    (
        (
            key_times(),
            interpolation(),
            proptest::collection::vec(vec3(), 1..8),
        ),
        (
            key_times(),
            interpolation(),
            proptest::collection::vec(rotation(), 1..8),
            any::<bool>(),
        ),
        (
            key_times(),
            interpolation(),
            proptest::collection::vec(vec3(), 1..8),
        ),
    )
        .prop_map(|((tt, tm, tv), (rt, rm, rv, slerp), (st, sm, sv))| {
            let length = [&tt, &rt, &st]
                .iter()
                .map(|t| *t.last().unwrap())
                .fold(0.0, f32::max);
            let n = rt.len();
            let values: Vec<Quat> = rv.into_iter().cycle().take(n).collect();
            let tangents = if rm == Interpolation::Cubic {
                values
                    .iter()
                    .map(|&q| (q * 0.25, Quat::from_xyzw(q.y, -q.x, q.w, -q.z)))
                    .collect()
            } else {
                Vec::new()
            };
            let raw = RawClip {
                name: "random".to_owned(),
                length,
                tracks: vec![RawTrack {
                    target: "n".to_owned(),
                    translation: Some(vec_channel(tt, tm, tv)),
                    rotation: Some(RawChannel {
                        interpolation: rm,
                        times: rt,
                        values,
                        tangents,
                    }),
                    rotation_mode: if slerp {
                        RotationMode::Slerp
                    } else {
                        RotationMode::Nlerp
                    },
                    scale: Some(vec_channel(st, sm, sv)),
                }],
                markers: Vec::new(),
                after_last_key: None,
            };
            Clip::new(raw).expect("generated clip is valid")
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn locate_with_a_carried_cursor_equals_a_fresh_search(
        times in key_times(),
        moves in moves(),
        start in any::<u32>(),
        tail in 0.0f32..1.0,
        wrap in any::<bool>(),
    ) {
        // The clip may end after the last key, where wrap and hold differ.
        let length = *times.last().unwrap() + tail;
        let rule = if wrap { AfterLastKey::Wrap } else { AfterLastKey::Hold };
        let end = ClipEnd::new(length, rule);
        let mut carried = start;
        for t in visit(&moves, length, &times) {
            let fresh = locate(&times, t, end, &mut 0);
            prop_assert_eq!(fresh, reference_locate_in(&times, t, end), "fresh search at {}", t);
            let got = locate(&times, t, end, &mut carried);
            prop_assert_eq!(got, fresh, "carried cursor at {}", t);
        }
    }

    #[test]
    fn sample_track_with_carried_cursors_equals_fresh_cursors(
        clip in track_clip(),
        moves in moves(),
        start in any::<[u32; 3]>(),
    ) {
        let track = &clip.tracks()[0];
        let keys = track.translation().unwrap().times().to_vec();
        let mut cursors = start;
        for t in visit(&moves, clip.length(), &keys) {
            let end = clip.end(hecs_scene::animation::ApplyMode::Relative);
            let carried = sample_track(track, t, end, &mut cursors);
            let fresh = sample_track(track, t, end, &mut [0; 3]);
            prop_assert_eq!(carried, fresh, "at {}", t);
            // Unit up to f32 noise. Squad's outer slerp never flips to the
            // shortest path, so with nearly antipodal inputs OGRE's formula
            // cancels (coefficients ~1/sin ≈ 24 on p + q ≈ 0) and |q| − 1
            // reaches ~1e−4 in f32; the other modes normalise or stay on
            // the short arc. A missing normalisation is off by far more.
            let r = fresh.rotation.unwrap();
            let spline = track.rotation().unwrap().interpolation() == Interpolation::Spline;
            let tol = if spline { 1e-3 } else { 1e-5 };
            prop_assert!((r.length() - 1.0).abs() < tol, "unit rotation at {}: {:?}", t, r);
        }
    }
}
