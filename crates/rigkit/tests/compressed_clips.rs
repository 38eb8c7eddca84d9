//! Compressed clips (issue 24) on every shared clip: the object-space error bound holds, measured
//! here independently of the compressor: both clips sampled over the rest pose, FK by
//! `rigkit::pose::local_to_model`, and the largest distance between where the two put the three
//! points at the shell distance on each joint's axes (ACL's metric), in metres.

mod common;

use glam::{Affine3A, Quat, Vec3};
use rigkit::anim::{Clip, CompressOptions, CompressedClip, Interpolation, Track};
use rigkit::io::{load, LoadOptions};
use rigkit::math::Transform;
use rigkit::pose::local_to_model;
use rigkit::skeleton::JointDef;
use rigkit::Skeleton;

/// CMU's length unit, 1/0.45 inch (0.056444 m), as docs/bench/layers.md states.
const CMU_METRES: f32 = 0.0254 / 0.45;

/// Largest shell-point distance between the clips at `times`.
fn shell_error(
    skeleton: &Skeleton,
    clip: &Clip,
    compressed: &CompressedClip,
    times: &[f32],
    shell: f32,
) -> f32 {
    let rest = skeleton.rest_pose();
    let mut ma = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut mb = ma.clone();
    let points = [Vec3::X * shell, Vec3::Y * shell, Vec3::Z * shell];
    let mut worst = 0.0f32;
    for &t in times {
        local_to_model(skeleton, &clip.sample_pose(rest, t).unwrap(), &mut ma).unwrap();
        local_to_model(skeleton, &compressed.sample_pose(rest, t).unwrap(), &mut mb).unwrap();
        for (a, b) in ma.iter().zip(&mb) {
            for p in points {
                worst = worst.max(a.transform_point3(p).distance(b.transform_point3(p)));
            }
        }
    }
    worst
}

/// The compressed clip's sample times.
fn sample_times(c: &CompressedClip) -> Vec<f32> {
    (0..c.sample_count())
        .map(|s| {
            if s == 0 {
                c.start()
            } else {
                c.start() + s as f32 / c.sample_rate()
            }
        })
        .collect()
}

/// Bytes of the clip as 10 `f32` per joint per sample (ACL's raw baseline).
fn raw_bytes(c: &CompressedClip, joints: usize) -> usize {
    c.sample_count() * joints * 40
}

struct Outcome {
    raw: usize,
    compressed: usize,
    worst: f32,
    bits: f32,
    tracks: (usize, usize),
    defaults: usize,
    between: f32,
}

fn check_file(relative: &str, scale: f32) -> Option<Outcome> {
    let path = common::data_file(relative)?;
    let asset = load(
        &path,
        &LoadOptions {
            bvh_scale: scale,
            ..Default::default()
        },
    )
    .unwrap();
    let options = CompressOptions::METRES;
    let mut total = Outcome {
        raw: 0,
        compressed: 0,
        worst: 0.0,
        bits: 0.0,
        tracks: (0, 0),
        defaults: 0,
        between: 0.0,
    };
    for clip in &asset.clips {
        let c = CompressedClip::new(clip, &asset.skeleton, options).unwrap();
        let times = sample_times(&c);
        let worst = shell_error(&asset.skeleton, clip, &c, &times, options.shell_distance);
        assert!(
            worst <= options.precision,
            "{relative} clip '{}': error {worst} m over the bound {} m",
            clip.name,
            options.precision
        );
        // Between samples the two clips interpolate differently (slerp on the original keys,
        // normalised lerp on the samples; a clip keyed off the grid is resampled): measured
        // and printed, not bounded.
        let mid: Vec<f32> = times.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        total.between = total.between.max(shell_error(
            &asset.skeleton,
            clip,
            &c,
            &mid,
            options.shell_distance,
        ));
        total.raw += raw_bytes(&c, asset.skeleton.len());
        total.compressed += c.byte_size();
        total.worst = total.worst.max(worst);
        total.bits += c.mean_bits();
        let (constant, varying) = c.track_counts();
        total.tracks.0 += constant;
        total.tracks.1 += varying;
        total.defaults += c.default_track_count();
    }
    eprintln!(
        "{relative}: {} clips, {} -> {} bytes ({:.2}:1), max error {:.5} cm (between samples {:.5}), {:.1} bits per value, {} constant, {} varying and {} default (dropped) tracks",
        asset.clips.len(),
        total.raw,
        total.compressed,
        total.raw as f64 / total.compressed as f64,
        total.worst * 100.0,
        total.between * 100.0,
        total.bits / asset.clips.len().max(1) as f32,
        total.tracks.0,
        total.tracks.1,
        total.defaults
    );
    Some(total)
}

