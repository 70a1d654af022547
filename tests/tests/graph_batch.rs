//! Behaviour tests of spawning a hierarchy at once (`NodeBatch`), of the one
//! parent-loop detector (`Topology::cut_loops`) and of `validate`'s report
//! of loops made behind the API's back.
//!
//! A batch is checked once, in `NodeBatch::new` (every parent index in
//! range, no parent loop), and then spawned without any way to fail: each
//! node with exactly its components, children linked in batch order,
//! entities returned in batch order, parents stored before children.
//! Expected loops are found here by a plain walk up the parent links
//! (`reference_loops`), sharing no code with the library.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    BatchError, Children, FixedYawAxis, Inconsistency, Inherit, InitialTransform, LocalTransform,
    NO_PARENT, Name, NewNode, NodeBatch, Objects, Parent, SceneGraphExt, Topology, TransformCache,
    WorldTransform, propagate_transforms, validate,
};
use hecs_scene_tests::{
    Rng, TOLERANCE, assert_propagated_matches_reference, raw_children, raw_parent, snapshot,
    stored_local, stored_world,
};
use proptest::prelude::*;
use std::any::TypeId;
use std::collections::HashSet;

// ---------------------------------------------------------------------------
// Fixtures
// ---------------------------------------------------------------------------

/// A node with a random transform and initial state, and `parent`.
fn node(rng: &mut Rng, parent: Option<usize>) -> NewNode {
    let mut n = NewNode::new(rng.local());
    n.initial = rng.local();
    n.inherit = rng.inherit(0.3);
    n.parent = parent;
    n
}

/// Nodes with the given parents, otherwise plain (`NewNode::new`).
fn plain(parents: &[Option<usize>]) -> Vec<NewNode> {
    parents
        .iter()
        .map(|&parent| NewNode {
            parent,
            ..NewNode::new(LocalTransform::IDENTITY)
        })
        .collect()
}

/// A varied batch: children listed before and after their parents, a
/// grandchild before its parent and grandparent, several roots, some nodes
/// named, some with a fixed yaw axis.
///
/// ```text
/// 3 ─┬─ 0 ── 2
///    ├─ 1
///    └─ 5 ── 6
/// 4 ─── 7
/// 8
/// ```
fn varied_batch(rng: &mut Rng) -> Vec<NewNode> {
    let parents = [
        Some(3),
        Some(3),
        Some(0),
        None,
        None,
        Some(3),
        Some(5),
        Some(4),
        None,
    ];
    parents
        .iter()
        .enumerate()
        .map(|(i, &p)| {
            let mut n = node(rng, p);
            if i % 3 != 1 {
                n.name = Some(format!("node {i}"));
            }
            if i % 4 == 2 {
                n.fixed_yaw_axis = Some(Vec3::new(0.0, 0.6, 0.8));
            }
            n
        })
        .collect()
}

/// The loops of the parent array (entries out of range are roots), found by
/// walking up from each node: each listed from its smallest index along the
/// parent links, in the order of the smallest node whose walk ends in it.
fn reference_loops(parents: &[u32]) -> Vec<Vec<u32>> {
    let n = parents.len();
    let up = |i: usize| -> Option<usize> {
        let p = parents[i] as usize;
        (p < n).then_some(p)
    };
    let mut loops: Vec<Vec<u32>> = Vec::new();
    for i in 0..n {
        // After n steps up, a walk that has not ended is on a loop.
        let mut j = Some(i);
        for _ in 0..n {
            j = j.and_then(up);
        }
        let Some(on_loop) = j else { continue };
        let mut members = vec![on_loop];
        let mut k = up(on_loop).unwrap();
        while k != on_loop {
            members.push(k);
            k = up(k).unwrap();
        }
        let start = *members.iter().min().unwrap();
        if loops.iter().any(|l| l[0] as usize == start) {
            continue;
        }
        let mut listed = vec![start as u32];
        let mut k = up(start).unwrap();
        while k != start {
            listed.push(k as u32);
            k = up(k).unwrap();
        }
        loops.push(listed);
    }
    loops
}

/// The component types of `entity`.
fn component_types(world: &World, entity: Entity) -> HashSet<TypeId> {
    world.entity(entity).unwrap().component_types().collect()
}

