//! `hecs-scene bench`: the standard scenes and workloads, timed per frame.

use crate::{Failure, Timing};
use hecs::World;
use hecs_scene::Scene;
use hecs_scene::WorldTransformA;
use hecs_scene::fixtures::{
    Fixture, FlatHierarchy, HUMANOID68, JOINT_BOX_HALF, Workload, animated_clip, apply_reparents,
    choose_reparents, crowd_frustum, mirror_reparents, random_plan, setup_animated, setup_crowd,
};
use hecs_scene_benches::{AnimatedBaseline, Baseline, BoundsBaseline, sparse_flags};
use std::time::{Duration, Instant};

/// The bytes of the library's components in `world`'s columns (a
/// `Children` list past 4 children and a `Name` keep more on the heap,
/// which this leaves out; so are `hecs`'s own per-entity records).
fn component_bytes(world: &World) -> usize {
    use hecs_scene::animation::AnimatedBy;
    use hecs_scene::{
        AttachedTo, Children, Inherit, InitialTransform, LocalBounds, LocalTransform, Name,
        Objects, Parent, QueryMask, Visible, WorldTransform,
    };
    fn column<T: hecs::Component>(a: &hecs::Archetype) -> usize {
        if a.has::<T>() {
            std::mem::size_of::<T>() * a.len() as usize
        } else {
            0
        }
    }
    world
        .archetypes()
        .map(|a| {
            column::<LocalTransform>(a)
                + column::<WorldTransform>(a)
                + column::<Parent>(a)
                + column::<Children>(a)
                + column::<Inherit>(a)
                + column::<InitialTransform>(a)
                + column::<Name>(a)
                + column::<Objects>(a)
                + column::<AttachedTo>(a)
                + column::<LocalBounds>(a)
                + column::<Visible>(a)
                + column::<QueryMask>(a)
                + column::<AnimatedBy>(a)
        })
        .sum()
}

pub(crate) struct BenchArgs {
    pub(crate) scene: String,
    pub(crate) workload: String,
    pub(crate) threads: usize,
    pub(crate) frames: usize,
    pub(crate) nodes: Option<u32>,
    pub(crate) tracked: bool,
    pub(crate) json: bool,
}

/// The sizes `--nodes` accepts.
const NODES: std::ops::RangeInclusive<u32> = 1_000..=16_000_000;

/// What a bench run measures each frame.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Measure {
    /// The propagation pass after the workload's edit (`reparent`: the
    /// edits too).
    Propagate(Workload),
    /// A whole `Scene::update` of the animated crowd.
    Animated,
    /// The bounds pass of the crowd after the edit and a propagation.
    Bounds(Workload),
    /// The render-list query of the crowd camera.
    Cull,
}

const WORKLOADS: &str =
    "dynamic, sparse, static, reparent, animated, bounds, bounds-sparse, bounds-static or cull";

fn measure(scene: Fixture, workload: &str) -> Result<Measure, Failure> {
    let m = match workload {
        "animated" => Measure::Animated,
        "bounds" => Measure::Bounds(Workload::Dynamic),
        "bounds-sparse" => Measure::Bounds(Workload::Sparse),
        "bounds-static" => Measure::Bounds(Workload::Static),
        "cull" => Measure::Cull,
        w => Measure::Propagate(w.parse().map_err(|_| {
            Failure::usage(format!(
                "--workload: unknown name `{w}` (expected one of: {WORKLOADS})"
            ))
        })?),
    };
    let humanoids_only = !matches!(m, Measure::Propagate(_));
    if humanoids_only && scene != Fixture::Humanoids {
        return Err(Failure::usage(format!(
            "--workload {workload} runs on --scene humanoids only"
        )));
    }
    Ok(m)
}

