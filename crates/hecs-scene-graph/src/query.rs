//! Box, sphere, ray and frustum queries over the world bounds
//! (docs/SEMANTICS.md §7): one depth-first walk that skips every subtree
//! whose node box is out of reach.

use crate::aabb::Bounds;
use crate::frustum::Meets;
use crate::{Aabb, BoundsCache, Frustum, TransformCache, WorldTransform};
use glam::{Affine3A, Vec3};
use hecs::Entity;
use std::fmt;

/// Which objects a query keeps: those whose query mask shares a bit with
/// `mask`, and, with `visible_only`, only visible ones.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::IDENTITY);
/// let ghost = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?), Visible(false)));
/// world.attach_object(node, ghost)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// let (area, mut hits) = (Aabb::new(Vec3::ZERO, Vec3::ONE)?, Vec::new());
/// bounds.query_box(&area, QueryFilter::ALL, &mut hits);
/// assert_eq!(hits.len(), 1); // hidden objects are found...
/// bounds.query_box(&area, QueryFilter { visible_only: true, ..QueryFilter::ALL }, &mut hits);
/// assert!(hits.is_empty()); // ...unless asked not to
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QueryFilter {
    /// Kept: objects with `query_mask & mask != 0`.
    pub mask: u32,
    /// Keep only visible objects (the frustum query always does).
    pub visible_only: bool,
}

impl QueryFilter {
    /// Every object, hidden ones included (OGRE's scene queries' default).
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::QueryFilter;
    ///
    /// assert_eq!(QueryFilter::ALL, QueryFilter::default());
    /// assert_eq!(QueryFilter::ALL.mask, u32::MAX);
    /// assert!(!QueryFilter::ALL.visible_only);
    /// ```
    pub const ALL: Self = Self {
        mask: u32::MAX,
        visible_only: false,
    };

    /// Objects whose query mask shares a bit with `mask`.
    ///
    /// # Examples
    ///
    /// ```
    /// use hecs_scene_graph::QueryFilter;
    ///
    /// let filter = QueryFilter::with_mask(0b0100);
    /// assert_eq!(filter, QueryFilter { mask: 0b0100, visible_only: false });
    /// ```
    #[must_use]
    pub fn with_mask(mask: u32) -> Self {
        Self { mask, ..Self::ALL }
    }
}

impl Default for QueryFilter {
    fn default() -> Self {
        Self::ALL
    }
}

/// An object a box or sphere query found, and its node.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(3.0, 0.0, 0.0)));
/// let rock = world.spawn((LocalBounds(Aabb::from_center(Vec3::ZERO, Vec3::splat(0.5))?),));
/// world.attach_object(node, rock)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// let mut hits = Vec::new();
/// bounds.query_sphere(Vec3::ZERO, 3.0, QueryFilter::ALL, &mut hits)?;
/// assert_eq!(hits, vec![QueryHit { object: rock, node }]);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct QueryHit {
    /// The object.
    pub object: Entity,
    /// The node it is attached to.
    pub node: Entity,
}

/// An object a ray query found: where the ray enters its world box.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, -10.0)));
/// let wall = world.spawn((LocalBounds(Aabb::from_center(Vec3::ZERO, Vec3::ONE)?),));
/// world.attach_object(node, wall)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// let mut hits = Vec::new();
/// bounds.query_ray(Vec3::ZERO, Vec3::NEG_Z, QueryFilter::ALL, &mut hits)?;
/// assert_eq!((hits[0].object, hits[0].node, hits[0].distance), (wall, node, 9.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// The object.
    pub object: Entity,
    /// The node it is attached to.
    pub node: Entity,
    /// Distance along the normalised direction (0 when the origin is in
    /// the box).
    pub distance: f32,
    /// Position in the depth-first order, to break ties.
    order: u32,
}

