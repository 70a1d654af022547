//! Model test (slotmap's `qc_slotmap_equiv_hashmap` idea): random
//! hierarchies under random sequences of edits, checked step by step
//! against a plain model of the hierarchy and the naive recursive reference
//! of docs/SEMANTICS.md §2.
//!
//! The model mirrors the raw `Parent` / `Children` components (including
//! what a despawn behind the API's back leaves dangling) and predicts every
//! hierarchy edit: its result, refused cycles that must change nothing, and
//! the children order. Transforms are not predicted by a second
//! implementation but checked against the formulas of each operation and,
//! after every step, against the recursive reference: through the node
//! handles (no propagation) and, on the steps that propagate, in the
//! `WorldTransform` components written by `propagate_transforms` with one
//! persistent `TransformCache`, with exact `updated` counts. The same
//! sequences run with the cache in tracked mode (plain writes marked, as
//! its contract asks), which must give the same counts and transforms.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    HierarchyError, Inherit, LocalTransform, SceneGraphExt, TransformCache, TransformSpace,
    WorldTransform, propagate_transforms, validate,
};
use hecs_scene_tests::{
    TOLERANCE, is_live_node, quat_near, raw_children, raw_parent, reference_parent,
    reference_world_transform, reference_world_transforms, snapshot, stored_local, stored_world,
    vec3_near,
};
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::{HashMap, HashSet};

/// An unrelated component, for edits that move a node between archetypes.
struct Tag;

#[derive(Clone, Debug)]
enum Op {
    SetParent {
        child: Index,
        parent: Index,
        keep_world: bool,
    },
    Detach {
        node: Index,
        keep_world: bool,
    },
    DespawnNode(Index),
    DespawnRecursive(Index),
    /// `world.despawn`, leaving `Parent` / `Children` entries dangling.
    DespawnBehindBack(Index),
    Translate {
        node: Index,
        d: Vec3,
        space: TransformSpace,
    },
    Rotate {
        node: Index,
        r: Quat,
        space: TransformSpace,
    },
    /// A plain write of the `LocalTransform` component.
    WriteLocal {
        node: Index,
        local: LocalTransform,
        via_query: bool,
    },
    SetInherit {
        node: Index,
        inherit: Inherit,
    },
    Spawn {
        parent: Option<Index>,
        local: LocalTransform,
    },
    /// Adds or removes [`Tag`] (only in the structural variant).
    ToggleTag(Index),
    /// Sets or clears the fixed yaw axis, which adds or removes a
    /// component, then looks at a point (only in the structural variant).
    FixedYawLookAt {
        node: Index,
        axis: Option<Vec3>,
        target: Vec3,
    },
}

#[derive(Clone, Debug)]
struct Step {
    op: Op,
    propagate: bool,
}

