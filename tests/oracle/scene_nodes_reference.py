#!/usr/bin/env python3
"""An independent, double-precision reference for the scene-node outputs of
the CLI (docs/SEMANTICS.md §7, with §2 for world transforms and §3 for
set_direction / look_at). Plain Python 3, no dependencies. It shares no code
with the Rust crates (nor with semantics.py): it is written from the
contract.

    python3 tests/oracle/scene_nodes_reference.py sample FILE [--times=T1,T2,...]
    python3 tests/oracle/scene_nodes_reference.py query FILE [--mask M] [--visible-only]
        (--box=X0,Y0,Z0,X1,Y1,Z1 | --sphere=X,Y,Z,R | --ray=OX,OY,OZ,DX,DY,DZ
         | --camera=EX,EY,EZ --target=X,Y,Z [--up=0,1,0] [--fov-y=DEG]
           [--aspect=A] [--near=N] [--far=F])
    python3 tests/oracle/scene_nodes_reference.py --write    # expected/scene_nodes/*.json
    python3 tests/oracle/scene_nodes_reference.py --check    # expected/ is up to date

The first two print JSON in the formats of `hecs-scene sample` / `hecs-scene
query`. `--write` runs every case of scene_nodes_cases.json, checks that no
decision of the case lies within MARGIN of its boundary (see below) and
writes expected/scene_nodes/<case>.json; `--check` does the same without
writing and fails if a file would change.

Scope: static scene files (no animation is played; `--time` and
`--animation` are refused). Every number of the file and of the query is
rounded to float32 first (that is what the loader and the CLI parse), then
everything is computed in double precision.

What it implements:

- §2: derived transforms (inherit flags, no shear), world matrix T·R·S.
- §7 auto-tracking after propagation: trackers parents first (in the
  depth-first order below), each does look_at(target's derived position +
  offset, World, local_direction) = set_direction of §3 (the shortest arc
  keeping the roll, the half turn about the node's own Y when facing exactly
  away, the fixed-yaw-axis basis, the parallel-axis fallback), starting
  from the file orientation; the subtree follows (derived values are
  recomputed from the local ones before each tracker).
- §7 bounds: an object's world box encloses its 8 local corners under
  T·R·S; a node's box is the union of its objects' and children's (hidden
  objects included), null when there is none.
- §7 queries: box (touching counts), sphere (closest point at distance ≤ r),
  ray (closed boxes, distance along the normalised direction, 0 inside,
  stable sort by distance), frustum from the view-projection matrix (depth
  0..1; a box is out when for some plane its centre's signed distance is
  < −(|a|·hx + |b|·hy + |c|·hz); a node whose box is out prunes its
  subtree; visible objects only). Masks keep `query_mask & mask != 0`,
  `--visible-only` keeps visible objects, an object without a box is never a
  hit. Result order: depth first from the roots in file order; at a node its
  objects in list order, then each child's subtree, children in file order.
- Camera: right-handed look-at view (eye, target, up) times glam's
  `camera::rh::proj::directx::perspective(fov_y, aspect, near, far)`.

Margins (MARGIN = 1e-3, in world units / along the normalised ray): for
every object of every query case the reference measures how far its
decision is from flipping (box: the smallest per-axis overlap; sphere:
closest distance − r; ray: the slab interval and the exit point; frustum:
the smallest plane margin with unit normals), how far each pair of
successive distinct ray distances is apart, and for every tracker how far
it is from the half-turn and parallel-axis branches. A case fails to
generate if one of those is below MARGIN, unless the object is listed in
the case's `exact` list: such an object must sit on a chain of nodes with
identity rotations whose world box and query numbers are exact in float32
(so float32 code takes the same branch: touching boxes, a ray origin on a
face, equal ray distances).

It also checks itself: tracking is redone with the roots and children in
reverse order (another parents-first order) and must give the same result;
every frustum decision is redone with planes built geometrically from the
eye, the basis and the field of view, and must agree.
"""

import argparse
import json
import math
import os
import re
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
CASES_FILE = os.path.join(HERE, "scene_nodes_cases.json")
EXPECTED_DIR = os.path.join(HERE, "expected", "scene_nodes")
MARGIN = 1e-3
ALL_BITS = 0xFFFFFFFF


