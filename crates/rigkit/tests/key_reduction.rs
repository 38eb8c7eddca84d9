//! Key reduction on every shared BVH capture (issue 5: ≥5× fewer keys at 1 mm maximum
//! joint-position error). The error is measured here independently of the reducer: both clips
//! sampled by the ordinary sampler at every original frame, FK, the largest distance between the
//! two positions of any joint (End Sites included), in metres.

mod common;

use std::time::Instant;

use glam::{Affine3A, Quat, Vec3, Vec4};
use rigkit::anim::{key_count, reduce, Clip, Fit, Interpolation, Keyable, Track};
use rigkit::io::{load, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::Skeleton;

/// CMU's length unit, 1/0.45 inch (0.056444 m), as docs/bench/layers.md states.
const CMU_METRES: f32 = 0.0254 / 0.45;

/// Largest joint-position distance between the two clips over `times`, by FK.
fn max_distance(skeleton: &Skeleton, a: &Clip, b: &Clip, times: &[f32]) -> f32 {
    let mut ma = vec![Affine3A::IDENTITY; skeleton.len()];
    let mut mb = ma.clone();
    let mut worst = 0.0f32;
    for &t in times {
        local_to_model(
            skeleton,
            &a.sample_pose(skeleton.rest_pose(), t).unwrap(),
            &mut ma,
        )
        .unwrap();
        local_to_model(
            skeleton,
            &b.sample_pose(skeleton.rest_pose(), t).unwrap(),
            &mut mb,
        )
        .unwrap();
        for (x, y) in ma.iter().zip(&mb) {
            worst = worst.max(x.translation.distance(y.translation));
        }
    }
    worst
}

/// The unreduced clip with every key kept, joined by Catmull-Rom cubics (central-difference
/// tangents) instead of linearly: how far two reasonable readings of the same keys disagree
/// between frames, the scale for the reduced clip's error there.
fn catmull_rom(clip: &Clip, joints: usize) -> Clip {
    fn cubic<T: Keyable>(
        t: &Track<T>,
        sub: impl Fn(T, T, f32) -> T,
        align: impl Fn(T, T) -> T,
    ) -> Track<T> {
        let n = t.times.len();
        let mut v = t.values.clone();
        for k in 1..n {
            v[k] = align(v[k - 1], v[k]);
        }
        let mut out = Vec::with_capacity(3 * n);
        for k in 0..n {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
            let m = sub(
                v[b],
                v[a],
                1.0 / (t.times[b] - t.times[a]).max(f32::MIN_POSITIVE),
            );
            out.extend([m, v[k], m]);
        }
        Track::new(t.joint, Interpolation::CubicSpline, t.times.clone(), out).unwrap()
    }
    let vec = |t: &Track<Vec3>| cubic(t, |b, a, s| (b - a) * s, |_, v| v);
    let quat = |t: &Track<Quat>| {
        cubic(
            t,
            |b, a, s| Quat::from_vec4((Vec4::from(b) - Vec4::from(a)) * s),
            |p, v| if p.dot(v) < 0.0 { -v } else { v },
        )
    };
    Clip::new(
        "catmull-rom",
        joints,
        clip.translations().iter().map(vec).collect(),
        clip.rotations().iter().map(quat).collect(),
        clip.scales().iter().map(vec).collect(),
    )
    .unwrap()
}

#[test]
fn five_times_fewer_keys_at_one_millimetre_on_every_shared_bvh() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let mut files: Vec<_> = std::fs::read_dir(dir.join("bvh"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "bvh"))
        .collect();
    files.sort();
    assert!(
        files.len() >= 8,
        "the shared data has at least eight BVH files"
    );
    println!("file: keys before -> after (ratio), values after (ratio), max error at frames, between frames; linear fit; time");
    for path in &files {
        let name = path.file_stem().unwrap().to_string_lossy();
        let asset = load(
            path,
            &LoadOptions {
                bvh_scale: CMU_METRES,
                ..Default::default()
            },
        )
        .unwrap();
        let (skeleton, clip) = (&asset.skeleton, &asset.clips[0]);
        // Every original frame: the BVH keys every channel at every frame.
        let frames = clip.rotations()[0].times.clone();
        let between: Vec<f32> = frames.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let start = Instant::now();
        let r = reduce(skeleton, clip, 1e-3, 0.0, Fit::Hermite).unwrap();
        let seconds = start.elapsed().as_secs_f32();
        let linear = reduce(skeleton, clip, 1e-3, 0.0, Fit::Linear).unwrap();
        let before = key_count(clip);
        assert_eq!(before, frames.len() * clip.track_count());
        assert_eq!(r.keys_after, key_count(&r.clip));
        let at_frames = max_distance(skeleton, clip, &r.clip, &frames);
        let off_frames = max_distance(skeleton, clip, &r.clip, &between);
        let linear_error = max_distance(skeleton, clip, &linear.clip, &frames);
        let ambiguity = max_distance(skeleton, clip, &catmull_rom(clip, skeleton.len()), &between);
        let ratio = before as f32 / r.keys_after as f32;
        println!(
            "{name}: {before} -> {} keys ({ratio:.2}x), {} values ({:.2}x), {:.3} mm at frames, {:.3} mm between (all keys as Catmull-Rom: {:.3} mm); linear {} keys ({:.2}x, {:.3} mm); {:.2} s",
            r.keys_after,
            r.values_after,
            before as f32 / r.values_after as f32,
            at_frames * 1e3,
            off_frames * 1e3,
            ambiguity * 1e3,
            linear.keys_after,
            before as f32 / linear.keys_after as f32,
            linear_error * 1e3,
            seconds
        );
        assert!(
            at_frames <= 1e-3 && linear_error <= 1e-3,
            "{name}: {at_frames} m, linear {linear_error} m"
        );
        assert!(ratio >= 5.0, "{name}: only {ratio:.2}x fewer keys");
        // Three values per cubic key: the stored values shrink too, not only the key count.
        assert!(r.values_after < before, "{name}");
    }
}

