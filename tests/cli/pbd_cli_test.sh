#!/usr/bin/env bash
# End-to-end tests of `apprentice pbd generate|train|recognize|segment|classify|
# evaluate|live` on a small generated information system (two objects, four
# subjects, few demonstrations): the files each command writes, determinism
# (same seed → same bytes, any thread count), the action plan, the report,
# live mode from stdin and TCP, and exit codes with located messages for bad
# input.
#   pbd_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

R="$WORK/is"
GEN=(--subjects 4 --demos-per-operation 8 --processes-per-object 10 --seed 3 --objects bottle_big,hammer_big)

# --- help ------------------------------------------------------------------------
expect_exit 0 "pbd --help" -- "$A" pbd --help
contains "$WORK/out" "generate" "pbd --help"
expect_exit 2 "pbd without command" -- "$A" pbd
contains "$WORK/err" "expected a command after 'pbd'" "pbd without command"
for c in generate train recognize segment classify evaluate live; do
  expect_exit 0 "pbd $c --help" -- "$A" pbd "$c" --help
  contains "$WORK/out" "Example" "pbd $c --help"
done

# --- generate --------------------------------------------------------------------
expect_exit 0 "generate" -- "$A" -q pbd generate --out "$R" "${GEN[@]}"
for f in information-system.json workbench.json primitives.json dataset.json bottle_big/object.json \
         bottle_big/G/calibration.json hammer_big/H/calibration.json; do
  [[ -f "$R/$f" ]] && ok || fail "generate: $f missing"
