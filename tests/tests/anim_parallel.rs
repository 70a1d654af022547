//! Thread-count independence of `sample_animations`: its parallel path
//! (players dealt into tasks that write disjoint pieces of the archetypes'
//! `LocalTransform` columns, the rest sampled afterwards on the calling
//! thread) must give the same bits as one thread.
//!
//! Every test builds the same scene twice, deterministically, and drives
//! the two copies through the same frames and edits. One copy samples inside
//! a one-thread rayon pool (the sequential path); the other inside a pool of
//! two (in one case also three) threads, with
//! `SampleScratch::set_min_parallel_nodes(0)` so that the parallel path runs
//! on scenes of any size. After every frame and every edit the copies must
//! agree exactly:
//!
//! - every entity's `LocalTransform`, bit for bit (`f32::to_bits`);
//! - the `SampleReport` (tracks sampled, nodes written, events in order) and
//!   the events of `advance_players`;
//! - the `AnimatedBy` claims (which node, which player);
//! - every player's targets and states (ids, clips, enabled flags, times and
//!   weights to the bit, bound nodes).
//!
//! On both sides, a sampling pass must also leave alone every node that no
//! player targets (before vs after the pass).
//!
//! The scenes: many small rigs with single-state players (absolute,
//! relative, weights below and above 1, nlerp and slerp); multi-state players
//! with both blend modes and cross-fades running; storage interleaved against
//! the players' order; edits between frames that the cached plan of the
//! parallel path must notice (despawned and re-archetyped targets, removed
//! clips, players spawned and despawned, an entity id reused at the row of a
//! dead target); a property test over random scenes and edit sequences; and
//! the default threshold, which keeps a small scene on the calling thread.
//!
//! Edits that shrink a column below the plan's spans send the whole frame to
//! the calling thread, so some edits are arranged to keep the columns long
//! enough (rows left to despawned players, a tag moved from one node to
//! another in one edit, an id reused at the same row): only then do the
//! plan's per-node check and the redo on the calling thread run, with the
//! events they must report in the one-thread order.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::animation::{
    AnimatedBy, AnimationEvent, AnimationPlayer, ApplyMode, Binding, BlendMode, Clip, ClipId,
    ClipLibrary, Interpolation, LoopMode, RawChannel, RotationMode, SampleEvent, SampleReport,
    SampleScratch, StateId, advance_players, bind_clip, remove_player, sample_animations,
    unbind_clip,
};
use hecs_scene::{Children, InitialTransform, LocalTransform, Name, Parent, SceneGraphExt};
use hecs_scene_tests::Rng;
use proptest::prelude::*;
use std::collections::HashSet;
use std::fmt::Debug;

/// Nodes of the rigs spawned by edits: enough for every generated clip's
/// targets (`j0` … `j11`).
const MAX_NODES: usize = 12;

/// An unrelated component: inserting or removing it moves a node to another
/// archetype.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Tag(u32);

/// An operand of an [`Edit`]: an index into a list of whatever length the
/// list has when the edit is applied (taken modulo that length).
#[derive(Clone, Copy, Debug)]
struct Pick(usize);

impl Pick {
    /// The index into a list of `len > 0` elements.
    fn index(self, len: usize) -> usize {
        self.0 % len
    }
}

// ---------------------------------------------------------------------------
// What is compared
// ---------------------------------------------------------------------------

/// The ten `f32`s of a local transform (translation, rotation, scale), as
/// bits.
fn bits(l: &LocalTransform) -> [u32; 10] {
    let mut out = [0u32; 10];
    let values = l
        .translation
        .to_array()
        .into_iter()
        .chain(l.rotation.to_array())
        .chain(l.scale.to_array());
    for (o, v) in out.iter_mut().zip(values) {
        *o = v.to_bits();
    }
    out
}

