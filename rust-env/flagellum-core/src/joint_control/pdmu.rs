//! PD^mu controller [4.38]: u = K_p e + K_d D^mu e, 0 < mu <= 1, the
//! fractional derivative by Grunwald-Letnikov with a memory window or by a
//! Tustin-discretized Oustaloup filter.

use super::{check_limit, saturate};
use crate::error::{Error, Result, require_non_negative, require_positive};
use crate::fractional::{GlDerivative, OustaloupFilter};

/// How D^mu is realized.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum FracDerivative {
    /// Grunwald-Letnikov with a fixed memory window.
    Gl(GlDerivative),
    /// Oustaloup approximation, Tustin-discretized.
    Oustaloup(OustaloupFilter),
}

impl FracDerivative {
    fn step(&mut self, e: f64) -> f64 {
        match self {
            FracDerivative::Gl(g) => g.step(e),
            FracDerivative::Oustaloup(o) => o.step(e),
        }
    }

    fn reset(&mut self) {
        match self {
            FracDerivative::Gl(g) => g.reset(),
            FracDerivative::Oustaloup(o) => o.reset(),
        }
    }
}

/// One PD^mu channel.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct PdMu {
    /// Proportional gain K_p.
    pub kp: f64,
    /// Fractional derivative gain K_d.
    pub kd: f64,
    /// Order mu in (0, 1].
    pub mu: f64,
    /// Output saturation.
    pub limit: Option<f64>,
    deriv: FracDerivative,
}

fn check_mu(mu: f64) -> Result<()> {
    if mu.is_finite() && mu > 0.0 && mu <= 1.0 {
        Ok(())
    } else {
        Err(Error::config(
            "pdmu.mu",
            format!("fractional order must be in (0, 1], got {mu}"),
        ))
    }
}

impl PdMu {
    /// PD^mu with a Grunwald-Letnikov derivative of `window` samples at sample time `ts`.
    pub fn with_gl(
        kp: f64,
        kd: f64,
        mu: f64,
        ts: f64,
        window: usize,
        limit: Option<f64>,
    ) -> Result<Self> {
        Self::check(kp, kd, mu, ts, limit)?;
        Ok(PdMu {
            kp,
            kd,
            mu,
            limit,
            deriv: FracDerivative::Gl(GlDerivative::new(mu, ts, window)?),
        })
    }

    /// PD^mu with an `n`-pair Oustaloup filter on [w_b, w_h], Tustin at `ts`.
    #[allow(clippy::too_many_arguments)]
    pub fn with_oustaloup(
        kp: f64,
        kd: f64,
        mu: f64,
        ts: f64,
        w_b: f64,
        w_h: f64,
        n: usize,
        limit: Option<f64>,
    ) -> Result<Self> {
        Self::check(kp, kd, mu, ts, limit)?;
        Ok(PdMu {
            kp,
            kd,
            mu,
            limit,
            deriv: FracDerivative::Oustaloup(OustaloupFilter::design(mu, w_b, w_h, n, ts)?),
        })
    }

    fn check(kp: f64, kd: f64, mu: f64, ts: f64, limit: Option<f64>) -> Result<()> {
        require_non_negative("pdmu.kp", kp)?;
        require_non_negative("pdmu.kd", kd)?;
        check_mu(mu)?;
        require_positive("pdmu.ts", ts)?;
        check_limit("pdmu.limit", limit)
    }

    /// Clears the derivative's memory.
    pub fn reset(&mut self) {
        self.deriv.reset();
    }

    /// One sample: error in, (saturated) command out.
    pub fn step(&mut self, e: f64) -> f64 {
        let d = self.deriv.step(e);
        saturate(self.kp * e + self.kd * d, self.limit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use special::Gamma;

    #[test]
    fn ramp_error_gives_fractional_power_law() {
        // e = t: u = K_p t + K_d t^(1-mu) / Gamma(2-mu).
        let (kp, kd, mu, ts) = (2.0, 0.5, 0.6, 1e-4);
        let n = 10_000;
        let mut gl = PdMu::with_gl(kp, kd, mu, ts, n + 1, None).unwrap();
        let mut ou = PdMu::with_oustaloup(kp, kd, mu, ts, 1e-2, 1e4, 12, None).unwrap();
        let (mut ug, mut uo) = (0.0, 0.0);
        for k in 0..=n {
            let t = k as f64 * ts;
            ug = gl.step(t);
            uo = ou.step(t);
        }
        let t = n as f64 * ts;
        let exact = kp * t + kd * t.powf(1.0 - mu) / Gamma::gamma(2.0 - mu);
        assert!((ug - exact).abs() / exact < 1e-3, "GL {ug} vs {exact}");
        // Oustaloup is a band-limited approximation: within a few percent at t = 1 s.
        assert!(
            (uo - exact).abs() / exact < 0.03,
            "Oustaloup {uo} vs {exact}"
        );
    }

    #[test]
    fn regulates_type_one_plant_to_zero_error() {
        // Position plant alpha'' = (k u - alpha') / tau: PD^mu drives a step error to zero.
        let (k, tau, ts) = (10.0, 0.05, 1e-3);
        let mut c = PdMu::with_gl(5.0, 0.5, 0.8, ts, 2000, Some(10.0)).unwrap();
        let (mut a, mut w) = (0.0, 0.0);
        for _ in 0..10_000 {
            let u = c.step(1.0 - a);
            let h = ts / 10.0;
            for _ in 0..10 {
                let dw = (k * u - w) / tau;
                w += h * dw;
                a += h * w;
            }
        }
        assert!((a - 1.0).abs() < 1e-3, "final angle {a}");
    }

    #[test]
    fn order_out_of_range_names_the_field() {
        assert!(
            matches!(PdMu::with_gl(1.0, 1.0, 1.2, 0.01, 10, None), Err(Error::InvalidConfig { field, .. }) if field == "pdmu.mu")
        );
        assert!(PdMu::with_gl(1.0, 1.0, 0.0, 0.01, 10, None).is_err());
    }
}
