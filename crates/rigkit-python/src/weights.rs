//! Automatic skin weights (bone heat) and centre-of-rotation skinning on numpy arrays.

use crate::RigkitError;
use glam::{Affine3A, Vec3};
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rigkit::skin::cor::{centres, deform_cor};
use rigkit::skin::{heat_weights, BoneSegment, HeatOptions, Influences};

use crate::arrays::{affines, floats, vec3_array};
use crate::skinning::{influences, vertices};

/// Joints (V,K) uint16, weights (V,K) float32 and the report dict of a weight computation.
type Weights<'py> = (
    Bound<'py, PyArray2<u16>>,
    Bound<'py, PyArray2<f32>>,
    Bound<'py, PyDict>,
);
use crate::to_py;

/// Reads (F,3) triangle indices of any integer dtype.
fn faces(obj: &Bound<'_, PyAny>) -> PyResult<Vec<u32>> {
    macro_rules! try_dtype {
        ($($t:ty),*) => {$(
            if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, $t>>() {
                if a.shape()[1] != 3 {
                    return Err(RigkitError::new_err(format!("faces: expected shape (F, 3), got {:?}", a.shape())));
                }
                let mut out = Vec::with_capacity(a.len());
                for &x in a.as_array().iter() {
                    let i = u32::try_from(x).map_err(|_| RigkitError::new_err(format!("faces: index {x} is not a vertex index")))?;
                    out.push(i);
                }
                return Ok(out);
            }
        )*};
    }
    try_dtype!(i64, i32, u32, u16, u64, u8, i16);
    Err(RigkitError::new_err(
        "faces: expected a 2-D integer numpy array of shape (F, 3)",
    ))
}

/// Bone-heat weights of the mesh `vertices` (V,3) / `faces` (F,3) for `bones` (B,2,3): each
/// bone's head and tail, in the vertices' space. `parents` (B,) optional, -1 for none.
/// Returns `(joints (V,K) uint16, weights (V,K) float32, report dict)`; joint b is `bones[b]`.
#[pyfunction]
#[pyo3(signature = (vertices, faces, bones, parents=None, max_influences=4, prune=0.05))]
fn heat<'py>(
    py: Python<'py>,
    vertices: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    bones: &Bound<'py, PyAny>,
    parents: Option<Vec<i64>>,
    max_influences: usize,
    prune: f32,
) -> PyResult<Weights<'py>> {
    let (pos, _) = self::vertices(vertices, None, None)?;
    let idx = self::faces(faces)?;
    let b = floats(bones, "bones", &[None, Some(2), Some(3)])?;
    let count = b.shape[0];
    if let Some(p) = &parents {
        if p.len() != count {
            return Err(RigkitError::new_err(format!(
                "parents: has {} entries for {count} bones",
                p.len()
            )));
        }
    }
    let d = b.data();
    let segments: Vec<BoneSegment> = (0..count)
        .map(|i| BoneSegment {
            palette_index: i as u16,
            head: Vec3::from_slice(&d[i * 6..i * 6 + 3]),
            tail: Vec3::from_slice(&d[i * 6 + 3..i * 6 + 6]),
            parent: parents
                .as_ref()
                .and_then(|p| usize::try_from(p[i]).ok())
                .filter(|&p| p < count),
        })
        .collect();
    let options = HeatOptions {
        max_influences,
        prune,
        ..HeatOptions::default()
    };
    let positions = pos.vec3();
    let h = py
        .detach(|| heat_weights(positions, &idx, &segments, &options))
        .map_err(to_py)?;
    let (n, k) = (h.influences.vertex_count(), h.influences.width());
    let joints = PyArray1::from_slice(py, h.influences.joints()).reshape([n, k])?;
    let weights = PyArray1::from_slice(py, h.influences.weights()).reshape([n, k])?;
    let r = h.report;
    let report = PyDict::new(py);
    report.set_item("vertices", r.vertices)?;
    report.set_item("heat_vertices", r.heat_vertices)?;
    report.set_item("fallback_vertices", r.fallback_vertices)?;
    report.set_item("unseen_vertices", r.unseen_vertices)?;
    report.set_item("parts", r.parts)?;
    report.set_item("fallback_parts", r.fallback_parts)?;
    report.set_item("degenerate_triangles", r.degenerate_triangles)?;
    report.set_item("nonmanifold_edges", r.nonmanifold_edges)?;
    report.set_item("boundary_edges", r.boundary_edges)?;
    report.set_item("clamped_edges", r.clamped_edges)?;
    Ok((joints, weights, report))
}

/// Centre-of-rotation skinning of `positions` (V,3) / `faces` (F,3) with `palette` (J,4,4) and
/// `joints` / `weights` (V,K): the centres are computed from the weights over the faces, then
/// each vertex turns about its centre. Returns `(positions, normals or None)`, float32.
#[pyfunction]
#[pyo3(signature = (palette, joints, weights, positions, faces, normals=None, threads=None))]
#[allow(clippy::too_many_arguments)]
#[allow(clippy::type_complexity)]
fn skin_cor<'py>(
    py: Python<'py>,
    palette: &Bound<'py, PyAny>,
    joints: &Bound<'py, PyAny>,
    weights: &Bound<'py, PyAny>,
    positions: &Bound<'py, PyAny>,
    faces: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<crate::skinning::Skinned<'py>> {
    let pal = affines(palette, "palette")?;
    let (pos, nrm) = vertices(positions, normals, None)?;
    let inf = influences(joints, weights, Some(pos.shape[0]), Some(pal.len()))?;
    let idx = self::faces(faces)?;
    let (p, n) = run_cor(
        py,
        &pal,
        &inf,
        pos.vec3(),
        &idx,
        nrm.as_ref().map(|n| n.vec3()),
        threads,
    )?;
    Ok((p, n))
}

/// Centres, then CoR skinning, with the GIL released; shared with `SkinnedMesh.skin(method="cor")`.
pub fn run_cor<'py>(
    py: Python<'py>,
    palette: &[Affine3A],
    influences: &Influences,
    positions: &[Vec3],
    indices: &[u32],
    normals: Option<&[Vec3]>,
    threads: Option<usize>,
) -> PyResult<crate::skinning::Skinned<'py>> {
    if threads == Some(0) {
        return Err(RigkitError::new_err("threads: must be at least 1"));
    }
    let threads = threads.unwrap_or(usize::MAX);
    let nrm = normals.unwrap_or(&[]);
    let (p, n) = py
        .detach(|| -> rigkit::Result<(Vec<Vec3>, Vec<Vec3>)> {
            let cs = centres(positions, indices, influences)?;
            let mut p = vec![Vec3::ZERO; positions.len()];
            let mut n = vec![Vec3::ZERO; nrm.len()];
            deform_cor(
                threads, palette, influences, &cs, positions, nrm, &mut p, &mut n,
            )?;
            Ok((p, n))
        })
        .map_err(to_py)?;
    let p = vec3_array(py, &p)?;
    let n = match normals {
        Some(_) => Some(vec3_array(py, &n)?),
        None => None,
    };
    Ok((p, n))
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(heat, m)?)?;
    m.add_function(wrap_pyfunction!(skin_cor, m)?)?;
    Ok(())
}
