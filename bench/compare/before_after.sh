#!/usr/bin/env bash
# Before/after comparison for changes that must not change behaviour (issue 14):
# the same inputs through two builds of the CLI must give the same bytes out,
# provenance and wall-clock times aside.
#
#   bench/compare/before_after.sh produce CLI OUT   run the fixed workloads with CLI into OUT
#   bench/compare/before_after.sh compare A B       compare two OUT folders (exit 1 on a difference)
#
# The workloads: the demo (seed 003 information system generated, trained,
# evaluated, one process classified into an action plan: every file of the
# information-system folder, metrics JSON, action plan), Knot_Tying LOUO with
# the bare svm-hmm (skipped without ../shared/data/jigsaws), `hmm fit` with
# every trainable emission, `hmm score|decode|sample`, `model check` of every
# golden file, `features fit|apply`, `primitives extract`, `dataset import` of
# the .ts and Libras archives (skipped when absent) and `dataset check --json`.
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
data="${APPRENTICE_DATA:-$here/../shared/data}"

produce() {
  local cli out
  cli="$(realpath "$1")"
  out="$2"
  rm -rf "$out"
  mkdir -p "$out"
  out="$(realpath "$out")"
  cd "$here"
  local log="$out/log.txt"
  run() {
    echo "\$ apprentice $*" >>"$log"
    "$cli" -q "$@" >>"$log" 2>&1 || { echo "failed (exit $?): apprentice $*" >&2; tail -5 "$log" >&2; exit 1; }
  }
  local W=examples/workbench

  # The demo (scripts/demo.sh), at 2 threads.
  local is="$out/demo/information-system"
  run --threads 2 pbd generate --out "$is" --subjects 4 --demos-per-operation 40 \
    --processes-per-object 40 --seed 1
  run --threads 2 pbd train "$is"
  run --threads 2 pbd evaluate "$is" --report "$out/demo/report.html" --json "$out/demo/metrics.json"
  local process
  process=$(ls -d "$is"/bottle_big/processes/G@*-PW@*-P@* | head -1)
  run pbd classify "$is" --object bottle_big "$process" --plan "$out/demo/action-plan.json"

  # hmm fit with every trainable emission, then score / decode / sample.
  mkdir -p "$out/hmm"
  local e
  for e in gaussian-diag gmm-diag:2 gaussian-full gmm-full:2; do
    run --threads 2 hmm fit "$W" --states 3 --emission "$e" --seed 7 -o "$out/hmm/fit-${e/:/-}.json" \
      --json "$out/hmm/fit-${e/:/-}.summary.json"
  done
  run hmm fit "$W" --states 4 --topology left-right --seed 3 -o "$out/hmm/fit-lr.json"
  run hmm select "$W" --states 2..4 --seed 3 -o "$out/hmm/select.json" \
    --json "$out/hmm/select.summary.json"
  run hmm score "$W" --model "$out/hmm/fit-gaussian-diag.json" --json "$out/hmm/score.json"
  run hmm decode "$W" --model "$out/hmm/fit-gaussian-diag.json" --out "$out/hmm/decoded"
  run hmm sample "$out/hmm/fit-lr.json" --sequences 3 --length 50 --seed 5 --out "$out/hmm/sampled"
  mkdir -p "$out/golden"
  local g
  for g in tests/data/golden/*.json; do
    run model check "$g" --json "$out/golden/$(basename "$g")"
  done

  # features and primitives.
  run features fit tests/data/features/tiny --pipeline tests/data/features/seed001.json -o "$out/pipeline.json"
  run features apply tests/data/features/tiny --pipeline "$out/pipeline.json" --out "$out/features"
  run primitives extract "$W" --thresholds tests/data/primitives/workbench.json --out "$out/primitives"
  run dataset check "$W" --json "$out/workbench.check.json"

  # Importers and the Knot_Tying LOUO result.
  if [[ -d "$data/uea_basicmotions" ]]; then
    run dataset import ts "$data"/uea_basicmotions/BasicMotions_{TRAIN,TEST}.ts --out "$out/import/basicmotions"
  fi
  if [[ -d "$data/uci_libras" ]]; then
    run dataset import libras "$data/uci_libras/movement_libras_clean.data" --out "$out/import/libras"
  fi
  if [[ -d "$data/jigsaws/kinematics" ]]; then
    run dataset import jigsaws "$data/jigsaws" --task knot_tying --out "$out/import/kt"
    run --threads 2 eval "$out/import/kt" --method svm-hmm --protocol louo --level gesture \
      --json "$out/kt-louo.json" --report "$out/kt-louo.html"
    rm -rf "$out/import/kt"  # a copy of the shared recordings; the result is what counts
  fi
  echo "produced $(find "$out" -type f | wc -l) files in $out"
}

# Prints a file with what legitimately differs between two runs removed:
# "provenance" objects and per-stage wall-clock "seconds" in JSON, the same
# lines in HTML reports, the log's timings.
normalised() {
  local f=$1 root=$2
  normalised_text "$f" | sed -e "s#$root#OUT#g" -e 's#<dt>command</dt><dd>[^<]*</dd>#<dt>command</dt>#'
}

normalised_text() {
  local f=$1
  case "$f" in
    *.json)
      /usr/bin/python3 - "$f" <<'PY'
import json, sys
def strip(v):
    if isinstance(v, dict):
        return {k: strip(x) for k, x in v.items() if k not in ("provenance", "seconds", "cpu_seconds")}
    if isinstance(v, list):
        return [strip(x) for x in v]
    return v
with open(sys.argv[1], "rb") as fh:
    raw = fh.read()
try:
    doc = json.loads(raw)
except ValueError:
    sys.stdout.buffer.write(raw)
    sys.exit(0)
print(json.dumps(strip(doc), indent=1, sort_keys=False))
PY
      ;;
    *.html)
      # Times: "12.3 s" in text, and table cells of two decimals (per-fold and per-stage seconds).
      sed -E -e 's/[0-9]+\.[0-9]+ s\b/T s/g' -e 's#<td class="num">[0-9]+\.[0-9]{2}</td>#<td class="num">T</td>#g' \
        -e '/git_commit|command_line|build_flags|apprentice_version|"cpu"|cpu:|commit |<dt>apprentice<\/dt>|git commit: |<li>command: /d' "$f"
      ;;
    */log.txt) sed -E -e 's/[0-9]+(\.[0-9]+)? ?(s|ms)\b/T/g' -e "s#/[^ ]*/shared/data/#DATA/#g" "$f" ;;
    *) cat "$f" ;;
  esac
}

