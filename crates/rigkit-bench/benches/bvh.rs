//! BVH parse and write speed on cmu_01_01 (2 MB, 2752 frames x 96 channels).
//!
//! Anchor: splitting the same text on whitespace and parsing every number as f32 with the
//! standard library, the least any text BVH reader must do. Printed: MB/s and the ratio.
//! `cargo bench -p rigkit-bench --bench bvh`

use rigkit_bench::data as common;

use std::hint::black_box;

use criterion::Criterion;
use rigkit::io::bvh;

/// Sum of every number in the text, so the work cannot be optimised away.
fn baseline(text: &str) -> f32 {
    text.split_ascii_whitespace()
        .filter_map(|t| t.parse::<f32>().ok())
        .sum()
}

/// Median seconds of `runs` calls of `f`.
fn seconds(runs: usize, mut f: impl FnMut()) -> f64 {
    rigkit_bench::timer::median(&mut f, runs).as_secs_f64()
}

fn main() {
    let Some(path) = common::data_file("bvh/cmu_01_01_jumps_turn_around.bvh") else {
        return;
    };
    let text = std::fs::read_to_string(&path).unwrap();
    let asset = bvh::parse(&text, "cmu_01_01.bvh", 1.0).unwrap();
    let layout = asset.bvh.clone().unwrap();
    let write = || {
        let mut out = Vec::with_capacity(text.len());
        bvh::write(&asset.skeleton, asset.clips.first(), &layout, &mut out).unwrap();
        out
    };

    let mut c = Criterion::default().configure_from_args().sample_size(20);
    c.bench_function("bvh/parse cmu_01_01", |b| {
        b.iter(|| bvh::parse(black_box(&text), "x.bvh", 1.0).unwrap())
    });
    c.bench_function("bvh/baseline split+f32 cmu_01_01", |b| {
        b.iter(|| baseline(black_box(&text)))
    });
    c.bench_function("bvh/write cmu_01_01", |b| b.iter(write));
    c.final_summary();

    let mb = text.len() as f64 / 1e6;
    let parse = seconds(15, || {
        assert!(black_box(bvh::parse(black_box(&text), "x.bvh", 1.0)).is_ok())
    });
    let base = seconds(15, || {
        black_box(baseline(black_box(&text)));
    });
    let written = seconds(15, || drop(black_box(write())));
    println!(
        "bvh parse: {:.1} ms ({:.0} MB/s), baseline split+f32 {:.1} ms ({:.0} MB/s): parse/baseline = {:.2}",
        parse * 1e3,
        mb / parse,
        base * 1e3,
        mb / base,
        parse / base
    );
    println!(
        "bvh write: {:.1} ms ({:.0} MB/s of the original's size)",
        written * 1e3,
        mb / written
    );
}
