// The page: choose a mesh and options, submit a job, follow it over server-sent events, then show
// the result in 3D and in UV space with its stats and downloads. Every API call goes through
// api(), which adds the bearer token (kept in sessionStorage: this tab only) in the
// Authorization header; nothing the page fetches carries a token in its URL.
import { OptionsForm } from '/ui/options-form.js';
import { ModelView, UvView, loadAsset } from '/ui/views.js';
import { drawLegend } from '/ui/colors.js';

const $ = (sel) => document.querySelector(sel);
const TOKEN_KEY = 'unfold.token';
const FINAL = new Set(['succeeded', 'failed', 'canceled']);
const MESH_EXTENSIONS = ['gltf', 'glb', 'obj', 'off', 'ply', 'vox', 'vol'];

const state = {
  config: null,
  authNeeded: false,
  authOk: false,
  files: [],
  job: null,           // the job shown (its last JSON)
  stream: null,        // AbortController of its event stream
  energy: [],          // [{iteration, energy}] of the job shown
  mesh: null,          // the worker's arrays of the result shown
  loadSeq: 0,          // bumps when another job is opened (late answers are dropped)
};

// ---- API ------------------------------------------------------------------------------------

function authHeaders() {
  const token = sessionStorage.getItem(TOKEN_KEY);
  return token ? { Authorization: 'Bearer ' + token } : {};
}

async function api(path, options = {}) {
  const res = await fetch(path, { ...options, headers: { ...authHeaders(), ...(options.headers || {}) } });
  if (res.status === 401 && state.authNeeded) {
    state.authOk = false;
    showAuth('The server refused the token: enter it again.');
  }
  return res;
}

// A problem+json answer (or any error answer) as a message.
async function problemOf(res) {
  try {
    const p = await res.json();
    return { status: res.status, message: [p.title, p.detail].filter(Boolean).join(': ') || res.statusText, problem: p };
  } catch (e) {
    return { status: res.status, message: `${res.status} ${res.statusText}` };
  }
}

function showError(message, status) {
  const e = $('#error');
  e.textContent = message || '';
  e.hidden = !message;
  if (status) e.dataset.status = String(status);
  else delete e.dataset.status;
}

// ---- token ----------------------------------------------------------------------------------

function showAuth(message) {
  $('#auth').hidden = false;
  $('#auth-message').textContent = message || 'This server needs a bearer token.';
  updateSubmit();
}

async function saveToken(event) {
  event.preventDefault();
  const token = $('#token').value.trim();
  if (!token) return;
  sessionStorage.setItem(TOKEN_KEY, token);
  if (await checkAuth()) await afterAuth();
}

// With a token set, one call tells whether it is taken.
async function checkAuth() {
  if (!state.authNeeded) {
    state.authOk = true;
    return true;
  }
  if (!sessionStorage.getItem(TOKEN_KEY)) {
    showAuth();
    return false;
  }
  const res = await fetch('/v1/capabilities', { headers: authHeaders() });
  state.authOk = res.ok;
  if (res.ok) {
    $('#auth').hidden = true;
    $('#token').value = '';
    showError(null);
  } else {
    sessionStorage.removeItem(TOKEN_KEY);
    showAuth(res.status === 401 ? 'That token was refused.' : `The server answered ${res.status}.`);
  }
  updateSubmit();
  return res.ok;
}

// ---- input ----------------------------------------------------------------------------------

const extensionOf = (name) => (name.includes('.') ? name.split('.').pop().toLowerCase() : '');

function setFiles(list) {
  state.files = Array.from(list);
  const ul = $('#file-list');
  ul.replaceChildren();
  const main = mainFile();
  for (const f of state.files) {
    const li = document.createElement('li');
    li.textContent = `${f.name} (${formatBytes(f.size)})${f === main ? ' — mesh' : ''}`;
    ul.append(li);
  }
  if (state.files.length && !main) showError('None of these files is a mesh (' + MESH_EXTENSIONS.join(', ') + ').');
  else showError(null);
  updateSubmit();
}

// The mesh among the files: a .gltf / .glb first, else the first mesh extension.
function mainFile() {
  const byExt = (exts) => state.files.find((f) => exts.includes(extensionOf(f.name)));
  return byExt(['gltf', 'glb']) || byExt(MESH_EXTENSIONS);
}

