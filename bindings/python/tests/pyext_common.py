"""What the tests of the library's bindings (dataset, features, models, recognition,
pbd) share: the CLI of the same build, and small generated data."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

from apprentice.dataset import Dataset
from conftest import REPO

BUILD = pathlib.Path(os.environ.get("APPRENTICE_BUILD_DIR", REPO / "build" / "release"))
CLI = BUILD / "apps" / "cli" / "apprentice"


def run_cli(*args):
    """Runs the CLI of this build (quietly); returns its completed process."""
    if not CLI.is_file():
        pytest.skip(f"{CLI} is not built")
    return subprocess.run([str(CLI), "-q", *map(str, args)], capture_output=True, text=True,
                          timeout=120, check=True)


def cli_command_line(model_path):
    """The command line a CLI-written model file records in its provenance."""
    return json.loads(pathlib.Path(model_path).read_text())["provenance"]["command_line"]


def two_blobs(seed=1):
    """Two sequences (50 and 60 frames, 3 channels) from two well separated states."""
    rng = np.random.default_rng(seed)
    X = np.concatenate([rng.normal(size=(50, 3)), rng.normal(3, 1, size=(60, 3))])
    return X, [50, 60]


def write_csvs(folder, X, lengths, names=("a", "b", "c")):
    """One CSV per sequence (the CLI's folder-of-CSV input), in sorted name order."""
    folder.mkdir(parents=True, exist_ok=True)
    start = 0
    for k, n in enumerate(lengths):
        np.savetxt(folder / f"s{k}.csv", X[start:start + n], delimiter=",",
                   header=",".join(names), comments="", fmt="%.17g")
        start += n
    return folder


def action_trials(n, seed=0):
    """Sequences of three actions in random order, each action shifting the frames:
    (list of (T_i, 4) arrays, list of label arrays of "reach", "grasp", "lift")."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        y = np.repeat(rng.permutation(3), rng.integers(30, 50, size=3))
        X = rng.normal(size=(len(y), 4)) + np.eye(3, 4)[y] * 2.5
        out.append((X, np.array(["reach", "grasp", "lift"])[y]))
    return [t[0] for t in out], [t[1] for t in out]


def gesture_dataset():
    """Six trials of three subjects, the three actions of `action_trials` as a label level."""
    X, y = action_trials(6, seed=3)
    names = ["grasp", "lift", "reach"]
    ids = [np.searchsorted(names, v).astype(np.int32) for v in y]
    return Dataset.from_arrays(np.concatenate(X), [len(x) for x in X],
                               subjects=[f"s{i // 2}" for i in range(6)],
                               labels={"gesture": np.concatenate(ids)},
                               vocabularies={"gesture": names})
