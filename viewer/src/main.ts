// The viewer: three.js draws, rigkit (WebAssembly) computes every pose, skin, IK solve and crowd
// step. UI wiring, the frame loop and the hooks the browser tests read (`window.viewer`).
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import init, { Crowd, Files, MotionMatcher, Scene, gltf_external_uris } from './wasm/rigkit_wasm.js';
import { fbxToGlb } from './fbx';
import { CharacterView } from './character';
import { CrowdView } from './crowd';
import { MotionView, type StickScript } from './motion';
import { runBench } from './bench';
import { ExpressiveTools } from './expressive';
import { PhysicsPushes } from './physics';

const $ = <T extends HTMLElement>(id: string) => document.getElementById(id) as T;

const canvas = $<HTMLCanvasElement>('view');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
const world = new THREE.Scene();
world.background = new THREE.Color(0x20242a);
const camera = new THREE.PerspectiveCamera(45, 1, 0.01, 5000);
camera.position.set(0, 1.5, 4);
const orbit = new OrbitControls(camera, canvas);
world.add(new THREE.HemisphereLight(0xffffff, 0x404050, 1.6));
const sun = new THREE.DirectionalLight(0xffffff, 2);
sun.position.set(3, 6, 4);
world.add(sun);
const grid = new THREE.GridHelper(10, 20, 0x556070, 0x3a4048);
world.add(grid);
const handle = new THREE.Mesh(new THREE.SphereGeometry(1, 16, 12), new THREE.MeshBasicMaterial({ color: 0xff3355, depthTest: false }));
handle.renderOrder = 2;
handle.visible = false;
world.add(handle);
const expressive = new ExpressiveTools(world, camera, canvas, orbit, () => state.character?.scene ?? null);

type Mode = 'none' | 'character' | 'crowd' | 'motion';
const state = {
  mode: 'none' as Mode,
  character: null as CharacterView | null,
  crowd: null as CrowdView | null,
  motion: null as MotionView | null,
  playing: true,
  twisted: false,
  ik: null as null | { root: number; end: number; iterations: number; error: number; reached: boolean },
  simMs: 0,
  frameMs: 0,
  steps: 0,
};

function resize(): void {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / Math.max(h, 1);
  // Centres the view in the part of the canvas the panel leaves free.
  camera.setViewOffset(w, Math.max(h, 1), freeWidth() < w ? (w - freeWidth()) / 2 : 0, 0, w, Math.max(h, 1));
}
window.addEventListener('resize', resize);

/// Width of the canvas left of the panel.
function freeWidth(): number {
  const c = canvas.getBoundingClientRect(), p = $('panel').getBoundingClientRect();
  return p.width < c.width / 2 ? p.left - c.left : c.width;
}

function frame(box: THREE.Box3): void {
  if (box.isEmpty()) return;
  const center = box.getCenter(new THREE.Vector3());
  const size = Math.max(...box.getSize(new THREE.Vector3()).toArray(), 1e-3);
  orbit.target.copy(center);
  camera.position.copy(center).add(new THREE.Vector3(0.35, 0.3, 1).normalize().multiplyScalar(size * 1.6));
  camera.near = size / 200;
  camera.far = size * 50;
  camera.updateProjectionMatrix();
  grid.scale.setScalar(size / 4);
  grid.position.y = box.min.y;
  handle.scale.setScalar(size / 60);
}

/// Brings the camera close to the twisted forearm, where LBS and DQS differ.
function lookAtArm(scene: Scene): void {
  const names = scene.joint_names();
  const box = new THREE.Box3();
  for (const n of ['upper_arm.l', 'forearm.l', 'hand.l']) {
    const j = names.indexOf(n);
    if (j >= 0) box.expandByPoint(jointPosition(scene, j));
  }
  if (box.isEmpty()) return;
  const center = box.getCenter(new THREE.Vector3());
  const size = Math.max(...box.getSize(new THREE.Vector3()).toArray());
  orbit.target.copy(center);
  camera.position.copy(center).add(new THREE.Vector3(0.2, 0.45, 1).normalize().multiplyScalar(size * 2.2));
}

