#!/usr/bin/env bash
# Live against batch segmentation (docs/pbd.md section 5.2, the LiveOptions
# table): 40 generated processes of each of the seven objects, each object
# trained on 20 demonstrations per operation; one JSON line per setting of
# window, lag and confirmations (identical, precision, recall against batch
# after the commit rule's rules 4-5, and processes
# whose codes are the truth's, live and batch).
#   bench/pbd_live.sh [BUILD_DIR]
set -euo pipefail
build="${1:-build/release}"
"$build/bench/pbd_bench" --live-agreement
