//! Behaviour tests of `Playback` (docs/SEMANTICS.md §5, "Playback state"): time,
//! loop modes, speed, `has_ended`, and the markers `advance` reports.
//!
//! First what a new state holds and the edges of its inputs, then
//! `set_time` / `advance` in each loop mode, then the markers: every marker
//! crossed, in order, in both directions, across any number of wraps, the
//! start not re-reported, and the cap with the rest counted exactly.
//! Times in these tests are binary fractions, so exact comparisons hold.

use glam::Vec3;
use hecs::World;
use hecs_scene::animation::{
    Advance, AnimationEvent, AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation,
    LoopMode, MAX_MARKER_HITS, Marker, MarkerHit, Playback, advance_players, bind_clip,
};
use hecs_scene::{LocalTransform, Name, SceneGraphExt};

/// Markers named and timed as given, sorted by time as a built clip has
/// them (through the builder, so the test uses what a clip really holds).
fn markers(length: f32, list: &[(&str, f32)]) -> Vec<Marker> {
    let mut b =
        Clip::builder("m", length).translation("n", Interpolation::Step, [(0.0, Vec3::ZERO)]);
    for &(name, t) in list {
        b = b.marker(name, t);
    }
    b.build().expect("valid markers").markers().to_vec()
}

/// A playback of `length` in `mode` at `speed`, set to `time`.
fn playback(length: f32, mode: LoopMode, speed: f32, time: f32) -> Playback {
    let mut p = Playback::new(length);
    p.loop_mode = mode;
    p.speed = speed;
    p.set_time(time);
    p
}

/// The names of the markers an advance reported, in order.
fn names(a: &Advance) -> Vec<&str> {
    a.markers.iter().map(|h| h.name.as_str()).collect()
}

// ---------------------------------------------------------------------------
// A new state and its inputs
// ---------------------------------------------------------------------------

#[test]
fn new_playback_is_at_zero_looping_with_unit_weight_and_speed() {
    let p = Playback::new(2.5);
    assert_eq!(p.time(), 0.0);
    assert_eq!(p.length(), 2.5);
    assert_eq!(p.loop_mode, LoopMode::Loop);
    assert!(p.is_looping());
    assert_eq!(p.weight, 1.0);
    assert_eq!(p.speed, 1.0);
    assert!(!p.has_ended());
}

#[test]
fn negative_or_non_finite_length_is_taken_as_zero() {
    for length in [-1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut p = Playback::new(length);
        assert_eq!(p.length(), 0.0, "length {length}");
        p.set_time(3.0);
        let _ = p.advance(1.0, &[]);
        assert_eq!(p.time(), 0.0, "length {length}");
    }
}

#[test]
fn set_time_ignores_nan() {
    for mode in [LoopMode::Loop, LoopMode::Once, LoopMode::PingPong] {
        let mut p = playback(2.0, mode, 1.0, 0.75);
        p.set_time(f32::NAN);
        assert_eq!(p.time(), 0.75, "{mode:?}");
    }
}

// ---------------------------------------------------------------------------
// set_time, advance, has_ended
// ---------------------------------------------------------------------------

#[test]
fn looping_set_time_takes_x_mod_length_plus_length_when_negative() {
    let mut p = Playback::new(2.0);
    for (x, expected) in [
        (0.0, 0.0),
        (0.5, 0.5),
        (1.75, 1.75),
        (2.0, 0.0),
        (4.0, 0.0),
        (5.0, 1.0),
        (7.25, 1.25),
        (-0.5, 1.5),
        (-2.0, 0.0),
        (-5.0, 1.0),
        (-7.25, 0.75),
    ] {
        p.set_time(x);
        assert_eq!(p.time(), expected, "set_time({x})");
    }
    // Non-binary length: against x − L·⌊x / L⌋ in f64.
    let length = 0.7f32;
    let mut p = Playback::new(length);
    for x in [0.3f32, 1.1, 2.9, 15.05, -0.2, -1.3, -9.9] {
        p.set_time(x);
        let l = f64::from(length);
        let x64 = f64::from(x);
        let expected = x64 - l * (x64 / l).floor();
        assert!(
            (f64::from(p.time()) - expected).abs() < 1e-5,
            "set_time({x}) = {}, expected {expected}",
            p.time()
        );
    }
}

