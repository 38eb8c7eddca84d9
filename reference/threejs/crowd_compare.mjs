// three.js plays the crowd.glb `rigkit crowd --character` writes: GLTFLoader loads it, an
// AnimationMixer plays its "crowd" animation at every recorded frame's time, and each
// character's pelvis and ankles (world positions of its copies of the character's nodes) are
// compared with characters.csv, rigkit's own positions for the same frames.
//
//   node crowd_compare.mjs [AGENTS]      (runs target/release/rigkit crowd first; default 100)
//
// Passes when every compared joint is within 1 mm x the characters' scale of rigkit's, over
// every frame and character. Prints the load time and the time of one mixer update + world
// matrices + skinning-bone update of the whole crowd (CPU, Node; no GPU here). The data folder
// is $RIGKIT_DATA (default ../shared/data beside the project root); without it the test is
// skipped, unless CI=true. The binary is $RIGKIT_BIN, default target/release/rigkit.

import { execFile } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { promisify } from 'node:util';

import * as THREE from 'three';

import { loadModel } from './skin_reference.mjs';

const projectRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const rigkit = process.env.RIGKIT_BIN ?? path.join(projectRoot, 'target/release/rigkit');
const data = process.env.RIGKIT_DATA ?? path.join(projectRoot, '../shared/data');
const run = promisify(execFile);

async function main() {
  const agents = Number(process.argv[2] ?? 100);
  const knight = path.join(data, 'gltf/KayKit_Knight.glb');
  if (!existsSync(knight)) {
    if (process.env.CI === 'true') throw new Error(`${knight} missing (CI=true)`);
    console.log(`SKIP: ${knight} not found (set RIGKIT_DATA)`);
    return;
  }
  const tmp = mkdtempSync(path.join(os.tmpdir(), 'rigkit-crowd-'));
  try {
    await run(
      rigkit,
      ['crowd', '--scenario', 'circle', '--agents', String(agents), '--model', 'vision-gradient',
        '--steps', '40', '--character', knight, '--glb-frames', '60', '--out', tmp],
      { maxBuffer: 1 << 26 },
    );
    const file = path.join(tmp, 'crowd.glb');
    const t0 = performance.now();
    const { gltf } = await loadModel(file);
    const loadMs = performance.now() - t0;
    const json = gltf.parser.json;
    const metrics = JSON.parse(readFileSync(path.join(tmp, 'metrics.json'), 'utf8'));
    const scale = 5; // the knight on an agent of radius 1.5 (Gait::scale_for): roughly 5x
    // Node index -> object; the character's nodes per instance, found from agent 0's names.
    const objects = new Map();
    gltf.scene.traverse((o) => {
      const n = gltf.parser.associations.get(o)?.nodes;
      if (n !== undefined && !(o.isSkinnedMesh || o.isMesh)) objects.set(n, o);
    });
    const perInstance = (json.nodes.length - agents) / agents;
    if (!Number.isInteger(perInstance)) throw new Error(`${json.nodes.length} nodes for ${agents} agents`);
    const index = (name) => json.nodes.findIndex((n, k) => k < perInstance && n.name === name);
    const names = ['hips', 'foot.l', 'foot.r'];
    const base = names.map(index);
    if (base.some((k) => k < 0)) throw new Error(`no ${names} among the first instance's nodes`);
    const rows = readFileSync(path.join(tmp, 'characters.csv'), 'utf8').trim().split('\n').slice(1);
    const clip = gltf.animations.find((c) => c.name === 'crowd');
    if (!clip) throw new Error('no animation named crowd');
    const mixer = new THREE.AnimationMixer(gltf.scene);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    let worst = 0;
    let compared = 0;
    let frame = -1;
    const v = new THREE.Vector3();
    const skinned = [];
    gltf.scene.traverse((o) => o.isSkinnedMesh && skinned.push(o));
    const updateMs = [];
    for (const row of rows) {
      const c = row.split(',').map(Number);
      if (c[0] !== frame) {
        frame = c[0];
        const t1 = performance.now();
        mixer.setTime(c[1]);
        gltf.scene.updateMatrixWorld(true);
        for (const m of skinned) m.skeleton.update();
        updateMs.push(performance.now() - t1);
      }
      const agent = c[2];
      // csv: pelvis (the legs' common parent: hips), foot0 = left, foot1 = right.
      for (let k = 0; k < 3; k++) {
        const o = objects.get(base[k] + agent * perInstance);
        o.getWorldPosition(v);
        const d = Math.hypot(v.x - c[3 + 3 * k], v.y - c[4 + 3 * k], v.z - c[5 + 3 * k]);
        worst = Math.max(worst, d);
        compared++;
      }
    }
    updateMs.sort((a, b) => a - b);
    const tol = 1e-3 * scale;
    const ok = worst <= tol && compared === rows.length * 3 && rows.length === agents * 60;
    console.log(
      `crowd.glb: ${agents} knights, ${skinned.length} skinned meshes, ${json.nodes.length} nodes, ` +
        `${clip.tracks.length} tracks, ${frame + 1} frames; load ${loadMs.toFixed(0)} ms, ` +
        `mixer + world matrices + bones ${updateMs[updateMs.length >> 1].toFixed(2)} ms/frame (median, CPU); ` +
        `${compared} joint-frames, max |three - rigkit| ${worst.toExponential(2)} (tolerance ${tol}) ` +
        `rigkit slide ${metrics.characters.foot_slide_mean_per_frame.toFixed(4)}  ${ok ? 'pass' : 'FAIL'}`,
    );
    if (!ok) process.exitCode = 1;
  } finally {
    rmSync(tmp, { recursive: true, force: true });
  }
}

await main();