/// Whether `order` lists `0..n` once each, every node after its parent.
fn is_parents_first(order: &[u32], parents: &[u32]) -> bool {
    let n = parents.len();
    let mut position = vec![usize::MAX; n];
    for (i, &k) in order.iter().enumerate() {
        if (k as usize) >= n || position[k as usize] != usize::MAX {
            return false;
        }
        position[k as usize] = i;
    }
    order.len() == n
        && (0..n).all(|k| {
            let p = parents[k] as usize;
            p >= n || position[p] < position[k]
        })
}

// ---------------------------------------------------------------------------
// Refused batches
// ---------------------------------------------------------------------------

#[test]
fn a_parent_index_past_the_batch_is_refused_naming_the_first_such_node() {
    assert_eq!(
        NodeBatch::new(plain(&[None, Some(2)])),
        Err(BatchError::ParentOutOfRange { node: 1, parent: 2 })
    );
    assert_eq!(
        NodeBatch::new(plain(&[None, Some(0), Some(usize::MAX), Some(7)])),
        Err(BatchError::ParentOutOfRange {
            node: 2,
            parent: usize::MAX
        })
    );
    // Checked before loops: the loop 0 ↔ 1 is not what is reported.
    assert_eq!(
        NodeBatch::new(plain(&[Some(1), Some(0), Some(3)])),
        Err(BatchError::ParentOutOfRange { node: 2, parent: 3 })
    );
    assert_eq!(
        BatchError::ParentOutOfRange { node: 1, parent: 2 }.to_string(),
        "node 1: parent 2 is not in the batch"
    );
}

#[test]
fn a_loop_is_refused_listed_from_its_smallest_index_along_the_parent_links() {
    // 4 → 2 → 5 → 4 (each the child of the next): listed from 2, then its
    // parent 5, then 5's parent 4.
    let parents = [None, Some(0), Some(5), None, Some(2), Some(4)];
    assert_eq!(
        NodeBatch::new(plain(&parents)),
        Err(BatchError::Cycle {
            nodes: vec![2, 5, 4]
        })
    );
    // The same loop with a tail hanging off it and a tree beside it.
    let parents = [Some(6), Some(0), Some(5), None, Some(2), Some(4), Some(4)];
    assert_eq!(
        NodeBatch::new(plain(&parents)),
        Err(BatchError::Cycle {
            nodes: vec![2, 5, 4]
        })
    );
    assert_eq!(
        BatchError::Cycle {
            nodes: vec![2, 5, 4]
        }
        .to_string(),
        "parent links loop through nodes [2, 5, 4]"
    );
}

#[test]
fn a_node_that_is_its_own_parent_is_a_loop_of_one() {
    assert_eq!(
        NodeBatch::new(plain(&[Some(0)])),
        Err(BatchError::Cycle { nodes: vec![0] })
    );
    assert_eq!(
        NodeBatch::new(plain(&[None, Some(0), Some(2), Some(1)])),
        Err(BatchError::Cycle { nodes: vec![2] })
    );
}

#[test]
fn of_several_loops_the_batch_reports_the_first_the_detector_finds() {
    // Loops {1, 3} and {2, 4}, found in the order of their smallest nodes.
    let parents = [None, Some(3), Some(4), Some(1), Some(2)];
    assert_eq!(
        NodeBatch::new(plain(&parents)),
        Err(BatchError::Cycle { nodes: vec![1, 3] })
    );
    // Node 0 hangs off {2, 4}, so that loop is found first.
    let parents = [Some(4), Some(3), Some(4), Some(1), Some(2)];
    let raw: Vec<u32> = parents.iter().map(|p| p.unwrap() as u32).collect();
    let first = Topology::from_parents(&raw).cut_loops()[0].clone();
    assert_eq!(first, reference_loops(&raw)[0]);
    assert_eq!(
        NodeBatch::new(plain(&parents)),
        Err(BatchError::Cycle {
            nodes: first.iter().map(|&i| i as usize).collect()
        })
    );
    assert_eq!(first, [2, 4]);
}

