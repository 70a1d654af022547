//! Shared helpers for the cross-crate behaviour, model and golden tests of
//! `hecs-scene`.
//!
//! The centre piece is [`reference_world_transform`]: a plain, recursive
//! evaluation of docs/SEMANTICS.md §2 that walks from a node up to its root through
//! the [`Parent`] components and recomputes every derived transform from the
//! [`LocalTransform`] and [`Inherit`] components. It shares no code with the
//! library's propagation (it never calls `WorldTransform::compose`), so the
//! tests can hold the fast path against it.
//!
//! The comparison helpers compare vectors with a tolerance relative to the
//! size of the values, and quaternions up to sign (`q` and `−q` are the same
//! rotation). [`snapshot`] records everything an edit may change, so a test
//! can check that a refused edit changed nothing.

use glam::{Quat, Vec3};
use hecs::{Entity, World};
use hecs_scene::{
    Children, FixedYawAxis, Inherit, InitialTransform, LocalTransform, Parent, WorldTransform,
};

/// The tolerance of the OGRE acceptance cases and the default tolerance of
/// the comparisons.
pub const TOLERANCE: f32 = 1e-4;

/// Whether `entity` is alive and has the two components that make a node
/// (`LocalTransform` and `WorldTransform`).
#[must_use]
pub fn is_live_node(world: &World, entity: Entity) -> bool {
    world
        .entity(entity)
        .is_ok_and(|e| e.has::<LocalTransform>() && e.has::<WorldTransform>())
}

/// The entity named by `entity`'s `Parent` component, alive or not.
#[must_use]
pub fn raw_parent(world: &World, entity: Entity) -> Option<Entity> {
    world.get::<&Parent>(entity).ok().map(|p| p.get())
}

/// The entities listed by `entity`'s `Children` component, in order; empty
/// when it has none.
#[must_use]
pub fn raw_children(world: &World, entity: Entity) -> Vec<Entity> {
    world
        .get::<&Children>(entity)
        .map(|c| c.as_slice().to_vec())
        .unwrap_or_default()
}

/// The parent of `entity` as docs/SEMANTICS.md §2 sees it: the entity its `Parent`
/// names, if that is a live node (a dead or non-node parent makes an orphan,
/// which is treated as a root).
#[must_use]
pub fn reference_parent(world: &World, entity: Entity) -> Option<Entity> {
    raw_parent(world, entity).filter(|&p| is_live_node(world, p))
}

/// Rotates `v` by the unit quaternion `q` with the textbook formula
/// `v + 2w (u × v) + 2 u × (u × v)` (`u` the vector part of `q`).
#[must_use]
pub fn rotate_vector(q: Quat, v: Vec3) -> Vec3 {
    let u = Vec3::new(q.x, q.y, q.z);
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(t)
}

/// The Hamilton product `a * b` written out component by component (the
/// rotation `b` first, then `a`).
#[must_use]
pub fn hamilton(a: Quat, b: Quat) -> Quat {
    Quat::from_xyzw(
        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w,
        a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
    )
}

/// The derived (world) transform of `entity` per docs/SEMANTICS.md §2, evaluated
/// recursively from its local transform and its ancestors':
///
/// - root (no parent, or a parent that is dead or not a node): `D = local`;
/// - child: `Dq = inherit_orientation ? Pq * q : q`,
///   `Ds = inherit_scale ? Ps ∘ s : s`, `Dp = Pq * (Ps ∘ p) + Pp`.
///
/// `None` when `entity` is not a live node, or when its ancestors loop
/// (a hierarchy corrupted by hand has no reference value).
#[must_use]
pub fn reference_world_transform(world: &World, entity: Entity) -> Option<WorldTransform> {
    evaluate(world, entity, 0)
}

fn evaluate(world: &World, entity: Entity, depth: usize) -> Option<WorldTransform> {
    if depth > world.len() as usize || !is_live_node(world, entity) {
        return None;
    }
    let local = *world.get::<&LocalTransform>(entity).ok()?;
    let inherit = world
        .get::<&Inherit>(entity)
        .map(|i| *i)
        .unwrap_or(Inherit::ALL);
    let Some(parent) = reference_parent(world, entity) else {
        return Some(WorldTransform {
            translation: local.translation,
            rotation: local.rotation,
            scale: local.scale,
        });
    };
    let up = evaluate(world, parent, depth + 1)?;
    Some(WorldTransform {
        translation: rotate_vector(up.rotation, up.scale * local.translation) + up.translation,
        rotation: if inherit.orientation {
            hamilton(up.rotation, local.rotation)
        } else {
            local.rotation
        },
        scale: if inherit.scale {
            up.scale * local.scale
        } else {
            local.scale
        },
    })
}

