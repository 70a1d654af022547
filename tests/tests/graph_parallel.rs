//! Behaviour tests of the parallel pass of `propagate_transforms`: on a
//! rayon pool of several threads it must write the same bits, and report
//! the same statistics, as on one thread, whatever happens between passes
//! (edits of local transforms and flags, re-parenting, despawns, nodes
//! moving between archetypes, hand-written world transforms, trusted mode).
//!
//! Each test builds the same world twice, applies the same edits to both,
//! propagates one on a one-thread pool and the other on a multi-thread pool
//! with the split threshold at 0, and compares every node's world
//! transform bit for bit after every pass. The tests also check that the
//! split really happened where the layout allows it (tree after tree) and
//! did not where it does not (trees interleaved in storage).

use glam::Vec3;
use hecs::{Entity, World};
use hecs_scene::{
    PropagationStats, SceneGraphExt, TransformCache, WorldTransform, propagate_transforms,
};
use hecs_scene_tests::{Rng, is_ancestor_or_self};
use proptest::prelude::*;

/// A marker component whose insertion moves a node to another archetype.
#[derive(Clone, Copy, Debug)]
struct Tag;

/// One world, its cache, and the pool it is propagated on.
struct Side {
    world: World,
    cache: TransformCache,
    pool: rayon::ThreadPool,
    nodes: Vec<Entity>,
}

impl Side {
    fn new(threads: usize, layout: Layout, seed: u64) -> Self {
        let mut world = World::new();
        let nodes = layout.spawn(&mut world, &mut Rng::new(seed));
        let mut cache = TransformCache::new();
        cache.set_min_parallel_nodes(0);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("thread pool");
        Self {
            world,
            cache,
            pool,
            nodes,
        }
    }

    fn propagate(&mut self) -> PropagationStats {
        let Self {
            world, cache, pool, ..
        } = self;
        pool.install(|| propagate_transforms(world, cache))
    }

    /// Every node's world transform, as bits, in entity order.
    fn worlds(&self) -> Vec<(Entity, [u32; 10])> {
        hecs_scene_tests::world_transform_bits(&self.world)
    }
}

/// How the trees are laid out in storage.
#[derive(Clone, Copy, Debug)]
enum Layout {
    /// `trees` trees of random shape and about `size` nodes, spawned one
    /// after another (parents first).
    TreeAfterTree { trees: usize, size: usize },
    /// The same, but the trees grow in turns, one node each, so that their
    /// nodes interleave in storage.
    Interleaved { trees: usize, size: usize },
    /// One root with `children` leaf children (the `wide` scene's shape).
    Wide { children: usize },
    /// One root with the trees of `TreeAfterTree` as its children's
    /// subtrees (a level that holds everything).
    UnderOneRoot { trees: usize, size: usize },
    /// One root with a chain of `chain` nodes and then a hub with `leaves`
    /// leaf children: the hub is cut below (pinned) and lies in storage
    /// inside the rows of the chunk that holds the chain.
    HubBesideChain { chain: usize, leaves: usize },
}

impl Layout {
    fn spawn(self, world: &mut World, rng: &mut Rng) -> Vec<Entity> {
        if let Self::HubBesideChain { chain, leaves } = self {
            let root = world.spawn_node(rng.local());
            let mut nodes = vec![root];
            for _ in 0..chain {
                let parent = *nodes.last().expect("the root");
                nodes.push(world.spawn_child(parent, rng.local()).expect("a node"));
            }
            let hub = world.spawn_child(root, rng.local()).expect("a node");
            nodes.push(hub);
            for _ in 0..leaves {
                nodes.push(world.spawn_child(hub, rng.local()).expect("a node"));
            }
            return nodes;
        }
        let (trees, size, interleaved, top) = match self {
            Self::TreeAfterTree { trees, size } => (trees, size, false, None),
            Self::Interleaved { trees, size } => (trees, size, true, None),
            Self::Wide { children } => (children, 1, false, Some(world.spawn_node(rng.local()))),
            Self::UnderOneRoot { trees, size } => {
                (trees, size, false, Some(world.spawn_node(rng.local())))
            }
            Self::HubBesideChain { .. } => unreachable!("spawned above"),
        };
        let spawn_top = |world: &mut World, rng: &mut Rng| match top {
            None => world.spawn_node(rng.local()),
            Some(top) => world.spawn_child(top, rng.local()).expect("a node"),
        };
        let grow = |world: &mut World, tree: &mut Vec<Entity>, rng: &mut Rng| {
            let parent = tree[rng.below(tree.len())];
            let child = world
                .spawn_child(parent, rng.local())
                .expect("parent is a node");
            if rng.chance(0.2) {
                world
                    .node_mut(child)
                    .expect("a node")
                    .set_inherit(rng.inherit(0.5));
            }
            tree.push(child);
        };
        let mut members: Vec<Vec<Entity>> = Vec::with_capacity(trees);
        if interleaved {
            members.extend((0..trees).map(|_| vec![spawn_top(world, rng)]));
            for _ in 1..size {
                for tree in &mut members {
                    grow(world, tree, rng);
                }
            }
        } else {
            // Each tree whole before the next: its top, then the rest.
            for _ in 0..trees {
                let mut tree = vec![spawn_top(world, rng)];
                for _ in 1..size {
                    grow(world, &mut tree, rng);
                }
                members.push(tree);
            }
        }
        top.into_iter()
            .chain(members.into_iter().flatten())
            .collect()
    }
}

