//! A steady-state frame allocates nothing (docs/PERFORMANCE.md): every
//! standard scene under every workload, through `Scene::update` (advance →
//! sample → propagate → track → bounds) and the render list into a reused
//! buffer, counted by a global allocator that tallies every allocation of
//! the process.
//!
//! Because the count is the whole process's, this binary has no test
//! harness (`harness = false` in `Cargo.toml`): the harness's own threads
//! allocate now and then (to say that a test has run for 60 seconds, to
//! run tests side by side), which once made a frame count three
//! allocations it did not make. `main` runs the cases one after another.

use hecs::{Entity, World};
use hecs_scene::Scene;
use hecs_scene::fixtures::{
    Fixture, FlatHierarchy, Workload, crowd_frustum, setup_animated, setup_crowd,
};
use stats_alloc::{INSTRUMENTED_SYSTEM, Region, StatsAlloc};
use std::alloc::System;

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

/// What a frame does besides the workload's edit.
#[derive(Clone, Copy, Debug)]
enum Setup {
    Plain,
    /// The shared clip on every rig (humanoids).
    Animated,
    /// A box object on every joint, and the crowd camera's render list.
    Crowd,
}

/// The scene spawned, set up and run until its caches have grown.
struct Run {
    world: World,
    entities: Vec<Entity>,
    plan: FlatHierarchy,
    scene: Scene,
    setup: Setup,
    render_list: Vec<hecs_scene::RenderItem>,
    frame: usize,
    /// In tracked mode, the workload's marks (counted with the frame).
    marks: Option<Vec<Entity>>,
}

impl Run {
    fn new(standard: Fixture, setup: Setup, tracked: bool) -> Self {
        let mut plan = standard.plan();
        let mut world = World::new();
        let entities = plan.spawn(&mut world);
        let mut scene = Scene::new();
        scene.track_changes(tracked);
        match setup {
            Setup::Plain => {}
            Setup::Animated => {
                setup_animated(&mut world, &mut scene.clips, &entities).expect("binds");
            }
            Setup::Crowd => drop(setup_crowd(&mut world, &entities, &mut plan)),
        }
        Self {
            world,
            entities,
            plan,
            scene,
            setup,
            render_list: Vec::new(),
            frame: 0,
            marks: tracked.then(Vec::new),
        }
    }

    /// One frame: the workload's edit (the game's own code, not counted),
    /// then the counted part. Returns the allocations it made, and the
    /// reallocations (a buffer growing).
    fn frame(&mut self, workload: Workload) -> (usize, usize) {
        self.frame += 1;
        workload.apply(&mut self.world, &self.entities, &mut self.plan, self.frame);
        let region = Region::new(GLOBAL);
        if let Some(marks) = &mut self.marks {
            workload.changed_nodes(&self.entities, self.frame, marks);
            hecs_scene::mark_changed_all(&mut self.world, marks);
        }
        self.scene.update(&mut self.world, 1.0 / 60.0);
        if let Setup::Crowd = self.setup {
            self.scene
                .render_list(&crowd_frustum(), u32::MAX, &mut self.render_list)
                .expect("the bounds are current");
        }
        let change = region.change();
        (change.allocations, change.reallocations)
    }
}

/// Runs `workload` on `run` until its buffers have grown, then returns the
/// allocations and reallocations of the next frames.
fn counted(run: &mut Run, workload: Workload) -> Vec<(usize, usize)> {
    // Warm-up: a new workload's first frames may rebuild the flat orders
    // and grow buffers to their working size.
    for _ in 0..3 {
        run.frame(workload);
    }
    (0..2).map(|_| run.frame(workload)).collect()
}

/// Which cases a test runs.
struct Cases {
    threads: usize,
    scenes: &'static [Fixture],
    animated: bool,
    crowd: bool,
    /// Also run these scenes and the animated crowd in tracked mode.
    tracked: &'static [Fixture],
}

/// The cases on their threads, with the allocations a frame of each is
/// allowed; returns those that made others.
fn failures(cases: &Cases) -> Vec<String> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(cases.threads)
        .build()
        .expect("pool");
    pool.install(|| {
        let mut failures = Vec::new();
        // `allowed` allocations a frame, and no reallocation except where
        // a buffer sized by the hierarchy's shape may still grow to the
        // largest shape seen (re-parenting changes the shape every frame):
        // amortised growth, not a cost of every frame.
        let mut check = |label: String, got: Vec<(usize, usize)>, allowed: usize| {
            let grows = label.ends_with("/reparent");
            if got.iter().any(|&(a, r)| a != allowed || (r > 0 && !grows)) {
                failures.push(format!(
                    "{label}: {got:?} (allocations, reallocations) a frame (expected {allowed} allocations)"
                ));
            }
        };
        let plain = cases.scenes.iter().map(|&s| (s, false));
        for (scene, tracked) in plain.chain(cases.tracked.iter().map(|&s| (s, true))) {
            let mut run = Run::new(scene, Setup::Plain, tracked);
            let mode = if tracked { " (tracked)" } else { "" };
            for workload in [
                Workload::Static,
                Workload::Dynamic,
                Workload::Sparse,
                Workload::Reparent,
            ] {
                check(
                    format!("{scene}{mode}/{workload}"),
                    counted(&mut run, workload),
                    0,
                );
            }
        }
        if cases.animated {
            // On one thread sampling makes one `hecs` view of the nodes a
            // frame (`World::view` allocates its per-archetype state); the
            // parallel pass writes through column pieces and keeps its
            // task lists.
            for tracked in [false, true] {
                let mut run = Run::new(Fixture::Humanoids, Setup::Animated, tracked);
                check(
                    format!("humanoids/animated (tracked: {tracked})"),
                    counted(&mut run, Workload::Static),
                    usize::from(cases.threads == 1),
                );
            }
        }
        if cases.crowd {
            let mut run = Run::new(Fixture::Humanoids, Setup::Crowd, false);
            for workload in [Workload::Static, Workload::Dynamic, Workload::Sparse] {
                check(
                    format!("crowd/{workload} (bounds and render list)"),
                    counted(&mut run, workload),
                    0,
                );
            }
        }
        failures
    })
}

/// A named case: its threads, scenes and setups.
struct Check {
    name: &'static str,
    cases: Cases,
}

const CHECKS: [Check; 2] = [
    Check {
        name: "a steady-state frame on one thread allocates nothing",
        cases: Cases {
            threads: 1,
            scenes: &Fixture::ALL,
            animated: true,
            crowd: true,
            tracked: &[Fixture::Forest, Fixture::Wide],
        },
    },
    // The parallel passes (propagation over a tree of many roots and over
    // one tree cut below its root, sampling the crowd's 4,000 players, the
    // crowd's bounds frames) allocate nothing either.
    Check {
        name: "a steady-state frame on two threads allocates nothing",
        cases: Cases {
            threads: 2,
            scenes: &[Fixture::Forest, Fixture::Wide],
            animated: true,
            crowd: true,
            tracked: &[],
        },
    },
];

fn main() -> std::process::ExitCode {
    let mut failed = 0;
    for check in &CHECKS {
        let failures = failures(&check.cases);
        if failures.is_empty() {
            println!("{} ... ok", check.name);
        } else {
            failed += 1;
            println!("{} ... FAILED\n{}", check.name, failures.join("\n"));
        }
    }
    if failed == 0 {
        std::process::ExitCode::SUCCESS
    } else {
        std::process::ExitCode::FAILURE
    }
}
