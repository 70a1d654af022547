//! Model test of the whole system (docs/RELIABILITY.md, "Model and
//! property tests"): random sequences of operations on the hierarchy, the
//! node operations, players and their exclusive claims, the clip library,
//! attached objects and the per-frame `Scene::update` (any `dt`, on 1, 2 or
//! 3 threads, trusting or comparing, tracked or not), run against the real
//! API and against a reference model written for clarity: plain maps,
//! recursion, and the formulas of docs/SEMANTICS.md.
//!
//! The model predicts every operation's result (which error, or `Ok`).
//! After every operation it predicts every live node's derived world
//! transform through the node handles (1e-4 relative) and exactly what
//! `validate` lists: nothing while only the API edited the hierarchy, and
//! after a despawn behind its back the dangling `Parent`s, the dead
//! entries in `Children` (until a pass that rebuilt prunes them) and the
//! dangling `AttachedTo`s. After every
//! frame it also predicts every `WorldTransform` component (except one
//! written by hand, which may stay until a comparing pass), every node's
//! world box (from its objects and children), and that the `AnimatedBy`
//! claims are exactly its own, each naming a live player that binds that
//! node (between frames a player despawned by plain hecs leaves a stale
//! claim, which `bind_clip` ignores and the next update sweeps).
//!
//! Each player plays one clip on one node: a translation from `a` to `b`
//! over one second, looping, so the model's sample is `a + (b − a) t`.
//! `CASES` (default 2,000) sets the number of cases; the long run is
//! `SYSTEM_MODEL_CASES=1000000 cargo test --release -p hecs-scene-tests
//! --test system_model -- --nocapture`.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::animation::{
    AnimatedBy, AnimationPlayer, ApplyMode, BindError, Binding, Clip, ClipId, Interpolation,
    StateId, bind_clip,
};
use hecs_scene::{
    Aabb, HierarchyError, Inconsistency, Inherit, LocalBounds, LocalTransform, Scene,
    SceneGraphExt, TransformSpace, WorldTransform, mark_changed, validate,
};
use hecs_scene_tests::world_transform_bits;
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::HashMap;

const MAX_NODES: usize = 24;
const MAX_PLAYERS: usize = 4;
const MAX_OBJECTS: usize = 8;
/// Relative tolerance of world transforms and boxes.
const TOL: f32 = 1e-4;

#[derive(Clone, Debug)]
enum Op {
    Spawn {
        parent: Option<Index>,
        local: LocalTransform,
    },
    /// `set_parent` onto any live node, itself included, or a dead entity.
    SetParent {
        child: Index,
        parent: Index,
        dead: bool,
    },
    Detach(Index),
    DespawnRecursive(Index),
    /// hecs's own `despawn` of a node, behind the API's back.
    DespawnBehindBack(Index),
    /// `World::clear`, behind the API's back.
    Clear,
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
    /// `despawn_node`: the children become roots.
    DespawnNode(Index),
    /// A plain write of a `WorldTransform` (derived data: documented to
    /// stay until the node is recomputed, or the next comparing pass).
    WriteWorld {
        node: Index,
        translation: Vec3,
    },
    /// `unbind_clip` of a player's state.
    Unbind(Index),
    /// A plain query write of a `LocalTransform` (marked, as tracked mode
    /// asks).
    WriteLocal {
        node: Index,
        local: LocalTransform,
    },
    SetInherit {
        node: Index,
        inherit: Inherit,
    },
    /// A new player bound to a node with a new clip.
    Bind {
        node: Index,
        a: Vec3,
        b: Vec3,
    },
    /// A second player's claim on a node (refused while the first lives).
    BindAgain {
        player: Index,
        node: Index,
    },
    /// hecs's own `despawn` of a player.
    DespawnPlayer(Index),
    /// A clip removed from the library while bound.
    RemoveClip(Index),
    AttachObject {
        node: Index,
        half: Vec3,
    },
    /// Attaching an attached object to another node (refused).
    AttachAgain {
        object: Index,
        node: Index,
    },
    DetachObject(Index),
    Frame {
        dt: f32,
        threads: usize,
        trust: bool,
        tracked: bool,
    },
}

#[derive(Clone, Debug)]
struct MNode {
    parent: Option<Entity>,
    local: LocalTransform,
    inherit: Inherit,
}

