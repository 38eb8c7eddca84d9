//! Low-level skinning on any data: palette, per-vertex joints and weights of any width.

use glam::{Affine3A, Vec3};
use numpy::PyArray2;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rigkit::skin::{deform, Influences, Method};

use crate::arrays::{affines, check_finite, floats, ints, vec3_array};
use crate::to_py;

type Skinned<'py> = (Bound<'py, PyArray2<f32>>, Option<Bound<'py, PyArray2<f32>>>);

/// Builds influences from (V, K) joints and weights, checking indices against the palette.
pub fn influences(joints: &Bound<'_, PyAny>, weights: &Bound<'_, PyAny>, vertices: usize, palette_len: usize) -> PyResult<Influences> {
    let (j, jshape) = ints(joints, "joints", &[Some(vertices), None])?;
    let w = floats(weights, "weights", &[Some(vertices), Some(jshape[1])])?;
    check_finite("weights", w.data())?;
    let mut idx = Vec::with_capacity(j.len());
    for (i, &v) in j.iter().enumerate() {
        if v < 0 || v as usize >= palette_len || v > u16::MAX as i64 {
            let (row, col) = (i / jshape[1].max(1), i % jshape[1].max(1));
            return Err(PyValueError::new_err(format!(
                "joints[{row}, {col}] = {v} is out of range for a palette of {palette_len} matrices"
            )));
        }
        idx.push(v as u16);
    }
    Influences::new(jshape[1], idx, w.data().to_vec(), palette_len).map_err(to_py)
}

/// Shared body of lbs / dqs / rigid.
pub fn run<'py>(
    py: Python<'py>,
    method: Method,
    palette: &[Affine3A],
    influences: &Influences,
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
) -> PyResult<Skinned<'py>> {
    let n = positions.len();
    let mut out_p = vec![Vec3::ZERO; n];
    let mut out_n = vec![Vec3::ZERO; if normals.is_some() { n } else { 0 }];
    let nrm = normals.unwrap_or(&[]);
    py.detach(|| deform(method, palette, influences, positions, nrm, &mut out_p, &mut out_n)).map_err(to_py)?;
    let normals = if normals.is_some() { Some(vec3_array(py, &out_n)?) } else { None };
    Ok((vec3_array(py, &out_p)?, normals))
}

/// Parses a method name as the Python API spells it.
pub fn method(name: &str) -> PyResult<Method> {
    match name {
        "lbs" => Ok(Method::Linear),
        "dqs" => Ok(Method::DualQuat),
        "rigid" => Ok(Method::Rigid),
        _ => Err(PyValueError::new_err(format!("method: '{name}' is not one of 'lbs', 'dqs', 'rigid'"))),
    }
}

/// Skins `positions` (V,3) and optional `normals` (V,3) with `palette` (J,4,4) and per-vertex
/// `joints` (V,K) / `weights` (V,K), K any width; weights are normalised per vertex.
/// `method` is "lbs", "dqs" or "rigid". Returns `(positions, normals or None)`, float32.
#[pyfunction]
#[pyo3(signature = (method, palette, joints, weights, positions, normals=None))]
fn skin<'py>(
    py: Python<'py>,
    method: &str,
    palette: &Bound<'py, PyAny>,
    joints: &Bound<'py, PyAny>,
    weights: &Bound<'py, PyAny>,
    positions: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
) -> PyResult<Skinned<'py>> {
    let method = self::method(method)?;
    let pal = affines(palette, "palette")?;
    let pos = floats(positions, "positions", &[None, Some(3)])?;
    check_finite("positions", pos.data())?;
    let v = pos.shape[0];
    let nrm = normals.map(|n| floats(n, "normals", &[Some(v), Some(3)])).transpose()?;
    if let Some(n) = &nrm {
        check_finite("normals", n.data())?;
    }
    let inf = influences(joints, weights, v, pal.len())?;
    run(py, method, &pal, &inf, pos.vec3(), nrm.as_ref().map(|n| n.vec3()))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(skin, m)?)?;
    Ok(())
}
