// Runs the Khronos glTF-Validator on each file; prints one JSON line per file
// ({file, errors, warnings, infos, messages}) and exits 1 if any file has an
// error or a warning.
import { readFile } from 'node:fs/promises';
import { dirname, join } from 'node:path';
import validator from 'gltf-validator';

let bad = false;
for (const file of process.argv.slice(2)) {
  // External buffers and images load relative to the file, as a client would.
  const externalResourceFunction = async (uri) => new Uint8Array(await readFile(join(dirname(file), decodeURIComponent(uri))));
  const report = await validator.validateBytes(new Uint8Array(await readFile(file)), { uri: file, maxIssues: 50, externalResourceFunction });
  const { numErrors, numWarnings, numInfos, messages } = report.issues;
  console.log(JSON.stringify({ file, errors: numErrors, warnings: numWarnings, infos: numInfos,
    messages: messages.map((m) => `${m.severity === 0 ? 'error' : m.severity === 1 ? 'warning' : 'info'} ${m.code} ${m.pointer ?? ''}: ${m.message}`) }));
  if (numErrors > 0 || numWarnings > 0) bad = true;
}
process.exit(bad ? 1 : 0);
