#!/usr/bin/env bash
# `make eval`: the evaluation tables of docs/results.md on the real recordings in
# ../shared/data (or $APPRENTICE_DATA). A dataset that is absent is skipped with a
# message (as on a user's machine, where the data are not shipped).
#   1. import   JIGSAWS Knot_Tying and Needle_Passing, BasicMotions, GunPoint, Libras
#               into dataset folders under build/eval/data/;
#   2. evaluate every method under each protocol (JIGSAWS: LOUO and LOSO; the
#               archives: their train/test split; Libras: stratified 5-fold, seed 0),
#               writing a JSON result and an HTML report per run under build/eval/;
#   3. tabulate the results (apprentice results table) into build/eval/results.md.
# Every run is deterministic: the same build on the same CPU gives the same bytes.
set -euo pipefail
cli="${1:-build/release/apps/cli/apprentice}"
cd "$(dirname "$0")/.."
data="${APPRENTICE_DATA:-../shared/data}"
out=build/eval
threads="${APPRENTICE_THREADS:-$(nproc)}"
mkdir -p "$out/data" "$out/results" "$out/reports" "$out/cache"
start=$(date +%s)

run() {
  echo "\$ apprentice ${*}"
  "$cli" "$@"
  echo
}

import() {  # import NAME ARGS…: (re)import into build/eval/data/NAME
  local name=$1
  shift
  rm -rf "$out/data/$name"
  run dataset import "$@" --out "$out/data/$name"
}

evaluate() {  # evaluate DATASET TAG METHOD PROTOCOL [ARGS…]
  local dataset=$1 tag=$2 method=$3 protocol=$4
  shift 4
  local name="$dataset-$tag-${protocol//:/}"
  run eval "$out/data/$dataset" --method "$method" --protocol "$protocol" --threads "$threads" \
    --json "$out/results/$name.json" --report "$out/reports/$name.html" "$@"
}

ran=0
if [[ -d "$data/jigsaws/kinematics" ]]; then
  for task in knot_tying needle_passing; do
    import "jigsaws-$task" jigsaws "$data/jigsaws" --task "$task"
    for protocol in louo loso; do
      # The SVM fits of one feature configuration are cached: every svm-hmm
      # variant after the first reuses them (recognition/evaluation.h).
      common=(--cache "$out/cache" --level gesture)
      evaluate "jigsaws-$task" svm svm "$protocol" "${common[@]}"
      evaluate "jigsaws-$task" svm-hmm-seed001 svm-hmm "$protocol" "${common[@]}" \
        --emission confusion --duration geometric --emission-weight 1
      evaluate "jigsaws-$task" svm-hmm-scaled-geometric svm-hmm "$protocol" "${common[@]}" \
        --emission scaled --duration geometric --emission-weight 1
      evaluate "jigsaws-$task" svm-hmm-scaled-fitted svm-hmm "$protocol" "${common[@]}" \
        --emission scaled --duration fitted --emission-weight 1
      evaluate "jigsaws-$task" svm-hmm svm-hmm "$protocol" "${common[@]}"
      evaluate "jigsaws-$task" svm-hmm-fixed-w0.3 svm-hmm "$protocol" "${common[@]}" \
        --emission-weight 0.3
      # The best configuration (docs/results.md §1): each trial z-scored with its own mean
      # and std instead of the training folds' min-max, frames t ± 10, 20 appended, and the
      # bare decoder. Not the default feature set: the context triples the SVM time.
      best=(--scaling none --trial-normalization z-score --context 10,20)
      evaluate "jigsaws-$task" svm-zscore-trial-context svm "$protocol" "${common[@]}" "${best[@]}"
      evaluate "jigsaws-$task" svm-hmm-zscore-trial-context svm-hmm "$protocol" "${common[@]}" \
        "${best[@]}"
      if [[ $protocol == louo ]]; then
        # The same, the SVM trained on every 12th frame: the same scores in under 5 minutes.
        evaluate "jigsaws-$task" svm-zscore-trial-context-sub12 svm "$protocol" "${common[@]}" \
          "${best[@]}" --subsample 12
        evaluate "jigsaws-$task" svm-hmm-zscore-trial-context-sub12 svm-hmm "$protocol" \
          "${common[@]}" "${best[@]}" --subsample 12
      fi
      evaluate "jigsaws-$task" hmm-network hmm-network "$protocol" --level gesture
      evaluate "jigsaws-$task" gmm-hmm-network gmm-hmm-network "$protocol" --level gesture
    done
  done
  ran=1
else
  echo "skip: JIGSAWS not found at $data/jigsaws (the recordings are not shipped with apprentice)"
fi

