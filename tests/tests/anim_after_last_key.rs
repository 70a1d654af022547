//! Behaviour tests of the after-last-key rule (docs/SEMANTICS.md §5,
//! "After-last-key rule"): what a channel reads when the clip time lies
//! past its last key and that key comes before the clip's end.
//!
//! - `hold` reads the last key;
//! - `wrap` (OGRE 1.12's `AnimationTrack::getKeyFramesAtTime`) reads, for a
//!   linear channel, the interpolation from the last key towards the first
//!   key as if it came again at `L + t_first`, with
//!   `u = (t − t_last) / (L + t_first − t_last)` (at most 1), rotations by
//!   the track's nlerp or slerp along the shortest path; step, spline and
//!   cubic channels read the last key;
//! - a single key is constant;
//! - a clip that does not choose takes `wrap` in relative mode and `hold` in
//!   absolute mode; glTF clips choose `hold`.
//!
//! Expected values are written from those formulas here (the rotations
//! with glam's plain vector arithmetic, not the library's helpers), or are
//! OGRE 1.12's worked value quoted by the contract.

use glam::{Quat, Vec3, Vec4};
use hecs::{Entity, World};
use hecs_scene::animation::{
    AfterLastKey, AnimationPlayer, ApplyMode, Binding, Clip, ClipEnd, ClipId, ClipLibrary,
    Interpolation, LoopMode, RawChannel, RawClip, RawTrack, RotationMode, SampleScratch, StateId,
    advance_players, bind_clip, locate, sample_animations, sample_quat, sample_track, sample_vec3,
};
use hecs_scene::{InitialTransform, LocalTransform, Name, SceneGraphExt};
use hecs_scene_tests::{assert_quat_near, assert_vec3_near, deg, stored_local};
use proptest::prelude::*;
use std::path::Path;

const TOL: f32 = 1e-6;

const ALL_MODES: [Interpolation; 4] = [
    Interpolation::Step,
    Interpolation::Linear,
    Interpolation::Spline,
    Interpolation::Cubic,
];

const BOTH_RULES: [AfterLastKey; 2] = [AfterLastKey::Hold, AfterLastKey::Wrap];

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// OGRE 1.12's worked case: one relative track on `hips`, keys at 0
/// (`Δp = 0`) and 1.0 (`Δp = (2, 0, 0)`), clip length 2, linear.
fn ogre_clip() -> Clip {
    Clip::builder("step_out", 2.0)
        .translation(
            "hips",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::new(2.0, 0.0, 0.0))],
        )
        .build()
        .expect("valid clip")
}

/// A translation channel with `interpolation` over `keys`; a cubic one gets
/// the tangents `(in, out) = (−v, 2v)` for each key value `v`.
fn vec_channel(interpolation: Interpolation, keys: &[(f32, Vec3)]) -> RawChannel<Vec3> {
    if interpolation == Interpolation::Cubic {
        RawChannel::cubic(keys.iter().map(|&(t, v)| (t, -v, v, 2.0 * v)))
    } else {
        RawChannel::new(interpolation, keys.iter().copied())
    }
}

/// A rotation channel with `interpolation` over `keys`; a cubic one gets
/// non-zero tangents so that the Hermite curve is not trivial.
fn quat_channel(interpolation: Interpolation, keys: &[(f32, Quat)]) -> RawChannel<Quat> {
    if interpolation == Interpolation::Cubic {
        RawChannel::cubic(
            keys.iter()
                .map(|&(t, q)| (t, q * 0.25, q, Quat::from_xyzw(q.y, -q.x, q.w, -q.z) * 0.5)),
        )
    } else {
        RawChannel::new(interpolation, keys.iter().copied())
    }
}

/// A clip of `length` with one track on `n`: translation keys `tkeys` and
/// rotation keys `rkeys`, both with `interpolation`, rotations by `mode`;
/// the rule left to the mode unless `rule` is given.
fn clip_with(
    interpolation: Interpolation,
    mode: RotationMode,
    length: f32,
    tkeys: &[(f32, Vec3)],
    rkeys: &[(f32, Quat)],
    rule: Option<AfterLastKey>,
) -> Clip {
    Clip::new(RawClip {
        name: "c".to_owned(),
        length,
        tracks: vec![RawTrack {
            target: "n".to_owned(),
            translation: Some(vec_channel(interpolation, tkeys)),
            rotation: Some(quat_channel(interpolation, rkeys)),
            rotation_mode: mode,
            scale: None,
        }],
        markers: Vec::new(),
        after_last_key: rule,
    })
    .expect("valid clip")
}

/// The translation and rotation of `clip`'s first track at `t` under
/// `end`, with fresh cursors.
fn sample_at(clip: &Clip, t: f32, end: ClipEnd) -> (Vec3, Quat) {
    let s = sample_track(&clip.tracks()[0], t, end, &mut [0; 3]);
    (s.translation.unwrap(), s.rotation.unwrap())
}

/// `a + (b − a) u` written out per component.
fn lerp_ref(a: Vec3, b: Vec3, u: f32) -> Vec3 {
    Vec3::new(
        a.x + (b.x - a.x) * u,
        a.y + (b.y - a.y) * u,
        a.z + (b.z - a.z) * u,
    )
}

