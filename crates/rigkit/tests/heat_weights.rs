//! Bone-heat weights: on the cylinder (against the closed-form expectations of a heat solve), on
//! broken meshes (a non-manifold fin, a hole, eight loose rigid pieces, parts no bone sees), on
//! every shared model with a skin, and the named errors.

mod common;

use glam::Vec3;
use rigkit::procedural::Cylinder;
use rigkit::skin::{bind_segments, heat_weights, BoneSegment, HeatOptions, HeatWeights};

/// Every vertex has weights in [0, 1] that sum to 1 ± 1e-6.
fn assert_valid(h: &HeatWeights, what: &str) {
    let w = h.influences.weights();
    let k = h.influences.width();
    assert_eq!(h.influences.vertex_count(), h.report.vertices, "{what}");
    assert_eq!(
        h.report.heat_vertices + h.report.fallback_vertices,
        h.report.vertices,
        "{what}: every vertex weighted by one path"
    );
    for (v, c) in w.chunks_exact(k).enumerate() {
        let sum: f64 = c.iter().map(|&x| f64::from(x)).sum();
        assert!(
            (sum - 1.0).abs() <= 1e-6,
            "{what}: vertex {v} sums to {sum}"
        );
        assert!(
            c.iter().all(|&x| (0.0..=1.0).contains(&x)),
            "{what}: vertex {v} {c:?}"
        );
    }
}

fn chain(ys: &[f32]) -> Vec<BoneSegment> {
    (0..ys.len() - 1)
        .map(|i| BoneSegment {
            palette_index: i as u16,
            head: Vec3::Y * ys[i],
            tail: Vec3::Y * ys[i + 1],
            parent: i.checked_sub(1),
        })
        .collect()
}

fn cylinder() -> (Vec<Vec3>, Vec<u32>, Vec<BoneSegment>) {
    let asset = Cylinder::DEMO.asset().unwrap();
    let m = &asset.meshes[0];
    let bones = bind_segments(&asset.skeleton, &asset.skins[0]);
    (m.positions.clone(), m.indices.clone(), bones)
}

/// Weight of palette entry `j` at vertex `v`.
fn weight(h: &HeatWeights, v: usize, j: u16) -> f32 {
    let k = h.influences.width();
    (0..k)
        .filter(|&s| h.influences.joints()[v * k + s] == j)
        .map(|s| h.influences.weights()[v * k + s])
        .sum()
}

#[test]
fn cylinder_weights_are_rigid_mid_bone_and_split_at_joints() {
    let (p, idx, bones) = cylinder();
    let c = Cylinder::DEMO;
    let h = heat_weights(&p, &idx, &bones, &HeatOptions::default()).unwrap();
    assert_valid(&h, "cylinder");
    assert_eq!(h.report.fallback_vertices, 0, "{}", h.report);
    // Mid bone 1 (ring 75, y = 1.5): bone 1 alone.
    let mid = c.ring(75).start;
    assert!(weight(&h, mid, 1) > 0.99, "{}", weight(&h, mid, 1));
    // On joint 1 (ring 50): the two bones share it, near ½ each by symmetry.
    let joint = c.ring(c.ring_at_joint(1).unwrap()).start;
    let (a, b) = (weight(&h, joint, 0), weight(&h, joint, 1));
    assert!((a - 0.5).abs() < 0.1 && (b - 0.5).abs() < 0.1, "{a} {b}");
    // Rings are symmetric: every vertex of a ring gets the same weights (to float noise).
    for k in [10, 45, 50, 55, 100] {
        let r = c.ring(k);
        let w0 = weight(&h, r.start, 1);
        for v in r {
            assert!((weight(&h, v, 1) - w0).abs() < 1e-3, "ring {k}");
        }
    }
    // Weights of bone 1 rise monotonically from the first ring to mid bone.
    let mut last = -1.0;
    for k in 0..=75 {
        let w = weight(&h, c.ring(k).start, 1);
        assert!(w >= last - 1e-4, "ring {k}: {w} < {last}");
        last = w;
    }
}

#[test]
fn any_number_of_influences_and_deterministic() {
    let (p, idx, bones) = cylinder();
    for k in [1, 2, 3, 4, 7] {
        let o = HeatOptions {
            max_influences: k,
            ..HeatOptions::default()
        };
        let h = heat_weights(&p, &idx, &bones, &o).unwrap();
        assert_eq!(h.influences.width(), k);
        assert_valid(&h, &format!("K = {k}"));
        let again = heat_weights(&p, &idx, &bones, &o).unwrap();
        assert_eq!(h.influences, again.influences, "same bits twice");
    }
}

#[test]
fn non_manifold_edge_and_hole_are_weighted() {
    let (mut p, mut idx, bones) = cylinder();
    let c = Cylinder::DEMO;
    // A fin: two triangles on one edge of ring 60 that already has two, pointing out.
    let (a, b) = (c.ring(60).start as u32, c.ring(60).start as u32 + 1);
    let tip = p[a as usize] * 1.5;
    p.push(tip);
    p.push(tip + Vec3::Y * 0.02);
    let n = p.len() as u32;
    idx.extend_from_slice(&[a, b, n - 2, b, a, n - 1]);
    let fin = heat_weights(&p, &idx, &bones, &HeatOptions::default()).unwrap();
    assert!(fin.report.nonmanifold_edges >= 1, "{}", fin.report);
    assert_valid(&fin, "fin");
    // A hole: drop the quads of rings 20..24 on a quarter of the circle.
    let (p, idx, _) = cylinder();
    let mut holed = Vec::new();
    for t in idx.chunks_exact(3) {
        let inside = t.iter().all(|&v| {
            let (k, s) = (v as usize / c.segments, v as usize % c.segments);
            (20..=24).contains(&k) && s < c.segments / 4
        });
        if !inside {
            holed.extend_from_slice(t);
        }
    }
    assert!(holed.len() < idx.len());
    let h = heat_weights(&p, &holed, &bones, &HeatOptions::default()).unwrap();
    assert!(h.report.boundary_edges > 2 * c.segments, "{}", h.report);
    assert_valid(&h, "hole");
    // The vertices inside the hole are in no triangle any more: only they take the fallback.
    let mut used = vec![false; p.len()];
    for &v in &holed {
        used[v as usize] = true;
    }
    let loose = used.iter().filter(|&&u| !u).count();
    assert!(loose > 0);
    assert_eq!(h.report.fallback_vertices, loose, "{}", h.report);
}

