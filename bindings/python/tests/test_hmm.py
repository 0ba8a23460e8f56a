"""apprentice.hmm's estimators: hmmlearn's API, shapes and conventions, errors."""

import threading

import numpy as np
import pytest

import apprentice
from apprentice import hmm
from apprentice._apprentice import hmm as engine


def truth(covariance_type="diag"):
    """A 3-state, 2-feature GaussianHMM with well separated states."""
    m = hmm.GaussianHMM(3, covariance_type=covariance_type, random_state=7)
    m.startprob_ = np.array([0.6, 0.3, 0.1])
    m.transmat_ = np.array([[0.8, 0.1, 0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8]])
    m.means_ = np.array([[0.0, 0.0], [4.0, -4.0], [8.0, 8.0]])
    m.covars_ = (np.ones((3, 2)) * 0.5 if covariance_type == "diag"
                 else np.tile(np.array([[0.5, 0.2], [0.2, 0.5]]), (3, 1, 1)))
    return m


@pytest.fixture(scope="module")
def data():
    X, Z = truth().sample(600, random_state=1)
    return X, Z, [200, 250, 150]


@pytest.mark.parametrize("covariance_type", ["diag", "full"])
def test_fit_recovers_the_generating_model(covariance_type, data):
    X, _, lengths = data
    m = hmm.GaussianHMM(3, covariance_type=covariance_type, n_iter=50, random_state=0)
    m.fit(X, lengths)
    order = np.argsort(m.means_[:, 0])
    np.testing.assert_allclose(m.means_[order], truth().means_, atol=0.25)
    assert m.n_features == 2
    assert m.covars_.shape == (3, 2, 2)  # hmmlearn: full matrices for every type.
    assert m.monitor_.converged and m.monitor_.iter < 50
    history = list(m.monitor_.history)
    assert all(b >= a - 1e-6 for a, b in zip(history, history[1:]))  # EM is monotone.


def test_scores_posteriors_and_decoding_agree(data):
    X, Z, lengths = data
    m = truth()
    logprob, posteriors = m.score_samples(X, lengths)
    assert logprob == pytest.approx(m.score(X, lengths), rel=1e-12)
    parts = np.split(X, np.cumsum(lengths)[:-1])
    assert m.score(X, lengths) == pytest.approx(sum(m.score(p) for p in parts), rel=1e-12)
    assert posteriors.shape == (600, 3)
    np.testing.assert_allclose(posteriors.sum(axis=1), 1.0, atol=1e-12)
    np.testing.assert_array_equal(m.predict_proba(X, lengths), posteriors)
    vit_logprob, states = m.decode(X, lengths)
    assert vit_logprob < logprob  # One path is less likely than all of them.
    assert (states == Z).mean() > 0.98
    np.testing.assert_array_equal(m.predict(X, lengths), states)
    map_logprob, map_states = m.decode(X, lengths, algorithm="map")
    np.testing.assert_array_equal(map_states, posteriors.argmax(axis=1))
    assert map_logprob == pytest.approx(posteriors.max(axis=1).sum())  # hmmlearn's figure.


def test_params_freeze_what_they_leave_out(data):
    X, _, lengths = data
    m = truth()
    m.set_params(params="mc", init_params="", n_iter=3)
    start, trans = m.startprob_.copy(), m.transmat_.copy()
    m.fit(X, lengths)
    np.testing.assert_array_equal(m.startprob_, start)
    np.testing.assert_array_equal(m.transmat_, trans)
    m = truth().set_params(params="st", init_params="", n_iter=3)
    means = m.means_.copy()
    m.fit(X, lengths)
    np.testing.assert_array_equal(m.means_, means)
    assert not np.array_equal(m.transmat_, truth().transmat_)


def test_init_params_keep_what_is_set(data):
    X, _, lengths = data
    m = truth().set_params(init_params="st", n_iter=0)
    m.fit(X, lengths)
    np.testing.assert_array_equal(m.means_, truth().means_)
    np.testing.assert_allclose(m.transmat_, 1 / 3)


class StopAtThree(hmm.ConvergenceMonitor):
    @property
    def converged(self):
        return self.iter == 3


def test_custom_and_verbose_monitors_decide_per_iteration(data, capsys):
    X, _, lengths = data
    fast = hmm.GaussianHMM(3, n_iter=3, tol=-np.inf, random_state=0).fit(X, lengths)
    custom = hmm.GaussianHMM(3, n_iter=10, random_state=0)
    custom.monitor_ = StopAtThree(custom.tol, custom.n_iter, False)
    custom.fit(X, lengths)
    assert custom.monitor_.iter == 3
    np.testing.assert_array_equal(custom.means_, fast.means_)
    np.testing.assert_array_equal(custom.transmat_, fast.transmat_)
    assert list(custom.monitor_.history) == list(fast.monitor_.history)
    hmm.GaussianHMM(3, n_iter=2, verbose=True, random_state=0).fit(X, lengths)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and lines[0].split()[0] == "1" and "nan" in lines[0]


