"""apprentice.recognition: seed 001's recogniser as a scikit-learn estimator, apprentice
eval's runners and the segmentation metrics."""

import json

import numpy as np
import pytest

import apprentice
from apprentice.dataset import Dataset
from apprentice.recognition import (SvmHmmRecognizer, evaluate, evaluation_methods,
                                    score_segmentation)
from pyext_common import action_trials as trials, cli_command_line, gesture_dataset, run_cli


def test_estimator_fits_predicts_and_scores():
    X, y = trials(8)
    model = SvmHmmRecognizer(C=10.0, gamma=0.25).fit(X[:6], y[:6])
    assert list(model.classes_) == ["grasp", "lift", "reach"] and model.n_features_in_ == 4
    predicted = model.predict(X[6:])
    assert [p.shape for p in predicted] == [v.shape for v in y[6:]]
    assert model.score(X[6:], y[6:]) > 0.95
    labels, probabilities = model.predict_frames(X[6:7])[0]
    np.testing.assert_allclose(probabilities.sum(axis=1), 1.0)
    assert model.details_["c"] == 10.0 and "hmm" in model.details_


def test_grid_search_when_c_and_gamma_are_unset_and_groups_are_honoured():
    X, y = trials(6, seed=1)
    model = SvmHmmRecognizer().fit(X, y, groups=["a", "a", "b", "b", "c", "c"])
    assert model.details_["c"] in (1.0, 10.0, 100.0)
    assert model.details_["training_subjects"] == ["000000000", "000000001", "000000002"]
    # One group: each sequence its own, as eval does for a single training subject.
    one = SvmHmmRecognizer(C=1.0, gamma=1.0).fit(X, y, groups=["a"] * 6)
    assert one.score(X, y) > 0.9
    with pytest.raises(apprentice.UsageError, match="C and gamma"):
        SvmHmmRecognizer(C=1.0).fit(X, y)


def test_scikit_learn_protocol():
    sklearn_base = pytest.importorskip("sklearn.base")
    model = SvmHmmRecognizer(C=10.0, gamma=0.5, decode="posterior")
    copy = sklearn_base.clone(model)
    assert copy.get_params() == model.get_params() and copy is not model
    copy.set_params(C=100.0)
    assert copy.C == 100.0 and model.C == 10.0
    with pytest.raises(ValueError, match="not a parameter"):
        copy.set_params(kernel="linear")
    with pytest.raises(AttributeError, match="not fitted"):
        copy.predict([np.zeros((3, 4))])
    X, y = trials(6, seed=2)
    assert copy.fit(X, y).score(X, y) > 0.9


def test_score_segmentation_metrics():
    truth = [np.array([0, 0, 1, 1, -1], dtype=np.int32)]
    predicted = [np.array([0, 1, 1, 1, 0], dtype=np.int32)]
    s = score_segmentation(truth, predicted, ["a", "b"])
    assert s["labelled_frames"] == 4 and s["frame_accuracy"] == 0.75
    assert set(s) >= {"edit_score", "f1_10", "f1_25", "f1_50", "confusion", "per_class"}


def series_dataset():
    rng = np.random.default_rng(0)
    X = [np.cumsum(rng.normal((i % 2) * 0.5, 1, size=(40, 2)), axis=0) for i in range(12)]
    return Dataset.from_arrays(np.concatenate(X), [40] * 12,
                               metadata=[{"class": "ab"[i % 2]} for i in range(12)],
                               subjects=[f"s{i % 3}" for i in range(12)])


