//! Queries (docs/SEMANTICS.md §7, "Queries"): box, sphere, ray and frustum
//! over the world bounds, held against a brute-force reference written here
//! (every object, no hierarchy shortcut, the result order rebuilt from the
//! §7 rule by recursion) on random scenes under random edits, and hand
//! cases for each rule: touching boxes, objects without boxes, masks,
//! `visible_only`, hidden objects, ray distances along the normalised
//! direction, ties, both depth ranges, every error, and buffers reused.

use glam::camera::rh::proj::{directx, opengl};
use glam::camera::rh::view::look_at_mat4;
use glam::{DVec3, Mat4, Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    Aabb, AabbError, AttachedTo, BoundsCache, Children, DepthRange, Frustum, FrustumError,
    LocalBounds, LocalTransform, Objects, QueryError, QueryFilter, QueryHit, QueryMask, RayHit,
    RenderItem, SceneGraphExt, TransformCache, Visible, WorldTransform, propagate_transforms,
    track_targets, update_bounds,
};
use hecs_scene_tests::{is_live_node, reference_parent};
use proptest::prelude::*;
use proptest::sample::Index;
use std::collections::HashSet;

// ---------------------------------------------------------------------------
// The brute-force reference

/// An object with its node and its position in the §7 order.
#[derive(Clone, Copy, Debug)]
struct Entry {
    object: Entity,
    node: Entity,
}

/// The result order of §7, rebuilt by recursion: roots (live nodes without
/// a live parent) in ascending `Entity::id()`; at each node its objects in
/// attach order (those its `Objects` lists that are alive and name it
/// back), then each child's subtree in `Children` order.
fn reference_order(world: &World) -> Vec<Entry> {
    fn visit(world: &World, n: Entity, out: &mut Vec<Entry>) {
        if let Ok(list) = world.get::<&Objects>(n) {
            let mut seen = HashSet::new();
            for &o in list.iter() {
                let ours = world.get::<&AttachedTo>(o).is_ok_and(|a| a.get() == n);
                if ours && seen.insert(o) {
                    out.push(Entry { object: o, node: n });
                }
            }
        }
        let kids: Vec<Entity> = world
            .get::<&Children>(n)
            .map(|c| c.as_slice().to_vec())
            .unwrap_or_default();
        for c in kids {
            if is_live_node(world, c) && reference_parent(world, c) == Some(n) {
                visit(world, c, out);
            }
        }
    }
    let mut roots: Vec<Entity> = world
        .iter()
        .map(|e| e.entity())
        .filter(|&e| is_live_node(world, e) && reference_parent(world, e).is_none())
        .collect();
    roots.sort_by_key(|e| e.id());
    let mut out = Vec::new();
    for r in roots {
        visit(world, r, &mut out);
    }
    out
}

/// The nodes in the same order (what `BoundsCache::nodes` lists).
fn reference_node_order(world: &World) -> Vec<Entity> {
    fn visit(world: &World, n: Entity, out: &mut Vec<Entity>) {
        out.push(n);
        let kids: Vec<Entity> = world
            .get::<&Children>(n)
            .map(|c| c.as_slice().to_vec())
            .unwrap_or_default();
        for c in kids {
            if is_live_node(world, c) && reference_parent(world, c) == Some(n) {
                visit(world, c, out);
            }
        }
    }
    let mut roots: Vec<Entity> = world
        .iter()
        .map(|e| e.entity())
        .filter(|&e| is_live_node(world, e) && reference_parent(world, e).is_none())
        .collect();
    roots.sort_by_key(|e| e.id());
    let mut out = Vec::new();
    for r in roots {
        visit(world, r, &mut out);
    }
    out
}

/// What the reference makes of one object: a hit, a miss, or too close to
/// call (its box within a small margin of deciding, where single-precision
/// rounding may go either way).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Verdict {
    Hit,
    Miss,
    Close,
}

fn verdict(margin: f64, eps: f64) -> Verdict {
    if margin > eps {
        Verdict::Hit
    } else if margin < -eps {
        Verdict::Miss
    } else {
        Verdict::Close
    }
}

fn d(v: Vec3) -> DVec3 {
    v.as_dvec3()
}

/// Sphere: how far inside `r` the box's closest point to `c` is.
fn sphere_margin(b: &Aabb, c: Vec3, r: f32) -> f64 {
    let c = d(c);
    let p = c.clamp(d(b.min()), d(b.max()));
    f64::from(r) - (p - c).length()
}

/// Ray: where the ray enters the box `b` grown by `grow` on every axis
/// (shrunk for a negative `grow`, an axis thinner than that collapsing to
/// its middle), by the slab test in double precision along the normalised
/// direction; `None` when it misses.
fn ray_entry(b: &Aabb, origin: Vec3, direction: Vec3, grow: f64) -> Option<f64> {
    let o = d(origin);
    let dir = d(direction).normalize();
    let (mut lo, mut hi) = (d(b.min()), d(b.max()));
    for a in 0..3 {
        if hi[a] - lo[a] + 2.0 * grow >= 0.0 {
            lo[a] -= grow;
            hi[a] += grow;
        } else {
            let mid = (lo[a] + hi[a]) / 2.0;
            (lo[a], hi[a]) = (mid, mid);
        }
    }
    let mut near = 0.0f64;
    let mut far = f64::INFINITY;
    for a in 0..3 {
        if dir[a] == 0.0 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (t0, t1) = ((lo[a] - o[a]) / dir[a], (hi[a] - o[a]) / dir[a]);
        near = near.max(t0.min(t1));
        far = far.min(t0.max(t1));
    }
    (near <= far).then_some(near)
}

/// The verdict on a ray: a hit if it hits the box shrunk by `eps`, a miss
/// if it misses the box grown by `eps`.
fn ray_verdict(b: &Aabb, origin: Vec3, direction: Vec3, eps: f64) -> Verdict {
    if ray_entry(b, origin, direction, -eps).is_some() {
        Verdict::Hit
    } else if ray_entry(b, origin, direction, eps).is_none() {
        Verdict::Miss
    } else {
        Verdict::Close
    }
}

/// The planes of a perspective camera (eye, target, up +Y), built
/// geometrically in double precision, unit normals pointing inwards:
/// near, far, left, right, bottom, top.
fn camera_planes(cam: &Camera) -> [(DVec3, f64); 6] {
    let eye = d(cam.eye);
    let f = (d(cam.target) - eye).normalize();
    let s = f.cross(DVec3::Y).normalize();
    let u = s.cross(f);
    let ty = (f64::from(cam.fov_y) / 2.0).tan();
    let tx = ty * f64::from(cam.aspect);
    let plane = |n: DVec3, d: f64| {
        let len = n.length();
        (n / len, d / len)
    };
    let through_eye = |n: DVec3| plane(n, -n.dot(eye));
    [
        plane(f, -f.dot(eye) - f64::from(cam.near)),
        plane(-f, f.dot(eye) + f64::from(cam.far)),
        through_eye(s + f * tx),
        through_eye(-s + f * tx),
        through_eye(u + f * ty),
        through_eye(-u + f * ty),
    ]
}

