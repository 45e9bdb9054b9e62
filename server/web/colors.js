// The colours of the pictures, the same as the server's uv.png (solver/uvimage/uv_image.cc):
// one colour per chart, and the ramps of the angle, area and stretch heat maps.

// chart_color: a bijection on 21 bits, then 7 bits a channel lifted into 128..255.
export function chartColor(chart) {
  const mask = 0x1fffff;
  let j = chart & mask;
  j = (Math.imul(j, 0x9e3779) + 0x0da3f6) & mask;
  j ^= j >>> 11;
  j = Math.imul(j, 0x1b873) & mask;
  j ^= j >>> 9;
  return [128 + (j & 127), 128 + ((j >>> 7) & 127), 128 + ((j >>> 14) & 127)];
}

const STEPS = 256;

function ramp(stops) {
  const table = [];
  const segments = stops.length - 1;
  for (let i = 0; i <= STEPS; ++i) {
    const pos = i * segments;
    const s = Math.min(Math.floor(pos / STEPS), segments - 1);
    const f = pos - STEPS * s;
    table.push([0, 1, 2].map((k) => Math.floor((stops[s][k] * (STEPS - f) + stops[s + 1][k] * f + STEPS / 2) / STEPS)));
  }
  return table;
}

const SEQUENTIAL = ramp([[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]]);
const DIVERGING = ramp([[59, 76, 192], [141, 176, 254], [221, 221, 221], [244, 154, 123], [180, 4, 38]]);

// What each heat map shows: its ramp, its range, and how the legend names it.
export const HEAT = {
  angle: { table: SEQUENTIAL, lo: 0, hi: 0.5, title: 'Angle error per face', unit: 'rad (mean |3D angle − UV angle| of its corners)', ticks: [0, 0.25, 0.5] },
  area: { table: DIVERGING, lo: -2, hi: 2, title: 'Area ratio per face', unit: 'log₂ of (UV area / 3D area), normalised to the whole layout', ticks: [-2, 0, 2], tickText: ['¼×', '1×', '4×'] },
  stretch: { table: SEQUENTIAL, lo: 1, hi: 4, title: 'Stretch per face', unit: 'σmax / σmin of the 3D → UV map (1 = no shear)', ticks: [1, 2.5, 4] },
};

export function heatColor(mode, value) {
  const h = HEAT[mode];
  let t = (value - h.lo) / (h.hi - h.lo);
  if (Number.isNaN(t)) t = 1;
  t = Math.min(1, Math.max(0, t));
  return h.table[Math.floor(t * STEPS + 0.5)];
}

export const SEAM = [24, 24, 28];
export const OUTLINE = [96, 96, 96];
export const FLIP = [230, 25, 25];
export const OVERLAP = [255, 140, 0];
export const PICK = [255, 236, 64];
export const UV_BACKGROUND = [32, 32, 36];

// A per-corner RGB byte array (3 corners a face) for `mode`: 'chart' or a HEAT key.
export function faceColors(mesh, mode) {
  const n = mesh.faces;
  const out = new Uint8Array(9 * n);
  const values = mode === 'chart' ? null : mesh[mode];
  const cache = new Map();
  for (let t = 0; t < n; ++t) {
    let c;
    if (values === null) {
      c = cache.get(mesh.chart[t]);
      if (c === undefined) {
        c = chartColor(mesh.chart[t]);
        cache.set(mesh.chart[t], c);
      }
    } else {
      c = heatColor(mode, values[t]);
    }
    for (let k = 0; k < 3; ++k) out.set(c, 9 * t + 3 * k);
  }
  return out;
}

// The legend of a heat map into a canvas: the ramp, its ticks, its title and unit.
export function drawLegend(canvas, mode) {
  const h = HEAT[mode];
  const ctx = canvas.getContext('2d');
  const w = canvas.width, hgt = canvas.height;
  ctx.clearRect(0, 0, w, hgt);
  const bar = { x: 8, y: 18, w: w - 16, h: 12 };
  for (let x = 0; x < bar.w; ++x) {
    const c = h.table[Math.round((x / (bar.w - 1)) * STEPS)];
    ctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
    ctx.fillRect(bar.x + x, bar.y, 1, bar.h);
  }
  ctx.fillStyle = '#e8e8ec';
  ctx.font = '12px system-ui, sans-serif';
  ctx.textBaseline = 'top';
  ctx.fillText(h.title, bar.x, 2);
  ctx.textAlign = 'center';
  h.ticks.forEach((v, i) => {
    const x = bar.x + ((v - h.lo) / (h.hi - h.lo)) * (bar.w - 1);
    ctx.fillRect(x, bar.y + bar.h, 1, 4);
    const label = h.tickText ? h.tickText[i] : String(v);
    ctx.textAlign = i === 0 ? 'left' : i === h.ticks.length - 1 ? 'right' : 'center';
    ctx.fillText(label, x, bar.y + bar.h + 5);
  });
  canvas.setAttribute('aria-label', `${h.title}: ${h.unit}; from ${h.tickText ? h.tickText[0] : h.lo} to ${h.tickText ? h.tickText[h.tickText.length - 1] : h.hi}`);
  canvas.title = h.unit;
}
