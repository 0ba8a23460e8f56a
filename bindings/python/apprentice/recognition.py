"""Recognition: the seed-001 recogniser as a scikit-learn estimator, and evaluation.

``SvmHmmRecognizer`` is seed 001's per-frame recogniser (an RBF SVM over
frame features, then one HMM whose states are the actions, decoding whole
trials) with scikit-learn's conventions: ``fit(X_list, y_list)`` on a list of
(T_i, D) feature arrays and a list of per-frame label arrays, ``predict``
returning one label array per sequence, ``score`` the frame accuracy, and
``get_params`` / ``set_params`` (so ``sklearn.base.clone`` and grid searches
work). ``evaluate`` is ``apprentice eval``; ``score_segmentation`` its metrics.
"""

import inspect

import numpy as np

from apprentice._apprentice import _SvmHmm, evaluate, evaluation_methods, score_segmentation

__all__ = ["SvmHmmRecognizer", "evaluate", "evaluation_methods", "score_segmentation"]


class SvmHmmRecognizer:
    """Seed 001's SVM + HMM recogniser of per-frame actions.

    C, gamma: the RBF SVM's parameters; both None = chosen by the grouped grid
    search of ``apprentice eval`` (C in {1, 10, 100}, gamma in {1/4, 1, 4} x
    1/(D var X)). subsample: every n-th labelled frame trains the SVM.
    inner_folds: groups of the grid search and of the inner SVMs whose outputs
    on the training sequences the HMM learns from (sequences the SVM did not
    train on). emission ("scaled" or "confusion"), duration ("fitted",
    "geometric", "left-right[:N]"), decode ("viterbi" or "posterior"),
    emission_weight and transition_pseudo_count: the HMM (docs/recognition.md;
    the defaults are ``eval --method svm-hmm``'s fixed decoder).
    random_state: the seed of the Platt folds.
    """

    def __init__(self, C=None, gamma=None, subsample=6, inner_folds=3, emission="scaled",
                 duration="fitted", decode="viterbi", emission_weight=0.3,
                 transition_pseudo_count=1.0, random_state=0):
        self.C = C
        self.gamma = gamma
        self.subsample = subsample
        self.inner_folds = inner_folds
        self.emission = emission
        self.duration = duration
        self.decode = decode
        self.emission_weight = emission_weight
        self.transition_pseudo_count = transition_pseudo_count
        self.random_state = random_state

    @classmethod
    def _param_names(cls):
        return [p for p in inspect.signature(cls.__init__).parameters if p != "self"]

    def get_params(self, deep=True):
        """The constructor's parameters (scikit-learn's estimator protocol)."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params):
        """Sets constructor parameters; returns self."""
        names = self._param_names()
        for name, value in params.items():
            if name not in names:
                raise ValueError(f"{name}: not a parameter of SvmHmmRecognizer, expected one of "
                                 f"{', '.join(names)}")
            setattr(self, name, value)
        return self

    def __repr__(self):
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"SvmHmmRecognizer({args})"

    def fit(self, X, y, groups=None):
        """Trains on sequences X[i] (T_i x D) with labels y[i] (T_i, any hashable labels;
        classes_ are their sorted union). groups: one group per sequence (the subject:
        inner folds never split a group); None = each sequence its own group."""
        if len(X) != len(y):
            raise ValueError(f"X has {len(X)} sequences, y {len(y)} label arrays")
        self.classes_ = np.unique(np.concatenate([np.asarray(v) for v in y]))
        ids = [np.searchsorted(self.classes_, np.asarray(v)).astype(np.int32) for v in y]
        if groups is None:
            group_ids = []
        else:
            _, group_ids = np.unique(np.asarray(groups), return_inverse=True)
            group_ids = [int(g) for g in group_ids]
        self.n_features_in_ = np.asarray(X[0]).shape[1]
        self._core = _SvmHmm.fit(list(X), ids, group_ids, len(self.classes_), self.C,
                                 self.gamma, self.subsample, self.inner_folds, self.emission,
                                 self.duration, self.decode, self.emission_weight,
                                 self.transition_pseudo_count, self.random_state)
        return self

    def _fitted(self):
        if not hasattr(self, "_core"):
            raise AttributeError("SvmHmmRecognizer: not fitted, call fit first")
        return self._core

    def predict(self, X):
        """One label array per sequence of X (every frame labelled)."""
        core = self._fitted()
        return [self.classes_[core.predict(x)] for x in X]

    def predict_frames(self, X):
        """The SVM alone, per sequence: (labels per frame, T x n_classes probabilities)."""
        core = self._fitted()
        out = []
        for x in X:
            decisions, probabilities = core.predict_frames(x)
            out.append((self.classes_[decisions], probabilities))
        return out

    def score(self, X, y):
        """Frame accuracy over all frames of all sequences (scikit-learn's ``score``)."""
        predicted = np.concatenate(self.predict(X))
        truth = np.concatenate([np.asarray(v) for v in y])
        return float(np.mean(predicted == truth))

    @property
    def details_(self):
        """What training chose: C, gamma, support vectors, the HMM's grammar and durations."""
        return self._fitted().details
