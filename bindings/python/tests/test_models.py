"""apprentice.models: the engine's Hmm of every emission kind and the HHMM, their model
files byte for byte the CLI's for the same input and seed."""

import json

import numpy as np
import pytest

import apprentice
from apprentice.dataset import Dataset
from apprentice.models import Hhmm, Hmm, Network
from conftest import REPO
from pyext_common import cli_command_line, run_cli, two_blobs, write_csvs


@pytest.mark.parametrize("emission, options", [
    ("gaussian-diag", {}),
    ("gaussian-full", {"topology": "left-right"}),
    ("gmm-diag", {"components": 2}),
])
def test_fitted_model_file_equals_the_clis(tmp_path, emission, options):
    X, lengths = two_blobs()
    data = write_csvs(tmp_path / "data", X, lengths)
    kind = f"{emission}:{options['components']}" if "components" in options else emission
    args = ["hmm", "fit", data, "--states", 3, "--emission", kind, "--seed", 5,
            "-o", tmp_path / "cli.json"]
    if "topology" in options:
        args += ["--topology", options["topology"]]
    run_cli(*args)
    model = Hmm.fit(X, lengths, n_states=3, emission=emission, seed=5, **options)
    model.save(str(tmp_path / "py.json"), command_line=cli_command_line(tmp_path / "cli.json"))
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()


def test_categorical_fit_score_and_decode_match_the_cli(tmp_path):
    rng = np.random.default_rng(3)
    X = np.concatenate([rng.integers(0, 2, 40), rng.integers(2, 4, 40)]).reshape(-1, 1)
    data = write_csvs(tmp_path / "data", X.astype(float), [80], names=("symbol",))
    run_cli("hmm", "fit", data, "--states", 2, "--emission", "categorical",
            "--topology", "left-right", "-o", tmp_path / "cli.json")
    model = Hmm.fit(X, n_states=2, emission="categorical", topology="left-right")
    model.save(str(tmp_path / "py.json"), command_line=cli_command_line(tmp_path / "cli.json"))
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    run_cli("hmm", "score", data, "--model", tmp_path / "cli.json", "--json", tmp_path / "s.json")
    total = json.loads((tmp_path / "s.json").read_text())["total_log_likelihood"]
    assert model.score(X) == pytest.approx(total, rel=1e-12)
    logprob, states = model.decode(X)
    np.testing.assert_array_equal(states, [0] * 40 + [1] * 40)


def test_load_score_decode_posteriors_and_parameters(tmp_path):
    X, lengths = two_blobs()
    model = Hmm.fit(X, lengths, n_states=2, seed=1)
    assert (model.n_states, model.emission, model.width) == (2, "gaussian-diag", (3, "dimensions"))
    assert model.fit_info["converged"]
    model.save(str(tmp_path / "m.json"))
    loaded = Hmm.load(str(tmp_path / "m.json"))
    assert loaded.fit_info is None
    assert loaded.score(X, lengths) == model.score(X, lengths)
    np.testing.assert_allclose(model.score_sequences(X, lengths).sum(), model.score(X, lengths))
    gamma = model.posteriors(X, lengths)
    assert gamma.shape == (110, 2)
    np.testing.assert_allclose(gamma.sum(axis=1), 1.0)
    logprob, states = model.decode(X, lengths)
    assert logprob <= model.score(X, lengths) + 1e-9 and states.shape == (110,)
    assert model.parameters["emission"]["type"] == "gaussian-diag"
    np.testing.assert_allclose(model.transitions.sum(axis=1), 1.0)
    same = Hmm.from_json(loaded.to_json())
    assert same.score(X, lengths) == model.score(X, lengths)


def test_errors_carry_the_file_and_json_pointer(tmp_path):
    X, _ = two_blobs()
    model = Hmm.fit(X, n_states=2)
    doc = json.loads(model.to_json())
    doc["transmat"][0] = [0.5, 0.4]
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(apprentice.InputError) as info:
        Hmm.load(str(tmp_path / "bad.json"))
    assert info.value.json_pointer == "/transmat/0" and "bad.json" in str(info.value)
    with pytest.raises(apprentice.UsageError, match="emission"):
        Hmm.fit(X, n_states=2, emission="poisson")
    with pytest.raises(apprentice.UsageError, match="lengths"):
        model.score(X, [1, 2])


def test_hhmm_fit_file_equals_the_clis_and_decodes(tmp_path):
    data = REPO / "tests" / "data" / "hhmm" / "two_level"
    run_cli("hhmm", "fit", data, "--level", "primitive", "--top-level", "activity",
            "-o", tmp_path / "cli.json")
    d = Dataset.load(str(data))
    h = Hhmm.fit(d, level="primitive", top_level="activity")
    h.save(str(tmp_path / "py.json"), command_line=cli_command_line(tmp_path / "cli.json"))
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    X, lengths = d.arrays()
    assert Hhmm.load(str(tmp_path / "py.json")).score(X, lengths) == h.score(X, lengths)
    r = h.decode(d.frames(0))
    assert r["primitives"].shape == (len(d.frames(0)),)
    assert set(r["activities"]) <= set(range(len(h.activity_labels)))
    np.testing.assert_allclose(r["primitive_posteriors"].sum(axis=1), 1.0)


def one_state(symbol_probabilities):
    """A one-state categorical HMM with an exit probability (a network submodel)."""
    base = json.loads(Hmm.fit(np.array([[0], [1]]), n_states=1, emission="categorical").to_json())
    base.update(states=1, initial=[1.0], transmat=[[0.9]], exit=[0.1])
    base["emission"] = {"type": "categorical", "symbols": 2, "probabilities": [symbol_probabilities]}
    return Hmm.from_json(json.dumps(base))


def test_network_decodes_labelled_segments():
    net = Network([("a", one_state([0.9, 0.1])), ("b", one_state([0.1, 0.9]))],
                  initial=[1.0, 0.0], transitions=[[0.0, 1.0], [1.0, 0.0]])
    X = np.array([0] * 5 + [1] * 5 + [0] * 4).reshape(-1, 1)
    assert net.names == ["a", "b"] and net.hmm.n_states == 2
    assert net.decode_segments(X) == [("a", 0, 5), ("b", 5, 10), ("a", 10, 14)]
    posteriors = net.submodel_posteriors(X)
    assert posteriors.shape == (14, 2) and posteriors[7, 1] > 0.9
    with pytest.raises(apprentice.UsageError, match="emission"):
        Network([("a", one_state([0.5, 0.5])), ("g", Hmm.fit(np.zeros((4, 2)), n_states=1))],
                initial=[1.0, 0.0], transitions=[[0.0, 1.0], [1.0, 0.0]])
