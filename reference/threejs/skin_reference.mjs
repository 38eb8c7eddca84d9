// three.js linear-blend skinning reference for rigkit: the world-space skinned positions of every
// skinned primitive of a glTF/GLB, in the rest pose and at a few times of every clip.
//
//   node skin_reference.mjs MODEL OUTDIR
//
// writes OUTDIR/index.json and one OUTDIR/<case>.json per (clip, time), in the layout of
// `rigkit skin --out x.json`:
//   {"clip": NAME|null, "time": T|null, "method": "lbs",
//    "meshes": [{"node": NAME, "mesh": I, "primitive": J, "positions": [[x,y,z], ...]}]}
//
// Time: T is on the clip's own key axis (glTF key times are not shifted to start at 0). three.js
// agrees: GLTFLoader keeps the file's key times in its tracks, and an action played LoopOnce with
// clampWhenFinished evaluates its tracks at local time = mixer.setTime(T) argument, clamped to
// [0, clip.duration] where duration is the last key time. Before a track's first key three.js holds
// the first value, after its last the last value (as the glTF spec asks). `checkTimeMapping` verifies
// this for every clip: at T = first key time of the clip every animated property equals its track's
// first key value, at T = last key time its last key value.

import { readFile, writeFile, mkdir } from 'node:fs/promises';
import { pathToFileURL } from 'node:url';
import path from 'node:path';

import { NodeIO } from '@gltf-transform/core';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';

/** The file's own glTF JSON (GLB chunk 0 or the .gltf text), for names and structure checks. */
async function readGltfJson(file) {
  const bytes = await readFile(file);
  if (bytes.readUInt32LE(0) !== 0x46546c67) return JSON.parse(bytes.toString('utf8'));
  const length = bytes.readUInt32LE(12);
  if (bytes.readUInt32LE(16) !== 0x4e4f534a) throw new Error(`${file}: first GLB chunk is not JSON`);
  return JSON.parse(bytes.subarray(20, 20 + length).toString('utf8'));
}

/**
 * Loads MODEL with three.js. Textures are removed first with glTF-Transform (Node has no DOM to
 * decode images); skinning does not read them. The round trip keeps node, mesh, primitive and
 * accessor order, which is checked against the original JSON.
 */
export async function loadModel(file) {
  const original = await readGltfJson(file);
  const io = new NodeIO();
  const doc = await io.read(file);
  const root = doc.getRoot();
  for (const texture of root.listTextures()) texture.dispose();
  // A GLB holds one buffer: move every accessor into the first (SimpleSkin.gltf has two).
  const [first, ...others] = root.listBuffers();
  for (const accessor of root.listAccessors()) accessor.setBuffer(first);
  for (const buffer of others) buffer.dispose();
  const glb = await io.writeBinary(doc);
  const buffer = glb.buffer.slice(glb.byteOffset, glb.byteOffset + glb.byteLength);
  const gltf = await new Promise((resolve, reject) => new GLTFLoader().parse(buffer, '', resolve, reject));
  checkSameStructure(file, original, gltf.parser.json);
  normalizeRotations(gltf);
  return { original, gltf };
}

/**
 * glTF rotations are unit quaternions, but some files round them (SimpleSkin's keys have
 * |q| = 1 +- 1.5e-4). three.js uses such keys as they are: its slerp does not renormalise and a
 * non-unit quaternion makes a scaled, sheared matrix. The reference normalises rotation keys and
 * node rotations first, so that it shows the rotation the file means (as rigkit's loader does).
 */
function normalizeRotations(gltf) {
  gltf.scene.traverse((o) => o.quaternion.normalize());
  for (const clip of gltf.animations) {
    for (const track of clip.tracks) {
      if (!(track instanceof THREE.QuaternionKeyframeTrack)) continue;
      const cubic = track.values.length === 12 * track.times.length;
      const v = track.values;
      for (let k = 0; k < track.times.length; k++) {
        const b = cubic ? 12 * k + 4 : 4 * k;
        const n = Math.hypot(v[b], v[b + 1], v[b + 2], v[b + 3]);
        for (let c = 0; c < 4; c++) v[b + c] /= n;
      }
    }
  }
}

