#!/usr/bin/env bash
# Writes examples/own-recordings/ (docs/pbd.md "Your own recordings"): recordings
# as a user brings them -- one CSV per recording with a time column "t" and the
# glove's and tracker's channels side by side at 15 Hz, rounded to their
# sensors' resolution, and a <name>.labels.csv of operation segments in seconds -- plus
# the catalogue.json of the one object, "bottle" (grasp, pour water, place).
# Synthetic: the built-in demonstrator's bottle_big (pbd generate, then
# pbd export), of which the operations G, P, PW and the processes G-PW-P and
# G-P are kept. Run once from the source tree; the output is checked in.
#   examples/own-recordings/make.sh path/to/apprentice
set -euo pipefail
A="$1"
HERE="$(cd "$(dirname "$0")" && pwd)"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
"$A" -q pbd generate --out "$TMP/is" --objects bottle_big --subjects 2 --demos-per-operation 3 \
  --processes-per-object 4 --repetitions 2 --seed 21
"$A" -q pbd export "$TMP/is" --out "$TMP/ex"
rm -rf "$HERE/recordings"
mkdir -p "$HERE/recordings"
python3 - "$TMP/ex" "$HERE" <<'PY'
import csv, json, pathlib, sys
ex, here = map(pathlib.Path, sys.argv[1:])
index = json.load(open(ex / "dataset.json"))
# Each sensor's resolution: degrees to 0.1, newtons to 0.01, metres to 0.1 mm,
# quaternion components to 1e-4.
def digits(name):
    return {"bend": 1, "press": 2, "pos": 4, "quat": 4}[name.split("_")[0]]
n = {"op": 0, "proc": 0}
for d in index["demonstrations"]:
    m = d["metadata"]
    if m.get("operation") not in ("G", "P", "PW") and m.get("process") not in ("G-PW-P", "G-P"):
        continue
    kind = m.get("operation") or "proc"
    n["op" if "operation" in m else "proc"] += 1
    name = f'{d["subject"]}-{kind}-{d["trial"] if d["trial"] is not None else 0:02d}'
    g, t = (list(csv.reader(open(ex / d["streams"][s]["file"]))) for s in ("glove", "tracker"))
    header = g[0] + t[0]
    # Every second 30 Hz frame; a label boundary at frame k of the 30 Hz
    # recording is at the time of the first kept frame at or after it.
    def time(k):
        return f"{2 * ((k + 1) // 2) / 30:.4f}"
    with open(here / "recordings" / f"{name}.csv", "w") as f:
        f.write(",".join(["t"] + header) + "\n")
        for k, row in enumerate(zip(g[1:], t[1:])):
            if k % 2:
                continue
            values = [f"{float(v):.{digits(c)}f}" for c, v in zip(header, row[0] + row[1])]
            f.write(",".join([time(k)] + values) + "\n")
    rows = list(csv.reader(open(ex / d["labels"]["operation"]["file"])))[1:]
    with open(here / "recordings" / f"{name}.labels.csv", "w") as f:
        f.write("start,end,label\n")
        for s, e, label in rows:
            f.write(f"{time(int(s))},{time(int(e))},{label}\n")
catalogue = json.load(open(ex / "catalogue.json"))
bottle = catalogue["objects"][0]
bottle["name"] = "bottle"
bottle["operations"] = [o for o in bottle["operations"] if o["code"] in ("G", "P", "PW")]
bottle["processes"] = [["G", "PW", "P"], ["G", "P"], ["G"], ["P"], ["PW"]]
with open(here / "catalogue.json", "w") as f:
    json.dump(catalogue, f, indent=2)
    f.write("\n")
print(f'{n["op"]} operation demonstrations, {n["proc"]} processes')
PY