#[derive(Clone, Debug)]
struct MPlayer {
    /// The node it drives while both live.
    node: Option<Entity>,
    clip: ClipId,
    keys: (Vec3, Vec3),
    /// Its clip is in the library.
    clip_present: bool,
    /// It has its state (until the frame after its clip was removed, or
    /// until unbound).
    state: bool,
    id: StateId,
    time: f32,
}

/// The reference model.
#[derive(Default)]
struct Model {
    nodes: HashMap<Entity, MNode>,
    /// Nodes in spawn order (what an `Index` picks from).
    order: Vec<Entity>,
    players: HashMap<Entity, MPlayer>,
    player_order: Vec<Entity>,
    /// Object → (the node its `AttachedTo` names, perhaps dead, local box).
    objects: HashMap<Entity, (Option<Entity>, Aabb)>,
    object_order: Vec<Entity>,
    /// Parent → the dead entities its `Children` still lists: nodes
    /// despawned behind the API's back, until a pass that reports
    /// `rebuilt` prunes them.
    stale: HashMap<Entity, Vec<Entity>>,
    /// Nodes whose `WorldTransform` was written by hand since the last
    /// comparing, untracked pass: their component may keep that value.
    hand_written: std::collections::HashSet<Entity>,
}

impl Model {
    fn node(&self, i: &Index) -> Option<Entity> {
        (!self.order.is_empty()).then(|| self.order[i.index(self.order.len())])
    }

    fn player(&self, i: &Index) -> Option<Entity> {
        (!self.player_order.is_empty()).then(|| self.player_order[i.index(self.player_order.len())])
    }

    fn object(&self, i: &Index) -> Option<Entity> {
        (!self.object_order.is_empty()).then(|| self.object_order[i.index(self.object_order.len())])
    }

    /// `a` is `n` or one of its ancestors.
    fn is_ancestor_or_self(&self, a: Entity, mut n: Entity) -> bool {
        loop {
            if n == a {
                return true;
            }
            match self.nodes.get(&n).and_then(|m| m.parent) {
                Some(p) if self.nodes.contains_key(&p) => n = p,
                _ => return false,
            }
        }
    }

    /// Node `e` is gone; through the API (`released`) its objects are
    /// detached, behind its back they keep naming it.
    fn remove_node(&mut self, e: Entity, released: bool) {
        self.nodes.remove(&e);
        self.order.retain(|&n| n != e);
        self.stale.remove(&e);
        for (node, _) in self.objects.values_mut() {
            if released && *node == Some(e) {
                *node = None;
            }
        }
    }

    /// What `validate` must list, as sorted text (its order is the
    /// world's storage order): every `Parent` naming a dead node, every
    /// dead entry in a `Children`, every `AttachedTo` naming a dead node.
    fn findings(&self) -> Vec<String> {
        let dangling = self.order.iter().filter_map(|&node| {
            let parent = self.nodes[&node].parent?;
            let dead = !self.nodes.contains_key(&parent);
            dead.then_some(Inconsistency::DanglingParent { node, parent })
        });
        let stray = self.stale.iter().flat_map(|(&parent, dead)| {
            dead.iter()
                .map(move |&child| Inconsistency::StrayChild { parent, child })
        });
        let detached = self.objects.iter().filter_map(|(&object, (node, _))| {
            let node = (*node)?;
            let dead = !self.nodes.contains_key(&node);
            dead.then_some(Inconsistency::DanglingAttachment { object, node })
        });
        sorted(dangling.chain(stray).chain(detached).collect())
    }

    fn subtree(&self, root: Entity) -> Vec<Entity> {
        let mut out = vec![root];
        let mut i = 0;
        while i < out.len() {
            let n = out[i];
            out.extend(
                self.order
                    .iter()
                    .filter(|&&c| self.nodes[&c].parent == Some(n)),
            );
            i += 1;
        }
        out
    }

    /// The live player whose state drives `node`, if any.
    fn driver(&self, node: Entity) -> Option<Entity> {
        self.players
            .iter()
            .find(|(_, p)| p.node == Some(node) && p.state)
            .map(|(&e, _)| e)
    }

