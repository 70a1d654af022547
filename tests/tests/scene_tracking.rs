//! Auto-tracking (docs/SEMANTICS.md §7, "Auto-tracking") and the OGRE 1.12
//! values of tests/oracle/expected/scene_nodes.json, made by
//! tests/oracle/ogre/scene_nodes.py (see its docstring for the exact OGRE
//! calls): derived orientations of auto-tracking nodes frame by frame,
//! `AxisAlignedBox::transform` and `SceneNode::_getWorldAABB`,
//! `Camera::isVisible(AxisAlignedBox)` and `Ray::intersects(AxisAlignedBox)`.
//! Then the tracking rules one by one: lost targets, the subtree refreshed
//! in the same frame, parents first, roll kept without a fixed yaw axis,
//! the offset in world space, and the errors of `set_auto_tracking`.

use glam::camera::rh::proj::{directx, opengl};
use glam::camera::rh::view::look_at_mat4;
use glam::{Mat4, Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    Aabb, AutoTrack, BoundsCache, DepthRange, FixedYawAxis, Frustum, LocalBounds, LocalTransform,
    NodeError, QueryFilter, Scene, SceneGraphExt, TrackingReport, TransformCache, TransformSpace,
    Visible, WorldTransform, propagate_transforms, rotation_arc, track_targets, update_bounds,
};
use hecs_scene_tests::{
    EntityState, assert_quat_near, assert_vec3_near, quat_near, snapshot, stored_world, vec3_near,
};
use std::collections::HashMap;
use std::path::Path;
use std::sync::OnceLock;

/// The tolerance against OGRE's tracking values (quaternion components,
/// positions relative to their size) and boxes (relative).
const TOL: f32 = 1e-5;

// ---------------------------------------------------------------------------
// A small JSON reader (the test crate has no JSON dependency)

#[derive(Clone, Debug)]
enum Json {
    Null,
    Bool(bool),
    /// The number as written, parsed on use (straight to `f32`, as OGRE's
    /// values were printed: the shortest decimal of each float32).
    Num(String),
    Str(String),
    Arr(Vec<Json>),
    Obj(Vec<(String, Json)>),
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn ws(&mut self) {
        while self.i < self.s.len() && self.s[self.i].is_ascii_whitespace() {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) {
        self.ws();
        assert_eq!(
            self.s.get(self.i),
            Some(&c),
            "JSON: expected {:?} at {}",
            c as char,
            self.i
        );
        self.i += 1;
    }

    fn peek(&mut self) -> u8 {
        self.ws();
        *self.s.get(self.i).expect("JSON: unexpected end")
    }

    fn value(&mut self) -> Json {
        match self.peek() {
            b'{' => {
                self.eat(b'{');
                let mut fields = Vec::new();
                if self.peek() == b'}' {
                    self.eat(b'}');
                    return Json::Obj(fields);
                }
                loop {
                    let key = self.string();
                    self.eat(b':');
                    fields.push((key, self.value()));
                    if self.peek() == b',' {
                        self.eat(b',');
                    } else {
                        self.eat(b'}');
                        return Json::Obj(fields);
                    }
                }
            }
            b'[' => {
                self.eat(b'[');
                let mut items = Vec::new();
                if self.peek() == b']' {
                    self.eat(b']');
                    return Json::Arr(items);
                }
                loop {
                    items.push(self.value());
                    if self.peek() == b',' {
                        self.eat(b',');
                    } else {
                        self.eat(b']');
                        return Json::Arr(items);
                    }
                }
            }
            b'"' => Json::Str(self.string()),
            b't' => self.word("true", Json::Bool(true)),
            b'f' => self.word("false", Json::Bool(false)),
            b'n' => self.word("null", Json::Null),
            _ => {
                let start = self.i;
                while self.i < self.s.len()
                    && matches!(
                        self.s[self.i],
                        b'-' | b'+' | b'.' | b'e' | b'E' | b'0'..=b'9'
                    )
                {
                    self.i += 1;
                }
                assert!(self.i > start, "JSON: unexpected byte at {start}");
                Json::Num(String::from_utf8(self.s[start..self.i].to_vec()).unwrap())
            }
        }
    }

    fn word(&mut self, w: &str, v: Json) -> Json {
        assert!(
            self.s[self.i..].starts_with(w.as_bytes()),
            "JSON: bad literal at {}",
            self.i
        );
        self.i += w.len();
        v
    }

    fn string(&mut self) -> String {
        self.eat(b'"');
        let mut out = String::new();
        loop {
            let c = self.s[self.i];
            self.i += 1;
            match c {
                b'"' => return out,
                b'\\' => {
                    let e = self.s[self.i];
                    self.i += 1;
                    match e {
                        b'n' => out.push('\n'),
                        b't' => out.push('\t'),
                        b'r' => out.push('\r'),
                        b'b' => out.push('\u{8}'),
                        b'f' => out.push('\u{c}'),
                        b'u' => {
                            let hex = std::str::from_utf8(&self.s[self.i..self.i + 4]).unwrap();
                            self.i += 4;
                            let code = u32::from_str_radix(hex, 16).unwrap();
                            out.push(char::from_u32(code).unwrap_or('\u{fffd}'));
                        }
                        other => out.push(other as char),
                    }
                }
                _ => {
                    // Multi-byte UTF-8 passes through byte by byte.
                    let start = self.i - 1;
                    let mut end = self.i;
                    while end < self.s.len() && (self.s[end] & 0xC0) == 0x80 {
                        end += 1;
                    }
                    out.push_str(std::str::from_utf8(&self.s[start..end]).unwrap());
                    self.i = end;
                }
            }
        }
    }
}

fn parse(text: &str) -> Json {
    let mut p = Parser {
        s: text.as_bytes(),
        i: 0,
    };
    let v = p.value();
    p.ws();
    assert_eq!(p.i, p.s.len(), "JSON: trailing bytes");
    v
}

impl Json {
    #[track_caller]
    fn get(&self, key: &str) -> &Json {
        match self {
            Json::Obj(fields) => fields
                .iter()
                .find(|(k, _)| k == key)
                .map(|(_, v)| v)
                .unwrap_or_else(|| panic!("JSON: no field {key:?}")),
            _ => panic!("JSON: not an object looking for {key:?}"),
        }
    }

