"""Hidden Markov models with hmmlearn's estimator API over apprentice's C++ engine.

Switch from hmmlearn by changing the import::

    from apprentice import hmm            # was: from hmmlearn import hmm
    model = hmm.GaussianHMM(n_components=3, covariance_type="diag", n_iter=20)
    model.fit(X, lengths)
    logprob, states = model.decode(X, lengths)

The estimators keep hmmlearn 0.3's names, shapes and conventions (attributes
``startprob_``, ``transmat_``, ``means_``, ``covars_``, ``weights_``,
``emissionprob_``, ``n_features``, ``monitor_``; ``params`` and ``init_params``
letters; ``fit`` stops after ``n_iter`` updates or when an update gains less
than ``tol`` in log-likelihood). Every forward-backward, Viterbi pass and EM
update runs in the engine (``models/hmm.h``, ``train/baum_welch.h``) with the
GIL released; this module only holds the parameters, draws initial values and
samples. docs/python.md lists the differences from hmmlearn.
"""

import inspect
import sys
from collections import deque

import numpy as np

from apprentice import UsageError
from apprentice._apprentice import hmm as _engine

__all__ = ["ConvergenceMonitor", "GaussianHMM", "GMMHMM", "CategoricalHMM"]

#: The decoder algorithms of decode().
DECODER_ALGORITHMS = frozenset(("viterbi", "map"))
#: The covariance types of GaussianHMM and GMMHMM.
COVARIANCE_TYPES = frozenset(("diag", "full"))


def _check_random_state(seed):
    """A numpy RandomState from None (numpy's global one), an int or a RandomState."""
    if seed is None:
        return np.random.mtrand._rand
    if isinstance(seed, (int, np.integer)):
        return np.random.RandomState(seed)
    if isinstance(seed, np.random.RandomState):
        return seed
    raise UsageError(f"random_state: expected None, an int or a numpy RandomState, found {seed!r}")


def _normalize_rows(a):
    a = np.asarray(a, dtype=float)
    return a / a.sum(axis=-1, keepdims=True)


class ConvergenceMonitor:
    """Records and reports the log-likelihood of every EM iteration (hmmlearn's monitor).

    EM has converged when ``n_iter`` iterations ran or the last iteration's
    gain in log-likelihood is below ``tol``. ``history`` holds the
    log-likelihoods of the data at the E-step of every iteration (all of them:
    hmmlearn keeps the last two); ``iter`` counts the iterations. A subclass
    with another ``converged`` property is honoured by ``fit``.
    """

    _template = "{iter:>10d} {logprob:>16.4f} {delta:>+16.4f}"

    def __init__(self, tol, n_iter, verbose):
        self.tol = tol
        self.n_iter = n_iter
        self.verbose = verbose
        self.history = deque()
        self.iter = 0

    def __repr__(self):
        params = sorted(dict(vars(self), history=list(self.history)).items())
        return (f"{type(self).__name__}(\n"
                + "".join(f"    {k}={v},\n" for k, v in params) + ")")

    def _reset(self):
        """Forget every iteration."""
        self.iter = 0
        self.history.clear()

    def report(self, logprob):
        """Record one iteration's log-likelihood (printed to stderr when verbose)."""
        if self.verbose:
            delta = logprob - self.history[-1] if self.history else np.nan
            print(self._template.format(iter=self.iter + 1, logprob=logprob, delta=delta),
                  file=sys.stderr)
        self.history.append(logprob)
        self.iter += 1

    @property
    def converged(self):
        """Whether EM has converged (hmmlearn's rule)."""
        return (self.iter == self.n_iter
                or (len(self.history) >= 2 and self.history[-1] - self.history[-2] < self.tol))


