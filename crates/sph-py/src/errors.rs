//! The errors Python sees: `CaseError` (a `ValueError`) for a case that does not parse or does
//! not check, the `OSError` subclass that fits for a file that cannot be read. Messages are the
//! CLI's: `<file>: <error>`.

use std::io::ErrorKind;

use pyo3::exceptions::{PyFileNotFoundError, PyIsADirectoryError, PyOSError, PyPermissionError, PyValueError};
use pyo3::{PyErr, create_exception};

create_exception!(
    sph_py,
    CaseError,
    PyValueError,
    "A case that does not parse, an override that does not fit, or a value out of range. \
     The message names the file (where there is one), the key and the value at fault."
);

/// `message` prefixed with `source` (the case file, or nothing for text given directly).
pub fn with_source(source: &str, message: impl std::fmt::Display) -> String {
    if source.is_empty() {
        message.to_string()
    } else {
        format!("{source}: {message}")
    }
}

/// The Python exception for a core error about the case from `source`.
pub fn case_error(source: &str, e: sph_core::Error) -> PyErr {
    let message = with_source(source, &e);
    match e {
        sph_core::Error::Io { source, .. } | sph_core::Error::CaseFile(source) => io_error(source.kind(), message),
        _ => CaseError::new_err(message),
    }
}

/// The `OSError` subclass for an I/O error of `kind` (text that is not UTF-8 is a `CaseError`).
pub fn io_error(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        ErrorKind::IsADirectory => PyIsADirectoryError::new_err(message),
        ErrorKind::InvalidData => CaseError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// What a caught panic said.
pub fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_default()
}
