// The Khronos glTF-Validator (npm gltf-validator) over every .glb and
// .gltf file of a folder: each must have 0 errors and 0 warnings.
//
//   node validate.mjs DIR
//
// Prints one line per file with its counts (and the messages of any error
// or warning), then "N passed, N failed"; exits 1 when any file failed.
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

const dir = process.argv[2];
if (!dir) {
  console.error('usage: node validate.mjs DIR');
  process.exit(2);
}
const files = fs.readdirSync(dir).filter((f) => /\.(glb|gltf)$/.test(f)).sort();
let passed = 0;
let failed = 0;
for (const file of files) {
  const bytes = new Uint8Array(fs.readFileSync(path.join(dir, file)));
  const report = await validator.validateBytes(bytes, {
    uri: file,
    maxIssues: 0,
    // Buffers are embedded (data URIs) or in the GLB: nothing external.
    externalResourceFunction: (uri) => Promise.reject(new Error(`external resource ${uri}`)),
  });
  const { numErrors, numWarnings, numInfos, numHints } = report.issues;
  const ok = numErrors === 0 && numWarnings === 0;
  console.log(`${ok ? 'ok' : 'FAILED'} ${file}: ${numErrors} errors, ${numWarnings} warnings, ${numInfos} infos, ${numHints} hints`);
  for (const m of report.issues.messages) {
    if (m.severity <= 1 || !ok) console.log(`  [${m.severity}] ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  if (ok) passed += 1;
  else failed += 1;
}
if (files.length === 0) {
  console.log(`no .glb or .gltf files in ${dir}`);
  failed += 1;
}
console.log(`validator: ${passed} passed, ${failed} failed`);
process.exit(failed === 0 ? 0 : 1);
