#!/usr/bin/python3
"""Writes the reference fixtures of the signal module (tests/data/reference/signal/).

Run once with Debian's numpy/scipy (python3-numpy, python3-scipy) when a case is
added; the C++ tests (tests/signal/) only read the CSV files, so `make test`
does not need Python:

    /usr/bin/python3 tests/reference/make_signal_fixtures.py

Every file is a CSV with a header row, one frame per row, values printed with
"%.17g" (repr-exact for doubles; NaN as "nan"). MANIFEST.tsv lists each output
file with the exact numpy/scipy call that produced it. Inputs are fixed
pseudo-random data (numpy.random.default_rng with fixed seeds), so running the
script again rewrites identical files for the same numpy/scipy versions.
"""
import math
import os
import sys

import numpy as np
import scipy
from scipy import ndimage, signal

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "reference", "signal")
manifest = []


def write(name, matrix, call, header=None):
    m = np.asarray(matrix, dtype=float)
    if m.ndim == 1:
        m = m.reshape(-1, 1)
    cols = header or [f"c{i}" for i in range(m.shape[1])]
    with open(os.path.join(OUT, name), "w", newline="\n") as f:
        f.write(",".join(cols) + "\n")
        for row in m:
            f.write(",".join("nan" if math.isnan(v) else "%.17g" % v for v in row) + "\n")
    manifest.append((name, call))


def exact_savgol_coeffs(window, polyorder, deriv, delta):
    """The minimum-norm solution of sum_j c_j j^k = deriv! / delta^deriv [k == deriv],
    k = 0..polyorder, j = -window//2..window//2 (the Savitzky-Golay coefficients in
    correlation order), in exact rational arithmetic."""
    from fractions import Fraction
    r = window // 2
    xs = range(-r, r + 1)
    n = polyorder + 1
    a = [[Fraction(x) ** k for x in xs] for k in range(n)]
    rhs = [Fraction(0)] * n
    rhs[deriv] = Fraction(math.factorial(deriv)) / Fraction(delta) ** deriv
    # c = A^T (A A^T)^-1 rhs, by Gauss-Jordan elimination on A A^T.
    aug = [[sum(a[i][j] * a[k][j] for j in range(window)) for k in range(n)] + [rhs[i]]
           for i in range(n)]
    for i in range(n):
        piv = aug[i][i]
        aug[i] = [v / piv for v in aug[i]]
        for k in range(n):
            if k != i:
                f = aug[k][i]
                aug[k] = [vk - f * vi for vk, vi in zip(aug[k], aug[i])]
    y = [aug[i][n] for i in range(n)]
    return [float(sum(a[k][j] * y[k] for k in range(n))) for j in range(window)]


