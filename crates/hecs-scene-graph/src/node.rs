use crate::{
    FixedYawAxis, Inherit, InitialTransform, LocalTransform, NodeError, Parent, TransformSpace,
    WorldTransform,
};
use glam::{Affine3A, Mat3, Quat, Vec3};
use hecs::{Entity, World};
use smallvec::SmallVec;

/// A half turn about +Y, `(0, 1, 0, 0)`.
const HALF_TURN_Y: Quat = Quat::from_xyzw(0.0, 1.0, 0.0, 0.0);

/// Whether `entity` is alive and carries the two components every node has.
pub(crate) fn is_node(world: &World, entity: Entity) -> Result<(), NodeError> {
    let e = world
        .entity(entity)
        .map_err(|_| NodeError::NoSuchEntity(entity))?;
    if e.has::<LocalTransform>() && e.has::<WorldTransform>() {
        Ok(())
    } else {
        Err(NodeError::NotANode(entity))
    }
}

/// The parent of `entity` as the propagation pass sees it: `None` for a
/// root, and also when the `Parent` component names an entity that is dead
/// or not a node (an orphan is treated as a root).
pub(crate) fn live_parent(world: &World, entity: Entity) -> Option<Entity> {
    let parent = world.get::<&Parent>(entity).ok()?.0;
    is_node(world, parent).ok().map(|()| parent)
}

/// The current derived transform of a node, computed from the local
/// transforms of the node and its ancestors (never from the possibly stale
/// `WorldTransform` components). A dangling parent ends the chain (the node
/// is then a root, as in propagation); a hand-made cycle is cut after as
/// many steps as the world has entities.
pub(crate) fn derived(world: &World, entity: Entity) -> WorldTransform {
    let mut chain: SmallVec<[(LocalTransform, Inherit); 32]> = SmallVec::new();
    let limit = world.len() as usize + 1;
    let mut current = Some(entity);
    while let Some(e) = current {
        let Ok(r) = world.entity(e) else { break };
        let Some(local) = r.get::<&LocalTransform>() else {
            break;
        };
        if !r.has::<WorldTransform>() {
            break;
        }
        let inherit = r.get::<&Inherit>().map(|i| *i).unwrap_or_default();
        chain.push((*local, inherit));
        if chain.len() > limit {
            break;
        }
        current = r.get::<&Parent>().map(|p| p.0);
    }
    let mut links = chain.iter().rev();
    let Some((root, _)) = links.next() else {
        return WorldTransform::IDENTITY;
    };
    links.fold(WorldTransform::from(*root), |w, (local, inherit)| {
        w.compose(local, *inherit)
    })
}

/// OGRE 1.12's `Vector3::getRotationTo` (Sam Hocevar's form): the shortest
/// rotation taking direction `from` onto direction `to` (docs/SEMANTICS.md
/// §3). Neither vector needs to be unit length.
///
/// With `a = |from|·|to|` and `b = a + from·to`, the result is the
/// quaternion `(from × to, b)` normalised. For opposite vectors
/// (`b < 1e−6·a`) it is a half turn about OGRE's axis: `(−y, x, 0)` of
/// `from` when `|x| > |z|`, else `(0, −z, y)`. A zero vector gives the
/// identity.
///
/// # Examples
///
/// ```
/// use glam::{Quat, Vec3};
/// use hecs_scene_graph::rotation_arc;
///
/// let q = rotation_arc(Vec3::X, Vec3::Y);
/// assert!(q.abs_diff_eq(Quat::from_rotation_z(std::f32::consts::FRAC_PI_2), 1e-6));
/// // A half turn from +X to −X is about +Y, as in OGRE.
/// assert_eq!(rotation_arc(Vec3::X, Vec3::NEG_X), Quat::from_xyzw(0.0, 1.0, 0.0, 0.0));
/// ```
#[must_use]
pub fn rotation_arc(from: Vec3, to: Vec3) -> Quat {
    let a = (from.length_squared() * to.length_squared()).sqrt();
    let b = a + to.dot(from);
    let (axis, w) = if b < 1e-6 * a {
        let axis = if from.x.abs() > from.z.abs() {
            Vec3::new(-from.y, from.x, 0.0)
        } else {
            Vec3::new(0.0, -from.z, from.y)
        };
        (axis, 0.0)
    } else {
        (from.cross(to), b)
    };
    let q = glam::Vec4::new(axis.x, axis.y, axis.z, w);
    Quat::from_vec4(q.try_normalize().unwrap_or(glam::Vec4::W))
}

