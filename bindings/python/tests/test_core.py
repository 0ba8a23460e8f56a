"""The extension's core: exception mapping and numpy input without copies."""

import subprocess
import sys

import numpy as np
import pytest

import apprentice
from apprentice import _apprentice


def test_input_error_carries_position_and_is_value_error():
    with pytest.raises(apprentice.InputError) as info:
        _apprentice._raise("input", "demo/a.csv", 3, 14)
    e = info.value
    assert str(e) == "demo/a.csv:3:14: expected a test, found one"
    assert (e.file, e.line, e.column, e.json_pointer) == ("demo/a.csv", 3, 14, None)
    assert isinstance(e, ValueError) and isinstance(e, apprentice.Error)


def test_usage_io_and_base_errors_map_to_their_classes():
    with pytest.raises(apprentice.UsageError, match="expected a test"):
        _apprentice._raise("usage")
    with pytest.raises(apprentice.IoError, match="cannot write out.json"):
        _apprentice._raise("io", "out.json")
    with pytest.raises(OSError):
        _apprentice._raise("io", "out.json")
    with pytest.raises(apprentice.Error) as info:
        _apprentice._raise("other")
    assert type(info.value) is apprentice.Error


def test_c_contiguous_float64_is_not_copied():
    x = np.arange(12.0).reshape(6, 2)
    assert _apprentice._frames_address(x) == x.ctypes.data
    assert _apprentice._ref_address(x) == x.ctypes.data


def test_other_layouts_and_dtypes_are_converted():
    x = np.asfortranarray(np.arange(12.0).reshape(6, 2))
    assert _apprentice._frames_address(x) != x.ctypes.data
    m = {"kind": "diag", "startprob": np.array([1.0]), "transmat": np.array([[1.0]]),
         "means": np.zeros((1, 2)), "covars": np.ones((1, 2))}
    c = np.ascontiguousarray(x)
    expected = _apprentice.hmm.score_sequences(m, c)
    assert _apprentice.hmm.score_sequences(m, x) == expected
    assert _apprentice.hmm.score_sequences(m, c.astype(np.float32)) == expected
    assert _apprentice.hmm.score_sequences(m, c[:, :]) == expected


def test_bad_shapes_raise_usage_error():
    with pytest.raises(apprentice.UsageError, match="expected a 2-D array"):
        _apprentice._frames_address(np.zeros(3))


def test_version():
    assert apprentice.__version__.count(".") == 2


def test_bare_import_gives_every_submodule():
    # A fresh interpreter: this one has imported the submodules already.
    code = ("import apprentice; print(apprentice.hmm.GaussianHMM.__name__, "
            "apprentice.dataset.Dataset.__name__, apprentice.features.Pipeline.__name__, "
            "apprentice.models.Hmm.__name__, apprentice.recognition.SvmHmmRecognizer.__name__, "
            "apprentice.pbd.classify.__name__)")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=False)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ["GaussianHMM", "Dataset", "Pipeline", "Hmm",
                                  "SvmHmmRecognizer", "classify"]
