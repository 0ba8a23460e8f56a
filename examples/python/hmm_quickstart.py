#!/usr/bin/env python3
"""Quickstart of apprentice.hmm (docs/python.md): sample, fit, score, decode.

Run from a build:
    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/hmm_quickstart.py
The code is hmmlearn's: only the import differs (`from hmmlearn import hmm`).
"""

import numpy as np

from apprentice import hmm

# A known 3-state model with full covariances, to sample training data from.
truth = hmm.GaussianHMM(n_components=3, covariance_type="full")
truth.startprob_ = np.array([0.6, 0.3, 0.1])
truth.transmat_ = np.array([[0.90, 0.05, 0.05],
                            [0.10, 0.80, 0.10],
                            [0.05, 0.15, 0.80]])
truth.means_ = np.array([[0.0, 0.0], [3.0, -3.0], [6.0, 4.0]])
truth.covars_ = np.array([[[1.0, 0.3], [0.3, 0.5]]] * 3)
X, Z = truth.sample(1500, random_state=0)
lengths = [500, 600, 400]  # Three sequences, concatenated in X.

# Fit a fresh model from k-means means and the data's covariance.
model = hmm.GaussianHMM(n_components=3, covariance_type="full", n_iter=100, random_state=1)
model.fit(X, lengths)
print(f"converged: {model.monitor_.converged} after {model.monitor_.iter} iterations")
print(f"log-likelihood: fitted {model.score(X, lengths):.2f}, "
      f"generating model {truth.score(X, lengths):.2f}")

# States are found in another order than the truth's: match them by their means.
order = np.argsort(model.means_[:, 0])
print("means:\n", np.round(model.means_[order], 2))
print("transitions:\n", np.round(model.transmat_[np.ix_(order, order)], 2))

logprob, states = model.decode(X, lengths)  # Viterbi.
rank = np.argsort(order)
print(f"Viterbi log-probability {logprob:.2f}; "
      f"states recovered: {np.mean(rank[states] == Z):.1%}")
posteriors = model.predict_proba(X, lengths)
print("posteriors of the first sample:", np.round(posteriors[0, order], 3))