    /// The world transform of `e` by recursion (docs/SEMANTICS.md §2): an
    /// orphan (its parent gone behind the API's back) is a root.
    fn world(&self, e: Entity) -> WorldTransform {
        let n = &self.nodes[&e];
        let Some(p) = n.parent.filter(|p| self.nodes.contains_key(p)) else {
            return WorldTransform {
                translation: n.local.translation,
                rotation: n.local.rotation,
                scale: n.local.scale,
            };
        };
        let pw = self.world(p);
        WorldTransform {
            translation: pw.rotation * (pw.scale * n.local.translation) + pw.translation,
            rotation: if n.inherit.orientation {
                pw.rotation * n.local.rotation
            } else {
                n.local.rotation
            },
            scale: if n.inherit.scale {
                pw.scale * n.local.scale
            } else {
                n.local.scale
            },
        }
    }

    /// The world box of node `e`: its objects' boxes (each box's eight
    /// corners through the world transform) and its children's boxes.
    fn node_box(&self, e: Entity) -> Option<(Vec3, Vec3)> {
        let w = self.world(e);
        let mut acc: Option<(Vec3, Vec3)> = None;
        let mut add = |b: (Vec3, Vec3)| {
            acc = Some(acc.map_or(b, |(lo, hi)| (lo.min(b.0), hi.max(b.1))));
        };
        for (node, aabb) in self.objects.values() {
            if *node == Some(e) {
                let (lo, hi) = (aabb.min(), aabb.max());
                let mut b = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
                for k in 0..8 {
                    let c = Vec3::new(
                        if k & 1 == 0 { lo.x } else { hi.x },
                        if k & 2 == 0 { lo.y } else { hi.y },
                        if k & 4 == 0 { lo.z } else { hi.z },
                    );
                    let p = w.rotation * (w.scale * c) + w.translation;
                    b = (b.0.min(p), b.1.max(p));
                }
                add(b);
            }
        }
        for c in &self.order {
            if self.nodes[c].parent == Some(e)
                && let Some(b) = self.node_box(*c)
            {
                add(b);
            }
        }
        acc
    }
}

fn vec3(r: f32) -> impl Strategy<Value = Vec3> {
    (-r..r, -r..r, -r..r).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn quat() -> impl Strategy<Value = Quat> {
    (vec3(1.0), -3.0f32..3.0).prop_map(|(axis, angle)| {
        Quat::from_axis_angle(axis.try_normalize().unwrap_or(Vec3::Y), angle)
    })
}

fn local() -> impl Strategy<Value = LocalTransform> {
    (vec3(4.0), quat(), vec3(0.5).prop_map(|s| s + Vec3::ONE))
        .prop_map(|(t, r, s)| LocalTransform::new(t, r, s))
}

fn space() -> impl Strategy<Value = TransformSpace> {
    prop_oneof![
        Just(TransformSpace::Local),
        Just(TransformSpace::Parent),
        Just(TransformSpace::World),
    ]
}

fn dt() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => Just(1.0 / 60.0),
        1 => Just(0.0),
        1 => Just(1e-7),
        1 => Just(1e6),
        1 => Just(-0.1),
        1 => Just(f32::NAN),
        1 => Just(f32::INFINITY),
        2 => 0.0f32..3.0,
    ]
}

fn op() -> impl Strategy<Value = Op> {
    let i = any::<Index>;
    prop_oneof![
        4 => (prop::option::weighted(0.7, i()), local()).prop_map(|(parent, local)| Op::Spawn { parent, local }),
        3 => (i(), i(), prop::bool::weighted(0.1)).prop_map(|(child, parent, dead)| Op::SetParent { child, parent, dead }),
        1 => i().prop_map(Op::Detach),
        1 => i().prop_map(Op::DespawnRecursive),
        1 => i().prop_map(Op::DespawnBehindBack),
        1 => Just(Op::Clear),
        2 => (i(), vec3(3.0), space()).prop_map(|(node, d, space)| Op::Translate { node, d, space }),
        2 => (i(), quat(), space()).prop_map(|(node, r, space)| Op::Rotate { node, r, space }),
        1 => i().prop_map(Op::DespawnNode),
        1 => (i(), vec3(5.0)).prop_map(|(node, translation)| Op::WriteWorld { node, translation }),
        1 => i().prop_map(Op::Unbind),
        2 => (i(), local()).prop_map(|(node, local)| Op::WriteLocal { node, local }),
        1 => (i(), any::<(bool, bool)>()).prop_map(|(node, (orientation, scale))| Op::SetInherit { node, inherit: Inherit { orientation, scale } }),
        3 => (i(), vec3(3.0), vec3(3.0)).prop_map(|(node, a, b)| Op::Bind { node, a, b }),
        1 => (i(), i()).prop_map(|(player, node)| Op::BindAgain { player, node }),
        1 => i().prop_map(Op::DespawnPlayer),
        1 => i().prop_map(Op::RemoveClip),
        3 => (i(), vec3(1.0).prop_map(|h| h.abs() + Vec3::splat(0.1))).prop_map(|(node, half)| Op::AttachObject { node, half }),
        1 => (i(), i()).prop_map(|(object, node)| Op::AttachAgain { object, node }),
        1 => i().prop_map(Op::DetachObject),
        6 => (dt(), 1usize..=3, any::<bool>(), any::<bool>()).prop_map(|(dt, threads, trust, tracked)| Op::Frame { dt, threads, trust, tracked }),
    ]
}