function clear(): void {
  for (const v of [state.character, state.crowd, state.motion]) {
    if (v) {
      world.remove(v.group);
      v.dispose();
    }
  }
  state.character = null;
  state.crowd = null;
  state.motion = null;
  state.ik = null;
  followed = null;
  handle.visible = false;
  expressive.reset();
  $<HTMLInputElement>('ik-on').checked = false;
  for (const id of ['time', 'ik-report', 'source', 'motion-label']) $(id).textContent = '';
}

/// Shows the panel sections that apply to what is open.
function sections(character: boolean, clips: boolean): void {
  $('anim').style.display = clips ? '' : 'none';
  $('skinning').style.display = character ? '' : 'none';
  $('ik').style.display = character ? '' : 'none';
  $('loa').style.display = character ? '' : 'none';
  $('principles').style.display = clips ? '' : 'none';
  $('motion').style.display = state.mode === 'motion' ? '' : 'none';
}

function fillSelect(select: HTMLSelectElement, items: string[], values?: (string | number)[]): void {
  select.replaceChildren(...items.map((t, i) => new Option(t, String(values ? values[i] : i))));
}

/// The skinning choice: rigkit's method, and whether three.js skins on the GPU with rigkit's
/// palette (LBS only) instead of drawing rigkit's CPU-skinned vertices.
function skinning(): { method: string; gpu: boolean } {
  const v = $<HTMLSelectElement>('method').value;
  return v === 'lbs-gpu' ? { method: 'lbs', gpu: true } : { method: v, gpu: false };
}

function showScene(scene: Scene, twisted: boolean): void {
  clear();
  state.mode = 'character';
  state.twisted = twisted;
  const clips = scene.clip_names();
  fillSelect($('clip'), clips);
  fillSelect($('fade-clip'), clips);
  if (clips.length > 1) $<HTMLSelectElement>('fade-clip').value = '1';
  const names = scene.joint_names();
  const bones = names.map((_, j) => j).filter((j) => scene.joint_is_bone(j));
  fillSelect($('ik-end'), bones.map((j) => names[j]), bones);
  const preferred = bones.find((j) => /hand.?l|lefthand|l_?hand|hand/i.test(names[j])) ?? bones[bones.length - 1];
  if (preferred !== undefined) $<HTMLSelectElement>('ik-end').value = String(preferred);
  // The follow-through spring: down to the last tail joint if there is one, else the head.
  fillSelect($('pr-spring-end'), bones.map((j) => names[j]), bones);
  const springEnd = bones.filter((j) => /tail/i.test(names[j])).pop() ?? bones.find((j) => /head/i.test(names[j])) ?? preferred;
  if (springEnd !== undefined) $<HTMLSelectElement>('pr-spring-end').value = String(springEnd);
  fillSelect($('weights-bone'), ['none', ...bones.map((j) => names[j])], [-1, ...bones]);
  $('twist-label').style.display = twisted ? '' : 'none';
  sections(true, clips.length > 0);
  const view = new CharacterView(scene);
  state.character = view;
  world.add(view.group);
  step(0);
  scene.skin('lbs'); // the box is taken around skinned vertices, which the GPU path leaves out
  frame(view.bounds());
  if (twisted) lookAtArm(scene);
  if (expressive.on) expressive.snapCamera();
  $('source').textContent = `${scene.source()}: ${names.length} joints, ${scene.mesh_count()} meshes, ${clips.length} clips`;
}

/// What was opened last, kept so that a new BVH scale can reload it.
type Opened = { name: string; bytes: Uint8Array; others: { name: string; bytes: Uint8Array }[] };
let opened: Opened | null = null;

/// BVH offsets times this give metres (the loader never guesses units).
function bvhScale(): number {
  const s = Number($<HTMLInputElement>('bvh-scale').value);
  return s > 0 ? s : 1;
}

