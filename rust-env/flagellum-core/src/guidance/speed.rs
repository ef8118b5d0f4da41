//! Speed control [4.47]: a PI on the beat-averaged forward speed that sets the
//! fractional order alpha_w of the fractional waveform.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, require_in_range, require_non_negative, require_positive};

/// Speed-loop parameters. Unknown fields are rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpeedConfig {
    /// Use the speed loop (needs the fractional waveform); otherwise alpha_w
    /// stays at `alpha_w0`. Default false.
    pub enabled: bool,
    /// Forward-speed set-point x_n,ref' (m/s), > 0. Default 0.025.
    pub v_ref: f64,
    /// Proportional gain K_p,alpha (per m/s), >= 0. Default 10.
    pub kp: f64,
    /// Integral gain K_i,alpha (per m), >= 0. Default 4.
    pub ki: f64,
    /// alpha_w with zero speed error and zero integral (the PI's bias) and the
    /// value held while the loop is off or waiting for the first beat, in [0, 1].
    /// Default 0.5.
    pub alpha_w0: f64,
    /// Lower output bound, in [0, alpha_max). Default 0.01: alpha_w = 0 is the
    /// harmonic wave, whose amplitude at the head is c0', while every
    /// alpha_w > 0 has zero amplitude there (x^alpha_w at x = 0), so the speed
    /// jumps at 0 (6-link robot, projection: 35.9 mm/s at 0, 29.2 at 0.001) and
    /// a loop hovering there would chatter between two different gaits.
    pub alpha_min: f64,
    /// Upper output bound, in (alpha_min, 1]. Default 1.
    pub alpha_max: f64,
}

impl Default for SpeedConfig {
    fn default() -> Self {
        SpeedConfig {
            enabled: false,
            v_ref: 0.025,
            kp: 10.0,
            ki: 4.0,
            alpha_w0: 0.5,
            alpha_min: 0.01,
            alpha_max: 1.0,
        }
    }
}

impl SpeedConfig {
    /// Checks every field, naming it as `{prefix}.{field}`.
    pub fn validate(&self, prefix: &str) -> Result<()> {
        let f = |n: &str| format!("{prefix}.{n}");
        require_positive(&f("v_ref"), self.v_ref)?;
        require_non_negative(&f("kp"), self.kp)?;
        require_non_negative(&f("ki"), self.ki)?;
        require_in_range(&f("alpha_max"), self.alpha_max, 0.0, 1.0)?;
        require_in_range(&f("alpha_min"), self.alpha_min, 0.0, self.alpha_max)?;
        if self.alpha_min >= self.alpha_max {
            return Err(Error::config(
                f("alpha_min"),
                format!(
                    "must be < alpha_max = {}, got {}",
                    self.alpha_max, self.alpha_min
                ),
            ));
        }
        require_in_range(
            &f("alpha_w0"),
            self.alpha_w0,
            self.alpha_min,
            self.alpha_max,
        )?;
        Ok(())
    }
}

/// The PI speed controller [4.47] with output clamping to [alpha_min,
/// alpha_max] (within [0, 1]) and
/// conditional-integration anti-windup.
///
/// Sign: a larger alpha_w makes the wave more Carangiform and the robot slower
/// (MODEL.md section 5), so with positive gains
/// alpha_w = clamp(alpha_w0 - K_p e - K_i int e dt), e = v_ref - v. (The
/// thesis prints [4.47] with a plus sign, which with its own statement that
/// speed falls as alpha_w grows would be positive feedback.) Anti-windup: on a
/// step where the unclamped output leaves [0, 1] and the error pushes it further
/// out, the integral advances only up to the value that puts the output on the
/// bound, and stops there.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SpeedPi {
    cfg: SpeedConfig,
    integral: f64,
    output: f64,
}

impl SpeedPi {
    /// A controller with zero integral; validates the config (prefix `speed`).
    pub fn new(cfg: &SpeedConfig) -> Result<SpeedPi> {
        cfg.validate("speed")?;
        Ok(SpeedPi {
            cfg: cfg.clone(),
            integral: 0.0,
            output: cfg.alpha_w0,
        })
    }

    /// The parameters.
    pub fn config(&self) -> &SpeedConfig {
        &self.cfg
    }

    /// Integral of the speed error so far (m).
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// The last output alpha_w.
    pub fn output(&self) -> f64 {
        self.output
    }

    /// Changes the set-point (m/s, > 0).
    pub fn set_reference(&mut self, v_ref: f64) -> Result<()> {
        require_positive("speed.v_ref", v_ref)?;
        self.cfg.v_ref = v_ref;
        Ok(())
    }