/// Every live node of `world` with its reference world transform, in entity
/// order; nodes whose ancestors loop are left out.
#[must_use]
pub fn reference_world_transforms(world: &World) -> Vec<(Entity, WorldTransform)> {
    let mut out: Vec<(Entity, WorldTransform)> = world
        .iter()
        .map(|e| e.entity())
        .filter_map(|e| reference_world_transform(world, e).map(|w| (e, w)))
        .collect();
    out.sort_by_key(|(e, _)| e.to_bits());
    out
}

/// The reference world transforms of nodes given as plain slices (the input
/// of `propagate_slices`): node `i` has parent `parents[i]`, where an index
/// out of range (such as `NO_PARENT`) makes a root. Evaluated recursively
/// with the formulas of [`reference_world_transform`]; `None` for nodes
/// whose parent links loop.
///
/// # Panics
///
/// When `locals` or `inherit` is shorter than `parents`.
#[must_use]
pub fn reference_slices(
    parents: &[u32],
    locals: &[LocalTransform],
    inherit: &[Inherit],
) -> Vec<Option<WorldTransform>> {
    fn eval(
        i: usize,
        depth: usize,
        parents: &[u32],
        locals: &[LocalTransform],
        inherit: &[Inherit],
    ) -> Option<WorldTransform> {
        if depth > parents.len() {
            return None;
        }
        let local = locals[i];
        let p = parents[i] as usize;
        if p >= parents.len() {
            return Some(WorldTransform {
                translation: local.translation,
                rotation: local.rotation,
                scale: local.scale,
            });
        }
        let up = eval(p, depth + 1, parents, locals, inherit)?;
        Some(WorldTransform {
            translation: rotate_vector(up.rotation, up.scale * local.translation) + up.translation,
            rotation: if inherit[i].orientation {
                hamilton(up.rotation, local.rotation)
            } else {
                local.rotation
            },
            scale: if inherit[i].scale {
                up.scale * local.scale
            } else {
                local.scale
            },
        })
    }
    (0..parents.len())
        .map(|i| eval(i, 0, parents, locals, inherit))
        .collect()
}

/// A small deterministic pseudo-random generator (xorshift64*) for building
/// varied fixtures without a dependency.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed (any value; zero is remapped).
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// A value in `lo..hi`.
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        let unit = (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * unit
    }

    /// An index in `0..n` (`n > 0`).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    /// `true` with probability `p`.
    pub fn chance(&mut self, p: f32) -> bool {
        self.range(0.0, 1.0) < p
    }

    /// A local transform with translation in ±5, any rotation and a
    /// non-uniform scale in `0.5..1.5` per axis.
    pub fn local(&mut self) -> LocalTransform {
        let axis = Vec3::new(
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
            self.range(-1.0, 1.0),
        )
        .try_normalize()
        .unwrap_or(Vec3::X);
        LocalTransform::new(
            Vec3::new(
                self.range(-5.0, 5.0),
                self.range(-5.0, 5.0),
                self.range(-5.0, 5.0),
            ),
            Quat::from_axis_angle(axis, self.range(-3.1, 3.1)),
            Vec3::new(
                self.range(0.5, 1.5),
                self.range(0.5, 1.5),
                self.range(0.5, 1.5),
            ),
        )
    }

    /// Inherit flags, each off with probability `off`.
    pub fn inherit(&mut self, off: f32) -> Inherit {
        Inherit {
            orientation: !self.chance(off),
            scale: !self.chance(off),
        }
    }
}

/// Whether `ancestor` is `node` itself or is reached from `node` by
/// following `Parent` components (dead entities end the walk; a loop ends
/// it after as many steps as the world has entities).
#[must_use]
pub fn is_ancestor_or_self(world: &World, ancestor: Entity, node: Entity) -> bool {
    let mut current = Some(node);
    for _ in 0..=world.len() as usize + 1 {
        match current {
            Some(e) if e == ancestor => return true,
            Some(e) if world.contains(e) => current = raw_parent(world, e),
            _ => return false,
        }
    }
    false
}

/// The live nodes whose chain of live parents reaches `root`, `root`
/// included, in entity order. This is what a propagation pass must
/// recompute after an edit of `root` alone.
#[must_use]
pub fn subtree(world: &World, root: Entity) -> Vec<Entity> {
    let mut out: Vec<Entity> = world
        .iter()
        .map(|e| e.entity())
        .filter(|&e| is_live_node(world, e))
        .filter(|&e| {
            let mut current = Some(e);
            for _ in 0..=world.len() as usize + 1 {
                match current {
                    Some(c) if c == root => return true,
                    Some(c) => current = reference_parent(world, c),
                    None => return false,
                }
            }
            false
        })
        .collect();
    out.sort_by_key(|e| e.to_bits());
    out
}