/// Something done to both worlds between passes.
#[derive(Clone, Copy, Debug)]
enum Edit {
    /// Move node `i` (modulo the node count).
    Move(usize, [f32; 3]),
    /// Replace node `i`'s local transform by a random one from `seed`.
    SetLocal(usize, u64),
    /// Toggle node `i`'s orientation inheritance.
    ToggleInherit(usize),
    /// Re-parent node `i` under node `j` (skipped if that would loop).
    Reparent(usize, usize),
    /// Despawn node `i` and its subtree.
    Despawn(usize),
    /// Insert a marker on node `i`: it moves to another archetype.
    Tag(usize),
    /// Overwrite node `i`'s world transform by hand.
    Scribble(usize),
    /// Trust (or stop trusting) the world transforms.
    Trust(bool),
    /// Write a NaN (`true`) or an infinity into node `i`'s local transform
    /// through a plain query.
    NotFinite(usize, bool),
}

fn apply(side: &mut Side, edit: Edit) {
    let live: Vec<Entity> = side
        .nodes
        .iter()
        .copied()
        .filter(|&e| side.world.contains(e))
        .collect();
    if live.is_empty() {
        return;
    }
    let pick = |i: usize| live[i % live.len()];
    let world = &mut side.world;
    match edit {
        Edit::Move(i, d) => {
            let mut node = world.node_mut(pick(i)).expect("a live node");
            node.translate(Vec3::from(d), hecs_scene::TransformSpace::Local)
                .expect("finite");
        }
        Edit::SetLocal(i, seed) => {
            let local = Rng::new(seed).local();
            world
                .node_mut(pick(i))
                .expect("a live node")
                .set_local(local)
                .expect("finite");
        }
        Edit::ToggleInherit(i) => {
            let mut node = world.node_mut(pick(i)).expect("a live node");
            let on = node.inherit().orientation;
            node.set_inherit_orientation(!on);
        }
        Edit::Reparent(i, j) => {
            let (child, parent) = (pick(i), pick(j));
            if !is_ancestor_or_self(world, child, parent) {
                world.set_parent(child, parent).expect("no loop");
            }
        }
        Edit::Despawn(i) => {
            world.despawn_recursive(pick(i)).expect("a live node");
        }
        Edit::Tag(i) => {
            world.insert_one(pick(i), Tag).expect("a live node");
        }
        Edit::Scribble(i) => {
            let mut w = world
                .get::<&mut WorldTransform>(pick(i))
                .expect("a live node");
            w.translation += Vec3::splat(0.25);
        }
        Edit::Trust(on) => side.cache.trust_world_transforms(on),
        Edit::NotFinite(i, nan) => {
            let mut local = world
                .get::<&mut hecs_scene::LocalTransform>(pick(i))
                .expect("a live node");
            if nan {
                local.translation.y = f32::NAN;
            } else {
                local.scale.z = f32::INFINITY;
            }
        }
    }
}

