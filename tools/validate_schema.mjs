// Validates JSON files against a JSON Schema (draft 2020-12) with Ajv in strict
// mode, all errors reported:
//
//   node tools/validate_schema.mjs SCHEMA JSON...
//
// Prints one line per file, "FILE: valid" or "FILE: invalid: " and every error
// as JSON pointer and message, "; "-separated. Exits 0 when every file is
// valid, 1 when one is not (or is not JSON), 2 when the schema does not read
// or compile (or on a usage error).
import { readFileSync } from 'node:fs';
import Ajv2020 from 'ajv/dist/2020.js';

const [schemaPath, ...files] = process.argv.slice(2);
if (!schemaPath || files.length === 0) {
  console.error('usage: node validate_schema.mjs SCHEMA JSON...');
  process.exit(2);
}

function readJson(path) {
  return JSON.parse(readFileSync(path, 'utf8'));
}

let validate;
try {
  const ajv = new Ajv2020({ strict: true, allErrors: true });
  validate = ajv.compile(readJson(schemaPath));
} catch (e) {
  console.error(`${schemaPath}: the schema does not compile: ${e.message}`);
  process.exit(2);
}

// An error as a line's part: where, what, and the detail Ajv keeps in params.
function describe(e) {
  let detail = '';
  if (e.keyword === 'additionalProperties') detail = ` (${JSON.stringify(e.params.additionalProperty)})`;
  else if (e.keyword === 'enum') detail = ` (${e.params.allowedValues.map((v) => JSON.stringify(v)).join(', ')})`;
  else if (e.keyword === 'const') detail = ` (${JSON.stringify(e.params.allowedValue)})`;
  else if (e.keyword === 'propertyNames') detail = ` (${JSON.stringify(e.params.propertyName)})`;
  const where = e.instancePath || '/';
  return `${where}${e.propertyName === undefined ? '' : ` property name ${JSON.stringify(e.propertyName)}`} ${e.message}${detail}`;
}

let bad = false;
for (const file of files) {
  let data;
  try {
    data = readJson(file);
  } catch (e) {
    console.log(`${file}: invalid: not JSON: ${e.message}`);
    bad = true;
    continue;
  }
  if (validate(data)) {
    console.log(`${file}: valid`);
  } else {
    console.log(`${file}: invalid: ${validate.errors.map(describe).join('; ')}`);
    bad = true;
  }
}
process.exit(bad ? 1 : 0);
