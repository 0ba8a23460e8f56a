#!/usr/bin/env bash
# End-to-end tests of the apprentice CLI on tiny fixtures: exit codes, help,
# error messages for every malformed file in tests/data/bad/, and the
# dataset commands on the shipped example.
#   cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

# --- help, version, usage errors -------------------------------------------
expect_exit 0 "--help" -- "$A" --help
contains "$WORK/out" "Exit codes: 0 success" "--help"
contains "$WORK/out" "Examples:" "--help"
[[ -s "$WORK/err" ]] && fail "--help wrote to stderr" || ok
expect_exit 0 "dataset init --help" -- "$A" dataset init --help
contains "$WORK/out" "apprentice dataset init recordings/ --pattern" "dataset init --help"
expect_exit 0 "dataset check --help" -- "$A" dataset check --help
contains "$WORK/out" "apprentice dataset check" "dataset check --help"
expect_exit 0 "model check --help" -- "$A" model check --help
expect_exit 0 "--version" -- "$A" --version
contains "$WORK/out" "apprentice 0." "--version"
expect_exit 2 "no subcommand" -- "$A"
expect_exit 2 "unknown option" -- "$A" --bogus
contains "$WORK/err" "error:" "unknown option"
expect_exit 2 "unknown subcommand" -- "$A" dataset frobnicate
contains "$WORK/err" "not expected: frobnicate" "unknown subcommand"
expect_exit 2 "unknown option named" -- "$A" --bogus
contains "$WORK/err" "not expected: --bogus" "unknown option named"
expect_exit 2 "group without command" -- "$A" dataset
contains "$WORK/err" "expected a command after 'dataset': init, check" "group without command"
expect_exit 0 "global options after the command" -- "$A" dataset check "$SRC/examples/workbench" -q --threads 1
contains "$WORK/out" "6 demonstrations" "global options after the command"
expect_exit 2 "--threads 0" -- "$A" --threads 0 dataset check "$SRC/examples/workbench"
expect_exit 2 "missing DIR" -- "$A" dataset check
expect_exit 2 "bad --label-units" -- "$A" dataset init "$WORK" --label-units hours

# --- dataset init --time-column (issue 21) -----------------------------------
T="$WORK/timecol"
mkdir -p "$T"
printf 'bend,stamp,press\n1,0.5,2\n3,0.75,4\n5,1.5,6\n' >"$T/r1.csv"
printf 'stamp,bend,press\n0,1,2\n0.1,3,4\n' >"$T/r2.csv"
expect_exit 0 "dataset init --help names --time-column" -- "$A" dataset init --help
contains "$WORK/out" "--time-column" "dataset init --help names --time-column"
expect_exit 0 "dataset init --time-column" -- "$A" dataset init "$T" --time-column stamp
contains "$WORK/out" "2 demonstrations (0 labelled), 2 channels" "dataset init --time-column"
contains "$T/dataset.json" '"time_column": "stamp"' "the index records the time column"
expect_exit 0 "dataset check of a named time column" -- "$A" dataset check "$T"
contains "$WORK/out" "5 frames" "dataset check of a named time column"
contains "$WORK/out" "timestamped" "dataset check of a named time column"
printf 'bend,press\n1,2\n' >"$T/r3.csv"
expect_exit 3 "a CSV without the time column" -- "$A" dataset init "$T" --time-column stamp --force
contains "$WORK/err" "r3.csv:1:1: expected a time column named \"stamp\" (the time column given), found the columns bend,press" "a CSV without the time column"
[[ -e "$T/dataset.json" ]] && grep -q r3 "$T/dataset.json" && fail "init rewrote the index despite the error" || ok
rm "$T/r3.csv"
printf 'bend,press\n1,2\n' >"$T/r1.csv"
expect_exit 3 "dataset check of a CSV without the time column" -- "$A" dataset check "$T"
contains "$WORK/err" "r1.csv:1:1: expected a time column named \"stamp\"" "dataset check of a CSV without the time column"

# --- every malformed file: exit 3 and the exact first error line -------------
while IFS=$'\t' read -r path how expected; do
  [[ -z "$path" || "$path" == \#* ]] && continue
  case "$how" in
    init)
      dir="$WORK/init_case"
      rm -rf "$dir" && mkdir -p "$dir"
      cp -r "$BAD/$path" "$dir/"
      if [[ "$path" == *.labels.csv ]]; then printf 'time,a\n0,1\n0.1,2\n' >"$dir/${path%.labels.csv}.csv"; fi
      (cd "$dir" && "$A" dataset init . >"$WORK/out" 2>"$WORK/err")
      rc=$?
      [[ -e "$dir/dataset.json" ]] && fail "$path: dataset init wrote dataset.json despite the error" || ok
      sed -i 's|\./||' "$WORK/err"
      ;;
    check) (cd "$BAD" && "$A" dataset check "$path" >"$WORK/out" 2>"$WORK/err"); rc=$?; sed -i "s|$path/||" "$WORK/err" ;;
    model) (cd "$BAD" && "$A" model check "$path" >"$WORK/out" 2>"$WORK/err"); rc=$? ;;
    *) fail "EXPECTED.tsv: unknown mode $how"; continue ;;
  esac
  if [[ $rc -ne 3 ]]; then fail "$path: exit $rc, expected 3"; fi
  first=$(head -1 "$WORK/err")
  if [[ "$first" == "error: $expected" ]]; then ok; else
    fail "$path: first error line"
    echo "  expected: error: $expected"
    echo "  found:    $first"
  fi
