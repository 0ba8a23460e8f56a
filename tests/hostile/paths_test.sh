#!/usr/bin/env bash
# Hostile paths (issue 15, docs/formats.md sections 1.3 and 8): ids and file
# paths that would lead outside their folder, outputs that are inputs, folder
# entries dataset init cannot use (links that loop or dangle, a FIFO, a name
# that is not UTF-8), and the temporaries a killed writer leaves.
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=hostile_lib.sh
source "$(dirname "$0")/hostile_lib.sh"

W="$SRC/examples/workbench"
D="$WORK/d"  # A writable copy of the example dataset.
cp -r "$W" "$D"
expect_exit 0 "hmm fit on the example" -- "$A" -q hmm fit "$D" --states 3 --seed 7 -o "$WORK/model.json"
expect_exit 0 "features fit on the example" -- "$A" -q features fit "$SRC/tests/data/features/tiny" \
  --pipeline "$SRC/tests/data/features/seed001.json" -o "$WORK/pipeline.json"

# A secret outside every dataset: no message may quote it.
echo "SECRET-FIRST-LINE,x" >"$WORK/secret.csv"

# edited NAME PYTHON: a copy of the example as $WORK/NAME whose index is changed
# by PYTHON (acting on the parsed index `d`).
edited() {
  local name="$1" code="$2"
  rm -rf "${WORK:?}/$name"
  cp -r "$D" "$WORK/$name"
  python3 - "$WORK/$name/dataset.json" "$WORK" <<EOF
import json, sys
path, work = sys.argv[1], sys.argv[2]
d = json.load(open(path))
$code
json.dump(d, open(path, "w"))
EOF
}

# --- 1. ids -----------------------------------------------------------------------
edited id_dotdot 'd["demonstrations"][0]["id"] = "../escape"'
mkdir -p "$WORK/o"
rejected 3 "id ../escape: hmm decode" "dataset.json:/demonstrations/0/id: expected an id of letters" \
  --absent "$WORK/o/escape.states.labels.csv" --absent "$WORK/o/dec" -- \
  "$A" -q hmm decode "$WORK/id_dotdot" --model "$WORK/model.json" --out "$WORK/o/dec"
rejected 3 "id ../escape: features apply" "found \"../escape\"" \
  --absent "$WORK/o/escape.signal.csv" --absent "$WORK/o/feat" -- \
  "$A" -q features apply "$WORK/id_dotdot" --pipeline "$WORK/pipeline.json" --out "$WORK/o/feat"
rejected 3 "id ../escape: primitives extract" "/demonstrations/0/id" \
  --absent "$WORK/o/escape.demo_long.events.csv" --absent "$WORK/o/prim" -- \
  "$A" -q primitives extract "$WORK/id_dotdot" --out "$WORK/o/prim"
edited id_abs 'd["demonstrations"][1]["id"] = work + "/abs"'
rejected 3 "absolute id" "dataset.json:/demonstrations/1/id: expected an id" \
  --absent "$WORK/abs.states.labels.csv" -- \
  "$A" -q hmm decode "$WORK/id_abs" --model "$WORK/model.json" --out "$WORK/o/dec"
edited id_hidden 'd["demonstrations"][0]["id"] = "sub/.hidden"'
rejected 3 "id with a hidden part" "found \"sub/.hidden\"" -- "$A" -q dataset check "$WORK/id_hidden"
edited id_long 'd["demonstrations"][0]["id"] = "a" * 129'
rejected 3 "id of 129 bytes" "expected an id of at most 128 bytes, found 129 bytes" -- \
  "$A" -q dataset check "$WORK/id_long"
edited level_name 'd["levels"]["../lv"] = d["levels"].pop("operation")
for e in d["demonstrations"]: e["labels"] = {"../lv": e["labels"]["operation"]}'
rejected 3 "level name ../lv" "dataset.json:/levels/..~1lv: level name: expected an id" -- \
  "$A" -q dataset check "$WORK/level_name"
edited stream_name 'd["streams"][0]["name"] = "/glove"
for e in d["demonstrations"]: e["streams"] = {"/glove": e["streams"]["glove"]}'
rejected 3 "stream name /glove" "dataset.json:/streams/0/name: expected an id" -- \
  "$A" -q dataset check "$WORK/stream_name"