fn vec3(range: std::ops::Range<f32>) -> impl Strategy<Value = Vec3> {
    (range.clone(), range.clone(), range).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn unit_quat() -> impl Strategy<Value = Quat> {
    (vec3(-1.0..1.0), -3.1f32..3.1).prop_map(|(axis, angle)| {
        Quat::from_axis_angle(axis.try_normalize().unwrap_or(Vec3::X), angle)
    })
}

fn local() -> impl Strategy<Value = LocalTransform> {
    (vec3(-5.0..5.0), unit_quat(), vec3(0.5..1.5))
        .prop_map(|(t, r, s)| LocalTransform::new(t, r, s))
}

fn inherit() -> impl Strategy<Value = Inherit> {
    (prop::bool::weighted(0.8), prop::bool::weighted(0.8))
        .prop_map(|(orientation, scale)| Inherit { orientation, scale })
}

fn space() -> impl Strategy<Value = TransformSpace> {
    prop_oneof![
        Just(TransformSpace::Local),
        Just(TransformSpace::Parent),
        Just(TransformSpace::World),
    ]
}

fn op(structural: bool) -> BoxedStrategy<Op> {
    let plain = prop_oneof![
        4 => (any::<Index>(), any::<Index>(), any::<bool>()).prop_map(|(child, parent, keep_world)| {
            Op::SetParent { child, parent, keep_world }
        }),
        2 => (any::<Index>(), any::<bool>())
            .prop_map(|(node, keep_world)| Op::Detach { node, keep_world }),
        1 => any::<Index>().prop_map(Op::DespawnNode),
        1 => any::<Index>().prop_map(Op::DespawnRecursive),
        1 => any::<Index>().prop_map(Op::DespawnBehindBack),
        3 => (any::<Index>(), vec3(-4.0..4.0), space())
            .prop_map(|(node, d, space)| Op::Translate { node, d, space }),
        3 => (any::<Index>(), unit_quat(), 0.5f32..2.0, space()).prop_map(
            |(node, r, len, space)| Op::Rotate { node, r: r * len, space }
        ),
        2 => (any::<Index>(), local(), any::<bool>())
            .prop_map(|(node, local, via_query)| Op::WriteLocal { node, local, via_query }),
        1 => (any::<Index>(), inherit()).prop_map(|(node, inherit)| Op::SetInherit { node, inherit }),
        2 => (prop::option::weighted(0.8, any::<Index>()), local())
            .prop_map(|(parent, local)| Op::Spawn { parent, local }),
    ];
    if structural {
        prop_oneof![
            10 => plain,
            2 => any::<Index>().prop_map(Op::ToggleTag),
            1 => (any::<Index>(), prop::option::of(unit_quat().prop_map(|q| q * Vec3::Y)), vec3(-9.0..9.0))
                .prop_map(|(node, axis, target)| Op::FixedYawLookAt { node, axis, target }),
        ]
        .boxed()
    } else {
        plain.boxed()
    }
}

fn steps(structural: bool) -> impl Strategy<Value = Vec<Step>> {
    prop::collection::vec(
        (op(structural), prop::bool::weighted(0.5))
            .prop_map(|(op, propagate)| Step { op, propagate }),
        1..40,
    )
}

/// Node `i`: a local transform, inherit flags and maybe a parent among the
/// nodes before it.
fn initial() -> impl Strategy<Value = Vec<(Option<Index>, LocalTransform, Inherit)>> {
    prop::collection::vec(
        (
            prop::option::weighted(0.75, any::<Index>()),
            local(),
            inherit(),
        ),
        1..=40,
    )
}

/// The raw hierarchy components of one live node, as the API should have
/// left them.
#[derive(Clone, Debug, Default)]
struct ModelNode {
    parent: Option<Entity>,
    children: Vec<Entity>,
}

/// What a propagation pass saw of one node.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Seen {
    local: LocalTransform,
    inherit: Inherit,
    parent: Option<Entity>,
}

struct Model {
    nodes: HashMap<Entity, ModelNode>,
    /// Live nodes in creation order, to pick operands from.
    order: Vec<Entity>,
    /// No edit behind the API's back happened yet.
    api_only: bool,
    /// What the last propagation saw, per node.
    last: Option<HashMap<Entity, Seen>>,
}

impl Model {
    fn pick(&self, index: &Index) -> Option<Entity> {
        (!self.order.is_empty()).then(|| self.order[index.index(self.order.len())])
    }

    fn add(&mut self, e: Entity, parent: Option<Entity>) {
        self.nodes.insert(
            e,
            ModelNode {
                parent,
                children: Vec::new(),
            },
        );
        if let Some(p) = parent {
            self.nodes.get_mut(&p).unwrap().children.push(e);
        }
        self.order.push(e);
    }

    fn remove(&mut self, e: Entity) {
        self.nodes.remove(&e);
        self.order.retain(|&o| o != e);
    }

    /// Whether `parent` is `child` or below it, following the model's
    /// parent links through live nodes (what the API must refuse).
    fn would_cycle(&self, child: Entity, parent: Entity) -> bool {
        let mut current = Some(parent);
        while let Some(e) = current {
            if e == child {
                return true;
            }
            current = self.nodes.get(&e).and_then(|n| n.parent);
        }
        false
    }

    /// Removes `child` from its parent's list (if that parent is alive) and
    /// clears its parent.
    fn unparent(&mut self, child: Entity) {
        if let Some(old) = self.nodes.get_mut(&child).unwrap().parent.take()
            && let Some(o) = self.nodes.get_mut(&old)
        {
            o.children.retain(|&c| c != child);
        }
    }