/// Every entity with a `LocalTransform`, with it, in entity order.
fn locals(world: &World) -> Vec<(Entity, LocalTransform)> {
    let mut v: Vec<(Entity, LocalTransform)> = world
        .query::<(Entity, &LocalTransform)>()
        .iter()
        .map(|(e, l)| (e, *l))
        .collect();
    v.sort_by_key(|(e, _)| e.to_bits());
    v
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

/// One clip state, comparable exactly (time and weight as bits).
#[derive(Clone, Debug, PartialEq)]
struct StateSummary {
    id: StateId,
    clip: ClipId,
    enabled: bool,
    mode: ApplyMode,
    time: u32,
    weight: u32,
    targets: Vec<Option<Entity>>,
}

/// One player: its entity, its targets and its states.
#[derive(Clone, Debug, PartialEq)]
struct PlayerSummary {
    entity: Entity,
    blend: BlendMode,
    targets: Vec<Entity>,
    states: Vec<StateSummary>,
}

/// Every player, in entity order.
fn players(world: &World) -> Vec<PlayerSummary> {
    let mut v: Vec<PlayerSummary> = world
        .query::<(Entity, &AnimationPlayer)>()
        .iter()
        .map(|(entity, p)| PlayerSummary {
            entity,
            blend: p.blend,
            targets: p.targets().to_vec(),
            states: p
                .states()
                .iter()
                .map(|s| StateSummary {
                    id: s.id(),
                    clip: s.clip(),
                    enabled: s.is_enabled(),
                    mode: s.mode,
                    time: s.playback.time().to_bits(),
                    weight: s.playback.weight.to_bits(),
                    targets: s.targets().to_vec(),
                })
                .collect(),
        })
        .collect();
    v.sort_by_key(|p| p.entity.to_bits());
    v
}

/// Every player entity, in entity order.
fn player_list(world: &World) -> Vec<Entity> {
    players(world).into_iter().map(|p| p.entity).collect()
}

/// Every node some player targets, in entity order, once each.
fn target_list(world: &World) -> Vec<Entity> {
    let mut v: Vec<Entity> = world
        .query::<&AnimationPlayer>()
        .iter()
        .flat_map(|p| p.targets().to_vec())
        .collect();
    v.sort_by_key(|e| e.to_bits());
    v.dedup();
    v
}

/// The players whose targets include `node`, in entity order.
fn drivers(world: &World, node: Entity) -> Vec<Entity> {
    players(world)
        .into_iter()
        .filter(|p| p.targets.contains(&node))
        .map(|p| p.entity)
        .collect()
}

/// Every player entity, in query order (the order one thread samples and
/// reports them in).
fn query_order(world: &World) -> Vec<Entity> {
    world
        .query::<(Entity, &AnimationPlayer)>()
        .iter()
        .map(|(e, _)| e)
        .collect()
}

/// (archetype number, row) where `e` is stored.
fn place(world: &World, e: Entity) -> Option<(usize, usize)> {
    if !world.contains(e) {
        return None;
    }
    world
        .archetypes()
        .enumerate()
        .find_map(|(n, a)| a.ids().iter().position(|&id| id == e.id()).map(|r| (n, r)))
}

/// The players driving the entities at the last `rows` rows of every
/// archetype that holds targets, in entity order, once each.
fn last_rows_drivers(world: &World, rows: usize) -> Vec<Entity> {
    let targets = target_list(world);
    let mut out: Vec<Entity> = world
        .archetypes()
        .flat_map(|a| a.ids().iter().rev().take(rows).copied())
        .filter_map(|id| targets.iter().find(|e| e.id() == id).copied())
        .flat_map(|e| drivers(world, e))
        .collect();
    out.sort_by_key(|e| e.to_bits());
    out.dedup();
    out
}

/// The targets without children, in entity order.
fn leaf_targets(world: &World) -> Vec<Entity> {
    target_list(world)
        .into_iter()
        .filter(|&e| {
            world
                .get::<&Children>(e)
                .is_ok_and(|c| c.as_slice().is_empty())
        })
        .collect()
}

/// Up to `n` pairs `(x, b)` of untagged child targets stored in the same
/// archetype and driven by different players, all distinct: tagging `x`,
/// then later untagging `x` and tagging `b` in one edit, leaves every
/// column as long as it was while moving three nodes to other rows.
fn same_archetype_pairs(world: &World, n: usize) -> Vec<(Entity, Entity)> {
    let mut groups: Vec<(usize, Vec<Entity>)> = Vec::new();
    for e in target_list(world) {
        let child = world.get::<&Parent>(e).is_ok() && world.get::<&Tag>(e).is_err();
        let Some((archetype, _)) = place(world, e).filter(|_| child) else {
            continue;
        };
        match groups.iter_mut().find(|(a, _)| *a == archetype) {
            Some((_, g)) => g.push(e),
            None => groups.push((archetype, vec![e])),
        }
    }
    groups.sort_by_key(|(a, g)| (std::cmp::Reverse(g.len()), *a));
    let group = groups
        .into_iter()
        .next()
        .map(|(_, g)| g)
        .unwrap_or_default();
    let mut out = Vec::new();
    let (mut lo, mut hi) = (0, group.len());
    while out.len() < n && lo + 1 < hi {
        let (x, b) = (group[lo], group[hi - 1]);
        if drivers(world, x) != drivers(world, b) {
            out.push((x, b));
            hi -= 1;
        }
        lo += 1;
    }
    out
}

/// Asserts that the two worlds agree on everything sampling may change:
/// local transforms to the bit, claims, players. `ctx` names the place.
#[track_caller]
fn assert_same(one: &World, many: &World, threads: usize, ctx: &str) {
    let (a, b) = (locals(one), locals(many));
    assert_eq!(
        a.iter().map(|(e, _)| *e).collect::<Vec<_>>(),
        b.iter().map(|(e, _)| *e).collect::<Vec<_>>(),
        "{ctx}: the entities with a LocalTransform differ (left 1 thread, right {threads})"
    );
    let diffs: Vec<String> = a
        .iter()
        .zip(&b)
        .filter(|((_, x), (_, y))| bits(x) != bits(y))
        .map(|((e, x), (_, y))| {
            format!(
                "  {e:?}: 1 thread {x:?} (bits {:x?})\n  {e:?}: {threads} threads {y:?} (bits {:x?})",
                bits(x),
                bits(y)
            )
        })
        .collect();
    assert!(
        diffs.is_empty(),
        "{ctx}: {} LocalTransform(s) differ between 1 and {threads} threads; the first:\n{}",
        diffs.len(),
        diffs[..diffs.len().min(4)].join("\n")
    );
    assert_eq!(
        claims(one),
        claims(many),
        "{ctx}: AnimatedBy claims differ (left 1 thread, right {threads})"
    );
    assert_eq!(
        players(one),
        players(many),
        "{ctx}: players differ (left 1 thread, right {threads})"
    );
}

// ---------------------------------------------------------------------------
// The two copies
// ---------------------------------------------------------------------------

/// One copy of a scene, with its scratch and the pool it samples on.
struct Side {
    world: World,
    library: ClipLibrary,
    scratch: SampleScratch,
    pool: rayon::ThreadPool,
    threads: usize,
}

impl Side {
    /// A copy sampling on a pool of `threads` threads; `min_parallel` is
    /// given to `set_min_parallel_nodes` (`None`: the default).
    fn new(
        world: World,
        library: ClipLibrary,
        threads: usize,
        min_parallel: Option<usize>,
    ) -> Self {
        let mut scratch = SampleScratch::new();
        if let Some(n) = min_parallel {
            scratch.set_min_parallel_nodes(n);
        }
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        Self {
            world,
            library,
            scratch,
            pool,
            threads,
        }
    }

    /// One frame inside this side's pool: `advance_players` by `dt`, then
    /// `sample_animations`. Checks that the pass left every node no player
    /// targeted unchanged.
    #[track_caller]
    fn frame(&mut self, dt: f32, ctx: &str) -> (Vec<AnimationEvent>, SampleReport) {
        let Side {
            world,
            library,
            scratch,
            pool,
            threads,
        } = self;
        let threads = *threads;
        let targeted: HashSet<Entity> = target_list(world).into_iter().collect();
        let (events, report, untargeted) = pool.install(|| {
            assert_eq!(rayon::current_num_threads(), threads);
            let mut events = Vec::new();
            advance_players(world, library, dt, &mut events);
            let untargeted: Vec<(Entity, LocalTransform)> = locals(world)
                .into_iter()
                .filter(|(e, _)| !targeted.contains(e))
                .collect();
            let report = sample_animations(world, library, scratch);
            (events, report, untargeted)
        });
        for (e, before) in untargeted {
            let after = world.get::<&LocalTransform>(e).map(|l| *l).ok();
            assert_eq!(
                after.map(|l| bits(&l)),
                Some(bits(&before)),
                "{ctx}, {threads} thread(s): sampling changed {e:?}, which no player targets \
                 (before {before:?}, after {after:?})"
            );
        }
        (events, report)
    }
}

/// What one frame did, on the one-thread side (the other side matched it).
#[derive(Debug)]
struct Frame {
    report: SampleReport,
    /// Entities whose `LocalTransform` changed in this frame.
    changed: usize,
}

/// The same scene twice: `one` samples on one thread, `many` on several.
struct Pair {
    one: Side,
    many: Side,
    label: String,
    frames: usize,
}

impl Pair {
    /// Builds the scene twice with `build`, checks that the builds agree,
    /// and sets the copies up: `one` on one thread, `many` on `threads`
    /// threads, both with `min_parallel` (see [`Side::new`]).
    fn new<H: PartialEq + Debug>(
        label: &str,
        threads: usize,
        min_parallel: Option<usize>,
        build: impl Fn() -> (World, ClipLibrary, H),
    ) -> (Self, H) {
        let (w1, l1, h1) = build();
        let (w2, l2, h2) = build();
        assert_eq!(
            h1, h2,
            "{label}: the two builds handed out different handles"
        );
        let pair = Self {
            one: Side::new(w1, l1, 1, min_parallel),
            many: Side::new(w2, l2, threads, min_parallel),
            label: label.to_owned(),
            frames: 0,
        };
        pair.compare("after building");
        (pair, h1)
    }

    /// The one-thread copy's world.
    fn world(&self) -> &World {
        &self.one.world
    }

    #[track_caller]
    fn compare(&self, what: &str) {
        assert_same(
            &self.one.world,
            &self.many.world,
            self.many.threads,
            &format!("{}: {what}", self.label),
        );
    }

    /// Applies the same edit to both copies; both must return the same
    /// value (which is returned).
    #[track_caller]
    fn edit<T: PartialEq + Debug>(
        &mut self,
        what: &str,
        f: impl Fn(&mut World, &mut ClipLibrary) -> T,
    ) -> T {
        let a = f(&mut self.one.world, &mut self.one.library);
        let b = f(&mut self.many.world, &mut self.many.library);
        assert_eq!(
            a, b,
            "{}: edit `{what}` did different things on the two copies",
            self.label
        );
        self.compare(&format!("after edit `{what}`"));
        a
    }

    /// One frame on both copies, compared.
    #[track_caller]
    fn frame(&mut self, dt: f32) -> Frame {
        let ctx = format!("{}, frame {} (dt {dt})", self.label, self.frames);
        self.frames += 1;
        let before = locals(&self.one.world);
        let (e1, r1) = self.one.frame(dt, &ctx);
        let (e2, r2) = self.many.frame(dt, &ctx);
        assert_eq!(e1, e2, "{ctx}: advance_players events differ");
        assert_eq!(
            r1, r2,
            "{ctx}: SampleReport differs (left 1 thread, right {} threads)",
            self.many.threads
        );
        assert_same(&self.one.world, &self.many.world, self.many.threads, &ctx);
        let after = locals(&self.one.world);
        let changed = after
            .iter()
            .filter(|(e, l)| {
                before
                    .binary_search_by_key(&e.to_bits(), |(b, _)| b.to_bits())
                    .map_or(true, |i| bits(&before[i].1) != bits(l))
            })
            .count();
        Frame {
            report: r1,
            changed,
        }
    }
}

// ---------------------------------------------------------------------------
// Clips
// ---------------------------------------------------------------------------

/// A random interpolation, any of the four.
fn interpolation(rng: &mut Rng) -> Interpolation {
    [
        Interpolation::Step,
        Interpolation::Linear,
        Interpolation::Spline,
        Interpolation::Cubic,
    ][rng.below(4)]
}

/// One to five strictly increasing key times in `[0, length]`.
fn key_times(rng: &mut Rng, length: f32) -> Vec<f32> {
    let n = 1 + rng.below(5);
    let start = if rng.chance(0.6) {
        0.0
    } else {
        rng.range(0.0, 0.3 * length)
    };
    let end = if rng.chance(0.5) {
        length
    } else {
        rng.range(0.6, 1.0) * length
    };
    let gaps: Vec<f32> = (1..n).map(|_| rng.range(0.3, 1.0)).collect();
    let total: f32 = gaps.iter().sum();
    let mut out = vec![start];
    let mut t = start;
    for g in gaps {
        t += (end - start) * g / total;
        let t = t.min(length);
        if out.last().is_some_and(|&last| t > last) {
            out.push(t);
        }
    }
    out
}

/// A vector with components in `lo..hi`.
fn vec3_in(rng: &mut Rng, lo: f32, hi: f32) -> Vec3 {
    Vec3::new(rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi))
}

/// A translation or scale channel at `times`, values in `lo..hi`, with a
/// random interpolation (random tangents when cubic).
fn vec_channel(rng: &mut Rng, times: &[f32], lo: f32, hi: f32) -> RawChannel<Vec3> {
    let interp = interpolation(rng);
    if interp == Interpolation::Cubic {
        let keys: Vec<(f32, Vec3, Vec3, Vec3)> = times
            .iter()
            .map(|&t| {
                (
                    t,
                    vec3_in(rng, -1.0, 1.0),
                    vec3_in(rng, lo, hi),
                    vec3_in(rng, -1.0, 1.0),
                )
            })
            .collect();
        RawChannel::cubic(keys)
    } else {
        let keys: Vec<(f32, Vec3)> = times.iter().map(|&t| (t, vec3_in(rng, lo, hi))).collect();
        RawChannel::new(interp, keys)
    }
}

/// A rotation channel at `times` with random unit keys (random small
/// tangents when cubic).
fn quat_channel(rng: &mut Rng, times: &[f32]) -> RawChannel<Quat> {
    let interp = interpolation(rng);
    let small = |rng: &mut Rng| {
        Quat::from_xyzw(
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
            rng.range(-0.5, 0.5),
        )
    };
    if interp == Interpolation::Cubic {
        let keys: Vec<(f32, Quat, Quat, Quat)> = times
            .iter()
            .map(|&t| (t, small(rng), rng.local().rotation, small(rng)))
            .collect();
        RawChannel::cubic(keys)
    } else {
        let keys: Vec<(f32, Quat)> = times.iter().map(|&t| (t, rng.local().rotation)).collect();
        RawChannel::new(interp, keys)
    }
}