/// The conservative frustum test in double precision: a box is out when all
/// 8 corners are behind one plane; the margin is the smallest over the
/// planes of the largest corner distance.
fn frustum_margin(planes: &[(DVec3, f64); 6], b: &Aabb) -> f64 {
    let (lo, hi) = (d(b.min()), d(b.max()));
    planes
        .iter()
        .map(|(n, w)| {
            (0..8)
                .map(|k| {
                    let c = DVec3::new(
                        if k & 1 == 0 { lo.x } else { hi.x },
                        if k & 2 == 0 { lo.y } else { hi.y },
                        if k & 4 == 0 { lo.z } else { hi.z },
                    );
                    n.dot(c) + w
                })
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

fn kept(world: &World, o: Entity, filter: QueryFilter) -> bool {
    let mask = world.get::<&QueryMask>(o).map_or(u32::MAX, |m| m.0);
    let shown = !matches!(world.get::<&Visible>(o).map(|v| v.0), Ok(false));
    mask & filter.mask != 0 && (!filter.visible_only || shown)
}

/// Checks that `got` (objects in the order a query returned them) is what
/// the brute force over `order` says: every definite hit, no definite miss,
/// in the §7 order.
fn check_ordered(
    what: &str,
    got: &[Entity],
    order: &[Entry],
    verdicts: &[Verdict],
) -> Result<(), String> {
    let mut k = 0;
    for &o in got {
        let Some(step) = order[k..].iter().position(|e| e.object == o) else {
            return Err(format!(
                "{what}: {o:?} is out of order or not a candidate; got {got:?}"
            ));
        };
        for skipped in k..k + step {
            if verdicts[skipped] == Verdict::Hit {
                return Err(format!(
                    "{what}: missing {:?}; got {got:?}",
                    order[skipped].object
                ));
            }
        }
        if verdicts[k + step] == Verdict::Miss {
            return Err(format!("{what}: {o:?} should not be hit; got {got:?}"));
        }
        k += step + 1;
    }
    if let Some(j) = (k..order.len()).find(|&j| verdicts[j] == Verdict::Hit) {
        return Err(format!(
            "{what}: missing {:?}; got {got:?}",
            order[j].object
        ));
    }
    Ok(())
}

/// The box of `o` the bounds pass computed (checked against a
/// recomputation from scratch in scene_bounds.rs); the brute force uses it
/// so that it tests the queries, not the boxes again.
fn object_box(bounds: &BoundsCache, world: &World, o: Entity) -> Option<Aabb> {
    let b = bounds.object_bounds(o);
    assert_eq!(
        b.is_some(),
        world.get::<&LocalBounds>(o).is_ok(),
        "object {o:?}: a box exactly when it has LocalBounds"
    );
    b
}

/// A perspective camera.
#[derive(Clone, Copy, Debug)]
struct Camera {
    eye: Vec3,
    target: Vec3,
    fov_y: f32,
    aspect: f32,
    near: f32,
    far: f32,
}

impl Camera {
    fn view(&self) -> Mat4 {
        look_at_mat4(self.eye, self.target, Vec3::Y)
    }

    /// Depth 0..1 (`from_view_projection`).
    fn frustum_zero_to_one(&self) -> Frustum {
        let p = directx::perspective(self.fov_y, self.aspect, self.near, self.far);
        Frustum::from_view_projection(p * self.view()).unwrap()
    }

    /// Depth −1..1.
    fn frustum_minus_one_to_one(&self) -> Frustum {
        let p = opengl::perspective(self.fov_y, self.aspect, self.near, self.far);
        Frustum::new(p * self.view(), DepthRange::MinusOneToOne).unwrap()
    }
}

/// Every query against the brute force, on the world's current state.
#[derive(Clone, Debug)]
enum Query {
    Box(Vec3, Vec3),
    Sphere(Vec3, f32),
    Ray(Vec3, Vec3),
    Frustum(Camera, bool),
}

fn check_query(
    world: &World,
    cache: &TransformCache,
    bounds: &BoundsCache,
    query: &Query,
    filter: QueryFilter,
) -> Result<(), String> {
    let order = reference_order(world);
    let boxes: Vec<Option<Aabb>> = order
        .iter()
        .map(|e| object_box(bounds, world, e.object))
        .collect();
    // The size of the scene and query, for the margins.
    let mut scale = 1.0f64;
    for b in boxes.iter().flatten() {
        scale = scale
            .max(f64::from(b.min().abs().max_element()))
            .max(f64::from(b.max().abs().max_element()));
    }
    let eps = 1e-4 * scale;
    let candidate =
        |j: usize, f: QueryFilter| kept(world, order[j].object, f) && boxes[j].is_some();
    match query {
        Query::Box(lo, size) => {
            let q = Aabb::new(*lo, *lo + *size).unwrap();
            let mut out = Vec::new();
            bounds.query_box(&q, filter, &mut out);
            check_hits(&out, &order)?;
            // Box overlap is decided by comparisons only, with no rounding:
            // the reference's own test is exact.
            let verdicts: Vec<Verdict> = (0..order.len())
                .map(|j| match boxes[j] {
                    Some(b)
                        if candidate(j, filter)
                            && b.min().cmple(q.max()).all()
                            && q.min().cmple(b.max()).all() =>
                    {
                        Verdict::Hit
                    }
                    _ => Verdict::Miss,
                })
                .collect();
            let got: Vec<Entity> = out.iter().map(|h| h.object).collect();
            check_ordered("box", &got, &order, &verdicts)
        }
        Query::Sphere(c, r) => {
            let mut out = Vec::new();
            bounds
                .query_sphere(*c, *r, filter, &mut out)
                .map_err(|e| e.to_string())?;
            check_hits(&out, &order)?;
            let verdicts: Vec<Verdict> = (0..order.len())
                .map(|j| match boxes[j] {
                    Some(b) if candidate(j, filter) => verdict(sphere_margin(&b, *c, *r), eps),
                    _ => Verdict::Miss,
                })
                .collect();
            let got: Vec<Entity> = out.iter().map(|h| h.object).collect();
            check_ordered("sphere", &got, &order, &verdicts)
        }
        Query::Ray(origin, dir) => {
            let mut out: Vec<RayHit> = Vec::new();
            bounds
                .query_ray(*origin, *dir, filter, &mut out)
                .map_err(|e| e.to_string())?;
            let hits: Vec<QueryHit> = out
                .iter()
                .map(|h| QueryHit {
                    object: h.object,
                    node: h.node,
                })
                .collect();
            check_hits(&hits, &order)?;
            let verdicts: Vec<Verdict> = (0..order.len())
                .map(|j| match boxes[j] {
                    Some(b) if candidate(j, filter) => ray_verdict(&b, *origin, *dir, eps),
                    _ => Verdict::Miss,
                })
                .collect();
            // Each hit exactly once, every definite hit present, no miss.
            let set: HashSet<Entity> = out.iter().map(|h| h.object).collect();
            if set.len() != out.len() {
                return Err(format!("ray: duplicate hits {out:?}"));
            }
            for (j, v) in verdicts.iter().enumerate() {
                let o = order[j].object;
                match v {
                    Verdict::Hit if !set.contains(&o) => {
                        return Err(format!("ray: missing {o:?}; got {out:?}"));
                    }
                    Verdict::Miss if set.contains(&o) => {
                        return Err(format!("ray: {o:?} should not be hit; got {out:?}"));
                    }
                    _ => {}
                }
            }
            let position = |o: Entity| order.iter().position(|e| e.object == o).unwrap();
            for h in &out {
                let b = boxes[position(h.object)].unwrap();
                // Where the ray enters the box (the grown box, for a ray
                // that only just misses the exact one).
                let entry = ray_entry(&b, *origin, *dir, 0.0).or(ray_entry(&b, *origin, *dir, eps));
                let Some(entry) = entry else {
                    return Err(format!("ray: {:?} cannot be hit", h.object));
                };
                let tol = 1e-4 * scale.max(f64::from(origin.abs().max_element()));
                if (f64::from(h.distance) - entry).abs() > tol {
                    return Err(format!(
                        "ray: {:?} at {} but the reference enters at {entry}",
                        h.object, h.distance
                    ));
                }
                if h.distance < 0.0 {
                    return Err(format!("ray: negative distance {h:?}"));
                }
            }
            for w in out.windows(2) {
                let ordered = w[0].distance < w[1].distance
                    || (w[0].distance == w[1].distance
                        && position(w[0].object) < position(w[1].object));
                if !ordered {
                    return Err(format!("ray: not sorted by distance then order: {out:?}"));
                }
            }
            Ok(())
        }
        Query::Frustum(cam, minus_one_to_one) => {
            let frustum = if *minus_one_to_one {
                cam.frustum_minus_one_to_one()
            } else {
                cam.frustum_zero_to_one()
            };
            let mut out: Vec<RenderItem> = Vec::new();
            bounds
                .query_frustum(cache, &frustum, filter.mask, &mut out)
                .map_err(|e| e.to_string())?;
            let hits: Vec<QueryHit> = out
                .iter()
                .map(|h| QueryHit {
                    object: h.object,
                    node: h.node,
                })
                .collect();
            check_hits(&hits, &order)?;
            // Each item carries its node's world matrix.
            for item in &out {
                let w = *world.get::<&WorldTransform>(item.node).unwrap();
                if item.world != w.matrix() {
                    return Err(format!("frustum: {item:?} does not carry {w:?}"));
                }
            }
            let visible = QueryFilter {
                mask: filter.mask,
                visible_only: true,
            };
            // The brute force with the library's own box-against-frustum
            // test, object by object: the walk (and its pruning) must find
            // exactly these.
            let exact: Vec<Verdict> = (0..order.len())
                .map(|j| match boxes[j] {
                    Some(b) if candidate(j, visible) && frustum.intersects(&b) => Verdict::Hit,
                    _ => Verdict::Miss,
                })
                .collect();
            let got: Vec<Entity> = out.iter().map(|h| h.object).collect();
            check_ordered("frustum", &got, &order, &exact)?;
            // And that test against the geometric planes of the camera,
            // outside a small margin.
            // (Single-precision planes near the far plane lose about
            // far / near ulps: Gribb and Hartmann subtract nearly equal rows.)
            let planes = camera_planes(cam);
            let (near, far) = (f64::from(cam.near), f64::from(cam.far));
            let eps = eps + 1e-6 * far * far / near;
            for (j, b) in boxes.iter().enumerate() {
                let Some(b) = b else { continue };
                let v = verdict(frustum_margin(&planes, b), eps);
                let lib = frustum.intersects(b);
                if (v == Verdict::Hit && !lib) || (v == Verdict::Miss && lib) {
                    return Err(format!(
                        "frustum: Frustum::intersects({b}) = {lib} for {:?}, the planes say {v:?}",
                        order[j].object
                    ));
                }
            }
            Ok(())
        }
    }
}

/// Each hit names the object's node.
fn check_hits(out: &[QueryHit], order: &[Entry]) -> Result<(), String> {
    for h in out {
        match order.iter().find(|e| e.object == h.object) {
            Some(e) if e.node == h.node => {}
            _ => return Err(format!("{h:?} does not name the object's node")),
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Helpers

fn aabb(min: [f32; 3], max: [f32; 3]) -> Aabb {
    Aabb::new(Vec3::from(min), Vec3::from(max)).unwrap()
}

struct Frame {
    world: World,
    cache: TransformCache,
    bounds: BoundsCache,
}

impl Frame {
    fn new() -> Self {
        Self {
            world: World::new(),
            cache: TransformCache::new(),
            bounds: BoundsCache::new(),
        }
    }

    fn run(&mut self) {
        propagate_transforms(&mut self.world, &mut self.cache);
        track_targets(&mut self.world, &mut self.cache);
        update_bounds(&self.world, &self.cache, &mut self.bounds);
    }

    fn node(&mut self, at: [f32; 3]) -> Entity {
        self.world
            .spawn_node(LocalTransform::from_translation(Vec3::from(at)))
    }

    fn child(&mut self, parent: Entity, at: [f32; 3]) -> Entity {
        self.world
            .spawn_child(parent, LocalTransform::from_translation(Vec3::from(at)))
            .unwrap()
    }

    /// An object with box `b` (in its node's space) on `node`.
    fn object(&mut self, node: Entity, b: Aabb) -> Entity {
        let o = self.world.spawn((LocalBounds(b),));
        self.world.attach_object(node, o).unwrap();
        o
    }

    fn boxed(&mut self, b: Aabb, filter: QueryFilter) -> Vec<Entity> {
        let mut out = Vec::new();
        self.bounds.query_box(&b, filter, &mut out);
        out.iter().map(|h| h.object).collect()
    }

    fn sphere(&mut self, c: [f32; 3], r: f32, filter: QueryFilter) -> Vec<Entity> {
        let mut out = Vec::new();
        self.bounds
            .query_sphere(Vec3::from(c), r, filter, &mut out)
            .unwrap();
        out.iter().map(|h| h.object).collect()
    }

    fn ray(&mut self, o: [f32; 3], dir: [f32; 3], filter: QueryFilter) -> Vec<(Entity, f32)> {
        let mut out = Vec::new();
        self.bounds
            .query_ray(Vec3::from(o), Vec3::from(dir), filter, &mut out)
            .unwrap();
        out.iter().map(|h| (h.object, h.distance)).collect()
    }

    fn frustum(&mut self, f: &Frustum, mask: u32) -> Vec<Entity> {
        let mut out = Vec::new();
        self.bounds
            .query_frustum(&self.cache, f, mask, &mut out)
            .unwrap();
        out.iter().map(|h| h.object).collect()
    }
}

const EVERYTHING: [f32; 3] = [1e6; 3];

fn everything() -> Aabb {
    aabb([-1e6; 3], EVERYTHING)
}

fn with_mask(mask: u32) -> QueryFilter {
    QueryFilter {
        mask,
        visible_only: false,
    }
}

const VISIBLE: QueryFilter = QueryFilter {
    mask: u32::MAX,
    visible_only: true,
};

/// A camera at +Z looking at the origin.
fn front_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 0.0, 10.0),
        target: Vec3::ZERO,
        fov_y: 60f32.to_radians(),
        aspect: 1.0,
        near: 1.0,
        far: 50.0,
    }
}

// ---------------------------------------------------------------------------
// Hand cases

#[test]
fn the_box_query_counts_touching_boxes_and_answers_in_depth_first_order() {
    let mut f = Frame::new();
    let r = f.node([0.0; 3]);
    let kid = f.child(r, [0.0; 3]);
    let r2 = f.node([0.0; 3]);
    let on_r2 = f.object(r2, aabb([0.0; 3], [1.0; 3]));
    let on_kid = f.object(kid, aabb([1.0, 0.0, 0.0], [2.0, 1.0, 1.0]));
    let on_r = f.object(r, aabb([-1.0; 3], [0.0; 3]));
    let far = f.object(r, aabb([5.0; 3], [6.0; 3]));
    f.run();
    // The query box [1, 1]³ (a point) touches all three near boxes' corners
    // or faces: on_r2 at its max corner, on_kid on its face x = 1; on_r not.
    let point = aabb([1.0; 3], [1.0; 3]);
    assert_eq!(f.boxed(point, QueryFilter::ALL), vec![on_kid, on_r2]);
    // Touching at a single corner point counts.
    let corner = aabb([-2.0; 3], [-1.0; 3]);
    assert_eq!(f.boxed(corner, QueryFilter::ALL), vec![on_r]);
    // Depth first: r's objects, then kid's, then the next root's.
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![on_r, far, on_kid, on_r2]
    );
    // A box just short of touching misses.
    let gap = aabb([2.0 + 1e-5, 0.0, 0.0], [3.0, 1.0, 1.0]);
    assert_eq!(f.boxed(gap, QueryFilter::ALL), Vec::<Entity>::new());
}

#[test]
fn the_sphere_query_measures_to_the_closest_point_of_each_box() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let unit = f.object(n, aabb([0.0; 3], [1.0; 3]));
    let other = f.object(n, aabb([10.0, 0.0, 0.0], [11.0, 1.0, 1.0]));
    f.run();
    // Face at distance 2 from (3, 0.5, 0.5).
    assert_eq!(f.sphere([3.0, 0.5, 0.5], 2.0, QueryFilter::ALL), vec![unit]);
    assert_eq!(f.sphere([3.0, 0.5, 0.5], 1.999, QueryFilter::ALL), vec![]);
    // Corner at distance √3 from (2, 2, 2): a sphere of the node's radius
    // around the centre (OGRE) would find it at 1.6; this one does not.
    assert_eq!(f.sphere([2.0; 3], 1.6, QueryFilter::ALL), vec![]);
    assert_eq!(f.sphere([2.0; 3], 1.7321, QueryFilter::ALL), vec![unit]);
    // Centre inside, radius 0.
    assert_eq!(f.sphere([0.5; 3], 0.0, QueryFilter::ALL), vec![unit]);
    // Radius 0 on the face: distance 0 ≤ 0.
    assert_eq!(f.sphere([1.0, 0.5, 0.5], 0.0, QueryFilter::ALL), vec![unit]);
    // Big enough for both, in attach order.
    assert_eq!(
        f.sphere([5.5, 0.5, 0.5], 5.0, QueryFilter::ALL),
        vec![unit, other]
    );
}

#[test]
fn ray_distances_are_measured_along_the_normalised_direction_and_are_zero_inside() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let unit = f.object(n, aabb([-1.0; 3], [1.0; 3]));
    f.run();
    for dir in [[0.0, 0.0, -1.0], [0.0, 0.0, -10.0], [0.0, 0.0, -0.01]] {
        let hits = f.ray([0.0, 0.0, 10.0], dir, QueryFilter::ALL);
        assert_eq!(hits.len(), 1);
        assert!((hits[0].1 - 9.0).abs() < 1e-5, "{dir:?}: {hits:?}");
    }
    let diagonal = f.ray([-4.0, -4.0, 0.0], [1.0, 1.0, 0.0], QueryFilter::ALL);
    assert!(
        (diagonal[0].1 - 3.0 * 2f32.sqrt()).abs() < 1e-5,
        "{diagonal:?}"
    );
    // Inside: 0, whatever the direction.
    for dir in [[1.0, 2.0, 3.0], [0.0, -1.0, 0.0]] {
        assert_eq!(
            f.ray([0.2, 0.3, -0.4], dir, QueryFilter::ALL),
            vec![(unit, 0.0)]
        );
    }
    // On a face, pointing away: the closed box holds the origin, d = 0
    // (OGRE's Ray::intersects says no hit: see scene_tracking.rs).
    assert_eq!(
        f.ray([1.0, 0.0, 0.0], [1.0, 0.0, 0.0], QueryFilter::ALL),
        vec![(unit, 0.0)]
    );
    // Behind the origin, beside the path, parallel outside a slab: no hit.
    assert_eq!(
        f.ray([0.0, 0.0, 10.0], [0.0, 0.0, 1.0], QueryFilter::ALL),
        vec![]
    );
    assert_eq!(
        f.ray([0.0, 2.0, 10.0], [0.0, 0.0, -1.0], QueryFilter::ALL),
        vec![]
    );
    assert_eq!(
        f.ray([0.0, 1.0, 10.0], [0.0, 0.0, -1.0], QueryFilter::ALL),
        vec![(unit, 9.0)],
        "grazing a face counts"
    );
}