def test_evaluate_equals_the_cli_result(tmp_path):
    d = series_dataset()
    assert "hmm-class" in evaluation_methods() and "svm-hmm" in evaluation_methods()
    d.save(str(tmp_path / "ds"))
    run_cli("eval", tmp_path / "ds", "--method", "hmm-class", "--protocol", "kfold:3", "--seed",
            1, "--json", tmp_path / "cli.json")
    r = evaluate(Dataset.load(str(tmp_path / "ds")), "hmm-class", "kfold:3", seed=1,
                 output=str(tmp_path / "py.json"))
    cli = json.loads((tmp_path / "cli.json").read_text())
    for doc in (cli, r):
        doc.pop("provenance")
        doc.pop("seconds", None)
        for fold in doc["folds"]:
            fold.pop("seconds", None)
    assert r == cli and r["overall"]["accuracy"] == 1.0
    louo = evaluate(d, "svm-summary", "louo")
    assert [f["name"] for f in louo["folds"]] == ["subject s0", "subject s1", "subject s2"]
    with pytest.raises(apprentice.UsageError, match="method"):
        evaluate(d, "magic", "louo")


def test_dataset_folds_make_the_decisions_of_eval_svm_hmm(tmp_path):
    # Fold for fold: the estimator fitted on a fold's training demonstrations
    # decodes its test ones as `apprentice eval --method svm-hmm` (its fixed
    # decoder, which --emission-weight selects) does; compared through every
    # per-trial metric of the result file.
    d = gesture_dataset()
    d.save(str(tmp_path / "ds"))
    run_cli("eval", tmp_path / "ds", "--method", "svm-hmm", "--protocol", "louo", "--features",
            "all", "--emission-weight", 0.3, "--json", tmp_path / "cli.json")
    cli = {t["id"]: t for t in json.loads((tmp_path / "cli.json").read_text())["trials"]}
    model = SvmHmmRecognizer(features="all")
    keys = ["frame_accuracy", "edit_score", "f1_10", "f1_25", "f1_50"]
    for _, train, test in d.folds("louo"):
        model.fit(d.subset(train))
        assert list(model.classes_) == ["grasp", "lift", "reach"]
        for i, labels in zip(test, model.predict(d.subset(test))):
            ids = np.searchsorted(model.classes_, labels).astype(np.int32)
            s = score_segmentation([d.labels(i, "gesture")], [ids], list(model.classes_))
            assert {k: s[k] for k in keys} == {k: cli[d.ids[i]][k] for k in keys}, d.ids[i]


def test_model_file_round_trip(tmp_path):
    d = gesture_dataset()
    model = SvmHmmRecognizer(C=10.0, gamma=0.5, features="all").fit(d)
    model.save(str(tmp_path / "a.json"))
    loaded = SvmHmmRecognizer.load(str(tmp_path / "a.json"))
    assert (loaded.C, loaded.gamma, loaded.level) == (10.0, 0.5, "gesture")
    assert list(loaded.classes_) == list(model.classes_) and loaded.score(d) > 0.9
    for a, b in zip(loaded.predict(d), model.predict(d)):
        np.testing.assert_array_equal(a, b)
    loaded.save(str(tmp_path / "b.json"))
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()
    run_cli("model", "check", tmp_path / "a.json")
    with pytest.raises(apprentice.InputError):
        (tmp_path / "bad.json").write_text('{"format": "apprentice-model"}')
        SvmHmmRecognizer.load(str(tmp_path / "bad.json"))


def test_model_file_equals_recognize_fits(tmp_path):
    # The same fit as `apprentice recognize fit` (eval's fixed decoder, the grid
    # search, seed 3) writes the same bytes, given the CLI's command line.
    gesture_dataset().save(str(tmp_path / "ds"))
    run_cli("recognize", "fit", tmp_path / "ds", "-o", tmp_path / "cli.json", "--features", "all",
            "--emission-weight", 0.3, "--seed", 3)
    model = SvmHmmRecognizer(features="all", random_state=3).fit(Dataset.load(str(tmp_path / "ds")))
    model.save(str(tmp_path / "py.json"), command_line=cli_command_line(tmp_path / "cli.json"))
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert SvmHmmRecognizer.load(str(tmp_path / "cli.json")).random_state == 3
