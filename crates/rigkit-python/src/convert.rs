//! File conversion and retargeting from Python, file to file as the CLI does it.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use rigkit::io::LoadOptions;
use rigkit::retarget::{JointMap, Options, Rig, RootTranslation as RootMotion};

use crate::{to_py, RigkitError};

/// A clip given from Python: its index, or its name (any case, as the CLI takes it).
#[derive(FromPyObject)]
pub enum ClipArg {
    Index(usize),
    Name(String),
}

/// Index of a clip given by index or name, the name matched exactly first and then ignoring
/// case; an unknown one names the file and lists the clips.
pub fn clip_index(asset: &rigkit::io::Asset, clip: &ClipArg) -> rigkit::Result<usize> {
    let names: Vec<&str> = asset.clips.iter().map(|c| c.name.as_str()).collect();
    let found = match clip {
        ClipArg::Index(i) => (*i < names.len()).then_some(*i),
        ClipArg::Name(n) => names.iter().position(|c| c == n).or_else(|| {
            let lower = n.to_lowercase();
            let same: Vec<usize> = (0..names.len())
                .filter(|&i| names[i].to_lowercase() == lower)
                .collect();
            (same.len() == 1).then(|| same[0])
        }),
    };
    found.ok_or_else(|| {
        let what = match clip {
            ClipArg::Index(i) => format!("clip {i}"),
            ClipArg::Name(n) => format!("clip '{n}'"),
        };
        rigkit::Error::format(
            &asset.source,
            what,
            format!(
                "no such clip; the file has {} (index 0..{}): {}",
                names.len(),
                names.len().saturating_sub(1),
                names.join(", ")
            ),
        )
    })
}

/// Reads any supported file (.gltf, .glb, .bvh, .dae, .fbx) and writes `output` as glTF/GLB,
/// USD (.usda) or BVH. `clip` (index or name, any case) picks the clip written to BVH;
/// `frame_time` is the BVH frame time when the source has none.
#[pyfunction]
#[pyo3(signature = (input, output, clip=None, bvh_scale=1.0, frame_time=1.0/30.0))]
fn convert(
    py: Python<'_>,
    input: PathBuf,
    output: PathBuf,
    clip: Option<ClipArg>,
    bvh_scale: f32,
    frame_time: f32,
) -> PyResult<()> {
    py.detach(|| {
        let asset = rigkit::io::load(
            &input,
            &LoadOptions {
                bvh_scale,
                ..Default::default()
            },
        )?;
        let clip = clip.map(|c| clip_index(&asset, &c)).transpose()?;
        rigkit::convert::save(&output, &asset, clip, frame_time)
    })
    .map_err(to_py)
}

/// The joint map argument as the core's JSON text: a dict `{"TARGET": "SOURCE" | None}`
/// (documented), or that JSON as a string (older code).
fn map_text(py: Python<'_>, joint_map: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    let Some(m) = joint_map else {
        return Ok(None);
    };
    if let Ok(s) = m.cast::<PyString>() {
        return Ok(Some(s.extract::<String>()?));
    }
    if let Ok(d) = m.cast::<PyDict>() {
        for (k, v) in d.iter() {
            if !k.is_instance_of::<PyString>() || !(v.is_none() || v.is_instance_of::<PyString>()) {
                return Err(RigkitError::new_err(format!(
                    "joint_map: entry {}: {} must map a target joint name to a source joint name or None",
                    k.repr()?,
                    v.repr()?
                )));
            }
        }
        let json = py.import("json")?.call_method1("dumps", (d,))?;
        return Ok(Some(json.extract()?));
    }
    Err(RigkitError::new_err(format!(
        "joint_map: expected a dict {{target joint: source joint or None}}, got {}",
        m.get_type().name()?
    )))
}

