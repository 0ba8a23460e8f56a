#!/usr/bin/env bash
# End-to-end tests of `apprentice assist simulate` (assist/experiment.h,
# report/assist_report.h; docs/assist.md "The simulation experiment"): the
# full default experiment once (exit 0, JSON valid against
# docs/schemas/assist-simulation.schema.json, the criterion's fields, the HTML
# report with its charts), the same seed giving the same JSON and report
# bytes (on a reduced session), and usage errors (exit 2) for out-of-range
# options; an unwritable output is exit 1 and leaves no file. The command reads
# no input file, so it has no exit 3.
# Usage: assist_simulate.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

expect_exit 0 "simulate --help" -- "$A" assist simulate --help
contains "$WORK/out" "--kp" "help names --kp"
contains "$WORK/out" "apprentice assist simulate --json r.json --report r.html" "help example"

# --- the default experiment --------------------------------------------------------
started=$(date +%s.%N)
expect_exit 0 "simulate (defaults)" -- "$A" assist simulate --json "$WORK/r.json" --report "$WORK/r.html"
echo "assist simulate with defaults: $(echo "$(date +%s.%N) - $started" | bc) s"
contains "$WORK/out" "criterion (last 3 trials)" "the criterion is printed"
contains "$WORK/r.html" "<svg" "the report has charts"
contains "$WORK/r.html" "The provoked wrong prediction" "the report shows the switch trial"
contains "$WORK/r.html" "Primitive tree and graph" "the report shows the tree"
python3 - "$WORK/r.json" "$SRC/docs/schemas/assist-simulation.schema.json" <<'PY' && ok || fail "simulation JSON"
import json, sys
r, schema = (json.load(open(p)) for p in sys.argv[1:])
try:  # The schema where python3 has jsonschema.
    import jsonschema
    jsonschema.validate(r, schema)
except ImportError:
    pass
assert r["format"] == "apprentice-assist-simulation" and r["version"] == 1, r["format"]
assert len(r["trials"]) == 9, len(r["trials"])
assert [t["path"] for t in r["trials"]] == [0, 1, 2] * 3
assert [t["trial"] for t in r["trials"] if "switch_path" in t] == [4]
assert r["gains"]["kp"] == [0, 0, 0] and r["gains"]["kd"] == [30, 30, 0.1], r["gains"]
c = r["criterion"]
last = r["trials"][-3:]
mean = lambda k: sum(t[k]["effort"] for t in last) / 3
assert abs(c["assisted_effort"] - mean("assisted")) < 1e-9 and abs(c["unassisted_effort"] - mean("unassisted")) < 1e-9
assert c["holds"] == (c["assisted_effort"] < c["unassisted_effort"])
for t in r["trials"]:
    assert t["oracle"]["effort"] < t["unassisted"]["effort"], t
assert r["wrong_prediction"]["trial"] == 4
PY

# --- determinism, and a Kp > 0 run ----------------------------------------------------
# The same command line twice (the report's metadata names it).
for k in 1 2; do
  expect_exit 0 "simulate reduced $k" -- "$A" assist simulate --trials 3 --paths 2 --seed 5 --kp 20 \
    --json "$WORK/s.json" --report "$WORK/s.html"
  mv "$WORK/s.json" "$WORK/s$k.json" && mv "$WORK/s.html" "$WORK/s$k.html"
done
cmp -s "$WORK/s1.json" "$WORK/s2.json" && ok || fail "same seed, different JSON bytes"
cmp -s "$WORK/s1.html" "$WORK/s2.html" && ok || fail "same seed, different report bytes"
contains "$WORK/s1.json" '"kp": [
    20.0,' "--kp reaches the gains"
expect_exit 0 "simulate --json -" -- "$A" assist simulate --trials 3 --paths 1 --json -
python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["paths"] == 1' "$WORK/out" && ok || fail "--json - writes the JSON to stdout"
python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["anchor"] == "observed"' "$WORK/out" && ok || fail "the JSON names the default anchor"
expect_exit 0 "simulate --anchor model" -- "$A" assist simulate --trials 3 --paths 1 --anchor model --json -
python3 -c 'import json,sys; assert json.load(open(sys.argv[1]))["anchor"] == "model"' "$WORK/out" && ok || fail "--anchor model reaches the learner"

# --- usage errors and an unwritable output -----------------------------------------
expect_exit 2 "--trials 2" -- "$A" assist simulate --trials 2 --json "$WORK/x.json"
expect_exit 2 "--trials 101" -- "$A" assist simulate --trials 101 --json "$WORK/x.json"
expect_exit 2 "--trials abc" -- "$A" assist simulate --trials abc --json "$WORK/x.json"
expect_exit 2 "--paths 4" -- "$A" assist simulate --paths 4 --json "$WORK/x.json"
expect_exit 2 "--paths 0" -- "$A" assist simulate --paths 0 --json "$WORK/x.json"
expect_exit 2 "--kp -1" -- "$A" assist simulate --kp -1 --json "$WORK/x.json"
expect_exit 2 "--anchor frame" -- "$A" assist simulate --anchor frame --json "$WORK/x.json"
contains "$WORK/err" "--anchor" "the --anchor usage error names the option"
expect_exit 2 "--json and --report the same file" -- "$A" assist simulate --json "$WORK/x" --report "$WORK/x"
[[ ! -e "$WORK/x.json" && ! -e "$WORK/x" ]] && ok || fail "a refused run wrote a file"
expect_exit 1 "unwritable --json" -- "$A" assist simulate --trials 3 --paths 1 --json "$WORK/missing/r.json"
[[ ! -e "$WORK/missing" ]] && ok || fail "an unwritable output left a file"

finish
