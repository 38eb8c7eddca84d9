//! Bone-heat weights against Blender 5.0.1's Automatic Weights (`parent_set(type=
//! 'ARMATURE_AUTO')`) on the same vertices, triangles and bone segments:
//! `reference/blender/heat_weights.json`, written by `reference/blender/heat_weights.py` (which
//! merges the imported models' vertices at equal positions, so that Blender and rigkit weight one
//! welded surface rather than Blender one piece per UV seam).
//! Blender's weights are normalised per vertex (as its Armature modifier does) and compared with
//! rigkit's over every vertex-bone pair, with every influence kept and both pruned at Blender's
//! 0.05 (Blender stores no weight below it).

mod common;

use glam::Vec3;
use rigkit::skin::{heat_weights, BoneSegment, HeatOptions};

#[derive(serde::Deserialize)]
struct Reference {
    blender: String,
    cases: Vec<Case>,
}

#[derive(serde::Deserialize)]
struct Case {
    name: String,
    positions: Vec<[f32; 3]>,
    triangles: Vec<[u32; 3]>,
    bones: Vec<Bone>,
    weights: Vec<(usize, usize, f64)>,
}

#[derive(serde::Deserialize)]
struct Bone {
    head: [f32; 3],
    tail: [f32; 3],
    parent: Option<usize>,
}

/// The per-pair bound on the largest difference.
const MAX_BOUND: f64 = 0.15;

/// (mean, max) absolute difference over every vertex-bone pair, the vertex of the max, and the
/// vertices with a pair over [`MAX_BOUND`].
fn compare(case: &Case, options: &HeatOptions) -> (f64, f64, usize, usize) {
    let n = case.positions.len();
    let b = case.bones.len();
    let positions: Vec<Vec3> = case.positions.iter().map(|&p| Vec3::from(p)).collect();
    let indices: Vec<u32> = case.triangles.iter().flatten().copied().collect();
    let bones: Vec<BoneSegment> = case
        .bones
        .iter()
        .enumerate()
        .map(|(i, x)| BoneSegment {
            palette_index: i as u16,
            head: Vec3::from(x.head),
            tail: Vec3::from(x.tail),
            parent: x.parent,
        })
        .collect();
    let ours = heat_weights(&positions, &indices, &bones, options).unwrap();
    let mut theirs = vec![0.0f64; n * b];
    for &(v, j, w) in &case.weights {
        theirs[v * b + j] += w;
    }
    for v in 0..n {
        let sum: f64 = theirs[v * b..(v + 1) * b].iter().sum();
        if sum > 0.0 {
            theirs[v * b..(v + 1) * b]
                .iter_mut()
                .for_each(|w| *w /= sum);
        }
    }
    let mut mine = vec![0.0f64; n * b];
    let k = ours.influences.width();
    for v in 0..n {
        for s in 0..k {
            let j = ours.influences.joints()[v * k + s] as usize;
            mine[v * b + j] += f64::from(ours.influences.weights()[v * k + s]);
        }
    }
    let (mut sum, mut max, mut at) = (0.0, 0.0f64, 0);
    let mut over = vec![false; n];
    for i in 0..n * b {
        let d = (mine[i] - theirs[i]).abs();
        sum += d;
        over[i / b] |= d > MAX_BOUND;
        if d > max {
            max = d;
            at = i / b;
        }
    }
    let over = over.iter().filter(|&&o| o).count();
    (sum / (n * b) as f64, max, at, over)
}

#[test]
fn heat_weights_match_blender_automatic_weights() {
    let path = common::project_root().join("reference/blender/heat_weights.json");
    let reference: Reference =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let mut failures = Vec::new();
    for case in &reference.cases {
        let all = HeatOptions {
            max_influences: case.bones.len(),
            prune: 0.05,
            ..HeatOptions::default()
        };
        let (mean, max, at, over) = compare(case, &all);
        let (dmean, dmax, _, _) = compare(case, &HeatOptions::default());
        println!(
            "{} vs Blender {}: {} vertices, {} bones: mean |dw| {mean:.4}, max {max:.3} (vertex \
             {at}), {over} vertices over {MAX_BOUND}; with 4 influences, pruned at 0.05: mean {dmean:.4}, max {dmax:.3}",
            case.name,
            reference.blender,
            case.positions.len(),
            case.bones.len()
        );
        // Asserted: the bound (mean 0.02, max 0.15 per pair) on every case but
        // CesiumMan, where two vertices of 2,338 are over (0.165 and 0.16 when measured; a numpy
        // copy of Blender's method, `meshlaplacian.cc` line by line, is over at the same two
        // with the same values: see docs/bench/weights.md), held so that they cannot grow.
        let (mean_bound, max_bound, over_bound) = match case.name.as_str() {
            "CesiumMan" => (0.02, 0.17, 2),
            _ => (0.02, MAX_BOUND, 0),
        };
        if mean > mean_bound || max > max_bound || over > over_bound {
            failures.push(format!(
                "{}: mean {mean:.4}, max {max:.3}, {over} vertices over {MAX_BOUND}",
                case.name
            ));
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
