//! Expressive animation from Python (`rigkit.expressive`): the cartoon animation filter on any
//! signal, and line-of-action posing of a chain.

use crate::RigkitError;
use glam::Vec2;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rigkit::expressive::cartoon_filter::{filter_signal, CartoonFilter};
use rigkit::expressive::line_of_action::{Curve, LineOfAction, View};

use crate::arrays::{check_finite, floats};
use crate::asset::{Pose, Skeleton};
use crate::to_py;

/// The cartoon animation filter (Wang et al. 2006) on a signal sampled `dt` seconds apart:
/// `x − A·(x ⊗ σ²G'')`, ends extended. `signal` is (N,) or (N, C) (each column filtered);
/// returns float64 of the same shape.
#[pyfunction]
#[pyo3(signature = (signal, dt, sigma=0.1, amplitude=1.0))]
fn cartoon_filter<'py>(
    py: Python<'py>,
    signal: &Bound<'py, PyAny>,
    dt: f32,
    sigma: f32,
    amplitude: f32,
) -> PyResult<Bound<'py, PyAny>> {
    let f = CartoonFilter { sigma, amplitude };
    f.validate().map_err(to_py)?;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(RigkitError::new_err(format!("dt: {dt} is not positive")));
    }
    let (data, rows, cols, one_d) = match floats(signal, "signal", &[None]) {
        Ok(a) => {
            let n = a.shape[0];
            (a.into_vec(), n, 1, true)
        }
        Err(_) => {
            let a = floats(signal, "signal", &[None, None])?;
            let (n, c) = (a.shape[0], a.shape[1]);
            (a.into_vec(), n, c, false)
        }
    };
    check_finite("signal", &data)?;
    let out = py.detach(|| {
        let mut out = vec![0.0f64; rows * cols];
        for c in 0..cols {
            let x: Vec<f64> = (0..rows).map(|r| data[r * cols + c] as f64).collect();
            for (r, y) in filter_signal(&x, dt, &f).into_iter().enumerate() {
                out[r * cols + c] = y;
            }
        }
        out
    });
    if one_d {
        Ok(PyArray1::from_vec(py, out).into_any())
    } else {
        let a = PyArray1::from_vec(py, out);
        Ok(a.reshape([rows, cols])?.into_any())
    }
}

/// Poses the chain `root`..`end` (names or indices; `end` below `root`, or two extremities such
/// as head and foot for the line through the hips) so that its projection in `view` ("front":
/// u = x, v = y; "side": u = z, v = y) follows the polyline `points` (M, 2), starting from
/// `pose` (default rest), with swing-cone limits. Returns `(Pose, report)`, the report a dict
/// with `chain`, `mean_joint_distance`, `mean_bone_distance`, `worst_limit_violation`.
#[pyfunction]
#[pyo3(signature = (skeleton, root, end, points, view="front", pose=None, swing=1.75, twist=0.5))]
#[allow(clippy::too_many_arguments)]
fn line_of_action<'py>(
    py: Python<'py>,
    skeleton: &Skeleton,
    root: &str,
    end: &str,
    points: &Bound<'py, PyAny>,
    view: &str,
    pose: Option<&Pose>,
    swing: f32,
    twist: f32,
) -> PyResult<(Pose, Bound<'py, PyDict>)> {
    let sk = &skeleton.inner;
    let view: View = view.parse().map_err(to_py)?;
    let p = floats(points, "points", &[None, Some(2)])?;
    check_finite("points", p.data())?;
    let pts: Vec<Vec2> = p
        .data()
        .chunks_exact(2)
        .map(|c| Vec2::new(c[0], c[1]))
        .collect();
    let curve = Curve::new(&pts).map_err(to_py)?;
    let (r, e) = (
        sk.resolve(root).map_err(to_py)?,
        sk.resolve(end).map_err(to_py)?,
    );
    let mut joints = pose.map_or_else(|| sk.rest_pose().to_vec(), |p| p.joints.clone());
    let (fit, chain, violation) = py
        .detach(|| -> rigkit::Result<_> {
            let mut solver = LineOfAction::with_cone_limits(sk, r, e, swing, twist)?;
            let fit = solver.solve(sk, &mut joints, &curve, view)?;
            let names: Vec<String> = solver
                .joints()
                .iter()
                .map(|&j| sk.name(j).to_string())
                .collect();
            Ok((fit, names, solver.worst_violation(&joints)))
        })
        .map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("chain", chain)?;
    d.set_item("mean_joint_distance", fit.mean_curve_distance)?;
    d.set_item("mean_bone_distance", fit.mean_line_distance)?;
    d.set_item("worst_limit_violation", violation)?;
    Ok((Pose { joints }, d))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(cartoon_filter, m)?)?;
    m.add_function(wrap_pyfunction!(line_of_action, m)?)
}
