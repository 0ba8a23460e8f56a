#!/usr/bin/env bash
# Parameters checked against the data (issue 15, "Memory and time"): a filter
# window or kernel extent longer than the longest demonstration, a median
# repeat above 100, a count above 2^31 - 1, a primitive step shorter than the
# sample period, values whose squares overflow, a time column whose span
# overflows. Each is refused with exit 3 at its JSON pointer (or file:line)
# before anything large is allocated; an allocation that still fails is exit 1
# naming the stage.
set -uo pipefail
A="$1"
SRC="$2"
# shellcheck source=hostile_lib.sh
source "$(dirname "$0")/hostile_lib.sh"

DATA="$SRC/examples/workbench"  # 6 demonstrations of 200-247 frames at 30 Hz
spec() { printf '%s\n' "$2" >"$WORK/$1.json"; }

# --- features fit: windows, repeats and counts against the longest demonstration (247 frames).
spec median '[{"median": {"window": 1000000001}}]'
rejected 3 "median window 1e9 + 1" "median.json:/0/median/window: step median: expected a window of at most 247 frames (the longest demonstration it is fitted on), found one of 1000000001" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/median.json" -o "$WORK/f.json"
spec repeat '[{"median": {"window": 7, "repeat": 2000000000}}]'
rejected 3 "median repeat 2e9" "repeat.json:/0/median/repeat: expected an integer in [1, 100], found 2000000000" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/repeat.json" -o "$WORK/f.json"
spec sigma '[{"gaussian": {"sigma": 1e8}}]'
rejected 3 "gaussian truncation radius 4e8" "sigma.json:/0/gaussian/sigma: step gaussian: expected a window of at most 247 frames" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/sigma.json" -o "$WORK/f.json"
spec radius '[{"gaussian": {"sigma": 2, "radius": 124}}]'
rejected 3 "gaussian radius 124 (249 frames)" "radius.json:/0/gaussian/radius: step gaussian: expected a window of at most 247 frames (the longest demonstration it is fitted on), found one of 249 frames (2 * radius + 1)" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/radius.json" -o "$WORK/f.json"
spec average '[{"median": {"window": 3}}, {"moving_average": {"window": 2147483647}}]'
rejected 3 "moving average window 2^31 - 1" "average.json:/1/moving_average/window: step moving_average: expected a window of at most 247 frames" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/average.json" -o "$WORK/f.json"
spec savgol '[{"savgol": {"window": 249, "polyorder": 2}}]'
rejected 3 "savgol window 249" "savgol.json:/0/savgol/window: step savgol: expected a window of at most 247 frames" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/savgol.json" -o "$WORK/f.json"
# After a step that changes the time axis, the window is checked against its output (5 frames).
spec downsampled '[{"normalize_length": {"frames": 5}}, {"median": {"window": 7}}]'
rejected 3 "median window 7 after normalize_length 5" "downsampled.json:/1/median/window: step median: expected a window of at most 5 frames" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/downsampled.json" -o "$WORK/f.json"
spec rate '[{"resample": {"rate_hz": 1e12}}]'
rejected 3 "resample to 1e12 Hz" "rate.json:/0/resample/rate_hz: step resample: expected at most 2147483647 output frames" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/rate.json" -o "$WORK/f.json"
spec frames '[{"normalize_length": {"frames": 3000000000}}]'
rejected 3 "normalize_length to 3e9 frames" "frames.json:/0/normalize_length/frames: expected an integer in [2, 2147483647], found 3000000000" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/frames.json" -o "$WORK/f.json"
spec components '[{"pca": {"components": 3000000000}}]'
rejected 3 "pca components 3e9" "components.json:/0/pca/components: expected an integer in [1, 2147483647], found 3000000000" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/components.json" -o "$WORK/f.json"
spec factor '[{"downsample": {"factor": 3000000000}}]'
rejected 3 "downsample factor 3e9" "factor.json:/0/downsample/factor: expected an integer in [1, 2147483647], found 3000000000" \
  --absent "$WORK/f.json" -- "$A" features fit "$DATA" --pipeline "$WORK/factor.json" -o "$WORK/f.json"

# --- features apply: the same check against the data it is applied to.
spec fine '[{"median": {"window": 201}}]'
expect_exit 0 "features fit: window 201 of 247 frames" -- "$A" -q features fit "$DATA" --pipeline "$WORK/fine.json" -o "$WORK/fitted.json"
# Demonstrations shorter than the window (200 frames) are extended by the edge mode.
expect_exit 0 "features apply: window 201, shorter demonstrations padded" -- "$A" -q features apply "$DATA" --pipeline "$WORK/fitted.json" --out "$WORK/applied"
sed 's/"window": 201/"window": 100001/' "$WORK/fitted.json" >"$WORK/edited.json"
rejected 3 "features apply: edited window 100001" "edited.json:/steps/0/median/window: step median: expected a window of at most 247 frames (the longest demonstration it is applied to), found one of 100001 frames" \
  --absent "$WORK/dest" -- "$A" features apply "$DATA" --pipeline "$WORK/edited.json" --out "$WORK/dest"