#[test]
fn looping_time_stays_below_the_length_when_rounding_lands_on_it() {
    // −1e−9 + 2 rounds to 2 in f32; a looping time is in [0, L).
    let mut p = Playback::new(2.0);
    p.set_time(-1e-9);
    assert!(
        (0.0..2.0).contains(&p.time()),
        "time {} is not in [0, 2)",
        p.time()
    );
    let mut p = playback(2.0, LoopMode::Loop, -1.0, 0.0);
    let _ = p.advance(1e-9, &[]);
    assert!((0.0..2.0).contains(&p.time()), "time {}", p.time());
}

#[test]
fn once_set_time_clamps_to_the_clip() {
    let mut p = playback(2.0, LoopMode::Once, 1.0, 0.0);
    for (x, expected, ended) in [
        (1.25, 1.25, false),
        (3.0, 2.0, true),
        (2.0, 2.0, true),
        (-1.0, 0.0, false),
        (1.999, 1.999, false),
    ] {
        p.set_time(x);
        assert_eq!(p.time(), expected, "set_time({x})");
        assert_eq!(p.has_ended(), ended, "has_ended after set_time({x})");
        assert!(!p.is_looping());
    }
}

#[test]
fn has_ended_only_for_a_once_clip_at_its_end() {
    let p = playback(2.0, LoopMode::Loop, 1.0, 2.0);
    assert!(!p.has_ended(), "loop");
    let p = playback(2.0, LoopMode::PingPong, 1.0, 2.0);
    assert_eq!(p.time(), 2.0);
    assert!(!p.has_ended(), "ping-pong at L");
    let p = playback(2.0, LoopMode::Once, 1.0, 2.0);
    assert!(p.has_ended(), "once at L");
}

#[test]
fn advance_sets_time_to_t_plus_speed_times_dt() {
    let mut p = Playback::new(4.0);
    let _ = p.advance(0.5, &[]);
    assert_eq!(p.time(), 0.5);
    p.speed = 2.0;
    let _ = p.advance(0.5, &[]);
    assert_eq!(p.time(), 1.5);
    p.speed = 0.5;
    let _ = p.advance(1.0, &[]);
    assert_eq!(p.time(), 2.0);
    p.speed = 3.0;
    let _ = p.advance(1.0, &[]);
    assert_eq!(p.time(), 1.0, "5 mod 4");
    p.speed = 0.0;
    let _ = p.advance(1.0, &[]);
    assert_eq!(p.time(), 1.0, "speed 0 holds");
}

#[test]
fn negative_speed_plays_backwards_and_wraps() {
    let mut p = playback(4.0, LoopMode::Loop, -1.0, 2.0);
    let _ = p.advance(0.5, &[]);
    assert_eq!(p.time(), 1.5);
    let _ = p.advance(2.0, &[]);
    assert_eq!(p.time(), 3.5, "−0.5 wraps to 3.5");
    // Equivalently, positive speed and negative dt.
    let mut q = playback(4.0, LoopMode::Loop, 1.0, 2.0);
    let _ = q.advance(-2.5, &[]);
    assert_eq!(q.time(), 3.5);

    let mut once = playback(4.0, LoopMode::Once, -2.0, 1.0);
    let _ = once.advance(1.0, &[]);
    assert_eq!(once.time(), 0.0, "once clamps at the start");
    assert!(!once.has_ended(), "the start is not the end");
}

#[test]
fn once_reports_ended_in_the_step_that_reaches_the_end_only() {
    let mut p = playback(2.0, LoopMode::Once, 1.0, 0.0);
    let a = p.advance(1.5, &[]);
    assert!(!a.ended);
    let a = p.advance(1.5, &[]);
    assert!(a.ended, "reached the end");
    assert_eq!(p.time(), 2.0);
    assert!(p.has_ended());
    let a = p.advance(1.0, &[]);
    assert!(!a.ended, "already at the end");
    assert_eq!(p.time(), 2.0);
    // Going back and forward again ends again.
    p.speed = -1.0;
    let a = p.advance(0.5, &[]);
    assert!(!a.ended && !p.has_ended());
    p.speed = 1.0;
    assert!(p.advance(1.0, &[]).ended);
    // A loop never ends.
    let mut l = playback(2.0, LoopMode::Loop, 1.0, 0.0);
    for _ in 0..5 {
        assert!(!l.advance(0.75, &[]).ended);
    }
}

