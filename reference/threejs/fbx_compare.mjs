// Compares `rigkit fk` with three.js's FBXLoader (three 0.187) on every FBX file of the data
// folder: joint world positions at the rest pose (no clip) and at the first, middle and last
// key of every clip (three.js: one AnimationClip per FBX animation stack, in the file's order).
//
//   node fbx_compare.mjs [FILE.fbx ...]      (default: every .fbx in $RIGKIT_DATA/fbx)
//
// FBXLoader keeps the file's unit (centimetres here) and axes (all shared files are Y up), so its
// positions are scaled by rigkit's metres per unit (from `rigkit info`). Names are matched after
// three.js's PropertyBinding.sanitizeNodeName. Passes when every joint is within 1e-5 of the
// height (Y extent of the rest pose's bones, three.js `Bone` objects).
//
// Which key times. FBXLoader resamples the FBX curves of a node onto the union of its X/Y/Z key
// times, and it is exact only at some of them: a translation or scale component without a key at
// a merged time gets the previous key's value (FBXLoader.js `getKeyframeTrackValues` holds it, it
// does not interpolate), a rotation component gets a linear interpolation (`synchronizeCurve`,
// exact for linear curves only), and between a node's merged times three.js slerps quaternions
// where FBX interpolates Euler angles. Blender's exporter drops the keys of a component that lie
// on a straight line, so most key times of the CMU and Quaternius files are not keys of every
// curve. The gated times are therefore the keys where FBXLoader is exact, read from the raw file
// with the independent `fbx-parser` package: every non-constant translation/scale curve has a key
// there, and every rotation has a key on some component (on every non-constant one when its curve
// is not linear). The key times the older version of this script used (first/middle/last key of
// the clip's longest track) are still compared and printed, but not gated ("ungated").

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
import { parseBinary, parseText } from 'fbx-parser';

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

const KTIME_PER_SECOND = 46186158000;

// The raw curves of the file, per animation stack: for each animated (model, property) its
// component curves with their key times (FBX ticks), whether constant and whether linear.
function rawStacks(bytes) {
  const binary = bytes.subarray(0, 18).toString('latin1') === 'Kaydara FBX Binary';
  const fbx = binary ? parseBinary(new Uint8Array(bytes)) : parseText(bytes.toString('utf8'));
  const top = (n) => fbx.find((x) => x.name === n);
  const objects = top('Objects').nodes;
  const byId = new Map(objects.map((o) => [String(o.props[0]), o]));
  const parents = new Map();
  for (const c of top('Connections').nodes) {
    const [, child, parent, prop] = c.props;
    const k = String(child);
    if (!parents.has(k)) parents.set(k, []);
    parents.get(k).push({ id: String(parent), prop });
  }
  const up = (id, kind) => (parents.get(id) ?? []).find((p) => byId.get(p.id)?.name === kind);
  const name = (o) => String(o.props[1]).split('\u0000')[0].replace(/^[A-Za-z]+::/, '');
  const arr = (o, n) => Array.from(o.nodes.find((x) => x.name === n)?.props[0] ?? []);
  const stacks = new Map();
  for (const o of objects) {
    if (o.name !== 'AnimationCurve') continue;
    const toNode = up(String(o.props[0]), 'AnimationCurveNode');
    if (!toNode) continue;
    const toModel = up(toNode.id, 'Model');
    const layer = up(toNode.id, 'AnimationLayer');
    const stack = layer && up(layer.id, 'AnimationStack');
    if (!toModel || !stack) continue;
    const kind = { 'Lcl Translation': 'T', 'Lcl Rotation': 'R', 'Lcl Scaling': 'S' }[toModel.prop];
    if (!kind) continue;
    const values = arr(o, 'KeyValueFloat');
    const flags = arr(o, 'KeyAttrFlags').map(Number);
    const curve = {
      times: new Set(arr(o, 'KeyTime').map((t) => Number(t))),
      constant: values.every((v) => v === values[0]),
      // eInterpolationLinear 0x4 (0x2 constant, 0x8 cubic).
      linear: flags.length > 0 && flags.every((f) => (f & 0xe) === 0x4),
    };
    const stackName = name(byId.get(stack.id));
    if (!stacks.has(stackName)) stacks.set(stackName, new Map());
    const props = stacks.get(stackName);
    const key = `${toModel.id} ${kind}`;
    if (!props.has(key)) props.set(key, { kind, curves: [] });
    props.get(key).curves.push(curve);
  }
  // Models whose InheritType is 2 (eInheritRrs: the parent's scale is not inherited, Maya's
  // segment scale compensation), by parent model id.
  const rrsChildOf = new Set();
  for (const o of objects) {
    if (o.name !== 'Model') continue;
    const p70 = o.nodes.find((x) => x.name === 'Properties70')?.nodes ?? [];
    const inherit = p70.find((x) => x.props[0] === 'InheritType');
    const parent = up(String(o.props[0]), 'Model');
    if (inherit && Number(inherit.props[4]) === 2 && parent) rrsChildOf.add(parent.id);
  }
  // A stack that animates the scale of such a parent: three.js composes an animated node's
  // matrix as parent * TRS, so FBXLoader cannot honour InheritType 2 there (it uses the inherit
  // type only for the static transform, `generateTransform`).
  for (const props of stacks.values()) {
    props.rrsScale = [...props.entries()].some(
      ([key, p]) => p.kind === 'S' && p.curves.some((c) => !c.constant) && rrsChildOf.has(key.split(' ')[0]),
    );
  }
  return stacks;
}