/// Loads a file with the files opened beside it (the buffers a .gltf names); rigkit's error,
/// which names the file, is shown in the panel.
function load(o: Opened): void {
  const others = new Files();
  try {
    for (const f of o.others) others.add(f.name, f.bytes);
    showScene(Scene.load(o.bytes, o.name, bvhScale(), others), false);
    opened = o;
  } catch (e) {
    $('source').textContent = e instanceof Error ? e.message : `${o.name}: ${e}`;
    throw e;
  } finally {
    others.free();
  }
}

/// Opens a motion database (`.rkm`, `rigkit motion db`) for motion matching, searching the
/// ranges carrying one of the tags typed in the panel (all when empty). rigkit's error, which
/// names the file, is shown in the panel, then thrown.
function openMotion(o: { name: string; bytes: Uint8Array }): void {
  let matcher: MotionMatcher;
  try {
    matcher = new MotionMatcher(o.bytes, o.name, $<HTMLInputElement>('motion-tags').value);
  } catch (e) {
    $('source').textContent = e instanceof Error ? e.message : `${o.name}: ${e}`;
    throw e;
  }
  clear();
  opened = null;
  motionBytes = o;
  state.mode = 'motion';
  sections(false, false);
  state.motion = new MotionView(matcher, o.name);
  world.add(state.motion.group);
  state.motion.update(0, camera, false);
  const box = state.motion.bounds().expandByScalar(1.5);
  frame(box);
  const tags = matcher.tags();
  $('source').textContent = `${o.name}: ${matcher.frames()} frames at ${matcher.frame_rate()} Hz, ${matcher.range_count()} ranges, ${matcher.candidate_frames()} candidate frames${tags.length > 0 ? ` tagged ${tags.join(' or ')}` : ''}`;
}
/// The database open, kept so that new tags can reload it.
let motionBytes: { name: string; bytes: Uint8Array } | null = null;

/// Opens a file by URL; for a `.gltf`, the files its buffers and images name by relative URI
/// are fetched beside it and handed to rigkit by name, as if picked together. One that cannot
/// be fetched is left out, so that a missing buffer gives rigkit's error naming it. Errors are
/// shown in the panel, then thrown.
async function openUrl(url: string): Promise<void> {
  const response = await fetch(url);
  if (!response.ok) {
    const message = `${url}: HTTP ${response.status}`;
    $('source').textContent = message;
    throw new Error(message);
  }
  const name = decodeURIComponent(url.split('/').pop() ?? url);
  const bytes = new Uint8Array(await response.arrayBuffer());
  if (/\.rkm$/i.test(name)) return openMotion({ name, bytes });
  const base = new URL(url, location.href);
  // rigkit's list (`io::gltf::external_uris`, also what `rigkit view` serves): decoded, relative,
  // inside the directory; a URI it leaves out is not fetched, and rigkit's error names it.
  const others = /\.gltf$/i.test(name) ? await Promise.all(gltf_external_uris(bytes).map((uri) => fetchBeside(uri, base))) : [];
  load({ name, bytes, others: others.filter((f) => f !== null) });
}

/// The file `uri` (decoded, relative, from `gltf_external_uris`) names relative to `base`,
/// under the name rigkit matches it by (its last path segment), or null if it cannot be fetched.
async function fetchBeside(uri: string, base: URL): Promise<{ name: string; bytes: Uint8Array } | null> {
  try {
    const response = await fetch(new URL(uri.split('/').map(encodeURIComponent).join('/'), base));
    if (!response.ok) return null;
    const name = uri.split('/').pop() ?? uri;
    return { name, bytes: new Uint8Array(await response.arrayBuffer()) };
  } catch {
    return null;
  }
}

function openTwisted(): void {
  opened = null;
  showScene(Scene.twisted_arm(Number($<HTMLInputElement>('twist').value)), true);
}