#[test]
fn zero_length_clip_stays_at_zero_without_nan() {
    let m = markers(0.0, &[("only", 0.0)]);
    for mode in [LoopMode::Loop, LoopMode::Once, LoopMode::PingPong] {
        for speed in [1.0, -1.0, 3.0] {
            let mut p = playback(0.0, mode, speed, 0.0);
            for (x, dt) in [(5.0, 1.0), (-3.0, 0.25), (0.0, 100.0)] {
                p.set_time(x);
                assert_eq!(p.time(), 0.0, "{mode:?} set_time({x})");
                let a = p.advance(dt, &m);
                assert_eq!(p.time(), 0.0, "{mode:?} speed {speed} advance({dt})");
                assert!(!p.time().is_nan());
                assert!(a.markers.is_empty(), "{mode:?}: {a:?}");
                assert_eq!(a.markers_dropped, 0);
            }
            // t ≥ L holds at 0 = L: a once clip of zero length has ended.
            assert_eq!(p.has_ended(), mode == LoopMode::Once, "{mode:?}");
        }
    }
}

#[test]
fn ping_pong_runs_forward_then_back_with_period_twice_the_length() {
    let mut p = playback(2.0, LoopMode::PingPong, 1.0, 0.0);
    let expected = [0.5, 1.0, 1.5, 2.0, 1.5, 1.0, 0.5, 0.0, 0.5, 1.0];
    for (i, &e) in expected.iter().enumerate() {
        let a = p.advance(0.5, &[]);
        assert_eq!(p.time(), e, "step {}", i + 1);
        assert!(!a.ended && !p.has_ended());
    }
    for (x, e) in [
        (3.0, 1.0),
        (5.0, 1.0),
        (4.0, 0.0),
        (-1.0, 1.0),
        (-0.5, 0.5),
        (2.0, 2.0),
    ] {
        p.set_time(x);
        assert_eq!(p.time(), e, "set_time({x})");
    }
    // A large step lands where the period says: 0 + 9.5 ≡ 1.5 (rising).
    let mut p = playback(2.0, LoopMode::PingPong, 1.0, 0.0);
    let _ = p.advance(9.5, &[]);
    assert_eq!(p.time(), 1.5);
    let _ = p.advance(0.25, &[]);
    assert_eq!(p.time(), 1.75, "still rising");
}

// ---------------------------------------------------------------------------
// Markers
// ---------------------------------------------------------------------------

#[test]
fn advance_reports_every_marker_crossed_forward_in_order() {
    let m = markers(4.0, &[("c", 3.0), ("a", 1.0), ("b", 2.0)]);
    let mut p = Playback::new(4.0);
    let a = p.advance(2.5, &m);
    assert_eq!(
        a.markers,
        [
            MarkerHit {
                marker: 0,
                name: "a".to_owned(),
                time: 1.0
            },
            MarkerHit {
                marker: 1,
                name: "b".to_owned(),
                time: 2.0
            },
        ]
    );
    assert_eq!(a.markers_dropped, 0);
    // Landing exactly on a marker reports it…
    let a = p.advance(0.5, &m);
    assert_eq!(names(&a), ["c"]);
    assert_eq!(a.markers[0].marker, 2);
    // …and leaving it does not report it again.
    let a = p.advance(0.5, &m);
    assert!(a.markers.is_empty(), "{a:?}");
    // Across the wrap: 3.5 → 4 ≡ 0 → 1.25.
    let a = p.advance(1.75, &m);
    assert_eq!(names(&a), ["a"]);
    assert_eq!(p.time(), 1.25);
}

#[test]
fn backward_playback_reports_markers_in_reverse_order() {
    let m = markers(4.0, &[("a", 1.0), ("b", 2.0), ("c", 3.0)]);
    let mut p = playback(4.0, LoopMode::Loop, -1.0, 3.5);
    let a = p.advance(2.0, &m);
    assert_eq!(names(&a), ["c", "b"]);
    let a = p.advance(0.5, &m);
    assert_eq!(names(&a), ["a"], "landing on a marker backwards");
    let a = p.advance(0.5, &m);
    assert!(a.markers.is_empty(), "leaving it: {a:?}");
    // 0.5 → 0 → wraps to 3.0 (lands on c).
    let a = p.advance(1.5, &m);
    assert_eq!(names(&a), ["c"]);
    assert_eq!(p.time(), 3.0);
}