#[test]
fn every_bvh_clip_stays_within_the_bound() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let mut names: Vec<String> = std::fs::read_dir(dir.join("bvh"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".bvh"))
        .collect();
    names.sort();
    assert!(!names.is_empty());
    let (mut raw, mut compressed) = (0, 0);
    for n in names {
        let o = check_file(&format!("bvh/{n}"), CMU_METRES).unwrap();
        raw += o.raw;
        compressed += o.compressed;
    }
    eprintln!(
        "CMU BVH: {raw} -> {compressed} bytes ({:.2}:1)",
        raw as f64 / compressed as f64
    );
}

#[test]
fn every_gltf_clip_stays_within_the_bound() {
    for name in [
        "CesiumMan.glb",
        "Fox.glb",
        "KayKit_Knight.glb",
        "RecursiveSkeletons.glb",
        "RiggedFigure.glb",
        "RiggedSimple.glb",
        "SimpleSkin.gltf",
    ] {
        if check_file(&format!("gltf/{name}"), 1.0).is_none() {
            return;
        }
    }
}

/// A four-joint chain (0.3 m bones along y) and a clip that starts late (2 s), keys its tracks
/// at different times, holds one translation constant, scales joint 2 non-uniformly, steps one
/// rotation and leaves joint 3 unanimated.
fn awkward() -> (Skeleton, Clip) {
    let joint = |name: &str, parent: Option<usize>| JointDef {
        name: name.into(),
        parent,
        rest: Transform::from_translation(Vec3::new(0.0, 0.3, 0.0)),
    };
    let skeleton = Skeleton::new(vec![
        joint("root", None),
        joint("a", Some(0)),
        joint("b", Some(1)),
        joint("c", Some(2)),
    ])
    .unwrap();
    let times = |n: usize, step: f32| (0..n).map(|k| 2.0 + k as f32 * step).collect::<Vec<_>>();
    let t30 = times(31, 1.0 / 30.0);
    let wave = |k: usize, f: f32| (k as f32 * f).sin();
    let translations = vec![
        Track::new(
            0,
            Interpolation::Linear,
            t30.clone(),
            (0..31)
                .map(|k| Vec3::new(wave(k, 0.2), 1.0 + 0.1 * wave(k, 0.5), k as f32 * 0.01))
                .collect(),
        )
        .unwrap(),
        Track::new(
            1,
            Interpolation::Linear,
            t30.clone(),
            vec![Vec3::new(0.0, 0.3, 0.0); 31],
        )
        .unwrap(),
    ];
    let rotations = vec![
        Track::new(
            0,
            Interpolation::Linear,
            t30.clone(),
            (0..31)
                .map(|k| Quat::from_rotation_y(3.0 * wave(k, 0.1)))
                .collect(),
        )
        .unwrap(),
        Track::new(
            1,
            Interpolation::Step,
            times(11, 0.1),
            (0..11)
                .map(|k| Quat::from_euler(glam::EulerRot::XYZ, wave(k, 0.7), 0.2, -0.4))
                .collect(),
        )
        .unwrap(),
        Track::new(
            2,
            Interpolation::Linear,
            t30.clone(),
            (0..31)
                .map(|k| Quat::from_rotation_z(1.5 * wave(k, 0.3)))
                .collect(),
        )
        .unwrap(),
    ];
    let scales = vec![Track::new(
        2,
        Interpolation::Linear,
        t30,
        (0..31)
            .map(|k| Vec3::new(1.0 + 0.5 * wave(k, 0.25), 1.0, 0.7))
            .collect(),
    )
    .unwrap()];
    let clip = Clip::new("awkward", 4, translations, rotations, scales).unwrap();
    (skeleton, clip)
}