# An id that is valid keeps working, sub-folder ids included (dataset init's bottle/s1_1).
edited id_sub 'd["demonstrations"][0]["id"] = "bottle/s1_1"'
expect_exit 0 "id bottle/s1_1 decodes" -- "$A" -q hmm decode "$WORK/id_sub" --model "$WORK/model.json" \
  --out "$WORK/o/sub"
[[ -f "$WORK/o/sub/bottle/s1_1.states.labels.csv" ]] && ok || fail "bottle/s1_1: no decoded file in its sub-folder"

# --- 2. paths the index names ---------------------------------------------------------
edited stream_dotdot 'd["demonstrations"][0]["streams"]["glove"] = "../secret.csv"'
rejected 3 "stream path ../secret.csv" \
  "dataset.json:/demonstrations/0/streams/glove: expected a relative path inside the folder" -- \
  "$A" -q dataset check "$WORK/stream_dotdot"
if grep -q SECRET "$WORK/err"; then fail "stream path ../secret.csv: the message quotes the file"; else ok; fi
edited stream_deep 'd["demonstrations"][0]["streams"]["glove"] = {"file": "a/../../../../../../etc/shadow"}'
rejected 3 "stream path into /etc" "/demonstrations/0/streams/glove/file: expected a relative path" -- \
  "$A" -q dataset check "$WORK/stream_deep"
edited stream_abs 'd["demonstrations"][2]["streams"]["glove"] = work + "/secret.csv"'
rejected 3 "absolute stream path" "found the absolute path" -- "$A" -q dataset check "$WORK/stream_abs"
if grep -q SECRET "$WORK/err"; then fail "absolute stream path: the message quotes the file"; else ok; fi
edited label_dotdot 'd["demonstrations"][0]["labels"]["operation"]["file"] = "../secret.csv"'
rejected 3 "label path ../secret.csv" "/demonstrations/0/labels/operation/file: expected a relative path" -- \
  "$A" -q hmm fit "$WORK/label_dotdot" --states 2 -o "$WORK/never.json"
[[ ! -e "$WORK/never.json" ]] && ok || fail "label path ../secret.csv: hmm fit wrote its model"
edited stream_nul 'd["demonstrations"][0]["streams"]["glove"] = "s1_1.csv\u0000.txt"'
rejected 3 "stream path with a NUL byte" "found a NUL byte" -- "$A" -q dataset check "$WORK/stream_nul"
# A FIFO the index names is refused without being opened (it would block).
edited fifo_stream 'd["demonstrations"][0]["streams"]["glove"] = "pipe.csv"'
mkfifo "$WORK/fifo_stream/pipe.csv"
rejected 3 "a FIFO as a stream file" "/demonstrations/0/streams/glove: $WORK/fifo_stream/pipe.csv is not a regular file" -- \
  timeout 60 "$A" -q dataset check "$WORK/fifo_stream"
# A symbolic link inside the folder is followed (a recording may live elsewhere).
edited linked 'd["demonstrations"][0]["streams"]["glove"] = "elsewhere.csv"'
mv "$WORK/linked/s1_1.csv" "$WORK/s1_1-moved.csv"
ln -s "$WORK/s1_1-moved.csv" "$WORK/linked/elsewhere.csv"
expect_exit 0 "a stream file linked from elsewhere loads" -- "$A" -q dataset check "$WORK/linked"

# --- 3. outputs that are inputs -------------------------------------------------------
before=$(md5sum <"$D/s1_1.csv")
rejected 2 "hmm fit -o an input recording" "-o $D/s1_1.csv: is also an input of the command" -- \
  "$A" -q hmm fit "$D" --states 3 --seed 7 -o "$D/s1_1.csv"
[[ $(md5sum <"$D/s1_1.csv") == "$before" ]] && ok || fail "hmm fit -o an input recording changed it"
rejected 2 "hmm fit -o the index" "is also an input of the command" -- \
  "$A" -q hmm fit "$D" --states 3 -o "$D/dataset.json"
ln -s "$D/s1_2.labels.csv" "$WORK/alias.csv"
rejected 2 "hmm fit --json a link to an input label file" "--json $WORK/alias.csv: is also an input" -- \
  "$A" -q hmm fit "$D" --states 3 -o "$WORK/m2.json" --json "$WORK/alias.csv"
