// The two views of a result: the model in 3D (checkerboard on the new UVs, the asset's own
// textures, or a per-face heat map) and the layout in UV space (islands, seams, the unit square,
// flips and overlaps). Both draw the arrays of mesh-worker.js, face t in one being face t in the
// other, so that a face picked in either is highlighted in both.
import * as THREE from '/ui/three/three.module.js';
import { OrbitControls } from '/ui/three/addons/controls/OrbitControls.js';
import { GLTFLoader } from '/ui/three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from '/ui/three/addons/loaders/DRACOLoader.js';
import { faceColors, FLIP, OVERLAP, OUTLINE, PICK, SEAM, UV_BACKGROUND } from '/ui/colors.js';

const rgb = (c) => new THREE.Color(c[0] / 255, c[1] / 255, c[2] / 255);

// A UV test grid: 16 x 16 checks in two greys, each 4 x 4 block tinted, numbered per block,
// so that stretch, shear and orientation all show.
function checkerTexture() {
  const size = 1024, n = 16, cell = size / n;
  const canvas = document.createElement('canvas');
  canvas.width = canvas.height = size;
  const ctx = canvas.getContext('2d');
  for (let j = 0; j < n; ++j) {
    for (let i = 0; i < n; ++i) {
      const hue = ((Math.floor(i / 4) + 4 * Math.floor(j / 4)) * 360) / 16;
      const light = (i + j) % 2 === 0 ? 78 : 34;
      ctx.fillStyle = `hsl(${hue}, 45%, ${light}%)`;
      ctx.fillRect(i * cell, (n - 1 - j) * cell, cell, cell);
    }
  }
  ctx.font = `bold ${cell * 0.42}px system-ui, sans-serif`;
  ctx.textAlign = 'center';
  ctx.textBaseline = 'middle';
  for (let j = 0; j < n; j += 2) {
    for (let i = 0; i < n; i += 2) {
      ctx.fillStyle = 'rgba(0,0,0,0.55)';
      ctx.fillText(String.fromCharCode(65 + i / 2) + (j / 2 + 1), (i + 0.5) * cell, (n - 1 - j + 0.5) * cell);
    }
  }
  const tex = new THREE.CanvasTexture(canvas);
  tex.colorSpace = THREE.SRGBColorSpace;
  tex.wrapS = tex.wrapT = THREE.RepeatWrapping;
  tex.anisotropy = 8;
  return tex;
}

// Calls `onClick(event)` for a press and release without a drag in between.
function onCleanClick(el, onClick) {
  let down = null;
  el.addEventListener('pointerdown', (e) => { down = [e.clientX, e.clientY]; });
  el.addEventListener('pointerup', (e) => {
    if (down && Math.hypot(e.clientX - down[0], e.clientY - down[1]) < 4) onClick(e);
    down = null;
  });
}

// Draws `view` at the next frame (several changes in one frame, one drawing): the canvas sized
// to its box, the camera set by `aim`, then onRendered.
function renderOnce(view, aim) {
  if (view.pending) return;
  view.pending = true;
  requestAnimationFrame(() => {
    view.pending = false;
    fitCanvas(view.renderer, view.canvas);
    aim();
    view.camera.updateProjectionMatrix();
    view.renderer.render(view.scene, view.camera);
    if (view.onRendered) view.onRendered();
  });
}

function fitCanvas(renderer, canvas) {
  const w = Math.max(1, canvas.clientWidth), h = Math.max(1, canvas.clientHeight);
  if (canvas.width !== Math.round(w * renderer.getPixelRatio()) || canvas.height !== Math.round(h * renderer.getPixelRatio())) {
    renderer.setSize(w, h, false);
    return true;
  }
  return false;
}