function openCrowd(): void {
  opened = null;
  clear();
  const scenario = $<HTMLSelectElement>('scenario').value;
  const agents = Math.max(1, Math.floor(Number($<HTMLInputElement>('agents').value)));
  const crowd = new Crowd(scenario, agents, $<HTMLSelectElement>('model').value, 1n);
  state.mode = 'crowd';
  sections(false, false);
  state.crowd = new CrowdView(crowd);
  state.steps = 0;
  world.add(state.crowd.group);
  frame(state.crowd.bounds());
  $('source').textContent = `crowd: ${scenario}, ${agents} agents`;
}

/// The IK chain's root: `length - 1` joints above the end.
function chainRoot(scene: Scene, end: number, length: number): number {
  const parents = scene.parents();
  let root = end;
  for (let k = 1; k < length && parents[root] >= 0; k++) root = parents[root];
  return root;
}

function jointPosition(scene: Scene, j: number): THREE.Vector3 {
  const p = scene.joint_positions();
  return new THREE.Vector3(p[3 * j], p[3 * j + 1], p[3 * j + 2]);
}

/// Moves the camera and its target with the root joint, so that root motion stays in view.
let followed: THREE.Vector3 | null = null;
function follow(root: THREE.Vector3): void {
  if (followed && !dragging) {
    const delta = root.clone().sub(followed);
    delta.y = 0;
    camera.position.add(delta);
    orbit.target.add(delta);
    if (handle.visible) handle.position.add(delta);
  }
  followed = root;
}

/// One animation frame of rigkit work: playback, pose, IK, skinning.
function step(dt: number): void {
  const t0 = performance.now();
  if (state.mode === 'character' && state.character) {
    const scene = state.character.scene;
    if (state.playing) scene.advance(dt * Number($<HTMLInputElement>('speed').value));
    scene.evaluate();
    expressive.solve(scene);
    if ($<HTMLInputElement>('ik-on').checked) {
      const end = Number($<HTMLSelectElement>('ik-end').value);
      const root = chainRoot(scene, end, Number($<HTMLInputElement>('ik-length').value));
      if (!handle.visible) {
        scene.pose();
        handle.position.copy(jointPosition(scene, end));
        handle.visible = true;
      }
      const [iterations, error, reached] = scene.solve_ik(root, end, $<HTMLSelectElement>('solver').value, new Float32Array(handle.position.toArray()));
      state.ik = { root, end, iterations, error, reached: reached > 0 };
    } else {
      handle.visible = false;
      state.ik = null;
    }
    const { method, gpu } = skinning();
    if (gpu && !state.character.gpuNeedsCpu) scene.pose();
    else scene.skin(method);
    state.character.gpu = gpu;
    state.character.update();
    follow(jointPosition(scene, 0));
  } else if (state.mode === 'motion' && state.motion) {
    state.motion.update(dt, camera, state.playing);
    follow(state.motion.rootPosition());
    $('motion-label').textContent = state.motion.label();
  } else if (state.mode === 'crowd' && state.crowd && state.playing && dt > 0) {
    state.crowd.crowd.step();
    state.crowd.update();
    state.steps++;
  }
  state.simMs = performance.now() - t0;
}

let last = performance.now();
function loop(now: number): void {
  const dt = Math.min((now - last) / 1000, 0.1);
  state.frameMs = 0.9 * state.frameMs + 0.1 * (now - last);
  last = now;
  step(dt);
  orbit.update();
  renderer.render(world, camera);
  showStats();
  requestAnimationFrame(loop);
}