#[test]
fn a_refused_batch_spawns_nothing() {
    let mut world = World::new();
    let mut rng = Rng::new(7);
    NodeBatch::new(varied_batch(&mut rng))
        .unwrap()
        .spawn(&mut world);
    let before = snapshot(&world);
    let count = world.len();
    for parents in [
        &[Some(1), Some(0)][..],
        &[Some(0)],
        &[None, Some(9)],
        &[None, Some(0), Some(3), Some(2)],
    ] {
        let result = NodeBatch::new(plain(parents)).map(|batch| batch.spawn(&mut world));
        assert!(result.is_err(), "{parents:?}");
        assert_eq!(world.len(), count, "{parents:?}");
        assert_eq!(snapshot(&world), before, "{parents:?}");
    }
}

#[test]
fn an_empty_batch_spawns_nothing_and_is_not_an_error() {
    let mut world = World::new();
    let batch = NodeBatch::new(Vec::new()).unwrap();
    assert!(batch.nodes().is_empty());
    assert!(batch.spawn(&mut world).is_empty());
    assert_eq!(world.len(), 0);
}

// ---------------------------------------------------------------------------
// Spawning
// ---------------------------------------------------------------------------

#[test]
fn spawn_gives_each_node_exactly_its_components() {
    let mut rng = Rng::new(11);
    let nodes = varied_batch(&mut rng);
    let batch = NodeBatch::new(nodes.clone()).unwrap();
    assert_eq!(batch.nodes(), &nodes[..]);
    let mut world = World::new();
    let entities = batch.spawn(&mut world);
    assert_eq!(entities.len(), nodes.len());
    assert_eq!(world.len() as usize, nodes.len());

    for (i, (n, &e)) in nodes.iter().zip(&entities).enumerate() {
        let mut expected: HashSet<TypeId> = [
            TypeId::of::<LocalTransform>(),
            TypeId::of::<WorldTransform>(),
            TypeId::of::<Inherit>(),
            TypeId::of::<InitialTransform>(),
            TypeId::of::<Children>(),
            TypeId::of::<Objects>(),
        ]
        .into_iter()
        .collect();
        if n.parent.is_some() {
            expected.insert(TypeId::of::<Parent>());
        }
        if n.fixed_yaw_axis.is_some() {
            expected.insert(TypeId::of::<FixedYawAxis>());
        }
        if n.name.is_some() {
            expected.insert(TypeId::of::<Name>());
        }
        assert_eq!(component_types(&world, e), expected, "node {i}");

        assert_eq!(stored_local(&world, e), n.local, "node {i} local");
        // Before any propagation the world transform is the local one.
        assert_eq!(
            stored_world(&world, e),
            WorldTransform::from(n.local),
            "node {i} world"
        );
        assert_eq!(*world.get::<&Inherit>(e).unwrap(), n.inherit, "node {i}");
        assert_eq!(
            world.get::<&InitialTransform>(e).unwrap().0,
            n.initial,
            "node {i} initial"
        );
        assert_eq!(
            world.get::<&FixedYawAxis>(e).ok().map(|a| a.0),
            n.fixed_yaw_axis,
            "node {i} yaw axis"
        );
        assert_eq!(
            world.get::<&Name>(e).ok().map(|m| m.0.clone()),
            n.name,
            "node {i} name"
        );
        assert_eq!(
            raw_parent(&world, e),
            n.parent.map(|p| entities[p]),
            "node {i} parent"
        );
    }
}

#[test]
fn the_initial_state_is_the_one_given_not_the_local_transform() {
    let mut n = NewNode::new(LocalTransform::from_translation(Vec3::X));
    assert_eq!(n.initial, n.local);
    assert_eq!(n.inherit, Inherit::ALL);
    assert_eq!(
        (n.parent, n.fixed_yaw_axis, n.name.clone()),
        (None, None, None)
    );
    n.initial = LocalTransform::from_rotation(Quat::from_rotation_y(1.0));
    let mut world = World::new();
    let e = NodeBatch::new(vec![n.clone()]).unwrap().spawn(&mut world)[0];
    assert_eq!(world.get::<&InitialTransform>(e).unwrap().0, n.initial);
    assert_eq!(stored_local(&world, e), n.local);
}

