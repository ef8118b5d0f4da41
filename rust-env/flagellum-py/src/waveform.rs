//! Joint references: discretized waveforms and gait tables.

use flagellum_core::waveform::{GaitTable, JointReference, WaveParams, WaveformReference};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::ToPyResult;
use flagellum_core::Error;

/// Joint angles, rates and accelerations as three numpy arrays.
type Triple<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// Evaluates a reference at `t`: (alpha, alphadot, alphaddot).
fn eval_ref<'py>(py: Python<'py>, r: &dyn JointReference, t: f64) -> Triple<'py> {
    let n = r.n_joints();
    let (mut a, mut ad, mut add) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    r.eval(t, &mut a, &mut ad, &mut add);
    (
        a.into_pyarray(py),
        ad.into_pyarray(py),
        add.into_pyarray(py),
    )
}

/// A travelling wave discretized onto a robot's tail links (projection or
/// fitting method), with the turning offset phi_t on the joint next to the head.
#[pyclass(name = "Waveform", module = "flagellum._core")]
pub struct PyWaveform {
    pub(crate) inner: WaveformReference,
}

#[pymethods]
impl PyWaveform {
    /// `params_json`: waveform parameters (the config's `waveform` table) as
    /// JSON; `link_lengths`: all N link lengths, index 0 the tail tip.
    #[new]
    fn new(params_json: &str, link_lengths: PyReadonlyArray1<'_, f64>) -> PyResult<Self> {
        let p: WaveParams = serde_json::from_str(params_json)
            .map_err(|e| Error::config("waveform", e.to_string()))
            .py()?;
        p.validate("waveform").py()?;
        let inner = WaveformReference::new(&p, link_lengths.as_slice()?).py()?;
        Ok(PyWaveform { inner })
    }

    /// Number of joints N-1.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    /// Beat period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    /// Fractional order alpha_w in [0, 1] (set clamps).
    #[getter]
    fn get_alpha_w(&self) -> f64 {
        self.inner.alpha_w()
    }

    #[setter]
    fn set_alpha_w(&mut self, v: f64) -> PyResult<()> {
        if !v.is_finite() {
            return Err(Error::input("alpha_w", "must be finite, in [0, 1]")).py();
        }
        self.inner.set_alpha_w(v);
        Ok(())
    }

    /// Turning offset phi_t (rad, |phi_t| <= pi/2; set clamps).
    #[getter]
    fn get_phi_t(&self) -> f64 {
        self.inner.phi_t()
    }

    #[setter]
    fn set_phi_t(&mut self, v: f64) -> PyResult<()> {
        if !v.is_finite() {
            return Err(Error::input("phi_t", "must be finite, in [-pi/2, pi/2]")).py();
        }
        self.inner.set_phi_t(v);
        Ok(())
    }

    /// Joint angles, rates and accelerations at time `t` (s).
    fn eval<'py>(&self, py: Python<'py>, t: f64) -> Triple<'py> {
        eval_ref(py, &self.inner, t)
    }

    /// Tail link angles relative to the head, theta_i - theta_head, at time `t`.
    fn relative_angles<'py>(&self, py: Python<'py>, t: f64) -> Bound<'py, PyArray1<f64>> {
        let mut out = vec![0.0; self.inner.n_joints()];
        self.inner.relative_angles(t, &mut out);
        out.into_pyarray(py)
    }

    /// Tabulates one period at `samples` points into a [`PyGait`].
    fn tabulate(&self, samples: usize) -> PyResult<PyGait> {
        Ok(PyGait {
            inner: GaitTable::tabulate(&self.inner, samples).py()?,
        })
    }
}

/// A periodic gait given as joint angles over one period, interpolated by a
/// periodic cubic spline.
#[pyclass(name = "Gait", module = "flagellum._core")]
pub struct PyGait {
    pub(crate) inner: GaitTable,
}

#[pymethods]
impl PyGait {
    /// `times` (T,) strictly increasing; `angles` (T, N-1) in rad; `period`
    /// defaults to the span plus one sample spacing.
    #[new]
    #[pyo3(signature = (times, angles, period=None))]
    fn new(
        times: PyReadonlyArray1<'_, f64>,
        angles: PyReadonlyArray2<'_, f64>,
        period: Option<f64>,
    ) -> PyResult<Self> {
        let shape = angles.shape();
        let (rows, cols) = (shape[0], shape[1]);
        if rows != times.len() {
            return Err(Error::input(
                "gait.angles",
                format!("{rows} rows but {} times", times.len()),
            ))
            .py();
        }
        let flat: Vec<f64> = angles.as_array().iter().copied().collect();
        // Plausibility: a joint bent by more than pi folds the chain through itself.
        if let Some(i) = flat
            .iter()
            .position(|a| a.is_nan() || a.abs() > std::f64::consts::PI)
        {
            return Err(Error::input(
                format!("gait.angles[{}, {}]", i / cols.max(1), i % cols.max(1)),
                format!(
                    "joint angles must be finite and in [-pi, pi] rad, got {}",
                    flagellum_core::error::fmt_num(flat[i])
                ),
            ))
            .py();
        }
        let inner = GaitTable::new(times.as_slice()?, &flat, cols, period).py()?;
        Ok(PyGait { inner })
    }

    /// Number of joints.
    #[getter]
    fn n_joints(&self) -> usize {
        self.inner.n_joints()
    }

    /// Period (s).
    #[getter]
    fn period(&self) -> f64 {
        self.inner.period()
    }

    /// Joint angles, rates and accelerations at time `t` (s).
    fn eval<'py>(&self, py: Python<'py>, t: f64) -> Triple<'py> {
        eval_ref(py, &self.inner, t)
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyWaveform>()?;
    m.add_class::<PyGait>()?;
    Ok(())
}