done
[[ ! -e "$R.partial" ]] && ok || fail "generate: $R.partial left behind"
n_demo=$(ls "$R/bottle_big/PW/demonstrations" | wc -l)
[[ $n_demo -eq 8 ]] && ok || fail "generate: $n_demo PW demonstrations, expected 8"
n_proc=$(ls "$R/hammer_big/processes" | wc -l)
[[ $n_proc -eq 10 ]] && ok || fail "generate: $n_proc hammer processes, expected 10"
demo=$(ls -d "$R"/bottle_big/PW/demonstrations/* | head -1)
for f in glove.csv tracker.csv hand.csv hand_xyz.csv demo_long.csv demo_short.csv recording.json truth.json; do
  [[ -f "$demo/$f" ]] && ok || fail "generate: demonstration file $f missing"
done
contains "$demo/hand_xyz.csv" "time,symbol" "primitive file header"
expect_exit 0 "dataset check on the information system" -- "$A" dataset check "$R"
# Determinism: the same options give the same bytes, whatever the thread count.
mkdir -p "$WORK/copy"
expect_exit 0 "generate again, 1 thread" -- "$A" -q --threads 1 pbd generate --out "$WORK/copy/is" "${GEN[@]}"
if diff -r "$R" "$WORK/copy/is" >/dev/null; then ok; else fail "generate is not deterministic"; diff -r "$R" "$WORK/copy/is" | head -5; fi
expect_exit 2 "generate into a non-empty folder" -- "$A" pbd generate --out "$R" "${GEN[@]}"
contains "$WORK/err" "$R" "generate into a non-empty folder names it"
expect_exit 2 "generate an unknown object" -- "$A" pbd generate --out "$WORK/x" --objects teapot
contains "$WORK/err" "teapot" "unknown object named"
echo '{"format": "apprentice-demonstrator", "version": 1, "rate_hz": -3}' > "$WORK/bad-config.json"
expect_exit 3 "generate with a bad demonstrator config" -- "$A" pbd generate --out "$WORK/x" --config "$WORK/bad-config.json"
contains "$WORK/err" "bad-config.json" "bad config located"

# --- before training -------------------------------------------------------------
expect_exit 1 "recognize before train" -- "$A" pbd recognize "$R" --object bottle_big "$demo"
contains "$WORK/err" "pbd train" "recognize before train says what to run"

# --- train -----------------------------------------------------------------------
expect_exit 0 "train" -- "$A" pbd train "$R" --sweeps 1
contains "$WORK/out" "bottle_big" "train table"
for f in bottle_big/configuration/settings.json bottle_big/configuration/confusion.json \
         bottle_big/PW/models/markov.json hammer_big/H/models/markov.json; do
  [[ -f "$R/$f" ]] && ok || fail "train: $f missing"
done
contains "$R/bottle_big/configuration/settings.json" '"trace"' "settings keep the optimisation trace"
expect_exit 0 "model check on a markov file" -- "$A" model check "$R/bottle_big/PW/models/markov.json"
# Training is deterministic for any thread count.
expect_exit 0 "train the copy, 1 thread" -- "$A" -q --threads 1 pbd train "$WORK/copy/is" --sweeps 1
for f in bottle_big/configuration/settings.json bottle_big/configuration/confusion.json bottle_big/G/models/markov.json; do
  if diff <(grep -v '"command_line"\|"threads"' "$R/$f") <(grep -v '"command_line"\|"threads"' "$WORK/copy/is/$f") >/dev/null; then ok; else
    fail "train: $f differs between 2 threads and 1"; fi
done

# --- recognize / segment / classify ----------------------------------------------
expect_exit 0 "recognize" -- "$A" pbd recognize "$R" --object bottle_big "$demo" --json "$WORK/rec.json"
contains "$WORK/out" "runner-up" "recognize table"
contains "$WORK/rec.json" '"margin"' "recognize JSON"
proc=$(ls -d "$R"/bottle_big/processes/G@*-PW@*-P@* | head -1)
expect_exit 0 "segment" -- "$A" pbd segment "$R" --object bottle_big "$proc" --json "$WORK/seg.json"
contains "$WORK/out" "polynomial order" "segment output"
contains "$WORK/seg.json" '"timelines"' "segment JSON has the timelines"
expect_exit 0 "segment, seed location rule" -- "$A" pbd segment "$R" --object bottle_big "$proc" --location-rule start
expect_exit 0 "classify" -- "$A" pbd classify "$R" --object bottle_big "$proc" --plan "$WORK/plan.json"
contains "$WORK/out" "process:" "classify output"
contains "$WORK/plan.json" '"format": "apprentice-action-plan"' "action plan format"
contains "$WORK/plan.json" '"operations"' "action plan operations"
five=$(ls -d "$R"/bottle_big/processes/* | head -5)
# shellcheck disable=SC2086
expect_exit 0 "classify five demonstrations" -- "$A" pbd classify "$R" --object bottle_big $five
expect_exit 2 "classify an unknown object" -- "$A" pbd classify "$R" --object teapot "$proc"
contains "$WORK/err" "bottle_big" "unknown object lists the known ones"
# A damaged primitive file is reported at its line and column.
cp -r "$proc" "$WORK/damaged"
printf 'time,symbol\n0.0,none\n0.15,+q\n' > "$WORK/damaged/hand_xyz.csv"
expect_exit 3 "segment a damaged primitive file" -- "$A" pbd segment "$R" --object bottle_big "$WORK/damaged"
contains "$WORK/err" "hand_xyz.csv:3:" "damaged primitive file located"

# --- evaluate --------------------------------------------------------------------
expect_exit 0 "evaluate" -- "$A" pbd evaluate "$R" --report "$WORK/report.html" --json "$WORK/metrics.json" --sweeps 1
contains "$WORK/out" "op_perfect" "evaluate table"
contains "$WORK/out" "held-out subjects" "evaluate runs both protocols"
contains "$WORK/metrics.json" '"apprentice-pbd-evaluation"' "metrics JSON format"
contains "$WORK/metrics.json" '"proc_classification5"' "metrics JSON has every metric"
contains "$WORK/report.html" "<svg" "report has charts"
contains "$WORK/report.html" "seed 003 published" "report compares with the seed"
if grep -q 'https\?://' "$WORK/report.html"; then fail "report references the network"; else ok; fi
expect_exit 0 "evaluate seed protocol again" -- "$A" -q pbd evaluate "$R" --protocol seed --json "$WORK/m1.json"
expect_exit 0 "evaluate seed protocol, 1 thread" -- "$A" -q --threads 1 pbd evaluate "$R" --protocol seed --json "$WORK/m2.json"
if diff <(grep -v '"command_line"\|"threads"' "$WORK/m1.json") <(grep -v '"command_line"\|"threads"' "$WORK/m2.json") >/dev/null; then ok; else
  fail "evaluate differs between thread counts"; fi

# --- metrics without cases (issue 21): null in JSON, "–" in the table and report --
# Four demonstrations per configuration: no group of five; no processes at all:
# no process metric. Defined metrics stay numbers, the counts stay.
SMALL=(--subjects 2 --demos-per-operation 6 --objects bottle_big --seed 3)
expect_exit 0 "generate without groups of five" -- "$A" -q pbd generate --out "$WORK/four" "${SMALL[@]}" --processes-per-object 8 --repetitions 4
expect_exit 0 "generate without processes" -- "$A" -q pbd generate --out "$WORK/noproc" "${SMALL[@]}" --processes-per-object 0
for is in four noproc; do
  expect_exit 0 "train $is" -- "$A" pbd train "$WORK/$is" --sweeps 1
  cp "$WORK/out" "$WORK/$is.train.out"
  expect_exit 0 "evaluate $is" -- "$A" pbd evaluate "$WORK/$is" --sweeps 1 --json "$WORK/$is.json" --report "$WORK/$is.html"
  cp "$WORK/out" "$WORK/$is.out"
done
python3 - "$WORK/four.json" "$WORK/noproc.json" <<'EOF' && ok || fail "metrics without cases are not null, or defined ones are"
import json, sys
four, noproc = (json.load(open(f)) for f in sys.argv[1:])
every = ["op_perfect", "op_100", "op_50", "wrong_op", "loc_perfect", "loc_100",
         "proc_classification", "proc_perfect", "proc_classification5", "proc_perfect5", "performance"]
for p in four["protocols"]:
    for m in [p["overall"], p["overall_without_screwdriver"]] + [o["metrics"] for o in p["objects"]]:
        assert m["processes"] == 8 and m["groups"] == 0 and m["segmented"] > 0, m
        assert m["proc_classification5"] is None and m["proc_perfect5"] is None, m
        assert all(isinstance(m[k], float) for k in every if not k.endswith("5")), m
for p in noproc["protocols"]:
    assert p["operation_accuracy"] > 0, p
    for m in [p["overall"], p["overall_without_screwdriver"]] + [o["metrics"] for o in p["objects"]]:
        assert m["processes"] == 0 and m["groups"] == 0 and m["segmented"] == 0, m
        assert all(m[k] is None for k in every), m
EOF
# The table: "–" in the two "5" columns (four), in every process column (noproc).
if grep -E '^bottle_big +[0-9.]+ +([0-9.]+ +){8}– +– +[0-9.]+$' "$WORK/four.out" >/dev/null; then ok; else
  fail "four: the table lacks – in the 5 columns"; cat "$WORK/four.out"; fi
if grep -E '^all +[0-9.]+( +–){11}$' "$WORK/noproc.out" >/dev/null; then ok; else
  fail "noproc: the table lacks – in the process columns"; cat "$WORK/noproc.out"; fi
# pbd train: P has no cases without processes (no search ran).
if grep -E '^bottle_big +5 +[0-9.]+ +– +1$' "$WORK/noproc.train.out" >/dev/null; then ok; else
  fail "noproc: the train table lacks – for P"; cat "$WORK/noproc.train.out"; fi
if grep -E '^bottle_big +5 +[0-9.]+ +[0-9.]+ +[0-9]+$' "$WORK/four.train.out" >/dev/null; then ok; else
  fail "four: the train table lacks P"; cat "$WORK/four.train.out"; fi
contains "$WORK/noproc.html" '<td class="num strong missing">–</td>' "report writes – for a metric without cases"
contains "$WORK/noproc.html" '<td class="num missing">–</td>' "report summary writes – for a metric without cases"
if grep -q 'n/a' "$WORK/noproc.html"; then fail "report writes n/a for a metric without cases"; else ok; fi
# --- held-out subjects with an operation of one subject (issue 21 item 7) ---------
# Only s1 demonstrates H: the fold holding s1 out trains without H and counts s1's
# H demonstrations and the processes needing H; one subject only: nothing evaluable.
RARE=(--demos-per-operation 6 --repetitions 1 --objects hammer_big --seed 3)
expect_exit 0 "generate rare" -- "$A" -q pbd generate --out "$WORK/rare" --subjects 3 --processes-per-object 9 "${RARE[@]}"
rm -rf "$WORK"/rare/hammer_big/H/demonstrations/hammer_big-H-s[23]-*
n_need=$(ls "$WORK/rare/hammer_big/processes" | grep -c 'H@.*~s1-')
expect_exit 0 "evaluate rare (held-out subjects)" -- "$A" pbd evaluate "$WORK/rare" --protocol subjects --no-optimise --json "$WORK/rare.json" --report "$WORK/rare.html"
contains "$WORK/out" "hammer_big: left out, no other subject demonstrated it: H when holding out s1 (2 demonstrations, $n_need processes)" "evaluate rare prints the left-out operation"
contains "$WORK/rare.html" "left out of a fold" "report rare has the left-out table"
python3 - "$WORK/rare.json" "$n_need" <<'EOF' && ok || fail "rare: the folds do not count the left-out operation"
import json, sys
folds = json.load(open(sys.argv[1]))["protocols"][0]["objects"][0]["folds"]
assert [f["subject"] for f in folds] == ["s1", "s2", "s3"], folds
assert folds[0]["left_out"] == [{"operation": "H", "demonstrations": 2, "processes": int(sys.argv[2])}], folds
assert folds[0]["left_out_processes"] == int(sys.argv[2]) and folds[0]["processes"] > 0, folds
assert all(f["left_out"] == [] and f["evaluated"] for f in folds[1:]), folds
EOF
expect_exit 0 "generate lonely" -- "$A" -q pbd generate --out "$WORK/lonely" --subjects 1 --processes-per-object 2 "${RARE[@]}"
expect_exit 0 "evaluate lonely (one subject)" -- "$A" pbd evaluate "$WORK/lonely" --protocol subjects --no-optimise --json "$WORK/lonely.json"
contains "$WORK/out" "hammer_big: no fold could be evaluated" "evaluate lonely says nothing was evaluated"
if grep -E '^hammer_big( +–){12}$' "$WORK/out" >/dev/null; then ok; else
  fail "lonely: the table lacks – in every column"; cat "$WORK/out"; fi
python3 - "$WORK/lonely.json" <<'EOF' && ok || fail "lonely: metrics are not null"
import json, sys
p = json.load(open(sys.argv[1]))["protocols"][0]
o = p["objects"][0]
assert p["operation_accuracy"] is None and o["operation_accuracy"] is None, p
assert o["metrics"]["processes"] == 0 and o["metrics"]["op_perfect"] is None, o
assert o["folds"][0]["evaluated"] is False and len(o["folds"][0]["left_out"]) == 3, o
EOF

# Every evaluation JSON against docs/schemas/pbd-evaluation.schema.json.
if python3 -c 'import jsonschema' 2>/dev/null; then
  python3 - "$SRC/docs/schemas/pbd-evaluation.schema.json" "$WORK/metrics.json" "$WORK/four.json" "$WORK/noproc.json" "$WORK/rare.json" "$WORK/lonely.json" <<'EOF' && ok || fail "schema: an evaluation JSON does not validate"
import json, sys, jsonschema
validator = jsonschema.Draft202012Validator(json.load(open(sys.argv[1])))
for path in sys.argv[2:]:
    errors = [e.message for e in validator.iter_errors(json.load(open(path)))]
    assert not errors, (path, errors[:3])
bad = json.load(open(sys.argv[2]))
bad["protocols"][0]["overall"]["op_perfect"] = "0.0"
assert list(validator.iter_errors(bad)), "the schema accepts a string for a metric"
EOF
else
  echo "skipped: the schema check (python3 without jsonschema)"
fi

# --- live ------------------------------------------------------------------------
# One frame per line: frames() of test_lib.sh.
frames "$proc" > "$WORK/frames.csv" && ok || fail "frames: cannot build live lines from $proc"
expect_exit 0 "live from stdin" -- bash -c "\"$A\" pbd live \"$R\" --object bottle_big --plan \"$WORK/live-plan.json\" < \"$WORK/frames.csv\""
contains "$WORK/out" "process:" "live prints the process"
# The header line is not a frame (issue 15: "403 frames" for 402), nor is an input of a header only.
contains "$WORK/out" ", $(($(wc -l < "$WORK/frames.csv") - 1)) frames," "live counts the frames, not the header"
head -1 "$WORK/frames.csv" > "$WORK/header-only.csv"
expect_exit 2 "live with a header only" -- bash -c "\"$A\" pbd live \"$R\" --object bottle_big < \"$WORK/header-only.csv\""
contains "$WORK/err" "no frames" "header only: no frames"
contains "$WORK/live-plan.json" '"apprentice-action-plan"' "live writes an action plan"
expect_exit 0 "live JSON lines" -- bash -c "\"$A\" pbd live \"$R\" --object bottle_big --json < \"$WORK/frames.csv\""
contains "$WORK/out" '"operation"' "live JSON lines"
# Over TCP on localhost.
port=$((20000 + RANDOM % 20000))
("$A" pbd live "$R" --object bottle_big --port "$port" > "$WORK/tcp.out" 2> "$WORK/tcp.err") &
server=$!
for _ in $(seq 50); do grep -q listening "$WORK/tcp.err" 2>/dev/null && break; sleep 0.1; done
if bash -c "cat \"$WORK/frames.csv\" > /dev/tcp/127.0.0.1/$port" 2>/dev/null; then ok; else fail "live: cannot connect to port $port"; fi
wait "$server" && ok || fail "live over TCP exited non-zero: $(cat "$WORK/tcp.err")"
contains "$WORK/tcp.out" "process:" "live over TCP prints the process"
# Bad lines are located.
printf 'time,a\n0.0,1,2\n' > "$WORK/bad-frames.csv"
expect_exit 3 "live with a short line" -- bash -c "\"$A\" pbd live \"$R\" --object bottle_big < \"$WORK/bad-frames.csv\""
contains "$WORK/err" "<stdin>:2:" "short line located"
sed -n '1,3p' "$WORK/frames.csv" > "$WORK/bad2.csv"; echo "0.5,abc,1,1,1,1,0,0,0,0,0,0.1,0.1,0.1,1,0,0,0" >> "$WORK/bad2.csv"
expect_exit 3 "live with a non-number" -- bash -c "\"$A\" pbd live \"$R\" --object bottle_big < \"$WORK/bad2.csv\""
contains "$WORK/err" "<stdin>:4:" "non-number located"
contains "$WORK/err" '"abc"' "non-number quoted"

# --- malformed information systems ------------------------------------------------
cp -r "$R" "$WORK/broken"
mv "$WORK/broken/bottle_big/processes/$(basename "$proc")" "$WORK/broken/bottle_big/processes/G@L1-XX@L2~s1-999"
expect_exit 3 "a process folder naming an unknown operation" -- "$A" pbd train "$WORK/broken"
contains "$WORK/err" "G@L1-XX@L2~s1-999" "bad process folder named"
cp -r "$R" "$WORK/broken2"
rm "$WORK/broken2/hammer_big/object.json"
expect_exit 3 "a missing object.json" -- "$A" pbd train "$WORK/broken2"
contains "$WORK/err" "object.json" "missing object.json named"
expect_exit 3 "train a missing folder" -- "$A" pbd train "$WORK/nowhere"
contains "$WORK/err" "nowhere" "missing folder named"

finish
