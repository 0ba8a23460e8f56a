#!/usr/bin/python3
"""Writes the scikit-learn reference fixtures of signal/pca and signal/kmeans
(tests/data/reference/pca/ and tests/data/reference/kmeans/).

Run once with Debian's scikit-learn (python3-sklearn, 1.2.1 when written) when
a case is added; the C++ tests (tests/signal/pca_test.cc, kmeans_test.cc) only
read the CSV files, so `make test` does not need Python:

    /usr/bin/python3 tests/reference/make_pca_kmeans_fixtures.py

Every file is a CSV with a header row, one row per line, values printed with
"%.17g" (repr-exact for doubles). MANIFEST.tsv in each folder lists each file
with the exact call that produced it. Inputs are fixed pseudo-random data
(numpy.random.default_rng with fixed seeds), so running the script again
rewrites identical files for the same numpy/scikit-learn versions.

PCA signs: scikit-learn 1.2 fixes the sign of each component from U
(svd_flip(u_based_decision=True)), which needs the training frames; the C++
PCA only keeps the moments, so it uses the rule of scikit-learn >= 1.5 (the
entry of largest magnitude of each component is positive). The script applies
that rule to scikit-learn's output (flipping the component and the matching
column of transform(); inverse_transform is unchanged), see flip_signs().
"""
import math
import os

import numpy as np
import sklearn
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "reference")
manifests = {}


def write(area, name, matrix, call, header=None):
    m = np.asarray(matrix, dtype=float)
    if m.ndim == 0:
        m = m.reshape(1, 1)
    if m.ndim == 1:
        m = m.reshape(-1, 1)
    cols = header or [f"c{i}" for i in range(m.shape[1])]
    with open(os.path.join(ROOT, area, name), "w", newline="\n") as f:
        f.write(",".join(cols) + "\n")
        for row in m:
            f.write(",".join("nan" if math.isnan(v) else "%.17g" % v for v in row) + "\n")
    manifests.setdefault(area, []).append((name, call))


def flip_signs(pca, scores):
    """The largest-|value| entry (first on ties) of each component positive."""
    comp = pca.components_.copy()
    scores = scores.copy()
    for i in range(comp.shape[0]):
        j = int(np.argmax(np.abs(comp[i])))
        if comp[i, j] < 0:
            comp[i] *= -1
            scores[:, i] *= -1
    return comp, scores


def pca_case(name, x, new, n_components, whiten=False):
    pca = PCA(n_components=n_components, svd_solver="full", whiten=whiten).fit(x)
    call = f"PCA(n_components={n_components!r}, svd_solver='full', whiten={whiten}).fit({name} input)"
    t = pca.transform(new)
    comp, t = flip_signs(pca, t)
    inv = pca.inverse_transform(pca.transform(new))
    prefix = f"{name}_{n_components}" + ("_whiten" if whiten else "")
    write("pca", prefix + "_mean.csv", pca.mean_, call + ".mean_")
    write("pca", prefix + "_components.csv", comp, call + ".components_ (sign rule, see script)")
    write("pca", prefix + "_explained_variance.csv", pca.explained_variance_,
          call + ".explained_variance_")
    write("pca", prefix + "_ratio.csv", pca.explained_variance_ratio_,
          call + ".explained_variance_ratio_")
    write("pca", prefix + "_transform.csv", t, call + ".transform(new) (sign rule)")
    write("pca", prefix + "_inverse.csv", inv, call + ".inverse_transform(transform(new))")
    return pca


