//! Behaviour tests of clip validation (docs/SEMANTICS.md §5, "Clip"): a clip is
//! validated once, when it is built, and every problem is a `ClipError`
//! naming clip, track, channel and key.
//!
//! First one test that lists every invalid input with its exact error (the
//! `JobValidity` habit of ozz), each also checked through `Display`; then the
//! happy path (what a built clip holds); then the edges (zero length, keys
//! exactly on the ends, a single key).

use glam::{Quat, Vec3};
use hecs_scene::animation::{
    ChannelKind, Clip, ClipError, ClipErrorKind, Interpolation, RawChannel, RawClip, RawTrack,
    RotationMode,
};

/// A raw clip named `name` of `length` seconds with `tracks`, no markers.
fn raw(name: &str, length: f32, tracks: Vec<RawTrack>) -> RawClip {
    RawClip {
        name: name.to_owned(),
        length,
        tracks,
        markers: Vec::new(),
        after_last_key: None,
    }
}

/// A track on `target` with only a translation channel.
fn translation_track(target: &str, channel: RawChannel<Vec3>) -> RawTrack {
    RawTrack {
        target: target.to_owned(),
        translation: Some(channel),
        ..RawTrack::default()
    }
}

/// A track on `target` with only a rotation channel.
fn rotation_track(target: &str, channel: RawChannel<Quat>) -> RawTrack {
    RawTrack {
        target: target.to_owned(),
        rotation: Some(channel),
        ..RawTrack::default()
    }
}

/// A track on `target` with only a scale channel.
fn scale_track(target: &str, channel: RawChannel<Vec3>) -> RawTrack {
    RawTrack {
        target: target.to_owned(),
        scale: Some(channel),
        ..RawTrack::default()
    }
}

/// A valid linear translation channel on `[0, 1]`.
fn good_translation() -> RawChannel<Vec3> {
    RawChannel::new(
        Interpolation::Linear,
        [(0.0, Vec3::ZERO), (1.0, Vec3::new(1.0, 2.0, 3.0))],
    )
}

/// The place and kind an error must have.
struct Expected {
    clip: &'static str,
    track: Option<(usize, &'static str)>,
    channel: Option<ChannelKind>,
    key: Option<usize>,
    kind: ClipErrorKind,
    /// Texts the `Display` message must contain, besides the place.
    message: &'static [&'static str],
}

/// Checks every field of `err` and that its message names clip, track
/// (index and target), channel, key and the offending numbers.
#[track_caller]
fn check(case: &str, result: Result<Clip, ClipError>, e: &Expected) {
    let err = match result {
        Ok(clip) => panic!("{case}: built {clip:?}, expected {:?}", e.kind),
        Err(err) => err,
    };
    let expected = ClipError {
        clip: e.clip.to_owned(),
        track: e.track.map(|(i, t)| (i, t.to_owned())),
        channel: e.channel,
        key: e.key,
        kind: e.kind.clone(),
    };
    assert_eq!(err, expected, "{case}: error fields");

    let text = err.to_string();
    let mut wanted = vec![format!("clip `{}`", e.clip)];
    if let Some((i, target)) = e.track {
        wanted.push(format!("track {i}"));
        wanted.push(format!("`{target}`"));
    }
    if let Some(channel) = e.channel {
        let name = match channel {
            ChannelKind::Translation => "translation",
            ChannelKind::Rotation => "rotation",
            ChannelKind::Scale => "scale",
        };
        wanted.push(format!("{name} channel"));
    }
    if let Some(k) = e.key {
        wanted.push(format!("key {k}"));
    }
    wanted.extend(e.message.iter().map(|s| (*s).to_owned()));
    for w in &wanted {
        assert!(
            text.contains(w.as_str()),
            "{case}: message {text:?} does not name {w:?}"
        );
    }
    // Without a track, channel or key the message must not invent one.
    if e.channel.is_none() {
        assert!(
            !text.contains(" channel,") && !text.contains(" channel:"),
            "{case}: {text:?} names a channel"
        );
    }
    if e.track.is_none() {
        assert!(!text.contains(", track "), "{case}: {text:?} names a track");
    }
    if e.key.is_none() {
        assert!(!text.contains(", key "), "{case}: {text:?} names a key");
    }
    // `std::error::Error` is implemented (the message is the Display).
    let dynamic: &dyn std::error::Error = &err;
    assert_eq!(dynamic.to_string(), text, "{case}: Error::to_string");
}

