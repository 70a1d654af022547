#!/usr/bin/python3
"""OGRE 1.12 worked values for the scene-node tests (docs/SEMANTICS.md section 7).

Usage (Debian's python3-ogre-1.12, so /usr/bin/python3, not a pyenv python):

    /usr/bin/python3 tests/oracle/ogre/scene_nodes.py > tests/oracle/expected/scene_nodes.json

tests/tests/scene_tracking.rs reads the JSON it prints and checks the
library against every value. Values are OGRE's float32 `Real`s, printed as
the shortest decimal that round-trips to the same float32; quaternions are
written (x, y, z, w), matrices column-major. The inputs (positions,
orientations, boxes, camera settings) are written into the JSON next to
OGRE's outputs, so the Rust test builds the same scenes from the file.

(a) "tracking": auto-tracking. For each case the script creates SceneNodes
    (createChildSceneNode under the root scene node or under their parent;
    setPosition / setOrientation / setScale / setInheritOrientation;
    setFixedYawAxis(True, axis) where a case gives an axis) and calls
    SceneNode::setAutoTracking(True, target, localDirection, offset) on the
    trackers. Each frame first applies the case's edits for that frame
    (setPosition / setOrientation), then runs
        sm.getRootSceneNode()._update(True, False)
    and then, for every tracker in the order the case lists them (parents
    before children, as docs/SEMANTICS.md section 7 wants),
        tracker._autoTrack()
    which in OGRE 1.12 is lookAt(target->_getDerivedPosition() + offset,
    TS_WORLD, localDirection) followed by _update(true, true) of the tracker
    and its subtree. The calls to _autoTrack are the script's: in OGRE 1.12
    SceneManager::_updateSceneGraph(cam) does NOT auto-track (checked here:
    a node tracking a target keeps its orientation through
    sm._updateSceneGraph(cam); the loop over mAutoTrackingSceneNodes is in
    SceneManager::_renderScene, after _updateSceneGraph, and walks a
    std::set<SceneNode*>, i.e. pointer order, not parents first). After each
    frame the script prints every node's getOrientation(),
    _getDerivedOrientation() and _getDerivedPosition().
(b) "boxes": AxisAlignedBox(min, max).transform(node._getFullTransform())
    for boxes on nodes with non-uniform scales and rotations (some under
    rotated, unequally scaled parents, where the full transform is still
    T * R * S of the derived values). The same boxes are also given to
    ManualObjects (sm.createManualObject(), setBoundingBox(box),
    node.attachObject(mo); some setVisible(False)) and, after
    root._update(True, False), every node's _getWorldAABB() is printed: the
    union of its objects' world boxes and its children's (OGRE's
    SceneNode::_updateBounds, which does not look at visibility); null
    (isNull()) for a node with neither.
(c) "frustums": a Camera made by sm.createCamera(name), attached to a
    SceneNode at the camera position with setFixedYawAxis(True, UNIT_Y) and
    lookAt(target, TS_WORLD), with setNearClipDistance, setFarClipDistance,
    setFOVy and setAspectRatio; after root._update(True, False),
    camera.isVisible(AxisAlignedBox(min, max)) for boxes inside, outside,
    straddling a plane, between the camera and the near plane, beyond the
    far plane, and one (drawn near an edge of the frustum) that lies wholly
    outside the frustum but not wholly outside any one plane, so that OGRE's
    conservative test reports it visible; "separated" is the script's own
    exact separating-axis test in double precision, there only to show
    that. The
    camera's getViewMatrix() and getProjectionMatrix() (OpenGL-style depth
    -1..1) are printed too. No box comes within 1e-2 of deciding a plane:
    for every box and plane (getFrustumPlane(i), unit normals) the largest
    corner distance getDistance(corner) is checked to be at least 1e-2 away
    from zero, and the script fails otherwise.
(d) "rays": Ray(origin, direction).intersects(AxisAlignedBox(min, max)),
    OGRE's (hit, t), where t is in multiples of the direction's length;
    "distance" is t * |direction|, the distance along the normalised
    direction that docs/SEMANTICS.md section 7 uses. (The multiplication is
    the script's, in double precision.)

Headless: Ogre.Root("", "", "") (no plugins, no config, no render system),
root.createSceneManager(), and a LogManager whose default log writes
nowhere, created first, as in ogre/sample.py. A Camera (a Frustum) needs two
things no render system provides here: a HardwareBufferManager singleton
(the Frustum constructor makes a VertexData) and an initialised
MaterialManager (its default material). The script constructs a plain
Ogre::HardwareBufferManager in memory it allocates with ctypes (calling the
constructor symbol _ZN4Ogre21HardwareBufferManagerC1Ev of libOgreMain,
which registers the singleton; nothing ever allocates a hardware buffer
through it) and calls Ogre.MaterialManager.getSingleton().initialise().
Everything is printed and flushed, then the script leaves with os._exit(0):
python-ogre can abort while the interpreter tears its objects down at exit.
"""

