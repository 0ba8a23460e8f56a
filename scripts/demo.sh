#!/usr/bin/env bash
# `make demo`: index the example recordings shipped under examples/workbench
# (a copy under build/demo/), validate them and print the summary. Replaced by
# the programming-by-demonstration job once it lands.
set -euo pipefail
cli="${1:-build/release/apps/cli/apprentice}"
cd "$(dirname "$0")/.."
out=build/demo
rm -rf "$out/workbench"
mkdir -p "$out"
cp -r examples/workbench "$out/workbench"
rm -f "$out/workbench/dataset.json"
echo "\$ apprentice dataset init $out/workbench --pattern '{subject}_{trial}.csv' --stream glove --level operation"
"$cli" dataset init "$out/workbench" --pattern '{subject}_{trial}.csv' --stream glove --level operation
echo
echo "\$ apprentice dataset check $out/workbench --json $out/summary.json"
"$cli" dataset check "$out/workbench" --json "$out/summary.json"
echo
echo "summary JSON: $out/summary.json"
