#!/usr/bin/env python3
"""The Python API on the shared harness's HMM workloads (../shared/bench, issue 20).

Usage: python_bench.py WORKLOAD_ROOT CLI [W1 W2 W3]  (PYTHONPATH = build/release/python)

One JSON line per measurement, {"peer": "apprentice-python", "workload", "task",
"threads", "seconds", "loglik", ...}, tasks as the harness's runners (forward and
viterbi under the init model, train = exactly 10 Baum-Welch updates from it):
- forward / viterbi: apprentice.models.Hmm (the engine's model, built from
  meta.json "init") .score / .decode over the whole workload;
- train: apprentice.hmm's estimator (GaussianHMM / CategoricalHMM, init_params="",
  tol=-inf, n_iter=10) started from the same init model;
- call: the cost of one .score call on a one-frame sequence (the binding's
  fixed cost per call: argument conversion, GIL release, dispatch), microseconds;
- fit / cli_fit: apprentice.models.Hmm.fit and `apprentice hmm fit` on the same
  sequences with the same options (k-means start, 10 updates, tolerance 0), the
  CLI reading them from CSV files (its seconds include process start and parsing);
  the two model files are compared byte for byte ("same_file").
Each time is the minimum of 3 runs.
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

from apprentice import hmm
from apprentice.models import Hmm

REPEATS = 3


def best(f):
    out, times = None, []
    for _ in range(REPEATS):
        t = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t)
    return min(times), out


def emit(workload, task, seconds, loglik=None, **extra):
    threads = int(os.environ.get("OMP_NUM_THREADS", "0") or 0)
    line = {"peer": "apprentice-python", "workload": workload, "task": task, "threads": threads,
            "seconds": seconds, "loglik": loglik, **extra}
    print(json.dumps(line), flush=True)


def load(directory):
    meta = json.loads((directory / "meta.json").read_text())
    lengths = [int(v) for v in (directory / "lengths.txt").read_text().split()]
    if meta["kind"] == "discrete":
        X = np.fromfile(directory / "X.i32", dtype="<i4").reshape(-1, 1)
    else:
        X = np.fromfile(directory / "X.f64", dtype="<f8").reshape(-1, meta["D"])
    return meta, X, lengths


def engine_model(meta):
    """The init model as an engine Hmm (rows renormalised as hmm_bench.cc does)."""
    init = meta["init"]
    start = np.asarray(init["startprob"])
    trans = np.asarray(init["transmat"])
    doc = json.loads(Hmm.fit(np.zeros((4, 1), dtype=np.int32), n_states=1,
                             emission="categorical").to_json())
    doc["states"] = len(start)
    doc["initial"] = (start / start.sum()).tolist()
    doc["transmat"] = (trans / trans.sum(axis=1, keepdims=True)).tolist()
    if meta["kind"] == "discrete":
        e = np.asarray(init["emissionprob"])
        doc["emission"] = {"type": "categorical", "symbols": e.shape[1],
                           "probabilities": (e / e.sum(axis=1, keepdims=True)).tolist()}
    else:
        doc["emission"] = {"type": "gaussian-diag", "dimensions": meta["D"],
                           "means": init["means"], "variances": init["vars"]}
    return Hmm.from_json(json.dumps(doc))


def estimator(meta):
    init = meta["init"]
    common = dict(n_iter=10, tol=-np.inf, init_params="", implementation="scaling")
    if meta["kind"] == "discrete":
        m = hmm.CategoricalHMM(meta["N"], n_features=meta["M"], **common)
        e = np.asarray(init["emissionprob"])
        m.emissionprob_ = e / e.sum(axis=1, keepdims=True)
    else:
        m = hmm.GaussianHMM(meta["N"], covariance_type="diag", min_covar=1e-3, **common)
        m.means_ = np.asarray(init["means"])
        m.covars_ = np.asarray(init["vars"])
    start, trans = np.asarray(init["startprob"]), np.asarray(init["transmat"])
    m.startprob_ = start / start.sum()
    m.transmat_ = trans / trans.sum(axis=1, keepdims=True)
    return m


def main():
    root, cli = pathlib.Path(sys.argv[1]), sys.argv[2]
    for name in sys.argv[3:] or ["W1", "W2", "W3"]:
        meta, X, lengths = load(root / name)
        model = engine_model(meta)
        s, ll = best(lambda: model.score(X, lengths))
        emit(name, "forward", s, ll)
        s, (lp, _) = best(lambda: model.decode(X, lengths))
        emit(name, "viterbi", s, lp)
        s, m = best(lambda: estimator(meta).fit(X, lengths))
        emit(name, "train", s, m.score(X, lengths))
        one = np.ascontiguousarray(X[:1])
        calls = 20000
        t = time.perf_counter()
        for _ in range(calls):
            model.score(one)
        emit(name, "call", (time.perf_counter() - t) / calls, None,
             microseconds=1e6 * (time.perf_counter() - t) / calls)
        # File to file: the same fit from Python and from the CLI.
        kind = "categorical" if meta["kind"] == "discrete" else "gaussian-diag"
        with tempfile.TemporaryDirectory() as tmp:
            tmp = pathlib.Path(tmp)
            data = tmp / "data"
            data.mkdir()
            start = 0
            names = ",".join(f"c{j}" for j in range(X.shape[1]))
            fmt = "%d" if meta["kind"] == "discrete" else "%.17g"
            for k, n in enumerate(lengths):
                np.savetxt(data / f"s{k:04d}.csv", X[start:start + n], delimiter=",",
                           header=names, comments="", fmt=fmt)
                start += n
            args = [cli, "-q", "hmm", "fit", str(data), "--states", str(meta["N"]), "--emission",
                    kind, "--iterations", "10", "--tolerance", "0", "-o", str(tmp / "cli.json")]
            s_cli, _ = best(lambda: subprocess.run(args, check=True))
            fit = lambda: Hmm.fit(X, lengths, n_states=meta["N"], emission=kind, iterations=10,
                                  tolerance=0.0)
            s_py, fitted = best(fit)
            command = json.loads((tmp / "cli.json").read_text())["provenance"]["command_line"]
            fitted.save(str(tmp / "py.json"), command_line=command)
            same = (tmp / "py.json").read_bytes() == (tmp / "cli.json").read_bytes()
            emit(name, "fit", s_py, fitted.score(X, lengths), same_file=same)
            emit(name, "cli_fit", s_cli, None, same_file=same)


if __name__ == "__main__":
    main()
