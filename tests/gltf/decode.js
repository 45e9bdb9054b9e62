// node decode.js NODE_MODULES_DIR FILE: reads FILE with gltf-transform (Draco decoded by
// draco3dgltf) and prints, per mesh and primitive, the mode, indices and every attribute's
// values as one JSON document. An independent decoder for the round-trip tests.
const path = require('path');
const modules = process.argv[2];
const file = process.argv[3];
(async () => {
  const core = await import(path.join(modules, '@gltf-transform/core/dist/index.js'));
  const ext = await import(path.join(modules, '@gltf-transform/extensions/dist/index.js'));
  const draco3d = require(path.join(modules, 'draco3dgltf'));
  const io = new core.NodeIO()
    .registerExtensions(ext.ALL_EXTENSIONS)
    .registerDependencies({'draco3d.decoder': await draco3d.createDecoderModule()});
  const doc = await io.read(file);
  const out = {meshes: []};
  for (const mesh of doc.getRoot().listMeshes()) {
    const prims = [];
    for (const prim of mesh.listPrimitives()) {
      const p = {mode: prim.getMode(), attributes: {}};
      const idx = prim.getIndices();
      if (idx) p.indices = Array.from(idx.getArray());
      for (const name of prim.listSemantics()) {
        const a = prim.getAttribute(name);
        p.attributes[name] = {size: a.getElementSize(), values: Array.from(a.getArray())};
      }
      prims.push(p);
    }
    out.meshes.push({primitives: prims});
  }
  console.log(JSON.stringify(out));
})().catch((e) => {
  console.error(String(e && e.stack || e));
  process.exit(2);
});