#[test]
fn children_of_one_parent_are_linked_in_batch_order_even_when_listed_before_it() {
    let mut rng = Rng::new(3);
    let nodes = varied_batch(&mut rng);
    let mut world = World::new();
    let e = NodeBatch::new(nodes).unwrap().spawn(&mut world);
    assert_eq!(raw_children(&world, e[3]), vec![e[0], e[1], e[5]]);
    assert_eq!(raw_children(&world, e[0]), vec![e[2]]);
    assert_eq!(raw_children(&world, e[5]), vec![e[6]]);
    assert_eq!(raw_children(&world, e[4]), vec![e[7]]);
    for leaf in [1, 2, 6, 7, 8] {
        assert_eq!(raw_children(&world, e[leaf]), Vec::<Entity>::new());
    }
    // Reversed listing: the children come out reversed too.
    let parents = [Some(3), Some(3), Some(3), None];
    let mut world = World::new();
    let e = NodeBatch::new(plain(&parents)).unwrap().spawn(&mut world);
    assert_eq!(raw_children(&world, e[3]), vec![e[0], e[1], e[2]]);
    let parents = [None, Some(0), Some(0), Some(0)];
    let e = NodeBatch::new(plain(&parents)).unwrap().spawn(&mut world);
    assert_eq!(raw_children(&world, e[0]), vec![e[1], e[2], e[3]]);
}

#[test]
fn spawn_returns_the_entities_in_batch_order() {
    let mut rng = Rng::new(5);
    let mut nodes = varied_batch(&mut rng);
    for (i, n) in nodes.iter_mut().enumerate() {
        n.name = Some(format!("n{i}"));
    }
    let mut world = World::new();
    let e = NodeBatch::new(nodes.clone()).unwrap().spawn(&mut world);
    for (i, (&entity, n)) in e.iter().zip(&nodes).enumerate() {
        assert_eq!(
            world.get::<&Name>(entity).unwrap().as_str(),
            format!("n{i}")
        );
        assert_eq!(stored_local(&world, entity), n.local);
    }
    let distinct: HashSet<Entity> = e.iter().copied().collect();
    assert_eq!(distinct.len(), e.len());
}

#[test]
fn a_batch_spawns_beside_nodes_already_in_the_world() {
    let mut world = World::new();
    let old = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
    let old_child = world.spawn_child(old, LocalTransform::IDENTITY).unwrap();
    let mut rng = Rng::new(9);
    let e = NodeBatch::new(varied_batch(&mut rng))
        .unwrap()
        .spawn(&mut world);
    assert_eq!(raw_children(&world, old), vec![old_child]);
    assert!(e.iter().all(|&n| raw_parent(&world, n) != Some(old)));
    assert!(validate(&world).is_empty(), "{:?}", validate(&world));
    propagate_transforms(&mut world, &mut TransformCache::new());
    assert_propagated_matches_reference(&world, TOLERANCE);
}

#[test]
fn validate_finds_nothing_after_a_spawn() {
    for seed in 1..=6 {
        let mut rng = Rng::new(seed);
        let mut world = World::new();
        NodeBatch::new(varied_batch(&mut rng))
            .unwrap()
            .spawn(&mut world);
        assert!(
            validate(&world).is_empty(),
            "seed {seed}: {:?}",
            validate(&world)
        );
        // A random forest, parents listed anywhere.
        let n = 40;
        let parents: Vec<Option<usize>> = (0..n)
            .map(|i| (i > 0 && rng.chance(0.8)).then(|| rng.below(i)))
            .collect();
        let perm = permutation(&mut rng, n);
        let mut world = World::new();
        NodeBatch::new(permuted(&mut rng, &parents, &perm))
            .unwrap()
            .spawn(&mut world);
        assert!(
            validate(&world).is_empty(),
            "seed {seed}: {:?}",
            validate(&world)
        );
    }
}

/// A random permutation of `0..n`.
fn permutation(rng: &mut Rng, n: usize) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        p.swap(i, rng.below(i + 1));
    }
    p
}

/// The forest `parents` (parent before child) with node `i` moved to
/// position `perm[i]`, so that children may come before their parents.
fn permuted(rng: &mut Rng, parents: &[Option<usize>], perm: &[usize]) -> Vec<NewNode> {
    let mut out: Vec<Option<NewNode>> = vec![None; parents.len()];
    for (i, &p) in parents.iter().enumerate() {
        out[perm[i]] = Some(node(rng, p.map(|p| perm[p])));
    }
    out.into_iter().map(Option::unwrap).collect()
}

