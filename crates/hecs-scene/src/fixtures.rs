//! The benchmark fixtures: the five standard hierarchies and the workloads
//! run on them.
//!
//! Every performance figure of the project is measured on these fixtures
//! (`docs/SCENES.md` defines them), so that the criterion benches, the
//! CLI's `bench` and outside comparisons describe the same work. They are
//! test data, not part of the scene API: a [`Fixture`] names one, a
//! [`FlatHierarchy`] is a hierarchy as plain arrays (parent index and local
//! transform per node, nodes in spawn order, each parent before its
//! children), and [`FlatHierarchy::spawn`] builds it in a `World`.
//!
//! # Examples
//!
//! ```
//! use hecs_scene::fixtures::{Fixture, Workload};
//! use hecs_scene::prelude::*;
//!
//! let mut plan = Fixture::Forest.plan();
//! let mut world = hecs::World::new();
//! let entities = plan.spawn(&mut world);
//! let mut cache = TransformCache::new();
//! propagate_transforms(&mut world, &mut cache);
//! Workload::Sparse.apply(&mut world, &entities, &mut plan, 1);
//! let stats = propagate_transforms(&mut world, &mut cache);
//! assert!(stats.updated < entities.len() / 10); // a sparse frame
//! ```

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene_animation::{
    AnimationPlayer, ApplyMode, BindError, Binding, Clip, ClipLibrary, Interpolation, RotationMode,
    bind_clip,
};
use hecs_scene_graph::{Aabb, Frustum, LocalBounds, LocalTransform, NO_PARENT, SceneGraphExt};
use std::fmt;
use std::str::FromStr;

/// The 68-joint humanoid skeleton of the `humanoids` scene: joint name and
/// parent joint index (`-1` for the rig's root). Copied from the project's
/// `assets/bench/humanoid68.json`.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::HUMANOID68;
///
/// assert_eq!(HUMANOID68[0], ("root", -1));
/// // Every joint's parent comes before it.
/// assert!(HUMANOID68.iter().enumerate().all(|(j, &(_, p))| p < j as i32));
/// ```
pub const HUMANOID68: [(&str, i32); 68] = [
    ("root", -1),
    ("hips", 0),
    ("spine1", 1),
    ("spine2", 2),
    ("spine3", 3),
    ("neck", 4),
    ("head", 5),
    ("jaw", 6),
    ("eye_l", 6),
    ("eye_r", 6),
    ("clavicle_l", 4),
    ("upperarm_l", 10),
    ("upperarm_twist_l", 11),
    ("forearm_l", 11),
    ("forearm_twist_l", 13),
    ("hand_l", 13),
    ("thumb1_l", 15),
    ("thumb2_l", 16),
    ("thumb3_l", 17),
    ("index1_l", 15),
    ("index2_l", 19),
    ("index3_l", 20),
    ("middle1_l", 15),
    ("middle2_l", 22),
    ("middle3_l", 23),
    ("ring1_l", 15),
    ("ring2_l", 25),
    ("ring3_l", 26),
    ("pinky1_l", 15),
    ("pinky2_l", 28),
    ("pinky3_l", 29),
    ("clavicle_r", 4),
    ("upperarm_r", 31),
    ("upperarm_twist_r", 32),
    ("forearm_r", 32),
    ("forearm_twist_r", 34),
    ("hand_r", 34),
    ("thumb1_r", 36),
    ("thumb2_r", 37),
    ("thumb3_r", 38),
    ("index1_r", 36),
    ("index2_r", 40),
    ("index3_r", 41),
    ("middle1_r", 36),
    ("middle2_r", 43),
    ("middle3_r", 44),
    ("ring1_r", 36),
    ("ring2_r", 46),
    ("ring3_r", 47),
    ("pinky1_r", 36),
    ("pinky2_r", 49),
    ("pinky3_r", 50),
    ("thigh_l", 1),
    ("thigh_twist_l", 52),
    ("calf_l", 52),
    ("calf_twist_l", 54),
    ("foot_l", 54),
    ("ball_l", 56),
    ("toe_l", 57),
    ("thigh_r", 1),
    ("thigh_twist_r", 59),
    ("calf_r", 59),
    ("calf_twist_r", 61),
    ("foot_r", 61),
    ("ball_r", 63),
    ("toe_r", 64),
    ("ik_foot_root", 0),
    ("weapon", 36),
];

/// Nodes per `forest` tree (fan-out 4, 4, 3, 3, 2, 2 below the root).
const FOREST_FANOUT: [usize; 6] = [4, 4, 3, 3, 2, 2];

