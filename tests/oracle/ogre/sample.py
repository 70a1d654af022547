#!/usr/bin/python3
"""OGRE 1.12 oracle for hecs-scene scene files.

Usage (Debian's python3-ogre-1.12, so /usr/bin/python3, not a pyenv python):

    /usr/bin/python3 tests/oracle/ogre/sample.py FILE.json \
        [--animation NAME|INDEX] [--times=T1,T2,...] [--weight W] [--no-loop]

Builds the scene file's node hierarchy as OGRE SceneNodes under the scene
manager's root scene node (setPosition / setOrientation / setScale,
setInheritOrientation / setInheritScale, setInitialState), builds the chosen
animation as an Ogre::Animation with one NodeAnimationTrack of
TransformKeyFrames per track, creates an AnimationState (setLoop,
setWeight, setEnabled) and for every time calls setTimePosition(t),
SceneManager::_applySceneAnimations() (reset every tracked node to its
initial state, then Animation::apply with the state's weight) and
root->_update(true, false). It prints one JSON document on stdout in the
format of `hecs-scene sample`.

OGRE 1.12 has no step interpolation (only IM_LINEAR and IM_SPLINE). For
"interpolation": "step" the script builds the animation with IM_LINEAR and,
after letting the AnimationState wrap/clamp the time, evaluates every track
at the time of its own last key <= t (its first key when t is before it):
OGRE then returns that key's value exactly (its interpolation parameter is
0), and OGRE's NodeAnimationTrack::applyToNode applies it with the weight.
The key lookup of that emulation is the script's, the rest is OGRE's.

After its last key, when that key comes before the clip's length L, an
OGRE track wraps: AnimationTrack::getKeyFramesAtTime interpolates from the
last key towards the first key as if it came again at L + first (IM_LINEAR;
IM_SPLINE returns the last key, and so does the step emulation above).
That is the "wrap" after-last-key rule of docs/SEMANTICS.md section 5, the
default of a relative clip, and the script leaves it to OGRE. OGRE has no
"hold" rule: for an animation with "after_last_key": "hold" (linear or step
only; spline is refused) the script adds to every track whose last key is
before L one more TransformKeyFrame at time L with the last key's
translation, rotation and scale, so OGRE interpolates between two equal keys
from the last key to L. That extra key is the script's, the rest is OGRE's.

No window, render system or plugin is needed: Ogre::Root is created with no
plugins file and no config file, and the default scene manager factory is
built into OgreMain.
"""

import argparse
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


def ogre_quat(xyzw):
    x, y, z, w = (float(c) for c in xyzw)
    return Ogre.Quaternion(w, x, y, z)  # OGRE's constructor takes (w, x, y, z)


def ogre_vec(v):
    return Ogre.Vector3(float(v[0]), float(v[1]), float(v[2]))


def full_transform_column_major(node):
    """_getFullTransform() (an Affine3, row-major 3x4 with an implied last
    row 0 0 0 1) read from its storage and transposed to column-major."""
    m = node._getFullTransform()
    p = ctypes.cast(int(m.this), ctypes.POINTER(ctypes.c_float))
    rows = [[p[r * 4 + c] for c in range(4)] for r in range(3)] + [[0.0, 0.0, 0.0, 1.0]]
    # sanity: the storage layout is the one we think (translation column)
    d = node._getDerivedPosition()
    assert (rows[0][3], rows[1][3], rows[2][3]) == (
        struct.unpack("f", struct.pack("f", d.x))[0],
        struct.unpack("f", struct.pack("f", d.y))[0],
        struct.unpack("f", struct.pack("f", d.z))[0],
    ), "unexpected Affine3 layout"
    return [f32(rows[r][c]) for c in range(4) for r in range(4)]


def dumps(doc):
    """JSON with 2-space indentation and number arrays kept on one line."""
    text = json.dumps(doc, indent=2)
    return re.sub(r"\[\s+([-0-9.eE+,\s]+?)\s+\]",
                  lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]", text)


def fail(msg):
    """Exit at once: letting Python tear the OGRE objects down in its own
    order after an error trips an assertion in OGRE's LogManager."""
    sys.stdout.flush()
    sys.stderr.write("sample.py: %s\n" % msg)
    sys.stderr.flush()
    os._exit(2)


