//! The hydraulic test platform (MODEL.md section 8, last paragraph; thesis
//! Sections 5.3.3-5.3.4, 6.3.2): the ventricle becomes a piston pump whose
//! chamber pressure obeys [5.23]
//!
//! ```text
//! dx1 = ( d(x2 - x1)/R_HM - d(x1 - x4)/R_HA - A_p v ) / C_p
//! ```
//!
//! and the rest of the circuit is the electrical model's. A controller sets the
//! piston speed v to track a reference LVP_d: from the elastance,
//! E(t) (V_f - V_0) with the chamber's fluid volume V_f (system-dependent), or
//! the electrical model's settled LVP. The measured x1 is low-pass filtered by
//! 100/(s + 100) [6.15]; fractional derivatives use Oustaloup's approximation
//! (4 pole/zero pairs in [0.01, 100] rad/s). Controllers (Table 6.9):
//!
//! - FBL [5.24]-[5.26]: u = edot + lambda e, v = -(C_p/A_p) (u - (Q_M - Q_A)/C_p);
//! - FBL+FD [5.27]: the same with u = D^alpha e + lambda e;
//! - PID on x1: v = -(k_p e + k_i int e + k_d edot);
//! - FPD: v = -(k_p e + k_d D^alpha e);
//!
//! with e = LVP_d - y_f, y_f the filtered measurement and edot = LVP_d' - y_f',
//! y_f' = w_c (x1 - y_f) taken from the filter's own equation. The controller
//! runs once per integration step (zero-order hold). Units as in the rest of
//! the cardio module (mmHg, ml, s); the piston area is in cm^2 (ml per cm of
//! stroke) and its speed in cm/s.
//!
//! Table 5.6 does not give the piston's A_p and C_p; the defaults here
//! (A_p = 200 cm^2, C_p = 2.5 ml/mmHg) are our choice, made so that the PID's
//! proportional loop A_p k_p / C_p has the FBL's bandwidth lambda = 40 1/s.

use serde::{Deserialize, Serialize};

use super::beat::settled_beat;
use super::elastance::{Elastance, ElastanceKind};
use super::indices::{BeatSamples, HemoIndices};
use super::model::{Flows, diode};
use super::params::{CvsNumerics, CvsParams};
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::fractional::OustaloupFilter;
use crate::integrate::{OdeSystem, Rk4};

/// Control strategy of the piston (Section 5.3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Controller {
    /// Feedback linearization with u = edot + lambda e.
    #[default]
    Fbl,
    /// Feedback linearization with u = D^alpha e + lambda e.
    FblFd,
    /// PID on x1.
    Pid,
    /// Fractional PD on x1.
    Fpd,
}

/// Where the LVP reference comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Reference {
    /// E(t) (V_f - V_0), with the platform chamber's own fluid volume V_f.
    #[default]
    Elastance,
    /// The electrical model's settled-beat LVP, periodic in t_c.
    Electrical,
}

/// Platform and controller settings; unset gains take Table 6.9's values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlatformConfig {
    /// Control strategy. Default FBL.
    pub controller: Controller,
    /// Reference LVP_d. Default the elastance.
    pub reference: Reference,
    /// FBL gain lambda (1/s), > 0. Default 40.
    pub lambda: Option<f64>,
    /// Fractional order alpha of FBL+FD and FPD, in (0, 1). Default 0.2.
    pub alpha: Option<f64>,
    /// Proportional gain k_p ((cm/s)/mmHg), > 0. Default 0.5.
    pub kp: Option<f64>,
    /// Integral gain k_i ((cm/s)/(mmHg s)), >= 0. Default 0.6 (PID).
    pub ki: Option<f64>,
    /// Derivative gain k_d, >= 0. Default 0.003 (PID) or 0.6 (FPD, on D^alpha e).
    pub kd: Option<f64>,
    /// Piston area A_p (cm^2 = ml/cm), > 0. Default 200.
    pub piston_area: f64,
    /// Chamber compliance C_p (ml/mmHg), > 0. Default 2.5.
    pub chamber_compliance: f64,
    /// Cut-off w_c of the measurement filter w_c / (s + w_c) (rad/s), > 0. Default 100.
    pub filter_cutoff: f64,
    /// Oustaloup band [w_b, w_h] (rad/s). Default [0.01, 100].
    pub oustaloup_band: [f64; 2],
    /// Oustaloup pole/zero pairs, in [1, 64]. Default 4.
    pub oustaloup_order: usize,
}