#[test]
fn one_large_step_reports_every_lap_in_order() {
    let m = markers(1.0, &[("x", 0.25), ("y", 0.75)]);
    let mut p = playback(1.0, LoopMode::Loop, 1.0, 0.5);
    let a = p.advance(2.0, &m);
    assert_eq!(names(&a), ["y", "x", "y", "x"]);
    assert_eq!(p.time(), 0.5);
    let a = p.advance(3.5, &m);
    assert_eq!(names(&a), ["y", "x", "y", "x", "y", "x", "y"]);
    assert_eq!(p.time(), 0.0);

    let mut p = playback(1.0, LoopMode::Loop, -1.0, 0.5);
    let a = p.advance(2.0, &m);
    assert_eq!(names(&a), ["x", "y", "x", "y"]);
    assert_eq!(p.time(), 0.5);
    let a = p.advance(1.25, &m);
    assert_eq!(
        names(&a),
        ["x", "y", "x"],
        "0.5 → −0.75 ≡ 0.25, landing on x again"
    );
    assert_eq!(p.time(), 0.25);

    // Through advance with a positive speed and a negative dt as well.
    let mut p = playback(1.0, LoopMode::Loop, 2.0, 0.5);
    let a = p.advance(-1.0, &m);
    assert_eq!(names(&a), ["x", "y", "x", "y"]);
}

#[test]
fn marker_at_the_start_is_not_re_reported() {
    let m = markers(1.0, &[("start", 0.0), ("mid", 0.5)]);
    let mut p = Playback::new(1.0);
    let a = p.advance(0.25, &m);
    assert!(a.markers.is_empty(), "playback starting on it: {a:?}");
    assert_eq!(names(&p.advance(0.25, &m)), ["mid"]);
    assert_eq!(names(&p.advance(0.5, &m)), ["start"], "reaching 1 ≡ 0");
    assert_eq!(p.time(), 0.0);
    assert_eq!(names(&p.advance(0.5, &m)), ["mid"], "start not again");

    // Put on a marker with set_time: moving off it in either direction does
    // not report it.
    let mut p = Playback::new(1.0);
    p.set_time(0.5);
    assert!(p.advance(0.25, &m).markers.is_empty());
    p.set_time(0.5);
    p.speed = -1.0;
    assert!(p.advance(0.25, &m).markers.is_empty());
    // Backwards from 0: the start marker is where playback is, not crossed.
    p.set_time(0.0);
    assert_eq!(names(&p.advance(0.75, &m)), ["mid"], "0 → 0.25 backwards");
}

#[test]
fn once_playback_reports_markers_up_to_the_end_only() {
    let m = markers(2.0, &[("zero", 0.0), ("a", 1.0), ("end", 2.0)]);
    let mut p = playback(2.0, LoopMode::Once, 1.0, 0.0);
    let a = p.advance(5.0, &m);
    assert_eq!(names(&a), ["a", "end"]);
    assert!(a.ended);
    let a = p.advance(1.0, &m);
    assert!(a.markers.is_empty(), "clamped at the end: {a:?}");
    p.speed = -1.0;
    let a = p.advance(5.0, &m);
    assert_eq!(
        names(&a),
        ["a", "zero"],
        "back to the start, end not re-reported"
    );
    let a = p.advance(1.0, &m);
    assert!(a.markers.is_empty(), "clamped at the start: {a:?}");
}

