//! Behaviour tests of animation players (docs/SEMANTICS.md §5, "Applying to a node",
//! "Exclusivity", "Frame order"): binding and its errors, `AnimatedBy`
//! claims and their release, relative and absolute application, blending,
//! cross-fades, what sampling does with vanished nodes and clips, and the
//! frame order of `Scene::update`.
//!
//! First every invalid binding with its error (each must change nothing),
//! then the claims, then the application rules with their formulas written
//! out here, then the edges.

use glam::{Quat, Vec3, Vec4};
use hecs::{Entity, World};
use hecs_scene::animation::{
    AnimatedBy, AnimationEvent, AnimationPlayer, ApplyMode, BindError, Binding, BlendMode, Clip,
    ClipId, ClipLibrary, Interpolation, RotationMode, SampleEvent, SampleReport, SampleScratch,
    StateId, advance_players, bind_clip, release_stale_claims, remove_player, sample_animations,
    unbind_clip,
};
use hecs_scene::{
    LocalTransform, Name, Scene, SceneGraphExt, TransformCache, TransformSpace,
    propagate_transforms,
};
use hecs_scene_tests::{
    EntityState, assert_quat_near, assert_transform_near, assert_vec3_near, deg, hamilton,
    reference_world_transform, snapshot, stored_local, stored_world,
};
use std::collections::HashMap;

const TOL: f32 = 1e-5;

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// `root → hips → knee` and `root → arm`, each named, the root rotated and
/// scaled.
#[derive(Clone, Copy, Debug)]
struct Rig {
    root: Entity,
    hips: Entity,
    knee: Entity,
    arm: Entity,
}

fn named_node(
    world: &mut World,
    parent: Option<Entity>,
    name: &str,
    local: LocalTransform,
) -> Entity {
    let e = match parent {
        Some(p) => world.spawn_child(p, local).unwrap(),
        None => world.spawn_node(local),
    };
    world.insert_one(e, Name::from(name)).unwrap();
    e
}

fn rig(world: &mut World) -> Rig {
    let root = named_node(
        world,
        None,
        "root",
        LocalTransform::new(
            Vec3::new(0.0, 1.0, 0.0),
            Quat::from_rotation_y(0.5),
            Vec3::splat(2.0),
        ),
    );
    let hips = named_node(
        world,
        Some(root),
        "hips",
        LocalTransform::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    );
    let knee = named_node(
        world,
        Some(hips),
        "knee",
        LocalTransform::from_translation(Vec3::new(0.0, -0.5, 0.0)),
    );
    let arm = named_node(
        world,
        Some(root),
        "arm",
        LocalTransform::new(
            Vec3::X,
            Quat::from_rotation_z(0.3),
            Vec3::new(1.0, 0.5, 1.0),
        ),
    );
    Rig {
        root,
        hips,
        knee,
        arm,
    }
}

/// A clip of length 1 moving each target linearly from 0 to (1, 2, 3).
fn moves(name: &str, targets: &[&str]) -> Clip {
    let mut b = Clip::builder(name, 1.0);
    for t in targets {
        b = b.translation(
            t,
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::new(1.0, 2.0, 3.0))],
        );
    }
    b.build().unwrap()
}

/// A clip of length 1 holding one key per given channel on `target`.
fn constant(
    name: &str,
    target: &str,
    p: Option<Vec3>,
    q: Option<Quat>,
    s: Option<Vec3>,
    mode: RotationMode,
) -> Clip {
    let mut b = Clip::builder(name, 1.0);
    if let Some(p) = p {
        b = b.translation(target, Interpolation::Step, [(0.0, p)]);
    }
    if let Some(q) = q {
        b = b.rotation(target, Interpolation::Step, mode, [(0.0, q)]);
    }
    if let Some(s) = s {
        b = b.scale(target, Interpolation::Step, [(0.0, s)]);
    }
    b.build().unwrap()
}

fn sample(world: &mut World, library: &ClipLibrary) -> SampleReport {
    sample_animations(world, library, &mut SampleScratch::new())
}

fn bind(
    world: &mut World,
    player: Entity,
    library: &ClipLibrary,
    clip: ClipId,
    root: Entity,
    mode: ApplyMode,
) -> StateId {
    bind_clip(world, player, library, clip, &Binding::Names { root }, mode).expect("bind")
}

/// Every `AnimatedBy` claim as `(node, player)`, in entity order.
fn claims(world: &World) -> Vec<(Entity, Entity)> {
    let mut v: Vec<(Entity, Entity)> = world
        .query::<(Entity, &AnimatedBy)>()
        .iter()
        .map(|(e, a)| (e, a.get()))
        .collect();
    v.sort_by_key(|(e, _)| e.to_bits());
    v
}

/// A comparable summary of one clip state.
type StateSummary = (StateId, ClipId, bool, f32, f32, Vec<Option<Entity>>);

/// Every player with its states and targets, in entity order.
fn players(world: &World) -> Vec<(Entity, Vec<StateSummary>, Vec<Entity>)> {
    let mut v: Vec<_> = world
        .query::<(Entity, &AnimationPlayer)>()
        .iter()
        .map(|(e, p)| {
            let states = p
                .states()
                .iter()
                .map(|s| {
                    (
                        s.id(),
                        s.clip(),
                        s.is_enabled(),
                        s.playback.time(),
                        s.playback.weight,
                        s.targets().to_vec(),
                    )
                })
                .collect();
            (e, states, p.targets().to_vec())
        })
        .collect();
    v.sort_by_key(|(e, _, _)| e.to_bits());
    v
}

/// One refused binding: what it is, player, clip, binding, the error, and
/// the words its message must contain.
type BindCase = (
    &'static str,
    Entity,
    ClipId,
    Binding,
    BindError,
    Vec<String>,
);

/// Everything a refused binding must leave alone.
#[derive(Debug, PartialEq)]
struct AnimSnapshot {
    entities: u32,
    graph: Vec<EntityState>,
    claims: Vec<(Entity, Entity)>,
    players: Vec<(Entity, Vec<StateSummary>, Vec<Entity>)>,
}

fn anim_snapshot(world: &World) -> AnimSnapshot {
    AnimSnapshot {
        entities: world.len(),
        graph: snapshot(world),
        claims: claims(world),
        players: players(world),
    }
}

fn edit_player(world: &World, player: Entity, f: impl FnOnce(&mut AnimationPlayer)) {
    f(&mut world.get::<&mut AnimationPlayer>(player).unwrap());
}

fn set_weight(world: &World, player: Entity, state: StateId, w: f32) {
    edit_player(world, player, |p| {
        p.state_mut(state).unwrap().playback.weight = w
    });
}

fn weight(world: &World, player: Entity, state: StateId) -> f32 {
    world
        .get::<&AnimationPlayer>(player)
        .unwrap()
        .state(state)
        .unwrap()
        .playback
        .weight
}

fn set_initial(world: &mut World, node: Entity, local: LocalTransform) {
    let mut n = world.node_mut(node).unwrap();
    n.set_local(local).unwrap();
    n.set_initial_state();
}

/// `nlerp(w, a, b)` along the shortest path, in f64.
fn nlerp_ref(w: f32, a: Quat, b: Quat) -> Quat {
    let (a, mut b) = (Vec4::from(a).as_dvec4(), Vec4::from(b).as_dvec4());
    if a.dot(b) < 0.0 {
        b = -b;
    }
    let w = f64::from(w);
    let v = (a * (1.0 - w) + b * w).normalize();
    Quat::from_vec4(v.as_vec4())
}

/// `slerp(w, I, b)` along the shortest path, in f64 (angles, not lerp).
fn slerp_from_identity_ref(w: f32, b: Quat) -> Quat {
    let mut b = Vec4::from(b).as_dvec4();
    if b.w < 0.0 {
        b = -b;
    }
    let theta = b.w.min(1.0).acos();
    let w = f64::from(w);
    let i = glam::DVec4::new(0.0, 0.0, 0.0, 1.0);
    let v = (i * ((1.0 - w) * theta).sin() + b * (w * theta).sin()) / theta.sin();
    Quat::from_vec4(v.as_vec4())
}

#[track_caller]
fn assert_local(world: &World, node: Entity, p: Vec3, q: Quat, s: Vec3, what: &str) {
    let l = stored_local(world, node);
    assert_vec3_near(l.translation, p, TOL, &format!("{what}: translation"));
    assert_quat_near(l.rotation, q, TOL, &format!("{what}: rotation"));
    assert_vec3_near(l.scale, s, TOL, &format!("{what}: scale"));
}

// ---------------------------------------------------------------------------
// Invalid bindings
// ---------------------------------------------------------------------------