#[test]
fn awkward_clip_late_start_constant_and_scale_tracks() {
    let (skeleton, clip) = awkward();
    let options = CompressOptions::METRES;
    let c = CompressedClip::new(&clip, &skeleton, options).unwrap();
    assert_eq!((c.start(), c.end()), (clip.start(), clip.end()));
    assert_eq!(c.sample_count(), 31);
    assert!((c.sample_rate() - 30.0).abs() < 1e-3);
    // One constant translation; the root's T and R, joint 1's R, joint 2's R and S vary.
    assert_eq!(c.track_counts(), (1, 5));
    let times = sample_times(&c);
    let worst = shell_error(&skeleton, &clip, &c, &times, options.shell_distance);
    assert!(worst <= options.precision, "error {worst}");
    // Before the start it holds the first sample, after the end the last; NaN is the start.
    let rest = skeleton.rest_pose();
    for (outside, inside) in [(0.0, 2.0), (-5.0, 2.0), (f32::NAN, 2.0), (9.0, 3.0)] {
        assert_eq!(
            c.sample_pose(rest, outside).unwrap(),
            c.sample_pose(rest, inside).unwrap()
        );
    }
    // Components without a track keep what the caller passed.
    let marker = Transform::from_translation(Vec3::splat(7.0));
    let mut pose = vec![marker; 4];
    c.sample(2.5, &mut pose).unwrap();
    assert_eq!(pose[3], marker);
    assert_eq!(pose[0].scale, marker.scale);
    assert_ne!(pose[2].scale, marker.scale);
    // A pose too short for the clip is refused.
    assert!(c.sample(2.5, &mut pose[..2]).is_err());
}

/// Constant tracks at the identity are dropped (a bit each) and sampling writes the identity
/// there, whatever the output held; a constant track at another value, or at the rest pose,
/// is kept; the other tracks sample as before.
#[test]
fn default_tracks_are_dropped_and_written_as_the_identity() {
    let (skeleton, clip) = awkward();
    let n = 31;
    let t30: Vec<f32> = (0..n).map(|k| 2.0 + k as f32 / 30.0).collect();
    let constant_track = |joint: u32, v: Vec3| {
        Track::new(joint, Interpolation::Linear, t30.clone(), vec![v; n]).unwrap()
    };
    // The awkward clip plus: joint 3's rotation at -identity (the same rotation as its rest),
    // and scales of 1 on joints 0, 1 and 3; joint 3's stays 1 to within the constant-track hair
    // (one sample at 1 - 6e-8) in a second clip.
    let mut rotations = clip.rotations().to_vec();
    rotations.push(
        Track::new(
            3,
            Interpolation::Linear,
            t30.clone(),
            vec![-Quat::IDENTITY; n],
        )
        .unwrap(),
    );
    let mut scales = clip.scales().to_vec();
    for j in [0, 1, 3] {
        scales.push(constant_track(j, Vec3::ONE));
    }
    let translations = clip.translations().to_vec();
    let mut near = scales.clone();
    let mut ones = vec![Vec3::ONE; n];
    ones[3].x = 1.0 - 6e-8;
    *near.last_mut().unwrap() = Track::new(3, Interpolation::Linear, t30.clone(), ones).unwrap();
    let near = Clip::new("near", 4, translations.clone(), rotations.clone(), near).unwrap();
    let with = Clip::new("with defaults", 4, translations, rotations, scales).unwrap();
    let options = CompressOptions::METRES;
    let plain = CompressedClip::new(&clip, &skeleton, options).unwrap();
    let c = CompressedClip::new(&with, &skeleton, options).unwrap();
    assert_eq!(c.default_track_count(), 4);
    assert_eq!(plain.default_track_count(), 0);
    let near = CompressedClip::new(&near, &skeleton, options).unwrap();
    assert_eq!(near.default_track_count(), 4);
    // Joint 1's translation, at its rest value (0, 0.3, 0), is a kept constant.
    assert_eq!(c.track_counts(), plain.track_counts());
    // Four tracks cost one 8-byte word of bits (and the vector itself) more than none.
    assert_eq!(c.byte_size(), plain.byte_size() + 8);
    let times = sample_times(&c);
    assert!(shell_error(&skeleton, &with, &c, &times, options.shell_distance) <= options.precision);
    let marker = Transform {
        translation: Vec3::splat(7.0),
        rotation: Quat::from_rotation_x(1.0),
        scale: Vec3::splat(2.0),
    };
    for t in [2.0, 2.013, 2.5, 3.0, 9.0] {
        let mut a = vec![marker; 4];
        let mut b = vec![marker; 4];
        plain.sample(t, &mut a).unwrap();
        c.sample(t, &mut b).unwrap();
        let mut r = vec![marker; 4];
        c.sample_reference(t, &mut r).unwrap();
        assert_eq!(pose_bits(&b), pose_bits(&r), "t = {t}");
        let mut m = vec![marker; 4];
        near.sample(t, &mut m).unwrap();
        assert_eq!(m[3].scale, Vec3::ONE, "t = {t}");
        // The tracks both clips have: the same bits (joints 0 and 1 have no scale track in
        // the plain clip: the marker's there, the identity in the other).
        let mut kept = b[..3].to_vec();
        kept[0].scale = marker.scale;
        kept[1].scale = marker.scale;
        assert_eq!(pose_bits(&a[..3]), pose_bits(&kept), "t = {t}");
        assert_eq!(b[0].scale, Vec3::ONE);
        assert_eq!(b[1].scale, Vec3::ONE);
        // Joint 3: rotation and scale written as the identity (bit for bit: +0.0, w = +1),
        // its translation (no track) left as the caller's.
        let expect = Transform {
            translation: marker.translation,
            ..Transform::IDENTITY
        };
        assert_eq!(pose_bits(&b[3..]), pose_bits(&[expect]), "t = {t}");
        assert_eq!(a[3], marker);
    }
}

