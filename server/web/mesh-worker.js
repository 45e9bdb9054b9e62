// The page's heavy lifting, off the main thread: fetch a job's OBJ result, read it into typed
// arrays, and derive what the two views draw. The tab stays responsive on a million faces: the
// main thread only hands the buffers to WebGL.
//
// The rules are those of the server's uv.png (solver/uvimage/uv_image.h), so that the page and
// the picture agree: polygons fan-triangulated from their first corner; charts are the connected
// components of triangles sharing a UV index, numbered in order of their first triangle; a
// layout not inside [0,1]^2 is fitted into it (one scale, centred); angle error, area ratio and
// stretch per face as there; seams are the UV edges used by one triangle only (or by more than
// two).
//
// A glTF result holds one layout per glTF mesh (each mesh has its own texture space), so its OBJ
// holds several layouts over each other: `groups` (from the stats: the parameterized primitives
// in order, their face counts; given for glTF results only) says which faces belong to which
// mesh. Charts and overlaps are found within a mesh, and within a mesh corners with the same
// position and the same UV are one (glTF splits vertices at hard edges, the layout does not).
//
// In:  {url, headers, groups?: [{name, faces}]}
// Out: {ok: true, mesh: {...typed arrays...}} or {ok: false, error}
'use strict';

self.onmessage = async (event) => {
  const { url, headers, groups } = event.data;
  try {
    const res = await fetch(url, { headers });
    if (!res.ok) {
      let detail = res.statusText;
      try {
        const p = await res.json();
        detail = p.detail || p.title || detail;
      } catch (e) { /* not a problem document */ }
      self.postMessage({ ok: false, status: res.status, error: detail });
      return;
    }
    const text = await res.text();
    const mesh = build(parseObj(text), groups);
    const transfer = [];
    for (const v of Object.values(mesh)) if (ArrayBuffer.isView(v)) transfer.push(v.buffer);
    self.postMessage({ ok: true, mesh }, transfer);
  } catch (e) {
    self.postMessage({ ok: false, status: 0, error: String(e && e.message ? e.message : e) });
  }
};

// A growable Float64 / Int32 list.
class List {
  constructor(Type, n = 1 << 16) { this.Type = Type; this.a = new Type(n); this.n = 0; }
  push(x) {
    if (this.n === this.a.length) {
      const b = new this.Type(this.a.length * 2);
      b.set(this.a);
      this.a = b;
    }
    this.a[this.n++] = x;
  }
  view() { return this.a.subarray(0, this.n); }
}

// `v`, `vt`, `f` of an OBJ text (as uv_layout_from_obj reads it).
function parseObj(text) {
  const pos = new List(Float64Array), uv = new List(Float64Array);
  const triP = new List(Int32Array), triT = new List(Int32Array);
  const cornerP = [], cornerT = [];
  let start = 0, lineNo = 0;
  const len = text.length;
  while (start < len) {
    let end = text.indexOf('\n', start);
    if (end < 0) end = len;
    lineNo++;
    const c0 = text.charCodeAt(start);
    if (c0 === 118 /* v */ || c0 === 102 /* f */) {
      const line = text.substring(start, end).trim();
      const parts = line.split(/\s+/);
      if (parts[0] === 'v') {
        if (parts.length < 4) throw new Error('OBJ line ' + lineNo + ': a v needs x y z');
        for (let k = 1; k <= 3; ++k) pos.push(Number(parts[k]));
      } else if (parts[0] === 'vt') {
        if (parts.length < 3) throw new Error('OBJ line ' + lineNo + ': a vt needs u v');
        uv.push(Number(parts[1]));
        uv.push(Number(parts[2]));
      } else if (parts[0] === 'f') {
        cornerP.length = 0;
        cornerT.length = 0;
        const np = pos.n / 3, nt = uv.n / 2;
        for (let k = 1; k < parts.length; ++k) {
          const s = parts[k].split('/');
          let p = parseInt(s[0], 10), t = s.length > 1 && s[1] !== '' ? parseInt(s[1], 10) : NaN;
          if (Number.isNaN(t)) throw new Error('OBJ line ' + lineNo + ': a face corner without a texture coordinate');
          p = p < 0 ? np + p : p - 1;
          t = t < 0 ? nt + t : t - 1;
          if (!(p >= 0 && p < np && t >= 0 && t < nt)) throw new Error('OBJ line ' + lineNo + ': an index out of range');
          cornerP.push(p);
          cornerT.push(t);
        }
        for (let k = 1; k + 1 < cornerP.length; ++k) {
          triP.push(cornerP[0]); triP.push(cornerP[k]); triP.push(cornerP[k + 1]);
          triT.push(cornerT[0]); triT.push(cornerT[k]); triT.push(cornerT[k + 1]);
        }
      }
    }
    start = end + 1;
  }
  return { pos: pos.view(), uv: uv.view(), triP: triP.view(), triT: triT.view() };
}