# ---------------------------------------------------------------- numbers

def f32(x):
    return struct.unpack("f", struct.pack("f", float(x)))[0]


def is_f32(x):
    return f32(x) == x


def add(a, b):
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def mul(a, b):
    return [a[0] * b[0], a[1] * b[1], a[2] * b[2]]


def scl(a, k):
    return [a[0] * k, a[1] * k, a[2] * k]


def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def length(a):
    return math.sqrt(dot3(a, a))


def normalise(a):
    n = length(a)
    return [a[0] / n, a[1] / n, a[2] / n]


# quaternions are [x, y, z, w]; a * b rotates by b first (Hamilton, as glam)

IDENTITY = [0.0, 0.0, 0.0, 1.0]


def q_normalise(q):
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def q_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz]


def q_conj(q):
    return [-q[0], -q[1], -q[2], q[3]]


def q_rotate(q, v):
    # v' = v + 2w (u × v) + 2 u × (u × v), u the vector part
    u = q[:3]
    w = q[3]
    uv = cross(u, v)
    uuv = cross(u, uv)
    return [v[i] + 2.0 * (w * uv[i] + uuv[i]) for i in range(3)]


def q_matrix(q):
    """3x3 rotation matrix m[row][col] of a unit quaternion."""
    x, y, z, w = q
    return [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]


