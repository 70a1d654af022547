//! Spawning a whole hierarchy at once: checked first, then spawned without
//! any way to fail (what the scene-file loader and the glTF importer do),
//! nodes together with their attached objects and auto-tracking.

use crate::hierarchy::link_child;
use crate::objects::list_object;
use crate::{
    Aabb, AttachedTo, AutoTrack, BatchError, Children, FixedYawAxis, Inherit, InitialTransform,
    LocalBounds, LocalTransform, NO_PARENT, Name, Objects, Parent, QueryMask, Topology, Visible,
    WorldTransform,
};
use glam::Vec3;
use hecs::{Entity, EntityBuilder, World};

/// One node of a [`NodeBatch`]: its parent in the batch, the components it
/// is spawned with and the objects attached to it.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{LocalTransform, Name, NewNode, NodeBatch, SceneGraphExt};
///
/// let mut root = NewNode::new(LocalTransform::from_translation(Vec3::X));
/// root.name = Some("root".to_owned());
/// let mut leaf = NewNode::new(LocalTransform::from_translation(Vec3::Y));
/// leaf.parent = Some(0);
/// let mut world = hecs::World::new();
/// let nodes = NodeBatch::new(vec![root, leaf])?.spawn(&mut world);
/// assert_eq!(world.get::<&Name>(nodes[0])?.as_str(), "root");
/// assert!(world.node(nodes[1])?.world_position().abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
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
    /// The objects spawned with it and attached to it, in this order
    /// (docs/SEMANTICS.md §7); see `NewObject`.
    pub objects: Vec<NewObject>,
    /// Its [`AutoTrack`], if it tracks another node of the batch.
    pub auto_track: Option<NewTrack>,
}

impl NewNode {
    /// A root with local transform `local`, that as its initial state too,
    /// both inherit flags, no fixed yaw axis, no name and no objects.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{Inherit, LocalTransform, NewNode};
    ///
    /// let node = NewNode::new(LocalTransform::from_translation(Vec3::X));
    /// assert_eq!(node.parent, None);
    /// assert_eq!(node.initial, node.local); // the initial state is the local transform
    /// assert_eq!(node.inherit, Inherit::ALL);
    /// assert!(node.name.is_none() && node.objects.is_empty() && node.auto_track.is_none());
    /// ```
    #[must_use]
    pub fn new(local: LocalTransform) -> Self {
        Self {
            parent: None,
            local,
            initial: local,
            inherit: Inherit::ALL,
            fixed_yaw_axis: None,
            name: None,
            objects: Vec::new(),
            auto_track: None,
        }
    }

    /// Appends an object named `name` (`None`: no [`Name`]) to the node's
    /// objects, visible, with every query bit and no box, and returns it so
    /// that the other fields can be set.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, NewNode};
    ///
    /// let mut node = NewNode::new(LocalTransform::IDENTITY);
    /// node.push_object(Some("lamp".to_owned())).query_mask = 0b10;
    /// assert_eq!(node.objects.len(), 1);
    /// assert_eq!(node.objects[0].name.as_deref(), Some("lamp"));
    /// assert_eq!((node.objects[0].query_mask, node.objects[0].visible), (0b10, true));
    /// ```
    pub fn push_object(&mut self, name: Option<String>) -> &mut NewObject {
        self.objects.push(NewObject::new(name));
        let last = self.objects.len() - 1;
        &mut self.objects[last]
    }
}

