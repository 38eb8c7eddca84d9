//! Load time of the 11-stack Quaternius humanoid (quaternius_male_casual_11stacks_fbx7400_binary.fbx,
//! 1.98 MB binary FBX 7.4) with rigkit's importer (`fbx::parse`: ufbx parse, unit/axis frame,
//! meshes and skin, all 11 stacks baked to clips), against an anchor measured in the same run:
//! ufbx's own parse of the same bytes with the same options (the floor of any ufbx-based
//! importer; no conversion, no baking). Blender's importer, the anchor, runs in
//! `rigkit bench fbx --blender PYTHON` (a process per turn, not a criterion loop).
//!
//! `cargo bench -p rigkit-bench --bench fbx_load` (set RIGKIT_DATA if the data is not in ../shared/data).

use rigkit_bench::data as common;

use rigkit_bench::timer::median;

use criterion::{black_box, Criterion};

fn main() {
    let Some(path) = common::data_file("fbx/quaternius_male_casual_11stacks_fbx7400_binary.fbx")
    else {
        return;
    };
    let bytes = std::fs::read(&path).expect("read");
    let options = rigkit::io::fbx::FbxOptions::default();
    let mut ours = || {
        black_box(rigkit::io::fbx::parse("quaternius.fbx", &bytes, &options).expect("load"));
    };
    let mut anchor = || {
        let opts = ufbx::LoadOpts {
            skip_mesh_parts: true,
            ignore_embedded: true,
            ..Default::default()
        };
        black_box(ufbx::load_memory(&bytes, opts).expect("ufbx load"));
    };
    ours();
    anchor();
    let (a, b) = (median(&mut ours, 21), median(&mut anchor, 21));
    println!(
        "quaternius 11 stacks ({} bytes): rigkit fbx::parse median {:.2} ms (issue bound 30 ms); \
         ufbx::load_memory alone {:.2} ms; ratio rigkit/anchor {:.2}",
        bytes.len(),
        a.as_secs_f64() * 1e3,
        b.as_secs_f64() * 1e3,
        a.as_secs_f64() / b.as_secs_f64()
    );
    let mut c = Criterion::default().sample_size(20).configure_from_args();
    c.bench_function("fbx_load/rigkit quaternius 11 stacks", |bch| {
        bch.iter(&mut ours)
    });
    c.bench_function("fbx_load/ufbx parse anchor quaternius", |bch| {
        bch.iter(&mut anchor)
    });
    c.final_summary();
}