/// Whether `a` and `b` agree within `tol`, relative to the size of the
/// values: `max |aᵢ − bᵢ| ≤ tol · max(1, |a|, |b|)`.
#[must_use]
pub fn vec3_near(a: Vec3, b: Vec3, tol: f32) -> bool {
    let scale = 1.0f32.max(a.length()).max(b.length());
    (a - b).abs().max_element() <= tol * scale
}

/// Whether `a` and `b` agree within the absolute tolerance `tol`:
/// `max |aᵢ − bᵢ| ≤ tol`.
#[must_use]
pub fn vec3_within(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

/// Asserts [`vec3_within`]`(actual, expected, tol)` (absolute tolerance);
/// `what` names the value in the panic message.
///
/// # Panics
///
/// When a component differs by more than `tol`.
#[track_caller]
pub fn assert_vec3_within(actual: Vec3, expected: Vec3, tol: f32, what: &str) {
    assert!(
        vec3_within(actual, expected, tol),
        "{what}: got {actual:?}, expected {expected:?} (absolute tolerance {tol})"
    );
}

/// Whether `a` and `b` agree component-wise within `tol` up to sign (`q`
/// and `−q` are the same rotation).
#[must_use]
pub fn quat_near(a: Quat, b: Quat, tol: f32) -> bool {
    let (a, b) = (glam::Vec4::from(a), glam::Vec4::from(b));
    (a - b).abs().max_element() <= tol || (a + b).abs().max_element() <= tol
}

/// Whether two world transforms agree: translation and scale by
/// [`vec3_near`], rotation by [`quat_near`].
#[must_use]
pub fn transform_near(a: &WorldTransform, b: &WorldTransform, tol: f32) -> bool {
    vec3_near(a.translation, b.translation, tol)
        && quat_near(a.rotation, b.rotation, tol)
        && vec3_near(a.scale, b.scale, tol)
}

/// Asserts [`vec3_near`]`(actual, expected, tol)`; `what` names the value in
/// the panic message.
///
/// # Panics
///
/// When the vectors differ by more than the tolerance.
#[track_caller]
pub fn assert_vec3_near(actual: Vec3, expected: Vec3, tol: f32, what: &str) {
    assert!(
        vec3_near(actual, expected, tol),
        "{what}: got {actual:?}, expected {expected:?} (tolerance {tol})"
    );
}

/// Asserts [`quat_near`]`(actual, expected, tol)`; `what` names the value in
/// the panic message.
///
/// # Panics
///
/// When the quaternions differ (up to sign) by more than the tolerance.
#[track_caller]
pub fn assert_quat_near(actual: Quat, expected: Quat, tol: f32, what: &str) {
    assert!(
        quat_near(actual, expected, tol),
        "{what}: got {actual:?}, expected {expected:?} up to sign (tolerance {tol})"
    );
}

/// Asserts [`transform_near`]`(actual, expected, tol)`; `what` names the
/// value in the panic message.
///
/// # Panics
///
/// When any part differs by more than the tolerance.
#[track_caller]
pub fn assert_transform_near(
    actual: &WorldTransform,
    expected: &WorldTransform,
    tol: f32,
    what: &str,
) {
    assert!(
        transform_near(actual, expected, tol),
        "{what}: got {actual:?}, expected {expected:?} (tolerance {tol})"
    );
}

/// The `WorldTransform` component of `entity` (what the last propagation
/// wrote).
///
/// # Panics
///
/// When `entity` has no `WorldTransform`.
#[must_use]
#[track_caller]
pub fn stored_world(world: &World, entity: Entity) -> WorldTransform {
    *world
        .get::<&WorldTransform>(entity)
        .expect("entity has a WorldTransform")
}

/// The `LocalTransform` component of `entity`.
///
/// # Panics
///
/// When `entity` has no `LocalTransform`.
#[must_use]
#[track_caller]
pub fn stored_local(world: &World, entity: Entity) -> LocalTransform {
    *world
        .get::<&LocalTransform>(entity)
        .expect("entity has a LocalTransform")
}

/// Asserts that every live node's stored `WorldTransform` equals its
/// [`reference_world_transform`] within `tol`.
///
/// # Panics
///
/// When a node differs, naming it.
#[track_caller]
pub fn assert_propagated_matches_reference(world: &World, tol: f32) {
    for (entity, expected) in reference_world_transforms(world) {
        let actual = stored_world(world, entity);
        assert_transform_near(&actual, &expected, tol, &format!("node {entity:?}"));
    }
}

/// Everything a hierarchy edit or a node operation may change about one
/// entity, as raw components (`None`: the entity lacks that component).
#[derive(Clone, Debug, PartialEq)]
pub struct EntityState {
    /// The entity.
    pub entity: Entity,
    /// What its `Parent` names.
    pub parent: Option<Entity>,
    /// What its `Children` lists (`None`: no `Children` component).
    pub children: Option<Vec<Entity>>,
    /// Its `LocalTransform`.
    pub local: Option<LocalTransform>,
    /// Its `WorldTransform`.
    pub world: Option<WorldTransform>,
    /// Its `Inherit`.
    pub inherit: Option<Inherit>,
    /// Its `InitialTransform`.
    pub initial: Option<InitialTransform>,
    /// Its `FixedYawAxis`.
    pub fixed_yaw_axis: Option<FixedYawAxis>,
}

/// The [`EntityState`] of every entity of `world`, in entity order. Two
/// snapshots are equal exactly when no entity appeared or disappeared and no
/// hierarchy or transform component changed (compared bit for bit).
#[must_use]
pub fn snapshot(world: &World) -> Vec<EntityState> {
    let mut out: Vec<EntityState> = world
        .iter()
        .map(|e| EntityState {
            entity: e.entity(),
            parent: e.get::<&Parent>().map(|p| p.get()),
            children: e.get::<&Children>().map(|c| c.as_slice().to_vec()),
            local: e.get::<&LocalTransform>().map(|c| *c),
            world: e.get::<&WorldTransform>().map(|c| *c),
            inherit: e.get::<&Inherit>().map(|c| *c),
            initial: e.get::<&InitialTransform>().map(|c| *c),
            fixed_yaw_axis: e.get::<&FixedYawAxis>().map(|c| *c),
        })
        .collect();
    out.sort_by_key(|s| s.entity.to_bits());
    out
}

/// `degrees` in radians.
#[must_use]
pub fn deg(degrees: f32) -> f32 {
    degrees.to_radians()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hamilton_matches_glam_product() {
        let a = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let b = Quat::from_axis_angle(Vec3::new(-2.0, 0.5, 1.0).normalize(), -1.9);
        assert!(quat_near(hamilton(a, b), a * b, 1e-6));
    }

    #[test]
    fn rotate_vector_matches_glam() {
        let q = Quat::from_axis_angle(Vec3::new(0.3, -1.0, 0.2).normalize(), 2.1);
        let v = Vec3::new(1.5, -2.0, 0.25);
        assert!(vec3_near(rotate_vector(q, v), q * v, 1e-6));
    }

    #[test]
    fn quat_near_accepts_negated_quaternion_only() {
        let q = Quat::from_rotation_y(0.4);
        assert!(quat_near(q, -q, 1e-6));
        assert!(!quat_near(q, Quat::from_rotation_y(0.5), 1e-4));
    }

    #[test]
    fn vec3_near_is_relative_for_large_values() {
        assert!(vec3_near(Vec3::splat(1e6), Vec3::splat(1e6 + 50.0), 1e-4));
        assert!(!vec3_near(Vec3::ZERO, Vec3::new(0.0, 2e-4, 0.0), 1e-4));
    }
}

/// A local transform as the random tests draw it: a translation, a
/// rotation by `angle` radians about `axis` (normalised; a zero axis is
/// +Y) and a scale.
#[derive(Clone, Debug)]
pub struct TrsSpec {
    /// Translation.
    pub t: [f32; 3],
    /// Rotation axis, any length.
    pub axis: [f32; 3],
    /// Rotation angle, radians.
    pub angle: f32,
    /// Scale.
    pub s: [f32; 3],
}

impl TrsSpec {
    /// The local transform.
    #[must_use]
    pub fn local(&self) -> LocalTransform {
        let axis = Vec3::from(self.axis).try_normalize().unwrap_or(Vec3::Y);
        LocalTransform::new(
            Vec3::from(self.t),
            Quat::from_axis_angle(axis, self.angle),
            Vec3::from(self.s),
        )
    }
}

/// Every entity's world transform as bits (`f32::to_bits` of translation,
/// rotation, scale), in entity order: for tests that demand the same bits.
#[must_use]
pub fn world_transform_bits(world: &World) -> Vec<(Entity, [u32; 10])> {
    let mut v: Vec<(Entity, [u32; 10])> = world
        .query::<(Entity, &WorldTransform)>()
        .iter()
        .map(|(e, w)| {
            let t = w.translation.to_array();
            let r = w.rotation.to_array();
            let s = w.scale.to_array();
            let bits = [t[0], t[1], t[2], r[0], r[1], r[2], r[3], s[0], s[1], s[2]];
            (e, bits.map(f32::to_bits))
        })
        .collect();
    v.sort_by_key(|(e, _)| e.to_bits());
    v
}