/// One of the five standard benchmark hierarchies (docs/SCENES.md).
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::Fixture;
///
/// let forest: Fixture = "forest".parse()?;
/// assert_eq!(forest, Fixture::Forest);
/// assert!("meadow".parse::<Fixture>().is_err());
/// # Ok::<(), hecs_scene::fixtures::UnknownName>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Fixture {
    /// 48 trees of 1,077 nodes (fan-out 4, 4, 3, 3, 2, 2), spawned depth
    /// first, then 12,000 single nodes: 63,696 nodes.
    Forest,
    /// 4,000 copies of the 68-joint [`HUMANOID68`] rig: 272,000 nodes.
    Humanoids,
    /// One root with 99,999 children.
    Wide,
    /// 40 chains of 2,500 nodes.
    Chain,
    /// 1,000,000 nodes in 1,000 random trees of depth up to 1,000.
    Random,
}

impl Fixture {
    /// All five, in the order of the table.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::Fixture;
    ///
    /// let names: Vec<&str> = Fixture::ALL.iter().map(|f| f.name()).collect();
    /// assert_eq!(names, ["forest", "humanoids", "wide", "chain", "random"]);
    /// ```
    pub const ALL: [Self; 5] = [
        Self::Forest,
        Self::Humanoids,
        Self::Wide,
        Self::Chain,
        Self::Random,
    ];

    /// The scene's name as written in the table (`forest`, …).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::Fixture;
    ///
    /// assert_eq!(Fixture::Humanoids.name(), "humanoids");
    /// assert_eq!(Fixture::Humanoids.to_string(), "humanoids");
    /// ```
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Forest => "forest",
            Self::Humanoids => "humanoids",
            Self::Wide => "wide",
            Self::Chain => "chain",
            Self::Random => "random",
        }
    }

    /// The fixture's hierarchy as plain arrays.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::Fixture;
    ///
    /// let plan = Fixture::Forest.plan();
    /// assert_eq!(plan.len(), 63_696);
    /// assert!(plan.parents.iter().enumerate().all(|(i, &p)| p == hecs_scene::NO_PARENT || (p as usize) < i));
    /// ```
    #[must_use]
    pub fn plan(self) -> FlatHierarchy {
        let parents = match self {
            Self::Forest => forest_parents(),
            Self::Humanoids => humanoid_parents(4_000),
            Self::Wide => (0..100_000u32)
                .map(|i| if i == 0 { NO_PARENT } else { 0 })
                .collect(),
            Self::Chain => (0..100_000u32)
                .map(|i| if i % 2_500 == 0 { NO_PARENT } else { i - 1 })
                .collect(),
            Self::Random => random_parents(1_000_000),
        };
        FlatHierarchy::from_parents(parents)
    }
}

impl fmt::Display for Fixture {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown fixture or workload name.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::Workload;
///
/// let err = "spinning".parse::<Workload>().unwrap_err();
/// assert_eq!(err.name, "spinning");
/// assert!(err.to_string().contains("dynamic"), "{err}");
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What was asked for.
    pub name: String,
    /// What exists.
    pub expected: &'static str,
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown name `{}` (expected one of: {})",
            self.name, self.expected
        )
    }
}

impl std::error::Error for UnknownName {}

impl FromStr for Fixture {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::ALL
            .into_iter()
            .find(|scene| scene.name() == s)
            .ok_or_else(|| UnknownName {
                name: s.to_owned(),
                expected: "forest, humanoids, wide, chain, random",
            })
    }
}

fn forest_parents() -> Vec<u32> {
    fn grow(parents: &mut Vec<u32>, parent: u32, level: usize) {
        let Some(&fanout) = FOREST_FANOUT.get(level) else {
            return;
        };
        for _ in 0..fanout {
            let me = parents.len() as u32;
            parents.push(parent);
            grow(parents, me, level + 1);
        }
    }
    let mut parents = Vec::with_capacity(63_696);
    for _ in 0..48 {
        let root = parents.len() as u32;
        parents.push(NO_PARENT);
        grow(&mut parents, root, 0);
    }
    parents.extend(std::iter::repeat_n(NO_PARENT, 12_000));
    parents
}

/// `rigs` copies of [`HUMANOID68`]; joint `k` of rig `r` is node `68 r + k`.
///
/// # Panics
///
/// If `68 · rigs` does not fit node indices (`u32`); the CLI bounds its
/// `--rigs` far below that.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{HUMANOID68, humanoid_parents};
///
/// let parents = humanoid_parents(2);
/// assert_eq!(parents.len(), 136);
/// assert_eq!(parents[68], hecs_scene::NO_PARENT); // rig 1's root
/// assert_eq!(parents[68 + 1], 68 + HUMANOID68[1].1 as u32);
/// ```
#[must_use]
pub fn humanoid_parents(rigs: usize) -> Vec<u32> {
    assert!(
        rigs.checked_mul(HUMANOID68.len())
            .is_some_and(|n| n < NO_PARENT as usize),
        "{rigs} rigs do not fit u32 node indices"
    );
    let mut parents = Vec::with_capacity(rigs * HUMANOID68.len());
    for r in 0..rigs {
        let base = (r * HUMANOID68.len()) as u32;
        parents.extend(HUMANOID68.iter().map(
            |&(_, p)| {
                if p < 0 { NO_PARENT } else { base + p as u32 }
            },
        ));
    }
    parents
}