    fn fields(&self) -> &[(String, Json)] {
        match self {
            Json::Obj(fields) => fields,
            _ => panic!("JSON: not an object"),
        }
    }

    fn items(&self) -> &[Json] {
        match self {
            Json::Arr(items) => items,
            _ => panic!("JSON: not an array"),
        }
    }

    fn f32(&self) -> f32 {
        match self {
            Json::Num(s) => s.parse().unwrap(),
            _ => panic!("JSON: not a number: {self:?}"),
        }
    }

    fn f64(&self) -> f64 {
        match self {
            Json::Num(s) => s.parse().unwrap(),
            _ => panic!("JSON: not a number: {self:?}"),
        }
    }

    fn str(&self) -> &str {
        match self {
            Json::Str(s) => s,
            _ => panic!("JSON: not a string: {self:?}"),
        }
    }

    fn bool(&self) -> bool {
        match self {
            Json::Bool(b) => *b,
            _ => panic!("JSON: not a boolean: {self:?}"),
        }
    }

    fn is_null(&self) -> bool {
        matches!(self, Json::Null)
    }

    fn floats(&self) -> Vec<f32> {
        self.items().iter().map(Json::f32).collect()
    }

    fn vec3(&self) -> Vec3 {
        let v = self.floats();
        assert_eq!(v.len(), 3);
        Vec3::new(v[0], v[1], v[2])
    }

    /// `[x, y, z, w]`.
    fn quat(&self) -> Quat {
        let v = self.floats();
        assert_eq!(v.len(), 4);
        Quat::from_xyzw(v[0], v[1], v[2], v[3])
    }

    /// 16 numbers, column-major.
    fn mat4(&self) -> Mat4 {
        let v = self.floats();
        Mat4::from_cols_array(&v.try_into().unwrap())
    }
}

fn oracle() -> &'static Json {
    static ORACLE: OnceLock<Json> = OnceLock::new();
    ORACLE.get_or_init(|| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("oracle/expected/scene_nodes.json");
        let text =
            std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        parse(&text)
    })
}

// ---------------------------------------------------------------------------
// Building the oracle's scenes

/// Spawns the nodes of a case (parents listed first) with OGRE's settings:
/// position, orientation, scale, inherit orientation, fixed yaw axis.
fn build_nodes(world: &mut World, nodes: &Json) -> HashMap<String, Entity> {
    let mut by_name = HashMap::new();
    for nd in nodes.items() {
        let local = LocalTransform::new(
            nd.get("position").vec3(),
            nd.get("orientation").quat(),
            nd.get("scale").vec3(),
        );
        let parent = nd.get("parent");
        let e = if parent.is_null() {
            world.spawn_node(local)
        } else {
            world.spawn_child(by_name[parent.str()], local).unwrap()
        };
        let mut n = world.node_mut(e).unwrap();
        n.set_inherit_orientation(nd.get("inherit_orientation").bool());
        let axis = nd.get("fixed_yaw_axis");
        if !axis.is_null() {
            n.set_fixed_yaw_axis(Some(axis.vec3())).unwrap();
        }
        by_name.insert(nd.get("name").str().to_owned(), e);
    }
    by_name
}

fn build_trackers(world: &mut World, case: &Json, nodes: &HashMap<String, Entity>) {
    for t in case.get("trackers").items() {
        world
            .node_mut(nodes[t.get("node").str()])
            .unwrap()
            .set_auto_tracking(
                Some(nodes[t.get("target").str()]),
                t.get("local_direction").vec3(),
                t.get("offset").vec3(),
            )
            .unwrap();
    }
}

fn apply_edits(world: &mut World, frame: &Json, nodes: &HashMap<String, Entity>) {
    for e in frame.get("edits").items() {
        let mut n = world.node_mut(nodes[e.get("node").str()]).unwrap();
        for (k, v) in e.fields() {
            match k.as_str() {
                "position" => n.set_position(v.vec3()).unwrap(),
                "orientation" => n.set_rotation(v.quat()).unwrap(),
                _ => {}
            }
        }
    }
}

/// Compares every node of a tracking case with OGRE's values for a frame.
fn check_frame(world: &World, case: &str, k: usize, frame: &Json, nodes: &HashMap<String, Entity>) {
    for (name, ogre) in frame.get("nodes").fields() {
        let e = nodes[name];
        let what = format!("{case}, frame {k}, node {name}");
        let local = world.node(e).unwrap().local();
        let w = stored_world(world, e);
        assert_quat_near(
            local.rotation,
            ogre.get("orientation").quat(),
            TOL,
            &format!("{what}: orientation"),
        );
        assert_quat_near(
            w.rotation,
            ogre.get("derived_orientation").quat(),
            TOL,
            &format!("{what}: derived orientation"),
        );
        assert_vec3_near(
            w.translation,
            ogre.get("derived_position").vec3(),
            TOL,
            &format!("{what}: derived position"),
        );
        // Between passes too, the handle's derived values are these.
        let current = world.node(e).unwrap().world_transform();
        assert!(
            quat_near(current.rotation, w.rotation, TOL),
            "{what}: handle"
        );
    }
}

// ---------------------------------------------------------------------------
// OGRE's values

#[test]
fn the_oracle_file_comes_from_ogre_1_12() {
    let o = oracle().get("oracle");
    assert_eq!(o.get("tool").str(), "OGRE");
    assert!(o.get("version").str().starts_with("1.12"));
    assert_eq!(o.get("script").str(), "tests/oracle/ogre/scene_nodes.py");
    for key in ["tracking", "boxes", "frustums", "rays"] {
        assert!(!oracle().get(key).items().is_empty(), "{key}");
    }
}

