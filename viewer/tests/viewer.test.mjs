// Browser tests of the web viewer: `rigkit view MODEL` serves it, Playwright drives Debian's
// headless Chromium. Every glTF model of the data folder is opened and played, then drawn both from
// rigkit's CPU skinning and by three.js's skinning shader fed with rigkit's palette: three.js's
// SkinnedMesh.getVertexPosition must match rigkit's LBS within 1e-5 of the box diagonal and the two
// screenshots must agree. A dropped .fbx is converted by the server and opened. A .gltf with an external .bin (made here from Fox.glb) is opened from
// several files at once and from the command line, and without its .bin (or naming one outside
// its directory, from the command line) gives rigkit's error; a BVH is opened at two scales
// (joints scale exactly, the camera frames the skeleton both times). The twisted arm is
// shown with LBS and DQS (the screenshots must differ where the arm is); the IK handle is dragged
// (the effector must follow); a line-of-action stroke is drawn on KayKit_Knight (the pose must be
// `rigkit pose`'s on the same stroke) and each principle slider is moved on Fox's Walk (the pose must
// change and equal `rigkit expressive --op ...`'s); 1,000 agents are run with ORCA and boids (they must move); the
// WebAssembly timings are measured and printed. Screenshots go to viewer/test-artifacts/.
// Data: $RIGKIT_DATA, default ../shared/data beside the project (skipped when absent unless CI=true).
import { chromium } from 'playwright-core';
import { spawn } from 'node:child_process';
import { performance } from 'node:perf_hooks';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const projectRoot = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const rigkit = process.env.RIGKIT_BIN ?? path.join(projectRoot, 'target/release/rigkit');
const data = process.env.RIGKIT_DATA ?? path.join(projectRoot, '../shared/data');
const artifacts = path.join(projectRoot, 'viewer/test-artifacts');
fs.mkdirSync(artifacts, { recursive: true });

const failures = [];
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures.push(what);
}

/// Starts `rigkit view [file] [extra...] --port 0` and resolves with its URL and the process.
function serve(file, extra = []) {
  const child = spawn(rigkit, ['view', ...(file ? [file] : []), ...extra, '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
  return new Promise((resolve, reject) => {
    let text = '';
    child.stdout.on('data', (chunk) => {
      text += chunk;
      const m = text.match(/http:\/\/\S+/);
      if (m) resolve({ url: m[0], child });
    });
    child.on('exit', (code) => reject(new Error(`rigkit view exited with ${code}`)));
  });
}

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'rigkit-chromium-'));
// A fresh profile directory (Playwright takes it as the persistent context's --user-data-dir).
const browser = await chromium.launchPersistentContext(profile, {
  viewport: { width: 1000, height: 700 },
  executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
  args: [
    '--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--disable-quic', '--no-first-run', '--disable-component-update', '--disable-sync',
    // WebGL on the CPU (SwiftShader), as --disable-gpu leaves no other WebGL.
    '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
  ],
});

/// A page with its console errors collected.
async function open(url) {
  const page = await browser.newPage();
  const errors = [];
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url);
  await page.waitForFunction(() => window.viewer?.ready, null, { timeout: 60000 });
  return { page, errors };
}

const frames = (page, n) => page.evaluate((n) => new Promise((r) => {
  const f = (k) => (k === 0 ? r() : requestAnimationFrame(() => f(k - 1)));
  f(n);
}), n);

/// Pixel statistics of a PNG decoded in the page: share of pixels unlike the background, luminance
/// spread, and (with `other`) the mean absolute difference to another PNG inside `box`.
async function pixels(page, png, other = null, box = null) {
  return page.evaluate(async ([a, b, box]) => {
    const load = async (b64) => {
      const img = new Image();
      img.src = `data:image/png;base64,${b64}`;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width;
      c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      return g.getImageData(0, 0, c.width, c.height);
    };
    const A = await load(a);
    const B = b ? await load(b) : null;
    const [x0, y0, x1, y1] = box ? [box.x0, box.y0, box.x1, box.y1].map(Math.round) : [0, 0, A.width, A.height];
    let unlike = 0, n = 0, sum = 0, sum2 = 0, diff = 0, differing = 0;
    for (let y = Math.max(0, y0); y < Math.min(A.height, y1); y++) {
      for (let x = Math.max(0, x0); x < Math.min(A.width, x1); x++) {
        const i = 4 * (y * A.width + x);
        const [r, g, bl] = [A.data[i], A.data[i + 1], A.data[i + 2]];
        const lum = 0.2126 * r + 0.7152 * g + 0.0722 * bl;
        n++;
        sum += lum;
        sum2 += lum * lum;
        if (Math.abs(r - 0x20) + Math.abs(g - 0x24) + Math.abs(bl - 0x2a) > 24) unlike++;
        if (B) {
          const d = Math.abs(r - B.data[i]) + Math.abs(g - B.data[i + 1]) + Math.abs(bl - B.data[i + 2]);
          diff += d;
          if (d > 48) differing++;
        }
      }
    }
    const mean = sum / n;
    return { covered: unlike / n, std: Math.sqrt(Math.max(0, sum2 / n - mean * mean)), diff: B ? diff / (3 * n) : null, differing: B ? differing / n : null };
  }, [png.toString('base64'), other?.toString('base64') ?? null, box]);
}

async function shot(page, name) {
  const file = path.join(artifacts, `${name}.png`);
  const png = await page.locator('#view').screenshot({ path: file });
  return png;
}

const gltfDir = path.join(data, 'gltf');
const models = fs.existsSync(gltfDir) ? fs.readdirSync(gltfDir).filter((f) => /\.(glb|gltf)$/i.test(f)).sort() : [];
if (models.length === 0) {
  if (process.env.CI === 'true') throw new Error(`viewer test: no glTF models in ${gltfDir}, and CI=true requires them`);
  console.log(`viewer test: no data in ${gltfDir}; model tests skipped`);
}

/// The GLB split into a .gltf and the external .bin its buffer names (a fixture made at test
/// time from the JSON and BIN chunks; see the GLB layout in the glTF specification).
function splitGlb(glb, dir, stem) {
  const jsonLength = glb.readUInt32LE(12);
  const json = JSON.parse(glb.subarray(20, 20 + jsonLength).toString('utf8'));
  const binAt = 20 + jsonLength;
  const bin = glb.subarray(binAt + 8, binAt + 8 + glb.readUInt32LE(binAt));
  json.buffers[0].uri = `${stem}.bin`;
  const gltf = path.join(dir, `${stem}.gltf`), binFile = path.join(dir, `${stem}.bin`);
  fs.writeFileSync(gltf, JSON.stringify(json));
  fs.writeFileSync(binFile, bin);
  return { gltf, bin: binFile };
}

const modelInfo = {};
const gpuRows = [];

