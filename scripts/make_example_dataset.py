#!/usr/bin/env python3
"""Writes the small example dataset shipped in examples/workbench/.

Synthetic glove + wrist-tracker recordings of "serve water" (grasp the bottle,
pour, place it back) by three subjects, two trials each, at 30 Hz, with
segment labels in seconds. Standard library only; deterministic (seeded).
This is illustration data for the tour and the demo, not a benchmark: the
built-in demonstrator of the programming-by-demonstration job replaces it.

    python3 scripts/make_example_dataset.py examples/workbench
"""
import math
import os
import random
import sys

RATE = 30.0
FINGERS = ["thumb", "index", "middle", "ring", "little"]


def min_jerk(s):
    s = min(max(s, 0.0), 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def demo(rng, speed, hand):
    # Phases (seconds): reach+grasp, pour, place.
    t_grasp = rng.uniform(1.6, 2.2) / speed
    t_pour = rng.uniform(2.4, 3.2) / speed
    t_place = rng.uniform(1.6, 2.2) / speed
    total = t_grasp + t_pour + t_place
    n = int(total * RATE)
    rows = []
    start = (0.30, -0.20 * hand, 0.10)
    bottle = (0.45, 0.05, 0.12)
    for k in range(n):
        t = k / RATE
        if t < t_grasp:
            s = min_jerk(t / t_grasp)
            pos = [a + (b - a) * s for a, b in zip(start, bottle)]
            close = min_jerk((t / t_grasp - 0.6) / 0.4)
            roll = 0.0
        elif t < t_grasp + t_pour:
            u = (t - t_grasp) / t_pour
            lift = min_jerk(u / 0.3) - min_jerk((u - 0.7) / 0.3)
            pos = [bottle[0] - 0.05 * lift, bottle[1] + 0.05 * lift, bottle[2] + 0.12 * lift]
            close = 1.0
            roll = 1.9 * (min_jerk((u - 0.25) / 0.25) - min_jerk((u - 0.6) / 0.25))
        else:
            u = (t - t_grasp - t_pour) / t_place
            s = min_jerk(u)
            pos = [b + (a - b) * min_jerk((u - 0.3) / 0.7) for a, b in zip(start, bottle)]
            close = 1.0 - min_jerk(u / 0.4)
            roll = 0.0
        bend = [10 + 60 * close * (0.8 if f == "thumb" else 1.0) + rng.gauss(0, 1.0) for f in FINGERS]
        contact = max(0.0, close - 0.85) / 0.15
        press = [max(0.0, 4.0 * contact * (0.6 if f == "little" else 1.0) + rng.gauss(0, 0.05)) for f in FINGERS]
        pos = [p + rng.gauss(0, 0.0005) for p in pos]
        half = roll / 2
        quat = (math.cos(half), math.sin(half), 0.0, 0.0)
        rows.append([t] + bend + press + pos + list(quat))
    labels = [(0.0, t_grasp, "grasp"), (t_grasp, t_grasp + t_pour, "pour"), (t_grasp + t_pour, n / RATE, "place")]
    return rows, labels


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "examples/workbench"
    os.makedirs(out, exist_ok=True)
    header = (["time"] + [f"{f}_bend" for f in FINGERS] + [f"{f}_pressure" for f in FINGERS] +
              ["x", "y", "z", "qw", "qx", "qy", "qz"])
    for subject, speed, hand in (("s1", 1.0, 1.0), ("s2", 1.25, 0.9), ("s3", 0.85, 1.1)):
        for trial in (1, 2):
            rng = random.Random(f"{subject}-{trial}")
            rows, labels = demo(rng, speed, hand)
            with open(os.path.join(out, f"{subject}_{trial}.csv"), "w") as f:
                f.write(",".join(header) + "\n")
                for r in rows:
                    f.write(",".join(f"{v:.4f}" if i == 0 else f"{v:.6g}" for i, v in enumerate(r)) + "\n")
            with open(os.path.join(out, f"{subject}_{trial}.labels.csv"), "w") as f:
                f.write("start,end,label\n")
                for s, e, lab in labels:
                    f.write(f"{s:.4f},{e:.4f},{lab}\n")


if __name__ == "__main__":
    main()