#[test]
fn bind_clip_rejects_every_invalid_binding_and_changes_nothing() {
    let mut world = World::new();
    let r = rig(&mut world);
    // A second subtree with two nodes named "hips".
    let twins = named_node(&mut world, None, "twins", LocalTransform::IDENTITY);
    let twin_a = named_node(&mut world, Some(twins), "hips", LocalTransform::IDENTITY);
    let twin_b = named_node(&mut world, Some(twins), "hips", LocalTransform::IDENTITY);
    let not_a_node = world.spawn((Name::from("hips"),));
    let dead = world.spawn(());
    world.despawn(dead).unwrap();

    let mut library = ClipLibrary::new();
    let walk = library.add(moves("walk", &["hips", "knee"]));
    let wave = library.add(moves("wave", &["arm"]));
    let ghost = library.add(moves("ghost", &["nobody"]));
    let three = library.add(moves("three", &["hips", "knee", "arm"]));
    let gone = library.add(moves("gone", &["hips"]));
    library.remove(gone);

    let owner = world.spawn(());
    bind(
        &mut world,
        owner,
        &library,
        wave,
        r.root,
        ApplyMode::Relative,
    );
    let player = world.spawn(());

    let map = |pairs: &[(&str, Entity)]| {
        Binding::Map(
            pairs
                .iter()
                .map(|&(n, e)| (n.to_owned(), e))
                .collect::<HashMap<_, _>>(),
        )
    };
    let names = |root: Entity| Binding::Names { root };

    let cases: Vec<BindCase> = vec![
        (
            "dead player",
            dead,
            walk,
            names(r.root),
            BindError::NoSuchPlayer(dead),
            vec![format!("{dead:?}")],
        ),
        (
            "clip removed from the library",
            player,
            gone,
            names(r.root),
            BindError::UnknownClip(gone),
            vec![format!("{gone:?}")],
        ),
        (
            "root is not a node",
            player,
            walk,
            names(not_a_node),
            BindError::NotANode(not_a_node),
            vec![format!("{not_a_node:?}")],
        ),
        (
            "root is dead",
            player,
            walk,
            names(dead),
            BindError::NotANode(dead),
            vec![format!("{dead:?}")],
        ),
        (
            "no node has the name",
            player,
            ghost,
            names(r.root),
            BindError::MissingTarget {
                clip: "ghost".to_owned(),
                track: 0,
                target: "nobody".to_owned(),
            },
            vec!["`ghost`".into(), "track 0".into(), "`nobody`".into()],
        ),
        (
            "the name is outside the root's subtree",
            player,
            three,
            names(r.hips),
            BindError::MissingTarget {
                clip: "three".to_owned(),
                track: 2,
                target: "arm".to_owned(),
            },
            vec!["`three`".into(), "track 2".into(), "`arm`".into()],
        ),
        (
            "map without the track's name",
            player,
            walk,
            map(&[("hips", r.hips)]),
            BindError::MissingTarget {
                clip: "walk".to_owned(),
                track: 1,
                target: "knee".to_owned(),
            },
            vec!["`walk`".into(), "track 1".into(), "`knee`".into()],
        ),
        (
            "map to a non-node",
            player,
            walk,
            map(&[("hips", not_a_node), ("knee", r.knee)]),
            BindError::NotANode(not_a_node),
            vec![format!("{not_a_node:?}")],
        ),
        (
            "entity list with a dead entity",
            player,
            walk,
            Binding::Entities(vec![r.hips, dead]),
            BindError::NotANode(dead),
            vec![format!("{dead:?}")],
        ),
        (
            "two tracks on one node",
            player,
            walk,
            map(&[("hips", r.knee), ("knee", r.knee)]),
            BindError::SharedTarget {
                node: r.knee,
                tracks: [0, 1],
            },
            vec![format!("{:?}", r.knee), "0".into(), "1".into()],
        ),
        (
            "entity list of the wrong length",
            player,
            walk,
            Binding::Entities(vec![r.hips]),
            BindError::TrackCount {
                tracks: 2,
                given: 1,
            },
            vec!["2 tracks".into(), "1 entities".into()],
        ),
        (
            "entity list too long",
            player,
            walk,
            Binding::Entities(vec![r.hips, r.knee, r.arm]),
            BindError::TrackCount {
                tracks: 2,
                given: 3,
            },
            vec!["2 tracks".into(), "3 entities".into()],
        ),
        (
            "last target driven by another player",
            player,
            three,
            names(r.root),
            BindError::AlreadyAnimated {
                node: r.arm,
                by: owner,
            },
            vec![format!("{:?}", r.arm), format!("{owner:?}")],
        ),
    ];

    // Twice: once for a player entity without a player, once with one that
    // already plays a clip (no state may be added either way).
    for round in 0..2 {
        if round == 1 {
            let solo = named_node(&mut world, None, "solo", LocalTransform::IDENTITY);
            let solo_clip = library.add(moves("solo", &["solo"]));
            bind(
                &mut world,
                player,
                &library,
                solo_clip,
                solo,
                ApplyMode::Absolute,
            );
        }
        for (case, who, clip, binding, expected, words) in &cases {
            let before = anim_snapshot(&world);
            let err = bind_clip(
                &mut world,
                *who,
                &library,
                *clip,
                binding,
                ApplyMode::Relative,
            )
            .expect_err(case);
            assert_eq!(&err, expected, "round {round}: {case}");
            assert_eq!(
                anim_snapshot(&world),
                before,
                "round {round}: {case} changed the world"
            );
            if round == 0 {
                assert!(
                    world.get::<&AnimationPlayer>(player).is_err(),
                    "{case}: a player component was inserted"
                );
            }
            let text = err.to_string();
            for w in words {
                assert!(
                    text.contains(w.as_str()),
                    "{case}: {text:?} does not name {w:?}"
                );
            }
            let _: &dyn std::error::Error = &err;
        }
    }

    // Ambiguous names: the nodes are the two twins, in either order.
    let before = anim_snapshot(&world);
    let err = bind_clip(
        &mut world,
        player,
        &library,
        walk,
        &Binding::Names { root: twins },
        ApplyMode::Relative,
    )
    .unwrap_err();
    match &err {
        BindError::AmbiguousName { name, nodes } => {
            assert_eq!(name, "hips");
            let mut got = nodes.to_vec();
            got.sort_by_key(|e| e.to_bits());
            let mut want = vec![twin_a, twin_b];
            want.sort_by_key(|e| e.to_bits());
            assert_eq!(got, want);
        }
        other => panic!("expected AmbiguousName, got {other:?}"),
    }
    let text = err.to_string();
    for w in [
        "`hips`".to_owned(),
        format!("{twin_a:?}"),
        format!("{twin_b:?}"),
    ] {
        assert!(text.contains(w.as_str()), "{text:?} does not name {w:?}");
    }
    assert_eq!(anim_snapshot(&world), before);
}

#[test]
fn failed_binding_claims_none_of_the_targets_it_checked_first() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let wave = library.add(moves("wave", &["arm"]));
    let three = library.add(moves("three", &["hips", "knee", "arm"]));
    let owner = world.spawn(());
    bind(
        &mut world,
        owner,
        &library,
        wave,
        r.root,
        ApplyMode::Relative,
    );

    let player = world.spawn(());
    let err = bind_clip(
        &mut world,
        player,
        &library,
        three,
        &Binding::Names { root: r.root },
        ApplyMode::Relative,
    );
    assert_eq!(
        err,
        Err(BindError::AlreadyAnimated {
            node: r.arm,
            by: owner
        })
    );
    assert_eq!(claims(&world), [(r.arm, owner)]);
    assert!(world.get::<&AnimatedBy>(r.hips).is_err());
    assert!(world.get::<&AnimatedBy>(r.knee).is_err());
    assert!(world.get::<&AnimationPlayer>(player).is_err());
}

// ---------------------------------------------------------------------------
// Claims
// ---------------------------------------------------------------------------

#[test]
fn bind_clip_claims_every_target_and_adds_an_enabled_state_at_time_zero() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let walk = library.add(moves("walk", &["knee", "hips"]));
    let player = world.spawn(());
    let state = bind(
        &mut world,
        player,
        &library,
        walk,
        r.root,
        ApplyMode::Absolute,
    );

    assert_eq!(world.get::<&AnimatedBy>(r.knee).unwrap().get(), player);
    assert_eq!(world.get::<&AnimatedBy>(r.hips).unwrap().get(), player);
    assert!(
        world.get::<&AnimatedBy>(r.root).is_err(),
        "root has no track"
    );
    assert!(world.get::<&AnimatedBy>(r.arm).is_err());

    let p = world.get::<&AnimationPlayer>(player).unwrap();
    assert_eq!(p.states().len(), 1);
    let s = p.state(state).unwrap();
    assert_eq!(s.id(), state);
    assert_eq!(s.clip(), walk);
    assert!(s.is_enabled());
    assert_eq!(s.mode, ApplyMode::Absolute);
    assert_eq!(s.targets(), &[Some(r.knee), Some(r.hips)], "track order");
    assert_eq!(s.playback.time(), 0.0);
    assert!(s.playback.is_looping());
    assert_eq!(s.playback.weight, 1.0);
    assert_eq!(s.playback.speed, 1.0);
    assert_eq!(s.playback.length(), 1.0);
    let mut targets = p.targets().to_vec();
    targets.sort_by_key(|e| e.to_bits());
    let mut want = vec![r.knee, r.hips];
    want.sort_by_key(|e| e.to_bits());
    assert_eq!(targets, want);
    assert_eq!(p.blend, BlendMode::Cumulative);
}