/// A random clip with one track per name in `targets`, each with a random
/// non-empty set of channels. `shared`: every channel uses the same key
/// times (the clip's shared-times path). `rotation`: the rotation mode of
/// every track, or a random one per track.
fn random_clip(
    rng: &mut Rng,
    name: &str,
    targets: &[String],
    shared: bool,
    rotation: Option<RotationMode>,
) -> Clip {
    let length = rng.range(0.5, 2.0);
    let shared_times = shared.then(|| key_times(rng, length));
    let mut b = Clip::builder(name, length);
    for target in targets {
        let channels = 1 + rng.below(7);
        let mode = rotation.unwrap_or(if rng.chance(0.5) {
            RotationMode::Slerp
        } else {
            RotationMode::Nlerp
        });
        let times = |rng: &mut Rng| {
            shared_times
                .clone()
                .unwrap_or_else(|| key_times(rng, length))
        };
        if channels & 1 != 0 {
            let t = times(rng);
            b = b.translation_channel(target, vec_channel(rng, &t, -3.0, 3.0));
        }
        if channels & 2 != 0 {
            let t = times(rng);
            b = b.rotation_channel(target, mode, quat_channel(rng, &t));
        }
        if channels & 4 != 0 {
            let t = times(rng);
            b = b.scale_channel(target, vec_channel(rng, &t, 0.5, 1.5));
        }
    }
    b.build().expect("generated clip is valid")
}

/// The rig names `j{i}` for the node indices `nodes`.
fn names(nodes: impl IntoIterator<Item = usize>) -> Vec<String> {
    nodes.into_iter().map(|i| format!("j{i}")).collect()
}

// ---------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------

/// Which nodes of a rig a clip drives, and how its keys are laid out.
#[derive(Clone, Debug)]
struct ClipSpec {
    /// Node indices (`j{i}`); those beyond the rig size are left out.
    targets: Vec<usize>,
    /// Every channel on the same key times.
    shared: bool,
    /// The rotation mode of every track (`None`: random per track).
    rotation: Option<RotationMode>,
}

impl ClipSpec {
    /// A clip on the nodes `targets` with random rotation modes.
    fn on(targets: impl IntoIterator<Item = usize>) -> Self {
        Self {
            targets: targets.into_iter().collect(),
            shared: false,
            rotation: None,
        }
    }
}

/// One state of a player.
#[derive(Clone, Copy, Debug)]
struct StateSpec {
    clip: usize,
    mode: ApplyMode,
    weight: f32,
    enabled: bool,
    time: f32,
    speed: f32,
    loop_mode: LoopMode,
}

impl StateSpec {
    /// An enabled, looping state at time 0, speed 1.
    fn new(clip: usize, mode: ApplyMode, weight: f32) -> Self {
        Self {
            clip,
            mode,
            weight,
            enabled: true,
            time: 0.0,
            speed: 1.0,
            loop_mode: LoopMode::Loop,
        }
    }
}

/// One player, driving one rig.
#[derive(Clone, Debug)]
struct PlayerSpec {
    rig: usize,
    /// The player component sits on the rig's root node (else on an entity
    /// of its own).
    on_root: bool,
    blend: BlendMode,
    states: Vec<StateSpec>,
    /// A cross-fade started after binding: (from state, to state, seconds).
    fade: Option<(usize, usize, f32)>,
}

/// The order of the `bind_clip` calls, which decides where the targets are
/// stored (binding inserts `AnimatedBy`, which moves the nodes).
#[derive(Clone, Copy, Debug, PartialEq)]
enum BindOrder {
    /// Player after player, in spec order.
    Forward,
    /// Player after player, last first.
    Reverse,
    /// Player after player, in a shuffled order.
    Shuffled,
    /// State `k` of every player, forward for even `k`, backward for odd.
    Alternating,
}

/// Whether (and in what order) every target is tagged after binding,
/// which moves it once more.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Retag {
    None,
    /// Node `i` of every rig, then node `i + 1` of every rig.
    RoundRobin,
    /// Rig after rig, last rig first.
    Reverse,
}

/// A scene: rigs of named nodes, clips, players.
#[derive(Clone, Debug)]
struct Config {
    seed: u64,
    rigs: usize,
    /// Nodes per rig (`j0`, the root, to `j{nodes-1}`).
    nodes: usize,
    /// Spawn node `i` of every rig before node `i + 1` of any.
    round_robin: bool,
    /// Chance that a node has no `InitialTransform` (rest pose: identity).
    no_initial: f32,
    clips: Vec<ClipSpec>,
    players: Vec<PlayerSpec>,
    bind_order: BindOrder,
    retag: Retag,
}

/// The handles of a built scene (the same in both copies).
#[derive(Clone, Debug, PartialEq)]
struct Handles {
    /// The nodes of each rig: `[i]` is named `j{i}`, `[0]` is the root.
    rigs: Vec<Vec<Entity>>,
    clips: Vec<ClipId>,
    players: Vec<Entity>,
    /// State ids of each player, in the order of its spec.
    states: Vec<Vec<StateId>>,
}

/// Spawns node `rig.len()` of a rig: the root (no `Parent`) or a child of a
/// random earlier node, named `j{i}`, with random local and initial poses
/// (no `InitialTransform` with chance `no_initial`).
fn spawn_rig_node(world: &mut World, rng: &mut Rng, rig: &mut Vec<Entity>, no_initial: f32) {
    let i = rig.len();
    let local = rng.local();
    let e = if i == 0 {
        world.spawn_node(local)
    } else {
        let parent = rig[rng.below(i)];
        world.spawn_child(parent, local).expect("parent is a node")
    };
    world
        .insert_one(e, Name::from(format!("j{i}").as_str()))
        .expect("live");
    let rest = rng.local();
    if rng.chance(no_initial) {
        world.remove_one::<InitialTransform>(e).expect("has one");
    } else {
        world.insert_one(e, InitialTransform(rest)).expect("live");
    }
    rig.push(e);
}

/// A rig of `nodes` nodes, spawned one after the other.
fn spawn_rig(world: &mut World, rng: &mut Rng, nodes: usize, no_initial: f32) -> Vec<Entity> {
    let mut rig = Vec::with_capacity(nodes);
    for _ in 0..nodes {
        spawn_rig_node(world, rng, &mut rig, no_initial);
    }
    rig
}

/// Sets a bound state's playback as `spec` says.
fn configure_state(world: &World, player: Entity, id: StateId, spec: &StateSpec) {
    let mut p = world.get::<&mut AnimationPlayer>(player).expect("a player");
    let s = p.state_mut(id).expect("the state");
    s.playback.loop_mode = spec.loop_mode;
    s.playback.speed = spec.speed;
    s.playback.weight = spec.weight;
    s.playback.set_time(spec.time);
    p.set_enabled(id, spec.enabled);
}

/// Builds `config`'s scene; the same config always gives the same world,
/// entity for entity and row for row.
fn build(config: &Config) -> (World, ClipLibrary, Handles) {
    let mut rng = Rng::new(config.seed);
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let clips: Vec<ClipId> = config
        .clips
        .iter()
        .enumerate()
        .map(|(i, spec)| {
            let targets = names(spec.targets.iter().copied().filter(|&n| n < config.nodes));
            library.add(random_clip(
                &mut rng,
                &format!("clip{i}"),
                &targets,
                spec.shared,
                spec.rotation,
            ))
        })
        .collect();

    let mut rigs: Vec<Vec<Entity>> = vec![Vec::new(); config.rigs];
    if config.round_robin {
        for _ in 0..config.nodes {
            for rig in &mut rigs {
                spawn_rig_node(&mut world, &mut rng, rig, config.no_initial);
            }
        }
    } else {
        for rig in &mut rigs {
            *rig = spawn_rig(&mut world, &mut rng, config.nodes, config.no_initial);
        }
    }

    // The player components exist before any binding, so the players'
    // query order is the spec order whatever the bind order.
    let players: Vec<Entity> = config
        .players
        .iter()
        .map(|spec| {
            let e = if spec.on_root {
                rigs[spec.rig][0]
            } else {
                world.spawn(())
            };
            let mut p = AnimationPlayer::new();
            p.blend = spec.blend;
            world.insert_one(e, p).expect("live");
            e
        })
        .collect();

    let mut order: Vec<usize> = (0..players.len()).collect();
    match config.bind_order {
        BindOrder::Forward | BindOrder::Alternating => {}
        BindOrder::Reverse => order.reverse(),
        BindOrder::Shuffled => {
            for i in (1..order.len()).rev() {
                order.swap(i, rng.below(i + 1));
            }
        }
    }
    let mut binds: Vec<(usize, usize)> = Vec::new();
    if config.bind_order == BindOrder::Alternating {
        let most = config.players.iter().map(|p| p.states.len()).max();
        for k in 0..most.unwrap_or(0) {
            let mut these: Vec<usize> = order.clone();
            if k % 2 == 1 {
                these.reverse();
            }
            binds.extend(
                these
                    .into_iter()
                    .filter(|&p| k < config.players[p].states.len())
                    .map(|p| (p, k)),
            );
        }
    } else {
        for &p in &order {
            binds.extend((0..config.players[p].states.len()).map(|k| (p, k)));
        }
    }
    let mut states: Vec<Vec<Option<StateId>>> = config
        .players
        .iter()
        .map(|p| vec![None; p.states.len()])
        .collect();
    for (p, k) in binds {
        let spec = &config.players[p];
        let state = &spec.states[k];
        let root = rigs[spec.rig][0];
        let id = bind_clip(
            &mut world,
            players[p],
            &library,
            clips[state.clip],
            &Binding::Names { root },
            state.mode,
        )
        .expect("bind");
        configure_state(&world, players[p], id, state);
        states[p][k] = Some(id);
    }
    let states: Vec<Vec<StateId>> = states
        .into_iter()
        .map(|s| s.into_iter().map(|id| id.expect("bound")).collect())
        .collect();
    for (p, spec) in config.players.iter().enumerate() {
        if let Some((from, to, seconds)) = spec.fade {
            let mut player = world
                .get::<&mut AnimationPlayer>(players[p])
                .expect("a player");
            assert!(player.cross_fade(states[p][from], states[p][to], seconds));
        }
    }

    let retag: Vec<Entity> = match config.retag {
        Retag::None => Vec::new(),
        Retag::RoundRobin => (0..config.nodes)
            .flat_map(|i| rigs.iter().map(move |r| r[i]))
            .collect(),
        Retag::Reverse => rigs.iter().rev().flatten().copied().collect(),
    };
    for (i, e) in retag.into_iter().enumerate() {
        world.insert_one(e, Tag(i as u32)).expect("live");
    }
    let handles = Handles {
        rigs,
        clips,
        players,
        states,
    };
    (world, library, handles)
}

