#!/usr/bin/env bash
# End-to-end tests of `apprentice pbd import|export` (issue 21): the round trip
# generate -> export -> import gives the same tree byte for byte (but truth.json
# and the generator, docs/formats.md section 11.18) and the same metrics;
# catalogue.json against its schema; every refusal (exit 3, located, nothing
# written); a plain folder with --time-column; `pbd live` on an imported process
# (equal to classify with a covering window but for a dropped regrasp) and
# --variant.
#   pbd_import_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

IS="$WORK/a/is"
EX="$WORK/ex"
IS2="$WORK/b/is"  # the same base name: dataset.json records it
mkdir -p "$WORK/a" "$WORK/b"

for c in import export; do
  expect_exit 0 "pbd $c --help" -- "$A" pbd "$c" --help
  contains "$WORK/out" "Example" "pbd $c --help"
done

# --- round trip ---------------------------------------------------------------
expect_exit 0 "generate" -- "$A" -q pbd generate --out "$IS" --subjects 2 --demos-per-operation 3 \
  --processes-per-object 6 --seed 5 --objects bottle_big,screwdriver
expect_exit 0 "export" -- "$A" pbd export "$IS" --out "$EX"
contains "$WORK/out" "2 objects, 27 operation demonstrations, 12 processes" "export summary"
# An output folder inside the input tree would become part of it (the tree
# would no longer open): refused before anything is written.
expect_exit 2 "export into its own tree" -- "$A" pbd export "$IS" --out "$IS/exported"
contains "$WORK/err" "lies inside an input folder of the command" "export into its own tree: message"
[[ ! -e "$IS/exported" ]] && ok || fail "export into its own tree: folder written"
expect_exit 2 "import into its source" -- "$A" pbd import "$EX" --catalogue "$EX/catalogue.json" \
  --out "$EX/is"
[[ ! -e "$EX/is" ]] && ok || fail "import into its source: folder written"
for f in dataset.json catalogue.json bottle_big-G-s1-000.glove.csv bottle_big-G-s1-000.tracker.csv \
         bottle_big-G-s1-000.operation.labels.csv bottle_big-G-s1-000.location.labels.csv; do
  [[ -f "$EX/$f" ]] && ok || fail "export: $f missing"
done
[[ ! -e "$EX.partial" ]] && ok || fail "export: $EX.partial left behind"
expect_exit 0 "export is a dataset" -- "$A" dataset check "$EX"
expect_exit 2 "export onto an existing folder" -- "$A" pbd export "$IS" --out "$EX"
expect_exit 0 "import the export" -- "$A" pbd import "$EX" --catalogue "$EX/catalogue.json" \
  --thresholds "$IS/primitives.json" --out "$IS2"
contains "$WORK/out" "2 objects, 27 operation demonstrations, 12 processes" "import summary"
[[ ! -e "$IS2.partial" ]] && ok || fail "import: $IS2.partial left behind"
# Byte for byte but truth.json (times at the frames) and information-system.json (the generator).
diffs=$(diff -rq -x truth.json -x information-system.json "$IS" "$IS2")
[[ -z "$diffs" ]] && ok || fail "round trip: $diffs"
python3 - "$IS" "$IS2" <<'EOF' && ok || fail "round trip: truth.json or information-system.json differ beyond times and generator"
import json, pathlib, sys
a, b = map(pathlib.Path, sys.argv[1:])
ja, jb = (json.load(open(p / "information-system.json")) for p in (a, b))
assert ja.pop("generator")["name"] == "apprentice built-in demonstrator"
assert jb.pop("generator")["name"] == "apprentice pbd import"
assert ja == jb, (ja, jb)
n = 0
for t in a.rglob("truth.json"):
    sa, sb = (json.load(open(p))["segments"] for p in (t, b / t.relative_to(a)))
    assert [(s["operation"], s["location"]) for s in sa] == [(s["operation"], s["location"]) for s in sb], t
    # Snapped to the frames: a 30 Hz frame at most.
    assert all(abs(x[k] - y[k]) <= 1 / 30 + 1e-9 for x, y in zip(sa, sb) for k in ("start_s", "end_s")), t
    n += 1
assert n == 39, n
EOF
# A regrasp (two adjacent rows of G) survives: the folder names are equal (diff above).
ls "$IS2"/bottle_big/processes | grep -q 'G@L[0-9]-G@L' && ok || fail "round trip: no regrasp process in the test data"

