//! ozz-animation 0.16.0 as a same-run anchor: the workloads of `rigkit bench core` and
//! `rigkit bench ik` written to a file that `reference/ozz/harness.cc` reads, and that harness
//! run and its output parsed. ozz itself never enters the project (`reference/ozz/build.sh`
//! builds the harness in a temporary folder).
//!
//! The file is little-endian: the magic `RKOZZ002`, then
//! - skinning: a mesh, as vertices, width, joints (`u32`); the palette as 3×4 row-major
//!   matrices (`f32`, translation last); joint indices (`u16`, `width` per vertex); normalised
//!   weights (`f32`); positions and normals (3 `f32` each);
//! - FK: joints (`u32`); parents (`i32`, −1 for a root); the local pose (T 3, R 4 xyzw, S 3);
//! - sampling: joints (`u32`), step (`f32`); a clip;
//! - the layered character: joints (`u32`); parents; rest pose (T R S); three clips; three
//!   weights (`f32`); the inverse bind matrices (3×4), one per joint;
//! - two-bone IK: start, mid and end model matrices (3×4); pole and mid axis (3 `f32`);
//!   targets (`u32` count, 3 `f32` each);
//! - real meshes: their count (`u32`, 0 when not timed), then each as the skinning mesh above
//!   ([`crate::workloads::RealMeshes`]).
//!
//! A clip is its key count (`u32`) and key times (`f32`), then per joint in order its
//! translation, rotation and scale keys (every joint has one linear track of each).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use glam::{Affine3A, Vec3};

use rigkit::anim::{Clip, Track};
use rigkit::error::{Error, Result};
use rigkit::ik::reference::{straight_chain, two_bone_targets};
use rigkit::math::Transform;
use rigkit::skeleton::Skeleton;

use crate::harness;
use crate::timer::Timing;
use crate::workloads::{
    FkWorkload, LayersWorkload, RealMeshes, SamplingWorkload, SkinningWorkload,
};

/// The cases the harness times, as it names them.
pub const CASES: [&str; 7] = [
    "skin_lbs",
    "fk",
    "sampling",
    "blend",
    "frame",
    "ik_two_bone",
    "skin_real_lbs",
];

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32(&mut self, v: f32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f32s(&mut self, v: &[f32]) {
        v.iter().for_each(|&x| self.f32(x));
    }
    fn affine(&mut self, m: &Affine3A) {
        let c = m.matrix3.to_cols_array_2d();
        let t = m.translation;
        for (r, tr) in [t.x, t.y, t.z].into_iter().enumerate() {
            self.f32s(&[c[0][r], c[1][r], c[2][r], tr]);
        }
    }
    fn trs(&mut self, t: &Transform) {
        self.f32s(&t.translation.to_array());
        self.f32s(&t.rotation.to_array());
        self.f32s(&t.scale.to_array());
    }
    fn mesh(&mut self, skin: &SkinningWorkload) {
        let inf = &skin.influences;
        self.u32(skin.vertex_count() as u32);
        self.u32(inf.width() as u32);
        self.u32(skin.palette.len() as u32);
        skin.palette.iter().for_each(|m| self.affine(m));
        inf.joints()
            .iter()
            .for_each(|j| self.0.extend_from_slice(&j.to_le_bytes()));
        self.f32s(inf.weights());
        skin.positions.iter().for_each(|p| self.f32s(&p.to_array()));
        skin.normals.iter().for_each(|n| self.f32s(&n.to_array()));
    }
    fn parents(&mut self, skeleton: &Skeleton) {
        for &p in skeleton.parents() {
            let p = if p == Skeleton::NO_PARENT {
                -1
            } else {
                p as i32
            };
            self.0.extend_from_slice(&p.to_le_bytes());
        }
    }
    fn clip(&mut self, clip: &Clip, joints: usize) -> Result<()> {
        fn find<'a, T>(clip: &Clip, tracks: &'a [Track<T>], j: usize) -> Result<&'a Track<T>> {
            tracks
                .iter()
                .find(|t| t.joint as usize == j)
                .ok_or_else(|| {
                    Error::invalid(
                        "ozz workload",
                        format!("clip {}: joint {j} lacks a track", clip.name),
                    )
                })
        }
        let first = find(clip, clip.translations(), 0)?;
        self.u32(first.times.len() as u32);
        self.f32s(&first.times);
        for j in 0..joints {
            let t = find(clip, clip.translations(), j)?;
            let r = find(clip, clip.rotations(), j)?;
            let s = find(clip, clip.scales(), j)?;
            if t.times != first.times || r.times != first.times || s.times != first.times {
                return Err(Error::invalid(
                    "ozz workload",
                    format!("clip {}: joint {j}: tracks keyed at other times", clip.name),
                ));
            }
            t.values.iter().for_each(|v| self.f32s(&v.to_array()));
            r.values.iter().for_each(|q| self.f32s(&q.to_array()));
            s.values.iter().for_each(|v| self.f32s(&v.to_array()));
        }
        Ok(())
    }
}

