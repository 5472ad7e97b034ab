// The dashboard in headless Chromium (Debian's, driven by playwright-core from clients/viz),
// against a real `coevo serve` running real experiments and a real `coevo run` still writing its
// run directory (dashboard_test.sh starts them). Checks what a person would see, and with a
// SHOTS directory saves a screenshot of each page (docs/VIEWING.md shows them).
// Usage: node dashboard_browser_test.mjs VIZ_DIR URL RUNNING_ID DONE_ID OTHER_ID LIVE_RUN_ID SERVE_PID [SHOTS]
import { createRequire } from 'node:module';
import path from 'node:path';

const [vizDir, url, runningId, doneId, otherId, liveRunId, servePid, shots] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(vizDir), 'package.json'));
const { chromium } = require('playwright-core');

let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) { ++passed; console.log(`ok   ${name}`); } else { ++failed; console.log(`FAIL ${name}${detail ? ': ' + detail : ''}`); }
}

const browser = await chromium.launch({
  executablePath: process.env.COEVO_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});

// A page, its console errors, and a wait for the dashboard script to have drawn it. The
// page's own policy forbids eval, which playwright's waits use: bypassCSP lets them run.
async function open(pathAndQuery, { width = 1400, height = 900 } = {}) {
  const page = await browser.newPage({ viewport: { width, height }, bypassCSP: true });
  const errors = [];
  page.on('pageerror', e => errors.push(String(e)));
  page.on('console', m => { if (m.type() === 'error' && !/status of (404|409|503)/.test(m.text())) errors.push(m.text()); });
  await page.goto(url + pathAndQuery);
  await page.waitForFunction(() => window.coevoDashboard && window.coevoDashboard.ready, null, { timeout: 60000 });
  return { page, errors };
}
async function shot(page, name) {
  if (shots) await page.screenshot({ path: path.join(shots, `dashboard-${name}.png`), fullPage: true });
}
const dash = page => page.evaluate(() => ({ ...window.coevoDashboard }));

