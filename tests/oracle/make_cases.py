#!/usr/bin/env python3
"""Writes the hand-made oracle inputs in cases/ and the case listings
cases.json (golden cases) and differences.json (cases where an oracle
knowingly disagrees with docs/SEMANTICS.md, kept apart so no test compares
against them). Plain Python 3, no dependencies; deterministic.

    python3 tests/oracle/make_cases.py

Then `python3 tests/oracle/run.py` runs the oracles and writes expected/.
"""

import base64
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
CASES = os.path.join(HERE, "cases")


def r8(x):
    x = round(x, 8)
    return 0.0 if x == 0 else x


def aa(axis, deg):
    """unit quaternion [x, y, z, w] for a rotation of deg degrees about axis"""
    n = math.sqrt(sum(c * c for c in axis))
    h = math.radians(deg) / 2
    s = math.sin(h)
    return [r8(axis[0] / n * s), r8(axis[1] / n * s), r8(axis[2] / n * s), r8(math.cos(h))]


def neg(q):
    return [-c if c != 0 else 0.0 for c in q]


def write_json(name, doc):
    with open(os.path.join(CASES, name), "w") as fh:
        json.dump(doc, fh, indent=2)
        fh.write("\n")


# ============================================================ OGRE scene files

X, Y, Z = [1, 0, 0], [0, 1, 0], [0, 0, 1]

HIERARCHY = [
    # listed child-first on purpose: a parent may come later in the file
    {"name": "hand", "parent": "arm", "translation": [1, 0.5, -0.25], "rotation": aa(X, 60), "scale": [0.5, 0.5, 2]},
    {"name": "base", "parent": None, "translation": [1, 2, 3], "rotation": aa(Y, 30), "scale": [2, 1, 1]},
    {"name": "arm", "parent": "base", "translation": [0, 1.5, 0.5], "rotation": aa(Z, 45), "scale": [1, 2, 0.5]},
    {"name": "free", "parent": "base", "translation": [0.5, 0, 1], "rotation": aa(X, 90), "scale": [1, 1, 3],
     "inherit_orientation": False},
    {"name": "flat", "parent": "arm", "translation": [0, 1, 0], "rotation": aa([1, 2, 3], 95), "scale": [0.5, 1, 1.5],
     "inherit_scale": False},
    {"name": "loose", "parent": "flat", "translation": [0.25, 0.25, 0.25], "inherit_orientation": False,
     "inherit_scale": False},
    {"name": "static"},
    {"name": "tip", "parent": "hand", "translation": [0, 0, 1]},
]


