"""Recognition: the seed-001 recogniser as a scikit-learn estimator, and evaluation.

``SvmHmmRecognizer`` is seed 001's per-frame recogniser (an RBF SVM over
frame features, then one HMM whose states are the actions, decoding whole
trials) with scikit-learn's conventions: ``fit(X_list, y_list)`` on a list of
(T_i, D) feature arrays and a list of per-frame label arrays, or ``fit(dataset)``
on a Dataset's demonstrations through the feature pipeline ``apprentice eval``
fits; ``predict`` returning one label array per sequence, ``score`` the frame
accuracy, ``get_params`` / ``set_params`` (so ``sklearn.base.clone`` and grid
searches work), and ``save`` / ``load`` of the ``svm-hmm-recognizer`` model file
``apprentice recognize fit`` writes. Fitting and decoding are the library's
(recognition/svm_hmm_recognizer.h), the same code as an ``eval --method
svm-hmm`` fold. ``SvmHmmStream`` and ``SvmHmmInputStream`` run a fitted
recogniser live, one frame (or block of frames) at a time, with a fixed-lag
Viterbi (recognition/svm_hmm_input_stream.h; the decoder of ``apprentice serve``'s
recogniser sessions). ``evaluate`` is ``apprentice eval``; ``score_segmentation``
its metrics.
"""

import inspect

import numpy as np

from apprentice._apprentice import (_SvmHmm, _SvmHmmInputStream, _SvmHmmOptions, _SvmHmmStream,
                                    evaluate, evaluation_methods, score_segmentation)
from apprentice.dataset import Dataset