/// The xorshift64 generator of docs/SCENES.md.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::XorShift64;
///
/// let (mut a, mut b) = (XorShift64::new(), XorShift64::new());
/// assert_eq!(a.next_u64(), b.next_u64()); // the same sequence from the same seed
/// assert_ne!(a.next_u64(), a.next_u64());
/// ```
#[derive(Clone, Debug)]
pub struct XorShift64(u64);

impl XorShift64 {
    /// The generator with the scenes' seed `0x9E3779B97F4A7C15`.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::XorShift64;
    ///
    /// let mut rng = XorShift64::new();
    /// assert_ne!(rng.next_u64(), 0x9E37_79B9_7F4A_7C15); // the seed is not an output
    /// ```
    #[must_use]
    pub fn new() -> Self {
        Self(0x9E37_79B9_7F4A_7C15)
    }

    /// The next output.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::XorShift64;
    ///
    /// let mut rng = XorShift64::new();
    /// let draws: Vec<u64> = (0..4).map(|_| rng.next_u64()).collect();
    /// assert!(draws.windows(2).all(|w| w[0] != w[1]));
    /// ```
    pub fn next_u64(&mut self) -> u64 {
        let mut s = self.0;
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        self.0 = s;
        s
    }
}

impl Default for XorShift64 {
    fn default() -> Self {
        Self::new()
    }
}

/// The `random` scene's generator at another size: `nodes` nodes in trees
/// of 1,000 (the last one shorter), each node's parent one of the 64 nodes
/// before it in its tree. `random_plan(1_000_000)` is
/// [`Fixture::Random`]'s plan; the other sizes show how the cost per
/// node scales (docs/PERFORMANCE.md).
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::random_plan;
///
/// let plan = random_plan(2_500);
/// assert_eq!(plan.len(), 2_500);
/// let roots = plan.parents.iter().filter(|&&p| p == hecs_scene::NO_PARENT).count();
/// assert_eq!(roots, 3); // trees of 1,000, the last one shorter
/// ```
#[must_use]
pub fn random_plan(nodes: u32) -> FlatHierarchy {
    FlatHierarchy::from_parents(random_parents(nodes))
}

fn random_parents(n: u32) -> Vec<u32> {
    let mut rng = XorShift64::new();
    (0..n)
        .map(|i| {
            if i % 1_000 == 0 {
                NO_PARENT
            } else {
                let m = u64::from((i % 1_000).min(64));
                i - 1 - (rng.next_u64() % m) as u32
            }
        })
        .collect()
}

/// The local transform of node `i` in every standard scene.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::standard_local;
///
/// let a = standard_local(5);
/// assert_eq!(a, standard_local(5));
/// assert!((a.rotation.length() - 1.0).abs() < 1e-6);
/// assert_eq!(a.scale, glam::Vec3::ONE);
/// ```
#[must_use]
pub fn standard_local(i: usize) -> LocalTransform {
    LocalTransform::new(
        Vec3::new(0.01 * (i % 97) as f32, 0.5, 0.02 * (i % 13) as f32),
        Quat::from_rotation_y(0.001 * (i % 360) as f32),
        Vec3::ONE,
    )
}

/// A hierarchy as plain arrays, nodes in spawn order.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::FlatHierarchy;
/// use hecs_scene::NO_PARENT;
///
/// let plan = FlatHierarchy::from_parents(vec![NO_PARENT, 0, 1]);
/// assert_eq!((plan.len(), plan.locals.len()), (3, 3));
/// assert!(plan.is_descendant(2, 0));
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct FlatHierarchy {
    /// Parent index of each node ([`NO_PARENT`] for roots); always smaller
    /// than the node's own index.
    pub parents: Vec<u32>,
    /// Local transform of each node.
    pub locals: Vec<LocalTransform>,
}

/// The `Reparent` workload's edits for `frame`, chosen on the plan's
/// hierarchy and recorded in its parents as they are chosen (so that each
/// sees the ones before): `(node, new parent)` plan indices into `edits`
/// (cleared first). Choosing is the fixture's work (it walks the plan's
/// ancestors), not the library's: the benches time [`apply_reparents`]
/// and the pass.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{Fixture, choose_reparents};
///
/// let mut plan = Fixture::Forest.plan();
/// let mut edits = Vec::new();
/// choose_reparents(&mut plan, 0, &mut edits);
/// assert!(!edits.is_empty());
/// // No node goes under itself or one of its descendants.
/// assert!(edits.iter().all(|&(node, parent)| node != parent && !plan.is_descendant(parent, node)));
/// ```
pub fn choose_reparents(plan: &mut FlatHierarchy, frame: usize, edits: &mut Vec<(usize, usize)>) {
    edits.clear();
    let n = plan.len();
    for i in (frame % 1_000..n).step_by(1_000) {
        if plan.parents[i] == NO_PARENT {
            continue;
        }
        let mut j = (i + n / 2 + frame) % n;
        for _ in 0..n {
            if j != i && plan.parents[i] != j as u32 && !plan.is_descendant(j, i) {
                break;
            }
            j = (j + 1) % n;
        }
        plan.parents[i] = j as u32;
        edits.push((i, j));
    }
}