#[test]
fn second_player_cannot_claim_a_node_another_player_drives() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let walk = library.add(moves("walk", &["hips"]));
    let other = library.add(moves("other", &["hips", "arm"]));
    let wave = library.add(moves("wave", &["arm"]));
    let first = world.spawn(());
    bind(
        &mut world,
        first,
        &library,
        walk,
        r.root,
        ApplyMode::Relative,
    );

    let second = world.spawn(());
    for (clip, mode) in [(walk, ApplyMode::Relative), (other, ApplyMode::Absolute)] {
        let err = bind_clip(
            &mut world,
            second,
            &library,
            clip,
            &Binding::Names { root: r.root },
            mode,
        );
        assert_eq!(
            err,
            Err(BindError::AlreadyAnimated {
                node: r.hips,
                by: first
            })
        );
    }
    let err = bind_clip(
        &mut world,
        second,
        &library,
        walk,
        &Binding::Entities(vec![r.hips]),
        ApplyMode::Relative,
    );
    assert_eq!(
        err,
        Err(BindError::AlreadyAnimated {
            node: r.hips,
            by: first
        })
    );
    assert_eq!(claims(&world), [(r.hips, first)]);
    // The second player can take nodes nobody drives.
    bind(
        &mut world,
        second,
        &library,
        wave,
        r.root,
        ApplyMode::Relative,
    );
    assert_eq!(world.get::<&AnimatedBy>(r.arm).unwrap().get(), second);
}

#[test]
fn one_player_may_bind_several_clips_on_the_same_node() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let a = library.add(moves("a", &["hips"]));
    let b = library.add(moves("b", &["hips", "knee"]));
    let player = world.spawn(());
    let sa = bind(&mut world, player, &library, a, r.root, ApplyMode::Relative);
    let sb = bind(&mut world, player, &library, b, r.root, ApplyMode::Relative);
    let sc = bind(&mut world, player, &library, a, r.root, ApplyMode::Absolute);
    assert!(sa != sb && sb != sc && sa != sc, "state ids are distinct");
    assert_eq!(claims(&world), {
        let mut v = vec![(r.hips, player), (r.knee, player)];
        v.sort_by_key(|(e, _)| e.to_bits());
        v
    });
    let p = world.get::<&AnimationPlayer>(player).unwrap();
    let ids: Vec<StateId> = p.states().iter().map(|s| s.id()).collect();
    assert_eq!(ids, [sa, sb, sc], "states in bind order");
}

#[test]
fn unbind_clip_releases_only_the_nodes_no_other_state_drives() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let a = library.add(moves("a", &["hips"]));
    let b = library.add(moves("b", &["hips", "knee"]));
    let player = world.spawn(());
    let sa = bind(&mut world, player, &library, a, r.root, ApplyMode::Relative);
    let sb = bind(&mut world, player, &library, b, r.root, ApplyMode::Relative);

    let removed = unbind_clip(&mut world, player, sb).expect("state sb");
    assert_eq!(removed.id(), sb);
    assert_eq!(removed.clip(), b);
    assert_eq!(
        claims(&world),
        [(r.hips, player)],
        "hips still driven by sa"
    );
    assert!(
        world
            .get::<&AnimationPlayer>(player)
            .unwrap()
            .state(sb)
            .is_none()
    );
    assert!(
        unbind_clip(&mut world, player, sb).is_none(),
        "already unbound"
    );

    // Another player can now take the knee, not the hips.
    let other = world.spawn(());
    let knee_only = library.add(moves("k", &["knee"]));
    bind(
        &mut world,
        other,
        &library,
        knee_only,
        r.root,
        ApplyMode::Relative,
    );
    assert_eq!(
        bind_clip(
            &mut world,
            other,
            &library,
            a,
            &Binding::Names { root: r.root },
            ApplyMode::Relative
        ),
        Err(BindError::AlreadyAnimated {
            node: r.hips,
            by: player
        })
    );

    unbind_clip(&mut world, player, sa).expect("state sa");
    assert!(world.get::<&AnimatedBy>(r.hips).is_err());
    bind(&mut world, other, &library, a, r.root, ApplyMode::Relative);
    assert_eq!(world.get::<&AnimatedBy>(r.hips).unwrap().get(), other);
    // Unknown player: nothing.
    assert!(unbind_clip(&mut world, r.root, sa).is_none());
}

#[test]
fn remove_player_releases_every_claim() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let a = library.add(moves("a", &["hips", "arm"]));
    let b = library.add(moves("b", &["knee"]));
    let player = world.spawn(());
    let other = world.spawn(());
    bind(&mut world, player, &library, a, r.root, ApplyMode::Relative);
    bind(&mut world, other, &library, b, r.root, ApplyMode::Relative);

    let removed = remove_player(&mut world, player).expect("had a player");
    assert_eq!(removed.states().len(), 1);
    assert_eq!(
        claims(&world),
        [(r.knee, other)],
        "only the other player's claim is left"
    );
    assert!(world.get::<&AnimationPlayer>(player).is_err());
    assert!(world.contains(player), "the entity itself stays");
    assert!(remove_player(&mut world, player).is_none());
    bind(&mut world, other, &library, a, r.root, ApplyMode::Relative);
}

#[test]
fn release_stale_claims_frees_the_nodes_of_a_player_despawned_with_plain_hecs() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let a = library.add(moves("a", &["hips", "knee"]));
    let b = library.add(moves("b", &["arm"]));
    let gone = world.spawn(());
    let stripped = world.spawn(());
    let alive = world.spawn(());
    bind(&mut world, gone, &library, a, r.root, ApplyMode::Relative);
    bind(
        &mut world,
        stripped,
        &library,
        b,
        r.root,
        ApplyMode::Relative,
    );
    let root_clip = library.add(moves("r", &["root"]));
    bind(
        &mut world,
        alive,
        &library,
        root_clip,
        r.root,
        ApplyMode::Relative,
    );

    world.despawn(gone).unwrap();
    world.remove_one::<AnimationPlayer>(stripped).unwrap();
    // Plain hecs leaves the claims behind.
    assert_eq!(claims(&world).len(), 4);

    assert_eq!(release_stale_claims(&mut world), 3);
    assert_eq!(claims(&world), [(r.root, alive)]);
    assert_eq!(release_stale_claims(&mut world), 0, "nothing left to sweep");
}

#[test]
fn bind_clip_takes_over_a_claim_whose_player_is_gone() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let a = library.add(moves("a", &["hips"]));
    let gone = world.spawn(());
    bind(&mut world, gone, &library, a, r.root, ApplyMode::Relative);
    world.despawn(gone).unwrap();

    let player = world.spawn(());
    bind(&mut world, player, &library, a, r.root, ApplyMode::Relative);
    assert_eq!(claims(&world), [(r.hips, player)]);
}

#[test]
fn scene_update_sweeps_stale_claims_when_the_players_change() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut scene = Scene::new();
    let a = scene.clips.add(moves("a", &["hips", "knee"]));
    let b = scene.clips.add(moves("b", &["arm"]));
    let first = world.spawn(());
    let second = world.spawn(());
    bind(
        &mut world,
        first,
        &scene.clips,
        a,
        r.root,
        ApplyMode::Relative,
    );
    bind(
        &mut world,
        second,
        &scene.clips,
        b,
        r.root,
        ApplyMode::Relative,
    );

    assert_eq!(scene.update(&mut world, 0.1).stale_claims_released, 0);
    assert_eq!(scene.update(&mut world, 0.1).stale_claims_released, 0);

    world.despawn(first).unwrap();
    let report = scene.update(&mut world, 0.1);
    assert_eq!(report.stale_claims_released, 2);
    assert_eq!(claims(&world), [(r.arm, second)]);

    // A player component removed with plain hecs is a change too.
    world.remove_one::<AnimationPlayer>(second).unwrap();
    assert_eq!(scene.update(&mut world, 0.1).stale_claims_released, 1);
    assert!(claims(&world).is_empty());
    assert_eq!(scene.update(&mut world, 0.1).stale_claims_released, 0);
}

#[test]
fn claims_survive_unrelated_edits() {
    struct Tag;
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let a = library.add(moves("a", &["hips", "knee"]));
    let player = world.spawn(());
    bind(&mut world, player, &library, a, r.root, ApplyMode::Absolute);
    let mut expected = vec![(r.hips, player), (r.knee, player)];
    expected.sort_by_key(|(e, _)| e.to_bits());

    let mut cache = TransformCache::new();
    world.insert_one(r.hips, Tag).unwrap(); // moves hips to another archetype
    assert_eq!(claims(&world), expected, "after adding a component");
    world.set_parent(r.knee, r.arm).unwrap();
    assert_eq!(claims(&world), expected, "after re-parenting");
    world.set_parent_keep_world(r.hips, r.arm).unwrap();
    assert_eq!(claims(&world), expected, "after re-parenting keeping world");
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(claims(&world), expected, "after propagation");
    world
        .node_mut(r.hips)
        .unwrap()
        .translate(Vec3::X, TransformSpace::World)
        .unwrap();
    world.remove_one::<Tag>(r.hips).unwrap();
    world.insert_one(player, Tag).unwrap(); // moves the player too
    world.despawn_node(r.root).unwrap(); // unrelated node
    assert_eq!(claims(&world), expected, "after more edits");

    // Still exclusive, and still driven: the sample lands on the nodes.
    let other = world.spawn(());
    assert_eq!(
        bind_clip(
            &mut world,
            other,
            &library,
            a,
            &Binding::Entities(vec![r.hips, r.knee]),
            ApplyMode::Absolute
        ),
        Err(BindError::AlreadyAnimated {
            node: r.hips,
            by: player
        })
    );
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    let report = sample(&mut world, &library);
    assert!(report.events.is_empty(), "{:?}", report.events);
    assert_eq!(
        stored_local(&world, r.hips).translation,
        Vec3::new(0.5, 1.0, 1.5)
    );
    assert_eq!(
        stored_local(&world, r.knee).translation,
        Vec3::new(0.5, 1.0, 1.5)
    );
    propagate_transforms(&mut world, &mut cache);
    assert_eq!(claims(&world), expected, "after animating and propagating");
}