macro_rules! node_reads {
    () => {
        /// The node's entity.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::IDENTITY);
        /// assert_eq!(world.node(e)?.entity(), e);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn entity(&self) -> Entity {
            self.entity
        }

        /// The local transform.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Vec3;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::X));
        /// assert_eq!(world.node(e)?.local(), LocalTransform::from_translation(Vec3::X));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn local(&self) -> LocalTransform {
            self.get_or_default::<LocalTransform>()
        }

        /// The inherit flags (both `true` when the node has no [`Inherit`]).
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene_graph::{Inherit, LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::IDENTITY);
        /// assert_eq!(world.node(e)?.inherit(), Inherit::ALL);
        /// world.node_mut(e)?.set_inherit_scale(false);
        /// assert_eq!(world.node(e)?.inherit(), Inherit { orientation: true, scale: false });
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn inherit(&self) -> Inherit {
            self.get_or_default::<Inherit>()
        }

        /// The initial state (identity when never set).
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Vec3;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::X));
        /// // Never recorded: the identity, not the spawn transform.
        /// assert_eq!(world.node(e)?.initial_state(), LocalTransform::IDENTITY);
        /// world.node_mut(e)?.set_initial_state();
        /// assert_eq!(world.node(e)?.initial_state().translation, Vec3::X);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn initial_state(&self) -> LocalTransform {
            self.get_or_default::<InitialTransform>().0
        }

        /// The fixed yaw axis, if one is set.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Vec3;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::IDENTITY);
        /// assert_eq!(world.node(e)?.fixed_yaw_axis(), None);
        /// world.node_mut(e)?.set_fixed_yaw_axis(Some(Vec3::new(0.0, 3.0, 0.0)))?;
        /// assert_eq!(world.node(e)?.fixed_yaw_axis(), Some(Vec3::Y));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn fixed_yaw_axis(&self) -> Option<Vec3> {
            self.world
                .get::<&FixedYawAxis>(self.entity)
                .ok()
                .map(|a| a.0)
        }

        /// The parent, if the node has one that is a live node.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let root = world.spawn_node(LocalTransform::IDENTITY);
        /// let child = world.spawn_child(root, LocalTransform::IDENTITY)?;
        /// assert_eq!(world.node(child)?.parent(), Some(root));
        /// assert_eq!(world.node(root)?.parent(), None);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn parent(&self) -> Option<Entity> {
            live_parent(&*self.world, self.entity)
        }

        /// The children in insertion order.
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let root = world.spawn_node(LocalTransform::IDENTITY);
        /// let a = world.spawn_child(root, LocalTransform::IDENTITY)?;
        /// let b = world.spawn_child(root, LocalTransform::IDENTITY)?;
        /// assert_eq!(world.node(root)?.children(), vec![a, b]);
        /// assert!(world.node(a)?.children().is_empty());
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn children(&self) -> Vec<Entity> {
            self.world
                .get::<&crate::Children>(self.entity)
                .map(|c| c.to_vec())
                .unwrap_or_default()
        }

        /// The attached objects in attach order (docs/SEMANTICS.md §7).
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let node = world.spawn_node(LocalTransform::IDENTITY);
        /// let mesh = world.spawn(());
        /// let light = world.spawn(());
        /// world.attach_object(node, mesh)?;
        /// world.attach_object(node, light)?;
        /// assert_eq!(world.node(node)?.objects(), vec![mesh, light]);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn objects(&self) -> Vec<Entity> {
            crate::objects::objects_of(self.world, self.entity).to_vec()
        }

        /// The first attached object whose [`Name`](crate::Name) is `name`
        /// (OGRE's `SceneNode::getAttachedObject(name)`).
        ///
        /// # Examples
        ///
        /// ```
        /// use hecs_scene_graph::{LocalTransform, Name, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let node = world.spawn_node(LocalTransform::IDENTITY);
        /// let mesh = world.spawn((Name::from("mesh"),));
        /// world.attach_object(node, mesh)?;
        /// assert_eq!(world.node(node)?.object_named("mesh"), Some(mesh));
        /// assert_eq!(world.node(node)?.object_named("light"), None);
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn object_named(&self, name: &str) -> Option<Entity> {
            let objects = self.world.get::<&crate::Objects>(self.entity).ok()?;
            objects
                .iter()
                .copied()
                .find(|&o| self.world.get::<&crate::Name>(o).is_ok_and(|n| n.0 == name))
        }

        /// The derived transform, current even if the node or an ancestor
        /// changed since the last propagation (it walks up the ancestors).
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let parent = world.spawn_node(LocalTransform::new(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY, Vec3::splat(2.0)));
        /// let child = world.spawn_child(parent, LocalTransform::from_translation(Vec3::X))?;
        /// // No propagation has run: the value is computed from the local transforms.
        /// let w = world.node(child)?.world_transform();
        /// assert!(w.translation.abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5));
        /// assert!(w.scale.abs_diff_eq(Vec3::splat(2.0), 1e-5));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_transform(&self) -> WorldTransform {
            derived(&*self.world, self.entity)
        }

        /// The derived position.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let parent = world.spawn_node(LocalTransform::new(
        ///     Vec3::new(10.0, 0.0, 0.0),
        ///     Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        ///     Vec3::ONE,
        /// ));
        /// let child = world.spawn_child(parent, LocalTransform::from_translation(Vec3::X))?;
        /// // The parent's quarter turn about Y takes +X to −Z.
        /// assert!(world.node(child)?.world_position().abs_diff_eq(Vec3::new(10.0, 0.0, -1.0), 1e-5));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_position(&self) -> Vec3 {
            self.world_transform().translation
        }

        /// The derived orientation.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Quat;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let parent = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(0.5)));
        /// let child = world.spawn_child(parent, LocalTransform::from_rotation(Quat::from_rotation_y(0.25)))?;
        /// let derived = world.node(child)?.world_rotation();
        /// assert!(derived.abs_diff_eq(Quat::from_rotation_y(0.75), 1e-6));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_rotation(&self) -> Quat {
            self.world_transform().rotation
        }

        /// The derived scale.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Vec3;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let parent = world.spawn_node(LocalTransform::from_scale(Vec3::splat(2.0)));
        /// let child = world.spawn_child(parent, LocalTransform::from_scale(Vec3::new(1.0, 3.0, 1.0)))?;
        /// assert_eq!(world.node(child)?.world_scale(), Vec3::new(2.0, 6.0, 2.0));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_scale(&self) -> Vec3 {
            self.world_transform().scale
        }

        /// The world matrix `T(Dp) · R(Dq) · S(Ds)`.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::new(Vec3::new(1.0, 2.0, 3.0), Quat::IDENTITY, Vec3::splat(2.0)));
        /// let m = world.node(e)?.world_matrix();
        /// assert!(m.transform_point3(Vec3::X).abs_diff_eq(Vec3::new(3.0, 2.0, 3.0), 1e-5));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_matrix(&self) -> Affine3A {
            self.world_transform().matrix()
        }

        /// Local → world position: `Dp + Dq * (Ds ∘ l)`.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::new(
        ///     Vec3::new(10.0, 0.0, 0.0),
        ///     Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        ///     Vec3::splat(2.0),
        /// ));
        /// let p = world.node(e)?.local_to_world_position(Vec3::Z);
        /// assert!(p.abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn local_to_world_position(&self, local: Vec3) -> Vec3 {
            self.world_transform().transform_point(local)
        }

        /// World → local position: `Dq⁻¹ * (w − Dp) ⊘ Ds`. Axes of zero
        /// derived scale give non-finite components.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::new(
        ///     Vec3::new(10.0, 0.0, 0.0),
        ///     Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
        ///     Vec3::splat(2.0),
        /// ));
        /// let p = world.node(e)?.world_to_local_position(Vec3::new(12.0, 0.0, 0.0));
        /// assert!(p.abs_diff_eq(Vec3::Z, 1e-5));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_to_local_position(&self, world: Vec3) -> Vec3 {
            self.world_transform().inverse_transform_point(world)
        }

        /// Local → world direction: `Dq * d`, or `Dq * (Ds ∘ d)` when
        /// `use_scale`.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let rotation = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        /// let e = world.spawn_node(LocalTransform::new(Vec3::ZERO, rotation, Vec3::splat(2.0)));
        /// let node = world.node(e)?;
        /// assert!(node.local_to_world_direction(Vec3::Z, false).abs_diff_eq(Vec3::X, 1e-6));
        /// assert!(node.local_to_world_direction(Vec3::Z, true).abs_diff_eq(Vec3::new(2.0, 0.0, 0.0), 1e-5));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn local_to_world_direction(&self, direction: Vec3, use_scale: bool) -> Vec3 {
            let w = self.world_transform();
            if use_scale {
                w.rotation * (w.scale * direction)
            } else {
                w.rotation * direction
            }
        }

        /// World → local direction: `Dq⁻¹ * d`, or `(Dq⁻¹ * d) ⊘ Ds` when
        /// `use_scale`.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::{Quat, Vec3};
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let rotation = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
        /// let e = world.spawn_node(LocalTransform::new(Vec3::ZERO, rotation, Vec3::splat(2.0)));
        /// let node = world.node(e)?;
        /// assert!(node.world_to_local_direction(Vec3::X, false).abs_diff_eq(Vec3::Z, 1e-6));
        /// assert!(node.world_to_local_direction(Vec3::X, true).abs_diff_eq(Vec3::new(0.0, 0.0, 0.5), 1e-6));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_to_local_direction(&self, direction: Vec3, use_scale: bool) -> Vec3 {
            let w = self.world_transform();
            let d = w.rotation.inverse() * direction;
            if use_scale { d / w.scale } else { d }
        }

        /// Local → world orientation: `Dq * r`.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Quat;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(0.5)));
        /// let r = world.node(e)?.local_to_world_orientation(Quat::from_rotation_x(0.3));
        /// assert!(r.abs_diff_eq(Quat::from_rotation_y(0.5) * Quat::from_rotation_x(0.3), 1e-6));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn local_to_world_orientation(&self, rotation: Quat) -> Quat {
            self.world_rotation() * rotation
        }

        /// World → local orientation: `Dq⁻¹ * r`.
        ///
        /// # Examples
        ///
        /// ```
        /// use glam::Quat;
        /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
        ///
        /// let mut world = hecs::World::new();
        /// let e = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(0.5)));
        /// let r = world.node(e)?.world_to_local_orientation(Quat::from_rotation_y(0.75));
        /// assert!(r.abs_diff_eq(Quat::from_rotation_y(0.25), 1e-6));
        /// # Ok::<(), Box<dyn std::error::Error>>(())
        /// ```
        #[must_use]
        pub fn world_to_local_orientation(&self, rotation: Quat) -> Quat {
            self.world_rotation().inverse() * rotation
        }

        fn get_or_default<T: hecs::Component + Copy + Default>(&self) -> T {
            self.world
                .get::<&T>(self.entity)
                .map(|c| *c)
                .unwrap_or_default()
        }
    };
}

