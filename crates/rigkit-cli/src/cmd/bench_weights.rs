//! `rigkit bench weights` (hooked up by `cmd/bench.rs`): bone-heat weights on open cylinders of
//! 10,050 and 40,100 vertices, the centre-of-rotation precompute at 10,050 and 100,100, and CoR
//! skinning beside DQS on the 65,536-vertex row, on one thread. The anchors run in the same
//! turns: scipy's sparse LU of the same heat system (`reference/scipy/heat_solve.py`, with the
//! Python given by `--python`), and Blender's Automatic Weights on the 10,050-vertex cylinder
//! when `--blender` names a Python with bpy (`reference/blender/heat_weights.py --bench`).

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

use glam::Vec3;
use rigkit::skin::cor::{centres, deform_cor};
use rigkit::skin::{heat_weights, BoneSegment, HeatOptions, Method, SkinningJob};
use rigkit_bench::SkinningWorkload;

/// The bench's cylinder: `rings × segments` vertices, radius 0.1, length 1 along +X, open ends,
/// three bones of 1/3 on the axis (as `reference/scipy/heat_solve.py` and the Blender script).
pub fn cylinder(rings: usize, segments: usize) -> (Vec<Vec3>, Vec<u32>, Vec<BoneSegment>) {
    let mut p = Vec::with_capacity(rings * segments);
    for r in 0..rings {
        let x = r as f32 / (rings - 1) as f32;
        for s in 0..segments {
            let a = std::f32::consts::TAU * s as f32 / segments as f32;
            p.push(Vec3::new(x, 0.1 * a.cos(), 0.1 * a.sin()));
        }
    }
    let mut idx = Vec::with_capacity(6 * rings * segments);
    for r in 0..rings - 1 {
        for s in 0..segments {
            let a = (r * segments + s) as u32;
            let b = (r * segments + (s + 1) % segments) as u32;
            let seg = segments as u32;
            idx.extend_from_slice(&[a, b, b + seg, a, b + seg, a + seg]);
        }
    }
    let bones = (0..3usize)
        .map(|i| BoneSegment {
            palette_index: i as u16,
            head: Vec3::X * (i as f32 / 3.0),
            tail: Vec3::X * ((i + 1) as f32 / 3.0),
            parent: i.checked_sub(1),
        })
        .collect();
    (p, idx, bones)
}

fn median(mut t: Vec<Duration>) -> Duration {
    t.sort();
    t[t.len() / 2]
}

/// Runs an anchor script and reads the `"median"` seconds from the JSON line it prints.
fn anchor(python: &Path, script: &str, args: &[String]) -> Result<f64, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let out = Command::new(python)
        .arg(root.join(script))
        .args(args)
        .output()
        .map_err(|e| format!("{}: {e}", python.display()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        let last = err.lines().last().unwrap_or("").to_string();
        return Err(format!("{script} failed: {last}"));
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with('{'))
        .ok_or(format!("{script} printed no JSON"))?;
    let v: serde_json::Value = serde_json::from_str(line).map_err(|e| e.to_string())?;
    v["median"].as_f64().ok_or(format!("{script}: no median"))
}