# Train + evaluate on both: the same models, settings and metrics (but provenance).
expect_exit 0 "train IS" -- "$A" -q pbd train "$IS"
expect_exit 0 "train IS2" -- "$A" -q pbd train "$IS2"
expect_exit 0 "evaluate IS" -- "$A" -q pbd evaluate "$IS" --json "$WORK/m1.json"
expect_exit 0 "evaluate IS2" -- "$A" -q pbd evaluate "$IS2" --json "$WORK/m2.json"
python3 - "$IS" "$IS2" "$WORK/m1.json" "$WORK/m2.json" <<'EOF' && ok || fail "round trip: a training output or the metrics differ (but provenance)"
import json, pathlib, sys
a, b = map(pathlib.Path, sys.argv[1:3])
def same(x, y, what):
    x, y = json.load(open(x)), json.load(open(y))
    x.pop("provenance", None)
    y.pop("provenance", None)
    assert x == y, what
    return x
n = 0
for f in list(a.rglob("models/*.json")) + list(a.rglob("configuration/*.json")):
    same(f, b / f.relative_to(a), f)
    n += 1
assert n > 10, n
m = same(sys.argv[3], sys.argv[4], "metrics")
assert m["protocols"][0]["overall"]["processes"] == 12, m["protocols"][0]["overall"]
EOF

# catalogue.json against docs/schemas/catalogue.schema.json.
if python3 -c 'import jsonschema' 2>/dev/null; then
  python3 - "$SRC/docs/schemas/catalogue.schema.json" "$EX/catalogue.json" <<'EOF' && ok || fail "schema: catalogue.json does not validate, or a bad edit does"
import json, sys, jsonschema
validator = jsonschema.Draft202012Validator(json.load(open(sys.argv[1])))
c = json.load(open(sys.argv[2]))
errors = [e.message for e in validator.iter_errors(c)]
assert not errors, errors[:3]
for edit in (lambda c: c.pop("workbench"), lambda c: c.update(objects=[]),
             lambda c: c["objects"][0].update(length_m=-1), lambda c: c.update(format="x")):
    bad = json.loads(json.dumps(c))
    edit(bad)
    assert list(validator.iter_errors(bad)), "the schema accepts a bad catalogue"
# The shapes and variants of formats.md section 11.3 validate; their malformed forms do not.
shaped = json.loads(json.dumps(c))
areas = shaped["workbench"]["areas"]
areas[0] = {"name": areas[0]["name"], "shape": "rectangle", "centre": [0.2, 0.3],
            "size_m": [0.2, 0.1], "angle_deg": 30}
areas[1] = {"name": areas[1]["name"], "shape": "polygon",
            "vertices": [[0.5, 0.1], [0.7, 0.1], [0.6, 0.3]]}
shaped["workbench"]["snap_m"] = 0.05
shaped["objects"][0]["variants"] = [{"name": "big", "length_m": 0.3},
                                    {"name": "small", "length_m": 0.2}]
errors = [e.message for e in validator.iter_errors(shaped)]
assert not errors, errors[:3]
for edit in (lambda s: s["workbench"]["areas"][0].update(shape="ellipse"),
             lambda s: s["workbench"]["areas"][0].update(radius_m=0.1),
             lambda s: s["workbench"]["areas"][1].update(vertices=[[0, 0], [1, 1]]),
             lambda s: s["workbench"].update(snap_m=-1),
             lambda s: s["objects"][0]["variants"][0].update(length_m=0),
             lambda s: s["objects"][0].update(colour="red")):
    bad = json.loads(json.dumps(shaped))
    edit(bad)
    assert list(validator.iter_errors(bad)), "the schema accepts a bad shaped catalogue"
EOF
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

# --- refusals: exit 3, located, nothing written --------------------------------
# refuse WHAT EXPECTED_TEXT EDIT_SCRIPT [IMPORT OPTIONS...]: a fresh copy of the
# export edited by the python EDIT_SCRIPT (cwd = the copy) must be refused.
n_refusal=0
refuse() {
  local what="$1" text="$2" edit="$3"
  shift 3
  n_refusal=$((n_refusal + 1))
  local d="$WORK/bad$n_refusal" out="$WORK/refused$n_refusal"
  cp -r "$EX" "$d"
  (cd "$d" && python3 -c "$edit") || { fail "$what: the edit failed"; return; }
  expect_exit 3 "refuse $what" -- "$A" pbd import "$d" --catalogue "$EX/catalogue.json" --out "$out" "$@"
  contains "$WORK/err" "$text" "refuse $what"
  [[ ! -e "$out" && ! -e "$out.partial" ]] && ok || fail "refuse $what: $out written"
}
PY_INDEX='import json
def edit(f):
    j = json.load(open("dataset.json"))
    f(j)
    json.dump(j, open("dataset.json", "w"), indent=1)
