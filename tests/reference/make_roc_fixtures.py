#!/usr/bin/python3
"""Writes the scikit-learn reference fixtures of eval/roc (tests/data/reference/roc/).

Run once with Debian's scikit-learn (python3-sklearn, 1.2.1 when written) when
a case is added; the C++ test (tests/eval/roc_test.cc) only reads the CSV
files, so `make test` does not need Python:

    /usr/bin/python3 tests/reference/make_roc_fixtures.py

Per case NAME: NAME_input.csv (score, positive: 1 = known, 0 = unknown),
NAME_roc.csv (threshold, fpr, tpr of
sklearn.metrics.roc_curve(positive, score, drop_intermediate=False)) and
NAME_auc.csv (roc_auc_score). Values are printed with "%.17g". scikit-learn
1.2 writes max(score) + 1 as the first threshold, the C++ curve +infinity
(the same point, (0, 0): nothing accepted); the test compares that point's
rates only. Inputs are fixed pseudo-random data (numpy.random.default_rng with
fixed seeds), so running the script again rewrites identical files for the
same numpy/scikit-learn versions. MANIFEST.tsv lists each case.
"""
import os

import numpy as np
import sklearn
from sklearn.metrics import roc_auc_score, roc_curve

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data", "reference", "roc")


def write(name, columns, header):
    m = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    with open(os.path.join(ROOT, name), "w", newline="\n") as f:
        f.write(",".join(header) + "\n")
        for row in m:
            f.write(",".join("%.17g" % v for v in row) + "\n")


def case(name, score, positive, manifest, what):
    positive = np.asarray(positive, dtype=int)
    fpr, tpr, thresholds = roc_curve(positive, score, drop_intermediate=False)
    write(f"{name}_input.csv", [score, positive], ["score", "positive"])
    write(f"{name}_roc.csv", [thresholds, fpr, tpr], ["threshold", "fpr", "tpr"])
    write(f"{name}_auc.csv", [[roc_auc_score(positive, score)]], ["auroc"])
    manifest.append((name, what))


def main():
    os.makedirs(ROOT, exist_ok=True)
    manifest = []
    rng = np.random.default_rng(20261224)
    # Continuous scores, no ties: knowns N(1, 1), unknowns N(0, 1).
    pos = rng.integers(0, 2, 200)
    case("continuous", rng.normal(0, 1, 200) + pos, pos, manifest,
         "200 series, positive ~ Bernoulli(1/2), score N(positive, 1) (seed 20261224)")
    # Heavy ties: scores rounded to one decimal.
    pos = rng.integers(0, 2, 150)
    case("ties", np.round(rng.normal(0, 1, 150) + 0.7 * pos, 1), pos, manifest,
         "150 series, score N(0.7 positive, 1) rounded to 0.1 (same generator)")
    # Few distinct values and an unbalanced truth (20 % negatives).
    pos = (rng.random(60) < 0.8).astype(int)
    case("unbalanced", rng.integers(0, 5, 60) + pos, pos, manifest,
         "60 series, 80 % positive, integer scores in 0..5 (same generator)")
    # The score says nothing: AUROC near 1/2.
    pos = rng.integers(0, 2, 300)
    case("uninformative", rng.normal(0, 1, 300), pos, manifest,
         "300 series, score N(0, 1) independent of the truth (same generator)")
    with open(os.path.join(ROOT, "MANIFEST.tsv"), "w", newline="\n") as f:
        f.write(f"# numpy {np.__version__}, scikit-learn {sklearn.__version__}\n")
        for name, what in manifest:
            f.write(f"{name}\t{what}\n")


if __name__ == "__main__":
    main()
