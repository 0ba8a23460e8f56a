#!/usr/bin/env bash
# End-to-end tests of `apprentice features fit|apply` on the tiny dataset of
# tests/data/features/tiny: exit codes, the fitted pipeline file, the derived
# dataset (loadable, labels carried over, input untouched), byte-identical
# re-application, and error messages with file and JSON pointer.
#   features_cli_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=test_lib.sh
source "$(dirname "$0")/test_lib.sh"

F="$SRC/tests/data/features"
D="$WORK/tiny"
cp -r "$F/tiny" "$D"
before=$(cd "$D" && find . -type f -exec sha256sum {} + | sort)

# --- help --------------------------------------------------------------------
expect_exit 0 "features fit --help" -- "$A" features fit --help
contains "$WORK/out" "apprentice features fit examples/workbench --pipeline" "features fit --help"
expect_exit 0 "features apply --help" -- "$A" features apply --help
contains "$WORK/out" "OUT/pipeline.json" "features apply --help"
expect_exit 2 "features without command" -- "$A" features
contains "$WORK/err" "expected a command after 'features': fit, apply" "features without command"

# --- fit ---------------------------------------------------------------------
P="$WORK/fitted.json"
expect_exit 0 "fit seed 001" -- "$A" features fit "$D" --pipeline "$F/seed001.json" -o "$P"
contains "$WORK/out" "wrote $P: 5 steps (1 fitted), 7 -> 9 channels, fitted on 3 demonstrations of stream glove" "fit summary"
contains "$P" '"kind": "pipeline"' "fitted file kind"
contains "$P" '"provenance"' "fitted file provenance"
contains "$P" '"fitted"' "fitted parameters"
contains "$P" '"bend_index_velocity"' "fitted output channels"
expect_exit 0 "fit quiet" -- "$A" features fit "$D" --pipeline "$F/seed001.json" -o "$WORK/q.json" -q
[[ -s "$WORK/out" ]] && fail "fit -q printed to stdout" || ok
# Refitting a fitted file gives the same pipeline (provenance aside).
expect_exit 0 "refit a fitted file" -- "$A" features fit "$D" --pipeline "$P" -o "$WORK/refit.json"
if cmp -s <(grep -v '"command_line"' "$P") <(grep -v '"command_line"' "$WORK/refit.json"); then ok; else
  fail "refitting changed the pipeline"
fi
expect_exit 0 "fit on one subject" -- "$A" features fit "$D" --pipeline "$F/seed001.json" --subjects b -o "$WORK/b.json"
contains "$WORK/out" "fitted on 1 demonstrations" "fit --subjects"
expect_exit 0 "fit on two demos" -- "$A" features fit "$D" --pipeline "$F/seed001.json" --demos d1,d3 -o "$WORK/d13.json"
contains "$WORK/out" "fitted on 2 demonstrations" "fit --demos"
if cmp -s <(grep -v '"command_line"' "$WORK/b.json") <(grep -v '"command_line"' "$P"); then
  fail "fit --subjects b gave the same scaling as all demonstrations"
else ok; fi

