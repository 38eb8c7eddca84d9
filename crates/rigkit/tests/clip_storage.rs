//! How loaded clips are kept (issue 24): playback only by default, with the editable tracks
//! rebuilt on demand to the bit; editable on request; or compressed within an error bound and
//! sampled directly, the error measured here against the file's keys (object space, points at
//! the shell distance on each joint's axes, FK by `rigkit::pose::local_to_model`).

mod common;

use glam::{Affine3A, Vec3};
use rigkit::anim::{Clip, CompressOptions, SamplingCache, Track};
use rigkit::io::{load, ClipStorage, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::Skeleton;

/// CMU's length unit, 1/0.45 inch (0.056444 m).
const CMU_METRES: f32 = 0.0254 / 0.45;

fn files() -> Vec<(&'static str, f32)> {
    let mut v = vec![
        ("gltf/KayKit_Knight.glb", 1.0),
        ("gltf/CesiumMan.glb", 1.0),
        ("gltf/RiggedFigure.glb", 1.0),
        ("gltf/RiggedSimple.glb", 1.0),
        ("gltf/Fox.glb", 1.0),
        ("gltf/RecursiveSkeletons.glb", 1.0),
        ("collada/gz_walk_human.dae", 1.0),
        (
            "fbx/quaternius_male_casual_11stacks_fbx7400_binary.fbx",
            1.0,
        ),
    ];
    v.extend(
        [
            "bvh/cmu_02_01_walk_straight.bvh",
            "bvh/cmu_16_15_walk.bvh",
            "bvh/cmu_09_01_run.bvh",
        ]
        .map(|f| (f, CMU_METRES)),
    );
    v
}

fn track_bits<T: Copy>(t: &Track<T>, bits: impl Fn(T) -> Vec<u32>) -> Vec<u32> {
    let mut v = vec![t.joint, t.interpolation as u32];
    v.extend(t.times.iter().map(|x| x.to_bits()));
    v.extend(t.values.iter().flat_map(|&x| bits(x)));
    v
}

fn clip_bits(c: &Clip) -> Vec<Vec<u32>> {
    let v3 = |v: Vec3| v.to_array().map(f32::to_bits).to_vec();
    let q = |q: glam::Quat| q.to_array().map(f32::to_bits).to_vec();
    c.translations()
        .iter()
        .map(|t| track_bits(t, v3))
        .chain(c.rotations().iter().map(|t| track_bits(t, q)))
        .chain(c.scales().iter().map(|t| track_bits(t, v3)))
        .collect()
}

#[test]
fn playback_only_clips_rebuild_the_files_tracks_to_the_bit() {
    for (file, scale) in files() {
        let Some(path) = common::data_file(file) else {
            return;
        };
        let with = |clips| LoadOptions {
            bvh_scale: scale,
            clips,
        };
        let editable = load(&path, &with(ClipStorage::Editable)).unwrap();
        let playback = load(&path, &with(ClipStorage::Playback)).unwrap();
        let (mut before, mut after) = (0, 0);
        for (e, p) in editable.clips.iter().zip(&playback.clips) {
            assert!(e.holds_tracks());
            before += e.byte_size();
            after += p.byte_size();
            // Sampling reads the same layout: the same bits at any time.
            let rest = editable.skeleton.rest_pose();
            for k in 0..=40 {
                let t = e.start() + e.duration() * k as f32 / 37.0 - 0.1;
                let (a, b) = (
                    e.sample_pose(rest, t).unwrap(),
                    p.sample_pose(rest, t).unwrap(),
                );
                assert!(a == b, "{file} clip '{}' t={t}: poses differ", e.name);
            }
            assert_eq!(clip_bits(e), clip_bits(p), "{file} clip '{}'", e.name);
        }
        eprintln!(
            "{file}: {} clips, {before} bytes with their tracks, {after} playback only ({:.2}x)",
            editable.clips.len(),
            before as f64 / after.max(1) as f64
        );
    }
}

#[test]
fn an_export_of_a_playback_only_load_is_the_same_bytes() {
    let Some(path) = common::data_file("gltf/KayKit_Knight.glb") else {
        return;
    };
    let with = |clips| LoadOptions {
        clips,
        ..Default::default()
    };
    let editable = load(&path, &with(ClipStorage::Editable)).unwrap();
    let playback = load(&path, &with(ClipStorage::Playback)).unwrap();
    let a = rigkit::io::gltf::to_glb(&editable).unwrap();
    let b = rigkit::io::gltf::to_glb(&playback).unwrap();
    assert!(
        a == b,
        "the GLBs differ ({} and {} bytes)",
        a.len(),
        b.len()
    );
}

/// Largest shell-point distance between the two clips at `times`, and the joint's name.
fn shell_error(skeleton: &Skeleton, a: &Clip, b: &Clip, times: &[f32], shell: f32) -> f32 {
    let rest = skeleton.rest_pose();
    let mut ma = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut mb = ma.clone();
    let (mut pa, mut pb) = (rest.to_vec(), rest.to_vec());
    let (mut ca, mut cb) = (SamplingCache::new(a), SamplingCache::new(b));
    let mut worst = 0.0f32;
    for &t in times {
        pa.copy_from_slice(rest);
        pb.copy_from_slice(rest);
        a.sample(t, &mut ca, &mut pa).unwrap();
        b.sample(t, &mut cb, &mut pb).unwrap();
        local_to_model(skeleton, &pa, &mut ma).unwrap();
        local_to_model(skeleton, &pb, &mut mb).unwrap();
        for (x, y) in ma.iter().zip(&mb) {
            for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
                let p = axis * shell;
                worst = worst.max(x.transform_point3(p).distance(y.transform_point3(p)));
            }
        }
    }
    worst
}