// ---------------------------------------------------------------------------
// Binding by names, map, entities
// ---------------------------------------------------------------------------

#[test]
fn binding_by_names_searches_the_root_and_its_whole_subtree_only() {
    let mut world = World::new();
    let r = rig(&mut world);
    // Another "knee" outside the rig: not ambiguous, not used.
    let stray = named_node(&mut world, None, "knee", LocalTransform::IDENTITY);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("c", &["root", "knee", "arm"]));
    let player = world.spawn(());
    let s = bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    let p = world.get::<&AnimationPlayer>(player).unwrap();
    assert_eq!(
        p.state(s).unwrap().targets(),
        &[Some(r.root), Some(r.knee), Some(r.arm)],
        "the root itself and a grandchild are found"
    );
    drop(p);
    assert!(world.get::<&AnimatedBy>(stray).is_err());
}

#[test]
fn binding_by_names_ignores_duplicate_names_no_track_targets() {
    // BindError::AmbiguousName: "Two nodes under the root carry the track's
    // target name" — a duplicate that no track asks for is not ambiguous.
    let mut world = World::new();
    let r = rig(&mut world);
    named_node(&mut world, Some(r.arm), "finger", LocalTransform::IDENTITY);
    named_node(&mut world, Some(r.arm), "finger", LocalTransform::IDENTITY);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("c", &["hips"]));
    let player = world.spawn(());
    let result = bind_clip(
        &mut world,
        player,
        &library,
        clip,
        &Binding::Names { root: r.root },
        ApplyMode::Absolute,
    );
    assert!(result.is_ok(), "{result:?}");
    assert_eq!(claims(&world), [(r.hips, player)]);
}

#[test]
fn binding_by_map_and_by_entity_list_uses_the_given_nodes() {
    let mut world = World::new();
    let r = rig(&mut world);
    let unnamed = world.spawn_node(LocalTransform::IDENTITY);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("c", &["hips", "knee"]));

    let by_map = world.spawn(());
    let map: HashMap<String, Entity> =
        [("hips".to_owned(), r.arm), ("knee".to_owned(), unnamed)].into();
    let s = bind_clip(
        &mut world,
        by_map,
        &library,
        clip,
        &Binding::Map(map),
        ApplyMode::Absolute,
    )
    .unwrap();
    assert_eq!(
        world
            .get::<&AnimationPlayer>(by_map)
            .unwrap()
            .state(s)
            .unwrap()
            .targets(),
        &[Some(r.arm), Some(unnamed)],
        "names in the map, not on the nodes, decide"
    );

    let by_list = world.spawn(());
    let s = bind_clip(
        &mut world,
        by_list,
        &library,
        clip,
        &Binding::Entities(vec![r.knee, r.hips]),
        ApplyMode::Absolute,
    )
    .unwrap();
    assert_eq!(
        world
            .get::<&AnimationPlayer>(by_list)
            .unwrap()
            .state(s)
            .unwrap()
            .targets(),
        &[Some(r.knee), Some(r.hips)],
        "one node per track, in track order"
    );
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    sample(&mut world, &library);
    assert_eq!(
        stored_local(&world, r.arm).translation,
        Vec3::new(0.5, 1.0, 1.5)
    );
    assert_eq!(
        stored_local(&world, r.knee).translation,
        Vec3::new(0.5, 1.0, 1.5)
    );
}

// ---------------------------------------------------------------------------
// Relative mode
// ---------------------------------------------------------------------------

#[test]
fn relative_mode_resets_to_the_initial_state_then_adds_the_weighted_delta() {
    let p0 = Vec3::new(1.0, 2.0, 3.0);
    let q0 = Quat::from_rotation_x(0.3);
    let s0 = Vec3::new(1.0, 2.0, 0.5);
    let dp = Vec3::new(0.0, 4.0, -2.0);
    let dq = Quat::from_rotation_y(deg(90.0));
    let ds = Vec3::new(2.0, 3.0, 0.5);
    for mode in [RotationMode::Nlerp, RotationMode::Slerp] {
        for w in [1.0f32, 0.5, 0.25] {
            let mut world = World::new();
            let r = rig(&mut world);
            set_initial(&mut world, r.hips, LocalTransform::new(p0, q0, s0));
            // The current pose differs from the initial state.
            world
                .node_mut(r.hips)
                .unwrap()
                .set_local(LocalTransform::new(
                    Vec3::splat(9.0),
                    Quat::from_rotation_z(1.0),
                    Vec3::ONE,
                ))
                .unwrap();
            let mut library = ClipLibrary::new();
            let clip = library.add(constant("d", "hips", Some(dp), Some(dq), Some(ds), mode));
            let player = world.spawn(());
            let s = bind(
                &mut world,
                player,
                &library,
                clip,
                r.root,
                ApplyMode::Relative,
            );
            set_weight(&world, player, s, w);
            sample(&mut world, &library);

            let wq = match mode {
                RotationMode::Nlerp => nlerp_ref(w, Quat::IDENTITY, dq),
                RotationMode::Slerp => slerp_from_identity_ref(w, dq),
            };
            let what = format!("{mode:?} w = {w}");
            assert_local(
                &world,
                r.hips,
                // In parent space: not rotated by q0.
                p0 + w * dp,
                hamilton(q0, wq),
                s0 * (Vec3::ONE + (ds - Vec3::ONE) * w),
                &what,
            );
        }
    }
    // Nlerp and slerp weights differ measurably at w = 0.25 for 90°.
    let n = nlerp_ref(0.25, Quat::IDENTITY, dq);
    let s = slerp_from_identity_ref(0.25, dq);
    assert!(
        n.angle_between(s) > 1e-3,
        "the two modes are distinguishable"
    );
}