/// Switches the page (showing rigkit's CPU LBS, screenshot `cpuPng`, paused) to three.js's GPU
/// skinning with rigkit's palette and checks both ways: vertices read back through three.js's
/// SkinnedMesh against rigkit's LBS, and the two screenshots.
async function compareGpu(page, model, cpuPng) {
  await page.selectOption('#method', 'lbs-gpu');
  await frames(page, 3);
  const gpuPng = await shot(page, `model-${model.replace(/ /g, '-')}-gpu`);
  const gpuInfo = await page.evaluate(() => window.viewer.info());
  // Where the canvas shows only the scene: below the stats and left of the panel (their
  // text differs between the paths).
  const sceneBox = await page.evaluate(() => {
    const [c, p, s] = ['view', 'panel', 'stats'].map((id) => document.getElementById(id).getBoundingClientRect());
    return { x0: 0, y0: s.bottom - c.top + 2, x1: p.left - c.left - 1, y1: c.height };
  });
  const cmp = await pixels(page, gpuPng, cpuPng, sceneBox);
  const g = await page.evaluate(() => window.viewer.gpuCheck());
  gpuRows.push({ model, ...gpuInfo.gpuMeshes, normals: g.withoutNormals === 0, vertices: g.vertices, maxDiff: g.maxDiff, maxRelative: g.maxRelative, covered: cmp.covered, meanDiff: cmp.diff, differing: cmp.differing });
  const { skinned, node, cpu } = gpuInfo.gpuMeshes;
  check(gpuInfo.drawn.skinned === skinned && gpuInfo.drawn.plain === node + cpu && skinned > 0,
    `${model}: the GPU path draws ${gpuInfo.drawn.skinned} SkinnedMeshes and ${gpuInfo.drawn.plain} plain meshes (${node} following their node, ${cpu} from rigkit's CPU output)`);
  check(gpuInfo.gpu && g.meshes === skinned && g.maxRelative <= 1e-5,
    `${model}: three.js skinning with rigkit's palette matches rigkit's LBS on ${g.meshes} meshes, ${g.vertices} vertices: max ${g.maxDiff.toExponential(2)} = ${g.maxRelative.toExponential(2)} of the diagonal (≤ 1e-5)`);
  // Meshes without normals in the file are shaded from normals three.js computes, differently on
  // the two paths (skinned vertices vs skinned bind-pose normals): a looser bound for them.
  const bound = g.withoutNormals > 0 ? 0.01 : 0.001;
  check(cmp.covered > 0.01 && cmp.diff < 1 && cmp.differing < bound,
    `${model}: GPU and CPU screenshots agree (mean |diff| ${cmp.diff.toFixed(3)} levels, ${(100 * cmp.differing).toFixed(3)}% pixels differ by > 48, bound ${100 * bound}%${g.withoutNormals > 0 ? ': no normals in the file' : ''})`);
}

/// The root's ground path (x, z per frame) of the motion `rigkit motion match` wrote: the
/// translation keys of the simulation bone (node "Simulation", joint 0) in the GLB.
function simulationPath(glbFile) {
  const glb = fs.readFileSync(glbFile);
  const jsonLength = glb.readUInt32LE(12);
  const json = JSON.parse(glb.subarray(20, 20 + jsonLength).toString('utf8'));
  const bin = glb.subarray(20 + jsonLength + 8);
  const node = json.nodes.findIndex((n) => n.name === 'Simulation');
  const anim = json.animations[0];
  const channel = anim.channels.find((c) => c.target.node === node && c.target.path === 'translation');
  const accessor = json.accessors[anim.samplers[channel.sampler].output];
  const view = json.bufferViews[accessor.bufferView];
  const offset = (view.byteOffset ?? 0) + (accessor.byteOffset ?? 0);
  const v = new Float32Array(bin.buffer.slice(bin.byteOffset + offset, bin.byteOffset + offset + 12 * accessor.count));
  const out = [];
  for (let i = 0; i < accessor.count; i++) out.push(v[3 * i], v[3 * i + 2]);
  return out;
}