#[test]
fn spawned_batches_are_stored_parents_first_and_propagate_like_the_reference() {
    for seed in 1..=6 {
        let mut rng = Rng::new(seed);
        let n = 50;
        let parents: Vec<Option<usize>> = (0..n)
            .map(|i| (i > 0 && rng.chance(0.85)).then(|| rng.below(i)))
            .collect();
        let perm = permutation(&mut rng, n);
        let nodes = permuted(&mut rng, &parents, &perm);
        let mut world = World::new();
        let entities = NodeBatch::new(nodes).unwrap().spawn(&mut world);

        let mut cache = TransformCache::new();
        let first = propagate_transforms(&mut world, &mut cache);
        assert!(first.rebuilt, "seed {seed}");
        assert_eq!((first.nodes, first.updated), (n, n), "seed {seed}");
        assert_eq!((first.orphans, first.cycles_broken), (0, 0), "seed {seed}");
        // Storage is parents-first: the flat order is the storage order.
        let order = cache.topology().order();
        assert!(
            order.iter().enumerate().all(|(i, &k)| i == k as usize),
            "seed {seed}: {order:?}"
        );
        assert_propagated_matches_reference(&world, TOLERANCE);

        // Nothing changed: no rebuild, nothing recomputed.
        let second = propagate_transforms(&mut world, &mut cache);
        assert!(!second.rebuilt, "seed {seed}");
        assert_eq!((second.nodes, second.updated), (n, 0), "seed {seed}");

        // A moved root is picked up without a rebuild.
        let root = *entities
            .iter()
            .find(|&&e| raw_parent(&world, e).is_none())
            .unwrap();
        world.get::<&mut LocalTransform>(root).unwrap().translation += Vec3::X;
        let third = propagate_transforms(&mut world, &mut cache);
        assert!(!third.rebuilt, "seed {seed}");
        assert!(third.updated >= 1, "seed {seed}");
        assert_propagated_matches_reference(&world, TOLERANCE);
    }
}

#[test]
fn varied_batches_propagate_like_the_reference_without_a_second_rebuild() {
    // Names and yaw axes on some nodes only: several archetypes.
    for seed in 1..=6 {
        let mut rng = Rng::new(seed);
        let mut world = World::new();
        NodeBatch::new(varied_batch(&mut rng))
            .unwrap()
            .spawn(&mut world);
        let mut cache = TransformCache::new();
        let first = propagate_transforms(&mut world, &mut cache);
        assert!(first.rebuilt);
        assert_eq!((first.nodes, first.updated), (9, 9));
        assert_propagated_matches_reference(&world, TOLERANCE);
        let second = propagate_transforms(&mut world, &mut cache);
        assert!(!second.rebuilt);
        assert_eq!(second.updated, 0);
        assert!(is_parents_first(
            cache.topology().order(),
            cache.topology().parents()
        ));
    }
}

// ---------------------------------------------------------------------------
// Topology::cut_loops
// ---------------------------------------------------------------------------

const R: u32 = NO_PARENT;

/// Asserts what `Topology::from_parents(parents)` says about its loops.
#[track_caller]
fn assert_loops(parents: &[u32], expected: &[&[u32]]) {
    let topology = Topology::from_parents(parents);
    let loops = topology.cut_loops();
    let expected: Vec<Vec<u32>> = expected.iter().map(|l| l.to_vec()).collect();
    assert_eq!(loops, expected, "{parents:?}");
    assert_eq!(reference_loops(parents), expected, "reference {parents:?}");
    assert_eq!(topology.cycles_broken(), expected.len(), "{parents:?}");
    let cuts: Vec<u32> = topology.cuts().collect();
    let firsts: Vec<u32> = expected.iter().map(|l| l[0]).collect();
    assert_eq!(cuts, firsts, "{parents:?}");
    // Each cut node became a root; every other node kept its parent.
    for (i, (&p, &q)) in parents.iter().zip(topology.parents()).enumerate() {
        if cuts.contains(&(i as u32)) {
            assert_eq!(q, NO_PARENT, "{parents:?} node {i}");
        } else if (p as usize) < parents.len() {
            assert_eq!(q, p, "{parents:?} node {i}");
        } else {
            assert_eq!(q, NO_PARENT, "{parents:?} node {i}");
        }
    }
    assert!(
        is_parents_first(topology.order(), topology.parents()),
        "{parents:?}: {:?}",
        topology.order()
    );
}