#[test]
fn ray_hits_are_sorted_by_distance_and_equal_distances_keep_the_depth_first_order() {
    let mut f = Frame::new();
    let a = f.node([0.0; 3]);
    let a_kid = f.child(a, [0.0; 3]);
    let b = f.node([0.0; 3]);
    let unit = aabb([-1.0; 3], [1.0; 3]);
    // Attach in an order unlike the §7 order, and at several distances.
    let b_near = f.object(b, unit);
    let far = f.object(a, aabb([-1.0, -1.0, -20.0], [1.0, 1.0, -18.0]));
    let kid_near = f.object(a_kid, unit);
    let a_near = f.object(a, unit);
    let mid = f.object(b, aabb([-1.0, -1.0, -6.0], [1.0, 1.0, -5.0]));
    let a_near2 = f.object(a, unit);
    f.run();
    let hits = f.ray([0.0, 0.0, 10.0], [0.0, 0.0, -3.0], QueryFilter::ALL);
    let objects: Vec<Entity> = hits.iter().map(|h| h.0).collect();
    assert_eq!(objects, vec![a_near, a_near2, kid_near, b_near, mid, far]);
    let distances: Vec<f32> = hits.iter().map(|h| h.1).collect();
    assert_eq!(distances, vec![9.0, 9.0, 9.0, 9.0, 15.0, 28.0]);
    // From inside all four unit boxes: all at 0, in the §7 order.
    let inside = f.ray([0.0; 3], [0.0, 1.0, 0.0], QueryFilter::ALL);
    assert_eq!(
        inside,
        vec![
            (a_near, 0.0),
            (a_near2, 0.0),
            (kid_near, 0.0),
            (b_near, 0.0)
        ]
    );
}