#[test]
fn ogre_auto_tracking_orientations_are_matched_frame_by_frame() {
    for case in oracle().get("tracking").items() {
        let name = case.get("name").str();
        let mut world = World::new();
        let mut cache = TransformCache::new();
        let nodes = build_nodes(&mut world, case.get("nodes"));
        build_trackers(&mut world, case, &nodes);
        for (k, frame) in case.get("frames").items().iter().enumerate() {
            apply_edits(&mut world, frame, &nodes);
            propagate_transforms(&mut world, &mut cache);
            let report = track_targets(&mut world, &mut cache);
            assert_eq!(report.tracked, case.get("trackers").items().len(), "{name}");
            assert!(report.lost.is_empty(), "{name}");
            check_frame(&world, name, k, frame, &nodes);
        }
    }
}

#[test]
fn ogre_auto_tracking_orientations_are_matched_through_scene_update() {
    for case in oracle().get("tracking").items() {
        let name = case.get("name").str();
        let mut world = World::new();
        let mut scene = Scene::new();
        let nodes = build_nodes(&mut world, case.get("nodes"));
        build_trackers(&mut world, case, &nodes);
        for (k, frame) in case.get("frames").items().iter().enumerate() {
            apply_edits(&mut world, frame, &nodes);
            let report = scene.update(&mut world, 1.0 / 60.0);
            assert_eq!(report.tracking.tracked, case.get("trackers").items().len());
            check_frame(&world, name, k, frame, &nodes);
        }
    }
}

#[track_caller]
fn assert_box_near(got: Option<Aabb>, min: Vec3, max: Vec3, what: &str) {
    let g = got.unwrap_or_else(|| panic!("{what}: no box"));
    assert!(
        vec3_near(g.min(), min, TOL) && vec3_near(g.max(), max, TOL),
        "{what}: got {g}, OGRE {min} .. {max}"
    );
}

#[test]
fn ogre_box_transforms_and_node_world_boxes_are_matched() {
    for case in oracle().get("boxes").items() {
        let name = case.get("name").str();
        let mut world = World::new();
        let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
        let nodes = build_nodes(&mut world, case.get("nodes"));
        let mut objects = Vec::new();
        for od in case.get("objects").items() {
            let b = Aabb::new(od.get("min").vec3(), od.get("max").vec3()).unwrap();
            let o = world.spawn((LocalBounds(b), Visible(od.get("visible").bool())));
            let node = nodes[od.get("node").str()];
            world.attach_object(node, o).unwrap();
            objects.push((o, node, b, od));
        }
        propagate_transforms(&mut world, &mut cache);
        update_bounds(&world, &cache, &mut bounds);
        // The full transforms: T · R · S of the derived values, as OGRE's.
        for (node, m) in case.get("full_transforms").fields() {
            let ours = Mat4::from(stored_world(&world, nodes[node]).matrix());
            let ogre = m.mat4();
            for (a, b) in ours.to_cols_array().iter().zip(ogre.to_cols_array()) {
                assert!(
                    (a - b).abs() <= TOL * 1f32.max(b.abs()),
                    "{name}, {node}: {ours} vs OGRE {ogre}"
                );
            }
        }
        for (o, node, b, od) in &objects {
            let (min, max) = (od.get("world_min").vec3(), od.get("world_max").vec3());
            let what = format!("{name}: object on {}", od.get("node").str());
            assert_box_near(bounds.object_bounds(*o), min, max, &what);
            let w = stored_world(&world, *node);
            assert_box_near(
                Some(b.transformed(&w)),
                min,
                max,
                &format!("{what}, Aabb::transformed"),
            );
        }
        for (node, ogre) in case.get("node_world_boxes").fields() {
            let got = bounds.node_bounds(nodes[node]);
            let what = format!("{name}: node {node}");
            if ogre.is_null() {
                assert_eq!(got, None, "{what}: OGRE's box is null");
            } else {
                assert_box_near(got, ogre.get("min").vec3(), ogre.get("max").vec3(), &what);
            }
        }
    }
}

struct OgreCamera {
    eye: Vec3,
    target: Vec3,
    fov_y: f32,
    aspect: f32,
    near: f32,
    far: f32,
    orientation: Quat,
    view: Mat4,
    projection: Mat4,
}

fn ogre_camera(c: &Json) -> OgreCamera {
    OgreCamera {
        eye: c.get("position").vec3(),
        target: c.get("target").vec3(),
        // As the script: radians in double precision, then OGRE's float.
        fov_y: c.get("fov_y_degrees").f64().to_radians() as f32,
        aspect: c.get("aspect").f32(),
        near: c.get("near").f32(),
        far: c.get("far").f32(),
        orientation: c.get("derived_orientation").quat(),
        view: c.get("view").mat4(),
        projection: c.get("projection").mat4(),
    }
}

#[track_caller]
fn assert_mat4_near(a: Mat4, b: Mat4, what: &str) {
    for (x, y) in a.to_cols_array().iter().zip(b.to_cols_array()) {
        assert!(
            (x - y).abs() <= TOL * 1f32.max(y.abs()),
            "{what}: {a} vs {b}"
        );
    }
}

#[test]
fn ogre_camera_matrices_equal_glam_cameras_and_a_looking_node() {
    for case in oracle().get("frustums").items() {
        let name = case.get("name").str();
        let cam = ogre_camera(case.get("camera"));
        assert_mat4_near(
            look_at_mat4(cam.eye, cam.target, Vec3::Y),
            cam.view,
            &format!("{name}: view"),
        );
        assert_mat4_near(
            opengl::perspective(cam.fov_y, cam.aspect, cam.near, cam.far),
            cam.projection,
            &format!("{name}: projection"),
        );
        // A node at the camera with the fixed yaw axis +Y looking at the
        // target turns as OGRE's camera node did.
        let mut world = World::new();
        let n = world.spawn_node(LocalTransform::from_translation(cam.eye));
        let mut h = world.node_mut(n).unwrap();
        h.set_fixed_yaw_axis(Some(Vec3::Y)).unwrap();
        h.look_at(cam.target, TransformSpace::World).unwrap();
        let w = world.node(n).unwrap().world_transform();
        assert_quat_near(
            w.rotation,
            cam.orientation,
            TOL,
            &format!("{name}: camera node"),
        );
        assert_mat4_near(
            w.to_mat4().inverse(),
            cam.view,
            &format!("{name}: node view"),
        );
    }
}

