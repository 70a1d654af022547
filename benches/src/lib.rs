//! Shared helpers of the hecs-scene criterion benches.
//!
//! The benches time the real systems on the standard scenes of
//! `shared/bench/SCENES.md` ([`StandardScene`]) and, beside them, a
//! plain-array [`Baseline`] that does the same maths with no ECS, so every
//! figure comes with the floor it is measured against.
//!
//! [`EcsScene`] is a scene spawned in a `World` with a warm
//! [`TransformCache`]; [`Baseline`] is the same scene as three vectors.

use hecs::{Entity, World};
use hecs_scene::scenes::{ScenePlan, StandardScene, Workload};
use hecs_scene::{
    Inherit, LocalTransform, NO_PARENT, PropagationStats, TransformCache, WorldTransform,
    WorldTransformA, propagate_transforms,
};
use std::fmt;

/// The plain-array floor for propagation: parent indices, local and world
/// transforms in node index order, each parent before its children.
///
/// A pass is one loop over the nodes with the same maths as the real kernel
/// ([`WorldTransformA::compose`] with [`Inherit::ALL`]), no ECS, no change
/// detection and no indirection through a topological order. World
/// transforms are kept in the kernel's lane-aligned layout, the fastest
/// plain-array form found; [`propagate_vec3`](Self::propagate_vec3) is the
/// same loop over `WorldTransform` (`Vec3` fields), kept to show what the
/// layout costs.
#[derive(Clone, Debug, PartialEq)]
pub struct Baseline {
    /// Parent index of each node ([`NO_PARENT`] for roots); smaller than the
    /// node's own index.
    pub parents: Vec<u32>,
    /// Local transform of each node.
    pub locals: Vec<LocalTransform>,
    /// World transform of each node, written by [`propagate`](Self::propagate).
    pub worlds: Vec<WorldTransformA>,
    /// The same, written by [`propagate_vec3`](Self::propagate_vec3).
    pub worlds_vec3: Vec<WorldTransform>,
}

impl Baseline {
    /// The baseline of `plan`, world transforms computed once.
    ///
    /// # Panics
    ///
    /// If a node's parent index is not smaller than its own index (every
    /// [`ScenePlan`] satisfies this).
    #[must_use]
    pub fn from_plan(plan: &ScenePlan) -> Self {
        assert!(
            plan.parents
                .iter()
                .enumerate()
                .all(|(i, &p)| p == NO_PARENT || (p as usize) < i),
            "baseline needs parents before children"
        );
        let mut baseline = Self {
            parents: plan.parents.clone(),
            locals: plan.locals.clone(),
            worlds: vec![WorldTransformA::IDENTITY; plan.len()],
            worlds_vec3: vec![WorldTransform::IDENTITY; plan.len()],
        };
        baseline.propagate();
        baseline.propagate_vec3();
        baseline
    }

    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether there are no nodes.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// The `dynamic` workload's edit: every local translation.x += 0.0001.
    pub fn apply_dynamic(&mut self) {
        for local in &mut self.locals {
            local.translation.x += 0.0001;
        }
    }

    /// One full pass: every world transform from its parent's and its local.
    pub fn propagate(&mut self) {
        let (parents, locals, worlds) = (&self.parents, &self.locals, &mut self.worlds);
        for i in 0..parents.len() {
            let p = parents[i];
            worlds[i] = if p == NO_PARENT {
                WorldTransformA::from(locals[i])
            } else {
                worlds[p as usize].compose(&locals[i], Inherit::ALL)
            };
        }
    }

    /// The same pass into `WorldTransform`s: reading a parent just stored
    /// with `Vec3` fields stalls on store forwarding.
    pub fn propagate_vec3(&mut self) {
        let (parents, locals, worlds) = (&self.parents, &self.locals, &mut self.worlds_vec3);
        for i in 0..parents.len() {
            let p = parents[i];
            worlds[i] = if p == NO_PARENT {
                WorldTransform::from(locals[i])
            } else {
                worlds[p as usize].compose(&locals[i], Inherit::ALL)
            };
        }
    }
}

/// A standard scene spawned in a `World`, with the state the workloads and
/// the propagation system keep across frames.
pub struct EcsScene {
    /// Which scene this is.
    pub scene: StandardScene,
    /// The world holding the nodes.
    pub world: World,
    /// `entities[i]` is node `i` of the plan.
    pub entities: Vec<Entity>,
    /// The scene as plain arrays, kept in step by [`Workload::apply`].
    pub plan: ScenePlan,
    /// The propagation cache, warm after [`new`](Self::new).
    pub cache: TransformCache,
    /// Frames applied so far; [`apply`](Self::apply) increments it first.
    pub frame: usize,
}

impl EcsScene {
    /// Spawns `scene` and runs one propagation pass, so the cache is warm
    /// and the next pass only does what a steady-state frame does.
    #[must_use]
    pub fn new(scene: StandardScene) -> Self {
        Self::from_plan(scene, scene.plan())
    }

    /// Spawns `plan` (which must be `scene`'s plan, or a copy of it) and
    /// runs one propagation pass.
    #[must_use]
    pub fn from_plan(scene: StandardScene, plan: ScenePlan) -> Self {
        let mut world = World::new();
        let entities = plan.spawn(&mut world);
        let mut cache = TransformCache::new();
        propagate_transforms(&mut world, &mut cache);
        Self {
            scene,
            world,
            entities,
            plan,
            cache,
            frame: 0,
        }
    }

    /// Number of nodes.
    #[must_use]
    pub fn len(&self) -> usize {
        self.entities.len()
    }

    /// Whether there are no nodes.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.entities.is_empty()
    }

    /// Advances the frame counter and makes `workload`'s change for the new
    /// frame.
    pub fn apply(&mut self, workload: Workload) {
        self.frame += 1;
        workload.apply(&mut self.world, &self.entities, &mut self.plan, self.frame);
    }

    /// One [`propagate_transforms`] pass.
    pub fn propagate(&mut self) -> PropagationStats {
        propagate_transforms(&mut self.world, &mut self.cache)
    }

    /// The world transform of every node, in node index order (identity for
    /// a node that lost its `WorldTransform`).
    #[must_use]
    pub fn world_transforms(&self) -> Vec<WorldTransform> {
        self.entities
            .iter()
            .map(|&e| {
                self.world
                    .get::<&WorldTransform>(e)
                    .map_or(WorldTransform::IDENTITY, |w| *w)
            })
            .collect()
    }
}

impl fmt::Debug for EcsScene {
    // `hecs::World` has no `Debug`; its size says enough.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("EcsScene")
            .field("scene", &self.scene)
            .field("entities", &self.entities.len())
            .field("frame", &self.frame)
            .finish_non_exhaustive()
    }
}