#[test]
fn objects_without_a_box_are_never_hit_by_any_query() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let bare = f.world.spawn(());
    f.world.attach_object(n, bare).unwrap();
    let boxed = f.object(n, aabb([-1.0; 3], [1.0; 3]));
    f.run();
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![boxed]);
    assert_eq!(f.sphere([0.0; 3], 1e6, QueryFilter::ALL), vec![boxed]);
    let hits = f.ray([0.0; 3], [1.0, 0.0, 0.0], QueryFilter::ALL);
    assert_eq!(hits, vec![(boxed, 0.0)]);
    let frustum = front_camera().frustum_zero_to_one();
    assert_eq!(f.frustum(&frustum, u32::MAX), vec![boxed]);
    // A node holding only unboxed objects has no box and is skipped whole.
    f.world.detach_object(boxed).unwrap();
    f.run();
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![]);
    assert_eq!(f.frustum(&frustum, u32::MAX), vec![]);
}

#[test]
fn masks_keep_only_objects_sharing_a_bit_in_every_query_the_frustum_included() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let unit = aabb([-1.0; 3], [1.0; 3]);
    let all_bits = f.object(n, unit);
    let one = f.object(n, unit);
    f.world.insert_one(one, QueryMask(0b001)).unwrap();
    let two = f.object(n, unit);
    f.world.insert_one(two, QueryMask(0b010)).unwrap();
    let three = f.object(n, unit);
    f.world.insert_one(three, QueryMask(0b011)).unwrap();
    let none = f.object(n, unit);
    f.world.insert_one(none, QueryMask(0)).unwrap();
    let no_component = f.object(n, unit);
    f.world.remove_one::<QueryMask>(no_component).unwrap();
    f.run();
    let frustum = front_camera().frustum_zero_to_one();
    let cases: [(u32, Vec<Entity>); 5] = [
        (u32::MAX, vec![all_bits, one, two, three, no_component]),
        (0b001, vec![all_bits, one, three, no_component]),
        (0b010, vec![all_bits, two, three, no_component]),
        (0b100, vec![all_bits, no_component]),
        (0, vec![]),
    ];
    for (mask, expected) in cases {
        assert_eq!(
            f.boxed(everything(), with_mask(mask)),
            expected,
            "box {mask:b}"
        );
        assert_eq!(
            f.sphere([0.0; 3], 1.0, with_mask(mask)),
            expected,
            "sphere {mask:b}"
        );
        let ray: Vec<Entity> = f
            .ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0], with_mask(mask))
            .into_iter()
            .map(|h| h.0)
            .collect();
        assert_eq!(ray, expected, "ray {mask:b}");
        assert_eq!(f.frustum(&frustum, mask), expected, "frustum {mask:b}");
    }
    assert_eq!(QueryFilter::with_mask(0b10), with_mask(0b10));
    assert_eq!(QueryFilter::default(), QueryFilter::ALL);
}

#[test]
fn hidden_objects_are_found_by_box_sphere_and_ray_unless_visible_only_and_never_by_the_frustum() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let kid = f.child(n, [0.0; 3]);
    let unit = aabb([-1.0; 3], [1.0; 3]);
    let shown = f.object(n, unit);
    let hidden = f.object(n, unit);
    let hidden_below = f.object(kid, unit);
    f.world.insert_one(hidden, Visible(false)).unwrap();
    f.world.set_visible(kid, false, true).unwrap();
    let no_flag = f.object(kid, unit);
    f.world.remove_one::<Visible>(no_flag).unwrap();
    f.run();
    let all = vec![shown, hidden, hidden_below, no_flag];
    let seen = vec![shown, no_flag];
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), all);
    assert_eq!(f.boxed(everything(), VISIBLE), seen);
    assert_eq!(f.sphere([0.0; 3], 0.5, QueryFilter::ALL), all);
    assert_eq!(f.sphere([0.0; 3], 0.5, VISIBLE), seen);
    let ray = |f: &mut Frame, filter| -> Vec<Entity> {
        f.ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0], filter)
            .into_iter()
            .map(|h| h.0)
            .collect()
    };
    assert_eq!(ray(&mut f, QueryFilter::ALL), all);
    assert_eq!(ray(&mut f, VISIBLE), seen);
    let frustum = front_camera().frustum_zero_to_one();
    assert_eq!(f.frustum(&frustum, u32::MAX), seen);
    // Showing them again.
    f.world.set_visible(n, true, true).unwrap();
    f.run();
    assert_eq!(f.frustum(&frustum, u32::MAX), all);
}

#[test]
fn the_frustum_query_returns_each_visible_object_with_its_node_world_matrix() {
    let mut f = Frame::new();
    let n = f.world.spawn_node(LocalTransform::new(
        Vec3::new(1.0, -1.0, 0.0),
        Quat::from_rotation_y(0.4),
        Vec3::new(1.0, 2.0, 0.5),
    ));
    let kid = f
        .world
        .spawn_child(
            n,
            LocalTransform::new(
                Vec3::new(0.5, 0.0, -2.0),
                Quat::from_rotation_x(-0.3),
                Vec3::splat(0.5),
            ),
        )
        .unwrap();
    let a = f.object(n, aabb([-0.5; 3], [0.5; 3]));
    let b = f.object(kid, aabb([-0.5; 3], [0.5; 3]));
    let behind = f.object(kid, aabb([-0.5, -0.5, 30.0], [0.5, 0.5, 31.0]));
    f.run();
    let mut out = Vec::new();
    f.bounds
        .query_frustum(
            &f.cache,
            &front_camera().frustum_zero_to_one(),
            u32::MAX,
            &mut out,
        )
        .unwrap();
    let got: Vec<(Entity, Entity)> = out.iter().map(|i| (i.object, i.node)).collect();
    assert_eq!(got, vec![(a, n), (b, kid)]);
    for item in &out {
        let w = *f.world.get::<&WorldTransform>(item.node).unwrap();
        assert_eq!(item.world, w.matrix());
    }
    assert!(!got.iter().any(|&(o, _)| o == behind));
}