class _BaseHMM:
    """What every estimator shares: the chain, scoring, decoding, fitting, sampling."""

    # Letters of the emission's parameters; the engine updates them together.
    _emission_letters = ""
    # Keyword arguments accepted for hmmlearn compatibility only at these values
    # (hmmlearn's MAP priors; the engine's M-step is maximum likelihood).
    _no_prior = {"startprob_prior": 1.0, "transmat_prior": 1.0}

    def __init__(self, n_components, algorithm, random_state, n_iter, tol, verbose, params,
                 init_params, implementation):
        self.n_components = n_components
        self.algorithm = algorithm
        self.random_state = random_state
        self.n_iter = n_iter
        self.tol = tol
        self.verbose = verbose
        self.params = params
        self.init_params = init_params
        self.implementation = implementation
        self.monitor_ = ConvergenceMonitor(tol, n_iter, verbose)

    def _keep(self, arguments, *names):
        """Stores the constructor arguments `names` (from its locals()) as attributes."""
        for name in names:
            setattr(self, name, arguments[name])

    # scikit-learn's estimator protocol (hmmlearn's estimators are BaseEstimators).
    @classmethod
    def _get_param_names(cls):
        return sorted(p for p in inspect.signature(cls.__init__).parameters if p != "self")

    def get_params(self, deep=True):
        """The constructor's arguments, as scikit-learn's get_params."""
        return {name: getattr(self, name) for name in self._get_param_names()}

    def set_params(self, **params):
        """Sets constructor arguments, as scikit-learn's set_params."""
        valid = self._get_param_names()
        for name, value in params.items():
            if name not in valid:
                raise UsageError(f"set_params: expected one of {', '.join(valid)}, found {name!r}")
            setattr(self, name, value)
        return self

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"

    # Validation -----------------------------------------------------------
    def _check_priors(self):
        for name, value in self._no_prior.items():
            given = getattr(self, name)
            if given is not None and not np.all(np.asarray(given) == value):
                raise UsageError(
                    f"{name}: expected {value!r} (the M-step is maximum likelihood; "
                    f"MAP priors are not supported), found {given!r}")

    def _check_options(self):
        self._check_priors()
        if not isinstance(self.n_components, (int, np.integer)) or self.n_components < 1:
            raise UsageError(f"n_components: expected an int >= 1, found {self.n_components!r}")
        if self.algorithm not in DECODER_ALGORITHMS:
            raise UsageError(f"algorithm: expected 'viterbi' or 'map', found {self.algorithm!r}")
        if self.implementation not in ("log", "scaling"):
            raise UsageError(
                f"implementation: expected 'log' or 'scaling', found {self.implementation!r}")

    def _check_fitted(self):
        for name in ("startprob_", "transmat_") + self._emission_attributes():
            if not hasattr(self, name):
                raise UsageError(
                    f"{type(self).__name__}: {name} is not set (call fit first, or set it)")

    def _check(self):
        """Checks the parameters' shapes (the engine checks their values)."""
        self._check_fitted()
        n = self.n_components
        self.startprob_ = np.asarray(self.startprob_, dtype=float)
        if self.startprob_.shape != (n,):
            raise UsageError(f"startprob_: expected shape ({n},), found {self.startprob_.shape}")
        self.transmat_ = np.asarray(self.transmat_, dtype=float)
        if self.transmat_.shape != (n, n):
            raise UsageError(f"transmat_: expected shape ({n}, {n}), found {self.transmat_.shape}")

    def _model(self):
        self._check()
        return dict(self._emission_model(), startprob=self.startprob_, transmat=self.transmat_)

    def _set_model(self, model):
        self.startprob_ = model["startprob"]
        self.transmat_ = model["transmat"]
        self._set_emission(model)

    def _validate_X(self, X):
        return np.asarray(X)

    # Scoring and decoding -------------------------------------------------
    def score_samples(self, X, lengths=None):
        """(log-likelihood of X, state posteriors (n_samples, n_components)) by forward-backward."""
        model = self._model()
        return _engine.posteriors(model, self._validate_X(X), lengths)

    def score(self, X, lengths=None):
        """Log-likelihood of X (the sum over its sequences)."""
        model = self._model()
        return float(sum(_engine.score_sequences(model, self._validate_X(X), lengths)))

    def decode(self, X, lengths=None, algorithm=None):
        """(log-probability, states (n_samples,)) of the most likely states.

        ``viterbi``: the best path and its log-probability log p(X, path).
        ``map``: each sample's most probable state, and (as hmmlearn) the sum
        of those posteriors as the "log-probability".
        """
        algorithm = algorithm or self.algorithm
        if algorithm not in DECODER_ALGORITHMS:
            raise UsageError(f"algorithm: expected 'viterbi' or 'map', found {algorithm!r}")
        model = self._model()
        X = self._validate_X(X)
        if algorithm == "viterbi":
            logprob, states = _engine.viterbi(model, X, lengths)
            return logprob, states.astype(int)
        _, posteriors = _engine.posteriors(model, X, lengths)
        return float(posteriors.max(axis=1).sum()), posteriors.argmax(axis=1)

    def predict(self, X, lengths=None):
        """The states of decode(X, lengths)."""
        return self.decode(X, lengths)[1]

    def predict_proba(self, X, lengths=None):
        """State posteriors (n_samples, n_components)."""
        return self.score_samples(X, lengths)[1]

    def get_stationary_distribution(self):
        """The stationary distribution of transmat_ (left eigenvector of eigenvalue 1)."""
        self._check()
        eigvals, eigvecs = np.linalg.eig(self.transmat_.T)
        vec = np.real_if_close(eigvecs[:, np.argmax(eigvals.real)])
        return vec / vec.sum()

    # Fitting ----------------------------------------------------------------
    def _needs_init(self, code, name):
        return code in self.init_params or not hasattr(self, name)

    def _init(self, X, lengths):
        n = self.n_components
        if self._needs_init("s", "startprob_"):
            self.startprob_ = np.full(n, 1.0 / n)
        if self._needs_init("t", "transmat_"):
            self.transmat_ = np.full((n, n), 1.0 / n)

    def _min_covar(self):
        return 1e-3  # Unused by categorical emissions; the engine needs a valid floor.

    def _update_flags(self):
        letters = [c for c in self._emission_letters if c in self.params]
        if letters and len(letters) != len(self._emission_letters):
            raise UsageError(
                f"params: expected all or none of {self._emission_letters!r} (the engine updates "
                f"the emission's parameters together), found {self.params!r}")
        return "s" in self.params, "t" in self.params, bool(letters)

    def fit(self, X, lengths=None):
        """Initialises (init_params) and trains (params) the model by Baum-Welch; returns self.

        Each iteration is one E-step (its log-likelihood reported to
        ``monitor_``) and one update, as hmmlearn's; it stops after ``n_iter``
        iterations or when ``monitor_.converged``.
        """
        self._check_options()
        X = self._validate_X(X)
        self._init(X, lengths)
        model = self._model()
        start, trans, emission = self._update_flags()
        self.monitor_._reset()
        monitor = self.monitor_
        if type(monitor) is ConvergenceMonitor and not monitor.verbose:
            # hmmlearn's rule, run by the engine in one call.
            model, history = _engine.fit(model, X, lengths, self.n_iter, monitor.tol, start,
                                         trans, emission, self._min_covar())
            for logprob in history:
                monitor.report(logprob)
        else:
            # A custom or verbose monitor decides after every iteration.
            for _ in range(self.n_iter):
                model, history = _engine.fit(model, X, lengths, 1, np.inf, start, trans,
                                             emission, self._min_covar())
                monitor.report(history[0])
                if monitor.converged:
                    break
        self._set_model(model)
        return self

    # Sampling ---------------------------------------------------------------
    def sample(self, n_samples=1, random_state=None, currstate=None):
        """(X, states) of n_samples drawn from the model, as hmmlearn draws them.

        With the same RandomState, the draws are hmmlearn's own (the same
        sequence of calls on the generator).
        """
        self._check()
        rs = _check_random_state(self.random_state if random_state is None else random_state)
        transmat_cdf = np.cumsum(self.transmat_, axis=1)
        if currstate is None:
            currstate = (np.cumsum(self.startprob_) > rs.rand()).argmax()
        states = [currstate]
        X = [self._generate_sample_from_state(currstate, rs)]
        for _ in range(n_samples - 1):
            currstate = (transmat_cdf[currstate] > rs.rand()).argmax()
            states.append(currstate)
            X.append(self._generate_sample_from_state(currstate, rs))
        return np.atleast_2d(X), np.array(states, dtype=int)


