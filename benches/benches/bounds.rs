//! The bounds pass and the render-list query on the crowd
//! (`docs/SCENES.md`: `humanoids` with rigs on a grid and one box object
//! per joint), beside the plain-array [`BoundsBaseline`].
//!
//! Group `bounds`: frames of the crowd (the workload's edit, propagation,
//! the bounds pass), one part of each timed, so that each part meets the
//! caches a frame leaves. `humanoids/W/1`: the `update_bounds` pass of
//! workload `W`: `dynamic` (every joint moves), `sparse` (1 %), `static`
//! (nothing); `humanoids/propagate_dynamic/1`: the propagation pass of the
//! `dynamic` frames, the ratio's denominator; `humanoids/baseline/1`: the
//! floor's full pass, and `humanoids/baseline_sparse/1` its pass over the
//! sparse frame's moved nodes, each after the frame's propagation;
//! `humanoids/relink/1`: the pass after a frame whose only edit moves one
//! joint to another rig (`set_parent_keep_world`), which renews the order
//! (docs/PERFORMANCE.md, "A relink with objects").
//!
//! Group `propagate`: the `dynamic` propagation pass alone, in a loop of
//! propagations, without objects (`humanoids/dynamic/1`) and with them
//! (`humanoids/dynamic_objects/1`), to show objects cost propagation
//! nothing. Group `cull`: the crowd camera's `query_frustum`
//! (`humanoids/frustum/1`) and the floor's flat test of every object box
//! (`humanoids/flat/1`).

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, Criterion, Throughput, criterion_group, criterion_main};
use hecs_scene::fixtures::{Fixture, JOINT_BOX_HALF, Workload, crowd_frustum, setup_crowd};
use hecs_scene::{BoundsCache, SceneGraphExt, WorldTransformA, update_bounds};
use hecs_scene_benches::{Baseline, BoundsBaseline, EcsScene, sparse_flags};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The crowd, propagated and bounded once.
fn crowd() -> (EcsScene, BoundsCache) {
    let mut ecs = EcsScene::new(Fixture::Humanoids);
    setup_crowd(&mut ecs.world, &ecs.entities, &mut ecs.plan);
    ecs.propagate();
    let mut bounds = BoundsCache::new();
    update_bounds(&ecs.world, &ecs.cache, &mut bounds);
    (ecs, bounds)
}

/// The floor on the same crowd; checked against the real pass bit for bit.
fn floor(ecs: &EcsScene, bounds: &BoundsCache) -> (BoundsBaseline, Vec<WorldTransformA>) {
    let worlds = Baseline::from_plan(&ecs.plan).worlds;
    let floor = BoundsBaseline::new(&ecs.plan.parents, JOINT_BOX_HALF, &worlds);
    for (i, &node) in ecs.entities.iter().enumerate() {
        let b = bounds.node_bounds(node).expect("every joint has a box");
        let f = floor.node_box[i];
        assert!(
            b.min() == f.min.into() && b.max() == f.max.into(),
            "node {i}: bounds pass and floor differ"
        );
    }
    (floor, worlds)
}

/// The time `f` takes.
fn timed<T>(f: impl FnOnce() -> T) -> Duration {
    let start = Instant::now();
    black_box(f());
    start.elapsed()
}

/// Benchmark `id` of `group`: `frame` runs one frame and returns the time
/// of its measured part.
fn frames(group: &mut BenchmarkGroup<'_, WallTime>, id: &str, mut frame: impl FnMut() -> Duration) {
    group.bench_function(id, |b| {
        b.iter_custom(|iters| (0..iters).map(|_| frame()).sum())
    });
}

