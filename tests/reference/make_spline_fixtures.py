#!/usr/bin/python3
"""Writes the reference fixtures of signal/spline and of the cubic methods of
signal/resample (tests/data/reference/spline/).

Run once with Debian's numpy/scipy (python3-numpy, python3-scipy) when a case is
added; the C++ tests (tests/signal/spline_test.cc, resample_test.cc) only read
the CSV files, so `make test` does not need Python:

    /usr/bin/python3 tests/reference/make_spline_fixtures.py

Every file is a CSV with a header row, values printed with "%.17g"
(repr-exact for doubles; NaN as "nan"). MANIFEST.tsv lists each file with the
scipy call that produced it. Inputs are pseudo-random with a fixed seed
(numpy.random.default_rng), so running the script again rewrites identical
files for the same numpy/scipy versions.

Files per case NAME: spline_NAME_knots.csv (x, then the D channels y), and for
each boundary BC in not-a-knot, natural, clamped: spline_NAME_BC.csv (u, the D
values, then the D first derivatives of scipy.interpolate.CubicSpline(x, y,
bc_type=BC) at u, which covers the knots, points between them and points up to
10% of the span outside [x_0, x_{n-1}], where scipy extrapolates the end
pieces).

The cubic resampling fixtures start from tests/data/reference/resample/
irregular_input.csv and normalize_input.csv (written by
make_resample_rotation_fixtures.py). The C++ policy for a channel with a NaN
is NaN everywhere (spline.h), so those channels are written as NaN here and
scipy is run on the finite channels only.
"""
import math
import os

import numpy as np
import scipy
from scipy.interpolate import CubicSpline

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "data", "reference")
AREA = "spline"
manifest = []


def write(name, matrix, header, call):
    m = np.asarray(matrix, dtype=float)
    if m.ndim == 1:
        m = m.reshape(-1, 1)
    assert m.shape[1] == len(header), (name, m.shape, header)
    os.makedirs(os.path.join(ROOT, AREA), exist_ok=True)
    with open(os.path.join(ROOT, AREA, name), "w", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for row in m:
            f.write(",".join("nan" if math.isnan(v) else "%.17g" % v for v in row) + "\n")
    manifest.append((name, call))


def read(area, name):
    with open(os.path.join(ROOT, area, name)) as f:
        next(f)
        return np.array([[float(v) for v in line.strip().split(",")] for line in f if line.strip()])


def grid(t0, last, rate):
    """u_k = t0 + k / rate for every k with u_k <= last (no accumulation)."""
    k = int(math.floor((last - t0) * rate)) + 2
    u = t0 + np.arange(k, dtype=float) / rate
    return u[u <= last]


def cubic_columns(t, x, u):
    """CubicSpline(t, x[:, c])(u) for the finite channels, NaN for the others."""
    out = np.full((len(u), x.shape[1]), np.nan)
    for c in range(x.shape[1]):
        if np.all(np.isfinite(x[:, c])):
            out[:, c] = CubicSpline(t, x[:, c])(u)
    return out


rng = np.random.default_rng(20261224)
D = 3
cases = {
    "uniform4": np.arange(4.0),
    "n2": np.array([-0.5, 1.25]),
    "n3": np.array([0.0, 0.3, 1.7]),
    "n4": np.array([0.1, 0.4, 0.45, 2.0]),
    "n5": np.array([-1.0, 0.0, 0.5, 3.0, 3.2]),
    "irregular50": np.cumsum(0.05 + rng.random(50)),
    "disparate20": np.cumsum(10.0 ** rng.uniform(-2, 2, 20)),
    "many200": 0.05 * np.arange(200.0),
}
for name, x in cases.items():
    n = len(x)
    if name == "many200":
        y = np.column_stack([np.sin(3 * x), np.cos(0.5 * x) + 0.01 * rng.standard_normal(n),
                             rng.standard_normal(n)])
    else:
        y = rng.standard_normal((n, D))
    write(f"spline_{name}_knots.csv", np.column_stack([x, y]), ["x", "y0", "y1", "y2"],
          f"{n} knots ({name}), y = N(0,1) (many200: sin 3x, cos x/2 + noise, noise)"
          " (seed 20261224)")
    span = x[-1] - x[0]
    inner = np.linspace(x[0] - 0.1 * span, x[-1] + 0.1 * span, min(7 * n, 400))
    u = np.sort(np.concatenate([inner, x]))
    for bc in ("not-a-knot", "natural", "clamped"):
        s = CubicSpline(x, y, bc_type=bc, axis=0)
        write(f"spline_{name}_{bc}.csv", np.column_stack([u, s(u), s(u, 1)]),
              ["u", "v0", "v1", "v2", "d0", "d1", "d2"],
              f"CubicSpline(x, y, bc_type='{bc}', axis=0)(u) and (u, 1), u = knots + "
              f"linspace(x0 - span/10, x_last + span/10, {len(inner)})")

# Interpolation::kCubic of ResampleToRate and NormalizeLength.
irregular = read("resample", "irregular_input.csv")
times, xs = irregular[:, 0], irregular[:, 1:]
for rate in (17.0, 40.0, 3.0):
    u = grid(times[0], times[-1], rate)
    write(f"irregular_cubic_{rate:g}.csv", np.column_stack([u, cubic_columns(times, xs, u)]),
          ["time", "a", "b", "c"],
          f"CubicSpline(t, x[:, c])(u) on resample/irregular_input.csv, u = t0 + arange(K)/"
          f"{rate:g} (u <= t_last); NaN for the channels with a NaN (b, c)")
y = read("resample", "normalize_input.csv")
for n in (50, 7, 2):
    s = np.linspace(0, len(y) - 1, n)
    write(f"normalize_cubic_index_{n}.csv", cubic_columns(np.arange(len(y), dtype=float), y, s),
          ["a", "b"],
          f"CubicSpline(arange(T), x[:, c])(linspace(0, T-1, {n})) on resample/"
          "normalize_input.csv; NaN for channel b (it has a NaN)")
for n in (50, 7):
    u = np.linspace(times[0], times[-1], n)
    write(f"normalize_cubic_time_{n}.csv", np.column_stack([u, cubic_columns(times, xs, u)]),
          ["time", "a", "b", "c"],
          f"CubicSpline(t, x[:, c])(linspace(t0, t_last, {n})) on resample/irregular_input.csv;"
          " NaN for b, c")

with open(os.path.join(ROOT, AREA, "MANIFEST.tsv"), "w", newline="\n") as f:
    f.write(f"# written by tests/reference/make_spline_fixtures.py with numpy "
            f"{np.__version__}, scipy {scipy.__version__}\nfile\tcall\n")
    for name, call in manifest:
        f.write(f"{name}\t{call}\n")
