//! The Python package `batting` (the extension module `batting._batting`): the stroke
//! planner of Serra et al. (2016) from Python, numpy arrays in and out, SI units and the
//! paper's world frame. Every item of the workspace it uses is named in [`api`]; the rest
//! converts Python values strictly ([`convert`]), raises the package's exceptions
//! ([`errors`]) and defines the Python classes and functions.
//!
//! Unsafe code: PyO3's macros generate the FFI glue to CPython, which is why this crate
//! alone does not forbid `unsafe_code` (see its Cargo.toml); nothing here is written
//! `unsafe` by hand.

pub mod api;
pub mod convert;
pub mod errors;
mod plan;
mod robot;
mod studies;

use pyo3::prelude::*;

/// The extension module: classes and functions re-exported by `batting/__init__.py`.
#[pymodule]
fn _batting(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<plan::PyScenario>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<plan::PyTrajectory>()?;
    m.add_class::<plan::PySimulationReport>()?;
    m.add_class::<studies::PyReplanner>()?;
    m.add_class::<robot::PyRobot>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(plan::_plan_from_state, m)?)?;
    m.add_function(wrap_pyfunction!(plan::_report_from_dict, m)?)?;
    m.add_function(wrap_pyfunction!(studies::fit_track, m)?)?;
    m.add_function(wrap_pyfunction!(studies::batch, m)?)?;
    m.add_function(wrap_pyfunction!(studies::robustness, m)?)?;
    m.add_function(wrap_pyfunction!(studies::robustness_trials, m)?)?;
    m.add_function(wrap_pyfunction!(studies::robustness_report, m)?)?;
    m.add_function(wrap_pyfunction!(studies::continuity_tolerance, m)?)?;
    Ok(())
}