def q_from_axes(xa, ya, za):
    """The rotation whose columns are the orthonormal axes xa, ya, za."""
    m = [[xa[0], ya[0], za[0]], [xa[1], ya[1], za[1]], [xa[2], ya[2], za[2]]]
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s, 0.25 * s]
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        q = [0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s, (m[2][1] - m[1][2]) / s]
    elif m[1][1] > m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        q = [(m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s, (m[0][2] - m[2][0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
        q = [(m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s, (m[1][0] - m[0][1]) / s]
    q = q_normalise(q)
    # a check of the conversion: the quaternion maps the unit axes onto xa, ya, za
    for e, a in (([1, 0, 0], xa), ([0, 1, 0], ya), ([0, 0, 1], za)):
        r = q_rotate(q, e)
        assert max(abs(r[i] - a[i]) for i in range(3)) < 1e-12, (xa, ya, za)
    return q


def rotation_arc(frm, to):
    """§3 rotation_arc (OGRE's Vector3::getRotationTo, Sam Hocevar's form)."""
    if length(frm) == 0.0 or length(to) == 0.0:
        return list(IDENTITY)
    a = length(frm) * length(to)
    b = a + dot3(frm, to)
    if b < 1e-6 * a:
        x, y, z = frm
        v = [-y, x, 0.0] if abs(x) > abs(z) else [0.0, -z, y]
        return q_normalise(v + [0.0])
    return q_normalise(cross(frm, to) + [b])


RY_PI = [0.0, 1.0, 0.0, 0.0]  # half turn about +Y


def mat_trs(p, q, s):
    """column-major 4x4 of T(p)·R(q)·S(s)."""
    r = q_matrix(q)
    m = []
    for c in range(3):
        m += [r[0][c] * s[c], r[1][c] * s[c], r[2][c] * s[c], 0.0]
    return m + [p[0], p[1], p[2], 1.0]


def mat_point(m, v):
    return [m[0] * v[0] + m[4] * v[1] + m[8] * v[2] + m[12],
            m[1] * v[0] + m[5] * v[1] + m[9] * v[2] + m[13],
            m[2] * v[0] + m[6] * v[1] + m[10] * v[2] + m[14]]


# ---------------------------------------------------------------- scene


class Obj:
    def __init__(self, desc, node):
        self.name = desc["name"]
        self.node = node
        b = desc.get("bounds")
        self.bounds = None if b is None else ([f32(c) for c in b["min"]], [f32(c) for c in b["max"]])
        self.visible = bool(desc.get("visible", True))
        self.mask = int(desc.get("query_mask", ALL_BITS))
        self.world = None  # (min, max) or None


class Node:
    def __init__(self, index, desc):
        self.index = index
        self.name = desc["name"]
        self.parent_name = desc.get("parent")
        self.p = [f32(c) for c in desc.get("translation", [0, 0, 0])]
        self.q = q_normalise([f32(c) for c in desc.get("rotation", [0, 0, 0, 1])])
        self.s = [f32(c) for c in desc.get("scale", [1, 1, 1])]
        self.inherit_orientation = bool(desc.get("inherit_orientation", True))
        self.inherit_scale = bool(desc.get("inherit_scale", True))
        if desc.get("initial") is not None:
            raise SystemExit("%s: `initial` is not supported by the reference" % self.name)
        fya = desc.get("fixed_yaw_axis")
        self.fixed_yaw_axis = None if fya is None else normalise([f32(c) for c in fya])
        self.objects = [Obj(o, self) for o in desc.get("objects", [])]
        at = desc.get("auto_track")
        self.track = None
        if at is not None:
            self.track = {"target": at["target"],
                          "local_direction": normalise([f32(c) for c in at.get("local_direction", [0, 0, -1])]),
                          "offset": [f32(c) for c in at.get("offset", [0, 0, 0])]}
        self.parent = None
        self.children = []
        # derived
        self.dp = self.dq = self.ds = None
        self.box = None


class Scene:
    def __init__(self, path):
        with open(path) as fh:
            doc = json.load(fh)
        if doc.get("animations"):
            raise SystemExit("%s: the reference handles static files only (no animations)" % path)
        self.nodes = [Node(i, d) for i, d in enumerate(doc.get("nodes", []))]
        by_name = {n.name: n for n in self.nodes}
        assert len(by_name) == len(self.nodes), "duplicate node names"
        names = [o.name for n in self.nodes for o in n.objects]
        assert len(set(names)) == len(names), "duplicate object names"
        for n in self.nodes:
            if n.parent_name is not None:
                n.parent = by_name[n.parent_name]
                n.parent.children.append(n)  # children in file order
            if n.track is not None:
                assert n.track["target"] != n.name
                n.track["target_node"] = by_name[n.track["target"]]
        self.roots = [n for n in self.nodes if n.parent is None]  # roots in file order
        self.by_name = by_name
        self.file_q = [list(n.q) for n in self.nodes]
        self.notes = []  # (what, margin) for the tracking decisions

    # §7 result order: depth first, roots in order, children in order
    def preorder(self, reverse=False):
        out = []

        def visit(n):
            out.append(n)
            for c in (reversed(n.children) if reverse else n.children):
                visit(c)

        for r in (reversed(self.roots) if reverse else self.roots):
            visit(r)
        return out

    # §2
    def propagate(self):
        for n in self.preorder():
            if n.parent is None:
                n.dp, n.dq, n.ds = list(n.p), list(n.q), list(n.s)
            else:
                P = n.parent
                n.dq = q_normalise(q_mul(P.dq, n.q)) if n.inherit_orientation else list(n.q)
                n.ds = mul(P.ds, n.s) if n.inherit_scale else list(n.s)
                n.dp = add(q_rotate(P.dq, mul(P.ds, n.p)), P.dp)

    # §3 set_direction(v, World, local_dir), the node's own fixed yaw axis
    def set_direction_world(self, n, v, local_dir):
        if length(v) == 0.0:
            return
        t = normalise(v)
        if n.parent is not None and n.inherit_orientation:
            t = q_rotate(q_conj(n.parent.dq), t)
        y = n.fixed_yaw_axis
        if y is not None:
            yt = cross(y, t)
            self.notes.append(("%s: |fixed_yaw_axis × t|" % n.name, length(yt)))
            if length(yt) > 0.0:
                X = normalise(yt)
                Y = cross(t, X)
                R = q_from_axes(X, Y, t)
                n.q = q_normalise(q_mul(R, rotation_arc(local_dir, [0.0, 0.0, 1.0])))
                return
            # parallel: fall through to the shortest arc (project choice)
        c = q_rotate(n.q, local_dir)
        ct = add(c, t)
        # the half-turn branch is taken when |c + t|² < 5e-5: the margin is
        # measured as a distance, |c + t| − √(5e-5)
        self.notes.append(("%s: |c + t| − √5e−5" % n.name, length(ct) - math.sqrt(5e-5)))
        if dot3(ct, ct) < 5e-5:
            n.q = q_normalise(q_mul(n.q, RY_PI))
        else:
            n.q = q_normalise(q_mul(rotation_arc(c, t), n.q))

    # §7 auto-tracking, from the file orientations
    def track(self, reverse=False):
        for n, q in zip(self.nodes, self.file_q):
            n.q = list(q)
        self.notes = []
        self.propagate()
        for n in self.preorder(reverse):
            if n.track is None:
                continue
            tgt = n.track["target_node"]
            goal = add(tgt.dp, n.track["offset"])
            self.set_direction_world(n, sub(goal, n.dp), n.track["local_direction"])
            self.propagate()  # the tracker's subtree follows (the rest is unchanged)

    # §7 bounds
    def bounds(self):
        for n in self.nodes:
            m = mat_trs(n.dp, n.dq, n.ds)
            for o in n.objects:
                if o.bounds is None:
                    o.world = None
                    continue
                mn, mx = o.bounds
                cs = [mat_point(m, [x, y, z]) for x in (mn[0], mx[0]) for y in (mn[1], mx[1])
                      for z in (mn[2], mx[2])]
                o.world = ([min(c[i] for c in cs) for i in range(3)],
                           [max(c[i] for c in cs) for i in range(3)])

        def node_box(n):
            boxes = [o.world for o in n.objects if o.world is not None]
            boxes += [b for b in (node_box(c) for c in n.children) if b is not None]
            n.box = None if not boxes else ([min(b[0][i] for b in boxes) for i in range(3)],
                                            [max(b[1][i] for b in boxes) for i in range(3)])
            return n.box

        for r in self.roots:
            node_box(r)

    def evaluate(self):
        """The frame: propagate, auto-track, bounds; checked against a
        second parents-first tracking order."""
        self.track(reverse=True)
        other = [(list(n.q), list(n.dp), list(n.dq)) for n in self.nodes]
        self.track()
        for n, (q, dp, dq) in zip(self.nodes, other):
            d = max(max(abs(a - b) for a, b in zip(q, n.q)), max(abs(a - b) for a, b in zip(dp, n.dp)),
                    max(abs(a - b) for a, b in zip(dq, n.dq)))
            if d > 1e-12:
                raise SystemExit("tracking depends on the order of unrelated trackers (node %s, %g)"
                                 % (n.name, d))
        self.bounds()

    def objects_in_order(self):
        return [o for n in self.preorder() for o in n.objects]


def box_json(b):
    return None if b is None else {"min": list(b[0]), "max": list(b[1])}


# ---------------------------------------------------------------- sample


def sample_doc(scene, times):
    samples = []
    for t in times:
        scene.evaluate()  # every time from the file's loaded state
        nodes = []
        for n in scene.nodes:
            nodes.append({
                "index": n.index,
                "name": n.name,
                "local": {"translation": list(n.p), "rotation": list(n.q), "scale": list(n.s)},
                "world": {"translation": list(n.dp), "rotation": list(n.dq), "scale": list(n.ds),
                          "matrix": mat_trs(n.dp, n.dq, n.ds)},
                "world_bounds": box_json(n.box),
                "objects": [{"name": o.name, "visible": o.visible, "world_bounds": box_json(o.world)}
                            for o in n.objects],
            })
        samples.append({"time": f32(t), "nodes": nodes})
    return {"samples": samples}


# ---------------------------------------------------------------- queries
# Each test returns (hit, margin[, distance]); margin ≥ 0 is how far the
# decision is from flipping.


def test_box(w, q):
    overlap = min(min(w[1][i] - q[0][i], q[1][i] - w[0][i]) for i in range(3))
    return overlap >= 0.0, abs(overlap)


def test_sphere(w, c, r):
    closest = [min(max(c[i], w[0][i]), w[1][i]) for i in range(3)]
    d = length(sub(closest, c))
    return d <= r, abs(d - r)


def test_ray(w, o, d):
    """Slab test on a closed box, d a unit direction. Distance: 0 when the
    origin is inside, otherwise where the ray enters. The margin of a hit is
    the smallest margin of its conditions; that of a miss the largest margin
    of the conditions it fails (all of them must flip to make it a hit)."""
    t_in, t_out = -math.inf, math.inf
    conditions = []  # (holds, margin)
    for i in range(3):
        lo, hi = w[0][i], w[1][i]
        if d[i] == 0.0:
            # parallel to the slab: the origin must lie within it
            conditions.append((lo <= o[i] <= hi, min(abs(o[i] - lo), abs(o[i] - hi))))
            continue
        a, b = (lo - o[i]) / d[i], (hi - o[i]) / d[i]
        if a > b:
            a, b = b, a
        t_in, t_out = max(t_in, a), min(t_out, b)
    if t_out != math.inf:
        conditions.append((t_out >= 0.0, abs(t_out)))
        if t_in != -math.inf:
            conditions.append((t_in <= t_out, abs(t_out - t_in)))
    hit = all(h for h, _ in conditions)
    if hit:
        margin = min((m for _, m in conditions), default=math.inf)
    else:
        margin = max(m for h, m in conditions if not h)
    return hit, margin, (max(0.0, t_in) if hit else None)


def perspective_directx_rh(fov_y, aspect, near, far):
    """glam camera::rh::proj::directx::perspective, as rows m[r][c]."""
    f = 1.0 / math.tan(0.5 * fov_y)
    r = far / (near - far)
    return [[f / aspect, 0.0, 0.0, 0.0],
            [0.0, f, 0.0, 0.0],
            [0.0, 0.0, r, r * near],
            [0.0, 0.0, -1.0, 0.0]]


def look_at_rh(eye, target, up):
    f = normalise(sub(target, eye))
    s = normalise(cross(f, up))
    u = cross(s, f)
    return [[s[0], s[1], s[2], -dot3(s, eye)],
            [u[0], u[1], u[2], -dot3(u, eye)],
            [-f[0], -f[1], -f[2], dot3(f, eye)],
            [0.0, 0.0, 0.0, 1.0]], (s, u, f)


def mat4_mul(a, b):
    return [[sum(a[r][k] * b[k][c] for k in range(4)) for c in range(4)] for r in range(4)]


def frustum_planes(vp):
    """Planes (a, b, c, d), inside a·x + b·y + c·z + d ≥ 0, of a
    view-projection matrix with depth 0..1: left, right, bottom, top, near, far."""
    r0, r1, r2, r3 = vp
    planes = [[r3[i] + r0[i] for i in range(4)], [r3[i] - r0[i] for i in range(4)],
              [r3[i] + r1[i] for i in range(4)], [r3[i] - r1[i] for i in range(4)],
              list(r2), [r3[i] - r2[i] for i in range(4)]]
    out = []
    for p in planes:
        n = length(p[:3])
        out.append([c / n for c in p])  # unit normals: margins in world units
    return out


def geometric_planes(eye, basis, fov_y, aspect, near, far):
    """The same six planes from the camera's position, axes and angles (a
    cross-check of frustum_planes)."""
    s, u, f = basis
    ty = math.tan(0.5 * fov_y)
    tx = ty * aspect

    def through_eye(n):
        n = normalise(n)
        return n + [-dot3(n, eye)]

    planes = [through_eye(add(s, scl(f, tx))), through_eye(sub(scl(f, tx), s)),
              through_eye(add(u, scl(f, ty))), through_eye(sub(scl(f, ty), u))]
    planes.append(f + [-dot3(f, eye) - near])
    nf = scl(f, -1.0)
    planes.append(nf + [dot3(f, eye) + far])
    return planes


def box_plane_margin(w, planes):
    """min over planes of (centre distance + projected half size): < 0 means
    out (§7's conservative test)."""
    c = [(w[0][i] + w[1][i]) / 2 for i in range(3)]
    h = [(w[1][i] - w[0][i]) / 2 for i in range(3)]
    return min(p[0] * c[0] + p[1] * c[1] + p[2] * c[2] + p[3]
               + abs(p[0]) * h[0] + abs(p[1]) * h[1] + abs(p[2]) * h[2] for p in planes)


def run_query(scene, a):
    """Returns (document, decisions): decisions are (object, what, margin)."""
    scene.evaluate()
    decisions = []
    mask = ALL_BITS if a.mask is None else int(a.mask)

    def keep(o):
        if o.world is None or (o.mask & mask) == 0:
            return False
        return o.visible or not a.visible_only

    hits = []
    if a.box is not None:
        v = floats(a.box, 6)
        q = (v[:3], v[3:])
        for o in scene.objects_in_order():
            if keep(o):
                hit, m = test_box(o.world, q)
                decisions.append((o, "box overlap", m))
                if hit:
                    hits.append({"object": o.name, "node": o.node.name})
    elif a.sphere is not None:
        v = floats(a.sphere, 4)
        for o in scene.objects_in_order():
            if keep(o):
                hit, m = test_sphere(o.world, v[:3], v[3])
                decisions.append((o, "sphere distance − r", m))
                if hit:
                    hits.append({"object": o.name, "node": o.node.name})
    elif a.ray is not None:
        v = floats(a.ray, 6)
        origin, direction = v[:3], normalise(v[3:])
        found = []
        for o in scene.objects_in_order():
            if keep(o):
                hit, m, dist = test_ray(o.world, origin, direction)
                decisions.append((o, "ray slab", m))
                if hit:
                    found.append((dist, o))
        found.sort(key=lambda x: x[0])  # stable: ties keep the result order
        for (d0, o0), (d1, o1) in zip(found, found[1:]):
            gap = d1 - d0
            if gap == 0.0:
                decisions.append((o0, "ray tie with " + o1.name, 0.0))
                decisions.append((o1, "ray tie with " + o0.name, 0.0))
            else:
                decisions.append((o1, "ray distance gap to " + o0.name, gap))
        hits = [{"object": o.name, "node": o.node.name, "distance": d} for d, o in found]
    elif a.camera is not None:
        eye = floats(a.camera, 3)
        if a.target is None:
            raise SystemExit("--camera needs --target")
        target = floats(a.target, 3)
        up = floats(a.up or "0,1,0", 3)
        fov = math.radians(f32(a.fov_y))
        aspect, near, far = f32(a.aspect), f32(a.near), f32(a.far)
        view, basis = look_at_rh(eye, target, up)
        vp = mat4_mul(perspective_directx_rh(fov, aspect, near, far), view)
        planes = frustum_planes(vp)
        geo = geometric_planes(eye, basis, fov, aspect, near, far)
        for p, g in zip(planes, geo):
            assert max(abs(p[i] - g[i]) for i in range(4)) < 1e-9 * max(1.0, abs(far)), (p, g)

        def visit(n):
            if n.box is None:
                return
            m = box_plane_margin(n.box, planes)
            if m < 0.0:
                return  # the node's box is out: its subtree is pruned
            for o in n.objects:
                if o.world is None or not o.visible or (o.mask & mask) == 0:
                    continue
                mo = box_plane_margin(o.world, planes)
                assert (mo < 0) == (box_plane_margin(o.world, geo) < 0)
                decisions.append((o, "frustum plane margin", abs(mo)))
                if mo >= 0.0:
                    hits.append({"object": o.name, "node": n.name})
            for c in n.children:
                visit(c)

        for r in scene.roots:
            visit(r)
    else:
        raise SystemExit("query: give one of --box, --sphere, --ray, --camera")
    return {"hits": hits}, decisions


def floats(text, count):
    v = [f32(float(x)) for x in text.split(",")]
    if len(v) != count:
        raise SystemExit("expected %d numbers, got %r" % (count, text))
    return v


# ---------------------------------------------------------------- command line


def parser():
    p = argparse.ArgumentParser(prog="scene_nodes_reference.py")
    sp = p.add_subparsers(dest="command")
    s = sp.add_parser("sample")
    s.add_argument("file")
    s.add_argument("--times", default="0")
    s.add_argument("--animation")
    q = sp.add_parser("query")
    q.add_argument("file")
    q.add_argument("--time")
    q.add_argument("--animation")
    q.add_argument("--mask")
    q.add_argument("--visible-only", action="store_true")
    q.add_argument("--box")
    q.add_argument("--sphere")
    q.add_argument("--ray")
    q.add_argument("--camera")
    q.add_argument("--target")
    q.add_argument("--up")
    q.add_argument("--fov-y", type=float, default=60.0)
    q.add_argument("--aspect", type=float, default=1.0)
    q.add_argument("--near", type=float, default=0.1)
    q.add_argument("--far", type=float, default=1000.0)
    return p


def run_command(argv, base=HERE):
    """(document, decisions, scene) for CLI-style arguments."""
    a = parser().parse_args(argv)
    if a.command is None:
        raise SystemExit("give sample or query")
    if a.animation is not None:
        raise SystemExit("the reference handles the rest pose only (no --animation)")
    path = a.file if os.path.isabs(a.file) else os.path.join(base, a.file)
    scene = Scene(path)
    if a.command == "sample":
        times = [float(t) for t in a.times.split(",")]
        return sample_doc(scene, times), [], scene
    # --time is accepted and has no effect: a static file is the same at every time
    doc, decisions = run_query(scene, a)
    return doc, decisions, scene


def dumps(doc):
    """JSON with 2-space indentation and number arrays kept on one line."""
    text = json.dumps(doc, indent=2, ensure_ascii=False)
    return re.sub(r"\[\s+([-0-9.eE+,\s]+?)\s+\]",
                  lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


def exact_chain(o):
    """The object's node and every ancestor have identity rotations, and its
    world box and every derived value on the way are float32 numbers."""
    n = o.node
    while n is not None:
        if n.q != IDENTITY or not all(is_f32(x) for x in n.dp + n.ds):
            return False
        n = n.parent
    return all(is_f32(x) for x in o.world[0] + o.world[1])


def generate(check_only=False, verbose=False):
    with open(CASES_FILE) as fh:
        cases = json.load(fh)["cases"]
    names = [c["name"] for c in cases]
    assert len(set(names)) == len(names), "duplicate case names"
    os.makedirs(EXPECTED_DIR, exist_ok=True)
    stale = []
    worst = (math.inf, None)
    for case in cases:
        argv = [case["command"], case["file"]] + list(case["args"])
        doc, decisions, scene = run_command(argv)
        exact = set(case.get("exact", []))
        smallest = math.inf
        for o, what, m in decisions:
            if m < MARGIN:
                if o.name not in exact:
                    raise SystemExit("%s: object %s: %s = %.3g is within %g of its boundary "
                                     "(list it in `exact` only if float32 is exact there)"
                                     % (case["name"], o.name, what, m, MARGIN))
                if not exact_chain(o):
                    raise SystemExit("%s: object %s is listed as exact but its chain is not exact "
                                     "in float32" % (case["name"], o.name))
            else:
                smallest = min(smallest, m)
        for what, m in scene.notes:
            if abs(m) < MARGIN:
                raise SystemExit("%s: tracking %s = %.3g is within %g of its boundary"
                                 % (case["name"], what, m, MARGIN))
            smallest = min(smallest, abs(m))
        used = {o.name for o, _, _ in decisions}
        for e in exact:
            assert e in used, "%s: `exact` names %s, which no decision involves" % (case["name"], e)
        if smallest < worst[0]:
            worst = (smallest, case["name"])
        out = {"reference": {"tool": "tests/oracle/scene_nodes_reference.py",
                             "contract": "docs/SEMANTICS.md §7",
                             "command": ["hecs-scene"] + argv,
                             "smallest_margin": None if smallest == math.inf else smallest,
                             "exact": sorted(exact)}}
        out.update(doc)
        text = dumps(out) + "\n"
        path = os.path.join(EXPECTED_DIR, case["name"] + ".json")
        old = open(path, encoding="utf-8").read() if os.path.exists(path) else None
        if old != text:
            stale.append(case["name"])
            if not check_only:
                with open(path, "w", encoding="utf-8") as fh:
                    fh.write(text)
        if verbose:
            hits = doc.get("hits")
            print("%-40s %s" % (case["name"], ("%d hits" % len(hits)) if hits is not None
                                else "%d samples" % len(doc["samples"])))
    print("%d cases; smallest margin away from a boundary %.3g (%s); %s"
          % (len(cases), worst[0], worst[1],
             ("%d expected files out of date: %s" % (len(stale), ", ".join(stale))) if stale
             else "expected/scene_nodes is up to date" if check_only
             else "expected/scene_nodes written"))
    if check_only and stale:
        sys.exit(1)


def main():
    if len(sys.argv) >= 2 and sys.argv[1] in ("--write", "--check"):
        generate(check_only=sys.argv[1] == "--check", verbose="-v" in sys.argv[2:])
        return
    doc, _, _ = run_command(sys.argv[1:], base=os.getcwd())
    sys.stdout.write(dumps(doc) + "\n")


if __name__ == "__main__":
    main()