pub(crate) fn run(args: &BenchArgs) -> Result<(), Failure> {
    let scene: Fixture = args
        .scene
        .parse()
        .map_err(|e| Failure::usage(format!("--scene: {e}")))?;
    let measure = measure(scene, &args.workload)?;
    if args.tracked && !matches!(measure, Measure::Propagate(_)) {
        return Err(Failure::usage(format!(
            "--tracked applies to the propagation workloads only, not {}",
            args.workload
        )));
    }
    if !(1..=crate::MAX_FRAMES).contains(&args.frames) {
        return Err(Failure::usage(format!(
            "--frames must be 1 to {}",
            crate::MAX_FRAMES
        )));
    }
    let mut run = Run::new(plan_of(args, scene)?, measure, args.tracked)?;
    let mut floor = Floor::new(measure, &run.plan, args.tracked);
    let n = run.entities.len();
    let warm_up = 5.min(args.frames);
    // Every frame times the workload, then the plain-array floor of the
    // same work (and, for the bounds workloads, the propagation of the
    // same frames), so that one run gives their ratios.
    let mut times: [Vec<Duration>; 3] = Default::default();
    let mut timing = Timing::new(if matches!(measure, Measure::Bounds(_)) {
        &["bounds", "floor", "propagate"]
    } else {
        &["frame", "floor"]
    });
    for frame in 0..warm_up + args.frames {
        let (elapsed, propagated) = run.frame(measure, frame)?;
        let floored = floor.frame(frame, args.threads > 1);
        if frame >= warm_up {
            for (v, t) in times.iter_mut().zip([elapsed, floored, propagated]) {
                v.push(t);
            }
            timing.push(&[elapsed, floored, propagated]);
        }
    }
    let [frame, floored, propagated] = times.map(|mut v| Timing::percentile(&mut v, 0.5));
    let report = Report {
        scene,
        args,
        n,
        warm_up,
        frame,
        floor: floored,
        propagate: matches!(measure, Measure::Bounds(_)).then_some(propagated),
        memory: run.memory(),
        floor_name: floor.name(),
    };
    if args.json {
        report.json()
    } else {
        report.text(&mut timing, &run)
    }
}

/// The standard scene's plan, or the random scene at `--nodes`.
fn plan_of(args: &BenchArgs, scene: Fixture) -> Result<FlatHierarchy, Failure> {
    match (args.nodes, scene) {
        (None, _) => Ok(scene.plan()),
        (Some(n), Fixture::Random) if NODES.contains(&n) => Ok(random_plan(n)),
        (Some(n), Fixture::Random) => Err(Failure::usage(format!(
            "--nodes {n}: must be {} to {}",
            NODES.start(),
            NODES.end()
        ))),
        (Some(_), _) => Err(Failure::usage(format!(
            "--nodes: only the random scene has a size to choose, not {scene}"
        ))),
    }
}

/// The scene spawned and set up for a workload.
struct Run {
    world: World,
    entities: Vec<hecs::Entity>,
    plan: FlatHierarchy,
    state: Scene,
    frustum: hecs_scene::Frustum,
    render_list: Vec<hecs_scene::RenderItem>,
    /// A `reparent` frame's edits, reused.
    edits: Vec<(usize, usize)>,
    /// In tracked mode: the nodes a frame marks, reused (`None`: not
    /// tracked).
    marks: Option<Vec<hecs::Entity>>,
}

impl Run {
    fn new(mut plan: FlatHierarchy, measure: Measure, tracked: bool) -> Result<Self, Failure> {
        let mut world = World::new();
        let entities = plan.spawn(&mut world);
        let mut state = Scene::new();
        state.track_changes(tracked);
        state.set_verify_interval(None);
        match measure {
            Measure::Animated => {
                setup_animated(&mut world, &mut state.clips, &entities)
                    .map_err(|e| Failure::input(format!("bench scene: {e}")))?;
            }
            Measure::Bounds(_) | Measure::Cull => {
                setup_crowd(&mut world, &entities, &mut plan);
            }
            Measure::Propagate(_) => {}
        }
        state.update(&mut world, 0.0);
        Ok(Self {
            world,
            entities,
            plan,
            state,
            frustum: crowd_frustum(),
            render_list: Vec::new(),
            edits: Vec::new(),
            marks: tracked.then(Vec::new),
        })
    }

    /// One frame of the workload: its time, and the propagation's (the
    /// bounds workloads; zero for the others).
    fn frame(&mut self, measure: Measure, frame: usize) -> Result<(Duration, Duration), Failure> {
        let Self {
            world,
            entities,
            plan,
            state,
            edits,
            marks,
            ..
        } = self;
        let mut propagated = Duration::ZERO;
        let elapsed = match measure {
            Measure::Animated => timed(|| state.update(world, 1.0 / 60.0)),
            Measure::Propagate(Workload::Reparent) => {
                // Choosing the edits walks the plan's ancestors: the
                // fixture's work, not timed; the edits and the pass are.
                choose_reparents(plan, frame + 1, edits);
                let edits = &*edits;
                let elapsed = timed(|| {
                    apply_reparents(world, entities, edits);
                    state.propagate(world)
                });
                mirror_reparents(world, entities, plan, edits);
                elapsed
            }
            Measure::Propagate(w) => {
                w.apply(world, entities, plan, frame + 1);
                timed(|| {
                    if let Some(marks) = marks {
                        w.changed_nodes(entities, frame + 1, marks);
                        hecs_scene::mark_changed_all(world, marks);
                    }
                    state.propagate(world)
                })
            }
            Measure::Bounds(w) => {
                w.apply(world, entities, plan, frame + 1);
                propagated = timed(|| state.propagate(world));
                timed(|| state.update_bounds(world))
            }
            Measure::Cull => {
                let t = Instant::now();
                state
                    .render_list(&self.frustum, u32::MAX, &mut self.render_list)
                    .map_err(|e| Failure::input(format!("render list: {e}")))?;
                t.elapsed()
            }
        };
        Ok((elapsed, propagated))
    }