function showStats(): void {
  const lines = [`frame ${state.frameMs.toFixed(1)} ms`, `sim   ${state.simMs.toFixed(2)} ms`];
  if (state.character) {
    lines.push(`vertices ${state.character.vertexCount}`);
    if (state.character.gpu) lines.push('skinned on the GPU (rigkit palette)');
    const s = state.character.scene;
    const clip = s.clip();
    if (clip >= 0) {
      const start = s.clip_start(clip), d = s.clip_duration(clip);
      const t = s.time();
      $('time').textContent = `${t.toFixed(2)} / ${(start + d).toFixed(2)} s` + (s.fade_target() >= 0 ? `, fade ${(100 * s.fade_weight()).toFixed(0)}%` : '');
      if (document.activeElement !== $('scrub')) $<HTMLInputElement>('scrub').value = String(d > 0 ? (t - start) / d : 0);
      if ($<HTMLSelectElement>('clip').value !== String(clip)) $<HTMLSelectElement>('clip').value = String(clip);
    }
  }
  if (state.crowd) lines.push(`agents ${state.crowd.crowd.len()}, step ${state.steps}, t ${state.crowd.crowd.time().toFixed(1)} s`);
  if (state.ik) {
    $('ik-report').textContent = `${state.ik.iterations} iterations, error ${state.ik.error.toExponential(2)}${state.ik.reached ? '' : ' (not reached)'}`;
  }
  $('stats').textContent = lines.join('\n');
}

// Dragging the IK handle in the plane facing the camera.
const ray = new THREE.Raycaster();
const plane = new THREE.Plane();
let dragging = false;
function pointer(e: PointerEvent): THREE.Vector2 {
  const r = canvas.getBoundingClientRect();
  return new THREE.Vector2(((e.clientX - r.left) / r.width) * 2 - 1, -((e.clientY - r.top) / r.height) * 2 + 1);
}
canvas.addEventListener('pointerdown', (e) => {
  if (!handle.visible) return;
  ray.setFromCamera(pointer(e), camera);
  const hit = ray.ray.distanceToPoint(handle.position) < handle.scale.x * 2.5;
  if (!hit) return;
  dragging = true;
  orbit.enabled = false;
  plane.setFromNormalAndCoplanarPoint(camera.getWorldDirection(new THREE.Vector3()), handle.position);
  canvas.setPointerCapture(e.pointerId);
});
canvas.addEventListener('pointermove', (e) => {
  if (!dragging) return;
  ray.setFromCamera(pointer(e), camera);
  const p = ray.ray.intersectPlane(plane, new THREE.Vector3());
  if (p) handle.position.copy(p);
});
canvas.addEventListener('pointerup', () => {
  dragging = false;
  orbit.enabled = !expressive.on;
});

// Files: picker, drag-and-drop, or ?file=URL (what `rigkit view FILE` prints).
/// Opens picked or dropped files: the first .gltf, .glb, .bvh or .fbx (converted by the server,
/// fbx.ts) among them, with the others as
/// the files it may name (a .gltf's external buffers). A file rigkit rejects leaves its message
/// in the panel.
async function openFiles(list: FileList | File[]): Promise<void> {
  const files = await Promise.all(Array.from(list, async (f) => ({ name: f.name, bytes: new Uint8Array(await f.arrayBuffer()) })));
  const main = files.find((f) => /\.(gltf|glb|bvh|fbx|rkm)$/i.test(f.name)) ?? files[0];
  if (!main) return;
  try {
    if (/\.rkm$/i.test(main.name)) return openMotion(main);
    if (/\.fbx$/i.test(main.name)) return load({ ...(await fbxToGlb(main.name, main.bytes)), others: [] });
    load({ ...main, others: files.filter((f) => f !== main) });
  } catch (e) {
    // load has shown its error; fbxToGlb's is shown here.
    if (/\.fbx$/i.test(main.name)) $('source').textContent = e instanceof Error ? e.message : `${main.name}: ${e}`;
  }
}
$<HTMLInputElement>('file').addEventListener('change', (e) => {
  const files = (e.target as HTMLInputElement).files;
  if (files && files.length > 0) void openFiles(files);
});
window.addEventListener('dragover', (e) => {
  e.preventDefault();
  document.body.classList.add('dragging');
});
window.addEventListener('dragleave', () => document.body.classList.remove('dragging'));
window.addEventListener('drop', (e) => {
  e.preventDefault();
  document.body.classList.remove('dragging');
  const files = e.dataTransfer?.files;
  if (files && files.length > 0) void openFiles(files);
});
$('bvh-scale').addEventListener('change', () => {
  if (opened && /\.bvh$/i.test(opened.name)) {
    try {
      load(opened);
    } catch {
      // load has shown the error.
    }
  }
});