/// The reduced clip is an ordinary clip: cubic-spline tracks that glTF stores as CUBICSPLINE
/// samplers. Written to .glb and read back, it plays the same joint positions (and stays within
/// the tolerance of the capture).
#[test]
fn reduced_clip_round_trips_through_gltf() {
    let Some(path) = common::data_file("bvh/cmu_131_01_start_walk_stop.bvh") else {
        return;
    };
    let mut asset = load(
        &path,
        &LoadOptions {
            bvh_scale: CMU_METRES,
            ..Default::default()
        },
    )
    .unwrap();
    let original = asset.clips[0].clone();
    let r = reduce(&asset.skeleton, &original, 1e-3, 0.0, Fit::Hermite).unwrap();
    assert!(r
        .clip
        .rotations()
        .iter()
        .any(|t| t.interpolation == Interpolation::CubicSpline));
    asset.clips = vec![r.clip.clone()];
    let dir = std::env::temp_dir().join(format!("rigkit-reduce-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("reduced.glb");
    rigkit::io::save(&out, &asset, None, 1.0 / 120.0).unwrap();
    let back = load(&out, &LoadOptions::default()).unwrap();
    let clip = &back.clips[0];
    assert_eq!(key_count(clip), r.keys_after);
    let frames = original.rotations()[0].times.clone();
    // Same joint order after the round trip (glTF keeps the skeleton's nodes).
    assert_eq!(back.skeleton.names(), asset.skeleton.names());
    assert!(max_distance(&asset.skeleton, &r.clip, clip, &frames) < 1e-5);
    assert!(max_distance(&asset.skeleton, &original, clip, &frames) <= 1e-3 + 1e-5);
    std::fs::remove_dir_all(&dir).ok();
}