[[ ! -e "$WORK/m2.json" ]] && ok || fail "hmm fit --json an input: wrote its model"
rejected 2 "hmm fit -o and --json the same file" "--json $WORK/m3.json: is also the path of -o" -- \
  "$A" -q hmm fit "$D" --states 3 -o "$WORK/m3.json" --json "$WORK/m3.json"
rejected 2 "hmm select -o the dataset folder" "is also an input" -- \
  "$A" -q hmm select "$D" --states 1..2 -o "$D"
rejected 2 "hmm score --json the model" "--json $WORK/model.json: is also an input" -- \
  "$A" -q hmm score "$D" --model "$WORK/model.json" --json "$WORK/model.json"
rejected 2 "hmm decode --out the dataset folder" "--out $D: inside the input folder" -- \
  "$A" -q hmm decode "$D" --model "$WORK/model.json" --out "$D"
rejected 2 "hmm sample --out the model" "is also an input" -- \
  "$A" -q hmm sample "$WORK/model.json" --length 5 --out "$WORK/model.json"
rejected 2 "dataset check --json an input" "is also an input" -- \
  "$A" -q dataset check "$D" --json "$D/s2_1.csv"
rejected 2 "model check --json the model" "is also an input" -- \
  "$A" -q model check "$WORK/model.json" --json "$WORK/model.json"
cp "$SRC/tests/data/features/seed001.json" "$WORK/spec.json"
rejected 2 "features fit -o its pipeline spec" "-o $WORK/spec.json: is also an input" -- \
  "$A" -q features fit "$SRC/tests/data/features/tiny" --pipeline "$WORK/spec.json" -o "$WORK/spec.json"
cmp -s "$WORK/spec.json" "$SRC/tests/data/features/seed001.json" && ok || fail "features fit changed its spec"
rejected 2 "primitives calibrate -o an input" "is also an input" -- \
  "$A" -q primitives calibrate "$D" -o "$D/s3_1.csv"
mkdir -p "$WORK/imp"
cp "$SRC/tests/data/import/ts/Tiny_TRAIN.ts" "$WORK/imp/"
rejected 2 "dataset import ts --force --out the folder of its input" "holds an input of the command" -- \
  "$A" -q dataset import ts "$WORK/imp/Tiny_TRAIN.ts" --rate 10 --force --out "$WORK/imp"
[[ -f "$WORK/imp/Tiny_TRAIN.ts" ]] && ok || fail "dataset import --force removed its input"
rejected 2 "results select --json an input" "is also an input" -- \
  "$A" -q results select "$WORK/model.json" --json "$WORK/model.json"

# --- 4. entries dataset init cannot use -------------------------------------------------
# init_case NAME CODE MESSAGE: $WORK/NAME (made by the caller) is refused, no index written.
init_case() {
  rejected "$2" "dataset init: $1" "$3" --absent "$WORK/$1/dataset.json" -- \
    timeout 60 "$A" -q dataset init "$WORK/$1"
}
for k in loop dangling fifo badname looplabels socket; do
  mkdir -p "$WORK/$k"
  cp "$W/s1_1.csv" "$W/s1_1.labels.csv" "$WORK/$k/"
done
ln -s loop.csv "$WORK/loop/loop.csv"
init_case loop 3 "loop/loop.csv: a symbolic link to \"loop.csv\" that loops"
ln -s nowhere.csv "$WORK/dangling/s2.csv"
init_case dangling 3 "dangling/s2.csv: a dangling symbolic link to \"nowhere.csv\""
mkfifo "$WORK/fifo/s2.csv"
init_case fifo 3 "fifo/s2.csv: a FIFO (named pipe), expected a CSV file"
cp "$W/s1_2.csv" "$WORK/badname/caf$(printf '\xe9').csv"
init_case badname 3 'badname/caf\xE9.csv: the file name is not UTF-8 (shown escaped)'
if grep -q "type_error" "$WORK/err"; then fail "non-UTF-8 name: a JSON type error"; else ok; fi
rm "$WORK/looplabels/s1_1.labels.csv"
ln -s s1_1.labels.csv "$WORK/looplabels/s1_1.labels.csv"
init_case looplabels 3 "looplabels/s1_1.labels.csv: a symbolic link to \"s1_1.labels.csv\" that loops"
cp "$W/s1_2.csv" "$WORK/socket/my rec.csv"
init_case socket 3 "the id made of the file name: expected an id"
# Entries init does not read are not its business.
mkdir -p "$WORK/others"
cp "$W/s1_1.csv" "$WORK/others/"
ln -s nowhere "$WORK/others/README"
mkfifo "$WORK/others/pipe"
expect_exit 0 "dataset init ignores a dangling README link and a FIFO not named .csv" -- \
  timeout 60 "$A" -q dataset init "$WORK/others"

