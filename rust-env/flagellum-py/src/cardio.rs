//! The cardiovascular model: settled beat, indices and elastances.

use flagellum_core::Error;
use flagellum_core::cardio::{
    CvsNumerics, CvsParams, ElastanceKind, ElastanceShapes, HemoIndices, PlatformConfig,
    platform_beat, settled_beat,
};
use numpy::{IntoPyArray, PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::ToPyResult;

/// Index name -> value (units in the names).
fn indices_dict<'py>(py: Python<'py>, i: &HemoIndices) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let v = serde_json::to_value(i).expect("indices serialize");
    for (k, x) in v.as_object().expect("indices are an object") {
        d.set_item(k, x.as_f64().unwrap_or(f64::NAN))?;
    }
    Ok(d)
}

/// Runs the model to its settled beat. `params_json`: parameters (missing
/// fields take Table 5.5's defaults); `numerics_json`: integrator, `dt_max`,
/// tolerances, `beats`. Returns a dict with the indices of the settled and
/// previous beats, the sampled waveforms and the run's bookkeeping.
#[pyfunction]
#[pyo3(signature = (params_json = "{}", numerics_json = "{}"))]
fn cvs_settled_beat<'py>(
    py: Python<'py>,
    params_json: &str,
    numerics_json: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = CvsParams::from_json(params_json).py()?;
    let n = CvsNumerics::from_json(numerics_json).py()?;
    let b = crate::interrupt::detach(py, || settled_beat(&p, &n))?;
    let d = PyDict::new(py);
    d.set_item("indices", indices_dict(py, &b.indices)?)?;
    d.set_item("previous", indices_dict(py, &b.previous)?)?;
    d.set_item(
        "params_json",
        serde_json::to_string(&b.params).expect("params serialize"),
    )?;
    d.set_item("period_s", b.period())?;
    d.set_item("vtot_initial_ml", b.vtot_initial_ml)?;
    d.set_item("vtot_drift_ml", b.vtot_drift_ml)?;
    d.set_item("steps", b.steps)?;
    let s = b.samples;
    let w = PyDict::new(py);
    w.set_item("t", s.t.into_pyarray(py))?;
    let names = ["lvp", "lap", "ap", "aop", "f", "lcp", "lcf"];
    for (name, x) in names.iter().zip(s.x) {
        w.set_item(*name, x.into_pyarray(py))?;
    }
    w.set_item("lvv", s.lvv.into_pyarray(py))?;
    w.set_item("elastance", s.elastance.into_pyarray(py))?;
    w.set_item("q_aortic_valve", s.q_aortic_valve.into_pyarray(py))?;
    w.set_item("q_mitral", s.q_mitral.into_pyarray(py))?;
    w.set_item("q_return", s.q_return.into_pyarray(py))?;
    w.set_item("vtot", s.vtot.into_pyarray(py))?;
    d.set_item("waveforms", w)?;
    Ok(d)
}

/// Normalized elastance E_n(t_n) of form `kind` (`stergiopulos`, `atilio`,
/// `sheffer`) at the normalized times `t_n` (>= 0), with Table 5.5's constants
/// unless `shapes_json` overrides them.
#[pyfunction]
#[pyo3(signature = (kind, t_n, shapes_json = "{}"))]
fn cvs_normalized_elastance<'py>(
    py: Python<'py>,
    kind: &str,
    t_n: PyReadonlyArray1<'_, f64>,
    shapes_json: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let k: ElastanceKind = serde_json::from_value(serde_json::Value::String(kind.into()))
        .map_err(|_| {
            Error::config(
                "elastance",
                format!(
                    "unknown form `{kind}`; expected one of {}",
                    ElastanceKind::ALL.map(|k| k.name()).join(", ")
                ),
            )
        })
        .py()?;
    let shapes: ElastanceShapes = serde_json::from_str(shapes_json)
        .map_err(|e| Error::config("shapes", e.to_string()))
        .py()?;
    shapes.validate("shapes").py()?;
    let t = t_n.as_slice()?;
    if let Some(v) = t.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(Error::input(
            "t_n",
            format!("must be finite and >= 0, got {v}"),
        ))
        .py();
    }
    let out: Vec<f64> = t.iter().map(|&x| shapes.normalized(k, x)).collect();
    Ok(out.into_pyarray(py))
}

/// Runs the hydraulic platform to its settled beat. `platform_json`: the
/// controller, reference and gains (Table 6.9 defaults). Returns the indices,
/// the tracking MSE (mmHg^2) and the sampled waveforms (with the reference
/// `lvp_ref` and the piston speed `piston_speed`, cm/s).
#[pyfunction]
#[pyo3(signature = (params_json = "{}", platform_json = "{}", numerics_json = "{}"))]
fn cvs_platform_beat<'py>(
    py: Python<'py>,
    params_json: &str,
    platform_json: &str,
    numerics_json: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let p = CvsParams::from_json(params_json).py()?;
    let cfg = PlatformConfig::from_json(platform_json).py()?;
    let n = CvsNumerics::from_json(numerics_json).py()?;
    let b = crate::interrupt::detach(py, || platform_beat(&p, &cfg, &n))?;
    let d = PyDict::new(py);
    d.set_item("indices", indices_dict(py, &b.indices)?)?;
    d.set_item("mse_mmHg2", b.mse_mmhg2)?;
    d.set_item("max_error_mmHg", b.max_error_mmhg)?;
    d.set_item("vtot_drift_ml", b.vtot_drift_ml)?;
    d.set_item("gains", b.gains.to_vec())?;
    d.set_item(
        "config_json",
        serde_json::to_string(&b.config).expect("config serializes"),
    )?;
    let s = b.samples;
    let w = PyDict::new(py);
    w.set_item("t", s.t.into_pyarray(py))?;
    let names = ["lvp", "lap", "ap", "aop", "f", "lcp", "lcf"];
    for (name, x) in names.iter().zip(s.x) {
        w.set_item(*name, x.into_pyarray(py))?;
    }
    w.set_item("lvv", s.lvv.into_pyarray(py))?;
    w.set_item("lvp_ref", b.reference.into_pyarray(py))?;
    w.set_item("piston_speed", b.piston_speed.into_pyarray(py))?;
    d.set_item("waveforms", w)?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(cvs_settled_beat, m)?)?;
    m.add_function(wrap_pyfunction!(cvs_normalized_elastance, m)?)?;
    m.add_function(wrap_pyfunction!(cvs_platform_beat, m)?)?;
    Ok(())
}
