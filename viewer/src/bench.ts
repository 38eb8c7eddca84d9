// WebAssembly timings in the page (single thread): LBS of a 65,536-vertex, 4-influence mesh and
// one ORCA step of 10,000 agents. Medians of repeated runs, in milliseconds.
import { Crowd, Scene } from './wasm/rigkit_wasm.js';

function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

function time(runs: number, f: () => void): number {
  f();
  const ms: number[] = [];
  for (let i = 0; i < runs; i++) {
    const t = performance.now();
    f();
    ms.push(performance.now() - t);
  }
  return median(ms);
}

export function runBench(): Record<string, number> {
  const tube = Scene.tube(256, 32);
  tube.evaluate();
  const vertices = tube.vertex_count();
  const lbs = time(40, () => tube.skin('lbs'));
  const dqs = time(20, () => tube.skin('dqs'));
  tube.free();
  const out: Record<string, number> = { vertices, lbs_ms: lbs, dqs_ms: dqs };
  for (const scenario of ['circle', 'jam']) {
    const crowd = new Crowd(scenario, 10000, 'orca', 1n);
    for (let i = 0; i < 3; i++) crowd.step();
    out[`orca_${scenario}_10k_ms`] = time(7, () => crowd.step());
    crowd.free();
  }
  return out;
}
