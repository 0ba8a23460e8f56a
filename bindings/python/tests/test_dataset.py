"""apprentice.Dataset: from arrays and lengths, views without copies, folds, folders."""

import numpy as np
import pytest

import apprentice
from apprentice.dataset import Dataset
from pyext_common import two_blobs


def labelled():
    X, lengths = two_blobs()
    y = (np.arange(110) % 20 > 9).astype(np.int32)
    return X, lengths, Dataset.from_arrays(
        X, lengths, channels=["a", "b", "c"], subjects=["u1", "u2"], trials=[1, 2],
        metadata=[{"class": "x"}, {"class": "y"}], labels={"gesture": y},
        vocabularies={"gesture": ["rest", "move"]}, name="blobs")


def test_from_arrays_holds_sequences_labels_and_metadata():
    X, lengths, d = labelled()
    assert len(d) == 2 and d.name == "blobs"
    assert d.ids == ["seq0000", "seq0001"] and d.subjects == ["u1", "u2"] and d.trials == [1, 2]
    assert d.streams == [("signal", ["a", "b", "c"], 100.0)]
    assert d.levels == ["gesture"] and d.vocabulary("gesture") == ["rest", "move"]
    assert d.metadata(1) == {"class": "y"}
    np.testing.assert_array_equal(d.frames(1), X[50:])
    np.testing.assert_array_equal(d.labels(0, "gesture")[8:12], [0, 0, 1, 1])
    np.testing.assert_allclose(d.times(0)[:2], [0.0, 0.01])
    Y, L = d.arrays()
    np.testing.assert_array_equal(Y, X)
    assert L == lengths


def test_frames_are_read_only_views_that_keep_the_dataset_alive():
    X, _, d = labelled()
    f = d.frames(0)
    assert not f.flags.writeable and f.base is not None
    del d
    np.testing.assert_array_equal(f, X[:50])


def test_folds_filter_subset_and_summary():
    _, _, d = labelled()
    assert d.folds("louo") == [("subject u1", [1], [0]), ("subject u2", [0], [1])]
    assert d.filter(metadata={"class": "y"}) == [1]
    assert d.filter(has_label=("gesture", "move")) == [0, 1]
    assert d.subset([1]).ids == ["seq0001"]
    s = d.summary()
    assert s["frames"] == 110 and s["demonstrations"] == 2


def test_save_and_load_round_trip(tmp_path):
    X, lengths, d = labelled()
    d.save(str(tmp_path / "ds"))
    e = Dataset.load(str(tmp_path / "ds"))
    assert e.ids == d.ids and e.subjects == d.subjects
    np.testing.assert_array_equal(e.arrays()[0], X)
    np.testing.assert_array_equal(e.labels(1, "gesture"), d.labels(1, "gesture"))
    with pytest.raises(apprentice.UsageError, match="exists"):
        d.save(str(tmp_path / "ds"))


def test_bad_input_is_reported():
    X, _ = two_blobs()
    with pytest.raises(apprentice.UsageError, match="lengths"):
        Dataset.from_arrays(X, [50, 50])
    with pytest.raises(apprentice.UsageError, match="channels has 2 names"):
        Dataset.from_arrays(X, channels=["a", "b"])
    with pytest.raises(apprentice.UsageError, match="out of range"):
        Dataset.from_arrays(X).frames(3)
    with pytest.raises(apprentice.InputError, match="dataset.json"):
        Dataset.load("/nonexistent/folder")