/// Makes `edits` through the API (`set_parent_keep_world`, what a game
/// does): the timed part of a `Reparent` frame. Returns how many failed
/// (none in a standard scene: the choice avoids cycles, and no scale is 0).
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{FlatHierarchy, apply_reparents};
/// use hecs_scene::NO_PARENT;
///
/// let plan = FlatHierarchy::from_parents(vec![NO_PARENT, 0, NO_PARENT]);
/// let mut world = hecs::World::new();
/// let entities = plan.spawn(&mut world);
/// assert_eq!(apply_reparents(&mut world, &entities, &[(1, 2)]), 0); // node 1 under node 2
/// assert_eq!(hecs_scene::parent_of(&world, entities[1]), Some(entities[2]));
/// assert_eq!(apply_reparents(&mut world, &entities, &[(2, 1)]), 1); // a cycle: refused
/// ```
pub fn apply_reparents(world: &mut World, entities: &[Entity], edits: &[(usize, usize)]) -> usize {
    edits
        .iter()
        .filter(|&&(i, j)| {
            world
                .set_parent_keep_world(entities[i], entities[j])
                .is_err()
        })
        .count()
}

/// Copies what `edits` did in the world back into the plan (the kept-world
/// local transforms, and the old parent back where an edit failed), so a
/// plain-array baseline can replay the frame.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{FlatHierarchy, apply_reparents, mirror_reparents};
/// use hecs_scene::NO_PARENT;
///
/// let mut plan = FlatHierarchy::from_parents(vec![NO_PARENT, 0, NO_PARENT]);
/// let mut world = hecs::World::new();
/// let entities = plan.spawn(&mut world);
/// // Recorded in the plan as `choose_reparents` does; the second makes a
/// // loop (node 1 is under node 2 by then), which the world refuses.
/// let edits = [(1, 2), (2, 1)];
/// (plan.parents[1], plan.parents[2]) = (2, 1);
/// assert_eq!(apply_reparents(&mut world, &entities, &edits), 1);
/// mirror_reparents(&world, &entities, &mut plan, &edits);
/// assert_eq!((plan.parents[1], plan.parents[2]), (2, NO_PARENT));
/// ```
pub fn mirror_reparents(
    world: &World,
    entities: &[Entity],
    plan: &mut FlatHierarchy,
    edits: &[(usize, usize)],
) {
    let mut index: Option<std::collections::HashMap<Entity, usize>> = None;
    for &(i, j) in edits {
        if let Ok(local) = world.get::<&LocalTransform>(entities[i]) {
            plan.locals[i] = *local;
        }
        let parent = world
            .get::<&crate::Parent>(entities[i])
            .ok()
            .map(|p| p.get());
        if parent != Some(entities[j]) {
            // The edit failed: the parent the world kept.
            let index = index
                .get_or_insert_with(|| entities.iter().enumerate().map(|(k, &e)| (e, k)).collect());
            plan.parents[i] = parent
                .and_then(|p| index.get(&p))
                .map_or(NO_PARENT, |&k| k as u32);
        }
    }
}

impl FlatHierarchy {
    /// A plan with the standard local transforms.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::{FlatHierarchy, standard_local};
    /// use hecs_scene::NO_PARENT;
    ///
    /// let plan = FlatHierarchy::from_parents(vec![NO_PARENT, 0]);
    /// assert_eq!(plan.locals, [standard_local(0), standard_local(1)]);
    /// ```
    #[must_use]
    pub fn from_parents(parents: Vec<u32>) -> Self {
        let locals = (0..parents.len()).map(standard_local).collect();
        Self { parents, locals }
    }

    /// Number of nodes.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::FlatHierarchy;
    ///
    /// assert_eq!(FlatHierarchy::from_parents(vec![hecs_scene::NO_PARENT; 4]).len(), 4);
    /// ```
    #[must_use]
    pub fn len(&self) -> usize {
        self.parents.len()
    }