    fn attach(&mut self, child: Entity, parent: Entity) {
        let old = self.nodes[&child].parent;
        if old == Some(parent) {
            let listed = self.nodes[&parent].children.contains(&child);
            if !listed {
                self.nodes.get_mut(&parent).unwrap().children.push(child);
            }
            return;
        }
        self.unparent(child);
        self.nodes.get_mut(&child).unwrap().parent = Some(parent);
        self.nodes.get_mut(&parent).unwrap().children.push(child);
    }

    fn despawn_node(&mut self, n: Entity) {
        for c in self.nodes[&n].children.clone() {
            if let Some(cn) = self.nodes.get_mut(&c)
                && cn.parent == Some(n)
            {
                cn.parent = None;
            }
        }
        self.unparent(n);
        self.remove(n);
    }

    /// The nodes `despawn_recursive(n)` must remove: links both sides agree on.
    fn subtree(&self, n: Entity) -> Vec<Entity> {
        let mut doomed = vec![n];
        let mut seen = HashSet::from([n]);
        let mut next = 0;
        while let Some(&e) = doomed.get(next) {
            next += 1;
            for &c in &self.nodes[&e].children {
                let ours = self.nodes.get(&c).is_some_and(|cn| cn.parent == Some(e));
                if ours && seen.insert(c) {
                    doomed.push(c);
                }
            }
        }
        doomed
    }
}

/// The largest derived position along `e`'s chain of live ancestors: the
/// size of the values the derived position of `e` is computed from, which
/// sets the tolerance of its comparisons.
fn magnitude(refs: &HashMap<Entity, WorldTransform>, world: &World, e: Entity) -> f32 {
    let mut m = 1.0f32;
    let mut current = Some(e);
    while let Some(c) = current {
        m = m.max(refs[&c].translation.length());
        current = reference_parent(world, c);
    }
    m
}

fn references(world: &World) -> HashMap<Entity, WorldTransform> {
    reference_world_transforms(world).into_iter().collect()
}

#[track_caller]
fn assert_close(actual: &WorldTransform, expected: &WorldTransform, magnitude: f32, what: &str) {
    let ok = (actual.translation - expected.translation)
        .abs()
        .max_element()
        <= TOLERANCE * magnitude
        && quat_near(actual.rotation, expected.rotation, TOLERANCE)
        && vec3_near(actual.scale, expected.scale, TOLERANCE);
    assert!(
        ok,
        "{what}: got {actual:?}, expected {expected:?} (magnitude {magnitude})"
    );
}

