//! Load time of a real glTF file (KayKit_Knight.glb: 3.6 MB, 15 primitives, 76 clips) with
//! rigkit's loader, against an anchor measured in the same run: the `gltf` crate parsing the same
//! bytes and reading the same accessors with its own (unchecked) readers.
//!
//! `cargo bench -p rigkit-bench --bench gltf_load` (set RIGKIT_DATA if the data is not in ../shared/data).

use rigkit_bench::data as common;

use rigkit_bench::timer::median;

use criterion::{black_box, Criterion};

/// The anchor: the same data decoded into vectors through the `gltf` crate's readers (which
/// check no ranges and build no skeleton, skins or tracks).
fn gltf_crate_read(bytes: &[u8]) -> usize {
    use gltf::animation::util::ReadOutputs;
    fn len<T>(i: impl Iterator<Item = T>) -> usize {
        i.collect::<Vec<T>>().len()
    }
    let g = gltf::Gltf::from_slice(bytes).expect("anchor parse");
    let buffers = gltf::import_buffers(&g.document, None, g.blob.clone()).expect("anchor buffers");
    let get = |b: gltf::Buffer| buffers.get(b.index()).map(|d| &d.0[..]);
    let mut n = 0;
    for mesh in g.document.meshes() {
        for p in mesh.primitives() {
            let r = p.reader(get);
            n += r.read_positions().map_or(0, len);
            n += r.read_normals().map_or(0, len);
            n += r.read_indices().map_or(0, |i| len(i.into_u32()));
            n += r.read_joints(0).map_or(0, |i| len(i.into_u16()));
            n += r.read_weights(0).map_or(0, |i| len(i.into_f32()));
        }
    }
    for skin in g.document.skins() {
        n += skin.reader(get).read_inverse_bind_matrices().map_or(0, len);
    }
    for anim in g.document.animations() {
        for c in anim.channels() {
            let r = c.reader(get);
            n += r.read_inputs().map_or(0, len);
            n += r.read_outputs().map_or(0, |o| match o {
                ReadOutputs::Translations(i) => len(i),
                ReadOutputs::Rotations(i) => len(i.into_f32()),
                ReadOutputs::Scales(i) => len(i),
                ReadOutputs::MorphTargetWeights(i) => len(i.into_f32()),
            });
        }
    }
    n
}

fn main() {
    let Some(path) = common::data_file("gltf/KayKit_Knight.glb") else {
        eprintln!("SKIP: KayKit_Knight.glb not found (set RIGKIT_DATA)");
        return;
    };
    let bytes = std::fs::read(&path).expect("read");
    let mut ours = || {
        black_box(rigkit::io::gltf::load_slice(&bytes, "KayKit_Knight.glb", None).expect("load"));
    };
    let mut anchor = || {
        black_box(gltf_crate_read(&bytes));
    };
    ours();
    anchor();
    let (a, b) = (median(&mut ours, 31), median(&mut anchor, 31));
    let from_disk = median(
        &mut || drop(black_box(rigkit::io::gltf::load(&path).expect("load"))),
        31,
    );
    println!(
        "KayKit_Knight.glb ({} bytes): rigkit load_slice median {:.2} ms, load (from disk) {:.2} ms; \
         gltf crate parse + read same accessors {:.2} ms; ratio rigkit/gltf-crate {:.2}",
        bytes.len(),
        a.as_secs_f64() * 1e3,
        from_disk.as_secs_f64() * 1e3,
        b.as_secs_f64() * 1e3,
        a.as_secs_f64() / b.as_secs_f64()
    );
    let mut c = Criterion::default().sample_size(20).configure_from_args();
    c.bench_function("gltf_load/rigkit KayKit_Knight", |bch| bch.iter(&mut ours));
    c.bench_function("gltf_load/gltf crate anchor KayKit_Knight", |bch| {
        bch.iter(&mut anchor)
    });
    c.final_summary();
}