function updateSubmit() {
  const ready = mainFile() !== undefined && (!state.authNeeded || state.authOk);
  $('#submit').disabled = !ready;
}

async function submit(event) {
  event.preventDefault();
  const main = mainFile();
  if (!main) return;
  const form = new FormData();
  form.append('mesh', main, main.name);
  for (const f of state.files) if (f !== main) form.append('resource', f, f.name);
  const options = state.options ? state.options.text() : '';
  if (options) form.append('options', options);
  $('#submit').disabled = true;
  showError(null);
  try {
    const res = await api('/v1/jobs', { method: 'POST', body: form });
    if (res.status !== 202 && res.status !== 200) {
      const p = await problemOf(res);
      showError(p.message, p.status);
      return;
    }
    const job = await res.json();
    location.hash = 'job=' + job.id;  // openJob via hashchange
    $('#job-panel').hidden = false;
    $('#job-panel').scrollIntoView({ block: 'nearest', behavior: 'smooth' });
    refreshJobs();
  } catch (e) {
    showError('Upload failed: ' + e.message);
  } finally {
    updateSubmit();
  }
}

// ---- a job ----------------------------------------------------------------------------------

function jobFromHash() {
  const m = /^#job=([A-Za-z0-9_-]{1,64})$/.exec(location.hash);
  return m ? m[1] : null;
}

async function openJob(id) {
  if (state.stream) state.stream.abort();
  state.stream = null;
  const seq = ++state.loadSeq;
  state.job = null;
  state.energy = [];
  clearResult();
  const res = await api('/v1/jobs/' + id);
  if (seq !== state.loadSeq) return;
  if (!res.ok) {
    const p = await problemOf(res);
    showError(`Job ${id}: ${p.message}`, p.status);
    return;
  }
  const job = await res.json();
  renderJob(job);
  if (FINAL.has(job.status)) finished(job, seq);
  else follow(job.id, seq);
}

// The job's server-sent events, read with fetch so that the token goes in a header. A dropped
// stream is opened again (from the last event id) until the job is final.
async function follow(id, seq) {
  let lastId = '';
  for (let attempt = 0; attempt < 30 && seq === state.loadSeq; ++attempt) {
    const abort = new AbortController();
    state.stream = abort;
    try {
      const headers = { Accept: 'text/event-stream' };
      if (lastId) headers['Last-Event-ID'] = lastId;
      const res = await api(`/v1/jobs/${id}/events`, { headers, signal: abort.signal });
      if (!res.ok) {
        const p = await problemOf(res);
        showError(p.message, p.status);
        return;
      }
      const reader = res.body.pipeThrough(new TextDecoderStream()).getReader();
      let buffer = '';
      let done_ = false;
      for (;;) {
        const { value, done } = await reader.read();
        if (done) break;
        buffer += value;
        let cut;
        while ((cut = buffer.indexOf('\n\n')) >= 0) {
          const block = buffer.slice(0, cut);
          buffer = buffer.slice(cut + 2);
          const ev = parseEvent(block);
          if (ev.id) lastId = ev.id;
          if (ev.event !== 'job' || !ev.data) continue;
          const job = JSON.parse(ev.data);
          if (seq !== state.loadSeq) return;
          renderJob(job);
          if (FINAL.has(job.status) && !done_) {
            done_ = true;
            finished(job, seq);  // the server ends the stream after the final state
          }
        }
      }
      if (done_) return;
    } catch (e) {
      if (abort.signal.aborted) return;
    }
    await new Promise((r) => setTimeout(r, Math.min(4000, 250 * 2 ** attempt)));
  }
}

function parseEvent(block) {
  const ev = { event: 'message', data: '', id: '' };
  for (const line of block.split('\n')) {
    if (line.startsWith(':')) continue;
    const i = line.indexOf(':');
    const field = i < 0 ? line : line.slice(0, i);
    const value = i < 0 ? '' : line.slice(i + 1).replace(/^ /, '');
    if (field === 'event') ev.event = value;
    else if (field === 'data') ev.data += (ev.data ? '\n' : '') + value;
    else if (field === 'id') ev.id = value;
  }
  return ev;
}

const STAGE_TEXT = { queued: 'Queued', running: 'Solving', succeeded: 'Done', failed: 'Failed', canceled: 'Canceled' };

