// Browser tests of the web viewer: `rigkit view MODEL` serves it, Playwright drives Debian's
// headless Chromium. Every glTF model of the data folder is opened and played; the twisted arm is
// shown with LBS and DQS (the screenshots must differ where the arm is); the IK handle is dragged
// (the effector must follow); 1,000 agents are run with ORCA and boids (they must move); the
// WebAssembly timings are measured and printed. Screenshots go to viewer/test-artifacts/.
// Data: $RIGKIT_DATA, default ../shared/data beside the project (skipped when absent unless CI=true).
import { chromium } from 'playwright-core';
import { spawn } from 'node:child_process';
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

/// Starts `rigkit view [file] --port 0` and resolves with its URL and the process.
function serve(file) {
  const child = spawn(rigkit, ['view', ...(file ? [file] : []), '--port', '0'], { stdio: ['ignore', 'pipe', 'inherit'] });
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
    let unlike = 0, n = 0, sum = 0, sum2 = 0, diff = 0;
    for (let y = Math.max(0, y0); y < Math.min(A.height, y1); y++) {
      for (let x = Math.max(0, x0); x < Math.min(A.width, x1); x++) {
        const i = 4 * (y * A.width + x);
        const [r, g, bl] = [A.data[i], A.data[i + 1], A.data[i + 2]];
        const lum = 0.2126 * r + 0.7152 * g + 0.0722 * bl;
        n++;
        sum += lum;
        sum2 += lum * lum;
        if (Math.abs(r - 0x20) + Math.abs(g - 0x24) + Math.abs(bl - 0x2a) > 24) unlike++;
        if (B) diff += Math.abs(r - B.data[i]) + Math.abs(g - B.data[i + 1]) + Math.abs(bl - B.data[i + 2]);
      }
    }
    const mean = sum / n;
    return { covered: unlike / n, std: Math.sqrt(Math.max(0, sum2 / n - mean * mean)), diff: B ? diff / (3 * n) : null };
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

try {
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
      await frames(page, 2);
      const stats = await pixels(page, await shot(page, `model-${model}`));
      check(stats.covered > 0.01 && stats.std > 3, `${model}: canvas not blank (${(100 * stats.covered).toFixed(1)}% drawn, luminance std ${stats.std.toFixed(1)})`);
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
      await page.setInputFiles('#file', bvh);
      await page.waitForFunction(() => window.viewer.info().source === 'cmu_09_01_run.bvh');
      const info = await page.evaluate(() => window.viewer.info());
      check(info.clips.length === 1, `BVH through the file picker: ${info.clips.length} clip`);
      await shot(page, 'bvh-cmu_09_01_run');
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
    await page.selectOption('#method', 'dqs');
    await frames(page, 3);
    const dqs = await shot(page, 'twisted-arm-dqs');
    const inArm = await pixels(page, lbs, dqs, armBox);
    const rest = await pixels(page, lbs, dqs, { x0: 0, y0: 0, x1: 1000, y1: Math.max(0, armBox.y0 - 1) });
    const whole = await pixels(page, dqs);
    check(whole.covered > 0.01, `twisted arm drawn (${(100 * whole.covered).toFixed(1)}% of the canvas)`);
    check(inArm.diff > 1 && inArm.diff > 4 * (rest.diff ?? 0), `LBS and DQS differ at the arm (mean |diff| ${inArm.diff.toFixed(2)} there, ${rest.diff?.toFixed(3)} above it)`);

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
    // The same ORCA cases natively, single thread, right after (the ratio is wasm / native).
    const native = await new Promise((resolve) => {
      const p = spawn(rigkit, ['crowd', '--scenario', 'circle', '--out', path.join(artifacts, 'native-crowd'), '--bench', '--agents', '10000', '--threads', '2']);
      let text = '';
      p.stdout.on('data', (c) => (text += c));
      p.on('exit', () => resolve(text));
    });
    const rate = (label) => Number(native.match(new RegExp(`${label}\\s+(\\S+)`))?.[1]);
    bench.native_orca_circle_10k_ms = 1000 * 10000 / rate('circle sparse 10000');
    bench.native_orca_jam_10k_ms = 1000 * 10000 / rate('dense jam 10000');
    console.log(`wasm timings (median ms): ${JSON.stringify(bench)}`);
    console.log(`ORCA 10,000 agents, wasm / native (1 thread): circle ${(bench.orca_circle_10k_ms / bench.native_orca_circle_10k_ms).toFixed(2)}x, jam ${(bench.orca_jam_10k_ms / bench.native_orca_jam_10k_ms).toFixed(2)}x`);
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

if (failures.length > 0) {
  console.error(`viewer test: ${failures.length} failed`);
  process.exit(1);
}
console.log('viewer test: all passed');