#[test]
fn the_render_list_refuses_transforms_the_bounds_have_not_seen() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let a = f.object(n, aabb([-0.5; 3], [0.5; 3]));
    f.run();
    let frustum = front_camera().frustum_zero_to_one();
    let mut out = Vec::new();
    f.bounds
        .query_frustum(&f.cache, &frustum, u32::MAX, &mut out)
        .unwrap();
    assert_eq!(out.len(), 1);
    // A propagation pass the bounds did not follow: the matrices would be
    // newer than the boxes.
    f.world.get::<&mut LocalTransform>(n).unwrap().translation.x = 0.25;
    propagate_transforms(&mut f.world, &mut f.cache);
    let stale = f
        .bounds
        .query_frustum(&f.cache, &frustum, u32::MAX, &mut out);
    assert_eq!(stale, Err(QueryError::Stale));
    assert!(out.is_empty(), "a refused query leaves the buffer empty");
    assert!(stale.unwrap_err().to_string().contains("update_bounds"));
    // Another cache, even one that has run as many passes, is refused too.
    let mut other = TransformCache::new();
    propagate_transforms(&mut f.world, &mut other);
    propagate_transforms(&mut f.world, &mut other);
    assert_eq!(
        f.bounds.query_frustum(&other, &frustum, u32::MAX, &mut out),
        Err(QueryError::Stale)
    );
    // The bounds pass brings them together again, with the new matrix.
    update_bounds(&f.world, &f.cache, &mut f.bounds);
    f.bounds
        .query_frustum(&f.cache, &frustum, u32::MAX, &mut out)
        .unwrap();
    assert_eq!(out.iter().map(|r| r.object).collect::<Vec<_>>(), [a]);
    assert_eq!(out[0].world.translation.x, 0.25);
}

#[test]
fn the_frustum_from_either_depth_range_culls_the_same_boxes_and_the_range_matters() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let cam = front_camera(); // eye z = 10, near 1 (z = 9), far 50 (z = −40)
    let inside = f.object(n, aabb([-1.0; 3], [1.0; 3]));
    let before_near = f.object(n, aabb([-0.1, -0.1, 9.2], [0.1, 0.1, 9.5]));
    let just_past_near = f.object(n, aabb([-0.1, -0.1, 8.2], [0.1, 0.1, 8.8]));
    let beyond_far = f.object(n, aabb([-1.0, -1.0, -45.0], [1.0, 1.0, -41.0]));
    let before_far = f.object(n, aabb([-1.0, -1.0, -39.0], [1.0, 1.0, -38.0]));
    let left = f.object(n, aabb([-30.0, -1.0, -1.0], [-20.0, 1.0, 1.0]));
    let straddles = f.object(n, aabb([-10.0, -1.0, -1.0], [-5.0, 1.0, 1.0]));
    let behind = f.object(n, aabb([-1.0, -1.0, 11.0], [1.0, 1.0, 12.0]));
    f.run();
    let expected = vec![inside, just_past_near, before_far, straddles];
    let zero = cam.frustum_zero_to_one();
    let minus = cam.frustum_minus_one_to_one();
    assert_eq!(f.frustum(&zero, u32::MAX), expected);
    assert_eq!(f.frustum(&minus, u32::MAX), expected);
    for o in [before_near, beyond_far, left, behind] {
        assert!(!f.frustum(&zero, u32::MAX).contains(&o));
    }
    // An OpenGL matrix read as 0..1 puts the near plane at NDC z = 0, at
    // depth 2·far·near / (far + near) ≈ 1.96 instead of 1: the box at depth
    // 1.2 .. 1.8 is culled.
    let p = opengl::perspective(cam.fov_y, cam.aspect, cam.near, cam.far);
    let wrong = Frustum::from_view_projection(p * cam.view()).unwrap();
    assert!(!f.frustum(&wrong, u32::MAX).contains(&just_past_near));
    assert_eq!(
        Frustum::new(p * cam.view(), DepthRange::ZeroToOne).unwrap(),
        wrong
    );
    assert_eq!(DepthRange::default(), DepthRange::ZeroToOne);
    // The planes point inwards: a point in the middle is inside them all.
    let mid = glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
    for fr in [zero, minus] {
        assert!(fr.planes().iter().all(|p| p.dot(mid) > 0.0));
    }
}

#[test]
fn a_node_whose_box_is_out_of_reach_cuts_its_subtree_and_the_walk_equals_brute_force() {
    let mut f = Frame::new();
    let near = f.node([0.0; 3]);
    let far_root = f.node([100.0, 0.0, 0.0]);
    let far_kid = f.child(far_root, [5.0, 0.0, 0.0]);
    let far_leaf = f.child(far_kid, [5.0, 0.0, 0.0]);
    let a = f.object(near, aabb([-1.0; 3], [1.0; 3]));
    for n in [far_root, far_kid, far_leaf, far_leaf] {
        f.object(n, aabb([-1.0; 3], [1.0; 3]));
    }
    f.run();
    let cam = front_camera();
    let queries = [
        Query::Box(Vec3::splat(-2.0), Vec3::splat(4.0)),
        Query::Sphere(Vec3::ZERO, 3.0),
        Query::Ray(Vec3::new(0.0, 0.0, 10.0), Vec3::NEG_Z),
        Query::Frustum(cam, false),
        Query::Frustum(cam, true),
        Query::Box(Vec3::new(99.0, -1.0, -1.0), Vec3::new(12.0, 2.0, 2.0)),
        Query::Ray(Vec3::new(90.0, 0.0, 0.0), Vec3::X),
    ];
    for q in &queries {
        check_query(&f.world, &f.cache, &f.bounds, q, QueryFilter::ALL).unwrap();
    }
    assert_eq!(
        f.boxed(aabb([-2.0; 3], [2.0; 3]), QueryFilter::ALL),
        vec![a]
    );
    assert_eq!(
        f.boxed(
            aabb([109.0, -1.0, -1.0], [111.0, 1.0, 1.0]),
            QueryFilter::ALL
        )
        .len(),
        2
    );
}

#[test]
fn roots_come_in_ascending_entity_id_order_not_in_spawn_order() {
    let mut f = Frame::new();
    let r0 = f.node([0.0; 3]);
    let r1 = f.node([0.0; 3]);
    let r2 = f.node([0.0; 3]);
    let unit = aabb([-1.0; 3], [1.0; 3]);
    let o1 = f.object(r1, unit);
    let o2 = f.object(r2, unit);
    let o0 = f.object(r0, unit);
    f.run();
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![o0, o1, o2]);
    assert_eq!(f.bounds.nodes(), &[r0, r1, r2]);
    // r0's id is given to a root spawned last: it comes first.
    f.world.despawn_recursive_with_objects(r0).unwrap();
    assert!(!f.world.contains(o0));
    let _takes_o0s_id = f.world.spawn(());
    let reborn = f.node([0.0; 3]);
    assert_eq!(reborn.id(), r0.id());
    let o3 = f.object(reborn, unit);
    f.run();
    assert_eq!(f.bounds.nodes(), &[reborn, r1, r2]);
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![o3, o1, o2]);
    // A child detached becomes a root in its id's place.
    let kid = f.child(reborn, [0.0; 3]);
    let o4 = f.object(kid, unit);
    f.run();
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![o3, o4, o1, o2]
    );
    f.world.set_parent(r1, r2).unwrap();
    f.run();
    assert_eq!(f.bounds.nodes(), &[reborn, kid, r2, r1]);
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![o3, o4, o2, o1]
    );
    f.world.detach(kid).unwrap();
    f.run();
    // kid's id is larger than r2's: it comes after r2's tree.
    assert!(kid.id() > r2.id());
    assert_eq!(f.bounds.nodes(), &[reborn, r2, r1, kid]);
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![o3, o2, o1, o4]
    );
    assert_eq!(f.bounds.nodes(), reference_node_order(&f.world).as_slice());
}

