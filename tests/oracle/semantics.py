#!/usr/bin/env python3
"""An independent, double-precision reading of the repository's contract,
docs/SEMANTICS.md, used only to cross-check the oracle data in expected/
against it. Plain Python 3, no dependencies.

    python3 tests/oracle/semantics.py            # check every case in cases.json
    python3 tests/oracle/semantics.py -v         # and print the worst value per case
    python3 tests/oracle/semantics.py --differences   # the same for differences.json

It implements: scene files (relative mode, OGRE's model) and glTF files
(absolute mode), §2 derived transforms (T·R·S, no shear), §5 key lookup,
step / linear (nlerp or slerp) / spline (Catmull-Rom by index, squad) /
cubic (glTF CUBICSPLINE), the after-last-key rule (§5: "wrap", the default
of relative clips, or "hold", the default of absolute ones and glTF's),
playback-state time wrapping and weights.
Quaternions are [x, y, z, w]; comparisons of rotations are sign-invariant.
"""

import base64
import json
import math
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))

# ---------------------------------------------------------------- math


def f32(x):
    return struct.unpack("f", struct.pack("f", float(x)))[0]


def v_add(a, b):
    return [a[i] + b[i] for i in range(len(a))]


def v_sub(a, b):
    return [a[i] - b[i] for i in range(len(a))]


def v_scale(a, k):
    return [x * k for x in a]


def v_mul(a, b):
    return [a[i] * b[i] for i in range(len(a))]


def v_lerp(a, b, t):
    return [a[i] + (b[i] - a[i]) * t for i in range(len(a))]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(len(a)))


def q_norm(q):
    n = math.sqrt(dot(q, q))
    return [c / n for c in q]


def q_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]


def q_conj(q):
    return [-q[0], -q[1], -q[2], q[3]]


def q_inv(q):
    n = dot(q, q)
    return [-q[0] / n, -q[1] / n, -q[2] / n, q[3] / n]


def q_rot(q, v):
    r = q_mul(q_mul(q, [v[0], v[1], v[2], 0.0]), q_conj(q))
    return r[:3]


IDENT = [0.0, 0.0, 0.0, 1.0]


def nlerp(t, a, b, shortest=True):
    if shortest and dot(a, b) < 0:
        b = [-c for c in b]
    return q_norm([a[i] + (b[i] - a[i]) * t for i in range(4)])


def slerp(t, a, b, shortest=True):
    c = dot(a, b)
    if shortest and c < 0:
        c = -c
        b = [-x for x in b]
    if abs(c) < 1 - 1e-3:
        s = math.sqrt(1 - c * c)
        ang = math.atan2(s, c)
        k0 = math.sin((1 - t) * ang) / s
        k1 = math.sin(t * ang) / s
        return [k0 * a[i] + k1 * b[i] for i in range(4)]
    return q_norm([(1 - t) * a[i] + t * b[i] for i in range(4)])


def q_log(q):
    x, y, z, w = q
    if abs(w) < 1.0:
        ang = math.acos(w)
        s = math.sin(ang)
        if abs(s) > 1e-12:
            k = ang / s
            return [x * k, y * k, z * k, 0.0]
    return [x, y, z, 0.0]


def q_exp(q):
    x, y, z, _ = q
    ang = math.sqrt(x * x + y * y + z * z)
    s = math.sin(ang)
    if abs(s) > 1e-12:
        k = s / ang
        return [x * k, y * k, z * k, math.cos(ang)]
    return [x, y, z, math.cos(ang)]


def squad(u, p, a, b, q):
    return slerp(2 * u * (1 - u), slerp(u, p, q, True), slerp(u, a, b, False), False)


def mat_trs(p, q, s):
    """column-major 4x4 of T(p)·R(q)·S(s)"""
    x, y, z, w = q_norm(q)
    r = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    m = []
    for c in range(3):
        m += [r[0][c] * s[c], r[1][c] * s[c], r[2][c] * s[c], 0.0]
    m += [p[0], p[1], p[2], 1.0]
    return m


