#!/usr/bin/env bash
# Installs every Debian package apprentice needs to build, test and benchmark.
# Idempotent and quick when everything is present: `dpkg -s` decides, and
# `apt-get update` runs only when something is missing.
#
#   scripts/install-deps.sh           build + test dependencies
#   scripts/install-deps.sh --bench   also the Python peers used by bench/ scripts
#
# --no-install-recommends leaves out packages that a Recommends would bring; the
# ones we need are named explicitly: ninja-build, clang *and* libclang-rt-14-dev
# (clang's sanitizer and libFuzzer runtime), libomp-14-dev (OpenMP for clang),
# ccache, clang-format, and fonts-liberation (the fonts headless chromium renders
# the HTML reports with in their screenshot test).
# The browser test (tests/browser) drives Debian's chromium with the npm package
# playwright-core: nodejs and npm are installed from Debian only when the
# commands are absent (a machine whose Node.js comes from elsewhere bundles its
# own npm, which Debian's npm package would conflict with), then `npm ci`
# installs the committed lock file into tests/browser/node_modules, with
# playwright's browser download disabled (it uses /usr/bin/chromium).
set -euo pipefail

packages=(
  cmake ninja-build g++ make pkg-config ccache git
  clang libclang-rt-14-dev libomp-14-dev clang-format
  libeigen3-dev nlohmann-json3-dev libcli11-dev libfmt-dev zlib1g-dev libsvm-dev libmatio-dev
  libbz2-dev liblz4-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-sklearn
  openmpi-bin libopenmpi-dev
  chromium fonts-liberation
  libboost-dev curl  # apprentice serve (Boost.Beast / Asio); curl for its CLI test
)
command -v node >/dev/null 2>&1 || packages+=(nodejs)
command -v npm >/dev/null 2>&1 || packages+=(npm)
if [[ "${1:-}" == "--bench" ]]; then
  packages+=(python3-numpy python3-pandas python3-scipy python3-pomegranate time)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg -s "$p" >/dev/null 2>&1 || ! dpkg -s "$p" 2>/dev/null | grep -q '^Status: install ok installed'; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} > 0)); then
  echo "install-deps: installing ${missing[*]}" >&2
  SUDO=""
  if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# The browser test's npm packages, from the lock file; again only when the
# lock changed since the last install (npm writes node_modules/.package-lock.json).
# Without the registry (offline) the build and the other tests still go on:
# the browser test then skips and says why.
browser="$(cd "$(dirname "$0")/.." && pwd)/tests/browser"
if [[ ! -f $browser/node_modules/.package-lock.json ||
      $browser/package-lock.json -nt $browser/node_modules/.package-lock.json ]]; then
  echo "install-deps: npm ci in tests/browser" >&2
  if ! (cd "$browser" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error); then
    echo "install-deps: warning: npm ci in tests/browser failed; the browser test will be skipped" >&2
  fi
fi

# The dashboard `apprentice serve` embeds (uPlot, dashboard/package-lock.json):
# the build needs it, so CMake stops with a message naming this script when
# dashboard/node_modules is missing.
dashboard="$(cd "$(dirname "$0")/.." && pwd)/dashboard"
if [[ ! -f $dashboard/node_modules/.package-lock.json ||
      $dashboard/package-lock.json -nt $dashboard/node_modules/.package-lock.json ]]; then
  echo "install-deps: npm ci in dashboard" >&2
  (cd "$dashboard" && npm ci --no-audit --no-fund --loglevel=error)
fi