/// One entry of the render list: a visible object and its world matrix
/// (its node's, OGRE's `_getParentNodeFullTransform`).
///
/// # Examples
///
/// ```
/// use glam::{camera::rh::{proj::directx::perspective, view::look_at_mat4}, Vec3};
/// use hecs_scene_graph::*;
///
/// let mut world = hecs::World::new();
/// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
/// let node = world.spawn_node(LocalTransform::from_translation(Vec3::Y));
/// let mesh = world.spawn((LocalBounds(Aabb::from_center(Vec3::ZERO, Vec3::ONE)?),));
/// world.attach_object(node, mesh)?;
/// propagate_transforms(&mut world, &mut cache);
/// update_bounds(&world, &cache, &mut bounds);
/// let view = look_at_mat4(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
/// let frustum = Frustum::from_view_projection(perspective(1.0, 1.0, 0.1, 100.0) * view)?;
/// let mut list = Vec::new();
/// bounds.query_frustum(&cache, &frustum, u32::MAX, &mut list)?;
/// assert_eq!((list[0].object, list[0].node, list[0].world.translation), (mesh, node, Vec3::Y.into()));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderItem {
    /// The object.
    pub object: Entity,
    /// The node it is attached to.
    pub node: Entity,
    /// `T(Dp) · R(Dq) · S(Ds)` of the node.
    pub world: Affine3A,
}

/// Why a query was refused.
///
/// # Examples
///
/// ```
/// use glam::Vec3;
/// use hecs_scene_graph::{BoundsCache, QueryError, QueryFilter};
///
/// let bounds = BoundsCache::new();
/// let mut hits = Vec::new();
/// let negative = bounds.query_sphere(Vec3::ZERO, -1.0, QueryFilter::ALL, &mut hits);
/// assert_eq!(negative, Err(QueryError::NegativeRadius(-1.0)));
/// let zero = bounds.query_ray(Vec3::ZERO, Vec3::ZERO, QueryFilter::ALL, &mut Vec::new());
/// assert_eq!(zero, Err(QueryError::ZeroDirection));
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum QueryError {
    /// An argument has a NaN or infinite component.
    NonFinite(&'static str),
    /// A sphere's radius is negative.
    NegativeRadius(f32),
    /// A ray's direction has zero length.
    ZeroDirection,
    /// The transform cache ran a propagation pass the bounds have not
    /// seen (or is not the cache they were computed from): run
    /// [`update_bounds`](crate::update_bounds) first.
    Stale,
}

impl fmt::Display for QueryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite(what) => write!(f, "the query's {what} is not finite"),
            Self::NegativeRadius(r) => write!(f, "the sphere's radius {r} is negative"),
            Self::ZeroDirection => write!(f, "the ray's direction has zero length"),
            Self::Stale => write!(
                f,
                "the world bounds are older than the transforms' last propagation pass: run update_bounds first"
            ),
        }
    }
}

impl std::error::Error for QueryError {}

