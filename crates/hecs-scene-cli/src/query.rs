//! `hecs-scene query`: the objects a box, sphere, ray or camera finds at a
//! clip time (docs/SEMANTICS.md §7), as JSON.

use crate::Failure;
use crate::load::{Loaded, load};
use crate::pose::{Playback, Pose};
use glam::{Mat4, Vec3};
use hecs::Entity;
use hecs_scene::{Aabb, BoundsCache, Frustum, QueryFilter};
use serde::Serialize;
use std::path::PathBuf;

pub(crate) struct QueryArgs {
    pub(crate) file: PathBuf,
    pub(crate) time: f32,
    pub(crate) animation: Option<String>,
    pub(crate) mask: Option<String>,
    pub(crate) visible_only: bool,
    pub(crate) shape: ShapeArgs,
}

/// The shape options as given (clap checks that the camera options come
/// with `--camera`; [`shape`] that exactly one shape is given).
pub(crate) struct ShapeArgs {
    pub(crate) boxed: Option<String>,
    pub(crate) sphere: Option<String>,
    pub(crate) ray: Option<String>,
    pub(crate) camera: Option<String>,
    pub(crate) target: Option<String>,
    pub(crate) up: Option<String>,
    pub(crate) fov_y: f32,
    pub(crate) aspect: f32,
    pub(crate) near: f32,
    pub(crate) far: f32,
}

/// A checked query shape.
#[derive(Debug)]
enum Shape {
    Box(Aabb),
    Sphere(Vec3, f32),
    Ray(Vec3, Vec3),
    Camera(Frustum),
}

#[derive(Serialize)]
struct Output {
    hits: Vec<Hit>,
}

#[derive(Serialize)]
struct Hit {
    object: String,
    node: String,
    /// Rays only: where the ray enters the object's box.
    #[serde(skip_serializing_if = "Option::is_none")]
    distance: Option<f32>,
}

/// `count` comma-separated finite numbers named `what`, for `flag`.
fn numbers(flag: &str, text: &str, what: &str) -> Result<Vec<f32>, Failure> {
    let count = what.split(',').count();
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != count {
        return Err(Failure::usage(format!(
            "{flag} {text}: expected {count} comma-separated numbers {what}, got {}",
            parts.len()
        )));
    }
    parts
        .iter()
        .map(|p| match p.parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(Failure::usage(format!(
                "{flag} {text}: `{p}` is not a finite number"
            ))),
            Err(_) => Err(Failure::usage(format!(
                "{flag} {text}: `{p}` is not a number"
            ))),
        })
        .collect()
}

fn vec3(flag: &str, text: &str, what: &str) -> Result<Vec3, Failure> {
    let v = numbers(flag, text, what)?;
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// A 32-bit mask: decimal or `0x` hex.
pub(crate) fn parse_mask(text: &str) -> Result<u32, Failure> {
    let t = text.trim();
    let parsed = match t.strip_prefix("0x").or_else(|| t.strip_prefix("0X")) {
        Some(hex) => u32::from_str_radix(hex, 16),
        None => t.parse::<u32>(),
    };
    parsed.map_err(|_| {
        Failure::usage(format!(
            "--mask {text}: not a 32-bit mask (decimal 0 to 4294967295, or hex 0x0 to 0xffffffff)"
        ))
    })
}

/// The right-handed view from `eye` to `target` with `up`, under a `0 .. 1`
/// depth perspective (glam's `look_at_mat4` and `directx::perspective`).
fn camera_frustum(s: &ShapeArgs, eye_text: &str) -> Result<Frustum, Failure> {
    let eye = vec3("--camera", eye_text, "ex,ey,ez")?;
    let target_text = s
        .target
        .as_deref()
        .ok_or_else(|| Failure::usage("--camera needs --target x,y,z"))?;
    let target = vec3("--target", target_text, "x,y,z")?;
    let up = match &s.up {
        Some(t) => vec3("--up", t, "x,y,z")?,
        None => Vec3::Y,
    };
    let forward = (target - eye)
        .try_normalize()
        .ok_or_else(|| Failure::usage("--camera and --target are the same point"))?;
    let up_unit = up
        .try_normalize()
        .ok_or_else(|| Failure::usage("--up has zero length"))?;
    if forward.cross(up_unit).length() < 1e-6 {
        return Err(Failure::usage(
            "--up is parallel to the view direction (from --camera to --target)",
        ));
    }
    let finite = |flag: &str, x: f32| {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(Failure::usage(format!("{flag} {x}: not a finite number")))
        }
    };
    let fov = finite("--fov-y", s.fov_y)?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(Failure::usage(format!(
            "--fov-y {fov}: must be between 0 and 180 degrees (exclusive)"
        )));
    }
    let aspect = finite("--aspect", s.aspect)?;
    if aspect <= 0.0 {
        return Err(Failure::usage(format!(
            "--aspect {aspect}: must be positive"
        )));
    }
    let near = finite("--near", s.near)?;
    let far = finite("--far", s.far)?;
    if near <= 0.0 {
        return Err(Failure::usage(format!("--near {near}: must be positive")));
    }
    if far <= near {
        return Err(Failure::usage(format!(
            "--far {far}: must be greater than --near {near}"
        )));
    }
    let view = glam::camera::rh::view::look_at_mat4(eye, target, up);
    let proj = glam::camera::rh::proj::directx::perspective(fov.to_radians(), aspect, near, far);
    let view_projection: Mat4 = proj * view;
    Frustum::from_view_projection(view_projection)
        .map_err(|e| Failure::usage(format!("--camera: {e}")))
}