import ctypes
import json
import math
import os
import re
import struct
import subprocess
import sys

import Ogre


def f32(v):
    """Shortest decimal that round-trips to the same float32 (OGRE's Real)."""
    v = float(v)
    if not math.isfinite(v):
        raise ValueError("non-finite value from OGRE: %r" % v)
    target = struct.unpack("f", struct.pack("f", v))[0]
    for prec in range(1, 18):
        s = "%.*g" % (prec, target)
        if struct.unpack("f", struct.pack("f", float(s)))[0] == target:
            out = float(s)
            return 0.0 if out == 0.0 else out  # no "-0.0"
    return target


def vec3(v):
    return [f32(v.x), f32(v.y), f32(v.z)]


def quat(q):
    return [f32(q.x), f32(q.y), f32(q.z), f32(q.w)]


def ov(v):
    return Ogre.Vector3(float(v[0]), float(v[1]), float(v[2]))


def oq(xyzw):
    x, y, z, w = (float(c) for c in xyzw)
    return Ogre.Quaternion(w, x, y, z)  # OGRE's constructor takes (w, x, y, z)


def axis_angle(axis, radians):
    """(x, y, z, w) of the rotation by `radians` about normalise(axis), made by
    OGRE (Quaternion(Radian, Vector3)) and rounded to float32 as OGRE keeps it."""
    a = ov(axis)
    a.normalise()
    return quat(Ogre.Quaternion(Ogre.Radian(radians), a))


def stored_rows(m, rows):
    """The first `rows` rows of an OGRE matrix (Affine3: 3 rows, Matrix4: 4),
    read from its row-major float storage."""
    p = ctypes.cast(int(m.this), ctypes.POINTER(ctypes.c_float))
    out = [[p[r * 4 + c] for c in range(4)] for r in range(rows)]
    return out + [[0.0, 0.0, 0.0, 1.0]] * (4 - rows)


def matrix_column_major(m, rows):
    """An OGRE Affine3 (rows = 3, implied last row 0 0 0 1) or Matrix4
    (rows = 4) written column-major."""
    r = stored_rows(m, rows)
    return [f32(r[i][j]) for j in range(4) for i in range(4)]