# --- apply -------------------------------------------------------------------
O="$WORK/derived"
expect_exit 0 "apply" -- "$A" features apply "$D" --pipeline "$P" --out "$O"
contains "$WORK/out" "wrote $O: 3 demonstrations, stream glove now 9 channels (7 before)" "apply summary"
expect_exit 0 "derived dataset loads" -- "$A" dataset check "$O"
contains "$O/dataset.json" '"bend_index_velocity"' "derived dataset channels"
[[ -f "$O/pipeline.json" ]] && cmp -s "$O/pipeline.json" "$P" && ok || fail "apply did not copy the pipeline"
n=$(ls "$O"/*.labels.csv 2>/dev/null | wc -l)
[[ $n -eq 3 ]] && ok || fail "apply wrote $n label files, expected 3"
/usr/bin/python3 - "$D" "$O" <<'EOF' && ok || fail "derived values or labels wrong"
import csv, json, sys
src, out = sys.argv[1], sys.argv[2]
index = json.load(open(out + "/dataset.json"))
assert [d["id"] for d in index["demonstrations"]] == ["d1", "d2", "d3"]
for d in index["demonstrations"]:
    rows = list(csv.reader(open(out + "/" + d["streams"]["glove"])))
    raw = list(csv.reader(open(src + "/" + d["id"] + ".csv")))
    assert len(rows) == len(raw), (len(rows), len(raw))
    assert rows[0][-2:] == ["bend_index_velocity", "bend_thumb_velocity"], rows[0]
    # Min-max scaled channels lie near [0, 1] (the fit averages per-sequence extremes).
    for r in rows[1:]:
        for v in r[1:]:
            assert -0.6 < float(v) < 1.6, v
    # The labels cover the same frames: grasp for the first half, then pour.
    labels = list(csv.reader(open(out + "/" + d["labels"]["operation"]["file"])))
    assert labels[0] == ["start", "end", "label"], labels[0]
    assert [l[2] for l in labels[1:]] == ["grasp", "pour"], labels
EOF
after=$(cd "$D" && find . -type f -exec sha256sum {} + | sort)
[[ "$before" == "$after" ]] && ok || fail "apply modified the input dataset"

# Re-applying gives the same bytes.
expect_exit 0 "apply again" -- "$A" features apply "$D" --pipeline "$P" --out "$WORK/derived2"
if diff -r "$O" "$WORK/derived2" >/dev/null; then ok; else fail "re-applying gave different files"; fi
# Applying to the derived dataset is refused: its channels are the pipeline's output.
expect_exit 3 "apply to the derived dataset" -- "$A" features apply "$O" --pipeline "$P" --out "$WORK/x"
contains "$WORK/err" "fitted.json:/input: the pipeline takes the channels [bend_index" "channel mismatch"

# Modalities: PCA on the bend channels, z-scores, channel selection.
expect_exit 0 "fit modalities" -- "$A" features fit "$D" --pipeline "$F/modalities.json" -o "$WORK/m.json"
expect_exit 0 "apply modalities" -- "$A" features apply "$D" --pipeline "$WORK/m.json" --out "$WORK/m"
contains "$WORK/m/dataset.json" '"bend_pc0"' "PCA channels"
expect_exit 0 "modalities dataset loads" -- "$A" dataset check "$WORK/m"

# Resampling the primary stream: labels follow by time.
expect_exit 0 "fit resample" -- "$A" features fit "$D" --pipeline "$F/resample.json" -o "$WORK/r.json"
expect_exit 0 "apply resample" -- "$A" features apply "$D" --pipeline "$WORK/r.json" --out "$WORK/r"
expect_exit 0 "resampled dataset loads" -- "$A" dataset check "$WORK/r"
# d1: 36 frames at 30 Hz over 35/30 s give 24 frames at 20 Hz (t = 0 … 1.15 s).
frames=$(($(wc -l <"$WORK/r/d1.glove.csv") - 1))
[[ $frames -eq 24 ]] && ok || fail "resampled d1 has $frames frames, expected 24"

# A batch-only step fits and applies (apply is batch).
expect_exit 0 "fit normalize_length" -- "$A" features fit "$D" --pipeline "$F/batch_only.json" -o "$WORK/n.json"
expect_exit 0 "apply normalize_length" -- "$A" features apply "$D" --pipeline "$WORK/n.json" --out "$WORK/n"
frames=$(($(wc -l <"$WORK/n/d3.glove.csv") - 1))
[[ $frames -eq 25 ]] && ok || fail "normalized d3 has $frames frames, expected 25"

# --- errors ------------------------------------------------------------------
expect_exit 3 "unknown parameter" -- "$A" features fit "$D" --pipeline "$F/bad_unknown_key.json" -o "$WORK/x.json"
contains "$WORK/err" "bad_unknown_key.json:/1/gaussian/size: unknown member \"size\"" "unknown parameter"
expect_exit 3 "JSON syntax error" -- "$A" features fit "$D" --pipeline "$F/bad_syntax.json" -o "$WORK/x.json"
contains "$WORK/err" "bad_syntax.json:3:" "JSON syntax error"
expect_exit 3 "pattern matching no channel" -- "$A" features fit "$D" --pipeline "$F/bad_channels.json" -o "$WORK/x.json"
contains "$WORK/err" "bad_channels.json:/0: step median on channels [bend_index" "pattern matching no channel"
contains "$WORK/err" "found \"glove_*\"" "pattern matching no channel"
[[ -e "$WORK/x.json" ]] && fail "a failed fit wrote a file" || ok
expect_exit 3 "unfitted pipeline to apply" -- "$A" features apply "$D" --pipeline "$F/seed001.json" --out "$WORK/x"
contains "$WORK/err" "seed001.json:/: expected a fitted pipeline" "unfitted pipeline to apply"
contains "$WORK/err" "fit it first" "unfitted pipeline to apply"
expect_exit 3 "missing pipeline file" -- "$A" features fit "$D" --pipeline "$WORK/none.json" -o "$WORK/x.json"
expect_exit 2 "apply into the input" -- "$A" features apply "$D" --pipeline "$P" --out "$D"
contains "$WORK/err" "apply never writes into its input" "apply into the input"
expect_exit 2 "apply inside the input" -- "$A" features apply "$D" --pipeline "$P" --out "$D/sub"
expect_exit 2 "apply into a non-empty folder" -- "$A" features apply "$D" --pipeline "$P" --out "$O"
contains "$WORK/err" "exists and is not an empty folder" "apply into a non-empty folder"
mkdir -p "$WORK/empty"
expect_exit 0 "apply into an empty folder" -- "$A" features apply "$D" --pipeline "$P" --out "$WORK/empty"
expect_exit 2 "unknown stream" -- "$A" features fit "$D" --pipeline "$F/seed001.json" --stream video -o "$WORK/x.json"
contains "$WORK/err" "expected one of: glove" "unknown stream"
expect_exit 2 "unknown subject" -- "$A" features fit "$D" --pipeline "$F/seed001.json" --subjects zz -o "$WORK/x.json"
contains "$WORK/err" "--subjects: expected subjects of the dataset (a, b), found \"zz\"" "unknown subject"
expect_exit 2 "unknown demo" -- "$A" features fit "$D" --pipeline "$F/seed001.json" --demos d9 -o "$WORK/x.json"
expect_exit 3 "bad dataset folder" -- "$A" features fit "$BAD/datasets/json_syntax" --pipeline "$F/seed001.json" -o "$WORK/x.json"
# --- unit conversions (issue 21): negate, affine and curve through fit and apply
U="$WORK/units.json"
cat >"$U" <<'JSON'
[{"negate": {"channels": "press_index"}},
 {"affine": {"channels": "press_*", "scale": 2, "offset": 1, "unit": "N"}},
 {"curve": {"channels": "bend_thumb", "table": [[0, 0], [20, 10], [40, 15]]}}]
JSON
expect_exit 0 "fit unit conversions" -- "$A" features fit "$D" --pipeline "$U" -o "$WORK/units_fitted.json"
contains "$WORK/units_fitted.json" '"curve"' "fitted file keeps the curve"
expect_exit 0 "apply unit conversions" -- "$A" features apply "$D" --pipeline "$WORK/units_fitted.json" --out "$WORK/units_out"
contains "$WORK/units_out/dataset.json" '"unit": "N"' "affine sets the unit"
# d1's first frame: press_index 0.00669469 -> 1 - 2 * 0.00669469; bend_thumb 19.4259 -> 19.4259 / 2.
out_csv=$(find "$WORK/units_out" -name 'd1*.csv' ! -name '*labels*' | head -1)
if awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i }
    NR == 2 { p = $col["press_index"] - 0.98661062; b = $col["bend_thumb"] - 9.71295;
              exit !(p * p < 1e-18 && b * b < 1e-18) }' "$out_csv"; then ok; else
  fail "unit conversions: unexpected first frame in $out_csv"; head -2 "$out_csv"
fi
printf '[{"negate": null}, {"curve": {"table": [[0, 1], [0, 2]]}}]\n' >"$WORK/units_bad.json"
expect_exit 3 "bad curve table" -- "$A" features fit "$D" --pipeline "$WORK/units_bad.json" -o "$WORK/x.json"
contains "$WORK/err" "units_bad.json:/1/curve/table/1/0: expected an x above the previous point's 0 (x strictly increasing), found 0" "bad curve table"
printf '[{"affine": {"scale": 0, "offset": 3}}]\n' >"$WORK/units_bad.json"
expect_exit 3 "affine scale 0" -- "$A" features fit "$D" --pipeline "$WORK/units_bad.json" -o "$WORK/x.json"
contains "$WORK/err" "units_bad.json:/0/affine/scale: expected a non-zero number" "affine scale 0"

after=$(cd "$D" && find . -type f -exec sha256sum {} + | sort)
[[ "$before" == "$after" ]] && ok || fail "the input dataset changed during the tests"

finish