'
refuse "an unknown object" 'dataset.json:/demonstrations/0/metadata/object: object "teapot" is not in the catalogue' \
  "$PY_INDEX
edit(lambda j: j['demonstrations'][0]['metadata'].update(object='teapot'))"
refuse "a missing object" 'dataset.json:/demonstrations/1/metadata: no metadata "object"' \
  "$PY_INDEX
edit(lambda j: j['demonstrations'][1]['metadata'].pop('object'))"
refuse "another object than --object" 'expected "screwdriver" (--object)' "$PY_INDEX
edit(lambda j: None)" --object screwdriver
refuse "a process not in the catalogue" 'process "G-G" is not one of object "bottle_big"' \
  "$PY_INDEX
edit(lambda j: [d['metadata'].update(process='G-G') for d in j['demonstrations'] if 'process' in d['metadata']][:1])"
refuse "an id clash" 'expected unique ids' "$PY_INDEX
edit(lambda j: j['demonstrations'][1].update(id=j['demonstrations'][0]['id']))"
refuse "an id that is no folder name" 'expected an id that is a plain folder name' "$PY_INDEX
edit(lambda j: j['demonstrations'][2].update(id='sub/x'))"
refuse "a label not among the object's operations" \
  'bottle_big-G-s1-000.operation.labels.csv:2:' \
  "p='bottle_big-G-s1-000.operation.labels.csv'; t=open(p).read().replace(',G\n', ',SL\n'); open(p,'w').write(t)"
contains "$WORK/err" 'expected one of the operations of object "bottle_big" ("G", "P", "GT", "PT", "PW"), found "SL"' "label message"
refuse "unlabelled frames only" 'no operation segment (every frame is unlabelled)' \
  "open('bottle_big-G-s1-000.operation.labels.csv','w').write('start,end,label\n')"
refuse "an unknown area" 'expected an area of the workbench ("L1", "L2", "L3", "L4"), found "L9"' \
  "$PY_INDEX
edit(lambda j: j['levels']['location'].append('L9'))
p='bottle_big-G-s1-000.location.labels.csv'; t=open(p).read(); open(p,'w').write(t.rstrip().rsplit(',', 1)[0] + ',L9\n')"
refuse "an absent --process-level" 'no label level "phase", expected the process labels' \
  "$PY_INDEX
edit(lambda j: None)" --process-level phase
refuse "an operation label disagreeing with metadata" 'metadata "operation" is "P", expected "G"' \
  "$PY_INDEX
edit(lambda j: j['demonstrations'][0]['metadata'].update(operation='P'))"
refuse "an --object not in the catalogue" '--object "teapot" is not in the catalogue' "$PY_INDEX
edit(lambda j: None)" --object teapot
# Every problem at once.
refuse "two problems" '/demonstrations/4/metadata/object' "$PY_INDEX
edit(lambda j: [j['demonstrations'][k]['metadata'].update(object='teapot') for k in (3, 4)])"
contains "$WORK/err" '/demonstrations/3/metadata/object' "two problems: the first"
refuse "a process label disagreeing with metadata" 'metadata "process" is "G-PW-P", expected "G-P" (its process label)' \
  "$PY_INDEX
def f(j):
    j['levels']['process'] = ['G-P']
    for d in j['demonstrations']:
        if d['metadata'].get('process') == 'G-PW-P':
            open(d['id'] + '.process.labels.csv', 'w').write('start,end,label\\n0,5,G-P\\n')
            d['labels']['process'] = {'file': d['id'] + '.process.labels.csv', 'units': 'frames'}
            break
edit(f)"
refuse "two process labels in one recording" 'labels "G-P", "G-PW-P", expected one process over the recording' \
  "$PY_INDEX