#[test]
fn relative_mode_starts_from_the_initial_state_every_frame() {
    let mut world = World::new();
    let r = rig(&mut world);
    let initial = LocalTransform::new(
        Vec3::new(0.0, 1.0, 0.0),
        Quat::from_rotation_y(0.2),
        Vec3::ONE,
    );
    set_initial(&mut world, r.hips, initial);
    let mut library = ClipLibrary::new();
    let clip = library.add(constant(
        "d",
        "hips",
        Some(Vec3::X),
        Some(Quat::from_rotation_x(0.5)),
        Some(Vec3::splat(2.0)),
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Relative,
    );
    let expected = LocalTransform::new(
        Vec3::new(1.0, 1.0, 0.0),
        hamilton(initial.rotation, Quat::from_rotation_x(0.5)),
        Vec3::splat(2.0),
    );
    for frame in 0..3 {
        sample(&mut world, &library);
        let l = stored_local(&world, r.hips);
        assert_local(
            &world,
            r.hips,
            expected.translation,
            expected.rotation,
            expected.scale,
            &format!("frame {frame}"),
        );
        // A user edit in between is overwritten by the reset.
        world
            .node_mut(r.hips)
            .unwrap()
            .set_local(LocalTransform::new(
                l.translation * 3.0,
                Quat::from_rotation_z(2.0),
                Vec3::splat(5.0),
            ))
            .unwrap();
    }
}

#[test]
fn relative_track_without_a_channel_leaves_that_field_at_the_initial_state() {
    let mut world = World::new();
    let r = rig(&mut world);
    let initial = LocalTransform::new(Vec3::Y, Quat::from_rotation_x(0.4), Vec3::splat(1.5));
    set_initial(&mut world, r.hips, initial);
    world
        .node_mut(r.hips)
        .unwrap()
        .set_local(LocalTransform::new(
            Vec3::ZERO,
            Quat::from_rotation_y(2.0),
            Vec3::splat(3.0),
        ))
        .unwrap();
    let mut library = ClipLibrary::new();
    let clip = library.add(constant(
        "t",
        "hips",
        Some(Vec3::Z),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Relative,
    );
    sample(&mut world, &library);
    assert_local(
        &world,
        r.hips,
        Vec3::Y + Vec3::Z,
        initial.rotation,
        initial.scale,
        "translation-only track",
    );
}

#[test]
fn relative_states_accumulate_in_enable_order() {
    let p0 = Vec3::new(0.5, 0.0, -1.0);
    let q0 = Quat::from_rotation_z(0.3);
    let s0 = Vec3::new(1.0, 2.0, 1.0);
    let (pa, qa, sa) = (
        Vec3::X,
        Quat::from_rotation_x(deg(90.0)),
        Vec3::new(2.0, 1.0, 1.0),
    );
    let (pb, qb, sb) = (
        Vec3::Y * 2.0,
        Quat::from_rotation_y(deg(90.0)),
        Vec3::new(1.0, 3.0, 0.5),
    );
    let mut world = World::new();
    let r = rig(&mut world);
    set_initial(&mut world, r.hips, LocalTransform::new(p0, q0, s0));
    let mut library = ClipLibrary::new();
    let a = library.add(constant(
        "a",
        "hips",
        Some(pa),
        Some(qa),
        Some(sa),
        RotationMode::Nlerp,
    ));
    let b = library.add(constant(
        "b",
        "hips",
        Some(pb),
        Some(qb),
        Some(sb),
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    let state_a = bind(&mut world, player, &library, a, r.root, ApplyMode::Relative);
    let state_b = bind(&mut world, player, &library, b, r.root, ApplyMode::Relative);

    sample(&mut world, &library);
    let ab = hamilton(hamilton(q0, qa), qb);
    assert_local(&world, r.hips, p0 + pa + pb, ab, s0 * sa * sb, "a then b");

    // Re-enabling a puts it last: b then a. Rotations do not commute.
    edit_player(&world, player, |p| {
        assert!(p.set_enabled(state_a, false));
        assert!(p.set_enabled(state_a, true));
    });
    sample(&mut world, &library);
    let ba = hamilton(hamilton(q0, qb), qa);
    assert!(ab.angle_between(ba) > 0.5, "the order is observable");
    assert_local(&world, r.hips, p0 + pa + pb, ba, s0 * sa * sb, "b then a");

    // Enabling an already enabled state does not move it.
    edit_player(&world, player, |p| assert!(p.set_enabled(state_b, true)));
    sample(&mut world, &library);
    assert_local(
        &world,
        r.hips,
        p0 + pa + pb,
        ba,
        s0 * sa * sb,
        "b then a, still",
    );

    // Weighted: each delta with its own weight, in the same order.
    set_weight(&world, player, state_a, 0.5);
    set_weight(&world, player, state_b, 0.25);
    sample(&mut world, &library);
    let wa = nlerp_ref(0.5, Quat::IDENTITY, qa);
    let wb = nlerp_ref(0.25, Quat::IDENTITY, qb);
    assert_local(
        &world,
        r.hips,
        p0 + 0.5 * pa + 0.25 * pb,
        hamilton(hamilton(q0, wb), wa),
        s0 * (Vec3::ONE + (sa - Vec3::ONE) * 0.5) * (Vec3::ONE + (sb - Vec3::ONE) * 0.25),
        "weighted b then a",
    );
    // Unknown state: false.
    let gone = bind(&mut world, player, &library, a, r.root, ApplyMode::Relative);
    unbind_clip(&mut world, player, gone).unwrap();
    edit_player(&world, player, |p| assert!(!p.set_enabled(gone, true)));
}

// ---------------------------------------------------------------------------
// Absolute mode
// ---------------------------------------------------------------------------

#[test]
fn absolute_mode_replaces_only_the_channels_the_track_has() {
    let mut world = World::new();
    let r = rig(&mut world);
    set_initial(
        &mut world,
        r.hips,
        LocalTransform::new(
            Vec3::splat(7.0),
            Quat::from_rotation_x(1.0),
            Vec3::splat(4.0),
        ),
    );
    let current = LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        Quat::from_rotation_y(0.7),
        Vec3::new(1.0, 2.0, 3.0),
    );
    world.node_mut(r.hips).unwrap().set_local(current).unwrap();
    world.node_mut(r.knee).unwrap().set_local(current).unwrap();
    let mut library = ClipLibrary::new();
    let t_only = library.add(constant(
        "t",
        "hips",
        Some(Vec3::new(-1.0, 0.0, 5.0)),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let rs = library.add(constant(
        "rs",
        "knee",
        None,
        Some(Quat::from_rotation_z(0.25)),
        Some(Vec3::splat(0.5)),
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    bind(
        &mut world,
        player,
        &library,
        t_only,
        r.root,
        ApplyMode::Absolute,
    );
    let other = world.spawn(());
    bind(&mut world, other, &library, rs, r.root, ApplyMode::Absolute);
    sample(&mut world, &library);
    assert_local(
        &world,
        r.hips,
        Vec3::new(-1.0, 0.0, 5.0),
        current.rotation,
        current.scale,
        "translation track",
    );
    assert_local(
        &world,
        r.knee,
        current.translation,
        Quat::from_rotation_z(0.25),
        Vec3::splat(0.5),
        "rotation and scale track",
    );
}

#[test]
fn absolute_weight_below_one_blends_from_the_initial_transform() {
    let rest = LocalTransform::new(
        Vec3::new(2.0, 0.0, -2.0),
        Quat::from_rotation_x(0.5),
        Vec3::new(1.0, 2.0, 4.0),
    );
    let v = Vec3::new(-2.0, 4.0, 6.0);
    // The key in the other hemisphere: blending takes the short way.
    let q = -Quat::from_rotation_y(deg(60.0));
    let s = Vec3::new(3.0, 1.0, 0.5);
    for w in [0.0f32, 0.25, 0.5, 0.9] {
        let mut world = World::new();
        let r = rig(&mut world);
        set_initial(&mut world, r.hips, rest);
        world
            .node_mut(r.hips)
            .unwrap()
            .set_local(LocalTransform::new(
                Vec3::splat(50.0),
                Quat::from_rotation_z(2.0),
                Vec3::splat(9.0),
            ))
            .unwrap();
        let mut library = ClipLibrary::new();
        let clip = library.add(constant(
            "c",
            "hips",
            Some(v),
            Some(q),
            Some(s),
            RotationMode::Slerp,
        ));
        let player = world.spawn(());
        let st = bind(
            &mut world,
            player,
            &library,
            clip,
            r.root,
            ApplyMode::Absolute,
        );
        set_weight(&world, player, st, w);
        sample(&mut world, &library);
        assert_local(
            &world,
            r.hips,
            w * v + (1.0 - w) * rest.translation,
            nlerp_ref(w, rest.rotation, q),
            w * s + (1.0 - w) * rest.scale,
            &format!("w = {w}"),
        );
    }
}

// ---------------------------------------------------------------------------
// Blending several states
// ---------------------------------------------------------------------------

/// Two constant states `a` and `b` on `hips` with weights `wa`, `wb`.
fn two_states(
    blend: BlendMode,
    mode: ApplyMode,
    (wa, wb): (f32, f32),
    a: (Option<Vec3>, Option<Quat>),
    b: (Option<Vec3>, Option<Quat>),
    rest: LocalTransform,
) -> LocalTransform {
    let mut world = World::new();
    let r = rig(&mut world);
    set_initial(&mut world, r.hips, rest);
    let mut library = ClipLibrary::new();
    let ca = library.add(constant("a", "hips", a.0, a.1, None, RotationMode::Nlerp));
    let cb = library.add(constant("b", "hips", b.0, b.1, None, RotationMode::Nlerp));
    let player = world.spawn(());
    let sa = bind(&mut world, player, &library, ca, r.root, mode);
    let sb = bind(&mut world, player, &library, cb, r.root, mode);
    edit_player(&world, player, |p| p.blend = blend);
    set_weight(&world, player, sa, wa);
    set_weight(&world, player, sb, wb);
    sample(&mut world, &library);
    stored_local(&world, r.hips)
}

#[test]
fn cumulative_blending_uses_the_weights_as_given_even_over_one() {
    let rest = LocalTransform::new(Vec3::new(1.0, 1.0, 1.0), Quat::IDENTITY, Vec3::ONE);
    let (va, vb) = (Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 8.0, 0.0));
    let l = two_states(
        BlendMode::Cumulative,
        ApplyMode::Absolute,
        (0.75, 0.75),
        (Some(va), None),
        (Some(vb), None),
        rest,
    );
    assert_vec3_near(
        l.translation,
        0.75 * va + 0.75 * vb + (1.0 - 1.5) * rest.translation,
        TOL,
        "absolute: Σwv + (1 − Σw)·rest",
    );
    let l = two_states(
        BlendMode::Cumulative,
        ApplyMode::Relative,
        (0.75, 0.75),
        (Some(va), None),
        (Some(vb), None),
        rest,
    );
    assert_vec3_near(
        l.translation,
        rest.translation + 0.75 * va + 0.75 * vb,
        TOL,
        "relative",
    );
}

#[test]
fn average_blending_divides_the_weights_by_their_sum_over_one() {
    let rest = LocalTransform::new(
        Vec3::new(1.0, 1.0, 1.0),
        Quat::from_rotation_x(0.2),
        Vec3::ONE,
    );
    let (va, vb) = (Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 8.0, 0.0));
    let (qa, qb) = (Quat::from_rotation_y(0.5), Quat::from_rotation_z(1.0));
    let l = two_states(
        BlendMode::Average,
        ApplyMode::Absolute,
        (0.75, 0.75),
        (Some(va), Some(qa)),
        (Some(vb), Some(qb)),
        rest,
    );
    assert_vec3_near(
        l.translation,
        0.5 * va + 0.5 * vb,
        TOL,
        "absolute translation",
    );
    let expected = (0.5 * Vec4::from(qa) + 0.5 * Vec4::from(qb)).normalize();
    assert_quat_near(
        l.rotation,
        Quat::from_vec4(expected),
        TOL,
        "absolute rotation",
    );

    let l = two_states(
        BlendMode::Average,
        ApplyMode::Relative,
        (0.75, 0.75),
        (Some(va), None),
        (Some(vb), None),
        rest,
    );
    assert_vec3_near(
        l.translation,
        rest.translation + 0.5 * va + 0.5 * vb,
        TOL,
        "relative",
    );

    // At or under 1 the weights are used as given.
    let l = two_states(
        BlendMode::Average,
        ApplyMode::Absolute,
        (0.25, 0.5),
        (Some(va), None),
        (Some(vb), None),
        rest,
    );
    assert_vec3_near(
        l.translation,
        0.25 * va + 0.5 * vb + 0.25 * rest.translation,
        TOL,
        "absolute under 1",
    );
}

#[test]
fn average_blending_of_one_state_caps_its_weight_at_one() {
    let mut world = World::new();
    let r = rig(&mut world);
    set_initial(
        &mut world,
        r.hips,
        LocalTransform::from_translation(Vec3::ONE),
    );
    let mut library = ClipLibrary::new();
    let c = library.add(constant(
        "a",
        "hips",
        Some(Vec3::new(3.0, 0.0, 0.0)),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    let s = bind(&mut world, player, &library, c, r.root, ApplyMode::Absolute);
    set_weight(&world, player, s, 2.0);
    sample(&mut world, &library);
    assert_vec3_near(
        stored_local(&world, r.hips).translation,
        2.0 * Vec3::new(3.0, 0.0, 0.0) - Vec3::ONE,
        TOL,
        "cumulative: 2v − rest",
    );
    edit_player(&world, player, |p| p.blend = BlendMode::Average);
    sample(&mut world, &library);
    assert_vec3_near(
        stored_local(&world, r.hips).translation,
        Vec3::new(3.0, 0.0, 0.0),
        TOL,
        "average: w / Σw = 1",
    );
}

#[test]
fn average_blending_normalises_each_channel_separately() {
    // BlendMode::Average: "Per node and channel, weights are divided by
    // their sum when it exceeds 1." State a has only a translation, b only a
    // rotation: each channel's sum is 1, so neither is scaled down.
    let rest = LocalTransform::new(Vec3::ONE, Quat::from_rotation_x(0.2), Vec3::ONE);
    let va = Vec3::new(4.0, 0.0, 0.0);
    let qb = Quat::from_rotation_y(deg(90.0));
    for mode in [ApplyMode::Absolute, ApplyMode::Relative] {
        let l = two_states(
            BlendMode::Average,
            mode,
            (1.0, 1.0),
            (Some(va), None),
            (None, Some(qb)),
            rest,
        );
        let (p, q) = match mode {
            ApplyMode::Absolute => (va, qb),
            ApplyMode::Relative => (rest.translation + va, hamilton(rest.rotation, qb)),
        };
        assert_vec3_near(l.translation, p, TOL, &format!("{mode:?} translation"));
        assert_quat_near(l.rotation, q, TOL, &format!("{mode:?} rotation"));
    }
}

// ---------------------------------------------------------------------------
// Cross-fades
// ---------------------------------------------------------------------------

#[test]
fn cross_fade_moves_the_weight_over_the_duration_then_disables_the_source() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let (va, vb) = (Vec3::new(4.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 8.0));
    let ca = library.add(constant(
        "a",
        "hips",
        Some(va),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let cb = library.add(constant(
        "b",
        "hips",
        Some(vb),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    let a = bind(
        &mut world,
        player,
        &library,
        ca,
        r.root,
        ApplyMode::Absolute,
    );
    let b = bind(
        &mut world,
        player,
        &library,
        cb,
        r.root,
        ApplyMode::Absolute,
    );
    edit_player(&world, player, |p| {
        assert!(p.set_enabled(b, false));
        assert!(!p.cross_fade(a, a, 1.0), "same state");
        assert!(p.cross_fade(a, b, 1.0));
        assert!(p.state(b).unwrap().is_enabled(), "to is enabled at once");
        assert_eq!(p.state(b).unwrap().playback.weight, 0.0);
        assert_eq!(p.state(a).unwrap().playback.weight, 1.0);
        assert!(p.is_fading(a) && p.is_fading(b));
    });

    let mut events = Vec::new();
    let mut elapsed = 0.0;
    for dt in [0.25f32, 0.5] {
        advance_players(&mut world, &library, dt, &mut events);
        elapsed += dt;
        assert_eq!(
            weight(&world, player, a),
            1.0 - elapsed,
            "from after {elapsed}"
        );
        assert_eq!(weight(&world, player, b), elapsed, "to after {elapsed}");
        sample(&mut world, &library);
        assert_vec3_near(
            stored_local(&world, r.hips).translation,
            (1.0 - elapsed) * va + elapsed * vb,
            TOL,
            &format!("blend after {elapsed}"),
        );
    }
    advance_players(&mut world, &library, 0.5, &mut events);
    {
        let p = world.get::<&AnimationPlayer>(player).unwrap();
        assert!(
            !p.state(a).unwrap().is_enabled(),
            "from disabled at the end"
        );
        assert_eq!(
            p.state(a).unwrap().playback.weight,
            1.0,
            "from's weight restored"
        );
        assert_eq!(p.state(b).unwrap().playback.weight, 1.0);
        assert!(p.state(b).unwrap().is_enabled());
        assert!(!p.is_fading(a) && !p.is_fading(b));
    }
    sample(&mut world, &library);
    assert_vec3_near(
        stored_local(&world, r.hips).translation,
        vb,
        TOL,
        "after the fade",
    );
}

#[test]
fn cross_fade_rises_to_the_source_weight_and_zero_duration_switches_at_once() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let ca = library.add(constant(
        "a",
        "hips",
        Some(Vec3::X),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let cb = library.add(constant(
        "b",
        "hips",
        Some(Vec3::Y),
        None,
        None,
        RotationMode::Nlerp,
    ));
    let player = world.spawn(());
    let a = bind(
        &mut world,
        player,
        &library,
        ca,
        r.root,
        ApplyMode::Absolute,
    );
    let b = bind(
        &mut world,
        player,
        &library,
        cb,
        r.root,
        ApplyMode::Absolute,
    );
    set_weight(&world, player, a, 0.5);
    edit_player(&world, player, |p| {
        p.set_enabled(b, false);
        assert!(p.cross_fade(a, b, 2.0));
    });
    let mut events = Vec::new();
    advance_players(&mut world, &library, 1.0, &mut events);
    assert_eq!(weight(&world, player, a), 0.25);
    assert_eq!(weight(&world, player, b), 0.25);
    advance_players(&mut world, &library, 1.0, &mut events);
    assert_eq!(weight(&world, player, b), 0.5, "rises to from's weight");
    assert_eq!(weight(&world, player, a), 0.5, "from's weight restored");

    // Back at once.
    edit_player(&world, player, |p| {
        assert!(p.cross_fade(b, a, 0.0));
        assert!(p.state(a).unwrap().is_enabled());
        assert!(!p.state(b).unwrap().is_enabled());
        assert_eq!(p.state(a).unwrap().playback.weight, 0.5);
        assert!(!p.is_fading(a));
    });
    // An unknown state refuses.
    let gone = bind(
        &mut world,
        player,
        &library,
        ca,
        r.root,
        ApplyMode::Absolute,
    );
    unbind_clip(&mut world, player, gone).unwrap();
    edit_player(&world, player, |p| assert!(!p.cross_fade(a, gone, 1.0)));
}

// ---------------------------------------------------------------------------
// Edges: nothing enabled, vanished nodes, removed clips
// ---------------------------------------------------------------------------

#[test]
fn node_whose_player_has_no_enabled_state_keeps_its_last_pose() {
    let mut world = World::new();
    let r = rig(&mut world);
    set_initial(
        &mut world,
        r.hips,
        LocalTransform::from_translation(Vec3::Y),
    );
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("m", &["hips"]));
    let player = world.spawn(());
    let s = bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Relative,
    );
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    sample(&mut world, &library);
    let posed = stored_local(&world, r.hips);
    assert_eq!(posed.translation, Vec3::new(0.5, 2.0, 1.5));

    edit_player(&world, player, |p| assert!(p.set_enabled(s, false)));
    advance_players(&mut world, &library, 0.25, &mut events);
    let report = sample(&mut world, &library);
    assert_eq!(report.nodes_written, 0);
    assert_eq!(
        stored_local(&world, r.hips),
        posed,
        "not reset to the initial state"
    );
    // A user edit is kept too.
    let edited = LocalTransform::from_translation(Vec3::splat(-3.0));
    world.node_mut(r.hips).unwrap().set_local(edited).unwrap();
    sample(&mut world, &library);
    assert_eq!(stored_local(&world, r.hips), edited);
}

#[test]
fn disabling_a_state_stops_it_contributing() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("m", &["hips"]));
    let player = world.spawn(());
    let s = bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    let before = stored_local(&world, r.hips);
    edit_player(&world, player, |p| {
        assert!(p.set_enabled(s, false));
    });
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    let report = sample(&mut world, &library);
    assert_eq!(report.nodes_written, 0);
    assert_eq!(stored_local(&world, r.hips), before);
}

#[test]
fn despawned_target_node_is_skipped_and_reported() {
    for states in [1, 2] {
        let mut world = World::new();
        let r = rig(&mut world);
        let mut library = ClipLibrary::new();
        let clip = library.add(moves("m", &["hips", "knee"]));
        let player = world.spawn(());
        let s = bind(
            &mut world,
            player,
            &library,
            clip,
            r.root,
            ApplyMode::Absolute,
        );
        if states == 2 {
            // Two equal states averaged: the same pose, through the
            // several-states path.
            bind(
                &mut world,
                player,
                &library,
                clip,
                r.root,
                ApplyMode::Absolute,
            );
            edit_player(&world, player, |p| p.blend = BlendMode::Average);
        }
        world.despawn(r.knee).unwrap();

        let mut events = Vec::new();
        advance_players(&mut world, &library, 0.5, &mut events);
        let report = sample(&mut world, &library);
        assert_eq!(
            report.events,
            [SampleEvent::TargetMissing {
                player,
                node: r.knee
            }],
            "{states} state(s)"
        );
        assert_eq!(
            stored_local(&world, r.hips).translation,
            Vec3::new(0.5, 1.0, 1.5),
            "{states} state(s): the other node is still driven"
        );
        {
            let p = world.get::<&AnimationPlayer>(player).unwrap();
            assert_eq!(p.state(s).unwrap().targets(), &[Some(r.hips), None]);
            assert_eq!(p.targets(), &[r.hips]);
        }
        // Reported once; later frames run without it.
        advance_players(&mut world, &library, 0.25, &mut events);
        let report = sample(&mut world, &library);
        assert!(report.events.is_empty(), "{:?}", report.events);
        assert_eq!(
            stored_local(&world, r.hips).translation,
            Vec3::new(0.75, 1.5, 2.25)
        );
    }

    // Through Scene::update, with the graph's own despawn.
    let mut world = World::new();
    let r = rig(&mut world);
    let mut scene = Scene::new();
    let clip = scene.clips.add(moves("m", &["hips", "knee"]));
    let player = world.spawn(());
    bind(
        &mut world,
        player,
        &scene.clips,
        clip,
        r.root,
        ApplyMode::Relative,
    );
    scene.update(&mut world, 0.1);
    world.despawn_node(r.knee).unwrap();
    let report = scene.update(&mut world, 0.1);
    assert_eq!(
        report.sampling.events,
        [SampleEvent::TargetMissing {
            player,
            node: r.knee
        }]
    );
}

#[test]
fn target_that_loses_its_local_transform_is_unbound_and_released() {
    // SampleEvent::TargetMissing: the node "was unbound from the player";
    // AnimatedBy records which player drives a node, so the claim goes too.
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("m", &["hips", "knee"]));
    let player = world.spawn(());
    bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    let local = world.remove_one::<LocalTransform>(r.knee).unwrap();
    let report = sample(&mut world, &library);
    assert_eq!(
        report.events,
        [SampleEvent::TargetMissing {
            player,
            node: r.knee
        }]
    );
    assert_eq!(
        claims(&world),
        [(r.hips, player)],
        "the knee's claim is released"
    );
    // Once it is a node again another player can drive it.
    world.insert_one(r.knee, local).unwrap();
    let other = world.spawn(());
    let knee_clip = library.add(moves("k", &["knee"]));
    let result = bind_clip(
        &mut world,
        other,
        &library,
        knee_clip,
        &Binding::Entities(vec![r.knee]),
        ApplyMode::Absolute,
    );
    assert!(result.is_ok(), "{result:?}");
}

#[test]
fn removed_clip_removes_its_state_and_releases_its_claims() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let walk = library.add(moves("walk", &["hips", "knee"]));
    let wave = library.add(moves("wave", &["arm", "hips"]));
    let player = world.spawn(());
    let sw = bind(
        &mut world,
        player,
        &library,
        walk,
        r.root,
        ApplyMode::Absolute,
    );
    let sv = bind(
        &mut world,
        player,
        &library,
        wave,
        r.root,
        ApplyMode::Absolute,
    );
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    sample(&mut world, &library);
    let knee_pose = stored_local(&world, r.knee);

    assert!(library.remove(walk).is_some());
    advance_players(&mut world, &library, 0.25, &mut events); // no panic
    let report = sample(&mut world, &library);
    assert_eq!(
        report.events,
        [SampleEvent::ClipRemoved {
            player,
            state: sw,
            clip: walk
        }]
    );
    {
        let p = world.get::<&AnimationPlayer>(player).unwrap();
        assert!(p.state(sw).is_none(), "the state is gone");
        assert!(p.state(sv).is_some());
    }
    let mut expected = vec![(r.hips, player), (r.arm, player)];
    expected.sort_by_key(|(e, _)| e.to_bits());
    assert_eq!(claims(&world), expected, "only the knee is released");
    assert_eq!(
        stored_local(&world, r.knee),
        knee_pose,
        "the knee keeps its last pose"
    );

    let report = sample(&mut world, &library);
    assert!(
        report.events.is_empty(),
        "reported once: {:?}",
        report.events
    );
    let other = world.spawn(());
    let knee_clip = library.add(moves("k", &["knee"]));
    bind(
        &mut world,
        other,
        &library,
        knee_clip,
        r.root,
        ApplyMode::Absolute,
    );

    // A player whose only clip is removed loses every claim.
    let wave_player = world.spawn(());
    let solo = named_node(&mut world, None, "solo", LocalTransform::IDENTITY);
    let solo_clip = library.add(moves("solo", &["solo"]));
    let s = bind(
        &mut world,
        wave_player,
        &library,
        solo_clip,
        solo,
        ApplyMode::Relative,
    );
    library.remove(solo_clip);
    let report = sample(&mut world, &library);
    assert_eq!(
        report.events,
        [SampleEvent::ClipRemoved {
            player: wave_player,
            state: s,
            clip: solo_clip
        }]
    );
    assert!(world.get::<&AnimatedBy>(solo).is_err());
}

// ---------------------------------------------------------------------------
// Frame order
// ---------------------------------------------------------------------------

#[test]
fn scene_update_world_transforms_belong_to_this_frames_sample() {
    let mut world = World::new();
    let r = rig(&mut world);
    let root_initial = stored_local(&world, r.root);
    world.node_mut(r.root).unwrap().set_initial_state();
    let mut scene = Scene::new();
    // Root: relative rotation 0 → 90° about Y (nlerp); hips: absolute
    // translation (0,0,0) → (2,4,6), over 1 s.
    let root_clip = scene.clips.add(
        Clip::builder("turn", 1.0)
            .rotation(
                "root",
                Interpolation::Linear,
                RotationMode::Nlerp,
                [
                    (0.0, Quat::IDENTITY),
                    (1.0, Quat::from_rotation_y(deg(90.0))),
                ],
            )
            .build()
            .unwrap(),
    );
    let hips_clip = scene.clips.add(
        Clip::builder("lift", 1.0)
            .translation(
                "hips",
                Interpolation::Linear,
                [(0.0, Vec3::ZERO), (1.0, Vec3::new(2.0, 4.0, 6.0))],
            )
            .build()
            .unwrap(),
    );
    let turner = world.spawn(());
    bind(
        &mut world,
        turner,
        &scene.clips,
        root_clip,
        r.root,
        ApplyMode::Relative,
    );
    let lifter = world.spawn(());
    bind(
        &mut world,
        lifter,
        &scene.clips,
        hips_clip,
        r.root,
        ApplyMode::Absolute,
    );

    let mut t = 0.0f32;
    for frame in 1..=6 {
        let report = scene.update(&mut world, 0.125);
        t = (t + 0.125) % 1.0;
        assert!(report.sampling.events.is_empty());
        // This frame's sample, computed here.
        let root_q = hamilton(
            root_initial.rotation,
            nlerp_ref(t, Quat::IDENTITY, Quat::from_rotation_y(deg(90.0))),
        );
        assert_quat_near(
            stored_local(&world, r.root).rotation,
            root_q,
            TOL,
            &format!("frame {frame}: root sample"),
        );
        assert_vec3_near(
            stored_local(&world, r.hips).translation,
            t * Vec3::new(2.0, 4.0, 6.0),
            TOL,
            &format!("frame {frame}: hips sample"),
        );
        // And the world transforms are its propagation.
        for (name, node) in [
            ("root", r.root),
            ("hips", r.hips),
            ("knee", r.knee),
            ("arm", r.arm),
        ] {
            let expected = reference_world_transform(&world, node).unwrap();
            assert_transform_near(
                &stored_world(&world, node),
                &expected,
                TOL,
                &format!("frame {frame}: {name} world"),
            );
        }
    }
    // The events of the frame are kept on the scene.
    assert!(
        scene
            .events()
            .iter()
            .all(|e| !matches!(e, AnimationEvent::Ended { .. }))
    );
}

/// Builds a clip whose channels all share `times` (or, with `offset`, whose
/// last track's keys are shifted so they do not).
fn wave_clip(times: &[f32], offset: bool, interpolation: Interpolation) -> Clip {
    let mut b = Clip::builder("wave", 2.0);
    for (j, name) in ["hips", "knee", "arm"].iter().enumerate() {
        let shift = if offset && j == 2 { 0.05 } else { 0.0 };
        let keys = |f: &dyn Fn(usize) -> f32| {
            times
                .iter()
                .enumerate()
                .map(|(k, &t)| ((t + shift).min(2.0), f(k)))
                .collect::<Vec<_>>()
        };
        let s = |k: usize| (k as f32 * 1.3 + j as f32).sin();
        b = b
            .translation(
                name,
                interpolation,
                keys(&s)
                    .into_iter()
                    .map(|(t, v)| (t, Vec3::new(v, 1.0, -v))),
            )
            .rotation(
                name,
                interpolation,
                RotationMode::Slerp,
                keys(&s)
                    .into_iter()
                    .map(|(t, v)| (t, Quat::from_rotation_z(v))),
            )
            .scale(
                name,
                interpolation,
                keys(&s)
                    .into_iter()
                    .map(|(t, v)| (t, Vec3::splat(1.0 + 0.1 * v))),
            );
    }
    b.build().unwrap()
}

#[test]
fn clips_with_shared_key_times_sample_like_per_channel_lookup() {
    let times = [0.0, 0.3, 0.9, 1.4, 2.0];
    for interpolation in [
        Interpolation::Step,
        Interpolation::Linear,
        Interpolation::Spline,
    ] {
        let shared = wave_clip(&times, false, interpolation);
        assert!(shared.shared_times().is_some());
        assert!(
            wave_clip(&times, true, interpolation)
                .shared_times()
                .is_none()
        );
        let mut world = World::new();
        let r = rig(&mut world);
        let mut library = ClipLibrary::new();
        let id = library.add(shared.clone());
        let player = world.spawn(());
        let state = bind(
            &mut world,
            player,
            &library,
            id,
            r.root,
            ApplyMode::Absolute,
        );
        let targets = [r.hips, r.knee, r.arm];
        // Forward, backward, wrapped and exact-key times.
        for t in [0.0, 0.1, 0.3, 0.7, 1.9, 2.0, 0.05, 1.4, 0.2, 1.0] {
            edit_player(&world, player, |p| {
                p.state_mut(state).unwrap().playback.set_time(t)
            });
            sample(&mut world, &library);
            let t = world
                .get::<&AnimationPlayer>(player)
                .unwrap()
                .state(state)
                .unwrap()
                .playback
                .time();
            for (track, &node) in shared.tracks().iter().zip(&targets) {
                let fresh = hecs_scene::animation::sample_track(
                    track,
                    t,
                    shared.end(ApplyMode::Absolute),
                    &mut [0; 3],
                );
                let local = stored_local(&world, node);
                assert_eq!(
                    Some(local.translation),
                    fresh.translation,
                    "{interpolation:?} t={t}"
                );
                assert_eq!(
                    Some(local.rotation),
                    fresh.rotation,
                    "{interpolation:?} t={t}"
                );
                assert_eq!(Some(local.scale), fresh.scale, "{interpolation:?} t={t}");
            }
        }
    }
}

fn enabled(world: &World, player: Entity, state: StateId) -> bool {
    world
        .get::<&AnimationPlayer>(player)
        .unwrap()
        .state(state)
        .unwrap()
        .is_enabled()
}

#[test]
fn a_cross_fade_interrupted_by_another_is_finished_first() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("m", &["hips"]));
    let player = world.spawn(());
    let [a, b, c] = [0; 3].map(|_| {
        bind(
            &mut world,
            player,
            &library,
            clip,
            r.root,
            ApplyMode::Absolute,
        )
    });
    edit_player(&world, player, |p| {
        p.set_enabled(b, false);
        p.set_enabled(c, false);
        assert!(p.cross_fade(a, b, 1.0));
    });
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.5, &mut events);
    assert!((weight(&world, player, a) - 0.5).abs() < 1e-6);
    edit_player(&world, player, |p| assert!(p.cross_fade(b, c, 1.0)));
    // The first fade jumped to its end: a off at its own weight, b at 1.
    assert!(!enabled(&world, player, a));
    assert_eq!(weight(&world, player, a), 1.0);
    advance_players(&mut world, &library, 5.0, &mut events);
    assert!(!enabled(&world, player, b));
    assert_eq!(weight(&world, player, b), 1.0);
    assert!(enabled(&world, player, c));
    assert_eq!(weight(&world, player, c), 1.0);
}

#[test]
fn unbinding_the_target_of_a_cross_fade_gives_the_source_its_weight_back() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("m", &["hips"]));
    let player = world.spawn(());
    let a = bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    let b = bind(
        &mut world,
        player,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    edit_player(&world, player, |p| assert!(p.cross_fade(a, b, 1.0)));
    let mut events = Vec::new();
    advance_players(&mut world, &library, 0.25, &mut events);
    assert!(unbind_clip(&mut world, player, b).is_some());
    assert!(enabled(&world, player, a));
    assert_eq!(weight(&world, player, a), 1.0);
    assert!(!world.get::<&AnimationPlayer>(player).unwrap().is_fading(a));
}

#[test]
fn a_player_replaced_in_place_does_not_keep_its_old_claims() {
    let mut world = World::new();
    let r = rig(&mut world);
    let mut library = ClipLibrary::new();
    let clip = library.add(moves("m", &["hips"]));
    let first = world.spawn(());
    bind(
        &mut world,
        first,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    // Replaced with plain hecs: the entity is still a player, but drives nothing.
    world.insert_one(first, AnimationPlayer::new()).unwrap();
    let second = world.spawn(());
    bind(
        &mut world,
        second,
        &library,
        clip,
        r.root,
        ApplyMode::Absolute,
    );
    assert_eq!(world.get::<&AnimatedBy>(r.hips).unwrap().get(), second);

    let third = world.spawn(());
    assert_eq!(
        bind_clip(
            &mut world,
            third,
            &library,
            clip,
            &Binding::Names { root: r.root },
            ApplyMode::Absolute
        ),
        Err(BindError::AlreadyAnimated {
            node: r.hips,
            by: second
        })
    );
    world.insert_one(second, AnimationPlayer::new()).unwrap();
    assert_eq!(release_stale_claims(&mut world), 1);
    assert!(world.get::<&AnimatedBy>(r.hips).is_err());
}

/// A state at weight 0 blends its channels fully to the rest pose
/// (docs/SEMANTICS.md §5: `Σ wᵢ vᵢ + (1 − Σ wᵢ) · rest`), whether it is the
/// player's only enabled state or one of several (found in review: with
/// several, a channel whose weights summed to 0 kept its last pose).
mod weight_zero {
    use glam::Vec3;
    use hecs::World;
    use hecs_scene::animation::{
        AnimationPlayer, ApplyMode, Binding, Clip, ClipLibrary, Interpolation, RawChannel,
        SampleScratch, bind_clip, sample_animations,
    };
    use hecs_scene::{InitialTransform, LocalTransform, SceneGraphExt};

    fn hold(name: &str, target: &str, v: Vec3) -> Clip {
        Clip::builder(name, 1.0)
            .translation_channel(
                target,
                RawChannel::new(Interpolation::Linear, [(0.0, v), (1.0, v)]),
            )
            .build()
            .expect("a valid clip")
    }

    /// Node `x` (rest (0, 1, 0), current pose (0, 0, 9)) played at weight 0
    /// by one player, alone or next to a state on another node `y`.
    fn x_after_one_pass(with_second_state: bool) -> Vec3 {
        let mut world = World::new();
        let mut lib = ClipLibrary::new();
        let on_x = lib.add(hold("x", "x", Vec3::new(5.0, 5.0, 5.0)));
        let on_y = lib.add(hold("y", "y", Vec3::X));
        let rest = LocalTransform::from_translation(Vec3::Y);
        let x = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, 9.0)));
        world.insert_one(x, InitialTransform(rest)).expect("live");
        let y = world.spawn_node(LocalTransform::IDENTITY);
        let player = world.spawn(());
        let sx = bind_clip(
            &mut world,
            player,
            &lib,
            on_x,
            &Binding::Entities(vec![x]),
            ApplyMode::Absolute,
        )
        .expect("free node");
        if with_second_state {
            bind_clip(
                &mut world,
                player,
                &lib,
                on_y,
                &Binding::Entities(vec![y]),
                ApplyMode::Absolute,
            )
            .expect("free node");
        }
        world
            .get::<&mut AnimationPlayer>(player)
            .expect("a player")
            .state_mut(sx)
            .expect("bound")
            .playback
            .weight = 0.0;
        sample_animations(&mut world, &lib, &mut SampleScratch::new());
        world.get::<&LocalTransform>(x).expect("a node").translation
    }

    #[test]
    fn a_weight_zero_state_gives_the_rest_pose_alone_or_with_others() {
        assert_eq!(x_after_one_pass(false), Vec3::Y, "one enabled state");
        assert_eq!(x_after_one_pass(true), Vec3::Y, "two enabled states");
    }
}

#[test]
fn a_player_bound_and_despawned_between_two_updates_leaves_no_claim() {
    let mut world = World::new();
    let mut scene = Scene::new();
    let node = world.spawn_node(LocalTransform::IDENTITY);
    scene.update(&mut world, 0.0);
    let clip = Clip::builder("move", 1.0)
        .translation(
            "n",
            Interpolation::Linear,
            [(0.0, Vec3::ZERO), (1.0, Vec3::X)],
        )
        .build()
        .unwrap();
    let clip = scene.clips.add(clip);
    let player = world.spawn(());
    let binding = Binding::Entities(vec![node]);
    bind_clip(
        &mut world,
        player,
        &scene.clips,
        clip,
        &binding,
        ApplyMode::Absolute,
    )
    .unwrap();
    // Plain hecs: the claim outlives its player, and the set of players
    // the last update saw (none) is the same again.
    world.despawn(player).unwrap();
    let report = scene.update(&mut world, 0.0);
    assert_eq!(report.stale_claims_released, 1);
    assert!(world.get::<&AnimatedBy>(node).is_err());
    // Nothing changed since: no sweep.
    assert_eq!(scene.update(&mut world, 0.0).stale_claims_released, 0);
}