/// `b` negated when `a · b < 0` (the shortest path), as a 4-vector.
fn short_side(a: Quat, b: Quat) -> Vec4 {
    let (a, b) = (Vec4::from(a), Vec4::from(b));
    if a.dot(b) < 0.0 { -b } else { b }
}

/// nlerp along the shortest path, from the contract: `normalise(a + (b' − a) u)`.
fn nlerp_ref(a: Quat, b: Quat, u: f32) -> Quat {
    let (a4, b4) = (Vec4::from(a), short_side(a, b));
    Quat::from_vec4((a4 + (b4 - a4) * u).normalize())
}

/// slerp along the shortest path, from the textbook formula
/// `(sin((1−u)θ) a + sin(uθ) b') / sin θ`, in f64.
fn slerp_ref(a: Quat, b: Quat, u: f32) -> Quat {
    let a4 = Vec4::from(a).as_dvec4();
    let b4 = short_side(a, b).as_dvec4();
    let cos = a4.dot(b4).clamp(-1.0, 1.0);
    let theta = cos.acos();
    let u = f64::from(u);
    let q = (a4 * ((1.0 - u) * theta).sin() + b4 * (u * theta).sin()) / theta.sin();
    Quat::from_vec4(q.as_vec4())
}

/// A node named `name` at the identity (initial state identity too).
fn named_node(world: &mut World, name: &str) -> Entity {
    let e = world.spawn_node(LocalTransform::IDENTITY);
    world.insert_one(e, Name::from(name)).unwrap();
    e
}

/// A player bound to `clip` on the subtree of `root` by names, in `mode`.
fn play(
    world: &mut World,
    library: &ClipLibrary,
    clip: ClipId,
    root: Entity,
    mode: ApplyMode,
) -> (Entity, StateId) {
    let player = world.spawn(());
    let state = bind_clip(world, player, library, clip, &Binding::Names { root }, mode)
        .expect("bind the clip");
    (player, state)
}

/// Sets the state's loop mode and time, then samples every player.
fn sample_at_time(
    world: &mut World,
    library: &ClipLibrary,
    (player, state): (Entity, StateId),
    loop_mode: LoopMode,
    t: f32,
) {
    {
        let mut p = world.get::<&mut AnimationPlayer>(player).unwrap();
        let s = p.state_mut(state).unwrap();
        s.playback.loop_mode = loop_mode;
        s.playback.set_time(t);
    }
    let report = sample_animations(world, library, &mut SampleScratch::new());
    assert!(report.events.is_empty(), "{:?}", report.events);
}

/// The translation of `clip`'s single node played in `mode` at `t`
/// (looping), end to end through a player.
fn played_translation(clip: Clip, mode: ApplyMode, t: f32) -> Vec3 {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let hips = named_node(&mut world, "hips");
    let id = library.add(clip);
    let bound = play(&mut world, &library, id, hips, mode);
    sample_at_time(&mut world, &library, bound, LoopMode::Loop, t);
    stored_local(&world, hips).translation
}

// ---------------------------------------------------------------------------
// OGRE 1.12's worked value
// ---------------------------------------------------------------------------

#[test]
fn ogre_worked_value_glides_from_the_last_key_back_to_the_first_in_the_kernel() {
    let clip = ogre_clip();
    let end = clip.end(ApplyMode::Relative);
    assert_eq!(end, ClipEnd::new(2.0, AfterLastKey::Wrap));
    let channel = clip.tracks()[0].translation().unwrap();

    // u = (1.5 − 1) / (2 + 0 − 1) = 0.5: halfway back to the first key.
    assert_eq!(locate(channel.times(), 1.5, end, &mut 0), (1, 0.5));
    assert_eq!(
        sample_vec3(channel, 1.5, end, &mut 0),
        Vec3::new(1.0, 0.0, 0.0)
    );
    // At t = L (a clip that does not loop ends there): u = 1, the first key.
    assert_eq!(locate(channel.times(), 2.0, end, &mut 0), (1, 1.0));
    assert_eq!(sample_vec3(channel, 2.0, end, &mut 0), Vec3::ZERO);
    // At the last key itself nothing has started yet.
    assert_eq!(locate(channel.times(), 1.0, end, &mut 0), (1, 0.0));
    assert_eq!(
        sample_vec3(channel, 1.0, end, &mut 0),
        Vec3::new(2.0, 0.0, 0.0)
    );
    // Along the way: (2, 0, 0) · (1 − u), u = t − 1.
    for t in [1.25, 1.75, 1.9] {
        assert_vec3_near(
            sample_vec3(channel, t, end, &mut 0),
            Vec3::new(2.0 * (1.0 - (t - 1.0)), 0.0, 0.0),
            TOL,
            &format!("t = {t}"),
        );
    }
}

#[test]
fn ogre_worked_value_end_to_end_through_a_relative_player() {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let hips = named_node(&mut world, "hips");
    let id = library.add(ogre_clip());
    let bound = play(&mut world, &library, id, hips, ApplyMode::Relative);

    sample_at_time(&mut world, &library, bound, LoopMode::Loop, 1.5);
    assert_eq!(
        stored_local(&world, hips).translation,
        Vec3::new(1.0, 0.0, 0.0)
    );

    // Looping off: t = 2.0 stays at L and reads the first key's Δp = 0.
    sample_at_time(&mut world, &library, bound, LoopMode::Once, 2.0);
    assert_eq!(stored_local(&world, hips).translation, Vec3::ZERO);
    let player = world.get::<&AnimationPlayer>(bound.0).unwrap();
    let playback = &player.state(bound.1).unwrap().playback;
    assert_eq!(playback.time(), 2.0);
    assert!(playback.has_ended());
}

