//! The IPMC link model (Section 6.2): s^-0.5 a0 / (b2 s^2 + b1 s + 1).

use flagellum_core::actuator::{IpmcFilter, IpmcLink};
use flagellum_core::fractional::Complex64;
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::ToPyResult;

/// An IPMC link: Table 6.3's G_1 for `link` 1-3, or explicit a0, b2, b1.
#[pyclass(name = "IpmcLink", module = "flagellum._core")]
pub struct PyIpmcLink {
    inner: IpmcLink,
}

#[pymethods]
impl PyIpmcLink {
    #[new]
    #[pyo3(signature = (link=3, a0=None, b2=None, b1=None))]
    fn new(link: usize, a0: Option<f64>, b2: Option<f64>, b1: Option<f64>) -> PyResult<Self> {
        let base = IpmcLink::thesis(link).py()?;
        let inner = IpmcLink {
            a0: a0.unwrap_or(base.a0),
            b2: b2.unwrap_or(base.b2),
            b1: b1.unwrap_or(base.b1),
        };
        inner.validate().py()?;
        Ok(PyIpmcLink { inner })
    }

    /// (a0, b2, b1).
    #[getter]
    fn params(&self) -> (f64, f64, f64) {
        (self.inner.a0, self.inner.b2, self.inner.b1)
    }

    /// P(j w).
    fn freq_response(&self, w: f64) -> Complex64 {
        self.inner.freq_response(w)
    }

    /// Streaming discrete model: s^-0.5 by an n-pair Oustaloup filter on [w_b, w_h], Tustin.
    #[pyo3(signature = (ts=1e-3, w_b=1e-3, w_h=1e3, n=12))]
    fn discretize(&self, ts: f64, w_b: f64, w_h: f64, n: usize) -> PyResult<PyIpmcFilter> {
        Ok(PyIpmcFilter {
            inner: self.inner.discretize(ts, w_b, w_h, n).py()?,
        })
    }
}

/// The discrete IPMC model: voltage samples in, deflection out.
#[pyclass(name = "IpmcFilter", module = "flagellum._core")]
pub struct PyIpmcFilter {
    inner: IpmcFilter,
}

#[pymethods]
impl PyIpmcFilter {
    /// One sample.
    fn step(&mut self, v: f64) -> f64 {
        self.inner.step(v)
    }

    /// A whole voltage signal (continuing from the current state).
    fn filter<'py>(
        &mut self,
        py: Python<'py>,
        v: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let y: Vec<f64> = v.as_slice()?.iter().map(|x| self.inner.step(*x)).collect();
        Ok(y.into_pyarray(py))
    }

    /// Discrete frequency response at w (rad/s).
    fn freq_response(&self, w: f64) -> Complex64 {
        self.inner.freq_response(w)
    }

    /// Zeroes the state.
    fn reset(&mut self) {
        self.inner.reset()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyIpmcLink>()?;
    m.add_class::<PyIpmcFilter>()?;
    Ok(())
}