/// A random scene from `seed`: `rigs` rigs of `nodes` nodes, two to five
/// clips on random subsets of the nodes, one player per rig with one to
/// three random states (modes, weights, loop modes, speeds, times, enabled
/// flags), a random blend mode, sometimes a cross-fade.
fn random_config(
    seed: u64,
    rigs: usize,
    nodes: usize,
    round_robin: bool,
    bind_order: BindOrder,
    retag: Retag,
) -> Config {
    let mut rng = Rng::new(seed ^ 0x9e37_79b9_7f4a_7c15);
    let clip_count = 2 + rng.below(4);
    let clips: Vec<ClipSpec> = (0..clip_count)
        .map(|_| {
            let mut targets: Vec<usize> = (0..nodes).filter(|_| rng.chance(0.6)).collect();
            if targets.is_empty() {
                targets.push(rng.below(nodes));
            }
            ClipSpec {
                targets,
                shared: rng.chance(0.3),
                rotation: None,
            }
        })
        .collect();
    let players: Vec<PlayerSpec> = (0..rigs)
        .map(|rig| {
            let n = 1 + rng.below(3);
            let states: Vec<StateSpec> = (0..n)
                .map(|_| StateSpec {
                    clip: rng.below(clip_count),
                    mode: if rng.chance(0.5) {
                        ApplyMode::Absolute
                    } else {
                        ApplyMode::Relative
                    },
                    weight: [1.0, 1.0, 0.5, 0.25, 1.5, 0.0][rng.below(6)],
                    enabled: rng.chance(0.85),
                    time: rng.range(0.0, 2.0),
                    speed: [1.0, 0.5, -1.0, 2.0][rng.below(4)],
                    loop_mode: [LoopMode::Loop, LoopMode::Once, LoopMode::PingPong][rng.below(3)],
                })
                .collect();
            let fade = (n >= 2 && rng.chance(0.4)).then(|| (0, 1, rng.range(0.0, 1.0)));
            PlayerSpec {
                rig,
                on_root: rng.chance(0.3),
                blend: if rng.chance(0.5) {
                    BlendMode::Average
                } else {
                    BlendMode::Cumulative
                },
                states,
                fade,
            }
        })
        .collect();
    Config {
        seed,
        rigs,
        nodes,
        round_robin,
        no_initial: 0.15,
        clips,
        players,
        bind_order,
        retag,
    }
}

// ---------------------------------------------------------------------------
// Edits
// ---------------------------------------------------------------------------

/// Takes the entity stored at the last row of the archetype of one of the
/// targeted nodes (the `pick`-th such archetype, in archetype order) and
/// spawns an entity with the very same components, which gets the freed
/// id (a new generation) at the same row of the same archetype; gives it the
/// local transform `marker`. Returns (dead target, new entity), or `None`
/// when no archetype's last row holds a target.
fn reuse_last_row(
    world: &mut World,
    pick: usize,
    marker: LocalTransform,
) -> Option<(Entity, Entity)> {
    let targets: HashSet<Entity> = target_list(world).into_iter().collect();
    let entity_of =
        |world: &World, id: u32| world.iter().map(|e| e.entity()).find(|e| e.id() == id);
    // (archetype number, row, entity) of the targets at a last row.
    let candidates: Vec<(usize, usize, Entity)> = world
        .archetypes()
        .enumerate()
        .filter(|(_, a)| a.has::<LocalTransform>() && !a.is_empty())
        .filter_map(|(n, a)| {
            let row = a.ids().len() - 1;
            let e = entity_of(world, a.ids()[row])?;
            targets.contains(&e).then_some((n, row, e))
        })
        .collect();
    let &(archetype, row, dead) = candidates.get(pick % candidates.len().max(1))?;
    let mut tmp = World::new();
    let moved = tmp.spawn(world.take(dead).expect("live"));
    let new = world.spawn(tmp.take(moved).expect("live"));
    *world.get::<&mut LocalTransform>(new).expect("a node") = marker;
    assert_eq!(new.id(), dead.id(), "the freed id is reused");
    assert_ne!(new, dead, "with another generation");
    assert_eq!(
        place(world, new),
        Some((archetype, row)),
        "the new entity sits at the dead one's row"
    );
    Some((dead, new))
}

/// An edit between frames, with its operands as indices into the current
/// lists (targets, players, clips, states), so that it applies to any
/// scene.
#[derive(Clone, Debug)]
enum Edit {
    /// `despawn_node` on a target (its children become roots).
    DespawnTarget(Pick),
    /// Remove a target's `LocalTransform` (it stays alive).
    StripLocal(Pick),
    /// Insert (or remove, if present) `Tag` on a target: it moves archetype.
    Retag(Pick),
    /// In one edit, untag a tagged target and tag an untagged one (the
    /// columns often keep their lengths while rows change hands).
    SwapTag(Pick, Pick),
    /// Remove a target's `InitialTransform` (it moves archetype; its rest
    /// pose becomes the identity).
    DropInitial(Pick),
    /// Remove a clip from the library.
    RemoveClip(Pick),
    /// Spawn a rig of [`MAX_NODES`] nodes and a player binding a clip on it.
    SpawnPlayer {
        seed: u64,
        clip: Pick,
        absolute: bool,
        on_root: bool,
    },
    /// Despawn a player entity with plain `hecs` (its claims go stale).
    DespawnPlayer(Pick),
    /// `remove_player`.
    RemovePlayer(Pick),
    /// [`reuse_last_row`].
    ReuseId(Pick),
    /// Flip a state's enabled flag.
    Toggle(Pick, Pick),
    /// Cross-fade between two states of a player.
    Fade(Pick, Pick, Pick, f32),
    /// `unbind_clip`.
    Unbind(Pick, Pick),
    /// Set a state's time.
    Jump(Pick, Pick, f32),
    /// Set a state's weight.
    Weight(Pick, Pick, f32),
}

/// The `i`-th element of `v`, if any.
fn pick<T: Copy>(v: &[T], i: &Pick) -> Option<T> {
    (!v.is_empty()).then(|| v[i.index(v.len())])
}

/// The state picked by `s` of the player picked by `p`.
fn pick_state(world: &World, p: &Pick, s: &Pick) -> Option<(Entity, StateId)> {
    let player = pick(&player_list(world), p)?;
    let ids: Vec<StateId> = world
        .get::<&AnimationPlayer>(player)
        .ok()?
        .states()
        .iter()
        .map(|s| s.id())
        .collect();
    Some((player, pick(&ids, s)?))
}