#[test]
fn ogre_worked_value_is_reached_by_advancing_the_player() {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let hips = named_node(&mut world, "hips");
    let id = library.add(ogre_clip());
    let bound = play(&mut world, &library, id, hips, ApplyMode::Relative);
    let mut events = Vec::new();
    let mut scratch = SampleScratch::new();
    // Three frames of 0.5 s from t = 0: 0.5, 1.0, 1.5.
    let mut seen = Vec::new();
    for _ in 0..3 {
        advance_players(&mut world, &library, 0.5, &mut events);
        sample_animations(&mut world, &library, &mut scratch);
        seen.push(stored_local(&world, hips).translation);
    }
    assert_eq!(
        seen,
        [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0)
        ]
    );
    // Not looping, a large step clamps to L: the first key.
    world
        .get::<&mut AnimationPlayer>(bound.0)
        .unwrap()
        .state_mut(bound.1)
        .unwrap()
        .playback
        .loop_mode = LoopMode::Once;
    advance_players(&mut world, &library, 10.0, &mut events);
    sample_animations(&mut world, &library, &mut scratch);
    assert_eq!(stored_local(&world, hips).translation, Vec3::ZERO);
}

#[test]
fn relative_wrap_adds_the_wrapped_delta_to_the_initial_state() {
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let hips = named_node(&mut world, "hips");
    let initial = LocalTransform::new(
        Vec3::new(0.5, -1.0, 3.0),
        Quat::from_rotation_y(0.4),
        Vec3::splat(2.0),
    );
    world.insert_one(hips, InitialTransform(initial)).unwrap();
    let id = library.add(ogre_clip());
    let bound = play(&mut world, &library, id, hips, ApplyMode::Relative);
    sample_at_time(&mut world, &library, bound, LoopMode::Loop, 1.5);
    let local = stored_local(&world, hips);
    // p = p0 + Δp, in parent space (not rotated by q0); q and s untouched.
    assert_eq!(local.translation, initial.translation + Vec3::X);
    assert_eq!(local.rotation, initial.rotation);
    assert_eq!(local.scale, initial.scale);
}

// ---------------------------------------------------------------------------
// The fraction past the last key
// ---------------------------------------------------------------------------

#[test]
fn wrap_fraction_runs_to_the_first_key_at_length_plus_its_time() {
    // First key after 0: it comes round again at L + 0.5 = 3.5, so at L the
    // channel is only three quarters of the way there.
    let a = Vec3::new(1.0, 2.0, 3.0);
    let b = Vec3::new(-3.0, 6.0, 1.0);
    let clip = clip_with(
        Interpolation::Linear,
        RotationMode::Nlerp,
        3.0,
        &[(0.5, a), (1.5, b)],
        &[(0.5, Quat::IDENTITY), (1.5, Quat::IDENTITY)],
        None,
    );
    let end = clip.end(ApplyMode::Relative);
    let times = clip.tracks()[0].translation().unwrap().times();
    for (t, u) in [
        (1.5, 0.0),
        (2.0, 0.25),
        (2.5, 0.5),
        (2.75, 0.625),
        (3.0, 0.75),
    ] {
        // u = (t − 1.5) / (3 + 0.5 − 1.5)
        assert_eq!(locate(times, t, end, &mut 0), (1, u), "t = {t}");
        assert_vec3_near(
            sample_at(&clip, t, end).0,
            lerp_ref(b, a, u),
            TOL,
            &format!("t = {t}"),
        );
    }
    // Before the first key the first key is read, under both rules: a
    // looping clip jumps from 0.75 of the way back to the first key.
    for t in [0.0, 0.25, 0.5] {
        for rule in BOTH_RULES {
            assert_eq!(
                sample_at(&clip, t, ClipEnd::new(3.0, rule)).0,
                a,
                "t = {t}, {rule:?}"
            );
        }
    }
    // Holding, the last key stays.
    for t in [1.5, 2.0, 3.0] {
        assert_eq!(sample_at(&clip, t, clip.end(ApplyMode::Absolute)).0, b);
    }
}

#[test]
fn wrap_fraction_is_at_most_one_past_the_clip_end() {
    let times = [0.25, 1.0];
    let end = ClipEnd::new(2.0, AfterLastKey::Wrap);
    // At L + first = 2.25 the first key is reached; beyond it stays there.
    assert_eq!(locate(&times, 2.25, end, &mut 0), (1, 1.0));
    assert_eq!(locate(&times, 3.0, end, &mut 0), (1, 1.0));
    assert_eq!(locate(&times, 1e9, end, &mut 0), (1, 1.0));
    // A last key at L leaves no span: any time past it reads the first key
    // under wrap, the last under hold.
    let full = [0.0, 2.0];
    assert_eq!(locate(&full, 2.0, end, &mut 0), (1, 0.0));
    assert_eq!(locate(&full, 2.5, end, &mut 0), (1, 1.0));
    assert_eq!(
        locate(&full, 2.5, ClipEnd::new(2.0, AfterLastKey::Hold), &mut 0),
        (1, 0.0)
    );
    assert_eq!(locate(&full, 2.5, ClipEnd::HOLD, &mut 0), (1, 0.0));
}