    /// One control step: the measured beat-averaged forward speed `v` (m/s)
    /// over a sample time `h` (s); returns alpha_w in [alpha_min, alpha_max].
    pub fn update(&mut self, v: f64, h: f64) -> Result<f64> {
        if !v.is_finite() {
            return Err(Error::Numerical(format!("speed controller got speed {v}")));
        }
        let c = &self.cfg;
        let e = c.v_ref - v;
        let trial = self.integral + e * h;
        let unclamped = c.alpha_w0 - c.kp * e - c.ki * trial;
        // -K_i e h is the integral's push on the output.
        let (lo, hi) = (c.alpha_min, c.alpha_max);
        let bound = if unclamped > hi && e < 0.0 {
            Some(hi)
        } else if unclamped < lo && e > 0.0 {
            Some(lo)
        } else {
            None
        };
        self.integral = match bound {
            None => trial,
            // Integrate up to the bound, no further: the integral that puts the
            // output exactly on it, if it lies between the old and the trial value.
            Some(b) if c.ki > 0.0 => {
                let at_bound = (c.alpha_w0 - c.kp * e - b) / c.ki;
                let (lo, hi) = if trial > self.integral {
                    (self.integral, trial)
                } else {
                    (trial, self.integral)
                };
                if (lo..=hi).contains(&at_bound) {
                    at_bound
                } else {
                    self.integral
                }
            }
            Some(_) => self.integral,
        };
        self.output = (c.alpha_w0 - c.kp * e - c.ki * self.integral).clamp(lo, hi);
        Ok(self.output)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A static plant with a first-order lag: v' = (v_s(alpha) - v) / tau,
    /// v_s = v0 - g alpha (speed falls as alpha_w grows).
    fn closed_loop(v_ref: f64, steps: usize) -> (f64, f64, SpeedPi) {
        let cfg = SpeedConfig {
            enabled: true,
            v_ref,
            kp: 20.0,
            ki: 8.0,
            alpha_w0: 0.5,
            alpha_min: 0.0,
            alpha_max: 1.0,
        };
        let mut pi = SpeedPi::new(&cfg).unwrap();
        let (v0, g, tau, h) = (0.038, 0.023, 2.0, 0.05);
        let mut v = v0 - g * 0.5;
        let mut alpha = 0.5;
        for _ in 0..steps {
            alpha = pi.update(v, h).unwrap();
            v += h * ((v0 - g * alpha) - v) / tau;
        }
        (v, alpha, pi)
    }

    #[test]
    fn reaches_a_reachable_set_point_with_zero_error() {
        // Reachable: v_s(alpha) = 0.03 at alpha = 0.8 / 2.3 = 0.3478.
        let (v, alpha, _) = closed_loop(0.030, 4000);
        assert!((v - 0.030).abs() < 1e-7, "v = {v}");
        assert!((alpha - 0.008 / 0.023).abs() < 1e-5, "alpha = {alpha}");
    }

    #[test]
    fn saturates_without_windup_on_an_unreachable_set_point() {
        // Faster than the harmonic wave: alpha_w pinned at 0, integral bounded.
        let (v, alpha, pi) = closed_loop(0.050, 4000);
        assert!(alpha.abs() < 1e-12, "alpha = {alpha}");
        assert!((v - 0.038).abs() < 1e-6);
        // Without anti-windup the integral would be ~0.012 m/s * 200 s = 2.4 m.
        assert!(pi.integral().abs() < 0.1, "integral {}", pi.integral());
        // The set-point becomes reachable again: recovery is quick because
        // the integral did not wind up.
        let mut pi = pi;
        pi.set_reference(0.030).unwrap();
        let (v0, g, tau, h) = (0.038, 0.023, 2.0, 0.05);
        let mut v = v;
        for _ in 0..1200 {
            let a = pi.update(v, h).unwrap();
            v += h * ((v0 - g * a) - v) / tau;
        }
        assert!((v - 0.030).abs() < 2e-4, "v = {v}");
    }

    #[test]
    fn sign_slower_when_too_fast() {
        let mut pi = SpeedPi::new(&SpeedConfig::default()).unwrap();
        let a_fast = pi.update(0.05, 0.05).unwrap();
        let mut pi = SpeedPi::new(&SpeedConfig::default()).unwrap();
        let a_slow = pi.update(0.0, 0.05).unwrap();
        assert!(a_fast > 0.5 && a_slow < 0.5);
    }

    #[test]
    fn rejects_bad_fields() {
        for (cfg, name) in [
            (
                SpeedConfig {
                    v_ref: 0.0,
                    ..Default::default()
                },
                "speed.v_ref",
            ),
            (
                SpeedConfig {
                    kp: -1.0,
                    ..Default::default()
                },
                "speed.kp",
            ),
            (
                SpeedConfig {
                    alpha_w0: 1.5,
                    ..Default::default()
                },
                "speed.alpha_w0",
            ),
            (
                SpeedConfig {
                    alpha_min: 0.6,
                    alpha_max: 0.4,
                    ..Default::default()
                },
                "speed.alpha_min",
            ),
        ] {
            match SpeedPi::new(&cfg) {
                Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, name),
                other => panic!("{other:?}"),
            }
        }
        let mut pi = SpeedPi::new(&SpeedConfig::default()).unwrap();
        assert!(pi.update(f64::NAN, 0.1).is_err());
    }
}
