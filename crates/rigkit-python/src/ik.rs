//! Inverse kinematics from Python: one function over a skeleton and a local pose.

use crate::RigkitError;
use glam::{Quat, Vec3};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rigkit::ik::{solve, Chain, Settings, Solver, Target};

use crate::arrays::{check_finite, floats};
use crate::asset::{Pose, Skeleton};
use crate::to_py;

/// Solves the chain from `root` to `end` (names or indices) toward `target` (3,) — and toward
/// `orientation` (4,) xyzw when given — starting from `pose` (default: rest). `solver` is one of
/// "two-bone", "ccd", "fabrik", "jt", "pinv", "dls", "sdls". Returns `(solved Pose, report)`,
/// the report a dict with `iterations`, `error`, `orientation_error`, `reached`, `unreachable`.
#[pyfunction]
#[pyo3(signature = (skeleton, root, end, target, pose=None, solver="fabrik", orientation=None, tolerance=1e-3, max_iterations=100))]
#[allow(clippy::too_many_arguments)]
fn solve_ik<'py>(
    py: Python<'py>,
    skeleton: &Skeleton,
    root: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    target: &Bound<'py, PyAny>,
    pose: Option<&Pose>,
    solver: &str,
    orientation: Option<&Bound<'py, PyAny>>,
    tolerance: f32,
    max_iterations: u32,
) -> PyResult<(Pose, Bound<'py, PyDict>)> {
    let sk = &skeleton.inner;
    let joint = |o: &Bound<'py, PyAny>, name: &str| -> PyResult<usize> {
        let text = match o.extract::<usize>() {
            Ok(i) => i.to_string(),
            Err(_) => o.extract::<String>().map_err(|_| {
                RigkitError::new_err(format!("{name}: expected a joint name or index"))
            })?,
        };
        sk.resolve(&text).map_err(to_py)
    };
    let (root, end) = (joint(root, "root")?, joint(end, "end")?);
    let solver: Solver = solver.parse().map_err(to_py)?;
    let t = floats(target, "target", &[Some(3)])?;
    check_finite("target", t.data())?;
    let position = Vec3::from_slice(t.data());
    let target = match orientation {
        None => Target::position(position),
        Some(o) => {
            let q = floats(o, "orientation", &[Some(4)])?;
            check_finite("orientation", q.data())?;
            let Some(q) = rigkit::math::unit_quat(Quat::from_slice(q.data())) else {
                return Err(RigkitError::new_err("orientation: zero quaternion"));
            };
            Target::pose(position, q)
        }
    };
    if !(tolerance.is_finite() && tolerance > 0.0) {
        return Err(RigkitError::new_err(format!(
            "tolerance: {tolerance} is not a positive number"
        )));
    }
    let settings = Settings {
        tolerance,
        max_iterations,
        ..Settings::default()
    };
    let mut joints = pose.map_or_else(|| sk.rest_pose().to_vec(), |p| p.joints.clone());
    let report = py.detach(|| -> rigkit::Result<_> {
        let mut chain = Chain::new(sk, root, end)?;
        solve(&mut chain, sk, &mut joints, &target, solver, &settings)
    });
    let report = report.map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("iterations", report.iterations)?;
    d.set_item("error", report.error)?;
    d.set_item("orientation_error", report.orientation_error)?;
    d.set_item("reached", report.reached)?;
    d.set_item("unreachable", report.unreachable)?;
    Ok((Pose { joints }, d))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(solve_ik, m)?)
}