class _GaussianBase(_BaseHMM):
    """Shared by GaussianHMM and GMMHMM: real-valued (n_samples, n_features) input."""

    def _check_options(self):
        super()._check_options()
        if self.covariance_type not in COVARIANCE_TYPES:
            raise UsageError(
                f"covariance_type: expected 'diag' or 'full', found {self.covariance_type!r} "
                "(the engine has no 'spherical' or 'tied' emission)")
        if not (self.min_covar > 0):
            raise UsageError(f"min_covar: expected a value > 0, found {self.min_covar!r}")

    def _validate_X(self, X):
        X = np.asarray(X)
        if X.ndim != 2:
            raise UsageError(f"X: expected a 2-D array (n_samples, n_features), found {X.ndim} axes")
        if hasattr(self, "n_features") and X.shape[1] != self.n_features:
            raise UsageError(
                f"X: expected {self.n_features} features, found {X.shape[1]}")
        return X

    def _min_covar(self):
        return float(self.min_covar)

    def _data_covariance(self, X):
        cv = np.cov(np.asarray(X, dtype=float).T) + self.min_covar * np.eye(X.shape[1])
        return np.atleast_2d(cv)

    def _kmeans_seed(self):
        return int(_check_random_state(self.random_state).randint(np.iinfo(np.int32).max))