function checkSameStructure(file, a, b) {
  const nodeKey = (n) => JSON.stringify([n.name ?? null, n.mesh ?? null, n.skin ?? null, n.children ?? []]);
  const meshKey = (m) => m.primitives.length;
  const same =
    a.nodes.length === b.nodes.length &&
    a.nodes.every((n, i) => nodeKey(n) === nodeKey(b.nodes[i])) &&
    (a.meshes ?? []).length === (b.meshes ?? []).length &&
    (a.meshes ?? []).every((m, i) => meshKey(m) === meshKey(b.meshes[i])) &&
    (a.animations ?? []).length === (b.animations ?? []).length &&
    (a.scene ?? 0) === (b.scene ?? 0);
  if (!same) throw new Error(`${file}: the texture-stripping round trip changed the node/mesh/animation structure`);
  for (const m of a.meshes ?? []) {
    for (const p of m.primitives) {
      if ('JOINTS_1' in p.attributes) throw new Error(`${file}: JOINTS_1 present, three.js skins with 4 influences only`);
    }
  }
}

/** Every object's local TRS, to put the scene back in its rest pose between clips. */
function saveRest(root) {
  const rest = [];
  root.traverse((o) => rest.push([o, o.position.clone(), o.quaternion.clone(), o.scale.clone()]));
  return rest;
}

function restoreRest(rest) {
  for (const [o, p, q, s] of rest) {
    o.position.copy(p);
    o.quaternion.copy(q);
    o.scale.copy(s);
  }
}

/** Poses the scene at key time `time` of `clip` (null: rest pose). */
function pose(gltf, rest, clip, time) {
  restoreRest(rest);
  if (clip !== null) {
    const mixer = new THREE.AnimationMixer(gltf.scene);
    const action = mixer.clipAction(clip);
    action.setLoop(THREE.LoopOnce, 1);
    action.clampWhenFinished = true;
    action.play();
    // The mixer is dropped, not stopped: stopping would restore the objects' original state.
    mixer.setTime(time);
  }
  gltf.scene.updateMatrixWorld(true);
}

/** Skinned primitives in depth-first pre-order of the default scene, with their glTF indices. */
function skinnedPrimitives(gltf, original) {
  const assoc = gltf.parser.associations;
  const out = [];
  gltf.scene.traverse((o) => {
    if (!o.isSkinnedMesh) return;
    const a = assoc.get(o);
    let nodeIndex;
    for (let p = o; p && nodeIndex === undefined; p = p.parent) nodeIndex = assoc.get(p)?.nodes;
    if (a?.meshes === undefined || a.primitives === undefined || nodeIndex === undefined) {
      throw new Error(`skinned mesh '${o.name}' has no glTF association`);
    }
    const name = original.nodes[nodeIndex].name ?? `node${nodeIndex}`;
    out.push({ object: o, node: name, mesh: a.meshes, primitive: a.primitives });
  });
  return out;
}

/** World-space LBS positions of every skinned primitive in the current pose. */
function skinnedPositions(prims) {
  const v = new THREE.Vector3();
  return prims.map(({ object, node, mesh, primitive }) => {
    const count = object.geometry.attributes.position.count;
    const positions = new Array(count);
    for (let i = 0; i < count; i++) {
      object.getVertexPosition(i, v);
      v.applyMatrix4(object.matrixWorld);
      positions[i] = [v.x, v.y, v.z];
    }
    return { node, mesh, primitive, positions };
  });
}

/** First and last key time of a clip (glTF clips need not start at 0). */
function keyRange(clip) {
  let start = Infinity;
  let end = -Infinity;
  for (const t of clip.tracks) {
    start = Math.min(start, t.times[0]);
    end = Math.max(end, t.times[t.times.length - 1]);
  }
  return [start, end];
}

/** Times sampled per clip: start, an off-key interior point, the middle, and just before the end. */
export function clipTimes(clip) {
  const [start, end] = keyRange(clip);
  const d = end - start;
  const times = [0, 0.37, 0.5, 1 - 1e-4].map((f) => Math.fround(start + f * d));
  return [...new Set(times)];
}

/** Key value `k` of a track (CUBICSPLINE tracks store in-tangent, value, out-tangent per key). */
function keyValue(track, k) {
  const size = track.getValueSize();
  const cubic = track.values.length === 3 * size * track.times.length;
  const base = cubic ? (3 * k + 1) * size : k * size;
  return Array.from(track.values.subarray ? track.values.subarray(base, base + size) : track.values.slice(base, base + size));
}

