#!/usr/bin/env bash
# The CLI's contract as docs/cli.md states it (issue 15, "Exit codes and words
# that disagree with the docs"): a protocol the dataset cannot split is exit 3
# naming the protocols that can (never silently another protocol); a bad value
# of an enumerated option, or one naming what the input lacks, is exit 2 and
# lists the choices; every group's --help ends with its own examples; the
# JIGSAWS importer skips a trial missing either file the same way.
#   cli_contract_test.sh APPRENTICE_BINARY SOURCE_DIR
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=hostile_lib.sh
source "$(dirname "$0")/hostile_lib.sh"

# --- eval: protocols the dataset cannot split ---------------------------------
# examples/workbench indexed without --pattern: no subjects, no trial indices.
mkdir "$WORK/nosubjects"
cp "$SRC"/examples/workbench/*.csv "$WORK/nosubjects/"
"$A" -q dataset init "$WORK/nosubjects" --stream glove --level operation || fail "dataset init nosubjects"
E=(eval "$WORK/nosubjects" --method svm --level operation --json "$WORK/r.json" --report "$WORK/r.html")
rejected 3 "louo without subjects" 'protocol louo cannot split this dataset (louo: demonstration "s1_1" has no subject); protocols that can: kfold:K (K <= 6)' \
  --absent "$WORK/r.json" --absent "$WORK/r.html" -- "$A" "${E[@]}" --protocol louo
rejected 3 "louo by default" "protocol louo cannot split this dataset" --absent "$WORK/r.json" -- "$A" "${E[@]}"
rejected 3 "loso without trials" "loso: demonstration \"s1_1\" has no trial index); protocols that can: kfold:K" \
  --absent "$WORK/r.json" -- "$A" "${E[@]}" --protocol loso
rejected 3 "kfold above the demonstrations" "protocol kfold:7 cannot split this dataset" \
  --absent "$WORK/r.json" -- "$A" "${E[@]}" --protocol kfold:7
# One subject: louo needs two; loso works there (trials from the pattern).
mkdir "$WORK/onesubject"
cp "$SRC"/examples/workbench/s1_*.csv "$WORK/onesubject/"
"$A" -q dataset init "$WORK/onesubject" --pattern '{subject}_{trial}.csv' --stream glove --level operation || fail "dataset init onesubject"
rejected 3 "louo with one subject" "protocols that can: loso, kfold:K (K <= 2)" --absent "$WORK/r.json" -- \
  "$A" eval "$WORK/onesubject" --method svm --level operation --json "$WORK/r.json"
# Isolated classification: louo used to become split silently.
"$A" -q dataset import ts "$SRC/tests/data/import/ts/Tiny_TRAIN.ts" "$SRC/tests/data/import/ts/Tiny_TEST.ts" --out "$WORK/tiny" || fail "import tiny"
rejected 3 "isolated louo without subjects" "protocol louo cannot split this dataset (louo: demonstration" \
  --absent "$WORK/r.json" -- "$A" eval "$WORK/tiny" --method svm-summary --protocol louo --json "$WORK/r.json"
contains "$WORK/err" "protocols that can: split, kfold:K" "isolated louo names split and kfold"
# A class per series (from the file name) but no archive split.
mkdir "$WORK/classes"
cp "$SRC"/examples/workbench/*.csv "$WORK/classes/"
"$A" -q dataset init "$WORK/classes" --pattern '{class}_{trial}.csv' --stream glove --level operation || fail "dataset init classes"
rejected 3 "split without a split" "protocol split cannot split this dataset (protocol split: demonstration \"s1_1\": expected metadata \"split\"" \
  --absent "$WORK/r.json" -- "$A" eval "$WORK/classes" --method hmm-class --json "$WORK/r.json"
contains "$WORK/err" "protocols that can: kfold:K (K <= 6), loso" "split refused, kfold and loso named"

# --- eval: option values (usage errors, exit 2, listing the choices) ------------
rejected 2 "unknown method" "--method \"bogus\": expected one of svm, svm-hmm, hmm-network, gmm-hmm-network, hhmm, hhmm-svm, svm-summary, hmm-class" \
  --absent "$WORK/r.json" -- "$A" eval "$WORK/nosubjects" --method bogus --json "$WORK/r.json"
rejected 2 "unknown protocol" 'protocol "halves": expected one of louo, loso, kfold:K' \
  --absent "$WORK/r.json" -- "$A" "${E[@]}" --protocol halves
rejected 3 "split for a per-frame method without a split" 'protocol split cannot split this dataset (protocol split: demonstration "s1_1": expected metadata "split"' -- "$A" "${E[@]}" --protocol split
rejected 2 "malformed kfold" 'protocol "kfold:x": expected kfold:K with an integer K >= 2' -- "$A" "${E[@]}" --protocol kfold:x
rejected 2 "a level the dataset lacks" 'no label level "nope", expected one of: operation' \
  --absent "$WORK/r.json" -- "$A" eval "$WORK/nosubjects" --method svm --level nope --json "$WORK/r.json"
rejected 2 "a label key the dataset lacks" 'expected a class in metadata "nope"' \
  -- "$A" eval "$WORK/tiny" --method svm-summary --label-key nope
rejected 2 "unknown scaling" "--scaling: bogus not in {min-max,z-score,none}" -- "$A" "${E[@]}" --scaling bogus
rejected 2 "unknown trial normalisation" "--trial-normalization: bogus not in {none,center,z-score}" -- "$A" "${E[@]}" --trial-normalization bogus
rejected 2 "an emission weight of 0" "--emission-weight: Value 0 not in range" -- "$A" "${E[@]}" --emission-weight 0
rejected 2 "a negative pseudo-count" "--transition-pseudo-count: Value -1 not in range" -- "$A" "${E[@]}" --transition-pseudo-count -1
rejected 2 "a context offset too far" "expected at most 64 comma-separated frame offsets in [1, 100000]" -- "$A" "${E[@]}" --context 5,100001
rejected 2 "unknown decode rule" 'decode: expected viterbi or posterior, found "bogus"' -- "$A" eval "$WORK/nosubjects" --level operation --decode bogus
rejected 2 "unknown feature set" "feature set: expected seed001, slave, slave+master or all" -- "$A" "${E[@]}" --features bogus --protocol kfold:2
# The same contract in the other commands' enumerated options.
rejected 2 "dataset init --label-units" "--label-units: hours not in {s,frames}" -- "$A" dataset init "$WORK/nosubjects" --label-units hours --force
rejected 2 "hmm fit --emission" "--emission poisson: unknown emission, expected one of: gaussian-diag, gmm-diag:K, categorical, gaussian-full, gmm-full:K, product-categorical, classifier-posterior" \
  --absent "$WORK/m.json" -- "$A" hmm fit "$WORK/nosubjects" --states 2 --emission poisson -o "$WORK/m.json"
rejected 2 "hmm select --criterion" "--criterion mdl: expected bic or aic" --absent "$WORK/m.json" -- "$A" hmm select "$WORK/nosubjects" --states 1..2 --criterion mdl -o "$WORK/m.json"
rejected 2 "pbd evaluate --protocol" "--protocol: bogus not in {seed,subjects,both}" -- "$A" pbd evaluate "$WORK" --protocol bogus

# --- help pages ----------------------------------------------------------------
# Every group's --help ends with its own examples, not the top-level ones.
for group in dataset model hmm features primitives pbd results; do
  "$A" "$group" --help >"$WORK/out" || fail "$group --help exits non-zero"
  contains "$WORK/out" "Run 'apprentice $group COMMAND --help'" "$group --help footer"
  strays=$(awk '/^Examples?:/ { on = 1; next } on && /^  apprentice / && $2 != g { print }' g="$group" "$WORK/out")
  if [[ -z "$strays" ]]; then ok; else fail "$group --help shows examples of other commands: $strays"; fi
done
"$A" --help >"$WORK/out"
for command in eval results; do contains "$WORK/out" "  $command " "top-level --help lists $command"; done
# A repository path a help page names exists (examples/kitchen did not).
while read -r path; do
  if [[ -e "$SRC/$path" ]]; then ok; else fail "a help page names $path, which does not exist"; fi
done < <(grep -o 'examples/[A-Za-z0-9_./-]*' "$SRC/docs/cli-reference.md" | sed 's/[.]$//' | sort -u)

# --- dataset import jigsaws: a trial missing either file is skipped alike -------
J="$WORK/jigsaws"
cp -r "$SRC/tests/data/import/jigsaws_a" "$J"
printf '1 3 G1\n' > "$J/transcriptions/knot_tying/Knot_Tying_D001.txt"
expect_exit 0 "jigsaws with a transcription without kinematics" -- "$A" dataset import jigsaws "$J" --task knot_tying --out "$WORK/j"
contains "$WORK/out" "2 demonstrations (1 trials without a transcription skipped, 1 transcriptions without kinematics skipped)" "jigsaws summary counts both skips"
contains "$WORK/err" "warning: skipped 1 trials without a transcription: Knot_Tying_B002" "jigsaws warns of the kinematics without a transcription"
contains "$WORK/err" "warning: skipped 1 transcriptions without kinematics (in $J/kinematics/knot_tying): Knot_Tying_D001" "jigsaws warns of the transcription without kinematics"
expect_exit 0 "check the partial jigsaws import" -- "$A" dataset check "$WORK/j"
expect_exit 0 "jigsaws import, quiet" -- "$A" -q dataset import jigsaws "$J" --task knot_tying --out "$WORK/jq"
[[ -s "$WORK/err" ]] && fail "jigsaws -q printed warnings: $(head -2 "$WORK/err")" || ok

finish
