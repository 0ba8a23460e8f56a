"""apprentice.features: pipelines fitted and run batch and streaming, files as the CLI's."""

import numpy as np
import pytest

import apprentice
from apprentice.dataset import Dataset
from apprentice.features import Pipeline, StreamingPipeline
from pyext_common import cli_command_line, run_cli, two_blobs

SPEC = [{"median": {"window": 5}}, {"velocity": {"append": True}},
        {"scale": {"type": "min-max"}}]


def test_fit_transform_and_streaming_agree():
    X, lengths = two_blobs()
    p = Pipeline(SPEC).fit(X, lengths, channels=["a", "b", "c"])
    assert p.fitted and p.learns and len(p) == 3
    assert p.output_channels == ["a", "b", "c", "a_velocity", "b_velocity", "c_velocity"]
    Y, out_lengths = p.transform(X, lengths)
    assert Y.shape == (110, 6) and out_lengths == lengths
    # Min-max averages the per-sequence extremes (seed 001 section 4.3): one sequence maps to [0, 1].
    Z = Pipeline([{"scale": {"type": "min-max"}}]).fit(X[:50]).transform(X[:50])
    assert Z.min(axis=0).tolist() == [0.0] * 3 and Z.max(axis=0).tolist() == [1.0] * 3
    s = StreamingPipeline(p, 100.0)
    parts = [s.push(t / 100.0, X[t])[1] for t in range(50)]
    parts.append(s.finish()[1])
    np.testing.assert_array_equal(np.concatenate(parts), Y[:50])  # bit for bit
    assert s.latency == p.latency


def test_saved_pipeline_is_the_cli_file(tmp_path):
    X, lengths = two_blobs()
    d = Dataset.from_arrays(X, lengths, channels=["a", "b", "c"])
    d.save(str(tmp_path / "ds"))
    (tmp_path / "spec.json").write_text(str(SPEC).replace("'", '"').replace("True", "true"))
    run_cli("features", "fit", tmp_path / "ds", "--pipeline", tmp_path / "spec.json",
            "-o", tmp_path / "cli.json")
    p = Pipeline.load_spec(str(tmp_path / "spec.json")).fit(Dataset.load(str(tmp_path / "ds")))
    p.save(str(tmp_path / "py.json"), command_line=cli_command_line(tmp_path / "cli.json"))
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    q = Pipeline.load(str(tmp_path / "py.json"))
    np.testing.assert_array_equal(q.transform(X), p.transform(X))


def test_bad_specification_names_its_pointer():
    with pytest.raises(apprentice.InputError, match="/0/median/window"):
        Pipeline([{"median": {"window": -1}}])
    with pytest.raises(apprentice.UsageError):
        Pipeline(SPEC).transform(np.zeros((5, 3)))  # not fitted
