//! Key reduction speed (Hermite fit, 1 mm, joints only, as `tests/key_reduction.rs` runs it) on
//! two shared CMU captures.
//!
//! Anchor: one pass of the ordinary sampler and FK over every frame of the same clip, into
//! buffers allocated once. That pass is the unit of the reducer's verification (stage 2 measures
//! the whole reduced clip this way after every repair round), so the ratio reads as "reducing
//! costs this many passes over the clip". Printed per file: keys before and after, ms per
//! reduction, ms per pass and the ratio, medians of calls taking turns (fastest in brackets).
//! `cargo bench -p rigkit-bench --bench reduce`

use rigkit_bench::data as common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, SamplingMode};
use glam::{Affine3A, Vec3A};
use rigkit::anim::{key_count, reduce, Clip, Fit, SamplingCache};
use rigkit::io::{load, LoadOptions};
use rigkit::pose::local_to_model;
use rigkit::{Skeleton, Transform};
use rigkit_bench::time_calls;

/// CMU's length unit, 1/0.45 inch, so that the tolerance is 1 mm (docs/bench/reduce.md).
const CMU_METRES: f32 = 0.0254 / 0.45;
const TOLERANCE: f32 = 1e-3;
const FILES: [&str; 2] = ["cmu_09_01_run", "cmu_16_15_walk"];

/// One sampling + FK pass over `frames`; the sum of joint positions keeps it from being elided.
struct Pass<'a> {
    skeleton: &'a Skeleton,
    clip: &'a Clip,
    frames: &'a [f32],
    cache: SamplingCache,
    local: Vec<Transform>,
    model: Vec<Affine3A>,
}

impl<'a> Pass<'a> {
    fn new(skeleton: &'a Skeleton, clip: &'a Clip, frames: &'a [f32]) -> Self {
        Pass {
            skeleton,
            clip,
            frames,
            cache: SamplingCache::new(clip),
            local: skeleton.rest_pose().to_vec(),
            model: vec![Affine3A::IDENTITY; skeleton.len()],
        }
    }

    fn run(&mut self) -> Vec3A {
        let mut sum = Vec3A::ZERO;
        for &t in self.frames {
            self.local.copy_from_slice(self.skeleton.rest_pose());
            self.clip
                .sample(t, &mut self.cache, &mut self.local)
                .unwrap();
            local_to_model(self.skeleton, &self.local, &mut self.model).unwrap();
            sum += self.model.iter().map(|m| m.translation).sum::<Vec3A>();
        }
        sum
    }
}

fn main() {
    let Some(paths) = FILES
        .iter()
        .map(|f| common::data_file(&format!("bvh/{f}.bvh")))
        .collect::<Option<Vec<_>>>()
    else {
        return;
    };
    let options = LoadOptions {
        bvh_scale: CMU_METRES,
        ..Default::default()
    };
    let assets: Vec<_> = paths.iter().map(|p| load(p, &options).unwrap()).collect();

    let mut c = Criterion::default().configure_from_args();
    let mut g = c.benchmark_group("reduce");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .measurement_time(Duration::from_secs(4));
    for (name, asset) in FILES.iter().zip(&assets) {
        let (skeleton, clip) = (&asset.skeleton, &asset.clips[0]);
        let frames = clip.rotations()[0].times.clone();
        let mut pass = Pass::new(skeleton, clip, &frames);
        g.bench_function(format!("hermite 1mm {name}"), |b| {
            b.iter(|| reduce(skeleton, black_box(clip), TOLERANCE, 0.0, Fit::Hermite).unwrap())
        });
        g.bench_function(format!("sample+FK pass {name}"), |b| b.iter(|| pass.run()));
    }
    g.finish();
    c.final_summary();

    for (name, asset) in FILES.iter().zip(&assets) {
        let (skeleton, clip) = (&asset.skeleton, &asset.clips[0]);
        // The BVH keys every channel at every frame.
        let frames = clip.rotations()[0].times.clone();
        let mut pass = Pass::new(skeleton, clip, &frames);
        let mut after = 0;
        let t = time_calls(
            5,
            Duration::from_millis(20),
            &mut [
                &mut || {
                    after = black_box(reduce(skeleton, clip, TOLERANCE, 0.0, Fit::Hermite).unwrap())
                        .keys_after
                },
                &mut || {
                    black_box(pass.run());
                },
            ],
        );
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let before = key_count(clip);
        println!(
            "reduce {name}: {} frames x {} joints, keys {before} -> {after} ({:.2}x); \
             reduce {:.1} ms ({:.1}), sample+FK pass {:.3} ms ({:.3}): reduce = {:.0} passes",
            frames.len(),
            skeleton.len(),
            before as f64 / after as f64,
            ms(t[0].median),
            ms(t[0].min),
            ms(t[1].median),
            ms(t[1].min),
            t[0].median.as_secs_f64() / t[1].median.as_secs_f64(),
        );
    }
}