/// One object of a [`NewNode`]: an entity spawned with these components and
/// attached to the node (as
/// [`SceneGraphExt::attach_object`](crate::SceneGraphExt::attach_object)
/// does, without any way to fail). Objects are not nodes: they have no
/// transform of their own (docs/SEMANTICS.md §7).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{Aabb, LocalBounds, LocalTransform, NewNode, NewObject, NodeBatch, Visible};
///
/// let mut node = NewNode::new(LocalTransform::IDENTITY);
/// let bounds = Some(Aabb::new(Vec3::ZERO, Vec3::ONE)?);
/// node.objects.push(NewObject { bounds, visible: false, ..NewObject::default() });
/// let mut world = hecs::World::new();
/// let spawned = NodeBatch::new(vec![node])?.spawn_all(&mut world);
/// let lamp = spawned.objects[0];
/// assert_eq!(*world.get::<&Visible>(lamp)?, Visible(false));
/// assert_eq!(world.get::<&LocalBounds>(lamp)?.0, Aabb::new(Vec3::ZERO, Vec3::ONE)?);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct NewObject {
    /// Its [`Name`], if any.
    pub name: Option<String>,
    /// Its [`LocalBounds`], if any (an object without a box is never a
    /// query hit).
    pub bounds: Option<Aabb>,
    /// Its [`Visible`] flag.
    pub visible: bool,
    /// Its [`QueryMask`].
    pub query_mask: u32,
}

impl NewObject {
    /// An object named `name` (`None`: no [`Name`]), visible, with every
    /// query bit set and no box: the defaults of [`Visible`] and
    /// [`QueryMask`].
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{NewObject, QueryMask, Visible};
    ///
    /// let object = NewObject::new(Some("lamp".to_owned()));
    /// assert_eq!(object.name.as_deref(), Some("lamp"));
    /// assert_eq!(object.bounds, None);
    /// assert_eq!((object.visible, object.query_mask), (Visible::default().0, QueryMask::default().0));
    /// ```
    #[must_use]
    pub fn new(name: Option<String>) -> Self {
        Self {
            name,
            bounds: None,
            visible: Visible::default().0,
            query_mask: QueryMask::default().0,
        }
    }
}

impl Default for NewObject {
    /// [`NewObject::new`] without a name.
    fn default() -> Self {
        Self::new(None)
    }
}

/// The auto-tracking of one node of a batch (what becomes its
/// [`AutoTrack`], as
/// [`NodeMut::set_auto_tracking`](crate::NodeMut::set_auto_tracking) sets
/// it).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{AutoTrack, LocalTransform, NewNode, NewTrack, NodeBatch};
///
/// let mut camera = NewNode::new(LocalTransform::IDENTITY);
/// camera.auto_track = Some(NewTrack { target: 1, local_direction: Vec3::NEG_Z, offset: Vec3::Y });
/// let target = NewNode::new(LocalTransform::from_translation(Vec3::X));
/// let mut world = hecs::World::new();
/// let nodes = NodeBatch::new(vec![camera, target])?.spawn(&mut world);
/// let track = *world.get::<&AutoTrack>(nodes[0])?;
/// assert_eq!((track.target(), track.offset()), (nodes[1], Vec3::Y));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewTrack {
    /// The tracked node, as an index into the batch.
    pub target: usize,
    /// The direction turned towards the target: unit length (taken as
    /// given, so a loader's own normalisation is kept bit for bit).
    pub local_direction: Vec3,
    /// Added to the target's derived position (world space).
    pub offset: Vec3,
}

/// What [`NodeBatch::spawn_all`] spawned, in batch order.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{attached_node, LocalTransform, NewNode, NodeBatch};
///
/// let mut a = NewNode::new(LocalTransform::IDENTITY);
/// a.push_object(None);
/// let mut b = NewNode::new(LocalTransform::IDENTITY);
/// b.push_object(None);
/// b.push_object(None);
/// let mut world = hecs::World::new();
/// let spawned = NodeBatch::new(vec![a, b])?.spawn_all(&mut world);
/// assert_eq!((spawned.nodes.len(), spawned.objects.len()), (2, 3));
/// assert_eq!(attached_node(&world, spawned.objects[0]), Some(spawned.nodes[0]));
/// assert_eq!(attached_node(&world, spawned.objects[2]), Some(spawned.nodes[1]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SpawnedBatch {
    /// The node entities, in batch order.
    pub nodes: Vec<Entity>,
    /// The object entities, node by node in batch order, each node's in the
    /// order of its [`NewNode::objects`].
    pub objects: Vec<Entity>,
}