classification_methods=${APPRENTICE_EVAL_CLASSIFICATION_METHODS:-svm-summary hmm-class}
if [[ -f "$data/uea_basicmotions/BasicMotions_TRAIN.ts" ]]; then
  import basicmotions ts "$data/uea_basicmotions/BasicMotions_TRAIN.ts" \
    "$data/uea_basicmotions/BasicMotions_TEST.ts" --rate 10
  for method in $classification_methods; do evaluate basicmotions "$method" "$method" split; done
  if [[ " $classification_methods " == *" hmm-class "* ]]; then  # recognition with rejection
    evaluate basicmotions hmm-class-open1 hmm-class split --open-set 1 --seed 0
    evaluate basicmotions hmm-class-open1 hmm-class kfold:4 --open-set 1 --seed 0
  fi
  # Seed 002's method (docs/results.md §4c): all six channels as one modality, then the
  # accelerometer and the gyroscope as two, recognised from each alone and from both.
  evaluate basicmotions imitation imitation split
  evaluate basicmotions imitation-open1 imitation split --open-set 1 --seed 0
  evaluate basicmotions imitation-open1 imitation kfold:4 --open-set 1 --seed 0
  for from in acc+gyro acc gyro; do
    evaluate basicmotions "imitation-from-$from" imitation split \
      --modalities 'acc=dim_0|dim_1|dim_2,gyro=dim_3|dim_4|dim_5' --from "${from/+/,}"
  done
  ran=1
else
  echo "skip: BasicMotions not found at $data/uea_basicmotions"
fi
if [[ -f "$data/ucr_gunpoint/GunPoint_TRAIN.ts" ]]; then
  import gunpoint ts "$data/ucr_gunpoint/GunPoint_TRAIN.ts" "$data/ucr_gunpoint/GunPoint_TEST.ts"
  for method in $classification_methods; do evaluate gunpoint "$method" "$method" split; done
  evaluate gunpoint imitation imitation split
  # Two classes: --open-set 1 leaves one known class (novelty detection, results.md 4b).
  for method in hmm-class imitation; do
    for protocol in split kfold:2; do evaluate gunpoint "$method-open1" "$method" "$protocol" --open-set 1 --seed 0; done
  done
  ran=1
else
  echo "skip: GunPoint not found at $data/ucr_gunpoint"
fi
if [[ -f "$data/uci_libras/movement_libras_clean.data" ]]; then
  import libras libras "$data/uci_libras/movement_libras_clean.data"
  for method in $classification_methods; do evaluate libras "$method" "$method" kfold:5 --seed 0; done
  if [[ " $classification_methods " == *" hmm-class "* ]]; then  # recognition with rejection
    for k in 1 3; do evaluate libras "hmm-class-open$k" hmm-class kfold:5 --seed 0 --open-set "$k"; done
  fi
  ran=1
else
  echo "skip: Libras not found at $data/uci_libras"
fi

# Seed 004 on the ICSC-HMM recordings (docs/results.md §6b), all at the learner's
# defaults: learn over the first demonstrations at 20 Hz, replay the next one
# against its phase labels. icsc_assist NAME MAT-FILE REPLAYED LEARNED... [-- IMPORT-ARGS]
icsc_assist() {
  local name=$1 file=$2 replayed=$3
  shift 3
  local learned=() import_args=()
  while (($#)) && [[ $1 != -- ]]; do learned+=("$1"); shift; done
  (($#)) && shift && import_args=("$@")
  if [[ ! -f "$data/icsc_hmm/$file" ]]; then
    echo "skip: $file of the ICSC-HMM recordings not found at $data/icsc_hmm"
    return
  fi
  import "$name" icsc "$data/icsc_hmm/$file" "${import_args[@]}"
  run assist learn "$out/data/$name" -o "$out/$name-tree.json" --rate 20 --recordings "${learned[@]}"
  rm -rf "$out/$name-predict"
  run assist predict "$out/data/$name" --model "$out/$name-tree.json" --out "$out/$name-predict" \
    --recordings "$replayed" --level phase --json "$out/$name-predict.json"
  ran=1
}
icsc_assist icsc-wiping circular_wiping_dataset.mat wiping_04 wiping_01 wiping_02 wiping_03 \
  -- --channels seed004
icsc_assist icsc-peeling proc-data-noObj.mat peeling_02 peeling_01
# Grating: pose only, the robot arm; 11 demonstrations learned, the 12th replayed.
icsc_assist icsc-grating CarrotGrating_robot.mat grating_12 \
  grating_01 grating_02 grating_03 grating_04 grating_05 grating_06 grating_07 grating_08 \
  grating_09 grating_10 grating_11

# Seed 002 §4 on the built-in demonstrator (docs/results.md §4c): trained on subjects
# 1-4 with both modalities, tested on 5-8 from the hand path; the open set holds one
# gesture out. Libras' imitation runs (5 minutes each) are in the doc, not here.
rm -rf "$out/data/seed002"
run dataset generate seed002 --out "$out/data/seed002"
for args in "" "--open-set 1 --seed 0"; do
  # shellcheck disable=SC2086  # $args is two words or none
  evaluate seed002 "imitation-from-hand${args:+-open1}" imitation split \
    --modalities 'hand=hand_*,joints=joint_*' --from hand $args
done
ran=1

# Seed 001 §5.3 (a new action from known primitives) on the built-in
# demonstrator: needs no external data.
demo="$(dirname "$cli")/../../bench/new_action_demo"
if [[ -x "$demo" ]]; then
  echo "\$ new_action_demo fixed 10 0.7 svm"
  "$demo" fixed 10 0.7 svm | tee "$out/new-action.md"
  ran=1
fi

if ((ran)); then
  if compgen -G "$out/results/*.json" >/dev/null; then
    "$cli" results table "$out"/results/*.json | tee "$out/results.md"
  fi
  echo "results: $out/results.md, reports under $out/reports/"
fi
echo "eval time: $(( $(date +%s) - start )) s"
