//! Shared helpers of the hecs-scene criterion benches.
//!
//! The benches time the real systems on the standard scenes of
//! `docs/SCENES.md` ([`Fixture`]) and, beside them, a
//! plain-array [`Baseline`] that does the same maths with no ECS, so every
//! figure comes with the floor it is measured against.
//!
//! [`EcsScene`] is a scene spawned in a `World` with a warm
//! [`TransformCache`]; [`Baseline`] is the same scene as three vectors.

use glam::{Mat3A, Vec3A};
use hecs::{Entity, World};
use hecs_scene::fixtures::{Fixture, FlatHierarchy, Workload};
use hecs_scene::{
    Frustum, Inherit, LocalTransform, NO_PARENT, PropagationStats, TransformCache, WorldTransform,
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
    /// Every index `s` where the nodes from `s` on have no parent before
    /// `s`: the places [`propagate_parallel`](Self::propagate_parallel) may
    /// cut (tree boundaries, in the standard scenes).
    pub splits: Vec<u32>,
    /// The children of node `i`: `children[child_start[i]..child_start[i + 1]]`.
    child_start: Vec<u32>,
    children: Vec<u32>,
    /// The pass of [`propagate_subtrees`](Self::propagate_subtrees) that
    /// last recomputed each node, and the current one.
    walked: Vec<u32>,
    walk: u32,
}