# --- Out of memory: a count within its range that this process cannot hold
# (2^31 - 1 frames of 17 channels, under a 2 GB address-space limit) is exit 1
# naming the stage, not a crash.
spec huge '[{"normalize_length": {"frames": 2147483647}}]'
expect_exit 0 "features fit: normalize_length 2^31 - 1 (nothing learnt)" -- "$A" -q features fit "$DATA" --pipeline "$WORK/huge.json" -o "$WORK/huge-fitted.json"
rejected 1 "features apply: out of memory" "out of memory while applying features to demonstration s1_1" \
  --absent "$WORK/dest" -- bash -c 'ulimit -v 2000000; exec "$@"' bash "$A" features apply "$DATA" --pipeline "$WORK/huge-fitted.json" --out "$WORK/dest"
spec huge-scaled '[{"normalize_length": {"frames": 2147483647}}, {"scale": {}}]'
rejected 1 "features fit: out of memory" "out of memory while fitting the pipeline" \
  --absent "$WORK/f.json" -- bash -c 'ulimit -v 2000000; exec "$@"' bash "$A" features fit "$DATA" --pipeline "$WORK/huge-scaled.json" -o "$WORK/f.json"

# --- primitives: a step shorter than the sample period (1/30 s).
printf '{"format": "apprentice-primitive-config", "version": 1, "streams": {"step_s": 1e-12}}\n' >"$WORK/step.json"
rejected 3 "primitives extract: step_s 1e-12" "step.json:/streams/step_s: step_s: expected a step of at least the sample period of demonstration s1_1 (0.0333333 s), found 1e-12 s" \
  --absent "$WORK/dest" -- "$A" primitives extract "$DATA" --thresholds "$WORK/step.json" --out "$WORK/dest"
rejected 3 "primitives calibrate: step_s 1e-12" "step.json:/streams/step_s: step_s: expected a step of at least the sample period" \
  --absent "$WORK/c.json" -- "$A" primitives calibrate "$DATA" --thresholds "$WORK/step.json" -o "$WORK/c.json"

# --- pbd generate: each duration has its range, their products a bound (3600 s per recording).
printf '{"format": "apprentice-demonstrator", "version": 1, "reach": {"base_s": 1e7}}\n' >"$WORK/demo.json"
rejected 2 "pbd generate: a reach of 1e7 s" "demonstrator: the operation G 0 of object bottle_big would last 9.45819e+06 s, expected at most 3600 s" \
  --absent "$WORK/dest" -- "$A" pbd generate --out "$WORK/dest" --config "$WORK/demo.json" --subjects 1 --demos-per-operation 1 --processes-per-object 0 --objects bottle_big
printf '{"format": "apprentice-demonstrator", "version": 1, "operations": {"hammer": {"strikes": [1, 2000000000]}}}\n' >"$WORK/strikes.json"
rejected 3 "pbd generate: 2e9 hammer strikes" "strikes.json:/operations/hammer/strikes/1: expected an integer in [1, 100], found 2000000000" \
  --absent "$WORK/dest" -- "$A" pbd generate --out "$WORK/dest" --config "$WORK/strikes.json" --subjects 1 --demos-per-operation 1 --processes-per-object 0 --objects bottle_big

# --- hmm fit: values whose squares overflow name the file, frame and channel.
printf 'time,x,y\n0,1,1e308\n1,2,1e308\n2,3,-1e308\n' >"$WORK/huge.csv"
rejected 3 "hmm fit: values of 1e308" "huge.csv:2: sequence huge, frame 0, channel 2 of the columns of" \
  --absent "$WORK/m.json" -- "$A" hmm fit "$WORK/huge.csv" --states 1 -o "$WORK/m.json"
printf 'time,x\n0,1\n1,1e200\n2,3\n' >"$WORK/square.csv"
rejected 3 "hmm select: a value whose square overflows" "square.csv:3: sequence square, frame 1, channel 1" \
  --absent "$WORK/m.json" -- "$A" hmm select "$WORK/square.csv" --states 1..2 -o "$WORK/m.json"

# --- dataset check: a time column whose span overflows, the same verdict with and without --json.
mkdir -p "$WORK/times"
printf 'time,x\n0,1\n1,2\n2,3\n' >"$WORK/times/a.csv"
"$A" -q dataset init "$WORK/times" >/dev/null
printf 'time,x\n-1e308,1\n0,2\n1e308,3\n' >"$WORK/times/a.csv"
message='a.csv:4:1: column "time": expected times spanning a finite number of seconds, found 1e+308 after a first time of -1e+308'
rejected 3 "dataset check: time span overflows" "$message" -- "$A" dataset check "$WORK/times"
rejected 3 "dataset check --json: time span overflows" "$message" \
  --absent "$WORK/summary.json" -- "$A" dataset check "$WORK/times" --json "$WORK/summary.json"
rejected 3 "dataset init: time span overflows" "$message" -- "$A" dataset init "$WORK/times" --force
finish