    /// Whether the plan has no nodes.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::FlatHierarchy;
    ///
    /// assert!(FlatHierarchy::from_parents(Vec::new()).is_empty());
    /// assert!(!FlatHierarchy::from_parents(vec![hecs_scene::NO_PARENT]).is_empty());
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.parents.is_empty()
    }

    /// Spawns the nodes in index order through the hierarchy API and
    /// returns their entities, `entities[i]` for node `i`.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::FlatHierarchy;
    /// use hecs_scene::NO_PARENT;
    ///
    /// let plan = FlatHierarchy::from_parents(vec![NO_PARENT, 0, 0]);
    /// let mut world = hecs::World::new();
    /// let e = plan.spawn(&mut world);
    /// assert_eq!(world.get::<&hecs_scene::Children>(e[0]).map(|c| c.to_vec()).ok(), Some(vec![e[1], e[2]]));
    /// ```
    pub fn spawn(&self, world: &mut World) -> Vec<Entity> {
        let mut entities: Vec<Entity> = Vec::with_capacity(self.len());
        for (&p, &local) in self.parents.iter().zip(&self.locals) {
            let parent = entities.get(p as usize).copied();
            let e = match parent {
                Some(parent) => world
                    .spawn_child(parent, local)
                    .unwrap_or_else(|_| world.spawn_node(local)),
                None => world.spawn_node(local),
            };
            entities.push(e);
        }
        entities
    }
}

/// What changes before each measured frame (docs/SCENES.md, "Workloads").
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::Workload;
///
/// assert_eq!("sparse".parse::<Workload>(), Ok(Workload::Sparse));
/// assert_eq!(Workload::Sparse.name(), "sparse");
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Workload {
    /// Every node's local translation.x += 0.0001.
    Dynamic,
    /// Nodes with `i mod 100 == frame mod 100` get translation.x += 0.0001.
    Sparse,
    /// Nothing changes.
    Static,
    /// 0.1 % of the non-root nodes move to another parent, keeping their
    /// world transform.
    Reparent,
}

impl Workload {
    /// The workloads of the graph benches.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::Workload;
    ///
    /// let names: Vec<&str> = Workload::ALL.iter().map(|w| w.name()).collect();
    /// assert_eq!(names, ["dynamic", "sparse", "static", "reparent"]);
    /// ```
    pub const ALL: [Self; 4] = [Self::Dynamic, Self::Sparse, Self::Static, Self::Reparent];

    /// The workload's name (`dynamic`, …).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::Workload;
    ///
    /// assert_eq!(Workload::Reparent.name(), "reparent");
    /// ```
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Dynamic => "dynamic",
            Self::Sparse => "sparse",
            Self::Static => "static",
            Self::Reparent => "reparent",
        }
    }

    /// The nodes [`apply`](Self::apply) changes for `frame` with plain
    /// writes, which a tracked cache needs marked
    /// ([`mark_changed_all`](crate::mark_changed_all)), put in `out`:
    /// every node for `Dynamic`, the moved 1 % for `Sparse`, none for
    /// `Static` and `Reparent` (whose edits go through the API, which
    /// marks).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::{FlatHierarchy, Workload};
    ///
    /// let plan = FlatHierarchy::from_parents(vec![hecs_scene::NO_PARENT; 250]);
    /// let entities = plan.spawn(&mut hecs::World::new());
    /// let mut out = Vec::new();
    /// Workload::Sparse.changed_nodes(&entities, 3, &mut out);
    /// assert_eq!(out, [entities[3], entities[103], entities[203]]);
    /// out.clear();
    /// Workload::Static.changed_nodes(&entities, 3, &mut out);
    /// assert!(out.is_empty());
    /// ```
    pub fn changed_nodes(self, entities: &[Entity], frame: usize, out: &mut Vec<Entity>) {
        out.clear();
        match self {
            Self::Dynamic => out.extend_from_slice(entities),
            Self::Sparse => out.extend(entities.iter().skip(frame % 100).step_by(100)),
            Self::Static | Self::Reparent => {}
        }
    }

    /// Makes the change for `frame` to the scene spawned from `plan` as
    /// `entities` (and mirrors it into `plan`, so a plain-array baseline can
    /// replay the same frames from the same plan).
    ///
    /// `Reparent`: node `i` moves when `i mod 1000 == frame mod 1000` and it
    /// is not a root; its new parent is the first node `j`, counting up
    /// from `(i + n/2 + frame) mod n` and wrapping, that is neither `i`, its
    /// current parent nor one of its descendants.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::{FlatHierarchy, Workload};
    /// use hecs_scene::prelude::*;
    ///
    /// let mut plan = FlatHierarchy::from_parents(vec![hecs_scene::NO_PARENT; 2]);
    /// let mut world = hecs::World::new();
    /// let entities = plan.spawn(&mut world);
    /// let before = world.get::<&LocalTransform>(entities[1])?.translation.x;
    /// Workload::Dynamic.apply(&mut world, &entities, &mut plan, 0);
    /// let after = world.get::<&LocalTransform>(entities[1])?.translation.x;
    /// assert!((after - before - 0.0001).abs() < 1e-6);
    /// assert_eq!(plan.locals[1].translation.x, after); // mirrored into the plan
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn apply(
        self,
        world: &mut World,
        entities: &[Entity],
        plan: &mut FlatHierarchy,
        frame: usize,
    ) {
        match self {
            Self::Static => {}
            Self::Dynamic => {
                for local in world.query_mut::<&mut LocalTransform>() {
                    local.translation.x += 0.0001;
                }
                for local in &mut plan.locals {
                    local.translation.x += 0.0001;
                }
            }
            Self::Sparse => {
                for i in (frame % 100..entities.len()).step_by(100) {
                    if let Ok(mut local) = world.get::<&mut LocalTransform>(entities[i]) {
                        local.translation.x += 0.0001;
                    }
                    plan.locals[i].translation.x += 0.0001;
                }
            }
            Self::Reparent => {
                let mut edits = Vec::new();
                choose_reparents(plan, frame, &mut edits);
                apply_reparents(world, entities, &edits);
                mirror_reparents(world, entities, plan, &edits);
            }
        }
    }
}