function renderJob(job) {
  state.job = job;
  const status = $('#job-status');
  status.dataset.status = job.status;
  status.dataset.job = job.id;
  status.textContent = `${STAGE_TEXT[job.status] || job.status} · ${job.input ? `${job.input.format}, ${job.input.faces.toLocaleString()} faces` : ''}`;
  $('#job-id').textContent = job.id;
  const p = job.progress || {};
  $('#stage').textContent = job.status === 'running'
    ? `${job.stage || 'solving'}${p.iteration !== undefined ? ` · iteration ${p.iteration}${p.max_iterations ? ' of at most ' + p.max_iterations : ''}` : ''}${p.energy ? ` · energy ${formatNumber(p.energy)}` : ''}`
    : job.status === 'failed' && job.error ? (job.error.title || 'Failed') + ': ' + (job.error.detail || '') : '';
  const q = $('#queue-position');
  q.hidden = job.status !== 'queued' || job.queue_position === null || job.queue_position === undefined;
  q.textContent = q.hidden ? '' : job.queue_position === 0 ? 'Next in the queue' : `${job.queue_position} job${job.queue_position === 1 ? '' : 's'} ahead in the queue`;
  $('#progress').value = job.status === 'succeeded' ? 1 : p.fraction || 0;
  $('#cancel').disabled = FINAL.has(job.status);
  $('#job-panel').hidden = false;
  if (job.status === 'running' && p.iteration !== undefined && Number.isFinite(p.energy)) {
    const last = state.energy[state.energy.length - 1];
    if (!last || last.iteration !== p.iteration || last.energy !== p.energy) state.energy.push({ iteration: p.iteration, energy: p.energy });
  }
  drawEnergy();
  if (job.status === 'failed' && job.error) showError(`${job.error.title || 'Job failed'}: ${job.error.detail || ''}`, job.error.status);
}

async function cancelJob() {
  if (!state.job) return;
  $('#cancel').disabled = true;
  const res = await api('/v1/jobs/' + state.job.id, { method: 'DELETE' });
  if (!res.ok && res.status !== 202 && res.status !== 204) {
    const p = await problemOf(res);
    showError(p.message, p.status);
    $('#cancel').disabled = false;
  }
}

function drawEnergy() {
  const c = $('#energy-plot');
  // Drawn at the size it is shown, in device pixels (sharp text at any width).
  const dpr = window.devicePixelRatio || 1;
  const W = Math.max(100, c.clientWidth || 320), H = Math.max(60, c.clientHeight || 90);
  if (c.width !== Math.round(W * dpr) || c.height !== Math.round(H * dpr)) {
    c.width = Math.round(W * dpr);
    c.height = Math.round(H * dpr);
  }
  const ctx = c.getContext('2d');
  ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  ctx.clearRect(0, 0, W, H);
  const pts = state.energy.filter((p) => p.energy > 0);
  ctx.fillStyle = '#9a9aa6';
  ctx.font = '11px system-ui, sans-serif';
  if (pts.length < 2) {
    ctx.fillText(pts.length ? `energy ${formatNumber(pts[0].energy)}` : 'energy per iteration', 6, 14);
    c.setAttribute('aria-label', 'Energy per iteration: no samples yet');
    return;
  }
  const ys = pts.map((p) => Math.log10(p.energy));
  const lo = Math.min(...ys), hi = Math.max(...ys), span = hi - lo || 1;
  const pad = 6;
  ctx.strokeStyle = '#7fb7ff';
  ctx.lineWidth = 1.5;
  ctx.beginPath();
  pts.forEach((p, i) => {
    const x = pad + (i / (pts.length - 1)) * (W - 2 * pad);
    const y = pad + (1 - (ys[i] - lo) / span) * (H - 2 * pad - 14);
    if (i === 0) ctx.moveTo(x, y);
    else ctx.lineTo(x, y);
  });
  ctx.stroke();
  const last = pts[pts.length - 1];
  ctx.fillText(`energy (log scale) ${formatNumber(pts[0].energy)} → ${formatNumber(last.energy)}, iteration ${last.iteration}`, pad, H - 4);
  c.setAttribute('aria-label', `Energy per iteration: ${pts.length} samples, from ${formatNumber(pts[0].energy)} to ${formatNumber(last.energy)} at iteration ${last.iteration}`);
}

