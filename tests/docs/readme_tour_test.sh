#!/usr/bin/env bash
# The README (or another page) as a test: every ```console block of the page is run in order,
# literally, and its output compared with the page (tests/docs/console_blocks.py
# holds the convention). The commands run in a scratch folder that stands for
# the repository root: examples/ and tests/ are links to the source tree's, and
# the built tool is first on PATH as `apprentice`.
#   readme_tour_test.sh APPRENTICE_BINARY SOURCE_DIR [PAGE]   (PAGE relative to SOURCE_DIR,
#   default README.md)
set -euo pipefail
A="$1"
SRC="$2"
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
mkdir "$WORK/bin" "$WORK/root"
ln -s "$(cd "$(dirname "$A")" && pwd)/$(basename "$A")" "$WORK/bin/apprentice"
ln -s "$SRC/examples" "$WORK/root/examples"
ln -s "$SRC/tests" "$WORK/root/tests"
PATH="$WORK/bin:$PATH" python3 "$SRC/tests/docs/console_blocks.py" "$SRC/${3:-README.md}" "$WORK/root"
