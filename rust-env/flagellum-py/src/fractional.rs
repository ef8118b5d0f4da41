//! Fractional-order tools: Mittag-Leffler, Grunwald-Letnikov, Oustaloup.

use flagellum_core::fractional::{self as fr, Complex64, GlDerivative, Oustaloup, OustaloupFilter};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;

use crate::ToPyResult;

/// E_{alpha,beta}(z) for real z; ValueError for alpha outside (0, 10].
#[pyfunction]
#[pyo3(signature = (alpha, beta, z))]
fn mittag_leffler(alpha: f64, beta: f64, z: f64) -> PyResult<f64> {
    fr::try_mittag_leffler(alpha, beta, z).py()
}

/// E_{alpha,beta}(z) for complex z (NaN where it cannot be evaluated).
#[pyfunction]
fn mittag_leffler_complex(alpha: f64, beta: f64, z: Complex64) -> Complex64 {
    fr::mittag_leffler_complex(alpha, beta, z)
}

/// Batch Grunwald-Letnikov derivative of order mu of uniform samples (step h)
/// with a memory window of `window` samples (default: the whole record).
#[pyfunction]
#[pyo3(signature = (mu, h, samples, window=None))]
fn gl_derivative<'py>(
    py: Python<'py>,
    mu: f64,
    h: f64,
    samples: PyReadonlyArray1<'py, f64>,
    window: Option<usize>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let s = samples.as_slice()?;
    let w = window.unwrap_or(s.len().max(1));
    Ok(fr::gl_derivative(mu, h, s, w).py()?.into_pyarray(py))
}

/// Oustaloup's approximation of s^gamma on [w_b, w_h] with n pole/zero
/// pairs: a dict with `zeros`, `poles` (rad/s, roots at -value), `gain`,
/// `num`, `den` (polynomial coefficients, highest power first).
#[pyfunction]
fn oustaloup<'py>(
    py: Python<'py>,
    gamma: f64,
    w_b: f64,
    w_h: f64,
    n: usize,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    let o = Oustaloup::new(gamma, w_b, w_h, n).py()?;
    let (num, den) = o.polynomials();
    let d = pyo3::types::PyDict::new(py);
    d.set_item("zeros", o.zeros.clone().into_pyarray(py))?;
    d.set_item("poles", o.poles.clone().into_pyarray(py))?;
    d.set_item("gain", o.gain)?;
    d.set_item("num", num.into_pyarray(py))?;
    d.set_item("den", den.into_pyarray(py))?;
    Ok(d)
}

/// Streaming Grunwald-Letnikov derivative (ring buffer of `window` samples).
#[pyclass(name = "GlDerivative", module = "flagellum._core")]
pub struct PyGlDerivative {
    inner: GlDerivative,
}

#[pymethods]
impl PyGlDerivative {
    #[new]
    fn new(mu: f64, h: f64, window: usize) -> PyResult<Self> {
        Ok(PyGlDerivative {
            inner: GlDerivative::new(mu, h, window).py()?,
        })
    }

    /// Pushes one sample, returns D^mu at its time.
    fn step(&mut self, x: f64) -> f64 {
        self.inner.step(x)
    }

    /// Forgets the history.
    fn reset(&mut self) {
        self.inner.reset()
    }
}

/// Oustaloup s^gamma on [w_b, w_h] (n pairs), Tustin-discretized with sample time ts.
#[pyclass(name = "OustaloupFilter", module = "flagellum._core")]
pub struct PyOustaloupFilter {
    cont: Oustaloup,
    inner: OustaloupFilter,
}

#[pymethods]
impl PyOustaloupFilter {
    #[new]
    fn new(gamma: f64, w_b: f64, w_h: f64, n: usize, ts: f64) -> PyResult<Self> {
        let cont = Oustaloup::new(gamma, w_b, w_h, n).py()?;
        let inner = cont.discretize(ts).py()?;
        Ok(PyOustaloupFilter { cont, inner })
    }

    /// One input sample in, one output sample out.
    fn step(&mut self, u: f64) -> f64 {
        self.inner.step(u)
    }

    /// Filters a whole signal (continuing from the current state).
    fn filter<'py>(
        &mut self,
        py: Python<'py>,
        u: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let y: Vec<f64> = u.as_slice()?.iter().map(|v| self.inner.step(*v)).collect();
        Ok(y.into_pyarray(py))
    }

    /// Continuous G(j w) of the approximation.
    fn freq_response(&self, w: f64) -> Complex64 {
        self.cont.freq_response(w)
    }

    /// Discrete H(e^{j w ts}) of the filter.
    fn freq_response_discrete(&self, w: f64) -> Complex64 {
        self.inner.freq_response(w)
    }

    /// Zeroes the filter state.
    fn reset(&mut self) {
        self.inner.reset()
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(mittag_leffler, m)?)?;
    m.add_function(wrap_pyfunction!(mittag_leffler_complex, m)?)?;
    m.add_function(wrap_pyfunction!(gl_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(oustaloup, m)?)?;
    m.add_class::<PyGlDerivative>()?;
    m.add_class::<PyOustaloupFilter>()?;
    Ok(())
}