def f(j):
    j['levels']['process'] = ['G-P', 'G-PW-P']
    d = [d for d in j['demonstrations'] if 'process' in d['metadata']][0]
    open('p.labels.csv', 'w').write('start,end,label\\n0,5,G-P\\n5,9,G-PW-P\\n')
    d['labels']['process'] = {'file': 'p.labels.csv', 'units': 'frames'}
edit(f)"
# A malformed catalogue.
python3 -c "import json; c=json.load(open('$EX/catalogue.json')); c['objects'][1]['length_m']=0; json.dump(c, open('$WORK/badcat.json','w'))"
expect_exit 3 "a malformed catalogue" -- "$A" pbd import "$EX" --catalogue "$WORK/badcat.json" --out "$WORK/nocat"
contains "$WORK/err" "badcat.json:/objects/1/length_m: expected a positive number, found 0" "catalogue error located"
expect_exit 2 "import onto an existing tree" -- "$A" pbd import "$EX" --catalogue "$EX/catalogue.json" --out "$IS2"
expect_exit 2 "--time-column with a dataset.json" -- "$A" pbd import "$EX" --catalogue "$EX/catalogue.json" \
  --time-column t --out "$WORK/notc"

# --- the other sources of processes, locations and suffixes ------------------------
# variant NAME EDIT_SCRIPT: a copy of the export edited by EDIT_SCRIPT, imported to $WORK/NAME-is.
variant() {
  local d="$WORK/$1"
  cp -r "$EX" "$d"
  (cd "$d" && python3 -c "$2") || { fail "$1: the edit failed"; return; }
  expect_exit 0 "import $1" -- "$A" pbd import "$d" --catalogue "$EX/catalogue.json" \
    --thresholds "$IS/primitives.json" --out "$WORK/$1-is"
}
# The processes named by a process level instead of metadata: the same tree.
variant process-level "$PY_INDEX
def f(j):
    j['levels']['process'] = sorted({d['metadata']['process'] for d in j['demonstrations'] if 'process' in d['metadata']})
    for d in j['demonstrations']:
        p = d['metadata'].pop('process', None)
        if p:
            end = open(d['labels']['operation']['file']).read().split()[-1].split(',')[1]
            open(d['id'] + '.process.labels.csv', 'w').write(f'start,end,label\\n0,{end},{p}\\n')
            d['labels']['process'] = {'file': d['id'] + '.process.labels.csv', 'units': 'frames'}
edit(f)"
diffs=$(diff -rq -x information-system.json -x dataset.json -x models -x configuration "$IS2" "$WORK/process-level-is")
[[ -z "$diffs" ]] && ok || fail "process level: the tree differs: $diffs"
# Locations from metadata "locations" when it lists one area per step (the
# processes without disturbances), else unknown.
variant locations "$PY_INDEX
def f(j):
    del j['levels']['location']
    for d in j['demonstrations']:
        d['labels'].pop('location', None)
edit(f)"
ls "$WORK/locations-is/bottle_big/processes" | grep -qx 'G@L3-PW@L1-P@L2~s1-000' && ok || fail "locations: no G@L3-PW@L1-P@L2 folder"
ls "$WORK/locations-is/bottle_big/processes" | grep -qx 'G-G-PW-P~s1-002' && ok || fail "locations: the regrasp process has locations"
# Suffixes made unique: ids "s1.x" and "s1_x" both give "s1_x".
variant suffixes "$PY_INDEX
def f(j):
    p = [d for d in j['demonstrations'] if d['metadata'].get('process') == 'G-PW-P']
    p[0]['id'] = 's1.x'
    p[1]['id'] = 's1_x'
edit(f)"
ls "$WORK/suffixes-is/bottle_big/processes" | grep -qx 'G@L3-PW@L1-P@L2~s1_x-2' && ok || fail "suffixes: no ~s1_x-2 folder"