#[test]
fn the_order_follows_child_order_and_attach_order_across_frames() {
    let mut f = Frame::new();
    let p = f.node([0.0; 3]);
    let a = f.child(p, [0.0; 3]);
    let b = f.child(p, [0.0; 3]);
    let unit = aabb([-1.0; 3], [1.0; 3]);
    let oa = f.object(a, unit);
    let ob = f.object(b, unit);
    let op1 = f.object(p, unit);
    let op2 = f.object(p, unit);
    f.run();
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![op1, op2, oa, ob]
    );
    // a leaves, and comes back in a later frame as the last child.
    f.world.detach(a).unwrap();
    f.run();
    f.world.set_parent(a, p).unwrap();
    f.run();
    assert_eq!(f.bounds.nodes(), &[p, b, a]);
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![op1, op2, ob, oa]
    );
    // op1 is detached, and attached again in a later frame: last.
    f.world.detach_object(op1).unwrap();
    f.run();
    f.world.attach_object(p, op1).unwrap();
    f.run();
    assert_eq!(
        f.boxed(everything(), QueryFilter::ALL),
        vec![op2, op1, ob, oa]
    );
}

/// Bug: when a child leaves its parent and comes back in the same frame,
/// the storage order and every parent are what they were, so neither the
/// propagation cache nor the bounds cache rebuilds, and the queries keep the
/// old child order although `Children` (and §7) put the child last.
#[test]
fn the_order_follows_the_child_order_after_a_child_leaves_and_comes_back_in_one_frame() {
    let mut f = Frame::new();
    let p = f.node([0.0; 3]);
    let q = f.node([0.0; 3]);
    let x = f.child(q, [0.0; 3]);
    let y = f.child(p, [0.0; 3]);
    f.world.set_parent(x, p).unwrap(); // Children(p) = [y, x]
    let unit = aabb([-1.0; 3], [1.0; 3]);
    let ox = f.object(x, unit);
    let oy = f.object(y, unit);
    f.run();
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![oy, ox]);
    f.world.detach(y).unwrap();
    f.world.set_parent(y, p).unwrap(); // Children(p) = [x, y]
    assert_eq!(hecs_scene_tests::raw_children(&f.world, p), vec![x, y]);
    f.run();
    assert_eq!(f.bounds.nodes(), &[p, x, y, q]);
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![ox, oy]);
}

/// Bug: when an object is detached and attached again to the same node in
/// one frame, alone in its archetype, its storage row and its node are what
/// they were, so the bounds cache keeps the old attach order although
/// `Objects` (and §7) put the object last.
#[test]
fn the_order_follows_the_attach_order_after_an_object_leaves_and_comes_back_in_one_frame() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let unit = aabb([-1.0; 3], [1.0; 3]);
    // o1 carries a component of its own, so it is alone in its archetype.
    let o1 = f.world.spawn((LocalBounds(unit), 1u8));
    f.world.attach_object(n, o1).unwrap();
    let o2 = f.object(n, unit);
    f.run();
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![o1, o2]);
    f.world.detach_object(o1).unwrap();
    f.world.attach_object(n, o1).unwrap();
    assert_eq!(f.world.node(n).unwrap().objects(), vec![o2, o1]);
    f.run();
    assert_eq!(f.boxed(everything(), QueryFilter::ALL), vec![o2, o1]);
}

// ---------------------------------------------------------------------------
// Errors and buffers

#[test]
fn the_sphere_query_refuses_non_finite_arguments_and_negative_radii_and_leaves_out_empty() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    f.object(n, aabb([-1.0; 3], [1.0; 3]));
    f.run();
    let junk = QueryHit { object: n, node: n };
    let cases = [
        (
            Vec3::new(f32::NAN, 0.0, 0.0),
            1.0,
            QueryError::NonFinite("sphere"),
        ),
        (
            Vec3::new(0.0, f32::INFINITY, 0.0),
            1.0,
            QueryError::NonFinite("sphere"),
        ),
        (Vec3::ZERO, f32::NAN, QueryError::NonFinite("sphere")),
        (Vec3::ZERO, f32::INFINITY, QueryError::NonFinite("sphere")),
        (Vec3::ZERO, -1.0, QueryError::NegativeRadius(-1.0)),
        (
            Vec3::ZERO,
            -f32::MIN_POSITIVE,
            QueryError::NegativeRadius(-f32::MIN_POSITIVE),
        ),
    ];
    for (c, r, expected) in cases {
        let mut out = vec![junk; 3];
        assert_eq!(
            f.bounds.query_sphere(c, r, QueryFilter::ALL, &mut out),
            Err(expected)
        );
        assert!(out.is_empty(), "{c} {r}");
        assert!(!expected.to_string().is_empty());
    }
    // −0 is not negative.
    let mut out = Vec::new();
    assert_eq!(
        f.bounds
            .query_sphere(Vec3::ZERO, -0.0, QueryFilter::ALL, &mut out),
        Ok(())
    );
    assert_eq!(out.len(), 1);
}

#[test]
fn the_ray_query_refuses_non_finite_arguments_and_zero_directions_and_leaves_out_empty() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let o = f.object(n, aabb([-1.0; 3], [1.0; 3]));
    f.run();
    let mut seed = Vec::new();
    f.bounds
        .query_ray(
            Vec3::new(0.0, 0.0, 5.0),
            Vec3::NEG_Z,
            QueryFilter::ALL,
            &mut seed,
        )
        .unwrap();
    assert_eq!(seed.len(), 1);
    assert_eq!(seed[0].object, o);
    let cases = [
        (
            Vec3::new(f32::NAN, 0.0, 0.0),
            Vec3::X,
            QueryError::NonFinite("ray"),
        ),
        (
            Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
            Vec3::X,
            QueryError::NonFinite("ray"),
        ),
        (
            Vec3::ZERO,
            Vec3::new(0.0, f32::NAN, 1.0),
            QueryError::NonFinite("ray"),
        ),
        (
            Vec3::ZERO,
            Vec3::new(f32::INFINITY, 0.0, 0.0),
            QueryError::NonFinite("ray"),
        ),
        (Vec3::ZERO, Vec3::ZERO, QueryError::ZeroDirection),
        (
            Vec3::ZERO,
            Vec3::new(-0.0, 0.0, -0.0),
            QueryError::ZeroDirection,
        ),
    ];
    for (origin, dir, expected) in cases {
        let mut out = seed.clone();
        assert_eq!(
            f.bounds.query_ray(origin, dir, QueryFilter::ALL, &mut out),
            Err(expected)
        );
        assert!(out.is_empty(), "{origin} {dir}");
        assert!(!expected.to_string().is_empty());
    }
}

#[test]
fn a_frustum_refuses_a_non_finite_matrix() {
    let good = front_camera().view();
    for (col, row) in [(0, 0), (3, 2), (2, 3)] {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let mut m = good;
            m.col_mut(col)[row] = bad;
            assert_eq!(
                Frustum::from_view_projection(m),
                Err(FrustumError::NonFinite)
            );
            assert_eq!(
                Frustum::new(m, DepthRange::MinusOneToOne),
                Err(FrustumError::NonFinite)
            );
        }
    }
    assert!(!FrustumError::NonFinite.to_string().is_empty());
}

#[test]
fn a_box_refuses_non_finite_corners_and_inverted_axes_naming_the_first_one() {
    let (lo, hi) = (Vec3::ZERO, Vec3::ONE);
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for axis in 0..3 {
            let mut m = lo;
            m[axis] = bad;
            match Aabb::new(m, hi) {
                Err(AabbError::NonFinite { min, max }) => {
                    assert_eq!(max, hi);
                    assert!(min[axis].is_nan() || min[axis] == bad);
                }
                other => panic!("{m} .. {hi}: {other:?}"),
            }
            let mut x = hi;
            x[axis] = bad;
            assert!(matches!(Aabb::new(lo, x), Err(AabbError::NonFinite { .. })));
            assert!(matches!(
                Aabb::from_center(m, Vec3::ONE),
                Err(AabbError::NonFinite { .. })
            ));
            assert!(matches!(
                Aabb::from_center(Vec3::ZERO, x),
                Err(AabbError::NonFinite { .. })
            ));
        }
    }
    // Non-finite wins over inverted.
    assert!(matches!(
        Aabb::new(Vec3::new(5.0, f32::NAN, 0.0), Vec3::ZERO),
        Err(AabbError::NonFinite { .. })
    ));
    let min = Vec3::new(0.0, 3.0, 2.0);
    let max = Vec3::new(1.0, 2.0, 1.0);
    assert_eq!(
        Aabb::new(min, max),
        Err(AabbError::Inverted { axis: 1, min, max })
    );
    let min = Vec3::new(2.0, 0.0, 2.0);
    assert_eq!(
        Aabb::new(min, max),
        Err(AabbError::Inverted { axis: 0, min, max })
    );
    let e = Aabb::new(Vec3::new(0.0, 0.0, 1.0), Vec3::ZERO).unwrap_err();
    assert!(e.to_string().contains('z'), "{e}");
    // Points, and negative half-extents (taken by absolute value), are fine.
    assert_eq!(Aabb::new(hi, hi).unwrap().half_extents(), Vec3::ZERO);
    let c = Aabb::from_center(Vec3::ONE, Vec3::new(-1.0, 2.0, -0.5)).unwrap();
    assert_eq!(
        (c.min(), c.max()),
        (Vec3::new(0.0, -1.0, 0.5), Vec3::new(2.0, 3.0, 1.5))
    );
}