#[test]
fn ogre_camera_visibility_is_matched_by_frusta_from_both_depth_ranges_and_by_the_frustum_query() {
    for case in oracle().get("frustums").items() {
        let name = case.get("name").str();
        let cam = ogre_camera(case.get("camera"));
        let view = look_at_mat4(cam.eye, cam.target, Vec3::Y);
        let frusta = [
            (
                "OGRE's matrices, -1..1",
                Frustum::new(cam.projection * cam.view, DepthRange::MinusOneToOne).unwrap(),
            ),
            (
                "glam directx, 0..1",
                Frustum::from_view_projection(
                    directx::perspective(cam.fov_y, cam.aspect, cam.near, cam.far) * view,
                )
                .unwrap(),
            ),
            (
                "glam opengl, -1..1",
                Frustum::new(
                    opengl::perspective(cam.fov_y, cam.aspect, cam.near, cam.far) * view,
                    DepthRange::MinusOneToOne,
                )
                .unwrap(),
            ),
        ];
        let boxes: Vec<(&str, Aabb, bool, bool)> = case
            .get("boxes")
            .items()
            .iter()
            .map(|b| {
                (
                    b.get("name").str(),
                    Aabb::new(b.get("min").vec3(), b.get("max").vec3()).unwrap(),
                    b.get("visible").bool(),
                    b.get("separated").bool(),
                )
            })
            .collect();
        for (label, frustum) in &frusta {
            for (box_name, b, visible, _) in &boxes {
                assert_eq!(
                    frustum.intersects(b),
                    *visible,
                    "{name} ({label}): box {box_name} {b}"
                );
            }
        }
        // The render list: all boxes on one node (its box encloses them),
        // and each on a root of its own (its node's box is its own box).
        let expected: Vec<usize> = (0..boxes.len()).filter(|&k| boxes[k].2).collect();
        for layout in ["one node", "a root each"] {
            let mut world = World::new();
            let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
            let shared = world.spawn_node(LocalTransform::IDENTITY);
            let objects: Vec<Entity> = boxes
                .iter()
                .map(|(_, b, _, _)| {
                    let node = match layout {
                        "one node" => shared,
                        _ => world.spawn_node(LocalTransform::IDENTITY),
                    };
                    let o = world.spawn((LocalBounds(*b),));
                    world.attach_object(node, o).unwrap();
                    o
                })
                .collect();
            propagate_transforms(&mut world, &mut cache);
            update_bounds(&world, &cache, &mut bounds);
            for (label, frustum) in &frusta {
                let mut out = Vec::new();
                bounds
                    .query_frustum(&cache, frustum, u32::MAX, &mut out)
                    .unwrap();
                let got: Vec<Entity> = out.iter().map(|i| i.object).collect();
                let want: Vec<Entity> = expected.iter().map(|&k| objects[k]).collect();
                assert_eq!(got, want, "{name} ({label}, {layout})");
            }
        }
    }
    // The conservative case: wholly outside, yet not behind any one plane,
    // so OGRE and the library both keep it.
    let conservative = oracle()
        .get("frustums")
        .items()
        .iter()
        .flat_map(|c| c.get("boxes").items())
        .filter(|b| b.get("visible").bool() && b.get("separated").bool())
        .count();
    assert!(conservative >= 1);
}

/// Where the project knowingly reads a ray differently from OGRE: a ray
/// starting on a box's face and pointing away. The project's boxes are
/// closed, so the origin is in the box and the ray hits it at d = 0 (§7:
/// "d = 0 when the origin is inside the box"); OGRE's
/// `Math::intersects(Ray, AxisAlignedBox)` only counts an origin strictly
/// inside, and reports no hit.
const RAY_DIFFERENCES: [&str; 1] = ["origin_on_face_pointing_out"];

