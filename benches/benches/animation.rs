//! Animation benches: the sampling kernel per interpolation on a clip shared
//! by many instances, and the `animated` workload of the standard scenes
//! (4,000 humanoid rigs: advance + sample + propagate) beside its
//! plain-array baseline.
//!
//! Groups: `sample_track` (ids `interpolation/instances`, throughput in
//! tracks) and `animated` (ids `humanoids/animated/1` and
//! `humanoids/baseline/1`, throughput in nodes).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Quat, Vec3};
use hecs::World;
use hecs_scene::Scene;
use hecs_scene::animation::{
    ApplyMode, Clip, Interpolation, RawChannel, RotationMode, sample_track,
};
use hecs_scene::fixtures::{Fixture, animated_clip, setup_animated};
use hecs_scene_benches::AnimatedBaseline;
use std::hint::black_box;
use std::time::Duration;

/// Tracks per clip and keys per channel, as in the `animated` clip.
const TRACKS: usize = 68;
const KEYS: usize = 30;
/// Clip instances sampling the one clip, each at its own time.
const INSTANCES: usize = 1000;

fn clip(interpolation: Interpolation, mode: RotationMode) -> Clip {
    let mut b = Clip::builder("bench", 1.0);
    for j in 0..TRACKS {
        let name = format!("joint{j}");
        let key = |k: usize| {
            (
                k as f32 / (KEYS - 1) as f32,
                (k as f32 * 0.7 + j as f32).sin(),
            )
        };
        let keys = (0..KEYS).map(key);
        if interpolation == Interpolation::Cubic {
            b = b
                .translation_channel(
                    &name,
                    RawChannel::cubic(keys.clone().map(|(t, s)| {
                        (
                            t,
                            Vec3::splat(0.1),
                            Vec3::new(s, 0.5, -s),
                            Vec3::splat(-0.1),
                        )
                    })),
                )
                .rotation_channel(
                    &name,
                    mode,
                    RawChannel::cubic(keys.clone().map(|(t, s)| {
                        (
                            t,
                            Quat::from_xyzw(0.0, 0.01, 0.0, 0.0),
                            Quat::from_rotation_x(0.3 * s),
                            Quat::from_xyzw(0.0, -0.01, 0.0, 0.0),
                        )
                    })),
                )
                .scale_channel(
                    &name,
                    RawChannel::cubic(
                        keys.map(|(t, s)| (t, Vec3::ZERO, Vec3::splat(1.0 + 0.1 * s), Vec3::ZERO)),
                    ),
                );
        } else {
            b = b
                .translation(
                    &name,
                    interpolation,
                    keys.clone().map(|(t, s)| (t, Vec3::new(s, 0.5, -s))),
                )
                .rotation(
                    &name,
                    interpolation,
                    mode,
                    keys.clone()
                        .map(|(t, s)| (t, Quat::from_rotation_x(0.3 * s))),
                )
                .scale(
                    &name,
                    interpolation,
                    keys.map(|(t, s)| (t, Vec3::splat(1.0 + 0.1 * s))),
                );
        }
    }
    match b.build() {
        Ok(c) => c,
        Err(e) => panic!("bench clip: {e}"),
    }
}

fn sampling(c: &mut Criterion) {
    let mut group = c.benchmark_group("sample_track");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements((TRACKS * INSTANCES) as u64));
    for (name, interpolation, mode) in [
        ("linear_nlerp", Interpolation::Linear, RotationMode::Nlerp),
        ("linear_slerp", Interpolation::Linear, RotationMode::Slerp),
        ("spline", Interpolation::Spline, RotationMode::Nlerp),
        ("cubic", Interpolation::Cubic, RotationMode::Slerp),
    ] {
        let clip = clip(interpolation, mode);
        let end = clip.end(ApplyMode::Absolute);
        let mut times: Vec<f32> = (0..INSTANCES).map(|i| (i as f32 * 0.0137) % 1.0).collect();
        let mut cursors = vec![[0u32; 3]; TRACKS * INSTANCES];
        group.bench_function(format!("{name}/{INSTANCES}"), |b| {
            b.iter(|| {
                for (i, t) in times.iter_mut().enumerate() {
                    *t = (*t + 1.0 / 60.0) % 1.0;
                    for (j, track) in clip.tracks().iter().enumerate() {
                        black_box(sample_track(track, *t, end, &mut cursors[i * TRACKS + j]));
                    }
                }
            });
        });
    }
    group.finish();
}

fn animated(c: &mut Criterion) {
    let mut group = c.benchmark_group("animated");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    let plan = Fixture::Humanoids.plan();
    group.throughput(Throughput::Elements(plan.len() as u64));
    // Both baseline frames do the same work, to the bit.
    let (mut one, mut two) = (
        AnimatedBaseline::new(&animated_clip(), 40),
        AnimatedBaseline::new(&animated_clip(), 40),
    );
    for _ in 0..3 {
        one.frame(0.1);
        two.frame_parallel(0.1);
    }
    assert!(
        one.baseline.worlds == two.baseline.worlds,
        "parallel and sequential baselines differ"
    );
    for threads in [1, 2] {
        let pool = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
            Ok(pool) => pool,
            Err(e) => panic!("cannot start {threads} threads: {e}"),
        };
        group.bench_function(format!("humanoids/animated/{threads}"), |b| {
            let mut world = World::new();
            let entities = plan.spawn(&mut world);
            let mut scene = Scene::new();
            if let Err(e) = setup_animated(&mut world, &mut scene.clips, &entities) {
                panic!("animated setup: {e}");
            }
            pool.install(|| {
                // The first frames build the flat order and the plans.
                scene.update(&mut world, 0.0);
                scene.update(&mut world, 0.0);
                b.iter(|| black_box(scene.update(&mut world, 1.0 / 60.0)));
            });
        });
        group.bench_function(format!("humanoids/baseline/{threads}"), |b| {
            let mut baseline = AnimatedBaseline::new(&animated_clip(), 4000);
            pool.install(|| {
                b.iter(|| {
                    if threads == 1 {
                        baseline.frame(1.0 / 60.0);
                    } else {
                        baseline.frame_parallel(1.0 / 60.0);
                    }
                    black_box(&baseline.baseline.worlds);
                });
            });
        });
    }
    group.finish();
}

criterion_group!(benches, sampling, animated);
criterion_main!(benches);
