//! Layer costs: a 3-layer blend per joint, and a whole character per frame (sample 3 clips,
//! blend, FK, skinning palette) on a 67-joint skeleton (ozz-animation's sample character size;
//! ozz measured on this machine: 7.0–7.6 µs per frame, three.js r187: 94 µs), plus the KayKit
//! Knight from the shared data when present.
//!
//! Each figure is printed beside a plain scalar baseline measured in the same run: blending by
//! successive slerps (`out = slerp(out, layer, w / Σw)`), as simple engines do it.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{Affine3A, Quat, Vec3};
use rigkit::anim::{
    blend, slerp, Clip, Interpolation, Layer, SamplingCache, Track, DEFAULT_THRESHOLD,
};
use rigkit::pose::local_to_model;
use rigkit::skin::{palette, Skin};
use rigkit::{JointDef, Skeleton, Transform};

const JOINTS: usize = 67;

/// A 67-joint binary tree (depth 7) with bones of 10 cm.
fn skeleton() -> Skeleton {
    let joints = (0..JOINTS).map(|i| JointDef {
        name: format!("j{i}"),
        parent: if i == 0 {
            None
        } else {
            Some((i - 1) / 2)
        },
        rest: Transform::from_translation_rotation(
            Vec3::new(0.0, 0.1, 0.0),
            Quat::from_rotation_z(0.05 * i as f32),
        ),
    });
    Skeleton::new(joints.collect()).expect("valid skeleton")
}

/// A 1 s clip keyed at 30 Hz on every joint: translation, rotation and scale.
fn clip(seed: f32) -> Clip {
    let times: Vec<f32> = (0..=30).map(|k| k as f32 / 30.0).collect();
    let tracks = |f: &dyn Fn(usize, f32) -> Vec3| {
        (0..JOINTS)
            .map(|j| {
                Track::new(
                    j as u32,
                    Interpolation::Linear,
                    times.clone(),
                    times.iter().map(|&t| f(j, t)).collect(),
                )
                .expect("track")
            })
            .collect::<Vec<_>>()
    };
    let rot = (0..JOINTS)
        .map(|j| {
            let v = times
                .iter()
                .map(|&t| {
                    Quat::from_euler(
                        glam::EulerRot::XYZ,
                        (t * 6.0 + seed + j as f32).sin(),
                        0.3 * t,
                        seed,
                    )
                })
                .collect();
            Track::new(j as u32, Interpolation::Linear, times.clone(), v).expect("track")
        })
        .collect();
    let tr = tracks(&|j, t| Vec3::new(0.0, 0.1 + 0.01 * (t * 5.0 + seed * j as f32).sin(), 0.0));
    let sc = tracks(&|_, t| Vec3::splat(1.0 + 0.01 * (t + seed).cos()));
    Clip::new(format!("clip{seed}"), JOINTS, tr, rot, sc).expect("clip")
}

/// The baseline: successive slerps and lerps, one layer after another.
fn blend_by_slerp(layers: &[(&[Transform], f32)], out: &mut [Transform]) {
    let mut total = 0.0;
    for (pose, w) in layers {
        total += w;
        let u = w / total;
        for (o, p) in out.iter_mut().zip(pose.iter()) {
            if u >= 1.0 {
                *o = *p;
            } else {
                o.translation = o.translation.lerp(p.translation, u);
                o.rotation = slerp(o.rotation, p.rotation, u);
                o.scale = o.scale.lerp(p.scale, u);
            }
        }
    }
}

/// Median of `runs` timings of `iters` calls, in ns per call; the fastest run goes to stdout too,
/// as the closest figure to an unloaded machine (this one is shared by many jobs).
fn median_ns(mut f: impl FnMut(), iters: u32, runs: usize) -> f64 {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let s = Instant::now();
            for _ in 0..iters {
                f();
            }
            s.elapsed().as_nanos() as f64 / iters as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    println!(
        "  (median {:.1} ns, fastest run {:.1} ns per call)",
        t[runs / 2],
        t[0]
    );
    t[runs / 2]
}