/// Read access to one scene node: its local state, hierarchy links,
/// always-current derived transform and OGRE's space conversions.
///
/// Made by [`SceneGraphExt::node`](crate::SceneGraphExt::node), which
/// checks that the entity is a live node.
///
/// # Panics
///
/// Like `hecs::World::get`, a read panics if the component it reads is
/// mutably borrowed elsewhere at the same time (through `World::get` with
/// `&mut` or a live `QueryBorrow`).
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
///
/// let mut world = hecs::World::new();
/// let root = world.spawn_node(LocalTransform::from_translation(Vec3::X));
/// let child = world.spawn_child(root, LocalTransform::from_translation(Vec3::Y))?;
/// let node = world.node(child)?;
/// assert_eq!(node.parent(), Some(root));
/// assert!(node.world_position().abs_diff_eq(Vec3::new(1.0, 1.0, 0.0), 1e-6));
/// let plain = world.spawn(());
/// assert!(world.node(plain).is_err()); // not a node
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy)]
pub struct NodeRef<'w> {
    world: &'w World,
    entity: Entity,
}

impl std::fmt::Debug for NodeRef<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeRef")
            .field("entity", &self.entity)
            .field("local", &self.local())
            .finish()
    }
}

impl<'w> NodeRef<'w> {
    pub(crate) fn new(world: &'w World, entity: Entity) -> Result<Self, NodeError> {
        is_node(world, entity)?;
        Ok(Self { world, entity })
    }

