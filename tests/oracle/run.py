#!/usr/bin/env python3
"""Runs the oracles for every case of cases.json and differences.json and
writes expected/. Needs /usr/bin/python3 with Debian's python3-ogre-1.12 and
node with `npm ci` done in threejs/.

    python3 tests/oracle/run.py            # all cases
    python3 tests/oracle/run.py NAME...    # only these cases
"""
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ORACLES = {
    "ogre": ["/usr/bin/python3", "ogre/sample.py"],
    "threejs": ["node", "threejs/sample.mjs"],
}


def main():
    only = set(sys.argv[1:])
    n_cases = n_samples = 0
    for listing in ["cases.json", "differences.json"]:
        for c in json.load(open(os.path.join(HERE, listing)))["cases"]:
            if only and c["name"] not in only:
                continue
            cmd = ORACLES[c["oracle"]] + [c["input"]] + c["args"]
            print("+ (cd tests/oracle &&", " ".join(cmd) + ")", file=sys.stderr)
            out = subprocess.run(cmd, cwd=HERE, check=True, capture_output=True, text=True)
            if out.stderr.strip():
                print(out.stderr, file=sys.stderr)
            doc = json.loads(out.stdout)
            assert len(doc["samples"]) == len(c["times"])
            path = os.path.join(HERE, c["expected"])
            os.makedirs(os.path.dirname(path), exist_ok=True)
            with open(path, "w") as fh:
                fh.write(out.stdout)
            n_cases += 1
            n_samples += len(doc["samples"])
    print("%d cases, %d samples written" % (n_cases, n_samples), file=sys.stderr)


if __name__ == "__main__":
    main()
