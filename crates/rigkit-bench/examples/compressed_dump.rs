//! Samples every clip of `rigkit bench clip` (the CMU captures and KayKit_Knight's clips),
//! compressed at ACL's bound, at every sample and half-way between, into poses that start as
//! the rest pose, and writes the bits to a file; given a file written by another build,
//! compares instead. Made to check a change of the compressed format against the build before
//! it: every component must be the same bits, or, where the new build drops a default track,
//! the identity's value within the constant-track hair of the old one.
//!
//! `cargo run --release -p rigkit-bench --example compressed_dump -- write FILE`
//! `cargo run --release -p rigkit-bench --example compressed_dump -- compare FILE`

use rigkit::anim::CompressedClip;
use rigkit_bench::acl::{clip_cases, sample_time, OPTIONS};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let (mode, file) = match &args[..] {
        [_, m, f] if m == "write" || m == "compare" => (m.as_str(), f.as_str()),
        _ => {
            eprintln!("usage: compressed_dump write|compare FILE");
            std::process::exit(2);
        }
    };
    let data = std::env::var_os("RIGKIT_DATA")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| "../shared/data".into());
    let cases = clip_cases(&data).expect("clips");
    let mut bits: Vec<u32> = Vec::new();
    let mut bytes = 0usize;
    // Per joint-sample written, its clip.
    let mut clip_of: Vec<usize> = Vec::new();
    for (ci, case) in cases.iter().enumerate() {
        let c = CompressedClip::new(&case.clip, &case.skeleton, OPTIONS).expect("compress");
        bytes += c.byte_size();
        let rest = case.skeleton.rest_pose();
        let n = c.sample_count();
        for s in 0..n {
            let times = [
                sample_time(&c, s),
                0.5 * (sample_time(&c, s) + sample_time(&c, (s + 1).min(n - 1))),
            ];
            for t in times {
                let pose = c.sample_pose(rest, t).expect("sample");
                clip_of.extend(std::iter::repeat_n(ci, pose.len()));
                for p in &pose {
                    for x in p
                        .rotation
                        .to_array()
                        .into_iter()
                        .chain(p.translation.to_array())
                        .chain(p.scale.to_array())
                    {
                        bits.push(x.to_bits());
                    }
                }
            }
        }
    }
    println!(
        "{} clips, {} components, {bytes} bytes compressed",
        cases.len(),
        bits.len()
    );
    if mode == "write" {
        let raw: Vec<u8> = bits.iter().flat_map(|b| b.to_le_bytes()).collect();
        std::fs::write(file, raw).expect("write");
        return;
    }
    let old: Vec<u32> = std::fs::read(file)
        .expect("read")
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    assert_eq!(old.len(), bits.len(), "component counts differ");
    let (mut same, mut to_identity, mut worst) = (0usize, 0usize, 0.0f32);
    let mut other = 0usize;
    let mut clips_with_other = std::collections::BTreeSet::new();
    for (k, (&a, &b)) in old.iter().zip(&bits).enumerate() {
        if a == b {
            same += 1;
            continue;
        }
        let (a, b) = (f32::from_bits(a), f32::from_bits(b));
        // Component k % 10: rotation x y z w, translation x y z, scale x y z.
        let identity = match k % 10 {
            3 | 7..=9 => 1.0,
            _ => 0.0,
        };
        // A rotation at -identity comes back as +identity: compare magnitudes for w.
        let off = if k % 10 == 3 {
            (a.abs() - b).abs()
        } else {
            (a - b).abs()
        };
        if b == identity && off <= 1e-7 {
            to_identity += 1;
            worst = worst.max(off);
        } else {
            other += 1;
            clips_with_other.insert(clip_of[k / 10]);
        }
    }
    if other > 0 {
        println!("OTHER DIFFERENCES: {other} components, clips {clips_with_other:?}");
    }
    println!(
        "same bits: {same}; written as the identity where the old build wrote a value within {worst:e} of it: {to_identity}"
    );
    assert_eq!(other, 0, "components differ other than at default tracks");
}