def decompose(m):
    """column-major 4x4 (no shear, positive determinant) -> (t, q, s)"""
    t = m[12:15]
    cols = [m[0:3], m[4:7], m[8:11]]
    s = [math.sqrt(dot(c, c)) for c in cols]
    det = (cols[0][0] * (cols[1][1] * cols[2][2] - cols[2][1] * cols[1][2])
           - cols[1][0] * (cols[0][1] * cols[2][2] - cols[2][1] * cols[0][2])
           + cols[2][0] * (cols[0][1] * cols[1][2] - cols[1][1] * cols[0][2]))
    if det < 0:
        s[0] = -s[0]
    r = [[cols[c][rr] / s[c] for c in range(3)] for rr in range(3)]  # r[row][col]
    tr = r[0][0] + r[1][1] + r[2][2]
    if tr > 0:
        k = 0.5 / math.sqrt(tr + 1.0)
        q = [(r[2][1] - r[1][2]) * k, (r[0][2] - r[2][0]) * k, (r[1][0] - r[0][1]) * k, 0.25 / k]
    elif r[0][0] > r[1][1] and r[0][0] > r[2][2]:
        k = 2.0 * math.sqrt(1.0 + r[0][0] - r[1][1] - r[2][2])
        q = [0.25 * k, (r[0][1] + r[1][0]) / k, (r[0][2] + r[2][0]) / k, (r[2][1] - r[1][2]) / k]
    elif r[1][1] > r[2][2]:
        k = 2.0 * math.sqrt(1.0 + r[1][1] - r[0][0] - r[2][2])
        q = [(r[0][1] + r[1][0]) / k, 0.25 * k, (r[1][2] + r[2][1]) / k, (r[0][2] - r[2][0]) / k]
    else:
        k = 2.0 * math.sqrt(1.0 + r[2][2] - r[0][0] - r[1][1])
        q = [(r[0][2] + r[2][0]) / k, (r[1][2] + r[2][1]) / k, 0.25 * k, (r[1][0] - r[0][1]) / k]
    return list(t), q_norm(q), s


# ---------------------------------------------------------------- channels


class Channel:
    """kind: 'vec' or 'quat'; interp: step | linear | spline | cubic;
    rot_mode: 'nlerp' | 'slerp' (linear rotations only).
    values: list of values (cubic: list of (in, v, out)).
    after_last: 'hold' | 'wrap', what a time after the last key reads (§5);
    length: the clip's length (used by 'wrap')."""

    def __init__(self, kind, interp, times, values, rot_mode="slerp", after_last="hold", length=0.0):
        self.kind, self.interp, self.times, self.values, self.rot_mode = kind, interp, times, values, rot_mode
        assert after_last in ("hold", "wrap"), after_last
        self.after_last, self.length = after_last, length
        if interp == "spline":
            self._build_spline()

    def _pts(self):
        return self.values

    def _build_spline(self):
        p = self.values
        n = len(p) - 1
        if n == 0:
            self.tangents = [None]
            return
        closed = n >= 1 and p[0] == p[n]
        if self.kind == "vec":
            tan = []
            for i in range(n + 1):
                if i == 0:
                    tan.append(v_scale(v_sub(p[1], p[n - 1]), 0.5) if closed else v_scale(v_sub(p[1], p[0]), 0.5))
                elif i == n:
                    tan.append(tan[0] if closed else v_scale(v_sub(p[n], p[n - 1]), 0.5))
                else:
                    tan.append(v_scale(v_sub(p[i + 1], p[i - 1]), 0.5))
            self.tangents = tan
        else:
            tan = []
            for i in range(n + 1):
                qi = p[i]
                inv = q_inv(qi)
                if i == 0:
                    nxt = p[1]
                    prv = p[n - 1] if closed else qi
                elif i == n:
                    nxt = p[1] if closed else qi
                    prv = p[n - 1]
                else:
                    nxt, prv = p[i + 1], p[i - 1]
                l1 = q_log(q_mul(inv, nxt))
                l2 = q_log(q_mul(inv, prv))
                pre = [-0.25 * (l1[k] + l2[k]) for k in range(4)]
                tan.append(q_mul(qi, q_exp(pre)))
            self.tangents = tan

    def value_at_key(self, i):
        v = self.values[i]
        if self.interp == "cubic":
            v = v[1]
        return list(v)

    def _linear(self, a, b, u):
        if self.kind == "vec":
            return v_lerp(a, b, u)
        return nlerp(u, a, b) if self.rot_mode == "nlerp" else slerp(u, a, b)

    def sample(self, t):
        ts = self.times
        n = len(ts)
        if n == 1 or t <= ts[0]:
            return self.value_at_key(0)
        if t >= ts[-1]:
            # After the last key. Hold: its value. Wrap: a linear channel
            # goes from it towards the first key, as if that came again at
            # length + first (u at most 1); step, spline and cubic channels
            # hold the last key under both rules.
            if self.after_last == "wrap" and self.interp == "linear" and t > ts[-1]:
                span = self.length + ts[0] - ts[-1]
                u = 1.0 if span <= 0 else min((t - ts[-1]) / span, 1.0)
                return self._linear(self.values[-1], self.values[0], u)
            return self.value_at_key(n - 1)
        i = max(k for k in range(n) if ts[k] <= t)
        u = (t - ts[i]) / (ts[i + 1] - ts[i])
        if self.interp == "step":
            return self.value_at_key(i)
        if self.interp == "linear":
            return self._linear(self.values[i], self.values[i + 1], u)
        if self.interp == "spline":
            if u == 0.0:
                return list(self.values[i])
            if self.kind == "vec":
                u2, u3 = u * u, u * u * u
                h00, h01, h10, h11 = 2 * u3 - 3 * u2 + 1, -2 * u3 + 3 * u2, u3 - 2 * u2 + u, u3 - u2
                p0, p1, m0, m1 = self.values[i], self.values[i + 1], self.tangents[i], self.tangents[i + 1]
                return [h00 * p0[k] + h01 * p1[k] + h10 * m0[k] + h11 * m1[k] for k in range(3)]
            return squad(u, self.values[i], self.tangents[i], self.tangents[i + 1], self.values[i + 1])
        if self.interp == "cubic":
            dt = ts[i + 1] - ts[i]
            _, p0, b0 = self.values[i]
            a1, p1, _ = self.values[i + 1]
            u2, u3 = u * u, u * u * u
            h00, h01, h10, h11 = 2 * u3 - 3 * u2 + 1, -2 * u3 + 3 * u2, u3 - 2 * u2 + u, u3 - u2
            r = [h00 * p0[k] + h10 * dt * b0[k] + h01 * p1[k] + h11 * dt * a1[k] for k in range(len(p0))]
            return q_norm(r) if self.kind == "quat" else r
        raise ValueError(self.interp)