/// Motion matching in the page: the CMU database (`rigkit motion db`) served by `rigkit view`,
/// a stick script played through the page's controller against `rigkit motion match` on the same
/// database and input (root path within 1e-4 m at every frame), with and without --tags walk; the
/// query's and the best match's features drawn, moving, finite.
async function motionTests() {
  const bvhDir = path.join(data, 'bvh');
  const clips = fs.existsSync(bvhDir) ? fs.readdirSync(bvhDir).filter((f) => f.endsWith('.bvh')).sort().map((f) => path.join(bvhDir, f)) : [];
  if (clips.length === 0) {
    if (process.env.CI === 'true') throw new Error(`viewer test: no BVH clips in ${bvhDir}, and CI=true requires them`);
    console.log(`SKIP: motion matching: no BVH clips in ${bvhDir}`);
    return;
  }
  const work = fs.mkdtempSync(path.join(os.tmpdir(), 'rigkit-motion-'));
  const run = (args) => new Promise((resolve) => {
    const p = spawn(rigkit, args);
    let text = '';
    p.stdout.on('data', (c) => (text += c));
    p.stderr.on('data', (c) => (text += c));
    p.on('close', (code) => resolve({ code, text }));
  });
  const rkm = path.join(work, 'cmu.rkm');
  const built = await run(['motion', 'db', '--clips', ...clips, '--scale', '0.056444', '--mirror', '--out', rkm]);
  check(built.code === 0, `motion: rigkit motion db (${built.text.trim().slice(0, 200)})`);
  const inputFile = path.join(projectRoot, 'reference/motion/inputs/turns_90.json');
  const script = JSON.parse(fs.readFileSync(inputFile, 'utf8'));
  const seconds = script.velocity.length * script.dt;
  const cli = {};
  for (const tags of ['', 'walk']) {
    const out = path.join(work, `turns${tags}.glb`);
    const r = await run(['motion', 'match', '--db', rkm, '--input', inputFile, '--seconds', String(seconds), '--out', out, ...(tags ? ['--tags', tags] : [])]);
    check(r.code === 0, `motion: rigkit motion match${tags ? ' --tags walk' : ''} (exit ${r.code}${r.code === 0 ? '' : `: ${r.text.slice(0, 200)}`})`);
    cli[tags] = r.code === 0 ? simulationPath(out) : [];
  }
  const { url, child } = await serve(rkm);
  try {
    const { page, errors } = await open(url);
    const opened = await page.evaluate(() => window.viewer.info().mode);
    check(opened === 'motion', `motion: rigkit view cmu.rkm opens the motion-matching mode (${opened}): "${await page.$eval('#source', (e) => e.textContent)}"`);
    for (const tags of ['', 'walk']) {
      if (tags) {
        await page.fill('#motion-tags', tags);
        await page.locator('#motion-tags').dispatchEvent('change');
        await page.waitForFunction(() => window.viewer.motion()?.tags.join() === 'walk');
      }
      const what = tags ? 'with tags walk' : 'all ranges';
      // Played at 60 steps per animation frame; markers sampled twice on the way.
      await page.evaluate((s) => window.viewer.motionPlay(s, 60), script);
      await page.waitForFunction(() => window.viewer.motion().roots.length >= 2 * 600);
      const a = await page.evaluate(() => window.viewer.motion());
      await page.waitForFunction(() => window.viewer.motion().roots.length >= 2 * 1500);
      const b = await page.evaluate(() => window.viewer.motion());
      if (!tags) await shot(page, 'motion-turns_90');
      await page.waitForFunction(() => !window.viewer.motion().playing, null, { timeout: 120000 });
      await frames(page, 2);
      const m = await page.evaluate(() => window.viewer.motion());
      if (!tags) await shot(page, 'motion-turns_90-end');
      const ref = cli[tags];
      let worst = 0;
      const n = Math.min(ref.length, m.roots.length) / 2;
      for (let i = 0; i < n; i++) worst = Math.max(worst, Math.hypot(m.roots[2 * i] - ref[2 * i], m.roots[2 * i + 1] - ref[2 * i + 1]));
      check(ref.length > 0 && m.roots.length === ref.length && worst <= 1e-4,
        `motion (${what}): the page's root path over ${m.roots.length / 2} steps of turns_90 is \`rigkit motion match\`'s (${ref.length / 2} frames) within ${worst.toExponential(2)} m (≤ 1e-4)`);
      const finite = [a, b, m].every((s) => [...s.roots, ...s.query, ...s.best, ...s.joints].every(Number.isFinite));
      check(finite, `motion (${what}): roots, joints and drawn features finite (no NaN)`);
      const moved = (key) => Math.max(...a[key].map((v, i) => Math.abs(v - b[key][i])));
      check(a.query.length === 3 * (2 * a.trajectoryPoints + 2) && moved('query') > 0.5 && moved('best') > 0.5,
        `motion (${what}): the query's and the best match's markers (${a.trajectoryPoints} points, directions, 2 feet) move (${moved('query').toFixed(2)} m, ${moved('best').toFixed(2)} m between steps 600 and 1500)`);
      check(m.drawn >= 2 * (a.trajectoryPoints + 2) && m.mismatches === 0 && m.searches >= 600,
        `motion (${what}): ${m.drawn} markers drawn, ${m.searches} searches, box = brute force on all (${m.mismatches} mismatches)`);
      check(/^frame \d+: /.test(m.label) && /best \d+/.test(m.label), `motion (${what}): label "${m.label.replace(/\n/g, ' | ')}"`);
      if (tags) {
        const untagged = m.ranges.filter((r) => !r.tags.includes('walk'));
        check(untagged.length === 0 && m.ranges.length > 0, `motion (with tags walk): only walk ranges played (${m.ranges.length} ranges: ${m.ranges.map((r) => r.name).join(', ').slice(0, 160)})`);
      }
    }
    const stats = await pixels(page, fs.readFileSync(path.join(artifacts, 'motion-turns_90.png')));
    check(stats.covered > 0.002, `motion: drawn (${(100 * stats.covered).toFixed(2)}% of the canvas)`);
    // The keyboard: W held for a second walks the character away from the camera.
    await page.fill('#motion-tags', '');
    await page.locator('#motion-tags').dispatchEvent('change');
    await page.waitForFunction(() => window.viewer.motion()?.tags.length === 0);
    const before = await page.evaluate(() => window.viewer.motion().roots.length);
    await page.locator('#view').click({ position: { x: 10, y: 300 } });
    await page.keyboard.down('w');
    await page.waitForTimeout(1500);
    await page.keyboard.up('w');
    const k = await page.evaluate(() => window.viewer.motion());
    const steps = (k.roots.length - before) / 2;
    const dist = Math.hypot(k.roots[k.roots.length - 2], k.roots[k.roots.length - 1]);
    check(steps > 0 && dist > 0.1, `motion: W held 1.5 s steps the controller ${steps} times in real time, the root moves ${dist.toFixed(2)} m`);
    await shot(page, 'motion-keyboard');
    check(errors.length === 0, `motion: no console error ${errors.join(' | ')}`);
    await page.close();
  } finally {
    child.kill();
    fs.rmSync(work, { recursive: true, force: true });
  }
}

await motionTests();
if (process.env.VIEWER_TESTS === 'motion') {
  // Only the motion-matching tests (for working on them): `VIEWER_TESTS=motion make test-viewer`.
  await browser.close();
  fs.rmSync(profile, { recursive: true, force: true });
  console.log(failures.length > 0 ? `viewer test (motion only): ${failures.length} failed` : 'viewer test (motion only): all passed');
  process.exit(failures.length > 0 ? 1 : 0);
}