impl Baseline {
    /// The baseline of `plan`, world transforms computed once.
    ///
    /// # Panics
    ///
    /// If a node's parent index is not smaller than its own index (every
    /// [`FlatHierarchy`] satisfies this).
    #[must_use]
    pub fn from_plan(plan: &FlatHierarchy) -> Self {
        assert!(
            plan.parents
                .iter()
                .enumerate()
                .all(|(i, &p)| p == NO_PARENT || (p as usize) < i),
            "baseline needs parents before children"
        );
        let mut splits = Vec::new();
        let mut lowest_parent = u32::MAX;
        for (i, &p) in plan.parents.iter().enumerate().rev() {
            lowest_parent = lowest_parent.min(p);
            if i > 0 && lowest_parent >= i as u32 {
                splits.push(i as u32);
            }
        }
        splits.reverse();
        let n = plan.len();
        let mut child_start = vec![0u32; n + 1];
        for &p in plan.parents.iter().filter(|&&p| p != NO_PARENT) {
            child_start[p as usize + 1] += 1;
        }
        for i in 0..n {
            child_start[i + 1] += child_start[i];
        }
        let mut children = vec![0u32; child_start[n] as usize];
        let mut fill = child_start.clone();
        for (i, &p) in plan
            .parents
            .iter()
            .enumerate()
            .filter(|&(_, &p)| p != NO_PARENT)
        {
            children[fill[p as usize] as usize] = i as u32;
            fill[p as usize] += 1;
        }
        let mut baseline = Self {
            parents: plan.parents.clone(),
            locals: plan.locals.clone(),
            worlds: vec![WorldTransformA::IDENTITY; n],
            worlds_vec3: vec![WorldTransform::IDENTITY; n],
            splits,
            child_start,
            children,
            walked: vec![0; n],
            walk: 0,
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

    /// The same pass split over rayon's current pool: the nodes are cut at
    /// [`splits`](Self::splits) into about four pieces a thread, walked at
    /// the same time. The plain-array floor of the parallel pass.
    pub fn propagate_parallel(&mut self) {
        use rayon::prelude::*;
        let n = self.len();
        let target = n.div_ceil(rayon::current_num_threads() * 4).max(1);
        let mut pieces = Vec::new();
        let (mut worlds, mut start) = (&mut self.worlds[..], 0usize);
        let mut cuts = self.splits.iter().map(|&s| s as usize).chain([n]);
        while start < n {
            let end = cuts.by_ref().find(|&s| s >= start + target).unwrap_or(n);
            let (piece, rest) = std::mem::take(&mut worlds).split_at_mut(end - start);
            worlds = rest;
            pieces.push((start, piece));
            start = end;
        }
        let (parents, locals) = (&self.parents, &self.locals);
        pieces.par_iter_mut().for_each(|(start, worlds)| {
            let start = *start;
            for i in 0..worlds.len() {
                let (p, local) = (parents[start + i], &locals[start + i]);
                worlds[i] = if p == NO_PARENT {
                    WorldTransformA::from(*local)
                } else {
                    worlds[p as usize - start].compose(local, Inherit::ALL)
                };
            }
        });
    }

    /// The floor of a tracked `sparse` frame: the nodes in `moved`
    /// (ascending, so parents first) and their subtrees recomputed,
    /// walking down the children lists, a moved node already recomputed
    /// below another skipped. No marks to check, no `World`. Returns how
    /// many nodes were recomputed.
    pub fn propagate_subtrees(&mut self, moved: &[u32], stack: &mut Vec<u32>) -> usize {
        self.walk += 1;
        let mut count = 0;
        for &top in moved {
            if self.walked[top as usize] == self.walk {
                continue;
            }
            stack.push(top);
            while let Some(i) = stack.pop() {
                let i = i as usize;
                let p = self.parents[i];
                self.worlds[i] = if p == NO_PARENT {
                    WorldTransformA::from(self.locals[i])
                } else {
                    self.worlds[p as usize].compose(&self.locals[i], Inherit::ALL)
                };
                self.walked[i] = self.walk;
                count += 1;
                let (from, to) = (
                    self.child_start[i] as usize,
                    self.child_start[i + 1] as usize,
                );
                stack.extend(self.children[from..to].iter().rev());
            }
        }
        count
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
    pub scene: Fixture,
    /// The world holding the nodes.
    pub world: World,
    /// `entities[i]` is node `i` of the plan.
    pub entities: Vec<Entity>,
    /// The scene as plain arrays, kept in step by [`Workload::apply`].
    pub plan: FlatHierarchy,
    /// The propagation cache, warm after [`new`](Self::new).
    pub cache: TransformCache,
    /// Frames applied so far; [`apply`](Self::apply) increments it first.
    pub frame: usize,
    /// The marks of [`mark`](Self::mark), reused.
    marks: Vec<Entity>,
}

impl EcsScene {
    /// Spawns `scene` and runs one propagation pass, so the cache is warm
    /// and the next pass only does what a steady-state frame does.
    #[must_use]
    pub fn new(scene: Fixture) -> Self {
        Self::from_plan(scene, scene.plan())
    }

    /// Spawns `plan` (which must be `scene`'s plan, or a copy of it) and
    /// runs one propagation pass.
    #[must_use]
    pub fn from_plan(scene: Fixture, plan: FlatHierarchy) -> Self {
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
            marks: Vec::new(),
        }
    }

    /// Marks for a tracked cache what [`apply`](Self::apply) changed in
    /// this frame ([`Workload::changed_nodes`]), as a game system that
    /// writes through plain queries must.
    pub fn mark(&mut self, workload: Workload) {
        workload.changed_nodes(&self.entities, self.frame, &mut self.marks);
        hecs_scene::mark_changed_all(&mut self.world, &self.marks);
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

    /// A `reparent` frame in three steps, of which a bench times the
    /// middle one with the pass: the edits chosen on the plan (advancing
    /// the frame counter), made through the API, copied back to the plan.
    pub fn choose_reparents(&mut self, edits: &mut Vec<(usize, usize)>) {
        self.frame += 1;
        hecs_scene::fixtures::choose_reparents(&mut self.plan, self.frame, edits);
    }

    /// See [`choose_reparents`](Self::choose_reparents).
    pub fn apply_reparents(&mut self, edits: &[(usize, usize)]) {
        hecs_scene::fixtures::apply_reparents(&mut self.world, &self.entities, edits);
    }

    /// See [`choose_reparents`](Self::choose_reparents).
    pub fn mirror_reparents(&mut self, edits: &[(usize, usize)]) {
        hecs_scene::fixtures::mirror_reparents(&self.world, &self.entities, &mut self.plan, edits);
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

/// The plain-array floor for the `animated` workload: the shared clip's
/// keys as flat arrays (one translation, rotation and scale array of 30
/// keys per joint), every rig's time, and the baseline hierarchy. A frame
/// advances every time, samples every joint of every rig with a binary
/// search and lerp / nlerp into `locals`, and runs one [`Baseline`] pass:
/// the same work as advance + sample + propagate, with no ECS, no players,
/// no cursors.
#[derive(Clone, Debug)]
pub struct AnimatedBaseline {
    /// Key times, shared by every channel (`k / 29`).
    pub times: Vec<f32>,
    /// Per joint, 30 translation keys.
    pub translations: Vec<Vec<glam::Vec3>>,
    /// Per joint, 30 rotation keys.
    pub rotations: Vec<Vec<glam::Quat>>,
    /// Per joint, 30 scale keys.
    pub scales: Vec<Vec<glam::Vec3>>,
    /// Clip time of each rig.
    pub rig_times: Vec<f32>,
    /// The hierarchy and the output.
    pub baseline: Baseline,
}

impl AnimatedBaseline {
    /// The baseline of `rigs` humanoid rigs playing `clip` (the
    /// [`animated_clip`](hecs_scene::fixtures::animated_clip)) at time offsets
    /// `0.01 r`.
    #[must_use]
    pub fn new(clip: &hecs_scene::animation::Clip, rigs: usize) -> Self {
        let tracks = clip.tracks();
        let times = tracks
            .first()
            .and_then(|t| t.translation())
            .map_or_else(Vec::new, |c| c.times().to_vec());
        let plan = FlatHierarchy::from_parents(hecs_scene::fixtures::humanoid_parents(rigs));
        Self {
            times,
            translations: tracks
                .iter()
                .map(|t| {
                    t.translation()
                        .map_or_else(Vec::new, |c| c.values().to_vec())
                })
                .collect(),
            rotations: tracks
                .iter()
                .map(|t| t.rotation().map_or_else(Vec::new, |c| c.values().to_vec()))
                .collect(),
            scales: tracks
                .iter()
                .map(|t| t.scale().map_or_else(Vec::new, |c| c.values().to_vec()))
                .collect(),
            rig_times: (0..rigs).map(|r| (0.01 * r as f32) % 1.0).collect(),
            baseline: Baseline::from_plan(&plan),
        }
    }

    /// One frame: advance by `dt` (looping over 1 s), sample, propagate.
    pub fn frame(&mut self, dt: f32) {
        let joints = self.translations.len();
        let times = &self.times;
        let last = times.len().saturating_sub(1);
        for (r, t) in self.rig_times.iter_mut().enumerate() {
            *t = (*t + dt) % 1.0;
            let k = times.partition_point(|&x| x <= *t).clamp(1, last.max(1)) - 1;
            let u = ((*t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
            for j in 0..joints {
                let local = &mut self.baseline.locals[r * joints + j];
                local.translation = self.translations[j][k].lerp(self.translations[j][k + 1], u);
                local.rotation = hecs_scene::animation::quat::nlerp(
                    u,
                    self.rotations[j][k],
                    self.rotations[j][k + 1],
                    true,
                );
                local.scale = self.scales[j][k].lerp(self.scales[j][k + 1], u);
            }
        }
        self.baseline.propagate();
    }

    /// The same frame split over rayon's current pool: rigs sampled in
    /// parallel, then [`Baseline::propagate_parallel`].
    pub fn frame_parallel(&mut self, dt: f32) {
        use rayon::prelude::*;
        let joints = self.translations.len();
        let times = &self.times;
        let last = times.len().saturating_sub(1);
        let (translations, rotations, scales) = (&self.translations, &self.rotations, &self.scales);
        self.baseline
            .locals
            .par_chunks_mut(joints.max(1))
            .zip(self.rig_times.par_iter_mut())
            .for_each(|(locals, t)| {
                *t = (*t + dt) % 1.0;
                let k = times.partition_point(|&x| x <= *t).clamp(1, last.max(1)) - 1;
                let u = ((*t - times[k]) / (times[k + 1] - times[k])).clamp(0.0, 1.0);
                for (j, local) in locals.iter_mut().enumerate() {
                    local.translation = translations[j][k].lerp(translations[j][k + 1], u);
                    local.rotation = hecs_scene::animation::quat::nlerp(
                        u,
                        rotations[j][k],
                        rotations[j][k + 1],
                        true,
                    );
                    local.scale = scales[j][k].lerp(scales[j][k + 1], u);
                }
            });
        self.baseline.propagate_parallel();
    }
}

/// A box as the bounds floor keeps it (lane-aligned, like the real pass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatBox {
    /// Minimum corner (`+∞` for no box).
    pub min: Vec3A,
    /// Maximum corner (`−∞` for no box).
    pub max: Vec3A,
}

impl FlatBox {
    /// No box.
    pub const NULL: Self = Self {
        min: Vec3A::INFINITY,
        max: Vec3A::NEG_INFINITY,
    };
}

/// The plain-array floor for the bounds pass: one box object per node (the
/// crowd's), world transforms from the propagation floor, nodes in index
/// order (parents first), and one loop from the last node to the first
/// that transforms each node's box (centre by `T·R·S`, half-extents by
/// `|R·S|`) and unions it into its parent's. No ECS, no change detection,
/// no depth-first order.
#[derive(Clone, Debug, PartialEq)]
pub struct BoundsBaseline {
    /// Parent of each node.
    pub parents: Vec<u32>,
    /// Each node's object box, local.
    pub local: Vec<FlatBox>,
    /// Each node's world box (its object's and its children's), written by
    /// [`pass`](Self::pass).
    pub node_box: Vec<FlatBox>,
    /// Each object's world box.
    pub object_box: Vec<FlatBox>,
    /// Node `i`'s children are `kids[first_kid[i] .. first_kid[i + 1]]`.
    first_kid: Vec<u32>,
    kids: Vec<u32>,
    /// Nodes a child's changed box queued, for [`pass_changed`](Self::pass_changed).
    queued: Vec<bool>,
}

impl BoundsBaseline {
    /// The floor for `parents` with the same local box `half` on every
    /// node, boxes computed once from `worlds`.
    #[must_use]
    pub fn new(parents: &[u32], half: f32, worlds: &[WorldTransformA]) -> Self {
        let h = Vec3A::splat(half);
        let n = parents.len();
        let mut first_kid = vec![0u32; n + 1];
        for &p in parents.iter().filter(|&&p| p != NO_PARENT) {
            first_kid[p as usize + 1] += 1;
        }
        for i in 0..n {
            first_kid[i + 1] += first_kid[i];
        }
        let mut kids = vec![0u32; first_kid[n] as usize];
        let mut fill = first_kid.clone();
        for (i, &p) in parents.iter().enumerate().filter(|&(_, &p)| p != NO_PARENT) {
            kids[fill[p as usize] as usize] = i as u32;
            fill[p as usize] += 1;
        }
        let mut b = Self {
            parents: parents.to_vec(),
            local: vec![FlatBox { min: -h, max: h }; n],
            node_box: vec![FlatBox::NULL; n],
            object_box: vec![FlatBox::NULL; n],
            first_kid,
            kids,
            queued: vec![false; n],
        };
        b.pass(worlds);
        b
    }

    /// One full pass over `worlds`.
    pub fn pass(&mut self, worlds: &[WorldTransformA]) {
        self.node_box.fill(FlatBox::NULL);
        for i in (0..self.parents.len()).rev() {
            let o = transformed(&self.local[i], &worlds[i]);
            self.object_box[i] = o;
            let b = FlatBox {
                min: self.node_box[i].min.min(o.min),
                max: self.node_box[i].max.max(o.max),
            };
            self.node_box[i] = b;
            let p = self.parents[i];
            if p != NO_PARENT {
                let q = &mut self.node_box[p as usize];
                q.min = q.min.min(b.min);
                q.max = q.max.max(b.max);
            }
        }
    }

    /// The pass of a frame in which the nodes flagged in `changed` moved
    /// (a moved node's descendants flagged too, as propagation flags
    /// them): from the last node to the first, each moved node's object box
    /// and each moved or queued node's box from its object's and its
    /// children's, a changed box queueing the parent. What the real pass
    /// does on the sparse frame, on plain arrays. Returns how many nodes
    /// it recomputed (the moved ones and the ancestors their boxes
    /// changed), so that a bench can check the work matches the real
    /// pass's: `worlds` must differ from the last pass's where `changed`
    /// says so.
    pub fn pass_changed(&mut self, worlds: &[WorldTransformA], changed: &[bool]) -> usize {
        let mut updated = 0;
        for i in (0..self.parents.len()).rev() {
            let queued = std::mem::take(&mut self.queued[i]);
            if !(changed[i] || queued) {
                continue;
            }
            updated += 1;
            if changed[i] {
                self.object_box[i] = transformed(&self.local[i], &worlds[i]);
            }
            let mut b = self.object_box[i];
            for &c in &self.kids[self.first_kid[i] as usize..self.first_kid[i + 1] as usize] {
                let k = &self.node_box[c as usize];
                b = FlatBox {
                    min: b.min.min(k.min),
                    max: b.max.max(k.max),
                };
            }
            if b != self.node_box[i] {
                self.node_box[i] = b;
                if let Some(q) = self.queued.get_mut(self.parents[i] as usize) {
                    *q = true;
                }
            }
        }
        updated
    }

    /// The naive render list: every object box tested against `frustum`
    /// (no hierarchy), returning how many are in.
    #[must_use]
    pub fn cull_flat(&self, frustum: &Frustum) -> usize {
        let planes = frustum.planes();
        self.object_box
            .iter()
            .filter(|b| {
                let (c, h) = ((b.min + b.max) * 0.5, (b.max - b.min) * 0.5);
                planes.iter().all(|p| {
                    let n = Vec3A::from_vec4(*p);
                    n.dot(c) + p.w >= -n.abs().dot(h)
                })
            })
            .count()
    }
}

/// A local box by a world transform: centre by `T·R·S`, half-extents by
/// `|R·S|`.
#[inline(always)]
fn transformed(l: &FlatBox, w: &WorldTransformA) -> FlatBox {
    let r = Mat3A::from_quat(w.rotation);
    let (x, y, z) = (
        r.x_axis * w.scale.x,
        r.y_axis * w.scale.y,
        r.z_axis * w.scale.z,
    );
    let (c, h) = ((l.min + l.max) * 0.5, (l.max - l.min) * 0.5);
    let center = w.translation + x * c.x + y * c.y + z * c.z;
    let half = x.abs() * h.x + y.abs() * h.y + z.abs() * h.z;
    FlatBox {
        min: center - half,
        max: center + half,
    }
}

/// The nodes the `sparse` workload's `frame` moves (`i mod 100 = frame mod
/// 100`) and their descendants, as propagation flags them.
pub fn sparse_flags(parents: &[u32], frame: usize, changed: &mut [bool]) {
    for (i, c) in changed.iter_mut().enumerate() {
        *c = i % 100 == frame % 100;
    }
    for (i, &p) in parents.iter().enumerate() {
        if p != NO_PARENT && changed[p as usize] {
            changed[i] = true;
        }
    }
}