class GaussianHMM(_GaussianBase):
    """HMM with one Gaussian per state (hmmlearn.hmm.GaussianHMM).

    Parameters (hmmlearn's): n_components, covariance_type ("diag" or
    "full"), min_covar (the variance floor of every M-step, and added to the
    data covariance of the initial covariances), startprob_prior and
    transmat_prior (1.0 only), means_prior / means_weight / covars_prior /
    covars_weight (0 / 0 / 0 / 1 only: no MAP priors), algorithm ("viterbi" or
    "map"), random_state, n_iter, tol, verbose, params and init_params
    (letters of "stmc"; "m" and "c" only together in params), implementation
    (accepted; the engine always runs scaled recursions with a log-domain
    fallback).

    Attributes: n_features, monitor_, startprob_ (n_components,), transmat_
    (n_components, n_components), means_ (n_components, n_features), covars_
    (n_components, n_features, n_features) for every covariance_type (set it
    in the covariance_type's own shape: (n_components, n_features) for
    "diag").
    """

    _emission_letters = "mc"
    _no_prior = dict(_BaseHMM._no_prior, means_prior=0.0, means_weight=0.0, covars_prior=0.0,
                     covars_weight=1.0)

    def __init__(self, n_components=1, covariance_type="diag", min_covar=1e-3,
                 startprob_prior=1.0, transmat_prior=1.0, means_prior=0.0, means_weight=0.0,
                 covars_prior=0.0, covars_weight=1.0, algorithm="viterbi", random_state=None,
                 n_iter=10, tol=1e-2, verbose=False, params="stmc", init_params="stmc",
                 implementation="log"):
        super().__init__(n_components, algorithm, random_state, n_iter, tol, verbose, params,
                         init_params, implementation)
        self._keep(locals(), "covariance_type", "min_covar", *self._no_prior)

    @staticmethod
    def _emission_attributes():
        return ("means_", "_covars_")

    @property
    def covars_(self):
        """Covariances, (n_components, n_features, n_features) for every covariance_type."""
        if self.covariance_type == "diag":
            return np.array([np.diag(c) for c in self._covars_])
        return self._covars_

    @covars_.setter
    def covars_(self, covars):
        self._covars_ = np.array(covars, dtype=float, copy=True)

    def _check(self):
        super()._check()
        n = self.n_components
        self.means_ = np.asarray(self.means_, dtype=float)
        if self.means_.ndim != 2 or self.means_.shape[0] != n:
            raise UsageError(f"means_: expected shape ({n}, n_features), found {self.means_.shape}")
        self.n_features = self.means_.shape[1]
        d = self.n_features
        want = (n, d) if self.covariance_type == "diag" else (n, d, d)
        if self._covars_.shape != want:
            raise UsageError(f"covars_: expected shape {want} for covariance_type "
                             f"{self.covariance_type!r}, found {self._covars_.shape}")

    def _emission_model(self):
        return {"kind": self.covariance_type, "means": self.means_, "covars": self._covars_}

    def _set_emission(self, model):
        self.means_ = model["means"]
        self._covars_ = model["covars"]

    def _init(self, X, lengths):
        super()._init(X, lengths)
        self.n_features = X.shape[1]
        if self._needs_init("m", "means_"):
            self.means_ = _engine.kmeans_means(X, lengths, self.n_components, self._kmeans_seed())
        if self._needs_init("c", "_covars_"):
            cv = self._data_covariance(X)
            if self.covariance_type == "diag":
                self._covars_ = np.tile(np.diag(cv), (self.n_components, 1))
            else:
                self._covars_ = np.tile(cv, (self.n_components, 1, 1))

    def _generate_sample_from_state(self, state, random_state):
        return random_state.multivariate_normal(self.means_[state], self.covars_[state])


