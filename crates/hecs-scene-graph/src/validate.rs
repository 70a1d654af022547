use crate::node::is_node;
use crate::{
    AttachedTo, Children, LocalTransform, NO_PARENT, Objects, Parent, Topology, WorldTransform,
};
use hecs::{Entity, World};
use std::collections::{HashMap, HashSet};
use std::fmt;

/// One inconsistency found by [`validate`]. The hierarchy API never creates
/// any of them; they come from editing `Parent` / `Children` or despawning
/// entities behind its back.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{validate, Children, Inconsistency, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let parent = world.spawn_node(LocalTransform::IDENTITY);
/// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
/// world.remove_one::<Children>(parent)?; // behind the API's back
/// assert_eq!(validate(&world), vec![Inconsistency::MissingChild { parent, node: child }]);
/// let lamp = world.spawn(());
/// world.attach_object(child, lamp)?;
/// world.despawn(child)?; // the lamp stays attached to a dead node
/// let found = validate(&world);
/// assert!(found.contains(&Inconsistency::DanglingAttachment { object: lamp, node: child }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Inconsistency {
    /// `node`'s `Parent` names an entity that is dead or not a node.
    DanglingParent {
        /// The node.
        node: Entity,
        /// What its `Parent` names.
        parent: Entity,
    },
    /// `node` has a `Parent` but is not listed in that parent's `Children`.
    MissingChild {
        /// The parent.
        parent: Entity,
        /// The unlisted child.
        node: Entity,
    },
    /// `parent`'s `Children` lists `child`, which is dead, not a node, or has
    /// another parent (or none).
    StrayChild {
        /// The entity whose `Children` is wrong.
        parent: Entity,
        /// The listed entity.
        child: Entity,
    },
    /// `parent`'s `Children` lists `child` more than once.
    DuplicateChild {
        /// The entity whose `Children` is wrong.
        parent: Entity,
        /// The repeated entry.
        child: Entity,
    },
    /// Following `Parent` links from these nodes comes back to the start.
    /// Listed once per loop, starting from one of its nodes.
    Cycle {
        /// The nodes of the loop, each the parent of the one before.
        nodes: Vec<Entity>,
    },
    /// `entity` has `Parent` or `Children` but is not a node.
    NotANode {
        /// The entity.
        entity: Entity,
    },
    /// `object`'s `AttachedTo` names an entity that is dead or not a node.
    DanglingAttachment {
        /// The object.
        object: Entity,
        /// What its `AttachedTo` names.
        node: Entity,
    },
    /// `object` is attached to `node` but missing from its `Objects`.
    UnlistedObject {
        /// The node.
        node: Entity,
        /// The object.
        object: Entity,
    },
    /// `node`'s `Objects` lists `object`, which is dead or attached
    /// elsewhere (or not at all), or lists it more than once.
    StrayObject {
        /// The node.
        node: Entity,
        /// The listed entity.
        object: Entity,
    },
}

impl fmt::Display for Inconsistency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::DanglingParent { node, parent } => write!(
                f,
                "node {node:?} has parent {parent:?}, which is dead or not a node"
            ),
            Self::MissingChild { parent, node } => write!(
                f,
                "node {node:?} has parent {parent:?} but is missing from its Children"
            ),
            Self::StrayChild { parent, child } => write!(
                f,
                "Children of {parent:?} lists {child:?}, whose parent is not {parent:?}"
            ),
            Self::DuplicateChild { parent, child } => {
                write!(f, "Children of {parent:?} lists {child:?} more than once")
            }
            Self::Cycle { nodes } => write!(f, "parent links loop through {nodes:?}"),
            Self::NotANode { entity } => write!(
                f,
                "entity {entity:?} has Parent or Children but no LocalTransform/WorldTransform"
            ),
            Self::DanglingAttachment { object, node } => write!(
                f,
                "object {object:?} is attached to {node:?}, which is dead or not a node"
            ),
            Self::UnlistedObject { node, object } => write!(
                f,
                "object {object:?} is attached to {node:?} but missing from its Objects"
            ),
            Self::StrayObject { node, object } => write!(
                f,
                "Objects of {node:?} lists {object:?}, which is not attached to it (or is listed twice)"
            ),
        }
    }
}