    node_reads!();
}

/// A handle to edit one scene node with OGRE's operations (docs/SEMANTICS.md §3).
///
/// Made by [`SceneGraphExt::node_mut`](crate::SceneGraphExt::node_mut). It
/// has every read of [`NodeRef`]; every edit writes the node's
/// [`LocalTransform`] (or its [`Inherit`], [`InitialTransform`] or
/// [`FixedYawAxis`]) and is seen by the next propagation. Derived values
/// read through the handle are current right after an edit.
///
/// Every edit validates its arguments first: a NaN or infinite component, a
/// zero-length rotation or axis, or a world-space position that a
/// zero-scaled parent cannot express is refused with a [`NodeError`], and
/// the node is left unchanged.
///
/// # Examples
///
/// ```
/// use glam::{Quat, Vec3};
/// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
///
/// let mut world = hecs::World::new();
/// let parent = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
/// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
///
/// let mut node = world.node_mut(child)?;
/// node.translate(Vec3::new(0.0, 0.0, -4.0), TransformSpace::World)?;
/// node.yaw(std::f32::consts::FRAC_PI_2, TransformSpace::Local)?;
/// assert!(node.world_position().abs_diff_eq(Vec3::new(10.0, 0.0, -4.0), 1e-6));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct NodeMut<'w> {
    world: &'w mut World,
    entity: Entity,
}

impl std::fmt::Debug for NodeMut<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NodeMut")
            .field("entity", &self.entity)
            .field("local", &self.local())
            .finish()
    }
}

impl<'w> NodeMut<'w> {
    pub(crate) fn new(world: &'w mut World, entity: Entity) -> Result<Self, NodeError> {
        is_node(world, entity)?;
        Ok(Self { world, entity })
    }

    node_reads!();