struct Character {
    skeleton: Skeleton,
    clips: Vec<Clip>,
    skin: Skin,
}

impl Character {
    #[allow(clippy::too_many_arguments)]
    fn frame(
        &self,
        t: f32,
        w: [f32; 3],
        baseline: bool,
        caches: &mut [SamplingCache],
        poses: &mut [Vec<Transform>],
        out: &mut [Transform],
        model: &mut [Affine3A],
        pal: &mut [Affine3A],
    ) {
        let rest = self.skeleton.rest_pose();
        for ((c, cache), pose) in self
            .clips
            .iter()
            .zip(caches.iter_mut())
            .zip(poses.iter_mut())
        {
            pose.copy_from_slice(rest);
            c.sample(c.wrap_time(t), cache, pose).expect("sample");
        }
        if baseline {
            blend_by_slerp(&[(&poses[0], w[0]), (&poses[1], w[1]), (&poses[2], w[2])], out);
        } else {
            let layers = [
                Layer::new(&poses[0], w[0]),
                Layer::new(&poses[1], w[1]),
                Layer::new(&poses[2], w[2]),
            ];
            blend(rest, &layers, DEFAULT_THRESHOLD, out).expect("blend");
        }
        local_to_model(&self.skeleton, out, model).expect("fk");
        palette(&self.skin, model, pal).expect("palette");
    }

    /// ns per frame, playing forward at 60 Hz.
    fn measure(&self, baseline: bool) -> f64 {
        let n = self.skeleton.len();
        let mut caches: Vec<SamplingCache> = self.clips.iter().map(SamplingCache::new).collect();
        let mut poses = vec![self.skeleton.rest_pose().to_vec(); 3];
        let (mut out, mut model, mut pal) = (
            vec![Transform::IDENTITY; n],
            vec![Affine3A::IDENTITY; n],
            vec![Affine3A::IDENTITY; self.skin.len()],
        );
        let mut t = 0.0f32;
        median_ns(
            || {
                t += 1.0 / 60.0;
                self.frame(
                    black_box(t),
                    [0.5, 0.3, 0.2],
                    baseline,
                    &mut caches,
                    &mut poses,
                    &mut out,
                    &mut model,
                    &mut pal,
                );
                black_box(&pal);
            },
            2000,
            31,
        )
    }
}

fn procedural() -> Character {
    let skeleton = skeleton();
    let clips = vec![clip(0.0), clip(1.0), clip(2.0)];
    let model = rigkit::pose::rest_model_pose(&skeleton);
    let skin = Skin::new(
        "all",
        (0..JOINTS as u32).collect(),
        model.iter().map(|m| m.inverse()).collect(),
        JOINTS,
    )
    .expect("skin");
    Character {
        skeleton,
        clips,
        skin,
    }
}

fn knight() -> Option<Character> {
    let dir = std::env::var_os("RIGKIT_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data")
        });
    let asset = rigkit::io::load(dir.join("gltf/KayKit_Knight.glb"), &Default::default()).ok()?;
    let clips = ["Walking_A", "Running_A", "Idle"]
        .iter()
        .map(|n| asset.clip(n).cloned())
        .collect::<Result<Vec<_>, _>>()
        .ok()?;
    Some(Character {
        skeleton: asset.skeleton.clone(),
        clips,
        skin: asset.skins.first()?.clone(),
    })
}