class GMMHMM(_GaussianBase):
    """HMM with a mixture of n_mix Gaussians per state (hmmlearn.hmm.GMMHMM).

    Parameters as GaussianHMM's, plus n_mix and weights_prior (1.0 only);
    params and init_params are letters of "stmcw" ("m", "c" and "w" only all
    together in params).

    Attributes: weights_ (n_components, n_mix), means_ (n_components, n_mix,
    n_features), covars_ (n_components, n_mix, n_features) for "diag" and
    (n_components, n_mix, n_features, n_features) for "full".
    """

    _emission_letters = "mcw"
    _no_prior = dict(_BaseHMM._no_prior, weights_prior=1.0, means_prior=0.0, means_weight=0.0,
                     covars_prior=None, covars_weight=None)

    def __init__(self, n_components=1, n_mix=1, min_covar=1e-3, startprob_prior=1.0,
                 transmat_prior=1.0, weights_prior=1.0, means_prior=0.0, means_weight=0.0,
                 covars_prior=None, covars_weight=None, algorithm="viterbi",
                 covariance_type="diag", random_state=None, n_iter=10, tol=1e-2, verbose=False,
                 params="stmcw", init_params="stmcw", implementation="log"):
        super().__init__(n_components, algorithm, random_state, n_iter, tol, verbose, params,
                         init_params, implementation)
        self._keep(locals(), "covariance_type", "min_covar", "n_mix", *self._no_prior)

    @staticmethod
    def _emission_attributes():
        return ("weights_", "means_", "covars_")

    def _check(self):
        super()._check()
        n, k = self.n_components, self.n_mix
        self.weights_ = np.asarray(self.weights_, dtype=float)
        if self.weights_.shape != (n, k):
            raise UsageError(f"weights_: expected shape ({n}, {k}), found {self.weights_.shape}")
        self.means_ = np.asarray(self.means_, dtype=float)
        if self.means_.ndim != 3 or self.means_.shape[:2] != (n, k):
            raise UsageError(
                f"means_: expected shape ({n}, {k}, n_features), found {self.means_.shape}")
        self.n_features = d = self.means_.shape[2]
        self.covars_ = np.asarray(self.covars_, dtype=float)
        want = (n, k, d) if self.covariance_type == "diag" else (n, k, d, d)
        if self.covars_.shape != want:
            raise UsageError(f"covars_: expected shape {want} for covariance_type "
                             f"{self.covariance_type!r}, found {self.covars_.shape}")

    def _emission_model(self):
        return {"kind": "gmm_" + self.covariance_type, "weights": self.weights_,
                "means": self.means_, "covars": self.covars_}

    def _set_emission(self, model):
        self.weights_ = model["weights"]
        self.means_ = model["means"]
        self.covars_ = model["covars"]

    def _init(self, X, lengths):
        super()._init(X, lengths)
        n, k = self.n_components, self.n_mix
        self.n_features = d = X.shape[1]
        if self._needs_init("w", "weights_"):
            self.weights_ = np.full((n, k), 1.0 / k)
        if self._needs_init("m", "means_"):
            # n * n_mix k-means centres, dealt out to the states in order.
            self.means_ = _engine.kmeans_means(X, lengths, n * k, self._kmeans_seed()).reshape(
                n, k, d)
        if self._needs_init("c", "covars_"):
            cv = self._data_covariance(X)
            if self.covariance_type == "diag":
                self.covars_ = np.tile(np.diag(cv), (n, k, 1))
            else:
                self.covars_ = np.tile(cv, (n, k, 1, 1))

    def _generate_sample_from_state(self, state, random_state):
        component = random_state.choice(self.n_mix, p=self.weights_[state])
        cov = self.covars_[state][component]
        if self.covariance_type == "diag":
            cov = np.diag(cov)
        return random_state.multivariate_normal(self.means_[state, component], cov)