// UV indices made one where two corners of the same group have the same position and UV.
function weld(pos, uv, triP, triT, group) {
  const canon = new Map();
  const out = new Int32Array(triT.length);
  for (let c = 0; c < triT.length; ++c) {
    const p = triP[c], q = triT[c];
    const key = group[Math.floor(c / 3)] + '|' + pos[3 * p] + '|' + pos[3 * p + 1] + '|' + pos[3 * p + 2] + '|' + uv[2 * q] + '|' + uv[2 * q + 1];
    let id = canon.get(key);
    if (id === undefined) {
      id = q;
      canon.set(key, id);
    }
    out[c] = id;
  }
  return out;
}

function find(parent, x) {
  while (parent[x] !== x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

// The used UVs fitted into [0,1]^2 when they are not inside it (uv_image.cc's fitted_layout).
function fitUv(uv, triT) {
  let lo0 = Infinity, lo1 = Infinity, hi0 = -Infinity, hi1 = -Infinity;
  for (let i = 0; i < triT.length; ++i) {
    const u = uv[2 * triT[i]], v = uv[2 * triT[i] + 1];
    if (!Number.isFinite(u) || !Number.isFinite(v)) continue;
    if (u < lo0) lo0 = u;
    if (u > hi0) hi0 = u;
    if (v < lo1) lo1 = v;
    if (v > hi1) hi1 = v;
  }
  const eps = 1e-9, extent = Math.max(hi0 - lo0, hi1 - lo1);
  const out = Float64Array.from(uv);
  if (!(extent > 0) || (lo0 >= -eps && lo1 >= -eps && hi0 <= 1 + eps && hi1 <= 1 + eps)) {
    return { uv: out, fitted: false };
  }
  const scale = 1 / extent;
  const s0 = 0.5 * (1 - (hi0 - lo0) * scale), s1 = 0.5 * (1 - (hi1 - lo1) * scale);
  for (let i = 0; i < out.length; i += 2) {
    out[i] = (out[i] - lo0) * scale + s0;
    out[i + 1] = (out[i + 1] - lo1) * scale + s1;
  }
  return { uv: out, fitted: true };
}

function build({ pos, uv: uvRaw, triP, triT: triTRaw }, groupsIn) {
  const n = triP.length / 3;
  if (n === 0) throw new Error('the result has no faces to draw');
  // The faces of each group: as given when the counts add up, else one group.
  let groups = [{ name: '', faces: n }];
  if (Array.isArray(groupsIn) && groupsIn.length > 1 && groupsIn.reduce((a, g) => a + g.faces, 0) === n) groups = groupsIn;
  const group = new Int32Array(n), groupStart = new Int32Array(groups.length + 1);
  for (let g = 0, t = 0; g < groups.length; ++g) {
    groupStart[g] = t;
    for (let k = 0; k < groups[g].faces; ++k) group[t++] = g;
    groupStart[g + 1] = t;
  }
  // A glTF result (groups given): its vertices are split wherever the asset split them.
  const triT = Array.isArray(groupsIn) ? weld(pos, uvRaw, triP, triTRaw, group) : triTRaw;
  const { uv, fitted } = fitUv(uvRaw, triT);

  // Charts: union of the triangles that share a UV index.
  const nt = uv.length / 2;
  const parent = new Int32Array(nt);
  for (let i = 0; i < nt; ++i) parent[i] = i;
  for (let t = 0; t < n; ++t) {
    const a = find(parent, triT[3 * t]);
    for (let k = 1; k < 3; ++k) {
      const b = find(parent, triT[3 * t + k]);
      if (a !== b) parent[b] = a;
    }
  }
  const chartOfRoot = new Int32Array(nt).fill(-1);
  const chart = new Int32Array(n);
  let charts = 0;
  for (let t = 0; t < n; ++t) {
    const r = find(parent, triT[3 * t]);
    if (chartOfRoot[r] < 0) chartOfRoot[r] = charts++;
    chart[t] = chartOfRoot[r];
  }

  // Corner arrays for WebGL (non-indexed: one vertex per corner), smooth normals per position.
  const np = pos.length / 3;
  const vnormal = new Float64Array(3 * np);
  const position = new Float32Array(9 * n), normal = new Float32Array(9 * n);
  const uvOut = new Float32Array(6 * n);
  const angle = new Float32Array(n), area = new Float32Array(n), stretch = new Float32Array(n);
  const flipped = new Uint8Array(n);
  const uvArea = new Float64Array(n), area3 = new Float64Array(n);
  let total3 = 0, totalUv = 0, flips = 0;
  let min = [Infinity, Infinity, Infinity], max = [-Infinity, -Infinity, -Infinity];
  for (let t = 0; t < n; ++t) {
    const P = [], Q = [];
    for (let k = 0; k < 3; ++k) {
      const p = triP[3 * t + k], q = triT[3 * t + k];
      P.push([pos[3 * p], pos[3 * p + 1], pos[3 * p + 2]]);
      Q.push([uv[2 * q], uv[2 * q + 1]]);
      for (let d = 0; d < 3; ++d) {
        position[9 * t + 3 * k + d] = P[k][d];
        if (P[k][d] < min[d]) min[d] = P[k][d];
        if (P[k][d] > max[d]) max[d] = P[k][d];
      }
      uvOut[6 * t + 2 * k] = Q[k][0];
      uvOut[6 * t + 2 * k + 1] = Q[k][1];
    }
    const e1 = sub3(P[1], P[0]), e2 = sub3(P[2], P[0]);
    const c = cross3(e1, e2);
    for (let k = 0; k < 3; ++k) {
      const p = triP[3 * t + k];
      vnormal[3 * p] += c[0];
      vnormal[3 * p + 1] += c[1];
      vnormal[3 * p + 2] += c[2];
    }
    area3[t] = 0.5 * norm3(c);
    const sa = 0.5 * cross2(sub2(Q[1], Q[0]), sub2(Q[2], Q[0]));
    uvArea[t] = Math.abs(sa);
    total3 += area3[t];
    totalUv += uvArea[t];
    if (sa < 0) {
      flipped[t] = 1;
      flips++;
    }
    let sum = 0;
    for (let k = 0; k < 3; ++k) {
      const i = (k + 1) % 3, j = (k + 2) % 3;
      sum += Math.abs(angle3(sub3(P[i], P[k]), sub3(P[j], P[k])) - angle2(sub2(Q[i], Q[k]), sub2(Q[j], Q[k])));
    }
    angle[t] = sum / 3;
    stretch[t] = stretchOf(P, Q);
  }
  for (let t = 0; t < n; ++t) {
    area[t] = Math.log2((uvArea[t] / area3[t]) / (totalUv / total3));
    for (let k = 0; k < 3; ++k) {
      const p = triP[3 * t + k];
      const x = vnormal[3 * p], y = vnormal[3 * p + 1], z = vnormal[3 * p + 2];
      const l = Math.hypot(x, y, z) || 1;
      normal[9 * t + 3 * k] = x / l;
      normal[9 * t + 3 * k + 1] = y / l;
      normal[9 * t + 3 * k + 2] = z / l;
    }
  }

  // Seams: UV edges of one triangle only (or of more than two), in UV and in 3D.
  const edges = new Map();
  for (let t = 0; t < n; ++t) {
    for (let k = 0; k < 3; ++k) {
      const a = triT[3 * t + k], b = triT[3 * t + (k + 1) % 3];
      const key = a < b ? a * nt + b : b * nt + a;
      const e = edges.get(key);
      if (e === undefined) edges.set(key, 3 * t + k);
      else if (e >= 0) edges.set(key, -1);  // two uses: interior
      else edges.set(key, -2);              // more than two: drawn
    }
  }
  let seamCount = 0;
  for (const e of edges.values()) if (e !== -1) seamCount++;
  const seamUv = new Float32Array(4 * seamCount), seam3d = new Float32Array(6 * seamCount);
  const seamGroup = new Int32Array(seamCount);
  let s = 0;
  for (const [key, e] of edges) {
    if (e === -1) continue;
    let a, b, pa, pb;
    if (e >= 0) {
      const t = Math.floor(e / 3), k = e % 3;
      seamGroup[s] = group[t];
      a = triT[3 * t + k]; b = triT[3 * t + (k + 1) % 3];
      pa = triP[3 * t + k]; pb = triP[3 * t + (k + 1) % 3];
    } else {
      a = Math.floor(key / nt); b = key % nt;
      pa = -1;
    }
    seamUv.set([uv[2 * a], uv[2 * a + 1], uv[2 * b], uv[2 * b + 1]], 4 * s);
    if (pa >= 0) seam3d.set([pos[3 * pa], pos[3 * pa + 1], pos[3 * pa + 2], pos[3 * pb], pos[3 * pb + 1], pos[3 * pb + 2]], 6 * s);
    s++;
  }

  const overlap = findOverlaps(uvOut, groupStart);
  let overlaps = 0;
  for (let t = 0; t < n; ++t) overlaps += overlap[t];

  return {
    faces: n, charts, flips, overlaps, fitted, groupNames: groups.map((g) => g.name),
    position, normal, uv: uvOut, chart, angle, area, stretch, flipped, overlap, seamUv, seam3d,
    group, groupStart, seamGroup,
    bounds: new Float64Array([...min, ...max]),
  };
}

// Faces whose UV interiors overlap another face's, found on a 2048^2 grid of sample points
// (pixel centres): a sample inside two faces, each by more than 1/100 of a sample spacing, marks
// both. Overlaps smaller than a sample are not seen; shared edges never count.
function findOverlaps(uv, groupStart) {
  const R = 2048, eps = 0.01;
  const n = groupStart[groupStart.length - 1];
  const owner = new Int32Array(R * R).fill(-1);
  const overlap = new Uint8Array(n);
  let first = 0;  // the first face of the current group: an owner before it is another mesh's
  for (let t = 0, g = 0; t < n; ++t) {
    while (t >= groupStart[g + 1]) first = groupStart[++g];
    const x = [uv[6 * t] * R, uv[6 * t + 2] * R, uv[6 * t + 4] * R];
    const y = [uv[6 * t + 1] * R, uv[6 * t + 3] * R, uv[6 * t + 5] * R];
    if (!x.every(Number.isFinite) || !y.every(Number.isFinite)) continue;
    const sgn = (x[1] - x[0]) * (y[2] - y[0]) - (x[2] - x[0]) * (y[1] - y[0]) >= 0 ? 1 : -1;
    const x0 = Math.max(0, Math.floor(Math.min(...x))), x1 = Math.min(R - 1, Math.ceil(Math.max(...x)));
    const y0 = Math.max(0, Math.floor(Math.min(...y))), y1 = Math.min(R - 1, Math.ceil(Math.max(...y)));
    if (x1 < x0 || y1 < y0 || (x1 - x0 + 1) * (y1 - y0 + 1) > R * R / 4) continue;
    const L = [0, 1, 2].map((k) => Math.hypot(x[(k + 1) % 3] - x[k], y[(k + 1) % 3] - y[k]) * eps);
    for (let py = y0; py <= y1; ++py) {
      const cy = py + 0.5;
      for (let px = x0; px <= x1; ++px) {
        const cx = px + 0.5;
        let inside = true;
        for (let k = 0; k < 3 && inside; ++k) {
          const i = (k + 1) % 3;
          const e = sgn * ((x[i] - x[k]) * (cy - y[k]) - (cx - x[k]) * (y[i] - y[k]));
          inside = e > L[k];
        }
        if (!inside) continue;
        const o = owner[py * R + px];
        if (o >= first && o !== t) {
          overlap[o] = 1;
          overlap[t] = 1;
        } else {
          owner[py * R + px] = t;
        }
      }
    }
  }
  return overlap;
}

function sub3(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
function sub2(a, b) { return [a[0] - b[0], a[1] - b[1]]; }
function dot3(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
function cross3(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
function norm3(a) { return Math.sqrt(dot3(a, a)); }
function cross2(a, b) { return a[0] * b[1] - a[1] * b[0]; }
function angle3(a, b) { return Math.atan2(norm3(cross3(a, b)), dot3(a, b)); }
function angle2(a, b) { return Math.atan2(Math.abs(cross2(a, b)), a[0] * b[0] + a[1] * b[1]); }

// sigma_max / sigma_min of the map taking the 3D triangle (in its plane) to the UV one.
function stretchOf(P, Q) {
  const e1 = sub3(P[1], P[0]), e2 = sub3(P[2], P[0]);
  const l1 = norm3(e1);
  if (!(l1 > 0)) return NaN;
  const x2 = dot3(e2, e1) / l1, y2 = norm3(cross3(e1, e2)) / l1;
  if (!(y2 > 0)) return NaN;
  const d1 = sub2(Q[1], Q[0]), d2 = sub2(Q[2], Q[0]);
  const a = d1[0] / l1, c = d1[1] / l1;
  const b = (d2[0] - a * x2) / y2, d = (d2[1] - c * x2) / y2;
  const e = (a + d) / 2, g = (a - d) / 2, h = (c + b) / 2, k = (c - b) / 2;
  const q = Math.hypot(e, k), r = Math.hypot(g, h);
  return (q + r) / Math.abs(q - r);
}