# --- a plain folder of CSVs with --time-column ----------------------------------
# One CSV per recording (glove and tracker side by side, the time in a column
# "stamp" at the end), <name>.labels.csv in seconds; the object from --object,
# the subject from the file name; no metadata "process": a recording of several
# segments is a process named by them, with unknown locations.
P="$WORK/plain"
mkdir -p "$P"
python3 - "$EX" "$P" <<'EOF'
import csv, json, pathlib, sys
ex, out = map(pathlib.Path, sys.argv[1:])
index = json.load(open(ex / "dataset.json"))
for d in index["demonstrations"]:
    if d["metadata"]["object"] != "bottle_big":
        continue
    cols = [list(csv.reader(open(ex / d["streams"][s]["file"]))) for s in ("glove", "tracker")]
    name = f'{d["subject"]}_{d["id"]}'
    with open(out / f"{name}.csv", "w") as f:
        for k, (g, t) in enumerate(zip(*cols)):
            f.write(",".join(g + t + (["stamp"] if k == 0 else [repr((k - 1) / 30)])) + "\n")
    rows = list(csv.reader(open(ex / d["labels"]["operation"]["file"])))[1:]
    with open(out / f"{name}.labels.csv", "w") as f:
        f.write("start,end,label\n")
        for s, e, label in rows:
            f.write(f"{int(s) / 30!r},{int(e) / 30!r},{label}\n")
EOF
expect_exit 3 "a plain folder without --time-column" -- "$A" pbd import "$P" --catalogue "$EX/catalogue.json" \
  --object bottle_big --pattern '{subject}_*.csv' --out "$WORK/plain-is"
# Without dataset.json a recording's problem is reported at its CSV.
expect_exit 3 "a plain folder without --object" -- "$A" pbd import "$P" --catalogue "$EX/catalogue.json" \
  --pattern '{subject}_*.csv' --time-column stamp --out "$WORK/plain-is"
contains "$WORK/err" "$P/s1_bottle_big-G-s1-000.csv: no metadata \"object\"" "plain folder: the problem at the CSV"
expect_exit 0 "a plain folder with --time-column" -- "$A" pbd import "$P" --catalogue "$EX/catalogue.json" \
  --object bottle_big --pattern '{subject}_*.csv' --time-column stamp --out "$WORK/plain-is"
contains "$WORK/out" "1 objects, 15 operation demonstrations, 6 processes" "plain folder summary"
ls "$WORK/plain-is/bottle_big/processes" | grep -qx 'G-PW-P~s1_bottle_big-proc-s1-000' && ok || fail "plain folder: no G-PW-P process folder"
expect_exit 0 "train the plain import" -- "$A" -q pbd train "$WORK/plain-is"

