// page_large.sh's browser half: node page_large.mjs BASE_URL JOB_ID
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const { chromium } = createRequire(path.join(ROOT, 'tools/playwright/'))('playwright-core');
const [base, id] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
});
try {
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  await page.goto(base);
  await page.waitForSelector('#submit');
  await page.evaluate(() => {
    window.longTasks = [];
    new PerformanceObserver((list) => {
      for (const e of list.getEntries()) window.longTasks.push(Math.round(e.duration));
    }).observe({ entryTypes: ['longtask'] });
  });
  const t0 = Date.now();
  await page.evaluate((job) => { location.hash = 'job=' + job; }, id);
  await page.waitForSelector(`#canvasuv[data-ready="${id}"]`, { timeout: 180_000 });
  await page.waitForSelector(`#canvas3d[data-ready="${id}"]`, { timeout: 180_000 });
  const ready = Date.now() - t0;
  const tasks = await page.evaluate(() => window.longTasks);
  const t1 = Date.now();
  await page.selectOption('#view-mode', 'angle');
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
  const heat = Date.now() - t1;
  console.log(`faces: ${await page.textContent('#draw-status')}`);
  console.log(`drawn ${ready} ms after /#job= was opened; main-thread long tasks ${tasks.length}, longest ${Math.max(0, ...tasks)} ms, total ${tasks.reduce((a, b) => a + b, 0)} ms`);
  console.log(`3D view to the angle heat map: ${heat} ms`);
} finally {
  await browser.close();
}