// Motion matching: the keyboard is the stick (motion.ts); new tags reload the database.
for (const [type, down] of [['keydown', true], ['keyup', false]] as const) {
  window.addEventListener(type, (e) => {
    if (state.motion && !(e.target instanceof HTMLInputElement) && state.motion.key(e, down)) e.preventDefault();
  });
}
$('motion-tags').addEventListener('change', () => {
  if (motionBytes && state.mode === 'motion') {
    try {
      openMotion(motionBytes);
    } catch {
      // openMotion has shown the error.
    }
  }
});
$('twisted').addEventListener('click', openTwisted);
$('twist').addEventListener('input', () => state.character?.scene.set_twist(Number($<HTMLInputElement>('twist').value)));
$('crowd-mode').addEventListener('click', openCrowd);
$('crowd-run').addEventListener('click', openCrowd);
$('clip').addEventListener('change', () => state.character?.scene.play(Number($<HTMLSelectElement>('clip').value)));
$('play').addEventListener('click', () => {
  state.playing = !state.playing;
  $('play').textContent = state.playing ? 'Pause' : 'Play';
});
$('loop').addEventListener('change', () => state.character?.scene.set_loop($<HTMLInputElement>('loop').checked));
$('scrub').addEventListener('input', () => {
  const s = state.character?.scene;
  if (!s || s.clip() < 0) return;
  const c = s.clip();
  s.set_time(s.clip_start(c) + Number($<HTMLInputElement>('scrub').value) * s.clip_duration(c));
});
$('fade').addEventListener('click', () => {
  state.character?.scene.crossfade_to(Number($<HTMLSelectElement>('fade-clip').value), Number($<HTMLInputElement>('fade-duration').value));
});
$('skeleton').addEventListener('change', () => {
  if (state.character) state.character.skeletonVisible = $<HTMLInputElement>('skeleton').checked;
});
$('ik-on').addEventListener('change', () => {
  handle.visible = false;
  if ($<HTMLInputElement>('ik-on').checked) expressive.setOn(false);
});
// Line of action: drawing turns the IK handle off, and the camera to the view.
$('loa-on').addEventListener('change', () => {
  const on = $<HTMLInputElement>('loa-on').checked;
  if (on) $<HTMLInputElement>('ik-on').checked = false;
  expressive.setOn(on);
});
// A stroke belongs to its view: changing the view clears it.
$('loa-view').addEventListener('change', () => {
  expressive.clear();
  if (expressive.on) expressive.snapCamera();
});
$('loa-chain').addEventListener('change', () => expressive.apply());
$('loa-clear').addEventListener('click', () => expressive.clear());
/// The principle sliders' values and the spring chain, handed to rigkit.
function principles(): void {
  const scene = state.character?.scene;
  if (!scene) return;
  const end = Number($<HTMLSelectElement>('pr-spring-end').value);
  expressive.applyPrinciples(scene, expressive.amounts(chainRoot(scene, end, Number($<HTMLInputElement>('pr-spring-length').value)), end));
}
for (const id of ['pr-exaggeration', 'pr-anticipation', 'pr-squash', 'pr-spring']) $(id).addEventListener('input', principles);
for (const id of ['pr-spring-end', 'pr-spring-length']) $(id).addEventListener('change', principles);
$('ik-end').addEventListener('change', () => (handle.visible = false));
$('weights-bone').addEventListener('change', () => state.character?.showWeights(Number($<HTMLSelectElement>('weights-bone').value)));
$('ik-length').addEventListener('change', () => (handle.visible = false));

