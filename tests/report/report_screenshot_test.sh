#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Renders the sample report (tests/report/report_sample.cc) in headless Chromium
# and checks what a browser makes of it:
# - the screenshot is a PNG of the requested width and height and not blank;
# - the DOM Chromium parsed holds as many charts (<svg class="chart">) and
#   table rows (<tr>) as the sample says it wrote, so no markup was lost or
#   mis-nested on the way.
# The screenshot is kept next to the sample program as report_sample.png
# for people to look at.
#
# Usage: report_screenshot_test.sh SAMPLE_PROGRAM [SOURCE_DIR]
# (SOURCE_DIR is accepted for the CTest command line and not needed.)
# Exit 0 = pass, 1 = fail, 77 = skipped (no chromium).
set -euo pipefail

sample=${1:?usage: report_screenshot_test.sh SAMPLE_PROGRAM [SOURCE_DIR]}
width=1280
height=2400
# A blank page at 1280 x 2400 compresses to 14 KB, a page with a heading and
# one line of text to 22 KB; the sample (7 charts, 2 tables) measured 241 KB
# with Chromium 156. 100 KB is far from both.
min_png_bytes=100000

browser=""
for candidate in chromium chromium-browser; do
  if command -v "$candidate" >/dev/null 2>&1; then
    browser=$candidate
    break
  fi
done
if [[ -z $browser ]]; then
  echo "SKIP: chromium is not installed (Debian package 'chromium'); the screenshot test needs it"
  exit 77
fi

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

fail() {
  echo "FAIL: $*" >&2
  if [[ -s $tmp/chromium.log ]]; then
    echo "--- chromium log (last 20 lines) ---" >&2
    tail -n 20 "$tmp/chromium.log" >&2
  fi
  exit 1
}

expected=$("$sample" "$tmp/sample.html") || fail "the sample program failed"
[[ $expected =~ ^figures=([0-9]+)\ table_rows=([0-9]+)$ ]] ||
  fail "unexpected output of the sample program: $expected"
expected_svgs=${BASH_REMATCH[1]}
expected_rows=${BASH_REMATCH[2]}

# --no-sandbox: the sandbox cannot start as root or in most containers; the
# page is our own local file and runs no script. A private profile keeps the
# run independent of any user's browser state.
flags=(--headless=new --no-sandbox --disable-gpu --hide-scrollbars --no-first-run
       --disable-extensions --disable-dev-shm-usage --user-data-dir="$tmp/profile")
url="file://$tmp/sample.html"

timeout 60 "$browser" "${flags[@]}" --window-size="$width,$height" \
  --screenshot="$tmp/shot.png" "$url" >>"$tmp/chromium.log" 2>&1 ||
  fail "chromium --screenshot failed or timed out"
timeout 60 "$browser" "${flags[@]}" --dump-dom "$url" >"$tmp/dom.html" 2>>"$tmp/chromium.log" ||
  fail "chromium --dump-dom failed or timed out"

png=$tmp/shot.png
[[ -s $png ]] || fail "no screenshot written"
# The 8-byte PNG signature, then the IHDR chunk: length (4), "IHDR" (4),
# width (4, big-endian) at offset 16, height at offset 20.
signature=$(od -A n -t x1 -N 8 "$png" | tr -d ' \n')
[[ $signature == 89504e470d0a1a0a ]] || fail "not a PNG (signature $signature)"
chunk=$(od -A n -t x1 -j 12 -N 4 "$png" | tr -d ' \n')
[[ $chunk == 49484452 ]] || fail "the first PNG chunk is not IHDR ($chunk)"
png_width=$((16#$(od -A n -t x1 -j 16 -N 4 "$png" | tr -d ' \n')))
png_height=$((16#$(od -A n -t x1 -j 20 -N 4 "$png" | tr -d ' \n')))
[[ $png_width == "$width" ]] || fail "screenshot is $png_width px wide, expected $width"
[[ $png_height == "$height" ]] || fail "screenshot is $png_height px high, expected $height"
png_bytes=$(stat -c %s "$png")
((png_bytes > min_png_bytes)) ||
  fail "screenshot is $png_bytes bytes, expected > $min_png_bytes (a blank page is ~14 KB)"

dom=$tmp/dom.html
svgs=$(grep -o '<svg class="chart"' "$dom" | wc -l || true)
rows=$(grep -o '<tr>' "$dom" | wc -l || true)
[[ $svgs == "$expected_svgs" ]] || fail "the DOM has $svgs charts, expected $expected_svgs"
[[ $rows == "$expected_rows" ]] || fail "the DOM has $rows table rows, expected $expected_rows"
grep -q '<figcaption><span class="label">Figure 1.</span>' "$dom" || fail "figure captions missing"
grep -q '<nav class="toc"' "$dom" || fail "table of contents missing"
if grep -qE 'https?://' "$dom"; then fail "the DOM references a URL"; fi

# Keep the screenshot for humans, next to the sample program.
cp "$png" "$(dirname "$sample")/report_sample.png"
echo "PASS: ${png_width}x${png_height} PNG of $png_bytes bytes, $svgs charts, $rows table rows"