export class ModelView {
  constructor(canvas, onPick) {
    this.canvas = canvas;
    this.onPick = onPick;
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(0x1c1c20, 1);
    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(40, 1, 0.01, 1000);
    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x404048, 1.6));
    this.light = new THREE.DirectionalLight(0xffffff, 1.8);
    this.camera.add(this.light);
    this.light.position.set(1, 2, 3);
    this.scene.add(this.camera);
    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.listenToKeyEvents(canvas);
    this.controls.addEventListener('change', () => this.render());
    this.checker = checkerTexture();
    this.mode = 'checker';
    this.mesh = null;
    this.asset = null;
    this.pickMesh = null;
    this.seams = null;
    onCleanClick(canvas, (e) => this.pick(e));
    new ResizeObserver(() => this.render()).observe(canvas);
  }

  // The worker's arrays; `asset` (optional) a GLTFLoader result with the asset's own materials.
  show(mesh, asset) {
    this.clear();
    this.data = mesh;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(mesh.position, 3));
    g.setAttribute('normal', new THREE.BufferAttribute(mesh.normal, 3));
    g.setAttribute('uv', new THREE.BufferAttribute(mesh.uv, 2));
    g.setAttribute('color', new THREE.BufferAttribute(new Uint8Array(9 * mesh.faces), 3, true));
    g.computeBoundingSphere();
    this.materials = {
      checker: new THREE.MeshStandardMaterial({ map: this.checker, roughness: 0.85, side: THREE.DoubleSide }),
      heat: new THREE.MeshStandardMaterial({ vertexColors: true, roughness: 0.9, side: THREE.DoubleSide }),
    };
    this.mesh = new THREE.Mesh(g, this.materials.checker);
    this.scene.add(this.mesh);
    const s = new THREE.BufferGeometry();
    s.setAttribute('position', new THREE.BufferAttribute(mesh.seam3d, 3));
    this.seams = new THREE.LineSegments(s, new THREE.LineBasicMaterial({ color: 0xff3355 }));
    this.seams.renderOrder = 1;
    this.scene.add(this.seams);
    this.asset = asset || null;
    if (this.asset) {
      this.asset.visible = false;
      this.scene.add(this.asset);
    }
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
    this.pickMesh = new THREE.Mesh(pg, new THREE.MeshBasicMaterial({
      color: rgb(PICK), side: THREE.DoubleSide, depthTest: false, transparent: true, opacity: 0.9,
    }));
    this.pickMesh.visible = false;
    this.pickMesh.renderOrder = 2;
    this.scene.add(this.pickMesh);
    this.frame();
    this.setMode(this.mode);
  }

  clear() {
    for (const o of [this.mesh, this.seams, this.asset, this.pickMesh]) {
      if (!o) continue;
      this.scene.remove(o);
      o.traverse((c) => {
        if (c.geometry) c.geometry.dispose();
        if (c.material) [].concat(c.material).forEach((m) => m.dispose());
      });
    }
    this.mesh = this.seams = this.asset = this.pickMesh = null;
    this.data = null;
    this.textureShown = undefined;
    this.render();
  }

  frame() {
    const box = this.textureShown
      ? new THREE.Box3().setFromObject(this.asset)
      : new THREE.Box3().setFromBufferAttribute(this.mesh.geometry.getAttribute('position'));
    const centre = box.getCenter(new THREE.Vector3());
    const radius = Math.max(1e-9, box.getSize(new THREE.Vector3()).length() / 2);
    this.camera.near = radius / 100;
    this.camera.far = radius * 100;
    this.camera.position.copy(centre).add(new THREE.Vector3(0.6, 0.45, 1).normalize().multiplyScalar(radius * 2.6));
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(centre);
    this.controls.update();
  }

  hasTextures() { return this.asset !== null; }

  // 'checker', 'texture' (the glTF's own materials), or a heat map: 'angle', 'area', 'stretch'.
  setMode(mode) {
    this.mode = mode;
    if (!this.mesh) return;
    const texture = mode === 'texture' && this.asset !== null;
    // The asset as authored, with its node transforms: the seams and the picked face (drawn
    // on each mesh in its own coordinates) are hidden, and the view frames the asset.
    const was = this.textureShown;
    this.textureShown = texture;
    this.mesh.visible = !texture;
    this.seams.visible = this.seamsOn !== false && !texture;
    if (this.asset) this.asset.visible = texture;
    if (texture) this.pickMesh.visible = false;
    if (was !== undefined && was !== texture) this.frame();
    if (mode === 'checker' || texture) {
      this.mesh.material = this.materials.checker;
    } else {
      const colors = this.mesh.geometry.getAttribute('color');
      colors.array.set(faceColors(this.data, mode));
      colors.needsUpdate = true;
      this.mesh.material = this.materials.heat;
    }
    this.render();
  }

  setSeams(on) {
    this.seamsOn = on;
    if (this.seams) this.seams.visible = on && !this.textureShown;
    this.render();
  }

  highlight(face) {
    if (!this.pickMesh) return;
    if (face === null || face < 0 || this.textureShown) {
      this.pickMesh.visible = false;
    } else {
      const p = this.pickMesh.geometry.getAttribute('position');
      p.array.set(this.data.position.subarray(9 * face, 9 * face + 9));
      p.needsUpdate = true;
      this.pickMesh.geometry.computeBoundingSphere();
      this.pickMesh.visible = true;
    }
    this.render();
  }

  pick(e) {
    if (!this.mesh || this.textureShown) return;
    const r = this.canvas.getBoundingClientRect();
    const ndc = new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
    const ray = new THREE.Raycaster();
    ray.setFromCamera(ndc, this.camera);
    const hit = ray.intersectObject(this.mesh, false)[0];
    this.onPick(hit ? hit.faceIndex : null);
  }

  render() {
    renderOnce(this, () => {
      this.camera.aspect = this.canvas.clientWidth / Math.max(1, this.canvas.clientHeight);
    });
  }
}

