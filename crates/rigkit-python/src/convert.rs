//! File conversion and retargeting from Python, file to file as the CLI does it.

use std::path::PathBuf;

use pyo3::prelude::*;
use rigkit::io::LoadOptions;
use rigkit::retarget::{retarget_onto, JointMap, Options, RootTranslation as RootMotion};

use crate::to_py;

/// Index of a clip given by name or index (default: the first).
fn clip_index(asset: &rigkit::io::Asset, clip: Option<&str>) -> rigkit::Result<Option<usize>> {
    match clip {
        None => Ok(None),
        Some(c) => {
            let found = asset.clip(c)?;
            Ok(asset.clips.iter().position(|k| std::ptr::eq(k, found)))
        }
    }
}

/// Reads any supported file (.gltf, .glb, .bvh, .dae) and writes `output` as glTF/GLB or BVH.
/// `clip` picks the clip written to BVH; `frame_time` is the BVH frame time when the source has none.
#[pyfunction]
#[pyo3(signature = (input, output, clip=None, bvh_scale=1.0, frame_time=1.0/30.0))]
fn convert(
    py: Python<'_>,
    input: PathBuf,
    output: PathBuf,
    clip: Option<&str>,
    bvh_scale: f32,
    frame_time: f32,
) -> PyResult<()> {
    py.detach(|| {
        let asset = rigkit::io::load(&input, &LoadOptions { bvh_scale })?;
        let clip = clip_index(&asset, clip)?;
        rigkit::io::save(&output, &asset, clip, frame_time)
    })
    .map_err(to_py)
}

/// Retargets a clip of `motion` (any readable file) onto the character in `onto` and writes the
/// character with that animation to `output` (.glb/.gltf). `joint_map` is the JSON map text
/// (`{"TARGET": "SOURCE" | null}`); `root` is "scaled", "full" or "rotation-only"; `scale`
/// overrides the leg-length ratio. Returns the mapping report as JSON text.
#[pyfunction]
#[pyo3(signature = (motion, onto, output, clip=None, joint_map=None, root="scaled", scale=None, foot_ik=true))]
#[allow(clippy::too_many_arguments)]
fn retarget(
    py: Python<'_>,
    motion: PathBuf,
    onto: PathBuf,
    output: PathBuf,
    clip: Option<&str>,
    joint_map: Option<&str>,
    root: &str,
    scale: Option<f32>,
    foot_ik: bool,
) -> PyResult<String> {
    let root = match root {
        "scaled" => RootMotion::Scaled,
        "full" => RootMotion::Full,
        "rotation-only" => RootMotion::RotationOnly,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "root: '{other}' is not scaled, full or rotation-only"
            )))
        }
    };
    py.detach(|| -> rigkit::Result<String> {
        let options = LoadOptions::default();
        let (source, character) = (
            rigkit::io::load(&motion, &options)?,
            rigkit::io::load(&onto, &options)?,
        );
        let map = joint_map.map_or(Ok(JointMap::default()), |text| {
            JointMap::from_json(text, "joint_map")
        })?;
        let index = clip_index(&source, clip)?.unwrap_or(0);
        let clip = source.clips.get(index).ok_or_else(|| {
            rigkit::Error::format(
                motion.display().to_string(),
                "clips",
                "the file has no clip to retarget",
            )
        })?;
        let (out, result) = retarget_onto(
            &source,
            clip,
            &character,
            &map,
            &Options {
                root,
                scale,
                foot_ik,
            },
        )?;
        rigkit::io::save(&output, &out, None, 1.0 / 30.0)?;
        Ok(result
            .report(&source.skeleton, &character.skeleton)
            .to_string())
    })
    .map_err(to_py)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(convert, m)?)?;
    m.add_function(wrap_pyfunction!(retarget, m)?)
}
