#!/usr/bin/env node
// The web page at `/` (issue 19) in a real browser: headless Chromium (Debian's chromium, driven
// by playwright-core, which downloads nothing) against the real unfold-server on loopback.
//
//   node page_test.mjs --server BIN --cli BIN --data DIR --playwright DIR --out DIR
//                      [--chromium PATH] [--ui-root DIR]
//
//   --server      the unfold-server binary          --cli   the unfold binary (one byte check)
//   --data        tests/data                        --out   screenshots and server logs go here
//   --playwright  the prefix playwright-core is installed in (tools/playwright)
//   --chromium    the browser (default /usr/bin/chromium)
//   --ui-root     serve `/` and `/ui/*` from this folder instead of the server's embedded page
//                 (a proxy in this process forwards everything else to the server): for working
//                 on server/web/ without rebuilding the server
//
// It reads the page only through the ids and data attributes of docs/web.md ("What the page
// exposes to tests"). Steps:
//   1. uploads through #file-input + #submit: a disc OBJ, a closed OBJ (an atlas), a Draco GLB and
//      a Draco .gltf with its .bin and image; for each: #job-status succeeded, both canvases'
//      data-ready = the job, the 3D canvas not blank (luminance variance), the UV canvas in chart
//      colours without overlays shows as many colours as the stats' charts, #stats and
//      #chart-stats equal GET /v1/jobs/{id}/stats, every #downloads link gives a download whose
//      bytes equal GET /v1/jobs/{id}/result?format=..., #jobs-list lists the job and /#job=<id>
//      in a new page shows it;
//   2. a long job (L-BFGS, 100000 iterations) canceled with #cancel ends canceled in the page
//      and in GET /v1/jobs/{id};
//   3. with --token: #auth shown, no job before the token, a wrong token refused, the right one
//      (#token + #token-save) lets an upload and a download through;
//   4. on all of them: no console errors, page errors, failed requests or error responses but
//      the ones a step expects; screenshots of each state (1280x800, and one at 600x900).
// One `ok   - ` / `FAIL - ` line a check; exit status 1 when any failed, with the list at the end.
// Self-terminating: every wait has a deadline, a global deadline ends the run, the servers are
// killed and the browser closed on every exit path.

