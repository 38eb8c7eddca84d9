// WebAssembly timings in the page (single thread): LBS, DQS and rigid skinning of a 65,536-vertex,
// 4-influence mesh, FK + palette alone (the CPU part of GPU skinning), and one ORCA step of 10,000
// agents on the circle (sparse, after 2 steps) and in the jam (after 40 steps), the cases and
// warm-ups of `rigkit bench crowd`. Medians, in milliseconds.
import { Crowd, Scene } from './wasm/rigkit_wasm.js';

function median(xs: number[]): number {
  const s = [...xs].sort((a, b) => a - b);
  return s[Math.floor(s.length / 2)];
}

/// Median time of one call of `f`; each sample repeats it enough to last about 10 ms (doubling
/// the repeats until it does), since browsers coarsen `performance.now()` to 0.1 ms.
function time(samples: number, f: () => void): number {
  let reps = 1;
  for (;;) {
    const t0 = performance.now();
    for (let k = 0; k < reps; k++) f();
    if (performance.now() - t0 >= 10 || reps >= 1 << 20) break;
    reps *= 2;
  }
  const ms: number[] = [];
  for (let i = 0; i < samples; i++) {
    const t = performance.now();
    for (let k = 0; k < reps; k++) f();
    ms.push((performance.now() - t) / reps);
  }
  return median(ms);
}

export function runBench(): Record<string, number> {
  const tube = Scene.tube(256, 32);
  tube.evaluate();
  const out: Record<string, number> = { vertices: tube.vertex_count() };
  out.lbs_ms = time(21, () => tube.skin('lbs'));
  out.dqs_ms = time(21, () => tube.skin('dqs'));
  out.rigid_ms = time(21, () => tube.skin('rigid'));
  // What the GPU path leaves to rigkit: FK and the palette, no deformation.
  out.pose_ms = time(21, () => tube.pose());
  tube.free();
  for (const [scenario, warm] of [['circle', 2], ['jam', 40]] as const) {
    const crowd = new Crowd(scenario, 10000, 'orca', 0n);
    for (let i = 0; i < warm; i++) crowd.step();
    const ms: number[] = [];
    for (let i = 0; i < 7; i++) {
      const t = performance.now();
      crowd.step();
      ms.push(performance.now() - t);
    }
    out[`orca_${scenario}_10k_ms`] = median(ms);
    crowd.free();
  }
  return out;
}
