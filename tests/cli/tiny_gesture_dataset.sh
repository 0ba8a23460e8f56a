#!/usr/bin/env bash
# The tiny gesture dataset of the CLI tests (eval_cli_test.sh,
# recognize_cli_test.sh): 3 subjects x 2 trials, 3 gestures cycling, 2 channels
# whose means separate the gestures under deterministic pseudo-noise.
#   make_tiny_gesture_dataset DIR
make_tiny_gesture_dataset() {
  local D="$1" s t sep
  mkdir -p "$D"
  # The generator: a linear congruential sequence (no awk rand(), whose
  # generator differs between awk implementations), so the data are the same
  # everywhere. Trial k of subject s starts with gesture (s mod 3), 6 runs of
  # 24–38 frames, 4 unlabelled frames first.
  {
    printf '{\n  "format": "apprentice-dataset",\n  "version": 1,\n  "name": "tiny",\n'
    printf '  "streams": [{"name": "kinematics", "channels": ["slave_left_pos_x", "slave_left_pos_y"], "rate_hz": 30}],\n'
    printf '  "levels": {"gesture": ["G1", "G2", "G3"]},\n  "demonstrations": [\n'
    sep=""
    for s in 1 2 3; do
      for t in 1 2; do
        printf '%s    {"id": "S%s_%s", "subject": "S%s", "trial": %s, "streams": {"kinematics": "S%s_%s.csv"},\n' "$sep" "$s" "$t" "$s" "$t" "$s" "$t"
        printf '     "labels": {"gesture": {"file": "S%s_%s.labels.csv", "units": "frames"}}}' "$s" "$t"
        sep=$',\n'
      done
    done
    printf '\n  ]\n}\n'
  } >"$D/dataset.json"
  for s in 1 2 3; do
    for t in 1 2; do
      awk -v s="$s" -v t="$t" -v csv="$D/S${s}_${t}.csv" -v lab="$D/S${s}_${t}.labels.csv" '
        function rnd() { state = (state * 1103515245 + 12345) % 2147483648; return state / 2147483648 }
        function noise(  i, x) { x = 0; for (i = 0; i < 6; i++) x += rnd(); return (x - 3) * 1.4 }
        BEGIN {
          state = 1000 * s + t
          mx[0] = 0; my[0] = 0; mx[1] = 3; my[1] = 0; mx[2] = 0; my[2] = 3
          print "slave_left_pos_x,slave_left_pos_y" > csv
          print "start,end,label" > lab
          f = 0
          for (i = 0; i < 4; i++) { printf "%.6f,%.6f\n", noise(), noise() > csv; f++ }
          for (r = 0; r < 6; r++) {
            g = (r + s) % 3
            n = 24 + int(rnd() * 15)
            printf "%d,%d,G%d\n", f, f + n, g + 1 > lab
            for (i = 0; i < n; i++) { printf "%.6f,%.6f\n", mx[g] + noise(), my[g] + noise() > csv; f++ }
          }
        }'
    done
  done
}
