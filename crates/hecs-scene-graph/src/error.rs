use hecs::Entity;
use std::fmt;

/// Why a hierarchy edit ([`SceneGraphExt`](crate::SceneGraphExt)) was
/// refused. A refused edit changes nothing.
///
/// # Examples
///
/// ```
/// use hecs_scene_graph::{HierarchyError, LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let a = world.spawn_node(LocalTransform::IDENTITY);
/// let err = world.set_parent(a, a).unwrap_err();
/// assert_eq!(err, HierarchyError::Cycle { child: a, parent: a });
/// assert!(err.to_string().ends_with("cannot be its own parent"));
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// assert_eq!(world.attach_object(a, node), Err(HierarchyError::ObjectIsANode(node)));
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum HierarchyError {
    /// The entity does not exist (never spawned, or despawned).
    NoSuchEntity(Entity),
    /// The entity exists but is not a scene node: it lacks
    /// [`LocalTransform`](crate::LocalTransform) or
    /// [`WorldTransform`](crate::WorldTransform).
    NotANode(Entity),
    /// `parent` is `child` itself or one of its descendants.
    Cycle {
        /// The node that was to be re-parented.
        child: Entity,
        /// The refused parent.
        parent: Entity,
    },
    /// The ancestors of `node` already form a cycle (made by editing
    /// `Parent` components behind the API's back); see
    /// [`validate`](crate::validate).
    CorruptHierarchy {
        /// The node whose ancestor chain loops.
        node: Entity,
    },
    /// The entity to attach as an object is a node (nodes hang from nodes
    /// as children, not as objects).
    ObjectIsANode(Entity),
    /// The object is already attached to another node (OGRE: "already
    /// attached").
    AlreadyAttached {
        /// The object.
        object: Entity,
        /// The node it is attached to.
        node: Entity,
    },
    /// Keeping the world transform needs dividing by a derived scale that
    /// has a zero component.
    SingularScale {
        /// The node that was to be re-parented.
        child: Entity,
        /// The new parent whose derived scale has a zero component.
        parent: Entity,
    },
}

impl fmt::Display for HierarchyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoSuchEntity(e) => write!(f, "entity {e:?} does not exist"),
            Self::NotANode(e) => write!(
                f,
                "entity {e:?} is not a scene node (it lacks LocalTransform or WorldTransform)"
            ),
            Self::Cycle { child, parent } if child == parent => {
                write!(f, "node {child:?} cannot be its own parent")
            }
            Self::Cycle { child, parent } => write!(
                f,
                "node {parent:?} is a descendant of {child:?}, so it cannot become its parent"
            ),
            Self::CorruptHierarchy { node } => write!(
                f,
                "the ancestors of node {node:?} form a cycle (Parent components were edited outside the hierarchy API)"
            ),
            Self::SingularScale { child, parent } => write!(
                f,
                "cannot keep the world transform of {child:?} under {parent:?}: the derived scale of {parent:?} has a zero component"
            ),
            Self::ObjectIsANode(e) => write!(
                f,
                "entity {e:?} is a scene node: attach it as a child, not as an object"
            ),
            Self::AlreadyAttached { object, node } => {
                write!(f, "object {object:?} is already attached to node {node:?}")
            }
        }
    }
}

impl std::error::Error for HierarchyError {}

/// Why a node operation ([`NodeMut`](crate::NodeMut)) or the creation of a
/// node handle was refused. A refused operation changes nothing.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{LocalTransform, NodeError, SceneGraphExt, TransformSpace};
///
/// let mut world = hecs::World::new();
/// let e = world.spawn_node(LocalTransform::IDENTITY);
/// let err = world.node_mut(e)?.translate(Vec3::NAN, TransformSpace::Local).unwrap_err();
/// assert_eq!(err, NodeError::NonFinite { node: e, argument: "d" });
/// let tracks_itself = world.node_mut(e)?.set_auto_tracking(Some(e), Vec3::NEG_Z, Vec3::ZERO);
/// assert_eq!(tracks_itself, Err(NodeError::TracksItself(e)));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum NodeError {
    /// The entity does not exist (never spawned, or despawned).
    NoSuchEntity(Entity),
    /// The entity exists but is not a scene node.
    NotANode(Entity),
    /// An argument has a NaN or infinite component.
    NonFinite {
        /// The node operated on.
        node: Entity,
        /// Which argument.
        argument: &'static str,
    },
    /// A rotation, axis or direction argument has zero length, so it cannot
    /// be normalised.
    ZeroLength {
        /// The node operated on.
        node: Entity,
        /// Which argument.
        argument: &'static str,
    },
    /// A node cannot auto-track itself.
    TracksItself(Entity),
    /// The operation divides by a derived scale that has a zero component
    /// (a world-space translation or position under a zero-scaled parent).
    SingularScale {
        /// The node operated on.
        node: Entity,
        /// The ancestor whose derived scale has a zero component.
        parent: Entity,
    },
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NoSuchEntity(e) => write!(f, "entity {e:?} does not exist"),
            Self::NotANode(e) => write!(
                f,
                "entity {e:?} is not a scene node (it lacks LocalTransform or WorldTransform)"
            ),
            Self::NonFinite { node, argument } => {
                write!(f, "node {node:?}: argument `{argument}` is not finite")
            }
            Self::ZeroLength { node, argument } => write!(
                f,
                "node {node:?}: argument `{argument}` has zero length and cannot be normalised"
            ),
            Self::SingularScale { node, parent } => write!(
                f,
                "node {node:?}: the derived scale of its parent {parent:?} has a zero component, so a world-space position cannot be expressed locally"
            ),
            Self::TracksItself(node) => write!(f, "node {node:?} cannot auto-track itself"),
        }
    }
}

impl std::error::Error for NodeError {}

/// Why a [`NodeBatch`](crate::NodeBatch) was refused. Indices are positions
/// in the batch.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{BatchError, LocalTransform, NewNode, NewTrack, NodeBatch};
///
/// let mut node = NewNode::new(LocalTransform::IDENTITY);
/// node.auto_track = Some(NewTrack { target: 0, local_direction: Vec3::NEG_Z, offset: Vec3::ZERO });
/// let err = NodeBatch::new(vec![node]).unwrap_err(); // it tracks itself
/// assert_eq!(err, BatchError::BadTracking { node: 0 });
/// assert!(err.to_string().starts_with("node 0: tracking needs another node"));
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum BatchError {
    /// Node `node` names parent `parent`, past the end of the batch.
    ParentOutOfRange {
        /// The node.
        node: usize,
        /// Its parent index.
        parent: usize,
    },
    /// Parent links loop through these nodes, from the smallest index,
    /// each the parent of the one before.
    Cycle {
        /// The nodes of the loop.
        nodes: Vec<usize>,
    },
    /// More nodes than `u32` indices can hold.
    TooManyNodes(usize),
    /// Node `node`'s tracking names a target past the batch or the node
    /// itself, or has a direction or offset that is not finite, or a zero
    /// direction.
    BadTracking {
        /// The node.
        node: usize,
    },
}

impl fmt::Display for BatchError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::ParentOutOfRange { node, parent } => {
                write!(f, "node {node}: parent {parent} is not in the batch")
            }
            Self::Cycle { nodes } => write!(f, "parent links loop through nodes {nodes:?}"),
            Self::TooManyNodes(n) => write!(f, "{n} nodes are more than a batch can index"),
            Self::BadTracking { node } => write!(
                f,
                "node {node}: tracking needs another node of the batch, a finite non-zero direction and a finite offset"
            ),
        }
    }
}

impl std::error::Error for BatchError {}