/// After one frame: every node's world transform and box, as bits.
type FrameBits = Vec<(Entity, [u32; 10], Option<[u32; 6]>)>;

/// The real system: a world, its scene state and a pool per thread count.
struct Real {
    world: World,
    scene: Scene,
    pools: Vec<rayon::ThreadPool>,
    /// Run every frame on this many threads instead of the operation's.
    threads: Option<usize>,
    /// After every frame: every world transform and node box, as bits.
    frames: Vec<FrameBits>,
}

fn apply(real: &mut Real, model: &mut Model, op: &Op) {
    let world = &mut real.world;
    match op {
        Op::Spawn { parent, local } => {
            if model.nodes.len() >= MAX_NODES {
                return;
            }
            let parent = parent.as_ref().and_then(|p| model.node(p));
            let e = match parent {
                None => world.spawn_node(*local),
                Some(p) => world.spawn_child(p, *local).expect("a live parent"),
            };
            let node = MNode {
                parent,
                local: world.node(e).expect("spawned").local(),
                inherit: Inherit::default(),
            };
            model.nodes.insert(e, node);
            model.order.push(e);
        }
        Op::SetParent {
            child,
            parent,
            dead,
        } => {
            let (Some(c), Some(p)) = (model.node(child), model.node(parent)) else {
                return;
            };
            if *dead {
                let gone = world.spawn(());
                world.despawn(gone).expect("just spawned");
                assert_eq!(
                    world.set_parent(c, gone),
                    Err(HierarchyError::NoSuchEntity(gone))
                );
                return;
            }
            let result = world.set_parent(c, p);
            if model.is_ancestor_or_self(c, p) {
                assert_eq!(
                    result,
                    Err(HierarchyError::Cycle {
                        child: c,
                        parent: p
                    })
                );
            } else {
                assert_eq!(result, Ok(()));
                model.nodes.get_mut(&c).expect("live").parent = Some(p);
            }
        }
        Op::Detach(n) => {
            let Some(n) = model.node(n) else { return };
            assert_eq!(world.detach(n), Ok(()));
            model.nodes.get_mut(&n).expect("live").parent = None;
        }
        Op::DespawnRecursive(n) => {
            let Some(n) = model.node(n) else { return };
            let doomed = model.subtree(n);
            assert_eq!(world.despawn_recursive(n), Ok(doomed.len()));
            for e in doomed {
                model.remove_node(e, true);
            }
        }
        Op::DespawnBehindBack(n) => {
            let Some(n) = model.node(n) else { return };
            world.despawn(n).expect("live");
            if let Some(p) = model.nodes[&n]
                .parent
                .filter(|p| model.nodes.contains_key(p))
            {
                model.stale.entry(p).or_default().push(n);
            }
            model.remove_node(n, false);
        }
        Op::Clear => {
            world.clear();
            *model = Model::default();
        }
        Op::Translate { node, d, space } => {
            let Some(n) = model.node(node) else { return };
            world
                .node_mut(n)
                .expect("live")
                .translate(*d, *space)
                .expect("finite");
            let parent = model.nodes[&n]
                .parent
                .filter(|p| model.nodes.contains_key(p))
                .map(|p| model.world(p));
            let m = model.nodes.get_mut(&n).expect("live");
            m.local.translation += match (space, parent) {
                (TransformSpace::Local, _) => m.local.rotation * *d,
                (TransformSpace::Parent, _) | (TransformSpace::World, None) => *d,
                (TransformSpace::World, Some(pw)) => (pw.rotation.inverse() * *d) / pw.scale,
            };
        }
        Op::Rotate { node, r, space } => {
            let Some(n) = model.node(node) else { return };
            world
                .node_mut(n)
                .expect("live")
                .rotate(*r, *space)
                .expect("finite");
            // OGRE's `Node::rotate`; in world space through the node's own
            // derived orientation.
            let dq = model.world(n).rotation;
            let m = model.nodes.get_mut(&n).expect("live");
            let q = m.local.rotation;
            m.local.rotation = match space {
                TransformSpace::Local => q * *r,
                TransformSpace::Parent => *r * q,
                TransformSpace::World => q * dq.inverse() * *r * dq,
            }
            .normalize();
        }
        Op::DespawnNode(n) => {
            let Some(n) = model.node(n) else { return };
            assert_eq!(world.despawn_node(n), Ok(()));
            for m in model.nodes.values_mut() {
                if m.parent == Some(n) {
                    m.parent = None;
                }
            }
            model.remove_node(n, true);
        }
        Op::WriteWorld { node, translation } => {
            let Some(n) = model.node(node) else { return };
            world
                .get::<&mut WorldTransform>(n)
                .expect("live")
                .translation = *translation;
            model.hand_written.insert(n);
        }
        Op::Unbind(player) => {
            let Some(p) = model.player(player) else {
                return;
            };
            let m = model.players.get_mut(&p).expect("live");
            let unbound = hecs_scene::animation::unbind_clip(world, p, m.id);
            assert_eq!(unbound.is_some(), m.state, "unbind {p:?}");
            m.state = false;
        }
        Op::WriteLocal { node, local } => {
            let Some(n) = model.node(node) else { return };
            for (e, l) in world.query_mut::<(Entity, &mut LocalTransform)>() {
                if e == n {
                    *l = *local;
                }
            }
            mark_changed(world, n);
            model.nodes.get_mut(&n).expect("live").local = *local;
        }
        Op::SetInherit { node, inherit } => {
            let Some(n) = model.node(node) else { return };
            world.node_mut(n).expect("live").set_inherit(*inherit);
            model.nodes.get_mut(&n).expect("live").inherit = *inherit;
        }
        Op::Bind { node, a, b } => {
            let Some(n) = model.node(node) else { return };
            if model.players.len() >= MAX_PLAYERS {
                return;
            }
            let clip = Clip::builder("move", 1.0)
                .translation("n", Interpolation::Linear, [(0.0, *a), (1.0, *b)])
                .build()
                .expect("a valid clip");
            let clip = real.scene.clips.add(clip);
            let player = world.spawn(());
            let bound = bind_clip(
                world,
                player,
                &real.scene.clips,
                clip,
                &Binding::Entities(vec![n]),
                ApplyMode::Absolute,
            );
            match model.driver(n) {
                Some(by) => {
                    assert_eq!(
                        bound.map(|_| ()),
                        Err(BindError::AlreadyAnimated { node: n, by })
                    );
                    world.despawn(player).expect("spawned");
                }
                None => {
                    let id = bound.expect("a free node");
                    model.players.insert(
                        player,
                        MPlayer {
                            node: Some(n),
                            clip,
                            keys: (*a, *b),
                            clip_present: true,
                            state: true,
                            id,
                            time: 0.0,
                        },
                    );
                    model.player_order.push(player);
                }
            }
        }
        Op::BindAgain { player, node } => {
            let (Some(p), Some(n)) = (model.player(player), model.node(node)) else {
                return;
            };
            let clip = model.players[&p].clip;
            let other = world.spawn(());
            let bound = bind_clip(
                world,
                other,
                &real.scene.clips,
                clip,
                &Binding::Entities(vec![n]),
                ApplyMode::Absolute,
            );
            match (model.players[&p].clip_present, model.driver(n)) {
                (false, _) => assert_eq!(bound.map(|_| ()), Err(BindError::UnknownClip(clip))),
                (true, Some(by)) => {
                    assert_eq!(
                        bound.map(|_| ()),
                        Err(BindError::AlreadyAnimated { node: n, by })
                    );
                }
                (true, None) => {
                    // Free: the claim is taken. Undo it to keep the model's
                    // one player per clip.
                    assert!(bound.is_ok(), "{bound:?}");
                    hecs_scene::animation::remove_player(world, other).expect("a player");
                }
            }
            let _ = world.despawn(other);
        }
        Op::DespawnPlayer(player) => {
            let Some(p) = model.player(player) else {
                return;
            };
            world.despawn(p).expect("live");
            model.players.remove(&p);
            model.player_order.retain(|&q| q != p);
        }
        Op::RemoveClip(player) => {
            let Some(p) = model.player(player) else {
                return;
            };
            let clip = model.players[&p].clip;
            let removed = real.scene.clips.remove(clip);
            let m = model.players.get_mut(&p).expect("live");
            assert_eq!(removed.is_some(), m.clip_present);
            m.clip_present = false;
        }
        Op::AttachObject { node, half } => {
            let Some(n) = model.node(node) else { return };
            if model.objects.len() >= MAX_OBJECTS {
                return;
            }
            let aabb = Aabb::from_center(*half * 0.5, *half).expect("a box");
            let object = world.spawn((LocalBounds(aabb),));
            assert_eq!(world.attach_object(n, object), Ok(()));
            model.objects.insert(object, (Some(n), aabb));
            model.object_order.push(object);
        }
        Op::AttachAgain { object, node } => {
            let (Some(o), Some(n)) = (model.object(object), model.node(node)) else {
                return;
            };
            let result = world.attach_object(n, o);
            match model.objects[&o].0 {
                Some(on) if on != n && model.nodes.contains_key(&on) => {
                    assert_eq!(
                        result,
                        Err(HierarchyError::AlreadyAttached {
                            object: o,
                            node: on
                        })
                    );
                }
                _ => {
                    assert_eq!(result, Ok(()));
                    model.objects.get_mut(&o).expect("live").0 = Some(n);
                }
            }
        }
        Op::DetachObject(object) => {
            let Some(o) = model.object(object) else {
                return;
            };
            let was = model.objects[&o].0;
            assert_eq!(world.detach_object(o), Ok(was));
            model.objects.get_mut(&o).expect("live").0 = None;
        }
        Op::Frame {
            dt,
            threads,
            trust,
            tracked,
        } => frame(real, model, *dt, *threads, *trust, *tracked),
    }
}

