"""apprentice.hmm reproduces hmmlearn 0.3.3 on the shared workloads.

Started from the harness's initial models (meta.json "init"; init_params=""
so nothing is redrawn), the estimators give hmmlearn's recorded
log-likelihoods (../shared/bench/results_2026-12-24.jsonl, its scaling
implementation) for the forward pass, Viterbi and 10 Baum-Welch updates on
W1-W3 to 1e-9 relative; and the E-step log-likelihood of the 10th update
(monitor_.history[-1], hmmlearn's last_em_loglik). W5 (GMM emissions) differs
by hmmlearn's variance update: the figure is checked here and documented in
docs/python.md. Skipped when ../shared/bench is absent.
"""

import numpy as np
import pytest

from apprentice import hmm

RTOL = 1e-9


def _chain(init):
    # The harness writes probabilities with limited digits; hmmlearn's runner
    # and bench/hmm_bench.cc renormalise the rows.
    return (np.asarray(init["startprob"]) / np.sum(init["startprob"]),
            np.asarray(init["transmat"]) / np.sum(init["transmat"], axis=1, keepdims=True))


def make_model(w, n_iter=10):
    """The estimator of workload w, set to its initial model, for n_iter updates exactly."""
    init, meta = w.meta["init"], w.meta
    common = dict(n_iter=n_iter, tol=-np.inf, init_params="", implementation="scaling")
    if meta["kind"] == "discrete":
        m = hmm.CategoricalHMM(meta["N"], n_features=meta["M"], **common)
        e = np.asarray(init["emissionprob"])
        m.emissionprob_ = e / e.sum(axis=1, keepdims=True)
    elif meta["kind"] == "gauss_diag":
        m = hmm.GaussianHMM(meta["N"], covariance_type="diag", min_covar=1e-3, **common)
        m.means_ = np.asarray(init["means"])
        m.covars_ = np.asarray(init["vars"])
    else:
        m = hmm.GMMHMM(meta["N"], n_mix=meta["K"], covariance_type="diag", min_covar=1e-3,
                       **common)
        weights = np.asarray(init["weights"])
        m.weights_ = weights / weights.sum(axis=1, keepdims=True)
        m.means_ = np.asarray(init["means"])
        m.covars_ = np.asarray(init["vars"])
    m.startprob_, m.transmat_ = _chain(init)
    return m


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.mark.parametrize("name", ["W1", "W2", "W3"])
def test_forward_and_viterbi_match_hmmlearn(name, workloads, hmmlearn_results):
    w = workloads[name]
    m = make_model(w)
    assert rel(m.score(w.X, w.lengths), hmmlearn_results[(name, "forward")]["loglik"]) < RTOL
    logprob, states = m.decode(w.X, w.lengths)
    assert rel(logprob, hmmlearn_results[(name, "viterbi")]["loglik"]) < RTOL
    assert states.shape == (len(w.X),) and states.min() >= 0 and states.max() < m.n_components


@pytest.mark.parametrize("name", ["W1", "W2", "W3"])
def test_ten_updates_match_hmmlearn(name, workloads, hmmlearn_results):
    w = workloads[name]
    m = make_model(w).fit(w.X, w.lengths)
    recorded = hmmlearn_results[(name, "train")]
    assert m.monitor_.iter == recorded["iterations"] == 10
    assert rel(m.monitor_.history[-1], recorded["last_em_loglik"]) < RTOL
    assert rel(m.score(w.X, w.lengths), recorded["loglik"]) < RTOL


def test_w5_differs_from_hmmlearn_by_its_variance_update(workloads, hmmlearn_results):
    # Forward and Viterbi agree; after 10 updates apprentice gives numpy-ref's
    # -951165.0966 (the textbook update, variances about the new means) where
    # hmmlearn gives -951403.2635 (its GMM variance update uses the old means):
    # 2.5e-4 relative, documented in docs/python.md.
    w = workloads["W5"]
    m = make_model(w)
    assert rel(m.score(w.X, w.lengths), hmmlearn_results[("W5", "forward")]["loglik"]) < RTOL
    assert rel(m.decode(w.X, w.lengths)[0], hmmlearn_results[("W5", "viterbi")]["loglik"]) < RTOL
    trained = m.fit(w.X, w.lengths).score(w.X, w.lengths)
    assert rel(trained, -951165.0965709229) < RTOL
    theirs = hmmlearn_results[("W5", "train")]["loglik"]
    assert trained > theirs
    assert 2.4e-4 < rel(trained, theirs) < 2.6e-4
