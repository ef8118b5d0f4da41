//! PyO3 bindings of `flagellum-core`, built by maturin into the private
//! module `flagellum._core`. This crate only checks arguments, converts numpy
//! buffers, releases the GIL around long work and maps errors:
//! [`flagellum_core::Error::InvalidConfig`] and `InvalidInput` become
//! `ValueError`, `Numerical` becomes `RuntimeError`, `Interrupted` (Ctrl-C,
//! see `interrupt`) becomes `KeyboardInterrupt`.

mod cardio;
mod config;
mod env;
mod env_schema;
mod fractional;
mod guidance;
mod interrupt;
mod ipmc;
mod ipmc_robot;
mod joint_control;
mod swimmer;
mod vessel;
mod waveform;

use flagellum_core::Error;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Maps a core error to the Python exception it stands for.
pub(crate) fn to_py(e: Error) -> PyErr {
    match e {
        Error::InvalidConfig { .. } | Error::InvalidInput { .. } => {
            PyValueError::new_err(e.to_string())
        }
        Error::Numerical(_) => PyRuntimeError::new_err(e.to_string()),
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
    }
}

/// A `ValueError` naming the bad argument `field` (through [`to_py`], like every error).
pub(crate) fn invalid_input(field: &str, reason: impl Into<String>) -> PyErr {
    to_py(Error::input(field, reason))
}

/// Result conversion used by every binding.
pub(crate) trait ToPyResult<T> {
    fn py(self) -> PyResult<T>;
}

impl<T> ToPyResult<T> for flagellum_core::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py)
    }
}

/// The compiled core of flagellum.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    cardio::register(m)?;
    config::register(m)?;
    waveform::register(m)?;
    swimmer::register(m)?;
    fractional::register(m)?;
    guidance::register(m)?;
    env::register(m)?;
    joint_control::register(m)?;
    ipmc::register(m)?;
    ipmc_robot::register(m)?;
    vessel::register(m)?;
    Ok(())
}