__all__ = ["SvmHmmInputStream", "SvmHmmRecognizer", "SvmHmmStream", "evaluate",
           "evaluation_methods", "score_segmentation"]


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
    level, features, scaling, sigma: a fit on a Dataset only: the label level
    recognised and ``eval``'s feature pipeline (``--features``, ``--scaling``,
    ``--sigma``).
    """

    def __init__(self, C=None, gamma=None, subsample=6, inner_folds=3, emission="scaled",
                 duration="fitted", decode="viterbi", emission_weight=0.3,
                 transition_pseudo_count=1.0, random_state=0, level="gesture",
                 features="seed001", scaling="min-max", sigma=2.0):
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
        self.level = level
        self.features = features
        self.scaling = scaling
        self.sigma = sigma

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

    def _options(self):
        return _SvmHmmOptions(C=self.C, gamma=self.gamma, subsample=self.subsample,
                              inner_folds=self.inner_folds, emission=self.emission,
                              duration=self.duration, decode=self.decode,
                              emission_weight=self.emission_weight,
                              transition_pseudo_count=self.transition_pseudo_count,
                              seed=self.random_state)

    def fit(self, X, y=None, groups=None):
        """Trains on sequences X[i] (T_i x D) with labels y[i] (T_i, any hashable labels;
        classes_ are their sorted union). groups: one group per sequence (the subject:
        inner folds never split a group); None or a single group = each sequence its
        own group. X may instead be a Dataset: its demonstrations labelled at `level`,
        through `features`, `scaling` and `sigma`, grouped by subject (y and groups
        None), exactly as an ``apprentice eval --method svm-hmm`` fold trains."""
        if isinstance(X, Dataset):
            if y is not None or groups is not None:
                raise ValueError("fit(dataset): the dataset holds the labels and subjects; "
                                 "expected y and groups None")
            self._core = _SvmHmm.fit_dataset(X, self.level, self.features, self.scaling,
                                             self.sigma, self._options())
            self.classes_ = np.array(self._core.labels)
        else:
            if y is None or len(X) != len(y):
                raise ValueError(f"X has {len(X)} sequences, y "
                                 f"{'none' if y is None else len(y)} label arrays")
            self.classes_ = np.unique(np.concatenate([np.asarray(v) for v in y]))
            ids = [np.searchsorted(self.classes_, np.asarray(v)).astype(np.int32) for v in y]
            if groups is None:
                names = []
            else:
                # The groups' sorted order, as names that sort the same way.
                _, inverse = np.unique(np.asarray(groups), return_inverse=True)
                names = [f"{int(g):09d}" for g in inverse]
            self._core = _SvmHmm.fit(list(X), ids, names, [str(c) for c in self.classes_],
                                     self._options())
        self.n_features_in_ = self._core.dimension
        return self

    def _fitted(self):
        if not hasattr(self, "_core"):
            raise AttributeError("SvmHmmRecognizer: not fitted, call fit first")
        return self._core

    def _recognize(self, X):
        """(label ids, SVM decisions, SVM probabilities) of every sequence (or
        demonstration) of X."""
        core = self._fitted()
        if isinstance(X, Dataset):
            return [core.recognize_demonstration(X, i) for i in range(len(X))]
        return [core.recognize(x) for x in X]

    def predict(self, X):
        """One label array per sequence of X (or demonstration of a Dataset X; every
        frame labelled)."""
        return [self.classes_[ids] for ids, _, _ in self._recognize(X)]

    def predict_frames(self, X):
        """The SVM alone, per sequence: (labels per frame, T x n_classes probabilities)."""
        return [(self.classes_[d], p) for _, d, p in self._recognize(X)]

    def score(self, X, y=None):
        """Frame accuracy over all frames of all sequences (scikit-learn's ``score``);
        for a Dataset X (y None), over its frames labelled at the recogniser's level."""
        if isinstance(X, Dataset):
            level = self._fitted().level
            truth = [X.labels(i, level) for i in range(len(X))]
            ids = [r[0] for r in self._recognize(X)]
            pairs = [(p, t) for p, t in zip(ids, truth) if t is not None]
            predicted = np.concatenate([p for p, _ in pairs])
            truth = np.concatenate([t for _, t in pairs])
            labelled = truth >= 0
            return float(np.mean(predicted[labelled] == truth[labelled]))
        predicted = np.concatenate(self.predict(X))
        truth = np.concatenate([np.asarray(v) for v in y])
        return float(np.mean(predicted == truth))

    def save(self, path, *, command_line=""):
        """Writes the ``svm-hmm-recognizer`` model file (docs/formats.md); its provenance
        records `command_line` (the CLI's, to get ``apprentice recognize fit``'s bytes),
        random_state as the seed and OpenMP's maximum threads."""
        self._fitted().save(path, command_line=command_line, seed=self.random_state)

    @classmethod
    def load(cls, path):
        """A recogniser read from a model file: fitted, classes_ the file's labels,
        C, gamma, level and random_state (the provenance's seed) its own (the other
        parameters stay at their defaults)."""
        core, seed = _SvmHmm.load(path)
        model = cls(C=core.details["c"], gamma=core.details["gamma"], level=core.level,
                    random_state=0 if seed is None else seed)
        model._core = core
        model.classes_ = np.array(core.labels)
        model.n_features_in_ = core.dimension
        return model

    @property
    def details_(self):
        """What training chose: C, gamma, support vectors, the HMM's grammar and durations."""
        return self._fitted().details


class _LiveStream:
    """What SvmHmmStream and SvmHmmInputStream share: the decided labels as
    (frame indices, labels) and the stream's counts."""

    def __init__(self, recognizer, core):
        self._classes = recognizer.classes_
        self._core = core

    def _decided(self, result):
        first, ids = result
        return np.arange(first, first + len(ids), dtype=np.int64), self._classes[ids]

    def finish(self):
        """Ends the sequence: (frames, labels) of every frame not yet decided, oldest
        first. The stream is then ready for a new sequence (frame indices from 0)."""
        return self._decided(self._core.finish())

    def reset(self):
        """Drops the frames pushed since the last finish."""
        self._core.reset()

    @property
    def frames(self):
        """Frames pushed since the last finish or reset."""
        return self._core.frames

    @property
    def decided(self):
        """Labels returned since the last finish or reset (frames 0 .. decided - 1)."""
        return self._core.decided


class SvmHmmStream(_LiveStream):
    """A fitted SvmHmmRecognizer decoding feature frames live (the library's
    recognition::SvmHmmStream): each frame through the SVM, then a fixed-lag
    Viterbi over the HMM. The label of frame t is final once frame t + lag has
    arrived; ``finish`` decides the rest. With lag at least the sequence's length
    the labels equal ``predict``'s on the whole sequence exactly (a recogniser with
    decode="posterior" is decoded by Viterbi here: posterior marginals need the
    whole sequence); with a smaller lag a label may differ from the batch one.

    ``push(X)`` takes one frame (n_features_in_ values) or a (T, n_features_in_)
    block and returns ``(frames, labels)``: the indices of the frames it decided
    and their labels (``classes_``' values), oldest first. The GIL is released
    while a block is decoded. A block with a wrong shape or a non-finite value
    raises ``UsageError`` and leaves the stream as it was.
    """

    def __init__(self, recognizer, lag=30):
        super().__init__(recognizer, _SvmHmmStream(recognizer._fitted(), lag))

    def push(self, X):
        """One frame (D,) or a block (T, D) of feature frames: (frames, labels) decided."""
        return self._decided(self._core.push(X))

    @property
    def lag(self):
        """Frames of look-ahead of the fixed-lag Viterbi."""
        return self._core.lag


class SvmHmmInputStream(_LiveStream):
    """A recogniser fitted on a Dataset recognising raw frames live (the library's
    recognition::SvmHmmInputStream, what ``apprentice serve`` runs per recogniser
    session): each frame of the recogniser's input channels (``channels``, in that
    order) through its fitted feature pipeline one frame at a time, the temporal
    context stacked once its look-ahead has arrived, then the SVM and a fixed-lag
    Viterbi. Labels come ``latency`` frames after their frame (the pipeline's
    latency, the largest context offset and `lag`). With lag at least the
    recording's length and `rate_hz` its rate, the labels equal ``predict`` on the
    demonstration exactly.

    rate_hz: the stream's sample rate (None for timestamped frames: then every push
    gives the frames' times). ``push(X, times=None)`` takes one frame or a (T, D)
    block with its times in seconds (increasing; None = frame k at k / rate_hz) and
    returns ``(frames, labels)`` as SvmHmmStream's. The GIL is released while a
    block is recognised. A wrong shape, a non-finite value or a time not after the
    previous frame's raises ``UsageError`` and leaves the stream as it was. A
    recogniser fitted on feature frames (no pipeline) or with a per-trial
    normalisation cannot stream raw frames: ``UsageError`` at construction.
    """

    def __init__(self, recognizer, lag=30, rate_hz=None):
        super().__init__(recognizer, _SvmHmmInputStream(recognizer._fitted(), lag, rate_hz))

    def push(self, X, times=None):
        """One input frame (D,) or a block (T, D) taken at `times`: (frames, labels)
        decided."""
        return self._decided(self._core.push(X, times))

    @property
    def channels(self):
        """The recogniser's input channels: the columns of a frame, in order."""
        return self._core.channels

    @property
    def latency(self):
        """Frames between an input frame and its label."""
        return self._core.latency

    @property
    def rate_hz(self):
        """The stream's sample rate, or None."""
        return self._core.rate_hz
