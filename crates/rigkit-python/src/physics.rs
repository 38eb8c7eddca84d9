//! Physics-based characters from Python (`rigkit.physics`): a ragdoll fitted to a model tracks one
//! of its clips with stable-PD servos (pushes, balance help, active ragdoll), the same run as
//! `rigkit physics track`, returned as numpy arrays.

use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rigkit_physics::push::Push;
use rigkit_physics::servo::ServoLaw;
use rigkit_physics::track::{track as run_track, TrackSettings};
use rigkit_physics::{fit, FitOptions, SimSettings};

use crate::to_py;

fn array<'py>(py: Python<'py>, flat: Vec<f32>, shape: &[usize]) -> PyResult<Bound<'py, PyAny>> {
    crate::arrays::frozen(
        PyArray1::from_vec(py, flat)
            .reshape(shape.to_vec())?
            .into_any(),
    )
}

/// Tracks `clip` (name or index) of the model at `path` (`"procedural"`: the built-in humanoid)
/// for `seconds` with a ragdoll fitted to it (limits from the clip's range of motion), `pushes`
/// as the CLI's `--push` (e.g. `"350N@2s:front,0.2s"`). Returns a dict: `times` (F,),
/// `translations` (F, J, 3), `rotations` (F, J, 4, x y z w), `scales` (F, J, 3) of the simulated
/// local poses at 30 frames per second, `com` (F, 3), and `report` (JSON text of the run's report,
/// the CLI's `--report`).
#[pyfunction]
#[pyo3(name = "physics_track", signature = (path, clip, bvh_scale=1.0, pushes=Vec::new(), seconds=10.0, help=true, pd=false, limp_threshold=None, density=1000.0))]
#[allow(clippy::too_many_arguments)]
fn track<'py>(
    py: Python<'py>,
    path: String,
    clip: String,
    bvh_scale: f32,
    pushes: Vec<String>,
    seconds: f32,
    help: bool,
    pd: bool,
    limp_threshold: Option<f32>,
    density: f32,
) -> PyResult<Bound<'py, PyDict>> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 600.0) {
        return Err(crate::RigkitError::new_err(format!(
            "seconds: {seconds} is not in (0, 600]"
        )));
    }
    if !(density.is_finite() && density > 0.0) {
        return Err(crate::RigkitError::new_err(format!(
            "density: {density} is not positive"
        )));
    }
    let (report, joints) = py
        .detach(|| -> rigkit::Result<_> {
            let pushes = pushes
                .iter()
                .map(|p| Push::parse(p))
                .collect::<rigkit::Result<Vec<_>>>()?;
            let asset = if path == "procedural" {
                rigkit::procedural::humanoid(Default::default())?.into_asset("procedural")
            } else {
                rigkit::io::load(
                    &path,
                    &rigkit::io::LoadOptions {
                        bvh_scale,
                        ..Default::default()
                    },
                )?
            };
            let c = asset.clip(&clip)?;
            let options = FitOptions {
                density,
                ..FitOptions::default()
            };
            let desc = fit(&asset, Some(c), &options)?;
            let settings = TrackSettings {
                law: if pd { ServoLaw::Pd } else { ServoLaw::StablePd },
                root_help: help,
                limp_threshold,
                ..TrackSettings::default()
            };
            let report = run_track(
                &desc,
                &asset.skeleton,
                c,
                &SimSettings::default(),
                &settings,
                &pushes,
                seconds,
            )?;
            Ok((report, asset.skeleton.len()))
        })
        .map_err(to_py)?;
    let f = report.frames.len();
    let mut times = Vec::with_capacity(f);
    let mut t = Vec::with_capacity(f * joints * 3);
    let mut r = Vec::with_capacity(f * joints * 4);
    let mut s = Vec::with_capacity(f * joints * 3);
    let mut com = Vec::with_capacity(f * 3);
    for frame in &report.frames {
        times.push(frame.time);
        com.extend_from_slice(&frame.com.to_array());
        for x in &frame.pose {
            t.extend_from_slice(&x.translation.to_array());
            r.extend_from_slice(&x.rotation.to_array());
            s.extend_from_slice(&x.scale.to_array());
        }
    }
    let json = serde_json::to_string(&report)
        .map_err(|e| crate::RigkitError::new_err(format!("report: {e}")))?;
    let out = PyDict::new(py);
    out.set_item("times", array(py, times, &[f])?)?;
    out.set_item("translations", array(py, t, &[f, joints, 3])?)?;
    out.set_item("rotations", array(py, r, &[f, joints, 4])?)?;
    out.set_item("scales", array(py, s, &[f, joints, 3])?)?;
    out.set_item("com", array(py, com, &[f, 3])?)?;
    out.set_item("report", json)?;
    Ok(out)
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(track, m)?)
}
