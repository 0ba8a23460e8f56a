"""apprentice.pbd: seed 003's system from generation to an action plan, as the CLI's."""

import json
import pathlib

import pytest

import apprentice
from apprentice import pbd
from pyext_common import run_cli


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    root = tmp_path_factory.mktemp("pbd") / "system"
    counts = pbd.generate(str(root), subjects=2, demos_per_operation=4, processes_per_object=2,
                          repetitions=1, objects=["bottle_big"])
    assert counts == {"objects": 1, "operation_demonstrations": 20, "processes": 2,
                      "frames": counts["frames"]} and counts["frames"] > 0
    trained = pbd.train(str(root), optimise=False)
    assert list(trained) == ["bottle_big"] and trained["bottle_big"]["loo_accuracy"] > 0.5
    return root


def test_segment_and_classify_equal_the_cli(system, tmp_path):
    process = sorted((system / "bottle_big" / "processes").iterdir())[0]
    ops = pbd.segment(str(system), "bottle_big", str(process))
    assert ops and {"operation", "location", "start_s", "end_s", "score"} <= set(ops[0])
    assert all(a["end_s"] <= b["start_s"] + 1e-9 for a, b in zip(ops, ops[1:]))
    run_cli("pbd", "segment", system, "--object", "bottle_big", process,
            "--json", tmp_path / "seg.json")
    cli = json.loads((tmp_path / "seg.json").read_text())["operations"]
    assert ops == cli
    plan = pbd.classify(str(system), "bottle_big", [str(process)],
                        plan=str(tmp_path / "py-plan.json"))
    run_cli("pbd", "classify", system, "--object", "bottle_big", process,
            "--plan", tmp_path / "cli-plan.json")
    assert (tmp_path / "py-plan.json").read_bytes() == (tmp_path / "cli-plan.json").read_bytes()
    assert plan == json.loads((tmp_path / "cli-plan.json").read_text())


def test_classify_of_several_recordings_equals_the_cli(system, tmp_path):
    # Several demonstrations: the averaged classification's plan (no times).
    processes = [str(p) for p in sorted((system / "bottle_big" / "processes").iterdir())]
    assert len(processes) == 2
    plan = pbd.classify(str(system), "bottle_big", processes, plan=str(tmp_path / "py.json"))
    run_cli("pbd", "classify", system, "--object", "bottle_big", *processes,
            "--plan", tmp_path / "cli.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert all(step["start_s"] is None for step in plan["operations"])
    with pytest.raises(apprentice.UsageError, match="at least one recording"):
        pbd.classify(str(system), "bottle_big", [])


def test_evaluate_and_options(system):
    e = pbd.evaluate(str(system), protocol="seed")
    assert e["format"] == "apprentice-pbd-evaluation" and e["protocols"]
    strict = pbd.RecogniseOptions(threshold=0.9, location_rule="start")
    assert strict.threshold == 0.9
    with pytest.raises(apprentice.UsageError, match="location_rule"):
        pbd.segment(str(system), "bottle_big", "x", recognise=pbd.RecogniseOptions(
            location_rule="middle"))
    with pytest.raises(apprentice.UsageError, match="protocol"):
        pbd.evaluate(str(system), protocol="loo")


def test_untrained_or_missing_system_is_reported(tmp_path):
    with pytest.raises(apprentice.Error):
        pbd.train(str(tmp_path / "absent"))
