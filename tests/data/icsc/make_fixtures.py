#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Writes the small MAT v5 fixtures of tests/io/import_icsc_test.cc and
tests/cli/dataset_import_icsc.sh: valid files in the layouts of the three
ICSC-HMM recordings (scipy.io.savemat, compressed like MATLAB's own), and
hostile ones, crafted element by element (MathWorks "MAT-File Format",
section 1) where savemat cannot write them.

    /usr/bin/python3 tests/data/icsc/make_fixtures.py   # from the repository root
"""
import os
import struct
import zlib

import numpy as np
import scipy.io

HERE = os.path.dirname(os.path.abspath(__file__))


def path(name):
    return os.path.join(HERE, name)


def cells(items):
    c = np.empty((1, len(items)), dtype=object)
    for i, x in enumerate(items):
        c[0, i] = x
    return c


def wiping_demo(t, k):
    f = np.arange(t, dtype=float)
    x = np.vstack([k + 0.1 * r + 0.01 * f for r in range(13)])  # X(r, f) = k + r/10 + f/100
    xd = np.vstack([-k - 0.1 * r - 0.01 * f for r in range(6)])
    j = np.vstack([0.5 * r + 0 * f for r in range(7)])
    return {"name": f"demo_{k}", "dt": np.array([[0.01 * k]]), "X": x, "X_dot": xd,
            "H": np.zeros((4, 4, t)), "J": j}


def labels(t, column=True):
    a = np.array([1 + (3 * i) // t for i in range(t)], dtype=np.uint8)
    return a.reshape((t, 1) if column else (1, t))


def save(name, variables, compress=True):
    scipy.io.savemat(path(name), variables, do_compression=compress, format="5")
    # savemat writes the time into the header text: a fixed one keeps the bytes stable.
    with open(path(name), "r+b") as f:
        f.write(b"MATLAB 5.0 MAT-file, written by make_fixtures.py".ljust(116, b" "))


# --- valid ----------------------------------------------------------------
save("wiping.mat", {"proc_data": cells([wiping_demo(6, 1), wiping_demo(4, 2)]),
                    "True_states": cells([labels(6), labels(4)])})
save("wiping_nolabels.mat", {"proc_data": cells([wiping_demo(3, 1)]), "dt": np.array([[0.01]])},
     compress=False)
pose = lambda t, k: np.array([[k + 0.1 * c + 0.01 * f for c in range(7)] for f in range(t)])
save("grating.mat", {"Data": cells([pose(5, 1), pose(3, 2)]),
                     "True_states": cells([labels(5), labels(3)])})
arms = lambda t: np.array([[r + 0.001 * f for f in range(t)] for r in range(26)])
save("peeling.mat", {"Data_noObj": cells([arms(7)]),
                     "True_states_noObj": cells([labels(7, column=False)])})

# --- hostile, through savemat --------------------------------------------
save("missing.mat", {"something_else": np.ones((2, 2))})
save("wrong_class.mat", {"proc_data": np.ones((1, 2))})
save("wrong_shape.mat", {"Data": cells([pose(5, 1)[:, :6]])})
save("label_length.mat", {"Data": cells([pose(5, 1)]), "True_states": cells([labels(4)])})
bad = pose(5, 1)
bad[2, 1] = np.nan  # row 3, column 2
save("nan.mat", {"Data": cells([bad])})
inf = arms(4)
inf[25, 3] = np.inf  # row 26, column 4
save("inf.mat", {"Data_noObj": cells([inf])})
save("bad_label.mat", {"Data": cells([pose(3, 1)]),
                       "True_states": cells([np.array([[1], [0], [2]], dtype=np.uint8)])})

with open(path("not_mat.mat"), "wb") as f:
    f.write(b"pos_x,pos_y\n1,2\n")

# --- hostile, crafted -----------------------------------------------------


def element(kind, payload, pad=True):
    data = struct.pack("<II", kind, len(payload)) + payload
    return data + b"\0" * ((-len(data)) % 8 if pad else 0)


def matrix(cls, dims, name, body):
    flags = element(6, struct.pack("<II", cls, 0))
    dim = element(5, struct.pack(f"<{len(dims)}i", *dims))
    return element(14, flags + dim + element(1, name.encode()) + body)


def header(text=b"MATLAB 5.0 MAT-file, crafted by make_fixtures.py", version=0x0100):
    return text.ljust(116, b" ") + b"\0" * 8 + struct.pack("<H", version) + b"IM"


def double_matrix(dims, name, values):
    return matrix(6, dims, name, element(9, struct.pack(f"<{len(values)}d", *values)))


# A compressed variable whose dimensions claim 20000 x 20000 doubles (3.2 GB
# once inflated) around 8 bytes of data: refused before inflating.
bomb = double_matrix([20000, 20000], "Data", [1.0])
with open(path("bomb.mat"), "wb") as f:
    f.write(header() + element(15, zlib.compress(bomb), pad=False))

# The same inside a 1x1 cell: the top-level dimensions pass, the nested ones
# do not (libmatio's own header pass would allocate them).
nested = matrix(1, [1, 1], "Data", double_matrix([20000, 20000], "", [1.0]))
with open(path("nested_bomb.mat"), "wb") as f:
    f.write(header() + element(15, zlib.compress(nested), pad=False))

# A cell array of 100000 x 100 cells (empty ones cost libmatio a header each).
with open(path("many_cells.mat"), "wb") as f:
    f.write(header() + element(15, zlib.compress(matrix(1, [100000, 100], "Data", b"")), pad=False))

# Fewer values than the dimensions claim (libmatio would read past them).
with open(path("short_data.mat"), "wb") as f:
    f.write(header() + matrix(1, [1, 1], "Data", double_matrix([3, 7], "", [1.0, 2.0])))

# A char array whose data element claims more bytes than the variable holds
# (libmatio would allocate them; found by tests/fuzz/icsc_mat_fuzz.cc).
text = struct.pack("<II", 4, 0x26000006) + b"demo_1\0\0"
with open(path("char_bytes.mat"), "wb") as f:
    f.write(header() + matrix(4, [1, 6], "name", text))

# A class the files never use (sparse).
with open(path("sparse.mat"), "wb") as f:
    f.write(header() + matrix(5, [2, 2], "Data", b""))

# Absurd dimensions, uncompressed: a negative one.
with open(path("absurd_dims.mat"), "wb") as f:
    f.write(header() + double_matrix([3, -7], "Data", [1.0, 2.0, 3.0]))

# A v7.3 file: HDF5 behind the 128-byte MATLAB header (only the header is
# needed: it is refused there).
with open(path("v73.mat"), "wb") as f:
    f.write(header(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, crafted", 0x0200)
            + b"\x89HDF\r\n\x1a\n" + b"\0" * 504)

# A valid file cut in its last variable.
with open(path("grating.mat"), "rb") as f:
    whole = f.read()
with open(path("truncated.mat"), "wb") as f:
    f.write(whole[: len(whole) - 40])

# Corrupted compressed streams: at the variable's start and in the zlib
# checksum at its end.
first = 136 + struct.unpack("<I", whole[132:136])[0]
for name, lo, hi in [("corrupt_start.mat", 140, 150), ("corrupt.mat", first - 4, first)]:
    corrupt = bytearray(whole)
    for i in range(lo, hi):
        corrupt[i] ^= 0x5A
    with open(path(name), "wb") as f:
        f.write(bytes(corrupt))