def wrap_time(t, length, loop):
    if length <= 0:
        return 0.0
    if loop:
        x = math.fmod(t, length)
        if x < 0:
            x += length
        return x
    return min(max(t, 0.0), length)


# ---------------------------------------------------------------- scene model


class Node:
    def __init__(self, name, parent, p, q, s, io=True, isc=True):
        self.name, self.parent = name, parent
        self.p, self.q, self.s = list(p), q_norm(list(q)), list(s)
        self.init = (list(self.p), list(self.q), list(self.s))
        self.io, self.isc = io, isc


def derive(nodes):
    out = [None] * len(nodes)

    def get(i):
        if out[i] is not None:
            return out[i]
        n = nodes[i]
        if n.parent is None:
            d = (list(n.p), q_norm(n.q), list(n.s))
        else:
            pp, pq, ps = get(n.parent)
            dq = q_mul(pq, n.q) if n.io else list(n.q)
            ds = v_mul(ps, n.s) if n.isc else list(n.s)
            dp = v_add(q_rot(pq, v_mul(ps, n.p)), pp)
            d = (dp, q_norm(dq), ds)
        out[i] = d
        return d

    for i in range(len(nodes)):
        get(i)
    return out


def pose_doc(nodes, time):
    ds = derive(nodes)
    res = []
    for i, n in enumerate(nodes):
        dp, dq, dsc = ds[i]
        res.append({"index": i, "name": n.name,
                    "local": {"translation": n.p, "rotation": q_norm(n.q), "scale": n.s},
                    "world": {"translation": dp, "rotation": dq, "scale": dsc, "matrix": mat_trs(dp, dq, dsc)}})
    return {"time": time, "nodes": res}


# ---------------------------------------------------------------- scene files (relative)