    /// A read-only view of the same node.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_position(Vec3::Y)?;
    /// let view = node.as_ref();
    /// assert_eq!(view.local().translation, Vec3::Y);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn as_ref(&self) -> NodeRef<'_> {
        NodeRef {
            world: self.world,
            entity: self.entity,
        }
    }

    fn finite_vec(&self, v: Vec3, argument: &'static str) -> Result<Vec3, NodeError> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(NodeError::NonFinite {
                node: self.entity,
                argument,
            })
        }
    }

    fn unit_vec(&self, v: Vec3, argument: &'static str) -> Result<Vec3, NodeError> {
        self.finite_vec(v, argument)?
            .try_normalize()
            .ok_or(NodeError::ZeroLength {
                node: self.entity,
                argument,
            })
    }

    fn unit_quat(&self, q: Quat, argument: &'static str) -> Result<Quat, NodeError> {
        if !q.is_finite() {
            return Err(NodeError::NonFinite {
                node: self.entity,
                argument,
            });
        }
        let len = q.length();
        if !(len > 0.0 && len.is_finite()) {
            return Err(NodeError::ZeroLength {
                node: self.entity,
                argument,
            });
        }
        Ok(q / len)
    }

    fn finite_angle(&self, angle: f32) -> Result<f32, NodeError> {
        if angle.is_finite() {
            Ok(angle)
        } else {
            Err(NodeError::NonFinite {
                node: self.entity,
                argument: "angle",
            })
        }
    }

    fn edit_local(&mut self, f: impl FnOnce(&mut LocalTransform)) {
        if let Ok(mut local) = self.world.get::<&mut LocalTransform>(self.entity) {
            f(&mut local);
        }
        crate::mark_changed(self.world, self.entity);
    }

    fn parent_world(&self) -> Option<(Entity, WorldTransform)> {
        live_parent(self.world, self.entity).map(|p| (p, derived(self.world, p)))
    }

    /// Replaces the local transform (its rotation is normalised).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`] or [`NodeError::ZeroLength`] (rotation).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_local(LocalTransform::from_rotation(Quat::from_xyzw(0.0, 2.0, 0.0, 0.0)))?;
    /// assert_eq!(node.local().rotation, Quat::from_xyzw(0.0, 1.0, 0.0, 0.0));
    /// // A refused edit leaves the node unchanged.
    /// assert!(node.set_local(LocalTransform::from_translation(Vec3::NAN)).is_err());
    /// assert_eq!(node.local().translation, Vec3::ZERO);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_local(&mut self, local: LocalTransform) -> Result<(), NodeError> {
        let translation = self.finite_vec(local.translation, "translation")?;
        let rotation = self.unit_quat(local.rotation, "rotation")?;
        let scale = self.finite_vec(local.scale, "scale")?;
        self.edit_local(|l| *l = LocalTransform::new(translation, rotation, scale));
        Ok(())
    }

    /// Sets the local position.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_position(Vec3::new(1.0, 2.0, 3.0))?;
    /// assert_eq!(node.local().translation, Vec3::new(1.0, 2.0, 3.0));
    /// assert!(node.set_position(Vec3::splat(f32::INFINITY)).is_err());
    /// assert_eq!(node.local().translation, Vec3::new(1.0, 2.0, 3.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_position(&mut self, position: Vec3) -> Result<(), NodeError> {
        let p = self.finite_vec(position, "position")?;
        self.edit_local(|l| l.translation = p);
        Ok(())
    }

    /// Sets the local orientation (normalised).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`] or [`NodeError::ZeroLength`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_graph::{LocalTransform, NodeError, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_rotation(Quat::from_rotation_y(0.5) * 3.0)?; // normalised
    /// assert!(node.local().rotation.abs_diff_eq(Quat::from_rotation_y(0.5), 1e-6));
    /// let zero = Quat::from_xyzw(0.0, 0.0, 0.0, 0.0);
    /// assert!(matches!(node.set_rotation(zero), Err(NodeError::ZeroLength { .. })));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_rotation(&mut self, rotation: Quat) -> Result<(), NodeError> {
        let q = self.unit_quat(rotation, "rotation")?;
        self.edit_local(|l| l.rotation = q);
        Ok(())
    }

    /// Sets the local scale.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_scale(Vec3::new(1.0, 2.0, 3.0))?;
    /// assert_eq!(node.local().scale, Vec3::new(1.0, 2.0, 3.0));
    /// assert!(node.set_scale(Vec3::NAN).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_scale(&mut self, scale: Vec3) -> Result<(), NodeError> {
        let s = self.finite_vec(scale, "scale")?;
        self.edit_local(|l| l.scale = s);
        Ok(())
    }

    /// Moves the node by `d` given in `space` (docs/SEMANTICS.md §3):
    /// `Local`: `p += q * d`; `Parent`: `p += d`; `World`:
    /// `p += (Pq⁻¹ * d) ⊘ Ps` (a root: `p += d`), which moves the derived
    /// position by exactly `d`.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`]; [`NodeError::SingularScale`] in `World`
    /// space when the parent's derived scale has a zero component.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let quarter_y = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    /// let e = world.spawn_node(LocalTransform::from_rotation(quarter_y));
    /// let mut node = world.node_mut(e)?;
    /// // Along the node's own +Z, which its quarter turn points along +X.
    /// node.translate(Vec3::Z, TransformSpace::Local)?;
    /// assert!(node.local().translation.abs_diff_eq(Vec3::X, 1e-6));
    /// node.translate(Vec3::Z, TransformSpace::Parent)?;
    /// assert!(node.local().translation.abs_diff_eq(Vec3::new(1.0, 0.0, 1.0), 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn translate(&mut self, d: Vec3, space: TransformSpace) -> Result<(), NodeError> {
        let d = self.finite_vec(d, "d")?;
        let local = self.local();
        let delta = match space {
            TransformSpace::Local => local.rotation * d,
            TransformSpace::Parent => d,
            TransformSpace::World => match self.parent_world() {
                None => d,
                Some((parent, pw)) => {
                    let delta = (pw.rotation.inverse() * d) / pw.scale;
                    if !delta.is_finite() {
                        return Err(NodeError::SingularScale {
                            node: self.entity,
                            parent,
                        });
                    }
                    delta
                }
            },
        };
        self.edit_local(|l| l.translation += delta);
        Ok(())
    }

    /// Rotates the node by `r` given in `space` (docs/SEMANTICS.md §3), then
    /// normalises: `Local`: `q = q * r`; `Parent`: `q = r * q`; `World`:
    /// `q = q * Dq⁻¹ * r * Dq`.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`] or [`NodeError::ZeroLength`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(0.5)));
    /// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
    /// let mut node = world.node_mut(child)?;
    /// node.rotate(Quat::from_rotation_x(0.3), TransformSpace::World)?;
    /// // A world-space rotate makes the derived orientation `r * Dq`.
    /// let expected = Quat::from_rotation_x(0.3) * Quat::from_rotation_y(0.5);
    /// assert!(node.world_rotation().abs_diff_eq(expected, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn rotate(&mut self, r: Quat, space: TransformSpace) -> Result<(), NodeError> {
        let r = self.unit_quat(r, "rotation")?;
        let q = self.local().rotation;
        let new = match space {
            TransformSpace::Local => q * r,
            TransformSpace::Parent => r * q,
            TransformSpace::World => {
                let dq = self.world_rotation();
                q * dq.inverse() * r * dq
            }
        };
        self.edit_local(|l| l.rotation = new.normalize());
        Ok(())
    }

    /// Rotates by `angle` radians about `axis` (normalised) in `space`.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`]; [`NodeError::ZeroLength`] for a zero axis.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{LocalTransform, NodeError, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.rotate_axis(Vec3::new(0.0, 0.0, 2.0), 0.4, TransformSpace::Local)?;
    /// assert!(node.local().rotation.abs_diff_eq(Quat::from_rotation_z(0.4), 1e-6));
    /// let refused = node.rotate_axis(Vec3::ZERO, 0.4, TransformSpace::Local);
    /// assert!(matches!(refused, Err(NodeError::ZeroLength { .. })));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn rotate_axis(
        &mut self,
        axis: Vec3,
        angle: f32,
        space: TransformSpace,
    ) -> Result<(), NodeError> {
        let axis = self.unit_vec(axis, "axis")?;
        let angle = self.finite_angle(angle)?;
        self.rotate(Quat::from_axis_angle(axis, angle), space)
    }

    /// Rotates by `angle` radians about Y in `space`; with a
    /// [fixed yaw axis](Self::set_fixed_yaw_axis), about that axis in
    /// `space` instead (OGRE 1.12 `SceneNode::yaw` is
    /// `rotate(fixed_axis, angle, space)`; docs/SEMANTICS.md §3).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let n = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_z(0.3)));
    /// let mut node = world.node_mut(n)?;
    /// node.set_fixed_yaw_axis(Some(Vec3::Y))?;
    /// node.yaw(0.5, TransformSpace::Local)?;
    /// // About the fixed axis in local space: Rz(0.3) * Ry(0.5).
    /// let expected = Quat::from_rotation_z(0.3) * Quat::from_rotation_y(0.5);
    /// assert!(node.local().rotation.abs_diff_eq(expected, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    pub fn yaw(&mut self, angle: f32, space: TransformSpace) -> Result<(), NodeError> {
        let axis = self.fixed_yaw_axis().unwrap_or(Vec3::Y);
        self.rotate_axis(axis, angle, space)
    }

    /// Rotates by `angle` radians about X in `space`.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.pitch(std::f32::consts::FRAC_PI_2, TransformSpace::Local)?;
    /// // A quarter turn about X lifts the forward axis −Z to +Y.
    /// let forward = node.local().rotation * Vec3::NEG_Z;
    /// assert!(forward.abs_diff_eq(Vec3::Y, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn pitch(&mut self, angle: f32, space: TransformSpace) -> Result<(), NodeError> {
        self.rotate_axis(Vec3::X, angle, space)
    }

    /// Rotates by `angle` radians about Z in `space`.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.roll(std::f32::consts::FRAC_PI_2, TransformSpace::Local)?;
    /// // A quarter turn about Z takes +X to +Y.
    /// assert!((node.local().rotation * Vec3::X).abs_diff_eq(Vec3::Y, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn roll(&mut self, angle: f32, space: TransformSpace) -> Result<(), NodeError> {
        self.rotate_axis(Vec3::Z, angle, space)
    }

    /// Scales the node: `s = s ∘ v` (the same in every space).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::from_scale(Vec3::new(1.0, 2.0, 1.0)));
    /// let mut node = world.node_mut(e)?;
    /// node.scale(Vec3::splat(2.0))?;
    /// assert_eq!(node.local().scale, Vec3::new(2.0, 4.0, 2.0));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn scale(&mut self, v: Vec3) -> Result<(), NodeError> {
        let v = self.finite_vec(v, "scale")?;
        self.edit_local(|l| l.scale *= v);
        Ok(())
    }

    /// Turns the node so that its `-Z` axis points along `v` given in
    /// `space`; see [`set_direction_with`](Self::set_direction_with).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_direction(Vec3::new(3.0, 0.0, 0.0), TransformSpace::World)?;
    /// assert!((node.world_rotation() * Vec3::NEG_Z).abs_diff_eq(Vec3::X, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_direction(&mut self, v: Vec3, space: TransformSpace) -> Result<(), NodeError> {
        self.set_direction_with(v, space, Vec3::NEG_Z)
    }

    /// Turns the node so that its `local_dir` axis points along `v` given in
    /// `space` (docs/SEMANTICS.md §3, OGRE's `SceneNode::setDirection`). A zero `v`
    /// does nothing.
    ///
    /// Without a fixed yaw axis the shortest arc is used, which keeps the
    /// current roll (a half turn is made about local Y). With a fixed yaw
    /// axis the node's Y stays in the plane of that axis and the target; if
    /// the target is parallel to the yaw axis no such plane exists and the
    /// shortest arc is used instead (OGRE produces NaNs there).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`]; [`NodeError::ZeroLength`] for a zero
    /// `local_dir`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_direction_with(Vec3::Y, TransformSpace::World, Vec3::X)?;
    /// assert!((node.world_rotation() * Vec3::X).abs_diff_eq(Vec3::Y, 1e-6));
    /// let before = node.local().rotation;
    /// node.set_direction_with(Vec3::ZERO, TransformSpace::World, Vec3::X)?; // does nothing
    /// assert_eq!(node.local().rotation, before);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_direction_with(
        &mut self,
        v: Vec3,
        space: TransformSpace,
        local_dir: Vec3,
    ) -> Result<(), NodeError> {
        let v = self.finite_vec(v, "v")?;
        let local_dir = self.unit_vec(local_dir, "local_dir")?;
        if v == Vec3::ZERO {
            return Ok(());
        }
        let q = self.local().rotation;
        let mut t = v.normalize();
        match space {
            TransformSpace::Local => t = q * t,
            TransformSpace::Parent => {}
            TransformSpace::World => {
                if let Some((_, pw)) = self.parent_world().filter(|_| self.inherit().orientation) {
                    t = pw.rotation.inverse() * t;
                }
            }
        }
        let fixed = self.fixed_yaw_axis().and_then(|yaw| {
            let x = yaw.cross(t).try_normalize()?;
            let y = t.cross(x).normalize();
            let basis = Quat::from_mat3(&Mat3::from_cols(x, y, t));
            Some(if local_dir == Vec3::NEG_Z {
                basis * HALF_TURN_Y
            } else {
                basis * rotation_arc(local_dir, Vec3::Z)
            })
        });
        let new = fixed.unwrap_or_else(|| {
            let current = q * local_dir;
            if (current + t).length_squared() < 5e-5 {
                q * HALF_TURN_Y
            } else {
                rotation_arc(current, t) * q
            }
        });
        self.edit_local(|l| l.rotation = new.normalize());
        Ok(())
    }

    /// Turns the node's `-Z` axis towards the point `target` given in
    /// `space`; see [`look_at_with`](Self::look_at_with).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::new(5.0, 0.0, 0.0)));
    /// let mut node = world.node_mut(e)?;
    /// node.look_at(Vec3::ZERO, TransformSpace::World)?;
    /// // From (5, 0, 0) the origin lies along −X.
    /// assert!((node.world_rotation() * Vec3::NEG_Z).abs_diff_eq(Vec3::NEG_X, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn look_at(&mut self, target: Vec3, space: TransformSpace) -> Result<(), NodeError> {
        self.look_at_with(target, space, Vec3::NEG_Z)
    }

    /// Turns the node's `local_dir` axis towards the point `target` given in
    /// `space`: [`set_direction_with`](Self::set_direction_with) of
    /// `target − origin`, where the origin is the derived position (`World`),
    /// the local position (`Parent`) or zero (`Local`).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`]; [`NodeError::ZeroLength`] for a zero
    /// `local_dir`.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt, TransformSpace};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, -2.0)));
    /// let mut node = world.node_mut(e)?;
    /// node.look_at_with(Vec3::new(0.0, 0.0, 3.0), TransformSpace::World, Vec3::Y)?;
    /// // The node's +Y now points at the target, along +Z.
    /// assert!((node.world_rotation() * Vec3::Y).abs_diff_eq(Vec3::Z, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn look_at_with(
        &mut self,
        target: Vec3,
        space: TransformSpace,
        local_dir: Vec3,
    ) -> Result<(), NodeError> {
        let target = self.finite_vec(target, "target")?;
        let origin = match space {
            TransformSpace::World => self.world_position(),
            TransformSpace::Parent => self.local().translation,
            TransformSpace::Local => Vec3::ZERO,
        };
        self.set_direction_with(target - origin, space, local_dir)
    }

    /// Sets the local position so that the derived position is `position`:
    /// `p = parent.world_to_local_position(w)`; on a root `p = w`.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`]; [`NodeError::SingularScale`] when the
    /// parent's derived scale has a zero component.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::new(Vec3::new(10.0, 0.0, 0.0), Quat::IDENTITY, Vec3::splat(2.0)));
    /// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
    /// let mut node = world.node_mut(child)?;
    /// node.set_world_position(Vec3::new(12.0, 0.0, 0.0))?;
    /// assert!(node.local().translation.abs_diff_eq(Vec3::X, 1e-6));
    /// assert!(node.world_position().abs_diff_eq(Vec3::new(12.0, 0.0, 0.0), 1e-5));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_world_position(&mut self, position: Vec3) -> Result<(), NodeError> {
        let w = self.finite_vec(position, "position")?;
        let p = match self.parent_world() {
            None => w,
            Some((parent, pw)) => {
                let p = pw.inverse_transform_point(w);
                if !p.is_finite() {
                    return Err(NodeError::SingularScale {
                        node: self.entity,
                        parent,
                    });
                }
                p
            }
        };
        self.edit_local(|l| l.translation = p);
        Ok(())
    }

    /// Sets the local orientation to `parent.world_to_local_orientation(r)`
    /// (`r` normalised); on a root `q = r`. As in OGRE this does not look
    /// at the node's own inherit flag: on a node that does not inherit
    /// orientation, use [`set_rotation`](Self::set_rotation).
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`] or [`NodeError::ZeroLength`].
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(0.5)));
    /// let child = world.spawn_child(parent, LocalTransform::IDENTITY)?;
    /// let mut node = world.node_mut(child)?;
    /// node.set_world_rotation(Quat::from_rotation_y(0.75))?;
    /// assert!(node.local().rotation.abs_diff_eq(Quat::from_rotation_y(0.25), 1e-6));
    /// assert!(node.world_rotation().abs_diff_eq(Quat::from_rotation_y(0.75), 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_world_rotation(&mut self, rotation: Quat) -> Result<(), NodeError> {
        let r = self.unit_quat(rotation, "rotation")?;
        let q = match self.parent_world() {
            None => r,
            Some((_, pw)) => (pw.rotation.inverse() * r).normalize(),
        };
        self.edit_local(|l| l.rotation = q);
        Ok(())
    }

    /// Sets both inherit flags.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{Quat, Vec3};
    /// use hecs_scene_graph::{Inherit, LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::new(Vec3::ZERO, Quat::from_rotation_y(0.5), Vec3::splat(2.0)));
    /// let child = world.spawn_child(parent, LocalTransform::from_translation(Vec3::Y))?;
    /// let mut node = world.node_mut(child)?;
    /// node.set_inherit(Inherit::NONE);
    /// assert_eq!(node.world_rotation(), Quat::IDENTITY);
    /// assert_eq!(node.world_scale(), Vec3::ONE);
    /// // The position still goes through the parent's full transform.
    /// assert!(node.world_position().abs_diff_eq(Vec3::new(0.0, 2.0, 0.0), 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_inherit(&mut self, inherit: Inherit) {
        let _ = self.world.insert_one(self.entity, inherit);
        crate::mark_changed(self.world, self.entity);
    }

    /// Sets whether the node inherits its parent's orientation.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Quat;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::from_rotation(Quat::from_rotation_y(0.5)));
    /// let child = world.spawn_child(parent, LocalTransform::from_rotation(Quat::from_rotation_x(0.3)))?;
    /// let mut node = world.node_mut(child)?;
    /// node.set_inherit_orientation(false);
    /// assert!(node.world_rotation().abs_diff_eq(Quat::from_rotation_x(0.3), 1e-6));
    /// assert!(!node.inherit().orientation);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_inherit_orientation(&mut self, on: bool) {
        let inherit = self.inherit();
        self.set_inherit(Inherit {
            orientation: on,
            ..inherit
        });
    }

    /// Sets whether the node inherits its parent's scale.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let parent = world.spawn_node(LocalTransform::from_scale(Vec3::splat(2.0)));
    /// let child = world.spawn_child(parent, LocalTransform::from_translation(Vec3::X))?;
    /// let mut node = world.node_mut(child)?;
    /// node.set_inherit_scale(false);
    /// assert_eq!(node.world_scale(), Vec3::ONE);
    /// assert!(node.world_position().abs_diff_eq(Vec3::new(2.0, 0.0, 0.0), 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_inherit_scale(&mut self, on: bool) {
        let inherit = self.inherit();
        self.set_inherit(Inherit {
            scale: on,
            ..inherit
        });
    }

    /// Sets (`Some`) or clears (`None`) the fixed yaw axis, in parent space.
    ///
    /// # Errors
    ///
    /// [`NodeError::NonFinite`] or [`NodeError::ZeroLength`] for the axis.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::IDENTITY);
    /// let mut node = world.node_mut(e)?;
    /// node.set_fixed_yaw_axis(Some(Vec3::new(0.0, 0.0, 5.0)))?;
    /// assert_eq!(node.fixed_yaw_axis(), Some(Vec3::Z)); // normalised
    /// assert!(node.set_fixed_yaw_axis(Some(Vec3::ZERO)).is_err());
    /// node.set_fixed_yaw_axis(None)?;
    /// assert_eq!(node.fixed_yaw_axis(), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_fixed_yaw_axis(&mut self, axis: Option<Vec3>) -> Result<(), NodeError> {
        match axis {
            Some(axis) => {
                let axis = self.unit_vec(axis, "axis")?;
                let _ = self.world.insert_one(self.entity, FixedYawAxis(axis));
            }
            None => {
                let _ = self.world.remove_one::<FixedYawAxis>(self.entity);
            }
        }
        Ok(())
    }

    /// Makes the node face `target` every frame (OGRE's
    /// `SceneNode::setAutoTracking`; docs/SEMANTICS.md §7): after
    /// propagation, [`track_targets`](crate::track_targets) turns
    /// `local_direction` (normalised; OGRE's default is `−Z`) towards the
    /// target's derived position plus `offset` (world space). `None`
    /// switches tracking off.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let mut cache = TransformCache::new();
    /// let camera = world.spawn_node(LocalTransform::IDENTITY);
    /// let ship = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    /// world.node_mut(camera)?.set_auto_tracking(Some(ship), Vec3::NEG_Z, Vec3::ZERO)?;
    ///
    /// propagate_transforms(&mut world, &mut cache);
    /// track_targets(&mut world, &mut cache);
    /// let forward = world.get::<&WorldTransform>(camera)?.rotation * Vec3::NEG_Z;
    /// assert!(forward.abs_diff_eq(Vec3::X, 1e-6));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    ///
    /// [`NodeError::NoSuchEntity`] or [`NodeError::NotANode`] for the
    /// target; [`NodeError::TracksItself`]; [`NodeError::NonFinite`] or
    /// [`NodeError::ZeroLength`] for `local_direction`, `NonFinite` for
    /// `offset`.
    pub fn set_auto_tracking(
        &mut self,
        target: Option<Entity>,
        local_direction: Vec3,
        offset: Vec3,
    ) -> Result<(), NodeError> {
        match target {
            Some(target) => {
                let track = crate::track::checked(
                    self.world,
                    self.entity,
                    target,
                    local_direction,
                    offset,
                )?;
                let _ = self.world.insert_one(self.entity, track);
            }
            None => {
                let _ = self.world.remove_one::<crate::AutoTrack>(self.entity);
            }
        }
        Ok(())
    }

    /// Records the current local transform as the initial state.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let mut node = world.node_mut(e)?;
    /// node.set_initial_state();
    /// assert_eq!(node.initial_state(), LocalTransform::from_translation(Vec3::X));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn set_initial_state(&mut self) {
        let local = self.local();
        let _ = self.world.insert_one(self.entity, InitialTransform(local));
    }

    /// Restores the local transform recorded by
    /// [`set_initial_state`](Self::set_initial_state) (identity if never
    /// recorded).
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::{LocalTransform, SceneGraphExt};
    ///
    /// let mut world = hecs::World::new();
    /// let e = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    /// let mut node = world.node_mut(e)?;
    /// node.set_initial_state();
    /// node.set_position(Vec3::new(5.0, 5.0, 5.0))?;
    /// node.reset_to_initial_state();
    /// assert_eq!(node.local().translation, Vec3::X);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn reset_to_initial_state(&mut self) {
        let initial = self.initial_state();
        self.edit_local(|l| *l = initial);
    }
}
