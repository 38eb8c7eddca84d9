// three.js plays the clips `rigkit expressive` writes: for each operator's output (jiggle on the
// Fox's tail, squash on the Knight's jump, retime of CesiumMan's walk, cartoon filter and arcs on
// CMU 01_01's jumps), three.js's GLTFLoader + AnimationMixer pose the file at times across the
// edited clip, and every joint's world position is compared with `rigkit fk` on the same file.
//
//   node expressive_compare.mjs            (writes the outputs with target/release/rigkit first)
//
// Passes when every joint of every case is within 1e-5 x the diagonal of the joints' rest-pose
// bounding box, and three.js's clip lasts as long as rigkit's. The data folder is $RIGKIT_DATA
// (default ../shared/data beside the project root); without it the test is skipped, unless
// CI=true. The binary is $RIGKIT_BIN, default target/release/rigkit.

import { execFile } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';

import * as THREE from 'three';

import { clipTimes, loadModel } from './skin_reference.mjs';

const TOLERANCE = 1e-5;
const projectRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const rigkit = process.env.RIGKIT_BIN ?? path.join(projectRoot, 'target/release/rigkit');
const data = process.env.RIGKIT_DATA ?? path.join(projectRoot, '../shared/data');
const run = promisify(execFile);

/** The outputs: [name, rigkit expressive arguments before --out, clip name]. */
const OUTPUTS = [
  ['fox_jiggle', ['gltf/Fox.glb', '--clip', 'Walk', '--op', 'jiggle', '--chain', 'b_Tail01_012..b_Tail03_014'], 'Walk'],
  ['knight_squash', ['gltf/KayKit_Knight.glb', '--clip', 'Jump_Full_Short', '--op', 'squash', '--joint', 'hips'], 'Jump_Full_Short'],
  ['cesium_retime', ['gltf/CesiumMan.glb', '--clip', '0', '--op', 'retime', '--duration', '3'], null],
  ['jump_cartoon', ['bvh/cmu_01_01_jumps_turn_around.bvh', '--clip', '0', '--op', 'cartoon', '--scale', '0.056444'], null],
  ['jump_arcs', ['bvh/cmu_01_01_jumps_turn_around.bvh', '--clip', '0', '--op', 'arcs', '--joint', 'RightHand', '--scale', '0.056444'], null],
];

/** World position of every joint node (by its glTF name) in the scene's current pose. */
function jointPositions(gltf, names) {
  const assoc = gltf.parser.associations;
  const out = new Map();
  const v = new THREE.Vector3();
  gltf.scene.traverse((o) => {
    const node = assoc.get(o)?.nodes;
    if (node === undefined) return;
    const name = gltf.parser.json.nodes[node].name;
    if (!names.has(name)) return;
    o.getWorldPosition(v);
    out.set(name, [v.x, v.y, v.z]);
  });
  return out;
}

function pose(gltf, rest, clip, time) {
  for (const [o, p, q, s] of rest) {
    o.position.copy(p);
    o.quaternion.copy(q);
    o.scale.copy(s);
  }
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const action = mixer.clipAction(clip);
  action.setLoop(THREE.LoopOnce, 1);
  action.clampWhenFinished = true;
  action.play();
  mixer.setTime(time);
  gltf.scene.updateMatrixWorld(true);
}

async function fk(file, clipIndex, time, tmp) {
  const out = path.join(tmp, 'fk.json');
  const args = ['fk', file, '--out', out];
  if (clipIndex !== null) args.push('--clip', String(clipIndex), '--time', String(time));
  await run(rigkit, args);
  return JSON.parse(readFileSync(out, 'utf8'));
}

function diagonal(points) {
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const p of points) {
    for (let c = 0; c < 3; c++) {
      lo[c] = Math.min(lo[c], p[c]);
      hi[c] = Math.max(hi[c], p[c]);
    }
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

async function compare(name, args, clipName, tmp) {
  const file = path.join(tmp, `${name}.glb`);
  const [input, ...rest] = args;
  await run(rigkit, ['expressive', path.join(data, input), ...rest, '--out', file]);
  const { gltf } = await loadModel(file);
  const restPose = [];
  gltf.scene.traverse((o) => restPose.push([o, o.position.clone(), o.quaternion.clone(), o.scale.clone()]));
  const clipIndex = clipName === null ? 0 : gltf.animations.findIndex((c) => c.name === clipName);
  if (clipIndex < 0) throw new Error(`${name}: three.js has no clip '${clipName}'`);
  const clip = gltf.animations[clipIndex];
  const restJoints = await fk(file, null, null, tmp);
  const names = new Set(Object.keys(restJoints.joints));
  const diag = diagonal(Object.values(restJoints.joints));
  const start = Math.min(...clip.tracks.map((t) => t.times[0]));
  const end = Math.max(...clip.tracks.map((t) => t.times[t.times.length - 1]));
  let worst = 0;
  let cases = 0;
  const failures = [];
  for (const time of clipTimes(clip)) {
    pose(gltf, restPose, clip, time);
    const three = jointPositions(gltf, names);
    const ours = await fk(file, clipIndex, Math.max(0, time - start), tmp);
    cases++;
    for (const [joint, p] of Object.entries(ours.joints)) {
      const q = three.get(joint);
      if (!q) {
        failures.push(`t=${time}: joint '${joint}' is not a node three.js loaded`);
        continue;
      }
      const d = Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
      worst = Math.max(worst, d / diag);
      if (!(d <= TOLERANCE * diag)) failures.push(`t=${time} '${joint}': ${d.toExponential(3)} apart`);
    }
  }
  // The clip lasts as long in three.js as in rigkit (`rigkit info` would say; fk refuses past it).
  try {
    await fk(file, clipIndex, end - start, tmp);
  } catch (e) {
    failures.push(`rigkit refuses t=${end - start} (three.js's last key): ${(e.stderr || e.message).trim()}`);
  }
  const verdict = failures.length === 0 ? 'pass' : 'FAIL';
  console.log(
    `${name.padEnd(14)} clip '${clip.name}' ${(end - start).toFixed(3)} s, ${clip.tracks.length} tracks, ${cases} times x ${names.size} joints: ` +
      `max |three - rigkit| / diag ${worst.toExponential(2)}  ${verdict}`,
  );
  for (const f of failures.slice(0, 8)) console.log(`    ${f}`);
  return failures.length === 0;
}

async function main() {
  if (!existsSync(path.join(data, 'gltf'))) {
    if (process.env.CI === 'true') {
      console.error(`expressive three.js comparison: ${data} is missing, and CI=true requires it`);
      process.exit(1);
    }
    console.log(`SKIP: expressive three.js comparison: ${data} not found (set RIGKIT_DATA)`);
    process.exit(0);
  }
  if (!existsSync(rigkit)) {
    console.error(`expressive three.js comparison: ${rigkit} not found (cargo build --release --bin rigkit)`);
    process.exit(1);
  }
  console.log(`rigkit expressive outputs played by three.js ${THREE.REVISION}, joints vs rigkit fk (tolerance ${TOLERANCE} x rest joint-box diagonal)`);
  const tmp = mkdtempSync(path.join(os.tmpdir(), 'rigkit-expressive-three-'));
  let ok = true;
  try {
    for (const [name, args, clip] of OUTPUTS) {
      try {
        ok = (await compare(name, args, clip, tmp)) && ok;
      } catch (e) {
        console.log(`${name}: FAIL: ${e.message}`);
        ok = false;
      }
    }
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
  process.exit(ok ? 0 : 1);
}

main();