/// One `Scene::update`, then every check.
fn frame(real: &mut Real, model: &mut Model, dt: f32, threads: usize, trust: bool, tracked: bool) {
    real.scene.trust_world_transforms(trust);
    real.scene.track_changes(tracked);
    real.scene.set_min_parallel_nodes(0);
    let Real {
        world,
        scene,
        pools,
        ..
    } = real;
    let threads = real.threads.unwrap_or(threads);
    let report = pools[threads - 1].install(|| scene.update(world, dt));
    // A comparing, untracked pass recomputes every hand-written one.
    if !trust && !tracked {
        model.hand_written.clear();
    }
    real.frames.push(
        world_transform_bits(world)
            .into_iter()
            .map(|(e, w)| {
                let b = scene.bounds().node_bounds(e).map(|b| {
                    let (lo, hi) = (b.min(), b.max());
                    [lo.x, lo.y, lo.z, hi.x, hi.y, hi.z].map(f32::to_bits)
                });
                (e, w, b)
            })
            .collect(),
    );
    assert_eq!(report.propagation.unmarked, 0, "every write was marked");
    // A pass that rebuilt its order pruned the dead from every `Children`.
    if report.propagation.rebuilt {
        model.stale.clear();
    }
    // The model's playback and sampling: loop over 1 s, `a + (b − a) t`.
    let mut claims: Vec<(Entity, Entity)> = Vec::new();
    for (&p, m) in &mut model.players {
        if m.node.is_some_and(|n| !model.nodes.contains_key(&n)) {
            m.node = None;
        }
        // Sampling drops a state whose clip is gone, and its claim.
        m.state &= m.clip_present;
        if !m.state {
            continue;
        }
        let (a, b) = m.keys;
        let x = m.time + dt;
        if x.is_finite() {
            m.time = x.rem_euclid(1.0);
        }
        if let Some(n) = m.node {
            model.nodes.get_mut(&n).expect("live").local.translation = a + (b - a) * m.time;
            claims.push((n, p));
        }
    }
    check(world, scene, model, &claims);
}

