from collections import deque
from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

_Lengths = Sequence[int] | npt.ArrayLike | None
_RandomState = int | np.random.RandomState | None

DECODER_ALGORITHMS: frozenset[str]
COVARIANCE_TYPES: frozenset[str]

class ConvergenceMonitor:
    tol: float
    n_iter: int
    verbose: bool
    history: deque[float]
    iter: int
    def __init__(self, tol: float, n_iter: int, verbose: bool) -> None: ...
    def report(self, logprob: float) -> None: ...
    @property
    def converged(self) -> bool: ...

class _BaseHMM:
    n_components: int
    algorithm: str
    random_state: _RandomState
    n_iter: int
    tol: float
    verbose: bool
    params: str
    init_params: str
    implementation: str
    monitor_: ConvergenceMonitor
    startprob_: np.ndarray
    transmat_: np.ndarray
    def __init__(self, n_components: int, algorithm: str, random_state: _RandomState, n_iter: int, tol: float, verbose: bool, params: str, init_params: str, implementation: str) -> None: ...
    def get_params(self, deep: bool = True) -> dict[str, Any]: ...
    def set_params(self, **params: Any) -> _BaseHMM: ...
    def score_samples(self, X: npt.ArrayLike, lengths: _Lengths = None) -> tuple[float, np.ndarray]: ...
    def score(self, X: npt.ArrayLike, lengths: _Lengths = None) -> float: ...
    def decode(self, X: npt.ArrayLike, lengths: _Lengths = None, algorithm: str | None = None) -> tuple[float, np.ndarray]: ...
    def predict(self, X: npt.ArrayLike, lengths: _Lengths = None) -> np.ndarray: ...
    def predict_proba(self, X: npt.ArrayLike, lengths: _Lengths = None) -> np.ndarray: ...
    def get_stationary_distribution(self) -> np.ndarray: ...
    def fit(self, X: npt.ArrayLike, lengths: _Lengths = None) -> _BaseHMM: ...
    def sample(self, n_samples: int = 1, random_state: _RandomState = None, currstate: int | None = None) -> tuple[np.ndarray, np.ndarray]: ...

class GaussianHMM(_BaseHMM):
    covariance_type: str
    min_covar: float
    n_features: int
    means_: np.ndarray
    def __init__(self, n_components: int = 1, covariance_type: str = "diag", min_covar: float = 1e-3, startprob_prior: float = 1.0, transmat_prior: float = 1.0, means_prior: float = 0.0, means_weight: float = 0.0, covars_prior: float = 0.0, covars_weight: float = 1.0, algorithm: str = "viterbi", random_state: _RandomState = None, n_iter: int = 10, tol: float = 1e-2, verbose: bool = False, params: str = "stmc", init_params: str = "stmc", implementation: str = "log") -> None: ...
    @property
    def covars_(self) -> np.ndarray: ...
    @covars_.setter
    def covars_(self, covars: npt.ArrayLike) -> None: ...

class GMMHMM(_BaseHMM):
    covariance_type: str
    min_covar: float
    n_mix: int
    n_features: int
    weights_: np.ndarray
    means_: np.ndarray
    covars_: np.ndarray
    def __init__(self, n_components: int = 1, n_mix: int = 1, min_covar: float = 1e-3, startprob_prior: float = 1.0, transmat_prior: float = 1.0, weights_prior: float = 1.0, means_prior: float = 0.0, means_weight: float = 0.0, covars_prior: float | None = None, covars_weight: float | None = None, algorithm: str = "viterbi", covariance_type: str = "diag", random_state: _RandomState = None, n_iter: int = 10, tol: float = 1e-2, verbose: bool = False, params: str = "stmcw", init_params: str = "stmcw", implementation: str = "log") -> None: ...

class CategoricalHMM(_BaseHMM):
    n_features: int | None
    emissionprob_: np.ndarray
    def __init__(self, n_components: int = 1, startprob_prior: float = 1.0, transmat_prior: float = 1.0, *, emissionprob_prior: float = 1.0, n_features: int | None = None, algorithm: str = "viterbi", random_state: _RandomState = None, n_iter: int = 10, tol: float = 1e-2, verbose: bool = False, params: str = "ste", init_params: str = "ste", implementation: str = "log") -> None: ...