#[test]
fn hold_reads_the_last_key_for_every_time_past_it() {
    let times = [0.0, 0.5, 1.0];
    for end in [ClipEnd::HOLD, ClipEnd::new(2.0, AfterLastKey::Hold)] {
        for t in [1.0, 1.25, 1.999, 2.0, 50.0] {
            assert_eq!(locate(&times, t, end, &mut 0), (2, 0.0), "t = {t}");
        }
    }
    assert_eq!(ClipEnd::HOLD.rule(), AfterLastKey::Hold);
}

// ---------------------------------------------------------------------------
// Rotations: the shortest path, by the track's nlerp or slerp
// ---------------------------------------------------------------------------

#[test]
fn wrapped_rotations_take_the_shortest_path_by_the_tracks_nlerp_or_slerp() {
    // Last key Rz(170°), first key Rz(−20°): as quaternions their dot is
    // cos 95° < 0, so the shortest path turns on by 170° (170° → 340°), not
    // back by 190°.
    let first = Quat::from_rotation_z(deg(-20.0));
    let last = Quat::from_rotation_z(deg(170.0));
    assert!(Vec4::from(first).dot(Vec4::from(last)) < 0.0);
    let keys = [(0.0, first), (1.0, last)];
    let t_keys = [(0.0, Vec3::ZERO), (1.0, Vec3::ZERO)];
    let nlerp = clip_with(
        Interpolation::Linear,
        RotationMode::Nlerp,
        2.0,
        &t_keys,
        &keys,
        None,
    );
    let slerp = clip_with(
        Interpolation::Linear,
        RotationMode::Slerp,
        2.0,
        &t_keys,
        &keys,
        None,
    );
    let end = ClipEnd::new(2.0, AfterLastKey::Wrap);
    for u in [0.1f32, 0.25, 0.5, 0.75, 0.9] {
        let t = 1.0 + u;
        let n = sample_at(&nlerp, t, end).1;
        let s = sample_at(&slerp, t, end).1;
        assert_quat_near(n, nlerp_ref(last, first, u), 1e-5, &format!("nlerp u={u}"));
        assert_quat_near(s, slerp_ref(last, first, u), 1e-5, &format!("slerp u={u}"));
        // slerp turns at a constant rate along the short arc.
        assert_quat_near(
            s,
            Quat::from_rotation_z(deg(170.0 + 170.0 * u)),
            1e-5,
            &format!("slerp angle u={u}"),
        );
        // Over 170° the two differ visibly except at the middle.
        let apart = Vec4::from(n).dot(Vec4::from(s)).abs();
        if u == 0.5 {
            assert_quat_near(n, s, 1e-5, "nlerp and slerp meet halfway");
        } else {
            assert!(apart < 1.0 - 1e-4, "u={u}: nlerp {n:?} slerp {s:?}");
        }
        assert!((n.length() - 1.0).abs() < 1e-5 && (s.length() - 1.0).abs() < 1e-5);
    }
    // At L the first key is reached (up to sign).
    assert_quat_near(sample_at(&nlerp, 2.0, end).1, first, 1e-6, "nlerp at L");
    assert_quat_near(sample_at(&slerp, 2.0, end).1, first, 1e-6, "slerp at L");
}

#[test]
fn wrapped_rotation_channel_through_sample_quat_matches_the_track_sample() {
    let first = Quat::from_axis_angle(Vec3::new(1.0, 2.0, -1.0).normalize(), 0.8);
    let last = -Quat::from_axis_angle(Vec3::new(-1.0, 0.5, 2.0).normalize(), 2.4);
    for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
        let clip = clip_with(
            Interpolation::Linear,
            mode,
            3.0,
            &[(0.5, Vec3::ZERO), (2.0, Vec3::ONE)],
            &[(0.5, first), (2.0, last)],
            Some(AfterLastKey::Wrap),
        );
        let track = &clip.tracks()[0];
        let end = clip.end(ApplyMode::Absolute);
        for t in [2.2, 2.5, 2.9, 3.0] {
            let u = (t - 2.0) / (3.0 + 0.5 - 2.0);
            let q = sample_quat(track.rotation().unwrap(), mode, t, end, &mut 0);
            assert_eq!(Some(q), sample_track(track, t, end, &mut [0; 3]).rotation);
            let expected = match mode {
                RotationMode::Nlerp => nlerp_ref(last, first, u),
                RotationMode::Slerp => slerp_ref(last, first, u),
            };
            assert_quat_near(q, expected, 1e-5, &format!("{mode:?} t={t}"));
        }
    }
}

// ---------------------------------------------------------------------------
// Each interpolation under wrap
// ---------------------------------------------------------------------------