def sample_scene(path, animation=None, times=(0.0,), weight=1.0, loop=True, f32_inputs=True):
    sc = json.load(open(path))
    cv = f32 if f32_inputs else float
    names = {nd["name"]: i for i, nd in enumerate(sc["nodes"]) if nd.get("name") is not None}
    ref = lambda r: r if isinstance(r, int) else names[r]
    nodes = []
    for nd in sc["nodes"]:
        par = nd.get("parent")
        nodes.append(Node(nd.get("name"), None if par is None else ref(par),
                          [cv(x) for x in nd.get("translation", [0, 0, 0])],
                          [cv(x) for x in nd.get("rotation", [0, 0, 0, 1])],
                          [cv(x) for x in nd.get("scale", [1, 1, 1])],
                          nd.get("inherit_orientation", True), nd.get("inherit_scale", True)))
    tracks = []
    length = 0.0
    rim = "nlerp"
    if animation is not None:
        anims = sc["animations"]
        idx = next((k for k, a in enumerate(anims) if a.get("name") == animation), None)
        if idx is None:
            idx = int(animation)
        ad = anims[idx]
        mode = ad.get("mode", "relative")
        assert mode == "relative", "only relative scene-file clips are implemented here"
        # §5: a clip that does not choose wraps in relative mode, holds in absolute
        after_last = ad.get("after_last_key", {"relative": "wrap", "absolute": "hold"}[mode])
        length = cv(ad["length"])
        interp = ad.get("interpolation", "linear")
        rim = {"linear": "nlerp", "spherical": "slerp"}[ad.get("rotation_interpolation", "linear")]
        end = dict(after_last=after_last, length=length)
        for td in ad["tracks"]:
            kts = [cv(k["time"]) for k in td["keyframes"]]
            T = [[cv(x) for x in k.get("translation", [0, 0, 0])] for k in td["keyframes"]]
            R = [[cv(x) for x in k.get("rotation", [0, 0, 0, 1])] for k in td["keyframes"]]
            S = [[cv(x) for x in k.get("scale", [1, 1, 1])] for k in td["keyframes"]]
            tracks.append((ref(td["node"]), Channel("vec", interp, kts, T, **end),
                           Channel("quat", interp, kts, R, rim, **end), Channel("vec", interp, kts, S, **end)))
    out = []
    for t in times:
        if tracks:
            ct = wrap_time(cv(t), length, loop)
            for ni, *_ in tracks:
                n = nodes[ni]
                n.p, n.q, n.s = [list(x) for x in n.init]
            for ni, ct_, cr, cs in tracks:
                n = nodes[ni]
                dp, dq, dsc = ct_.sample(ct), cr.sample(ct), cs.sample(ct)
                n.p = v_add(n.p, v_scale(dp, weight))
                wq = nlerp(weight, IDENT, dq) if rim == "nlerp" else slerp(weight, IDENT, dq)
                n.q = q_norm(q_mul(n.q, q_norm(wq)))
                n.s = v_mul(n.s, [1 + (x - 1) * weight for x in dsc])
        out.append(pose_doc(nodes, t))
    return out


# ---------------------------------------------------------------- glTF (absolute)

COMP = {5120: ("b", 1, 127.0), 5121: ("B", 1, 255.0), 5122: ("h", 2, 32767.0), 5123: ("H", 2, 65535.0),
        5125: ("I", 4, None), 5126: ("f", 4, None)}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def load_gltf(path):
    raw = open(path, "rb").read()
    bins = {}
    if raw[:4] == b"glTF":
        off = 12
        j = None
        while off < len(raw):
            clen, ctype = struct.unpack("<II", raw[off:off + 8])
            chunk = raw[off + 8:off + 8 + clen]
            if ctype == 0x4E4F534A:
                j = json.loads(chunk)
            elif ctype == 0x004E4942:
                bins[0] = chunk
            off += 8 + clen
    else:
        j = json.loads(raw)
    buffers = []
    for i, b in enumerate(j.get("buffers", [])):
        uri = b.get("uri")
        if uri is None:
            buffers.append(bins[0])
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            buffers.append(open(os.path.join(os.path.dirname(path), uri), "rb").read())

    def accessor(i):
        a = j["accessors"][i]
        bv = j["bufferViews"][a["bufferView"]]
        fmt, size, norm = COMP[a["componentType"]]
        nc = NCOMP[a["type"]]
        stride = bv.get("byteStride") or size * nc
        base = bv.get("byteOffset", 0) + a.get("byteOffset", 0)
        buf = buffers[bv["buffer"]]
        out = []
        for k in range(a["count"]):
            vals = list(struct.unpack_from("<%d%s" % (nc, fmt), buf, base + k * stride))
            if a.get("normalized") and norm:
                vals = [max(v / norm, -1.0) for v in vals]
            out.append(vals)
        return out

    return j, accessor