try {
  // Physics (issue 19): `rigkit view CesiumMan.glb --physics ragdoll` plays the ragdoll's simulated
  // drop; a scripted click on its root body at the playhead (0.3 s, paused, while it falls: by
  // 1.0 s the body lies below the bottom of the first framing) pushes it: the server
  // simulates again and the page plays the new motion, which must equal the unpushed one before
  // the push time and differ after it. A push on a bone without a body shows the server's error.
  {
    const cesium = path.join(gltfDir, 'CesiumMan.glb');
    if (!fs.existsSync(cesium)) {
      if (process.env.CI === 'true') throw new Error(`viewer test: ${cesium} missing and CI=true requires it`);
      console.log(`SKIP: physics pushes: ${cesium} is not in the data folder`);
    } else {
      const { url, child } = await serve(cesium, ['--physics', 'ragdoll', '--seconds', '4']);
      try {
        const { page, errors } = await open(url);
        await page.waitForFunction(() => window.viewer.physics.bones().length > 0, null, { timeout: 60000 });
        const info = await page.evaluate(() => window.viewer.info());
        check(info.source === 'CesiumMan.glb.physics.glb' && info.clips.length === 1 && info.vertexCount > 0,
          `physics: rigkit view --physics ragdoll plays the simulated motion (${info.source}, clip '${info.clips[0]}', ${info.vertexCount} vertices)`);
        await page.click('#play'); // paused
        const at = 0.3;
        const poses = (times) => page.evaluate((times) => times.map((t) => {
          window.viewer.physics.seek(t);
          return window.viewer.localPose();
        }), times);
        // Before: up to 0.1 s ahead of the push (the written clip's keys near the push time move
        // with it, by 6.3e-4 at 0.25 s); the simulation is deterministic, so these stay exact.
        const before = [0.05, 0.1, 0.2], after = [0.6, 1.0, 1.6, 2.4, 3.2, 3.9];
        const still = await poses([...before, ...after]);
        await page.evaluate((t) => window.viewer.physics.seek(t), at);
        await frames(page, 3);
        const root = await page.evaluate(() => {
          const v = window.viewer, bone = v.physics.bones()[0];
          return { bone, ...v.toScreen(v.joint(v.jointNames().indexOf(bone))) };
        });
        const view = await page.evaluate(() => [innerWidth, innerHeight]);
        check(root.x >= 0 && root.x < view[0] && root.y >= 0 && root.y < view[1],
          `physics: the root body is in view at ${at} s (${root.x.toFixed(0)}, ${root.y.toFixed(0)} in ${view.join(' x ')})`);
        await page.mouse.click(root.x, root.y);
        await page.waitForFunction(() => window.viewer.physics.received() === 1 || window.viewer.physics.error(), null, { timeout: 60000 });
        const pushes = await page.evaluate(() => window.viewer.physics.pushes());
        const pushInfo = await page.evaluate(() => window.viewer.info());
        check(pushes.length === 1 && Math.abs(pushes[0].at - at) < 1e-6 && Math.abs(pushes[0].direction[1]) < 1e-9,
          `physics: a click at (${root.x.toFixed(0)}, ${root.y.toFixed(0)}) near ${root.bone} pushed ${pushes[0]?.bone} at ${pushes[0]?.at} s along ${JSON.stringify(pushes[0]?.direction.map((x) => +x.toFixed(3)))} (the view's horizontal direction); playhead kept at ${pushInfo.time.toFixed(2)} s`);
        const moved = await poses([...before, ...after]);
        const diff = (a, b) => a.reduce((m, x, i) => Math.max(m, Math.abs(x - b[i])), 0);
        const diffs = still.map((p, i) => diff(p, moved[i]));
        const same = diffs.slice(0, before.length), changed = diffs.slice(before.length);
        check(same.every((d) => d === 0), `physics: before the push (t = ${before.join(', ')} s) the pushed motion equals the unpushed one (max |Δ| ${same.map((d) => d.toExponential(1)).join(', ')})`);
        check(Math.max(...changed) > 0.05, `physics: after the push (t = ${after.join(', ')} s) it differs (max |Δ| of local translations and quaternions ${changed.map((d) => d.toFixed(3)).join(', ')})`);
        await page.evaluate(() => window.viewer.physics.seek(2.0));
        await frames(page, 3);
        const png = await shot(page, 'physics-pushed');
        const stats = await pixels(page, png);
        check(stats.covered > 0.01, `physics: the pushed character is drawn (${(100 * stats.covered).toFixed(1)}% of the canvas, physics-pushed.png)`);
        await page.evaluate(() => window.viewer.physics.push('NoSuchBone', 1.0));
        const refused = await page.evaluate(() => window.viewer.physics.error());
        check(/pushes\[1\] bone 'NoSuchBone'/.test(refused ?? '') && (await page.evaluate(() => window.viewer.physics.pushes().length)) === 1,
          `physics: a push on a bone without a body shows the server's error and is not kept: "${refused}"`);
        const refusals = errors.filter((e) => /status of 422/.test(e));
        check(refusals.length === 1, `physics: the bad push was refused by the server once (HTTP 422): ${refusals.length}`);
        const others = errors.filter((e) => !/status of 422/.test(e));
        check(others.length === 0, `physics: no console error ${others.join(' | ')}`);
        await page.close();
      } finally {
        child.kill();
      }
    }
  }

  // Each shared glTF model, opened from the command line: loads, plays, draws.
  for (const model of models) {
    const { url, child } = await serve(path.join(gltfDir, model));
    try {
      const { page, errors } = await open(url);
      const info = await page.evaluate(() => window.viewer.info());
      check(info.source === model && info.vertexCount > 0, `${model}: opened from the command line, ${info.vertexCount} vertices, ${info.clips.length} clips`);
      if (info.clips.length > 0) {
        const t0 = (await page.evaluate(() => window.viewer.info())).time;
        await page.waitForTimeout(600);
        const t1 = (await page.evaluate(() => window.viewer.info())).time;
        check(t1 !== t0, `${model}: clip '${info.clips[0]}' plays (time ${t0.toFixed(3)} -> ${t1.toFixed(3)})`);
      }
      modelInfo[model] = info;
      // Paused, the same pose drawn from rigkit's CPU skinning and by three.js's shader.
      await page.click('#play');
      await frames(page, 2);
      const cpuPng = await shot(page, `model-${model}`);
      const stats = await pixels(page, cpuPng);
      check(stats.covered > 0.01 && stats.std > 3, `${model}: canvas not blank (${(100 * stats.covered).toFixed(1)}% drawn, luminance std ${stats.std.toFixed(1)})`);
      await compareGpu(page, model, cpuPng);
      check(errors.length === 0, `${model}: no console error ${errors.join(' | ')}`);
      await page.close();
    } finally {
      child.kill();
    }
  }

  const { url, child } = await serve(null);
  try {
    const { page, errors } = await open(url);

    // A BVH and a glTF through the file picker, a crossfade between two clips.
    const bvh = path.join(data, 'bvh/cmu_09_01_run.bvh');
    if (fs.existsSync(bvh)) {
      // Paused at the clip's start, so that both scales show the same frame.
      await page.click('#play');
      const cmu = 0.0254 / 0.45;
      const defaultScale = await page.evaluate(() => window.viewer.info().bvhScale);
      check(Math.abs(defaultScale - cmu) < 1e-5, `BVH scale defaults to CMU's unit, 0.0254/0.45 m (${defaultScale})`);
      await page.setInputFiles('#file', bvh);
      await page.waitForFunction(() => window.viewer.info().source === 'cmu_09_01_run.bvh');
      const info = await page.evaluate(() => window.viewer.info());
      check(info.clips.length === 1, `BVH through the file picker: ${info.clips.length} clip`);
      await frames(page, 2);
      const atCmu = await page.evaluate(() => ({ joints: window.viewer.jointPositions(), box: window.viewer.skeletonBox() }));
      await shot(page, 'bvh-cmu_09_01_run');
      await page.fill('#bvh-scale', '1');
      await page.locator('#bvh-scale').dispatchEvent('change');
      await page.waitForFunction(() => window.viewer.info().bvhScale === 1);
      await frames(page, 2);
      const atOne = await page.evaluate(() => ({ joints: window.viewer.jointPositions(), box: window.viewer.skeletonBox(), info: window.viewer.info() }));
      await shot(page, 'bvh-cmu_09_01_run-scale1');
      const ys = atCmu.joints.filter((_, i) => i % 3 === 1);
      const height = Math.max(...ys) - Math.min(...ys);
      check(height > 1.2 && height < 2.2, `BVH at CMU scale: a person's height, ${height.toFixed(2)} m from lowest to highest joint`);
      let worst = 0;
      atOne.joints.forEach((v, i) => (worst = Math.max(worst, Math.abs(v * cmu - atCmu.joints[i]))));
      check(atOne.joints.length === atCmu.joints.length && worst < 1e-4 * height, `BVH at scale 1: every joint is the CMU-scaled one / ${cmu.toFixed(6)} (worst ${worst.toExponential(2)} m)`);
      for (const [label, { box }] of [['CMU scale', atCmu], ['scale 1', atOne]]) {
        const inside = box.x0 >= 0 && box.y0 >= 0 && box.x1 <= box.width && box.y1 <= box.height;
        const share = (box.y1 - box.y0) / box.height;
        check(inside && share > 0.2, `BVH at ${label}: the camera frames the skeleton (${(100 * share).toFixed(0)}% of the canvas height, inside the part the panel leaves free: ${inside})`);
      }
      await page.fill('#bvh-scale', String(cmu));
      await page.locator('#bvh-scale').dispatchEvent('change');
      await page.click('#play');
    }
    const fox = path.join(gltfDir, 'Fox.glb');
    if (fs.existsSync(fox)) {
      await page.setInputFiles('#file', fox);
      await page.waitForFunction(() => window.viewer.info().source === 'Fox.glb');
      await page.fill('#fade-duration', '1');
      await page.selectOption('#fade-clip', '2');
      await page.click('#fade');
      await page.waitForTimeout(300);
      const mid = await page.evaluate(() => window.viewer.info());
      await page.waitForTimeout(1200);
      const end = await page.evaluate(() => window.viewer.info());
      check(mid.fadeWeight > 0 && mid.fadeWeight < 1 && end.clip === 2, `Fox: crossfade to clip 2 (weight ${mid.fadeWeight.toFixed(2)} midway, then clip ${end.clip})`);
    }

    // Drag-and-drop: a dropped GLB opens; a dropped file rigkit rejects shows its error.
    const drop = async (name, bytes) => page.evaluate(([name, b64]) => {
      const dt = new DataTransfer();
      dt.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], name));
      window.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    }, [name, Buffer.from(bytes).toString('base64')]);
    const simple = path.join(gltfDir, 'RiggedSimple.glb');
    if (fs.existsSync(simple)) {
      await drop('RiggedSimple.glb', fs.readFileSync(simple));
      await page.waitForFunction(() => window.viewer.info().source === 'RiggedSimple.glb');
      check(true, 'drag-and-drop: RiggedSimple.glb opened');
    }
    // A dropped .fbx: the page has the rigkit view server convert it (POST /convert/fbx) and
    // opens the GLB, the clips of `rigkit info`; a broken one shows rigkit's error naming it.
    const fbx = path.join(data, 'fbx', 'ufbx_maya_game_sausage_3stacks_fbx7500_ascii.fbx');
    if (fs.existsSync(fbx)) {
      await drop('sausage.fbx', fs.readFileSync(fbx));
      await page.waitForFunction(() => window.viewer.info().source === 'sausage.fbx.glb');
      const dropped = await page.evaluate(() => window.viewer.info());
      check(dropped.vertexCount > 0 && dropped.clips.join() === 'wiggle,spin,deform',
        `drag-and-drop of an .fbx (converted by rigkit view): ${dropped.vertexCount} vertices, clips ${dropped.clips.join()}`);
      await drop('broken.fbx', Buffer.from('Kaydara FBX Binary  not really'));
      await page.waitForFunction(() => document.getElementById('source').textContent.startsWith('broken.fbx'));
      const refused = await page.$eval('#source', (e) => e.textContent);
      check(/^broken\.fbx: /.test(refused), `a broken .fbx drop shows rigkit's error: "${refused.slice(0, 90)}"`);
      // The browser logs the server's refusal (HTTP 422) as a console error: expected here once,
      // and taken out so that the session's no-console-error check still sees everything else.
      const refusals = errors.filter((e) => /status of 422/.test(e));
      check(refusals.length === 1, `the broken .fbx drop was refused by the server once (HTTP 422): ${refusals.length}`);
      errors.splice(0, errors.length, ...errors.filter((e) => !/status of 422/.test(e)));
    } else {
      console.log(`SKIP: drag-and-drop of an .fbx: ${fbx} is not in the data folder`);
    }
    // A .gltf with its buffer in an external .bin: picked together, dropped together, and dropped
    // alone (rigkit's error names the file, the buffer and the missing URI).
    if (fs.existsSync(fox)) {
      const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'rigkit-split-'));
      const split = splitGlb(fs.readFileSync(fox), dir, 'FoxSplit');
      await page.setInputFiles('#file', [split.gltf, split.bin]);
      await page.waitForFunction(() => window.viewer.info().source === 'FoxSplit.gltf');
      const picked = await page.evaluate(() => window.viewer.info());
      const glb = modelInfo['Fox.glb'];
      check(picked.vertexCount === glb?.vertexCount && picked.clips.join() === glb?.clips.join(),
        `.gltf + external .bin through the file picker: ${picked.vertexCount} vertices, ${picked.clips.length} clips, as Fox.glb`);
      await page.click('#twisted');
      await page.evaluate(([a, b]) => {
        const dt = new DataTransfer();
        for (const [name, b64] of [a, b]) dt.items.add(new File([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))], name));
        window.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
      }, [['FoxSplit.bin', fs.readFileSync(split.bin).toString('base64')], ['FoxSplit.gltf', fs.readFileSync(split.gltf).toString('base64')]]);
      await page.waitForFunction(() => window.viewer.info().source === 'FoxSplit.gltf');
      check(true, 'drag-and-drop of a .gltf and its .bin together: opened');
      await drop('FoxSplit.gltf', fs.readFileSync(split.gltf));
      await page.waitForFunction(() => /FoxSplit\.bin/.test(document.getElementById('source').textContent));
      const missing = await page.$eval('#source', (e) => e.textContent);
      check(/^FoxSplit\.gltf/.test(missing) && /buffer 0/.test(missing) && /FoxSplit\.bin/.test(missing), `a .gltf dropped without its .bin shows rigkit's error: "${missing}"`);
      // From the command line: `rigkit view` serves the .bin the .gltf names and the page fetches
      // it; a .gltf naming a file outside its directory (../FoxSplit.bin) gets a 404 and rigkit's error.
      const served = await serve(split.gltf);
      try {
        const { page: fromCli } = await open(served.url);
        const info = await fromCli.evaluate(() => window.viewer.info());
        check(info.source === 'FoxSplit.gltf' && info.vertexCount === glb?.vertexCount && info.clips.join() === glb?.clips.join(),
          `rigkit view FoxSplit.gltf (external .bin): ${info.vertexCount} vertices, ${info.clips.length} clips, as Fox.glb`);
        await fromCli.close();
      } finally {
        served.child.kill();
      }
      fs.mkdirSync(path.join(dir, 'inner'));
      const escaping = path.join(dir, 'inner', 'Escape.gltf');
      const json = JSON.parse(fs.readFileSync(split.gltf, 'utf8'));
      json.buffers[0].uri = '../FoxSplit.bin';
      fs.writeFileSync(escaping, JSON.stringify(json));
      const refused = await serve(escaping);
      try {
        const { page: fromCli } = await open(refused.url);
        const text = await fromCli.$eval('#source', (e) => e.textContent);
        const info = await fromCli.evaluate(() => window.viewer.info());
        check(info.vertexCount === 0 && /^Escape\.gltf/.test(text) && /\.\.\/FoxSplit\.bin/.test(text),
          `rigkit view of a .gltf naming ../FoxSplit.bin: not served, rigkit's error "${text}"`);
        await fromCli.close();
      } finally {
        refused.child.kill();
      }
      fs.rmSync(dir, { recursive: true, force: true });
    }
    await drop('broken.glb', Buffer.from('glTF not really'));
    await page.waitForFunction(() => document.getElementById('source').textContent.startsWith('broken.glb'));
    const message = await page.$eval('#source', (e) => e.textContent);
    check(/broken\.glb/.test(message), `a broken drop shows rigkit's error: "${message.slice(0, 90)}"`);

    // The twisted arm with LBS and DQS: the pictures differ where the arm is.
    await page.click('#twisted');
    await frames(page, 3);
    const box = await page.evaluate(() => window.viewer.jointBox(['upper_arm.l', 'forearm.l', 'hand.l']));
    const pad = 40;
    const armBox = { x0: box.x0 - pad, x1: box.x1 + pad, y0: box.y0 - pad, y1: box.y1 + pad };
    await page.selectOption('#method', 'lbs');
    await frames(page, 3);
    const lbs = await shot(page, 'twisted-arm-lbs');
    await compareGpu(page, 'twisted arm', lbs); // no clip: the pose stays put
    await page.selectOption('#method', 'dqs');
    await frames(page, 3);
    const dqs = await shot(page, 'twisted-arm-dqs');
    const inArm = await pixels(page, lbs, dqs, armBox);
    const rest = await pixels(page, lbs, dqs, { x0: 0, y0: 0, x1: 1000, y1: Math.max(0, armBox.y0 - 1) });
    const whole = await pixels(page, dqs);
    check(whole.covered > 0.01, `twisted arm drawn (${(100 * whole.covered).toFixed(1)}% of the canvas)`);
    check(inArm.diff > 1 && inArm.diff > 4 * (rest.diff ?? 0), `LBS and DQS differ at the arm (mean |diff| ${inArm.diff.toFixed(2)} there, ${rest.diff?.toFixed(3)} above it)`);
    // CoR (centres of rotation) keeps the twisted arm's volume as DQS does: it differs from LBS
    // at the arm, not above it.
    await page.selectOption('#method', 'cor');
    await frames(page, 3);
    const cor = await shot(page, 'twisted-arm-cor');
    const corArm = await pixels(page, lbs, cor, armBox);
    const corRest = await pixels(page, lbs, cor, { x0: 0, y0: 0, x1: 1000, y1: Math.max(0, armBox.y0 - 1) });
    check(corArm.diff > 1 && corArm.diff > 4 * (corRest.diff ?? 0), `LBS and CoR differ at the arm (mean |diff| ${corArm.diff.toFixed(2)} there, ${corRest.diff?.toFixed(3)} above it)`);
    // The weights of one bone as colours: the picture changes where the arm is, and 'none' brings
    // the plain colours back.
    await page.selectOption('#method', 'lbs');
    await page.selectOption('#weights-bone', { label: 'forearm.l' });
    await frames(page, 3);
    const weights = await shot(page, 'twisted-arm-weights-forearm');
    const weightsArm = await pixels(page, lbs, weights, armBox);
    await page.selectOption('#weights-bone', { label: 'none' });
    await frames(page, 3);
    const plain = await pixels(page, lbs, await shot(page, 'twisted-arm-weights-none'), armBox);
    check(weightsArm.diff > 1 && plain.diff < 0.25 * weightsArm.diff,
      `weights of forearm.l colour the arm (mean |diff| ${weightsArm.diff.toFixed(2)}), none restores it (${plain.diff.toFixed(3)})`);

    // IK: drag the handle with the mouse; the hand follows.
    await page.selectOption('#method', 'lbs');
    await page.check('#ik-on');
    await frames(page, 3);
    const before = await page.evaluate(() => window.viewer.handle());
    const from = await page.evaluate((p) => window.viewer.toScreen(p), before);
    await page.mouse.move(from.x, from.y);
    await page.mouse.down();
    for (let k = 1; k <= 10; k++) await page.mouse.move(from.x - 4 * k, from.y + 5 * k);
    await page.mouse.up();
    await frames(page, 3);
    const ik = await page.evaluate(() => ({ target: window.viewer.handle(), info: window.viewer.info() }));
    const effector = await page.evaluate((j) => window.viewer.joint(j), ik.info.ik.end);
    const dist = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    const moved = dist(ik.target, before);
    await shot(page, 'ik-drag');
    check(moved > 0.05, `IK: the drag moved the target ${moved.toFixed(3)} m`);
    check(dist(effector, ik.target) < 2e-3, `IK (fabrik): effector ${dist(effector, ik.target).toExponential(2)} m from the target after ${ik.info.ik.iterations} iterations`);

    // Line of action (issue 21): a C stroke drawn with the mouse over KayKit_Knight, paused; rigkit
    // (WebAssembly) poses the chain it chooses, and `rigkit pose` natively on the same stroke, clip
    // and time must give the same chain and local pose.
    await page.uncheck('#ik-on');
    const expressiveStart = performance.now();
    const knight = path.join(gltfDir, 'KayKit_Knight.glb');
    const work = fs.mkdtempSync(path.join(os.tmpdir(), 'rigkit-expressive-'));
    const run = (args) => new Promise((resolve) => {
      const p = spawn(rigkit, args);
      let text = '';
      p.stdout.on('data', (c) => (text += c));
      p.stderr.on('data', (c) => (text += c));
      p.on('close', (code) => resolve({ code, text }));
    });
    const pause = async () => {
      if (await page.$eval('#play', (b) => b.textContent === 'Pause')) await page.click('#play');
    };
    const byName = async () => page.evaluate(() => {
      const names = window.viewer.jointNames(), p = window.viewer.jointPositions();
      return Object.fromEntries(names.map((n, j) => [n, [p[3 * j], p[3 * j + 1], p[3 * j + 2]]]));
    });
    const gap = (a, b) => Math.max(...Object.keys(a).map((n) => (b[n] ? dist(a[n], b[n]) : Infinity)));
    // The native side of the principle sliders, started now and run beside the page's work.
    const sliders = [
      ['pr-exaggeration', 1.5, 1, ['--op', 'exaggerate', '--factor', '1.5', '--sigma', '0.1']],
      ['pr-anticipation', 1, 0, ['--op', 'cartoon', '--amplitude', '1', '--sigma', '0.1']],
      ['pr-squash', 1, 0, ['--op', 'squash']],
      ['pr-spring', 2, 0, ['--op', 'jiggle', '--chain', 'b_Tail01_012..b_Tail03_014', '--frequency', '2', '--damping', '0.3']],
    ];
    const natives = fs.existsSync(fox)
      ? sliders.map(([id, , , args]) => run(['expressive', fox, '--clip', 'Walk', ...args, '--out', path.join(work, `${id}.glb`)]))
      : [];
    if (fs.existsSync(knight)) {
      await page.setInputFiles('#file', knight);
      await page.waitForFunction(() => window.viewer.info().source === 'KayKit_Knight.glb');
      await pause();
      // A fixed time, so that the pose under the stroke (and every figure below) is the same on
      // every host: paused as it was, the time depended on how fast the page loaded.
      await page.$eval('#scrub', (e) => { e.value = '0.25'; e.dispatchEvent(new Event('input')); });
      await page.check('#loa-on');
      await frames(page, 3);
      const names = await page.evaluate(() => window.viewer.jointNames());
      const hips = names.indexOf('hips'), head = names.indexOf('head');
      const unposed = await page.evaluate(() => window.viewer.jointPositions());
      const ys = unposed.filter((_, i) => i % 3 === 1);
      const height = Math.max(...ys) - Math.min(...ys);
      const a = await page.evaluate((j) => window.viewer.toScreen(window.viewer.joint(j)), hips);
      const b = await page.evaluate((j) => window.viewer.toScreen(window.viewer.joint(j)), head);
      // From the hips up past the head, bulging to the right by a third of its length.
      const [dx, dy] = [(b.x - a.x) * 1.3, (b.y - a.y) * 1.3];
      const len = Math.hypot(dx, dy);
      await page.mouse.move(a.x, a.y);
      await page.mouse.down();
      for (let k = 1; k <= 16; k++) {
        const t = k / 16, bulge = 0.33 * len * Math.sin(Math.PI * t);
        await page.mouse.move(a.x + dx * t - (dy / len) * bulge, a.y + dy * t + (dx / len) * bulge);
      }
      await page.mouse.up();
      await frames(page, 3);
      const loa = await page.evaluate(() => ({ ...window.viewer.lineOfAction(), info: window.viewer.info(), pose: window.viewer.localPose(), joints: window.viewer.jointPositions() }));
      await shot(page, 'line-of-action-knight');
      const curve = path.join(work, 'stroke.json');
      const pairs = [];
      for (let i = 0; i + 1 < loa.drawn.length; i += 2) pairs.push([loa.drawn[i], loa.drawn[i + 1]]);
      fs.writeFileSync(curve, JSON.stringify({ points: pairs }));
      const out = path.join(work, 'pose.json');
      const native = await run(['pose', knight, '--line-of-action', curve, '--view', 'front', '--clip', String(loa.info.clip), '--time', String(loa.info.time), '--out', out]);
      const want = native.code === 0 ? JSON.parse(fs.readFileSync(out, 'utf8')) : null;
      let worst = Infinity;
      if (want) {
        worst = 0;
        want.local_pose.forEach((j, i) => {
          const got = loa.pose.slice(10 * i, 10 * i + 10);
          const q = got.slice(3, 7), sign = q.reduce((s, x, k) => s + x * j.rotation[k], 0) < 0 ? -1 : 1;
          for (let k = 0; k < 4; k++) worst = Math.max(worst, Math.abs(sign * q[k] - j.rotation[k]));
          for (let k = 0; k < 3; k++) worst = Math.max(worst, Math.abs(got[k] - j.translation[k]) / height, Math.abs(got[7 + k] - j.scale[k]));
        });
      }
      const chainEnd = names.indexOf(loa.chain[loa.chain.length - 1] ?? '');
      const moved = chainEnd >= 0 ? dist(loa.joints.slice(3 * chainEnd, 3 * chainEnd + 3), unposed.slice(3 * chainEnd, 3 * chainEnd + 3)) : 0;
      check(want !== null && want.chain.join() === loa.chain.join(),
        `line of action: the page chose chain ${loa.chain.join('..')} for the drawn stroke (${pairs.length} points), \`rigkit pose\` ${want?.chain.join('..') ?? native.text.slice(0, 200)}`);
      check(worst < 1e-4, `line of action: the page's local pose is \`rigkit pose\`'s on the same stroke, clip ${loa.info.clip} at ${loa.info.time.toFixed(3)} s (worst component ${worst.toExponential(2)}, ≤ 1e-4)`);
      check(moved > 0.05 * height && loa.fit && loa.fit.bone <= 0.02 * height && loa.fit.violation <= 1e-6,
        `line of action: the stroke moved ${loa.chain[loa.chain.length - 1]} by ${(moved / height * 100).toFixed(1)}% of the height; bones ${loa.fit?.bone.toExponential(2)} from the stroke (≤ 2% of ${height.toFixed(2)}), limit violation ${loa.fit?.violation?.toExponential(2)} rad (≤ 1e-6: float rounding of a limit held exactly)`);
      await page.click('#loa-clear');
      await page.uncheck('#loa-on');
    }

    // Principles (issue 21): each slider alone changes the paused pose of Fox's Walk, and equals
    // `rigkit expressive --op ...` with the same settings (its GLB opened in the page, same time).
    if (fs.existsSync(fox)) {
      const openFox = async (file) => {
        await page.setInputFiles('#file', file);
        await page.waitForFunction((n) => window.viewer.info().source === n, path.basename(file));
        const walk = (await page.evaluate(() => window.viewer.info())).clips.indexOf('Walk');
        await page.selectOption('#clip', String(walk));
        await pause();
        await page.$eval('#scrub', (e) => { e.value = '0.37'; e.dispatchEvent(new Event('input')); });
        await frames(page, 2);
      };
      const slide = async (id, value, wait = 2) => {
        await page.$eval(`#${id}`, (e, v) => { e.value = v; e.dispatchEvent(new Event('input')); }, String(value));
        await frames(page, wait);
      };
      await openFox(fox);
      const neutral = await byName();
      const size = Math.max(...[0, 1, 2].map((k) => Math.max(...Object.values(neutral).map((p) => p[k])) - Math.min(...Object.values(neutral).map((p) => p[k]))));
      const results = [];
      for (const [k, [id, value, off]] of sliders.entries()) {
        await slide(id, value);
        const got = await byName();
        const report = await page.$eval('#pr-report', (e) => e.textContent);
        await slide(id, off, 0);
        results.push({ id, value, got, report, native: await natives[k], out: path.join(work, `${id}.glb`) });
      }
      await frames(page, 2);
      const back = await byName();
      check(gap(back, neutral) < 1e-6 * size, `principles: all sliders back at neutral give the clip again (${gap(back, neutral).toExponential(2)})`);
      for (const r of results) {
        const changed = gap(r.got, neutral);
        let same = Infinity;
        if (r.native.code === 0) {
          await openFox(r.out);
          same = gap(r.got, await byName());
        }
        check(changed > 1e-3 * size, `principles: ${r.id} at ${r.value} moves Fox's Walk at 37% by up to ${(changed / size * 100).toFixed(2)}% of its size ("${r.report}")`);
        check(same < 1e-4 * size, `principles: ${r.id} at ${r.value} is \`rigkit expressive ${r.native.code === 0 ? '' : r.native.text.slice(0, 200)}\` on the same clip (worst joint ${(same / size).toExponential(2)} of the size, ≤ 1e-4)`);
      }
      // A picture with every principle turned up, the tail's spring included.
      await openFox(fox);
      for (const [id, value] of [['pr-exaggeration', 1.5], ['pr-anticipation', 1], ['pr-squash', 1], ['pr-spring', 2]]) await slide(id, value, 0);
      await frames(page, 3);
      await shot(page, 'principles-fox');
    }
    fs.rmSync(work, { recursive: true, force: true });
    console.log(`expressive (line of action + principles): ${((performance.now() - expressiveStart) / 1000).toFixed(1)} s of the test`);

    // Crowds: 1,000 agents, ORCA then boids; they move and are drawn.
    for (const model of ['orca', 'boids']) {
      await page.selectOption('#scenario', 'circle');
      await page.selectOption('#model', model);
      await page.fill('#agents', '1000');
      await page.click('#crowd-run');
      if (await page.$eval('#play', (b) => b.textContent === 'Play')) await page.click('#play');
      const p0 = await page.evaluate(() => window.viewer.crowdPositions());
      await page.waitForFunction(() => window.viewer.info().steps >= 20, null, { timeout: 60000 });
      const p1 = await page.evaluate(() => window.viewer.crowdPositions());
      let mean = 0;
      for (let i = 0; i < p0.length; i += 2) mean += Math.hypot(p1[i] - p0[i], p1[i + 1] - p0[i + 1]);
      mean /= p0.length / 2;
      const stats = await pixels(page, await shot(page, `crowd-${model}-1000`));
      check(p0.length === 2000 && mean > 0.5, `crowd ${model}: 1,000 agents moved ${mean.toFixed(2)} m on average over 20+ steps`);
      check(stats.covered > 0.005, `crowd ${model}: drawn (${(100 * stats.covered).toFixed(1)}% of the canvas)`);
    }

    // WebAssembly timings, single thread.
    const bench = await page.evaluate(() => window.viewer.bench());
    // The same ORCA cases natively, single thread, right after (the ratio is wasm / native). Read on
    // 'close', not 'exit', so that all of stdout has arrived; stderr is kept for the failure message.
    const native = await new Promise((resolve) => {
      const p = spawn(rigkit, ['bench', 'crowd', '--agents', '10000', '--threads', '2']);
      let text = '';
      p.stdout.on('data', (c) => (text += c));
      p.stderr.on('data', (c) => (text += c));
      p.on('close', (code) => resolve({ code, text }));
    });
    // `circle sparse 10000  <1 thread wall> <1 thread CPU> <2 threads wall> ...` (agent-steps/s):
    // the wall clock of one thread is what the page measures.
    // Its thread-CPU-time column is printed too: it is what the load of the machine disturbs least.
    const rates = (label) => native.text.match(new RegExp(`${label}\\s+([0-9.eE+-]+)\\s+([0-9.eE+-]+)`))?.slice(1).map(Number) ?? [NaN, NaN];
    const [circleWall, circleCpu] = rates('circle sparse 10000').map((r) => 1000 * 10000 / r);
    const [jamWall, jamCpu] = rates('dense jam 10000').map((r) => 1000 * 10000 / r);
    Object.assign(bench, { native_orca_circle_10k_ms: circleWall, native_orca_jam_10k_ms: jamWall, native_cpu_orca_circle_10k_ms: circleCpu, native_cpu_orca_jam_10k_ms: jamCpu });
    console.log(`wasm timings (median ms): ${JSON.stringify(bench)}`);
    const ratios = { circle: bench.orca_circle_10k_ms / circleWall, jam: bench.orca_jam_10k_ms / jamWall };
    const f = (x) => x.toFixed(2);
    console.log(`ORCA 10,000 agents, wasm / native (1 thread, \`rigkit bench crowd\` right after; load average ${os.loadavg().map(f).join(' ')}):`
      + ` circle ${f(bench.orca_circle_10k_ms)} ms / ${f(circleWall)} ms wall = ${f(ratios.circle)}x (/ ${f(circleCpu)} ms CPU = ${f(bench.orca_circle_10k_ms / circleCpu)}x),`
      + ` jam ${f(bench.orca_jam_10k_ms)} ms / ${f(jamWall)} ms wall = ${f(ratios.jam)}x (/ ${f(jamCpu)} ms CPU = ${f(bench.orca_jam_10k_ms / jamCpu)}x)`);
    check(native.code === 0 && Number.isFinite(ratios.circle) && Number.isFinite(ratios.jam),
      `native ORCA timing read from \`rigkit bench crowd\` (exit ${native.code})${Number.isFinite(ratios.circle) ? '' : `: ${native.text.slice(0, 300)}`}`);
    fs.writeFileSync(path.join(artifacts, 'wasm-timings.json'), JSON.stringify(bench, null, 2));
    check(bench.vertices === 65536 && bench.lbs_ms <= 4, `wasm LBS of ${bench.vertices} vertices: ${bench.lbs_ms.toFixed(2)} ms (≤ 4)`);
    check(bench.orca_circle_10k_ms <= 16, `wasm ORCA step of 10,000 agents (circle): ${bench.orca_circle_10k_ms.toFixed(2)} ms (≤ 16)`);
    check(errors.length === 0, `viewer session: no console error ${errors.join(' | ')}`);
  } finally {
    child.kill();
  }
} finally {
  await browser.close();
  fs.rmSync(profile, { recursive: true, force: true });
}

if (gpuRows.length > 0) {
  console.log('GPU skinning (three.js SkinnedMesh, rigkit palette) vs rigkit CPU LBS, same pose:');
  console.table(gpuRows.map((r) => ({
    model: r.model, 'GPU-skinned meshes': r.skinned, 'node meshes': r.node, normals: r.normals ? 'file' : 'computed', vertices: r.vertices,
    'max |Δ| (m)': r.maxDiff.toExponential(2), 'max |Δ| / diagonal': r.maxRelative.toExponential(2),
    'pixels drawn %': (100 * r.covered).toFixed(1), 'mean |Δ| px levels': r.meanDiff.toFixed(3), 'pixels Δ>48 %': (100 * r.differing).toFixed(3),
  })));
  fs.writeFileSync(path.join(artifacts, 'gpu-vs-cpu.json'), JSON.stringify(gpuRows, null, 2));
}

if (failures.length > 0) {
  console.error(`viewer test: ${failures.length} failed`);
  process.exit(1);
}
console.log('viewer test: all passed');
