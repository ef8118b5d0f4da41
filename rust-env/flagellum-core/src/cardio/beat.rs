//! Runs the model to a settled beat and samples it (MODEL.md section 8,
//! "Numerics that decide the answer").

use serde::{Deserialize, Serialize};

use super::elastance::{Elastance, ElastanceKind};
use super::indices::{BeatSamples, HemoIndices};
use super::model::CvsModel;
use super::params::{CvsNumerics, CvsParams, Method};
use crate::error::{Error, Result};
use crate::integrate::{DormandPrince, Rk4};

/// Where the vessel flow is taken from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlowSite {
    /// Total aortic flow F = x5 (ml/s) towards the descending aorta.
    DescendingAorta,
    /// Left common carotid flow LCF = x7 (ml/s).
    Carotid,
}

/// One settled beat: the last of `numerics.beats` simulated beats.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SettledBeat {
    /// The parameters it was computed with.
    pub params: CvsParams,
    /// The numerics it was computed with.
    pub numerics: CvsNumerics,
    /// The sampled beat (time from the start of the beat, states, flows).
    pub samples: BeatSamples,
    /// Indices of the settled (last) beat.
    pub indices: HemoIndices,
    /// Indices of the beat before it (to judge periodicity).
    pub previous: HemoIndices,
    /// Total stressed volume of the initial state (ml).
    pub vtot_initial_ml: f64,
    /// Largest |V_tot(t) - V_tot(0)| over every step of the run (ml).
    pub vtot_drift_ml: f64,
    /// Integrator steps taken (accepted steps for Dormand-Prince).
    pub steps: usize,
}

impl SettledBeat {
    /// Beat period t_c = 60 / HR (s).
    pub fn period(&self) -> f64 {
        self.params.period()
    }

    /// Sample times of the beat, 0 to t_c inclusive (s).
    pub fn times(&self) -> &[f64] {
        &self.samples.t
    }

    /// The flow (ml/s) at `site` at every sample: x5 for the descending aorta,
    /// x7 for the carotid (zero without the carotid branch).
    pub fn flow_ml_s(&self, site: FlowSite) -> &[f64] {
        match site {
            FlowSite::DescendingAorta => &self.samples.x[4],
            FlowSite::Carotid => &self.samples.x[6],
        }
    }

    /// The flow (ml/s) at `site` at any time t (s), periodic in t_c, by linear
    /// interpolation between samples.
    pub fn flow_at(&self, site: FlowSite, t: f64) -> f64 {
        let q = self.flow_ml_s(site);
        let n = q.len() - 1;
        let tau = t.rem_euclid(self.period()) / self.period() * n as f64;
        let k = (tau.floor() as usize).min(n - 1);
        let w = tau - k as f64;
        q[k] + w * (q[k + 1] - q[k])
    }

    /// Pressure-volume loop: (LVV ml, LVP mmHg) at every sample.
    pub fn pv_loop(&self) -> (&[f64], &[f64]) {
        (&self.samples.lvv, &self.samples.x[0])
    }
}

/// Refuses a settled beat with a negative pressure or volume: the parameters
/// (most often `v0` at or above the ventricle's volume, or an initial state far
/// from a physical one) describe no physical circulation.
fn refuse_unphysical(p: &CvsParams, s: &BeatSamples) -> Result<()> {
    let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
    let lvv = min(&s.lvv);
    if lvv < p.v0 {
        return Err(Error::config(
            "v0",
            format!(
                "the settled beat's left-ventricular volume falls to {} ml, below V_0 = {} ml (a negative LV pressure): lower v0 or raise initial.lvv",
                crate::error::fmt_num(lvv),
                crate::error::fmt_num(p.v0)
            ),
        ));
    }
    // Tolerance: an RK4 sample may dip a hair below zero where a valve closes.
    for (k, name) in [
        (1, "left atrial"),
        (2, "descending-aorta"),
        (3, "ascending-aorta"),
        (5, "carotid"),
    ] {
        if k == 5 && !p.carotid {
            continue;
        }
        let m = min(&s.x[k]);
        if m < -0.5 {
            return Err(Error::config(
                "cvs",
                format!(
                    "the parameters give a negative {name} pressure ({} mmHg) in the settled beat: not a physical state; check the resistances, compliances, v0 and initial.*",
                    crate::error::fmt_num(m)
                ),
            ));
        }
    }
    Ok(())
}

/// Integrates `numerics.beats` beats from `p.initial` and returns the last one
/// sampled every `t_c / n` s, n = ceil(t_c / min(dt_max, 1e-4)).
///
/// Errors: invalid parameters (naming the field), or a numerical failure.
pub fn settled_beat(p: &CvsParams, numerics: &CvsNumerics) -> Result<SettledBeat> {
    p.validate()?;
    numerics.validate()?;
    let t_c = p.period();
    let per_beat = (t_c / numerics.dt_max.min(1e-4)).ceil();
    crate::integrate::check_work(
        "numerics.dt_max",
        numerics.beats as f64 * per_beat,
        "numerics.beats x t_c / dt_max",
    )?;
    let n = per_beat as usize;
    let dt = t_c / n as f64;
    let mut elastance = Elastance::new(p.elastance, p.shapes, p.e_max, p.e_min, p.delta, p.hr)?;
    if p.elastance == ElastanceKind::MittagLeffler {
        // once per heart rate, on the half-step grid: every RK4 stage time is a node
        elastance = elastance.tabulate(0.5 * dt.min(1e-4))?;
    }
    let mut model = CvsModel::new(p, elastance)?;
    let mut y = model.initial_state();
    let v0 = model.stressed_volume(&y);
    let mut drift: f64 = 0.0;
    let mut rk4 = Rk4::new(7);
    let mut dp = DormandPrince::with_tolerances(7, numerics.rtol, numerics.atol);
    dp.h_max = numerics.dt_max;
    let mut steps = 0usize;
    let mut beats: Vec<BeatSamples> = Vec::with_capacity(2);
    for beat in 0..numerics.beats {
        let t0 = beat as f64 * t_c;
        let record = beat + 2 >= numerics.beats;
        let mut s = BeatSamples::with_capacity(n + 1);
        if record {
            s.push(&model, 0.0, t0, &y);
        }
        for k in 0..n {
            let t = t0 + k as f64 * dt;
            match numerics.method {
                Method::Rk4 => {
                    rk4.step(&mut model, t, &mut y, dt)?;
                    steps += 1;
                }
                Method::DormandPrince => {
                    let t1 = t0 + (k + 1) as f64 * dt;
                    steps += dp.integrate(&mut model, t, &mut y, t1)?.accepted;
                }
            }
            drift = drift.max((model.stressed_volume(&y) - v0).abs());
            if record {
                s.push(&model, (k + 1) as f64 * dt, t0 + (k + 1) as f64 * dt, &y);
            }
        }
        if record {
            beats.push(s);
        }
    }
    if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Numerical(format!(
            "cardiovascular state y[{i}] = {v} after the run"
        )));
    }
    let samples = beats.pop().expect("two beats recorded");
    refuse_unphysical(p, &samples)?;
    let prev = beats.pop().expect("two beats recorded");
    Ok(SettledBeat {
        params: p.clone(),
        numerics: *numerics,
        indices: samples.indices(p),
        previous: prev.indices(p),
        samples,
        vtot_initial_ml: v0,
        vtot_drift_ml: drift,
        steps,
    })
}