#[test]
fn only_linear_channels_wrap_step_spline_and_cubic_hold_the_last_key() {
    let tkeys = [
        (0.0, Vec3::new(1.0, 0.0, 0.0)),
        (0.5, Vec3::new(0.0, 3.0, 0.0)),
        (1.0, Vec3::new(0.0, 0.0, -2.0)),
    ];
    let rkeys = [
        (0.0, Quat::from_rotation_x(0.3)),
        (0.5, Quat::from_rotation_y(1.2)),
        (1.0, Quat::from_rotation_z(-0.9)),
    ];
    let (first_t, last_t) = (tkeys[0].1, tkeys[2].1);
    let (first_r, last_r) = (rkeys[0].1, rkeys[2].1);
    for interpolation in ALL_MODES {
        for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
            let clip = clip_with(interpolation, mode, 2.0, &tkeys, &rkeys, None);
            let wrap = clip.end(ApplyMode::Relative);
            let hold = clip.end(ApplyMode::Absolute);
            for t in [1.0, 1.2, 1.5, 1.99, 2.0] {
                let what = format!("{interpolation:?} {mode:?} t={t}");
                let (p, q) = sample_at(&clip, t, wrap);
                if interpolation == Interpolation::Linear {
                    let u = t - 1.0;
                    assert_vec3_near(p, lerp_ref(last_t, first_t, u), TOL, &what);
                    let expected = match mode {
                        RotationMode::Nlerp => nlerp_ref(last_r, first_r, u),
                        RotationMode::Slerp => slerp_ref(last_r, first_r, u),
                    };
                    assert_quat_near(q, expected, 1e-5, &what);
                } else {
                    assert_eq!(p, last_t, "{what}");
                    assert_eq!(q, last_r, "{what}");
                }
                // Holding, every interpolation reads the last key.
                assert_eq!(sample_at(&clip, t, hold), (last_t, last_r), "{what} hold");
            }
        }
    }
}

#[test]
fn wrap_changes_nothing_between_the_first_and_last_keys() {
    let tkeys = [
        (0.25, Vec3::new(1.0, -1.0, 0.0)),
        (0.5, Vec3::new(0.0, 3.0, 0.5)),
        (0.75, Vec3::new(2.0, 0.0, -2.0)),
        (1.0, Vec3::new(-1.0, 1.0, 1.0)),
    ];
    let rkeys = [
        (0.25, Quat::from_rotation_x(0.3)),
        (0.5, Quat::from_rotation_y(1.2)),
        (0.75, Quat::from_rotation_x(-2.0)),
        (1.0, Quat::from_rotation_z(-0.9)),
    ];
    for interpolation in ALL_MODES {
        let clip = clip_with(
            interpolation,
            RotationMode::Slerp,
            2.0,
            &tkeys,
            &rkeys,
            None,
        );
        for i in 0..=100 {
            let t = i as f32 / 100.0;
            assert_eq!(
                sample_at(&clip, t, clip.end(ApplyMode::Relative)),
                sample_at(&clip, t, clip.end(ApplyMode::Absolute)),
                "{interpolation:?} t={t}"
            );
        }
    }
}