impl Default for PlatformConfig {
    fn default() -> Self {
        PlatformConfig {
            controller: Controller::Fbl,
            reference: Reference::Elastance,
            lambda: None,
            alpha: None,
            kp: None,
            ki: None,
            kd: None,
            piston_area: 200.0,
            chamber_compliance: 2.5,
            filter_cutoff: 100.0,
            oustaloup_band: [0.01, 100.0],
            oustaloup_order: 4,
        }
    }
}

/// Resolved gains: (lambda, alpha, kp, ki, kd).
type Gains = (f64, f64, f64, f64, f64);

impl PlatformConfig {
    /// Parses a config from JSON (missing fields take their defaults) and validates it.
    pub fn from_json(text: &str) -> Result<PlatformConfig> {
        let de = &mut serde_json::Deserializer::from_str(text);
        let c: PlatformConfig = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let field = if path == "." {
                "platform".into()
            } else {
                format!("platform.{path}")
            };
            Error::config(field, e.inner().to_string())
        })?;
        c.gains()?;
        Ok(c)
    }

    /// The gains with Table 6.9's defaults filled in, validated.
    pub fn gains(&self) -> Result<Gains> {
        let (kd_default, ki_default) = match self.controller {
            Controller::Fpd => (0.6, 0.0),
            _ => (0.003, 0.6),
        };
        let lambda = self.lambda.unwrap_or(40.0);
        let alpha = self.alpha.unwrap_or(0.2);
        let kp = self.kp.unwrap_or(0.5);
        let ki = self.ki.unwrap_or(ki_default);
        let kd = self.kd.unwrap_or(kd_default);
        require_positive("platform.lambda", lambda)?;
        if !(alpha.is_finite() && alpha > 0.0 && alpha < 1.0) {
            return Err(Error::config(
                "platform.alpha",
                format!("must be a finite number in (0, 1), got {alpha}"),
            ));
        }
        require_positive("platform.kp", kp)?;
        require_non_negative("platform.ki", ki)?;
        require_non_negative("platform.kd", kd)?;
        require_positive("platform.piston_area", self.piston_area)?;
        require_positive("platform.chamber_compliance", self.chamber_compliance)?;
        require_positive("platform.filter_cutoff", self.filter_cutoff)?;
        let [wb, wh] = self.oustaloup_band;
        require_positive("platform.oustaloup_band[0]", wb)?;
        if !(wh.is_finite() && wh > wb) {
            return Err(Error::config(
                "platform.oustaloup_band[1]",
                format!("must exceed the lower edge {wb}, got {wh}"),
            ));
        }
        if !(1..=64).contains(&self.oustaloup_order) {
            return Err(Error::config(
                "platform.oustaloup_order",
                format!(
                    "must be an integer in [1, 64], got {}",
                    self.oustaloup_order
                ),
            ));
        }
        Ok((lambda, alpha, kp, ki, kd))
    }
}

/// The piston-pump circuit with the piston speed held over a step.
/// State `[x1, x2, x3, x4, x5, x6, x7, V_f]`, V_f the chamber's fluid volume (ml).
struct Plant {
    p: CvsParams,
    a_p: f64,
    c_p: f64,
    /// Piston speed v (cm/s), held constant over a step.
    v: f64,
}

impl Plant {
    fn flows(&self, y: &[f64]) -> Flows {
        let p = &self.p;
        Flows {
            mitral: diode(y[1] - y[0]) / p.r_m,
            aortic_valve: diode(y[0] - y[3]) / p.r_a,
            systemic_return: (y[2] - y[1]) / p.r_s,
            carotid_return: if p.carotid {
                (y[5] - y[1]) / p.r_slc
            } else {
                0.0
            },
        }
    }

