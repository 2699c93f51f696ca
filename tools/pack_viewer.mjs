// Puts the offline viewer into an existing environment pack:
//   node tools/pack_viewer.mjs PACKDIR
// The reference for what `worldsmith build` writes (viewer/PACKING.md):
// the viewer's static files, viewer/pack.js (manifest and QA report), and one
// classic-script wrapper per file the page reads, since a page opened from
// file:// can neither fetch() local files nor import local ES modules.
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const repo = path.dirname(here);
const three = path.join(here, 'node_modules', 'three');

// Library key (viewer/data/lib/<name>.js) -> file in the pinned npm package.
export const LIBS = {
  'lib/three.core.js': 'build/three.core.js',
  'lib/three.module.js': 'build/three.module.js',
  'lib/BufferGeometryUtils.js': 'examples/jsm/utils/BufferGeometryUtils.js',
  'lib/SkeletonUtils.js': 'examples/jsm/utils/SkeletonUtils.js',
  'lib/GLTFLoader.js': 'examples/jsm/loaders/GLTFLoader.js',
  'lib/DRACOLoader.js': 'examples/jsm/loaders/DRACOLoader.js',
  'lib/OrbitControls.js': 'examples/jsm/controls/OrbitControls.js',
  'lib/draco_wasm_wrapper.js': 'examples/jsm/libs/draco/gltf/draco_wasm_wrapper.js',
  'lib/draco_decoder.wasm': 'examples/jsm/libs/draco/gltf/draco_decoder.wasm',
};
export const STATIC = ['index.html', 'viewer.js', 'style.css'];

// Pack files the viewer reads through wrappers: every .glb, and the PNGs
// directly in landscape/layers/ and landscape/masks/ (the overlays).
export function wrappedPaths(manifest) {
  return (manifest.files || []).map(f => f.path).filter(p =>
    p.endsWith('.glb') || /^landscape\/(layers|masks)\/[^/]+\.png$/.test(p));
}

// The one wrapper format: a classic script calling worldsmith_file(key, base64).
export function wrapper(key, bytes) {
  return `worldsmith_file(${JSON.stringify(key)},"${Buffer.from(bytes).toString('base64')}");\n`;
}

function write(file, text) {
  fs.mkdirSync(path.dirname(file), { recursive: true });
  fs.writeFileSync(file, text);
}

function main() {
  const pack = process.argv[2];
  if (!pack) { console.error('usage: node tools/pack_viewer.mjs PACKDIR'); process.exit(2); }
  const out = path.join(pack, 'viewer');
  fs.rmSync(out, { recursive: true, force: true });
  for (const f of STATIC) write(path.join(out, f), fs.readFileSync(path.join(repo, 'viewer', f)));
  write(path.join(out, 'lib', 'LICENSE-three.txt'), fs.readFileSync(path.join(three, 'LICENSE')));

  const manifest = fs.readFileSync(path.join(pack, 'manifest.json'));
  const qaPath = path.join(pack, 'qa', 'report.json');
  const qa = fs.existsSync(qaPath) ? fs.readFileSync(qaPath) : 'null';
  write(path.join(out, 'pack.js'), `worldsmith_pack(${manifest},\n${qa});\n`);

  for (const [key, file] of Object.entries(LIBS))
    write(path.join(out, 'data', key + '.js'), wrapper(key, fs.readFileSync(path.join(three, file))));
  for (const p of wrappedPaths(JSON.parse(manifest)))
    write(path.join(out, 'data', p + '.js'), wrapper(p, fs.readFileSync(path.join(pack, p))));
}

if (process.argv[1] === fileURLToPath(import.meta.url)) main();