impl FlatHierarchy {
    /// Whether `node` is `ancestor` or lies below it.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene::fixtures::FlatHierarchy;
    /// use hecs_scene::NO_PARENT;
    ///
    /// let plan = FlatHierarchy::from_parents(vec![NO_PARENT, 0, 1, NO_PARENT]);
    /// assert!(plan.is_descendant(2, 0) && plan.is_descendant(2, 2));
    /// assert!(!plan.is_descendant(0, 2) && !plan.is_descendant(3, 0));
    /// ```
    #[must_use]
    pub fn is_descendant(&self, node: usize, ancestor: usize) -> bool {
        let mut cur = node as u32;
        for _ in 0..=self.len() {
            if cur as usize == ancestor {
                return true;
            }
            cur = match self.parents.get(cur as usize) {
                Some(&p) if p != NO_PARENT => p,
                _ => return false,
            };
        }
        false
    }
}

impl fmt::Display for Workload {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Workload {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, UnknownName> {
        Self::ALL
            .into_iter()
            .find(|w| w.name() == s)
            .ok_or_else(|| UnknownName {
                name: s.to_owned(),
                expected: "dynamic, sparse, static, reparent",
            })
    }
}

/// The shared clip of the `animated` workload: 68 tracks (one per
/// [`HUMANOID68`] joint, targets named after the joints), linear
/// interpolation with nlerp rotations, 30 keys per track at `k / 29` s,
/// length 1 s. Key `k` of joint `j`: translation = the joint's rest
/// translation + `(0, 0.01 sin(2πk/29 + j), 0)`; rotation about +X by
/// `0.3 sin(2πk/29 + j)`; scale 1. The rest translation of joint `j` is
/// that of node `j` (rig 0): one clip serves every rig.
///
/// # Panics
///
/// Never: the clip is valid by construction (checked by a unit test).
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{HUMANOID68, animated_clip};
///
/// let clip = animated_clip();
/// assert_eq!((clip.length(), clip.tracks().len()), (1.0, HUMANOID68.len()));
/// assert_eq!(clip.tracks()[0].target(), "root");
/// ```
#[must_use]
pub fn animated_clip() -> Clip {
    let mut builder = Clip::builder("animated", 1.0);
    for (j, &(name, _)) in HUMANOID68.iter().enumerate() {
        let rest = standard_local(j).translation;
        let wave = |k: usize| (std::f32::consts::TAU * k as f32 / 29.0 + j as f32).sin();
        builder = builder
            .translation(
                name,
                Interpolation::Linear,
                (0..30).map(|k| (k as f32 / 29.0, rest + Vec3::new(0.0, 0.01 * wave(k), 0.0))),
            )
            .rotation(
                name,
                Interpolation::Linear,
                RotationMode::Nlerp,
                (0..30).map(|k| (k as f32 / 29.0, Quat::from_rotation_x(0.3 * wave(k)))),
            )
            .scale(
                name,
                Interpolation::Linear,
                (0..30).map(|k| (k as f32 / 29.0, Vec3::ONE)),
            );
    }
    match builder.build() {
        Ok(clip) => clip,
        Err(e) => unreachable!("the animated clip is valid: {e}"),
    }
}

/// Sets up the `animated` workload on a `humanoids` scene spawned from
/// [`Fixture::Humanoids`] as `entities`: adds [`animated_clip`] to
/// `library` and, for each rig `r`, spawns a player entity that plays it in
/// absolute mode on the rig's 68 joints at time offset `0.01 r`. Returns the
/// player entities.
///
/// # Errors
///
/// A [`BindError`] if `entities` is not a whole number of rigs or its nodes
/// are already animated.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{FlatHierarchy, humanoid_parents, setup_animated};
/// use hecs_scene::prelude::*;
///
/// let mut world = hecs::World::new();
/// let mut scene = Scene::new();
/// let joints = FlatHierarchy::from_parents(humanoid_parents(2)).spawn(&mut world);
/// let players = setup_animated(&mut world, &mut scene.clips, &joints)?;
/// assert_eq!(players.len(), 2);
/// assert_eq!(scene.update(&mut world, 0.1).sampling.nodes_written, 136);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn setup_animated(
    world: &mut World,
    library: &mut ClipLibrary,
    entities: &[Entity],
) -> Result<Vec<Entity>, BindError> {
    let clip = library.add(animated_clip());
    let rigs = entities.chunks(HUMANOID68.len());
    let mut players = Vec::with_capacity(rigs.len());
    for (r, joints) in rigs.enumerate() {
        let player = world.spawn(());
        let state = bind_clip(
            world,
            player,
            library,
            clip,
            &Binding::Entities(joints.to_vec()),
            ApplyMode::Absolute,
        )?;
        if let Ok(mut p) = world.get::<&mut AnimationPlayer>(player)
            && let Some(s) = p.state_mut(state)
        {
            s.playback.set_time(0.01 * r as f32);
        }
        players.push(player);
    }
    Ok(players)
}

