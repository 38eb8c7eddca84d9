//! Low-level skinning on any data: palette, per-vertex joints and weights of any width.

use crate::RigkitError;
use glam::{Affine3A, Vec3};
use numpy::{PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use rigkit::skin::{Influences, Method, SkinningJob};

use crate::arrays::{affines, check_finite, floats, Floats};
use crate::to_py;

pub(crate) type Skinned<'py> = (Bound<'py, PyArray2<f32>>, Option<Bound<'py, PyArray2<f32>>>);

/// Per-vertex joint indices and weights, validated and normalised once: build it when the same
/// mesh is skinned many times (every frame), so that only the palette changes between calls.
#[pyclass(module = "rigkit.skin", name = "Influences")]
pub struct PyInfluences {
    pub inner: Influences,
}

#[pymethods]
impl PyInfluences {
    /// `joints` (V,K) integers, `weights` (V,K) floats, K any width; weights are normalised per
    /// vertex, and a vertex whose weights sum to zero raises ValueError.
    #[new]
    fn new(joints: &Bound<'_, PyAny>, weights: &Bound<'_, PyAny>) -> PyResult<Self> {
        Ok(PyInfluences {
            inner: influences(joints, weights, None, None)?,
        })
    }

    /// Influences per vertex (K).
    #[getter]
    fn width(&self) -> usize {
        self.inner.width()
    }

    #[getter]
    fn vertex_count(&self) -> usize {
        self.inner.vertex_count()
    }

    /// Skins `positions` (V,3) and optional `normals` with a (J,4,4) palette; `method` is
    /// "lbs", "dqs" or "rigid"; `threads` as for `rigkit.skin.lbs`. Returns `(positions, normals
    /// or None)`, float32. Joints and weights are not checked again.
    #[pyo3(signature = (palette, positions, normals=None, method="lbs", threads=None))]
    fn skin<'py>(
        &self,
        py: Python<'py>,
        palette: &Bound<'py, PyAny>,
        positions: &Bound<'py, PyAny>,
        normals: Option<&Bound<'py, PyAny>>,
        method: &str,
        threads: Option<usize>,
    ) -> PyResult<Skinned<'py>> {
        let method = self::method(method)?;
        let pal = affines(palette, "palette")?;
        let (pos, nrm) = vertices(positions, normals, Some(self.inner.vertex_count()))?;
        run(
            py,
            method,
            &pal,
            &self.inner,
            pos.vec3(),
            nrm.as_ref().map(|n| n.vec3()),
            threads,
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Influences({} vertices × {})",
            self.inner.vertex_count(),
            self.inner.width()
        )
    }
}

/// Reads (V, K) joint indices of any integer dtype as palette indices below `limit` (returned with
/// V and K), converting and range-checking in one pass (the culprit is looked for only when there is one).
fn joint_indices(
    obj: &Bound<'_, PyAny>,
    vertices: Option<usize>,
    limit: usize,
) -> PyResult<(Vec<u16>, usize, usize)> {
    macro_rules! try_dtype {
        ($($t:ty),*) => {$(
            if let Ok(a) = obj.extract::<PyReadonlyArray2<'_, $t>>() {
                let (v, k) = (a.shape()[0], a.shape()[1]);
                if vertices.is_some_and(|n| n != v) {
                    return Err(RigkitError::new_err(format!("joints: has {v} rows, expected {}", vertices.unwrap_or(0))));
                }
                // A negative index wraps to a huge one, so one unsigned comparison checks both ends.
                let out_of_range = |x: $t| (x as i64 as u64) >= limit as u64;
                // Row-major (`as_slice` would also take a Fortran-ordered array, in memory order).
                let (idx, bad) = match a.as_slice() {
                    Ok(s) if a.is_c_contiguous() => {
                        (s.iter().map(|&x| x as u16).collect::<Vec<_>>(), s.iter().fold(false, |b, &x| b | out_of_range(x)))
                    }
                    _ => {
                        let view = a.as_array();
                        (view.iter().map(|&x| x as u16).collect(), view.iter().any(|&x| out_of_range(x)))
                    }
                };
                if bad {
                    if let Some(((row, col), x)) = a.as_array().indexed_iter().find(|(_, &x)| out_of_range(x)) {
                        return Err(RigkitError::new_err(format!("joints[{row}, {col}] = {x} is out of range for a palette of {limit} matrices")));
                    }
                }
                return Ok((idx, v, k));
            }
        )*};
    }
    try_dtype!(u16, i32, i64, u8, u32, i16, u64);
    Err(RigkitError::new_err(
        "joints: expected a 2-D integer numpy array of shape (V, K)",
    ))
}

/// Builds influences from (V, K) joints and weights; indices are checked against `palette_len`
/// when given (else the palette must cover the largest index when skinning).
pub fn influences(
    joints: &Bound<'_, PyAny>,
    weights: &Bound<'_, PyAny>,
    vertices: Option<usize>,
    palette_len: Option<usize>,
) -> PyResult<Influences> {
    let limit = palette_len.unwrap_or(u16::MAX as usize + 1);
    let (idx, v, width) = joint_indices(joints, vertices, limit)?;
    let w = floats(weights, "weights", &[Some(v), Some(width)])?;
    check_finite("weights", w.data())?;
    let len = palette_len.unwrap_or_else(|| idx.iter().map(|&x| x as usize + 1).max().unwrap_or(1));
    Influences::new(width, idx, w.into_vec(), len).map_err(to_py)
}

