#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Writes the hand-made importer fixtures of tests/data/import/ (run from any folder).

Nothing here comes from the real datasets: the JIGSAWS trees hold made-up
numbers (value = trial + frame / 100 + column / 10000) in both layouts, the
.ts and Libras files a few invented series. Re-running rewrites the same bytes.
"""
import os

HERE = os.path.dirname(os.path.abspath(__file__))
BLOCKS = ["MASTER_LEFT", "MASTER_RIGHT", "SLAVE_LEFT", "SLAVE_RIGHT"]
FIELDS = (["POS_X", "POS_Y", "POS_Z"] + [f"ROT_R{i}{j}" for i in (1, 2, 3) for j in (1, 2, 3)] +
          ["LIN_VEL_X", "LIN_VEL_Y", "LIN_VEL_Z", "ROT_VEL_X", "ROT_VEL_Y", "ROT_VEL_Z",
           "GRIPPER_ANGLE"])
HEADER = [f"{b}_{f}" for b in BLOCKS for f in FIELDS]
# trial → (frames, transcription lines or None)
TRIALS = {
    "B001": (8, ["2 4 G11 ", "5 7 G2 "]),
    "B002": (5, None),
    "C001": (6, ["1 3 G1", "4 6 G11"]),
}
META = {"B001": ("N", 13, [2, 2, 2, 2, 2, 3]), "B002": ("N", 9, [1, 1, 2, 2, 1, 2]),
        "C001": ("I", 20, [4, 3, 3, 3, 3, 4])}


def write(path, text):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w", newline="") as f:
        f.write(text)


def rows(index, frames):
    return [[f"{index + t / 100 + c / 10000:.6f}" for c in range(76)] for t in range(frames)]


def meta_text():
    return "".join(f"Knot_Tying_{t}\t\t{s}\t{g}\t\t" + "\t".join(map(str, items)) + "\r\n"
                   for t, (s, g, items) in META.items())


for index, (trial, (frames, lines)) in enumerate(TRIALS.items()):
    data = rows(index + 1, frames)
    name = f"Knot_Tying_{trial}"
    write(f"{HERE}/jigsaws_a/kinematics/knot_tying/{name}.csv",
          ",".join(HEADER) + "\n" + "".join(",".join(r) + "\n" for r in data))
    write(f"{HERE}/jigsaws_b/Knot_Tying/kinematics/AllGestures/{name}.txt",
          "".join("     " + "     ".join(r) + "\n" for r in data))
    if lines is not None:
        for layout in (f"jigsaws_a/transcriptions/knot_tying", "jigsaws_b/Knot_Tying/transcriptions"):
            write(f"{HERE}/{layout}/{name}.txt", "".join(l + "\n" for l in lines))
write(f"{HERE}/jigsaws_a/meta/meta_file_Knot_Tying.txt", meta_text())
write(f"{HERE}/jigsaws_b/Knot_Tying/meta_file_Knot_Tying.txt", meta_text())

# jigsaws_all: three tasks for --task all, Knot_Tying and Needle_Passing in the
# shared layout (as ../shared/data/jigsaws), Suturing in the original one. Trial
# B001 is in every task (the ids differ by the task prefix only); G1 and G11
# occur in every task, G2 in two, G3 and G4 in one each.
# Trials are 12-30 frames long, enough for `eval` (its median filters span 7 frames).
ALL_TASKS = {
    "Knot_Tying": (False, {
        "B001": (30, ["2 10 G11", "11 24 G2", "25 29 G1"]),
        "B002": (12, None),
        "C001": (26, ["1 12 G1", "13 26 G11"]),
    }, META),
    "Needle_Passing": (False, {
        "B001": (28, ["1 9 G1", "10 28 G3"]),
        "C001": (24, ["2 14 G11", "15 24 G2"]),
        "D001": (22, ["1 11 G2", "12 22 G1"]),
    }, {"B001": ("N", 10, [2, 2, 1, 2, 1, 2]), "C001": ("I", 18, [3, 3, 3, 3, 3, 3]),
        "D001": ("E", 25, [5, 4, 4, 4, 4, 4])}),
    "Suturing": (True, {
        "B001": (26, ["1 8 G1", "9 26 G4"]),
        "E001": (24, ["1 12 G11", "13 24 G2"]),
    }, {"B001": ("N", 12, [2, 2, 2, 2, 2, 2]), "E001": ("E", 24, [4, 4, 4, 4, 4, 4])}),
}
index = 10
for task, (original, trials, meta) in ALL_TASKS.items():
    lower = task.lower()
    for trial, (frames, lines) in trials.items():
        index += 1
        data = rows(index, frames)
        name = f"{task}_{trial}"
        if original:
            write(f"{HERE}/jigsaws_all/{task}/kinematics/AllGestures/{name}.txt",
                  "".join("     " + "     ".join(r) + "\n" for r in data))
        else:
            write(f"{HERE}/jigsaws_all/kinematics/{lower}/{name}.csv",
                  ",".join(HEADER) + "\n" + "".join(",".join(r) + "\n" for r in data))
        if lines is not None:
            folder = f"{task}/transcriptions" if original else f"transcriptions/{lower}"
            write(f"{HERE}/jigsaws_all/{folder}/{name}.txt", "".join(l + "\n" for l in lines))
    meta_path = f"{task}/meta_file_{task}.txt" if original else f"meta/meta_file_{task}.txt"
    write(f"{HERE}/jigsaws_all/{meta_path}",
          "".join(f"{task}_{t}\t\t{s}\t{g}\t\t" + "\t".join(map(str, items)) + "\r\n"
                  for t, (s, g, items) in meta.items()))

write(f"{HERE}/ts/Tiny_TRAIN.ts", """#A made-up two-channel problem.
#Two classes, three frames per series.
@problemName Tiny
@timeStamps false
@missing false
@univariate false
@dimensions 2
@equalLength true
@seriesLength 3
@classLabel true up down
@data
1,2,3:10,20,30:up
3,2,1:30,20,10:down
1.5,2.5,3.5:-1e-3,0,2E2:up
""")
write(f"{HERE}/ts/Tiny_TEST.ts", """@problemName Tiny
@timeStamps false
@missing false
@univariate false
@dimensions 2
@equalLength true
@seriesLength 3
@classLabel true up down
@data
0,1,2:5,6,7:up
2,1,0:7,6,5:down
""")
write(f"{HERE}/ts/uneven.ts", """@problemName Uneven
@timeStamps false
@missing true
@univariate true
@equalLength false
@classLabel true 1 2
@data
1,?,3:1
4,5:2\r
""")
libras = []
for row, cls in enumerate((1, 6, 15)):
    xs = [f"{(row + k / 45):.5f}" for k in range(45)]
    ys = [f"{(1 - k / 45):.5f}" for k in range(45)]
    libras.append(",".join(v for pair in zip(xs, ys) for v in pair) + f",{cls}\r\n")
write(f"{HERE}/libras/movement_libras_tiny.data", "".join(libras))