/// Half the size of the box attached to every joint of the crowd.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{FlatHierarchy, JOINT_BOX_HALF, humanoid_parents, setup_crowd};
/// use hecs_scene::LocalBounds;
///
/// let mut plan = FlatHierarchy::from_parents(humanoid_parents(1));
/// let mut world = hecs::World::new();
/// let joints = plan.spawn(&mut world);
/// let objects = setup_crowd(&mut world, &joints, &mut plan);
/// let b = world.get::<&LocalBounds>(objects[0])?.0;
/// assert_eq!(b.max(), glam::Vec3::splat(JOINT_BOX_HALF));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub const JOINT_BOX_HALF: f32 = 0.05;

/// Rigs per row of the crowd's grid.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{CROWD_ROW, FlatHierarchy, humanoid_parents, setup_crowd};
/// use hecs_scene::LocalTransform;
///
/// let mut plan = FlatHierarchy::from_parents(humanoid_parents(CROWD_ROW + 1));
/// let mut world = hecs::World::new();
/// let joints = plan.spawn(&mut world);
/// setup_crowd(&mut world, &joints, &mut plan);
/// // Rig 64 starts the second row.
/// let root = joints[CROWD_ROW * 68];
/// assert_eq!(world.get::<&LocalTransform>(root)?.translation, glam::Vec3::new(0.0, 0.5, 2.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub const CROWD_ROW: usize = 64;

/// The crowd of the `bounds` and `cull` workloads (docs/SCENES.md), made
/// from a `humanoids` scene spawned from `plan` as `entities`: rig `r`'s root
/// moves to `(2 (r mod 64), 0.5, 2 (r div 64))` (in the `World` and in
/// `plan`), and every joint gets one attached object, an entity with a
/// [`LocalBounds`] box of half size [`JOINT_BOX_HALF`] around its node's
/// origin. Returns the objects, `objects[i]` on node `i`.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{FlatHierarchy, humanoid_parents, setup_crowd};
///
/// let mut plan = FlatHierarchy::from_parents(humanoid_parents(2));
/// let mut world = hecs::World::new();
/// let joints = plan.spawn(&mut world);
/// let objects = setup_crowd(&mut world, &joints, &mut plan);
/// assert_eq!(objects.len(), joints.len());
/// assert_eq!(hecs_scene::attached_node(&world, objects[70]), Some(joints[70]));
/// assert_eq!(plan.locals[68].translation, glam::Vec3::new(2.0, 0.5, 0.0)); // rig 1's root
/// ```
pub fn setup_crowd(
    world: &mut World,
    entities: &[Entity],
    plan: &mut FlatHierarchy,
) -> Vec<Entity> {
    let rig = HUMANOID68.len();
    for (r, &root) in entities.iter().step_by(rig).enumerate() {
        let at = Vec3::new(
            2.0 * (r % CROWD_ROW) as f32,
            0.5,
            2.0 * (r / CROWD_ROW) as f32,
        );
        if let Ok(mut local) = world.get::<&mut LocalTransform>(root) {
            local.translation = at;
        }
        plan.locals[r * rig].translation = at;
    }
    let half = Vec3::splat(JOINT_BOX_HALF);
    let bounds = match Aabb::new(-half, half) {
        Ok(b) => LocalBounds(b),
        Err(e) => unreachable!("the joint box is valid: {e}"),
    };
    let objects: Vec<Entity> = entities.iter().map(|_| world.spawn((bounds,))).collect();
    for (&node, &object) in entities.iter().zip(&objects) {
        // A fresh entity on a live node: attaching cannot fail.
        let _ = world.attach_object(node, object);
    }
    objects
}

/// The camera of the `cull` workload: above the crowd at `(16, 60, 16)`,
/// looking straight down at `(16, 0, 16)` with up `−Z`, vertical field of
/// view `2 atan(1/3)` (36.87°), aspect 1, near 0.1, far 1000, depth `0 .. 1`.
/// It sees about a tenth of the rigs.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::crowd_frustum;
/// use hecs_scene::Aabb;
/// use glam::Vec3;
///
/// let frustum = crowd_frustum();
/// let near = Aabb::new(Vec3::new(15.0, 0.0, 15.0), Vec3::new(17.0, 2.0, 17.0))?;
/// let far = Aabb::new(Vec3::new(80.0, 0.0, 80.0), Vec3::new(82.0, 2.0, 82.0))?;
/// assert!(frustum.intersects(&near) && !frustum.intersects(&far));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[must_use]
pub fn crowd_frustum() -> Frustum {
    crowd_frustum_over(Vec3::new(16.0, 0.0, 16.0))
}