/// The GPU path against the CPU path on the current pose: for every mesh three.js skins, the
/// vertices three.js's own SkinnedMesh.getVertexPosition computes from rigkit's palette and
/// influences, against rigkit's LBS output; the largest distance, also relative to the diagonal
/// of the mesh's box. `withoutNormals` counts the meshes whose file has no normals (their normals
/// are computed by three.js: from the skinned vertices on the CPU path, from the bind pose and then
/// skinned on the GPU path, so that their shading differs slightly).
function gpuCheck(): { meshes: number; vertices: number; maxDiff: number; maxRelative: number; diagonal: number; withoutNormals: number } | null {
  const view = state.character;
  if (!view) return null;
  view.scene.skin('lbs');
  view.updatePalettes();
  const out = { meshes: 0, vertices: 0, maxDiff: 0, maxRelative: 0, diagonal: 0, withoutNormals: 0 };
  const v = new THREE.Vector3(), w = new THREE.Vector3();
  for (let m = 0; m < view.scene.mesh_count(); m++) {
    const mesh = view.skinnedMesh(m);
    if (!mesh) continue;
    const cpu = view.scene.positions(m);
    const box = new THREE.Box3().setFromArray(cpu);
    const diagonal = box.min.distanceTo(box.max);
    let diff = 0;
    for (let i = 0; i < cpu.length / 3; i++) {
      mesh.getVertexPosition(i, v);
      diff = Math.max(diff, v.distanceTo(w.fromArray(cpu, 3 * i)));
    }
    out.meshes++;
    if (view.scene.rest_normals(m).length === 0) out.withoutNormals++;
    out.vertices += cpu.length / 3;
    out.maxDiff = Math.max(out.maxDiff, diff);
    out.maxRelative = Math.max(out.maxRelative, diff / Math.max(diagonal, 1e-12));
    out.diagonal = Math.max(out.diagonal, diagonal);
  }
  return out;
}

// `rigkit view --physics`: a click pushes the simulated character (physics.ts); the server's new
// motion opens at the same playhead, seen from the same place.
const physics = new PhysicsPushes(canvas, camera, () => state.character?.scene ?? null, (name, bytes, time) => {
  const [eye, target] = [camera.position.clone(), orbit.target.clone()];
  load({ name, bytes, others: [] });
  camera.position.copy(eye);
  orbit.target.copy(target);
  state.character?.scene.set_time(time);
});