/// Applies `edit`; returns what it did, to compare between the copies.
fn apply(edit: &Edit, world: &mut World, library: &mut ClipLibrary) -> String {
    let targets = target_list(world);
    match edit {
        Edit::DespawnTarget(i) => {
            let Some(node) = pick(&targets, i) else {
                return "no target".into();
            };
            format!("despawn {node:?}: {:?}", world.despawn_node(node))
        }
        Edit::StripLocal(i) => {
            let Some(node) = pick(&targets, i) else {
                return "no target".into();
            };
            format!(
                "strip {node:?}: {:?}",
                world.remove_one::<LocalTransform>(node).map(|l| bits(&l))
            )
        }
        Edit::Retag(i) => {
            let Some(node) = pick(&targets, i) else {
                return "no target".into();
            };
            if world.get::<&Tag>(node).is_ok() {
                format!("untag {node:?}: {:?}", world.remove_one::<Tag>(node))
            } else {
                format!("tag {node:?}: {:?}", world.insert_one(node, Tag(7)))
            }
        }
        Edit::SwapTag(a, b) => {
            let (tagged, untagged): (Vec<Entity>, Vec<Entity>) =
                targets.iter().partition(|&&e| world.get::<&Tag>(e).is_ok());
            let (Some(x), Some(y)) = (pick(&tagged, a), pick(&untagged, b)) else {
                return "nothing to swap".into();
            };
            format!(
                "untag {x:?}: {:?}, tag {y:?}: {:?}",
                world.remove_one::<Tag>(x).is_ok(),
                world.insert_one(y, Tag(9)).is_ok()
            )
        }
        Edit::DropInitial(i) => {
            let Some(node) = pick(&targets, i) else {
                return "no target".into();
            };
            format!(
                "drop initial of {node:?}: {:?}",
                world.remove_one::<InitialTransform>(node).is_ok()
            )
        }
        Edit::RemoveClip(i) => {
            let ids: Vec<ClipId> = library.iter().map(|(id, _)| id).collect();
            let Some(id) = pick(&ids, i) else {
                return "no clip".into();
            };
            format!("remove {id:?}: {}", library.remove(id).is_some())
        }
        Edit::SpawnPlayer {
            seed,
            clip,
            absolute,
            on_root,
        } => {
            let mut rng = Rng::new(*seed);
            let rig = spawn_rig(world, &mut rng, MAX_NODES, 0.15);
            let player = if *on_root { rig[0] } else { world.spawn(()) };
            let ids: Vec<ClipId> = library.iter().map(|(id, _)| id).collect();
            let Some(id) = pick(&ids, clip) else {
                return format!("rig {rig:?}, no clip to bind");
            };
            let mode = if *absolute {
                ApplyMode::Absolute
            } else {
                ApplyMode::Relative
            };
            let bound = bind_clip(
                world,
                player,
                library,
                id,
                &Binding::Names { root: rig[0] },
                mode,
            );
            format!("rig {rig:?}, player {player:?}: {bound:?}")
        }
        Edit::DespawnPlayer(i) => {
            let Some(player) = pick(&player_list(world), i) else {
                return "no player".into();
            };
            format!("despawn player {player:?}: {:?}", world.despawn(player))
        }
        Edit::RemovePlayer(i) => {
            let Some(player) = pick(&player_list(world), i) else {
                return "no player".into();
            };
            format!(
                "remove player {player:?}: {:?}",
                remove_player(world, player).is_some()
            )
        }
        Edit::ReuseId(i) => {
            let marker = LocalTransform::from_translation(Vec3::new(42.0, -42.0, 42.0));
            format!(
                "reuse: {:?}",
                reuse_last_row(world, i.index(1 << 16), marker)
            )
        }
        Edit::Toggle(p, s) => {
            let Some((player, id)) = pick_state(world, p, s) else {
                return "no state".into();
            };
            let mut pl = world.get::<&mut AnimationPlayer>(player).expect("a player");
            let on = pl.state(id).is_some_and(|s| s.is_enabled());
            format!("toggle {player:?} {id:?}: {}", pl.set_enabled(id, !on))
        }
        Edit::Fade(p, a, b, seconds) => {
            let Some((player, from)) = pick_state(world, p, a) else {
                return "no state".into();
            };
            let Some((_, to)) = pick_state(world, p, b) else {
                return "no state".into();
            };
            let mut pl = world.get::<&mut AnimationPlayer>(player).expect("a player");
            format!(
                "fade {player:?} {from:?} → {to:?}: {}",
                pl.cross_fade(from, to, *seconds)
            )
        }
        Edit::Unbind(p, s) => {
            let Some((player, id)) = pick_state(world, p, s) else {
                return "no state".into();
            };
            format!(
                "unbind {player:?} {id:?}: {}",
                unbind_clip(world, player, id).is_some()
            )
        }
        Edit::Jump(p, s, time) => {
            let Some((player, id)) = pick_state(world, p, s) else {
                return "no state".into();
            };
            let mut pl = world.get::<&mut AnimationPlayer>(player).expect("a player");
            if let Some(s) = pl.state_mut(id) {
                s.playback.set_time(*time);
            }
            format!("jump {player:?} {id:?} to {time}")
        }
        Edit::Weight(p, s, w) => {
            let Some((player, id)) = pick_state(world, p, s) else {
                return "no state".into();
            };
            let mut pl = world.get::<&mut AnimationPlayer>(player).expect("a player");
            if let Some(s) = pl.state_mut(id) {
                s.playback.weight = *w;
            }
            format!("weight {player:?} {id:?} = {w}")
        }
    }
}

// ---------------------------------------------------------------------------
// 1. Many single-state rigs
// ---------------------------------------------------------------------------

/// 64 rigs of 10 nodes, one single-state player each: absolute and
/// relative, weights 1, below 1 and above 1, nlerp and slerp clips, a clip
/// with shared key times, a clip leaving the root alone, all three loop
/// modes, players on the rig root or on their own entity.
fn single_state_config() -> Config {
    let all = || 0..10;
    let clips = vec![
        ClipSpec {
            rotation: Some(RotationMode::Nlerp),
            ..ClipSpec::on(all())
        },
        ClipSpec {
            rotation: Some(RotationMode::Slerp),
            ..ClipSpec::on(all())
        },
        ClipSpec {
            shared: true,
            ..ClipSpec::on(all())
        },
        ClipSpec::on((1..10).step_by(2)),
    ];
    let players = (0..64)
        .map(|r| PlayerSpec {
            rig: r,
            on_root: r % 3 == 0,
            blend: if r % 5 == 0 {
                BlendMode::Average
            } else {
                BlendMode::Cumulative
            },
            states: vec![StateSpec {
                time: r as f32 * 0.07,
                speed: 1.0 + (r % 3) as f32 * 0.25,
                loop_mode: [LoopMode::Loop, LoopMode::Once, LoopMode::PingPong][r % 3],
                ..StateSpec::new(
                    r % 4,
                    if r % 2 == 0 {
                        ApplyMode::Absolute
                    } else {
                        ApplyMode::Relative
                    },
                    [1.0, 0.35, 1.6, 0.8][(r / 2) % 4],
                )
            }],
            fade: None,
        })
        .collect();
    Config {
        seed: 1,
        rigs: 64,
        nodes: 10,
        round_robin: false,
        no_initial: 0.1,
        clips,
        players,
        bind_order: BindOrder::Forward,
        retag: Retag::None,
    }
}

/// Runs `frames` more frames of `pair` (0.1 s each), checking that they
/// report nothing: what was reported is reported once.
fn assert_quiet(pair: &mut Pair, frames: usize) {
    for _ in 0..frames {
        let f = pair.frame(0.1);
        assert!(
            f.report.events.is_empty(),
            "reported once: {:?}",
            f.report.events
        );
    }
}

#[test]
fn many_single_state_rigs_give_the_same_bits_on_one_two_and_three_threads() {
    let config = single_state_config();
    for threads in [2, 3] {
        let (mut pair, handles) = Pair::new(
            &format!("single-state rigs, {threads} threads"),
            threads,
            Some(0),
            || build(&config),
        );
        assert_eq!(handles.players.len(), 64);
        for dt in [0.0, 0.1, 0.25, 0.033, 0.5, 1.3, 0.01] {
            let f = pair.frame(dt);
            assert!(f.report.events.is_empty(), "{:?}", f.report.events);
            assert!(f.report.nodes_written >= 64 * 5, "{f:?}");
            assert!(f.changed > 0, "the poses move: {f:?}");
        }
    }
}

// ---------------------------------------------------------------------------
// 2. Multi-state players
// ---------------------------------------------------------------------------

/// 40 rigs of 9 nodes, each player with two or three states on
/// overlapping node sets: absolute and relative mixed, weights summing
/// below and above 1, both blend modes, a disabled state, cross-fades that
/// are still running for the first frames.
fn multi_state_config() -> Config {
    use ApplyMode::{Absolute, Relative};
    let clips = vec![
        ClipSpec::on(0..9),
        ClipSpec::on((0..9).step_by(2)),
        ClipSpec::on(3..8),
        ClipSpec {
            shared: true,
            rotation: Some(RotationMode::Slerp),
            ..ClipSpec::on(0..9)
        },
    ];
    let players = (0..40)
        .map(|r| {
            let (blend, states, fade) = match r % 4 {
                0 => (
                    BlendMode::Cumulative,
                    vec![
                        StateSpec::new(0, Absolute, 0.7),
                        StateSpec::new(1, Relative, 0.5),
                    ],
                    None,
                ),
                1 => (
                    BlendMode::Average,
                    vec![
                        StateSpec::new(0, Absolute, 0.9),
                        StateSpec::new(3, Absolute, 0.6),
                        StateSpec::new(2, Relative, 0.4),
                    ],
                    None,
                ),
                2 => (
                    BlendMode::Cumulative,
                    vec![
                        StateSpec::new(1, Relative, 1.0),
                        StateSpec::new(2, Relative, 0.8),
                        StateSpec::new(0, Absolute, 1.0),
                    ],
                    Some((0, 1, 0.6)),
                ),
                _ => (
                    BlendMode::Average,
                    vec![
                        StateSpec {
                            enabled: false,
                            ..StateSpec::new(3, Absolute, 1.0)
                        },
                        StateSpec::new(0, Relative, 0.5),
                        StateSpec {
                            speed: -0.5,
                            loop_mode: LoopMode::PingPong,
                            ..StateSpec::new(1, Absolute, 1.3)
                        },
                    ],
                    Some((1, 0, 0.4)),
                ),
            };
            let states = states
                .into_iter()
                .enumerate()
                .map(|(k, s)| StateSpec {
                    time: (r * 3 + k) as f32 * 0.05,
                    ..s
                })
                .collect();
            PlayerSpec {
                rig: r,
                on_root: r % 5 == 2,
                blend,
                states,
                fade,
            }
        })
        .collect();
    Config {
        seed: 2,
        rigs: 40,
        nodes: 9,
        round_robin: false,
        no_initial: 0.2,
        clips,
        players,
        bind_order: BindOrder::Forward,
        retag: Retag::None,
    }
}