/// Lists every inconsistency in the hierarchy of `world`: Parent/Children
/// and AttachedTo/Objects disagreements, dangling references, duplicates,
/// parent loops and hierarchy components on non-nodes. An empty list means the hierarchy is
/// what the API would have built. It changes nothing.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{validate, Inconsistency, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let a = world.spawn_node(LocalTransform::IDENTITY);
/// let b = world.spawn_child(a, LocalTransform::IDENTITY)?;
/// assert!(validate(&world).is_empty());
///
/// world.despawn(a)?; // behind the API's back
/// assert_eq!(validate(&world), vec![Inconsistency::DanglingParent { node: b, parent: a }]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[must_use]
pub fn validate(world: &World) -> Vec<Inconsistency> {
    let mut found = Vec::new();
    let mut parent_of: HashMap<Entity, Entity> = HashMap::new();

    for (entity, parent) in world.query::<(Entity, &Parent)>().iter() {
        parent_of.insert(entity, parent.0);
    }
    for (entity, ()) in world
        .query::<(Entity, ())>()
        .with::<&Parent>()
        .iter()
        .chain(world.query::<(Entity, ())>().with::<&Children>().iter())
    {
        if is_node(world, entity).is_err() && !found.contains(&Inconsistency::NotANode { entity }) {
            found.push(Inconsistency::NotANode { entity });
        }
    }
    for (entity, parent) in world.query::<(Entity, &Parent)>().iter() {
        let parent = parent.0;
        if is_node(world, parent).is_err() {
            found.push(Inconsistency::DanglingParent {
                node: entity,
                parent,
            });
            continue;
        }
        let listed = world
            .get::<&Children>(parent)
            .is_ok_and(|c| c.contains(&entity));
        if !listed {
            found.push(Inconsistency::MissingChild {
                parent,
                node: entity,
            });
        }
    }
    for (entity, children) in world.query::<(Entity, &Children)>().iter() {
        let mut seen = HashSet::new();
        for &child in children.iter() {
            if !seen.insert(child) {
                found.push(Inconsistency::DuplicateChild {
                    parent: entity,
                    child,
                });
            } else if parent_of.get(&child) != Some(&entity) || is_node(world, child).is_err() {
                found.push(Inconsistency::StrayChild {
                    parent: entity,
                    child,
                });
            }
        }
    }
    found.extend(parent_loops(world, &parent_of));
    found.extend(attachments(world));
    found
}

/// Disagreements between `AttachedTo` and `Objects`.
fn attachments(world: &World) -> Vec<Inconsistency> {
    let mut found = Vec::new();
    for (object, a) in world.query::<(Entity, &AttachedTo)>().iter() {
        let node = a.0;
        if is_node(world, node).is_err() {
            found.push(Inconsistency::DanglingAttachment { object, node });
        } else if !world
            .get::<&Objects>(node)
            .is_ok_and(|o| o.contains(&object))
        {
            found.push(Inconsistency::UnlistedObject { node, object });
        }
    }
    for (node, objects) in world.query::<(Entity, &Objects)>().iter() {
        let mut seen = HashSet::new();
        for &object in objects.iter() {
            let ours = world.get::<&AttachedTo>(object).is_ok_and(|a| a.0 == node);
            if !seen.insert(object) || !ours {
                found.push(Inconsistency::StrayObject { node, object });
            }
        }
    }
    found
}

/// The loops of `Parent` links among nodes, found by the one loop detector
/// ([`Topology::cut_loops`]): each listed from its node stored first.
fn parent_loops(world: &World, parent_of: &HashMap<Entity, Entity>) -> Vec<Inconsistency> {
    let nodes: Vec<Entity> = world
        .query::<(Entity, ())>()
        .with::<(&LocalTransform, &WorldTransform, &Parent)>()
        .iter()
        .map(|(e, ())| e)
        .collect();
    let index: HashMap<Entity, u32> = nodes.iter().zip(0..).map(|(&e, i)| (e, i)).collect();
    let parents: Vec<u32> = nodes
        .iter()
        .map(|e| index.get(&parent_of[e]).copied().unwrap_or(NO_PARENT))
        .collect();
    Topology::from_parents(&parents)
        .cut_loops()
        .into_iter()
        .map(|cycle| Inconsistency::Cycle {
            nodes: cycle.into_iter().map(|i| nodes[i as usize]).collect(),
        })
        .collect()
}