/// Height of the crowd camera's eye above the ground.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::{CROWD_EYE_HEIGHT, CROWD_TAN_HALF_FOV, crowd_footprint};
///
/// let (lo, hi) = crowd_footprint(glam::Vec3::ZERO);
/// assert_eq!(hi.x - lo.x, 2.0 * CROWD_EYE_HEIGHT * CROWD_TAN_HALF_FOV);
/// ```
pub const CROWD_EYE_HEIGHT: f32 = 60.0;

/// The tangent of half the crowd camera's field of view (both ways: its
/// aspect is 1).
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::CROWD_TAN_HALF_FOV;
///
/// let fov_degrees = 2.0 * CROWD_TAN_HALF_FOV.atan().to_degrees();
/// assert!((fov_degrees - 36.87).abs() < 0.01);
/// ```
pub const CROWD_TAN_HALF_FOV: f32 = 1.0 / 3.0;

/// The ground square (`y = 0`) the camera of [`crowd_frustum_over`]
/// `(centre)` sees: its two corners, `centre ± 20` in `x` and `z`.
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::crowd_footprint;
/// use glam::Vec3;
///
/// let (lo, hi) = crowd_footprint(Vec3::new(16.0, 5.0, 16.0));
/// assert_eq!((lo, hi), (Vec3::new(-4.0, 0.0, -4.0), Vec3::new(36.0, 0.0, 36.0)));
/// ```
#[must_use]
pub fn crowd_footprint(centre: Vec3) -> (Vec3, Vec3) {
    let half = CROWD_EYE_HEIGHT * CROWD_TAN_HALF_FOV;
    let c = Vec3::new(centre.x, 0.0, centre.z);
    (
        c - Vec3::new(half, 0.0, half),
        c + Vec3::new(half, 0.0, half),
    )
}

/// The camera of [`crowd_frustum`] moved to look down at `centre` (its
/// `x` and `z`; the eye stays 60 above the ground).
///
/// # Examples
///
/// ```
/// use hecs_scene::fixtures::crowd_frustum_over;
/// use hecs_scene::Aabb;
/// use glam::Vec3;
///
/// let frustum = crowd_frustum_over(Vec3::new(100.0, 0.0, 0.0));
/// let under = Aabb::new(Vec3::new(99.0, 0.0, -1.0), Vec3::new(101.0, 2.0, 1.0))?;
/// let origin = Aabb::new(Vec3::splat(-1.0), Vec3::ONE)?;
/// assert!(frustum.intersects(&under) && !frustum.intersects(&origin));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[must_use]
pub fn crowd_frustum_over(centre: Vec3) -> Frustum {
    let view = glam::camera::rh::view::look_at_mat4(
        Vec3::new(centre.x, CROWD_EYE_HEIGHT, centre.z),
        Vec3::new(centre.x, 0.0, centre.z),
        Vec3::NEG_Z,
    );
    let fov = 2.0 * CROWD_TAN_HALF_FOV.atan();
    let proj = glam::camera::rh::proj::directx::perspective(fov, 1.0, 0.1, 1000.0);
    match Frustum::from_view_projection(proj * view) {
        Ok(f) => f,
        Err(e) => unreachable!("the crowd camera is finite: {e}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn animated_clip_has_one_track_per_joint_with_thirty_keys() {
        let clip = animated_clip();
        assert_eq!(clip.tracks().len(), 68);
        assert!(
            clip.tracks()
                .iter()
                .all(|t| t.rotation().map(|c| c.len()) == Some(30))
        );
    }

    #[test]
    fn scenes_have_the_documented_node_counts() {
        let counts: Vec<usize> = Fixture::ALL.iter().map(|s| s.plan().len()).collect();
        assert_eq!(counts, [63_696, 272_000, 100_000, 100_000, 1_000_000]);
        for scene in Fixture::ALL {
            let plan = scene.plan();
            assert!(
                plan.parents
                    .iter()
                    .enumerate()
                    .all(|(i, &p)| p == NO_PARENT || (p as usize) < i),
                "{scene}: parents come first"
            );
        }
    }

    #[test]
    fn random_scene_follows_the_generator() {
        let plan = Fixture::Random.plan();
        let mut rng = XorShift64::new();
        let first = rng.next_u64();
        // Node 1: m = 1, so its parent is 0 whatever the draw.
        assert_eq!(plan.parents[1], 0);
        // Node 2: m = 2, parent 1 - (x_2 mod 2).
        let second = rng.next_u64();
        assert_eq!(plan.parents[2], 1 - (second % 2) as u32);
        assert_ne!(first, second);
        assert_eq!(plan.parents[1000], NO_PARENT);
    }
}
