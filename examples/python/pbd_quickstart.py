#!/usr/bin/env python3
"""Seed 003's programming-by-demonstration system from Python (docs/python.md):
generate demonstrations with the built-in demonstrator, train, and turn a
process recording into an action plan for a robot.

Run from a build:
    PYTHONPATH=build/release/python /usr/bin/python3 examples/python/pbd_quickstart.py
The same steps as `apprentice pbd generate`, `pbd train` and `pbd classify`.
"""

import pathlib
import tempfile

from apprentice import pbd

with tempfile.TemporaryDirectory() as tmp:
    root = pathlib.Path(tmp) / "system"
    # A small information system: one object, two subjects, four demonstrations
    # of each of its operations and three process recordings.
    counts = pbd.generate(str(root), subjects=2, demos_per_operation=4, processes_per_object=3,
                          repetitions=1, objects=["bottle_big"])
    print(f"generated {counts['operation_demonstrations']} operation demonstrations and "
          f"{counts['processes']} process recordings")

    # The Markov models of every operation, the leave-one-out confusion matrix
    # and the variables' weights and orders (seed 003 Figs. 5-6).
    trained = pbd.train(str(root))["bottle_big"]
    print(f"bottle_big: operations {' '.join(trained['operations'])}; leave-one-out accuracy "
          f"{100 * trained['loo_accuracy']:.1f} %, performance P {trained['performance']:.3f}")

    # One process recording (its folder is named by what was demonstrated):
    # segmented (Algorithm 1), classified (Algorithm 2, which corrects an
    # operation segmented as another), and its action plan.
    recording = sorted((root / "bottle_big" / "processes").iterdir())[-1]
    print(f"recording {recording.name}")
    plan = pbd.classify(str(root), "bottle_big", [str(recording)])
    print(f"process: {plan['process']} (confidence {100 * plan['confidence']:.1f} %)")
    for step in plan["operations"]:
        # A step Algorithm 2 filled in (no segmented operation matched) has no times.
        when = ("not segmented" if step["start_s"] is None else
                f"{step['start_s']:5.2f} s to {step['end_s']:5.2f} s, segmented as "
                f"{step['detected']} (score {step['score']:.3f})")
        print(f"  {step['operation']:<3} {step['name']:<10} at {step['location']}: {when}")