NODE_KEYS = {"name", "parent", "translation", "rotation", "scale", "inherit_orientation", "inherit_scale"}
ANIM_KEYS = {"name", "length", "interpolation", "rotation_interpolation", "mode", "after_last_key",
             "tracks"}


def check_keys(obj, allowed, what):
    if not isinstance(obj, dict):
        fail("%s is not a JSON object (is this a hecs-scene scene file?)" % what)
    extra = set(obj) - allowed
    if extra:
        fail("%s has unknown fields %s (is this a hecs-scene scene file?)" % (what, sorted(extra)))


def parse_times(s):
    if s is None or s == "":
        return [0.0]
    return [float(t) for t in s.split(",") if t.strip() != ""]


INTERP = {"linear": Ogre.Animation.IM_LINEAR, "spline": Ogre.Animation.IM_SPLINE, "step": None}
ROT_INTERP = {"linear": Ogre.Animation.RIM_LINEAR, "spherical": Ogre.Animation.RIM_SPHERICAL}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--animation")
    ap.add_argument("--times")
    ap.add_argument("--weight", type=float, default=1.0)
    ap.add_argument("--no-loop", action="store_true")
    args = ap.parse_args()

    with open(args.file) as fh:
        scene = json.load(fh)
    times = parse_times(args.times)
    check_keys(scene, {"nodes", "animations"}, "the file")
    for nd in scene.get("nodes", []):
        check_keys(nd, NODE_KEYS, "a node")
    for ad in scene.get("animations", []):
        check_keys(ad, ANIM_KEYS, "an animation")
        for td in ad.get("tracks", []):
            check_keys(td, {"node", "keyframes"}, "a track")
            for kd in td.get("keyframes", []):
                check_keys(kd, {"time", "translation", "rotation", "scale"}, "a keyframe")

    # A log that writes nowhere (no ogre.log file, nothing on stdout/stderr).
    log_manager = Ogre.LogManager()
    log_manager.createLog("hecs-scene-oracle", True, False, True)
    root = Ogre.Root("", "", "")
    sm = root.createSceneManager()
    scene_root = sm.getRootSceneNode()

    node_defs = scene["nodes"]
    by_name = {}
    nodes = []
    for i, nd in enumerate(node_defs):
        n = sm.createSceneNode()
        nodes.append(n)
        name = nd.get("name")
        if name is not None:
            if name in by_name:
                fail("duplicate node name %r" % name)
            by_name[name] = i

    def node_ref(ref):
        if isinstance(ref, int):
            return ref
        if ref not in by_name:
            fail("unknown node %r" % ref)
        return by_name[ref]

    for i, nd in enumerate(node_defs):
        parent = nd.get("parent")
        (scene_root if parent is None else nodes[node_ref(parent)]).addChild(nodes[i])
    for i, nd in enumerate(node_defs):
        n = nodes[i]
        n.setPosition(ogre_vec(nd.get("translation", [0, 0, 0])))
        n.setOrientation(ogre_quat(nd.get("rotation", [0, 0, 0, 1])))
        n.setScale(ogre_vec(nd.get("scale", [1, 1, 1])))
        n.setInheritOrientation(bool(nd.get("inherit_orientation", True)))
        n.setInheritScale(bool(nd.get("inherit_scale", True)))
        n.setInitialState()

    state = None
    step_tracks = None
    if args.animation is not None:
        anims = scene.get("animations", [])
        idx = next((k for k, a in enumerate(anims) if a.get("name") == args.animation), None)
        if idx is None:
            try:
                idx = int(args.animation)
            except ValueError:
                fail("no animation %r" % args.animation)
        if not 0 <= idx < len(anims):
            fail("no animation %r" % args.animation)
        ad = anims[idx]
        mode = ad.get("mode", "relative")
        if mode != "relative":
            fail("OGRE only has the relative mode, not %r" % mode)
        interp = ad.get("interpolation", "linear")
        rot_interp = ad.get("rotation_interpolation", "linear")
        if interp not in INTERP:
            fail("unknown interpolation %r" % interp)
        if rot_interp not in ROT_INTERP:
            fail("unknown rotation_interpolation %r" % rot_interp)
        # the relative mode's default after-last-key rule is OGRE's own: wrap
        after_last_key = ad.get("after_last_key", "wrap")
        if after_last_key not in ("wrap", "hold"):
            fail("unknown after_last_key %r" % after_last_key)
        if after_last_key == "hold" and interp == "spline":
            fail("after_last_key \"hold\" is emulated for linear and step clips only, not spline")
        anim_name = "anim%d" % idx
        length = float(ad["length"])
        anim = sm.createAnimation(anim_name, length)
        anim.setInterpolationMode(INTERP[interp] if interp != "step" else Ogre.Animation.IM_LINEAR)
        anim.setRotationInterpolationMode(ROT_INTERP[rot_interp])
        step_tracks = [] if interp == "step" else None
        for handle, td in enumerate(ad.get("tracks", [])):
            node = nodes[node_ref(td["node"])]
            track = anim.createNodeTrack(handle, node)
            key_times = []
            for kd in td["keyframes"]:
                kf = track.createNodeKeyFrame(float(kd["time"]))
                kf.setTranslate(ogre_vec(kd.get("translation", [0, 0, 0])))
                kf.setRotation(ogre_quat(kd.get("rotation", [0, 0, 0, 1])))
                kf.setScale(ogre_vec(kd.get("scale", [1, 1, 1])))
                key_times.append(kf.getTime())
            kds = td["keyframes"]
            if after_last_key == "hold" and kds and max(key_times) < anim.getLength():
                # hold emulation (see the module docstring): a copy of the
                # last key at L
                kd = kds[max(range(len(kds)), key=lambda k: key_times[k])]
                kf = track.createNodeKeyFrame(length)
                kf.setTranslate(ogre_vec(kd.get("translation", [0, 0, 0])))
                kf.setRotation(ogre_quat(kd.get("rotation", [0, 0, 0, 1])))
                kf.setScale(ogre_vec(kd.get("scale", [1, 1, 1])))
                key_times.append(kf.getTime())
            if step_tracks is not None:
                step_tracks.append((track, node, key_times))
        state = sm.createAnimationState(anim_name)
        state.setLoop(not args.no_loop)
        state.setWeight(args.weight)
        state.setEnabled(True)

    samples = []
    for t in times:
        if state is not None:
            state.setTimePosition(t)
            if step_tracks is None:
                sm._applySceneAnimations()
            else:
                clip_t = state.getTimePosition()
                for _, node, _ in step_tracks:
                    node.resetToInitialState()
                for track, node, key_times in step_tracks:
                    k1 = key_times[0]
                    for kt in key_times:
                        if kt <= clip_t:
                            k1 = kt
                    track.applyToNode(node, Ogre.TimeIndex(k1), state.getWeight(), 1.0)
        scene_root._update(True, False)
        out_nodes = []
        for i, nd in enumerate(node_defs):
            n = nodes[i]
            out_nodes.append({
                "index": i,
                "name": nd.get("name"),
                "local": {
                    "translation": vec3(n.getPosition()),
                    "rotation": quat(n.getOrientation()),
                    "scale": vec3(n.getScale()),
                },
                "world": {
                    "translation": vec3(n._getDerivedPosition()),
                    "rotation": quat(n._getDerivedOrientation()),
                    "scale": vec3(n._getDerivedScale()),
                    "matrix": full_transform_column_major(n),
                },
            })
        samples.append({"time": t, "nodes": out_nodes})

    version = "%d.%d.%d%s" % (Ogre.OGRE_VERSION_MAJOR, Ogre.OGRE_VERSION_MINOR,
                              Ogre.OGRE_VERSION_PATCH, Ogre.OGRE_VERSION_SUFFIX)
    try:
        pkg = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-ogre-1.12"],
                             capture_output=True, text=True).stdout.strip() or None
    except OSError:
        pkg = None
    doc = {
        "oracle": {"tool": "OGRE", "version": version, "codename": Ogre.OGRE_VERSION_NAME,
                   "package": "python3-ogre-1.12 " + pkg if pkg else None},
        "samples": samples,
    }
    sys.stdout.write(dumps(doc) + "\n")
    sys.stdout.flush()

    # Tear down in order: the Root before the LogManager it logs to.
    del state, step_tracks, nodes, scene_root, sm
    del root
    del log_manager


if __name__ == "__main__":
    try:
        main()
    except SystemExit:
        raise
    except BaseException:  # noqa: BLE001 - see fail()
        import traceback
        traceback.print_exc()
        fail("failed")