/// Checks the shape options; the sphere and the ray are checked by the
/// library's own query on an empty cache, so the messages are its own.
fn shape(s: &ShapeArgs) -> Result<Shape, Failure> {
    let given: Vec<&str> = [
        ("--box", s.boxed.is_some()),
        ("--sphere", s.sphere.is_some()),
        ("--ray", s.ray.is_some()),
        ("--camera", s.camera.is_some()),
    ]
    .into_iter()
    .filter_map(|(f, on)| on.then_some(f))
    .collect();
    if given.len() != 1 {
        return Err(Failure::usage(format!(
            "give exactly one of --box, --sphere, --ray or --camera (got {})",
            if given.is_empty() {
                "none".to_owned()
            } else {
                given.join(" and ")
            }
        )));
    }
    if let Some(t) = &s.boxed {
        let v = numbers("--box", t, "x0,y0,z0,x1,y1,z1")?;
        let b = Aabb::new(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]))
            .map_err(|e| Failure::usage(format!("--box {t}: {e}")))?;
        return Ok(Shape::Box(b));
    }
    let empty = BoundsCache::new();
    if let Some(t) = &s.sphere {
        let v = numbers("--sphere", t, "x,y,z,r")?;
        let (c, r) = (Vec3::new(v[0], v[1], v[2]), v[3]);
        empty
            .query_sphere(c, r, QueryFilter::ALL, &mut Vec::new())
            .map_err(|e| Failure::usage(format!("--sphere {t}: {e}")))?;
        return Ok(Shape::Sphere(c, r));
    }
    if let Some(t) = &s.ray {
        let v = numbers("--ray", t, "ox,oy,oz,dx,dy,dz")?;
        let (o, d) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
        empty
            .query_ray(o, d, QueryFilter::ALL, &mut Vec::new())
            .map_err(|e| Failure::usage(format!("--ray {t}: {e}")))?;
        return Ok(Shape::Ray(o, d));
    }
    match &s.camera {
        Some(eye) => Ok(Shape::Camera(camera_frustum(s, eye)?)),
        None => Err(Failure::usage("no query shape")),
    }
}

pub(crate) fn run(args: &QueryArgs) -> Result<(), Failure> {
    if !args.time.is_finite() {
        return Err(Failure::usage(format!(
            "--time {}: not a finite number",
            args.time
        )));
    }
    let mask = match &args.mask {
        Some(m) => parse_mask(m)?,
        None => u32::MAX,
    };
    let shape = shape(&args.shape)?;
    let filter = QueryFilter {
        mask,
        visible_only: args.visible_only,
    };
    let mut loaded = load(&args.file)?;
    let mut pose = Pose::new(&mut loaded, args.animation.as_deref(), &args.file)?;
    pose.at(&mut loaded, Playback::at(args.time), &args.file)?;
    let bounds = pose.bounds();
    let names = Names::new(&loaded);
    let fail = |e: hecs_scene::QueryError| Failure::usage(e.to_string());
    let hits: Vec<Hit> = match shape {
        Shape::Box(b) => {
            let mut out = Vec::new();
            bounds.query_box(&b, filter, &mut out);
            out.iter()
                .map(|h| names.hit(h.object, h.node, None))
                .collect()
        }
        Shape::Sphere(c, r) => {
            let mut out = Vec::new();
            bounds.query_sphere(c, r, filter, &mut out).map_err(fail)?;
            out.iter()
                .map(|h| names.hit(h.object, h.node, None))
                .collect()
        }
        Shape::Ray(o, d) => {
            let mut out = Vec::new();
            bounds.query_ray(o, d, filter, &mut out).map_err(fail)?;
            out.iter()
                .map(|h| names.hit(h.object, h.node, Some(h.distance)))
                .collect()
        }
        Shape::Camera(f) => {
            let mut out = Vec::new();
            bounds
                .query_frustum(pose.transforms(), &f, mask, &mut out)
                .map_err(fail)?;
            out.iter()
                .map(|h| names.hit(h.object, h.node, None))
                .collect()
        }
    };
    crate::write_json(&Output { hits }, &args.file)
}

/// Entity → the name a hit reports.
struct Names<'a> {
    loaded: &'a Loaded,
    nodes: std::collections::HashMap<Entity, usize>,
    objects: std::collections::HashMap<Entity, usize>,
}

impl<'a> Names<'a> {
    fn new(loaded: &'a Loaded) -> Self {
        Self {
            loaded,
            nodes: loaded.node_indices(),
            objects: loaded.object_indices(),
        }
    }

    fn hit(&self, object: Entity, node: Entity, distance: Option<f32>) -> Hit {
        Hit {
            object: self
                .objects
                .get(&object)
                .map_or_else(|| format!("{object:?}"), |&j| self.loaded.object_label(j)),
            node: self
                .nodes
                .get(&node)
                .map_or_else(|| format!("{node:?}"), |&i| self.loaded.node_label(i)),
            distance,
        }
    }
}