// Key times (seconds, ascending) of one stack at which FBXLoader's tracks are exact (see the top).
function exactTimes(props) {
  const all = new Set();
  for (const p of props.values()) for (const c of p.curves) for (const t of c.times) all.add(t);
  const ok = (t) => {
    for (const p of props.values()) {
      const moving = p.curves.filter((c) => !c.constant);
      if (moving.length === 0) continue;
      if (p.kind === 'R' && moving.every((c) => c.linear)) {
        if (!p.curves.some((c) => c.times.has(t))) return false;
      } else if (!moving.every((c) => c.times.has(t))) return false;
    }
    return true;
  };
  return [...all].filter(ok).sort((a, b) => a - b).map((t) => t / KTIME_PER_SECOND);
}

const pick3 = (ts) => [...new Set([ts[0], ts[Math.floor(ts.length / 2)], ts[ts.length - 1]])];

let failed = false;
const tmp = mkdtempSync(path.join(os.tmpdir(), 'rigkit-fbx-three-'));
for (const file of files()) {
  const { stdout } = await run(rigkit, ['info', file]);
  const unit = Number(/; ([0-9.e-]+) m per unit/.exec(stdout)[1]);
  const clipLines = [...stdout.matchAll(/^\s+\[(\d+)\] '(.*)': [0-9.]+ s \(([0-9.]+)\.\.([0-9.]+)\)/gm)];
  const bytes = readFileSync(file);
  const stacks = rawStacks(bytes);
  const loader = new FBXLoader();
  loader.manager.setURLModifier(() => 'data:,');
  const group = loader.parse(bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.length), '');
  const bones = new Set();
  group.traverse((o) => { if (o.isBone) bones.add(o.name); });
  const cases = [{ clip: null, time: 0, three: null, gated: true }];
  if (group.animations.length !== clipLines.length) {
    console.log(`${path.basename(file)}: three.js has ${group.animations.length} clips, rigkit ${clipLines.length}`);
    failed = true;
  }
  clipLines.forEach((m, i) => {
    // Matched by name (three.js names a clip by its stack, rigkit by the stack too).
    const clip = group.animations.find((a) => a.name === m[2]) ?? null;
    const raw = stacks.get(m[2]);
    if (!clip || !raw) {
      console.log(`${path.basename(file)}: three.js or fbx-parser has no clip '${m[2]}' (three.js has ${group.animations.map((a) => a.name).join(', ')})`);
      failed = true;
      return;
    }
    // rigkit's `--time` counts from the clip's first key; three.js keeps the file's key times.
    const start = Math.min(...clip.tracks.map((tr) => tr.times[0]));
    const exact = exactTimes(raw);
    if (raw.rrsScale) console.log(`${path.basename(file)}: clip ${i} '${m[2]}' animates a scale that an InheritType 2 child must not inherit; FBXLoader cannot express it: ungated`);
    for (const t of pick3(exact)) cases.push({ clip: i, time: Math.fround(t), start, three: clip, gated: !raw.rrsScale });
    const longest = clip.tracks.reduce((a, t) => (t.times.length > a.length ? t.times : a), []);
    for (const t of pick3(Array.from(longest))) {
      if (!exact.some((e) => Math.fround(e) === t)) cases.push({ clip: i, time: t, start, three: clip, gated: false });
    }
  });
  let height = null;
  const worst = { true: 0, false: 0 };
  const where = { true: '', false: '' };
  const perClip = new Map();
  let compared = 0;
  let gatedPoses = 0;
  for (const c of cases) {
    const ours = await rigkitJoints(file, tmp, c.clip, c.clip === null ? 0 : c.time - c.start);
    const theirs = threeJoints(group, c.three, c.time);
    if (height === null) {
      const ys = Object.entries(ours).filter(([n]) => bones.has(sanitize(n)) || bones.has(n)).map(([, p]) => p[1]);
      height = Math.max(...ys) - Math.min(...ys);
    }
    if (c.gated) gatedPoses += 1;
    for (const [name, p] of Object.entries(ours)) {
      const q = theirs.get(sanitize(name)) ?? theirs.get(name);
      if (!q) continue;
      if (c.gated) compared += 1;
      const e = new THREE.Vector3(...p).distanceTo(q.clone().multiplyScalar(unit)) / height;
      const label = c.clip === null ? 'rest' : `clip ${c.clip} '${clipLines[c.clip][2]}'`;
      if (c.gated && e > (perClip.get(label) ?? 0)) perClip.set(label, e);
      if (e > worst[c.gated]) {
        worst[c.gated] = e;
        where[c.gated] = `${c.clip === null ? 'rest' : `clip ${c.clip} t ${c.time}`} joint ${name}`;
      }
    }
  }
  const ok = worst.true <= TOLERANCE && compared > 0;
  if (!ok) failed = true;
  const ungated = cases.length - gatedPoses;
  console.log(
    `${path.basename(file)}: height ${height.toFixed(3)} m; ${gatedPoses} poses at exact keys, ${compared} joint positions, ` +
      `worst ${worst.true.toExponential(2)} of the height (${where.true}) ${ok ? 'ok' : 'FAIL'}` +
      (ungated > 0 ? `; ungated: ${ungated} poses at other keys, worst ${worst.false.toExponential(2)} (${where.false})` : ''),
  );
  if (!ok) {
    for (const [label, e] of perClip) console.log(`  ${label}: worst ${e.toExponential(2)} of the height ${e <= TOLERANCE ? 'ok' : 'FAIL'}`);
  }
}
rmSync(tmp, { recursive: true, force: true });
process.exit(failed ? 1 : 0);
