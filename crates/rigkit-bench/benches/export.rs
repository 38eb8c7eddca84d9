//! glTF export time of KayKit_Knight.glb (3.6 MB, 15 primitives, 76 clips) against its import in
//! the same run, and retarget time per frame (CMU 131_01 onto KayKit_Knight, 994 frames) against
//! sampling the source clip and running FK on it for every frame (the least any retargeter does).
//!
//! `cargo bench -p rigkit-bench --bench export` (set RIGKIT_DATA if the data is not in ../shared/data).

use rigkit_bench::data as common;

use rigkit_bench::timer::median;
use std::time::Duration;

use criterion::black_box;
use glam::Affine3A;
use rigkit::retarget::{retarget, JointMap, Options, Rig};

fn main() {
    let (Some(knight), Some(walk)) = (
        common::data_file("gltf/KayKit_Knight.glb"),
        common::data_file("bvh/cmu_131_01_start_walk_stop.bvh"),
    ) else {
        eprintln!("SKIP: data not found (set RIGKIT_DATA)");
        return;
    };
    let bytes = std::fs::read(&knight).expect("read");
    let asset = rigkit::io::gltf::load_slice(&bytes, "KayKit_Knight.glb", None).expect("load");
    let mut export = || drop(black_box(rigkit::io::gltf::to_glb(&asset).expect("export")));
    let mut import = || {
        drop(black_box(
            rigkit::io::gltf::load_slice(&bytes, "k", None).expect("load"),
        ))
    };
    export();
    let (e, i) = (median(&mut export, 21), median(&mut import, 21));
    println!(
        "export KayKit_Knight.glb to GLB: median {:.2} ms; import of the same file {:.2} ms; ratio export/import {:.2}",
        e.as_secs_f64() * 1e3,
        i.as_secs_f64() * 1e3,
        e.as_secs_f64() / i.as_secs_f64()
    );

    let source = rigkit::io::load(&walk, &Default::default()).expect("bvh");
    let clip = &source.clips[0];
    let frames = clip.rotations()[0].times.len();
    let (rs, rt_rig) = (
        Rig::of_asset(&source).expect("rig"),
        Rig::of_asset(&asset).expect("rig"),
    );
    let mut rt = || {
        drop(black_box(
            retarget(
                &rs,
                clip,
                &rt_rig,
                &JointMap::default(),
                &Options::default(),
            )
            .expect("retarget"),
        ))
    };
    let mut rt_no_ik = || {
        let o = Options {
            foot_ik: false,
            ..Options::default()
        };
        drop(black_box(
            retarget(&rs, clip, &rt_rig, &JointMap::default(), &o).expect("retarget"),
        ))
    };
    let mut fk = || {
        let mut pose = source.skeleton.rest_pose().to_vec();
        let mut world = vec![Affine3A::IDENTITY; source.skeleton.len()];
        let mut cache = rigkit::anim::SamplingCache::new(clip);
        for &t in &clip.rotations()[0].times {
            clip.sample(t, &mut cache, &mut pose).expect("sample");
            rigkit::pose::local_to_model(&source.skeleton, &pose, &mut world).expect("fk");
        }
        black_box(&world);
    };
    let (r, rn, f) = (
        median(&mut rt, 21),
        median(&mut rt_no_ik, 21),
        median(&mut fk, 21),
    );
    let per = |d: Duration| d.as_secs_f64() * 1e6 / frames as f64;
    println!(
        "retarget cmu_131_01 ({frames} frames) onto KayKit_Knight: {:.2} µs/frame with foot IK, {:.2} µs/frame without; \
         source sample + FK alone {:.2} µs/frame; ratios {:.1} and {:.1}",
        per(r),
        per(rn),
        per(f),
        r.as_secs_f64() / f.as_secs_f64(),
        rn.as_secs_f64() / f.as_secs_f64()
    );
}
