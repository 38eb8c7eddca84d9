//! Layer costs, issue 5: a 3-layer blend per joint, and a whole character per frame (sample 3
//! clips, blend, FK, skinning palette) on `rigkit_bench::LayersWorkload`'s 67-joint skeleton
//! (ozz-animation's sample character size; ozz measured on this machine: 7.0–7.6 µs per frame,
//! three.js r187: 94 µs), plus the KayKit Knight from the shared data when present.
//!
//! Each figure is printed beside the workload's plain scalar baseline timed in turns in the same
//! run: blending by successive textbook slerps (`out = slerp(out, layer, w / Σw)`), and for the
//! frame also a per-track binary search and slerp to sample.
//!
//! `cargo bench -p rigkit-bench --bench layers`

use rigkit_bench::data as common;

use std::cell::RefCell;
use std::time::Duration;

use criterion::Criterion;
use rigkit_bench::{targets, time_calls, LayersWorkload};

fn knight() -> Option<LayersWorkload> {
    let asset = rigkit::io::load(
        common::data_file("gltf/KayKit_Knight.glb")?,
        &Default::default(),
    )
    .ok()?;
    let clips = ["Walking_A", "Running_A", "Idle"]
        .iter()
        .map(|n| asset.clip(n).cloned())
        .collect::<Result<Vec<_>, _>>()
        .ok()?;
    LayersWorkload::with(asset.skeleton.clone(), clips, asset.skins.first()?.clone()).ok()
}

fn main() {
    let mut c = Criterion::default()
        .configure_from_args()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(30);
    let w = RefCell::new(LayersWorkload::new().expect("workload"));
    w.borrow_mut().run_frame().expect("frame");
    c.bench_function("blend 3 layers x 67 joints", |b| {
        b.iter(|| w.borrow_mut().run_blend().expect("blend"))
    });
    c.bench_function("baseline: successive slerps, 3 layers x 67 joints", |b| {
        b.iter(|| w.borrow_mut().run_blend_scalar())
    });
    c.bench_function("character frame, 67 joints", |b| {
        b.iter(|| w.borrow_mut().run_frame().expect("frame"))
    });
    c.bench_function(
        "baseline: character frame, plain sampling and blending",
        |b| b.iter(|| w.borrow_mut().run_frame_scalar().expect("frame")),
    );

    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "layers: load average {}",
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    let t = time_calls(
        101,
        Duration::from_millis(4),
        &mut [
            &mut || w.borrow_mut().run_blend().expect("blend"),
            &mut || w.borrow_mut().run_blend_scalar(),
            &mut || w.borrow_mut().run_frame().expect("frame"),
            &mut || w.borrow_mut().run_frame_scalar().expect("frame"),
        ],
    );
    let n = LayersWorkload::JOINTS as f64;
    let ns = |d: Duration| d.as_secs_f64() * 1e9;
    println!(
        "layers: 3-layer blend {:.2} ns/joint (best {:.2}), target <= {}; {:.2}x successive slerps ({:.2} ns/joint)",
        ns(t[0].median) / n,
        ns(t[0].min) / n,
        targets::BLEND_NS,
        ns(t[1].median) / ns(t[0].median),
        ns(t[1].median) / n
    );
    println!(
        "layers: 67-joint character frame (sample 3 clips, blend, FK, palette) {:.2} us (best {:.2}), target <= {}; {:.2}x the plain frame ({:.2} us) (ozz: rigkit bench core --ozz)",
        ns(t[2].median) / 1e3,
        ns(t[2].min) / 1e3,
        targets::FRAME_US,
        ns(t[3].median) / ns(t[2].median),
        ns(t[3].median) / 1e3,
    );
    if let Some(k) = knight() {
        let (nodes, joints) = (k.skeleton.len(), k.skin.len());
        let k = RefCell::new(k);
        let t = time_calls(
            101,
            Duration::from_millis(4),
            &mut [&mut || k.borrow_mut().run_frame().expect("frame")],
        );
        println!(
            "layers: KayKit Knight frame ({nodes} nodes, {joints}-joint palette, Walking_A/Running_A/Idle) {:.2} us (best {:.2})",
            ns(t[0].median) / 1e3,
            ns(t[0].min) / 1e3
        );
    }
}