def main():
    os.makedirs(OUT, exist_ok=True)
    for old in os.listdir(OUT):
        os.remove(os.path.join(OUT, old))

    # --- inputs -------------------------------------------------------------------------------
    rng = np.random.default_rng(20240401)
    T, D = 80, 3
    x = np.cumsum(rng.normal(0.0, 1.0, size=(T, D)), axis=0)
    spikes = rng.choice(T * D, size=8, replace=False)
    x.flat[spikes] += rng.choice([-25.0, 25.0], size=8)
    write("input.csv", x, "cumsum of N(0,1) steps, 80x3, 8 spikes of +-25 (seed 20240401)")

    short = np.array([[1.0, -2.0], [4.0, 0.5], [-3.0, 7.0], [2.5, 2.0], [0.0, -1.0]])
    write("short.csv", short, "5x2 hand-written values (windows longer than the series)")

    # Non-uniform, strictly increasing timestamps for the derivatives.
    times = np.cumsum(0.005 + 0.02 * rng.random(T))
    write("times.csv", times, "cumsum of 0.005 + 0.02*U(0,1), 80 frames", header=["time"])

    xn = x[:60].copy()
    xn[10, 0] = np.nan  # a single missing value
    xn[30:33, 1] = np.nan  # a short gap (shorter than the windows)
    xn[40:52, 2] = np.nan  # a long gap (longer than the windows)
    xn[0, 1] = np.nan  # at the start
    xn[59, 0] = np.nan  # at the end
    write("nan_input.csv", xn, "input.csv rows 0..59 with NaN at (10,0) (30:33,1) (40:52,2) "
          "(0,1) (59,0)")

    modes = ["reflect", "nearest", "mirror", "constant", "wrap"]

    # --- median -------------------------------------------------------------------------------
    for k in [1, 3, 5, 7, 9, 11, 21, 25, 31, 41]:
        write(f"median_k{k}_reflect.csv", ndimage.median_filter(x, size=(k, 1), mode="reflect"),
              f"scipy.ndimage.median_filter(x, size=({k}, 1), mode='reflect')")
    for mode in modes:
        write(f"median_k7_{mode}.csv",
              ndimage.median_filter(x, size=(7, 1), mode=mode, cval=-0.5),
              f"scipy.ndimage.median_filter(x, size=(7, 1), mode='{mode}', cval=-0.5)")
    twice = ndimage.median_filter(ndimage.median_filter(x, size=(7, 1)), size=(7, 1))
    write("median_k7_reflect_repeat2.csv", twice,
          "scipy.ndimage.median_filter(scipy.ndimage.median_filter(x, size=(7, 1)), size=(7, 1))")
    for mode in modes:
        write(f"short_median_k13_{mode}.csv",
              ndimage.median_filter(short, size=(13, 1), mode=mode, cval=0.75),
              f"scipy.ndimage.median_filter(short, size=(13, 1), mode='{mode}', cval=0.75)")

    # --- Gaussian -----------------------------------------------------------------------------
    for sigma in [0.7, 2.0, 3.5]:
        for mode in modes:
            write(f"gaussian_s{sigma}_{mode}.csv",
                  ndimage.gaussian_filter1d(x, sigma, axis=0, mode=mode, cval=0.25),
                  f"scipy.ndimage.gaussian_filter1d(x, {sigma}, axis=0, mode='{mode}', cval=0.25)")
    write("gaussian_s2.0_t2.5_reflect.csv",
          ndimage.gaussian_filter1d(x, 2.0, axis=0, truncate=2.5),
          "scipy.ndimage.gaussian_filter1d(x, 2.0, axis=0, truncate=2.5)")
    write("gaussian_s1.5_r2_reflect.csv", ndimage.gaussian_filter1d(x, 1.5, axis=0, radius=2),
          "scipy.ndimage.gaussian_filter1d(x, 1.5, axis=0, radius=2)")
    for mode in modes:
        write(f"short_gaussian_s3.0_{mode}.csv",
              ndimage.gaussian_filter1d(short, 3.0, axis=0, mode=mode, cval=0.75),
              f"scipy.ndimage.gaussian_filter1d(short, 3.0, axis=0, mode='{mode}', cval=0.75)")

    # --- moving average -----------------------------------------------------------------------
    for k in [1, 3, 7, 15]:
        write(f"uniform_k{k}_reflect.csv", ndimage.uniform_filter1d(x, k, axis=0),
              f"scipy.ndimage.uniform_filter1d(x, {k}, axis=0)")
    for mode in modes:
        write(f"uniform_k5_{mode}.csv",
              ndimage.uniform_filter1d(x, 5, axis=0, mode=mode, cval=1.5),
              f"scipy.ndimage.uniform_filter1d(x, 5, axis=0, mode='{mode}', cval=1.5)")
    for mode in modes:
        write(f"short_uniform_k11_{mode}.csv",
              ndimage.uniform_filter1d(short, 11, axis=0, mode=mode, cval=0.75),
              f"scipy.ndimage.uniform_filter1d(short, 11, axis=0, mode='{mode}', cval=0.75)")

    # --- Savitzky-Golay -----------------------------------------------------------------------
    sg_cases = [  # window, polyorder, deriv, delta, mode, cval
        (5, 2, 0, 1.0, "interp", 0.0),
        (7, 3, 0, 1.0, "interp", 0.0),
        (11, 4, 0, 1.0, "interp", 0.0),
        (7, 2, 1, 0.01, "interp", 0.0),
        (9, 3, 2, 0.5, "interp", 0.0),
        (21, 6, 0, 1.0, "interp", 0.0),
        (3, 0, 0, 1.0, "interp", 0.0),
        (7, 2, 0, 1.0, "mirror", 0.0),
        (7, 2, 0, 1.0, "nearest", 0.0),
        (7, 2, 0, 1.0, "constant", 0.5),
        (7, 2, 0, 1.0, "wrap", 0.0),
        (9, 3, 1, 0.1, "mirror", 0.0),
    ]
    for w, p, d, delta, mode, cval in sg_cases:
        name = f"savgol_w{w}_p{p}_d{d}_{mode}.csv"
        write(name, signal.savgol_filter(x, w, p, deriv=d, delta=delta, axis=0, mode=mode,
                                         cval=cval),
              f"scipy.signal.savgol_filter(x, {w}, {p}, deriv={d}, delta={delta}, axis=0, "
              f"mode='{mode}', cval={cval})")
    # scipy.signal.savgol_filter has no 'reflect'; the same coefficients through ndimage do.
    write("savgol_w7_p2_d0_reflect.csv",
          ndimage.convolve1d(x, signal.savgol_coeffs(7, 2), axis=0, mode="reflect"),
          "scipy.ndimage.convolve1d(x, scipy.signal.savgol_coeffs(7, 2), axis=0, mode='reflect')")
    write("short_savgol_w5_p2_d0_interp.csv", signal.savgol_filter(short, 5, 2, axis=0),
          "scipy.signal.savgol_filter(short, 5, 2, axis=0)")
    for mode in ["mirror", "nearest", "constant", "wrap"]:
        write(f"short_savgol_w9_p3_d0_{mode}.csv",
              signal.savgol_filter(short, 9, 3, axis=0, mode=mode, cval=0.75),
              f"scipy.signal.savgol_filter(short, 9, 3, axis=0, mode='{mode}', cval=0.75)")
    coeffs = [(5, 2, 0, 1.0), (7, 3, 1, 0.5), (11, 4, 2, 1.0), (21, 6, 0, 1.0)]
    for w, p, d, delta in coeffs:
        # use='dot': coefficient j multiplies x[t - w//2 + j] (correlation order).
        write(f"savgol_coeffs_w{w}_p{p}_d{d}.csv",
              signal.savgol_coeffs(w, p, deriv=d, delta=delta, use="dot"),
              f"scipy.signal.savgol_coeffs({w}, {p}, deriv={d}, delta={delta}, use='dot')",
              header=["coefficient"])
        # scipy solves the unscaled Vandermonde system in floating point and
        # loses digits for long windows (1.4e-12 for 21/6); these are exact.
        write(f"savgol_coeffs_exact_w{w}_p{p}_d{d}.csv", exact_savgol_coeffs(w, p, d, delta),
              f"exact rational least-squares coefficients for ({w}, {p}, deriv={d}, "
              f"delta={delta}), rounded once to double", header=["coefficient"])

    # --- derivatives --------------------------------------------------------------------------
    write("gradient_times.csv", np.gradient(x, times, axis=0),
          "numpy.gradient(x, times, axis=0)  # edge_order=1")
    write("gradient2_times.csv", np.gradient(np.gradient(x, times, axis=0), times, axis=0),
          "numpy.gradient(numpy.gradient(x, times, axis=0), times, axis=0)")
    write("gradient_rate50.csv", np.gradient(x, 1 / 50.0, axis=0),
          "numpy.gradient(x, 1 / 50.0, axis=0)")
    write("gradient2_rate50.csv",
          np.gradient(np.gradient(x, 1 / 50.0, axis=0), 1 / 50.0, axis=0),
          "numpy.gradient(numpy.gradient(x, 1 / 50.0, axis=0), 1 / 50.0, axis=0)")
    write("nan_gradient_times.csv", np.gradient(xn, times[:60], axis=0),
          "numpy.gradient(nan_input, times[:60], axis=0)")

    # --- NaN semantics (our choice, computed independently with numpy) -------------------------
    # Median, NanPolicy::kIgnore: the median of the window's non-NaN values
    # (numpy.nanmedian), NaN where the input is NaN. kPropagate: NaN when the
    # window holds a NaN. Both with the reflect extension (numpy.pad 'symmetric').
    def windows(a, k):
        r = k // 2
        p = np.pad(a, ((r, r), (0, 0)), mode="symmetric")
        return np.stack([p[t:t + k] for t in range(a.shape[0])])  # T x k x D

    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN windows
        wn = windows(xn, 5)
        med = np.nanmedian(wn, axis=1)
        med[np.isnan(xn)] = np.nan
        write("nan_median_k5_ignore.csv", med,
              "numpy.nanmedian over reflect windows of 5 (numpy.pad 'symmetric'), NaN where "
              "nan_input is NaN")
        medp = np.median(wn, axis=1)  # NaN whenever the window holds one
        write("nan_median_k5_propagate.csv", medp,
              "numpy.median over reflect windows of 5 (NaN when the window holds one)")
        # Gaussian / moving average, kIgnore: normalised convolution over the
        # non-NaN values, NaN where the input is NaN; kPropagate: plain correlation.
        sigma = 1.5
        r = int(4.0 * sigma + 0.5)
        g = np.exp(-0.5 / sigma**2 * np.arange(-r, r + 1) ** 2)
        g /= g.sum()
        wg = windows(xn, 2 * r + 1)
        valid = ~np.isnan(wg)
        num = np.where(valid, wg, 0.0) * g[None, :, None]
        gi = num.sum(axis=1) / (valid * g[None, :, None]).sum(axis=1)
        gi[np.isnan(xn)] = np.nan
        write("nan_gaussian_s1.5_ignore.csv", gi,
              "normalised Gaussian (sigma 1.5, truncate 4) over the non-NaN values of reflect "
              "windows, NaN where nan_input is NaN")
        write("nan_gaussian_s1.5_propagate.csv", ndimage.gaussian_filter1d(xn, 1.5, axis=0),
              "scipy.ndimage.gaussian_filter1d(nan_input, 1.5, axis=0)")
        wu = windows(xn, 5)
        ui = np.nanmean(wu, axis=1)
        ui[np.isnan(xn)] = np.nan
        write("nan_uniform_k5_ignore.csv", ui,
              "numpy.nanmean over reflect windows of 5, NaN where nan_input is NaN")
        write("nan_uniform_k5_propagate.csv", np.mean(wu, axis=1),
              "numpy.mean over reflect windows of 5 (NaN when the window holds one)")
        write("nan_savgol_w7_p2_mirror.csv",
              signal.savgol_filter(xn, 7, 2, axis=0, mode="mirror"),
              "scipy.signal.savgol_filter(nan_input, 7, 2, axis=0, mode='mirror')")

    # --- scaling ------------------------------------------------------------------------------
    # Training sequences: nan_input rows [0, 25), [25, 45), [45, 60).
    seqs = [xn[0:25], xn[25:45], xn[45:60]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        mins = np.array([np.nanmin(s, axis=0) for s in seqs])
        maxs = np.array([np.nanmax(s, axis=0) for s in seqs])
    lo = np.nanmean(mins, axis=0)  # seed 001 §4.3: average of the per-sequence minima
    hi = np.nanmean(maxs, axis=0)
    write("minmax_params.csv", np.vstack([lo, hi - lo]),
          "rows offset, scale: mean over sequences nan_input[0:25], [25:45], [45:60] of "
          "numpy.nanmin / numpy.nanmax per channel")
    write("minmax_applied.csv", (x - lo) / (hi - lo), "(input - offset) / scale")
    allrows = np.vstack(seqs)
    mean = np.nanmean(allrows, axis=0)
    std = np.nanstd(allrows, axis=0)
    write("zscore_params.csv", np.vstack([mean, std]),
          "rows offset, scale: numpy.nanmean / numpy.nanstd (ddof=0) over nan_input[0:60]")
    write("zscore_applied.csv", (x - mean) / std, "(input - offset) / scale")

    # --- seed 001 §4.3 chain ------------------------------------------------------------------
    # Two demonstrations of 3-D hand positions with tracker spikes and non-uniform
    # timestamps: median 7 twice -> Gaussian sigma 2 -> [position, velocity] ->
    # min-max scaling fitted on both (average of per-sequence minima and maxima).
    crng = np.random.default_rng(1)
    chain_in, chain_t, feats = [], [], []
    for n in [90, 70]:
        t = np.cumsum(0.008 + 0.004 * crng.random(n))
        s = np.linspace(0, 1, n)[:, None]
        pos = np.hstack([np.sin(3 * s), np.cos(2 * s), s ** 2]) + crng.normal(0, 0.01, (n, 3))
        idx = crng.choice(n * 3, size=5, replace=False)
        pos.flat[idx] += 3.0
        chain_in.append(pos)
        chain_t.append(t)
        m = ndimage.median_filter(ndimage.median_filter(pos, size=(7, 1)), size=(7, 1))
        g = ndimage.gaussian_filter1d(m, 2.0, axis=0)
        v = np.gradient(g, t, axis=0)
        feats.append(np.hstack([g, v]))
    fmins = np.mean([f.min(axis=0) for f in feats], axis=0)
    fmaxs = np.mean([f.max(axis=0) for f in feats], axis=0)
    for i in range(2):
        write(f"chain{i}_input.csv", np.hstack([chain_t[i][:, None], chain_in[i]]),
              f"seed 001 chain input {i}: time, x, y, z", header=["time", "x", "y", "z"])
        write(f"chain{i}_output.csv", (feats[i] - fmins) / (fmaxs - fmins),
              "min-max(hstack(g, numpy.gradient(g, t, axis=0))) with g = "
              "scipy.ndimage.gaussian_filter1d(scipy.ndimage.median_filter(scipy.ndimage."
              "median_filter(x, size=(7, 1)), size=(7, 1)), 2.0, axis=0), offsets/scales averaged "
              "over both sequences")

    with open(os.path.join(OUT, "MANIFEST.tsv"), "w", newline="\n") as f:
        f.write(f"# written by tests/reference/make_signal_fixtures.py with numpy "
                f"{np.__version__}, scipy {scipy.__version__}\n")
        f.write("file\tcall\n")
        for name, call in manifest:
            f.write(f"{name}\t{call}\n")
    print(f"wrote {len(manifest)} files to {os.path.normpath(OUT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
