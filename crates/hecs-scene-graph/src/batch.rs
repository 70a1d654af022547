//! Spawning a whole hierarchy at once: checked first, then spawned without
//! any way to fail (what the scene-file loader and the glTF importer do).

use crate::hierarchy::link_child;
use crate::{
    BatchError, Children, FixedYawAxis, Inherit, InitialTransform, LocalTransform, NO_PARENT, Name,
    Objects, Parent, Topology, WorldTransform,
};
use glam::Vec3;
use hecs::{Entity, EntityBuilder, World};

/// One node of a [`NodeBatch`]: its parent in the batch and the components
/// it is spawned with.
#[derive(Clone, Debug, PartialEq)]
pub struct NewNode {
    /// The parent, as an index into the batch; `None` for a root.
    pub parent: Option<usize>,
    /// Its [`LocalTransform`].
    pub local: LocalTransform,
    /// Its initial state ([`InitialTransform`]).
    pub initial: LocalTransform,
    /// Its [`Inherit`] flags.
    pub inherit: Inherit,
    /// Its [`FixedYawAxis`], if any (a unit vector, in parent space).
    pub fixed_yaw_axis: Option<Vec3>,
    /// Its [`Name`], if any.
    pub name: Option<String>,
}

impl NewNode {
    /// A root with local transform `local`, that as its initial state too,
    /// both inherit flags, no fixed yaw axis and no name.
    #[must_use]
    pub fn new(local: LocalTransform) -> Self {
        Self {
            parent: None,
            local,
            initial: local,
            inherit: Inherit::ALL,
            fixed_yaw_axis: None,
            name: None,
        }
    }
}

/// Nodes checked to form a forest (every parent index in range, no parent
/// loop), ready to spawn. Checking happens once, in [`NodeBatch::new`];
/// [`NodeBatch::spawn`] then cannot fail, so a loader that checks its whole
/// file before building the batch never leaves a half-spawned scene.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{BatchError, LocalTransform, NewNode, NodeBatch, SceneGraphExt};
///
/// // A child listed before its parent.
/// let mut hand = NewNode::new(LocalTransform::from_translation(Vec3::X));
/// hand.parent = Some(1);
/// let arm = NewNode::new(LocalTransform::IDENTITY);
/// let batch = NodeBatch::new(vec![hand, arm.clone()])?;
///
/// let mut world = hecs::World::new();
/// let nodes = batch.spawn(&mut world);
/// assert_eq!(world.node(nodes[0])?.parent(), Some(nodes[1]));
///
/// // A loop is refused before anything is spawned.
/// let mut a = arm.clone();
/// a.parent = Some(1);
/// let mut b = arm;
/// b.parent = Some(0);
/// assert_eq!(NodeBatch::new(vec![a, b]), Err(BatchError::Cycle { nodes: vec![0, 1] }));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct NodeBatch {
    nodes: Vec<NewNode>,
    /// Parents first; siblings in batch order.
    order: Vec<u32>,
}

impl NodeBatch {
    /// Checks that `nodes` form a forest and orders them parents first.
    ///
    /// # Errors
    ///
    /// [`BatchError::ParentOutOfRange`] for a parent index past the batch
    /// (a node that is its own parent is a loop);
    /// [`BatchError::Cycle`] for the first loop of parent links, listed
    /// from its smallest index along the parent links;
    /// [`BatchError::TooManyNodes`] past `u32::MAX - 1` nodes.
    pub fn new(nodes: Vec<NewNode>) -> Result<Self, BatchError> {
        let n = nodes.len();
        if n >= NO_PARENT as usize {
            return Err(BatchError::TooManyNodes(n));
        }
        let mut parents = Vec::with_capacity(n);
        for (node, desc) in nodes.iter().enumerate() {
            parents.push(match desc.parent {
                None => NO_PARENT,
                Some(parent) if parent < n => parent as u32,
                Some(parent) => return Err(BatchError::ParentOutOfRange { node, parent }),
            });
        }
        let topology = Topology::from_parents(&parents);
        if let Some(cycle) = topology.cut_loops().into_iter().next() {
            let nodes = cycle.into_iter().map(|i| i as usize).collect();
            return Err(BatchError::Cycle { nodes });
        }
        Ok(Self {
            order: topology.order().to_vec(),
            nodes,
        })
    }

    /// The nodes, in batch order.
    #[must_use]
    pub fn nodes(&self) -> &[NewNode] {
        &self.nodes
    }

    /// Spawns every node, parents first, each with the components of
    /// [`node_bundle`](crate::node_bundle) set from its [`NewNode`] (plus
    /// [`Parent`], [`FixedYawAxis`] and [`Name`] where it has them), and
    /// links each child to its parent; children of one parent are linked in
    /// batch order. Returns the entities in batch order.
    pub fn spawn(&self, world: &mut World) -> Vec<Entity> {
        let mut entities = vec![Entity::DANGLING; self.nodes.len()];
        let mut builder = EntityBuilder::new();
        for &i in &self.order {
            let node = &self.nodes[i as usize];
            builder.add_bundle((
                node.local,
                WorldTransform::from(node.local),
                node.inherit,
                InitialTransform(node.initial),
                Children::default(),
                Objects::default(),
            ));
            if let Some(axis) = node.fixed_yaw_axis {
                builder.add(FixedYawAxis(axis));
            }
            if let Some(name) = &node.name {
                builder.add(Name(name.clone()));
            }
            // Parents come first in `order`, so `entities[p]` is spawned.
            let parent = node.parent.map(|p| entities[p]);
            if let Some(parent) = parent {
                builder.add(Parent(parent));
            }
            let entity = world.spawn(builder.build());
            if let Some(parent) = parent {
                link_child(world, parent, entity);
            }
            entities[i as usize] = entity;
        }
        entities
    }
}