/// Inconsistencies as text, sorted: a comparison that ignores their order.
fn sorted(found: Vec<Inconsistency>) -> Vec<String> {
    let mut text: Vec<String> = found.iter().map(|i| format!("{i:?}")).collect();
    text.sort();
    text
}

fn close(a: Vec3, b: Vec3, scale: f32) -> bool {
    (a - b).abs().max_element() <= TOL * scale.max(1.0)
}

/// After every operation, frame or not: the node handles' derived world
/// transforms (always current) equal the model's, and `validate` finds
/// nothing while only the API edited the hierarchy.
fn check_step(world: &World, model: &Model) {
    assert_eq!(sorted(validate(world)), model.findings(), "validate");
    for &e in &model.order {
        let expected = model.world(e);
        let got = world.node(e).expect("a live node").world_transform();
        let m = expected.translation.abs().max_element();
        assert!(
            close(got.translation, expected.translation, m)
                && (got.rotation.dot(expected.rotation).abs() - 1.0).abs() <= TOL * 10.0,
            "handle of {e:?}: got {got:?}, the model {expected:?}"
        );
    }
}

fn check(world: &World, scene: &Scene, model: &Model, claims: &[(Entity, Entity)]) {
    assert_eq!(sorted(validate(world)), model.findings(), "validate");
    for &e in &model.order {
        let expected = model.world(e);
        let got = *world.get::<&WorldTransform>(e).expect("a live node");
        // A hand-written world transform may stay (docs/GUIDE.md); no other
        // node reads it, so its children are checked.
        let hand_written = model.hand_written.contains(&e);
        let m = expected.translation.abs().max_element();
        assert!(
            hand_written
                || close(got.translation, expected.translation, m)
                    && (got.rotation.dot(expected.rotation).abs() - 1.0).abs() <= TOL * 10.0
                    && close(
                        got.scale,
                        expected.scale,
                        expected.scale.abs().max_element()
                    ),
            "{e:?}: got {got:?}, the model {expected:?}"
        );
        let boxed = model.node_box(e);
        let real = scene.bounds().node_bounds(e);
        match (boxed, real) {
            (None, None) => {}
            (Some((lo, hi)), Some(b)) => {
                let m = lo.abs().max(hi.abs()).max_element();
                assert!(
                    close(b.min(), lo, m) && close(b.max(), hi, m),
                    "box of {e:?}: got {b}, the model {lo} .. {hi}"
                );
            }
            (want, got) => panic!("box of {e:?}: got {got:?}, the model {want:?}"),
        }
    }
    // Claims: exactly the model's, each naming a live player binding it.
    let mut got: Vec<(Entity, Entity)> = world
        .query::<(Entity, &AnimatedBy)>()
        .iter()
        .map(|(n, by)| (n, by.get()))
        .collect();
    got.sort();
    let mut want = claims.to_vec();
    want.sort();
    assert_eq!(got, want, "AnimatedBy claims");
    for &(n, p) in &got {
        let player = world.get::<&AnimationPlayer>(p).expect("a live player");
        assert!(player.targets().contains(&n), "{p:?} binds {n:?}");
    }
}

