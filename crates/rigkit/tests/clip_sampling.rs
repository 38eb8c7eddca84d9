//! `Clip::sample` (packed playback layout, shared key search, SIMD lanes, series slerp) against a
//! plain reference sampler written here in f64: per track a binary search for the key, then
//! step, lerp, textbook slerp (`acos`, `sin`) or glTF's cubic Hermite. Every clip of every glTF
//! and BVH file in the data folder, played forward at 60 Hz, backwards, at random times, exactly
//! on keys and outside the clip's range; plus synthetic clips with every interpolation, keys
//! far apart, irregular and shared times.

mod common;

use glam::{DQuat, DVec3, DVec4, Quat, Vec3};
use rigkit::anim::{Clip, Interpolation, SamplingCache, Track};
use rigkit::io::{load, LoadOptions};
use rigkit::Transform;

/// Key `k` and fraction `u` at `t`, holding the ends (the clip's documented behaviour).
fn find(times: &[f32], t: f32) -> (usize, usize, f64, f64) {
    let last = times.len() - 1;
    if last == 0 || t <= times[0] {
        return (0, 0, 0.0, 0.0);
    }
    if t >= times[last] {
        return (last, last, 0.0, 0.0);
    }
    let k = times.partition_point(|&x| x <= t) - 1;
    let dt = times[k + 1] as f64 - times[k] as f64;
    (k, k + 1, (t as f64 - times[k] as f64) / dt, dt)
}

fn hermite(u: f64, dt: f64) -> [f64; 4] {
    let (u2, u3) = (u * u, u * u * u);
    [
        2.0 * u3 - 3.0 * u2 + 1.0,
        (u3 - 2.0 * u2 + u) * dt,
        -2.0 * u3 + 3.0 * u2,
        (u3 - u2) * dt,
    ]
}

fn ref_vec3(tr: &Track<Vec3>, t: f32) -> DVec3 {
    let (k0, k1, u, dt) = find(&tr.times, t);
    let v = |i: usize| tr.values[i].as_dvec3();
    match tr.interpolation {
        Interpolation::Step => v(k0),
        Interpolation::Linear => v(k0) * (1.0 - u) + v(k1) * u,
        Interpolation::CubicSpline => {
            let h = hermite(u, dt);
            v(3 * k0 + 1) * h[0] + v(3 * k0 + 2) * h[1] + v(3 * k1 + 1) * h[2] + v(3 * k1) * h[3]
        }
    }
}

fn ref_quat(tr: &Track<Quat>, t: f32) -> DQuat {
    let (k0, k1, u, dt) = find(&tr.times, t);
    let v = |i: usize| DVec4::from(tr.values[i].as_dquat());
    let q = match tr.interpolation {
        Interpolation::Step => return tr.values[k0].as_dquat(),
        Interpolation::Linear => {
            let (a, mut b) = (v(k0), v(k1));
            let mut d = a.dot(b);
            if d < 0.0 {
                b = -b;
                d = -d;
            }
            let theta = d.min(1.0).acos();
            if theta < 1e-9 {
                a * (1.0 - u) + b * u
            } else {
                (a * ((1.0 - u) * theta).sin() + b * (u * theta).sin()) / theta.sin()
            }
        }
        Interpolation::CubicSpline => {
            let h = hermite(u, dt);
            v(3 * k0 + 1) * h[0] + v(3 * k0 + 2) * h[1] + v(3 * k1 + 1) * h[2] + v(3 * k1) * h[3]
        }
    };
    DQuat::from_vec4(q.normalize())
}

/// The reference pose: tracks applied in order over `rest`.
fn reference(clip: &Clip, rest: &[Transform], t: f32) -> Vec<(DVec3, DQuat, DVec3)> {
    let mut pose: Vec<_> = rest
        .iter()
        .map(|r| {
            (
                r.translation.as_dvec3(),
                r.rotation.as_dquat(),
                r.scale.as_dvec3(),
            )
        })
        .collect();
    for tr in clip.translations() {
        pose[tr.joint as usize].0 = ref_vec3(tr, t);
    }
    for tr in clip.rotations() {
        pose[tr.joint as usize].1 = ref_quat(tr, t);
    }
    for tr in clip.scales() {
        pose[tr.joint as usize].2 = ref_vec3(tr, t);
    }
    pose
}