#[test]
fn round_trip_and_determinism() {
    let (skeleton, clip) = awkward();
    // A bound too tight for any quantisation keeps every value exact: at the samples, the
    // compressed clip gives the original's values bit for bit.
    let exact = CompressOptions {
        precision: 1e-12,
        ..CompressOptions::METRES
    };
    let c = CompressedClip::new(&clip, &skeleton, exact).unwrap();
    let rest = skeleton.rest_pose();
    for &t in &sample_times(&c) {
        let (a, b) = (
            clip.sample_pose(rest, t).unwrap(),
            c.sample_pose(rest, t).unwrap(),
        );
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.translation, y.translation, "t = {t}");
            assert_eq!(x.scale, y.scale, "t = {t}");
            assert!(
                x.rotation == y.rotation || x.rotation == -y.rotation,
                "t = {t}"
            );
        }
    }
    // The compressed clip resampled into a clip and compressed again stays within twice the
    // bound of the original, and takes no more room.
    let options = CompressOptions::METRES;
    let once = CompressedClip::new(&clip, &skeleton, options).unwrap();
    let times = sample_times(&once);
    let poses: Vec<Vec<Transform>> = times
        .iter()
        .map(|&t| once.sample_pose(rest, t).unwrap())
        .collect();
    let track = |j: usize, f: &dyn Fn(&Transform) -> Vec3| {
        Track::new(
            j as u32,
            Interpolation::Linear,
            times.clone(),
            poses.iter().map(|p| f(&p[j])).collect(),
        )
        .unwrap()
    };
    let again = Clip::new(
        "again",
        4,
        (0..3).map(|j| track(j, &|t| t.translation)).collect(),
        (0..3)
            .map(|j| {
                Track::new(
                    j as u32,
                    Interpolation::Linear,
                    times.clone(),
                    poses.iter().map(|p| p[j].rotation).collect(),
                )
                .unwrap()
            })
            .collect(),
        vec![track(2, &|t| t.scale)],
    )
    .unwrap();
    let twice = CompressedClip::new(&again, &skeleton, options).unwrap();
    let worst = shell_error(&skeleton, &clip, &twice, &times, options.shell_distance);
    assert!(worst <= 2.0 * options.precision, "error {worst}");
    // Deterministic: the same input gives the same bits.
    let other = CompressedClip::new(&clip, &skeleton, options).unwrap();
    assert_eq!(once.byte_size(), other.byte_size());
    for t in [2.0, 2.013, 2.5, 2.9999, 3.0] {
        assert_eq!(
            once.sample_pose(rest, t).unwrap(),
            other.sample_pose(rest, t).unwrap()
        );
    }
    // Refused options.
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        let o = CompressOptions {
            precision: bad,
            ..options
        };
        assert!(CompressedClip::new(&clip, &skeleton, o).is_err());
    }
}

/// Bits of every joint's transform, for exact comparison (`-0.0` differs from `0.0`).
fn pose_bits(pose: &[Transform]) -> Vec<u32> {
    pose.iter()
        .flat_map(|t| {
            t.rotation
                .to_array()
                .into_iter()
                .chain(t.translation.to_array())
                .chain(t.scale.to_array())
        })
        .map(f32::to_bits)
        .collect()
}

