#!/usr/bin/python3
"""Cross-checks tests/oracle/scene_nodes_reference.py (the reference the
scene-node golden files come from) against OGRE 1.12 on every case of
tests/oracle/scene_nodes_cases.json.

Usage (Debian's python3-ogre-1.12, so /usr/bin/python3):

    /usr/bin/python3 tests/oracle/ogre/scene_nodes_reference_check.py [-v]

Nothing is written; it prints one line per case and a summary, and exits 1
if OGRE and expected/scene_nodes/ disagree anywhere but in the known
differences listed below.

For each scene file it builds SceneNodes (sm.createSceneNode, then addChild
under the parent or the root scene node in file order, so children keep the
file order), setPosition / setOrientation / setScale /
setInheritOrientation / setInheritScale, setFixedYawAxis(True, axis) and
setAutoTracking(True, target, local_direction, offset); each object is a
ManualObject with setBoundingBox (objects without a box keep a null one),
setVisible and setQueryFlags, attached to its node in list order. Numbers
are given to OGRE as the float32 values the reference starts from (axes
and directions normalised). Then

    root._update(True, False)
    tracker._autoTrack()   for each tracker, parents first (the reference's order)
    root._update(True, False)

(_autoTrack is OGRE's lookAt(target._getDerivedPosition() + offset,
TS_WORLD, localDirection) and the tracker's subtree update; the second
_update refreshes the node boxes of the trackers' ancestors, which OGRE
leaves stale; it does not turn anyone.) Compared with the expected files:

- `sample` cases: every node's getOrientation (the tracked local
  rotations; up to sign), _getDerivedPosition, _getDerivedOrientation (up to
  sign), _getDerivedScale, _getFullTransform; every object's
  getWorldBoundingBox(True) (OGRE's AxisAlignedBox::transform of its box
  under the node's full transform) and every node's _getWorldAABB
  (SceneNode::_updateBounds), nulls included.
- `query` cases: the hits OGRE's own tests give on OGRE's world boxes, in
  the reference's depth-first order (the order, masks and visibility
  filters are the script's): AxisAlignedBox::intersects (box),
  Math::intersects(Sphere, AxisAlignedBox) (sphere), Ray::intersects with
  the normalised direction (ray; hits stably sorted by OGRE's distance), and
  Camera::isVisible(AxisAlignedBox) for a Camera on a SceneNode at the eye
  with setFixedYawAxis(True, up), lookAt(target, TS_WORLD), setFOVy,
  setAspectRatio, setNearClipDistance, setFarClipDistance (frustum; a node
  whose _getWorldAABB is not visible prunes its subtree). Names and order
  must be equal, distances within TOL relative.

Known difference (docs/SEMANTICS.md §7 and the project's ray rule): OGRE's
Math::intersects(Ray, AxisAlignedBox) takes an origin as inside only when
it is strictly inside (`rayorig > min && rayorig < max`), so a ray whose
origin lies on a face and points out of the box misses in OGRE; the project
counts a point on a face as inside (distance 0). The two cases with such an
origin are reported as KNOWN and not counted as failures.

Headless as ogre/scene_nodes.py (Ogre.Root("", "", ""), a LogManager whose
log writes nowhere, a HardwareBufferManager constructed through ctypes and
the MaterialManager initialised, both for the Camera); leaves with
os._exit.
"""

import ctypes
import json
import math
import os
import sys

import Ogre

HERE = os.path.dirname(os.path.abspath(__file__))
ORACLE = os.path.dirname(HERE)
sys.path.insert(0, ORACLE)
import scene_nodes_reference as ref  # noqa: E402

TOL = 1e-4
KNOWN = {
    "exact_ray_origin_on_shared_face": "OGRE: an origin on a face is not inside (strict test); project: closed box",
    "exact_ray_origin_on_face_pointing_out": "OGRE: an origin on a face is not inside (strict test); project: closed box",
}


def ov(v):
    return Ogre.Vector3(float(v[0]), float(v[1]), float(v[2]))


def oq(q):
    return Ogre.Quaternion(float(q[3]), float(q[0]), float(q[1]), float(q[2]))


def qv(q):
    return [q.x, q.y, q.z, q.w]


def vv(v):
    return [v.x, v.y, v.z]


def box_list(b):
    if b.isNull():
        return None
    return (vv(b.getMinimum()), vv(b.getMaximum()))