import { spawn, spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const T0 = Date.now();
const GLOBAL_DEADLINE_MS = 240_000;
const BG = [32, 32, 36];
const TOKEN = 'web-test-token-' + Math.random().toString(36).slice(2);
const SOURCE_DIR = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const LONG_OPTIONS = '{"solver": {"algorithm": "lbfgs", "max_iterations": 100000, "tolerance": 1e-300}}';

// ---------------------------------------------------------------------------------------------
// Check lines (as tests/server/checks.py prints them).
const failures = [];
let passes = 0;
function ok(name) {
  passes++;
  console.log('ok   - ' + name);
}
function fail(name) {
  failures.push(name);
  console.log('FAIL - ' + name);
}
function check(name, cond, detail = '') {
  if (cond) ok(name);
  else fail(name + (detail ? ': ' + detail : ''));
  return Boolean(cond);
}
function note(text) {
  console.log('#    ' + text);
}
const secs = () => ((Date.now() - T0) / 1000).toFixed(1) + ' s';

// ---------------------------------------------------------------------------------------------
// Arguments and tools.
function parseArgs(argv) {
  const a = { chromium: '/usr/bin/chromium' };
  for (let i = 0; i < argv.length; i++) {
    const m = /^--([\w-]+)(?:=(.*))?$/.exec(argv[i]);
    if (!m) throw new Error('unexpected argument ' + argv[i]);
    a[m[1]] = m[2] !== undefined ? m[2] : argv[++i];
  }
  for (const k of ['server', 'cli', 'data', 'playwright', 'out'])
    if (!a[k]) throw new Error('missing --' + k + ' (see the head of page_test.mjs)');
  return a;
}

const args = parseArgs(process.argv.slice(2));
fs.mkdirSync(args.out, { recursive: true });

const INSTALL_HINT =
  'install it with scripts/install-deps.sh (Debian chromium; playwright-core into tools/playwright ' +
  'by scripts/install-node-tools.sh)';

function loadPlaywright() {
  try {
    const req = createRequire(path.join(path.resolve(args.playwright), 'node_modules', 'x.js'));
    return req('playwright-core');
  } catch (e) {
    return null;
  }
}

// ---------------------------------------------------------------------------------------------
// Cleanup: the servers by their pid, the browser, on every exit path.
const children = [];
let browser = null;
let proxyServer = null;
function killChildren() {
  for (const c of children) {
    if (c.exitCode === null && c.signalCode === null) {
      try {
        c.kill('SIGKILL');
      } catch (e) {
        /* already gone */
      }
    }
  }
}
process.on('exit', killChildren);
for (const sig of ['SIGINT', 'SIGTERM', 'SIGHUP']) {
  process.on(sig, () => {
    console.log('FAIL - interrupted by ' + sig);
    killChildren();
    process.exit(1);
  });
}

async function finish(code) {
  clearTimeout(globalTimer);
  if (browser) {
    const b = browser;
    browser = null;
    await Promise.race([b.close().catch(() => {}), sleep(10_000)]);
  }
  if (proxyServer) proxyServer.close();
  killChildren();
  const summary = `${passes} passed, ${failures.length} failed (${secs()})`;
  if (failures.length) {
    console.log('\nFailures:');
    for (const f of failures) console.log('  - ' + f);
  }
  console.log(summary);
  process.exit(code !== undefined ? code : failures.length ? 1 : 0);
}

const globalTimer = setTimeout(() => {
  fail(`global deadline: the run took over ${GLOBAL_DEADLINE_MS / 1000} s`);
  finish(1);
}, GLOBAL_DEADLINE_MS);

process.on('unhandledRejection', (e) => {
  fail('unhandled rejection: ' + (e && e.stack ? e.stack : e));
  finish(1);
});

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// ---------------------------------------------------------------------------------------------
// The server.
function startServer(name, extra) {
  const log = path.join(args.out, name + '.log');
  const out = fs.openSync(log, 'w');
  const child = spawn(args.server, ['--bind', '127.0.0.1', '--port', '0', '--workers', '2', ...extra], {
    stdio: ['ignore', 'pipe', out],
  });
  children.push(child);
  return new Promise((resolve, reject) => {
    let buf = '';
    const timer = setTimeout(() => reject(new Error(name + ': no "listening" line in 20 s (see ' + log + ')')), 20_000);
    child.on('exit', (code, sig) => {
      clearTimeout(timer);
      reject(new Error(`${name} exited (${code ?? sig}) before listening (see ${log})`));
    });
    child.stdout.on('data', (d) => {
      fs.writeSync(out, d);
      buf += d.toString();
      let nl;
      while ((nl = buf.indexOf('\n')) >= 0) {
        const line = buf.slice(0, nl);
        buf = buf.slice(nl + 1);
        try {
          const j = JSON.parse(line);
          if (j.msg === 'listening') {
            clearTimeout(timer);
            resolve({ child, port: j.port, api: `http://127.0.0.1:${j.port}` });
          }
        } catch (e) {
          /* not JSON */
        }
      }
    });
  });
}

// Direct API calls of the test (not the page's), each with a deadline.
async function api(server, p, { method = 'GET', token = null, raw = false } = {}) {
  const headers = token ? { Authorization: 'Bearer ' + token } : {};
  const r = await fetch(server.api + p, { method, headers, signal: AbortSignal.timeout(30_000) });
  const body = Buffer.from(await r.arrayBuffer());
  if (raw) return { status: r.status, body, headers: r.headers };
  let json = null;
  try {
    json = JSON.parse(body.toString());
  } catch (e) {
    /* not JSON */
  }
  return { status: r.status, json, body };
}

// --ui-root: `/` and `/ui/*` from a folder, the rest forwarded to the server.
function startProxy(server, root, auth) {
  const types = { '.html': 'text/html', '.js': 'text/javascript', '.mjs': 'text/javascript', '.css': 'text/css',
    '.svg': 'image/svg+xml', '.json': 'application/json', '.wasm': 'application/wasm' };
  const srv = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://x');
    const three = path.join(root, 'node_modules', 'three');
    let file = null;
    let rewrite = false;
    // The URLs of docs/web.md, from the source tree.
    if (url.pathname === '/') file = path.join(root, 'index.html');
    else if (url.pathname === '/ui/options.schema.json') file = path.join(SOURCE_DIR, 'proto', 'schemas', 'options.schema.json');
    else if (url.pathname.startsWith('/ui/three/draco/')) file = path.join(three, 'examples/jsm/libs/draco/gltf', url.pathname.slice(16));
    else if (url.pathname.startsWith('/ui/three/addons/')) {
      file = path.join(three, 'examples/jsm', url.pathname.slice(17));
      rewrite = true;
    } else if (url.pathname.startsWith('/ui/three/')) file = path.join(three, 'build', url.pathname.slice(10));
    else if (url.pathname.startsWith('/ui/')) file = path.join(root, url.pathname.slice(4));
    if (file && url.pathname === '/ui/config.json' && !fs.existsSync(file)) {
      res.writeHead(200, { 'Content-Type': 'application/json' });
      res.end(JSON.stringify({ auth, version: 'ui-root', api: '/v1' }));
      return;
    }
    if (file && fs.existsSync(file) && fs.statSync(file).isFile()) {
      res.writeHead(200, { 'Content-Type': types[path.extname(file)] || 'application/octet-stream' });
      let body = fs.readFileSync(file);
      if (rewrite) body = body.toString().replace(/from\s+(['"])three\1/g, "from '/ui/three/three.module.js'");
      res.end(body);
      return;
    }
    const fwd = http.request({ host: '127.0.0.1', port: server.port, path: req.url, method: req.method, headers: req.headers },
      (r) => {
        res.writeHead(r.statusCode, r.headers);
        r.pipe(res);
      });
    fwd.on('error', () => res.destroy());
    req.pipe(fwd);
  });
  return new Promise((resolve) => srv.listen(0, '127.0.0.1', () => resolve(srv)));
}

async function pageBase(server, auth) {
  if (!args['ui-root']) return server.api;
  if (proxyServer) proxyServer.close();
  proxyServer = await startProxy(server, path.resolve(args['ui-root']), auth);
  return `http://127.0.0.1:${proxyServer.address().port}`;
}

// ---------------------------------------------------------------------------------------------
// What the page does wrong, per step: console errors, page errors, failed requests, responses of
// 400 and more; a step may expect some (a 401 before the token).
const problems = [];
let step = 'start';
let allowResponse = () => false; // (url, status) => expected
let reported = 0;

function watch(page, label) {
  page.on('console', (m) => {
    if (m.type() !== 'error') return;
    const loc = m.location();
    const text = m.text();
    // Chromium logs every response of 400 and more as "Failed to load resource"; an expected one
    // is no problem.
    const st = /status of (\d{3})/.exec(text);
    if (st && loc && loc.url && allowResponse(loc.url, Number(st[1]))) return;
    problems.push({ step, what: `[${label}] console error: ${text}${loc && loc.url ? ' (' + loc.url + ':' + loc.lineNumber + ')' : ''}` });
  });
  page.on('pageerror', (e) => problems.push({ step, what: `[${label}] page error: ${e.message}` }));
  page.on('requestfailed', (r) => {
    if (page.__closing) return;
    const f = r.failure();
    problems.push({ step, what: `[${label}] request failed: ${r.method()} ${r.url()}: ${f ? f.errorText : '?'}` });
  });
  page.on('response', (r) => {
    if (r.status() >= 400 && !allowResponse(r.url(), r.status()))
      problems.push({ step, what: `[${label}] ${r.status()} for ${r.request().method()} ${r.url()}` });
  });
  page.on('dialog', (d) => {
    note(`[${label}] dialog ${d.type()}: ${d.message()} (accepted)`);
    d.accept().catch(() => {});
  });
}

function checkClean(name) {
  const mine = problems.slice(reported);
  reported = problems.length;
  check(`${name}: no console errors, page errors, failed requests or error responses`, mine.length === 0,
    mine.map((p) => p.what).join('; '));
}

async function closePage(page) {
  page.__closing = true;
  await page.close().catch(() => {});
}

// ---------------------------------------------------------------------------------------------
// Reading the page.
// NAME.png: the viewport with `selector` scrolled to its top; NAME-full.png: the whole page.
async function shot(page, name, selector = null) {
  try {
    await page.evaluate((sel) => {
      const e = sel && document.querySelector(sel);
      if (e) {
        e.scrollIntoView({ block: 'start' });
        window.scrollBy(0, -48);
      }
      else window.scrollTo(0, 0);
    }, selector);
    await page.screenshot({ path: path.join(args.out, name + '.png'), timeout: 20_000 });
    await page.screenshot({ path: path.join(args.out, name + '-full.png'), fullPage: true, timeout: 20_000 });
  } catch (e) {
    fail(`screenshot ${name}: ${e.message.split('\n')[0]}`);
  }
}

// The job a POST /v1/jobs from the page made, and the page's response to it.
async function submit(page, files, options) {
  await page.setInputFiles('#file-input', files, { timeout: 10_000 });
  if (options !== undefined) await page.fill('#options-json', options, { timeout: 10_000 });
  const posted = page.waitForResponse((r) => r.request().method() === 'POST' && new URL(r.url()).pathname === '/v1/jobs',
    { timeout: 30_000 });
  await page.click('#submit', { timeout: 10_000 });
  const r = await posted;
  let job = null;
  try {
    job = await r.json();
  } catch (e) {
    /* not JSON */
  }
  return { status: r.status(), job };
}

// Waits until #job-status shows `id` in a final state, or `want`; returns the status seen.
async function waitStatus(page, id, want, ms) {
  try {
    const h = await page.waitForFunction(([id, want]) => {
      const e = document.querySelector('#job-status');
      if (!e || e.dataset.job !== id) return false;
      const s = e.dataset.status;
      return (s === want || ['succeeded', 'failed', 'canceled'].includes(s)) && s;
    }, [id, want], { timeout: ms, polling: 100 });
    return await h.jsonValue();
  } catch (e) {
    return page.evaluate(() => {
      const e = document.querySelector('#job-status');
      return e ? `timeout; data-job=${e.dataset.job} data-status=${e.dataset.status}` : 'timeout; no #job-status';
    }).catch(() => 'timeout');
  }
}

async function waitReady(page, id, ms) {
  try {
    await page.waitForFunction((id) => ['#canvas3d', '#canvasuv'].every((s) => {
      const c = document.querySelector(s);
      return c && c.dataset.ready === id;
    }), id, { timeout: ms, polling: 100 });
    return true;
  } catch (e) {
    return false;
  }
}

async function readyValues(page) {
  return page.evaluate(() => ['#canvas3d', '#canvasuv'].map((s) => {
    const c = document.querySelector(s);
    return c ? `${s} data-ready=${c.dataset.ready}` : `${s} missing`;
  }).join(', '));
}

// A canvas's pixels through a 2D canvas: luminance variance, and the colours other than the
// background with their pixel counts ("core": also the colour of the 4 neighbours).
async function canvasPixels(page, selector) {
  return page.evaluate(([selector, bg]) => {
    const c = document.querySelector(selector);
    if (!c || !c.width || !c.height) return { error: `${selector}: no canvas or zero size` };
    const t = document.createElement('canvas');
    t.width = c.width;
    t.height = c.height;
    const g = t.getContext('2d', { willReadFrequently: true });
    g.drawImage(c, 0, 0);
    const d = g.getImageData(0, 0, t.width, t.height).data;
    const w = t.width, h = t.height, n = w * h;
    let sum = 0, sum2 = 0;
    const colours = new Map(), core = new Map();
    let background = 0;
    const at = (i) => (d[4 * i] << 16) | (d[4 * i + 1] << 8) | d[4 * i + 2];
    const bgKey = (bg[0] << 16) | (bg[1] << 8) | bg[2];
    for (let i = 0; i < n; i++) {
      const y = 0.2126 * d[4 * i] + 0.7152 * d[4 * i + 1] + 0.0722 * d[4 * i + 2];
      sum += y;
      sum2 += y * y;
      const k = at(i);
      if (k === bgKey) {
        background++;
        continue;
      }
      colours.set(k, (colours.get(k) || 0) + 1);
      const x = i % w, yy = (i / w) | 0;
      if (x > 0 && x < w - 1 && yy > 0 && yy < h - 1 && at(i - 1) === k && at(i + 1) === k && at(i - w) === k && at(i + w) === k)
        core.set(k, (core.get(k) || 0) + 1);
    }
    const mean = sum / n;
    const list = [...colours.entries()].map(([k, v]) => [[k >> 16, (k >> 8) & 255, k & 255], v, core.get(k) || 0]);
    return { width: w, height: h, variance: sum2 / n - mean * mean, background, list };
  }, [selector, BG]);
}

// The colours of a canvas, those within COLOUR_TOLERANCE a channel of a more frequent one merged
// into it, the background rgb(32,32,36) and what is within the tolerance of it left out. 0: the
// page draws the UV fills without antialiasing or colour conversion, and uv.png's chart colours
// (7 bits a channel) of two charts may differ by 1 in each channel.
const COLOUR_TOLERANCE = 0;
function colourClusters(list) {
  const near = (a, b) => a.every((x, i) => Math.abs(x - b[i]) <= COLOUR_TOLERANCE);
  const clusters = [];
  for (const [rgb, count, core] of [...list].sort((a, b) => b[1] - a[1])) {
    if (near(rgb, BG)) continue;
    const c = clusters.find((k) => near(k.rgb, rgb));
    if (c) {
      c.count += count;
      c.core += core;
    } else clusters.push({ rgb, count, core });
  }
  const describe = (k) => `rgb(${k.rgb.join(',')})x${k.count}`;
  return { n: clusters.length, withCore: clusters.filter((k) => k.core > 0).length, exact: list.length,
    top: clusters.slice(0, 6).map(describe).join(' '), rare: clusters.slice(-4).map(describe).join(' ') };
}

// Reads the UV canvas until two reads 150 ms apart agree (a redraw after a control changed).
async function stableUv(page) {
  let last = null;
  const deadline = Date.now() + 5_000;
  for (;;) {
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const p = await canvasPixels(page, '#canvasuv');
    if (last && JSON.stringify(last) === JSON.stringify(p)) return p;
    if (Date.now() > deadline) return p;
    last = p;
    await sleep(150);
  }
}

// What the UV view can show, from the job's OBJ result (?format=obj) and its stats: one layout per
// glTF mesh (the parameterized primitives in order, their faces summed; else one layout), each
// with its charts (triangles sharing a corner of the same position and UV, as the stats count
// them: glTF splits vertices at hard edges, the layout does not) and how many of them are large
// enough that they must cover a pixel of a `side`-pixel view of [0,1]^2 (a layout outside it
// fitted into it, as uv.png does): at least MIN_CHART_PX square pixels with the unit square
// spanning no more than 1/VIEW_MARGIN of the view's shorter side. The page may show the whole
// or one mesh's layout; it must show between `sure` and `charts` colours.
const MIN_CHART_PX = 8;
const VIEW_MARGIN = 0.8;
function uvLayouts(objText, stats, side) {
  const v = [], vt = [], tris = [];
  for (const line of objText.split('\n')) {
    if (line.startsWith('v ')) v.push(line.slice(2).trim());
    else if (line.startsWith('vt ')) vt.push(line.slice(3).trim().split(/\s+/).map(Number));
    else if (line.startsWith('f ')) {
      const c = line.slice(2).trim().split(/\s+/).map((x) => x.split('/').map((n) => parseInt(n, 10) - 1));
      for (let i = 1; i + 1 < c.length; i++) tris.push([c[0], c[i], c[i + 1]]);
    }
  }
  let groups = [tris.length];
  if (stats && Array.isArray(stats.meshes)) {
    const g = stats.meshes.map((m) => (m.primitives || []).reduce((n, p) => n + (p.status === 'parameterized' && p.stats ? p.stats.faces : 0), 0))
      .filter((n) => n > 0);
    if (g.length > 1 && g.reduce((a, b) => a + b, 0) === tris.length) groups = g;
  }
  const layouts = [];
  let start = 0;
  for (const count of groups) {
    const mine = tris.slice(start, start + count);
    start += count;
    const ids = new Map(), parent = [];
    const id = (c) => {
      const k = v[c[0]] + '|' + (c.length > 1 && vt[c[1]] ? vt[c[1]].join(' ') : '');
      if (!ids.has(k)) {
        ids.set(k, parent.length);
        parent.push(parent.length);
      }
      return ids.get(k);
    };
    const find = (x) => {
      while (parent[x] !== x) x = parent[x] = parent[parent[x]];
      return x;
    };
    const corners = mine.map((t) => t.map(id));
    for (const [a, b, c] of corners) {
      parent[find(b)] = find(a);
      parent[find(c)] = find(a);
    }
    let lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    for (const t of mine) for (const c of t) {
      const uv = vt[c[1]] || [0, 0];
      for (let k = 0; k < 2; k++) {
        lo[k] = Math.min(lo[k], uv[k]);
        hi[k] = Math.max(hi[k], uv[k]);
      }
    }
    const inside = lo[0] >= 0 && lo[1] >= 0 && hi[0] <= 1 && hi[1] <= 1;
    const fit = inside ? 1 : 1 / Math.max(hi[0] - lo[0], hi[1] - lo[1]);
    const area = new Map();
    mine.forEach((t, i) => {
      const [a, b, c] = t.map((k) => vt[k[1]] || [0, 0]);
      const A = Math.abs((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])) / 2;
      const r = find(corners[i][0]);
      area.set(r, (area.get(r) || 0) + A);
    });
    const px = (fit * side * VIEW_MARGIN) ** 2;
    layouts.push({ charts: area.size, sure: [...area.values()].filter((A) => A * px >= MIN_CHART_PX).length });
  }
  return layouts;
}

function sameNumber(a, b) {
  if (a === b) return true;
  if (typeof a !== 'number' || typeof b !== 'number' || !isFinite(a) || !isFinite(b)) return false;
  return Math.abs(a - b) <= 1e-12 * Math.max(Math.abs(a), Math.abs(b));
}

function lookup(obj, key) {
  if (obj && Object.prototype.hasOwnProperty.call(obj, key)) return { found: true, value: obj[key] };
  let v = obj;
  for (const part of key.split('.')) {
    if (v === null || typeof v !== 'object' || !Object.prototype.hasOwnProperty.call(v, part)) return { found: false };
    v = v[part];
  }
  return { found: true, value: v };
}

// Compares `[key, raw data-value]` pairs with an object of the stats; returns the mismatches.
function compareValues(pairs, stats) {
  const bad = [];
  for (const [key, raw] of pairs) {
    const want = lookup(stats, key);
    if (!want.found) {
      bad.push(`${key}: not in the stats`);
      continue;
    }
    if (raw === null) {
      bad.push(`${key}: no data-value`);
      continue;
    }
    let got;
    try {
      got = JSON.parse(raw);
    } catch (e) {
      got = raw;
    }
    const equal = typeof want.value === 'number' ? sameNumber(got, want.value)
      : typeof want.value === 'string' ? got === want.value || raw === want.value
      : JSON.stringify(got) === JSON.stringify(want.value);
    if (!equal) bad.push(`${key}: page ${raw}, stats ${JSON.stringify(want.value)}`);
  }
  return bad;
}

// ---------------------------------------------------------------------------------------------
// One upload, end to end (step 1; step 3's with a token).
async function uploadAndCheck(ctx, page, server, c) {
  const { label, files, token } = c;
  const t = Date.now();
  const sub = await submit(page, files);
  if (!check(`${label}: POST /v1/jobs from the page accepted`, sub.status === 202 && sub.job && sub.job.id,
    `status ${sub.status}`)) return null;
  const id = sub.job.id;
  const st = await waitStatus(page, id, 'succeeded', 90_000);
  if (!check(`${label}: #job-status[data-status=succeeded][data-job=${id}]`, st === 'succeeded', `saw ${st}`)) return id;
  const ready = await waitReady(page, id, 60_000);
  check(`${label}: #canvas3d and #canvasuv data-ready = the job`, ready, ready ? '' : await readyValues(page));
  note(`${label}: ${id} succeeded and drawn in ${((Date.now() - t) / 1000).toFixed(1)} s`);

  const stats = (await api(server, `/v1/jobs/${id}/stats`, { token })).json || {};

  const p3 = await canvasPixels(page, '#canvas3d');
  check(`${label}: #canvas3d not blank (luminance variance ${p3.variance !== undefined ? p3.variance.toFixed(1) : '?'} > 20)`,
    !p3.error && p3.variance > 20, p3.error || JSON.stringify(p3));

  // The UV view in chart colours, fills alone.
  try {
    await page.selectOption('#uv-color', 'chart', { timeout: 5_000 });
    await page.setChecked('#uv-overlays', false, { timeout: 5_000 });
  } catch (e) {
    fail(`${label}: #uv-color = chart and #uv-overlays unchecked: ${e.message.split('\n')[0]}`);
  }
  const puv = await stableUv(page);
  const charts = typeof stats.charts === 'number' ? stats.charts : 1;
  const cl = puv.error ? null : colourClusters(puv.list);
  const objRes = await api(server, `/v1/jobs/${id}/result?format=obj`, { token, raw: true });
  const layouts = objRes.status === 200 && !puv.error ? uvLayouts(objRes.body.toString(), stats, Math.min(puv.width, puv.height)) : [];
  const total = { charts: layouts.reduce((n, l) => n + l.charts, 0), sure: layouts.reduce((n, l) => n + l.sure, 0) };
  check(`${label}: the stats' charts (${stats.charts ?? 'absent: 1'}) = the charts of the OBJ result (${total.charts}${layouts.length > 1 ? ' = ' + layouts.map((l) => l.charts).join(' + ') + ' per glTF mesh' : ''})`,
    total.charts === charts, `OBJ result ${objRes.status}`);
  const range = (l) => (l.sure === l.charts ? `${l.charts}` : `${l.sure}..${l.charts}`);
  const uvCheck = (what, p, l) => {
    const c = p.error ? null : colourClusters(p.list);
    check(`${label}: #canvasuv (${what}) in chart colours without overlays shows ${c ? c.n : '?'} colour(s) on rgb(32,32,36), ` +
      `${range(l)} expected (charts covering at least ${MIN_CHART_PX} px must show)`,
      c && c.n >= l.sure && c.n <= l.charts,
      p.error || `${c.n} colours (${c.exact} exact values, ${c.withCore} with a pixel whose 4 neighbours match), ` +
      `${p.background} background pixels of ${p.width}x${p.height}; most: ${c.top}; least: ${c.rare}`);
  };
  // Several parameterized glTF meshes: #uv-mesh picks the one whose layout is drawn (docs/web.md);
  // each is checked against its own charts.
  const meshStats = (stats.meshes || []).filter((m) => m.stats && (m.primitives || []).some((q) => q.status === 'parameterized'));
  const options = await page.$$eval('#uv-mesh option', (os) => os.map((o) => o.value)).catch(() => []);
  if (layouts.length > 1) {
    const values = options.filter((o) => Number(o) >= 0);
    check(`${label}: #uv-mesh offers the ${layouts.length} parameterized glTF meshes`, values.length === layouts.length,
      `options: ${options.join(', ') || 'none'}`);
    for (const vstr of values) {
      const g = Number(vstr);
      if (!layouts[g]) continue;
      await page.selectOption('#uv-mesh', vstr, { timeout: 5_000 });
      if (meshStats[g]) check(`${label}: glTF mesh ${g}: stats.meshes[].stats.charts (${meshStats[g].stats.charts}) = its charts in the OBJ result (${layouts[g].charts})`,
        meshStats[g].stats.charts === layouts[g].charts);
      uvCheck(`#uv-mesh=${g}`, await stableUv(page), layouts[g]);
    }
    if (values.length) await page.selectOption('#uv-mesh', values[0], { timeout: 5_000 });
  } else {
    uvCheck('the whole layout', puv, total);
  }

  // #stats and #chart-stats against GET /v1/jobs/{id}/stats.
  const shown = await page.evaluate(() => {
    const rows = [...document.querySelectorAll('#stats tr[data-key]')].map((tr) => {
      const td = tr.querySelector('td[data-value]');
      return [tr.dataset.key, td ? td.getAttribute('data-value') : null];
    });
    const charts = [...document.querySelectorAll('#chart-stats tr[data-chart]')].map((tr) => [tr.dataset.chart,
      [...tr.querySelectorAll('td[data-key]')].map((td) => [td.dataset.key, td.getAttribute('data-value')])]);
    return { rows, charts };
  });
  const bad = compareValues(shown.rows, stats);
  check(`${label}: #stats (${shown.rows.length} keys) equal GET /v1/jobs/{id}/stats`, shown.rows.length > 0 && bad.length === 0,
    shown.rows.length === 0 ? 'no #stats tr[data-key] td[data-value]' : bad.join('; '));
  if (Array.isArray(stats.chart_stats)) {
    // The j-th row of data-chart k is the j-th entry of chart k (a glTF with several meshes
    // numbers each mesh's charts from 0).
    const badc = [];
    const seen = new Map();
    for (const [k, cells] of shown.charts) {
      const j = seen.get(k) || 0;
      seen.set(k, j + 1);
      const cs = stats.chart_stats.filter((s) => String(s.chart) === k)[j];
      if (!cs) badc.push(`chart ${k} (row ${j + 1} of that number): not in the stats`);
      else badc.push(...compareValues(cells, cs).map((b) => `chart ${k}${j ? ' (row ' + (j + 1) + ')' : ''} ${b}`));
    }
    const cells = shown.charts.reduce((n, [, c]) => n + c.length, 0);
    check(`${label}: #chart-stats (${shown.charts.length} charts, ${cells} cells) equal the stats' chart_stats (${stats.chart_stats.length})`,
      shown.charts.length > 0 && cells > 0 && badc.length === 0,
      shown.charts.length === 0 ? 'no #chart-stats tr[data-chart]' : badc.slice(0, 8).join('; '));
  }
  await shot(page, label, '#canvas3d');

  // Every download link: the download's bytes = GET /v1/jobs/{id}/result?format=F.
  // One link a result format: those the job says (result.formats), else the four of
  // docs/http-api.md for these inputs.
  const formats = await page.$$eval('#downloads a[data-format]', (as) => as.map((a) => a.dataset.format));
  const jobNow = (await api(server, `/v1/jobs/${id}`, { token })).json || {};
  const want = (jobNow.result && jobNow.result.formats) || ['glb', 'gltf', 'obj', 'ply'];
  check(`${label}: #downloads a[data-format] for each of ${want.join(', ')}`,
    want.every((f) => formats.includes(f)) && formats.every((f) => want.includes(f)) && new Set(formats).size === formats.length,
    `links: ${formats.join(', ') || 'none'}`);
  for (const f of c.downloadFormats ? formats.filter((x) => c.downloadFormats.includes(x)) : formats) {
    try {
      const [dl] = await Promise.all([
        page.waitForEvent('download', { timeout: 30_000 }),
        page.click(`#downloads a[data-format="${f}"]`, { timeout: 10_000 }),
      ]);
      const file = await dl.path();
      const got = fs.readFileSync(file);
      const direct = await api(server, `/v1/jobs/${id}/result?format=${f}`, { token, raw: true });
      check(`${label}: download ${f} (${dl.suggestedFilename()}, ${got.length} bytes) = GET result?format=${f}`,
        direct.status === 200 && got.equals(direct.body),
        `direct ${direct.status}, ${direct.body.length} bytes`);
      if (c.cliCheck && f === c.cliCheck.format) {
        const out = path.join(fs.mkdtempSync(path.join(os.tmpdir(), 'unfold-web-')), 'out.' + f);
        const r = spawnSync(args.cli, [c.cliCheck.input, '-o', out], { timeout: 60_000 });
        check(`${label}: download ${f} = unfold ${path.basename(c.cliCheck.input)} -o out.${f}`,
          r.status === 0 && fs.existsSync(out) && got.equals(fs.readFileSync(out)), `unfold exit ${r.status}`);
        fs.rmSync(path.dirname(out), { recursive: true, force: true });
      }
    } catch (e) {
      fail(`${label}: download ${f}: ${e.message.split('\n')[0]}`);
    }
  }
  return id;
}

async function newPage(ctx, base, label, viewport = { width: 1280, height: 800 }) {
  const page = await ctx.newPage();
  await page.setViewportSize(viewport);
  watch(page, label);
  await page.goto(base + '/', { waitUntil: 'load', timeout: 30_000 });
  return page;
}

// ---------------------------------------------------------------------------------------------
async function main() {
  const pw = loadPlaywright();
  if (!check('playwright-core found in ' + args.playwright, pw !== null, 'not installed: ' + INSTALL_HINT)) return;
  if (!check('chromium found at ' + args.chromium, fs.existsSync(args.chromium), 'not installed: ' + INSTALL_HINT)) return;
  for (const [k, p] of [['server', args.server], ['cli', args.cli], ['data', args.data]])
    if (!check(`--${k} ${p} exists`, fs.existsSync(p))) return;
  const data = (p) => path.join(args.data, p);

  // WebGL without a GPU: ANGLE on SwiftShader (software Vulkan), asked for explicitly rather
  // than left to Chromium's automatic fallback.
  const flags = ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--ignore-gpu-blocklist', '--no-sandbox'];
  browser = await pw.chromium.launch({ executablePath: args.chromium, headless: true, args: flags, timeout: 30_000 });
  note(`${args.chromium} ${browser.version()} with ${flags.join(' ')} (${secs()})`);

  // ---- Steps 1, 2, 4: the server without a token.
  step = 'server';
  const s1 = await startServer('server-open', []);
  const base1 = await pageBase(s1, 'none');
  note(`unfold-server on port ${s1.port}${args['ui-root'] ? ', page from ' + args['ui-root'] + ' at ' + base1 : ''}`);
  const ctx1 = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  ctx1.setDefaultTimeout(15_000);
  step = 'load';
  const page = await newPage(ctx1, base1, 'main');
  const gl = await page.evaluate(() => {
    const c = document.createElement('canvas');
    const g = c.getContext('webgl2') || c.getContext('webgl');
    if (!g) return null;
    const e = g.getExtension('WEBGL_debug_renderer_info');
    return e ? g.getParameter(e.UNMASKED_RENDERER_WEBGL) : g.getParameter(g.RENDERER);
  });
  check('WebGL in headless Chromium', gl !== null, 'no WebGL context');
  if (gl) note('WebGL renderer: ' + gl);
  const authHidden = await page.evaluate(() => {
    const a = document.querySelector('#auth');
    return a ? a.hidden || getComputedStyle(a).display === 'none' : 'missing';
  });
  check('no token: #auth hidden', authHidden === true || authHidden === 'missing', `#auth ${authHidden}`);
  checkClean('page load');

  const meshes = [
    { label: '1-disc-face', files: [data('disk/face.obj')] },
    { label: '1-atlas-spot', files: [data('closed/spot.obj')],
      cliCheck: { input: data('closed/spot.obj'), format: 'obj' } },
    { label: '1-draco-box-glb', files: [data('gltf/Box/glTF-Draco-Binary/Box_Draco.glb')] },
    { label: '1-draco-truck-gltf', files: ['CesiumMilkTruck.gltf', '0.bin', 'CesiumMilkTruck.png']
      .map((f) => data('gltf/CesiumMilkTruck/glTF-Draco/' + f)) },
  ];
  const ids = [];
  for (const m of meshes) {
    step = m.label;
    const id = await uploadAndCheck(ctx1, page, s1, m);
    if (id) ids.push([m.label, id]);
    checkClean(m.label);
  }

  step = '1-jobs-list';
  const listed = await page.evaluate(() => [...document.querySelectorAll('#jobs-list li[data-job]')].map((li) => {
    const a = li.querySelector('a');
    return [li.dataset.job, a ? a.getAttribute('href') : null];
  }));
  for (const [label, id] of ids) {
    const e = listed.find(([j]) => j === id);
    check(`#jobs-list li[data-job=${id}] a links to #job=${id} (${label})`, e && e[1] && e[1].endsWith('#job=' + id),
      e ? `href ${e[1]}` : `listed: ${listed.map(([j]) => j).join(', ') || 'none'}`);
  }
  for (const [label, id] of ids) {
    const p = await newPage(ctx1, base1, 'deep-link').catch((e) => null);
    if (!p) {
      fail(`/#job=${id}: page did not open`);
      continue;
    }
    await p.goto(`${base1}/#job=${id}`, { waitUntil: 'load', timeout: 30_000 });
    const st = await waitStatus(p, id, 'succeeded', 30_000);
    const ready = st === 'succeeded' && (await waitReady(p, id, 60_000));
    check(`/#job=${id} in a new page shows ${label}: succeeded, canvases ready`, st === 'succeeded' && ready,
      st !== 'succeeded' ? `saw ${st}` : await readyValues(p));
    await closePage(p);
  }
  checkClean('1-jobs-list and /#job=<id>');

  // ---- Step 2: a long job canceled from the page.
  step = '2-cancel';
  {
    const t = Date.now();
    const sub = await submit(page, [data('disk/face.obj')], LONG_OPTIONS);
    if (check('2-cancel: long job accepted (' + LONG_OPTIONS + ')', sub.status === 202 && sub.job && sub.job.id, `status ${sub.status}`)) {
      const id = sub.job.id;
      const st = await waitStatus(page, id, 'running', 30_000);
      let j = null;
      const deadline = Date.now() + 20_000;
      while (Date.now() < deadline) {
        j = (await api(s1, `/v1/jobs/${id}`)).json;
        if (!j || j.status !== 'running' || (j.progress && j.progress.iteration >= 20)) break;
        await sleep(100);
      }
      const it = j && j.progress ? j.progress.iteration : -1;
      check(`2-cancel: the job is running in the page and solving (iteration ${it} of 100000) before #cancel`,
        st === 'running' && j && j.status === 'running' && it >= 1, `page ${st}, API ${j && j.status}`);
      await shot(page, '2-running', '#job-status');
      await page.click('#cancel', { timeout: 10_000 });
      const tc = Date.now();
      const end = await waitStatus(page, id, 'canceled', 30_000);
      check(`2-cancel: #job-status[data-status=canceled] (${((Date.now() - tc) / 1000).toFixed(1)} s after #cancel)`,
        end === 'canceled', `saw ${end}`);
      const after = (await api(s1, `/v1/jobs/${id}`)).json;
      check('2-cancel: GET /v1/jobs/{id} says canceled', after && after.status === 'canceled',
        after ? `status ${after.status}, iteration ${after.progress && after.progress.iteration}` : 'no job');
      await shot(page, '2-canceled', '#job-status');
      note(`2-cancel: ${((Date.now() - t) / 1000).toFixed(1)} s`);
    }
  }
  checkClean('2-cancel');

  // ---- Step 4's narrow viewport, on the canceled job's page.
  // A succeeded job (the atlas) at 600x900.
  step = '4-narrow';
  await page.setViewportSize({ width: 600, height: 900 });
  const atlas = ids.find(([l]) => l === '1-atlas-spot');
  if (atlas) {
    await page.goto(`${base1}/#job=${atlas[1]}`, { waitUntil: 'load', timeout: 30_000 });
    const st = await waitStatus(page, atlas[1], 'succeeded', 30_000);
    const ready = st === 'succeeded' && (await waitReady(page, atlas[1], 60_000));
    await sleep(300);
    const p3 = await canvasPixels(page, '#canvas3d');
    check(`4-narrow: at 600x900 /#job=${atlas[1]} is drawn and #canvas3d not blank`, ready && !p3.error && p3.variance > 20,
      ready ? p3.error || `variance ${p3.variance}` : `saw ${st}; ${await readyValues(page)}`);
  }
  await shot(page, '4-narrow-600x900', '#canvas3d');
  const overflow = await page.evaluate(() => document.documentElement.scrollWidth);
  check('4-narrow: nothing wider than a 600 px viewport (no horizontal scrolling)', overflow <= 600,
        `document scrollWidth ${overflow}`);
  checkClean('4-narrow');
  await closePage(page);
  await ctx1.close();

  // ---- Step 3: the server with --token.
  step = '3-token';
  // With --cors-origins too: the page is same-origin, and CORS for other origins must not get
  // in its way.
  const s2 = await startServer('server-token', ['--token', TOKEN, '--cors-origins', 'https://pipeline.example']);
  const base2 = await pageBase(s2, 'bearer');
  const ctx2 = await browser.newContext({ viewport: { width: 1280, height: 800 }, acceptDownloads: true });
  ctx2.setDefaultTimeout(15_000);
  // Until the right token is in, the API's 401s are what the page is expected to meet.
  allowResponse = (url, status) => status === 401 && new URL(url).pathname.startsWith('/v1/');
  const tp = await newPage(ctx2, base2, 'token');
  let authShown = false;
  try {
    await tp.waitForSelector('#auth', { state: 'visible', timeout: 15_000 });
    authShown = true;
  } catch (e) {
    /* reported below */
  }
  check('3-token: #auth visible when the server has --token', authShown,
    await tp.evaluate(() => { const a = document.querySelector('#auth'); return a ? `#auth hidden=${a.hidden}` : 'no #auth'; }));
  await shot(tp, '3-token-prompt');
  const jobsNow = async () => ((await api(s2, '/v1/jobs', { token: TOKEN })).json || { jobs: [] }).jobs.length;

  // No job before the token: #submit disabled, or a 401 shown in #error.
  const disabled = await tp.evaluate(() => { const b = document.querySelector('#submit'); return !b || b.disabled || b.closest('fieldset[disabled]') !== null; });
  if (disabled) {
    ok('3-token: #submit disabled before the token');
  } else {
    await tp.setInputFiles('#file-input', [data('gltf/Box/glTF-Draco-Binary/Box_Draco.glb')]);
    await tp.click('#submit', { timeout: 10_000 });
    const shownErr = await tp.waitForSelector('#error[data-status="401"]', { timeout: 10_000 }).then(() => true, () => false);
    check('3-token: submitting before the token shows #error[data-status=401]', shownErr,
      await tp.evaluate(() => { const e = document.querySelector('#error'); return e ? `#error data-status=${e.dataset.status} "${e.textContent.trim().slice(0, 120)}"` : 'no #error'; }));
  }
  check('3-token: no job made before the token', (await jobsNow()) === 0);

  // A wrong token: refused. The page checks it (a 401 from the API) and keeps #auth shown, and
  // either keeps #submit disabled or, when it lets one try, shows the 401 in #error; no job.
  const checked = tp.waitForResponse((r) => r.status() === 401 && new URL(r.url()).pathname.startsWith('/v1/'), { timeout: 10_000 })
    .then(() => true, () => false);
  await tp.fill('#token', 'wrong-' + TOKEN);
  await tp.click('#token-save');
  const saw401 = await checked;
  await sleep(300);
  const after = await tp.evaluate(() => {
    const a = document.querySelector('#auth'), b = document.querySelector('#submit'), e = document.querySelector('#error');
    return { asks: Boolean(a && !a.hidden && getComputedStyle(a).display !== 'none'), disabled: !b || b.disabled,
      error: e ? e.dataset.status || null : null, text: a ? a.textContent.replace(/\s+/g, ' ').trim().slice(0, 160) : '' };
  });
  let refusedBy = after.disabled ? '#submit disabled' : after.error === '401' ? '#error[data-status=401]' : null;
  if (!refusedBy && after.asks) {
    await tp.setInputFiles('#file-input', [data('gltf/Box/glTF-Draco-Binary/Box_Draco.glb')]);
    await tp.click('#submit', { timeout: 10_000 });
    if (await tp.waitForSelector('#error[data-status="401"]', { timeout: 10_000 }).then(() => true, () => false))
      refusedBy = 'a submit shows #error[data-status=401]';
  }
  check(`3-token: a wrong token is refused (the API's 401 seen, #auth still shown, ${refusedBy || 'neither #submit disabled nor #error 401'})`,
    saw401 && after.asks && refusedBy, `401 from the API: ${saw401}, #auth shown: ${after.asks}, #submit disabled: ${after.disabled}, #error data-status=${after.error}`);
  note(`3-token: #auth after the wrong token: "${after.text}"`);
  check('3-token: no job made with the wrong token', (await jobsNow()) === 0);
  await shot(tp, '3-token-wrong');
  checkClean('3-token before the right token');

  // The right token: #auth goes, one upload end to end, a download through the token.
  await tp.fill('#token', TOKEN);
  await tp.click('#token-save');
  const gone = await tp.waitForSelector('#auth', { state: 'hidden', timeout: 15_000 }).then(() => true, () => false);
  check('3-token: #auth hidden once the right token is saved', gone);
  const kept = await tp.evaluate((t) => Object.keys(sessionStorage).some((k) => sessionStorage.getItem(k).includes(t)), TOKEN);
  check('3-token: the token is kept in sessionStorage', kept);
  // From here on a 401 is a problem again (an #error left from the wrong token is not).
  allowResponse = () => false;
  step = '3-token-upload';
  await uploadAndCheck(ctx2, tp, s2, { label: '3-token-box-glb', files: [data('gltf/Box/glTF-Draco-Binary/Box_Draco.glb')],
    token: TOKEN, downloadFormats: ['glb'] });
  const noAuth = await api(s2, '/v1/jobs');
  check('3-token: the API itself still refuses a request without the token (401)', noAuth.status === 401, `status ${noAuth.status}`);
  checkClean('3-token with the right token');
  await closePage(tp);
  await ctx2.close();
}

main().then(() => finish(), (e) => {
  fail('exception: ' + (e && e.stack ? e.stack.split('\n').slice(0, 4).join(' | ') : e));
  finish(1);
});