def hierarchy_tracks(closed):
    base_last = ({"time": 2.0, "translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1]} if closed else
                 {"time": 2.0, "translation": [0.25, -0.5, 0.5], "rotation": aa(Z, 60), "scale": [1.25, 1, 1]})
    return [
        {"node": "base", "keyframes": [
            {"time": 0.0, "translation": [0, 0, 0], "rotation": [0, 0, 0, 1], "scale": [1, 1, 1]},
            {"time": 0.5, "translation": [1, 0.5, -1], "rotation": aa(Y, 90), "scale": [1.5, 1, 0.5]},
            {"time": 1.25, "translation": [-0.5, 2, 0.25], "rotation": aa([1, 1, 0], 120), "scale": [0.5, 2, 1]},
            base_last,
        ]},
        # first key after 0; keys leave fields out; the 0.5 -> 1.0 rotations
        # have a negative dot product (shortest path matters)
        {"node": "arm", "keyframes": [
            {"time": 0.5, "translation": [0.5, 0, 0], "rotation": aa(Z, 90)},
            {"time": 1.0, "rotation": neg(aa(Z, 45)), "scale": [2, 1, 1]},
            {"time": 2.0, "translation": [0, -1, 0.5], "rotation": aa(X, 150), "scale": [1, 0.5, 1]},
        ]},
        # two keys 170 degrees apart: nlerp and slerp differ a lot
        {"node": "hand", "keyframes": [
            {"time": 0.0, "rotation": aa(Y, -20)},
            {"time": 2.0, "translation": [0, 0, 2], "rotation": aa(Y, 150), "scale": [2, 2, 2]},
        ]},
        # a single key: constant
        {"node": "free", "keyframes": [
            {"time": 1.0, "translation": [0, 1, 0], "rotation": aa(X, 30), "scale": [1, 2, 1]},
        ]},
        # all fields missing in one key, one field in the others
        {"node": "loose", "keyframes": [
            {"time": 0.0},
            {"time": 1.0, "scale": [3, 1, 1]},
            {"time": 2.0, "translation": [1, 1, 1]},
        ]},
    ]


def interpolation_scene():
    anims = []
    for interp, closed, label in [("step", True, "step"), ("linear", True, "linear"),
                                  ("spline", True, "spline_closed"), ("spline", False, "spline_open")]:
        for rim, rl in [("linear", "nlerp"), ("spherical", "slerp")]:
            anims.append({"name": "%s_%s" % (label, rl), "length": 2.0, "interpolation": interp,
                          "rotation_interpolation": rim, "mode": "relative", "tracks": hierarchy_tracks(closed)})
    return {"nodes": HIERARCHY, "animations": anims}


CAMERA = {
    "nodes": [{"name": "camera"}],
    "animations": [{
        "name": "CameraTrack", "length": 10.0, "interpolation": "spline", "rotation_interpolation": "linear",
        "mode": "relative",
        "tracks": [{"node": "camera", "keyframes": [
            {"time": 0.0, "translation": [200, 0, 0]},
            {"time": 2.5, "translation": [0, -50, 100]},
            {"time": 5.0, "translation": [-500, 100, 0]},
            {"time": 7.5, "translation": [0, 200, -300]},
            {"time": 10.0, "translation": [200, 0, 0]},
        ]}],
    }],
}

# the camera track with a spun, offset camera under a parent, and rotation
# keys that form a closed squad spline
CAMERA_RIG = {
    "nodes": [
        {"name": "rig", "translation": [0, 10, 0], "rotation": aa(Y, 45), "scale": [2, 2, 2]},
        {"name": "camera", "parent": "rig", "translation": [0, 0, 5], "rotation": aa(X, -10)},
    ],
    "animations": [{
        "name": "CameraRig", "length": 10.0, "interpolation": "spline", "rotation_interpolation": "spherical",
        "mode": "relative",
        "tracks": [{"node": "camera", "keyframes": [
            {"time": 0.0, "translation": [200, 0, 0], "rotation": [0, 0, 0, 1]},
            {"time": 2.5, "translation": [0, -50, 100], "rotation": aa(Y, 90)},
            {"time": 5.0, "translation": [-500, 100, 0], "rotation": aa([1, 1, 1], 160)},
            {"time": 7.5, "translation": [0, 200, -300], "rotation": aa(X, -70)},
            {"time": 10.0, "translation": [200, 0, 0], "rotation": [0, 0, 0, 1]},
        ]}],
    }],
}

# The last key (t=1) comes before the clip's end (L=2): OGRE's
# AnimationTrack::getKeyFramesAtTime interpolates from it back towards the
# first key as if that came again at L + first (the "wrap" after-last-key
# rule, the default of a relative clip; docs/SEMANTICS.md §5).
LAST_KEY_BEFORE_LENGTH = {
    "nodes": [{"name": "n"}],
    "animations": [{
        "name": "short", "length": 2.0, "interpolation": "linear", "rotation_interpolation": "linear",
        "mode": "relative",
        "tracks": [{"node": "n", "keyframes": [
            {"time": 0.0, "translation": [0, 0, 0], "scale": [1, 1, 1]},
            {"time": 1.0, "translation": [4, 0, 0], "rotation": aa(Z, 90), "scale": [3, 1, 1]},
        ]}],
    }],
}


# ------------------------------------------------ the after-last-key rule
#
# Every track's last key comes before the clip's end (L = 2); the scene:
# a 4-level hierarchy (root `body` -> `arm` -> `hand` -> `tip`, all
# rotated and non-uniformly scaled, a child listed before its parent) and
# a root `probe` with the rule's worked example.

AFTER_LAST_NODES = [
    {"name": "probe"},
    {"name": "arm", "parent": "body", "translation": [0, 1.5, 0.5], "rotation": aa(Z, 45), "scale": [1, 0.5, 2]},
    {"name": "body", "translation": [1, 0, -1], "rotation": aa(Y, 30), "scale": [2, 1, 0.5]},
    {"name": "hand", "parent": "arm", "translation": [0.5, 0, 1], "rotation": aa(X, -30), "scale": [0.5, 1, 1.5]},
    {"name": "tip", "parent": "hand", "translation": [0, 0, 1], "rotation": aa([1, 1, 0], 20), "scale": [1, 2, 1]},
]

AFTER_LAST_TRACKS = [
    # keys at 0 (0) and 1 ((2,0,0)), translation only: wrap gives (1,0,0) at
    # t = 1.5, and (0,0,0) at t = L with --no-loop
    {"node": "probe", "keyframes": [
        {"time": 0.0, "translation": [0, 0, 0]},
        {"time": 1.0, "translation": [2, 0, 0]},
    ]},
    # last key at 1.25; its rotation and the first key's have a negative dot
    # product, so the wrap segment 1.25 -> 2 takes the shortest path to -first
    {"node": "body", "keyframes": [
        {"time": 0.0, "translation": [0, 0, 0], "rotation": aa(X, 40), "scale": [1, 1, 1]},
        {"time": 0.5, "translation": [1, 0.5, -1], "rotation": aa(Y, 90), "scale": [1.5, 1, 0.5]},
        {"time": 1.25, "translation": [-0.5, 2, 0.25], "rotation": neg(aa([0, 1, 1], 110)), "scale": [0.5, 2, 1]},
    ]},
    # first key after 0 (the wrap segment 1.6 -> L + 0.4 = 2.4, half done at
    # t = L); keys leave fields out
    {"node": "arm", "keyframes": [
        {"time": 0.4, "translation": [0.5, 0, 0], "rotation": aa(Z, 90)},
        {"time": 1.0, "scale": [2, 1, 1]},
        {"time": 1.6, "translation": [0, -1, 0.5], "rotation": aa(X, 150), "scale": [1, 0.5, 1]},
    ]},
    # a single key: constant
    {"node": "hand", "keyframes": [
        {"time": 0.7, "translation": [0, 1, 0], "rotation": aa(Y, 50), "scale": [1, 2, 1]},
    ]},
    # last and first rotations 170 degrees apart across the wrap 1.8 -> 2:
    # nlerp and slerp differ a lot
    {"node": "tip", "keyframes": [
        {"time": 0.0, "rotation": aa(Y, -20)},
        {"time": 1.8, "translation": [0, 0, 2], "rotation": aa(Y, 150), "scale": [2, 2, 2]},
    ]},
]


def after_last_key_scene():
    def clip(name, interp, rim, rule=None):
        c = {"name": name, "length": 2.0, "interpolation": interp, "rotation_interpolation": rim,
             "mode": "relative"}
        if rule is not None:
            c["after_last_key"] = rule
        c["tracks"] = AFTER_LAST_TRACKS
        return c

    return {"nodes": AFTER_LAST_NODES, "animations": [
        clip("linear_nlerp", "linear", "linear"),  # wrap by default (relative)
        clip("linear_slerp", "linear", "spherical", "wrap"),  # wrap, said explicitly
        clip("spline", "spline", "spherical"),  # wrap: IM_SPLINE holds the last key
        clip("step", "step", "linear"),  # wrap: step holds the last key
        clip("hold_slerp", "linear", "spherical", "hold"),
    ]}

# ============================================================ glTF files


class GltfBuilder:
    def __init__(self):
        self.bin = bytearray()
        self.j = {"asset": {"version": "2.0", "generator": "hecs-scene tests/oracle/make_cases.py"},
                  "buffers": [], "bufferViews": [], "accessors": [], "animations": []}

    def accessor(self, rows, type_, minmax=False):
        while len(self.bin) % 4:
            self.bin.append(0)
        off = len(self.bin)
        flat = [float(x) for r in rows for x in (r if isinstance(r, (list, tuple)) else [r])]
        self.bin += struct.pack("<%df" % len(flat), *flat)
        self.j["bufferViews"].append({"buffer": 0, "byteOffset": off, "byteLength": 4 * len(flat)})
        acc = {"bufferView": len(self.j["bufferViews"]) - 1, "componentType": 5126, "count": len(rows), "type": type_}
        if minmax:
            acc["min"] = [min(rows)]
            acc["max"] = [max(rows)]
        self.j["accessors"].append(acc)
        return len(self.j["accessors"]) - 1

    def animation(self, name, channels):
        anim = {"name": name, "channels": [], "samplers": []}
        for node, path, interp, times, values in channels:
            typ = {"translation": "VEC3", "scale": "VEC3", "rotation": "VEC4"}[path]
            if interp == "CUBICSPLINE":
                values = [v for triple in values for v in triple]  # in, value, out
            anim["samplers"].append({"input": self.accessor(times, "SCALAR", True),
                                     "output": self.accessor(values, typ), "interpolation": interp})
            anim["channels"].append({"sampler": len(anim["samplers"]) - 1, "target": {"node": node, "path": path}})
        self.j["animations"].append(anim)

    def finish(self):
        self.j["buffers"] = [{"byteLength": len(self.bin),
                              "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(self.bin)).decode()}]
        return self.j


def mat_trs(p, q, s):
    x, y, z, w = q
    r = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m = []
    for c in range(3):
        m += [r8(r[0][c] * s[c]), r8(r[1][c] * s[c]), r8(r[2][c] * s[c]), 0.0]
    return m + [p[0], p[1], p[2], 1.0]


def channels_gltf():
    b = GltfBuilder()
    # No node with a non-uniform (derived) scale has a rotated child:
    # "mover" is non-uniformly scaled, its child "marker" never rotates.
    b.j["nodes"] = [
        {"name": "root", "translation": [0, 1, 0], "rotation": aa(Y, 90), "scale": [2, 2, 2], "children": [1, 3]},
        {"name": "mover", "translation": [1, 0, 0], "rotation": aa(X, 30), "scale": [1, 0.5, 2], "children": [2]},
        {"name": "marker", "translation": [0, 1, 0]},
        {"matrix": mat_trs([0, 0, -1], aa(Z, 90), [0.5, 0.5, 0.5]), "children": [4]},  # unnamed, matrix
        {"name": "spinner"},
        {"name": "lonely", "translation": [-2, 0, 0]},
    ]
    b.j["scenes"] = [{"nodes": [0, 5]}]
    b.j["scene"] = 0

    mover_t = ([0, 0.5, 1.0, 2.0], [[1, 0, 0], [2, 1, 0], [0, 3, -1], [1, 0, 0]])
    mover_s = ([0.25, 1.75], [[1, 0.5, 2], [2, 1, 0.5]])  # first key after 0, last before the length
    spin_r = ([0, 0.75, 1.5, 2.0], [[0, 0, 0, 1], aa(Y, 120), neg(aa(X, 100)), aa(Z, -45)])  # 0.75->1.5: dot < 0
    root_r = ([0, 2.0], [aa(Y, 90), aa(Y, 200)])
    lonely_t = ([1.0], [[3, 3, 3]])  # one key: constant

    def lin(interp):
        return [(1, "translation", interp) + mover_t, (1, "scale", interp) + mover_s,
                (4, "rotation", interp) + spin_r, (0, "rotation", interp) + root_r,
                (5, "translation", interp) + lonely_t]

    b.animation("linear", lin("LINEAR"))
    b.animation("step", lin("STEP"))

    # CUBICSPLINE: (in-tangent, value, out-tangent) per key, uneven key spacing
    cubic = [
        (1, "translation", "CUBICSPLINE", [0, 0.5, 1.0, 2.0], [
            ([0, 0, 0], [1, 0, 0], [2, 4, 0]),
            ([1, 2, -1], [2, 1, 0], [-3, 1, 0.5]),
            ([0, 0, 0], [0, 3, -1], [1, -2, 2]),
            ([0.5, -1, 1], [1, 0, 0], [0, 0, 0]),
        ]),
        (4, "rotation", "CUBICSPLINE", [0, 0.75, 1.5, 2.0], [
            ([0, 0, 0, 0], [0, 0, 0, 1], [0, 1.0, 0, -0.2]),
            ([0.2, 0.5, 0, -0.4], aa(Y, 120), [0.3, 0.2, 0.1, 0]),
            ([0, 0, 0, 0], aa(X, 100), [-0.5, 0, 0.5, 0.1]),
            ([0.1, 0.1, -0.6, 0], aa(Z, -45), [0, 0, 0, 0]),
        ]),
        (0, "rotation", "CUBICSPLINE", [0, 2.0], [
            ([0, 0, 0, 0], aa(Y, 90), [0, 0.4, 0, -0.3]),
            ([0, 0.2, 0, 0.3], aa(Y, 200), [0, 0, 0, 0]),
        ]),
        (5, "scale", "CUBICSPLINE", [0, 0.4, 2.0], [
            ([0, 0, 0], [1, 1, 1], [2, 0, -1]),
            ([1, 1, 1], [2, 0.5, 1], [0, 0, 0]),
            ([0, 0.5, -0.5], [0.5, 1.5, 3], [0, 0, 0]),
        ]),
    ]
    b.animation("cubic", cubic)

    # one of each per channel
    b.animation("mixed", [
        (1, "translation", "STEP") + mover_t,
        (1, "scale", "LINEAR") + mover_s,
        cubic[1],
        (0, "rotation", "STEP") + root_r,
    ])
    return b.finish()


# ============================================================ listings

ASSETS = "../../assets/gltf"


def case(name, input_, oracle, times, animation=None, weight=None, no_loop=False, compare=None, note=None):
    c = {"name": name, "input": input_, "oracle": oracle, "expected": "expected/%s.json" % name}
    c["animation"] = animation  # null: no clip plays (rest pose)
    c["times"] = times
    c["weight"] = 1.0 if weight is None else weight  # "args" has --weight only when it was given
    c["no_loop"] = no_loop
    if compare is not None:
        c["compare"] = compare
    if note:
        c["note"] = note
    args = []
    if animation is not None:
        args += ["--animation", animation]
    args.append("--times=" + ",".join(repr(float(t)) for t in times))
    if weight is not None:
        args += ["--weight", repr(float(weight))]
    if no_loop:
        args.append("--no-loop")
    c["args"] = args
    return c


def fkey(x):
    """a float32 key time written so that it parses back to exactly that float32"""
    return float(repr(struct.unpack("f", struct.pack("f", x))[0]))


def main():
    os.makedirs(CASES, exist_ok=True)
    write_json("ogre_interpolation.json", interpolation_scene())
    write_json("ogre_camera_track.json", CAMERA)
    write_json("ogre_camera_rig.json", CAMERA_RIG)
    write_json("ogre_last_key_before_length.json", LAST_KEY_BEFORE_LENGTH)
    write_json("ogre_after_last_key.json", after_last_key_scene())
    write_json("gltf_channels.gltf", channels_gltf())

    cases = []
    scene = "cases/ogre_interpolation.json"
    t_loop = [0.0, 0.25, 0.5, 0.8, 1.0, 1.25, 1.6, 1.9, 2.0, 2.3, 4.75, -0.5, -2.0, -3.1]
    t_clamp = [0.0, 0.3, 1.25, 1.9, 2.0, 2.3, 7.0, -0.5]
    cases.append(case("ogre_hierarchy_rest", scene, "ogre", [0.0],
                      note="no clip: derived transforms of a 4-level hierarchy, non-uniform scales, "
                           "inherit_orientation/inherit_scale false, parents listed after children"))
    for label in ["step", "linear", "spline_closed", "spline_open"]:
        for rl in ["nlerp", "slerp"]:
            anim = "%s_%s" % (label, rl)
            cases.append(case("ogre_%s" % anim, scene, "ogre", t_loop, anim))
    for anim in ["step_slerp", "linear_nlerp", "linear_slerp", "spline_closed_nlerp", "spline_open_slerp"]:
        cases.append(case("ogre_%s_w0.5" % anim, scene, "ogre", [0.0, 0.3, 0.8, 1.25, 1.6, 2.0, -0.5], anim, 0.5))
    for anim in ["linear_nlerp", "linear_slerp", "spline_closed_slerp"]:
        cases.append(case("ogre_%s_w0.25" % anim, scene, "ogre", [0.3, 0.8, 1.6], anim, 0.25,
                          note="weight 0.25 separates nlerp(w, I, dq) from slerp(w, I, dq)"))
    cases.append(case("ogre_linear_nlerp_w0", scene, "ogre", [0.3, 1.6], "linear_nlerp", 0.0))
    for anim in ["step_nlerp", "linear_slerp", "spline_closed_nlerp", "spline_open_slerp"]:
        cases.append(case("ogre_%s_noloop" % anim, scene, "ogre", t_clamp, anim, no_loop=True))
    t_cam = [0.0, 0.5, 1.25, 2.5, 3.0, 5.0, 6.25, 7.5, 9.0, 9.75, 10.0, 12.5, 25.5, -0.5, -7.5]
    cases.append(case("ogre_camera_track", "cases/ogre_camera_track.json", "ogre", t_cam, "CameraTrack",
                      note="OGRE's camera-track demo: closed IM_SPLINE; t=0.5 -> (190.4, -22.8, 36)"))
    cases.append(case("ogre_camera_track_noloop", "cases/ogre_camera_track.json", "ogre",
                      [0.0, 0.5, 9.75, 10.0, 12.5, -0.5], "CameraTrack", no_loop=True))
    cases.append(case("ogre_camera_track_w0.5", "cases/ogre_camera_track.json", "ogre",
                      [0.5, 3.0, 6.25], "CameraTrack", 0.5))
    cases.append(case("ogre_camera_rig", "cases/ogre_camera_rig.json", "ogre",
                      [0.0, 0.5, 1.25, 2.5, 3.75, 5.0, 6.0, 7.5, 8.75, 9.9, 10.0, 11.0, -1.0], "CameraRig",
                      note="closed translation and rotation (squad) splines on a child of a rotated, scaled parent"))

    # ---- the after-last-key rule (OGRE's wrap; hold emulated)
    cases.append(case("ogre_last_key_before_length", "cases/ogre_last_key_before_length.json", "ogre",
                      [0.5, 1.0, 1.25, 1.5, 1.75, 1.999], "short",
                      note="wrap: OGRE interpolates from the last key (t=1) back towards the first "
                           "(again at L + 0 = 2)"))
    alk = "cases/ogre_after_last_key.json"
    # clip time: before arm's first key, exact last keys (1.25 body, 1.6 arm,
    # 1.8 tip), inside the wrap segments, L, beyond L, negative
    t_w = [0.0, 0.2, 0.4, 0.7, 1.0, 1.25, 1.4, 1.5, 1.6, 1.75, 1.8, 1.85, 1.95, 1.999, 2.0, 2.3, 3.45, 5.25,
           5.9, -0.3, -2.0, -3.1]
    t_wc = [0.0, 0.2, 1.25, 1.5, 1.7, 1.95, 2.0, 2.5, 9.0, -0.5]
    t_ww = [0.2, 1.4, 1.7, 1.85, 1.95, 2.0, -0.2]
    for anim in ["linear_nlerp", "linear_slerp", "spline", "step"]:
        cases.append(case("ogre_wrap_%s" % anim, alk, "ogre", t_w, anim))
        cases.append(case("ogre_wrap_%s_noloop" % anim, alk, "ogre", t_wc, anim, no_loop=True,
                          note="at t = L a linear wrap clip ends on the first key's value when that key is at 0 "
                               "(probe, body, tip), part-way to it otherwise (arm)" if anim.startswith("linear")
                          else None))
    for anim in ["linear_nlerp", "linear_slerp"]:
        for w in [0.5, 0.25]:
            cases.append(case("ogre_wrap_%s_w%s" % (anim, w), alk, "ogre", t_ww, anim, w))
    hold_note = ("after_last_key: hold; OGRE has no hold, ogre/sample.py adds to every track whose last key is "
                 "before L a key at L equal to its last key")
    cases.append(case("ogre_hold_slerp", alk, "ogre", t_w, "hold_slerp", note=hold_note))
    cases.append(case("ogre_hold_slerp_noloop", alk, "ogre", t_wc, "hold_slerp", no_loop=True, note=hold_note))

    # ---- three.js
    fox = ASSETS + "/Fox.glb"
    L = {"Survey": fkey(3.4166667461395264), "Walk": fkey(0.7083333134651184), "Run": fkey(1.1583333015441895)}
    k1, k5 = fkey(1 / 24), fkey(5 / 24)
    cases.append(case("threejs_fox_rest", fox, "threejs", [0.0]))
    cases.append(case("threejs_fox_survey", fox, "threejs",
                      [0.0, k1, 0.1, 0.5, 1.0, 1.7, 2.345, L["Survey"], 3.5, 10.0, -0.25, -4.0], "Survey"))
    cases.append(case("threejs_fox_walk", fox, "threejs",
                      [0.0, k1, 0.03, k5, 0.3, 0.5, 0.69, L["Walk"], 0.75, 2.0, -0.1, -0.7083333134651184], "Walk"))
    cases.append(case("threejs_fox_run", fox, "threejs",
                      [0.0, k5, 0.05, 0.5, 1.0, 1.1, L["Run"], 1.3, 5.0, -0.5], "Run"))
    cases.append(case("threejs_fox_walk_noloop", fox, "threejs", [0.0, 0.3, L["Walk"], 0.75, 2.0, -0.1], "Walk",
                      no_loop=True))
    cases.append(case("threejs_fox_run_w0.5", fox, "threejs", [0.0, 0.5, 1.0], "Run", 0.5))
    cases.append(case("threejs_fox_index1", fox, "threejs", [0.0, 0.25, 0.5], "1",
                      note="animation given by index (1 = Walk)"))
    box = ASSETS + "/BoxAnimated.gltf"
    Lb = fkey(3.708329916000366)
    cases.append(case("threejs_box_animated", box, "threejs",
                      [0.0, 0.5, 1.0, 1.25, 1.3, 1.875, 2.0, 2.5, 3.0, Lb, 4.5, -1.0], "0"))
    cases.append(case("threejs_box_animated_noloop", box, "threejs", [0.0, 1.3, 3.0, Lb, 4.5, -1.0], "0",
                      no_loop=True))
    cases.append(case("threejs_box_animated_w0.5", box, "threejs", [0.5, 1.875, 3.0], "0", 0.5))
    tri = ASSETS + "/AnimatedTriangle.gltf"
    tri_note = ("the asset's rotation keys are not unit (|q| = 0.99985) and three.js keeps them so: its local "
                "rotations are right after normalisation, its world scale/matrix carry the |q|^2 factor "
                "(world scale 0.99970 at t=0.25) where SEMANTICS normalises; compare local TRS only, "
                "rotations normalised")
    cases.append(case("threejs_animated_triangle", tri, "threejs",
                      [0.0, 0.1, 0.25, 0.3, 0.5, 0.6, 0.75, 0.9, 1.0, 1.5, -0.25], "0", compare="local",
                      note=tri_note))
    cases.append(case("threejs_animated_triangle_noloop", tri, "threejs", [0.3, 1.0, 1.5, -0.25], "0", no_loop=True,
                      compare="local", note=tri_note))
    ch = "cases/gltf_channels.gltf"
    t_g = [0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 1.0, 1.3, 1.5, 1.75, 1.8, 2.0, 2.6, 5.0, -0.4, -2.0]
    cases.append(case("threejs_channels_rest", ch, "threejs", [0.0],
                      note="rest pose; node 3 is unnamed and has a matrix"))
    for anim in ["linear", "step", "cubic", "mixed"]:
        cases.append(case("threejs_channels_%s" % anim, ch, "threejs", t_g, anim))
    for anim in ["linear", "step", "cubic"]:
        cases.append(case("threejs_channels_%s_w0.5" % anim, ch, "threejs", [0.1, 0.6, 1.3, 1.8], anim, 0.5,
                          note="three.js blends with the original pose, i.e. absolute mode"))
    for anim in ["linear", "cubic"]:
        cases.append(case("threejs_channels_%s_noloop" % anim, ch, "threejs",
                          [0.0, 0.6, 1.8, 2.0, 2.6, 5.0, -0.4], anim, no_loop=True))

    with open(os.path.join(HERE, "cases.json"), "w") as fh:
        json.dump({"about": "Golden cases: run `hecs-scene sample INPUT [--animation A] [--times=T,...] "
                            "[--weight W] [--no-loop]` (paths relative to tests/oracle/) and compare with "
                            "`expected`; compare = \"local\" means only local TRS is comparable. "
                            "World rotations from three.js come from matrixWorld.decompose, so compare "
                            "rotations up to sign.",
                   "cases": cases}, fh, indent=2)
        fh.write("\n")

    diffs = [
        case("threejs_channels_linear_w0.25", ch, "threejs", [0.6, 1.3, 1.8], "linear", 0.25,
             note="three.js blends rotations with the rest pose by slerp (PropertyMixer._slerp); "
                  "SEMANTICS absolute mode uses nlerp"),
    ]
    for d in diffs:
        d["expected"] = "expected/differences/%s.json" % d["name"]
    with open(os.path.join(HERE, "differences.json"), "w") as fh:
        json.dump({"about": "Cases where the oracle knowingly disagrees with docs/SEMANTICS.md; not golden data.",
                   "cases": diffs}, fh, indent=2)
        fh.write("\n")
    print("%d golden cases, %d difference cases" % (len(cases), len(diffs)))


if __name__ == "__main__":
    main()