/// Largest error of `got` against the reference, relative to each value's size (at least 1):
/// float precision is a few 1e-7.
fn error(got: &[Transform], want: &[(DVec3, DQuat, DVec3)]) -> f64 {
    let rel = |a: DVec3, b: DVec3| (a - b).abs().max_element() / b.abs().max_element().max(1.0);
    got.iter()
        .zip(want)
        .map(|(g, (t, q, s))| {
            let gq = DVec4::from(g.rotation.as_dquat());
            let wq = DVec4::from(*q);
            let dq = (gq - wq)
                .abs()
                .max_element()
                .min((gq + wq).abs().max_element());
            rel(g.translation.as_dvec3(), *t)
                .max(rel(g.scale.as_dvec3(), *s))
                .max(dq)
        })
        .fold(0.0, f64::max)
}

/// Samples `clip` at `times` in order with one cache and returns the worst error.
fn worst(clip: &Clip, rest: &[Transform], times: &[f32]) -> f64 {
    let mut cache = SamplingCache::new(clip);
    let mut pose = rest.to_vec();
    times
        .iter()
        .map(|&t| {
            clip.sample(t, &mut cache, &mut pose).unwrap();
            error(&pose, &reference(clip, rest, t))
        })
        .fold(0.0, f64::max)
}

/// Forward at 60 Hz (past the end and back to the start, as a loop plays), the same backwards,
/// pseudo-random times, every key time, and times outside the range.
fn test_times(clip: &Clip) -> Vec<f32> {
    let (s, e) = (clip.start(), clip.end());
    let d = (e - s).max(1e-3);
    let mut times: Vec<f32> = (0..=(d * 60.0) as usize + 2)
        .map(|i| s + i as f32 / 60.0)
        .collect();
    times.extend(times.clone().iter().rev());
    times.extend(times.clone().iter().map(|&t| clip.wrap_time(t + 0.37 * d)));
    let mut x = 0x9e37_79b9u32;
    for _ in 0..200 {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        times.push(s - 0.1 * d + 1.2 * d * (x as f32 / u32::MAX as f32));
    }
    let keys = clip
        .translations()
        .iter()
        .map(|t| &t.times)
        .chain(clip.rotations().iter().map(|t| &t.times));
    for k in keys.take(3) {
        times.extend(k.iter().step_by((k.len() / 50).max(1)));
    }
    times.extend([s - 1.0, e + 1.0, f32::NAN, s, e]);
    times.retain(|t| !t.is_nan());
    times
}

const FLOAT_PRECISION: f64 = 2e-6;

#[test]
fn every_real_clip_samples_as_the_reference() {
    let Some(dir) = common::data_dir() else {
        return;
    };
    let mut checked = 0;
    for sub in ["gltf", "bvh"] {
        let mut files: Vec<_> = std::fs::read_dir(dir.join(sub))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        files.sort();
        for path in files {
            let asset = load(&path, &LoadOptions::default()).unwrap();
            let rest = asset.skeleton.rest_pose();
            for clip in &asset.clips {
                let e = worst(clip, rest, &test_times(clip));
                println!(
                    "{}: '{}' ({} tracks) max error {e:.2e}",
                    path.display(),
                    clip.name,
                    clip.track_count()
                );
                assert!(
                    e <= FLOAT_PRECISION,
                    "{}: clip '{}' differs by {e}",
                    path.display(),
                    clip.name
                );
                checked += 1;
            }
        }
    }
    assert!(checked >= 10, "only {checked} clips found");
}