class CategoricalHMM(_BaseHMM):
    """HMM with a categorical emission over n_features symbols (hmmlearn.hmm.CategoricalHMM).

    X holds symbols 0 .. n_features - 1 as integers, shape (n_samples, 1).
    Parameters: n_components, startprob_prior / transmat_prior /
    emissionprob_prior (1.0 only), n_features (None = the largest symbol of
    the first fit plus one), algorithm, random_state, n_iter, tol, verbose,
    params and init_params (letters of "ste"), implementation (accepted).

    Attributes: emissionprob_ (n_components, n_features), startprob_,
    transmat_, n_features, monitor_.
    """

    _emission_letters = "e"
    _no_prior = dict(_BaseHMM._no_prior, emissionprob_prior=1.0)

    def __init__(self, n_components=1, startprob_prior=1.0, transmat_prior=1.0, *,
                 emissionprob_prior=1.0, n_features=None, algorithm="viterbi",
                 random_state=None, n_iter=10, tol=1e-2, verbose=False, params="ste",
                 init_params="ste", implementation="log"):
        super().__init__(n_components, algorithm, random_state, n_iter, tol, verbose, params,
                         init_params, implementation)
        self._keep(locals(), "n_features", *self._no_prior)

    @staticmethod
    def _emission_attributes():
        return ("emissionprob_",)

    def _validate_X(self, X):
        X = np.asarray(X)
        if X.ndim != 2 or X.shape[1] != 1:
            raise UsageError(f"X: expected symbols of shape (n_samples, 1), found {X.shape}")
        if X.size and not np.issubdtype(X.dtype, np.integer):
            if not np.all(np.equal(np.mod(X, 1), 0)):
                raise UsageError("X: expected integer symbols, found non-integer values")
        if X.size and X.min() < 0:
            raise UsageError(f"X: expected symbols >= 0, found {X.min()}")
        return X.astype(np.int32)

    def _check(self):
        super()._check()
        self.emissionprob_ = np.asarray(self.emissionprob_, dtype=float)
        n = self.n_components
        if self.emissionprob_.ndim != 2 or self.emissionprob_.shape[0] != n:
            raise UsageError(f"emissionprob_: expected shape ({n}, n_features), found "
                             f"{self.emissionprob_.shape}")
        if self.n_features is None:
            self.n_features = self.emissionprob_.shape[1]
        elif self.emissionprob_.shape[1] != self.n_features:
            raise UsageError(f"emissionprob_: expected {self.n_features} columns (n_features), "
                             f"found {self.emissionprob_.shape[1]}")

    def _emission_model(self):
        return {"kind": "categorical", "emissionprob": self.emissionprob_}

    def _set_emission(self, model):
        self.emissionprob_ = model["emissionprob"]

    def _init(self, X, lengths):
        super()._init(X, lengths)
        if self.n_features is None:
            self.n_features = int(X.max()) + 1
        if self._needs_init("e", "emissionprob_"):
            rs = _check_random_state(self.random_state)
            self.emissionprob_ = _normalize_rows(rs.rand(self.n_components, self.n_features))

    def _generate_sample_from_state(self, state, random_state):
        cdf = np.cumsum(self.emissionprob_[state, :])
        return [(cdf > random_state.rand()).argmax()]