/// Runs `frames` (each a list of edits, then a pass) on a one-thread and a
/// `threads`-thread copy of the same world, comparing after every pass;
/// returns how many passes the parallel side split.
fn compare(layout: Layout, seed: u64, threads: usize, frames: &[Vec<Edit>]) -> usize {
    let mut one = Side::new(1, layout, seed);
    let mut many = Side::new(threads, layout, seed);
    assert_eq!(one.nodes, many.nodes, "same handles on both sides");
    let mut split = 0;
    for (f, edits) in std::iter::once(&Vec::new()).chain(frames).enumerate() {
        for &edit in edits {
            apply(&mut one, edit);
            apply(&mut many, edit);
        }
        let a = one.propagate();
        let b = many.propagate();
        assert_eq!(a, b, "frame {f}: statistics differ after {edits:?}");
        assert_eq!(one.cache.last_pass_tasks(), 1, "one thread never splits");
        if many.cache.last_pass_tasks() > 1 {
            split += 1;
        }
        let (wa, wb) = (one.worlds(), many.worlds());
        assert_eq!(wa.len(), wb.len(), "frame {f}: node counts differ");
        for ((ea, a), (eb, b)) in wa.iter().zip(&wb) {
            assert_eq!(ea, eb, "frame {f}: node sets differ");
            assert_eq!(a, b, "frame {f}: node {ea:?} differs after {edits:?}");
        }
    }
    split
}

const TREES: Layout = Layout::TreeAfterTree {
    trees: 24,
    size: 40,
};

#[test]
fn tree_after_tree_splits_and_matches_one_thread_frame_after_frame() {
    let frames: Vec<Vec<Edit>> = (0..6)
        .map(|f| {
            vec![
                Edit::Move(f * 37, [0.5, -0.25, 1.0]),
                Edit::SetLocal(f * 101 + 3, f as u64),
            ]
        })
        .collect();
    let split = compare(TREES, 7, 2, &frames);
    // The first pass builds the flat order and the second checks it, both
    // on one thread; every later one splits.
    assert_eq!(split, frames.len() - 1);
}

#[test]
fn nothing_changed_splits_and_recomputes_nothing() {
    let mut side = Side::new(2, TREES, 11);
    side.propagate();
    side.propagate();
    let stats = side.propagate();
    assert_eq!(side.cache.last_pass_tasks(), 8, "four tasks a thread");
    assert_eq!(stats.updated, 0);
    assert!(!stats.rebuilt);
}

#[test]
fn three_threads_match_one() {
    let frames = vec![vec![Edit::Move(5, [1.0, 2.0, 3.0])]; 3];
    assert_eq!(compare(TREES, 3, 3, &frames), 2);
}

#[test]
fn structural_edits_fall_back_and_match_one_thread() {
    let frames = vec![
        vec![Edit::ToggleInherit(41)],
        vec![Edit::Scribble(600)],
        vec![Edit::Trust(true), Edit::Move(9, [1.0, 0.0, 0.0])],
        vec![Edit::Scribble(9)],
        vec![Edit::Trust(false)],
        // Within tree 7 (nodes 280..320), under an earlier node: the storage
        // order stays parents-first.
        vec![Edit::Reparent(300, 285)],
        vec![],
        vec![],
        // These leave the storage order not quite parents-first (hecs
        // moves the last row into a despawned one; a tagged node moves to
        // a later archetype, after its children): the few nodes whose
        // parent now comes later are deferred to a second pass, and the
        // rest still splits.
        vec![Edit::Tag(500)],
        vec![Edit::Move(500, [0.0, 1.0, 0.0])],
        vec![Edit::Despawn(77)],
        vec![],
        vec![Edit::Move(3, [0.0, 0.0, 1.0])],
        vec![Edit::SetLocal(900, 1)],
    ];
    let split = compare(TREES, 5, 2, &frames);
    // Not split: the first pass and each pass that rebuilds the flat order
    // (frames 6, 9, 11), and the pass after each of those (1, 7, 10, 12).
    assert_eq!(split, frames.len() + 1 - 8);
}

#[test]
fn interleaved_trees_stay_on_one_thread_and_match() {
    let layout = Layout::Interleaved {
        trees: 12,
        size: 30,
    };
    let frames = vec![vec![Edit::Move(3, [0.0, 0.0, 1.0])]; 3];
    assert_eq!(compare(layout, 9, 2, &frames), 0);
}

#[test]
fn one_tree_stays_on_one_thread_and_matches() {
    let layout = Layout::TreeAfterTree {
        trees: 1,
        size: 300,
    };
    let frames = vec![vec![Edit::Move(100, [0.0, 0.0, 1.0])]; 2];
    assert_eq!(compare(layout, 13, 2, &frames), 0);
}