/// What the browser tests read and drive.
const hooks = {
  physics: physics.hooks(),
  ready: false,
  openUrl,
  openTwisted,
  info: () => ({
    mode: state.mode,
    source: state.character?.scene.source() ?? null,
    clips: state.character?.scene.clip_names() ?? [],
    clip: state.character?.scene.clip() ?? -1,
    time: state.character?.scene.time() ?? 0,
    fadeWeight: state.character?.scene.fade_weight() ?? 0,
    vertexCount: state.character?.vertexCount ?? 0,
    gpu: state.character?.gpu ?? false,
    gpuMeshes: state.character?.gpuCounts ?? null,
    /// Visible three.js meshes of the character, by kind: what the last frame drew.
    drawn: (() => {
      const n = { skinned: 0, plain: 0 };
      state.character?.group.traverseVisible((o) => {
        if (o instanceof THREE.SkinnedMesh) n.skinned++;
        else if (o instanceof THREE.Mesh) n.plain++;
      });
      return n;
    })(),
    bvhScale: bvhScale(),
    ik: state.ik,
    steps: state.steps,
    agents: state.crowd?.crowd.len() ?? 0,
  }),
  /// Page coordinates of a model-space point.
  toScreen: (p: number[]) => {
    const v = new THREE.Vector3(p[0], p[1], p[2]).project(camera);
    const r = canvas.getBoundingClientRect();
    return { x: r.left + ((v.x + 1) / 2) * r.width, y: r.top + ((1 - v.y) / 2) * r.height };
  },
  handle: () => (handle.visible ? handle.position.toArray() : null),
  joint: (j: number) => (state.character ? jointPosition(state.character.scene, j).toArray() : null),
  crowdPositions: () => Array.from(state.crowd?.crowd.positions() ?? []),
  /// Screen-space box of the named joints (for comparing screenshots where the arm is).
  /// Screen-space box of every joint, and the size of the canvas left of the panel (for
  /// checking the framing).
  skeletonBox: () => {
    const s = state.character?.scene;
    if (!s) return null;
    const pts = s.joint_names().map((_, j) => hooks.toScreen(jointPosition(s, j).toArray()));
    const r = canvas.getBoundingClientRect();
    return { x0: Math.min(...pts.map((p) => p.x)) - r.left, x1: Math.max(...pts.map((p) => p.x)) - r.left, y0: Math.min(...pts.map((p) => p.y)) - r.top, y1: Math.max(...pts.map((p) => p.y)) - r.top, width: freeWidth(), height: r.height };
  },
  jointPositions: () => Array.from(state.character?.scene.joint_positions() ?? []),
  gpuCheck,
  jointBox: (names: string[]) => {
    const s = state.character?.scene;
    if (!s) return null;
    const all = s.joint_names();
    const pts = names.map((n) => all.indexOf(n)).filter((j) => j >= 0).map((j) => hooks.toScreen(jointPosition(s, j).toArray()));
    return { x0: Math.min(...pts.map((p) => p.x)), x1: Math.max(...pts.map((p) => p.x)), y0: Math.min(...pts.map((p) => p.y)), y1: Math.max(...pts.map((p) => p.y)) };
  },
  bench: runBench,
  /// The stroke as rigkit follows it (view-plane u, v pairs), its view, the chain and the fit.
  lineOfAction: () => {
    const s = state.character?.scene;
    if (!s) return null;
    const names = s.joint_names();
    return { points: Array.from(s.line_of_action_points()), drawn: expressive.points, view: expressive.view, chain: expressive.chain.map((j) => names[j]), fit: expressive.fit };
  },
  /// rigkit's local pose: translation, rotation (x, y, z, w), scale per joint.
  localPose: () => Array.from(state.character?.scene.local_pose() ?? []),
  jointNames: () => state.character?.scene.joint_names() ?? [],
  principles: () => (state.character ? expressive.amounts(0, 0) : null),
  /// Motion matching: plays a stick script (`perFrame` controller steps per animation frame).
  motionPlay: (script: StickScript, perFrame: number) => state.motion?.play(script, perFrame),
  /// The motion-matching run so far: roots (x, z per step), counts, the drawn features (world
  /// points: trajectory, directions, feet) of the last query and best match, the label.
  motion: () => {
    const m = state.motion;
    if (!m) return null;
    return {
      roots: m.roots.slice(), searches: m.searches, transitions: m.transitions, mismatches: m.mismatches,
      playing: m.scriptPlaying(), query: Array.from(m.query), best: Array.from(m.best), joints: Array.from(m.joints),
      trajectoryPoints: m.matcher.trajectory_points(), frame: m.matcher.frame(), bestFrame: Number(m.matcher.best_frame()),
      label: $('motion-label').textContent, tags: m.matcher.tags(),
      /// Each range played (by index): its name and tags.
      ranges: [...new Set(m.played.map((f) => m.matcher.range_of(f)))].map((r) => ({ range: r, name: m.matcher.range_name(r), tags: m.matcher.range_tags(r) })),
      drawn: (() => {
        let n = 0;
        m.group.traverseVisible((o) => { if (o instanceof THREE.Mesh) n++; });
        return n;
      })(),
    };
  },
};
(window as unknown as { viewer: typeof hooks }).viewer = hooks;

await init();
fillSelect($('scenario'), Crowd.scenario_names(), Crowd.scenario_names());
resize();
const file = new URLSearchParams(location.search).get('file');
// A file that cannot be opened leaves its error in the panel and the page working.
if (file) await openUrl(file).catch(() => undefined);
else openTwisted();
hooks.ready = true;
requestAnimationFrame(loop);