#[test]
fn a_forest_has_no_loops() {
    assert_loops(&[], &[]);
    assert_loops(&[R], &[]);
    assert_loops(&[R, 0, 0, 1, 3, R, 5], &[]);
    // A child listed before its parent, and a parent index out of range.
    assert_loops(&[2, R, 1, 99], &[]);
}

#[test]
fn each_loop_is_listed_once_from_its_smallest_index_along_the_parent_links() {
    // 1 → 3 → 2 → 1, node 4 hanging off 2 (the documented example).
    assert_loops(&[R, 3, 1, 2, 2], &[&[1, 3, 2]]);
    // The same loop entered at any node is listed the same way.
    assert_loops(&[2, 0, 1], &[&[0, 2, 1]]);
    assert_loops(&[1, 2, 0], &[&[0, 1, 2]]);
    // Two loops side by side: {0, 1} and {2, 3, 4}.
    assert_loops(&[1, 0, 4, 2, 3], &[&[0, 1], &[2, 4, 3]]);
}

#[test]
fn self_loops_are_loops_of_one() {
    assert_loops(&[0], &[&[0]]);
    assert_loops(&[R, 1, R, 3, 3], &[&[1], &[3]]);
}

#[test]
fn tails_hanging_off_loops_are_not_part_of_them() {
    // Loop {5, 6}; a chain 0 → 1 → 2 → 5 and a branch 3 → 6 hang off it,
    // 4 hangs off 3.
    assert_loops(&[1, 2, 5, 6, 3, 6, 5], &[&[5, 6]]);
    // A tail node with a smaller index than its loop puts that loop first.
    // Loops {2, 3} and {4, 5, 6}; node 0 hangs off 6, node 1 off 2.
    assert_loops(&[6, 2, 3, 2, 6, 4, 5], &[&[4, 6, 5], &[2, 3]]);
}

#[test]
fn several_loops_with_tails_and_self_loops_together() {
    // Loops: {1} (self), {3, 8}, {5, 9, 7}; tails: 0 → 8, 2 → 1, 4 → 0,
    // 6 → 4; roots: 10, and 11 under 10.
    let parents = [8, 1, 1, 8, 0, 9, 4, 5, 3, 7, R, 10];
    assert_loops(&parents, &[&[3, 8], &[1], &[5, 9, 7]]);
}