/// Checks the world against the model after a step.
fn check(world: &mut World, model: &mut Model, cache: &mut TransformCache, propagate: bool) {
    // Hierarchy components are what the model predicts.
    // Besides the nodes, the world holds the cache's sentinel (an entity
    // with private components only) once a trusting pass has put it in.
    let is_sentinel =
        |e: &hecs::EntityRef| Some(e.entity()) == cache.sentinel() && !e.has::<LocalTransform>();
    let entities = world.iter().filter(|e| !is_sentinel(e)).count();
    assert_eq!(entities, model.nodes.len(), "entity count");
    for (&e, n) in &model.nodes {
        assert!(is_live_node(world, e), "{e:?} should be a live node");
        assert_eq!(raw_parent(world, e), n.parent, "Parent of {e:?}");
        assert_eq!(raw_children(world, e), n.children, "Children of {e:?}");
    }
    if model.api_only {
        assert_eq!(validate(world), vec![], "validate after API edits only");
    }

    // Derived values through the handles are current without propagation.
    let refs = references(world);
    assert_eq!(refs.len(), model.nodes.len(), "every node has a reference");
    for (&e, expected) in &refs {
        let m = magnitude(&refs, world, e);
        let actual = world.node(e).unwrap().world_transform();
        assert_close(&actual, expected, m, &format!("handle of {e:?}"));
    }

    if !propagate {
        return;
    }
    let seen: HashMap<Entity, Seen> = model
        .nodes
        .iter()
        .map(|(&e, n)| {
            let node = world.node(e).unwrap();
            (
                e,
                Seen {
                    local: node.local(),
                    inherit: node.inherit(),
                    parent: n.parent,
                },
            )
        })
        .collect();
    let stats = propagate_transforms(world, cache);
    // A pass that rebuilt or relinked the order drops the entities
    // despawned behind the API's back from their parents' `Children`.
    if stats.rebuilt {
        let live: HashSet<Entity> = model.nodes.keys().copied().collect();
        for n in model.nodes.values_mut() {
            n.children.retain(|c| live.contains(c));
        }
    }
    assert_eq!(stats.nodes, model.nodes.len(), "stats.nodes");
    assert_eq!(stats.unmarked, 0, "every write was marked");
    let orphans = model
        .nodes
        .values()
        .filter(|n| n.parent.is_some_and(|p| !model.nodes.contains_key(&p)))
        .count();
    assert_eq!(stats.orphans, orphans, "stats.orphans");
    assert_eq!(stats.cycles_broken, 0, "stats.cycles_broken");
    let structure_changed = match &model.last {
        None => true,
        Some(last) => {
            last.len() != seen.len()
                || seen
                    .iter()
                    .any(|(e, s)| last.get(e).is_none_or(|l| l.parent != s.parent))
        }
    };
    if structure_changed {
        assert!(stats.rebuilt, "a hierarchy change must rebuild");
    }
    // The nodes that must be recomputed: those whose local transform,
    // flags or parent changed, and their descendants.
    let needed = match &model.last {
        None => model.nodes.len(),
        Some(last) => {
            let dirty: HashSet<Entity> = seen
                .iter()
                .filter(|(e, s)| last.get(*e) != Some(*s))
                .map(|(&e, _)| e)
                .collect();
            model
                .nodes
                .keys()
                .filter(|&&e| {
                    let mut current = Some(e);
                    while let Some(c) = current {
                        if dirty.contains(&c) {
                            return true;
                        }
                        current = reference_parent(world, c);
                    }
                    false
                })
                .count()
        }
    };
    let node_set_changed = model
        .last
        .as_ref()
        .is_none_or(|last| last.len() != seen.len() || seen.keys().any(|e| !last.contains_key(e)));
    if node_set_changed {
        assert_eq!(
            stats.updated,
            model.nodes.len(),
            "a new node set is recomputed whole"
        );
    } else if stats.rebuilt {
        // Parent links changed in place: the links are patched and exactly
        // the changed subtrees are recomputed. (Nodes that moved in storage
        // make a full rebuild: everything.)
        assert!(
            stats.updated == needed || stats.updated == model.nodes.len(),
            "stats.updated {} after a hierarchy edit: needed {needed} of {}",
            stats.updated,
            model.nodes.len()
        );
    } else {
        assert_eq!(stats.updated, needed, "stats.updated for a sparse edit");
    }
    for (&e, expected) in &refs {
        let m = magnitude(&refs, world, e);
        assert_close(
            &stored_world(world, e),
            expected,
            m,
            &format!("propagated {e:?}"),
        );
    }
    model.last = Some(seen);
}

/// The reference derived transform of `e`'s parent (`None` for a root or
/// orphan).
fn parent_world(world: &World, e: Entity) -> Option<WorldTransform> {
    reference_parent(world, e).and_then(|p| reference_world_transform(world, p))
}

fn chain_magnitude(world: &World, e: Entity) -> f32 {
    magnitude(&references(world), world, e)
}

fn apply(world: &mut World, model: &mut Model, op: &Op) {
    apply_op(world, model, op);
    // A tracked cache's contract: plain writes are the caller's to mark.
    if let Op::WriteLocal { node, .. } = op
        && let Some(n) = model.pick(node)
    {
        hecs_scene::mark_changed(world, n);
    }
}

