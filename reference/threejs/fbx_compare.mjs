// Compares `rigkit fk` with three.js's FBXLoader (three 0.187) on every FBX file of the data
// folder: joint world positions at the rest pose (no clip) and at the first, middle and last key
// of every clip (three.js: one AnimationClip per FBX animation stack, in the file's order).
//
//   node fbx_compare.mjs [FILE.fbx ...]      (default: every .fbx in $RIGKIT_DATA/fbx)
//
// FBXLoader keeps the file's unit (centimetres here) and axes (all shared files are Y up), so its
// positions are scaled by rigkit's metres per unit (from `rigkit info`). Names are matched after
// three.js's PropertyBinding.sanitizeNodeName. Passes when every joint is within 1e-5 of the
// diagonal of the rest joints' bounding box.

import { execFile } from 'node:child_process';
import { existsSync, mkdtempSync, readdirSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';

import * as THREE from 'three';

// FBXLoader reads window.innerWidth / innerHeight for a camera's aspect ratio (the assimp cube has
// a camera); Node has no window.
globalThis.window ??= { innerWidth: 1, innerHeight: 1 };
import { FBXLoader } from 'three/examples/jsm/loaders/FBXLoader.js';

const TOLERANCE = 1e-5;
const projectRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const rigkit = process.env.RIGKIT_BIN ?? path.join(projectRoot, 'target/release/rigkit');
const run = promisify(execFile);

function files() {
  const args = process.argv.slice(2);
  if (args.length > 0) return args;
  const data = process.env.RIGKIT_DATA ?? path.join(projectRoot, '../shared/data');
  const dir = path.join(data, 'fbx');
  if (!existsSync(dir)) {
    if (process.env.CI === 'true') throw new Error(`${dir} missing and CI=true`);
    console.log(`SKIP: ${dir} not found`);
    process.exit(0);
  }
  return readdirSync(dir).filter((f) => f.endsWith('.fbx')).sort().map((f) => path.join(dir, f));
}

function threeJoints(group, clip, time) {
  const mixer = new THREE.AnimationMixer(group);
  if (clip) {
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    mixer.setTime(time);
  }
  group.updateMatrixWorld(true);
  const out = new Map();
  const v = new THREE.Vector3();
  group.traverse((o) => {
    if (o === group) return;
    o.getWorldPosition(v);
    out.set(o.name, v.clone());
  });
  mixer.stopAllAction();
  return out;
}

async function rigkitJoints(file, tmp, clip, time) {
  const out = path.join(tmp, 'fk.json');
  const args = ['fk', file, '--out', out];
  if (clip !== null) args.push('--clip', String(clip), '--time', String(time));
  await run(rigkit, args);
  return JSON.parse(readFileSync(out, 'utf8')).joints;
}

const sanitize = (n) => THREE.PropertyBinding.sanitizeNodeName(n);

let failed = false;
const tmp = mkdtempSync(path.join(os.tmpdir(), 'rigkit-fbx-three-'));
for (const file of files()) {
  const { stdout } = await run(rigkit, ['info', file]);
  const unit = Number(/; ([0-9.e-]+) m per unit/.exec(stdout)[1]);
  const clipLines = [...stdout.matchAll(/^\s+\[(\d+)\] '(.*)': [0-9.]+ s \(([0-9.]+)\.\.([0-9.]+)\)/gm)];
  const bytes = readFileSync(file);
  const loader = new FBXLoader();
  loader.manager.setURLModifier(() => 'data:,');
  const group = loader.parse(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length), '');
  const cases = [{ clip: null, time: 0, three: null }];
  if (group.animations.length !== clipLines.length) {
    console.log(`${path.basename(file)}: three.js has ${group.animations.length} clips, rigkit ${clipLines.length}`);
    failed = true;
  }
  // Key times of the clip's longest track (three.js keeps the file's key times): first, middle,
  // last, so that neither side interpolates between keys.
  clipLines.forEach((m, i) => {
    // Matched by name (three.js names a clip by its stack, rigkit by the stack too).
    const clip = group.animations.find((a) => a.name === m[2]) ?? null;
    if (!clip) {
      console.log(`${path.basename(file)}: three.js has no clip '${m[2]}' (it has ${group.animations.map((a) => a.name).join(', ')})`);
      failed = true;
      return;
    }
    const times = clip.tracks.reduce((a, t) => (t.times.length > a.length ? t.times : a), []);
    const picks = [times[0], times[Math.floor(times.length / 2)], times[times.length - 1]];
    // rigkit's `--time` counts from the clip's first key; three.js keeps the file's key times.
    const start = Math.min(...clip.tracks.map((tr) => tr.times[0]));
    for (const t of picks) cases.push({ clip: i, time: t, start, three: clip });
  });
  let diag = null;
  let worst = 0;
  let where = '';
  let compared = 0;
  for (const c of cases) {
    const ours = await rigkitJoints(file, tmp, c.clip, c.clip === null ? 0 : c.time - c.start);
    const theirs = threeJoints(group, c.three, c.time);
    const pts = [];
    for (const [name, p] of Object.entries(ours)) {
      const q = theirs.get(sanitize(name)) ?? theirs.get(name);
      if (!q) continue;
      compared += 1;
      const r = new THREE.Vector3(p[0], p[1], p[2]);
      pts.push(r);
      if (diag === null) continue;
      const e = r.distanceTo(q.clone().multiplyScalar(unit)) / diag;
      if (e > worst) {
        worst = e;
        where = `${c.clip === null ? 'rest' : `clip ${c.clip} t ${c.time}`} joint ${name}`;
      }
    }
    if (diag === null) {
      const box = new THREE.Box3().setFromPoints(pts);
      diag = box.max.distanceTo(box.min);
      // Rest pose: compare now that the diagonal is known.
      for (const [name, p] of Object.entries(ours)) {
        const q = theirs.get(sanitize(name)) ?? theirs.get(name);
        if (!q) continue;
        const e = new THREE.Vector3(...p).distanceTo(q.clone().multiplyScalar(unit)) / diag;
        if (e > worst) { worst = e; where = `rest joint ${name}`; }
      }
    }
  }
  const ok = worst <= TOLERANCE && compared > 0;
  if (!ok) failed = true;
  console.log(`${path.basename(file)}: ${cases.length} poses, ${compared} joint positions, worst ${worst.toExponential(2)} of the diagonal (${where}) ${ok ? 'ok' : 'FAIL'}`);
}
rmSync(tmp, { recursive: true, force: true });
process.exit(failed ? 1 : 0);