/// Parent arrays of up to 24 nodes, with loops, tails, self-loops and
/// roots (`NO_PARENT` or out of range).
fn parent_arrays() -> impl Strategy<Value = Vec<u32>> {
    proptest::collection::vec(
        prop_oneof![
            4 => 0u32..24,
            1 => Just(NO_PARENT),
            1 => 24u32..40,
        ],
        0..24,
    )
    .prop_map(|v| {
        let n = v.len() as u32;
        v.into_iter()
            .map(|p| if p < 24 && p >= n { p % n.max(1) } else { p })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 512,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn cut_loops_lists_every_loop_once_as_a_plain_walk_finds_them(parents in parent_arrays()) {
        let topology = Topology::from_parents(&parents);
        let loops = topology.cut_loops();
        prop_assert_eq!(&loops, &reference_loops(&parents));
        prop_assert_eq!(topology.cycles_broken(), loops.len());
        let cuts: Vec<u32> = topology.cuts().collect();
        let firsts: Vec<u32> = loops.iter().map(|l| l[0]).collect();
        prop_assert_eq!(cuts, firsts);
        prop_assert!(is_parents_first(topology.order(), topology.parents()));
    }
}

// ---------------------------------------------------------------------------
// validate: loops made behind the API's back
// ---------------------------------------------------------------------------

/// Spawns a chain `a ← b ← …` of `len` nodes (each the child of the one
/// before), a spare child `t` under the last and, with `tail`, a node under
/// the middle one; then moves `t`'s `Parent` onto `a`: the chain becomes a
/// loop of `len` nodes. Returns the loop's nodes (`a` first), `t` and the
/// tail.
fn hand_made_loop(
    world: &mut World,
    len: usize,
    tail: bool,
) -> (Vec<Entity>, Entity, Option<Entity>) {
    let mut nodes = vec![world.spawn_node(LocalTransform::from_translation(Vec3::X))];
    for _ in 1..len {
        let last = *nodes.last().unwrap();
        nodes.push(
            world
                .spawn_child(last, LocalTransform::from_translation(Vec3::Y))
                .unwrap(),
        );
    }
    let t = world
        .spawn_child(*nodes.last().unwrap(), LocalTransform::IDENTITY)
        .unwrap();
    let tail = tail.then(|| {
        world
            .spawn_child(nodes[len / 2], LocalTransform::IDENTITY)
            .unwrap()
    });
    let moved = world.remove_one::<Parent>(t).unwrap();
    world.insert_one(nodes[0], moved).unwrap();
    (nodes, t, tail)
}

/// The `Inconsistency::Cycle` entries of `validate(world)`.
fn cycles(world: &World) -> Vec<Vec<Entity>> {
    validate(world)
        .into_iter()
        .filter_map(|i| match i {
            Inconsistency::Cycle { nodes } => Some(nodes),
            _ => None,
        })
        .collect()
}

#[test]
fn validate_reports_each_hand_made_loop_once() {
    let mut world = World::new();
    // A healthy batch beside the loops.
    let mut rng = Rng::new(2);
    NodeBatch::new(varied_batch(&mut rng))
        .unwrap()
        .spawn(&mut world);
    assert!(cycles(&world).is_empty());

    let (self_loop, _, _) = hand_made_loop(&mut world, 1, false);
    let (pair, _, _) = hand_made_loop(&mut world, 2, false);
    // With a tail hanging off the loop.
    let (triple, t3, tail) = hand_made_loop(&mut world, 3, true);
    let tail = tail.unwrap();
    assert_eq!(raw_parent(&world, tail), Some(triple[1]));
    assert_eq!(raw_parent(&world, self_loop[0]), Some(self_loop[0]));
    assert_eq!(raw_parent(&world, t3), None);

    let found = cycles(&world);
    assert_eq!(found.len(), 3, "{found:?}");
    // The node stored first among the nodes with a `Parent`.
    let stored: Vec<Entity> = world
        .query::<(Entity, ())>()
        .with::<(&LocalTransform, &WorldTransform, &Parent)>()
        .iter()
        .map(|(e, ())| e)
        .collect();
    let rank = |e: &Entity| stored.iter().position(|s| s == e).unwrap();
    let mut sets: Vec<HashSet<Entity>> = Vec::new();
    for l in &found {
        // Each node's parent is the next one, round the loop.
        for (i, &n) in l.iter().enumerate() {
            assert_eq!(raw_parent(&world, n), Some(l[(i + 1) % l.len()]), "{l:?}");
        }
        let first = l.iter().min_by_key(|&&e| rank(&e)).unwrap();
        assert_eq!(&l[0], first, "{l:?} starts from its node stored first");
        sets.push(l.iter().copied().collect());
    }
    for expected in [&self_loop, &pair, &triple] {
        let expected: HashSet<Entity> = expected.iter().copied().collect();
        assert_eq!(
            sets.iter().filter(|s| **s == expected).count(),
            1,
            "{expected:?} in {found:?}"
        );
    }
    assert!(found.iter().all(|l| !l.contains(&tail)));
}

#[test]
fn validate_reports_a_loop_made_across_a_spawned_batch() {
    let mut world = World::new();
    let mut rng = Rng::new(4);
    let e = NodeBatch::new(varied_batch(&mut rng))
        .unwrap()
        .spawn(&mut world);
    // 3 ─ 5 ─ 6: move 6's `Parent(5)` onto 3, which makes 3 ↔ 5 a loop
    // (3's parent is 5, 5's is 3) and leaves 6 a root.
    let moved = world.remove_one::<Parent>(e[6]).unwrap();
    world.insert_one(e[3], moved).unwrap();
    let found = validate(&world);
    let loops = cycles(&world);
    assert_eq!(loops.len(), 1, "{found:?}");
    let set: HashSet<Entity> = loops[0].iter().copied().collect();
    assert_eq!(set, [e[3], e[5]].into_iter().collect(), "{found:?}");
    // The moved link is also reported from both sides.
    assert!(found.contains(&Inconsistency::StrayChild {
        parent: e[5],
        child: e[6]
    }));
    assert!(found.contains(&Inconsistency::MissingChild {
        parent: e[5],
        node: e[3]
    }));
    // Propagation survives it and says it cut one loop.
    let stats = propagate_transforms(&mut world, &mut TransformCache::new());
    assert_eq!(stats.cycles_broken, 1);
}