fn apply_op(world: &mut World, model: &mut Model, op: &Op) {
    match op {
        Op::SetParent {
            child,
            parent,
            keep_world,
        } => {
            let (Some(c), Some(p)) = (model.pick(child), model.pick(parent)) else {
                return;
            };
            let before = snapshot(world);
            let derived = reference_world_transform(world, c).unwrap();
            let local = stored_local(world, c);
            let result = if *keep_world {
                world.set_parent_keep_world(c, p)
            } else {
                world.set_parent(c, p)
            };
            if model.would_cycle(c, p) {
                assert_eq!(
                    result,
                    Err(HierarchyError::Cycle {
                        child: c,
                        parent: p
                    })
                );
                assert_eq!(snapshot(world), before, "a refused edit changed the world");
                return;
            }
            assert_eq!(result, Ok(()));
            model.attach(c, p);
            if *keep_world {
                let after = reference_world_transform(world, c).unwrap();
                let m = chain_magnitude(world, c).max(derived.translation.length());
                assert_close(&after, &derived, m, "set_parent_keep_world kept the world");
            } else {
                assert_eq!(stored_local(world, c), local, "set_parent kept the local");
            }
        }
        Op::Detach { node, keep_world } => {
            let Some(n) = model.pick(node) else { return };
            let derived = reference_world_transform(world, n).unwrap();
            let local = stored_local(world, n);
            if *keep_world {
                world.detach_keep_world(n).unwrap();
                let after = WorldTransform::from(stored_local(world, n));
                assert_close(
                    &after,
                    &derived,
                    derived.translation.length().max(1.0),
                    "detach_keep_world",
                );
            } else {
                world.detach(n).unwrap();
                assert_eq!(stored_local(world, n), local, "detach kept the local");
            }
            model.unparent(n);
        }
        Op::DespawnNode(node) => {
            let Some(n) = model.pick(node) else { return };
            let kids = model.nodes[&n].children.clone();
            let locals: Vec<Option<LocalTransform>> = kids
                .iter()
                .map(|&k| is_live_node(world, k).then(|| stored_local(world, k)))
                .collect();
            world.despawn_node(n).unwrap();
            model.despawn_node(n);
            for (k, l) in kids.iter().zip(locals) {
                if let Some(l) = l {
                    assert_eq!(stored_local(world, *k), l, "despawn_node kept child locals");
                }
            }
        }
        Op::DespawnRecursive(node) => {
            let Some(n) = model.pick(node) else { return };
            let doomed = model.subtree(n);
            assert_eq!(world.despawn_recursive(n), Ok(doomed.len()));
            model.unparent(n);
            for e in doomed {
                assert!(!world.contains(e));
                model.remove(e);
            }
        }
        Op::DespawnBehindBack(node) => {
            let Some(n) = model.pick(node) else { return };
            world.despawn(n).unwrap();
            model.remove(n);
            model.api_only = false;
        }
        Op::Translate { node, d, space } => {
            let Some(n) = model.pick(node) else { return };
            let local = stored_local(world, n);
            let derived = reference_world_transform(world, n).unwrap();
            let expected = match (space, parent_world(world, n)) {
                (TransformSpace::Local, _) => local.translation + local.rotation * *d,
                (TransformSpace::Parent, _) | (TransformSpace::World, None) => {
                    local.translation + *d
                }
                (TransformSpace::World, Some(pw)) => {
                    local.translation + (pw.rotation.inverse() * *d) / pw.scale
                }
            };
            world.node_mut(n).unwrap().translate(*d, *space).unwrap();
            let m = chain_magnitude(world, n).max(derived.translation.length());
            let after = stored_local(world, n);
            assert!(
                (after.translation - expected).abs().max_element() <= TOLERANCE * m,
                "translate {space:?}: {:?} vs {expected:?}",
                after.translation
            );
            if *space == TransformSpace::World {
                let now = reference_world_transform(world, n).unwrap().translation;
                assert!(
                    (now - (derived.translation + *d)).abs().max_element() <= TOLERANCE * m,
                    "world translate moves the derived position by d: {now:?}"
                );
            }
        }
        Op::Rotate { node, r, space } => {
            let Some(n) = model.pick(node) else { return };
            let q = stored_local(world, n).rotation;
            let dq = reference_world_transform(world, n).unwrap().rotation;
            let unit = r.normalize();
            let expected = match space {
                TransformSpace::Local => q * unit,
                TransformSpace::Parent => unit * q,
                TransformSpace::World => q * dq.inverse() * unit * dq,
            };
            world.node_mut(n).unwrap().rotate(*r, *space).unwrap();
            let after = stored_local(world, n).rotation;
            assert!(
                quat_near(after, expected.normalize(), TOLERANCE),
                "rotate {space:?}: {after:?} vs {expected:?}"
            );
            if *space == TransformSpace::World {
                let now = reference_world_transform(world, n).unwrap().rotation;
                assert!(
                    quat_near(now, unit * dq, TOLERANCE),
                    "world rotate gives r * Dq: {now:?}"
                );
            }
        }
        Op::WriteLocal {
            node,
            local,
            via_query,
        } => {
            let Some(n) = model.pick(node) else { return };
            if *via_query {
                for (e, l) in world.query_mut::<(Entity, &mut LocalTransform)>() {
                    if e == n {
                        *l = *local;
                    }
                }
            } else {
                *world.get::<&mut LocalTransform>(n).unwrap() = *local;
            }
            assert_eq!(stored_local(world, n), *local);
        }
        Op::SetInherit { node, inherit } => {
            let Some(n) = model.pick(node) else { return };
            world.node_mut(n).unwrap().set_inherit(*inherit);
            assert_eq!(world.node(n).unwrap().inherit(), *inherit);
        }
        Op::Spawn { parent, local } => {
            if model.nodes.len() >= 60 {
                return;
            }
            match parent.as_ref().and_then(|p| model.pick(p)) {
                None => {
                    let e = world.spawn_node(*local);
                    model.add(e, None);
                }
                Some(p) => {
                    let e = world.spawn_child(p, *local).unwrap();
                    model.add(e, Some(p));
                }
            }
        }
        Op::ToggleTag(node) => {
            let Some(n) = model.pick(node) else { return };
            if world.get::<&Tag>(n).is_ok() {
                world.remove_one::<Tag>(n).unwrap();
            } else {
                world.insert_one(n, Tag).unwrap();
            }
        }
        Op::FixedYawLookAt { node, axis, target } => {
            let Some(n) = model.pick(node) else { return };
            let mut handle = world.node_mut(n).unwrap();
            handle.set_fixed_yaw_axis(*axis).unwrap();
            handle.look_at(*target, TransformSpace::World).unwrap();
            assert!(handle.local().rotation.is_finite());
        }
    }
}