/// One root with many leaf children: the root is walked first, then its
/// children split into chunks.
#[test]
fn one_wide_tree_splits_below_its_root_and_matches_one_thread() {
    let layout = Layout::Wide { children: 800 };
    let frames = vec![
        vec![Edit::Move(0, [0.0, 0.0, 1.0])],
        vec![Edit::Move(400, [1.0, 0.0, 0.0])],
        vec![],
        vec![Edit::ToggleInherit(0), Edit::SetLocal(799, 4)],
        vec![Edit::Scribble(10), Edit::Trust(false)],
        vec![Edit::Move(0, [0.0, 1.0, 0.0])],
    ];
    // Every pass after the first two (which build and check the order).
    assert_eq!(compare(layout, 19, 2, &frames), frames.len() - 1);
    let mut side = Side::new(2, layout, 19);
    side.propagate();
    side.propagate();
    side.propagate();
    assert_eq!(side.cache.last_pass_tasks(), 8, "four tasks a thread");
}

/// Trees under one level root, spawned one after another: cut below the
/// root, they split as separate trees do, with edits that reach across
/// (the root moves, a subtree is re-parented, a node despawned).
#[test]
fn trees_under_one_root_split_and_match_one_thread() {
    let layout = Layout::UnderOneRoot {
        trees: 24,
        size: 40,
    };
    let frames = vec![
        vec![Edit::Move(0, [0.0, 0.0, 1.0])],
        vec![Edit::Move(300, [1.0, 0.0, 0.0])],
        vec![Edit::SetLocal(0, 2), Edit::Move(900, [0.0, 2.0, 0.0])],
        vec![Edit::Reparent(321, 281)],
        vec![],
        vec![],
        vec![Edit::Despawn(77), Edit::Move(0, [1.0, 1.0, 1.0])],
        vec![],
        vec![Edit::Move(5, [0.0, 0.0, 1.0])],
    ];
    let split = compare(layout, 23, 2, &frames);
    assert!(split >= frames.len() - 5, "{split}");
}

/// A pinned node moves in the frame where a task stops at a relink in
/// rows before it: the fallback must still see the pinned node as moved,
/// so that its children the stopped task did not reach follow it.
#[test]
fn a_task_that_stops_keeps_the_moves_of_pinned_nodes_in_its_rows() {
    let layout = Layout::HubBesideChain {
        chain: 10,
        leaves: 300,
    };
    let frames = vec![
        vec![],
        vec![Edit::Move(11, [0.0, 1.0, 0.0]), Edit::Reparent(5, 2)],
        vec![],
        vec![],
        vec![Edit::Move(11, [1.0, 0.0, 0.0])],
    ];
    // The second frame splits and stops (before the fix, 30 of the hub's
    // leaves kept their old world transforms there); the relink makes the
    // next two run on one thread; the last splits.
    assert!(compare(layout, 29, 2, &frames) >= 2);
}

#[test]
fn the_default_threshold_keeps_small_scenes_on_one_thread() {
    let mut side = Side::new(2, TREES, 17);
    side.cache = TransformCache::new();
    side.propagate();
    side.propagate();
    assert_eq!(side.cache.last_pass_tasks(), 1);
}

fn edit() -> impl Strategy<Value = Edit> {
    let i = 0usize..10_000;
    prop_oneof![
        4 => (i.clone(), prop::array::uniform3(-2.0f32..2.0)).prop_map(|(i, d)| Edit::Move(i, d)),
        2 => (i.clone(), any::<u64>()).prop_map(|(i, s)| Edit::SetLocal(i, s)),
        1 => i.clone().prop_map(Edit::ToggleInherit),
        1 => (i.clone(), i.clone()).prop_map(|(a, b)| Edit::Reparent(a, b)),
        1 => i.clone().prop_map(Edit::Despawn),
        1 => i.clone().prop_map(Edit::Tag),
        1 => i.clone().prop_map(Edit::Scribble),
        1 => any::<bool>().prop_map(Edit::Trust),
        1 => (i, any::<bool>()).prop_map(|(i, nan)| Edit::NotFinite(i, nan)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(36))]

    #[test]
    fn random_edits_give_the_same_bits_on_two_threads(
        seed in any::<u64>(),
        trees in 1usize..16,
        size in 1usize..40,
        shape in 0..3,
        frames in prop::collection::vec(prop::collection::vec(edit(), 0..4), 1..8),
    ) {
        let layout = match shape {
            0 => Layout::Interleaved { trees, size },
            1 => Layout::TreeAfterTree { trees, size },
            _ => Layout::UnderOneRoot { trees, size },
        };
        compare(layout, seed, 2, &frames);
    }
}