#[test]
fn compressed_loads_sample_within_the_bound() {
    for (file, scale) in files() {
        let Some(path) = common::data_file(file) else {
            return;
        };
        // The bound in the skeleton's units: metres, or CMU units.
        let options = CompressOptions::for_units(scale);
        let keys = load(
            &path,
            &LoadOptions {
                bvh_scale: scale,
                clips: ClipStorage::Playback,
            },
        )
        .unwrap();
        let compressed = load(
            &path,
            &LoadOptions {
                bvh_scale: scale,
                clips: ClipStorage::Compressed(options),
            },
        )
        .unwrap();
        let (mut bytes, mut packed, mut worst, mut between) = (0, 0, 0.0f32, 0.0f32);
        for (k, c) in keys.clips.iter().zip(&compressed.clips) {
            let z = c.compressed().expect("loaded compressed");
            assert!(
                !c.holds_tracks(),
                "{file}: a compressed load keeps no tracks"
            );
            assert_eq!((c.start(), c.end()), (z.start(), z.end()));
            bytes += c.byte_size();
            packed += k.byte_size();
            let times: Vec<f32> = (0..z.sample_count())
                .map(|s| z.start() + s as f32 / z.sample_rate().max(1e-30))
                .map(|t| t.min(z.end()))
                .collect();
            let e = shell_error(&keys.skeleton, k, c, &times, options.shell_distance);
            assert!(
                e <= options.precision,
                "{file} clip '{}': {e} over the bound {}",
                c.name,
                options.precision
            );
            worst = worst.max(e);
            let mid: Vec<f32> = times.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
            between = between.max(shell_error(
                &keys.skeleton,
                k,
                c,
                &mid,
                options.shell_distance,
            ));
        }
        eprintln!(
            "{file}: {} clips, {packed} -> {bytes} bytes ({:.1}x), max error at the samples {:.3e} (bound {:.3e}), between samples {:.3e} (skeleton units)",
            keys.clips.len(),
            packed as f64 / bytes.max(1) as f64,
            worst,
            options.precision,
            between
        );
    }
}
