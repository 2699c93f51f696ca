// The Khronos glTF-Validator over every .glb and .gltf under the directories
// given, one file after another in this one process (the yardstick
// bench/qa.sh times `worldsmith qa` against). Prints one JSON line: files,
// their errors, warnings and infos, and the files with an error. Exit 0 when
// every file was read, whatever it holds; 2 for bad arguments.
//
//   node bench/validate_all.mjs DIR...   (run from a directory where the
//   project's pinned gltf-validator resolves, or with NODE_PATH=tools/node_modules)
import { readFile, readdir } from 'node:fs/promises';
import { dirname, join, resolve } from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

// The pinned validator in tools/node_modules, wherever this is run from.
const here = dirname(fileURLToPath(import.meta.url));
const validator = createRequire(join(here, '..', 'tools', 'package.json'))('gltf-validator');

async function walk(dir, out) {
  for (const entry of await readdir(dir, { withFileTypes: true })) {
    const path = join(dir, entry.name);
    if (entry.isDirectory()) await walk(path, out);
    else if (entry.isFile() && /\.(glb|gltf)$/i.test(entry.name)) out.push(path);
  }
  return out;
}

if (process.argv.length < 3) {
  console.error('usage: node validate_all.mjs DIR...');
  process.exit(2);
}
const files = [];
for (const dir of process.argv.slice(2)) await walk(resolve(dir), files);
files.sort();

const total = { files: files.length, errors: 0, warnings: 0, infos: 0, files_with_errors: 0 };
const t0 = process.hrtime.bigint();
for (const file of files) {
  const base = dirname(file);
  const report = await validator.validateBytes(new Uint8Array(await readFile(file)), {
    uri: file,
    maxIssues: 10,
    externalResourceFunction: async (uri) => new Uint8Array(await readFile(join(base, decodeURIComponent(uri)))),
  });
  const { numErrors, numWarnings, numInfos } = report.issues;
  total.errors += numErrors, total.warnings += numWarnings, total.infos += numInfos;
  if (numErrors > 0) total.files_with_errors += 1;
}
total.seconds = Number(process.hrtime.bigint() - t0) / 1e9;
console.log(JSON.stringify(total));
