#!/usr/bin/env bash
# Installs the build into a temporary prefix, builds a user project against it
# with find_package(apprentice), and runs it on the shipped example.
#   install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"
src="$2"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cmake --install "$build" --prefix "$tmp/prefix" >/dev/null
cmake -S "$src/tests/install/consumer" -B "$tmp/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$tmp/prefix" >/dev/null
cmake --build "$tmp/build" >/dev/null
"$tmp/build/consumer" "$src/examples/workbench"
test -x "$tmp/prefix/bin/apprentice"
test -f "$tmp/prefix/include/apprentice/version.h"
"$tmp/prefix/bin/apprentice" --version
echo "1 passed, 0 failed"