/// Each measurement is one frame of the crowd (the workload's edit, the
/// propagation pass, the bounds pass or the floor's), of which one part is
/// timed, so that every part finds the caches as a frame leaves them.
fn bounds_pass(c: &mut Criterion) {
    let (mut ecs, mut bounds) = crowd();
    let (mut floor, worlds) = floor(&ecs, &bounds);
    let n = ecs.len() as u64;
    let mut group = c.benchmark_group("bounds");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .throughput(Throughput::Elements(n));
    for workload in [Workload::Dynamic, Workload::Sparse, Workload::Static] {
        frames(&mut group, &format!("humanoids/{workload}/1"), || {
            ecs.apply(workload);
            ecs.propagate();
            timed(|| update_bounds(&ecs.world, &ecs.cache, &mut bounds))
        });
    }
    frames(&mut group, "humanoids/propagate_dynamic/1", || {
        ecs.apply(Workload::Dynamic);
        let t = timed(|| ecs.propagate());
        update_bounds(&ecs.world, &ecs.cache, &mut bounds);
        t
    });
    frames(&mut group, "humanoids/baseline/1", || {
        ecs.apply(Workload::Dynamic);
        ecs.propagate();
        timed(|| floor.pass(black_box(&worlds)))
    });
    // The floor of the sparse frame: the nodes it moves flagged as
    // propagation flags them, their world transforms moved (every other
    // frame's set of worlds is shifted), so that their boxes and their
    // ancestors' change as in the real frame.
    let shifted: Vec<WorldTransformA> = worlds
        .iter()
        .map(|w| WorldTransformA {
            translation: w.translation + glam::Vec3A::X * 1e-3,
            ..*w
        })
        .collect();
    let mut changed = vec![false; ecs.len()];
    let mut frame = 0;
    frames(&mut group, "humanoids/baseline_sparse/1", || {
        frame += 1;
        sparse_flags(&ecs.plan.parents, frame, &mut changed);
        ecs.apply(Workload::Sparse);
        ecs.propagate();
        let w = if frame % 2 == 0 { &worlds } else { &shifted };
        timed(|| floor.pass_changed(black_box(w), &changed))
    });
    // Last, as it edits the hierarchy: a hand of rig 5 goes to rig 7's or
    // rig 8's root, every frame another.
    let (hand, roots) = (
        ecs.entities[5 * 68 + 20],
        [ecs.entities[7 * 68], ecs.entities[8 * 68]],
    );
    let mut frame = 0;
    frames(&mut group, "humanoids/relink/1", || {
        frame += 1;
        let moved = ecs.world.set_parent_keep_world(hand, roots[frame % 2]);
        assert!(moved.is_ok(), "the joint moves: {moved:?}");
        ecs.propagate();
        timed(|| update_bounds(&ecs.world, &ecs.cache, &mut bounds))
    });
    group.finish();
}

fn propagation_with_objects(c: &mut Criterion) {
    let mut bare = EcsScene::new(Fixture::Humanoids);
    let (mut with, _) = crowd();
    let n = bare.len() as u64;
    let mut group = c.benchmark_group("propagate");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .throughput(Throughput::Elements(n));
    for (id, ecs) in [("dynamic", &mut bare), ("dynamic_objects", &mut with)] {
        group.bench_function(format!("humanoids/{id}/1"), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    ecs.apply(Workload::Dynamic);
                    let start = Instant::now();
                    black_box(ecs.propagate());
                    total += start.elapsed();
                }
                total
            });
        });
    }
    group.finish();
}

fn cull(c: &mut Criterion) {
    let (ecs, bounds) = crowd();
    let (floor, _) = floor(&ecs, &bounds);
    let frustum = crowd_frustum();
    let mut list = Vec::new();
    bounds
        .query_frustum(&ecs.cache, &frustum, u32::MAX, &mut list)
        .expect("the bounds are current");
    assert_eq!(
        list.len(),
        floor.cull_flat(&frustum),
        "render list and floor differ"
    );
    let mut group = c.benchmark_group("cull");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .throughput(Throughput::Elements(ecs.len() as u64));
    group.bench_function("humanoids/frustum/1", |b| {
        b.iter(|| bounds.query_frustum(&ecs.cache, black_box(&frustum), u32::MAX, &mut list));
    });
    group.bench_function("humanoids/flat/1", |b| {
        b.iter(|| black_box(floor.cull_flat(black_box(&frustum))));
    });
    group.finish();
}

criterion_group!(benches, bounds_pass, propagation_with_objects, cull);
criterion_main!(benches);