def full_transform(m):
    """An OGRE Affine3 (row-major float storage, 3 rows) as column-major 16."""
    p = ctypes.cast(int(m.this), ctypes.POINTER(ctypes.c_float))
    rows = [[p[r * 4 + c] for c in range(4)] for r in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
    return [rows[i][j] for j in range(4) for i in range(4)]


def rel(a, b):
    """max |a − b| / max(1, max |b|)."""
    return max(abs(x - y) for x, y in zip(a, b)) / max(1.0, max(abs(y) for y in b))


def rel_quat(a, b):
    return min(rel(a, b), rel([-x for x in a], b))


class OgreScene:
    def __init__(self, sm, path, counter):
        self.sm = sm
        self.scene = ref.Scene(path)
        root = sm.getRootSceneNode()
        self.nodes = {}
        self.objects = {}
        for n in self.scene.nodes:
            self.nodes[n.name] = sm.createSceneNode("n%d_%s" % (counter, n.name))
        for n in self.scene.nodes:  # children in file order
            on = self.nodes[n.name]
            (root if n.parent is None else self.nodes[n.parent.name]).addChild(on)
            on.setPosition(ov(n.p))
            on.setOrientation(oq(n.q))
            on.setScale(ov(n.s))
            on.setInheritOrientation(n.inherit_orientation)
            on.setInheritScale(n.inherit_scale)
            if n.fixed_yaw_axis is not None:
                on.setFixedYawAxis(True, ov(n.fixed_yaw_axis))
            for o in n.objects:
                mo = sm.createManualObject("o%d_%s" % (counter, o.name))
                if o.bounds is not None:
                    mo.setBoundingBox(Ogre.AxisAlignedBox(ov(o.bounds[0]), ov(o.bounds[1])))
                mo.setVisible(o.visible)
                mo.setQueryFlags(o.mask)
                on.attachObject(mo)
                self.objects[o.name] = mo
        for n in self.scene.nodes:
            if n.track is not None:
                self.nodes[n.name].setAutoTracking(True, self.nodes[n.track["target"]],
                                                   ov(n.track["local_direction"]),
                                                   ov(n.track["offset"]))
        root._update(True, False)
        for n in self.scene.preorder():
            if n.track is not None:
                self.nodes[n.name]._autoTrack()
        root._update(True, False)

    def world_box(self, o):
        return box_list(self.objects[o.name].getWorldBoundingBox(True))


def compare_sample(os_, expected):
    worst = {"local rotation": 0.0, "world translation": 0.0, "world rotation": 0.0,
             "world scale": 0.0, "matrix": 0.0, "object boxes": 0.0, "node boxes": 0.0}
    problems = []
    for sample in expected["samples"]:
        for en in sample["nodes"]:
            on = os_.nodes[en["name"]]
            pairs = [("local rotation", qv(on.getOrientation()), en["local"]["rotation"], True),
                     ("world translation", vv(on._getDerivedPosition()), en["world"]["translation"], False),
                     ("world rotation", qv(on._getDerivedOrientation()), en["world"]["rotation"], True),
                     ("world scale", vv(on._getDerivedScale()), en["world"]["scale"], False),
                     ("matrix", full_transform(on._getFullTransform()), en["world"]["matrix"], False)]
            for what, got, want, is_q in pairs:
                d = rel_quat(got, want) if is_q else rel(got, want)
                worst[what] = max(worst[what], d)
                if d > TOL:
                    problems.append("%s %s: OGRE %r, expected %r" % (en["name"], what, got, want))
            boxes = [("node boxes", en["name"], box_list(on._getWorldAABB()), en["world_bounds"])]
            for eo in en["objects"]:
                o = next(x for n in os_.scene.nodes for x in n.objects if x.name == eo["name"])
                boxes.append(("object boxes", eo["name"], os_.world_box(o), eo["world_bounds"]))
                if bool(os_.objects[eo["name"]].getVisible()) != eo["visible"]:
                    problems.append("%s visible differs" % eo["name"])
            for what, name, got, want in boxes:
                if (got is None) != (want is None):
                    problems.append("%s %s: OGRE %r, expected %r" % (name, what, got, want))
                    continue
                if got is not None:
                    d = max(rel(got[0], want["min"]), rel(got[1], want["max"]))
                    worst[what] = max(worst[what], d)
                    if d > TOL:
                        problems.append("%s %s: OGRE %r, expected %r" % (name, what, got, want))
    return worst, problems


def ogre_hits(sm, os_, argv, counter):
    a = ref.parser().parse_args(argv)
    mask = ref.ALL_BITS if a.mask is None else int(a.mask)
    order = os_.scene.objects_in_order()

    def keep(o):
        if o.bounds is None or (o.mask & mask) == 0:
            return False
        return o.visible or not a.visible_only

    def aabb(b):
        return Ogre.AxisAlignedBox(ov(b[0]), ov(b[1]))

    hits = []
    if a.box is not None:
        v = ref.floats(a.box, 6)
        q = Ogre.AxisAlignedBox(ov(v[:3]), ov(v[3:]))
        hits = [{"object": o.name, "node": o.node.name} for o in order
                if keep(o) and aabb(os_.world_box(o)).intersects(q)]
    elif a.sphere is not None:
        v = ref.floats(a.sphere, 4)
        s = Ogre.Sphere(ov(v[:3]), float(v[3]))
        hits = [{"object": o.name, "node": o.node.name} for o in order
                if keep(o) and Ogre.Math.intersects(s, aabb(os_.world_box(o)))]
    elif a.ray is not None:
        v = ref.floats(a.ray, 6)
        ray = Ogre.Ray(ov(v[:3]), ov(ref.normalise(v[3:])))
        found = []
        for o in order:
            if keep(o):
                hit, t = ray.intersects(aabb(os_.world_box(o)))
                if hit:
                    found.append((t, o))
        found.sort(key=lambda x: x[0])
        hits = [{"object": o.name, "node": o.node.name, "distance": t} for t, o in found]
    else:
        eye = ref.floats(a.camera, 3)
        target = ref.floats(a.target, 3)
        up = ref.floats(a.up or "0,1,0", 3)
        cam = sm.createCamera("check_camera_%d" % counter)
        cn = sm.getRootSceneNode().createChildSceneNode()
        cn.attachObject(cam)
        cn.setPosition(ov(eye))
        cn.setFixedYawAxis(True, ov(up))
        cn.lookAt(ov(target), Ogre.Node.TS_WORLD)
        cam.setNearClipDistance(ref.f32(a.near))
        cam.setFarClipDistance(ref.f32(a.far))
        cam.setFOVy(Ogre.Radian(math.radians(ref.f32(a.fov_y))))
        cam.setAspectRatio(ref.f32(a.aspect))
        sm.getRootSceneNode()._update(True, False)

        def visit(n):
            if not cam.isVisible(os_.nodes[n.name]._getWorldAABB()):
                return
            for o in n.objects:
                if o.bounds is None or not o.visible or (o.mask & mask) == 0:
                    continue
                if cam.isVisible(aabb(os_.world_box(o))):
                    hits.append({"object": o.name, "node": n.name})
            for c in n.children:
                visit(c)

        for r in os_.scene.roots:
            visit(r)
        cn.detachAllObjects()
    return hits


def compare_hits(got, want):
    if [(h["object"], h["node"]) for h in got] != [(h["object"], h["node"]) for h in want["hits"]]:
        return None, "OGRE %r, expected %r" % ([h["object"] for h in got], [h["object"] for h in want["hits"]])
    worst = 0.0
    for g, w in zip(got, want["hits"]):
        if "distance" in w:
            d = abs(g["distance"] - w["distance"]) / max(1.0, abs(w["distance"]))
            worst = max(worst, d)
            if d > TOL:
                return d, "%s distance: OGRE %r, expected %r" % (g["object"], g["distance"], w["distance"])
    return worst, None


def main():
    verbose = "-v" in sys.argv[1:]
    log_manager = Ogre.LogManager()
    log_manager.createLog("hecs-scene-oracle", True, False, True)
    root = Ogre.Root("", "", "")
    lib = ctypes.CDLL("libOgreMain.so.1.12.10")
    hbm = ctypes.create_string_buffer(1 << 16)
    lib._ZN4Ogre21HardwareBufferManagerC1Ev(hbm)
    Ogre.MaterialManager.getSingleton().initialise()
    with open(ref.CASES_FILE) as fh:
        cases = json.load(fh)["cases"]
    sms = []
    scenes = {}
    failures = 0
    known = 0
    totals = {}
    worst_distance = 0.0
    for k, case in enumerate(cases):
        if case["file"] not in scenes:
            sm = root.createSceneManager()  # one scene manager per scene file
            sms.append(sm)
            scenes[case["file"]] = (sm, OgreScene(sm, os.path.join(ORACLE, case["file"]), len(scenes)))
        sm, os_ = scenes[case["file"]]
        with open(os.path.join(ref.EXPECTED_DIR, case["name"] + ".json")) as fh:
            expected = json.load(fh)
        if case["command"] == "sample":
            worst, problems = compare_sample(os_, expected)
            for key, v in worst.items():
                totals[key] = max(totals.get(key, 0.0), v)
            status = "ok" if not problems else "FAIL"
            print("%-42s %s  %s" % (case["name"], status,
                                    ", ".join("%s %.1e" % kv for kv in worst.items())))
            for p in problems[:10]:
                print("    " + p)
            failures += bool(problems)
        else:
            got = ogre_hits(sm, os_, [case["command"], case["file"]] + case["args"], k)
            d, problem = compare_hits(got, expected)
            if problem is None:
                worst_distance = max(worst_distance, d)
                print("%-42s ok    %d hits%s" % (case["name"], len(got),
                                                 ", distances %.1e" % d if d else ""))
            elif case["name"] in KNOWN:
                known += 1
                print("%-42s KNOWN %s (%s)" % (case["name"], problem, KNOWN[case["name"]]))
            else:
                failures += 1
                print("%-42s FAIL  %s" % (case["name"], problem))
    print("OGRE cross-check: %d cases, %d failed, %d known differences; largest relative "
          "differences: %s, ray distances %.1e"
          % (len(cases), failures, known, ", ".join("%s %.1e" % kv for kv in totals.items()),
             worst_distance))
    sys.stdout.flush()
    return 1 if failures else 0, (log_manager, root, sms, scenes, hbm)


if __name__ == "__main__":
    code = 2
    try:
        code, keep = main()
    except BaseException:  # noqa: BLE001 - leave without OGRE's teardown
        import traceback
        traceback.print_exc()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
