//! lut-core's errors as Python exceptions, file errors as `OSError`, and panics caught.

use pyo3::exceptions::{
    PyFileNotFoundError, PyOSError, PyPermissionError, PyRuntimeError, PyValueError,
};
use pyo3::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::Path;

/// A lut-core error as a `ValueError` with lut-core's message.
pub fn value_error(e: lut_core::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A lut-core error about the file at `path`, its name first.
pub fn file_value_error(path: &Path, e: lut_core::Error) -> PyErr {
    PyValueError::new_err(format!("{}: {e}", path.display()))
}

/// A file that could not be read or written, as the `OSError` subclass its kind says.
pub fn os_error(path: &Path, what: &str, e: std::io::Error) -> PyErr {
    let message = format!("{}: cannot {what}: {e}", path.display());
    match e.kind() {
        std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// Reads a whole file.
pub fn read_bytes(path: &Path) -> PyResult<Vec<u8>> {
    std::fs::read(path).map_err(|e| os_error(path, "read it", e))
}

/// Reads a whole text file; text that is not UTF-8 is a `ValueError`.
pub fn read_text(path: &Path) -> PyResult<String> {
    String::from_utf8(read_bytes(path)?).map_err(|e| {
        PyValueError::new_err(format!(
            "{}: not UTF-8 text (byte {} is not valid UTF-8)",
            path.display(),
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Writes a whole file.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> PyResult<()> {
    std::fs::write(path, bytes).map_err(|e| os_error(path, "write it", e))
}

/// Runs lut-core's work with the GIL released; a panic comes back as a `RuntimeError`.
pub fn detached<T, F>(py: Python<'_>, work: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce() -> PyResult<T> + Send,
{
    py.detach(|| caught(work))
}

/// Runs `work`; a panic comes back as a `RuntimeError` with its message.
pub fn caught<T>(work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch_unwind(AssertUnwindSafe(work)).unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic without a message".into());
        Err(PyRuntimeError::new_err(format!(
            "internal error in lut-core (please report it): {message}"
        )))
    })
}