# --- pbd live on an imported process --------------------------------------------
# The imported streams as live frames (the recording's own times): the plan
# equals the live plan on the generated tree, and, with a window and a lag
# longer than the recording (docs/pbd.md section 5.2), pbd classify --plan of
# the same folder byte for byte for a process without a repeated operation. On
# a process with a regrasp (G G) whose batch segmentation repeats G, rule 5 of
# the commit rule drops the repeat (within lag_s / 2 of the first G): the plans
# are the same process with the same steps, but the step matched to the first
# G ends where the next kept operation starts instead of at the dropped
# repeat's start, and the confidence is that of a segmentation without the
# repeat (here 1 against classify's 0.75).
regrasp=$(ls -d "$IS2"/bottle_big/processes/*-G@* | head -1)
plain=$(ls -d "$IS2"/bottle_big/processes/* | grep -v -- '-G@' | head -1)
n_live=0
for proc in "$regrasp" "$plain"; do
  n_live=$((n_live + 1))
  frames "$proc" "%.17g" > "$WORK/frames$n_live.csv" && ok || fail "frames of $proc"
  expect_exit 0 "live on the import ($proc)" -- bash -c "\"$A\" -q pbd live \"$IS2\" --object bottle_big --window 600 --lag 500 --plan \"$WORK/live2-$n_live.json\" < \"$WORK/frames$n_live.csv\""
  expect_exit 0 "live on the generated tree ($proc)" -- bash -c "\"$A\" -q pbd live \"$IS\" --object bottle_big --window 600 --lag 500 --plan \"$WORK/live1-$n_live.json\" < \"$WORK/frames$n_live.csv\""
  cmp -s "$WORK/live1-$n_live.json" "$WORK/live2-$n_live.json" && ok || fail "live: the plans of IS and IS2 differ ($proc)"
  expect_exit 0 "classify --plan ($proc)" -- "$A" -q pbd classify "$IS2" --object bottle_big "$proc" --plan "$WORK/classify$n_live.json"
  contains "$WORK/live2-$n_live.json" '"apprentice-action-plan"' "live plan"
done
cmp -s "$WORK/live2-2.json" "$WORK/classify2.json" && ok || fail "live: the plan differs from classify --plan ($plain)"
# The regrasp is in the batch segmentation (two G in a row): the repeat's start
# is where classify's first G ends.
expect_exit 0 "segment the regrasp process" -- "$A" pbd segment "$IS2" --object bottle_big "$regrasp"
repeat_start=$(awk '$1 ~ /^[A-Z]+$/ { if ($1 == prev) { print $3; exit } prev = $1 }' "$WORK/out")
[[ -n "$repeat_start" ]] && ok || fail "segment: no repeated operation in $regrasp"
python3 - "$WORK/live2-1.json" "$WORK/classify1.json" "$repeat_start" <<'EOF' && ok || fail "live on the regrasp process: another difference to classify --plan than the dropped repeat"
import json, sys
live, batch = (json.load(open(p)) for p in sys.argv[1:3])
repeat_start = float(sys.argv[3])
rest = lambda plan: {k: v for k, v in plan.items() if k not in ("operations", "confidence")}
assert rest(live) == rest(batch)
assert live["confidence"] >= batch["confidence"], (live["confidence"], batch["confidence"])
lo, bo = live["operations"], batch["operations"]
assert len(lo) == len(bo)
moved = 0
for k, (a, b) in enumerate(zip(lo, bo)):
    assert {x: y for x, y in a.items() if x != "end_s"} == {x: y for x, y in b.items() if x != "end_s"}
    if a["end_s"] != b["end_s"]:
        moved += 1
        assert abs(b["end_s"] - repeat_start) < 0.01, (b["end_s"], repeat_start)
        assert k + 1 < len(lo) and a["end_s"] == lo[k + 1]["start_s"], a
assert moved == 1, moved
EOF

# --- pbd live --variant ---------------------------------------------------------
# A copy of the trained import whose bottle_big has two variants: "same" (the
# object's length_m: the plan of no --variant) and "small" (other actuation
# points); an unknown variant, or any on an object without variants, is a usage
# error naming the variants, before any frame is read.
IS3="$WORK/c/is"
mkdir -p "$WORK/c" && cp -r "$IS2" "$IS3"
python3 - "$IS3/bottle_big/object.json" <<'EOF' && ok || fail "variants: object.json edit"
import json, sys
j = json.load(open(sys.argv[1]))
j["variants"] = [{"name": "same", "length_m": j["length_m"]}, {"name": "small", "length_m": 0.1}]
json.dump(j, open(sys.argv[1], "w"), indent=2)
EOF
live_variant() {  # live_variant WHAT OUT [--variant V]
  local what="$1" out="$2"
  shift 2
  expect_exit 0 "live $what" -- bash -c "\"$A\" -q pbd live \"$IS3\" --object bottle_big $* --plan \"$out\" < \"$WORK/frames1.csv\""
}
live_variant "without --variant" "$WORK/v0.json"
live_variant "--variant same" "$WORK/v1.json" --variant same
live_variant "--variant small" "$WORK/v2.json" --variant small
cmp -s "$WORK/v0.json" "$WORK/v1.json" && ok || fail "live --variant same: another plan than without --variant"
python3 - "$WORK/v0.json" "$WORK/v2.json" <<'EOF' && ok || fail "live --variant small: no actuation point moved"
import json, sys
a, b = (json.load(open(p))["operations"] for p in sys.argv[1:])
assert [o["start_s"] for o in a] == [o["start_s"] for o in b]
moved = [o for o, p in zip(a, b) if o["actuation_point"] and o["actuation_point"] != p["actuation_point"]]
assert moved, "no actuation point moved"
EOF
expect_exit 2 "live --variant unknown" -- bash -c "\"$A\" -q pbd live \"$IS3\" --object bottle_big --variant tiny --plan \"$WORK/v3.json\" < \"$WORK/frames1.csv\""
contains "$WORK/err" 'object "bottle_big" has no variant "tiny", expected one of "same", "small"' "live --variant unknown"
[[ ! -e "$WORK/v3.json" ]] && ok || fail "live --variant unknown: a plan written"
expect_exit 2 "live --variant without variants" -- bash -c "\"$A\" -q pbd live \"$IS2\" --object bottle_big --variant small < /dev/null"
contains "$WORK/err" 'object "bottle_big" has no variants, found "small"' "live --variant without variants"
expect_exit 0 "pbd live --help" -- "$A" pbd live --help
contains "$WORK/out" "--variant" "pbd live --help"

finish