def dumps(doc):
    """JSON with 2-space indentation and number arrays kept on one line."""
    text = json.dumps(doc, indent=2)
    return re.sub(r"\[\s+([-0-9.eE+,\s]+?)\s+\]",
                  lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


class Rng:
    """xorshift64*, for deterministic box positions."""

    def __init__(self, seed):
        self.s = seed or 1

    def next(self):
        s = self.s
        s ^= s >> 12
        s ^= (s << 25) & 0xFFFFFFFFFFFFFFFF
        s ^= s >> 27
        self.s = s
        return (s * 0x2545F4914F6CDD1D) & 0xFFFFFFFFFFFFFFFF

    def range(self, lo, hi):
        return lo + (hi - lo) * ((self.next() >> 40) / float(1 << 24))


# --------------------------------------------------------------------------
# Scene building shared by (a) and (b)

def build_nodes(sm, node_defs):
    """SceneNodes for `node_defs` (parents listed before children)."""
    root_node = sm.getRootSceneNode()
    nodes = {}
    for nd in node_defs:
        parent = root_node if nd.get("parent") is None else nodes[nd["parent"]]
        n = parent.createChildSceneNode()
        n.setPosition(ov(nd.get("position", [0, 0, 0])))
        n.setOrientation(oq(nd.get("orientation", [0, 0, 0, 1])))
        n.setScale(ov(nd.get("scale", [1, 1, 1])))
        n.setInheritOrientation(bool(nd.get("inherit_orientation", True)))
        n.setInheritScale(bool(nd.get("inherit_scale", True)))
        if nd.get("fixed_yaw_axis") is not None:
            n.setFixedYawAxis(True, ov(nd["fixed_yaw_axis"]))
        nodes[nd["name"]] = n
    return nodes


def node(name, parent=None, position=(0, 0, 0), orientation=(0, 0, 0, 1), scale=(1, 1, 1),
         inherit_orientation=True, fixed_yaw_axis=None):
    return {
        "name": name,
        "parent": parent,
        "position": [f32(c) for c in position],
        "orientation": [f32(c) for c in orientation],
        "scale": [f32(c) for c in scale],
        "inherit_orientation": inherit_orientation,
        "fixed_yaw_axis": None if fixed_yaw_axis is None else [f32(c) for c in fixed_yaw_axis],
    }


def tracker(node_name, target, local_direction=(0, 0, -1), offset=(0, 0, 0)):
    return {"node": node_name, "target": target,
            "local_direction": [f32(c) for c in local_direction],
            "offset": [f32(c) for c in offset]}


def edit(node_name, position=None, orientation=None):
    e = {"node": node_name}
    if position is not None:
        e["position"] = [f32(c) for c in position]
    if orientation is not None:
        e["orientation"] = [f32(c) for c in orientation]
    return e


# --------------------------------------------------------------------------
# (a) auto-tracking

def tracking_cases():
    rolled = axis_angle((0.3, 1.0, 0.2), 0.8)
    other_roll = axis_angle((-0.5, 0.2, 1.0), -1.3)
    parent_q = axis_angle((1.0, -2.0, 0.5), 0.9)
    q_q = axis_angle((0.0, 1.0, 1.0), -0.6)
    cases = []

    cases.append({
        "name": "roots_shortest_arc_keeps_roll",
        "note": "two root trackers at the same place with different starting orientations "
                "aim their -Z at the same target and keep different rolls; the target moves "
                "between frames, so each frame starts from the last",
        "nodes": [
            node("target", position=(4, 1, -3)),
            node("a", position=(0.5, -1, 2), orientation=rolled),
            node("b", position=(0.5, -1, 2), orientation=other_roll),
        ],
        "trackers": [tracker("a", "target"), tracker("b", "target")],
        "frames": [
            [],
            [edit("target", position=(-2, 3, 1))],
            [edit("target", position=(0.5, 4, 2.1)), edit("a", position=(1, -2, 0))],
        ],
    })

    cases.append({
        "name": "fixed_yaw_axis",
        "note": "fixed yaw axis +Y with the default -Z and with +X as the local direction "
                "(OGRE's localDirection.getRotationTo(UNIT_Z) branch); a tracker with a "
                "world-space offset",
        "nodes": [
            node("target", position=(-3, 2, -5)),
            node("a", position=(1, 0, 1), orientation=rolled, fixed_yaw_axis=(0, 1, 0)),
            node("b", position=(-1, 1, 2), fixed_yaw_axis=(0, 1, 0)),
            node("c", position=(2, -1, 0), orientation=other_roll),
        ],
        "trackers": [tracker("a", "target"), tracker("b", "target", local_direction=(1, 0, 0)),
                     tracker("c", "target", offset=(0, 3, -1))],
        "frames": [
            [],
            [edit("target", position=(3, -1, 4))],
        ],
    })

    cases.append({
        "name": "under_rotated_scaled_parents",
        "note": "trackers under a rotated, unequally scaled parent: +X local direction with a "
                "world offset, a fixed yaw axis (parent space), and one that does not inherit "
                "orientation; the target hangs under another rotated, scaled node; the parent "
                "turns and moves between frames",
        "nodes": [
            node("p", position=(1, 2, -1), orientation=parent_q, scale=(2, 0.5, 1.5)),
            node("q", position=(-2, 0.5, 3), orientation=q_q, scale=(0.75, 1.25, 2)),
            node("target", parent="q", position=(1, -1, 0.5)),
            node("a", parent="p", position=(0.5, 1, -1), orientation=rolled, scale=(1, 2, 1)),
            node("a_child", parent="a", position=(0, 0, -2), scale=(1.5, 1, 1)),
            node("b", parent="p", position=(-1, 0.5, 0.25), fixed_yaw_axis=(0, 1, 0)),
            node("c", parent="p", position=(0.25, -0.5, 1), orientation=other_roll,
                 inherit_orientation=False),
        ],
        "trackers": [tracker("a", "target", local_direction=(1, 0, 0), offset=(0, 2, -1)),
                     tracker("b", "target", offset=(1, 0, 0)),
                     tracker("c", "target")],
        "frames": [
            [],
            [edit("p", position=(0, 3, -2), orientation=axis_angle((0.2, 1.0, -0.4), 1.7))],
        ],
    })

    cases.append({
        "name": "chained_trackers",
        "note": "b tracks x and carries t ahead of it; a (under a rotated parent r) tracks t, "
                "which b's turn has moved; c, a child of b, tracks y and follows b's new "
                "orientation; trackers run parents first (b, then c and a)",
        "nodes": [
            node("x", position=(3, 0, -4)),
            node("y", position=(-3, 2, 1)),
            node("b", orientation=rolled),
            node("t", parent="b", position=(0, 0, -2)),
            node("c", parent="b", position=(1, 0, 0), orientation=other_roll),
            node("r", position=(2, 1, 2), orientation=parent_q, scale=(1, 1.5, 0.5)),
            node("a", parent="r", position=(0.5, 0.5, 0.5)),
        ],
        "trackers": [tracker("b", "x"), tracker("c", "y"), tracker("a", "t")],
        "frames": [
            [],
            [edit("x", position=(-1, 2, -3))],
            [],
        ],
    })

    cases.append({
        "name": "half_turn",
        "note": "a tracker facing exactly away from its target turns half a turn about its "
                "own Y (OGRE: (currentDir + targetDir).squaredLength() < 0.00005)",
        "nodes": [
            node("target", position=(0, 0, 5)),
            node("a"),
            node("b", orientation=axis_angle((0, 0, 1), 0.5)),
        ],
        "trackers": [tracker("a", "target"), tracker("b", "target")],
        "frames": [[]],
    })
    return cases


def run_tracking(sm, case):
    nodes = build_nodes(sm, case["nodes"])
    for t in case["trackers"]:
        nodes[t["node"]].setAutoTracking(True, nodes[t["target"]], ov(t["local_direction"]),
                                         ov(t["offset"]))
    root_node = sm.getRootSceneNode()
    frames = []
    for edits in case["frames"]:
        for e in edits:
            n = nodes[e["node"]]
            if "position" in e:
                n.setPosition(ov(e["position"]))
            if "orientation" in e:
                n.setOrientation(oq(e["orientation"]))
        root_node._update(True, False)
        for t in case["trackers"]:
            nodes[t["node"]]._autoTrack()
        derived = {}
        for nd in case["nodes"]:
            n = nodes[nd["name"]]
            derived[nd["name"]] = {
                "orientation": quat(n.getOrientation()),
                "derived_orientation": quat(n._getDerivedOrientation()),
                "derived_position": vec3(n._getDerivedPosition()),
            }
        frames.append({"edits": edits, "nodes": derived})
    for t in case["trackers"]:
        nodes[t["node"]].setAutoTracking(False)
    out = dict(case)
    out["frames"] = frames
    return out


def check_update_scene_graph_does_not_track(sm, cam):
    """The claim of the docstring: _updateSceneGraph leaves auto-tracking alone."""
    target = sm.getRootSceneNode().createChildSceneNode()
    target.setPosition(Ogre.Vector3(5, 0, 0))
    n = sm.getRootSceneNode().createChildSceneNode()
    n.setAutoTracking(True, target)
    sm._updateSceneGraph(cam)
    before = quat(n.getOrientation())
    n._autoTrack()
    after = quat(n.getOrientation())
    n.setAutoTracking(False)
    if before != [0.0, 0.0, 0.0, 1.0] or after == before:
        raise AssertionError("_updateSceneGraph auto-tracked: %r %r" % (before, after))


# --------------------------------------------------------------------------
# (b) box transforms and node world boxes

def box_cases():
    cases = []
    cases.append({
        "name": "nested_non_uniform",
        "nodes": [
            node("g", position=(3, -1, 2), orientation=axis_angle((1, 2, -1), 0.9), scale=(2, 0.5, 1.5)),
            node("p", parent="g", position=(-1, 2, 0.5), orientation=axis_angle((0, 1, 0), math.radians(70)),
                 scale=(1, 3, 0.75)),
            node("n", parent="p", position=(0.5, -1.5, 2), orientation=axis_angle((0, 1, 1), -1.1),
                 scale=(0.5, 2, 1.25)),
            node("m", parent="g", position=(2, 0, -1), scale=(1, 1, -2)),
            node("empty", parent="g", position=(0, 1, 0)),
            node("lone"),
        ],
        "objects": [
            {"node": "n", "min": [-1, -1, -1], "max": [1, 1, 1], "visible": True},
            {"node": "n", "min": [0.5, -2, 0], "max": [3, -1.5, 0.25], "visible": False},
            {"node": "p", "min": [-0.5, 0, -0.5], "max": [0.5, 4, 0.5], "visible": True},
            {"node": "m", "min": [1, 1, 1], "max": [1, 1, 1], "visible": True},
            {"node": "m", "min": [-2, -0.25, 0.5], "max": [-1, 0.25, 3], "visible": True},
            {"node": "g", "min": [0, 0, 0], "max": [0.1, 0.2, 0.3], "visible": False},
        ],
    })
    cases.append({
        "name": "no_inherit_and_roots",
        "nodes": [
            node("r", position=(-4, 0, 1), orientation=axis_angle((0.3, -0.2, 1), 2.5), scale=(0.25, 1, 4)),
            node("k", parent="r", position=(1, 1, 1), orientation=axis_angle((1, 0, 0), 0.4),
                 scale=(2, 2, 0.5), inherit_orientation=False),
            node("s", position=(10, 20, -30), orientation=axis_angle((1, 1, 1), -2.0)),
        ],
        "objects": [
            {"node": "k", "min": [-1, -2, -3], "max": [3, 2, 1], "visible": True},
            {"node": "s", "min": [-0.5, -0.5, -0.5], "max": [0.5, 0.5, 0.5], "visible": True},
        ],
    })
    return cases


def run_boxes(sm, case):
    nodes = build_nodes(sm, case["nodes"])
    objects = []
    for od in case["objects"]:
        mo = sm.createManualObject()
        mo.setBoundingBox(Ogre.AxisAlignedBox(ov(od["min"]), ov(od["max"])))
        mo.setVisible(bool(od["visible"]))
        nodes[od["node"]].attachObject(mo)
        objects.append(mo)
    sm.getRootSceneNode()._update(True, False)
    out_objects = []
    for od, mo in zip(case["objects"], objects):
        n = nodes[od["node"]]
        b = Ogre.AxisAlignedBox(ov(od["min"]), ov(od["max"]))
        b.transform(n._getFullTransform())
        w = mo.getWorldBoundingBox(True)
        if vec3(w.getMinimum()) != vec3(b.getMinimum()) or vec3(w.getMaximum()) != vec3(b.getMaximum()):
            raise AssertionError("getWorldBoundingBox differs from transform")
        o = dict(od)
        o["min"] = [f32(c) for c in od["min"]]
        o["max"] = [f32(c) for c in od["max"]]
        o["world_min"] = vec3(b.getMinimum())
        o["world_max"] = vec3(b.getMaximum())
        out_objects.append(o)
    node_boxes = {}
    for nd in case["nodes"]:
        w = nodes[nd["name"]]._getWorldAABB()
        node_boxes[nd["name"]] = None if w.isNull() else {"min": vec3(w.getMinimum()),
                                                          "max": vec3(w.getMaximum())}
    full = {}
    for nd in case["nodes"]:
        n = nodes[nd["name"]]
        m = matrix_column_major(n._getFullTransform(), 3)
        if m[12:15] != vec3(n._getDerivedPosition()):
            raise AssertionError("unexpected Affine3 layout")
        full[nd["name"]] = m
    out = dict(case)
    out["objects"] = out_objects
    out["node_world_boxes"] = node_boxes
    out["full_transforms"] = full
    for mo in objects:
        mo.detachFromParent()
    return out




# --------------------------------------------------------------------------
# (c) camera visibility

MARGIN = 1e-2


def corners(mn, mx):
    return [(x, y, z) for x in (mn[0], mx[0]) for y in (mn[1], mx[1]) for z in (mn[2], mx[2])]


def plane_margins(cam, mn, mx):
    """For each of the six planes, the largest corner distance (OGRE's planes)."""
    out = []
    for i in range(6):
        p = cam.getFrustumPlane(i)
        out.append(max(p.getDistance(ov(c)) for c in corners(mn, mx)))
    return out


def frustum_corners(cam):
    """The frustum's 8 corners (near rectangle, then far), computed by the
    script in double precision from the camera's derived position and
    orientation and its FOVy, aspect ratio, near and far distances."""
    q = cam.getDerivedOrientation()
    p = cam.getDerivedPosition()
    right = q * Ogre.Vector3(1, 0, 0)
    up = q * Ogre.Vector3(0, 1, 0)
    fwd = q * Ogre.Vector3(0, 0, -1)
    tan = math.tan(cam.getFOVy().valueRadians() / 2.0)
    out = []
    for d in (cam.getNearClipDistance(), cam.getFarClipDistance()):
        h = d * tan
        w = h * cam.getAspectRatio()
        for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1)):
            out.append(tuple(getattr(p, k) + d * getattr(fwd, k) + sx * w * getattr(right, k)
                             + sy * h * getattr(up, k) for k in "xyz"))
    return out


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def separation(cam, mn, mx):
    """The script's own exact test (separating axes, double precision): the
    largest gap between the box and the frustum's convex hull along any of
    the candidate axes (box axes, frustum face normals, cross products of box
    and frustum edge directions); > 0 means the box lies wholly outside the
    frustum. Not OGRE's: only used to show that OGRE's test is conservative."""
    fc = frustum_corners(cam)  # near: 0..3, far: 4..7, same winding
    bc = corners(mn, mx)
    edges = [sub(fc[1], fc[0]), sub(fc[2], fc[1])] + [sub(fc[4 + i], fc[i]) for i in range(4)]
    faces = [cross(edges[0], edges[1])]
    for i in range(4):
        faces.append(cross(edges[2 + i], sub(fc[(i + 1) % 4], fc[i])))
    axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1)] + faces
    for a in [(1, 0, 0), (0, 1, 0), (0, 0, 1)]:
        for e in edges:
            axes.append(cross(a, e))
    best = -math.inf
    for ax in axes:
        length = math.sqrt(dot(ax, ax))
        if length < 1e-9:
            continue
        ax = (ax[0] / length, ax[1] / length, ax[2] / length)
        f = [dot(ax, c) for c in fc]
        b = [dot(ax, c) for c in bc]
        best = max(best, min(f) - max(b), min(b) - max(f))
    return best


