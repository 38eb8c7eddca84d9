// Validates every .glb / .gltf given (files, or folders searched recursively) with the Khronos
// glTF-Validator; prints errors, warnings and infos per file and exits 1 if any file has an error.
import fs from 'node:fs';
import path from 'node:path';
import validator from 'gltf-validator';

function collect(p, out) {
  if (fs.statSync(p).isDirectory()) {
    for (const e of fs.readdirSync(p).sort()) collect(path.join(p, e), out);
  } else if (/\.(glb|gltf)$/i.test(p)) {
    out.push(p);
  }
  return out;
}

const files = process.argv.slice(2).flatMap((p) => collect(p, []));
if (files.length === 0) {
  console.error('usage: node validate.mjs FILE_OR_DIR...');
  process.exit(2);
}
let failed = 0;
for (const f of files) {
  const dir = path.dirname(f);
  const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)), {
    uri: path.basename(f),
    maxIssues: 0,
    externalResourceFunction: (uri) =>
      new Promise((resolve, reject) => {
        try { resolve(new Uint8Array(fs.readFileSync(path.join(dir, decodeURIComponent(uri))))); } catch (e) { reject(e); }
      }),
  });
  const i = report.issues;
  console.log(`${f}: ${i.numErrors} errors, ${i.numWarnings} warnings, ${i.numInfos} infos`);
  for (const m of i.messages.filter((m) => m.severity <= 1)) {
    console.log(`  ${m.severity === 0 ? 'error' : 'warning'} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  if (i.numErrors > 0) failed++;
}
console.log(`${files.length - failed} of ${files.length} files have no errors`);
process.exit(failed ? 1 : 0);