pub fn run(
    runs: usize,
    skinning_only: bool,
    python: Option<&Path>,
    blender: Option<&Path>,
) -> Result<(), Box<dyn std::error::Error>> {
    let runs = runs.max(1);
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    println!("rigkit bench weights: one thread, median of {runs} runs in turns with the anchors");
    if skinning_only {
        return skinning(runs);
    }
    for (rings, segments, target) in [(201usize, 50usize, 0.1f64), (401, 100, 0.6)] {
        let (p, idx, bones) = cylinder(rings, segments);
        let o = HeatOptions::default();
        one.install(|| heat_weights(&p, &idx, &bones, &o))?;
        let (mut ours, mut scipy) = (Vec::new(), Vec::new());
        let mut scipy_note = String::new();
        for _ in 0..runs {
            let t = Instant::now();
            let h = one.install(|| heat_weights(&p, &idx, &bones, &o))?;
            ours.push(t.elapsed());
            std::hint::black_box(h);
            if let Some(py) = python {
                match anchor(
                    py,
                    "reference/scipy/heat_solve.py",
                    &[rings.to_string(), segments.to_string(), "1".into()],
                ) {
                    Ok(s) => scipy.push(Duration::from_secs_f64(s)),
                    Err(e) => scipy_note = format!(" (scipy: {e})"),
                }
            }
        }
        let ours = median(ours).as_secs_f64();
        let anchor_text = if scipy.is_empty() {
            if scipy_note.is_empty() {
                " (no --python: scipy anchor not run)".to_string()
            } else {
                scipy_note
            }
        } else {
            let s = median(scipy).as_secs_f64();
            format!(
                ", scipy splu of the same system {s:.3} s: speed {:.2}x scipy (>1 = rigkit faster)",
                s / ours
            )
        };
        println!(
            "heat weights {:>7} v  {ours:>8.3} s  target <= {target} s {}{anchor_text}",
            p.len(),
            if ours <= target { "PASS" } else { "MISS" }
        );
        if rings == 201 {
            if let Some(b) = blender {
                match anchor(b, "reference/blender/heat_weights.py", &["--bench".into(), runs.to_string()]) {
                    Ok(s) => println!(
                        "  Blender 5 Automatic Weights on the same cylinder {s:.3} s: speed {:.2}x Blender (>1 = rigkit faster)",
                        s / ours
                    ),
                    Err(e) => println!("  Blender: {e}"),
                }
            }
        }
    }
    for (rings, segments, target) in [(201usize, 50usize, 1.0f64), (1001, 100, 15.0)] {
        let (p, idx, bones) = cylinder(rings, segments);
        let h = heat_weights(&p, &idx, &bones, &HeatOptions::default())?;
        let mut t = Vec::new();
        for _ in 0..runs {
            let start = Instant::now();
            let c = one.install(|| centres(&p, &idx, &h.influences))?;
            t.push(start.elapsed());
            std::hint::black_box(c);
        }
        let s = median(t).as_secs_f64();
        println!(
            "CoR centres  {:>7} v  {s:>8.3} s  target <= {target} s {} (cylinder)",
            p.len(),
            if s <= target { "PASS" } else { "MISS" }
        );
    }
    // The same on the procedural humanoid (distance weights, 4 influences: many more distinct
    // weight vectors than the cylinder's rings), at two resolutions.
    for (detail, target) in [
        (rigkit::procedural::HumanoidDetail::default(), 1.0f64),
        (
            rigkit::procedural::HumanoidDetail {
                segments: 64,
                ring_spacing: 0.0055,
                cap_rings: 8,
            },
            15.0,
        ),
    ] {
        let c = rigkit::procedural::humanoid(detail)?;
        let m = &c.mesh;
        let mut t = Vec::new();
        for _ in 0..runs {
            let start = Instant::now();
            let cs = one.install(|| centres(&m.positions, &m.indices, &m.influences))?;
            t.push(start.elapsed());
            std::hint::black_box(cs);
        }
        let s = median(t).as_secs_f64();
        println!(
            "CoR centres  {:>7} v  {s:>8.3} s  target <= {target} s {} (procedural humanoid)",
            m.positions.len(),
            if s <= target { "PASS" } else { "MISS" }
        );
    }
    skinning(runs)
}

/// The skinning row: CoR beside LBS and DQS, `4 × max(runs, 5)` calls of each in turns.
fn skinning(runs: usize) -> Result<(), Box<dyn std::error::Error>> {
    // Skinning: the core bench's random 65,536-vertex, 4-influence, 64-joint row (a rigid
    // palette, so CoR takes its AVX-512 or AVX2 lanes where the CPU has them; RIGKIT_SIMD=avx2
    // times the AVX2 paths of all three on a CPU with AVX-512). The run time does not
    // depend on the centres' values; the positions serve. LBS, DQS and CoR in turns.
    let mut w = SkinningWorkload::new(65_536, 4, 64)?;
    let cs = w.positions.clone();
    let (mut lbs, mut dqs, mut cor) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..runs.max(5) * 4 {
        for (method, times) in [(Method::Linear, &mut lbs), (Method::DualQuat, &mut dqs)] {
            let t = Instant::now();
            SkinningJob {
                threads: 1,
                method,
                palette: &w.palette,
                influences: &w.influences,
                positions: &w.positions,
                normals: &w.normals,
                out_positions: &mut w.out_positions,
                out_normals: &mut w.out_normals,
            }
            .run()?;
            times.push(t.elapsed());
        }
        let t = Instant::now();
        deform_cor(
            1,
            &w.palette,
            &w.influences,
            &cs,
            &w.positions,
            &w.normals,
            &mut w.out_positions,
            &mut w.out_normals,
        )?;
        cor.push(t.elapsed());
    }
    let (l, d, c) = (
        median(lbs).as_secs_f64(),
        median(dqs).as_secs_f64(),
        median(cor).as_secs_f64(),
    );
    println!(
        "CoR skinning  65,536 v  {:>8.3} ms, LBS {:.3} ms, DQS {:.3} ms in the same turns ({}): \
         {:.2}x LBS, {:.2}x DQS, target <= 1.3x DQS {}",
        c * 1e3,
        l * 1e3,
        d * 1e3,
        match rigkit::cpu::simd_level() {
            rigkit::cpu::SimdLevel::Avx512 => "AVX-512 lanes",
            rigkit::cpu::SimdLevel::Avx2 => "AVX2 lanes",
            rigkit::cpu::SimdLevel::Portable => "scalar",
        },
        c / l,
        c / d,
        if c / d <= 1.3 { "PASS" } else { "MISS" }
    );
    Ok(())
}