/// The two-bone case of the IK table: the 2 m straight chain along +y, pole +z, its 100
/// targets (seed 2); ozz's mid axis is +x (a positive turn about it opens the knee).
pub fn two_bone_case() -> Result<(Vec<Affine3A>, Vec3, Vec3, Vec<Vec3>)> {
    let (skeleton, _) = straight_chain(2, 1.0)?;
    let model = rigkit::pose::rest_model_pose(&skeleton);
    Ok((model, Vec3::Z, Vec3::X, two_bone_targets(100, 2)))
}

/// Writes the workloads of `rigkit bench core` and the two-bone IK case to `path` (through a
/// temporary file, renamed when complete), built by the same constructors as the bench's, and
/// the real meshes when given.
pub fn write_workloads(path: &Path, real: Option<&RealMeshes>) -> Result<()> {
    let mut w = Writer::default();
    w.0.extend_from_slice(b"RKOZZ002");

    let skin = SkinningWorkload::new(65_536, 4, 64)?;
    w.mesh(&skin);

    let fk = FkWorkload::new(67)?;
    w.u32(fk.skeleton.len() as u32);
    w.parents(&fk.skeleton);
    fk.local.iter().for_each(|t| w.trs(t));

    let s = SamplingWorkload::new(67, 120.0, 10.0, 1.0 / 60.0)?;
    w.u32(67);
    w.f32(s.step);
    w.clip(&s.clip, 67)?;

    let l = LayersWorkload::new()?;
    let n = l.skeleton.len();
    w.u32(n as u32);
    w.parents(&l.skeleton);
    l.skeleton.rest_pose().iter().for_each(|t| w.trs(t));
    for c in &l.clips {
        w.clip(c, n)?;
    }
    w.f32s(&l.weights);
    if l.skin
        .joints
        .iter()
        .enumerate()
        .any(|(i, &j)| j as usize != i)
    {
        return Err(Error::invalid(
            "ozz workload",
            "the character's skin does not list its joints in order",
        ));
    }
    l.skin.inverse_binds.iter().for_each(|m| w.affine(m));

    let (model, pole, mid_axis, targets) = two_bone_case()?;
    model[..3].iter().for_each(|m| w.affine(m));
    w.f32s(&pole.to_array());
    w.f32s(&mid_axis.to_array());
    w.u32(targets.len() as u32);
    targets.iter().for_each(|t| w.f32s(&t.to_array()));

    let meshes = real.map_or(&[][..], |r| &r.meshes[..]);
    w.u32(meshes.len() as u32);
    meshes.iter().for_each(|m| w.mesh(m));

    let part = path.with_extension("part");
    std::fs::write(&part, &w.0).map_err(|e| Error::io(&part, e))?;
    std::fs::rename(&part, path).map_err(|e| Error::io(path, e))
}

/// The harnesses named by `--ozz PATH`: the file itself, or in a folder `harness-sse2` and
/// `harness-native` (those present, at least one).
pub fn harnesses(path: &Path) -> std::result::Result<Vec<PathBuf>, String> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    if path.is_dir() {
        let found: Vec<PathBuf> = ["harness-sse2", "harness-native"]
            .iter()
            .map(|n| path.join(n))
            .filter(|p| p.is_file())
            .collect();
        if !found.is_empty() {
            return Ok(found);
        }
    }
    Err(format!(
        "{}: no ozz harness (harness-sse2 / harness-native); sh reference/ozz/build.sh builds them",
        path.display()
    ))
}