#[test]
fn multi_state_players_with_both_blend_modes_and_cross_fades_give_the_same_bits() {
    let config = multi_state_config();
    let (mut pair, handles) = Pair::new("multi-state players", 2, Some(0), || build(&config));
    for dt in [0.0, 0.1, 0.1, 0.15] {
        let f = pair.frame(dt);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
        assert!(f.changed > 0, "the poses move: {f:?}");
    }
    // Mid-run: re-enable the disabled states (last in the enable order now),
    // start new cross-fades, jump some times.
    let h = handles.clone();
    pair.edit("enable, fade, jump", move |world, _| {
        for (p, &player) in h.players.iter().enumerate() {
            let mut pl = world.get::<&mut AnimationPlayer>(player).expect("a player");
            let ids = &h.states[p];
            match p % 4 {
                3 => {
                    pl.set_enabled(ids[0], true);
                }
                0 => {
                    assert!(pl.cross_fade(ids[0], ids[1], 0.5));
                }
                1 => {
                    if let Some(s) = pl.state_mut(ids[2]) {
                        s.playback.set_time(0.37 + p as f32 * 0.01);
                    }
                }
                _ => {}
            }
        }
    });
    for dt in [0.05, 0.2, 0.2, 0.3, 0.7] {
        let f = pair.frame(dt);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
        assert!(f.changed > 0, "the poses move: {f:?}");
    }
}

// ---------------------------------------------------------------------------
// 3. Storage interleaved against player order
// ---------------------------------------------------------------------------

#[test]
fn storage_interleaved_against_player_order_gives_the_same_bits() {
    let base = multi_state_config();
    let cases = [
        (
            "round-robin spawn, reverse binding",
            true,
            BindOrder::Reverse,
            Retag::None,
        ),
        ("shuffled binding", false, BindOrder::Shuffled, Retag::None),
        (
            "states bound alternately forward and backward",
            false,
            BindOrder::Alternating,
            Retag::None,
        ),
        (
            "targets re-tagged node by node across rigs",
            false,
            BindOrder::Forward,
            Retag::RoundRobin,
        ),
        (
            "targets re-tagged last rig first",
            true,
            BindOrder::Forward,
            Retag::Reverse,
        ),
    ];
    for (label, round_robin, bind_order, retag) in cases {
        let config = Config {
            round_robin,
            bind_order,
            retag,
            ..base.clone()
        };
        let (mut pair, _) = Pair::new(label, 2, Some(0), || build(&config));
        for dt in [0.0, 0.1, 0.2, 0.3] {
            let f = pair.frame(dt);
            assert!(f.report.events.is_empty(), "{label}: {:?}", f.report.events);
            assert!(f.changed > 0, "{label}: the poses move: {f:?}");
        }
    }

    // Root clip bound forward, children clip bound backward: in the roots'
    // archetype the players are stored in one order, in the children's in
    // the other.
    let config = Config {
        clips: vec![ClipSpec::on([0]), ClipSpec::on(1..9)],
        players: (0..40)
            .map(|r| PlayerSpec {
                rig: r,
                on_root: false,
                blend: BlendMode::Cumulative,
                states: vec![
                    StateSpec::new(0, ApplyMode::Absolute, 1.0),
                    StateSpec::new(1, ApplyMode::Relative, 0.75),
                ],
                fade: None,
            })
            .collect(),
        bind_order: BindOrder::Alternating,
        ..base.clone()
    };
    let (mut pair, _) = Pair::new("root and children in opposite orders", 2, Some(0), || {
        build(&config)
    });
    for dt in [0.0, 0.1, 0.2] {
        let f = pair.frame(dt);
        assert_eq!(f.report.nodes_written, 40 * 9, "{f:?}");
    }
}

/// Two rigs `a` and `b` of 12 nodes driven by two players that take every
/// other node of each (`P1`: `a0 b1 a2 b3 …`, `P2`: `b0 a1 b2 a3 …`, `P2`
/// with a second state on the same nodes in reverse track order), the
/// nodes then re-tagged `a0 a1 a2 …, b0 b1 …` so that the two players
/// alternate row by row; plus 24 ordinary rigs with their own players.
fn build_every_other_node() -> (World, ClipLibrary, Handles) {
    let mut rng = Rng::new(3);
    let mut world = World::new();
    let mut library = ClipLibrary::new();
    let track_names: Vec<String> = (0..12).map(|i| format!("t{i}")).collect();
    let reversed: Vec<String> = track_names.iter().rev().cloned().collect();
    let cross = library.add(random_clip(&mut rng, "cross", &track_names, false, None));
    let back = library.add(random_clip(&mut rng, "back", &reversed, true, None));
    let filler = library.add(random_clip(&mut rng, "filler", &names(0..6), false, None));

    let p1 = world.spawn(());
    let p2 = world.spawn(());
    // All of `a` and `b` keep their InitialTransform, so that their tagged
    // children share one archetype.
    let a = spawn_rig(&mut world, &mut rng, 12, 0.0);
    let mut rigs = vec![a.clone()];
    let mut players = vec![p1, p2];
    let fillers: Vec<Vec<Entity>> = (0..12)
        .map(|_| spawn_rig(&mut world, &mut rng, 6, 0.2))
        .collect();
    let b = spawn_rig(&mut world, &mut rng, 12, 0.0);
    let more: Vec<Vec<Entity>> = (0..12)
        .map(|_| spawn_rig(&mut world, &mut rng, 6, 0.2))
        .collect();
    rigs.push(b.clone());

    let mine: Vec<Entity> = (0..12)
        .map(|i| if i % 2 == 0 { a[i] } else { b[i] })
        .collect();
    let theirs: Vec<Entity> = (0..12)
        .map(|i| if i % 2 == 0 { b[i] } else { a[i] })
        .collect();
    let s1 = bind_clip(
        &mut world,
        p1,
        &library,
        cross,
        &Binding::Entities(mine),
        ApplyMode::Absolute,
    )
    .expect("bind");
    let s2 = bind_clip(
        &mut world,
        p2,
        &library,
        cross,
        &Binding::Entities(theirs.clone()),
        ApplyMode::Relative,
    )
    .expect("bind");
    let s3 = bind_clip(
        &mut world,
        p2,
        &library,
        back,
        &Binding::Entities(theirs.into_iter().rev().collect()),
        ApplyMode::Absolute,
    )
    .expect("bind");
    {
        let mut p = world.get::<&mut AnimationPlayer>(p2).expect("a player");
        p.blend = BlendMode::Average;
        if let Some(s) = p.state_mut(s3) {
            s.playback.weight = 0.6;
            s.playback.set_time(0.3);
        }
    }
    let mut states = vec![vec![s1], vec![s2, s3]];
    // The ordinary rigs, bound in reverse order of their spawning.
    for rig in fillers.iter().chain(&more).rev() {
        let player = world.spawn(());
        let s = bind_clip(
            &mut world,
            player,
            &library,
            filler,
            &Binding::Names { root: rig[0] },
            ApplyMode::Absolute,
        )
        .expect("bind");
        players.push(player);
        states.push(vec![s]);
    }
    rigs.extend(fillers.into_iter().chain(more));
    for (i, &e) in a.iter().chain(&b).enumerate() {
        world.insert_one(e, Tag(i as u32)).expect("live");
    }
    let handles = Handles {
        rigs,
        clips: vec![cross, back, filler],
        players,
        states,
    };
    (world, library, handles)
}

#[test]
fn players_taking_every_other_node_of_two_rigs_give_the_same_bits() {
    let (mut pair, handles) = Pair::new(
        "every other node of two rigs",
        2,
        Some(0),
        build_every_other_node,
    );
    let (a, b) = (handles.rigs[0].clone(), handles.rigs[1].clone());
    // The precondition: in the tagged archetype, the two players' nodes
    // alternate row by row.
    let tagged_rows: Vec<u32> = pair
        .world()
        .archetypes()
        .find(|arch| arch.has::<Tag>() && arch.has::<Parent>())
        .expect("the tagged children's archetype")
        .ids()
        .to_vec();
    let expected: Vec<u32> = a[1..].iter().chain(&b[1..]).map(|e| e.id()).collect();
    assert_eq!(tagged_rows, expected);
    for dt in [0.0, 0.1, 0.2, 0.3, 0.05] {
        let f = pair.frame(dt);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
        assert_eq!(f.report.nodes_written, 12 + 12 + 24 * 6, "{f:?}");
        assert!(f.changed > 0, "{f:?}");
    }
}

// ---------------------------------------------------------------------------
// 4. Edits between frames
// ---------------------------------------------------------------------------

/// A mixed scene for the edit tests: 32 rigs of 8 nodes, random states,
/// players bound in a shuffled order (so the storage order is not the
/// players' query order).
fn edit_config(seed: u64) -> Config {
    let mut config = random_config(seed, 32, 8, false, BindOrder::Shuffled, Retag::None);
    // Everything enabled, so that every target is written every frame.
    for p in &mut config.players {
        for s in &mut p.states {
            s.enabled = true;
        }
    }
    config
}