try {
  // --- The experiments page -----------------------------------------------------------------
  {
    const { page, errors } = await open('/');
    await page.waitForSelector(`tr[data-id="${runningId}"]`, { timeout: 20000 }).catch(() => {});
    const rows = await page.locator('table.experiments tbody tr').count();
    check('experiments: lists the running experiment', await page.locator(`tr[data-id="${runningId}"]`).count() === 1);
    check('experiments: lists the service and the run directories', rows >= 5, `${rows} rows`);
    const state = await page.locator(`tr[data-id="${runningId}"] .state`).innerText();
    check('experiments: the running one says running', state === 'running', state);
    await page.waitForFunction(id => {
      const c = document.querySelector(`tr[data-id="${id}"] .c-evaluations_per_s`);
      return c && c.textContent !== '–';
    }, runningId, { timeout: 20000 }).catch(() => {});
    const rate = await page.locator(`tr[data-id="${runningId}"] .c-evaluations_per_s`).innerText();
    check('experiments: measures its evaluations per second', Number(rate) > 0, rate);
    await page.fill('input.filter', 'live');
    await page.waitForFunction(id => document.querySelectorAll('table.experiments tbody tr').length === 1 &&
                                     document.querySelector(`tr[data-id="${id}"]`), liveRunId, { timeout: 10000 }).catch(() => {});
    check('experiments: the filter keeps the matching rows', await page.locator('table.experiments tbody tr').count() === 1);
    const liveState = await page.locator(`tr[data-id="${liveRunId}"] .state`).innerText().catch(() => 'absent');
    check('experiments: a run that coevo run is still writing is running', liveState === 'running', liveState);
    await page.fill('input.filter', '');
    await page.click('th[data-key="best_distance_cm"]');
    await page.click('th[data-key="best_distance_cm"]');
    await page.waitForTimeout(1500);
    const bests = await page.locator('td.c-best_distance_cm').allInnerTexts();
    const numbers = bests.map(Number).filter(x => !Number.isNaN(x));
    check('experiments: sorts by a column, descending on a second click',
          numbers.length > 2 && numbers.every((x, i) => i === 0 || numbers[i - 1] >= x), bests.join(' '));
    await page.fill('input.filter', '');
    await page.click('th[data-key="started_unix_s"]');
    await page.waitForTimeout(1200);
    await shot(page, 'experiments');
    check('experiments: no script error', errors.length === 0, errors.join(' | '));
    await page.close();
  }

  // --- A running experiment: it advances while the page is open -----------------------------
  {
    const { page, errors } = await open('/experiment?id=' + encodeURIComponent(runningId));
    const before = await dash(page);
    await page.waitForFunction(g => window.coevoDashboard.generation > g, before.generation, { timeout: 30000 }).catch(() => {});
    const after = await dash(page);
    check('experiment: the generation advances while it runs', after.generation > before.generation,
          `${before.generation} -> ${after.generation}`);
    check('experiment: the curves grow with it', after.points > before.points, `${before.points} -> ${after.points}`);
    // The state and the text are read in one evaluation: the page refreshes every second, so two
    // reads could straddle a refresh and see two generations.
    const seen = await page.evaluate(() => ({ generation: window.coevoDashboard.generation,
                                              shown: document.querySelector('#generation').textContent }));
    check('experiment: the page shows the generation', seen.shown.startsWith(String(seen.generation) + ' of'),
          `${seen.shown} (state ${seen.generation})`);
    const curves = await page.locator('#fitness-chart canvas').count();
    check('experiment: draws the fitness curves', curves >= 1);
    await page.waitForTimeout(5500);  // the rate chart and the leases refresh every 5 s
    await shot(page, 'experiment-running');
    check('experiment: no script error', errors.length === 0, errors.join(' | '));
    await page.close();
  }

  // --- A completed experiment: every row of its history, its best pair in 3D ----------------
  {
    const { page, errors } = await open('/experiment?id=' + encodeURIComponent(doneId));
    const state = await dash(page);
    const csv = await (await fetch(url + '/download/history.csv?id=' + encodeURIComponent(doneId))).text();
    const rows = csv.trim().split('\n').length - 1;
    check('experiment: the curves hold as many points as the history the API returns', state.points === rows && rows > 0,
          `${state.points} points, ${rows} rows`);
    const frame = page.frameLocator('iframe.replay-frame');
    await frame.locator('.coevo-canvas canvas').waitFor({ timeout: 60000 });
    const handle = await page.waitForSelector('iframe.replay-frame');
    const inner = await handle.contentFrame();
    await inner.waitForFunction(() => window.coevoViewer && (window.coevoViewer.ready || window.coevoViewer.error), null, { timeout: 60000 });
    await inner.evaluate(() => window.coevoViewer.pause());
    const stats = await inner.evaluate(() => {
      const src = document.querySelector('.coevo-canvas canvas');
      const c = document.createElement('canvas');
      c.width = src.width; c.height = src.height;
      const g = c.getContext('2d');
      g.drawImage(src, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let sum = 0, sum2 = 0, n = 0;
      for (let i = 0; i < d.length; i += 16) { const v = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2]; sum += v; sum2 += v * v; ++n; }
      const mean = sum / n;
      return { variance: sum2 / n - mean * mean, width: c.width, frames: window.coevoViewer.frameCount };
    });
    check('experiment: the best pair in 3D is not blank', stats.variance > 50 && stats.frames > 1, JSON.stringify(stats));
    const downloads = await page.locator('a[href^="/download/"]').count();
    check('experiment: offers its history, best pair and spec', downloads === 3, String(downloads));
    check('experiment: no cancel or delete on a read-only dashboard', await page.locator('button.danger').count() === 0);
    await shot(page, 'experiment');
    check('experiment (completed): no script error', errors.length === 0, errors.join(' | '));
    await page.close();
  }

  // --- A run directory still being written ---------------------------------------------------
  {
    const { page, errors } = await open('/experiment?id=' + encodeURIComponent(liveRunId));
    const before = await dash(page);
    await page.waitForFunction(p => window.coevoDashboard.points > p, before.points, { timeout: 30000 }).catch(() => {});
    const after = await dash(page);
    check('runs: the page of a run still being written grows as it writes', after.points > before.points,
          `${before.points} -> ${after.points} points`);
    check('runs: no script error', errors.length === 0, errors.join(' | '));
    await page.close();
  }

  // --- Compare -------------------------------------------------------------------------------
  {
    const ids = [doneId, otherId].map(encodeURIComponent).join(',');
    const { page, errors } = await open('/compare?ids=' + ids);
    const state = await dash(page);
    check('compare: overlays two experiments', state.runs === 2 && state.series === 2, JSON.stringify(state));
    check('compare: draws them', await page.locator('#compare-chart canvas').count() >= 1);
    await shot(page, 'compare');
    await page.close();
    const grouped = await open('/compare?group=1&ids=' + ids);
    const g = await dash(grouped.page);
    check('compare: groups seeds of one set-up into one median band', g.groups === 1 && g.series === 3, JSON.stringify(g));
    check('compare: no script error', errors.length === 0 && grouped.errors.length === 0, [...errors, ...grouped.errors].join(' | '));
    await grouped.page.close();
  }

  // --- A study directory ---------------------------------------------------------------------
  {
    const { page, errors } = await open('/studies');
    const state = await dash(page);
    check('studies: lists the study directory', state.studies === 1, String(state.studies));
    await page.click('main ul a');
    await page.waitForFunction(() => window.coevoDashboard.page === 'study' && window.coevoDashboard.ready, null, { timeout: 20000 });
    const study = await dash(page);
    check('study: renders its tables and figures', study.tables >= 1 && study.images >= 1, JSON.stringify(study));
    await shot(page, 'study');
    check('study: no script error', errors.length === 0, errors.join(' | '));
    await page.close();
  }

  // --- Clear messages: an unknown id, then a server that went away --------------------------
  {
    const { page } = await open('/experiment?id=exp-0123456789abcdef01234567');
    const message = await page.locator('.error').innerText().catch(() => '');
    check('an unknown id says so', /exp-0123456789abcdef01234567/.test(message) && /no experiment|not found/i.test(message), message);
    await page.close();
  }
  {
    process.kill(Number(servePid), 'SIGKILL');
    const { page } = await open('/');
    await page.waitForSelector('.error', { timeout: 20000 }).catch(() => {});
    const message = await page.locator('.error').first().innerText().catch(() => '');
    check('a server that went away is said so, naming it', /cannot be reached/.test(message), message);
    const runs = await page.locator('tr[data-id^="run:"]').count();
    check('the run directories are still listed without it', runs >= 2, String(runs));
    await shot(page, 'server-gone');
    await page.close();
  }
} finally {
  await browser.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