export class UvView {
  constructor(canvas, onPick) {
    this.canvas = canvas;
    this.onPick = onPick;
    // No antialiasing and no colour conversion: the fills are the chart colours exactly.
    this.renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
    this.renderer.outputColorSpace = THREE.LinearSRGBColorSpace;
    this.renderer.setPixelRatio(1);
    this.renderer.setClearColor(rgb(UV_BACKGROUND), 1);
    this.scene = new THREE.Scene();
    this.camera = new THREE.OrthographicCamera(0, 1, 1, 0, -1, 1);
    this.colorMode = 'chart';
    this.overlays = true;
    this.view = { cx: 0.5, cy: 0.5, scale: 1.08 };  // the centre and the UV span of the shorter side
    this.objects = [];
    this.overlayObjects = [];
    this.bindInput();
    new ResizeObserver(() => this.render()).observe(canvas);
  }

  material(color, extra = {}) {
    return new THREE.MeshBasicMaterial({ color: rgb(color), side: THREE.DoubleSide, ...extra });
  }

  show(mesh) {
    this.clear();
    this.data = mesh;
    const n = mesh.faces;
    const xyz = new Float32Array(9 * n);
    for (let i = 0, j = 0; i < 6 * n; i += 2, j += 3) {
      xyz[j] = mesh.uv[i];
      xyz[j + 1] = mesh.uv[i + 1];
    }
    this.xyz = xyz;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(xyz, 3));
    g.setAttribute('color', new THREE.BufferAttribute(new Uint8Array(9 * n), 3, true));
    this.fill = new THREE.Mesh(g, new THREE.MeshBasicMaterial({ vertexColors: true, side: THREE.DoubleSide }));
    this.add(this.fill, false);
    const square = new THREE.BufferGeometry();
    square.setAttribute('position', new THREE.BufferAttribute(new Float32Array([0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0]), 3));
    const outline = new THREE.LineLoop(square, new THREE.LineBasicMaterial({ color: rgb(OUTLINE) }));
    outline.renderOrder = 4;
    this.add(outline, true);
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.BufferAttribute(new Float32Array(9), 3));
    this.pickMesh = new THREE.Mesh(pg, this.material(PICK));
    this.pickMesh.renderOrder = 5;
    this.pickMesh.visible = false;
    this.add(this.pickMesh, true);
    this.setGroup(mesh.groupNames.length > 1 ? 0 : -1);
    this.setColor(this.colorMode);
    this.setOverlays(this.overlays);
  }

  // Which glTF mesh's layout is drawn (-1: all; each mesh has a texture space of its own, so
  // their layouts lie over each other). The flips, overlaps and seams follow.
  setGroup(g) {
    const mesh = this.data;
    this.group = g;
    const from = g < 0 ? 0 : mesh.groupStart[g], to = g < 0 ? mesh.faces : mesh.groupStart[g + 1];
    this.fill.geometry.setDrawRange(3 * from, 3 * (to - from));
    for (const o of this.groupObjects || []) {
      this.scene.remove(o);
      this.objects.splice(this.objects.indexOf(o), 1);
      this.overlayObjects.splice(this.overlayObjects.indexOf(o), 1);
      o.geometry.dispose();
      o.material.dispose();
    }
    this.groupObjects = [];
    const subset = (flags, color, order) => {
      let count = 0;
      for (let t = from; t < to; ++t) count += flags[t];
      if (count === 0) return;
      const a = new Float32Array(9 * count);
      for (let t = from, k = 0; t < to; ++t) if (flags[t]) a.set(this.xyz.subarray(9 * t, 9 * t + 9), 9 * k++);
      const sg = new THREE.BufferGeometry();
      sg.setAttribute('position', new THREE.BufferAttribute(a, 3));
      const m = new THREE.Mesh(sg, this.material(color));
      m.renderOrder = order;
      this.groupObjects.push(m);
    };
    subset(mesh.overlap, OVERLAP, 1);
    subset(mesh.flipped, FLIP, 2);
    const segs = mesh.seamGroup.length;
    let count = 0;
    for (let i = 0; i < segs; ++i) count += g < 0 || mesh.seamGroup[i] === g ? 1 : 0;
    const sxyz = new Float32Array(6 * count);
    for (let i = 0, j = 0; i < segs; ++i) {
      if (g >= 0 && mesh.seamGroup[i] !== g) continue;
      sxyz.set([mesh.seamUv[4 * i], mesh.seamUv[4 * i + 1], 0, mesh.seamUv[4 * i + 2], mesh.seamUv[4 * i + 3], 0], 6 * j++);
    }
    const sg = new THREE.BufferGeometry();
    sg.setAttribute('position', new THREE.BufferAttribute(sxyz, 3));
    const seams = new THREE.LineSegments(sg, new THREE.LineBasicMaterial({ color: rgb(SEAM) }));
    seams.renderOrder = 3;
    this.groupObjects.push(seams);
    for (const o of this.groupObjects) this.add(o, true);
    this.setOverlays(this.overlays);
  }

  add(object, overlay) {
    this.scene.add(object);
    this.objects.push(object);
    if (overlay) this.overlayObjects.push(object);
  }

  clear() {
    for (const o of this.objects) {
      this.scene.remove(o);
      o.geometry.dispose();
      o.material.dispose();
    }
    this.objects = [];
    this.overlayObjects = [];
    this.groupObjects = [];
    this.data = null;
    this.pickMesh = null;
    this.picked = null;
    this.render();
  }

  setColor(mode) {
    this.colorMode = mode;
    if (!this.data) return;
    const colors = this.fill.geometry.getAttribute('color');
    colors.array.set(faceColors(this.data, mode));
    colors.needsUpdate = true;
    this.render();
  }

  setOverlays(on) {
    this.overlays = on;
    for (const o of this.overlayObjects) o.visible = on && (o !== this.pickMesh || this.picked !== null);
    this.render();
  }

  highlight(face) {
    this.picked = face === null || face < 0 ? null : face;
    if (!this.pickMesh) return;
    if (this.picked !== null) {
      const p = this.pickMesh.geometry.getAttribute('position');
      p.array.set(this.xyz.subarray(9 * face, 9 * face + 9));
      p.needsUpdate = true;
      this.pickMesh.geometry.computeBoundingSphere();
    }
    this.pickMesh.visible = this.overlays && this.picked !== null;
    this.render();
  }

  reset() {
    this.view = { cx: 0.5, cy: 0.5, scale: 1.08 };
    this.render();
  }

  // The UV point under a client position.
  toUv(clientX, clientY) {
    const r = this.canvas.getBoundingClientRect();
    const { left, right, top, bottom } = this.bounds();
    return [left + ((clientX - r.left) / r.width) * (right - left), top + ((clientY - r.top) / r.height) * (bottom - top)];
  }

  bounds() {
    const w = Math.max(1, this.canvas.clientWidth), h = Math.max(1, this.canvas.clientHeight);
    const unit = this.view.scale / Math.min(w, h);  // UV units per CSS pixel
    return {
      left: this.view.cx - (w / 2) * unit, right: this.view.cx + (w / 2) * unit,
      top: this.view.cy + (h / 2) * unit, bottom: this.view.cy - (h / 2) * unit,
    };
  }

  zoom(factor, clientX, clientY) {
    const before = clientX === undefined ? [this.view.cx, this.view.cy] : this.toUv(clientX, clientY);
    this.view.scale = Math.min(4, Math.max(1e-4, this.view.scale * factor));
    if (clientX !== undefined) {
      const after = this.toUv(clientX, clientY);
      this.view.cx += before[0] - after[0];
      this.view.cy += before[1] - after[1];
    }
    this.render();
  }

  bindInput() {
    const c = this.canvas;
    c.addEventListener('wheel', (e) => {
      e.preventDefault();
      this.zoom(Math.exp(e.deltaY * 0.0015), e.clientX, e.clientY);
    }, { passive: false });
    let drag = null;
    c.addEventListener('pointerdown', (e) => {
      drag = { x: e.clientX, y: e.clientY, cx: this.view.cx, cy: this.view.cy };
      c.setPointerCapture(e.pointerId);
    });
    c.addEventListener('pointermove', (e) => {
      if (!drag) return;
      const unit = this.view.scale / Math.min(c.clientWidth, c.clientHeight);
      this.view.cx = drag.cx - (e.clientX - drag.x) * unit;
      this.view.cy = drag.cy + (e.clientY - drag.y) * unit;
      this.render();
    });
    c.addEventListener('pointerup', () => { drag = null; });
    onCleanClick(c, (e) => this.pick(e));
    c.addEventListener('dblclick', () => this.reset());
    c.addEventListener('keydown', (e) => {
      const step = this.view.scale * 0.1;
      const keys = {
        '+': () => this.zoom(1 / 1.25), '=': () => this.zoom(1 / 1.25), '-': () => this.zoom(1.25),
        ArrowLeft: () => { this.view.cx -= step; }, ArrowRight: () => { this.view.cx += step; },
        ArrowUp: () => { this.view.cy += step; }, ArrowDown: () => { this.view.cy -= step; },
        0: () => this.reset(),
      };
      if (keys[e.key]) {
        e.preventDefault();
        keys[e.key]();
        this.render();
      }
    });
  }

  // The face under the pointer: the last drawn one containing the point (as the fill shows it).
  pick(e) {
    if (!this.data) return;
    const [u, v] = this.toUv(e.clientX, e.clientY);
    const a = this.data.uv;
    let found = null;
    const from = this.group < 0 ? 0 : this.data.groupStart[this.group];
    const to = this.group < 0 ? this.data.faces : this.data.groupStart[this.group + 1];
    for (let t = to - 1; t >= from && found === null; --t) {
      const i = 6 * t;
      const x0 = a[i], y0 = a[i + 1], x1 = a[i + 2], y1 = a[i + 3], x2 = a[i + 4], y2 = a[i + 5];
      if (u < Math.min(x0, x1, x2) || u > Math.max(x0, x1, x2) || v < Math.min(y0, y1, y2) || v > Math.max(y0, y1, y2)) continue;
      const d0 = (x1 - x0) * (v - y0) - (u - x0) * (y1 - y0);
      const d1 = (x2 - x1) * (v - y1) - (u - x1) * (y2 - y1);
      const d2 = (x0 - x2) * (v - y2) - (u - x2) * (y0 - y2);
      if ((d0 >= 0 && d1 >= 0 && d2 >= 0) || (d0 <= 0 && d1 <= 0 && d2 <= 0)) found = t;
    }
    this.onPick(found);
  }

  render() {
    renderOnce(this, () => Object.assign(this.camera, this.bounds()));
  }
}

// The glTF result with its own materials, for the 'texture' mode (Draco decoded in a worker).
export async function loadAsset(arrayBuffer) {
  const draco = new DRACOLoader();
  draco.setDecoderPath('/ui/three/draco/');
  const loader = new GLTFLoader();
  loader.setDRACOLoader(draco);
  try {
    const gltf = await loader.parseAsync(arrayBuffer, '');
    return gltf.scene;
  } finally {
    draco.dispose();
  }
}
