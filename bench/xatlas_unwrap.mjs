// node bench/xatlas_unwrap.mjs IN.glb OUT.glb: xatlas through gltf-transform's own unwrap() (the
// code `gltf-transform unwrap IN OUT --overwrite` runs, defaults included), except that the layout
// is written uniformly scaled. unwrap() divides u by the atlas width and v by its height, which
// stretches a non-square atlas to fill [0,1]^2; here both getters answer the longer side, so the
// file holds xatlas' charts at one scale in a corner of the square, and packing efficiency read
// from it is chart area over the square of the longer side (what a square texture of that size
// would hold). Prints one JSON line: per atlas (one per glTF mesh, unwrap's groupBy "mesh") its
// width and height in texels, so the stretched efficiency can be recovered (x longer^2 / (w h)).
import { createRequire } from 'node:module';
import path from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const nodeDir = process.env.NODE_TOOLS ?? path.join(here, '..', 'tools', 'node');
const resolve = createRequire(path.join(nodeDir, 'package.json')).resolve;
const load = (name) => import(pathToFileURL(resolve(name)).href);

const [input, output] = process.argv.slice(2);
if (!input || !output) {
  console.error('usage: node bench/xatlas_unwrap.mjs IN.glb OUT.glb');
  process.exit(2);
}
const { NodeIO } = await load('@gltf-transform/core');
const { ALL_EXTENSIONS } = await load('@gltf-transform/extensions');
const { unwrap } = await load('@gltf-transform/functions');
const watlas = await load('watlas');

const sizes = [];
class UniformAtlas extends watlas.Atlas {
  generate(...args) {
    super.generate(...args);
    sizes.push([super.width, super.height]);
  }
  get width() { return Math.max(super.width, super.height); }
  get height() { return Math.max(super.width, super.height); }
}

const io = new NodeIO().registerExtensions(ALL_EXTENSIONS);
const document = await io.read(input);
await document.transform(unwrap({ watlas: { Initialize: watlas.Initialize, Atlas: UniformAtlas }, overwrite: true }));
await io.write(output, document);
console.log(JSON.stringify({ atlases: sizes }));
