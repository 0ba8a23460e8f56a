#!/usr/bin/env bash
# Hostile input for the readers (issue 15, "Memory and time" and "Files the
# readers skip or misread"): deep JSON nesting, files far larger than any
# recording (sparse), NUL bytes, endless lines, gzip bombs, CR-only line ends
# and result files of a newer format version. Each is refused with exit 3, a
# message naming the limit, nothing written and, in the release build, a
# peak RSS under 256 MB (docs/formats.md, "Reader limits").
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=hostile_lib.sh
source "$(dirname "$0")/hostile_lib.sh"

# A valid one-recording dataset folder; each case copies it and spoils one file.
csv=$'time,a,b\n0,1,2\n0.1,2,3\n0.2,3,4\n'
fresh() {
  rm -rf "$WORK/d"
  mkdir -p "$WORK/d"
  printf '%s' "$csv" > "$WORK/d/s1_1.csv"
}
fresh
expect_exit 0 "a valid dataset initialises" -- "$A" -q dataset init "$WORK/d"
cp "$WORK/d/dataset.json" "$WORK/dataset.json.good"

# --- JSON nesting: refused at the bracket past the limit, in linear memory ------
deep() { head -c "$1" /dev/zero | tr '\0' '['; }
deep 81920 > "$WORK/deep80k.json"
deep 4194304 > "$WORK/deep4m.json"
rejected 3 "model check, 80 KB of [" "deep80k.json:1:513: arrays and objects nested 513 deep, expected at most 512" \
  -- "$A" model check "$WORK/deep80k.json"
rejected 3 "model check, 4 MB of [" "nested 513 deep" -- "$A" model check "$WORK/deep4m.json"
cp "$WORK/deep80k.json" "$WORK/d/dataset.json"
rejected 3 "dataset check, 80 KB of [" "dataset.json:1:513: arrays and objects nested 513 deep" \
  -- "$A" dataset check "$WORK/d"
# Objects nest the same way, and the position counts lines.
{ printf '{\n'; for _ in $(seq 600); do printf '"a": {'; done; } > "$WORK/deep-object.json"
rejected 3 "model check, objects 600 deep" "deep-object.json:2:3072: arrays and objects nested 513 deep" \
  -- "$A" model check "$WORK/deep-object.json"

# --- size limits: refused before reading ---------------------------------------
fresh
truncate -s 2G "$WORK/d/s1_1.csv"
rejected 3 "dataset init, 2 GB sparse CSV" "s1_1.csv: the file is 2147483648 bytes, larger than the limit of 1073741824 bytes (set APPRENTICE_MAX_INPUT_MIB to raise it)" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"
truncate -s 2G "$WORK/big.json"
rejected 3 "model check, 2 GB sparse JSON" "big.json: the file is 2147483648 bytes, larger than the limit of 268435456 bytes (set APPRENTICE_MAX_JSON_MIB to raise it)" \
  -- "$A" model check "$WORK/big.json"
fresh
cp "$WORK/dataset.json.good" "$WORK/d/dataset.json"
truncate -s 2G "$WORK/d/dataset.json"
rejected 3 "dataset check, 2 GB sparse dataset.json" "larger than the limit of 268435456 bytes" \
  -- "$A" dataset check "$WORK/d"
truncate -s 2G "$WORK/big.ts"
rejected 3 "import ts, 2 GB sparse .ts" "big.ts: the file is 2147483648 bytes, larger than the limit" \
  --absent "$WORK/ts-out" -- "$A" -q dataset import ts "$WORK/big.ts" --out "$WORK/ts-out"
truncate -s 2G "$WORK/big.data"
rejected 3 "import libras, 2 GB sparse file" "big.data: the file is 2147483648 bytes, larger than the limit" \
  --absent "$WORK/libras-out" -- "$A" -q dataset import libras "$WORK/big.data" --out "$WORK/libras-out"
# The limit is raised by its variable (then the NUL at the start stops the read).
fresh
truncate -s 2G "$WORK/d/s1_1.csv"
rejected 3 "dataset init, 2 GB sparse CSV, limit raised" "s1_1.csv:5:1: NUL byte" \
  --absent "$WORK/d/dataset.json" -- env APPRENTICE_MAX_INPUT_MIB=4096 "$A" -q dataset init "$WORK/d"
rejected 2 "a limit that is not a number" "APPRENTICE_MAX_INPUT_MIB is \"lots\", expected a whole number of MiB" \
  --absent "$WORK/d/dataset.json" -- env APPRENTICE_MAX_INPUT_MIB=lots "$A" -q dataset init "$WORK/d"

# --- NUL bytes: refused where met, with the rest of the file unread -------------
fresh
printf '%s' "$csv" > "$WORK/d/s1_1.csv"
truncate -s 900M "$WORK/d/s1_1.csv"
rejected 3 "dataset init, NULs after 4 lines (900 MB)" "s1_1.csv:5:1: NUL byte, expected UTF-8 text" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"
fresh
printf 'time,a\n0,1\n0.1,\0002\n' > "$WORK/d/s1_1.csv"
rejected 3 "dataset init, one NUL in a field" "s1_1.csv:3:5: NUL byte" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"