#[test]
fn despawned_and_re_archetyped_targets_are_handled_the_same_on_several_threads() {
    let config = edit_config(4);
    let (mut pair, h) = Pair::new("despawned and moved targets", 2, Some(0), || build(&config));
    pair.frame(0.1);
    pair.frame(0.1);

    // A target of each of three rigs far apart in storage and query order,
    // a root with children (which lose their Parent and move), and a
    // target that loses its LocalTransform but stays alive. The columns
    // shrink under the plan's spans.
    let targeted: HashSet<Entity> = target_list(pair.world()).into_iter().collect();
    let victims: Vec<Entity> = [3usize, 17, 30]
        .iter()
        .map(|&r| {
            *h.rigs[r]
                .iter()
                .rev()
                .find(|e| targeted.contains(e))
                .expect("a target")
        })
        .collect();
    let parent = h.rigs[9][0];
    let stripped = *h.rigs[22]
        .iter()
        .find(|e| targeted.contains(e))
        .expect("a target");
    let mut expected: Vec<(Entity, Entity)> = victims
        .iter()
        .chain([&parent, &stripped])
        .filter(|e| targeted.contains(e))
        .flat_map(|&e| drivers(pair.world(), e).into_iter().map(move |p| (p, e)))
        .collect();
    pair.edit("despawn and strip targets", |world, _| {
        for &v in &victims {
            world.despawn_node(v).expect("a node");
        }
        world.despawn_node(parent).expect("a node");
        world
            .remove_one::<LocalTransform>(stripped)
            .map(|l| bits(&l))
            .expect("a node")
    });
    let f = pair.frame(0.1);
    let mut reported: Vec<(Entity, Entity)> = f
        .report
        .events
        .iter()
        .map(|e| match e {
            SampleEvent::TargetMissing { player, node } => (*player, *node),
            other => panic!("unexpected event {other:?}"),
        })
        .collect();
    reported.sort_by_key(|(p, n)| (p.to_bits(), n.to_bits()));
    expected.sort_by_key(|(p, n)| (p.to_bits(), n.to_bits()));
    assert_eq!(reported, expected, "every vanished target is reported");
    assert!(
        pair.world().get::<&AnimatedBy>(stripped).is_err(),
        "the stripped node's claim is released"
    );
    assert_quiet(&mut pair, 1);

    // Unrelated components on bound nodes: they move archetype, the
    // column rows of the plan no longer hold them.
    let moved: Vec<Entity> = [1usize, 5, 12, 13, 28]
        .iter()
        .filter_map(|&r| h.rigs[r].iter().copied().find(|e| targeted.contains(e)))
        .collect();
    pair.edit("tag targets", |world, _| {
        for (i, &e) in moved.iter().enumerate() {
            world.insert_one(e, Tag(i as u32)).expect("live");
        }
    });
    let f = pair.frame(0.1);
    assert!(f.report.events.is_empty(), "{:?}", f.report.events);
    assert!(f.changed > 0);
    pair.edit("untag one, drop a rest pose", |world, _| {
        world.remove_one::<Tag>(moved[2]).expect("tagged");
        world.remove_one::<InitialTransform>(moved[0]).is_ok()
    });
    for _ in 0..3 {
        let f = pair.frame(0.07);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
    }

    // Moves that keep every column's length, so that the plan's spans
    // still fit and only its per-node check can tell: tag some targets, let
    // the plan be rebuilt, then untag them and tag others of the same
    // archetype in one edit.
    let pairs = same_archetype_pairs(pair.world(), 3);
    assert_eq!(pairs.len(), 3, "enough targets in one archetype");
    pair.edit("tag the first of each pair", |world, _| {
        for &(x, _) in &pairs {
            world.insert_one(x, Tag(100)).expect("live");
        }
    });
    pair.frame(0.1);
    pair.frame(0.1);
    let lengths = |world: &World| world.archetypes().map(|a| a.len()).collect::<Vec<_>>();
    let before = lengths(pair.world());
    pair.edit(
        "untag the first, tag the second of each pair",
        |world, _| {
            for &(x, b) in &pairs {
                world.remove_one::<Tag>(x).expect("tagged");
                world.insert_one(b, Tag(200)).expect("live");
            }
        },
    );
    assert_eq!(
        lengths(pair.world()),
        before,
        "every column kept its length"
    );
    for _ in 0..3 {
        let f = pair.frame(0.1);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
        assert!(f.changed > 0);
    }
}

#[test]
fn targets_vanishing_while_the_plan_still_fits_are_reported_in_query_order() {
    let config = edit_config(9);
    let (mut pair, _) = Pair::new("targets vanishing, plan still fits", 2, Some(0), || {
        build(&config)
    });
    pair.frame(0.1);
    pair.frame(0.1);
    // Despawning the players stored last leaves their nodes at the end of
    // the columns, driven by nobody: later removals shrink the columns
    // without cutting into the plan's spans.
    let spare = last_rows_drivers(pair.world(), 6);
    pair.edit("despawn the players stored last", |world, _| {
        spare
            .iter()
            .map(|&p| world.despawn(p).is_ok())
            .collect::<Vec<_>>()
    });
    pair.frame(0.1);
    pair.frame(0.1);

    // One leaf target of each of four players spread over the query order
    // (which the shuffled binding made unlike the storage order).
    let order = query_order(pair.world());
    let leaves = leaf_targets(pair.world());
    let mut expected: Vec<SampleEvent> = Vec::new();
    for k in [1, 3, 5, 7] {
        let player = order[k * order.len() / 8];
        if let Some(&node) = leaves
            .iter()
            .find(|&&l| drivers(pair.world(), l) == [player])
        {
            expected.push(SampleEvent::TargetMissing { player, node });
        }
    }
    assert!(expected.len() >= 3, "{expected:?}");
    let victims: Vec<Entity> = expected
        .iter()
        .rev()
        .filter_map(|e| match e {
            SampleEvent::TargetMissing { node, .. } => Some(*node),
            _ => None,
        })
        .collect();
    pair.edit("despawn four leaf targets", |world, _| {
        victims
            .iter()
            .map(|&v| world.despawn_node(v).is_ok())
            .collect::<Vec<_>>()
    });
    let f = pair.frame(0.1);
    assert_eq!(
        f.report.events, expected,
        "reported in the players' query order"
    );
    assert_quiet(&mut pair, 2);
}

#[test]
fn removed_clips_are_reported_in_the_same_order_on_several_threads() {
    // Several states per player on the same clips, so one removal hits many
    // players, some twice.
    let mut config = edit_config(5);
    for (p, spec) in config.players.iter_mut().enumerate() {
        spec.states
            .push(StateSpec::new(p % 2, ApplyMode::Relative, 0.5));
    }
    let (mut pair, h) = Pair::new("removed clips", 2, Some(0), || build(&config));
    pair.frame(0.1);
    pair.frame(0.1);
    let (c0, c1) = (h.clips[0], h.clips[1]);
    // A player that plays clip 0 and, through another state, a node `b`
    // that the same edit moves to another row (see
    // `same_archetype_pairs`): it has to be redone on the calling thread,
    // and its ClipRemoved must still be reported once.
    let players_now = players(pair.world());
    let (b, x) = players_now
        .iter()
        .filter(|p| p.states.iter().any(|s| s.clip == c0))
        .flat_map(|p| {
            p.states
                .iter()
                .filter(|s| s.clip != c0)
                .flat_map(|s| s.targets.iter().flatten().copied())
        })
        .filter(|&b| pair.world().get::<&Parent>(b).is_ok())
        .find_map(|b| {
            let home = place(pair.world(), b)?.0;
            let owner = drivers(pair.world(), b);
            target_list(pair.world())
                .into_iter()
                .find(|&x| {
                    pair.world().get::<&Parent>(x).is_ok()
                        && place(pair.world(), x).map(|p| p.0) == Some(home)
                        && drivers(pair.world(), x) != owner
                })
                .map(|x| (b, x))
        })
        .expect("a node of a clip-0 player, and another one of its archetype");
    pair.edit("tag x", |world, _| world.insert_one(x, Tag(1)).is_ok());
    pair.frame(0.1);
    pair.frame(0.1);
    pair.edit("remove clip 0, untag x, tag b", |world, library| {
        (
            library.remove(c0).is_some(),
            world.remove_one::<Tag>(x).is_ok(),
            world.insert_one(b, Tag(2)).is_ok(),
        )
    });
    let f = pair.frame(0.1);
    let removed = f
        .report
        .events
        .iter()
        .filter(|e| matches!(e, SampleEvent::ClipRemoved { clip, .. } if *clip == c0))
        .count();
    assert!(removed >= 16, "clip 0 was played by many players: {f:?}");
    assert_eq!(removed, f.report.events.len(), "{f:?}");
    pair.frame(0.1);
    // Two clips at once, and a target despawned in the same frame.
    let node = target_list(pair.world())[10];
    pair.edit(
        "remove clips 1 and 2, despawn a target",
        |world, library| {
            (
                library.remove(c1).is_some(),
                library.remove(h.clips[2]).is_some(),
                world.despawn_node(node).is_ok(),
            )
        },
    );
    let f = pair.frame(0.1);
    assert!(f.report.events.len() > 1, "{f:?}");
    assert_quiet(&mut pair, 2);
}

