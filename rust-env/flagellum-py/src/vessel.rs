//! The vessel flow field and the physiological-to-platform similarity scaling.

use flagellum_core::fluid::{Flow, FlowConfig, Physiological};
use numpy::{IntoPyArray, PyArray2, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::ToPyResult;
use flagellum_core::Error;

/// Scale factors (platform = factor x physiological) that keep the Reynolds
/// and Womersley numbers: dict with `length`, `velocity`, `time`, `flow_rate`.
/// `physiological_json`: {radius (m), viscosity (Pa s), density (kg/m^3),
/// heart_rate (bpm)}; then the platform radius (m), viscosity and density.
#[pyfunction]
fn similarity_scales<'py>(
    py: Python<'py>,
    physiological_json: &str,
    radius: f64,
    viscosity: f64,
    density: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let phys: Physiological = serde_json::from_str(physiological_json)
        .map_err(|e| Error::config("similarity", e.to_string()))
        .py()?;
    let s = phys.scales_to(radius, viscosity, density).py()?;
    let d = PyDict::new(py);
    d.set_item("length", s.length)?;
    d.set_item("velocity", s.velocity)?;
    d.set_item("time", s.time)?;
    d.set_item("flow_rate", s.flow_rate)?;
    Ok(d)
}

/// A built flow field (any `[fluid.flow]` table) that can be sampled.
#[pyclass(name = "FlowField", module = "flagellum._core")]
pub struct PyFlowField {
    inner: Flow,
}

#[pymethods]
impl PyFlowField {
    /// Builds the field from the JSON text of a `[fluid.flow]` table in a
    /// fluid of `viscosity` (Pa s) and `density` (kg/m^3); ValueError names
    /// the bad field.
    #[new]
    fn new(flow_json: &str, viscosity: f64, density: f64) -> PyResult<Self> {
        let cfg: FlowConfig = serde_json::from_str(flow_json)
            .map_err(|e| Error::config("fluid.flow", e.to_string()))
            .py()?;
        Ok(PyFlowField {
            inner: cfg.build_in(viscosity, density).py()?,
        })
    }

    /// Samples the field at `points` (P, 2) (m) and time `t` (s): dict with
    /// `velocity` (P, 2) m/s, `dvdt` (P, 2) m/s^2, `gradient` (P, 2, 2) 1/s
    /// (`gradient[p, a, b] = d v_a / d x_b`), and, for a vessel, `inside` (P,)
    /// as 1.0/0.0.
    fn sample<'py>(
        &self,
        py: Python<'py>,
        points: PyReadonlyArray2<'_, f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyDict>> {
        if points.shape()[1] != 2 {
            return Err(Error::input(
                "points",
                format!("expected shape (P, 2), got {:?}", points.shape()),
            ))
            .py();
        }
        if !t.is_finite() {
            return Err(Error::input("t", "must be finite")).py();
        }
        let a = points.as_array();
        let n = a.shape()[0];
        let (mut v, mut dv, mut g, mut inside) = (
            Vec::with_capacity(2 * n),
            Vec::with_capacity(2 * n),
            Vec::with_capacity(4 * n),
            Vec::with_capacity(n),
        );
        for row in a.rows() {
            let p = nalgebra::Vector2::new(row[0], row[1]);
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(Error::input("points", "must be finite")).py();
            }
            let s = self.inner.sample(&p, t);
            v.extend([s.velocity.x, s.velocity.y]);
            dv.extend([s.dvdt.x, s.dvdt.y]);
            g.extend([
                s.gradient[(0, 0)],
                s.gradient[(0, 1)],
                s.gradient[(1, 0)],
                s.gradient[(1, 1)],
            ]);
            if let Some(vs) = self.inner.vessel() {
                inside.push(if vs.inside(&p) { 1.0 } else { 0.0 });
            }
        }
        let d = PyDict::new(py);
        d.set_item("velocity", reshape2(py, v, n, 2)?)?;
        d.set_item("dvdt", reshape2(py, dv, n, 2)?)?;
        d.set_item("gradient", g.into_pyarray(py).reshape([n, 2, 2])?)?;
        if self.inner.vessel().is_some() {
            d.set_item("inside", inside.into_pyarray(py))?;
        }
        Ok(d)
    }

    /// Flow rate Q (m^3/s) and dQ/dt of a vessel at time t (s); ValueError
    /// for other fields.
    fn flow_rate(&self, t: f64) -> PyResult<(f64, f64)> {
        match self.inner.vessel() {
            Some(v) => Ok(v.flow_rate(t)),
            None => Err(Error::input("flow", "not a vessel field")).py(),
        }
    }
}

fn reshape2<'py>(
    py: Python<'py>,
    v: Vec<f64>,
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    v.into_pyarray(py).reshape([rows, cols])
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(similarity_scales, m)?)?;
    m.add_class::<PyFlowField>()?;
    Ok(())
}
