#!/usr/bin/env node
// The README's pictures of the page (issue 19), made by the page itself: headless Chromium
// (Debian's chromium, driven by playwright-core from tools/playwright) uploads a shared disc
// (tests/data/disk/face.obj) and a closed sample (tests/data/closed/spot.obj, an atlas) through
// the page of a real unfold-server, and saves
//   docs/images/page_face.png      the page at 1280x800 once face.obj is solved
//   docs/images/checker_face.png   the 3D view: the checkerboard on face.obj's new UVs
//   docs/images/checker_spot.png   the 3D view: the checkerboard on spot.obj's atlas
//
//   scripts/readme-pictures.sh            (builds nothing: uses build/bin/unfold-server)
//   node scripts/readme_pictures.mjs SERVER_BIN OUT_DIR
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import net from 'node:net';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..');
const [serverBin = path.join(ROOT, 'build/bin/unfold-server'), outDir = path.join(ROOT, 'docs/images')] = process.argv.slice(2);
const require = createRequire(path.join(ROOT, 'tools/playwright/'));
const { chromium } = require('playwright-core');

const freePort = () => new Promise((resolve, reject) => {
  const s = net.createServer();
  s.listen(0, '127.0.0.1', () => {
    const { port } = s.address();
    s.close(() => resolve(port));
  });
  s.on('error', reject);
});

const port = await freePort();
const server = spawn(serverBin, ['--port', String(port), '--bind', '127.0.0.1'], { stdio: ['ignore', 'ignore', 'inherit'] });
let browser;
const deadline = setTimeout(() => {
  console.error('readme_pictures: no result after 180 s');
  server.kill('SIGKILL');
  process.exit(1);
}, 180_000);
try {
  const base = `http://127.0.0.1:${port}/`;
  for (let i = 0; ; ++i) {
    try {
      if ((await fetch(base + 'healthz')).ok) break;
    } catch (e) { /* not listening yet */ }
    if (i > 100) throw new Error('the server did not start');
    await new Promise((r) => setTimeout(r, 100));
  }
  browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    headless: true,
    args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist'],
  });
  const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
  page.on('pageerror', (e) => { throw e; });
  await page.goto(base);
  const solve = async (file) => {
    await page.setInputFiles('#file-input', [path.join(ROOT, file)]);
    const before = await page.getAttribute('#job-status', 'data-job');
    await page.click('#submit');
    await page.waitForFunction((old) => {
      const s = document.querySelector('#job-status');
      return s.dataset.job && s.dataset.job !== old && s.dataset.status === 'succeeded';
    }, before, { timeout: 120_000 });
    const id = await page.getAttribute('#job-status', 'data-job');
    await page.waitForSelector(`#canvas3d[data-ready="${id}"]`, { timeout: 60_000 });
    await page.waitForSelector(`#canvasuv[data-ready="${id}"]`, { timeout: 60_000 });
    await page.waitForTimeout(300);
    return id;
  };
  fs.mkdirSync(outDir, { recursive: true });
  const save = async (locator, name) => {
    await locator.screenshot({ path: path.join(outDir, name) });
    console.log('wrote', path.join(outDir, name));
  };
  await solve('tests/data/disk/face.obj');
  await page.evaluate(() => window.scrollTo(0, 0));
  await page.screenshot({ path: path.join(outDir, 'page_face.png') });
  console.log('wrote', path.join(outDir, 'page_face.png'));
  await save(page.locator('#canvas3d'), 'checker_face.png');
  await solve('tests/data/closed/spot.obj');
  await save(page.locator('#canvas3d'), 'checker_spot.png');
} finally {
  clearTimeout(deadline);
  if (browser) await browser.close();
  server.kill('SIGTERM');
}
