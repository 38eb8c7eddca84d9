//! Bone-heat weights against the artists' weights: every skinned mesh of the shared characters
//! rebound with `heat_weights` (4 influences), every clip skinned (LBS) at 10 times with both,
//! the mean vertex distance compared with the bounding-box diagonal of the rest mesh. Prints the
//! table of docs/bench/weights.md. The same measure for Blender 5.0.1's Automatic Weights on the
//! same files is `reference/blender/heat_vs_artists.json` (written by
//! `reference/blender/heat_vs_artists.py`): rigkit's mean must be lower on every model there.

mod common;

use glam::Vec3;
use rigkit::anim::SamplingCache;
use rigkit::skin::{
    bind_segments, deforming_segments, heat_weights, used_entries, HeatOptions, Method,
};

#[derive(serde::Deserialize)]
struct BlenderRun {
    blender: String,
    models: Vec<BlenderModel>,
}

#[derive(serde::Deserialize)]
struct BlenderModel {
    name: String,
    vertices: usize,
    mean_over_diagonal: f64,
    max_over_diagonal: f64,
    unweighted_vertices: usize,
}

#[test]
fn heat_weights_skin_like_the_artists_weights() {
    let Some(dir) = common::data_dir() else {
        println!("SKIP: no RIGKIT_DATA");
        return;
    };
    let files = [
        "gltf/CesiumMan.glb",
        "gltf/RiggedFigure.glb",
        "gltf/KayKit_Knight.glb",
        "gltf/Fox.glb",
        "collada/gz_walk_human.dae",
    ];
    let path = common::project_root().join("reference/blender/heat_vs_artists.json");
    let blender: BlenderRun =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    println!(
        "| model | vertices | clips x times | mean distance / diagonal | max distance / diagonal \
         | Blender {} mean | Blender max | Blender's unweighted vertices |",
        blender.blender
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    let mut failures = Vec::new();
    for f in files {
        let artist = rigkit::io::load(dir.join(f), &Default::default()).unwrap();
        let mut ours = artist.clone();
        let mut vertices = 0;
        for m in ours.meshes.iter_mut() {
            let Some(s) = m.skin else { continue };
            // As `rigkit weights` does: bones the artists' weights never use are not deform bones.
            let used = used_entries(
                artist
                    .meshes
                    .iter()
                    .filter(|a| a.skin == Some(s))
                    .map(|a| &a.influences),
                artist.skins[s].len(),
            );
            let bones =
                deforming_segments(&bind_segments(&artist.skeleton, &artist.skins[s]), &used);
            m.influences = heat_weights(&m.positions, &m.indices, &bones, &HeatOptions::default())
                .unwrap()
                .influences;
            vertices += m.positions.len();
        }
        let rest = artist
            .skin_meshes(artist.skeleton.rest_pose(), Method::Linear)
            .unwrap();
        let (lo, hi) = rest.iter().flat_map(|s| s.positions.iter()).fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(l, h), &p| (l.min(p), h.max(p)),
        );
        let diagonal = f64::from((hi - lo).length());
        let (mut sum, mut count, mut max) = (0.0f64, 0usize, 0.0f64);
        let mut pose = artist.skeleton.rest_pose().to_vec();
        for clip in &artist.clips {
            let mut cache = SamplingCache::new(clip);
            for k in 0..10 {
                let t = clip.start() + clip.duration() * k as f32 / 9.0;
                clip.sample(t, &mut cache, &mut pose).unwrap();
                let a = artist.skin_meshes(&pose, Method::Linear).unwrap();
                let b = ours.skin_meshes(&pose, Method::Linear).unwrap();
                for (x, y) in a.iter().zip(&b) {
                    for (p, q) in x.positions.iter().zip(&y.positions) {
                        let d = f64::from(p.distance(*q));
                        sum += d;
                        max = max.max(d);
                        count += 1;
                    }
                }
            }
        }
        let mean = sum / count.max(1) as f64 / diagonal;
        let stem = f.rsplit('/').next().unwrap().split('.').next().unwrap();
        let theirs = blender
            .models
            .iter()
            .find(|m| m.name.split('.').next() == Some(stem));
        let blender_cells = theirs.map_or("| not run | | ".to_string(), |b| {
            format!(
                "| {:.3}% | {:.2}% | {} of {}",
                b.mean_over_diagonal * 100.0,
                b.max_over_diagonal * 100.0,
                b.unweighted_vertices,
                b.vertices
            )
        });
        println!(
            "| {f} | {vertices} | {} x 10 | {:.3}% | {:.2}% {blender_cells} |",
            artist.clips.len(),
            mean * 100.0,
            max / diagonal * 100.0
        );
        if mean > 0.01 {
            failures.push(format!("{f}: mean {:.3}% of the diagonal", mean * 100.0));
        }
        match theirs {
            Some(b) if mean >= b.mean_over_diagonal => failures.push(format!(
                "{f}: mean {:.3}% of the diagonal, Blender's {:.3}%",
                mean * 100.0,
                b.mean_over_diagonal * 100.0
            )),
            Some(b) if b.vertices != vertices => failures.push(format!(
                "{f}: {vertices} vertices, Blender weighted {}",
                b.vertices
            )),
            Some(_) => {}
            None => println!("SKIP: {f}: not in {}", path.display()),
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}