# --- over-long lines: refused at the limit --------------------------------------
fresh
head -c 67108864 /dev/zero | tr '\0' a > "$WORK/d/s1_1.csv"
rejected 3 "dataset init, one 64 MB line" "s1_1.csv:1:4194305: line longer than 4194304 bytes, the line limit (set APPRENTICE_MAX_LINE_MIB to raise it)" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"
rejected 3 "dataset init, line limit lowered" "line longer than 1048576 bytes" \
  --absent "$WORK/d/dataset.json" -- env APPRENTICE_MAX_LINE_MIB=1 "$A" -q dataset init "$WORK/d"
head -c 67108864 /dev/zero | tr '\0' 1 > "$WORK/long.ts"
rejected 3 "import ts, one 64 MB line" "long.ts:1:4194305: line longer than 4194304 bytes" \
  --absent "$WORK/ts-out" -- "$A" -q dataset import ts "$WORK/long.ts" --out "$WORK/ts-out"

# --- gzip: decompressed chunk by chunk --------------------------------------------
# 64 MB members concatenated: gzip(1) and the reader read them as one stream.
head -c 67108864 /dev/zero | gzip -1 > "$WORK/zeros64.gz"
for _ in $(seq 48); do cat "$WORK/zeros64.gz"; done > "$WORK/bomb.gz"
fresh
cp "$WORK/bomb.gz" "$WORK/d/s1_1.csv"
rejected 3 "dataset init, a 3 GB gzip bomb of NULs" "s1_1.csv:1:1: NUL byte" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"
# A 2 GB line: 32 members of 64 MB of 'y', no line end.
head -c 67108864 /dev/zero | tr '\0' y | gzip -1 > "$WORK/y64.gz"
for _ in $(seq 32); do cat "$WORK/y64.gz"; done > "$WORK/d/s1_1.csv"
rejected 3 "dataset init, a 2 GB gzipped line" "s1_1.csv:1:4194305: line longer than 4194304 bytes" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"
# Valid lines beyond the size limit (lowered here: at the default 1 GiB the
# reader would hold 1 GiB before refusing, which is the limit's purpose).
{ printf 'time,a\n' | gzip; for _ in $(seq 5); do yes 0,1 | head -c 16777216 | gzip -1; done; } > "$WORK/d/s1_1.csv"
rejected 3 "dataset init, 80 MB of gzipped lines over a 64 MiB limit" "s1_1.csv: the decompressed content is larger than the limit of 67108864 bytes (set APPRENTICE_MAX_INPUT_MIB to raise it)" \
  --absent "$WORK/d/dataset.json" -- env APPRENTICE_MAX_INPUT_MIB=64 "$A" -q dataset init "$WORK/d"

# --- CR-only line ends --------------------------------------------------------------
fresh
printf 'time,a\r0,1\r0.1,2\r' > "$WORK/d/s1_1.csv"
rejected 3 "dataset init, CR-only line ends" "s1_1.csv:1:7: carriage return inside the header line (CR-only line ends?), expected lines ending in \\n or \\r\\n" \
  --absent "$WORK/d/dataset.json" -- "$A" -q dataset init "$WORK/d"

# --- pbd live: frames from stdin, read with the same line limit and NUL check ------
IS="$WORK/is"
expect_exit 0 "a small information system" -- "$A" -q pbd generate --out "$IS" --subjects 2 \
  --demos-per-operation 2 --processes-per-object 2 --seed 3 --objects bottle_big
expect_exit 0 "trained" -- "$A" -q pbd train "$IS" --sweeps 1
rejected 3 "pbd live, a 2 GB line on stdin" "<stdin>:1:4194305: line longer than 4194304 bytes" \
  --absent "$WORK/plan.json" -- bash -c "yes | tr -d '\n' | head -c 2147483648 | \"\$0\" pbd live \"\$1\" --object bottle_big --plan \"\$2\"" "$A" "$IS" "$WORK/plan.json"
rejected 3 "pbd live, 2 GB of NULs on stdin" "<stdin>:1:1: NUL byte, expected UTF-8 text" \
  --absent "$WORK/plan.json" -- bash -c "head -c 2147483648 /dev/zero | \"\$0\" pbd live \"\$1\" --object bottle_big --plan \"\$2\"" "$A" "$IS" "$WORK/plan.json"

# --- result files of a newer format version ----------------------------------------
cat > "$WORK/result99.json" <<'JSON'
{"format": "apprentice-evaluation", "version": 99, "kind": "segmentation", "dataset": "d",
 "method": "svm-hmm", "protocol": "louo", "level": "gesture",
 "overall": {"frame_accuracy": 0.5}, "folds": []}
JSON
rejected 3 "results table, format version 99" "result99.json:/version: evaluation format version 99 is newer than this build of apprentice reads (up to 1)" \
  -- "$A" results table "$WORK/result99.json"
rejected 3 "results select, format version 99" "result99.json:/version: evaluation format version 99 is newer than this build" \
  --absent "$WORK/selection.json" -- "$A" results select "$WORK/result99.json" --json "$WORK/selection.json"
finish