/// The lane decoder (`sample`, with AVX2 when the CPU has it, and `sample_portable`, the build's
/// own target) gives the scalar reference decoder's values to the bit: at every
/// sample, between samples, across segment ends and outside the clip, on real clips (a CMU
/// capture, KayKit_Knight's, Fox's) and on the awkward one.
#[test]
fn lane_decoder_matches_the_reference_decoder_bit_for_bit() {
    let mut cases: Vec<(Skeleton, Clip, CompressOptions)> = Vec::new();
    let (skeleton, clip) = awkward();
    cases.push((skeleton.clone(), clip.clone(), CompressOptions::METRES));
    // Exact values (every track stored as f32) and a loose bound (0-bit tracks) too.
    for precision in [1e-12, 1e-2] {
        let o = CompressOptions {
            precision,
            ..CompressOptions::METRES
        };
        cases.push((skeleton.clone(), clip.clone(), o));
    }
    for (relative, scale) in [
        ("bvh/cmu_16_15_walk.bvh", CMU_METRES),
        ("gltf/KayKit_Knight.glb", 1.0),
        ("gltf/Fox.glb", 1.0),
    ] {
        let Some(path) = common::data_file(relative) else {
            return;
        };
        let asset = load(
            &path,
            &LoadOptions {
                bvh_scale: scale,
                ..Default::default()
            },
        )
        .unwrap();
        let o = if relative.starts_with("bvh") {
            CompressOptions::METRES
        } else {
            CompressOptions::for_units(1.0)
        };
        for clip in asset.clips.iter().take(6) {
            cases.push((asset.skeleton.clone(), clip.clone(), o));
        }
    }
    let mut checked = 0usize;
    for (skeleton, clip, options) in &cases {
        let c = CompressedClip::new(clip, skeleton, *options).unwrap();
        let times = sample_times(&c);
        let mut probe: Vec<f32> = times.clone();
        for w in times.windows(2) {
            for u in [0.001, 0.25, 0.5, 0.999] {
                probe.push(w[0] + (w[1] - w[0]) * u);
            }
        }
        probe.extend([c.start() - 1.0, c.end() + 1.0, f32::NAN]);
        let rest = skeleton.rest_pose();
        let (mut fast, mut portable, mut reference) = (rest.to_vec(), rest.to_vec(), rest.to_vec());
        for &t in &probe {
            c.sample(t, &mut fast).unwrap();
            c.sample_portable(t, &mut portable).unwrap();
            c.sample_reference(t, &mut reference).unwrap();
            let expected = pose_bits(&reference);
            assert_eq!(
                pose_bits(&fast),
                expected,
                "clip '{}' at t = {t}",
                clip.name
            );
            assert_eq!(
                pose_bits(&portable),
                expected,
                "clip '{}' at t = {t} (portable)",
                clip.name
            );
            checked += 1;
        }
    }
    eprintln!(
        "lane decoder = reference decoder on {checked} poses of {} clips",
        cases.len()
    );
}

/// Probe, not a check: whole-pose sampling time of the lane decoder and of the scalar reference
/// decoder (60 Hz forward playback, wrapping) on a CMU capture and KayKit_Knight's clips.
/// `cargo test --release -p rigkit --test integration compressed_clips::decoder_speed -- --ignored --nocapture`
#[test]
#[ignore = "timing probe"]
fn decoder_speed() {
    for (relative, scale) in [
        ("bvh/cmu_16_15_walk.bvh", CMU_METRES),
        ("gltf/KayKit_Knight.glb", 1.0),
    ] {
        let Some(path) = common::data_file(relative) else {
            return;
        };
        let asset = load(
            &path,
            &LoadOptions {
                bvh_scale: scale,
                ..Default::default()
            },
        )
        .unwrap();
        let o = if relative.starts_with("bvh") {
            CompressOptions::METRES
        } else {
            CompressOptions::for_units(1.0)
        };
        let clips: Vec<CompressedClip> = asset
            .clips
            .iter()
            .map(|c| CompressedClip::new(c, &asset.skeleton, o).unwrap())
            .collect();
        let mut pose = asset.skeleton.rest_pose().to_vec();
        let mut time = |reference: bool| {
            let calls = 20_000usize;
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let start = std::time::Instant::now();
                for c in &clips {
                    let mut t = c.start();
                    for _ in 0..calls / clips.len() {
                        if reference {
                            c.sample_reference(t, &mut pose).unwrap();
                        } else {
                            c.sample(t, &mut pose).unwrap();
                        }
                        std::hint::black_box(&pose);
                        t += 1.0 / 60.0;
                        if t > c.end() {
                            t = c.start();
                        }
                    }
                }
                let per = start.elapsed().as_secs_f64() * 1e9
                    / (calls / clips.len() * clips.len()) as f64;
                best = best.min(per);
            }
            best
        };
        let (lanes, reference) = (time(false), time(true));
        let lanes = lanes.min(time(false));
        eprintln!(
            "{relative}: {} clips, {} joints: lanes {lanes:.0} ns/pose, reference {reference:.0} ns/pose ({:.2}x)",
            clips.len(),
            asset.skeleton.len(),
            reference / lanes
        );
    }
}
