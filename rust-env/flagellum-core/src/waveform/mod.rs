//! Beating waveforms and their discretization into joint references
//! (MODEL.md section 5, thesis sections 2.4.2.3, 3.5 and 4.1).
//!
//! * [`Wave`]: the continuous travelling wave y_w(x, t) in the head frame,
//!   classical [2.9] or fractional [3.58], with the amplitude-matching rules
//!   [4.9-4.12].
//! * [`WaveformReference`]: discretizes a [`Wave`] onto the tail links by the
//!   projection [4.13] or fitting [4.16] method and yields joint angles.
//! * [`GaitTable`]: an arbitrary periodic gait sampled over one period
//!   (the thesis's offline `Theta[N_u][T]` table), interpolated by a periodic
//!   cubic spline.
//!
//! All of them implement [`JointReference`]. Units are SI (m, s, rad).

mod discretize;
mod fit_table;
mod gait;
mod shape;
mod spline;

pub use discretize::WaveformReference;
pub use gait::GaitTable;
pub use shape::{Wave, WaveJet};
pub use spline::PeriodicSpline;

use crate::error::{Error, Result, require_in_range, require_positive};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// Amplitude growth law of the travelling wave (MODEL.md section 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WaveShape {
    /// Constant amplitude c0 = c0' (classical [2.9] with c1 = c2 = 0).
    #[default]
    Harmonic,
    /// Linear Carangiform: amplitude c1 x with c1 = c0' / (n_w lambda) [4.9].
    Linear,
    /// Quadratic Carangiform: amplitude c1 x + c2 x^2 with c1, c2 from
    /// [4.10-4.11] (lambda replaced by the wave span n_w lambda).
    Quadratic,
    /// Fractional growth [3.58]: amplitude c3 x^alpha_w, c3 = c0' / (n_w lambda)^alpha_w [4.12].
    Fractional,
}

/// How the continuous wave is mapped onto the rigid tail links.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Discretization {
    /// Projection method [4.13]: link ends at the cumulative link lengths along x;
    /// cheap, shortens the discretized flagellum for large angles.
    Projection,
    /// Fitting method [4.16]: link ends on the wave with chords of exactly the
    /// link length (one 1-D root find per link and evaluation).
    #[default]
    Fitting,
}

/// Waveform parameters as they appear in a config. Every field has a serde
/// default equal to the thesis's Table 4.1 value; unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaveParams {
    /// Amplitude growth law. Default [`WaveShape::Harmonic`].
    pub shape: WaveShape,
    /// c0' in m: harmonic amplitude that fixes the amplitude at the tail end
    /// x = n_w lambda for every shape. Default 0.094, must be > 0.
    pub amplitude: f64,
    /// Wavelength lambda in m. Default 0.6, must be > 0.
    pub wavelength: f64,
    /// Beat frequency f in Hz (V_p = lambda f). Default 0.5, must be > 0.
    pub frequency: f64,
    /// Number of simultaneous waves n_w (the wave spans n_w lambda of
    /// flagellum). Default 1, must be > 0.
    pub n_waves: f64,
    /// Quadratic Carangiform modulation start n_q (fraction of the span).
    /// Default 0.9, needs 0 < n_q < m_q.
    pub n_q: f64,
    /// Quadratic Carangiform modulation end m_q (fraction of the span).
    /// Default 1.0, needs m_q > n_q. With m_q = 1 the tail-end amplitude is c0'.
    pub m_q: f64,
    /// Fractional order alpha_w of the fractional shape, in [0, 1]. Default 0.5.
    pub alpha_w: f64,
    /// Linear tilt coefficient c_t of the wave (dimensionless slope). Default 0.
    pub c_t: f64,
    /// Turning offset phi_t in rad added to the joint next to the head,
    /// |phi_t| <= pi/2. Positive turns the robot counter-clockwise. Default 0.
    pub phi_t: f64,
    /// Discretization method. Default [`Discretization::Fitting`].
    pub discretization: Discretization,
}

impl Default for WaveParams {
    fn default() -> Self {
        WaveParams {
            shape: WaveShape::Harmonic,
            amplitude: 0.094,
            wavelength: 0.6,
            frequency: 0.5,
            n_waves: 1.0,
            n_q: 0.9,
            m_q: 1.0,
            alpha_w: 0.5,
            c_t: 0.0,
            phi_t: 0.0,
            discretization: Discretization::Fitting,
        }
    }
}