/// A closed box (12 triangles) of half-size `r` around `centre`.
fn boxed(centre: Vec3, r: Vec3, p: &mut Vec<Vec3>, idx: &mut Vec<u32>) {
    let base = p.len() as u32;
    for i in 0..8 {
        let s = Vec3::new(
            if i & 1 == 0 { -1.0 } else { 1.0 },
            if i & 2 == 0 { -1.0 } else { 1.0 },
            if i & 4 == 0 { -1.0 } else { 1.0 },
        );
        p.push(centre + s * r);
    }
    const FACES: [[u32; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    for f in FACES {
        idx.extend_from_slice(&[base + f[0], base + f[1], base + f[2]]);
        idx.extend_from_slice(&[base + f[0], base + f[2], base + f[3]]);
    }
}

#[test]
fn eight_rigid_pieces_and_parts_no_bone_sees() {
    // Eight loose boxes along a 4-bone chain: four around the bones (heat), four beside the
    // chain that no bone reaches without leaving them (fallback).
    let bones = chain(&[0.0, 1.0, 2.0, 3.0, 4.0]);
    let (mut p, mut idx) = (Vec::new(), Vec::new());
    for i in 0..4 {
        let y = i as f32 + 0.5;
        boxed(Vec3::Y * y, Vec3::new(0.2, 0.45, 0.2), &mut p, &mut idx);
        boxed(Vec3::new(1.0, y, 0.0), Vec3::splat(0.1), &mut p, &mut idx);
    }
    let h = heat_weights(&p, &idx, &bones, &HeatOptions::default()).unwrap();
    assert_valid(&h, "8 pieces");
    assert_eq!(h.report.parts, 8, "{}", h.report);
    assert_eq!(h.report.fallback_parts, 4, "{}", h.report);
    assert_eq!(h.report.heat_vertices, 32);
    assert_eq!(h.report.fallback_vertices, 32);
    // Each box around a bone belongs to that bone alone (it sees only its own).
    for i in 0..4u16 {
        for v in 0..8 {
            let vertex = 16 * i as usize + v;
            assert!(weight(&h, vertex, i) > 0.9, "box {i} vertex {v}");
        }
    }
}

#[test]
fn bad_input_gives_named_errors() {
    let (p, idx, bones) = cylinder();
    let o = HeatOptions::default();
    let msg = |r: rigkit::Result<HeatWeights>| r.expect_err("should fail").to_string();
    assert!(msg(heat_weights(&p, &[], &bones, &o)).contains("no triangles"));
    let mut bad = idx.clone();
    bad[4] = bad[3];
    assert!(msg(heat_weights(&p, &bad, &bones, &o)).contains("degenerate"));
    let mut nan = p.clone();
    nan[7].x = f32::NAN;
    assert!(msg(heat_weights(&nan, &idx, &bones, &o)).contains("vertex 7"));
    let far: Vec<BoneSegment> = bones
        .iter()
        .map(|b| BoneSegment {
            head: b.head + Vec3::X * 100.0,
            tail: b.tail + Vec3::X * 100.0,
            ..*b
        })
        .collect();
    assert!(msg(heat_weights(&p, &idx, &far, &o)).contains("outside the mesh"));
    assert!(msg(heat_weights(&p, &idx, &[], &o)).contains("no bone"));
    let mut oob = idx.clone();
    oob[0] = p.len() as u32;
    assert!(msg(heat_weights(&p, &oob, &bones, &o)).contains("out of range"));
    let zero = HeatOptions {
        max_influences: 0,
        ..o
    };
    assert!(msg(heat_weights(&p, &idx, &bones, &zero)).contains("max influences"));
}

#[test]
fn every_shared_model_is_fully_weighted() {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: no RIGKIT_DATA");
        return;
    };
    let files = [
        "gltf/CesiumMan.glb",
        "gltf/RiggedFigure.glb",
        "gltf/RiggedSimple.glb",
        "gltf/Fox.glb",
        "gltf/KayKit_Knight.glb",
        "gltf/SimpleSkin.gltf",
        "collada/gz_walk_human.dae",
    ];
    for f in files {
        let asset = rigkit::io::load(dir.join(f), &Default::default()).unwrap();
        let mut skinned = 0;
        for m in &asset.meshes {
            let Some(s) = m.skin else { continue };
            skinned += 1;
            let bones = bind_segments(&asset.skeleton, &asset.skins[s]);
            let h = heat_weights(&m.positions, &m.indices, &bones, &HeatOptions::default())
                .unwrap_or_else(|e| panic!("{f} mesh {}: {e}", m.name));
            println!("{f} {}: {}", m.name, h.report);
            assert_valid(&h, &format!("{f} {}", m.name));
        }
        assert!(skinned > 0, "{f} has no skinned mesh");
    }
}
