// Times coevo dashboard's pages in headless Chromium against coevo_bench_dashboard --hold-s: the
// experiments page of a server holding many experiments, and the page of an experiment of many
// generations, from navigation to drawn (window.coevoDashboard.ready and every history row in
// its curves). Prints the first page the browser opens apart, then the median and the worst of
// `repeats` loads of each.
// Usage: node dashboard_pages.mjs VIZ_DIR URL LONG_ID [REPEATS]
import { createRequire } from 'node:module';
import path from 'node:path';

const [vizDir, url, longId, repeatsArg] = process.argv.slice(2);
const repeats = Number(repeatsArg || 5);
const require = createRequire(path.join(path.resolve(vizDir), 'package.json'));
const { chromium } = require('playwright-core');
const browser = await chromium.launch({ executablePath: process.env.COEVO_CHROMIUM || '/usr/bin/chromium',
                                        args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
const median = v => [...v].sort((a, b) => a - b)[Math.floor((v.length - 1) / 2)];

async function time(pathAndQuery, done, loads = repeats) {
  const times = [];
  let detail = null;
  for (let i = 0; i < loads; ++i) {
    const page = await browser.newPage({ viewport: { width: 1400, height: 900 }, bypassCSP: true });
    const t0 = Date.now();
    await page.goto(url + pathAndQuery);
    await page.waitForFunction(done, null, { timeout: 60000, polling: 10 });
    times.push(Date.now() - t0);
    detail = await page.evaluate(() => ({ ...window.coevoDashboard }));
    await page.close();
  }
  return { times, detail };
}

// The browser's own start-up (its first renderer, fonts, the JIT) falls on the first page it opens:
// timed apart, then every load after it.
const listReady = () => window.coevoDashboard && window.coevoDashboard.ready && window.coevoDashboard.rows > 0;
const first = await time('/', listReady, 1);
console.log(`the first page the browser opens (the experiments page): ${first.times[0]} ms`);
const list = await time('/', listReady);
console.log(`experiments page (${list.detail.total} experiments, ${list.detail.rows} rows shown): median ${median(list.times)} ms, ` +
            `worst ${Math.max(...list.times)} ms over ${repeats} loads`);
const long = await time('/experiment?id=' + encodeURIComponent(longId),
                        () => window.coevoDashboard && window.coevoDashboard.ready && window.coevoDashboard.points > 0 &&
                              window.coevoDashboard.experimentState === 'completed');
console.log(`experiment page (${long.detail.points} history rows drawn, generation ${long.detail.generation}): ` +
            `median ${median(long.times)} ms, worst ${Math.max(...long.times)} ms over ${repeats} loads`);
await browser.close();
