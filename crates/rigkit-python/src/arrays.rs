//! numpy arrays in and out: shape and dtype checks that name the argument, float64 or float32,
//! any memory order (converted once; zero-copy when already float32 and C-contiguous).

use crate::RigkitError;
use numpy::ndarray::ArrayViewD;
use numpy::{PyArray2, PyArray3, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// A float array read from Python: the float32 C-contiguous array itself (borrowed, zero-copy) or
/// a row-major f32 copy of anything else, with its shape.
pub struct Floats<'py> {
    data: Data<'py>,
    pub shape: Vec<usize>,
}

enum Data<'py> {
    Borrowed(PyReadonlyArrayDyn<'py, f32>),
    Owned(Vec<f32>),
}

impl Floats<'_> {
    pub fn data(&self) -> &[f32] {
        match &self.data {
            Data::Borrowed(a) => a.as_slice().unwrap_or(&[]),
            Data::Owned(v) => v,
        }
    }

    /// The data as an owned vector (a copy only when it was borrowed).
    pub fn into_vec(self) -> Vec<f32> {
        match self.data {
            Data::Borrowed(a) => a.as_slice().map(<[f32]>::to_vec).unwrap_or_default(),
            Data::Owned(v) => v,
        }
    }

    /// The data as glam vectors (the last axis must be 3).
    pub fn vec3(&self) -> &[glam::Vec3] {
        bytemuck::cast_slice(self.data())
    }
}

fn flat_f32(view: ArrayViewD<'_, f32>) -> Vec<f32> {
    view.iter().copied().collect()
}

/// Reads a float32/float64 array of the given shape; `None` in `shape` accepts any length.
pub fn floats<'py>(
    obj: &Bound<'py, PyAny>,
    name: &str,
    shape: &[Option<usize>],
) -> PyResult<Floats<'py>> {
    let (data, dims) = if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f32>>() {
        let dims = a.shape().to_vec();
        let data = if a.is_c_contiguous() {
            Data::Borrowed(a)
        } else {
            Data::Owned(flat_f32(a.as_array()))
        };
        (data, dims)
    } else if let Ok(a) = obj.extract::<PyReadonlyArrayDyn<'py, f64>>() {
        (
            Data::Owned(a.as_array().iter().map(|&v| v as f32).collect()),
            a.shape().to_vec(),
        )
    } else if let Ok(a) = obj
        .py()
        .import("numpy")
        .and_then(|np| np.call_method1("asarray", (obj, "float64")))
        .and_then(|a| {
            a.extract::<PyReadonlyArrayDyn<'py, f64>>()
                .map_err(PyErr::from)
        })
    {
        // Lists, tuples and other array-likes of numbers.
        (
            Data::Owned(a.as_array().iter().map(|&v| v as f32).collect()),
            a.shape().to_vec(),
        )
    } else {
        return Err(RigkitError::new_err(format!(
            "{name}: expected a float array (or array-like) of shape {}",
            describe(shape)
        )));
    };
    check_shape(name, &dims, shape)?;
    Ok(Floats { data, shape: dims })
}

fn describe(shape: &[Option<usize>]) -> String {
    let parts: Vec<String> = shape
        .iter()
        .map(|d| d.map_or("N".to_string(), |n| n.to_string()))
        .collect();
    format!("({})", parts.join(", "))
}

fn check_shape(name: &str, dims: &[usize], shape: &[Option<usize>]) -> PyResult<()> {
    let ok = dims.len() == shape.len()
        && dims
            .iter()
            .zip(shape)
            .all(|(d, s)| s.is_none_or(|s| s == *d));
    if ok {
        Ok(())
    } else {
        Err(RigkitError::new_err(format!(
            "{name}: has shape {dims:?}, expected {}",
            describe(shape)
        )))
    }
}

/// Checks that every value is finite, naming the argument and the first bad element.
pub fn check_finite(name: &str, data: &[f32]) -> PyResult<()> {
    if all_finite(data) {
        return Ok(());
    }
    match data.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(RigkitError::new_err(format!(
            "{name}: element {i} is not finite ({})",
            data[i]
        ))),
        None => Ok(()),
    }
}

/// Whether no value is infinite or NaN, by the AVX2 build of [`all_finite_in`] when the CPU has it
/// (8 lanes instead of the baseline's 4: this pass runs on every skinning call).
fn all_finite(data: &[f32]) -> bool {
    #[cfg(target_arch = "x86_64")]
    if rigkit::cpu::simd_level() >= rigkit::cpu::SimdLevel::Avx2 {
        /// [`all_finite_in`] compiled for AVX2 (callable where the CPU has it).
        #[target_feature(enable = "avx2")]
        fn avx2(data: &[f32]) -> bool {
            all_finite_in(data)
        }
        // SAFETY: rigkit detected AVX2, the function's feature.
        return unsafe { avx2(data) };
    }
    all_finite_in(data)
}

/// A branch-free pass that vectorises (NaN fails the comparison too).
#[inline(always)]
fn all_finite_in(data: &[f32]) -> bool {
    data.iter()
        .fold(true, |ok, v| ok & (v.abs() < f32::INFINITY))
}

/// A new (n, 3) float32 array from glam vectors.
pub fn vec3_array<'py>(py: Python<'py>, v: &[glam::Vec3]) -> PyResult<Bound<'py, PyArray2<f32>>> {
    let flat: &[f32] = bytemuck::cast_slice(v);
    numpy::PyArray1::from_slice(py, flat).reshape([v.len(), 3])
}

/// A new (n, 4, 4) float32 array of column-major glam matrices, written row-major as numpy expects.
pub fn mat4_array<'py>(
    py: Python<'py>,
    m: &[glam::Affine3A],
) -> PyResult<Bound<'py, PyArray3<f32>>> {
    let flat: Vec<f32> = m
        .iter()
        .flat_map(|a| glam::Mat4::from(*a).transpose().to_cols_array())
        .collect();
    numpy::PyArray1::from_vec(py, flat).reshape([m.len(), 4, 4])
}

/// Reads (n, 4, 4) matrices (row-major rows, last row 0 0 0 1) into affine transforms.
pub fn affines(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<glam::Affine3A>> {
    let f = floats(obj, name, &[None, Some(4), Some(4)])?;
    check_finite(name, f.data())?;
    f.data()
        .chunks_exact(16)
        .enumerate()
        .map(|(i, r)| {
            if r[12].abs() > 1e-6
                || r[13].abs() > 1e-6
                || r[14].abs() > 1e-6
                || (r[15] - 1.0).abs() > 1e-6
            {
                return Err(RigkitError::new_err(format!(
                    "{name}[{i}]: last row is not (0, 0, 0, 1): not an affine transform"
                )));
            }
            let m = glam::Mat4::from_cols_array(&[
                r[0], r[4], r[8], r[12], r[1], r[5], r[9], r[13], r[2], r[6], r[10], r[14], r[3],
                r[7], r[11], r[15],
            ]);
            Ok(glam::Affine3A::from_mat4(m))
        })
        .collect()
}

/// Marks a new array read-only (`flags.writeable = False`) and returns it: getters hand out
/// copies, and an edit to a copy would vanish without a word, so numpy refuses it instead.
pub fn frozen<'py, T>(array: Bound<'py, T>) -> PyResult<Bound<'py, T>> {
    array
        .as_any()
        .getattr("flags")?
        .setattr("writeable", false)?;
    Ok(array)
}
