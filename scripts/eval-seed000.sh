#!/usr/bin/env bash
# The experiments of seed 000 (Patel et al. 2014, sections 7-9) as commands, on
# the built-in demonstrator's seed-000 scenario (the paper's recordings are not
# public) and, when present, on JIGSAWS as a two-level problem (task above
# gesture). `make eval` runs it after scripts/eval.sh; docs/results.md holds
# the tables it prints, beside the paper's figures.
#   section 7    HHMM, half/half split (repetitions 1-2 train, 3-4 test): --protocol split
#   section 8    the HHMM/SVM hybrid on the same split
#   section 9.1  training downsampled to 0.5, 1, 3, 5 and 7 Hz, 10 random sets each
#                (--seed 0..9), tested at 7 Hz: mean and spread (results spread)
#   section 9.2  train on 3 repetitions, test the 4th (--protocol loso: each
#                repetition held out once), at 7 Hz
# each for the HHMM, the hybrid and a flat baseline (per-primitive HMMs in a
# grammar network, hmm-network, which decodes the primitives only).
#   APPRENTICE_SEED000_SETS  random training sets per rate (default 10)
#   APPRENTICE_SEED000_RATES training rates in Hz (default "0.5 1 3 5 7")
set -euo pipefail
cli="${1:-build/release/apps/cli/apprentice}"
cd "$(dirname "$0")/.."
data="${APPRENTICE_DATA:-../shared/data}"
out=build/eval/seed000
threads="${APPRENTICE_THREADS:-$(nproc)}"
sets="${APPRENTICE_SEED000_SETS:-10}"
rates="${APPRENTICE_SEED000_RATES:-0.5 1 3 5 7}"
mkdir -p "$out/data" "$out/results" "$out/spread" "$out/reports" "$out/cache"
start=$(date +%s)

# A run that fails is reported and the others go on.
run() {
  echo "\$ apprentice ${*}"
  "$cli" "$@" || echo "(failed with exit $?)"
  echo
}

quiet() {  # the same, for the repeated runs whose spread is printed instead
  "$cli" --quiet "$@"
}

# One user x 4 repetitions, as section 7; and four users for LOUO.
run dataset generate seed000 --out "$out/data/seed000" --force
run dataset generate seed000 --out "$out/data/seed000-4u" --subjects 4 --force

features=(--features all)
# The HHMM with full covariances and a 5-state left-to-right chain per primitive
# (docs/results.md compares it with the seed's one-state form); the hybrid as
# eval's hhmm-svm has it: the SVM's class posteriors as scaled likelihoods, fitted
# chains, the decoder chosen per fold on the training trials.
two=(--level primitive --top-level activity "${features[@]}" --threads "$threads")
hhmm_form=(--hhmm-emission gaussian-full --primitive-states 5)
evaluate() {  # evaluate DATASET NAME METHOD PROTOCOL [ARGS…]
  local dataset=$1 name=$2 method=$3 protocol=$4
  shift 4
  local level_args=("${two[@]}")
  [[ $method == hhmm ]] && level_args+=("${hhmm_form[@]}")
  [[ $method == hmm-network ]] && level_args=(--level primitive "${features[@]}" --threads "$threads")
  run eval "$out/data/$dataset" --method "$method" --protocol "$protocol" "${level_args[@]}" \
    --json "$out/results/$name.json" --report "$out/reports/$name.html" "$@"
}

echo "## seed 000 section 7 and 8: half/half split"
for method in hhmm hhmm-svm hmm-network; do
  evaluate seed000 "seed000-$method-split" "$method" split --cache "$out/cache"
done
# The seed's own form: one production state per primitive (eq. 5).
run eval "$out/data/seed000" --method hhmm --protocol split "${two[@]}" \
  --hhmm-emission gaussian-full --json "$out/results/seed000-hhmm-1state-split.json"
# The flat baseline at the activity level: one HMM per activity in a network.
run eval "$out/data/seed000" --method hmm-network --protocol split --level activity \
  "${features[@]}" --threads "$threads" --json "$out/results/seed000-hmm-network-activity-split.json"

echo "## seed 000 section 9.1: missing data (training downsampled, tested at 7 Hz)"
for rate in $rates; do
  for method in hhmm hhmm-svm hmm-network; do
    files=()
    for ((seed = 0; seed < sets; ++seed)); do
      f="$out/spread/seed000-$method-train${rate}hz-seed$seed.json"
      # One production state per primitive here (the seed's form): at 0.5 Hz a
      # primitive's run keeps about one frame, too few for a chain's states.
      level_args=("${two[@]}")
      [[ $method == hhmm ]] && level_args+=(--hhmm-emission gaussian-full)
      [[ $method == hmm-network ]] && level_args=(--level primitive "${features[@]}" --threads "$threads")
      if quiet eval "$out/data/seed000" --method "$method" --protocol split "${level_args[@]}" \
        --train-rate "$rate" --test-rate 7 --seed "$seed" --cache "$out/cache" --json "$f"; then
        files+=("$f")
      else
        echo "$method at $rate Hz, training set $seed: failed with exit $?"
      fi
    done
    if ((${#files[@]})); then
      echo "\$ apprentice results spread $out/spread/seed000-$method-train${rate}hz-seed*.json"
      "$cli" results spread "${files[@]}" | tee "$out/spread-$method-train${rate}hz.md"
      echo
    fi
  done
done

echo "## seed 000 section 9.2: an unseen repetition (train on 3, test the 4th), 7 Hz"
for method in hhmm hhmm-svm hmm-network; do
  evaluate seed000 "seed000-$method-loso-7hz" "$method" loso --train-rate 7 --test-rate 7 \
    --cache "$out/cache"
done

echo "## the multi-user variant: leave one user out"
for method in hhmm hhmm-svm hmm-network; do
  evaluate seed000-4u "seed000-4u-$method-louo" "$method" louo --cache "$out/cache"
done

# JIGSAWS as a two-level problem: every task present in one dataset, the task
# recognised above the gestures it shares with the other tasks.
if [[ -d "$data/jigsaws/kinematics" ]]; then
  rm -rf "$out/data/jigsaws-all"
  run dataset import jigsaws "$data/jigsaws" --task all --out "$out/data/jigsaws-all"
  run eval "$out/data/jigsaws-all" --method hhmm --protocol louo --level gesture \
    --top-level task "${hhmm_form[@]}" --threads "$threads" \
    --json "$out/results/jigsaws-all-hhmm-louo.json" \
    --report "$out/reports/jigsaws-all-hhmm-louo.html"
  run eval "$out/data/jigsaws-all" --method hhmm-svm --protocol louo --level gesture \
    --top-level task --threads "$threads" --cache "$out/cache" \
    --json "$out/results/jigsaws-all-hhmm-svm-louo.json" \
    --report "$out/reports/jigsaws-all-hhmm-svm-louo.html"
  run eval "$out/data/jigsaws-all" --method hmm-network --protocol louo --level gesture \
    --threads "$threads" --json "$out/results/jigsaws-all-hmm-network-louo.json"
else
  echo "skip: JIGSAWS not found at $data/jigsaws (the recordings are not shipped with apprentice)"
fi

shopt -s nullglob
tables=("$out"/results/*-split.json "$out"/results/*-loso-7hz.json "$out"/results/*-louo.json)
if ((${#tables[@]})); then
  "$cli" results table "${tables[@]}" | tee "$out/results.md"
fi
echo "seed 000 results: $out/results.md, $out/spread-*.md, reports under $out/reports/"
echo "seed 000 eval time: $(( $(date +%s) - start )) s"
