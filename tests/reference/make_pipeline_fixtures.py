#!/usr/bin/python3
"""Writes the reference fixtures of the features module (tests/data/features/reference/).

Run once with Debian's numpy/scipy (python3-numpy, python3-scipy) when a case is
added; the C++ tests (tests/features/) only read the CSV files:

    /usr/bin/python3 tests/reference/make_pipeline_fixtures.py

The inputs are the seed 001 chain inputs written by make_signal_fixtures.py
(tests/data/reference/signal/chain{0,1}_input.csv: time, x, y, z). Values are
printed with "%.17g"; MANIFEST.tsv lists each file with the exact calls.
"""
import math
import os
import sys

import numpy as np
import scipy
from scipy import ndimage

HERE = os.path.dirname(os.path.abspath(__file__))
SIGNAL = os.path.join(HERE, "..", "data", "reference", "signal")
OUT = os.path.join(HERE, "..", "data", "features", "reference")
manifest = []


def write(name, matrix, call, header):
    m = np.asarray(matrix, dtype=float)
    with open(os.path.join(OUT, name), "w", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for row in m:
            f.write(",".join("nan" if math.isnan(v) else "%.17g" % v for v in row) + "\n")
    manifest.append((name, call))


def main():
    os.makedirs(OUT, exist_ok=True)
    demos = []
    for i in range(2):
        raw = np.loadtxt(os.path.join(SIGNAL, f"chain{i}_input.csv"), delimiter=",", skiprows=1)
        demos.append((raw[:, 0], raw[:, 1:]))

    # seed 001 §4.3 with the velocity smoothed again, z-scored velocities and
    # min-max positions (pipeline: median 7 x2, gaussian 2, velocity append,
    # gaussian 1.5 on *_velocity, scale z-score on *_velocity, scale min-max on x, y, z).
    feats = []
    for t, x in demos:
        m = ndimage.median_filter(ndimage.median_filter(x, size=(7, 1)), size=(7, 1))
        g = ndimage.gaussian_filter1d(m, 2.0, axis=0)
        v = ndimage.gaussian_filter1d(np.gradient(g, t, axis=0), 1.5, axis=0)
        feats.append((g, v))
    allv = np.vstack([v for _, v in feats])
    vmean, vstd = allv.mean(axis=0), allv.std(axis=0)
    gmin = np.mean([g.min(axis=0) for g, _ in feats], axis=0)
    gmax = np.mean([g.max(axis=0) for g, _ in feats], axis=0)
    for i, (g, v) in enumerate(feats):
        write(f"smoothed_chain{i}_output.csv",
              np.hstack([(g - gmin) / (gmax - gmin), (v - vmean) / vstd]),
              "g = gaussian_filter1d(median_filter(median_filter(x, size=(7, 1)), size=(7, 1)), "
              "2.0, axis=0); v = gaussian_filter1d(numpy.gradient(g, t, axis=0), 1.5, axis=0); "
              "hstack((g - mean of per-sequence minima) / (mean of maxima - mean of minima), "
              "(v - mean(vstack(v))) / std(vstack(v))) over both chain inputs",
              ["x", "y", "z", "x_velocity", "y_velocity", "z_velocity"])

    with open(os.path.join(OUT, "MANIFEST.tsv"), "w", newline="\n") as f:
        f.write(f"# written by tests/reference/make_pipeline_fixtures.py with numpy "
                f"{np.__version__}, scipy {scipy.__version__}\n")
        f.write("file\tcall\n")
        for name, call in manifest:
            f.write(f"{name}\t{call}\n")
    print(f"wrote {len(manifest)} files to {os.path.normpath(OUT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
