// Opens a replay page and a report page from disk in headless Chromium (Debian's, driven by
// playwright-core from clients/viz) and checks what a person would see: no console error, a
// canvas that is not blank, a slider that moves the robot, play that advances it, and curves.
// Usage: node viz_browser_test.mjs VIZ_DIR REPLAY_HTML REPORT_HTML SHARED_REPLAY_HTML (one that takes
// three.js from coevo-three.js beside it)
import { createRequire } from 'node:module';
import path from 'node:path';

const [vizDir, replayHtml, reportHtml, sharedHtml] = process.argv.slice(2);
const require = createRequire(path.join(path.resolve(vizDir), 'package.json'));
const { chromium } = require('playwright-core');

let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) {
    ++passed;
    console.log(`ok   ${name}`);
  } else {
    ++failed;
    console.log(`FAIL ${name}${detail ? ': ' + detail : ''}`);
  }
}

// Mean and variance of the canvas's pixels (its drawing buffer is preserved).
async function canvasStats(page) {
  return page.evaluate(() => {
    const src = document.querySelector('.coevo-canvas canvas');
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    const d = g.getImageData(0, 0, c.width, c.height).data;
    let sum = 0, sum2 = 0, n = 0;
    for (let i = 0; i < d.length; i += 16) {
      const v = 0.299 * d[i] + 0.587 * d[i + 1] + 0.114 * d[i + 2];
      sum += v; sum2 += v * v; ++n;
    }
    const mean = sum / n;
    return { mean, variance: sum2 / n - mean * mean, url: src.toDataURL('image/png').length, width: c.width };
  });
}

async function canvasPixels(page) {
  return page.evaluate(() => {
    const src = document.querySelector('.coevo-canvas canvas');
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const g = c.getContext('2d');
    g.drawImage(src, 0, 0);
    return Array.from(g.getImageData(0, 0, c.width, c.height).data.filter((_, i) => i % 16 === 0));
  });
}

async function open(browser, file) {
  const page = await browser.newPage({ viewport: { width: 1000, height: 760 } });
  const errors = [];
  page.on('console', m => { if (m.type() === 'error') errors.push(m.text()); });
  page.on('pageerror', e => errors.push(String(e)));
  page.on('request', r => { if (!r.url().startsWith('file:') && !r.url().startsWith('blob:') && !r.url().startsWith('data:')) errors.push('network request: ' + r.url()); });
  await page.goto('file://' + path.resolve(file));
  await page.waitForFunction(() => window.coevoViewer && (window.coevoViewer.ready || window.coevoViewer.error),
                             null, { timeout: 30000 });
  return { page, errors };
}

const browser = await chromium.launch({
  executablePath: process.env.COEVO_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-quic',
         '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
try {
  // --- The replay page -------------------------------------------------------------------
  {
    const { page, errors } = await open(browser, replayHtml);
    const state = await page.evaluate(() => ({ ready: window.coevoViewer.ready, error: window.coevoViewer.error,
                                               frames: window.coevoViewer.frameCount }));
    check('replay: viewer ready', state.ready && !state.error, state.error || '');
    check('replay: has frames', state.frames > 1, String(state.frames));
    await page.evaluate(() => window.coevoViewer.pause());
    const slider = page.locator('.coevo-slider');
    await slider.fill('0');
    const stats = await canvasStats(page);
    check('replay: canvas not blank', stats.variance > 50, JSON.stringify(stats));
    const before = await page.evaluate(() => [window.coevoViewer.step, window.coevoViewer.bodyPosition(0)]);
    const pixelsBefore = await canvasPixels(page);
    await slider.fill(String(state.frames - 1));
    const after = await page.evaluate(() => [window.coevoViewer.step, window.coevoViewer.bodyPosition(0)]);
    const pixelsAfter = await canvasPixels(page);
    const moved = Math.hypot(...after[1].map((x, i) => x - before[1][i]));
    check('replay: slider sets the step', before[0] === 0 && after[0] > 0, JSON.stringify([before[0], after[0]]));
    check('replay: slider moves the robot', moved > 0.01, `body 0 moved ${moved} cm`);
    let changed = 0;
    for (let i = 0; i < pixelsBefore.length; ++i) if (pixelsBefore[i] !== pixelsAfter[i]) ++changed;
    check('replay: slider changes the picture', changed > pixelsBefore.length * 0.002, `${changed} samples changed`);
    const hud = await page.locator('.coevo-hud').innerText();
    check('replay: shows the step and the distance', /step \d+/.test(hud) && /distance so far [\d.]+ cm/.test(hud), hud);
    await slider.fill('0');
    await page.click('.coevo-play');
    await page.waitForTimeout(700);
    const position = await page.evaluate(() => window.coevoViewer.position);
    check('replay: play advances', position > 0, String(position));
    await page.click('.coevo-play');
    const playing = await page.evaluate(() => window.coevoViewer.playing);
    check('replay: pause stops', playing === false);
    const hashed = await open(browser, replayHtml + '#step=end&still');  // not a file name: a URL hash
    check('replay: #step=end shows the last step',
          await hashed.page.evaluate(() => window.coevoViewer.position === window.coevoViewer.frameCount - 1));
    check('replay: no console error', errors.length === 0 && hashed.errors.length === 0,
          [...errors, ...hashed.errors].join(' | '));
  }
  // --- The report page -------------------------------------------------------------------
  {
    const { page, errors } = await open(browser, reportHtml);
    const svg = await page.evaluate(() => {
      const s = document.getElementById('fitness-curves');
      if (!s) return null;
      const box = s.getBoundingClientRect();
      const lines = [...s.querySelectorAll('polyline.series')].map(p => p.points.numberOfItems);
      return { width: box.width, height: box.height, lines };
    });
    check('report: shows its curves', svg && svg.width > 300 && svg.height > 150 && svg.lines.length >= 3 &&
          svg.lines.every(n => n >= 2), JSON.stringify(svg));
    const metrics = await page.locator('#best-metrics').innerText();
    check('report: shows the best pair\'s metrics', /distance\s+[\d.]+ cm/.test(metrics) && /actions skipped/.test(metrics), metrics);
    check('report: lists the motion sequence', await page.locator('#actions li').count() >= 1);
    const pictures = await page.evaluate(() => [...document.querySelectorAll('#pictures img')].map(i => i.naturalWidth));
    check('report: shows its still pictures', pictures.length === 3 && pictures.every(w => w > 0), JSON.stringify(pictures));
    check('report: shows the resolved physics', /control_steps/.test(await page.locator('body').innerText()));
    await page.locator('.coevo-viewer').scrollIntoViewIfNeeded();
    const stats = await canvasStats(page);
    check('report: replay canvas not blank', stats.variance > 50, JSON.stringify(stats));
    check('report: no console error', errors.length === 0, errors.join(' | '));
  }
  // --- A page that shares three.js with the others of its directory -----------------------
  {
    const { page, errors } = await open(browser, sharedHtml);
    const state = await page.evaluate(() => ({ ready: window.coevoViewer.ready, error: window.coevoViewer.error }));
    check('shared three.js: viewer ready', state.ready && !state.error, state.error || '');
    await page.evaluate(() => window.coevoViewer.pause());
    const stats = await canvasStats(page);
    check('shared three.js: canvas not blank', stats.variance > 50, JSON.stringify(stats));
    check('shared three.js: no console error', errors.length === 0, errors.join(' | '));
  }
} finally {
  await browser.close();
}
console.log(`${passed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
