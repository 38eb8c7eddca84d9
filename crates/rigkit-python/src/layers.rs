//! Pose blending and additive layers from Python.

use crate::RigkitError;
use pyo3::prelude::*;
use rigkit::anim::{apply_additive, blend as core_blend, Layer, DEFAULT_THRESHOLD};

use crate::arrays::floats;
use crate::asset::Pose;
use crate::to_py;

/// Blends `poses` with `weights` (and optional per-joint `masks`, each (J,) floats): translations
/// and scales lerped, rotations nlerped on one hemisphere; joints whose total weight is below
/// `threshold` are filled in with `rest`. Returns the blended Pose. Refuses (RigkitError) an
/// empty list, a weight per pose missing or extra, and weights that are negative, not finite or
/// all zero.
#[pyfunction]
#[pyo3(signature = (rest, poses, weights, masks=None, threshold=DEFAULT_THRESHOLD))]
fn blend(
    rest: &Pose,
    poses: Vec<PyRef<'_, Pose>>,
    weights: Vec<f32>,
    masks: Option<Vec<Bound<'_, PyAny>>>,
    threshold: f32,
) -> PyResult<Pose> {
    if poses.len() != weights.len() {
        return Err(RigkitError::new_err(format!(
            "weights: {} weights for {} poses",
            weights.len(),
            poses.len()
        )));
    }
    if poses.is_empty() {
        return Err(RigkitError::new_err(
            "poses: nothing to blend (no poses, no weights)",
        ));
    }
    if let Some((i, w)) = weights
        .iter()
        .enumerate()
        .find(|(_, w)| !w.is_finite() || **w < 0.0)
    {
        return Err(RigkitError::new_err(format!(
            "weights[{i}]: {w} is not a finite weight >= 0"
        )));
    }
    if weights.iter().all(|&w| w == 0.0) {
        return Err(RigkitError::new_err(
            "weights: all zero, the blend would be the rest pose whatever the poses",
        ));
    }
    let n = rest.joints.len();
    let masks: Vec<Vec<f32>> = match &masks {
        None => Vec::new(),
        Some(ms) if ms.len() != poses.len() => {
            return Err(RigkitError::new_err(format!(
                "masks: {} masks for {} poses",
                ms.len(),
                poses.len()
            )))
        }
        Some(ms) => ms
            .iter()
            .enumerate()
            .map(|(i, m)| floats(m, &format!("masks[{i}]"), &[Some(n)]).map(|f| f.data().to_vec()))
            .collect::<PyResult<_>>()?,
    };
    let layers: Vec<Layer> = poses
        .iter()
        .zip(&weights)
        .enumerate()
        .map(|(i, (p, &w))| match masks.get(i) {
            Some(m) => Layer::masked(&p.joints, w, m),
            None => Layer::new(&p.joints, w),
        })
        .collect();
    let mut out = rest.joints.clone();
    core_blend(&rest.joints, &layers, threshold, &mut out).map_err(to_py)?;
    Ok(Pose { joints: out })
}

/// Adds an additive pose `delta` (e.g. an additive clip sampled onto identity) to `pose` with
/// `weight` and an optional (J,) `mask`. Returns the new Pose.
#[pyfunction]
#[pyo3(signature = (pose, delta, weight=1.0, mask=None))]
fn add_layer(
    pose: &Pose,
    delta: &Pose,
    weight: f32,
    mask: Option<&Bound<'_, PyAny>>,
) -> PyResult<Pose> {
    let mask = mask
        .map(|m| floats(m, "mask", &[Some(pose.joints.len())]).map(|f| f.data().to_vec()))
        .transpose()?;
    let mut out = pose.joints.clone();
    apply_additive(&mut out, &delta.joints, weight, mask.as_deref()).map_err(to_py)?;
    Ok(Pose { joints: out })
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(blend, m)?)?;
    m.add_function(wrap_pyfunction!(add_layer, m)?)
}