/// Nodes checked to form a forest (every parent index in range, no parent
/// loop) with valid tracking, ready to spawn with their objects and
/// auto-tracking. Checking happens once, in [`NodeBatch::new`];
/// [`NodeBatch::spawn`] then cannot fail, so a loader that checks its whole
/// file before building the batch never leaves a half-spawned scene.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{
///     Aabb, AutoTrack, BatchError, LocalTransform, NewNode, NewTrack, NodeBatch, SceneGraphExt,
/// };
///
/// // A child listed before its parent; the parent carries a lamp.
/// let mut hand = NewNode::new(LocalTransform::from_translation(Vec3::X));
/// hand.parent = Some(1);
/// let mut arm = NewNode::new(LocalTransform::IDENTITY);
/// arm.push_object(Some("lamp".into())).bounds = Some(Aabb::new(-Vec3::ONE, Vec3::ONE)?);
/// // The hand turns its -Z towards the arm every frame.
/// hand.auto_track = Some(NewTrack { target: 1, local_direction: Vec3::NEG_Z, offset: Vec3::ZERO });
/// let batch = NodeBatch::new(vec![hand, arm.clone()])?;
///
/// let mut world = hecs::World::new();
/// let spawned = batch.spawn_all(&mut world);
/// let nodes = &spawned.nodes;
/// assert_eq!(world.node(nodes[0])?.parent(), Some(nodes[1]));
/// assert_eq!(world.node(nodes[1])?.objects(), spawned.objects);
/// assert_eq!(world.get::<&AutoTrack>(nodes[0])?.target(), nodes[1]);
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
    /// [`BatchError::TooManyNodes`] past `u32::MAX - 1` nodes;
    /// [`BatchError::BadTracking`] for a tracking target past the batch or
    /// the node itself, or a direction or offset that is not finite or a
    /// zero direction.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{BatchError, LocalTransform, NewNode, NodeBatch};
    ///
    /// let mut orphan = NewNode::new(LocalTransform::IDENTITY);
    /// orphan.parent = Some(5);
    /// let err = NodeBatch::new(vec![NewNode::new(LocalTransform::IDENTITY), orphan]);
    /// assert_eq!(err, Err(BatchError::ParentOutOfRange { node: 1, parent: 5 }));
    /// let mut own = NewNode::new(LocalTransform::IDENTITY);
    /// own.parent = Some(0); // its own parent: a loop
    /// assert_eq!(NodeBatch::new(vec![own]), Err(BatchError::Cycle { nodes: vec![0] }));
    /// ```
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
        for (node, desc) in nodes.iter().enumerate() {
            if let Some(t) = &desc.auto_track {
                let valid = t.target < n
                    && t.target != node
                    && t.offset.is_finite()
                    && t.local_direction.is_finite()
                    && t.local_direction != Vec3::ZERO;
                if !valid {
                    return Err(BatchError::BadTracking { node });
                }
            }
        }
        Ok(Self {
            order: topology.order().to_vec(),
            nodes,
        })
    }

    /// The nodes, in batch order.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, NewNode, NodeBatch};
    ///
    /// let mut child = NewNode::new(LocalTransform::IDENTITY);
    /// child.parent = Some(1);
    /// let batch = NodeBatch::new(vec![child, NewNode::new(LocalTransform::IDENTITY)])?;
    /// // Batch order, not the parents-first spawn order.
    /// assert_eq!(batch.nodes()[0].parent, Some(1));
    /// assert_eq!(batch.nodes().len(), 2);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn nodes(&self) -> &[NewNode] {
        &self.nodes
    }

    /// The number of objects of all the nodes.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, NewNode, NodeBatch};
    ///
    /// let mut a = NewNode::new(LocalTransform::IDENTITY);
    /// a.push_object(None);
    /// a.push_object(None);
    /// let mut b = NewNode::new(LocalTransform::IDENTITY);
    /// b.push_object(None);
    /// assert_eq!(NodeBatch::new(vec![a, b])?.object_count(), 3);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn object_count(&self) -> usize {
        self.nodes.iter().map(|n| n.objects.len()).sum()
    }

    /// Spawns every node and object and returns the node entities in batch
    /// order; see [`spawn_all`](Self::spawn_all), which also returns the
    /// objects.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, NewNode, NodeBatch, SceneGraphExt};
    ///
    /// let mut child = NewNode::new(LocalTransform::IDENTITY);
    /// child.parent = Some(1);
    /// let batch = NodeBatch::new(vec![child, NewNode::new(LocalTransform::IDENTITY)])?;
    /// let mut world = hecs::World::new();
    /// let nodes = batch.spawn(&mut world);
    /// assert_eq!(world.node(nodes[0])?.parent(), Some(nodes[1]));
    /// assert_eq!(world.node(nodes[1])?.children(), vec![nodes[0]]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn spawn(&self, world: &mut World) -> Vec<Entity> {
        self.spawn_all(world).nodes
    }

    /// Spawns every node, parents first, each with the components of
    /// [`node_bundle`](crate::node_bundle) set from its [`NewNode`] (plus
    /// [`Parent`], [`FixedYawAxis`] and [`Name`] where it has them), and
    /// links each child to its parent; children of one parent are linked in
    /// batch order. Each node's objects are spawned right after it, each
    /// with [`Visible`], [`QueryMask`] and, where it has them, [`Name`] and
    /// [`LocalBounds`], and attached to the node in list order (its
    /// [`Objects`]). Last, each tracking node gets its [`AutoTrack`].
    /// Returns the entities in batch order.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::{LocalTransform, Name, NewNode, NodeBatch, SceneGraphExt};
    ///
    /// let mut node = NewNode::new(LocalTransform::IDENTITY);
    /// node.push_object(Some("mesh".to_owned()));
    /// node.push_object(Some("light".to_owned()));
    /// let mut world = hecs::World::new();
    /// let spawned = NodeBatch::new(vec![node])?.spawn_all(&mut world);
    /// assert_eq!(world.node(spawned.nodes[0])?.objects(), spawned.objects);
    /// assert_eq!(world.get::<&Name>(spawned.objects[1])?.as_str(), "light");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn spawn_all(&self, world: &mut World) -> SpawnedBatch {
        let mut nodes = vec![Entity::DANGLING; self.nodes.len()];
        // Where each node's objects start in the returned list.
        let mut first_object = Vec::with_capacity(self.nodes.len());
        let mut count = 0;
        for node in &self.nodes {
            first_object.push(count);
            count += node.objects.len();
        }
        let mut objects = vec![Entity::DANGLING; count];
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
            // Parents come first in `order`, so `nodes[p]` is spawned.
            let parent = node.parent.map(|p| nodes[p]);
            if let Some(parent) = parent {
                builder.add(Parent::link(parent));
            }
            let entity = world.spawn(builder.build());
            if let Some(parent) = parent {
                link_child(world, parent, entity);
            }
            nodes[i as usize] = entity;
            for (k, object) in node.objects.iter().enumerate() {
                builder.add_bundle((
                    Visible(object.visible),
                    QueryMask(object.query_mask),
                    AttachedTo::link(entity),
                ));
                if let Some(name) = &object.name {
                    builder.add(Name(name.clone()));
                }
                if let Some(bounds) = object.bounds {
                    builder.add(LocalBounds(bounds));
                }
                let o = world.spawn(builder.build());
                // The node was spawned with its `Objects`: no archetype move.
                list_object(world, entity, o);
                objects[first_object[i as usize] + k] = o;
            }
        }
        // Parents first, so that the trackers are stored in that order too.
        for &i in &self.order {
            if let Some(t) = &self.nodes[i as usize].auto_track {
                let track = AutoTrack {
                    target: nodes[t.target],
                    local_direction: t.local_direction,
                    offset: t.offset,
                };
                let _ = world.insert_one(nodes[i as usize], track);
            }
        }
        crate::mark_changed_all(world, &nodes);
        SpawnedBatch { nodes, objects }
    }
}