async function finished(job, seq) {
  refreshJobs();
  if (job.status !== 'succeeded') return;
  const res = await api(`/v1/jobs/${job.id}/stats`);
  if (seq !== state.loadSeq) return;
  if (!res.ok) {
    const p = await problemOf(res);
    showError(p.message, p.status);
    return;
  }
  const stats = await res.json();
  renderStats(stats);
  renderDownloads(job);
  await drawResult(job, stats, seq);
}

// ---- the result -----------------------------------------------------------------------------

let modelView = null, uvView = null;

function clearResult() {
  $('#result').hidden = true;
  $('#stats tbody').replaceChildren();
  $('#chart-stats tbody').replaceChildren();
  $('#downloads').replaceChildren();
  $('#pick-info').textContent = '';
  for (const c of [$('#canvas3d'), $('#canvasuv')]) delete c.dataset.ready;
  state.mesh = null;
  if (modelView) modelView.clear();
  if (uvView) uvView.clear();
}

// A glTF result's layouts, one per glTF mesh: the parameterized primitives in the order the OBJ
// result lists them, with their face counts.
function layoutGroups(stats) {
  if (!stats || !Array.isArray(stats.meshes)) return null;
  const groups = [];
  for (const m of stats.meshes) {
    let faces = 0;
    for (const p of m.primitives || []) if (p.status === 'parameterized' && p.stats) faces += p.stats.faces;
    if (faces > 0) groups.push({ name: m.name || `mesh ${m.mesh}`, mesh: m.mesh, faces, charts: m.stats ? m.stats.charts : undefined });
  }
  return groups;
}

function parseMesh(job, stats) {
  return new Promise((resolve, reject) => {
    const worker = new Worker('/ui/mesh-worker.js');
    worker.onmessage = (e) => {
      worker.terminate();
      if (e.data.ok) resolve(e.data.mesh);
      else reject(new Error(e.data.error));
    };
    worker.onerror = (e) => {
      worker.terminate();
      reject(new Error(e.message || 'the mesh worker failed'));
    };
    worker.postMessage({ url: new URL(`/v1/jobs/${job.id}/result?format=obj`, location.href).href, headers: authHeaders(), groups: layoutGroups(stats) });
  });
}

async function drawResult(job, stats, seq) {
  $('#result').hidden = false;
  $('#draw-status').textContent = 'Reading the layout…';
  // glTF and voxel results are glTF assets: their own materials for the 'texture' mode.
  const wantAsset = ['gltf', 'glb', 'vox', 'vol'].includes(job.input && job.input.format);
  const assetPromise = wantAsset
    ? api(`/v1/jobs/${job.id}/result?format=glb`).then((r) => (r.ok ? r.arrayBuffer() : null)).then((b) => (b ? loadAsset(b) : null))
    : Promise.resolve(null);
  let mesh, asset;
  try {
    [mesh, asset] = await Promise.all([parseMesh(job, stats), assetPromise.catch(() => null)]);
  } catch (e) {
    if (seq === state.loadSeq) $('#draw-status').textContent = 'Cannot draw this result: ' + e.message;
    return;
  }
  if (seq !== state.loadSeq) return;
  state.mesh = mesh;
  const textureOption = $('#view-mode option[value=texture]');
  textureOption.disabled = !asset;
  if (!asset && $('#view-mode').value === 'texture') $('#view-mode').value = 'checker';
  const notes = [`${mesh.faces.toLocaleString()} faces`, `${mesh.charts} chart${mesh.charts === 1 ? '' : 's'}`];
  if (mesh.flips) notes.push(`${mesh.flips} flipped (red)`);
  if (mesh.overlaps) notes.push(`${mesh.overlaps} overlapping (orange)`);
  if (mesh.fitted) notes.push('scaled into the unit square');
  $('#draw-status').textContent = notes.join(' · ');
  const ready = (canvas) => () => { canvas.dataset.ready = job.id; };
  modelView.onRendered = ready($('#canvas3d'));
  uvView.onRendered = ready($('#canvasuv'));
  modelView.show(mesh, asset);
  modelView.setMode($('#view-mode').value);
  modelView.setSeams($('#show-seams').checked);
  uvView.show(mesh);
  const pickGroup = $('#uv-mesh');
  pickGroup.replaceChildren();
  pickGroup.parentElement.hidden = mesh.groupNames.length < 2;
  if (mesh.groupNames.length > 1) {
    mesh.groupNames.forEach((name, g) => pickGroup.append(new Option(`${name} (mesh ${g + 1} of ${mesh.groupNames.length})`, String(g))));
    pickGroup.append(new Option('All meshes, over each other', '-1'));
    pickGroup.value = String(uvView.group);
  }
  updateLegends();
}

