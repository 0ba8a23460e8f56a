#!/usr/bin/env python3
"""Seed 001's per-frame action recogniser from Python (docs/python.md): a small
labelled dataset from numpy arrays, the SVM + HMM recogniser fitted and scored
leave-one-user-out, then one held-out trial decoded live, frame by frame.

Run from a build:
    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/recognition_quickstart.py
"""

import numpy as np

from apprentice.dataset import Dataset
from apprentice.recognition import SvmHmmRecognizer, SvmHmmStream

# Four users, two trials each: the actions reach, grasp and lift in a random
# order, each shifting the four channels its own way; every user works a
# little off the others' position.
actions = ["reach", "grasp", "lift"]
rng = np.random.default_rng(7)
X, labels, subjects, ids = [], [], [], []
for user in ["ann", "bob", "eve", "joe"]:
    offset = rng.normal(0, 0.3, size=4)
    for trial in range(2):
        y = np.repeat(rng.permutation(3), rng.integers(30, 50, size=3))
        X.append(rng.normal(size=(len(y), 4)) + 2.0 * np.eye(3, 4)[y] + offset)
        labels.append(y.astype(np.int32))
        subjects.append(user)
        ids.append(f"{user}-{trial}")
dataset = Dataset.from_arrays(np.concatenate(X), [len(x) for x in X], subjects=subjects, ids=ids,
                              labels={"gesture": np.concatenate(labels)},
                              vocabularies={"gesture": actions})
print(f"{len(dataset)} trials of {len(set(dataset.subjects))} users, "
      f"{sum(len(x) for x in X)} frames")


def order(y):
    """The actions of a label array, in order."""
    return " -> ".join(actions[a] for a in y[np.r_[True, y[1:] != y[:-1]]])


# Leave one user out: fit on the others' trials (the inner folds never split
# a user), decode the held-out user's trials whole.
accuracies = []
for name, train, test in dataset.folds("louo"):
    model = SvmHmmRecognizer(C=10.0, gamma=0.25)
    model.fit([dataset.frames(i) for i in train], [dataset.labels(i, "gesture") for i in train],
              groups=[dataset.subjects[i] for i in train])
    accuracy = model.score([dataset.frames(i) for i in test],
                           [dataset.labels(i, "gesture") for i in test])
    accuracies.append(accuracy)
    i = test[0]
    print(f"{name}: frame accuracy {100 * accuracy:.1f} %; {dataset.ids[i]} decoded as "
          f"{order(model.predict([dataset.frames(i)])[0])} "
          f"(truth {order(dataset.labels(i, 'gesture'))})")
print(f"mean frame accuracy {100 * np.mean(accuracies):.1f} %")

# Live: the last fold's recogniser decodes its held-out trial one frame at a
# time (as frames would arrive from a sensor), each label final `lag` frames
# after its frame (a fixed-lag Viterbi); finish() decides the last ones. With a
# lag as long as the trial, the labels are predict's exactly.
x = dataset.frames(i)
batch = model.predict([x])[0]
for lag in (0, 10, len(x)):
    stream = SvmHmmStream(model, lag=lag)
    decided, runs = [], []
    for t, frame in enumerate(x):
        for f, label in zip(*stream.push(frame)):
            if not decided or label != decided[-1]:
                runs.append(f"{actions[label]} from frame {f} (known at frame {t})")
            decided.append(label)
    decided.extend(stream.finish()[1])
    same = 100 * np.mean(np.array(decided) == batch)
    print(f"{dataset.ids[i]} live at lag {lag}: {len(runs)} runs of one label decided while streaming, "
          f"{same:.1f} % of the frames as decoded whole")
    if lag == 10:
        print("  " + " -> ".join(runs))