    /// Bytes per node: components, propagation cache, bounds cache.
    fn memory(&self) -> [f64; 3] {
        let n = self.entities.len() as f64;
        [
            component_bytes(&self.world),
            self.state.propagate_cache().heap_bytes(),
            self.state.bounds().heap_bytes(),
        ]
        .map(|b| b as f64 / n)
    }
}

/// How long `f` takes (its result kept from the optimiser).
fn timed<T>(f: impl FnOnce() -> T) -> Duration {
    let t = Instant::now();
    std::hint::black_box(f());
    t.elapsed()
}

/// The plain-array floor of a workload (`hecs_scene_benches`, the same
/// loops the criterion benches time): flat arrays, no change detection, no
/// `World`.
enum Floor {
    /// The full propagation pass (the floor of every propagation
    /// workload: the `dynamic` edit, then every node recomputed).
    Propagate(Baseline),
    /// The tracked `sparse` frame's floor: the moved nodes' subtrees
    /// recomputed ([`Baseline::propagate_subtrees`]), the moved nodes
    /// and a walk stack reused.
    Subtrees(Baseline, Vec<u32>, Vec<u32>),
    /// Advance, sample and propagate the crowd over plain arrays.
    Animated(Box<AnimatedBaseline>),
    /// The bounds pass over the crowd's boxes: every box (`dynamic`), the
    /// boxes the frame moved (`sparse`), none (`static`).
    Bounds {
        floor: BoundsBaseline,
        worlds: Vec<WorldTransformA>,
        shifted: Vec<WorldTransformA>,
        parents: Vec<u32>,
        changed: Vec<bool>,
        workload: Workload,
    },
    /// Every object's box against the frustum, no hierarchy.
    Cull(BoundsBaseline, hecs_scene::Frustum),
}

impl Floor {
    fn new(measure: Measure, plan: &FlatHierarchy, tracked: bool) -> Self {
        let boxes = || {
            let worlds = Baseline::from_plan(plan).worlds;
            (
                BoundsBaseline::new(&plan.parents, JOINT_BOX_HALF, &worlds),
                worlds,
            )
        };
        match measure {
            Measure::Propagate(Workload::Sparse) if tracked => {
                Self::Subtrees(Baseline::from_plan(plan), Vec::new(), Vec::new())
            }
            Measure::Propagate(_) => Self::Propagate(Baseline::from_plan(plan)),
            Measure::Animated => Self::Animated(Box::new(AnimatedBaseline::new(
                &animated_clip(),
                plan.len() / HUMANOID68.len(),
            ))),
            Measure::Bounds(workload) => {
                let (floor, worlds) = boxes();
                // Every other frame's worlds moved a little, so that the
                // sparse floor's boxes change as in the real frame.
                let shifted = worlds
                    .iter()
                    .map(|w| WorldTransformA {
                        translation: w.translation + glam::Vec3A::X * 1e-3,
                        ..*w
                    })
                    .collect();
                Self::Bounds {
                    floor,
                    worlds,
                    shifted,
                    parents: plan.parents.clone(),
                    changed: vec![false; plan.len()],
                    workload,
                }
            }
            Measure::Cull => Self::Cull(boxes().0, crowd_frustum()),
        }
    }