def test_categorical_hmm(data):
    rs = np.random.RandomState(3)
    X = rs.randint(0, 5, size=(400, 1))
    m = hmm.CategoricalHMM(2, n_iter=5, random_state=0).fit(X, [150, 250])
    assert m.n_features == 5 and m.emissionprob_.shape == (2, 5)
    np.testing.assert_allclose(m.emissionprob_.sum(axis=1), 1.0)
    Xs, Zs = m.sample(50, random_state=4)
    assert Xs.shape == (50, 1) and Zs.shape == (50,) and Xs.max() < 5
    with pytest.raises(apprentice.UsageError, match="symbol"):
        m.score(np.array([[0], [7]]))
    with pytest.raises(apprentice.UsageError, match="shape"):
        m.score(np.zeros((3, 2), dtype=int))


def test_gmmhmm_shapes_and_sampling(data):
    X, _, lengths = data
    for covariance_type, shape in (("diag", (3, 2, 2)), ("full", (3, 2, 2, 2))):
        m = hmm.GMMHMM(3, n_mix=2, covariance_type=covariance_type, n_iter=5, random_state=0)
        m.fit(X, lengths)
        assert m.weights_.shape == (3, 2) and m.means_.shape == (3, 2, 2)
        assert m.covars_.shape == shape
        np.testing.assert_allclose(m.weights_.sum(axis=1), 1.0)
        assert np.isfinite(m.score(X, lengths))
        Xs, Zs = m.sample(20, random_state=2)
        assert Xs.shape == (20, 2)


def test_sampling_is_reproducible_and_continues_from_a_state():
    m = truth()
    a, za = m.sample(30, random_state=5)
    b, zb = m.sample(30, random_state=5)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(za, zb)
    _, zc = m.sample(10, random_state=5, currstate=2)
    assert zc[0] == 2


def test_unsupported_options_are_usage_errors(data):
    X, _, lengths = data
    with pytest.raises(apprentice.UsageError, match="covariance_type"):
        hmm.GaussianHMM(2, covariance_type="spherical").fit(X)
    with pytest.raises(apprentice.UsageError, match="covars_prior"):
        hmm.GaussianHMM(2, covars_prior=1e-2).fit(X)
    with pytest.raises(apprentice.UsageError, match="all or none"):
        hmm.GaussianHMM(2, params="stm").fit(X)
    with pytest.raises(apprentice.UsageError, match="algorithm"):
        truth().decode(X, algorithm="beam")
    with pytest.raises(apprentice.UsageError, match="summing to the 600 samples"):
        truth().score(X, [100, 100])
    with pytest.raises(apprentice.UsageError, match="fit first"):
        hmm.GaussianHMM(2).score(X)
    with pytest.raises(ValueError):  # UsageError is a ValueError, as hmmlearn raises.
        truth().score(X[:, :1])
    bad = truth()
    bad.transmat_ = np.array([[0.5, 0.6, -0.1], [0.1, 0.8, 0.1], [0.1, 0.1, 0.8]])
    with pytest.raises(apprentice.UsageError):
        bad.score(X)


def test_get_and_set_params_follow_the_constructor():
    m = hmm.GaussianHMM(4, covariance_type="full", n_iter=7)
    p = m.get_params()
    assert p["n_components"] == 4 and p["covariance_type"] == "full" and p["n_iter"] == 7
    assert set(p) >= {"tol", "random_state", "params", "init_params", "min_covar"}
    clone = hmm.GaussianHMM(**p)
    assert clone.get_params() == p
    with pytest.raises(apprentice.UsageError, match="n_mix"):
        m.set_params(n_mix=2)


def test_long_calls_release_the_gil():
    rs = np.random.RandomState(0)
    X = rs.standard_normal((30000, 8))
    model = {"kind": "full", "startprob": np.full(8, 1 / 8), "transmat": np.full((8, 8), 1 / 8),
             "means": rs.standard_normal((8, 8)), "covars": np.tile(np.eye(8), (8, 1, 1))}
    done = threading.Event()

    def work():
        engine.fit(model, X, None, 3, -np.inf, True, True, True, 1e-3)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    counted = 0
    while not done.is_set():
        counted += 1  # Runs only while the worker's C++ call has let go of the GIL.
    worker.join()
    assert counted > 10000


def test_an_impossible_sequence_is_named():
    m = hmm.CategoricalHMM(2, init_params="", n_iter=3)
    m.startprob_ = np.array([0.5, 0.5])
    m.transmat_ = np.full((2, 2), 0.5)
    m.emissionprob_ = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.0]])
    X = np.array([[0], [1], [2], [0]])
    assert m.score(X, [2, 2]) == -np.inf  # As hmmlearn: log 0.
    for call in (m.decode, m.score_samples, m.fit):
        with pytest.raises(apprentice.UsageError, match=r"^sequence 1: .*probability 0"):
            call(X, [2, 2])