#[test]
fn every_interpolation_with_far_keys_irregular_and_shared_times() {
    let regular: Vec<f32> = (0..9).map(|k| 0.5 + k as f32 * 0.125).collect();
    let irregular = vec![0.0, 0.01, 0.3, 0.31, 0.9, 2.0];
    // Rotations 40°, 110°, 170° and 300° apart per key (the last takes the short arc the other way).
    let quats = |n: usize, step: f32, j: usize| -> Vec<Quat> {
        (0..n)
            .map(|k| {
                let axis = Vec3::new(1.0, j as f32, 0.5 * k as f32).normalize();
                let q = Quat::from_axis_angle(axis, k as f32 * step.to_radians());
                if (k + j).is_multiple_of(3) {
                    -q
                } else {
                    q
                }
            })
            .collect()
    };
    let vecs = |n: usize, j: usize| -> Vec<Vec3> {
        (0..n)
            .map(|k| {
                Vec3::new(
                    (k * k) as f32 * 0.3,
                    j as f32 - k as f32,
                    100.0 * (k as f32).sin(),
                )
            })
            .collect()
    };
    let cubic = |v: Vec<Vec3>| v.iter().flat_map(|&x| [x * 0.5, x, -x]).collect::<Vec<_>>();
    let cubic_q = |v: Vec<Quat>| -> Vec<Quat> {
        v.iter()
            .flat_map(|&q| {
                [
                    Quat::from_xyzw(0.1, -0.2, 0.3, 0.0),
                    q,
                    Quat::from_xyzw(-0.3, 0.1, 0.0, 0.2),
                ]
            })
            .collect()
    };
    let mut translations = Vec::new();
    let mut rotations = Vec::new();
    let mut scales = Vec::new();
    for j in 0..11u32 {
        let (times, n) = if j % 4 == 3 {
            (irregular.clone(), 6)
        } else {
            (regular.clone(), 9)
        };
        let step = [40.0, 110.0, 170.0, 300.0][j as usize % 4];
        let interp = [
            Interpolation::Linear,
            Interpolation::Step,
            Interpolation::CubicSpline,
        ][j as usize % 3];
        let (tv, rv, sv) = match interp {
            Interpolation::CubicSpline => (
                cubic(vecs(n, j as usize)),
                cubic_q(quats(n, step, j as usize)),
                cubic(vecs(n, 1)),
            ),
            _ => (vecs(n, j as usize), quats(n, step, j as usize), vecs(n, 1)),
        };
        translations.push(Track::new(j, interp, times.clone(), tv).unwrap());
        rotations.push(
            Track::new(
                j,
                Interpolation::Linear,
                times.clone(),
                quats(n, step, j as usize),
            )
            .unwrap(),
        );
        if j % 2 == 0 {
            rotations.push(Track::new(j + 1, interp, times.clone(), rv).unwrap());
        }
        scales.push(Track::new(j, interp, times.clone(), sv).unwrap());
    }
    // A one-key track, and a second translation track on joint 0: the later one wins.
    translations.push(Track::new(12, Interpolation::Linear, vec![0.7], vec![Vec3::X]).unwrap());
    translations.push(Track::new(0, Interpolation::Linear, irregular.clone(), vecs(6, 7)).unwrap());
    let clip = Clip::new("synthetic", 13, translations, rotations, scales).unwrap();
    let rest = vec![Transform::from_translation(Vec3::Y); 14];
    let mut times = test_times(&clip);
    times.extend(regular.iter().chain(&irregular));
    let e = worst(&clip, &rest, &times);
    assert!(e <= FLOAT_PRECISION, "max error {e}");
}

/// Key reduction leaves every track its own key times and mixes cubic and linear tracks.
#[test]
fn reduced_clips_sample_as_the_reference() {
    let Some(path) = common::data_file("bvh/cmu_01_01_jumps_turn_around.bvh") else {
        return;
    };
    let asset = load(
        &path,
        &LoadOptions {
            bvh_scale: 0.0254 / 0.45,
            ..Default::default()
        },
    )
    .unwrap();
    for fit in [rigkit::anim::Fit::Linear, rigkit::anim::Fit::Hermite] {
        let r = rigkit::anim::reduce(&asset.skeleton, &asset.clips[0], 1e-3, 0.0, fit).unwrap();
        let e = worst(&r.clip, asset.skeleton.rest_pose(), &test_times(&r.clip));
        assert!(e <= FLOAT_PRECISION, "{fit:?}: max error {e}");
    }
}
