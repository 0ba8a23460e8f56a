#!/usr/bin/env bash
# Writes docs/cli-reference.md from the binary's own --help: `apprentice --help`
# and the --help of every command and subcommand, found by walking the
# "Subcommands:" sections, in the order the tool lists them. The help texts in
# apps/cli/*_commands.cc are the one copy; docs/cli.md holds the prose around
# them and links here. CTest's docs_cli_reference runs this with --check.
#
#   scripts/gen-cli-reference.sh [BINARY [OUTPUT]]   regenerate (defaults:
#       build/release/apps/cli/apprentice, docs/cli-reference.md)
#   scripts/gen-cli-reference.sh --check BINARY FILE  exit 1 with a diff when
#       FILE differs from what BINARY prints
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
check=0
if [[ ${1:-} == --check ]]; then
  check=1
  shift
fi
binary=${1:-$root/build/release/apps/cli/apprentice}
output=${2:-$root/docs/cli-reference.md}
[[ -x $binary ]] || { echo "gen-cli-reference: no executable $binary (build it first: cmake --build --preset release --target apprentice_cli)" >&2; exit 2; }

# The names listed under "Subcommands:" in a help text: lines indented by
# exactly two spaces up to the next blank line (wrapped descriptions are
# indented further).
subcommands() {
  awk '/^Subcommands:/ { on = 1; next } on && /^$/ { exit } on && /^  [^ ]/ { print $1 }'
}

# help COMMAND... : one section per command, then its subcommands, depth first.
section() {
  local text
  text=$("$binary" "$@" --help)
  printf '## `apprentice%s`\n\n```text\n%s\n```\n\n' "$(printf ' %s' "$@")" "$text"
  local sub
  for sub in $(printf '%s\n' "$text" | subcommands); do
    section "$@" "$sub"
  done
}

generate() {
  printf '# `apprentice` command reference\n\n'
  printf '%s\n' \
    'Generated from the binary'"'"'s own `--help` by `scripts/gen-cli-reference.sh`; do not edit by' \
    'hand. After changing a help text in `apps/cli/`, rebuild and run `scripts/gen-cli-reference.sh`' \
    '(the CTest `docs_cli_reference` fails while this file differs from the binary). What the' \
    'commands do, their outputs and errors are described in [cli.md](cli.md).' ''
  # The top-level page is "apprentice --help"; section() names it from its arguments.
  local text
  text=$("$binary" --help)
  printf '## `apprentice`\n\n```text\n%s\n```\n\n' "$text"
  local sub
  for sub in $(printf '%s\n' "$text" | subcommands); do
    section "$sub"
  done
}

if [[ $check -eq 1 ]]; then
  fresh=$(mktemp)
  trap 'rm -f "$fresh"' EXIT
  generate | sed '$ d' > "$fresh"
  if ! diff -u "$output" "$fresh"; then
    echo "$output differs from the binary's --help (above: - committed, + the binary)." >&2
    echo "Regenerate it with: scripts/gen-cli-reference.sh $binary $output" >&2
    exit 1
  fi
  exit 0
fi
tmp=$(mktemp "$output.tmp.XXXXXX")
trap 'rm -f "$tmp"' EXIT
# The last section's blank line is dropped: the file ends in one newline.
generate | sed '$ d' > "$tmp"
mv "$tmp" "$output"
trap - EXIT
echo "wrote $output"
