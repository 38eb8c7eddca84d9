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
mod skinning;
mod weights;

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;

create_exception!(
    _rigkit,
    RigkitError,
    PyException,
    "Base class of every error rigkit raises."
);
create_exception!(
    _rigkit,
    FileFormatError,
    RigkitError,
    "A file could not be read: the message names the file, the element and the problem."
);

/// Maps a core error to the matching Python exception, keeping the core's message.
pub(crate) fn to_py(e: rigkit::Error) -> PyErr {
    match &e {
        rigkit::Error::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => {
                pyo3::exceptions::PyFileNotFoundError::new_err(e.to_string())
            }
            _ => pyo3::exceptions::PyOSError::new_err(e.to_string()),
        },
        rigkit::Error::Format { .. } => FileFormatError::new_err(e.to_string()),
        rigkit::Error::Invalid { .. } => PyValueError::new_err(e.to_string()),
    }
}

#[pymodule]
fn _rigkit(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RigkitError", py.get_type::<RigkitError>())?;
    m.add("FileFormatError", py.get_type::<FileFormatError>())?;
    asset::register(m)?;
    batch::register(m)?;
    skinning::register(m)?;
    ik::register(m)?;
    layers::register(m)?;
    crowd::register(m)?;
    convert::register(m)?;
    expressive::register(m)?;
    motion::register(m)?;
    weights::register(m)?;
    Ok(())
}
