// SPDX-License-Identifier: Apache-2.0
// Renders HTML reports in Debian's chromium (driven by playwright-core, which
// downloads no browser of its own) at a 1400 px wide window, as a person
// would see them, and checks the layout:
// - the page does not scroll sideways (document scrollWidth <= clientWidth);
// - no table is wider than its container (the .table-wrap around it, whose
//   scrollWidth <= clientWidth), so nothing is cut off or hidden behind a
//   scroll bar at 1400 px;
// - no element reaches past the right edge of the page;
// - every <details> is closed (the raw JSON of the folds stays collapsed);
// then writes a full-page screenshot NAME.png into OUT_DIR for people to look at.
//
// Usage: node check_reports.mjs OUT_DIR REPORT.html...
// Exit 0 = every report passed, 1 = a check failed (each failure is printed),
// 77 = skipped: no chromium at CHROMIUM (default /usr/bin/chromium).
import { existsSync, mkdirSync } from 'node:fs';
import { basename, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

import { chromium } from 'playwright-core';

const WIDTH = 1400;
const HEIGHT = 900;
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';

const [outDir, ...reports] = process.argv.slice(2);
if (!outDir || reports.length === 0) {
  console.error('usage: node check_reports.mjs OUT_DIR REPORT.html...');
  process.exit(2);
}
if (!existsSync(executablePath)) {
  console.log(`SKIP: no chromium at ${executablePath} (Debian package 'chromium')`);
  process.exit(77);
}
mkdirSync(outDir, { recursive: true });

// Runs in the page: every layout problem as one line of text.
function layoutProblems() {
  const problems = [];
  const doc = document.documentElement;
  if (doc.scrollWidth > doc.clientWidth) {
    problems.push(`the page scrolls sideways: scrollWidth ${doc.scrollWidth} > clientWidth ${doc.clientWidth}`);
  }
  const describe = (e) => {
    const caption = e.closest('.table-wrap')?.querySelector('caption')?.textContent;
    const name = e.tagName.toLowerCase() + (e.className && typeof e.className === 'string' ? `.${e.className}` : '');
    return caption ? `${name} in "${caption.slice(0, 70)}"` : name;
  };
  document.querySelectorAll('table').forEach((table) => {
    const box = table.parentElement;
    if (box.scrollWidth > box.clientWidth) {
      problems.push(`${describe(table)}: ${box.scrollWidth} px wide in a container of ${box.clientWidth} px`);
    }
  });
  const right = doc.clientWidth;
  let reported = 0;
  for (const e of document.body.querySelectorAll('*')) {
    // Inside a table the container check above speaks; inside a closed
    // <details> nothing is laid out.
    if (e.closest('table') || (e.closest('details:not([open])') && e.tagName !== 'SUMMARY' &&
                               e.tagName !== 'DETAILS')) continue;
    const r = e.getBoundingClientRect();
    if (r.width > 0 && r.right > right + 0.5 && reported < 10) {
      problems.push(`${describe(e)} ends at x = ${r.right.toFixed(1)} past the page width ${right}`);
      ++reported;
    }
  }
  document.querySelectorAll('details').forEach((d, i) => {
    if (d.open) problems.push(`<details> ${i + 1} ("${d.querySelector('summary')?.textContent}") is open`);
  });
  return {
    problems,
    tables: document.querySelectorAll('table').length,
    details: document.querySelectorAll('details').length,
    charts: document.querySelectorAll('svg.chart').length,
  };
}

// --no-sandbox: chromium's sandbox cannot start as root in a container; the
// pages are our own local files and run no script.
const browser = await chromium.launch({
  executablePath,
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--disable-dev-shm-usage'],
});
let failed = 0;
try {
  const page = await browser.newPage({ viewport: { width: WIDTH, height: HEIGHT } });
  for (const report of reports) {
    const name = basename(report).replace(/\.html$/, '');
    await page.goto(pathToFileURL(resolve(report)).href, { waitUntil: 'load' });
    const result = await page.evaluate(layoutProblems);
    const shot = resolve(outDir, `${name}.png`);
    await page.screenshot({ path: shot, fullPage: true });
    if (result.tables === 0) result.problems.push('no table rendered');
    if (result.problems.length > 0) {
      ++failed;
      console.log(`FAIL: ${report} at ${WIDTH} px:`);
      for (const p of result.problems) console.log(`  ${p}`);
    } else {
      console.log(`PASS: ${name} at ${WIDTH} px: ${result.tables} tables, ${result.charts} charts, ` +
                  `${result.details} closed <details>; screenshot ${shot}`);
    }
  }
} finally {
  await browser.close();
}
process.exit(failed > 0 ? 1 : 0);