#[test]
fn single_key_channels_are_constant_under_both_rules() {
    let v = Vec3::new(3.0, -1.0, 0.5);
    let q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 2.0).normalize(), 0.9);
    for interpolation in ALL_MODES {
        for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
            let clip = clip_with(interpolation, mode, 2.0, &[(0.5, v)], &[(0.5, q)], None);
            for rule in BOTH_RULES {
                let end = ClipEnd::new(2.0, rule);
                for t in [0.0, 0.5, 0.75, 1.5, 2.0, 9.0] {
                    assert_eq!(
                        sample_at(&clip, t, end),
                        (v, q),
                        "{interpolation:?} {mode:?} {rule:?} t={t}"
                    );
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Which rule applies
// ---------------------------------------------------------------------------

#[test]
fn a_clip_that_does_not_choose_wraps_in_relative_mode_and_holds_in_absolute_mode() {
    assert_eq!(
        AfterLastKey::default_for(ApplyMode::Relative),
        AfterLastKey::Wrap
    );
    assert_eq!(
        AfterLastKey::default_for(ApplyMode::Absolute),
        AfterLastKey::Hold
    );
    let clip = ogre_clip();
    assert_eq!(clip.after_last_key(), None);
    assert_eq!(
        clip.end(ApplyMode::Relative),
        ClipEnd::new(2.0, AfterLastKey::Wrap)
    );
    assert_eq!(
        clip.end(ApplyMode::Absolute),
        ClipEnd::new(2.0, AfterLastKey::Hold)
    );
    assert_eq!(clip.end(ApplyMode::Absolute).length(), 2.0);

    // End to end: the same clip at t = 1.5.
    assert_eq!(
        played_translation(ogre_clip(), ApplyMode::Relative, 1.5),
        Vec3::new(1.0, 0.0, 0.0)
    );
    assert_eq!(
        played_translation(ogre_clip(), ApplyMode::Absolute, 1.5),
        Vec3::new(2.0, 0.0, 0.0)
    );
}

#[test]
fn a_rule_the_clip_chooses_overrides_the_default_in_both_modes() {
    let keys = [(0.0, Vec3::ZERO), (1.0, Vec3::new(2.0, 0.0, 0.0))];
    let built = |rule| {
        Clip::builder("step_out", 2.0)
            .translation("hips", Interpolation::Linear, keys)
            .after_last_key(rule)
            .build()
            .unwrap()
    };
    let raw = |rule| {
        Clip::new(RawClip {
            name: "step_out".to_owned(),
            length: 2.0,
            tracks: vec![RawTrack {
                target: "hips".to_owned(),
                translation: Some(RawChannel::new(Interpolation::Linear, keys)),
                ..RawTrack::default()
            }],
            markers: Vec::new(),
            after_last_key: Some(rule),
        })
        .unwrap()
    };
    for make in [&built as &dyn Fn(AfterLastKey) -> Clip, &raw] {
        for rule in BOTH_RULES {
            let clip = make(rule);
            assert_eq!(clip.after_last_key(), Some(rule));
            let expected = match rule {
                AfterLastKey::Hold => Vec3::new(2.0, 0.0, 0.0),
                AfterLastKey::Wrap => Vec3::new(1.0, 0.0, 0.0),
            };
            for mode in [ApplyMode::Relative, ApplyMode::Absolute] {
                assert_eq!(clip.end(mode), ClipEnd::new(2.0, rule), "{rule:?} {mode:?}");
                assert_eq!(
                    sample_at_translation(&clip, 1.5, clip.end(mode)),
                    expected,
                    "kernel {rule:?} {mode:?}"
                );
                assert_eq!(
                    played_translation(clip.clone(), mode, 1.5),
                    expected,
                    "player {rule:?} {mode:?}"
                );
            }
        }
    }
}

/// The translation of `clip`'s first track at `t` under `end`.
fn sample_at_translation(clip: &Clip, t: f32, end: ClipEnd) -> Vec3 {
    sample_track(&clip.tracks()[0], t, end, &mut [0; 3])
        .translation
        .unwrap()
}

#[test]
fn renaming_a_clip_keeps_its_rule() {
    let clip = Clip::builder("a", 2.0)
        .translation("n", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .after_last_key(AfterLastKey::Hold)
        .build()
        .unwrap()
        .renamed("b");
    assert_eq!(clip.name(), "b");
    assert_eq!(clip.after_last_key(), Some(AfterLastKey::Hold));
}

#[test]
fn gltf_clips_hold_after_the_last_key_even_in_relative_mode() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/gltf/BoxAnimated.gltf");
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let scene = hecs_scene::gltf::import_file(
        &path,
        &mut world,
        &mut library,
        &hecs_scene::gltf::ImportOptions::default(),
    )
    .expect("import BoxAnimated.gltf");
    assert!(!scene.clips.is_empty());
    for loaded in &scene.clips {
        let clip = library.get(loaded.id).unwrap();
        assert_eq!(
            clip.after_last_key(),
            Some(AfterLastKey::Hold),
            "{}",
            loaded.name
        );
        for mode in [ApplyMode::Relative, ApplyMode::Absolute] {
            assert_eq!(clip.end(mode).rule(), AfterLastKey::Hold);
        }
    }

    // Its rotation channel (glTF node 2) ends at 2.5 s of 3.708 s.
    let loaded = &scene.clips[0];
    let clip = library.get(loaded.id).unwrap().clone();
    let k = loaded
        .target_nodes
        .iter()
        .position(|&n| n == 2)
        .expect("a track on node 2");
    let track = &clip.tracks()[k];
    let channel = track.rotation().expect("rotation keys");
    let (first, last) = (channel.values()[0], *channel.values().last().unwrap());
    let t_last = *channel.times().last().unwrap();
    assert!(t_last < clip.length(), "{t_last} < {}", clip.length());
    let t = 0.5 * (t_last + clip.length());
    // What wrap would have given: about a quarter of the way back to the
    // first key, visibly not the last key.
    let wrapped = sample_quat(
        channel,
        track.rotation_mode(),
        t,
        ClipEnd::new(clip.length(), AfterLastKey::Wrap),
        &mut 0,
    );
    assert!(Vec4::from(wrapped).dot(Vec4::from(last)).abs() < 0.999);
    assert_ne!(first, last);

    // Played in relative mode through a player: q = q0 * Δq, Δq = last key.
    let node = scene.node(2).unwrap();
    let rest = world.get::<&InitialTransform>(node).unwrap().0;
    let player = world.spawn(());
    let state = bind_clip(
        &mut world,
        player,
        &library,
        loaded.id,
        &loaded.binding(),
        ApplyMode::Relative,
    )
    .unwrap();
    sample_at_time(&mut world, &library, (player, state), LoopMode::Loop, t);
    let local = stored_local(&world, node);
    assert_quat_near(local.rotation, rest.rotation * last, 1e-6, "relative hold");
    assert_eq!(
        sample_track(track, t, clip.end(ApplyMode::Relative), &mut [0; 3]).rotation,
        Some(last)
    );
}

// ---------------------------------------------------------------------------
// Shared key times: one lookup per clip, the same bits
// ---------------------------------------------------------------------------

/// A clip of length 2 on `hips`, `knee`, `arm` whose channels all have the
/// key times `times` (first after 0, last before 2); with `extra`, one more
/// track on `tail` with other times, so that the times are not shared.
fn wave_clip(
    times: &[f32],
    interpolation: Interpolation,
    rule: Option<AfterLastKey>,
    extra: bool,
) -> Clip {
    let mut b = Clip::builder("wave", 2.0);
    for (j, name) in ["hips", "knee", "arm"].iter().enumerate() {
        let v = |k: usize| (k as f32 * 1.3 + j as f32).sin();
        let keys = |f: &dyn Fn(f32) -> Vec3| {
            times
                .iter()
                .enumerate()
                .map(|(k, &t)| (t, f(v(k))))
                .collect::<Vec<_>>()
        };
        let rotations: Vec<(f32, Quat)> = times
            .iter()
            .enumerate()
            // Keys far apart, some on opposite hemispheres.
            .map(|(k, &t)| (t, Quat::from_rotation_z(2.9 * v(k) + 0.4 * k as f32)))
            .collect();
        let mode = if j == 1 {
            RotationMode::Nlerp
        } else {
            RotationMode::Slerp
        };
        b = b
            .translation_channel(
                name,
                vec_channel(interpolation, &keys(&|v| Vec3::new(v, 1.0, -v))),
            )
            .rotation_channel(name, mode, quat_channel(interpolation, &rotations))
            .scale_channel(
                name,
                vec_channel(interpolation, &keys(&|v| Vec3::splat(1.0 + 0.1 * v))),
            );
    }
    if extra {
        b = b.translation(
            "tail",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::X)],
        );
    }
    if let Some(rule) = rule {
        b = b.after_last_key(rule);
    }
    b.build().unwrap()
}

/// `root` with children `hips`, `knee`, `arm`, `tail`, all named.
fn wave_rig(world: &mut World) -> (Entity, [Entity; 3]) {
    let root = named_node(world, "root");
    let mut nodes = [root; 4];
    for (i, name) in ["hips", "knee", "arm", "tail"].iter().enumerate() {
        let e = world.spawn_child(root, LocalTransform::IDENTITY).unwrap();
        world.insert_one(e, Name::from(*name)).unwrap();
        nodes[i] = e;
    }
    (root, [nodes[0], nodes[1], nodes[2]])
}

#[test]
fn shared_key_times_sample_the_same_bits_as_per_channel_lookup_under_wrap() {
    let times = [0.2, 0.6, 1.1, 1.4];
    let visits = [
        0.0, 0.1, 0.2, 0.5, 1.1, 1.3, 1.4, 1.45, 1.6, 1.8, 1.99, 0.3, 1.7, 1.4, 0.0, 1.9,
    ];
    for interpolation in ALL_MODES {
        for (mode, rule) in [
            (ApplyMode::Absolute, Some(AfterLastKey::Wrap)),
            (ApplyMode::Relative, None),
            (ApplyMode::Absolute, None),
        ] {
            let what = format!("{interpolation:?} {mode:?} {rule:?}");
            let shared = wave_clip(&times, interpolation, rule, false);
            let separate = wave_clip(&times, interpolation, rule, true);
            assert_eq!(shared.shared_times(), Some(&times[..]), "{what}");
            assert_eq!(separate.shared_times(), None, "{what}");

            let mut world = World::new();
            let mut library = ClipLibrary::new();
            let (root_a, nodes_a) = wave_rig(&mut world);
            let (root_b, nodes_b) = wave_rig(&mut world);
            let id_a = library.add(shared.clone());
            let id_b = library.add(separate);
            let a = play(&mut world, &library, id_a, root_a, mode);
            let b = play(&mut world, &library, id_b, root_b, mode);
            let mut scratch = SampleScratch::new();
            for &t in &visits {
                for (player, state) in [a, b] {
                    let mut p = world.get::<&mut AnimationPlayer>(player).unwrap();
                    p.state_mut(state).unwrap().playback.set_time(t);
                }
                sample_animations(&mut world, &library, &mut scratch);
                for (k, (&na, &nb)) in nodes_a.iter().zip(&nodes_b).enumerate() {
                    let (la, lb) = (stored_local(&world, na), stored_local(&world, nb));
                    let bits = |l: LocalTransform| {
                        (
                            l.translation.to_array().map(f32::to_bits),
                            l.rotation.to_array().map(f32::to_bits),
                            l.scale.to_array().map(f32::to_bits),
                        )
                    };
                    assert_eq!(bits(la), bits(lb), "{what} t={t} track {k}");
                    if mode == ApplyMode::Absolute {
                        // At weight 1 the sample is the local transform.
                        let s = sample_track(&shared.tracks()[k], t, shared.end(mode), &mut [0; 3]);
                        assert_eq!(
                            (Some(la.translation), Some(la.rotation), Some(la.scale)),
                            (s.translation, s.rotation, s.scale),
                            "{what} t={t} track {k}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn shared_key_times_give_the_same_bits_with_two_states_enabled() {
    let times = [0.2, 0.6, 1.1, 1.4];
    for interpolation in [Interpolation::Linear, Interpolation::Step] {
        let shared = wave_clip(&times, interpolation, Some(AfterLastKey::Wrap), false);
        let separate = wave_clip(&times, interpolation, Some(AfterLastKey::Wrap), true);
        let mut world = World::new();
        let mut library = ClipLibrary::new();
        let (root_a, nodes_a) = wave_rig(&mut world);
        let (root_b, nodes_b) = wave_rig(&mut world);
        let id_a = library.add(shared);
        let id_b = library.add(separate);
        // Two states of the same clip per player, at different times and
        // weights, one absolute and one relative.
        let mut bound = Vec::new();
        for (root, id) in [(root_a, id_a), (root_b, id_b)] {
            let player = world.spawn(());
            let s1 = bind_clip(
                &mut world,
                player,
                &library,
                id,
                &Binding::Names { root },
                ApplyMode::Absolute,
            )
            .unwrap();
            let s2 = bind_clip(
                &mut world,
                player,
                &library,
                id,
                &Binding::Names { root },
                ApplyMode::Relative,
            )
            .unwrap();
            bound.push((player, s1, s2));
        }
        let mut scratch = SampleScratch::new();
        for &(t1, t2) in &[(1.5, 0.3), (1.9, 1.6), (0.1, 1.45), (1.2, 1.99)] {
            for &(player, s1, s2) in &bound {
                let mut p = world.get::<&mut AnimationPlayer>(player).unwrap();
                let a = p.state_mut(s1).unwrap();
                a.playback.set_time(t1);
                a.playback.weight = 0.7;
                let b = p.state_mut(s2).unwrap();
                b.playback.set_time(t2);
                b.playback.weight = 0.4;
            }
            sample_animations(&mut world, &library, &mut scratch);
            for (&na, &nb) in nodes_a.iter().zip(&nodes_b) {
                let (la, lb) = (stored_local(&world, na), stored_local(&world, nb));
                assert_eq!(
                    (
                        la.translation.to_array().map(f32::to_bits),
                        la.rotation.to_array().map(f32::to_bits),
                        la.scale.to_array().map(f32::to_bits)
                    ),
                    (
                        lb.translation.to_array().map(f32::to_bits),
                        lb.rotation.to_array().map(f32::to_bits),
                        lb.scale.to_array().map(f32::to_bits)
                    ),
                    "{interpolation:?} t=({t1}, {t2})"
                );
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Cursors
// ---------------------------------------------------------------------------

/// Key lookup written from the contract: `t ≤ first` (or NaN) → key 0;
/// past the last key, the last key with 0 (hold, or a single key) or the
/// wrap fraction, at most 1; otherwise the last key at or before `t` and
/// the fraction towards the next.
fn reference_locate(times: &[f32], t: f32, end: ClipEnd) -> (usize, f32) {
    let n = times.len();
    let (first, last) = (times[0], times[n - 1]);
    if t.is_nan() || t <= first {
        return (0, 0.0);
    }
    if t >= last {
        if n == 1 || t == last || end.rule() == AfterLastKey::Hold {
            return (n - 1, 0.0);
        }
        return (n - 1, ((t - last) / (end.length() + first - last)).min(1.0));
    }
    let k = (0..n).rev().find(|&i| times[i] <= t).unwrap();
    (k, (t - times[k]) / (times[k + 1] - times[k]))
}

/// Strictly increasing key times: an offset, then positive gaps.
fn key_times() -> impl Strategy<Value = Vec<f32>> {
    (0.0f32..1.0, proptest::collection::vec(0.002f32..1.0, 0..20)).prop_map(|(start, gaps)| {
        let mut t = start;
        let mut out = vec![t];
        for g in gaps {
            t += g;
            out.push(t);
        }
        out
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn locate_with_any_cursor_equals_a_fresh_search_under_both_rules(
        times in key_times(),
        tail in 0.0f32..1.5,
        fractions in proptest::collection::vec(-0.2f32..1.3, 1..16),
        on_keys in proptest::collection::vec(any::<prop::sample::Index>(), 0..6),
        cursors in proptest::collection::vec(any::<u32>(), 1..6),
    ) {
        let length = *times.last().unwrap() + tail;
        let mut visits: Vec<f32> = fractions.iter().map(|f| f * length).collect();
        visits.extend(on_keys.iter().map(|i| times[i.index(times.len())]));
        visits.push(length);
        for rule in BOTH_RULES {
            let end = ClipEnd::new(length, rule);
            for &t in &visits {
                let fresh = locate(&times, t, end, &mut 0);
                prop_assert_eq!(fresh, reference_locate(&times, t, end), "{:?} t={}", rule, t);
                let (k, u) = fresh;
                prop_assert!(k < times.len());
                prop_assert!((0.0..=1.0).contains(&u), "u = {}", u);
                // Every cursor value, including ones past the end and the
                // neighbours of the answer, gives the same answer.
                let mut starts = cursors.clone();
                starts.extend([0, k as u32, k.saturating_sub(1) as u32, k as u32 + 1, u32::MAX]);
                starts.push((times.len() - 1) as u32);
                for &start in &starts {
                    let mut cursor = start;
                    prop_assert_eq!(
                        locate(&times, t, end, &mut cursor),
                        fresh,
                        "{:?} t={} cursor {}", rule, t, start
                    );
                }
            }
            // A cursor carried along the visits answers like a fresh one.
            let mut carried = cursors[0];
            for &t in &visits {
                prop_assert_eq!(locate(&times, t, end, &mut carried), locate(&times, t, end, &mut 0));
            }
        }
    }
}

/// A hand-made end before the last key (`Clip::end` never makes one):
/// `Wrap` then holds the last key instead of extrapolating past it.
#[test]
fn an_end_before_the_last_key_holds_it() {
    let channel = RawChannel::new(Interpolation::Linear, [(0.0, Vec3::ZERO), (2.0, Vec3::X)]);
    let clip = Clip::builder("long", 2.0)
        .translation_channel("n", channel)
        .build()
        .expect("valid");
    let track = &clip.tracks()[0];
    for length in [1.0, f32::NAN] {
        let end = ClipEnd::new(length, AfterLastKey::Wrap);
        assert_eq!(locate(&[0.0, 2.0], 3.0, end, &mut 0), (1, 0.0), "{length}");
        let at = sample_vec3(track.translation().expect("a channel"), 3.0, end, &mut 0);
        assert_eq!(at, Vec3::X, "{length}");
    }
}