def make_pca():
    rng = np.random.default_rng(20261214)
    # Five channels driven by two latent signals plus small independent noise,
    # with distinct spreads, so the eigenvalues are well separated.
    n = 240
    latent = rng.normal(size=(n, 2)) * np.array([3.0, 1.2])
    mixing = rng.normal(size=(2, 5))
    x = latent @ mixing + rng.normal(size=(n, 5)) * np.array([0.5, 0.4, 0.3, 0.2, 0.1])
    x += np.array([10.0, -4.0, 0.5, 100.0, -20.0])
    new = rng.normal(size=(7, 5)) * 3.0 + np.array([10.0, -4.0, 0.5, 100.0, -20.0])
    write("pca", "five_input.csv", x, "2 latent N(0,[3,1.2]) x N(0,1) mixing 2x5 + noise, 240x5 "
          "(seed 20261214), offset [10,-4,0.5,100,-20]")
    write("pca", "five_new.csv", new, "7x5 N(0,3) + offset (same generator)")
    pca_case("five", x, new, 0.8)
    pca_case("five", x, new, 0.95)
    pca_case("five", x, new, 0.95, whiten=True)
    full = pca_case("five", x, new, None)
    write("pca", "five_n_components.csv",
          [[PCA(n_components=f, svd_solver="full").fit(x).n_components_ for f in (0.8, 0.95)]],
          "PCA(n_components=f, svd_solver='full').fit(five input).n_components_, f = 0.8, 0.95",
          header=["f0.8", "f0.95"])
    del full

    # Fewer frames than channels: 5 frames of 8 channels (rank 4 after centring).
    few = rng.normal(size=(5, 8)) * np.array([4.0, 3.0, 2.0, 1.5, 1.0, 0.8, 0.5, 0.3])
    write("pca", "few_input.csv", few, "5x8 N(0, [4,3,2,1.5,1,0.8,0.5,0.3]) (same generator)")
    few_new = rng.normal(size=(3, 8))
    write("pca", "few_new.csv", few_new, "3x8 N(0,1) (same generator)")
    pca_case("few", few, few_new, 0.95)
    pca_case("few", few, few_new, 4)

    # One channel.
    one = rng.normal(size=(30, 1)) * 2.0 + 5.0
    one_new = np.array([[0.0], [5.0], [7.5]])
    write("pca", "one_input.csv", one, "30x1 N(5, 2) (same generator)")
    write("pca", "one_new.csv", one_new, "hand-written [0, 5, 7.5]")
    pca_case("one", one, one_new, 0.8)
    pca_case("one", one, one_new, 0.8, whiten=True)


def kmeans_case(name, x, init, **kw):
    km = KMeans(n_clusters=init.shape[0], init=init, n_init=1, algorithm="lloyd", **kw).fit(x)
    args = ", ".join(f"{k}={v!r}" for k, v in kw.items())
    call = f"KMeans(n_clusters={init.shape[0]}, init={name}_init, n_init=1, algorithm='lloyd'" + (
        f", {args}" if args else "") + f").fit({name} input)"
    prefix = name + "".join(f"_{k}{v}" for k, v in kw.items())
    write("kmeans", prefix + "_centers.csv", km.cluster_centers_, call + ".cluster_centers_")
    write("kmeans", prefix + "_labels.csv", km.labels_, call + ".labels_")
    write("kmeans", prefix + "_stats.csv", [[km.inertia_, km.n_iter_]],
          call + ".inertia_, .n_iter_", header=["inertia", "n_iter"])


def make_kmeans():
    rng = np.random.default_rng(20261215)
    # Three well separated 2-D blobs.
    centers = np.array([[0.0, 0.0], [10.0, 2.0], [4.0, 9.0]])
    blobs = np.vstack([c + rng.normal(size=(50, 2)) * 0.8 for c in centers])
    order = rng.permutation(len(blobs))
    blobs = blobs[order]
    write("kmeans", "blobs_input.csv", blobs,
          "3 blobs of 50 at (0,0), (10,2), (4,9), N(0, 0.8), shuffled (seed 20261215)")
    blobs_init = blobs[[0, 1, 2]]
    write("kmeans", "blobs_init.csv", blobs_init, "rows 0, 1, 2 of blobs input")
    kmeans_case("blobs", blobs, blobs_init)

    # Overlapping 3-D data, 5 clusters: many Lloyd iterations.
    mix = np.vstack([rng.normal(size=(60, 3)) * s + m for s, m in
                     [(1.0, [0, 0, 0]), (1.5, [3, 1, 0]), (0.7, [1, 4, 2]), (1.2, [-2, 2, 3]),
                      (1.0, [2, -2, 1])]])
    mix = mix[rng.permutation(len(mix))]
    write("kmeans", "mix_input.csv", mix, "5 overlapping 3-D Gaussians of 60, shuffled (same "
          "generator)")
    mix_init = mix[[3, 17, 42, 99, 250]]
    write("kmeans", "mix_init.csv", mix_init, "rows 3, 17, 42, 99, 250 of mix input")
    kmeans_case("mix", mix, mix_init)
    kmeans_case("mix", mix, mix_init, tol=0.0)
    kmeans_case("mix", mix, mix_init, max_iter=3)


def main():
    for area in ("pca", "kmeans"):
        os.makedirs(os.path.join(ROOT, area), exist_ok=True)
        for old in os.listdir(os.path.join(ROOT, area)):
            os.remove(os.path.join(ROOT, area, old))
    make_pca()
    make_kmeans()
    for area, rows in manifests.items():
        with open(os.path.join(ROOT, area, "MANIFEST.tsv"), "w", newline="\n") as f:
            f.write(f"# numpy {np.__version__}, scikit-learn {sklearn.__version__}\n")
            for name, call in rows:
                f.write(f"{name}\t{call}\n")


if __name__ == "__main__":
    main()