/// One run of a harness: its build's name and the time of one call of each case.
#[derive(Clone, Debug)]
pub struct HarnessRun {
    /// What the harness says it is, e.g. `ozz 0.16.0 sse2`.
    pub build: String,
    /// Time of one call per case ([`CASES`]).
    pub cases: BTreeMap<String, Timing>,
}

/// The harness's groups of cases: `skin` (`skin_lbs`), `fk`, `sampling`, `layers` (`blend`
/// and `frame`), `ik` (`ik_two_bone`), `meshes` (`skin_real_lbs`).
pub fn group_cases(group: &str) -> &'static [&'static str] {
    match group {
        "skin" => &["skin_lbs"],
        "meshes" => &["skin_real_lbs"],
        "fk" => &["fk"],
        "sampling" => &["sampling"],
        "layers" => &["blend", "frame"],
        "ik" => &["ik_two_bone"],
        _ => &[],
    }
}

/// Runs `harness` on the workload file for `groups` ([`group_cases`]): `samples` samples of
/// about `sample_ms` per case, and `ik_calls` calls per IK target.
pub fn run_harness(
    harness: &Path,
    workloads: &Path,
    groups: &[&str],
    samples: usize,
    sample_ms: u64,
    ik_calls: u32,
) -> std::result::Result<HarnessRun, String> {
    let args: Vec<String> = [
        samples.to_string(),
        sample_ms.to_string(),
        ik_calls.to_string(),
    ]
    .into_iter()
    .chain(groups.iter().map(|g| g.to_string()))
    .collect();
    let text = harness::output(harness, workloads, &args, "ozz harness")?;
    let expected: Vec<&str> = groups
        .iter()
        .flat_map(|g| group_cases(g))
        .copied()
        .collect();
    parse_output(&text, &expected)
        .map_err(|problem| format!("{}: ozz harness output: {problem}", harness.display()))
}

/// Parses the harness's output: a first line naming the build, then `CASE MEDIAN_NS BEST_NS`;
/// every case of `expected` must be there.
pub fn parse_output(text: &str, expected: &[&str]) -> std::result::Result<HarnessRun, String> {
    let mut lines = text.lines();
    let build = lines
        .next()
        .filter(|l| l.starts_with("ozz "))
        .ok_or("no first line naming the ozz build")?
        .to_string();
    let mut cases = BTreeMap::new();
    for line in lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        if let [case, median, best] = words[..] {
            let ns = |w: &str| {
                w.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite() && *x > 0.0)
                    .ok_or_else(|| format!("{case}: {w:?} is not a time"))
            };
            let (median, best) = (ns(median)?, ns(best)?);
            cases.insert(
                case.to_string(),
                Timing {
                    median: Duration::from_secs_f64(median * 1e-9),
                    min: Duration::from_secs_f64(best * 1e-9),
                },
            );
        }
    }
    if let Some(missing) = expected.iter().find(|c| !cases.contains_key(**c)) {
        return Err(format!("no {missing} line"));
    }
    Ok(HarnessRun { build, cases })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_harness_output() {
        let text = "ozz 0.16.0 sse2\nskin_lbs 250000.5 240000\nfk 300 290\nsampling 2000 1900\n\
                    blend 200 190\nframe 3400 3300\nik_two_bone 110 100\nik_two_bone_reached 98 of 100\n\
                    skin_real_lbs 50000 49000\n";
        let run = parse_output(text, &CASES).unwrap();
        assert_eq!(run.build, "ozz 0.16.0 sse2");
        assert_eq!(run.cases["fk"].median, Duration::from_nanos(300));
        assert_eq!(run.cases.len(), 7);
        assert!(parse_output("ozz x\nfk 1 1\n", &CASES).is_err());
        assert!(parse_output("ozz x\nfk 1 1\n", &["fk"]).is_ok());
        assert!(parse_output("ozz x\nfk 0 1\n", &["fk"]).is_err());
        assert!(parse_output("skin_lbs 1 1\n", &["skin_lbs"]).is_err());
    }
}