    fn stressed_volume(&self, y: &[f64]) -> f64 {
        let p = &self.p;
        let carotid = if p.carotid { p.c_lc * y[5] } else { 0.0 };
        (y[7] - p.v0) + p.c_r * y[1] + p.c_s * y[2] + p.c_a * y[3] + carotid
    }
}

impl OdeSystem for Plant {
    fn dim(&self) -> usize {
        8
    }

    fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<()> {
        let p = &self.p;
        let q = self.flows(y);
        let x7 = if p.carotid { y[6] } else { 0.0 };
        // [5.23]: the piston chamber
        d[0] = (q.mitral - q.aortic_valve - self.a_p * self.v) / self.c_p;
        d[1] = (q.systemic_return + q.carotid_return - q.mitral) / p.c_r;
        d[2] = (y[4] - x7 - q.systemic_return) / p.c_s;
        d[3] = (q.aortic_valve - y[4]) / p.c_a;
        d[4] = (y[3] - y[2] - p.r_c * y[4]) / p.l;
        if p.carotid {
            d[5] = (x7 - q.carotid_return) / p.c_lc;
            d[6] = (y[2] - y[5] - p.r_lc * x7) / p.l_lc;
        } else {
            d[5] = 0.0;
            d[6] = 0.0;
        }
        d[7] = q.mitral - q.aortic_valve;
        Ok(())
    }
}

/// The settled beat of the platform and its tracking error.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PlatformBeat {
    /// The platform config (gains resolved in `gains`).
    pub config: PlatformConfig,
    /// Resolved (lambda, alpha, kp, ki, kd).
    pub gains: [f64; 5],
    /// The sampled settled beat (x1 is the chamber pressure, LVV the chamber's fluid volume).
    pub samples: BeatSamples,
    /// The reference LVP_d at every sample (mmHg).
    pub reference: Vec<f64>,
    /// The piston speed at every sample (cm/s).
    pub piston_speed: Vec<f64>,
    /// Hemodynamic indices of the settled beat.
    pub indices: HemoIndices,
    /// Mean squared LVP tracking error over the settled beat (mmHg^2).
    pub mse_mmhg2: f64,
    /// Largest |LVP_d - x1| over the settled beat (mmHg).
    pub max_error_mmhg: f64,
    /// Largest |V_tot(t) - V_tot(0)| over the run (ml).
    pub vtot_drift_ml: f64,
}

