//! ACL 2.1.0 (the Animation Compression Library) as a same-run anchor for compressed clips: the
//! clips of `rigkit bench clip` resampled as [`rigkit::anim::CompressedClip`] samples them,
//! written to a file that `reference/acl/harness.cc` reads, and that harness run and its output
//! parsed. ACL itself never enters the project (`reference/acl/build.sh` builds the harness in
//! a temporary folder).
//!
//! The file is little-endian: the magic `RKACL001`, the clip count (`u32`), then per clip its
//! joint count and sample count (`u32`), sample rate (`f32`; 30 for a single sample), parents (`i32`, −1 for a root)
//! and, sample by sample and joint by joint, the local transform as T (3 `f32`, centimetres),
//! R (4, `x y z w`) and S (3): every joint, animated or not, as ACL takes whole transforms.

use std::path::{Path, PathBuf};
use std::time::Duration;

use glam::{Affine3A, Vec3};

use rigkit::anim::{Clip, CompressOptions, CompressedClip, SamplingCache};
use rigkit::error::{Error, Result};
use rigkit::io::{load, LoadOptions};
use rigkit::math::Transform;
use rigkit::pose::local_to_model;
use rigkit::skeleton::Skeleton;

use crate::harness;
use crate::timer::Timing;

/// CMU's length unit, 1/0.45 inch (0.056444 m).
pub const CMU_METRES: f32 = 0.0254 / 0.45;

/// The compression options of the comparison: ACL's defaults (0.01 cm at 3 cm), the clips
/// being loaded in metres.
pub const OPTIONS: CompressOptions = CompressOptions::METRES;

/// One clip of the comparison, in metres.
pub struct ClipCase {
    /// The file it comes from, relative to the data folder.
    pub file: String,
    /// The skeleton it animates.
    pub skeleton: Skeleton,
    /// The clip.
    pub clip: Clip,
}

/// The clips of the comparison: every BVH capture of `data/bvh` (CMU, scaled to metres) and
/// every clip of `data/gltf/KayKit_Knight.glb`.
pub fn clip_cases(data: &Path) -> Result<Vec<ClipCase>> {
    let dir = data.join("bvh");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .map_err(|e| Error::io(&dir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".bvh"))
        .collect();
    names.sort();
    let mut files: Vec<(String, f32)> = names
        .into_iter()
        .map(|n| (format!("bvh/{n}"), CMU_METRES))
        .collect();
    files.push(("gltf/KayKit_Knight.glb".into(), 1.0));
    let mut cases = Vec::new();
    for (file, scale) in files {
        let asset = load(
            data.join(&file),
            &LoadOptions {
                bvh_scale: scale,
                ..Default::default()
            },
        )?;
        for clip in asset.clips {
            cases.push(ClipCase {
                file: file.clone(),
                skeleton: asset.skeleton.clone(),
                clip,
            });
        }
    }
    Ok(cases)
}

/// Time of sample `s` of `c`, as [`CompressedClip::new`] places it.
pub fn sample_time(c: &CompressedClip, s: usize) -> f32 {
    if s == 0 {
        c.start()
    } else {
        c.start() + s as f32 / c.sample_rate()
    }
}

/// The original clip at every sample time of `c`, over the rest pose (samples × joints).
pub fn samples(case: &ClipCase, c: &CompressedClip) -> Result<Vec<Transform>> {
    let rest = case.skeleton.rest_pose();
    let mut out = Vec::with_capacity(c.sample_count() * rest.len());
    let mut cache = SamplingCache::new(&case.clip);
    let mut pose = rest.to_vec();
    for s in 0..c.sample_count() {
        pose.copy_from_slice(rest);
        case.clip.sample(sample_time(c, s), &mut cache, &mut pose)?;
        out.extend_from_slice(&pose);
    }
    Ok(out)
}

/// Largest distance, over every sample of `c` and every joint, between where the original and
/// the compressed clip put the points at `shell` on the joint's x, y and z axes (ACL's metric).
pub fn shell_error(case: &ClipCase, c: &CompressedClip, shell: f32) -> Result<f32> {
    let skeleton = &case.skeleton;
    let rest = skeleton.rest_pose();
    let raw = samples(case, c)?;
    let n = skeleton.len();
    let mut ma = vec![Affine3A::IDENTITY; n];
    let mut mb = ma.clone();
    let mut pose = rest.to_vec();
    let points = [Vec3::X * shell, Vec3::Y * shell, Vec3::Z * shell];
    let mut worst = 0.0f32;
    for s in 0..c.sample_count() {
        local_to_model(skeleton, &raw[s * n..(s + 1) * n], &mut ma)?;
        pose.copy_from_slice(rest);
        c.sample(sample_time(c, s), &mut pose)?;
        local_to_model(skeleton, &pose, &mut mb)?;
        for (a, b) in ma.iter().zip(&mb) {
            for p in points {
                worst = worst.max(a.transform_point3(p).distance(b.transform_point3(p)));
            }
        }
    }
    Ok(worst)
}

