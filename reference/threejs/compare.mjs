// Compares `rigkit skin --method lbs` with three.js (skin_reference.mjs) on every glTF model of the
// data folder: the rest pose and every clip at the times of `clipTimes`.
//
//   node compare.mjs [MODEL ...]        (default: every .glb/.gltf in $RIGKIT_DATA/gltf)
//
// Passes when, for every case, max over vertices of |rigkit - three| (Euclidean, world space) is at
// most 1e-5 x the diagonal of the model's rest-pose skinned bounding box. With RIGKIT_CLIP_ERROR=E
// rigkit loads the clips compressed (`rigkit --clip-error E`, 3 cm shell) and the tolerance grows
// by the bound carried to the model's size, E (1 + diagonal / 0.03 m). The data folder is
// $RIGKIT_DATA, default ../shared/data beside the project root; when it is absent the test is
// skipped, unless CI=true. The binary is $RIGKIT_BIN, default target/release/rigkit.

import { execFile } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';

import { forEachCase } from './skin_reference.mjs';

const TOLERANCE = 1e-5;
const CLIP_ERROR = process.env.RIGKIT_CLIP_ERROR ? Number(process.env.RIGKIT_CLIP_ERROR) : null;
const tolerance = (diag) => TOLERANCE + (CLIP_ERROR === null ? 0 : (CLIP_ERROR * (1 + diag / 0.03)) / diag);
const projectRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const rigkit = process.env.RIGKIT_BIN ?? path.join(projectRoot, 'target/release/rigkit');
const run = promisify(execFile);

function models() {
  const args = process.argv.slice(2);
  if (args.length > 0) return args;
  const data = process.env.RIGKIT_DATA ?? path.join(projectRoot, '../shared/data');
  const dir = path.join(data, 'gltf');
  if (!existsSync(dir)) {
    if (process.env.CI === 'true') {
      console.error(`three.js comparison: data folder ${dir} is missing, and CI=true requires it`);
      process.exit(1);
    }
    console.log(`three.js comparison skipped: ${dir} not found (set RIGKIT_DATA)`);
    process.exit(0);
  }
  return readdirSync(dir)
    .filter((f) => /\.(glb|gltf)$/i.test(f))
    .sort()
    .map((f) => path.join(dir, f));
}

/** Largest vertex distance between two results, or a string saying why they cannot be compared. */
function maxDistance(ours, theirs) {
  if (ours.meshes.length !== theirs.meshes.length) {
    return `rigkit wrote ${ours.meshes.length} skinned primitives, three.js has ${theirs.meshes.length}`;
  }
  let max = 0;
  for (const [k, t] of theirs.meshes.entries()) {
    const o = ours.meshes[k];
    const id = (m) => `node '${m.node}' mesh ${m.mesh} primitive ${m.primitive}`;
    if (o.node !== t.node || o.mesh !== t.mesh || o.primitive !== t.primitive) {
      return `entry ${k} is ${id(o)} in rigkit, ${id(t)} in three.js`;
    }
    if (o.positions.length !== t.positions.length) {
      return `${id(t)}: rigkit has ${o.positions.length} vertices, three.js ${t.positions.length}`;
    }
    for (const [i, p] of t.positions.entries()) {
      const q = o.positions[i];
      max = Math.max(max, Math.hypot(q[0] - p[0], q[1] - p[1], q[2] - p[2]));
    }
  }
  return max;
}

async function compareModel(model, tmp) {
  const out = path.join(tmp, 'rigkit.json');
  let cases = 0;
  let worst = 0;
  let worstCase = '';
  const failures = [];
  const diagonal = await forEachCase(model, async ({ clipIndex, result }, diag) => {
    cases++;
    const label = clipIndex === null ? 'rest pose' : `clip ${clipIndex} '${result.clip ?? "(unnamed)"}' t=${result.time}`;
    const args = ['skin', model, '--method', 'lbs', '--out', out];
    if (CLIP_ERROR !== null) args.unshift('--clip-error', String(CLIP_ERROR));
    if (clipIndex !== null) args.push('--clip', String(clipIndex), '--time', String(result.time - result.start));
    try {
      await run(rigkit, args);
    } catch (e) {
      failures.push(`${label}: rigkit failed: ${(e.stderr || e.message).trim()}`);
      return;
    }
    const d = maxDistance(JSON.parse(readFileSync(out, 'utf8')), result);
    if (typeof d === 'string') {
      failures.push(`${label}: ${d}`);
      return;
    }
    if (d / diag > worst) {
      worst = d / diag;
      worstCase = label;
    }
    if (!(d <= tolerance(diag) * diag)) failures.push(`${label}: max error ${d.toExponential(3)} = ${(d / diag).toExponential(3)} x diagonal`);
  });
  const verdict = failures.length === 0 ? 'pass' : 'FAIL';
  console.log(
    `${path.basename(model).padEnd(24)} ${String(cases).padStart(4)} cases  diag ${diagonal.toPrecision(5).padStart(8)}  ` +
      `max error/diag ${worst.toExponential(2)}${worstCase ? ` (${worstCase})` : ''}  ${verdict}`,
  );
  for (const f of failures.slice(0, 10)) console.log(`    ${f}`);
  if (failures.length > 10) console.log(`    ... and ${failures.length - 10} more`);
  return failures.length === 0;
}

async function main() {
  const list = models();
  if (!existsSync(rigkit)) {
    console.error(`three.js comparison: ${rigkit} not found (run cargo build --release --bin rigkit)`);
    process.exit(1);
  }
  const clips = CLIP_ERROR === null ? '' : `; clips compressed within ${CLIP_ERROR} m at 0.03 m, + ${CLIP_ERROR} (1 + diag / 0.03) / diag`;
  console.log(`rigkit skin --method lbs vs three.js (tolerance ${TOLERANCE} x rest-pose bbox diagonal${clips})`);
  const tmp = mkdtempSync(path.join(os.tmpdir(), 'rigkit-threejs-'));
  let ok = true;
  try {
    for (const model of list) {
      try {
        ok = (await compareModel(model, tmp)) && ok;
      } catch (e) {
        console.log(`${path.basename(model)}: FAIL: ${e.message}`);
        ok = false;
      }
    }
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
  process.exit(ok ? 0 : 1);
}

main();
