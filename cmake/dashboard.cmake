# The files of the live dashboard `apprentice serve` embeds (docs/serve.md,
# "Dashboard"): the page, its script and style from dashboard/, and uPlot's two
# dist files from dashboard/node_modules, which `npm ci` installs from the
# committed lock file (scripts/install-deps.sh does it). uPlot is not
# committed: the lock file pins its version and integrity hash, and npm is
# already needed for the browser tests.
#
# Sets APPRENTICE_DASHBOARD_FILES: a list of URL_PATH;FILE pairs.
set(_dashboard ${PROJECT_SOURCE_DIR}/dashboard)
set(_uplot ${_dashboard}/node_modules/uplot/dist)
if(NOT EXISTS ${_uplot}/uPlot.iife.min.js OR NOT EXISTS ${_uplot}/uPlot.min.css)
  message(FATAL_ERROR
    "The dashboard's uPlot is missing (${_uplot}/uPlot.iife.min.js): run "
    "scripts/install-deps.sh (it runs `npm ci` in dashboard/), or "
    "`cd dashboard && npm ci`, then configure again.")
endif()
set(APPRENTICE_DASHBOARD_FILES
  /index.html ${_dashboard}/index.html
  /dashboard.js ${_dashboard}/dashboard.js
  /dashboard.css ${_dashboard}/dashboard.css
  /uPlot.iife.min.js ${_uplot}/uPlot.iife.min.js
  /uPlot.min.css ${_uplot}/uPlot.min.css)
