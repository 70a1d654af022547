#!/usr/bin/python3
"""OGRE 1.12 worked values for two node-operation tables of the Rust tests.

Usage (Debian's python3-ogre-1.12, so /usr/bin/python3, not a pyenv python):

    /usr/bin/python3 tests/oracle/ogre/node_ops.py

Prints, computed by OGRE (values are OGRE's float32 `Real`s, printed as the
shortest decimal that round-trips to the same float32):

(a) `OGRE_FIXED_AXIS_YAW` of tests/tests/graph_node_ops.rs: the hierarchy
    g -> p -> n as SceneNodes (setPosition / setOrientation / setScale),
      g: position (3, -1, 2), 0.9 rad about normalise(1, 2, -1), scale (2, 0.5, 1.5)
      p: position (-1, 2, 0.5), 70 degrees about +Y, scale (1, 3, 0.75)
      n: position (0.5, -1.5, 2), -1.1 rad about normalise(0, 1, 1), scale (0.5, 2, 1.25)
    with n.setInheritOrientation(flag) (inherit scale stays true), then
    n.setFixedYawAxis(True, axis) and n.yaw(Radian(0.4), space), for the
    axes (0, 1, 0) and normalise(1, 1, 0), both flags and TS_LOCAL /
    TS_PARENT / TS_WORLD; each row is n's local orientation (x, y, z, w)
    after the yaw. A fresh hierarchy is built for every row.
(b) `OGRE_ROTATION_TO` of tests/tests/graph_ogre_cases.rs:
    Vector3(a).getRotationTo(Vector3(b)) (default fallback axis, i.e.
    OGRE's own half-turn axis for opposite vectors) as (x, y, z, w).

Like ogre/sample.py it runs headless (Ogre.Root("", "", ""), no plugins or
render system) with a LogManager whose default log writes nowhere, created
first. Everything is printed and flushed, then the script leaves with
os._exit(0): python-ogre can abort while the interpreter tears its objects
down at exit.
"""

import math
import os
import struct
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


def fmt_vals(vals):
    return "[" + ", ".join(repr(f32(x)) for x in vals) + "]"


def xyzw(q):
    return [q.x, q.y, q.z, q.w]


def axis_angle(axis, radians):
    a = Ogre.Vector3(*[float(c) for c in axis])
    a.normalise()
    return Ogre.Quaternion(Ogre.Radian(radians), a)


def hierarchy(sm, inherit_orientation):
    g = sm.getRootSceneNode().createChildSceneNode()
    p = g.createChildSceneNode()
    n = p.createChildSceneNode()
    for node, pos, rot, scale in [
        (g, (3, -1, 2), axis_angle((1, 2, -1), 0.9), (2, 0.5, 1.5)),
        (p, (-1, 2, 0.5), axis_angle((0, 1, 0), math.radians(70.0)), (1, 3, 0.75)),
        (n, (0.5, -1.5, 2), axis_angle((0, 1, 1), -1.1), (0.5, 2, 1.25)),
    ]:
        node.setPosition(Ogre.Vector3(*[float(c) for c in pos]))
        node.setOrientation(rot)
        node.setScale(Ogre.Vector3(*[float(c) for c in scale]))
    n.setInheritOrientation(inherit_orientation)
    return g, p, n


SPACES = [("TS_LOCAL", "Local"), ("TS_PARENT", "Parent"), ("TS_WORLD", "World")]

ROTATION_TO = [
    ((1, 0, 0), (-1, 0, 0)),
    ((0, 0, -1), (0, 0, 1)),
    ((0, 1, 0), (0, -1, 0)),
    ((1, 2, 3), (-1, -2, -3)),
    ((3, 0.5, -2), (-6, -1, 4)),
    ((1, 0, 0), (0, 1, 0)),
    ((2, -1, 0.5), (0.3, 4, -2)),
    ((0, 0, 1), (0, 0, 1)),
    ((0.001, 0, -1), (-0.001, 0, 1)),
]


def main():
    out = sys.stdout
    log_manager = Ogre.LogManager()
    log_manager.createLog("hecs-scene-oracle", True, False, True)
    root = Ogre.Root("", "", "")
    sm = root.createSceneManager()

    version = "%d.%d.%d%s" % (Ogre.OGRE_VERSION_MAJOR, Ogre.OGRE_VERSION_MINOR,
                              Ogre.OGRE_VERSION_PATCH, Ogre.OGRE_VERSION_SUFFIX)
    out.write("# OGRE %s \"%s\"\n" % (version, Ogre.OGRE_VERSION_NAME))

    out.write("\n# (a) OGRE_FIXED_AXIS_YAW: n.setFixedYawAxis(True, axis); n.yaw(Radian(0.4), space);\n"
              "#     n.getOrientation() as (x, y, z, w); axis as given (OGRE gets it normalised)\n")
    out.write("# axis, inherit_orientation, space, local orientation\n")
    for axis in [(0, 1, 0), (1, 1, 0)]:
        for inherit in [True, False]:
            for space, rust in SPACES:
                _, _, n = hierarchy(sm, inherit)
                a = Ogre.Vector3(*[float(c) for c in axis])
                a.normalise()
                n.setFixedYawAxis(True, a)
                n.yaw(Ogre.Radian(0.4), getattr(Ogre.Node, space))
                out.write("%s, %s, %s (%s), %s\n" % (fmt_vals(axis), "true" if inherit else "false", rust, space,
                                                     fmt_vals(xyzw(n.getOrientation()))))

    out.write("\n# (b) OGRE_ROTATION_TO: Vector3(a).getRotationTo(Vector3(b)) as (x, y, z, w)\n")
    out.write("# a, b, rotation\n")
    for a, b in ROTATION_TO:
        q = Ogre.Vector3(*[float(c) for c in a]).getRotationTo(Ogre.Vector3(*[float(c) for c in b]))
        out.write("%s, %s, %s\n" % (fmt_vals(a), fmt_vals(b), fmt_vals(xyzw(q))))
    out.flush()
    # handed back so that nothing is torn down before os._exit (freeing the
    # LogManager before the Root trips an assertion in OGRE)
    return log_manager, root, sm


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