def find_conservative_box(cam, cb):
    """A box (drawn deterministically around the point at `depth` along the
    frustum's side edge `edge`) that OGRE's
    isVisible reports visible although it lies wholly outside the frustum by
    at least 0.05, no plane deciding within MARGIN."""
    rng = Rng(cb["seed"])
    fc = frustum_corners(cam)
    i = cb["edge"]
    k = cb["depth"] / cam.getFarClipDistance()
    centre = [fc[i][a] + k * (fc[4 + i][a] - fc[i][a]) for a in range(3)]
    for _ in range(200000):
        lo = [centre[a] + rng.range(-cb["spread"], cb["spread"]) for a in range(3)]
        size = [rng.range(0.5, cb["size_hi"]) for _ in range(3)]
        mn = [f32(lo[a]) for a in range(3)]
        mx = [f32(lo[a] + size[a]) for a in range(3)]
        if min(abs(m) for m in plane_margins(cam, mn, mx)) < MARGIN:
            continue
        if cam.isVisible(Ogre.AxisAlignedBox(ov(mn), ov(mx))) and separation(cam, mn, mx) > 0.05:
            return ("outside_yet_visible_conservative", mn, mx)
    raise AssertionError("no conservative box found")


def frustum_cases():
    return [
        {
            "name": "front_camera",
            "camera": {"position": [0, 2, 10], "target": [0, 0, 0], "fov_y_degrees": 60,
                       "aspect": 1.5, "near": 0.5, "far": 100},
            "boxes": [
                ("inside", [-1, -1, -1], [1, 1, 1]),
                ("far_left", [-40, -1, -1], [-35, 1, 1]),
                ("far_right", [35, -1, -1], [40, 1, 1]),
                ("above", [-1, 30, -1], [1, 31, 1]),
                ("below", [-1, -32, -1], [1, -30, 1]),
                ("behind_camera", [-1, 1, 12], [1, 3, 14]),
                ("before_near_plane", [-0.05, 1.95, 9.7], [0.05, 2.05, 9.8]),
                ("straddles_near_plane", [-0.1, 1.9, 9.3], [0.1, 2.1, 9.8]),
                ("beyond_far_plane", [-1, -5, -120], [1, 5, -100]),
                ("straddles_far_plane", [-1, -5, -95], [1, 5, -85]),
                ("straddles_left_plane", [-12, -1, -1], [-5, 1, 1]),
                ("encloses_everything", [-500, -500, -500], [500, 500, 500]),
                ("point_inside", [0.3, 0.2, -4], [0.3, 0.2, -4]),
                ("beyond_top_left_edge", [-13.5, 8.5, -1], [-12.5, 9.5, 1]),
            ],
            "conservative_box": {"seed": 777, "edge": 1, "depth": 6, "spread": 9, "size_hi": 16},
        },
        {
            "name": "turned_camera",
            "camera": {"position": [3, -2, 4], "target": [-1, 1, -6], "fov_y_degrees": 45,
                       "aspect": 0.8, "near": 1, "far": 30},
            "random_boxes": {"seed": 12345, "count": 40, "lo": [-20, -20, -30], "hi": [20, 20, 10],
                             "size_lo": 0, "size_hi": 6},
            "boxes": [
                ("around_target", [-2, 0, -7], [0, 2, -5]),
                ("behind", [4, -3, 6], [6, -1, 8]),
            ],
        },
    ]


