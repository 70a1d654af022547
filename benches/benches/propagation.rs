//! `propagate_transforms` on the standard scenes (`docs/SCENES.md`).
//!
//! Ids are `scene/workload/threads` in the group `propagate`, each run on a
//! rayon pool of that many threads (1 and 2). For
//! `dynamic`, `sparse` and `static` only the propagation pass is timed (the
//! workload's edit runs outside the clock); for `reparent` the hierarchy
//! edits and the pass are timed together. `scene/baseline/1` is one full
//! pass of the plain-array [`Baseline`] after the `dynamic` edit, the floor
//! the ECS figures are compared with (`scene/baseline/2`: the same loop cut
//! at tree boundaries over two threads); `scene/baseline_vec3/1` is the same
//! loop writing `WorldTransform`s (`Vec3` fields), to show the layout cost.
//! `scene/W_tracked/1` is workload `W` with the cache in tracked mode, the
//! fixture's marks timed with the pass.
//! `humanoids/dynamic_after_despawn/*` is `dynamic` after one joint was
//! despawned: hecs moves the archetype's last row into the hole, so storage
//! is no longer quite parents-first.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hecs_scene::fixtures::{Fixture, FlatHierarchy, Workload};
use hecs_scene::{LocalTransform, SceneGraphExt, WorldTransform};
use hecs_scene_benches::{Baseline, EcsScene};
use std::hint::black_box;
use std::time::{Duration, Instant};

/// One full baseline pass.
type Pass = fn(&mut Baseline);

/// The pool sizes every figure is taken with.
const THREADS: [usize; 2] = [1, 2];

fn pool(threads: usize) -> rayon::ThreadPool {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool,
        Err(e) => panic!("cannot start {threads} threads: {e}"),
    }
}

/// Spawns the scene and checks that the ECS pass and the baseline agree
/// bit for bit, so the two sides of every ratio do the same work.
fn build(scene: Fixture, plan: &FlatHierarchy) -> EcsScene {
    let ecs = EcsScene::from_plan(scene, plan.clone());
    let baseline = Baseline::from_plan(plan);
    let aligned: Vec<WorldTransform> = baseline.worlds.iter().map(|&w| w.into()).collect();
    assert!(
        ecs.world_transforms() == aligned && aligned == baseline.worlds_vec3,
        "{scene}: ECS and baseline world transforms differ"
    );
    let mut parallel = baseline.clone();
    parallel.worlds.fill(hecs_scene::WorldTransformA::IDENTITY);
    pool(2).install(|| parallel.propagate_parallel());
    assert!(
        parallel.worlds == baseline.worlds,
        "{scene}: parallel and sequential baselines differ"
    );
    ecs
}

/// Times `iters` frames of `workload`: the edit is outside the clock unless
/// it is `reparent`, whose edits are part of what is measured.
fn time_frames(ecs: &mut EcsScene, workload: Workload, iters: u64) -> Duration {
    let n = ecs.len();
    let mut total = Duration::ZERO;
    let mut edits = Vec::new();
    for _ in 0..iters {
        let stats = if workload == Workload::Reparent {
            // Choosing the edits is the fixture's work: not timed.
            ecs.choose_reparents(&mut edits);
            let start = Instant::now();
            ecs.apply_reparents(&edits);
            let stats = ecs.propagate();
            total += start.elapsed();
            ecs.mirror_reparents(&edits);
            stats
        } else {
            ecs.apply(workload);
            // A tracked cache's marks are the frame's cost: timed.
            let start = Instant::now();
            if ecs.cache.tracks_changes() {
                ecs.mark(workload);
            }
            let stats = ecs.propagate();
            total += start.elapsed();
            stats
        };
        black_box(&stats);
        // Make sure each frame did the work its workload names.
        match workload {
            Workload::Dynamic => assert!(!stats.rebuilt && stats.updated == n),
            // A dirty root may take its whole tree along (all of `wide`).
            Workload::Sparse => assert!(!stats.rebuilt && stats.updated > 0),
            Workload::Static => assert!(!stats.rebuilt && stats.updated == 0),
            Workload::Reparent => assert_eq!(stats.nodes, n),
        }
    }
    total
}