def sample_gltf(path, animation=None, times=(0.0,), weight=1.0, loop=True):
    j, accessor = load_gltf(path)
    parent = {}
    for i, nd in enumerate(j["nodes"]):
        for c in nd.get("children", []):
            parent[c] = i
    nodes = []
    for i, nd in enumerate(j["nodes"]):
        if "matrix" in nd:
            p, q, s = decompose([f32(x) for x in nd["matrix"]])
        else:
            p = [f32(x) for x in nd.get("translation", [0, 0, 0])]
            q = [f32(x) for x in nd.get("rotation", [0, 0, 0, 1])]
            s = [f32(x) for x in nd.get("scale", [1, 1, 1])]
        nodes.append(Node(nd.get("name"), parent.get(i), p, q, s))
    chans = []
    length = 0.0
    if animation is not None:
        anims = j["animations"]
        idx = next((k for k, a in enumerate(anims) if a.get("name") == animation), None)
        if idx is None:
            idx = int(animation)
        ad = anims[idx]
        for ch in ad["channels"]:
            smp = ad["samplers"][ch["sampler"]]
            path_ = ch["target"]["path"]
            if path_ == "weights" or "node" not in ch["target"]:
                continue
            ts = [v[0] for v in accessor(smp["input"])]
            vals = accessor(smp["output"])
            interp = {"STEP": "step", "LINEAR": "linear", "CUBICSPLINE": "cubic"}[smp.get("interpolation", "LINEAR")]
            if interp == "cubic":
                vals = [(vals[3 * k], vals[3 * k + 1], vals[3 * k + 2]) for k in range(len(ts))]
            length = max(length, max(ts))
            # glTF (absolute mode): every channel holds its last key
            chans.append((ch["target"]["node"], path_,
                          Channel("quat" if path_ == "rotation" else "vec", interp, ts, vals, "slerp", "hold")))
    out = []
    for t in times:
        if chans:
            ct = wrap_time(t, length, loop)
            for ni, path_, c in chans:
                n = nodes[ni]
                rp, rq, rs = n.init
                v = c.sample(ct)
                if path_ == "translation":
                    n.p = v if weight == 1 else v_lerp(rp, v, weight)
                elif path_ == "scale":
                    n.s = v if weight == 1 else v_lerp(rs, v, weight)
                else:
                    n.q = q_norm(v) if weight == 1 else nlerp(weight, rq, q_norm(v))
        out.append(pose_doc(nodes, t))
    return out


def sample_file(path, animation=None, times=(0.0,), weight=1.0, loop=True):
    if path.endswith(".gltf") or path.endswith(".glb"):
        return sample_gltf(path, animation, times, weight, loop)
    return sample_scene(path, animation, times, weight, loop)


# ---------------------------------------------------------------- comparison


def diff_vec(a, b):
    return max(abs(a[i] - b[i]) for i in range(len(a)))


def diff_quat(a, b):
    a, b = q_norm(a), q_norm(b)
    return min(diff_vec(a, b), diff_vec(a, [-x for x in b]))


def compare(case, expected, computed, what="all"):
    """max abs difference per field, and where it is"""
    worst = {}
    for se, sc in zip(expected["samples"], computed):
        by_index = {n["index"]: n for n in sc["nodes"]}
        for ne in se["nodes"]:
            nc = by_index[ne["index"]]
            fields = [("local", "translation"), ("local", "rotation"), ("local", "scale")]
            if what == "all":
                fields += [("world", "translation"), ("world", "rotation"), ("world", "scale"), ("world", "matrix")]
            for grp, f in fields:
                a, b = ne[grp][f], nc[grp][f]
                d = diff_quat(a, b) if f == "rotation" else diff_vec(a, b)
                mag = max(1.0, max(abs(x) for x in a))
                key = grp + "." + f
                rel = d / mag
                if key not in worst or rel > worst[key][0]:
                    worst[key] = (rel, d, se["time"], ne["index"], ne.get("name"), a, b)
    return worst


def main():
    verbose = "-v" in sys.argv
    listing = "differences.json" if "--differences" in sys.argv else "cases.json"
    cases = json.load(open(os.path.join(HERE, listing)))["cases"]
    tol = 2e-5
    bad = 0
    for c in cases:
        exp = json.load(open(os.path.join(HERE, c["expected"])))
        comp = sample_file(os.path.join(HERE, c["input"]), c.get("animation"),
                           c["times"], c.get("weight", 1.0), not c.get("no_loop", False))
        worst = compare(c["name"], exp, comp, c.get("compare", "all"))
        rel, d, t, idx, name, a, b = max(worst.values(), key=lambda w: w[0])
        status = "ok " if rel <= tol else "BAD"
        if rel > tol:
            bad += 1
        print("%s %-40s %-9s max rel diff %.2e" % (status, c["name"], c["oracle"], rel))
        if verbose or rel > tol:
            for k, w in sorted(worst.items()):
                if verbose or w[0] > tol:
                    print("      %-18s %.2e at t=%s node %s (%s): oracle %s vs semantics %s" % (
                        k, w[0], w[2], w[3], w[4], fmt(w[5]), fmt(w[6])))
    print("%d passed, %d failed" % (len(cases) - bad, bad))
    return 1 if bad else 0


def fmt(v):
    return "[" + ", ".join("%.7g" % x for x in v) + "]"


if __name__ == "__main__":
    sys.exit(main())