/// Runs the platform for `numerics.beats` beats (RK4, step t_c / ceil(t_c / dt_max))
/// and returns the last one.
pub fn platform_beat(
    p: &CvsParams,
    cfg: &PlatformConfig,
    numerics: &CvsNumerics,
) -> Result<PlatformBeat> {
    p.validate()?;
    numerics.validate()?;
    let (lambda, alpha, kp, ki, kd) = cfg.gains()?;
    let t_c = p.period();
    let n = (t_c / numerics.dt_max.min(1e-4)).ceil() as usize;
    let dt = t_c / n as f64;
    let mut elastance = Elastance::new(p.elastance, p.shapes, p.e_max, p.e_min, p.delta, p.hr)?;
    if p.elastance == ElastanceKind::MittagLeffler {
        elastance = elastance.tabulate(dt)?;
    }
    // the electrical reference, sampled on the same grid (n + 1 points)
    let electrical = match cfg.reference {
        Reference::Electrical => {
            // same dt_max, hence the same step count per beat
            let num = CvsNumerics {
                method: super::params::Method::Rk4,
                ..*numerics
            };
            let x1 = settled_beat(p, &num)?.samples.x[0].clone();
            if x1.len() != n + 1 {
                return Err(Error::Numerical(format!(
                    "electrical reference has {} samples, expected {}",
                    x1.len(),
                    n + 1
                )));
            }
            Some(x1)
        }
        Reference::Elastance => None,
    };
    let reference = |k: usize, t: f64, vf: f64, dvf: f64| -> (f64, f64) {
        match &electrical {
            Some(x1) => {
                let i = k % n;
                let prev = if i == 0 { x1[n - 1] } else { x1[i - 1] };
                (x1[i], (x1[i + 1] - prev) / (2.0 * dt))
            }
            None => {
                let h = 1e-6;
                let e = elastance.e(t);
                let edot = (elastance.e(t + h) - elastance.e(t - h)) / (2.0 * h);
                (e * (vf - p.v0), edot * (vf - p.v0) + e * dvf)
            }
        }
    };
    let mut plant = Plant {
        p: p.clone(),
        a_p: cfg.piston_area,
        c_p: cfg.chamber_compliance,
        v: 0.0,
    };
    let s = &p.initial;
    let mut y = [
        elastance.e(0.0) * (s.lvv - p.v0),
        s.lap,
        s.ap,
        s.aop,
        s.f,
        s.lcp,
        s.lcf,
        s.lvv,
    ];
    if !p.carotid {
        y[5] = 0.0;
        y[6] = 0.0;
    }
    let v0 = plant.stressed_volume(&y);
    let fd = |g: f64| {
        OustaloupFilter::design(
            g,
            cfg.oustaloup_band[0],
            cfg.oustaloup_band[1],
            cfg.oustaloup_order,
            dt,
        )
    };
    let mut dalpha = fd(alpha)?;
    let wc = cfg.filter_cutoff;
    let a = (-wc * dt).exp();
    let mut yf = y[0];
    let mut integral = 0.0;
    let mut rk4 = Rk4::new(8);
    let mut drift: f64 = 0.0;
    let (mut samples, mut refs, mut speeds) =
        (BeatSamples::with_capacity(n + 1), Vec::new(), Vec::new());
    let total = n * numerics.beats;
    let start_record = total - n;
    for k in 0..=total {
        let t = k as f64 * dt;
        // measurement filter (exact for a piecewise-constant input) and its derivative
        if k > 0 {
            yf = a * yf + (1.0 - a) * y[0];
        }
        let yf_dot = wc * (y[0] - yf);
        let q = plant.flows(&y);
        let (r, r_dot) = reference(k, t, y[7], q.mitral - q.aortic_valve);
        let e = r - yf;
        let e_dot = r_dot - yf_dot;
        let d_e = dalpha.step(e);
        let net = q.mitral - q.aortic_valve;
        let (a_p, c_p) = (cfg.piston_area, cfg.chamber_compliance);
        let v = match cfg.controller {
            Controller::Fbl => -(c_p / a_p) * (e_dot + lambda * e - net / c_p),
            Controller::FblFd => -(c_p / a_p) * (d_e + lambda * e - net / c_p),
            Controller::Pid => -(kp * e + ki * integral + kd * e_dot),
            Controller::Fpd => -(kp * e + kd * d_e),
        };
        integral += e * dt;
        if k >= start_record {
            let mut x = [0.0; 7];
            x.copy_from_slice(&y[..7]);
            samples.push_values(
                (k - start_record) as f64 * dt,
                &x,
                y[7],
                elastance.e(t),
                &q,
                plant.stressed_volume(&y),
            );
            refs.push(r);
            speeds.push(v);
        }
        if k == total {
            break;
        }
        plant.v = v;
        rk4.step(&mut plant, t, &mut y, dt)?;
        drift = drift.max((plant.stressed_volume(&y) - v0).abs());
    }
    if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::Numerical(format!(
            "platform state y[{i}] = {v}: the controller diverged"
        )));
    }
    let err: Vec<f64> = refs.iter().zip(&samples.x[0]).map(|(r, x)| r - x).collect();
    let mse = err[..n].iter().map(|e| e * e).sum::<f64>() / n as f64;
    let max_error = err.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    Ok(PlatformBeat {
        config: *cfg,
        gains: [lambda, alpha, kp, ki, kd],
        indices: samples.indices(p),
        samples,
        reference: refs,
        piston_speed: speeds,
        mse_mmhg2: mse,
        max_error_mmhg: max_error,
        vtot_drift_ml: drift,
    })
}
