from typing import Any, Sequence

import numpy as np
import numpy.typing as npt

from apprentice.dataset import Dataset

def evaluate(dataset: Dataset, method: str = "svm-hmm", protocol: str = "", *,
             level: str = "gesture", label_key: str = "class", top_level: str = "",
             features: str = "seed001", scaling: str = "min-max", sigma: float = 2.0,
             subsample: int = 6, seed: int = 0, threads: int = 0, open_set: int = 0,
             rejection_quantile: float = 0.05, output: str = "",
             command_line: str = "") -> dict[str, Any]: ...
def evaluation_methods() -> list[str]: ...
def score_segmentation(truth: Sequence[npt.ArrayLike], predicted: Sequence[npt.ArrayLike],
                       labels: Sequence[str]) -> dict[str, Any]: ...

class SvmHmmRecognizer:
    C: float | None
    gamma: float | None
    subsample: int
    inner_folds: int
    emission: str
    duration: str
    decode: str
    emission_weight: float
    transition_pseudo_count: float
    random_state: int
    level: str
    features: str
    scaling: str
    sigma: float
    classes_: np.ndarray
    n_features_in_: int
    def __init__(self, C: float | None = None, gamma: float | None = None, subsample: int = 6,
                 inner_folds: int = 3, emission: str = "scaled", duration: str = "fitted",
                 decode: str = "viterbi", emission_weight: float = 0.3,
                 transition_pseudo_count: float = 1.0, random_state: int = 0,
                 level: str = "gesture", features: str = "seed001", scaling: str = "min-max",
                 sigma: float = 2.0) -> None: ...
    def get_params(self, deep: bool = True) -> dict[str, Any]: ...
    def set_params(self, **params: Any) -> SvmHmmRecognizer: ...
    def fit(self, X: Sequence[npt.ArrayLike] | Dataset, y: Sequence[npt.ArrayLike] | None = None,
            groups: Sequence[Any] | None = None) -> SvmHmmRecognizer: ...
    def predict(self, X: Sequence[npt.ArrayLike] | Dataset) -> list[np.ndarray]: ...
    def predict_frames(
        self, X: Sequence[npt.ArrayLike] | Dataset) -> list[tuple[np.ndarray, np.ndarray]]: ...
    def score(self, X: Sequence[npt.ArrayLike] | Dataset,
              y: Sequence[npt.ArrayLike] | None = None) -> float: ...
    def save(self, path: str, *, command_line: str = "") -> None: ...
    @classmethod
    def load(cls, path: str) -> SvmHmmRecognizer: ...
    @property
    def details_(self) -> dict[str, Any]: ...