    /// What the floor is, for the report.
    fn name(&self) -> &'static str {
        match self {
            Self::Propagate(_) => "full plain-array propagation pass",
            Self::Subtrees(..) => "plain-array walk of the moved subtrees",
            Self::Animated(_) => "plain-array advance, sample and propagate",
            Self::Bounds { .. } => "plain-array bounds pass",
            Self::Cull(..) => "every object's box against the frustum",
        }
    }

    /// One floor frame (the edit untimed); on the pool's threads where the
    /// floor has a parallel form (propagation, animation).
    fn frame(&mut self, frame: usize, parallel: bool) -> Duration {
        match self {
            Self::Subtrees(b, moved, stack) => {
                moved.clear();
                moved.extend((((frame + 1) % 100) as u32..b.len() as u32).step_by(100));
                for &i in moved.iter() {
                    b.locals[i as usize].translation.x += 0.0001;
                }
                timed(|| b.propagate_subtrees(moved, stack))
            }
            Self::Propagate(b) => {
                b.apply_dynamic();
                if parallel {
                    timed(|| b.propagate_parallel())
                } else {
                    timed(|| b.propagate())
                }
            }
            Self::Animated(a) if parallel => timed(|| a.frame_parallel(1.0 / 60.0)),
            Self::Animated(a) => timed(|| a.frame(1.0 / 60.0)),
            Self::Bounds {
                floor,
                worlds,
                shifted,
                parents,
                changed,
                workload,
            } => match workload {
                Workload::Sparse => {
                    sparse_flags(parents, frame + 1, changed);
                    let w = if frame.is_multiple_of(2) {
                        &*worlds
                    } else {
                        &*shifted
                    };
                    timed(|| floor.pass_changed(w, changed))
                }
                Workload::Static => {
                    changed.fill(false);
                    timed(|| floor.pass_changed(worlds, changed))
                }
                _ => timed(|| floor.pass(worlds)),
            },
            Self::Cull(floor, frustum) => timed(|| floor.cull_flat(frustum)),
        }
    }
}

/// The medians of a run, and what it was.
struct Report<'a> {
    scene: Fixture,
    args: &'a BenchArgs,
    n: usize,
    warm_up: usize,
    frame: Duration,
    floor: Duration,
    /// The propagation of the same frames (bounds workloads).
    propagate: Option<Duration>,
    memory: [f64; 3],
    floor_name: &'static str,
}

impl Report<'_> {
    fn ns_per_node(&self, d: Duration) -> f64 {
        d.as_secs_f64() * 1e9 / self.n as f64
    }

    fn ratio(a: Duration, b: Duration) -> f64 {
        a.as_secs_f64() / b.as_secs_f64().max(f64::MIN_POSITIVE)
    }

    fn json(&self) -> Result<(), Failure> {
        let propagate = self.propagate.map_or_else(String::new, |p| {
            format!(", \"propagate_ns_per_node\": {:.3}", self.ns_per_node(p))
        });
        let [components, cache, bounds] = self.memory;
        outln!(
            "{{\"scene\": \"{}\", \"workload\": \"{}\", \"tracked\": {}, \"nodes\": {}, \"threads\": {}, \"frames\": {}, \"ns_per_node\": {:.3}, \"floor_ns_per_node\": {:.3}, \"ratio_to_floor\": {:.3}{propagate}, \"bytes_per_node\": {{\"components\": {components:.1}, \"propagation_cache\": {cache:.1}, \"bounds_cache\": {bounds:.1}}}}}",
            self.scene,
            self.args.workload,
            self.args.tracked,
            self.n,
            self.args.threads,
            self.args.frames,
            self.ns_per_node(self.frame),
            self.ns_per_node(self.floor),
            Self::ratio(self.frame, self.floor),
        );
        Ok(())
    }

    fn text(&self, timing: &mut Timing, run: &Run) -> Result<(), Failure> {
        let build = if cfg!(debug_assertions) {
            "debug build: times are not representative"
        } else {
            "release build"
        };
        outln!(
            "{}/{}{} — {} nodes, {} thread, {} measured frames after {} warm-up ({build})",
            self.scene,
            self.args.workload,
            if self.args.tracked { " (tracked)" } else { "" },
            self.n,
            self.args.threads,
            self.args.frames,
            self.warm_up
        );
        if self.args.workload == "cull" {
            outln!(
                "render list: {} of {} objects",
                run.render_list.len(),
                self.n
            );
        }
        timing.print(self.n)?;
        let [components, cache, bounds] = self.memory;
        outln!(
            "memory a node: components {components:.1} B, propagation cache {cache:.1} B, bounds cache {bounds:.1} B"
        );
        outln!(
            "floor: {}; {} / floor (medians): {:.2}",
            self.floor_name,
            self.args.workload,
            Self::ratio(self.frame, self.floor)
        );
        if let Some(p) = self.propagate {
            outln!(
                "bounds / propagation of the same frames (medians): {:.2}",
                Self::ratio(self.frame, p)
            );
        }
        Ok(())
    }
}