/// Writes the clips, resampled as their compressed forms are, to `path` (through a temporary
/// file, renamed when complete).
pub fn write_workloads(path: &Path, cases: &[(ClipCase, CompressedClip)]) -> Result<()> {
    let mut w: Vec<u8> = b"RKACL001".to_vec();
    let u32s = |w: &mut Vec<u8>, v: u32| w.extend_from_slice(&v.to_le_bytes());
    u32s(&mut w, cases.len() as u32);
    for (case, c) in cases {
        let n = case.skeleton.len();
        u32s(&mut w, n as u32);
        u32s(&mut w, c.sample_count() as u32);
        // ACL refuses a rate of 0, which a single sample has: any rate stands for it.
        let rate = if c.sample_rate() > 0.0 {
            c.sample_rate()
        } else {
            30.0
        };
        w.extend_from_slice(&rate.to_le_bytes());
        for &p in case.skeleton.parents() {
            let p = if p == Skeleton::NO_PARENT {
                -1
            } else {
                p as i32
            };
            w.extend_from_slice(&p.to_le_bytes());
        }
        for t in samples(case, c)? {
            let cm = t.translation * 100.0;
            for x in cm
                .to_array()
                .into_iter()
                .chain(t.rotation.to_array())
                .chain(t.scale.to_array())
            {
                w.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    let part = path.with_extension("part");
    std::fs::write(&part, &w).map_err(|e| Error::io(&part, e))?;
    std::fs::rename(&part, path).map_err(|e| Error::io(path, e))
}

/// What the harness reports for one clip.
#[derive(Clone, Copy, Debug)]
pub struct AclClip {
    /// `compressed_tracks::get_size()`.
    pub bytes: usize,
    /// ACL's largest error by its qvvf metric, metres.
    pub error: f32,
    /// Median compression time.
    pub compress: Duration,
    /// Time of one whole-pose decompression (seek + decompress_tracks).
    pub decompress: Timing,
}

/// One run of the harness: its build's name and one entry per clip, in order.
#[derive(Clone, Debug)]
pub struct HarnessRun {
    /// What the harness says it is, `acl 2.1.0`.
    pub build: String,
    /// Per clip of the workload file.
    pub clips: Vec<AclClip>,
}

/// The harness named by `--acl PATH`: the file, or `harness` in the folder.
pub fn harness(path: &Path) -> std::result::Result<PathBuf, String> {
    if path.is_file() {
        return Ok(path.to_path_buf());
    }
    let inside = path.join("harness");
    if inside.is_file() {
        return Ok(inside);
    }
    Err(format!(
        "{}: no ACL harness; sh reference/acl/build.sh builds it",
        path.display()
    ))
}

/// Runs `harness` on the workload file: `compressions` timed compressions per clip, and
/// `samples` samples of about `sample_ms` of decompression; `clips` entries are expected.
pub fn run_harness(
    harness: &Path,
    workloads: &Path,
    compressions: usize,
    samples: usize,
    sample_ms: u64,
    clips: usize,
) -> std::result::Result<HarnessRun, String> {
    let args = [
        compressions.to_string(),
        samples.to_string(),
        sample_ms.to_string(),
    ];
    let text = harness::output(harness, workloads, &args, "ACL harness")?;
    parse_output(&text, clips)
        .map_err(|problem| format!("{}: ACL harness output: {problem}", harness.display()))
}

/// Parses the harness's output: `acl VERSION`, then per clip `clip INDEX BYTES ERROR_CM
/// COMPRESS_NS DECOMPRESS_MEDIAN_NS DECOMPRESS_BEST_NS`, indices `0..clips` in order.
pub fn parse_output(text: &str, clips: usize) -> std::result::Result<HarnessRun, String> {
    parse_output_of("acl", text, clips)
}

/// [`parse_output`] for the harness whose first line starts with `anchor` (`acl`, `ozz`): the
/// same lines, `clip INDEX BYTES ERROR_CM COMPRESS_NS MEDIAN_NS BEST_NS`.
pub fn parse_output_of(
    anchor: &str,
    text: &str,
    clips: usize,
) -> std::result::Result<HarnessRun, String> {
    let mut lines = text.lines();
    let build = lines
        .next()
        .filter(|l| l.starts_with(&format!("{anchor} ")))
        .ok_or_else(|| format!("no first line naming the {anchor} build"))?
        .to_string();
    let mut out = Vec::new();
    for line in lines {
        let w: Vec<&str> = line.split_whitespace().collect();
        let [tag, index, bytes, error, compress, median, best] = w[..] else {
            continue;
        };
        if tag != "clip" {
            continue;
        }
        if index.parse::<usize>().ok() != Some(out.len()) {
            return Err(format!("clip {index} out of order"));
        }
        let num = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or_else(|| format!("clip {index}: {s:?} is not a number"))
        };
        let ns = |s: &str| num(s).map(|x| Duration::from_secs_f64(x * 1e-9));
        out.push(AclClip {
            bytes: num(bytes)? as usize,
            error: (num(error)? * 0.01) as f32,
            compress: ns(compress)?,
            decompress: Timing {
                median: ns(median)?,
                min: ns(best)?,
            },
        });
    }
    if out.len() != clips {
        return Err(format!("{} clips reported, {clips} expected", out.len()));
    }
    Ok(HarnessRun { build, clips: out })
}

/// ozz-animation's default optimisation tolerance (`AnimationOptimizer::Setting`: 1 mm at
/// 10 cm), as rigkit's options for a skeleton in metres: the bound of `bench clip --ozz`.
pub const OZZ_OPTIONS: CompressOptions = CompressOptions {
    precision: 1e-3,
    shell_distance: 0.1,
    sample_rate: None,
};

/// The ozz clip harnesses named by `--ozz PATH`: the file, or `clips-sse2` and `clips-native`
/// in the folder (`reference/ozz/build.sh` builds them).
pub fn ozz_clip_harnesses(path: &Path) -> std::result::Result<Vec<PathBuf>, String> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let found: Vec<PathBuf> = ["clips-sse2", "clips-native"]
        .iter()
        .map(|n| path.join(n))
        .filter(|p| p.is_file())
        .collect();
    if found.is_empty() {
        return Err(format!(
            "{}: no ozz clip harness (clips-sse2 / clips-native); sh reference/ozz/build.sh builds them",
            path.display()
        ));
    }
    Ok(found)
}

/// Runs ozz's clip harness (`reference/ozz/clips.cc`) on the workload file: each clip optimised
/// by ozz's `AnimationOptimizer` at `options` (precision as its tolerance, shell distance as its
/// distance, metres), its error measured at `options.shell_distance`, and `samples` samples of
/// about `sample_ms` of whole-pose sampling; `clips` entries are expected.
pub fn run_ozz_clips(
    harness: &Path,
    workloads: &Path,
    samples: usize,
    sample_ms: u64,
    options: CompressOptions,
    clips: usize,
) -> std::result::Result<HarnessRun, String> {
    let args = [
        samples.to_string(),
        sample_ms.to_string(),
        options.precision.to_string(),
        options.shell_distance.to_string(),
        options.shell_distance.to_string(),
    ];
    let text = harness::output(harness, workloads, &args, "ozz clip harness")?;
    parse_output_of("ozz", &text, clips)
        .map_err(|problem| format!("{}: ozz clip harness output: {problem}", harness.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_harness_output() {
        let text = "acl 2.1.0\nclip 0 1000 0.0095 2000000 150.5 140\nclip 1 500 0.002 1e6 90 80\n";
        let run = parse_output(text, 2).unwrap();
        assert_eq!(run.build, "acl 2.1.0");
        assert_eq!(run.clips[0].bytes, 1000);
        assert!((run.clips[0].error - 0.000095).abs() < 1e-9);
        assert_eq!(run.clips[1].compress, Duration::from_millis(1));
        assert!(parse_output(text, 3).is_err());
        assert!(parse_output("clip 0 1 1 1 1 1\n", 1).is_err());
        assert!(parse_output("acl x\nclip 1 1 1 1 1 1\n", 1).is_err());
        assert!(parse_output("acl x\nclip 0 1 nan 1 1 1\n", 1).is_err());
        let ozz = parse_output_of("ozz", "ozz 0.16.0 sse2\nclip 0 7 0.05 1 2 1\n", 1).unwrap();
        assert_eq!(
            (ozz.build.as_str(), ozz.clips[0].bytes),
            ("ozz 0.16.0 sse2", 7)
        );
        assert!(parse_output_of("ozz", text, 2).is_err());
    }
}
