//! The package's exceptions (defined in Python, `batting._errors`) raised from Rust.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::api::{self, ErrorClass};
use crate::convert::Bad;

fn raise<'py, A: pyo3::call::PyCallArgs<'py>>(py: Python<'py>, class: &str, args: A) -> PyErr {
    let made = py
        .import("batting._errors")
        .and_then(|m| m.getattr(class))
        .and_then(|c| c.call1(args));
    match made {
        Ok(e) => PyErr::from_value(e),
        Err(e) => e,
    }
}

/// `batting.BadInput(message)`.
pub fn bad_input(py: Python<'_>, message: impl Into<String>) -> PyErr {
    raise(py, "BadInput", (message.into(),))
}

/// `batting.InternalError(message)`: a broken invariant (a bug).
pub fn internal(py: Python<'_>, message: impl Into<String>) -> PyErr {
    raise(py, "InternalError", (message.into(),))
}

/// A conversion error as `BadInput`.
pub fn from_bad(py: Python<'_>, b: &Bad) -> PyErr {
    bad_input(py, b.message())
}

/// A planner error as `BadInput` (parse and field errors: the CLI's exit 2),
/// `InternalError` (a broken invariant: a bug) or `NoPlan` (everything else: exit 1), with
/// the reason, the error's kind and its quantities.
pub fn from_error(py: Python<'_>, e: &api::Error) -> PyErr {
    match api::classify(e) {
        ErrorClass::BadInput => bad_input(py, e.to_string()),
        ErrorClass::Internal => internal(py, e.to_string()),
        ErrorClass::NoPlan {
            reason,
            kind,
            quantities,
        } => {
            let q = PyDict::new(py);
            for (k, v) in quantities {
                if let Err(err) = q.set_item(k, v) {
                    return err;
                }
            }
            if let Some(code) = api::reason_code(e)
                && let Err(err) = q.set_item("code", code)
            {
                return err;
            }
            raise(py, "NoPlan", (e.to_string(), reason, kind, q))
        }
    }
}