fn run(initial: Vec<(Option<Index>, LocalTransform, Inherit)>, steps: Vec<Step>, tracked: bool) {
    let mut world = World::new();
    let mut model = Model {
        nodes: HashMap::new(),
        order: Vec::new(),
        api_only: true,
        last: None,
    };
    for (i, (parent, local, inherit)) in initial.into_iter().enumerate() {
        let parent = parent.filter(|_| i > 0).map(|p| model.order[p.index(i)]);
        let e = match parent {
            None => world.spawn_node(local),
            Some(p) => world.spawn_child(p, local).unwrap(),
        };
        world.node_mut(e).unwrap().set_inherit(inherit);
        model.add(e, parent);
    }
    let mut cache = TransformCache::new();
    cache.track_changes(tracked);
    cache.set_verify_interval(std::num::NonZeroU32::new(5));
    check(&mut world, &mut model, &mut cache, true);
    for step in &steps {
        apply(&mut world, &mut model, &step.op);
        check(&mut world, &mut model, &mut cache, step.propagate);
    }
    // A last pass always runs, so every sequence ends propagated.
    check(&mut world, &mut model, &mut cache, true);
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn propagation_and_hierarchy_edits_match_the_model(initial in initial(), steps in steps(false)) {
        run(initial, steps, false);
    }

    #[test]
    fn propagation_matches_the_model_with_edits_that_move_nodes_between_archetypes(initial in initial(), steps in steps(true)) {
        run(initial, steps, false);
    }

    #[test]
    fn tracked_propagation_matches_the_model(initial in initial(), steps in steps(false)) {
        run(initial, steps, true);
    }

    #[test]
    fn tracked_propagation_matches_the_model_with_edits_that_move_nodes_between_archetypes(initial in initial(), steps in steps(true)) {
        run(initial, steps, true);
    }
}