#[test]
fn every_query_clears_its_buffer_and_answers_the_same_when_called_again() {
    let mut f = Frame::new();
    let n = f.node([0.0; 3]);
    let kid = f.child(n, [3.0, 0.0, 0.0]);
    let a = f.object(n, aabb([-1.0; 3], [1.0; 3]));
    let b = f.object(kid, aabb([-1.0; 3], [1.0; 3]));
    f.run();
    let stranger = f.world.spawn(());
    let junk = QueryHit {
        object: stranger,
        node: stranger,
    };
    let mut out = vec![junk; 5];
    let q = aabb([-2.0; 3], [5.0; 3]);
    f.bounds.query_box(&q, QueryFilter::ALL, &mut out);
    let first = out.clone();
    assert_eq!(
        first.iter().map(|h| h.object).collect::<Vec<_>>(),
        vec![a, b]
    );
    f.bounds.query_box(&q, QueryFilter::ALL, &mut out);
    assert_eq!(out, first);
    f.bounds
        .query_sphere(Vec3::ZERO, 1.0, QueryFilter::ALL, &mut out)
        .unwrap();
    let sphere = out.clone();
    assert_eq!(sphere.iter().map(|h| h.object).collect::<Vec<_>>(), vec![a]);
    f.bounds
        .query_sphere(Vec3::ZERO, 1.0, QueryFilter::ALL, &mut out)
        .unwrap();
    assert_eq!(out, sphere);
    let mut rays = Vec::new();
    f.bounds
        .query_ray(
            Vec3::new(-5.0, 0.0, 0.0),
            Vec3::X,
            QueryFilter::ALL,
            &mut rays,
        )
        .unwrap();
    let ray = rays.clone();
    assert_eq!(ray.len(), 2);
    f.bounds
        .query_ray(
            Vec3::new(-5.0, 0.0, 0.0),
            Vec3::X,
            QueryFilter::ALL,
            &mut rays,
        )
        .unwrap();
    assert_eq!(rays, ray);
    // A query that finds nothing empties the buffer too.
    f.bounds
        .query_box(&aabb([50.0; 3], [51.0; 3]), QueryFilter::ALL, &mut out);
    assert!(out.is_empty());
    let mut items = Vec::new();
    let frustum = front_camera().frustum_zero_to_one();
    f.bounds
        .query_frustum(&f.cache, &frustum, u32::MAX, &mut items)
        .unwrap();
    let render = items.clone();
    f.bounds
        .query_frustum(&f.cache, &frustum, u32::MAX, &mut items)
        .unwrap();
    assert_eq!(items, render);
    f.bounds
        .query_frustum(&f.cache, &frustum, 0, &mut items)
        .unwrap();
    assert!(items.is_empty());
}

// ---------------------------------------------------------------------------
// Random scenes, edits and queries

/// The known order bugs (the two ignored tests above) need one entity to be
/// removed from and put back under the same node within one frame; while
/// this is set the random edits avoid that: they touch each entity's
/// hierarchy or attachment at most once per frame and leave out the
/// `Reattach` and `Rejoin` edits. Set it to `false` once the bugs are fixed
/// (with it off, this proptest finds them within a few thousand cases).
const AVOID_KNOWN_BUGS: bool = false;

use hecs_scene_tests::TrsSpec as Trs;

fn trs() -> impl Strategy<Value = Trs> {
    (
        proptest::array::uniform3(-5.0f32..5.0),
        proptest::array::uniform3(-1.0f32..1.0),
        -3.2f32..3.2,
        proptest::array::uniform3(prop_oneof![8 => 0.3f32..2.0, 1 => -2.0f32..-0.3]),
    )
        .prop_map(|(t, axis, angle, s)| Trs { t, axis, angle, s })
}

#[derive(Clone, Debug)]
struct ObjectSpec {
    node: Option<Index>,
    bounds: Option<([f32; 3], [f32; 3])>,
    mask: u32,
    visible: bool,
}

const MASKS: [u32; 6] = [u32::MAX, 1, 2, 4, 6, 0x8000_0000];

fn object_spec() -> impl Strategy<Value = ObjectSpec> {
    (
        proptest::option::weighted(0.9, any::<Index>()),
        proptest::option::weighted(
            0.85,
            (
                proptest::array::uniform3(-2.0f32..2.0),
                proptest::array::uniform3(prop_oneof![1 => Just(0.0f32), 4 => 0.0f32..3.0]),
            ),
        ),
        proptest::sample::select(MASKS.to_vec()),
        proptest::bool::weighted(0.8),
    )
        .prop_map(|(node, bounds, mask, visible)| ObjectSpec {
            node,
            bounds,
            mask,
            visible,
        })
}

fn local_bounds(b: &([f32; 3], [f32; 3])) -> LocalBounds {
    let lo = Vec3::from(b.0);
    LocalBounds(Aabb::new(lo, lo + Vec3::from(b.1)).unwrap())
}

#[derive(Clone, Debug)]
enum Edit {
    Move(Index, Trs),
    Reparent(Index, Option<Index>),
    Attach(Index, Index),
    Detach(Index),
    Despawn(Index, u8),
    DespawnObject(Index),
    Hide(Index, bool),
    Mask(Index, u32),
    SpawnObject(ObjectSpec),
    SpawnNode(Option<Index>, Trs),
    Track(Index, Index),
    /// Detach an object and attach it to the same node again (it goes last).
    Reattach(Index),
    /// Detach a child and give it its parent again (it goes last).
    Rejoin(Index),
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<Index>(), trs()).prop_map(|(n, t)| Edit::Move(n, t)),
        2 => (any::<Index>(), proptest::option::of(any::<Index>())).prop_map(|(n, p)| Edit::Reparent(n, p)),
        2 => (any::<Index>(), any::<Index>()).prop_map(|(o, n)| Edit::Attach(o, n)),
        2 => any::<Index>().prop_map(Edit::Detach),
        1 => (any::<Index>(), 0u8..3).prop_map(|(n, m)| Edit::Despawn(n, m)),
        1 => any::<Index>().prop_map(Edit::DespawnObject),
        2 => (any::<Index>(), any::<bool>()).prop_map(|(o, v)| Edit::Hide(o, v)),
        1 => (any::<Index>(), proptest::sample::select(MASKS.to_vec())).prop_map(|(o, m)| Edit::Mask(o, m)),
        1 => object_spec().prop_map(Edit::SpawnObject),
        1 => (proptest::option::of(any::<Index>()), trs()).prop_map(|(p, t)| Edit::SpawnNode(p, t)),
        1 => (any::<Index>(), any::<Index>()).prop_map(|(n, t)| Edit::Track(n, t)),
        1 => any::<Index>().prop_map(Edit::Reattach),
        1 => any::<Index>().prop_map(Edit::Rejoin),
    ]
}

fn vec3_in(lo: f32, hi: f32) -> impl Strategy<Value = Vec3> {
    proptest::array::uniform3(lo..hi).prop_map(Vec3::from)
}

fn camera() -> impl Strategy<Value = Camera> {
    (
        vec3_in(-20.0, 20.0),
        vec3_in(-5.0, 5.0),
        20.0f32..120.0,
        0.5f32..2.5,
        0.05f32..2.0,
        1.0f32..80.0,
    )
        .prop_filter(
            "a camera needs a direction away from +Y",
            |(eye, target, ..)| {
                let f = (*target - *eye).normalize_or_zero();
                f != Vec3::ZERO && f.cross(Vec3::Y).length() > 0.05
            },
        )
        .prop_map(|(eye, target, fov, aspect, near, depth)| Camera {
            eye,
            target,
            fov_y: fov.to_radians(),
            aspect,
            near,
            far: near + depth,
        })
}