function resultFormats(job) {
  if (!job.result) return [];
  return job.result.formats && job.result.formats.length ? job.result.formats : [job.result.format];
}

function onPick(face) {
  if (face !== null && state.mesh && uvView.group >= 0 && state.mesh.group[face] !== uvView.group) {
    uvView.setGroup(state.mesh.group[face]);
    $('#uv-mesh').value = String(uvView.group);
  }
  modelView.highlight(face);
  uvView.highlight(face);
  const info = $('#pick-info');
  if (face === null || !state.mesh) {
    info.textContent = '';
    return;
  }
  const m = state.mesh;
  const deg = (m.angle[face] * 180) / Math.PI;
  const where = m.groupNames.length > 1 ? `${m.groupNames[m.group[face]]} · ` : '';
  info.textContent = `${where}Face ${face} · chart ${m.chart[face]} · angle error ${deg.toFixed(2)}° · area ratio ${(2 ** m.area[face]).toFixed(3)}× · stretch ${m.stretch[face].toFixed(3)}${m.flipped[face] ? ' · flipped' : ''}${m.overlap[face] ? ' · overlapping' : ''}`;
}

function updateLegends() {
  const mode3d = $('#view-mode').value, modeUv = $('#uv-color').value;
  const l3 = $('#legend3d'), lu = $('#legenduv');
  l3.hidden = !['angle', 'area', 'stretch'].includes(mode3d);
  lu.hidden = modeUv === 'chart';
  if (!l3.hidden) drawLegend(l3, mode3d);
  if (!lu.hidden) drawLegend(lu, modeUv);
}

// ---- stats ----------------------------------------------------------------------------------

const deg = (v) => `${((v * 180) / Math.PI).toFixed(3)}°`;
const pct = (v) => `${(v * 100).toFixed(1)} %`;
const num = (v) => formatNumber(v);
const int = (v) => Number(v).toLocaleString();

// [key, plain name, how it is shown]
const STAT_ROWS = [
  ['faces', 'Faces', int],
  ['vertices', 'Vertices', int],
  ['charts', 'Charts (UV islands)', int],
  ['flipped_faces', 'Flipped faces', int],
  ['overlapping_faces', 'Overlapping faces', int],
  ['angle_error_mean_rad', 'Angle error, mean', deg],
  ['angle_error_max_rad', 'Angle error, worst face', deg],
  ['qc_mean', 'Conformal distortion (quasi-conformal ratio), mean', num],
  ['qc_p95', 'Conformal distortion, 95th percentile', num],
  ['area_ratio_mean', 'Area kept (mean UV/3D area ratio, 1 = uniform)', num],
  ['length_ratio_mean', 'Length kept (mean UV/3D edge ratio)', num],
  ['stretch_l2', 'Stretch, L2 (1 = none)', num],
  ['stretch_linf', 'Stretch, worst face', num],
  ['packing_efficiency', 'Packing efficiency (of the unit square)', pct],
  ['seam_length_ratio', 'Seam length / total edge length', pct],
  ['iterations', 'Solver iterations', int],
  ['unknowns', 'Unknowns', int],
  ['termination', 'Termination', String],
  ['algorithm', 'Algorithm', String],
  ['structure', 'Structure', String],
  ['initialization', 'Initialisation', String],
];

const CHART_COLUMNS = [
  ['faces', 'Faces', int],
  ['angle_error_mean_rad', 'Angle error', deg],
  ['area_ratio_mean', 'Area ratio', num],
  ['stretch_l2', 'Stretch', num],
  ['flipped_faces', 'Flips', int],
  ['termination', 'Termination', String],
];

function cell(tag, text, key, value) {
  const c = document.createElement(tag);
  c.textContent = text;
  if (key) c.dataset.key = key;
  if (value !== undefined) c.dataset.value = typeof value === 'string' ? value : JSON.stringify(value);
  return c;
}

