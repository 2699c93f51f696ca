// Decodes a GLB with glTF-Transform and Google's draco3dgltf (WASM), independent
// of worldsmith's own decoder, and prints JSON: per node its name, translation,
// extras, and the decoded POSITION array with the accessor's min/max as stored.
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import draco3d from 'draco3dgltf';

const io = new NodeIO().registerExtensions(ALL_EXTENSIONS).registerDependencies({
  'draco3d.decoder': await draco3d.createDecoderModule(),
});
const file = process.argv[2];
const json = (await io.readAsJSON(file)).json;  // the file's own JSON, before decoding
const doc = await io.read(file);
const nodes = doc.getRoot().listNodes().map((node, k) => {
  const prim = node.getMesh().listPrimitives()[0];
  const pos = prim.getAttribute('POSITION');
  const stored = json.accessors[json.meshes[json.nodes[k].mesh].primitives[0].attributes.POSITION];
  return {
    name: node.getName(), translation: node.getTranslation(), extras: node.getExtras(),
    positions: Array.from(pos.getArray()), indices: Array.from(prim.getIndices().getArray()),
    normals: Array.from(prim.getAttribute('NORMAL').getArray()),
    stored_min: stored.min, stored_max: stored.max,
  };
});
console.log(JSON.stringify({ extensionsUsed: json.extensionsUsed ?? [], extensionsRequired: json.extensionsRequired ?? [], nodes }));