fn layers(c: &mut Criterion) {
    let ch = procedural();
    let rest = ch.skeleton.rest_pose().to_vec();
    let poses: Vec<Vec<Transform>> = ch
        .clips
        .iter()
        .map(|c| c.sample_pose(&rest, 0.37).expect("pose"))
        .collect();
    let mut out = vec![Transform::IDENTITY; JOINTS];
    let weights = [0.5, 0.3, 0.2];
    let layers = [
        Layer::new(&poses[0], weights[0]),
        Layer::new(&poses[1], weights[1]),
        Layer::new(&poses[2], weights[2]),
    ];
    c.bench_function("blend 3 layers x 67 joints", |b| {
        b.iter(|| {
            blend(
                black_box(&rest),
                black_box(&layers),
                DEFAULT_THRESHOLD,
                &mut out,
            )
        })
    });
    c.bench_function("baseline: successive slerps, 3 layers x 67 joints", |b| {
        b.iter(|| {
            blend_by_slerp(
                black_box(&[(&poses[0], 0.5), (&poses[1], 0.3), (&poses[2], 0.2)]),
                &mut out,
            )
        })
    });
    let fast = median_ns(
        || {
            blend(
                black_box(&rest),
                black_box(&layers),
                DEFAULT_THRESHOLD,
                &mut out,
            )
            .expect("blend")
        },
        20000,
        15,
    );
    let slow = median_ns(
        || {
            blend_by_slerp(
                black_box(&[(&poses[0], 0.5), (&poses[1], 0.3), (&poses[2], 0.2)]),
                &mut out,
            )
        },
        20000,
        15,
    );
    println!(
        "layers: 3-layer blend {:.2} ns/joint (target <= 10), successive-slerp baseline {:.2} ns/joint, ratio {:.2}x",
        fast / JOINTS as f64,
        slow / JOINTS as f64,
        slow / fast
    );
    {
        let mut caches: Vec<SamplingCache> = ch.clips.iter().map(SamplingCache::new).collect();
        let mut poses = vec![rest.clone(); 3];
        let mut t = 0.0f32;
        let sampling = median_ns(
            || {
                t += 1.0 / 60.0;
                for ((c, cache), pose) in
                    ch.clips.iter().zip(caches.iter_mut()).zip(poses.iter_mut())
                {
                    pose.copy_from_slice(&rest);
                    c.sample(c.wrap_time(black_box(t)), cache, pose)
                        .expect("sample");
                }
                black_box(&poses);
            },
            2000,
            31,
        );
        println!(
            "layers: of which sampling 3 clips x 67 joints x (T, R, S) {:.2} us",
            sampling / 1000.0
        );
    }
    let frame = ch.measure(false);
    let frame_baseline = ch.measure(true);
    println!(
        "layers: 67-joint character frame (sample 3 clips, blend, FK, palette) {:.2} us, with successive-slerp blending {:.2} us (ratio {:.2}x) (target <= 7; ozz-animation 7.0-7.6 us measured earlier here, ratio {:.2}x; three.js r187 94 us, ratio {:.1}x)",
        frame / 1000.0,
        frame_baseline / 1000.0,
        frame_baseline / frame,
        7.3e3 / frame,
        94e3 / frame
    );
    if let Some(k) = knight() {
        println!(
            "layers: KayKit Knight frame ({} nodes, {} skin joints, Walking_A/Running_A/Idle) {:.2} us",
            k.skeleton.len(),
            k.skin.len(),
            k.measure(false) / 1000.0
        );
    }
    c.bench_function("character frame, 67 joints", |b| {
        let n = ch.skeleton.len();
        let mut caches: Vec<SamplingCache> = ch.clips.iter().map(SamplingCache::new).collect();
        let mut poses = vec![rest.clone(); 3];
        let (mut out, mut model, mut pal) = (
            vec![Transform::IDENTITY; n],
            vec![Affine3A::IDENTITY; n],
            vec![Affine3A::IDENTITY; ch.skin.len()],
        );
        let mut t = 0.0f32;
        b.iter(|| {
            t += 1.0 / 60.0;
            ch.frame(
                t,
                [0.5, 0.3, 0.2],
                false,
                &mut caches,
                &mut poses,
                &mut out,
                &mut model,
                &mut pal,
            )
        })
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(30);
    targets = layers
}
criterion_main!(benches);