function renderStats(stats) {
  const body = $('#stats tbody');
  body.replaceChildren();
  for (const [key, name, show] of STAT_ROWS) {
    const v = stats[key];
    if (v === undefined || v === null || typeof v === 'object') continue;
    const tr = document.createElement('tr');
    tr.dataset.key = key;
    tr.append(cell('th', name), cell('td', show(v), key, v));
    body.append(tr);
  }
  if (stats.time_ms && Number.isFinite(stats.time_ms.total)) {
    const tr = document.createElement('tr');
    tr.dataset.key = 'time_ms.total';
    tr.append(cell('th', 'Solve time'), cell('td', `${stats.time_ms.total.toFixed(0)} ms`, 'time_ms.total', stats.time_ms.total));
    body.append(tr);
  }
  const charts = Array.isArray(stats.chart_stats) ? stats.chart_stats : [];
  const section = $('#chart-stats-section');
  section.hidden = charts.length === 0;
  const cbody = $('#chart-stats tbody');
  cbody.replaceChildren();
  const shown = charts.slice(0, 500);
  for (const c of shown) {
    const tr = document.createElement('tr');
    tr.dataset.chart = String(c.chart);
    tr.append(cell('th', String(c.chart), 'chart', c.chart));
    for (const [key, , show] of CHART_COLUMNS) {
      tr.append(c[key] === undefined ? cell('td', '') : cell('td', show(c[key]), key, c[key]));
    }
    cbody.append(tr);
  }
  $('#chart-stats-note').textContent = charts.length > shown.length ? `The first ${shown.length} of ${charts.length} charts.` : `${charts.length} charts.`;
  const notes = $('#stats-notes');
  notes.replaceChildren();
  for (const n of stats.notes || []) {
    const li = document.createElement('li');
    li.textContent = n;
    notes.append(li);
  }
}

// ---- downloads: fetched with the token, handed to the browser as blobs ------------------------

function renderDownloads(job) {
  const box = $('#downloads');
  box.replaceChildren();
  const link = (href, text, filename, attrs) => {
    const a = document.createElement('a');
    a.href = href;
    a.textContent = text;
    a.download = filename;
    Object.assign(a.dataset, attrs);
    a.addEventListener('click', (e) => {
      e.preventDefault();
      download(href, filename, a);
    });
    box.append(a);
  };
  for (const f of resultFormats(job)) {
    link(`/v1/jobs/${job.id}/result?format=${encodeURIComponent(f)}`, f.toUpperCase(), `${job.id}.${f}`, { format: f });
  }
  for (const color of ['chart', 'angle', 'area', 'stretch']) {
    link(`/v1/jobs/${job.id}/uv.png?size=2048&color=${color}`, `UV picture (${color})`, `${job.id}-uv-${color}.png`, { picture: color });
  }
  link(`/v1/jobs/${job.id}/stats`, 'Stats (JSON)', `${job.id}-stats.json`, { stats: 'json' });
}

async function download(href, filename, anchor) {
  anchor.setAttribute('aria-busy', 'true');
  try {
    const res = await api(href);
    if (!res.ok) {
      const p = await problemOf(res);
      showError(p.message, p.status);
      return;
    }
    const url = URL.createObjectURL(await res.blob());
    const a = document.createElement('a');
    a.href = url;
    a.download = filename;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 60000);
  } finally {
    anchor.removeAttribute('aria-busy');
  }
}

// ---- recent jobs ----------------------------------------------------------------------------

async function refreshJobs() {
  if (state.authNeeded && !state.authOk) return;
  const res = await api('/v1/jobs?limit=20');
  if (!res.ok) return;
  const { jobs } = await res.json();
  const ul = $('#jobs-list');
  ul.replaceChildren();
  for (const j of jobs) {
    const li = document.createElement('li');
    li.dataset.job = j.id;
    li.dataset.status = j.status;
    const a = document.createElement('a');
    a.href = '#job=' + j.id;
    a.textContent = `${j.input ? j.input.format.toUpperCase() : 'job'} · ${j.input ? j.input.faces.toLocaleString() + ' faces' : ''}`;
    if (state.job && state.job.id === j.id) a.setAttribute('aria-current', 'true');
    const badge = document.createElement('span');
    badge.className = 'badge ' + j.status;
    badge.textContent = j.status;
    const when = document.createElement('time');
    when.dateTime = j.created_at;
    when.textContent = new Date(j.created_at).toLocaleTimeString();
    li.append(a, ' ', badge, ' ', when);
    ul.append(li);
  }
  $('#jobs-empty').hidden = jobs.length > 0;
}