#[test]
fn players_spawned_and_despawned_between_frames_give_the_same_bits() {
    let config = edit_config(6);
    let (mut pair, h) = Pair::new("players spawned and despawned", 2, Some(0), || {
        build(&config)
    });
    pair.frame(0.1);
    pair.frame(0.1);
    let spawn = |seed: u64, on_root: bool| Edit::SpawnPlayer {
        seed,
        clip: Pick(seed as usize * 0x1357_9bdf),
        absolute: seed.is_multiple_of(2),
        on_root,
    };
    for (i, edit) in [spawn(100, false), spawn(101, true)].iter().enumerate() {
        let done = pair.edit(&format!("spawn player {i}"), |w, l| apply(edit, w, l));
        assert!(done.contains("Ok("), "{done}");
    }
    let f = pair.frame(0.1);
    assert!(f.report.events.is_empty(), "{:?}", f.report.events);
    // The despawned player is not a node, so its rig survives it.
    let gone_index = (4..h.players.len())
        .find(|&p| pair.world().get::<&LocalTransform>(h.players[p]).is_err())
        .expect("a player on an entity of its own");
    let (gone, removed) = (h.players[gone_index], h.players[20]);
    assert_ne!(gone, removed);
    pair.edit("despawn one player, remove another", |world, _| {
        (
            world.despawn(gone).is_ok(),
            remove_player(world, removed).is_some(),
        )
    });
    for _ in 0..2 {
        let f = pair.frame(0.1);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
    }
    // A new player taking over the nodes of the despawned one (its claims
    // are stale).
    let rig = h.rigs[gone_index].clone();
    let bound = pair.edit("bind a new player on the orphaned rig", |world, library| {
        let player = world.spawn(());
        let clip = library.iter().map(|(id, _)| id).next().expect("a clip");
        bind_clip(
            world,
            player,
            library,
            clip,
            &Binding::Names { root: rig[0] },
            ApplyMode::Absolute,
        )
        .map(|s| (player, s))
    });
    let (player, _) = bound.expect("the stale claims are taken over");
    assert!(
        claims(pair.world()).iter().any(|&(_, by)| by == player),
        "the new player claims its nodes"
    );
    for _ in 0..3 {
        let f = pair.frame(0.1);
        assert!(f.report.events.is_empty(), "{:?}", f.report.events);
    }
}

#[test]
fn an_entity_id_reused_at_a_dead_targets_row_is_not_written() {
    let config = edit_config(7);
    let (mut pair, _) = Pair::new("id reused at the same row", 2, Some(0), || build(&config));
    // Two quiet frames: the plan of the parallel path is built and current.
    pair.frame(0.1);
    pair.frame(0.1);
    let marker = LocalTransform::new(
        Vec3::new(42.0, -42.0, 42.0),
        Quat::from_rotation_x(1.0),
        Vec3::splat(3.0),
    );
    for pick in 0..3 {
        let (dead, new) = pair
            .edit(&format!("reuse id {pick}"), |world, _| {
                reuse_last_row(world, pick, marker)
            })
            .expect("a target at the last row of its archetype");
        let owners = drivers(pair.world(), dead);
        assert_eq!(owners.len(), 1, "{dead:?} is driven by one player");
        let f = pair.frame(0.1);
        assert_eq!(
            f.report.events,
            [SampleEvent::TargetMissing {
                player: owners[0],
                node: dead
            }],
            "the dead target is reported"
        );
        for (side, world) in [("1 thread", pair.world()), ("2 threads", &pair.many.world)] {
            let local = *world.get::<&LocalTransform>(new).expect("the new node");
            assert_eq!(
                bits(&local),
                bits(&marker),
                "{side}: the new entity is not written"
            );
        }
        pair.frame(0.1);
        pair.frame(0.1);
    }
}

// ---------------------------------------------------------------------------
// 5. Random scenes and edits
// ---------------------------------------------------------------------------

fn bind_order() -> impl Strategy<Value = BindOrder> {
    prop_oneof![
        Just(BindOrder::Forward),
        Just(BindOrder::Reverse),
        Just(BindOrder::Shuffled),
        Just(BindOrder::Alternating),
    ]
}

fn retag() -> impl Strategy<Value = Retag> {
    prop_oneof![
        Just(Retag::None),
        Just(Retag::RoundRobin),
        Just(Retag::Reverse)
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    let i = || any::<usize>().prop_map(Pick);
    prop_oneof![
        2 => i().prop_map(Edit::DespawnTarget),
        1 => i().prop_map(Edit::StripLocal),
        3 => i().prop_map(Edit::Retag),
        3 => (i(), i()).prop_map(|(a, b)| Edit::SwapTag(a, b)),
        1 => i().prop_map(Edit::DropInitial),
        1 => i().prop_map(Edit::RemoveClip),
        2 => (any::<u64>(), i(), any::<bool>(), any::<bool>()).prop_map(
            |(seed, clip, absolute, on_root)| Edit::SpawnPlayer { seed, clip, absolute, on_root }
        ),
        1 => i().prop_map(Edit::DespawnPlayer),
        1 => i().prop_map(Edit::RemovePlayer),
        2 => i().prop_map(Edit::ReuseId),
        2 => (i(), i()).prop_map(|(p, s)| Edit::Toggle(p, s)),
        1 => (i(), i(), i(), 0.0f32..0.8).prop_map(|(p, a, b, d)| Edit::Fade(p, a, b, d)),
        1 => (i(), i()).prop_map(|(p, s)| Edit::Unbind(p, s)),
        1 => (i(), i(), -1.0f32..3.0).prop_map(|(p, s, t)| Edit::Jump(p, s, t)),
        1 => (i(), i(), 0.0f32..1.6).prop_map(|(p, s, w)| Edit::Weight(p, s, w)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_scenes_and_edits_give_the_same_bits_on_one_and_two_threads(
        seed in any::<u64>(),
        rigs in 1usize..24,
        nodes in 1usize..MAX_NODES,
        round_robin in any::<bool>(),
        order in bind_order(),
        retag in retag(),
        frames in proptest::collection::vec(
            (proptest::collection::vec(edit(), 0..4), 0.0f32..0.3),
            1..8,
        ),
    ) {
        let config = random_config(seed, rigs, nodes, round_robin, order, retag);
        let (mut pair, _) = Pair::new("random scene", 2, Some(0), || build(&config));
        pair.frame(0.05);
        for (edits, dt) in &frames {
            for edit in edits {
                pair.edit(&format!("{edit:?}"), |w, l| apply(edit, w, l));
            }
            pair.frame(*dt);
        }
    }
}

// ---------------------------------------------------------------------------
// 6. The default threshold
// ---------------------------------------------------------------------------

#[test]
fn a_small_scene_below_the_default_threshold_gives_the_same_bits() {
    let config = random_config(8, 6, 5, false, BindOrder::Forward, Retag::None);
    let (mut pair, _) = Pair::new("default threshold", 2, None, || build(&config));
    for dt in [0.0, 0.1, 0.2] {
        pair.frame(dt);
    }
    pair.edit("despawn a target", |world, _| {
        let node = target_list(world)[0];
        world.despawn_node(node).is_ok()
    });
    let f = pair.frame(0.1);
    assert_eq!(f.report.events.len(), 1, "{f:?}");
}

/// A marker that moves a node to another archetype.
#[derive(Clone, Copy, Debug)]
struct CloneTag;

/// A marker that gives a player entity an archetype of its own.
#[derive(Clone, Copy, Debug)]
struct PlayerTag;

/// A clip holding `target` at `v` (step keys).
fn hold(name: &str, target: &str, v: Vec3) -> Clip {
    Clip::builder(name, 1.0)
        .translation_channel(
            target,
            RawChannel::new(Interpolation::Step, [(0.0, v), (1.0, v)]),
        )
        .build()
        .expect("a valid clip")
}

/// Found in review. Player Y drives M (one archetype) and N (another); Z
/// drives Q (M's archetype, after M); X, first in query order, holds a copy
/// of Y's player with the state on M unbound and the one on N at weight
/// 0.25, so X and Y both drive N. The plan would put Y and Z in tasks and X
/// on the calling thread, after them; on one thread Y, later in query
/// order, writes N last.
fn cloned_player_scene() -> (World, ClipLibrary, Entity) {
    let mut world = World::new();
    let mut lib = ClipLibrary::new();
    let cm = lib.add(hold("m", "m", Vec3::X));
    let cn = lib.add(hold("n", "n", Vec3::new(0.0, 8.0, 0.0)));
    let cq = lib.add(hold("q", "q", Vec3::Z));
    let x = world.spawn((AnimationPlayer::new(),));
    let m = world.spawn_node(LocalTransform::IDENTITY);
    let n = world.spawn_node(LocalTransform::IDENTITY);
    world.insert_one(n, CloneTag).expect("live");
    let q = world.spawn_node(LocalTransform::IDENTITY);
    let y = world.spawn((PlayerTag,));
    let z = world.spawn((PlayerTag,));
    for (player, clip, node) in [(y, cm, m), (y, cn, n), (z, cq, q)] {
        bind_clip(
            &mut world,
            player,
            &lib,
            clip,
            &Binding::Entities(vec![node]),
            ApplyMode::Absolute,
        )
        .expect("free nodes");
    }
    let mut copy = AnimationPlayer::clone(&world.get::<&AnimationPlayer>(y).expect("a player"));
    let on_n = copy.states()[1].id();
    copy.state_mut(on_n).expect("a state").playback.weight = 0.25;
    world.insert_one(x, copy).expect("live");
    let on_m = world.get::<&AnimationPlayer>(x).expect("a player").states()[0].id();
    unbind_clip(&mut world, x, on_m).expect("bound");
    (world, lib, n)
}

#[test]
fn copies_of_a_player_sharing_a_node_give_the_same_bits_on_one_and_two_threads() {
    let mut poses = Vec::new();
    for threads in [1, 2] {
        let (mut world, lib, n) = cloned_player_scene();
        let mut scratch = SampleScratch::new();
        scratch.set_min_parallel_nodes(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        let report = pool.install(|| sample_animations(&mut world, &lib, &mut scratch));
        assert_eq!(report.nodes_written, 4, "{threads} threads: {report:?}");
        poses.push(bits(&world.get::<&LocalTransform>(n).expect("a node")));
    }
    assert_eq!(poses[0], poses[1], "node N differs between 1 and 2 threads");
}
