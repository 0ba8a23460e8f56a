#!/usr/bin/python3
"""Writes the reference fixtures of signal/resample and signal/rotation
(tests/data/reference/resample/, tests/data/reference/rotation/).

Run once with Debian's numpy/scipy (python3-numpy, python3-scipy) when a case is
added; the C++ tests (tests/signal/resample_test.cc, rotation_test.cc) only read
the CSV files, so `make test` does not need Python:

    /usr/bin/python3 tests/reference/make_resample_rotation_fixtures.py

Every file is a CSV with a header row, one row per frame or case, values
printed with "%.17g" (repr-exact for doubles; NaN as "nan"). MANIFEST.tsv in
each folder lists each file with the numpy/scipy call that produced it. Inputs
are pseudo-random with fixed seeds (numpy.random.default_rng), so running the
script again rewrites identical files for the same numpy/scipy versions.

Conventions shared with the C++ code: quaternion columns are (w, x, y, z),
scalar first, while scipy's as_quat()/from_quat() are scalar last (x, y, z, w);
the script reorders. Roll-pitch-yaw is scipy's from_euler("xyz", [roll, pitch,
yaw]) (lower case = extrinsic).
"""
import math
import os

import numpy as np
import scipy
from scipy import interpolate
from scipy.spatial.transform import Rotation

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "data", "reference")
manifests = {"resample": [], "rotation": []}


