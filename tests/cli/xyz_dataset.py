# SPDX-License-Identifier: Apache-2.0
"""A small dataset folder for the seed-004 predictor of the golden model file
tests/data/golden/primitive_tree_v1.json (channels x, y, z): each recording
is its three primitives (plateaus 3 apart with a slow ramp), 36 frames each,
repeated, at 20 Hz -- the frames tests/serve/predictor_test.cc streams.

    python3 xyz_dataset.py OUT_DIR [RECORDINGS] [REPEATS]
"""
import json
import math
import os
import sys

out = sys.argv[1]
recordings = int(sys.argv[2]) if len(sys.argv) > 2 else 1
repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 2
os.makedirs(out)
demos = []
for r in range(recordings):
    rid = f"xyz_{r + 1}"
    with open(os.path.join(out, f"{rid}.csv"), "w") as f:
        f.write("x,y,z\n")
        for _ in range(repeats):
            for kind in range(3):
                for t in range(36):
                    f.write(",".join(repr(3.0 * ((kind + d) % 3) + 0.5 * t / 36.0 +
                                          0.03 * math.sin(7.0 * t + d)) for d in range(3)) + "\n")
    demos.append({"id": rid, "streams": {"robot": {"file": f"{rid}.csv", "rate_hz": 20}}})
json.dump({"format": "apprentice-dataset", "version": 1, "name": "xyz",
           "streams": [{"name": "robot", "channels": [{"name": c} for c in "xyz"]}],
           "demonstrations": demos}, open(os.path.join(out, "dataset.json"), "w"), indent=2)
