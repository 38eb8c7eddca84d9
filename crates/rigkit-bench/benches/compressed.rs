//! Compressed clips (`rigkit::anim::CompressedClip`, 0.01 cm at 3 cm) on a shared CMU capture:
//! compression, and sampling a whole pose forward at 60 Hz, beside the uncompressed clip's own
//! sampler on the same times (the anchor in this bench; ACL is timed by `rigkit bench clip
//! --acl`, docs/bench/acl.md). `cargo bench -p rigkit-bench --bench compressed`

use rigkit_bench::data as common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, SamplingMode};
use rigkit::anim::{CompressOptions, CompressedClip, SamplingCache};
use rigkit::io::{load, LoadOptions};

fn bench(c: &mut Criterion) {
    let Some(path) = common::data_file("bvh/cmu_16_15_walk.bvh") else {
        return;
    };
    let asset = load(
        &path,
        &LoadOptions {
            bvh_scale: rigkit_bench::acl::CMU_METRES,
            ..Default::default()
        },
    )
    .expect("load");
    let clip = &asset.clips[0];
    let skeleton = &asset.skeleton;
    let options = CompressOptions::METRES;
    let compressed = CompressedClip::new(clip, skeleton, options).expect("compress");
    let mut g = c.benchmark_group("compressed clip, cmu_16_15_walk");
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .measurement_time(Duration::from_secs(3));
    g.bench_function("compress", |b| {
        b.iter(|| CompressedClip::new(black_box(clip), skeleton, options).expect("compress"))
    });
    let mut pose = skeleton.rest_pose().to_vec();
    let mut t = compressed.start();
    g.bench_function("sample whole pose (compressed)", |b| {
        b.iter(|| {
            compressed.sample(black_box(t), &mut pose).expect("sample");
            t += 1.0 / 60.0;
            if t > compressed.end() {
                t = compressed.start();
            }
        })
    });
    let mut cache = SamplingCache::new(clip);
    let mut t = clip.start();
    g.bench_function("sample whole pose (uncompressed clip)", |b| {
        b.iter(|| {
            clip.sample(black_box(t), &mut cache, &mut pose)
                .expect("sample");
            t += 1.0 / 60.0;
            if t > clip.end() {
                t = clip.start();
            }
        })
    });
    g.finish();
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    bench(&mut c);
    c.final_summary();
}