def write(area, name, matrix, header, call):
    m = np.asarray(matrix, dtype=float)
    if m.ndim == 1:
        m = m.reshape(-1, 1)
    assert m.shape[1] == len(header), (name, m.shape, header)
    os.makedirs(os.path.join(ROOT, area), exist_ok=True)
    with open(os.path.join(ROOT, area, name), "w", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for row in m:
            f.write(",".join("nan" if math.isnan(v) else "%.17g" % v for v in row) + "\n")
    manifests[area].append((name, call))


def wxyz(rot):
    """Quaternions (w, x, y, z) of a scipy Rotation (scalar last there)."""
    q = np.atleast_2d(rot.as_quat())
    return q[:, [3, 0, 1, 2]]


def from_wxyz(q):
    q = np.atleast_2d(q)
    return Rotation.from_quat(q[:, [1, 2, 3, 0]])


def canonical(q):
    """scipy's as_quat(canonical=True) (scipy >= 1.11) for (w, x, y, z) rows."""
    q = np.array(q, dtype=float)
    for row in q:
        first = next((v for v in row if v != 0), 0.0)
        if row[0] < 0 or (row[0] == 0 and first < 0):
            row *= -1
    return q


# ---------------------------------------------------------------------------
# resample

def grid(t0, last, rate):
    """u_k = t0 + k / rate for every k with u_k <= last (no accumulation)."""
    k = int(math.floor((last - t0) * rate)) + 2
    u = t0 + np.arange(k, dtype=float) / rate
    return u[u <= last]


rng = np.random.default_rng(20250101)
T = 40
times = 0.25 + np.cumsum(0.01 + 0.09 * rng.random(T))
x = rng.standard_normal((T, 3))
x[[5, 6, 20], 2] = np.nan  # channel 2 has missing values
x[31, 1] = np.nan
write("resample", "irregular_input.csv", np.column_stack([times, x]), ["time", "a", "b", "c"],
      "0.25 + cumsum(0.01 + 0.09*U(0,1)) timestamps, 40x3 N(0,1), NaN at (5,2),(6,2),(20,2),(31,1)"
      " (seed 20250101)")
for rate in (17.0, 40.0, 3.0):
    u = grid(times[0], times[-1], rate)
    lin = np.column_stack([np.interp(u, times, x[:, c]) for c in range(3)])
    write("resample", f"irregular_linear_{rate:g}.csv", np.column_stack([u, lin]),
          ["time", "a", "b", "c"],
          f"u = t0 + arange(K)/{rate:g} (u <= t_last); numpy.interp(u, t, x[:, c])")
    for kind in ("nearest", "previous"):
        f = interpolate.interp1d(times, x, kind=kind, axis=0)
        write("resample", f"irregular_{kind}_{rate:g}.csv", np.column_stack([u, f(u)]),
              ["time", "a", "b", "c"],
              f"scipy.interpolate.interp1d(t, x, kind='{kind}', axis=0)(u), u as above, {rate:g} Hz")

# Time normalisation (seed 002 §3): by index and by time.
y = rng.standard_normal((23, 2))
y[9, 1] = np.nan
write("resample", "normalize_input.csv", y, ["a", "b"], "23x2 N(0,1), NaN at (9,1)")
for n in (50, 7, 2):
    s = np.linspace(0, len(y) - 1, n)
    out = np.column_stack([np.interp(s, np.arange(len(y)), y[:, c]) for c in range(2)])
    write("resample", f"normalize_index_{n}.csv", out, ["a", "b"],
          f"numpy.interp(linspace(0, T-1, {n}), arange(T), x[:, c])")
for n in (50, 7):
    u = np.linspace(times[0], times[-1], n)
    out = np.column_stack([np.interp(u, times, x[:, c]) for c in range(3)])
    write("resample", f"normalize_time_{n}.csv", np.column_stack([u, out]),
          ["time", "a", "b", "c"],
          f"numpy.interp(linspace(t0, t_last, {n}), t, x[:, c]) on irregular_input.csv")

# Downsampling by rate (seed 000 §9.1: 1/2, 1, 3, 5, 7 Hz), brute force in numpy:
# frame at or after u_k (searchsorted left with a 1e-9/rate tolerance), block means.
for name, t in (("irregular", times), ("rate30", 0.1 + np.arange(90) / 30.0)):
    data = x if name == "irregular" else np.column_stack(
        [np.sin(np.arange(90) * 0.1), np.where(np.arange(90) % 11 == 3, np.nan, np.arange(90.0))])
    if name == "rate30":
        write("resample", "rate30_input.csv", data, ["a", "b"],
              "30 Hz from 0.1 s, 90 frames: sin(0.1 t), t with NaN where t % 11 == 3")
    for rate in (0.5, 1.0, 3.0, 5.0, 7.0):
        tol = 1e-9 / rate
        k = int(math.floor((t[-1] - t[0] + tol) * rate)) + 2
        u = t[0] + np.arange(k) / rate
        u = u[np.array([np.any(t >= uk - tol) for uk in u])]
        pick_idx = np.searchsorted(t, u - tol, side="left")
        pick = data[pick_idx]
        ends = np.append(pick_idx[1:], len(t))
        with np.errstate(all="ignore"):
            import warnings
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.array([np.nanmean(data[a:b], axis=0) if b > a
                                 else np.full(data.shape[1], np.nan)
                                 for a, b in zip(pick_idx, ends)])
        hdr = ["time"] + ["a", "b", "c"][:data.shape[1]]
        write("resample", f"{name}_pick_{rate:g}.csv", np.column_stack([u, pick]), hdr,
              f"u_k = t0 + k/{rate:g}; x[searchsorted(t, u - 1e-9/{rate:g}, 'left')]")
        write("resample", f"{name}_mean_{rate:g}.csv", np.column_stack([u, mean]), hdr,
              f"nanmean of x[pick_k : pick_(k+1)] (NaN for an empty block), {rate:g} Hz")

# ---------------------------------------------------------------------------
# rotation

rng = np.random.default_rng(20250202)
N = 60
rots = Rotation.random(N, random_state=rng)
q = wxyz(rots)
q[::3] *= -1  # both signs of the double cover as input
write("rotation", "random_quat.csv", q, ["w", "x", "y", "z"],
      "Rotation.random(60, seed 20250202).as_quat() reordered (w,x,y,z); rows 0,3,6,.. negated")
write("rotation", "random_matrix.csv", rots.as_matrix().reshape(N, 9),
      [f"r{i}{j}" for i in range(3) for j in range(3)], "as_matrix() row-major")
write("rotation", "random_euler.csv", from_wxyz(q).as_euler("xyz"), ["roll", "pitch", "yaw"],
      "from_quat(q).as_euler('xyz')")
write("rotation", "random_canonical.csv", canonical(wxyz(Rotation.from_matrix(rots.as_matrix()))),
      ["w", "x", "y", "z"], "from_matrix(as_matrix()).as_quat(), made w >= 0 (canonical=True)")
inv = wxyz(from_wxyz(q).inv())
write("rotation", "random_inverse.csv", inv, ["w", "x", "y", "z"], "from_quat(q).inv().as_quat()")
a, b = from_wxyz(q[: N // 2]), from_wxyz(q[N // 2:])
write("rotation", "compose.csv", wxyz(a * b), ["w", "x", "y", "z"],
      "(a * b).as_quat(), a = rows 0..29 of random_quat, b = rows 30..59")
write("rotation", "relative.csv", wxyz(a.inv() * b), ["w", "x", "y", "z"],
      "(a.inv() * b).as_quat(), a, b as compose.csv")

# from_euler, including near-gimbal and exact-gimbal pitches.
angles = np.column_stack([rng.uniform(-np.pi, np.pi, 40), rng.uniform(-np.pi / 2, np.pi / 2, 40),
                          rng.uniform(-np.pi, np.pi, 40)])
near = []
for d in (1e-3, 1e-6, 1e-9, 1e-12, 0.0):
    for s in (1, -1):
        near.append([rng.uniform(-np.pi, np.pi), s * (np.pi / 2 - d), rng.uniform(-np.pi, np.pi)])
angles = np.vstack([angles, near])
r = Rotation.from_euler("xyz", angles)
write("rotation", "euler_input.csv", angles, ["roll", "pitch", "yaw"],
      "40 uniform (roll, yaw in [-pi, pi], pitch in [-pi/2, pi/2]); then pitch = +-(pi/2 - d) for "
      "d = 1e-3, 1e-6, 1e-9, 1e-12, 0 (seed 20250202, continued)")
write("rotation", "euler_quat.csv", canonical(wxyz(r)), ["w", "x", "y", "z"],
      "from_euler('xyz', angles).as_quat(), canonical")
write("rotation", "euler_matrix.csv", r.as_matrix().reshape(len(angles), 9),
      [f"r{i}{j}" for i in range(3) for j in range(3)], "from_euler('xyz', angles).as_matrix()")
import warnings
with warnings.catch_warnings():
    warnings.simplefilter("ignore", UserWarning)  # gimbal lock
    write("rotation", "euler_roundtrip.csv", r.as_euler("xyz"), ["roll", "pitch", "yaw"],
          "from_euler('xyz', angles).as_euler('xyz') (gimbal-lock warnings ignored)")

# Angular velocity: a smooth rotation sequence at irregular times.
T = 30
t = np.cumsum(0.02 + 0.02 * rng.random(T))
rv = np.column_stack([np.sin(3 * t), 0.5 * np.cos(2 * t), t]) * 1.2
seq = Rotation.from_rotvec(rv)
qs = wxyz(seq)
qs[1::4] *= -1  # the sign must not matter
write("rotation", "angvel_input.csv", np.column_stack([t, qs]), ["time", "w", "x", "y", "z"],
      "from_rotvec(1.2*(sin 3t, 0.5 cos 2t, t)) at t = cumsum(0.02 + 0.02 U); rows 1,5,.. negated")
body, world = [], []
for i in range(T):
    lo, hi = max(i - 1, 0), min(i + 1, T - 1)
    dt = t[hi] - t[lo]
    body.append((seq[lo].inv() * seq[hi]).as_rotvec() / dt)
    world.append((seq[hi] * seq[lo].inv()).as_rotvec() / dt)
write("rotation", "angvel_body.csv", body, ["wx", "wy", "wz"],
      "(r[lo].inv() * r[hi]).as_rotvec() / (t[hi] - t[lo]), lo = max(i-1, 0), hi = min(i+1, T-1)")
write("rotation", "angvel_world.csv", world, ["wx", "wy", "wz"],
      "(r[hi] * r[lo].inv()).as_rotvec() / (t[hi] - t[lo])")

# Relative pose of the hand in the object frame; points through a transform.
T = 25
ph = rng.standard_normal((T, 3))
po = rng.standard_normal((T, 3))
rh = Rotation.random(T, random_state=rng)
ro = Rotation.random(T, random_state=rng)
write("rotation", "pose_hand.csv", np.column_stack([ph, wxyz(rh)]),
      ["x", "y", "z", "qw", "qx", "qy", "qz"], "N(0,1) positions, Rotation.random quaternions")
write("rotation", "pose_object.csv", np.column_stack([po, wxyz(ro)]),
      ["x", "y", "z", "qw", "qx", "qy", "qz"], "N(0,1) positions, Rotation.random quaternions")
write("rotation", "pose_relative.csv",
      np.column_stack([ro.inv().apply(ph - po), wxyz(ro.inv() * rh)]),
      ["x", "y", "z", "qw", "qx", "qy", "qz"],
      "ro.inv().apply(ph - po), (ro.inv() * rh).as_quat()")
pts = rng.standard_normal((10, 3))
write("rotation", "points_input.csv", pts, ["x", "y", "z"], "10x3 N(0,1)")
write("rotation", "points_transformed.csv", rh[0].apply(pts) + ph[0], ["x", "y", "z"],
      "rh[0].apply(pts) + ph[0] (the first hand pose)")

for area, rows in manifests.items():
    with open(os.path.join(ROOT, area, "MANIFEST.tsv"), "w", newline="\n") as f:
        f.write(f"# written by tests/reference/make_resample_rotation_fixtures.py with numpy "
                f"{np.__version__}, scipy {scipy.__version__}\nfile\tcall\n")
        for name, call in rows:
            f.write(f"{name}\t{call}\n")