impl WaveParams {
    /// Checks every field; errors name the field as `{prefix}.{field}`
    /// (e.g. `wave.wavelength`) and are [`Error::InvalidConfig`].
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let f = |name: &str| format!("{prefix}.{name}");
        require_positive(&f("amplitude"), self.amplitude)?;
        require_positive(&f("wavelength"), self.wavelength)?;
        require_positive(&f("frequency"), self.frequency)?;
        require_positive(&f("n_waves"), self.n_waves)?;
        require_positive(&f("n_q"), self.n_q)?;
        require_positive(&f("m_q"), self.m_q)?;
        if self.n_q >= self.m_q {
            return Err(Error::config(
                f("n_q"),
                format!(
                    "must be smaller than m_q (0 < n_q < m_q), got n_q = {} and m_q = {}",
                    self.n_q, self.m_q
                ),
            ));
        }
        require_in_range(&f("alpha_w"), self.alpha_w, 0.0, 1.0)?;
        if !self.c_t.is_finite() {
            return Err(Error::config(
                f("c_t"),
                format!("must be a finite number, got {}", self.c_t),
            ));
        }
        require_in_range(&f("phi_t"), self.phi_t, -FRAC_PI_2, FRAC_PI_2)?;
        Ok(())
    }

    /// Beat period 1 / f in s.
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }
}

/// Joint-angle reference: anything that gives the N-1 joint angles alpha_k(t)
/// (rad, alpha_k = theta_{k+1} - theta_k, 0-based k) and their first and
/// second time derivatives (rad/s, rad/s^2).
pub trait JointReference: Send + Sync {
    /// Number of joints N-1 (length of each output slice of [`JointReference::eval`]).
    fn n_joints(&self) -> usize;
    /// Period in s (the gait repeats with it).
    fn period(&self) -> f64;
    /// Writes alpha, alpha_dot, alpha_ddot (each length n_joints) at time t (s).
    fn eval(&self, t: f64, alpha: &mut [f64], alpha_dot: &mut [f64], alpha_ddot: &mut [f64]);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_4_1_and_valid() {
        let p = WaveParams::default();
        assert_eq!(p.amplitude, 0.094);
        assert_eq!(p.wavelength, 0.6);
        assert_eq!(p.frequency, 0.5);
        assert_eq!(p.n_waves, 1.0);
        assert_eq!((p.n_q, p.m_q), (0.9, 1.0));
        assert!(p.validate("wave").is_ok());
        assert!((p.period() - 2.0).abs() < 1e-15);
    }

    #[test]
    fn serde_defaults_names_and_unknown_fields() {
        let p: WaveParams = serde_json::from_str(
            r#"{"shape": "fractional", "discretization": "projection", "alpha_w": 0.2}"#,
        )
        .unwrap();
        assert_eq!(p.shape, WaveShape::Fractional);
        assert_eq!(p.discretization, Discretization::Projection);
        assert_eq!(p.alpha_w, 0.2);
        assert_eq!(p.wavelength, 0.6);
        let d: WaveParams = serde_json::from_str("{}").unwrap();
        assert_eq!(d, WaveParams::default());
        assert!(serde_json::from_str::<WaveParams>(r#"{"amplitdue": 0.1}"#).is_err());
        let back: WaveParams = serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
    }

    #[test]
    fn validate_names_fields() {
        let cases: Vec<(WaveParams, &str)> = vec![
            (
                WaveParams {
                    wavelength: 0.0,
                    ..Default::default()
                },
                "w.wavelength",
            ),
            (
                WaveParams {
                    amplitude: f64::NAN,
                    ..Default::default()
                },
                "w.amplitude",
            ),
            (
                WaveParams {
                    n_q: 1.2,
                    ..Default::default()
                },
                "w.n_q",
            ),
            (
                WaveParams {
                    alpha_w: 1.5,
                    ..Default::default()
                },
                "w.alpha_w",
            ),
            (
                WaveParams {
                    phi_t: 2.0,
                    ..Default::default()
                },
                "w.phi_t",
            ),
            (
                WaveParams {
                    c_t: f64::INFINITY,
                    ..Default::default()
                },
                "w.c_t",
            ),
        ];
        for (p, name) in cases {
            match p.validate("w") {
                Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, name),
                other => panic!("expected config error for {name}, got {other:?}"),
            }
        }
    }
}