fn query() -> impl Strategy<Value = (Query, QueryFilter)> {
    let q = prop_oneof![
        (vec3_in(-15.0, 15.0), vec3_in(0.0, 15.0)).prop_map(|(lo, s)| Query::Box(lo, s)),
        (vec3_in(-15.0, 15.0), prop_oneof![1 => Just(0.0f32), 5 => 0.0f32..12.0])
            .prop_map(|(c, r)| Query::Sphere(c, r)),
        (
            vec3_in(-20.0, 20.0),
            prop_oneof![
                4 => vec3_in(-3.0, 3.0),
                1 => proptest::sample::select(vec![Vec3::X, Vec3::NEG_Y, Vec3::Z, Vec3::new(0.0, 2.0, -2.0)]),
            ]
        )
            .prop_filter("a direction", |(_, d)| d.length() > 1e-3)
            .prop_map(|(o, d)| Query::Ray(o, d)),
        (camera(), any::<bool>()).prop_map(|(c, gl)| Query::Frustum(c, gl)),
    ];
    (
        q,
        proptest::sample::select(vec![u32::MAX, u32::MAX, 1, 2, 3, 0x8000_0000, 0]),
        any::<bool>(),
    )
        .prop_map(|(q, mask, visible_only)| (q, QueryFilter { mask, visible_only }))
}

fn pick(v: &[Entity], i: &Index) -> Option<Entity> {
    (!v.is_empty()).then(|| v[i.index(v.len())])
}

fn live_nodes(world: &World) -> Vec<Entity> {
    let mut v: Vec<Entity> = world
        .iter()
        .map(|e| e.entity())
        .filter(|&e| is_live_node(world, e))
        .collect();
    v.sort_by_key(|e| e.id());
    v
}

struct Harness {
    objects: Vec<Entity>,
    /// Entities whose hierarchy or attachment was edited this frame.
    touched: HashSet<Entity>,
}

impl Harness {
    fn spawn_object(&mut self, world: &mut World, nodes: &[Entity], spec: &ObjectSpec) {
        let o = world.spawn((Visible(spec.visible), QueryMask(spec.mask)));
        if let Some(b) = &spec.bounds {
            world.insert_one(o, local_bounds(b)).unwrap();
        }
        if let Some(n) = spec.node.as_ref().and_then(|n| pick(nodes, n)) {
            world.attach_object(n, o).unwrap();
        }
        self.objects.push(o);
        self.touched.insert(o);
    }

    /// Whether `e` may take a hierarchy or attachment edit this frame.
    fn may_touch(&mut self, e: Entity) -> bool {
        !AVOID_KNOWN_BUGS || self.touched.insert(e)
    }

    fn apply(&mut self, world: &mut World, edit: &Edit) {
        let nodes = live_nodes(world);
        let objects: Vec<Entity> = self
            .objects
            .iter()
            .copied()
            .filter(|&o| world.contains(o))
            .collect();
        match edit {
            Edit::Move(n, t) => {
                if let Some(n) = pick(&nodes, n) {
                    world.node_mut(n).unwrap().set_local(t.local()).unwrap();
                }
            }
            Edit::Reparent(n, p) => {
                let Some(n) = pick(&nodes, n) else { return };
                if !self.may_touch(n) {
                    return;
                }
                match p.as_ref().and_then(|p| pick(&nodes, p)) {
                    Some(p) => drop(world.set_parent(n, p)),
                    None => world.detach(n).unwrap(),
                }
            }
            Edit::Attach(o, n) => {
                if let (Some(o), Some(n)) = (pick(&objects, o), pick(&nodes, n))
                    && self.may_touch(o)
                {
                    let _ = world.attach_object(n, o);
                }
            }
            Edit::Detach(o) => {
                if let Some(o) = pick(&objects, o)
                    && self.may_touch(o)
                {
                    world.detach_object(o).unwrap();
                }
            }
            Edit::Despawn(n, mode) => {
                let Some(n) = pick(&nodes, n) else { return };
                match mode {
                    0 => world.despawn_node(n).unwrap(),
                    1 => drop(world.despawn_recursive(n).unwrap()),
                    _ => drop(world.despawn_recursive_with_objects(n).unwrap()),
                }
            }
            Edit::DespawnObject(o) => {
                if let Some(o) = pick(&objects, o) {
                    world.despawn(o).unwrap();
                }
            }
            Edit::Hide(o, v) => {
                if let Some(o) = pick(&objects, o) {
                    world.insert_one(o, Visible(*v)).unwrap();
                }
            }
            Edit::Mask(o, m) => {
                if let Some(o) = pick(&objects, o) {
                    world.insert_one(o, QueryMask(*m)).unwrap();
                }
            }
            Edit::SpawnObject(spec) => self.spawn_object(world, &nodes, spec),
            Edit::SpawnNode(p, t) => match p.as_ref().and_then(|p| pick(&nodes, p)) {
                Some(p) => drop(world.spawn_child(p, t.local()).unwrap()),
                None => drop(world.spawn_node(t.local())),
            },
            Edit::Reattach(o) => {
                let Some(o) = pick(&objects, o) else { return };
                if AVOID_KNOWN_BUGS || !self.may_touch(o) {
                    return;
                }
                if let Some(n) = hecs_scene::attached_node(world, o) {
                    world.detach_object(o).unwrap();
                    world.attach_object(n, o).unwrap();
                }
            }
            Edit::Rejoin(n) => {
                let Some(n) = pick(&nodes, n) else { return };
                if AVOID_KNOWN_BUGS || !self.may_touch(n) {
                    return;
                }
                if let Some(p) = reference_parent(world, n) {
                    world.detach(n).unwrap();
                    world.set_parent(n, p).unwrap();
                }
            }
            Edit::Track(n, t) => {
                if let (Some(n), Some(t)) = (pick(&nodes, n), pick(&nodes, t)) {
                    let _ = world.node_mut(n).unwrap().set_auto_tracking(
                        Some(t),
                        Vec3::NEG_Z,
                        Vec3::ZERO,
                    );
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 256,
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// On random forests with random objects (boxes or none, masks,
    /// hidden ones) under random edits, every box, sphere, ray and frustum
    /// query (both depth ranges, random masks and `visible_only`) returns
    /// what the brute force over every object says, in the §7 order (rays:
    /// by distance along the normalised direction, ties in that order), and
    /// the same again when asked twice with the same buffer.
    #[test]
    fn every_query_equals_brute_force_on_random_scenes_under_random_edits(
        nodes in proptest::collection::vec((proptest::option::weighted(0.7, any::<Index>()), trs()), 1..10),
        objects in proptest::collection::vec(object_spec(), 0..16),
        frames in proptest::collection::vec(
            (proptest::collection::vec(edit(), 0..5), proptest::collection::vec(query(), 1..5)),
            1..5,
        ),
    ) {
        let mut f = Frame::new();
        let mut spawned: Vec<Entity> = Vec::new();
        for (p, t) in &nodes {
            let n = match p.as_ref().and_then(|p| pick(&spawned, p)) {
                Some(p) => f.world.spawn_child(p, t.local()).unwrap(),
                None => f.world.spawn_node(t.local()),
            };
            spawned.push(n);
        }
        let mut h = Harness { objects: Vec::new(), touched: HashSet::new() };
        for spec in &objects {
            h.spawn_object(&mut f.world, &spawned, spec);
        }
        f.run();
        for (k, (edits, queries)) in frames.iter().enumerate() {
            if k > 0 {
                h.touched.clear();
                for e in edits {
                    h.apply(&mut f.world, e);
                }
                f.run();
            }
            let expected = reference_node_order(&f.world);
            prop_assert_eq!(f.bounds.nodes(), expected.as_slice());
            for (q, filter) in queries {
                if let Err(e) = check_query(&f.world, &f.cache, &f.bounds, q, *filter) {
                    return Err(TestCaseError::fail(format!("frame {k}, {q:?}, {filter:?}: {e}")));
                }
                // Asked twice with the same buffers: the same answers.
                if let Err(e) = check_query(&f.world, &f.cache, &f.bounds, q, *filter) {
                    return Err(TestCaseError::fail(format!("frame {k} again, {q:?}: {e}")));
                }
            }
            let mut a = Vec::new();
            f.bounds.query_box(&everything(), QueryFilter::ALL, &mut a);
            let mut b = a.clone();
            f.bounds.query_box(&everything(), QueryFilter::ALL, &mut b);
            prop_assert_eq!(a, b);
        }
    }
}