#[test]
fn ping_pong_reports_markers_on_the_way_there_and_back() {
    let m = markers(2.0, &[("m", 0.5), ("n", 1.5)]);
    let mut p = playback(2.0, LoopMode::PingPong, 1.0, 0.0);
    let a = p.advance(3.0, &m);
    assert_eq!(names(&a), ["m", "n", "n"], "0 → 2 → 1");
    assert_eq!(p.time(), 1.0);
    let a = p.advance(2.0, &m);
    assert_eq!(names(&a), ["m", "m"], "1 → 0 → 1");
    assert_eq!(p.time(), 1.0);

    // Markers on the turning points are met once per turn.
    let m = markers(2.0, &[("zero", 0.0), ("m", 0.5), ("end", 2.0)]);
    let mut p = playback(2.0, LoopMode::PingPong, 1.0, 0.0);
    let a = p.advance(4.0, &m);
    assert_eq!(names(&a), ["m", "end", "m", "zero"]);
    let a = p.advance(4.0, &m);
    assert_eq!(names(&a), ["m", "end", "m", "zero"]);
    // Backwards from 0: 0 → 0.5 (falling from the mirrored side) → …
    let mut p = playback(2.0, LoopMode::PingPong, -1.0, 0.0);
    let a = p.advance(2.0, &m);
    assert_eq!(names(&a), ["m", "end"], "phase 0 → −2 ≡ 2: time 0 → 2");
}

#[test]
fn markers_beyond_the_cap_are_counted_exactly() {
    let m = markers(1.0, &[("a", 0.25), ("b", 0.5), ("c", 0.75)]);
    // 2,000 laps of 3 markers: 6,000 crossings.
    let mut p = Playback::new(1.0);
    let a = p.advance(2000.0, &m);
    assert_eq!(a.markers.len(), MAX_MARKER_HITS);
    assert_eq!(a.markers_dropped, 6000 - MAX_MARKER_HITS as u64);
    for (i, hit) in a.markers.iter().enumerate() {
        assert_eq!(hit.marker, i % 3, "hit {i} in order");
    }
    assert_eq!(p.time(), 0.0);

    // Backwards: the same count, the order reversed.
    let mut p = playback(1.0, LoopMode::Loop, -1.0, 0.0);
    let a = p.advance(2000.0, &m);
    assert_eq!(a.markers.len(), MAX_MARKER_HITS);
    assert_eq!(a.markers_dropped, 6000 - MAX_MARKER_HITS as u64);
    for (i, hit) in a.markers.iter().enumerate() {
        assert_eq!(hit.marker, 2 - i % 3, "hit {i} in reverse order");
    }

    // Under the cap nothing is dropped.
    let mut p = Playback::new(1.0);
    let a = p.advance(1000.0, &m);
    assert_eq!(a.markers.len(), 3000);
    assert_eq!(a.markers_dropped, 0);

    // Ping-pong: each marker twice per period of 2 s; 6,000 crossings.
    let mut p = playback(1.0, LoopMode::PingPong, 1.0, 0.0);
    let a = p.advance(2000.0, &m);
    assert_eq!(a.markers.len(), MAX_MARKER_HITS);
    assert_eq!(a.markers_dropped, 6000 - MAX_MARKER_HITS as u64);
    let first: Vec<usize> = a.markers[..6].iter().map(|h| h.marker).collect();
    assert_eq!(first, [0, 1, 2, 2, 1, 0]);
}

#[test]
fn once_clip_with_more_markers_than_the_cap_counts_the_rest() {
    let list: Vec<(String, f32)> = (1..=5000)
        .map(|i| (format!("m{i}"), i as f32 / 5000.0))
        .collect();
    let refs: Vec<(&str, f32)> = list.iter().map(|(n, t)| (n.as_str(), *t)).collect();
    let m = markers(1.0, &refs);
    let mut p = playback(1.0, LoopMode::Once, 1.0, 0.0);
    let a = p.advance(2.0, &m);
    assert_eq!(a.markers.len(), MAX_MARKER_HITS);
    assert_eq!(a.markers_dropped, 5000 - MAX_MARKER_HITS as u64);
    for (i, hit) in a.markers.iter().enumerate() {
        assert_eq!(hit.marker, i, "hit {i} in order");
    }
}