fn propagate(c: &mut Criterion) {
    let mut group = c.benchmark_group("propagate");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2));
    for scene in Fixture::ALL {
        let plan = scene.plan();
        group.throughput(Throughput::Elements(plan.len() as u64));

        let mut baseline: Option<Baseline> = None;
        let passes: [(&str, usize, Pass); 3] = [
            ("baseline", 1, Baseline::propagate),
            ("baseline", 2, Baseline::propagate_parallel),
            ("baseline_vec3", 1, Baseline::propagate_vec3),
        ];
        for (id, threads, pass) in passes {
            let pool = pool(threads);
            group.bench_function(format!("{scene}/{id}/{threads}"), |b| {
                let baseline = baseline.get_or_insert_with(|| Baseline::from_plan(&plan));
                b.iter_custom(|iters| {
                    pool.install(|| {
                        let mut total = Duration::ZERO;
                        for _ in 0..iters {
                            baseline.apply_dynamic();
                            let start = Instant::now();
                            pass(baseline);
                            total += start.elapsed();
                            black_box(&*baseline);
                        }
                        total
                    })
                });
            });
        }
        drop(baseline);

        // Built on first use, so a filter that skips the scene skips the
        // spawn too; `reparent` comes last because it changes the hierarchy.
        let mut ecs: Option<EcsScene> = None;
        let workloads: &[Workload] = match scene {
            Fixture::Forest | Fixture::Humanoids => &Workload::ALL,
            _ => &[Workload::Dynamic, Workload::Sparse, Workload::Static],
        };
        for &workload in workloads {
            for threads in THREADS {
                let pool = pool(threads);
                group.bench_function(format!("{scene}/{workload}/{threads}"), |b| {
                    let ecs = ecs.get_or_insert_with(|| build(scene, &plan));
                    b.iter_custom(|iters| pool.install(|| time_frames(ecs, workload, iters)));
                });
            }
        }
        drop(ecs);
        if scene == Fixture::Humanoids {
            let mut despawned: Option<EcsScene> = None;
            for threads in THREADS {
                let pool = pool(threads);
                group.bench_function(format!("{scene}/dynamic_after_despawn/{threads}"), |b| {
                    let ecs = despawned.get_or_insert_with(|| {
                        let mut ecs = build(scene, &plan);
                        // The last joint of rig 10, a leaf.
                        let leaf = ecs.entities[10 * 68 + 67];
                        if let Err(e) = ecs.world.despawn_node(leaf) {
                            panic!("despawn: {e}");
                        }
                        ecs.propagate();
                        ecs
                    });
                    b.iter_custom(|iters| {
                        pool.install(|| {
                            // The first pass after the rebuild is not timed.
                            ecs.propagate();
                            let n = ecs.len() - 1;
                            let mut total = Duration::ZERO;
                            for _ in 0..iters {
                                for local in ecs.world.query_mut::<&mut LocalTransform>() {
                                    local.translation.x += 0.0001;
                                }
                                let start = Instant::now();
                                let stats = ecs.propagate();
                                total += start.elapsed();
                                assert!(!stats.rebuilt && stats.updated == n);
                            }
                            total
                        })
                    });
                });
            }
        }
        // The same frames in tracked mode (one thread: a tracked pass runs
        // on the calling thread), the marks timed with the pass.
        let mut tracked: Option<EcsScene> = None;
        let one = pool(1);
        for workload in [Workload::Static, Workload::Sparse, Workload::Dynamic] {
            group.bench_function(format!("{scene}/{workload}_tracked/1"), |b| {
                let ecs = tracked.get_or_insert_with(|| {
                    let mut ecs = build(scene, &plan);
                    ecs.cache.track_changes(true);
                    ecs.cache.set_verify_interval(None);
                    // The first tracked pass puts the log in place.
                    ecs.propagate();
                    ecs
                });
                b.iter_custom(|iters| one.install(|| time_frames(ecs, workload, iters)));
            });
        }
        drop(tracked);
        // The same frames with `trust_world_transforms(false)`: what the
        // world-transform compare costs.
        if matches!(scene, Fixture::Forest | Fixture::Humanoids) {
            let mut verified: Option<EcsScene> = None;
            for workload in [Workload::Dynamic, Workload::Static] {
                for threads in THREADS {
                    let pool = pool(threads);
                    group.bench_function(format!("{scene}/{workload}_verified/{threads}"), |b| {
                        let ecs = verified.get_or_insert_with(|| {
                            let mut ecs = build(scene, &plan);
                            ecs.cache.trust_world_transforms(false);
                            ecs
                        });
                        b.iter_custom(|iters| pool.install(|| time_frames(ecs, workload, iters)));
                    });
                }
            }
        }
    }
    group.finish();
}

criterion_group!(benches, propagate);
criterion_main!(benches);