def run_frustum(sm, case, index):
    c = case["camera"]
    cam = sm.createCamera("scene_nodes_camera_%d" % index)
    cn = sm.getRootSceneNode().createChildSceneNode()
    cn.attachObject(cam)
    cn.setPosition(ov(c["position"]))
    cn.setFixedYawAxis(True, Ogre.Vector3(0, 1, 0))
    cn.lookAt(ov(c["target"]), Ogre.Node.TS_WORLD)
    cam.setNearClipDistance(float(c["near"]))
    cam.setFarClipDistance(float(c["far"]))
    cam.setFOVy(Ogre.Radian(math.radians(float(c["fov_y_degrees"]))))
    cam.setAspectRatio(float(c["aspect"]))
    sm.getRootSceneNode()._update(True, False)

    boxes = [(name, [f32(v) for v in mn], [f32(v) for v in mx]) for name, mn, mx in case["boxes"]]
    rb = case.get("random_boxes")
    if rb:
        rng = Rng(rb["seed"])
        k = 0
        while k < rb["count"]:
            lo = [rng.range(rb["lo"][a], rb["hi"][a]) for a in range(3)]
            size = [rng.range(rb["size_lo"], rb["size_hi"]) for _ in range(3)]
            mn = [f32(lo[a]) for a in range(3)]
            mx = [f32(lo[a] + size[a]) for a in range(3)]
            if min(abs(m) for m in plane_margins(cam, mn, mx)) < MARGIN:
                continue  # too close to deciding a plane: draw another
            boxes.append(("random_%d" % k, mn, mx))
            k += 1
    cb = case.get("conservative_box")
    if cb:
        boxes.append(find_conservative_box(cam, cb))
    out_boxes = []
    for name, mn, mx in boxes:
        margins = plane_margins(cam, mn, mx)
        if min(abs(m) for m in margins) < MARGIN:
            raise AssertionError("box %s is within %g of a plane: %r" % (name, MARGIN, margins))
        visible = bool(cam.isVisible(Ogre.AxisAlignedBox(ov(mn), ov(mx))))
        out_boxes.append({"name": name, "min": mn, "max": mx, "visible": visible,
                          "margin": f32(min(abs(m) for m in margins)),
                          "separated": separation(cam, mn, mx) > 0.0})
    camera = dict(c)
    camera["position"] = [f32(v) for v in c["position"]]
    camera["target"] = [f32(v) for v in c["target"]]
    camera["derived_orientation"] = quat(cn._getDerivedOrientation())
    camera["view"] = matrix_column_major(cam.getViewMatrix(), 3)
    camera["projection"] = matrix_column_major(cam.getProjectionMatrix(), 4)
    if camera["projection"][11] != -1.0 or camera["projection"][15] != 0.0:
        raise AssertionError("unexpected Matrix4 layout: %r" % camera["projection"])
    return {"name": case["name"], "camera": camera, "boxes": out_boxes}