#[test]
fn clip_new_rejects_every_invalid_input_with_its_place_and_kind() {
    let ok = || translation_track("hips", good_translation());

    // --- the clip itself ---
    check(
        "negative length",
        Clip::new(raw("walk", -1.5, vec![ok()])),
        &Expected {
            clip: "walk",
            track: None,
            channel: None,
            key: None,
            kind: ClipErrorKind::NegativeLength(-1.5),
            message: &["-1.5", "negative"],
        },
    );
    for (case, length) in [
        ("NaN length", f32::NAN),
        ("infinite length", f32::INFINITY),
        ("minus infinite length", f32::NEG_INFINITY),
    ] {
        check(
            case,
            Clip::new(raw("walk", length, vec![ok()])),
            &Expected {
                clip: "walk",
                track: None,
                channel: None,
                key: None,
                kind: ClipErrorKind::NonFiniteLength,
                message: &["not finite"],
            },
        );
    }

    // --- tracks and channels ---
    check(
        "track without channels (second track)",
        Clip::new(raw(
            "walk",
            1.0,
            vec![
                ok(),
                RawTrack {
                    target: "knee".to_owned(),
                    ..RawTrack::default()
                },
            ],
        )),
        &Expected {
            clip: "walk",
            track: Some((1, "knee")),
            channel: None,
            key: None,
            kind: ClipErrorKind::NoChannels,
            message: &["no channel"],
        },
    );
    check(
        "rotation channel without keys",
        Clip::new(raw(
            "walk",
            1.0,
            vec![rotation_track(
                "hips",
                RawChannel::new(Interpolation::Linear, []),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Rotation),
            key: None,
            kind: ClipErrorKind::NoKeys,
            message: &["no key"],
        },
    );
    check(
        "scale channel without keys, translation fine",
        Clip::new(raw(
            "walk",
            1.0,
            vec![RawTrack {
                target: "hips".to_owned(),
                translation: Some(good_translation()),
                scale: Some(RawChannel::new(Interpolation::Step, [])),
                ..RawTrack::default()
            }],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Scale),
            key: None,
            kind: ClipErrorKind::NoKeys,
            message: &["no key"],
        },
    );
    check(
        "fewer values than times",
        Clip::new(raw(
            "walk",
            1.0,
            vec![translation_track(
                "hips",
                RawChannel {
                    interpolation: Interpolation::Linear,
                    times: vec![0.0, 0.5, 1.0],
                    values: vec![Vec3::ZERO, Vec3::ONE],
                    tangents: Vec::new(),
                },
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Translation),
            key: None,
            kind: ClipErrorKind::KeyCountMismatch { times: 3, found: 2 },
            message: &["3", "2"],
        },
    );
    check(
        "cubic channel with fewer tangent pairs than times",
        Clip::new(raw(
            "walk",
            1.0,
            vec![scale_track(
                "hips",
                RawChannel {
                    interpolation: Interpolation::Cubic,
                    times: vec![0.0, 1.0],
                    values: vec![Vec3::ONE, Vec3::ONE],
                    tangents: vec![(Vec3::ZERO, Vec3::ZERO)],
                },
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Scale),
            key: None,
            kind: ClipErrorKind::KeyCountMismatch { times: 2, found: 1 },
            message: &["2", "1"],
        },
    );
    for interpolation in [
        Interpolation::Step,
        Interpolation::Linear,
        Interpolation::Spline,
    ] {
        check(
            &format!("tangents on a {interpolation:?} channel"),
            Clip::new(raw(
                "walk",
                1.0,
                vec![translation_track(
                    "hips",
                    RawChannel {
                        interpolation,
                        times: vec![0.0, 1.0],
                        values: vec![Vec3::ZERO, Vec3::ONE],
                        tangents: vec![(Vec3::ZERO, Vec3::ZERO); 2],
                    },
                )],
            )),
            &Expected {
                clip: "walk",
                track: Some((0, "hips")),
                channel: Some(ChannelKind::Translation),
                key: None,
                kind: ClipErrorKind::UnexpectedTangents,
                message: &["cubic"],
            },
        );
    }

    // --- key times ---
    for (case, bad) in [
        ("NaN time", f32::NAN),
        ("infinite time", f32::INFINITY),
        ("minus infinite time", f32::NEG_INFINITY),
    ] {
        check(
            case,
            Clip::new(raw(
                "walk",
                1.0,
                vec![translation_track(
                    "hips",
                    RawChannel::new(
                        Interpolation::Linear,
                        [(0.0, Vec3::ZERO), (bad, Vec3::ONE), (1.0, Vec3::X)],
                    ),
                )],
            )),
            &Expected {
                clip: "walk",
                track: Some((0, "hips")),
                channel: Some(ChannelKind::Translation),
                key: Some(1),
                kind: ClipErrorKind::NonFiniteTime,
                message: &["not finite"],
            },
        );
    }
    check(
        "unsorted times",
        Clip::new(raw(
            "walk",
            1.0,
            vec![scale_track(
                "hips",
                RawChannel::new(
                    Interpolation::Linear,
                    [(0.0, Vec3::ONE), (0.5, Vec3::ONE), (0.25, Vec3::ONE)],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Scale),
            key: Some(2),
            kind: ClipErrorKind::UnsortedTimes {
                previous: 0.5,
                time: 0.25,
            },
            message: &["0.25", "0.5"],
        },
    );
    check(
        "duplicate time",
        Clip::new(raw(
            "walk",
            1.0,
            vec![rotation_track(
                "hips",
                RawChannel::new(
                    Interpolation::Linear,
                    [
                        (0.0, Quat::IDENTITY),
                        (0.75, Quat::IDENTITY),
                        (0.75, Quat::from_rotation_x(1.0)),
                    ],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Rotation),
            key: Some(2),
            kind: ClipErrorKind::DuplicateTime(0.75),
            message: &["0.75"],
        },
    );
    check(
        "time after the end",
        Clip::new(raw(
            "walk",
            2.0,
            vec![translation_track(
                "hips",
                RawChannel::new(Interpolation::Linear, [(0.0, Vec3::ZERO), (2.5, Vec3::ONE)]),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Translation),
            key: Some(1),
            kind: ClipErrorKind::TimeOutOfRange {
                time: 2.5,
                length: 2.0,
            },
            message: &["2.5", "[0, 2]"],
        },
    );
    check(
        "time before the start",
        Clip::new(raw(
            "walk",
            2.0,
            vec![translation_track(
                "hips",
                RawChannel::new(
                    Interpolation::Linear,
                    [(-0.25, Vec3::ZERO), (1.0, Vec3::ONE)],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Translation),
            key: Some(0),
            kind: ClipErrorKind::TimeOutOfRange {
                time: -0.25,
                length: 2.0,
            },
            message: &["-0.25", "[0, 2]"],
        },
    );

    // --- values ---
    check(
        "NaN translation value",
        Clip::new(raw(
            "walk",
            1.0,
            vec![translation_track(
                "hips",
                RawChannel::new(
                    Interpolation::Linear,
                    [(0.0, Vec3::ZERO), (1.0, Vec3::new(0.0, f32::NAN, 0.0))],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Translation),
            key: Some(1),
            kind: ClipErrorKind::NonFiniteValue,
            message: &["not finite"],
        },
    );
    check(
        "infinite scale value",
        Clip::new(raw(
            "walk",
            1.0,
            vec![scale_track(
                "hips",
                RawChannel::new(
                    Interpolation::Step,
                    [(0.0, Vec3::new(f32::INFINITY, 1.0, 1.0))],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Scale),
            key: Some(0),
            kind: ClipErrorKind::NonFiniteValue,
            message: &["not finite"],
        },
    );
    check(
        "NaN rotation value is non-finite, not zero",
        Clip::new(raw(
            "walk",
            1.0,
            vec![rotation_track(
                "hips",
                RawChannel::new(
                    Interpolation::Linear,
                    [
                        (0.0, Quat::IDENTITY),
                        (1.0, Quat::from_xyzw(0.0, 0.0, f32::NAN, 1.0)),
                    ],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Rotation),
            key: Some(1),
            kind: ClipErrorKind::NonFiniteValue,
            message: &["not finite"],
        },
    );
    check(
        "non-finite out tangent of a cubic key",
        Clip::new(raw(
            "walk",
            1.0,
            vec![translation_track(
                "hips",
                RawChannel::cubic([
                    (0.0, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO),
                    (0.5, Vec3::ZERO, Vec3::ONE, Vec3::new(0.0, 0.0, f32::NAN)),
                    (1.0, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO),
                ]),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Translation),
            key: Some(1),
            kind: ClipErrorKind::NonFiniteValue,
            message: &["not finite"],
        },
    );
    check(
        "non-finite in tangent of a cubic rotation key",
        Clip::new(raw(
            "walk",
            1.0,
            vec![rotation_track(
                "hips",
                RawChannel::cubic([
                    (
                        0.0,
                        Quat::from_xyzw(f32::INFINITY, 0.0, 0.0, 0.0),
                        Quat::IDENTITY,
                        Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                    ),
                    (
                        1.0,
                        Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                        Quat::IDENTITY,
                        Quat::from_xyzw(0.0, 0.0, 0.0, 0.0),
                    ),
                ]),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Rotation),
            key: Some(0),
            kind: ClipErrorKind::NonFiniteValue,
            message: &["not finite"],
        },
    );
    check(
        "zero quaternion",
        Clip::new(raw(
            "walk",
            1.0,
            vec![rotation_track(
                "hips",
                RawChannel::new(
                    Interpolation::Linear,
                    [
                        (0.0, Quat::IDENTITY),
                        (0.5, Quat::from_rotation_y(1.0)),
                        (1.0, Quat::from_xyzw(0.0, 0.0, 0.0, 0.0)),
                    ],
                ),
            )],
        )),
        &Expected {
            clip: "walk",
            track: Some((0, "hips")),
            channel: Some(ChannelKind::Rotation),
            key: Some(2),
            kind: ClipErrorKind::ZeroRotation,
            message: &["zero quaternion"],
        },
    );

    // --- the clip's tracks and markers ---
    check(
        "two tracks for one target",
        Clip::new(raw(
            "walk",
            1.0,
            vec![
                ok(),
                translation_track("knee", good_translation()),
                scale_track(
                    "hips",
                    RawChannel::new(Interpolation::Linear, [(0.0, Vec3::ONE)]),
                ),
            ],
        )),
        &Expected {
            clip: "walk",
            track: Some((2, "hips")),
            channel: None,
            key: None,
            kind: ClipErrorKind::DuplicateTarget { first: 0 },
            message: &["track 0"],
        },
    );
    for (case, time) in [
        ("marker after the end", 1.25),
        ("marker before the start", -0.5),
        ("NaN marker", f32::NAN),
        ("infinite marker", f32::INFINITY),
    ] {
        let mut r = raw("walk", 1.0, vec![ok()]);
        r.markers = vec![("start".to_owned(), 0.0), ("footstep".to_owned(), time)];
        let result = Clip::new(r);
        // NaN != NaN: compare the fields by hand.
        let err = result.expect_err(case);
        assert_eq!(err.clip, "walk", "{case}");
        assert_eq!(err.track, None, "{case}");
        assert_eq!(err.channel, None, "{case}");
        assert_eq!(err.key, None, "{case}");
        match &err.kind {
            ClipErrorKind::MarkerOutOfRange { name, time: t } => {
                assert_eq!(name, "footstep", "{case}");
                assert!(
                    t.to_bits() == time.to_bits(),
                    "{case}: marker time {t}, expected {time}"
                );
            }
            other => panic!("{case}: {other:?}, expected MarkerOutOfRange"),
        }
        let text = err.to_string();
        for w in ["clip `walk`", "`footstep`", &format!("{time}")] {
            assert!(text.contains(w), "{case}: {text:?} does not name {w:?}");
        }
    }
}

#[test]
fn builder_rejects_a_channel_given_twice_naming_track_and_channel() {
    let err = Clip::builder("wave", 1.0)
        .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .rotation(
            "elbow",
            Interpolation::Linear,
            RotationMode::Nlerp,
            [(0.0, Quat::IDENTITY)],
        )
        .rotation(
            "elbow",
            Interpolation::Step,
            RotationMode::Slerp,
            [(0.0, Quat::IDENTITY)],
        )
        .build();
    check(
        "rotation of elbow twice",
        err,
        &Expected {
            clip: "wave",
            track: Some((1, "elbow")),
            channel: Some(ChannelKind::Rotation),
            key: None,
            kind: ClipErrorKind::DuplicateChannel,
            message: &["twice"],
        },
    );

    // The first duplicate is the one reported.
    let err = Clip::builder("wave", 1.0)
        .scale("hand", Interpolation::Linear, [(0.0, Vec3::ONE)])
        .scale("hand", Interpolation::Linear, [(0.0, Vec3::ONE)])
        .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .build();
    check(
        "scale then translation twice",
        err,
        &Expected {
            clip: "wave",
            track: Some((0, "hand")),
            channel: Some(ChannelKind::Scale),
            key: None,
            kind: ClipErrorKind::DuplicateChannel,
            message: &["twice"],
        },
    );
}

#[test]
fn builder_reports_the_same_errors_as_clip_new() {
    let err = Clip::builder("bad", 1.0)
        .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .scale(
            "hand",
            Interpolation::Linear,
            [(0.5, Vec3::ONE), (0.25, Vec3::ONE)],
        )
        .build();
    check(
        "unsorted scale through the builder",
        err,
        &Expected {
            clip: "bad",
            track: Some((0, "hand")),
            channel: Some(ChannelKind::Scale),
            key: Some(1),
            kind: ClipErrorKind::UnsortedTimes {
                previous: 0.5,
                time: 0.25,
            },
            message: &["0.25 after 0.5"],
        },
    );
    let err = Clip::builder("bad", 1.0)
        .translation("hand", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .marker("late", 3.0)
        .build();
    check(
        "marker through the builder",
        err,
        &Expected {
            clip: "bad",
            track: None,
            channel: None,
            key: None,
            kind: ClipErrorKind::MarkerOutOfRange {
                name: "late".to_owned(),
                time: 3.0,
            },
            message: &["`late`", "3"],
        },
    );
}

#[test]
fn valid_clip_keeps_its_tracks_channels_and_keys() {
    let clip = Clip::builder("walk", 2.0)
        .translation(
            "hips",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::Y), (2.0, Vec3::ZERO)],
        )
        .scale("knee", Interpolation::Step, [(0.5, Vec3::splat(2.0))])
        .rotation(
            "hips",
            Interpolation::Spline,
            RotationMode::Slerp,
            [(0.0, Quat::IDENTITY), (2.0, Quat::from_rotation_z(0.5))],
        )
        .build()
        .expect("valid clip");

    assert_eq!(clip.name(), "walk");
    assert_eq!(clip.length(), 2.0);
    assert_eq!(clip.tracks().len(), 2);
    assert_eq!(clip.track_index("hips"), Some(0));
    assert_eq!(clip.track_index("knee"), Some(1));
    assert_eq!(clip.track_index("ankle"), None);

    let hips = &clip.tracks()[0];
    assert_eq!(hips.target(), "hips");
    assert_eq!(hips.rotation_mode(), RotationMode::Slerp);
    let t = hips.translation().expect("translation channel");
    assert_eq!(t.interpolation(), Interpolation::Linear);
    assert_eq!(t.times(), &[0.0, 1.0, 2.0]);
    assert_eq!(t.values(), &[Vec3::ZERO, Vec3::Y, Vec3::ZERO]);
    assert_eq!(t.len(), 3);
    assert!(!t.is_empty());
    let r = hips.rotation().expect("rotation channel");
    assert_eq!(r.interpolation(), Interpolation::Spline);
    assert_eq!(r.times(), &[0.0, 2.0]);
    assert!(hips.scale().is_none());

    let knee = &clip.tracks()[1];
    assert!(knee.translation().is_none() && knee.rotation().is_none());
    assert_eq!(knee.scale().unwrap().values(), &[Vec3::splat(2.0)]);
}

#[test]
fn rotation_keys_are_normalised_at_build() {
    let raw_key = Quat::from_xyzw(0.0, 3.0, 0.0, 4.0);
    let clip = Clip::builder("turn", 1.0)
        .rotation(
            "head",
            Interpolation::Linear,
            RotationMode::Nlerp,
            [(0.0, Quat::from_xyzw(0.0, 0.0, 0.0, 2.0)), (1.0, raw_key)],
        )
        .build()
        .unwrap();
    let values = clip.tracks()[0].rotation().unwrap().values();
    assert_eq!(values[0], Quat::IDENTITY);
    let expected = Quat::from_xyzw(0.0, 0.6, 0.0, 0.8);
    assert!(
        values[1].abs_diff_eq(expected, 1e-7),
        "got {:?}, expected {expected:?}",
        values[1]
    );
}

#[test]
fn markers_are_kept_and_sorted_by_time() {
    let clip = Clip::builder("walk", 2.0)
        .translation("hips", Interpolation::Linear, [(0.0, Vec3::ZERO)])
        .marker("right", 1.5)
        .marker("end", 2.0)
        .marker("left", 0.5)
        .marker("start", 0.0)
        .build()
        .unwrap();
    let markers: Vec<(&str, f32)> = clip
        .markers()
        .iter()
        .map(|m| (m.name.as_str(), m.time))
        .collect();
    assert_eq!(
        markers,
        [("start", 0.0), ("left", 0.5), ("right", 1.5), ("end", 2.0)]
    );
}

#[test]
fn clip_of_zero_length_with_keys_at_zero_is_valid() {
    let clip = Clip::builder("pose", 0.0)
        .translation("hips", Interpolation::Linear, [(0.0, Vec3::X)])
        .rotation(
            "hips",
            Interpolation::Step,
            RotationMode::Nlerp,
            [(0.0, Quat::from_rotation_x(0.3))],
        )
        .marker("only", 0.0)
        .build()
        .expect("zero-length clip");
    assert_eq!(clip.length(), 0.0);
    assert_eq!(clip.markers().len(), 1);

    // A key anywhere else is out of range.
    let err = Clip::builder("pose", 0.0)
        .translation(
            "hips",
            Interpolation::Linear,
            [(0.0, Vec3::X), (0.1, Vec3::Y)],
        )
        .build()
        .unwrap_err();
    assert_eq!(
        err.kind,
        ClipErrorKind::TimeOutOfRange {
            time: 0.1,
            length: 0.0
        }
    );
    assert_eq!(err.key, Some(1));
}

#[test]
fn keys_and_markers_exactly_on_the_ends_are_valid() {
    let clip = Clip::builder("walk", 1.5)
        .translation(
            "hips",
            Interpolation::Cubic,
            [(0.0, Vec3::ZERO), (1.5, Vec3::ONE)],
        )
        .marker("a", 0.0)
        .marker("b", 1.5)
        .build();
    // `translation()` makes a channel without tangents: a cubic channel
    // must have one pair per key.
    assert_eq!(
        clip.unwrap_err().kind,
        ClipErrorKind::KeyCountMismatch { times: 2, found: 0 }
    );

    let clip = Clip::builder("walk", 1.5)
        .translation_channel(
            "hips",
            RawChannel::cubic([
                (0.0, Vec3::ZERO, Vec3::ZERO, Vec3::X),
                (1.5, Vec3::Y, Vec3::ONE, Vec3::ZERO),
            ]),
        )
        .marker("a", 0.0)
        .marker("b", 1.5)
        .build()
        .expect("keys on both ends");
    assert_eq!(clip.tracks()[0].translation().unwrap().times(), &[0.0, 1.5]);
}

#[test]
fn single_key_channel_is_valid_in_every_interpolation() {
    for interpolation in [
        Interpolation::Step,
        Interpolation::Linear,
        Interpolation::Spline,
    ] {
        Clip::builder("one", 1.0)
            .translation("a", interpolation, [(0.5, Vec3::X)])
            .rotation(
                "a",
                interpolation,
                RotationMode::Slerp,
                [(0.5, Quat::from_rotation_y(1.0))],
            )
            .scale("a", interpolation, [(0.5, Vec3::ONE)])
            .build()
            .unwrap_or_else(|e| panic!("{interpolation:?}: {e}"));
    }
    Clip::builder("one", 1.0)
        .rotation_channel(
            "a",
            RotationMode::Nlerp,
            RawChannel::cubic([(0.5, Quat::IDENTITY, Quat::IDENTITY, Quat::IDENTITY)]),
        )
        .build()
        .expect("single cubic key");
}

#[test]
fn clip_without_tracks_is_valid() {
    let clip = Clip::new(raw("empty", 3.0, Vec::new())).expect("no tracks");
    assert!(clip.tracks().is_empty());
    assert_eq!(clip.length(), 3.0);
}