impl BoundsCache {
    /// The objects whose world box intersects `b` (touching counts), in
    /// depth-first order; `out` is cleared first.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// let near = world.spawn_node(LocalTransform::IDENTITY);
    /// let far = world.spawn_node(LocalTransform::from_translation(Vec3::new(10.0, 0.0, 0.0)));
    /// let (a, b) = (world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),)), world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),)));
    /// world.attach_object(near, a)?;
    /// world.attach_object(far, b)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// let mut hits = Vec::new();
    /// bounds.query_box(&Aabb::new(Vec3::splat(-1.0), Vec3::splat(1.0))?, QueryFilter::ALL, &mut hits);
    /// assert_eq!(hits, vec![QueryHit { object: a, node: near }]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn query_box(&self, b: &Aabb, filter: QueryFilter, out: &mut Vec<QueryHit>) {
        let b = Bounds::of(Some(b));
        let reach = |x: &Bounds| {
            if !(x.min.cmple(b.max).all() && b.min.cmple(x.max).all()) {
                Meets::Not
            } else if b.min.cmple(x.min).all() && x.max.cmple(b.max).all() {
                Meets::Within
            } else {
                Meets::Partly
            }
        };
        out.clear();
        self.walk(reach, filter, |j| out.push(self.hit(j)));
    }

    /// The objects whose world box is within `radius` of `center`
    /// (closest-point distance), in depth-first order; `out` is cleared
    /// first.
    ///
    /// # Errors
    ///
    /// [`QueryError::NonFinite`] or [`QueryError::NegativeRadius`]; `out`
    /// is left empty.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(5.0, 0.0, 0.0)));
    /// let rock = world.spawn((LocalBounds(Aabb::new(Vec3::ZERO, Vec3::ONE)?),));
    /// world.attach_object(node, rock)?;
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// let mut hits = Vec::new();
    /// // The box starts at x = 5: a radius of 5 reaches it, 4.9 does not.
    /// bounds.query_sphere(Vec3::ZERO, 5.0, QueryFilter::ALL, &mut hits)?;
    /// assert_eq!(hits.len(), 1);
    /// bounds.query_sphere(Vec3::ZERO, 4.9, QueryFilter::ALL, &mut hits)?;
    /// assert!(hits.is_empty());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn query_sphere(
        &self,
        center: Vec3,
        radius: f32,
        filter: QueryFilter,
        out: &mut Vec<QueryHit>,
    ) -> Result<(), QueryError> {
        out.clear();
        finite(center.is_finite() && radius.is_finite(), "sphere")?;
        if radius < 0.0 {
            return Err(QueryError::NegativeRadius(radius));
        }
        let r2 = radius * radius;
        let c = glam::Vec3A::from(center);
        let reach = |x: &Bounds| partly((c.clamp(x.min, x.max) - c).length_squared() <= r2);
        self.walk(reach, filter, |j| out.push(self.hit(j)));
        Ok(())
    }

    /// The objects whose world box the ray from `origin` along `direction`
    /// enters, sorted by the distance along the normalised direction (0
    /// when the origin is inside), ties in depth-first order; `out` is
    /// cleared first.
    ///
    /// # Errors
    ///
    /// [`QueryError::NonFinite`] or [`QueryError::ZeroDirection`]; `out` is
    /// left empty.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::Vec3;
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
    /// for x in [8.0, 3.0] {
    ///     let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(x, 0.0, 0.0)));
    ///     let rock = world.spawn((LocalBounds(Aabb::from_center(Vec3::ZERO, Vec3::splat(0.5))?),));
    ///     world.attach_object(node, rock)?;
    /// }
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// let mut hits = Vec::new();
    /// bounds.query_ray(Vec3::ZERO, Vec3::new(2.0, 0.0, 0.0), QueryFilter::ALL, &mut hits)?;
    /// // Nearest first, distances along the normalised direction.
    /// assert_eq!(hits.iter().map(|h| h.distance).collect::<Vec<_>>(), vec![2.5, 7.5]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn query_ray(
        &self,
        origin: Vec3,
        direction: Vec3,
        filter: QueryFilter,
        out: &mut Vec<RayHit>,
    ) -> Result<(), QueryError> {
        out.clear();
        finite(origin.is_finite() && direction.is_finite(), "ray")?;
        // Scaled by its largest component first, so that a tiny (but not
        // zero) direction does not underflow to zero length.
        let largest = direction.abs().max_element();
        let dir = (direction / largest)
            .try_normalize()
            .filter(|_| largest > 0.0)
            .ok_or(QueryError::ZeroDirection)?;
        let entry = |x: &Bounds| x.get().and_then(|b| b.ray_entry(origin, dir));
        self.walk(
            |x| partly(entry(x).is_some()),
            filter,
            |j| {
                if let Some(distance) = entry(&self.objects[j].bounds.load()) {
                    let QueryHit { object, node } = self.hit(j);
                    let order = j as u32;
                    out.push(RayHit {
                        object,
                        node,
                        distance,
                        order,
                    });
                }
            },
        );
        out.sort_unstable_by(|a, b| {
            a.distance
                .total_cmp(&b.distance)
                .then(a.order.cmp(&b.order))
        });
        Ok(())
    }

    /// The render list: the visible objects whose world box is not
    /// entirely outside a plane of `frustum`, with their world matrices
    /// (read from `transforms`, the cache the boxes were computed from), in
    /// depth-first order; a node whose box is outside cuts its whole
    /// subtree. `out` is cleared first.
    ///
    /// # Errors
    ///
    /// [`QueryError::Stale`] when `transforms` ran a propagation pass since
    /// the last [`update_bounds`](crate::update_bounds) (or is another
    /// cache): the boxes would not be those of the matrices. `out` is left
    /// empty.
    ///
    /// # Examples
    ///
    /// ```
    /// use glam::{camera::rh::{proj::directx::perspective, view::look_at_mat4}, Vec3};
    /// use hecs_scene_graph::*;
    ///
    /// let mut world = hecs::World::new();
    /// let (mut cache, mut bounds, mut list) = (TransformCache::new(), BoundsCache::new(), Vec::new());
    /// for z in [0.0, 20.0] { // in front of the camera at z = 10, and behind it
    ///     let node = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, z)));
    ///     let mesh = world.spawn((LocalBounds(Aabb::from_center(Vec3::ZERO, Vec3::ONE)?),));
    ///     world.attach_object(node, mesh)?;
    /// }
    /// propagate_transforms(&mut world, &mut cache);
    /// update_bounds(&world, &cache, &mut bounds);
    /// let camera = look_at_mat4(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
    /// let frustum = Frustum::from_view_projection(perspective(1.0, 1.0, 0.1, 100.0) * camera)?;
    /// bounds.query_frustum(&cache, &frustum, u32::MAX, &mut list)?;
    /// assert_eq!(list.iter().map(|item| item.world.translation.z).collect::<Vec<_>>(), vec![0.0]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn query_frustum(
        &self,
        transforms: &TransformCache,
        frustum: &Frustum,
        mask: u32,
        out: &mut Vec<RenderItem>,
    ) -> Result<(), QueryError> {
        out.clear();
        if self.built_for != Some(transforms.rebuilds) || self.pass_seen != Some(transforms.passes)
        {
            return Err(QueryError::Stale);
        }
        let reach = |x: &Bounds| frustum.meets_box((x.min + x.max) * 0.5, (x.max - x.min) * 0.5);
        let filter = QueryFilter {
            mask,
            visible_only: true,
        };
        self.walk(reach, filter, |j| {
            let slot = self.nodes[self.object_node[j] as usize].slot as usize;
            let QueryHit { object, node } = self.hit(j);
            out.push(RenderItem {
                object,
                node,
                world: WorldTransform::from(transforms.worlds[slot]).matrix(),
            });
        });
        Ok(())
    }

    /// The depth-first walk every query makes: a node whose box is null or
    /// out of `reach` is skipped with its subtree; each kept object (a box
    /// in reach, passing `filter`) goes to `visit`. Below a node whose box
    /// is [`Meets::Within`] reach, every box is in reach, and is not tested.
    fn walk(
        &self,
        reach: impl Fn(&Bounds) -> Meets,
        filter: QueryFilter,
        mut visit: impl FnMut(usize),
    ) {
        let mut i = 0;
        // Positions below it are in a subtree wholly within reach.
        let mut within_until = 0;
        while i < self.entity.len() {
            let node = &self.nodes[i];
            let within = i < within_until;
            if node.bounds.is_null() {
                i = node.skip as usize;
                continue;
            }
            if !within {
                match reach(&node.bounds) {
                    Meets::Not => {
                        i = node.skip as usize;
                        continue;
                    }
                    Meets::Within => within_until = node.skip as usize,
                    Meets::Partly => {}
                }
            }
            for j in node.first_object as usize..self.nodes[i + 1].first_object as usize {
                let kept =
                    self.mask[j] & filter.mask != 0 && (!filter.visible_only || self.visible[j]);
                if !kept {
                    continue;
                }
                let o = &self.objects[j].bounds.load();
                if !o.is_null() && (within || reach(o) != Meets::Not) {
                    visit(j);
                }
            }
            i += 1;
        }
    }

    fn hit(&self, j: usize) -> QueryHit {
        QueryHit {
            object: self.object[j],
            node: self.entity[self.object_node[j] as usize],
        }
    }
}

/// A test that knows in or out only.
#[inline(always)]
fn partly(in_reach: bool) -> Meets {
    if in_reach { Meets::Partly } else { Meets::Not }
}

fn finite(ok: bool, what: &'static str) -> Result<(), QueryError> {
    if ok {
        Ok(())
    } else {
        Err(QueryError::NonFinite(what))
    }
}