# --------------------------------------------------------------------------
# (d) rays

def ray_cases():
    box_a = ([-1, -1, -1], [1, 1, 1])
    box_b = ([2, 0.5, -3], [4, 1.5, -2])
    box_flat = ([-2, 0, -2], [2, 0, 2])
    return [
        ("front_unit", [0, 0, 10], [0, 0, -1], box_a),
        ("front_long_direction", [0, 0, 10], [0, 0, -2.5], box_a),
        ("front_short_direction", [0, 0, 10], [0, 0, -0.1], box_a),
        ("oblique", [-5, 3, 7], [1.5, -0.5, -2], box_a),
        ("oblique_to_offset_box", [0, 0, 0], [3, 1, -2.5], box_b),
        ("origin_inside", [0.2, -0.3, 0.4], [3, 2, 1], box_a),
        ("origin_on_face_pointing_out", [1, 0, 0], [2, 0, 0], box_a),
        ("miss_parallel", [0, 2, 10], [0, 0, -1], box_a),
        ("miss_oblique", [-5, 3, 7], [1, 1, 1], box_a),
        ("box_behind_origin", [0, 0, 10], [0, 0, 3], box_a),
        ("axis_ray_hits_from_below", [0.5, -6, 0.25], [0, 4, 0], box_a),
        ("hits_flat_box", [0.5, 5, -0.5], [0.2, -2, 0.1], box_flat),
        ("long_diagonal", [-10, -10, -10], [1, 1, 1], box_b),
    ]