/// Runs `ops` against the model, every frame on the operation's thread
/// count or on `threads`; returns the bits after every frame.
fn run(ops: &[Op], threads: Option<usize>) -> Vec<FrameBits> {
    let mut real = Real {
        world: World::new(),
        scene: Scene::new(),
        pools: (1..=3)
            .map(|t| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .expect("a pool")
            })
            .collect(),
        threads,
        frames: Vec::new(),
    };
    let mut model = Model::default();
    for op in ops {
        apply(&mut real, &mut model, op);
        check_step(&real.world, &model);
    }
    frame(&mut real, &mut model, 1.0 / 60.0, 1, true, false);
    real.frames
}

fn cases() -> u32 {
    std::env::var("SYSTEM_MODEL_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(2_000)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: cases(),
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    #[test]
    fn the_whole_system_matches_its_model(ops in prop::collection::vec(op(), 1..48)) {
        run(&ops, None);
    }

    /// The same sequence on one thread, on three, and on the thread counts
    /// the operations chose: the same bits after every frame, world
    /// transforms and boxes (the parallel paths forced at any size).
    #[test]
    fn the_whole_system_gives_the_same_bits_on_one_two_and_three_threads(
        ops in prop::collection::vec(op(), 1..48)
    ) {
        let chosen = run(&ops, None);
        prop_assert_eq!(&run(&ops, Some(1)), &chosen);
        prop_assert_eq!(&run(&ops, Some(3)), &chosen);
    }
}