done <"$BAD/EXPECTED.tsv"

# --- dataset init / check on the example --------------------------------------
ex="$WORK/workbench"
cp -r "$SRC/examples/workbench" "$ex"
rm -f "$ex/dataset.json"
expect_exit 0 "init example" -- "$A" dataset init "$ex" --pattern '{subject}_{trial}.csv' --level operation --stream glove
contains "$WORK/out" "6 demonstrations (6 labelled), 17 channels" "init example"
cmp -s "$ex/dataset.json" "$SRC/examples/workbench/dataset.json" && ok || fail "init output differs from the shipped examples/workbench/dataset.json"
expect_exit 2 "init refuses to overwrite" -- "$A" dataset init "$ex"
contains "$WORK/err" "--force" "init refuses to overwrite"
expect_exit 0 "check example" -- "$A" dataset check "$ex"
contains "$WORK/out" "6 demonstrations, 3 subjects, 1204 frames" "check example"
contains "$WORK/out" "pour" "check example"
expect_exit 0 "check --json -" -- "$A" dataset check "$ex" --json -
contains "$WORK/out" '"format": "apprentice-dataset-summary"' "check --json -"
contains "$WORK/out" '"demonstrations": 6' "check --json -"
grep -q "^dataset " "$WORK/out" && fail "check --json - mixed the text summary into stdout" || ok
expect_exit 0 "check --json FILE" -- "$A" --threads 1 dataset check "$ex" --json "$WORK/s1.json"
expect_exit 0 "check --json FILE again" -- "$A" --threads 2 dataset check "$ex" --json "$WORK/s2.json"
cmp -s "$WORK/s1.json" "$WORK/s2.json" && ok || fail "summary JSON differs between --threads 1 and 2"
expect_exit 1 "--json into a missing folder" -- "$A" dataset check "$ex" --json "$WORK/no/such/dir/s.json"

# gzip is transparent; subject/trial/metadata from the pattern.
gz="$WORK/gz/bottle"
mkdir -p "$gz"
for f in "$SRC"/examples/workbench/s1_*.csv; do cp "$f" "$gz/"; done
gzip "$gz/s1_1.csv"
expect_exit 0 "init with gzip and metadata pattern" -- "$A" dataset init "$WORK/gz" --pattern '{object}/{subject}_{trial}.csv' --level operation
contains "$WORK/gz/dataset.json" '"object": "bottle"' "pattern metadata"
contains "$WORK/gz/dataset.json" '"bottle/s1_1.csv.gz"' "gzip file indexed"
expect_exit 0 "check gzip dataset" -- "$A" dataset check "$WORK/gz"
contains "$WORK/out" "2 demonstrations, 1 subjects" "check gzip dataset"

# Several bad files: every one is named, nothing is written.
mixed="$WORK/mixed"
mkdir -p "$mixed"
cp "$SRC/examples/workbench/s1_1.csv" "$mixed/good.csv"
cp "$BAD/csv_ragged_short.csv" "$BAD/csv_non_numeric.csv" "$mixed/"
expect_exit 3 "init names every bad file" -- "$A" dataset init "$mixed"
contains "$WORK/err" "csv_ragged_short.csv:3:8" "init names every bad file"
contains "$WORK/err" "csv_non_numeric.csv:17:5" "init names every bad file"
[[ -e "$mixed/dataset.json" ]] && fail "init wrote dataset.json for a folder with bad files" || ok
expect_exit 3 "pattern mismatch" -- "$A" dataset init "$ex" --force --pattern '{subject}-{trial}.csv'
contains "$WORK/err" "does not match the pattern" "pattern mismatch"

# --- model check ------------------------------------------------------------------
for golden in "$SRC"/tests/data/golden/hmm_v1_*.json; do
  [[ -e "$golden" ]] || continue
  expect_exit 0 "model check $(basename "$golden")" -- "$A" model check "$golden"
  contains "$WORK/out" "valid hmm model (version 1)" "model check $(basename "$golden")"
done
# Each emission kind is named, with what a frame holds.
for pair in gaussian_full:"gaussian-full emission over" gmm_full:"gmm-full emission over" \
            product_categorical:"channels" classifier_posterior:"classes"; do
  name=${pair%%:*} text=${pair#*:}
  expect_exit 0 "model check names $name" -- "$A" model check "$SRC/tests/data/golden/hmm_v1_$name.json"
  contains "$WORK/out" "$text" "model check names $name"
done
expect_exit 3 "model check missing file" -- "$A" model check "$WORK/none.json"
contains "$WORK/err" "none.json: cannot read the file" "model check missing file"

finish
