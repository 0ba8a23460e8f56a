# SPDX-License-Identifier: Apache-2.0
# Shared by the browser tests (report_browser_test.sh, dashboard_browser_test.sh);
# sourced after setting `here` (tests/browser) and `chromium`. require_browser
# exits 77 (skipped, with the reason) when node, the npm packages or chromium
# is absent.
skip() {
  echo "SKIP: $* (scripts/install-deps.sh sets this up); the browser test needs it"
  exit 77
}
require_browser() {
  command -v node >/dev/null 2>&1 || skip "node is not installed (Debian package nodejs)"
  [[ -f $here/node_modules/playwright-core/package.json ]] ||
    skip "tests/browser/node_modules is absent (npm ci in tests/browser)"
  [[ -x $chromium ]] || skip "no chromium at $chromium (Debian package chromium)"
}