// ---- formatting -----------------------------------------------------------------------------

function formatNumber(v) {
  if (!Number.isFinite(v)) return String(v);
  const a = Math.abs(v);
  if (a !== 0 && (a < 1e-3 || a >= 1e6)) return v.toExponential(3);
  return Number(v.toPrecision(5)).toString();
}

function formatBytes(n) {
  if (n < 1024) return n + ' B';
  if (n < 1 << 20) return (n / 1024).toFixed(1) + ' KiB';
  return (n / (1 << 20)).toFixed(1) + ' MiB';
}

// ---- start ----------------------------------------------------------------------------------

async function afterAuth() {
  const res = await api('/v1/capabilities');
  if (res.ok) {
    const caps = await res.json();
    $('#file-input').accept = (caps.formats || []).filter((f) => f.input).flatMap((f) => f.extensions.map((e) => (e.startsWith('.') ? e : '.' + e))).concat(['.bin', '.png', '.jpg', '.jpeg', '.webp', '.ktx2']).join(',');
    $('#limits').textContent = `Up to ${formatBytes(caps.limits.max_upload_bytes)} and ${caps.limits.max_faces.toLocaleString()} faces a job; ${caps.limits.workers} solver worker${caps.limits.workers === 1 ? '' : 's'}.`;
  }
  await refreshJobs();
  const id = jobFromHash();
  if (id && (!state.job || state.job.id !== id)) openJob(id);
}

function bind() {
  $('#auth-form').addEventListener('submit', saveToken);
  $('#file-input').addEventListener('change', (e) => setFiles(e.target.files));
  const zone = $('#drop-zone');
  for (const t of ['dragenter', 'dragover']) {
    zone.addEventListener(t, (e) => {
      e.preventDefault();
      zone.classList.add('over');
    });
  }
  for (const t of ['dragleave', 'drop']) zone.addEventListener(t, () => zone.classList.remove('over'));
  zone.addEventListener('drop', (e) => {
    e.preventDefault();
    if (e.dataTransfer && e.dataTransfer.files.length) setFiles(e.dataTransfer.files);
  });
  // A file dropped anywhere else must not make the browser leave the page.
  window.addEventListener('dragover', (e) => e.preventDefault());
  window.addEventListener('drop', (e) => e.preventDefault());
  $('#submit-form').addEventListener('submit', submit);
  $('#cancel').addEventListener('click', cancelJob);
  $('#view-mode').addEventListener('change', (e) => {
    modelView.setMode(e.target.value);
    updateLegends();
  });
  $('#show-seams').addEventListener('change', (e) => modelView.setSeams(e.target.checked));
  $('#uv-color').addEventListener('change', (e) => {
    uvView.setColor(e.target.value);
    updateLegends();
  });
  $('#uv-overlays').addEventListener('change', (e) => uvView.setOverlays(e.target.checked));
  $('#uv-reset').addEventListener('click', () => uvView.reset());
  $('#uv-mesh').addEventListener('change', (e) => uvView.setGroup(Number(e.target.value)));
  $('#view-reset').addEventListener('click', () => modelView.mesh && modelView.frame());
  $('#jobs-refresh').addEventListener('click', refreshJobs);
  window.addEventListener('hashchange', () => {
    const id = jobFromHash();
    if (id) openJob(id);
  });
}

async function main() {
  bind();
  modelView = new ModelView($('#canvas3d'), onPick);
  uvView = new UvView($('#canvasuv'), onPick);
  const [config, schema] = await Promise.all([
    fetch('/ui/config.json').then((r) => r.json()),
    fetch('/ui/options.schema.json').then((r) => r.json()),
  ]);
  state.config = config;
  $('#version').textContent = 'v' + config.version;
  state.options = new OptionsForm($('#options-form'), $('#options-json'), $('#options-error'), schema);
  state.authNeeded = config.auth === 'bearer';
  if (await checkAuth()) await afterAuth();
  updateSubmit();
}

main().catch((e) => showError('The page could not start: ' + e.message));