/// Retargets a clip of `motion` (any readable file) onto the character in `onto` and writes the
/// character with that animation to `output` (.glb/.gltf), as `rigkit retarget` does.
///
/// `clip`: index or name (any case) of the motion's clip, default the first. `joint_map`: a dict
/// `{"TARGET_JOINT": "SOURCE_JOINT" or None}` overriding the automatic mapping (the report's
/// `"map"` has that form; a JSON string of it is accepted too). `root`: "scaled", "full" or
/// "rotation-only". `scale` overrides the leg-length ratio. The first frame must stand upright
/// on the ground unless `allow_any_pose`; otherwise nothing is written and `RigkitError` says
/// what is wrong. Returns the report as a dict: `map` (the joint map used, to edit and pass
/// back as `joint_map`), `mapped` (pairs with their roles), `scale`, `lift`, `foot_ik`,
/// `unmapped_target_joints`, `frames`, `upright`. Every failure raises `RigkitError`.
#[pyfunction]
#[pyo3(signature = (motion, onto, output, clip=None, joint_map=None, root="scaled", scale=None, foot_ik=true, allow_any_pose=false))]
#[allow(clippy::too_many_arguments)]
fn retarget<'py>(
    py: Python<'py>,
    motion: PathBuf,
    onto: PathBuf,
    output: PathBuf,
    clip: Option<ClipArg>,
    joint_map: Option<&Bound<'py, PyAny>>,
    root: &str,
    scale: Option<f32>,
    foot_ik: bool,
    allow_any_pose: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let root = match root.to_lowercase().as_str() {
        "scaled" => RootMotion::Scaled,
        "full" => RootMotion::Full,
        "rotation-only" => RootMotion::RotationOnly,
        _ => {
            return Err(RigkitError::new_err(format!(
                "root: '{root}' is not scaled, full or rotation-only"
            )))
        }
    };
    if !matches!(
        output
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_lowercase)
            .as_deref(),
        Some("glb" | "gltf")
    ) {
        return Err(crate::FileFormatError::new_err(format!(
            "{}: output: the retargeted character is written as .glb or .gltf",
            output.display()
        )));
    }
    let map_text = map_text(py, joint_map)?;
    let report = py
        .detach(|| -> rigkit::Result<String> {
            let options = LoadOptions::default();
            let (source, character) = (
                rigkit::io::load(&motion, &options)?,
                rigkit::io::load(&onto, &options)?,
            );
            let map = map_text
                .as_deref()
                .map_or(Ok(JointMap::default()), |text| {
                    JointMap::from_json(text, "joint_map")
                })?;
            let clip = match &clip {
                Some(c) => &source.clips[clip_index(&source, c)?],
                None => rigkit::convert::first_clip(&source)?,
            };
            let (source_rig, target_rig) = (Rig::of_asset(&source)?, Rig::of_asset(&character)?);
            let retargeted = rigkit::convert::retarget(
                (&source, &source_rig),
                clip,
                (&character, &target_rig),
                &map,
                &Options {
                    root,
                    scale,
                    foot_ik,
                },
            )?;
            let result = &retargeted.result;
            let wrong = retargeted.not_upright(&source_rig, &target_rig, clip)?;
            let mut report = result.report(&source.skeleton, &character.skeleton);
            report["map"] = retargeted.map_json(&source.skeleton, &target_rig);
            if !allow_any_pose {
                retargeted.refuse_unless_upright(
                    &wrong,
                    &format!("retargeted clip '{}'", clip.name),
                    "allow_any_pose=True",
                    || format!(". The map used: {}", report["map"]),
                )?;
            }
            let frames = result.clip.rotations().first().map_or(0, |t| t.times.len());
            report["frames"] = frames.into();
            report["upright"] = wrong.is_empty().into();
            if !wrong.is_empty() {
                report["not_upright"] = wrong.into();
            }
            retargeted.save(&output)?;
            Ok(report.to_string())
        })
        .map_err(to_py)?;
    py.import("json")?.call_method1("loads", (report,))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(convert, m)?)?;
    m.add_function(wrap_pyfunction!(retarget, m)?)
}