/// Reads (V,3) positions and optional normals, finite, with `vertices` rows when given.
pub(crate) fn vertices<'py>(
    positions: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
    vertices: Option<usize>,
) -> PyResult<(Floats<'py>, Option<Floats<'py>>)> {
    let pos = floats(positions, "positions", &[vertices, Some(3)])?;
    check_finite("positions", pos.data())?;
    let v = pos.shape[0];
    let nrm = normals
        .map(|n| floats(n, "normals", &[Some(v), Some(3)]))
        .transpose()?;
    if let Some(n) = &nrm {
        check_finite("normals", n.data())?;
    }
    Ok((pos, nrm))
}

/// Below this many vertices a call with `threads=None` runs on the calling thread alone: waking
/// a second thread costs about as much as it saves on a few tens of microseconds of work.
/// Measured on the 2-vCPU VM of BENCHMARKS.md with the 10,050-vertex cylinder
/// (docs/bench/skinning.md): in `rigkit.bench` the median call was faster on one thread for LBS
/// (34 µs against 42–47 µs on two) and for DQS (42–44 µs against 56–58 µs).
pub const SERIAL_BELOW: usize = 16_384;

/// Deforms into new numpy arrays, with the GIL released while the core works, on `threads`
/// threads (`None`: one below [`SERIAL_BELOW`] vertices, else the rayon pool's).
pub fn run<'py>(
    py: Python<'py>,
    method: Method,
    palette: &[Affine3A],
    influences: &Influences,
    positions: &[Vec3],
    normals: Option<&[Vec3]>,
    threads: Option<usize>,
) -> PyResult<Skinned<'py>> {
    let threads = match threads {
        Some(0) => return Err(RigkitError::new_err("threads: must be at least 1")),
        Some(t) => t,
        None if positions.len() < SERIAL_BELOW => 1,
        None => usize::MAX, // the whole pool: `SkinningJob` caps the count at its size
    };
    let n = positions.len();
    // SAFETY: uninitialised arrays, never seen by Python unless `deform` succeeds, and a
    // successful `deform` writes every element of both (every vertex of the outputs).
    let (out_p, out_n) = unsafe {
        (
            PyArray2::<f32>::new(py, [n, 3], false),
            normals.map(|_| PyArray2::<f32>::new(py, [n, 3], false)),
        )
    };
    {
        let mut wp = out_p.readwrite();
        let mut wn = out_n.as_ref().map(|a| a.readwrite());
        let p: &mut [Vec3] = bytemuck::cast_slice_mut(wp.as_slice_mut()?);
        let nm: &mut [Vec3] = match wn.as_mut() {
            Some(w) => bytemuck::cast_slice_mut(w.as_slice_mut()?),
            None => &mut [],
        };
        let nrm = normals.unwrap_or(&[]);
        py.detach(|| {
            SkinningJob {
                method,
                palette,
                influences,
                positions,
                normals: nrm,
                out_positions: p,
                out_normals: nm,
                threads,
            }
            .run()
        })
        .map_err(to_py)?;
    }
    Ok((out_p, out_n))
}

/// Parses a method name as the Python API spells it.
pub fn method(name: &str) -> PyResult<Method> {
    match name {
        "lbs" => Ok(Method::Linear),
        "dqs" => Ok(Method::DualQuat),
        "rigid" => Ok(Method::Rigid),
        _ => Err(RigkitError::new_err(format!(
            "method: '{name}' is not one of 'lbs', 'dqs', 'rigid'"
        ))),
    }
}

/// Skins `positions` (V,3) and optional `normals` (V,3) with `palette` (J,4,4) and per-vertex
/// `joints` (V,K) / `weights` (V,K), K any width; weights are normalised per vertex.
/// `method` is "lbs", "dqs" or "rigid"; `threads` caps the threads (None: the caller alone
/// below 16,384 vertices, else rayon's pool). Returns `(positions, normals or None)`, float32.
#[pyfunction]
#[pyo3(signature = (method, palette, joints, weights, positions, normals=None, threads=None))]
#[allow(clippy::too_many_arguments)] // the Python keyword arguments, one by one
fn skin<'py>(
    py: Python<'py>,
    method: &str,
    palette: &Bound<'py, PyAny>,
    joints: &Bound<'py, PyAny>,
    weights: &Bound<'py, PyAny>,
    positions: &Bound<'py, PyAny>,
    normals: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Skinned<'py>> {
    let method = self::method(method)?;
    let pal = affines(palette, "palette")?;
    let (pos, nrm) = vertices(positions, normals, None)?;
    let inf = influences(joints, weights, Some(pos.shape[0]), Some(pal.len()))?;
    run(
        py,
        method,
        &pal,
        &inf,
        pos.vec3(),
        nrm.as_ref().map(|n| n.vec3()),
        threads,
    )
}

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(skin, m)?)?;
    m.add_class::<PyInfluences>()?;
    Ok(())
}
