#!/usr/bin/env python3
"""Runs a `sample` command (normally the hecs-scene binary) on every golden
case of cases.json and compares its JSON with expected/. Plain Python 3.

    python3 tests/oracle/compare.py target/release/hecs-scene [--tol 1e-4] [-v] [NAME...]

The command is run as `BIN sample INPUT ARGS...` from tests/oracle/.
A value passes when |got - expected| <= tol * max(1, max |expected|) over the
field (translation, rotation, scale or matrix). Rotations are normalised and
compared up to sign (q and -q are the same rotation; three.js's world
rotations come from a matrix decomposition, so their sign is arbitrary).
Cases marked "compare": "local" compare local TRS only.
"""

import json
import os
import subprocess
import sys

import semantics

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        print(__doc__, file=sys.stderr)
        return 2
    binary = os.path.abspath(args.pop(0))
    tol, verbose, only = 1e-4, False, set()
    while args:
        a = args.pop(0)
        if a == "--tol":
            tol = float(args.pop(0))
        elif a == "-v":
            verbose = True
        else:
            only.add(a)
    passed = failed = 0
    for c in json.load(open(os.path.join(HERE, "cases.json")))["cases"]:
        if only and c["name"] not in only:
            continue
        exp = json.load(open(os.path.join(HERE, c["expected"])))
        run = subprocess.run([binary, "sample", c["input"]] + c["args"], cwd=HERE, capture_output=True, text=True)
        if run.returncode != 0:
            print("FAIL %s: exit %d: %s" % (c["name"], run.returncode, run.stderr.strip()))
            failed += 1
            continue
        got = json.loads(run.stdout)["samples"]
        if len(got) != len(exp["samples"]):
            print("FAIL %s: %d samples, expected %d" % (c["name"], len(got), len(exp["samples"])))
            failed += 1
            continue
        try:
            worst = semantics.compare(c["name"], exp, got, c.get("compare", "all"))
        except (KeyError, TypeError, IndexError) as e:
            print("FAIL %s: output does not have the expected nodes/fields: %r" % (c["name"], e))
            failed += 1
            continue
        rel = max(w[0] for w in worst.values())
        ok = rel <= tol
        passed += ok
        failed += not ok
        print("%s %-40s max rel diff %.2e" % ("ok  " if ok else "FAIL", c["name"], rel))
        if verbose or not ok:
            for k, w in sorted(worst.items()):
                if verbose or w[0] > tol:
                    print("      %-18s %.2e at t=%s node %s (%s): expected %s got %s" % (
                        k, w[0], w[2], w[3], w[4], semantics.fmt(w[5]), semantics.fmt(w[6])))
    print("oracle comparison: %d passed, %d failed" % (passed, failed))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
