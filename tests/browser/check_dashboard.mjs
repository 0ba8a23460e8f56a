// SPDX-License-Identifier: Apache-2.0
// The live dashboard of `apprentice serve` in Debian's chromium (playwright-core,
// no browser download): opens http://127.0.0.1:PORT/ while a stream plays,
// waits until the operation-probability plot and the primitive plot each hold
// at least MIN_POINTS points, then checks the DOM (the session list names the
// stream's object, uPlot drew its canvases with one legend entry per
// operation, the running plan lists committed operations), that the page
// loaded nothing from another host (everything is embedded in the binary) and
// logged no error, and writes a screenshot dashboard.png into OUT_DIR.
// With PREDICTOR_READY_FILE set, it then writes that file (the caller starts a
// seed-004 predictor stream), clicks the predictor session in the list, waits
// until its predicted-motion plot holds MIN_POINTS predictions, checks the
// plot (frames, mean and the +-2 sd envelope), the channel selector and that
// the pbd panels are hidden, and writes dashboard-predictor.png.
//
// Usage: [READY_FILE=F] node check_dashboard.mjs PORT OUT_DIR OBJECT OPERATIONS(comma-separated) [MIN_POINTS]
// READY_FILE is written once the page is open (the caller starts its stream then).
// Exit 0 = pass, 1 = a check failed (each failure is printed), 77 = skipped (no chromium).
import { existsSync, mkdirSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';

import { chromium } from 'playwright-core';

const [port, outDir, object, operationList, minPointsArg] = process.argv.slice(2);
if (!port || !outDir || !object || !operationList) {
  console.error('usage: node check_dashboard.mjs PORT OUT_DIR OBJECT OPERATIONS [MIN_POINTS]');
  process.exit(2);
}
const operations = operationList.split(',');
const minPoints = Number(minPointsArg || 20);
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
if (!existsSync(executablePath)) {
  console.log(`SKIP: no chromium at ${executablePath} (Debian package 'chromium')`);
  process.exit(77);
}
mkdirSync(outDir, { recursive: true });

const origin = `http://127.0.0.1:${port}`;
const failures = [];
const browser = await chromium.launch({ executablePath, args: ['--no-sandbox'] });
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  page.on('console', (m) => { if (m.type() === 'error') failures.push(`console error: ${m.text()}`); });
  page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
  page.on('request', (r) => {
    const url = r.url();
    if (!url.startsWith(origin) && !url.startsWith(`ws://127.0.0.1:${port}`)) {
      failures.push(`the page requested ${url}: everything must come from the server`);
    }
  });
  await page.goto(`${origin}/`);
  // The page is open and polling: the caller may start the stream now (a
  // loaded machine can take seconds to start chromium; the stream must not
  // be over by then).
  if (process.env.READY_FILE) writeFileSync(process.env.READY_FILE, 'ready\n');
  const points = (id) => page.$eval(`#${id}`, (e) => Number(e.dataset.points || 0));
  await page.waitForSelector('#sessions li', { timeout: 15000 });
  await page.waitForFunction(
      (n) => ['probabilities-plot', 'primitives-plot'].every(
          (id) => Number(document.getElementById(id).dataset.points || 0) >= n),
      minPoints, { timeout: 30000 }).catch(() => {});
  const probabilityPoints = await points('probabilities-plot');
  const primitivePoints = await points('primitives-plot');
  if (probabilityPoints < minPoints || primitivePoints < minPoints) {
    failures.push(`after 30 s the plots hold ${probabilityPoints} (probabilities) and ` +
                  `${primitivePoints} (primitives) points, expected ${minPoints} each`);
  }

  const sessions = await page.$$eval('#sessions li', (items) => items.map((e) => e.textContent));
  if (!sessions.some((s) => s.includes(object))) {
    failures.push(`the session list ${JSON.stringify(sessions)} does not name ${object}`);
  }
  const canvases = await page.$$eval('#session .uplot canvas', (c) => c.length);
  if (canvases < 2) failures.push(`expected 2 uPlot canvases, found ${canvases}`);
  const legend = await page.$$eval('#probabilities-plot .u-legend .u-series .u-label',
                                   (l) => l.map((e) => e.textContent));
  for (const op of operations) {
    if (!legend.includes(op)) failures.push(`the probability legend ${JSON.stringify(legend)} lacks ${op}`);
  }
  // The plan grows as operations are committed (3 s after their start).
  await page.waitForSelector('#plan li', { timeout: 30000 })
      .catch(() => failures.push('the running plan shows no operation'));
  const plan = await page.$$eval('#plan li', (l) => l.map((e) => e.textContent));
  for (const step of plan) {
    if (!operations.some((op) => step.startsWith(op))) failures.push(`plan step "${step}" names no operation`);
  }
  await page.screenshot({ path: join(outDir, 'dashboard.png'), fullPage: true });
  console.log(`dashboard: ${sessions.length} session(s), probability plot ${probabilityPoints} points, ` +
              `primitive plot ${primitivePoints} points, plan ${JSON.stringify(plan)}`);
  if (process.env.PREDICTOR_READY_FILE) await checkPredictor(page);
} finally {
  await browser.close();
}

// A predictor session (docs/serve.md section 8), as the caller streams it.
async function checkPredictor(page) {
  writeFileSync(process.env.PREDICTOR_READY_FILE, 'ready\n');
  const item = await page.waitForSelector('#sessions li[data-kind="predictor"]', { timeout: 30000 })
      .catch(() => null);
  if (!item) {
    failures.push('the session list shows no predictor session');
    return;
  }
  // The list is re-rendered on every poll: a locator finds the item again
  // when a render detached the one found above.
  await page.locator('#sessions li[data-kind="predictor"]').first().click({ timeout: 20000 });
  await page.waitForFunction(
      (n) => Number(document.getElementById('prediction-plot').dataset.predictions || 0) >= n,
      minPoints, { timeout: 20000 }).catch(() => {});
  const predictions = await page.$eval('#prediction-plot', (e) => Number(e.dataset.predictions || 0));
  if (predictions < minPoints) failures.push(`the predicted-motion plot holds ${predictions} predictions, expected ${minPoints}`);
  const legend = await page.$$eval('#prediction-plot .u-legend .u-series .u-label', (l) => l.map((e) => e.textContent));
  if (legend.length !== 4 || !legend.some((l) => l.includes('predicted')) || !legend.includes('+2 sd')) {
    failures.push(`the predicted-motion legend ${JSON.stringify(legend)} lacks the frames, the mean or the envelope`);
  }
  const channels = await page.$$eval('#prediction-channel option', (o) => o.map((e) => e.textContent));
  if (channels.length === 0) failures.push('the channel selector lists no channel');
  const pbdShown = await page.$$eval('.pbd-only', (p) => p.filter((e) => !e.hidden).length);
  if (pbdShown > 0) failures.push(`${pbdShown} pbd panels shown for a predictor session`);
  await page.screenshot({ path: join(outDir, 'dashboard-predictor.png'), fullPage: true });
  console.log(`predictor: ${predictions} predictions plotted, channels ${JSON.stringify(channels)}`);
}
for (const f of failures) console.log(`FAIL: ${f}`);
process.exit(failures.length > 0 ? 1 : 0);
