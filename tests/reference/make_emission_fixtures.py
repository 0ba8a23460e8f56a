#!/usr/bin/python3
"""Writes the reference fixtures of the full-covariance emissions
(tests/data/reference/emissions/), read by tests/models/emissions_full_test.cc.

Run once with Debian's numpy/scipy (python3-numpy, python3-scipy) when a case is
added; the C++ tests only read the CSV files, so `make test` needs no Python:

    /usr/bin/python3 tests/reference/make_emission_fixtures.py

Every file is a CSV with a header row, values printed with "%.17g" (repr-exact
for doubles; NaN as "nan"). MANIFEST.tsv lists each file with the call that
produced it. Inputs come from numpy.random.default_rng with fixed seeds, so a
rerun rewrites identical files for the same numpy/scipy versions.

Cases:
  * a full-covariance Gaussian emission, N = 3 states over D = 4 dimensions:
    log N(x_t; mu_i, Sigma_i) by scipy.stats.multivariate_normal.logpdf; frames
    with NaN use the marginal over the observed dimensions (the sub-mean and the
    sub-covariance, again through multivariate_normal.logpdf); a frame with
    every value missing has log-likelihood 0;
  * a mixture of K = 2 full-covariance Gaussians per state over the same
    frames: the component terms log w_ik + log N(x_t; mu_ik, Sigma_ik), and the
    state log-likelihood by a brute-force log-sum-exp in numpy (maximum shift,
    then log of the sum of exponentials).
"""
import math
import os

import numpy as np
import scipy
from scipy.stats import multivariate_normal

OUT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "reference",
                   "emissions")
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


def random_spd(rng, d, condition_boost):
    a = rng.normal(size=(d, d))
    s = a @ a.T + condition_boost * np.eye(d)
    return 0.5 * (s + s.T)


def marginal_logpdf(x, mean, cov):
    """log N(x_o; mean_o, cov_oo) over the observed (non-NaN) entries; 0 if none."""
    o = ~np.isnan(x)
    if not o.any():
        return 0.0
    return float(multivariate_normal.logpdf(x[o], mean=mean[o], cov=cov[np.ix_(o, o)]))


def main():
    os.makedirs(OUT, exist_ok=True)
    rng = np.random.default_rng(20261214)
    n, d, k, t = 3, 4, 2, 40
    means = rng.normal(scale=3.0, size=(n, d))
    covs = [random_spd(rng, d, 0.25 + i) for i in range(n)]
    # Frames around the states (and a few far away), with missing values in
    # several patterns: one missing, two missing, all but one, all missing.
    frames = np.empty((t, d))
    for r in range(t):
        i = r % n
        frames[r] = rng.multivariate_normal(means[i], covs[i])
    frames[5] *= 4.0
    missing = {3: [1], 7: [0, 2], 8: [0, 2], 11: [3], 12: [0, 1, 3], 17: [0, 1, 2, 3],
               21: [2], 25: [1, 2], 30: [0, 1, 2, 3], 33: [1], 38: [0, 3]}
    for r, dims in missing.items():
        frames[r, dims] = np.nan
    write("frames.csv", frames, "rng.multivariate_normal around the states, NaN = missing")
    write("full_means.csv", means, "rng.normal(scale=3.0, size=(3, 4))")
    write("full_covariances.csv", np.vstack(covs),
          "A A^T + (0.25 + i) I per state, stacked (row i*4 + a)")
    loglik = np.array([[marginal_logpdf(x, means[i], covs[i]) for i in range(n)] for x in frames])
    write("full_loglik.csv", loglik,
          f"scipy {scipy.__version__} multivariate_normal.logpdf(x_o, mean_o, cov_oo)")

    weights = rng.dirichlet(np.ones(k), size=n)
    gmm_means = [[means[i] + rng.normal(scale=1.5, size=d) for _ in range(k)] for i in range(n)]
    gmm_covs = [[random_spd(rng, d, 0.5 + 0.5 * j) for j in range(k)] for i in range(n)]
    write("gmm_weights.csv", weights, "rng.dirichlet(ones(2), size=3)")
    write("gmm_means.csv", np.array([m for state in gmm_means for m in state]),
          "state means + rng.normal(scale=1.5), row i*2 + k")
    write("gmm_covariances.csv", np.vstack([c for state in gmm_covs for c in state]),
          "A A^T + (0.5 + 0.5 k) I, stacked (row (i*2 + k)*4 + a)")
    components = np.array([[math.log(weights[i, j]) + marginal_logpdf(x, gmm_means[i][j],
                                                                      gmm_covs[i][j])
                            for i in range(n) for j in range(k)] for x in frames])
    write("gmm_components.csv", components, "log w_ik + multivariate_normal.logpdf (marginal)")
    lse = np.empty((t, n))
    for r in range(t):
        for i in range(n):
            terms = components[r, i * k:(i + 1) * k]
            m = terms.max()
            lse[r, i] = m + math.log(np.exp(terms - m).sum())
    write("gmm_loglik.csv", lse, f"numpy {np.__version__} brute-force log-sum-exp of the components")

    with open(os.path.join(OUT, "MANIFEST.tsv"), "w", newline="\n") as f:
        f.write("file\tcall\n")
        for name, call in manifest:
            f.write(f"{name}\t{call}\n")


if __name__ == "__main__":
    main()