#[test]
fn advance_players_reports_markers_drops_and_ends_as_events() {
    let mut world = World::new();
    let node = world.spawn_node(LocalTransform::IDENTITY);
    world.insert_one(node, Name::from("n")).unwrap();
    let mut library = ClipLibrary::new();
    let once = library.add(
        Clip::builder("once", 1.0)
            .translation(
                "n",
                Interpolation::Linear,
                [(0.0, Vec3::ZERO), (1.0, Vec3::X)],
            )
            .marker("half", 0.5)
            .build()
            .unwrap(),
    );
    let player = world.spawn(());
    let state = bind_clip(
        &mut world,
        player,
        &library,
        once,
        &Binding::Names { root: node },
        ApplyMode::Absolute,
    )
    .unwrap();
    world
        .get::<&mut AnimationPlayer>(player)
        .unwrap()
        .state_mut(state)
        .unwrap()
        .playback
        .loop_mode = LoopMode::Once;

    let mut events = Vec::new();
    advance_players(&mut world, &library, 2.0, &mut events);
    assert_eq!(
        events,
        [
            AnimationEvent::Marker {
                player,
                state,
                hit: MarkerHit {
                    marker: 0,
                    name: "half".to_owned(),
                    time: 0.5
                }
            },
            AnimationEvent::Ended { player, state },
        ]
    );

    // A looping state with a huge step: listed up to the cap, the rest
    // reported as one MarkersDropped event.
    {
        let mut p = world.get::<&mut AnimationPlayer>(player).unwrap();
        let s = p.state_mut(state).unwrap();
        s.playback.loop_mode = LoopMode::Loop;
        s.playback.set_time(0.0);
    }
    events.clear();
    advance_players(&mut world, &library, 5000.0, &mut events);
    let listed = events
        .iter()
        .filter(|e| matches!(e, AnimationEvent::Marker { .. }))
        .count();
    assert_eq!(listed, MAX_MARKER_HITS);
    assert_eq!(
        events.last(),
        Some(&AnimationEvent::MarkersDropped {
            player,
            state,
            count: 5000 - MAX_MARKER_HITS as u64
        })
    );

    // A disabled state does not advance and reports nothing.
    world
        .get::<&mut AnimationPlayer>(player)
        .unwrap()
        .set_enabled(state, false);
    let before = world
        .get::<&AnimationPlayer>(player)
        .unwrap()
        .state(state)
        .unwrap()
        .playback
        .time();
    events.clear();
    advance_players(&mut world, &library, 0.75, &mut events);
    assert!(events.is_empty(), "{events:?}");
    let after = world
        .get::<&AnimationPlayer>(player)
        .unwrap()
        .state(state)
        .unwrap()
        .playback
        .time();
    assert_eq!(after, before);
}

#[test]
fn a_zero_step_still_applies_a_changed_loop_mode() {
    let mut p = Playback::new(1.0);
    p.loop_mode = LoopMode::Once;
    p.set_time(5.0);
    assert_eq!(p.time(), 1.0);
    p.loop_mode = LoopMode::Loop;
    p.advance(0.0, &[]);
    assert_eq!(p.time(), 0.0, "set_time(L) wraps to 0 when looping");
}

/// A ping-pong playback on its way back switched to `Loop` or `Once`:
/// the time moves on from where it was shown, and the markers it passes
/// are reported (they were looked for from the ping-pong phase, and lost).
#[test]
fn markers_are_found_along_the_time_after_a_switch_away_from_ping_pong() {
    let list = markers(2.0, &[("early", 0.25), ("late", 1.75)]);
    for (mode, time, ended) in [(LoopMode::Loop, 0.0, false), (LoopMode::Once, 2.0, true)] {
        let mut p = playback(2.0, LoopMode::PingPong, 1.0, 0.0);
        p.set_time(2.5); // on the way back: time 1.5
        assert_eq!(p.time(), 1.5);
        p.loop_mode = mode;
        let a = p.advance(0.5, &list);
        assert_eq!(p.time(), time, "{mode:?}");
        assert_eq!(names(&a), ["late"], "{mode:?}");
        assert_eq!(a.ended, ended, "{mode:?}");
    }
}

/// A playback set by hand far shorter than its clip's markers (1e-30 s
/// against a marker at 0.5): an advance returns at once, no marker is
/// listed (no lap of the short playback holds one), and the time stays in
/// the playback.
#[test]
fn an_advance_ends_when_the_markers_lie_past_the_playback_length() {
    let list = markers(1.0, &[("mid", 0.5)]);
    for mode in [LoopMode::Loop, LoopMode::PingPong] {
        let mut p = playback(1e-30, mode, 1.0, 0.0);
        let a = p.advance(1.0 / 60.0, &list);
        assert!(a.markers.is_empty(), "{mode:?}");
        assert!((0.0..=1e-30).contains(&p.time()), "{mode:?}: {}", p.time());
    }
}