# --- 5. an information system whose recording id leaves its folder ---------------------
expect_exit 0 "pbd generate" -- "$A" -q pbd generate --out "$WORK/sys" --subjects 1 \
  --demos-per-operation 1 --processes-per-object 1 --seed 3 --objects bottle_big
rec=$(find "$WORK/sys" -name recording.json | sort | head -1)
sed -i 's#"id": *"[^"]*"#"id": "../escape"#' "$rec"
rejected 3 "pbd recording id ../escape" "recording.json:/id: expected an id" -- \
  "$A" -q pbd train "$WORK/sys"
rejected 2 "pbd evaluate --json a file of the system" "is also an input" -- \
  "$A" -q pbd evaluate "$WORK/sys" --json "$rec"

# --- 6. temporaries of a killed writer ----------------------------------------------------
# The test hook stops the writer after its temporary is complete, holding its
# lock, until it is killed (docs/formats.md section 8).
mkdir -p "$WORK/tmp"
# paused_fit [KNOWN]: starts hmm fit -o $WORK/tmp/m.json paused before its
# rename, sets pid, waits until a temporary other than KNOWN exists (or the
# writer ended) and sets mine to it.
paused_fit() {
  APPRENTICE_TEST_PAUSE_BEFORE_RENAME=1 "$A" -q hmm fit "$D" --states 3 --seed 7 -o "$WORK/tmp/m.json" \
    >/dev/null 2>&1 &
  pid=$!
  mine=""
  while kill -0 "$pid" 2>/dev/null && [[ -z "$mine" ]]; do
    mine=$(compgen -G "$WORK/tmp/.m.json.tmp.??????" | grep -vxF "${1:-none}" | head -1)
    [[ -n "$mine" ]] || sleep 0.05
  done
  kill -0 "$pid" 2>/dev/null && ok || fail "the paused writer exited before the kill"
}
paused_fit
kill -9 "$pid"
wait "$pid" 2>/dev/null
stale="$mine"
[[ -e "$stale" && ! -e "$WORK/tmp/m.json" ]] && ok || fail "SIGKILL before the rename: no temporary, or a target"
touch "$WORK/tmp/.other.json.tmp.abcdef" "$WORK/tmp/.m.json.tmp.abcdefg" "$WORK/tmp/m.json.tmp.abcdef"
# The next writer of the target removes the stale temporary, and it stays
# alive (paused, holding its own temporary) for the next check.
paused_fit "$stale"
live="$mine"
[[ ! -e "$stale" ]] && ok || fail "the next write kept the stale temporary $stale"
# A live writer holds its temporary: a concurrent writer of the same target
# neither removes it nor is disturbed by it.
expect_exit 0 "a write beside a live writer" -- "$A" -q hmm fit "$D" --states 3 --seed 7 -o "$WORK/tmp/m.json"
[[ -n "$live" && -e "$live" ]] && ok || fail "a concurrent write removed the live writer's temporary"
"$A" -q model check "$WORK/tmp/m.json" >/dev/null && ok || fail "the target is not a valid model"
kill -9 "$pid"
wait "$pid" 2>/dev/null
expect_exit 0 "a write after the second kill" -- "$A" -q hmm fit "$D" --states 3 --seed 7 -o "$WORK/tmp/m.json"
left=$(cd "$WORK/tmp" && ls -A | sort | tr '\n' ' ')
expected=".m.json.tmp.abcdefg .other.json.tmp.abcdef m.json m.json.tmp.abcdef "
[[ "$left" == "$expected" ]] && ok || fail "after the writes: '$left', expected '$expected'"
finish