#[test]
fn ogre_ray_box_distances_are_matched_along_the_normalised_direction() {
    for r in oracle().get("rays").items() {
        let name = r.get("name").str();
        let (origin, dir) = (r.get("origin").vec3(), r.get("direction").vec3());
        let b = Aabb::new(r.get("min").vec3(), r.get("max").vec3()).unwrap();
        let (hit, distance) = (r.get("hit").bool(), r.get("distance").f32());
        // OGRE counts in multiples of the direction's length.
        let ogre_t = r.get("ogre_t").f32();
        assert!((ogre_t * dir.length() - distance).abs() <= TOL * 1f32.max(distance));
        let mut world = World::new();
        let (mut cache, mut bounds) = (TransformCache::new(), BoundsCache::new());
        let n = world.spawn_node(LocalTransform::IDENTITY);
        let o = world.spawn((LocalBounds(b),));
        world.attach_object(n, o).unwrap();
        propagate_transforms(&mut world, &mut cache);
        update_bounds(&world, &cache, &mut bounds);
        let mut out = Vec::new();
        bounds
            .query_ray(origin, dir, QueryFilter::ALL, &mut out)
            .unwrap();
        let entry = b.ray_entry(origin, dir.normalize());
        if RAY_DIFFERENCES.contains(&name) {
            assert!(!hit, "{name}: OGRE was expected to miss");
            assert_eq!(entry, Some(0.0), "{name}");
            assert_eq!(out.len(), 1, "{name}");
            assert_eq!(out[0].distance, 0.0);
            continue;
        }
        match hit {
            true => {
                assert_eq!(out.len(), 1, "{name}: OGRE hits at {distance}");
                let d = out[0].distance;
                assert!(
                    (d - distance).abs() <= TOL * 1f32.max(distance),
                    "{name}: {d} vs OGRE {distance}"
                );
                assert_eq!(entry, Some(d), "{name}: Aabb::ray_entry");
            }
            false => {
                assert!(out.is_empty(), "{name}: OGRE misses, got {out:?}");
                assert_eq!(entry, None, "{name}");
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Tracking rules

struct Frame {
    world: World,
    cache: TransformCache,
}

impl Frame {
    fn new() -> Self {
        Self {
            world: World::new(),
            cache: TransformCache::new(),
        }
    }

    fn node(&mut self, local: LocalTransform) -> Entity {
        self.world.spawn_node(local)
    }

    fn at(&mut self, p: [f32; 3]) -> Entity {
        self.world
            .spawn_node(LocalTransform::from_translation(Vec3::from(p)))
    }

    fn child(&mut self, parent: Entity, local: LocalTransform) -> Entity {
        self.world.spawn_child(parent, local).unwrap()
    }

    fn track(&mut self, node: Entity, target: Entity, dir: Vec3, offset: Vec3) {
        self.world
            .node_mut(node)
            .unwrap()
            .set_auto_tracking(Some(target), dir, offset)
            .unwrap();
    }

    /// propagate → track.
    fn run(&mut self) -> TrackingReport {
        propagate_transforms(&mut self.world, &mut self.cache);
        track_targets(&mut self.world, &mut self.cache)
    }

    fn world_of(&self, e: Entity) -> WorldTransform {
        stored_world(&self.world, e)
    }

    /// The angle between `node`'s world `dir` axis and the way to `point`
    /// (by `atan2(|a × b|, a · b)` in double precision: `acos` of a float
    /// dot product cannot tell angles below about 5e-4 rad from zero).
    fn aim_error(&self, node: Entity, dir: Vec3, point: Vec3) -> f64 {
        let w = self.world_of(node);
        let a = (w.rotation * dir).as_dvec3();
        let b = (point - w.translation).as_dvec3();
        a.cross(b).length().atan2(a.dot(b))
    }
}

#[track_caller]
fn assert_aims(f: &Frame, node: Entity, dir: Vec3, point: Vec3) {
    let err = f.aim_error(node, dir, point);
    assert!(err < 1e-5, "{node:?} misses {point} by {err} rad");
}

#[test]
fn a_despawned_target_switches_tracking_off_and_the_frame_reports_it_once() {
    let mut f = Frame::new();
    let target = f.at([5.0, 0.0, 0.0]);
    let other = f.at([0.0, 5.0, 0.0]);
    let a = f.at([0.0; 3]);
    let b = f.at([1.0, 0.0, 0.0]);
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    f.track(b, other, Vec3::NEG_Z, Vec3::ZERO);
    assert_eq!(f.run().tracked, 2);
    let turned = f.world_of(a).rotation;
    f.world.despawn_node(target).unwrap();
    let report = f.run();
    assert_eq!(report.lost, vec![(a, target)]);
    assert_eq!(report.tracked, 1);
    assert!(f.world.get::<&AutoTrack>(a).is_err(), "tracking is off");
    assert!(f.world.get::<&AutoTrack>(b).is_ok());
    // a stays as it last turned, and is not reported again.
    assert!(quat_near(f.world_of(a).rotation, turned, 1e-6));
    let next = f.run();
    assert!(next.lost.is_empty());
    assert_eq!(next.tracked, 1);
    // A new node that takes the target's id is not the target.
    let newcomer = f.at([0.0, 0.0, 9.0]);
    assert_eq!(newcomer.id(), target.id());
    f.run();
    assert!(quat_near(f.world_of(a).rotation, turned, 1e-6));
}

#[test]
fn a_target_that_stops_being_a_node_is_lost_too() {
    let mut f = Frame::new();
    let target = f.at([5.0, 0.0, 0.0]);
    let a = f.at([0.0; 3]);
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    f.run();
    f.world.remove_one::<WorldTransform>(target).unwrap();
    let report = f.run();
    assert_eq!(report.lost, vec![(a, target)]);
    assert_eq!(report.tracked, 0);
    assert!(f.world.get::<&AutoTrack>(a).is_err());
}

#[test]
fn scene_update_reports_lost_targets_in_its_frame_report() {
    let mut world = World::new();
    let mut scene = Scene::new();
    let target = world.spawn_node(LocalTransform::from_translation(Vec3::X));
    let a = world.spawn_node(LocalTransform::IDENTITY);
    let b = world.spawn_node(LocalTransform::IDENTITY);
    for n in [a, b] {
        world
            .node_mut(n)
            .unwrap()
            .set_auto_tracking(Some(target), Vec3::NEG_Z, Vec3::ZERO)
            .unwrap();
    }
    let first = scene.update(&mut world, 0.1);
    assert_eq!(first.tracking.tracked, 2);
    assert!(first.tracking.lost.is_empty());
    world.despawn(target).unwrap(); // behind the API's back: the same
    let report = scene.update(&mut world, 0.1);
    let mut lost = report.tracking.lost.clone();
    lost.sort_by_key(|(n, _)| n.to_bits());
    assert_eq!(lost, vec![(a, target), (b, target)]);
    assert_eq!(report.tracking.tracked, 0);
    assert!(scene.update(&mut world, 0.1).tracking.lost.is_empty());
}

#[test]
fn the_subtree_of_a_tracker_is_current_right_after_track_targets() {
    let mut f = Frame::new();
    let target = f.at([3.0, 4.0, -5.0]);
    let base = f.node(LocalTransform::new(
        Vec3::new(1.0, 0.0, 2.0),
        Quat::from_rotation_z(0.4),
        Vec3::new(2.0, 0.5, 1.0),
    ));
    let tracker = f.child(
        base,
        LocalTransform::new(
            Vec3::new(0.5, 1.0, 0.0),
            Quat::from_rotation_x(0.3),
            Vec3::new(1.0, 1.5, 0.75),
        ),
    );
    let kid = f.child(
        tracker,
        LocalTransform::new(
            Vec3::new(0.0, 0.0, -2.0),
            Quat::from_rotation_y(1.0),
            Vec3::new(0.5, 1.0, 2.0),
        ),
    );
    let grandkid = f.child(
        kid,
        LocalTransform::from_translation(Vec3::new(1.0, 1.0, 1.0)),
    );
    let sibling = f.child(base, LocalTransform::from_translation(Vec3::X));
    f.track(tracker, target, Vec3::NEG_Z, Vec3::ZERO);
    propagate_transforms(&mut f.world, &mut f.cache);
    let report = track_targets(&mut f.world, &mut f.cache);
    assert_eq!(report.tracked, 1);
    assert_eq!(report.updated, 3, "the tracker and its two descendants");
    let after_tracking = snapshot(&f.world);
    // A full propagation from scratch changes no world transform.
    propagate_transforms(&mut f.world, &mut TransformCache::new());
    let full = snapshot(&f.world);
    // The nodes' (the caches' sentinels have no world transform).
    let worlds = |s: &[EntityState]| {
        s.iter()
            .filter_map(|e| Some((e.entity, e.world?)))
            .collect::<Vec<_>>()
    };
    assert_eq!(worlds(&after_tracking).len(), 5 + 1);
    for ((e, a), (_, b)) in worlds(&after_tracking).iter().zip(worlds(&full)) {
        let (a, b) = (*a, b);
        assert!(
            hecs_scene_tests::transform_near(&a, &b, 1e-6),
            "{e:?}: {a:?} after tracking, {b:?} after a full propagation"
        );
    }
    hecs_scene_tests::assert_propagated_matches_reference(&f.world, 1e-5);
    assert_aims(&f, tracker, Vec3::NEG_Z, Vec3::new(3.0, 4.0, -5.0));
    let _ = (grandkid, sibling);
    // The next propagation with the same cache finds nothing to do.
    assert_eq!(propagate_transforms(&mut f.world, &mut f.cache).updated, 0);
}

#[test]
fn trackers_run_parents_first_so_a_child_tracker_aims_from_its_parents_new_orientation() {
    let mut f = Frame::new();
    let t1 = f.at([10.0, 0.0, 0.0]);
    let t2 = f.at([0.0, 10.0, -3.0]);
    // The child is spawned (and so stored) before its parent.
    let child = f.at([0.0, 0.0, -2.0]);
    let parent = f.at([0.0; 3]);
    f.world.set_parent(child, parent).unwrap();
    let grandchild = f.child(
        child,
        LocalTransform::from_translation(Vec3::new(1.0, 0.0, 0.0)),
    );
    f.track(child, t2, Vec3::NEG_Z, Vec3::ZERO);
    f.track(grandchild, t1, Vec3::X, Vec3::ZERO);
    f.track(parent, t1, Vec3::NEG_Z, Vec3::ZERO);
    let report = f.run();
    assert_eq!(report.tracked, 3);
    // Each aims exactly at its target after one frame: a parent turned
    // after its child would have swung the child away.
    assert_aims(&f, parent, Vec3::NEG_Z, Vec3::new(10.0, 0.0, 0.0));
    assert_aims(&f, child, Vec3::NEG_Z, Vec3::new(0.0, 10.0, -3.0));
    assert_aims(&f, grandchild, Vec3::X, Vec3::new(10.0, 0.0, 0.0));
    // The same as turning them by hand, parents first.
    let mut g = Frame::new();
    let (u1, u2) = (g.at([10.0, 0.0, 0.0]), g.at([0.0, 10.0, -3.0]));
    let c = g.at([0.0, 0.0, -2.0]);
    let p = g.at([0.0; 3]);
    g.world.set_parent(c, p).unwrap();
    let gc = g.child(
        c,
        LocalTransform::from_translation(Vec3::new(1.0, 0.0, 0.0)),
    );
    propagate_transforms(&mut g.world, &mut g.cache);
    for (n, t, dir) in [
        (p, u1, Vec3::NEG_Z),
        (c, u2, Vec3::NEG_Z),
        (gc, u1, Vec3::X),
    ] {
        let aim = g.world.node(t).unwrap().world_position();
        g.world
            .node_mut(n)
            .unwrap()
            .look_at_with(aim, TransformSpace::World, dir)
            .unwrap();
    }
    propagate_transforms(&mut g.world, &mut g.cache);
    for (a, b) in [(parent, p), (child, c), (grandchild, gc)] {
        assert_quat_near(
            f.world_of(a).rotation,
            g.world_of(b).rotation,
            1e-6,
            "by hand",
        );
    }
}

#[test]
fn a_tracker_aims_at_its_target_as_another_tracker_has_just_moved_it() {
    let mut f = Frame::new();
    let x = f.at([3.0, 0.0, -4.0]);
    let b = f.at([0.0; 3]);
    let t = f.child(
        b,
        LocalTransform::from_translation(Vec3::new(0.0, 0.0, -2.0)),
    );
    let r = f.node(LocalTransform::new(
        Vec3::new(2.0, 1.0, 2.0),
        Quat::from_rotation_y(0.7),
        Vec3::ONE,
    ));
    let a = f.child(
        r,
        LocalTransform::from_translation(Vec3::new(0.5, 0.5, 0.5)),
    );
    f.track(b, x, Vec3::NEG_Z, Vec3::ZERO);
    f.track(a, t, Vec3::NEG_Z, Vec3::ZERO);
    f.run();
    // t now lies 2 ahead of b, towards x: (1.2, 0, −1.6).
    let t_now = f.world_of(t).translation;
    assert_vec3_near(t_now, Vec3::new(1.2, 0.0, -1.6), 1e-5, "t");
    assert_aims(&f, a, Vec3::NEG_Z, t_now);
}

#[test]
fn a_tracker_aims_at_where_its_target_is_in_the_same_frame() {
    let mut f = Frame::new();
    let parent = f.at([0.0; 3]);
    let target = f.child(
        parent,
        LocalTransform::from_translation(Vec3::new(5.0, 0.0, 0.0)),
    );
    let a = f.at([0.0, 0.0, 5.0]);
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    f.run();
    assert_aims(&f, a, Vec3::NEG_Z, Vec3::new(5.0, 0.0, 0.0));
    // The target's parent moves this frame: the tracker follows at once.
    f.world
        .node_mut(parent)
        .unwrap()
        .set_position(Vec3::new(0.0, 7.0, 0.0))
        .unwrap();
    f.run();
    assert_aims(&f, a, Vec3::NEG_Z, Vec3::new(5.0, 7.0, 0.0));
}

#[test]
fn without_a_fixed_yaw_axis_a_tracker_keeps_the_roll_of_its_previous_orientation() {
    let mut f = Frame::new();
    let target = f.at([4.0, 2.0, -6.0]);
    // Both face −Z, with different rolls about it.
    let a = f.node(LocalTransform::from_rotation(Quat::from_rotation_z(0.0)));
    let b = f.node(LocalTransform::from_rotation(Quat::from_rotation_z(1.1)));
    let (qa, qb) = (Quat::IDENTITY, Quat::from_rotation_z(1.1));
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    f.track(b, target, Vec3::NEG_Z, Vec3::ZERO);
    f.run();
    let to = Vec3::new(4.0, 2.0, -6.0);
    for (n, q) in [(a, qa), (b, qb)] {
        assert_aims(&f, n, Vec3::NEG_Z, to);
        let expected = rotation_arc(q * Vec3::NEG_Z, to.normalize()) * q;
        assert_quat_near(
            f.world_of(n).rotation,
            expected,
            1e-6,
            "shortest arc from the last",
        );
    }
    let (ra, rb) = (f.world_of(a).rotation, f.world_of(b).rotation);
    assert!(!quat_near(ra, rb, 1e-3), "the rolls differ");
    // The result depends on the frames before: the target moves on, and a
    // fresh tracker jumping straight to the new place ends up rolled
    // differently from one that went through the first place.
    f.world
        .node_mut(target)
        .unwrap()
        .set_position(Vec3::new(-5.0, 3.0, 1.0))
        .unwrap();
    let c = f.node(LocalTransform::IDENTITY);
    f.track(c, target, Vec3::NEG_Z, Vec3::ZERO);
    f.run();
    let to = Vec3::new(-5.0, 3.0, 1.0);
    assert_aims(&f, a, Vec3::NEG_Z, to);
    assert_aims(&f, c, Vec3::NEG_Z, to);
    assert!(!quat_near(
        f.world_of(a).rotation,
        f.world_of(c).rotation,
        1e-3
    ));
    assert_quat_near(
        f.world_of(a).rotation,
        rotation_arc(ra * Vec3::NEG_Z, to.normalize()) * ra,
        1e-6,
        "second frame",
    );
}

#[test]
fn with_a_fixed_yaw_axis_a_tracker_has_no_roll_whatever_it_did_before() {
    let mut f = Frame::new();
    let target = f.at([4.0, 2.0, -6.0]);
    let a = f.node(LocalTransform::from_rotation(Quat::from_rotation_z(1.1)));
    let b = f.node(LocalTransform::from_rotation(Quat::from_rotation_x(-0.6)));
    for n in [a, b] {
        f.world.insert_one(n, FixedYawAxis(Vec3::Y)).unwrap();
        f.track(n, target, Vec3::NEG_Z, Vec3::ZERO);
    }
    f.run();
    for n in [a, b] {
        assert_aims(&f, n, Vec3::NEG_Z, Vec3::new(4.0, 2.0, -6.0));
        let x = f.world_of(n).rotation * Vec3::X;
        assert!(x.dot(Vec3::Y).abs() < 1e-6, "its X axis stays level: {x}");
    }
    assert_quat_near(
        f.world_of(a).rotation,
        f.world_of(b).rotation,
        1e-6,
        "no memory",
    );
}

#[test]
fn the_offset_is_in_world_space_not_in_the_targets_space() {
    let mut f = Frame::new();
    let holder = f.node(LocalTransform::new(
        Vec3::new(2.0, 0.0, -3.0),
        Quat::from_rotation_x(1.2) * Quat::from_rotation_y(0.5),
        Vec3::new(2.0, 0.5, 3.0),
    ));
    let target = f.child(
        holder,
        LocalTransform::from_translation(Vec3::new(1.0, 1.0, 1.0)),
    );
    let a = f.at([0.0, 0.0, 6.0]);
    let offset = Vec3::new(0.0, 3.0, 0.0);
    f.track(a, target, Vec3::NEG_Z, offset);
    f.run();
    let target_world = f.world_of(target);
    assert_aims(&f, a, Vec3::NEG_Z, target_world.translation + offset);
    let target_space = target_world.transform_point(offset);
    assert!(
        f.aim_error(a, Vec3::NEG_Z, target_space) > 0.05,
        "not the target-space offset"
    );
    let track = *f.world.get::<&AutoTrack>(a).unwrap();
    assert_eq!((track.target(), track.offset()), (target, offset));
}

#[test]
fn the_local_direction_is_normalised_and_is_the_axis_turned_to_the_target() {
    let mut f = Frame::new();
    let target = f.at([0.0, 6.0, 0.0]);
    let a = f.at([0.0; 3]);
    f.track(a, target, Vec3::new(3.0, 0.0, 0.0), Vec3::ZERO);
    assert_eq!(
        f.world.get::<&AutoTrack>(a).unwrap().local_direction(),
        Vec3::X
    );
    f.run();
    assert_aims(&f, a, Vec3::X, Vec3::new(0.0, 6.0, 0.0));
}

#[test]
fn a_tracker_at_its_targets_position_does_not_turn() {
    let mut f = Frame::new();
    let target = f.at([1.0, 2.0, 3.0]);
    let start = Quat::from_rotation_y(0.8);
    let a = f.node(LocalTransform::new(
        Vec3::new(1.0, 2.0, 3.0),
        start,
        Vec3::ONE,
    ));
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    let report = f.run();
    assert!(report.lost.is_empty());
    assert_eq!(f.world_of(a).rotation, start);
}

#[test]
fn set_auto_tracking_refuses_bad_arguments_and_changes_nothing() {
    let mut f = Frame::new();
    let a = f.at([0.0; 3]);
    let target = f.at([1.0; 3]);
    let dead = f.at([2.0; 3]);
    f.world.despawn_node(dead).unwrap();
    let object = f.world.spawn(());
    f.world.attach_object(target, object).unwrap();
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    let before = (snapshot(&f.world), *f.world.get::<&AutoTrack>(a).unwrap());
    let cases: [(Option<Entity>, Vec3, Vec3, NodeError); 7] = [
        (Some(a), Vec3::NEG_Z, Vec3::ZERO, NodeError::TracksItself(a)),
        (
            Some(dead),
            Vec3::NEG_Z,
            Vec3::ZERO,
            NodeError::NoSuchEntity(dead),
        ),
        (
            Some(object),
            Vec3::NEG_Z,
            Vec3::ZERO,
            NodeError::NotANode(object),
        ),
        (
            Some(target),
            Vec3::ZERO,
            Vec3::ZERO,
            NodeError::ZeroLength {
                node: a,
                argument: "local_direction",
            },
        ),
        (
            Some(target),
            Vec3::new(f32::NAN, 0.0, 1.0),
            Vec3::ZERO,
            NodeError::NonFinite {
                node: a,
                argument: "local_direction",
            },
        ),
        (
            Some(target),
            Vec3::NEG_Z,
            Vec3::new(0.0, f32::INFINITY, 0.0),
            NodeError::NonFinite {
                node: a,
                argument: "offset",
            },
        ),
        (
            Some(target),
            Vec3::NEG_Z,
            Vec3::splat(f32::NAN),
            NodeError::NonFinite {
                node: a,
                argument: "offset",
            },
        ),
    ];
    for (t, dir, offset, expected) in cases {
        let got = f
            .world
            .node_mut(a)
            .unwrap()
            .set_auto_tracking(t, dir, offset);
        assert_eq!(got, Err(expected.clone()));
        assert_eq!(
            (snapshot(&f.world), *f.world.get::<&AutoTrack>(a).unwrap()),
            before,
            "{expected:?}"
        );
        assert!(!expected.to_string().is_empty());
    }
    // A dead node has no handle to set tracking on.
    assert_eq!(
        f.world.node_mut(dead).err(),
        Some(NodeError::NoSuchEntity(dead))
    );
    assert_eq!(
        f.world.node_mut(object).err(),
        Some(NodeError::NotANode(object))
    );
}

#[test]
fn switching_tracking_off_leaves_the_node_as_it_last_turned() {
    let mut f = Frame::new();
    let target = f.at([5.0, 0.0, 0.0]);
    let a = f.at([0.0; 3]);
    f.track(a, target, Vec3::NEG_Z, Vec3::ZERO);
    f.run();
    let turned = f.world_of(a).rotation;
    f.world
        .node_mut(a)
        .unwrap()
        .set_auto_tracking(None, Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    assert!(f.world.get::<&AutoTrack>(a).is_err());
    f.world
        .node_mut(target)
        .unwrap()
        .set_position(Vec3::new(0.0, 5.0, 0.0))
        .unwrap();
    let report = f.run();
    assert_eq!(report.tracked, 0);
    assert_eq!(f.world_of(a).rotation, turned);
    // Switching off what is off is fine.
    f.world
        .node_mut(a)
        .unwrap()
        .set_auto_tracking(None, Vec3::ZERO, Vec3::ZERO)
        .unwrap();
}

#[test]
fn queries_see_the_tracked_state_of_the_same_frame() {
    let mut world = World::new();
    let mut scene = Scene::new();
    let target = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 10.0, 0.0)));
    let tracker = world.spawn_node(LocalTransform::IDENTITY);
    let arm = world
        .spawn_child(
            tracker,
            LocalTransform::from_translation(Vec3::new(0.0, 0.0, -4.0)),
        )
        .unwrap();
    let o = world.spawn((LocalBounds(
        Aabb::new(Vec3::splat(-0.5), Vec3::splat(0.5)).unwrap(),
    ),));
    world.attach_object(arm, o).unwrap();
    world
        .node_mut(tracker)
        .unwrap()
        .set_auto_tracking(Some(target), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    scene.update(&mut world, 0.0);
    // The arm points up now: a ray along +Y from below finds it at y = 3.5.
    let mut out = Vec::new();
    scene
        .bounds()
        .query_ray(
            Vec3::new(0.0, -10.0, 0.0),
            Vec3::Y,
            QueryFilter::ALL,
            &mut out,
        )
        .unwrap();
    assert_eq!(out.len(), 1);
    assert!((out[0].distance - 13.5).abs() < 1e-4, "{out:?}");
    let mut render = Vec::new();
    let frustum = Frustum::from_view_projection(
        directx::perspective(0.5, 1.0, 0.1, 100.0)
            * look_at_mat4(Vec3::new(0.0, 4.0, 20.0), Vec3::new(0.0, 4.0, 0.0), Vec3::Y),
    )
    .unwrap();
    scene.render_list(&frustum, u32::MAX, &mut render).unwrap();
    assert_eq!(render.len(), 1);
    let arm_world = stored_world(&world, arm);
    assert_eq!(render[0].world, arm_world.matrix());
    assert!(
        render[0]
            .world
            .translation
            .abs_diff_eq(Vec3::new(0.0, 4.0, 0.0).into(), 1e-5)
    );
}

#[test]
fn tracking_right_after_the_cache_was_cleared_turns_the_tracker() {
    let mut world = World::new();
    let target = world.spawn_node(LocalTransform::from_translation(Vec3::new(0.0, 0.0, -5.0)));
    let tracker = world.spawn_node(LocalTransform::from_translation(Vec3::X * 5.0));
    world
        .node_mut(tracker)
        .unwrap()
        .set_auto_tracking(Some(target), Vec3::NEG_Z, Vec3::ZERO)
        .unwrap();
    let mut scene = Scene::new();
    scene.update(&mut world, 0.0);
    let turned = world.node(tracker).unwrap().world_rotation();
    world
        .node_mut(tracker)
        .unwrap()
        .set_rotation(Quat::IDENTITY)
        .unwrap();
    // Forgotten cache, no propagation in between: the tracker is still
    // turned and its world transform refreshed, from the node handles.
    scene.clear_cache();
    let report = scene.track(&mut world);
    assert_eq!(report.tracked, 1);
    assert!(quat_near(
        world.node(tracker).unwrap().world_rotation(),
        turned,
        1e-5
    ));
}
