//! The `rigkit` Python package's native module. Thin: each function converts numpy arrays, calls
//! the core with the GIL released, and turns the core's errors into Python exceptions.

mod arrays;
mod asset;
mod batch;
mod convert;
mod crowd;
mod expressive;
mod ik;
mod layers;
mod motion;
mod physics;
mod skinning;
mod weights;

use pyo3::create_exception;
use pyo3::exceptions::{PyFileNotFoundError, PyKeyError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

create_exception!(
    _rigkit,
    RigkitError,
    PyValueError,
    "Base class of every error rigkit raises (a ValueError, so `except ValueError` still catches it)."
);
create_exception!(
    _rigkit,
    FileFormatError,
    RigkitError,
    "A file could not be read: the message names the file, the element and the problem."
);

/// `RigkitError` subclasses that are also the built-in exception old code catches:
/// `RigkitFileNotFoundError` (a `FileNotFoundError`), `RigkitOSError` (an `OSError`) and
/// `RigkitKeyError` (a `KeyError`), made once per interpreter.
struct Mixed {
    not_found: Py<PyType>,
    os: Py<PyType>,
    key: Py<PyType>,
}

static MIXED: PyOnceLock<Mixed> = PyOnceLock::new();

fn mixed(py: Python<'_>) -> PyResult<&Mixed> {
    MIXED.get_or_try_init(py, || {
        let make = |name: &str, other: Bound<'_, PyType>, doc: &str| -> PyResult<Py<PyType>> {
            let bases = PyTuple::new(py, [py.get_type::<RigkitError>(), other])?;
            let ns = PyDict::new(py);
            ns.set_item("__doc__", doc)?;
            ns.set_item("__module__", "rigkit")?;
            let t = py.get_type::<PyType>().call1((name, bases, ns))?;
            Ok(t.cast_into::<PyType>()?.unbind())
        };
        Ok(Mixed {
            not_found: make(
                "RigkitFileNotFoundError",
                py.get_type::<PyFileNotFoundError>(),
                "A file rigkit was asked to read does not exist.",
            )?,
            os: make(
                "RigkitOSError",
                py.get_type::<PyOSError>(),
                "A file could not be read or written.",
            )?,
            key: make(
                "RigkitKeyError",
                py.get_type::<PyKeyError>(),
                "A name (joint, clip) that the object does not have.",
            )?,
        })
    })
}

/// A `RigkitError` that is also a `KeyError` (lookups by name).
pub(crate) fn key_error(message: String) -> PyErr {
    Python::attach(|py| match mixed(py) {
        Ok(m) => PyErr::from_type(m.key.bind(py).clone(), message),
        Err(e) => e,
    })
}

/// Maps a core error to the matching Python exception, keeping the core's message. Every one is
/// a `RigkitError`; I/O errors are also `OSError` (`FileNotFoundError` for a missing file).
pub(crate) fn to_py(e: rigkit::Error) -> PyErr {
    match &e {
        rigkit::Error::Io { source, .. } => Python::attach(|py| {
            let m = match mixed(py) {
                Ok(m) => m,
                Err(err) => return err,
            };
            let t = match source.kind() {
                std::io::ErrorKind::NotFound => &m.not_found,
                _ => &m.os,
            };
            let errno = source.raw_os_error().unwrap_or(0);
            PyErr::from_type(t.bind(py).clone(), (errno, e.to_string()))
        }),
        rigkit::Error::Format { .. } => FileFormatError::new_err(e.to_string()),
        rigkit::Error::Invalid { .. } => RigkitError::new_err(e.to_string()),
    }
}

#[pymodule]
fn _rigkit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RigkitError", py.get_type::<RigkitError>())?;
    m.add("FileFormatError", py.get_type::<FileFormatError>())?;
    let mixed = mixed(py)?;
    m.add("RigkitFileNotFoundError", mixed.not_found.bind(py))?;
    m.add("RigkitOSError", mixed.os.bind(py))?;
    m.add("RigkitKeyError", mixed.key.bind(py))?;
    asset::register(m)?;
    batch::register(m)?;
    skinning::register(m)?;
    ik::register(m)?;
    layers::register(m)?;
    crowd::register(m)?;
    convert::register(m)?;
    expressive::register(m)?;
    motion::register(m)?;
    physics::register(m)?;
    weights::register(m)?;
    Ok(())
}