compare() {
  local a b bad=0 n=0
  a="$(realpath "$1")"
  b="$(realpath "$2")"
  while IFS= read -r rel; do
    n=$((n + 1))
    if [[ ! -f "$b/$rel" ]]; then
      echo "only in $a: $rel"
      bad=1
      continue
    fi
    if ! cmp -s "$a/$rel" "$b/$rel"; then
      if ! diff -q <(normalised "$a/$rel" "$a") <(normalised "$b/$rel" "$b") >/dev/null; then
        echo "differs: $rel"
        diff <(normalised "$a/$rel" "$a") <(normalised "$b/$rel" "$b") | head -10 | cut -c1-300 || true
        bad=1
      fi
    fi
  done < <(cd "$a" && find . -type f | sort)
  while IFS= read -r rel; do
    [[ -f "$a/$rel" ]] || { echo "only in $b: $rel"; bad=1; }
  done < <(cd "$b" && find . -type f | sort)
  if ((bad)); then
    echo "compare: DIFFERENT ($n files in $a)"
    return 1
  fi
  echo "compare: identical ($n files; provenance and timings aside)"
}

case "${1:-}" in
  produce) produce "$2" "$3" ;;
  compare) compare "$2" "$3" ;;
  *) echo "usage: $0 produce CLI OUT | compare A B" >&2; exit 2 ;;
esac