def run_rays():
    out = []
    for name, origin, direction, (mn, mx) in ray_cases():
        origin = [f32(v) for v in origin]
        direction = [f32(v) for v in direction]
        mn = [f32(v) for v in mn]
        mx = [f32(v) for v in mx]
        hit, t = Ogre.Ray(ov(origin), ov(direction)).intersects(Ogre.AxisAlignedBox(ov(mn), ov(mx)))
        length = math.sqrt(sum(d * d for d in direction))
        out.append({"name": name, "origin": origin, "direction": direction, "min": mn, "max": mx,
                    "hit": bool(hit), "ogre_t": f32(t), "distance": f32(float(f32(t)) * length)})
    return out


# --------------------------------------------------------------------------

def main():
    log_manager = Ogre.LogManager()
    log_manager.createLog("hecs-scene-oracle", True, False, True)
    root = Ogre.Root("", "", "")
    # A HardwareBufferManager singleton and the default material, which the
    # Frustum (Camera) constructor needs; see the docstring.
    lib = ctypes.CDLL("libOgreMain.so.1.12.10")
    hbm = ctypes.create_string_buffer(1 << 16)
    lib._ZN4Ogre21HardwareBufferManagerC1Ev(hbm)
    Ogre.MaterialManager.getSingleton().initialise()
    sm = root.createSceneManager()

    check_cam = sm.createCamera("scene_nodes_check")
    check_update_scene_graph_does_not_track(sm, check_cam)

    tracking = [run_tracking(sm, c) for c in tracking_cases()]
    boxes = [run_boxes(sm, c) for c in box_cases()]
    frustums = [run_frustum(sm, c, i) for i, c in enumerate(frustum_cases())]
    rays = run_rays()

    version = "%d.%d.%d%s" % (Ogre.OGRE_VERSION_MAJOR, Ogre.OGRE_VERSION_MINOR,
                              Ogre.OGRE_VERSION_PATCH, Ogre.OGRE_VERSION_SUFFIX)
    try:
        pkg = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-ogre-1.12"],
                             capture_output=True, text=True).stdout.strip() or None
    except OSError:
        pkg = None
    doc = {
        "oracle": {"tool": "OGRE", "version": version, "codename": Ogre.OGRE_VERSION_NAME,
                   "package": "python3-ogre-1.12 " + pkg if pkg else None,
                   "script": "tests/oracle/ogre/scene_nodes.py"},
        "tracking": tracking,
        "boxes": boxes,
        "frustums": frustums,
        "rays": rays,
    }
    sys.stdout.write(dumps(doc) + "\n")
    sys.stdout.flush()
    # handed back so that nothing is torn down before os._exit
    return log_manager, root, sm, hbm


if __name__ == "__main__":
    keep = None
    try:
        keep = main()
        code = 0
    except BaseException:  # noqa: BLE001 - leave without OGRE's teardown, see the docstring
        import traceback
        traceback.print_exc()
        code = 2
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