/** Throws unless the pose at the clip's first/last key time equals every track's first/last key. */
function checkTimeMapping(gltf, rest, clip) {
  const [start, end] = keyRange(clip);
  for (const [time, which] of [[start, 'first'], [end, 'last']]) {
    pose(gltf, rest, clip, time);
    for (const track of clip.tracks) {
      const binding = new THREE.PropertyBinding(gltf.scene, track.name);
      const got = new Array(track.getValueSize());
      binding.getValue(got, 0);
      const want = keyValue(track, which === 'first' ? 0 : track.times.length - 1);
      let err = Math.max(...got.map((g, i) => Math.abs(g - want[i])));
      if (got.length === 4) err = Math.min(err, Math.max(...got.map((g, i) => Math.abs(g + want[i]))));
      if (!(err <= 1e-6)) {
        throw new Error(`clip '${clip.name}' track ${track.name}: at t=${time} the pose is not the ${which} key (error ${err})`);
      }
    }
  }
}

function bboxDiagonal(meshes) {
  const lo = [Infinity, Infinity, Infinity];
  const hi = [-Infinity, -Infinity, -Infinity];
  for (const m of meshes) {
    for (const p of m.positions) {
      for (let c = 0; c < 3; c++) {
        lo[c] = Math.min(lo[c], p[c]);
        hi[c] = Math.max(hi[c], p[c]);
      }
    }
  }
  return Math.hypot(hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]);
}

/**
 * All reference cases of one model: the rest pose, then every clip at `clipTimes`. Each case is
 * `{clipIndex, result}` where `result` has the `rigkit skin --out` layout. Calls `onCase` per case
 * (results are not kept, so large models stay small in memory) and returns the rest-pose bbox diagonal.
 */
export async function forEachCase(file, onCase) {
  const { original, gltf } = await loadModel(file);
  const rest = saveRest(gltf.scene);
  const prims = skinnedPrimitives(gltf, original);
  pose(gltf, rest, null, 0);
  const restMeshes = skinnedPositions(prims);
  const diagonal = bboxDiagonal(restMeshes);
  await onCase({ clipIndex: null, result: { clip: null, time: null, method: 'lbs', meshes: restMeshes } }, diagonal);
  for (const [i, clip] of gltf.animations.entries()) {
    checkTimeMapping(gltf, rest, clip);
    const name = original.animations[i].name ?? null;
    // rigkit's `--time` counts from the clip's first key; three.js keeps the file's key times.
    const start = Math.min(...clip.tracks.map((t) => t.times[0]));
    for (const time of clipTimes(clip)) {
      pose(gltf, rest, clip, time);
      await onCase({ clipIndex: i, result: { clip: name, time, start, method: 'lbs', meshes: skinnedPositions(prims) } }, diagonal);
    }
  }
  return diagonal;
}

/** Results (rigkit layout) of clip `clipIndex` at each of `times`, for one-off cross-checks. */
export async function skinAt(file, clipIndex, times) {
  const { original, gltf } = await loadModel(file);
  const rest = saveRest(gltf.scene);
  const prims = skinnedPrimitives(gltf, original);
  const clip = gltf.animations[clipIndex];
  return times.map((time) => {
    pose(gltf, rest, clip, time);
    return { clip: original.animations[clipIndex].name ?? null, time, method: 'lbs', meshes: skinnedPositions(prims) };
  });
}

async function main() {
  const [file, outDir] = process.argv.slice(2);
  if (!file || !outDir) {
    console.error('usage: node skin_reference.mjs MODEL OUTDIR');
    process.exit(2);
  }
  await mkdir(outDir, { recursive: true });
  const cases = [];
  const diagonal = await forEachCase(file, async ({ clipIndex, result }) => {
    const k = cases.filter((c) => c.clip_index === clipIndex).length;
    const name = clipIndex === null ? 'rest.json' : `clip${clipIndex}_t${k}.json`;
    await writeFile(path.join(outDir, name), JSON.stringify(result));
    cases.push({ file: name, clip_index: clipIndex, clip: result.clip, time: result.time });
  });
  const index = { model: path.basename(file), three: THREE.REVISION, method: 'lbs', rest_bbox_diagonal: diagonal, cases };
  await writeFile(path.join(outDir, 'index.json'), JSON.stringify(index, null, 1));
  console.log(`${path.basename(file)}: ${cases.length} cases, rest bbox diagonal ${diagonal.toPrecision(6)} -> ${outDir}`);
}

if (import.meta.url === pathToFileURL(process.argv[1]).href) {
  main().catch((e) => {
    console.error(`skin_reference: ${e.message}`);
    process.exit(1);
  });
}
