//! IPMC link model (thesis Section 6.2, MODEL.md section 4): voltage to tip
//! deflection
//!
//! ```text
//! P(s) = s^-0.5 * a0 / (b2 s^2 + b1 s + 1)      [6.2, 6.3, 6.9]
//! ```
//!
//! a fractional integrator (the electrical dynamics) in series with the first
//! bending mode, with Table 6.3's parameters per link. The discrete form
//! realizes s^-0.5 by an Oustaloup filter and the second-order mode by
//! Tustin's rule, both streaming.

use num_complex::Complex64;

use super::super::fractional::{Biquad, OustaloupFilter};
use crate::error::{Error, Result, require_positive};

/// Identified second-order IPMC link model G_1 (Table 6.3), behind s^-0.5.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IpmcLink {
    /// Gain a0 (m per V s^0.5 as identified; the thesis gives mm-scale units).
    pub a0: f64,
    /// Second-order coefficient b2 (s^2).
    pub b2: f64,
    /// First-order coefficient b1 (s).
    pub b1: f64,
}

impl IpmcLink {
    /// Table 6.3's G_1 for link 1, 2 or 3 (measured at the tip of that link
    /// when the first link is driven).
    pub fn thesis(link: usize) -> Result<Self> {
        let (a0, b2, b1) = match link {
            1 => (13.70e-3, 1.62e-3, 12.60e-3),
            2 => (51.00e-3, 1.61e-3, 12.72e-3),
            3 => (376.09e-3, 2.13e-3, 23.31e-3),
            _ => {
                return Err(Error::input(
                    "link",
                    format!("IPMC link must be 1, 2 or 3, got {link}"),
                ));
            }
        };
        Ok(IpmcLink { a0, b2, b1 })
    }

    /// Checks the coefficients are finite and > 0.
    pub fn validate(&self) -> Result<()> {
        require_positive("ipmc.a0", self.a0)?;
        require_positive("ipmc.b2", self.b2)?;
        require_positive("ipmc.b1", self.b1)
    }

    /// P(j w), w > 0.
    pub fn freq_response(&self, w: f64) -> Complex64 {
        let s = Complex64::new(0.0, w);
        s.powf(-0.5) * self.a0 / (self.b2 * s * s + self.b1 * s + 1.0)
    }

    /// The discrete model with sample time `ts`: s^-0.5 by an `n`-pair
    /// Oustaloup filter on [w_b, w_h], the mode by Tustin.
    pub fn discretize(&self, ts: f64, w_b: f64, w_h: f64, n: usize) -> Result<IpmcFilter> {
        self.validate()?;
        require_positive("ts", ts)?;
        let half = OustaloupFilter::design(-0.5, w_b, w_h, n, ts)?;
        // a0 / (b2 s^2 + b1 s + 1), s = c (1 - q) / (1 + q), c = 2 / ts.
        let c = 2.0 / ts;
        let (k2, k1) = (self.b2 * c * c, self.b1 * c);
        let d0 = k2 + k1 + 1.0;
        let mode = Biquad::new(
            [self.a0 / d0, 2.0 * self.a0 / d0, self.a0 / d0],
            [(2.0 - 2.0 * k2) / d0, (k2 - k1 + 1.0) / d0],
        );
        Ok(IpmcFilter { half, mode, ts })
    }
}

/// The streaming discrete IPMC model: voltage samples in, deflection out.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IpmcFilter {
    half: OustaloupFilter,
    mode: Biquad,
    ts: f64,
}

impl IpmcFilter {
    /// One voltage sample in, one deflection sample out.
    pub fn step(&mut self, v: f64) -> f64 {
        let x = self.half.step(v);
        self.mode.step(x)
    }

    /// Discrete frequency response at w (rad/s).
    pub fn freq_response(&self, w: f64) -> Complex64 {
        self.half.freq_response(w) * self.mode.freq_response(w, self.ts)
    }

    /// Zeroes the state.
    pub fn reset(&mut self) {
        self.half.reset();
        self.mode.reset();
    }
}

/// Gain crossover frequency (rad/s, where |L(jw)| = 1, found by bisection on a
/// log scale in [lo, hi]) and phase margin (rad) of an open loop `l`.
pub fn crossover_and_margin(l: impl Fn(f64) -> Complex64, lo: f64, hi: f64) -> Option<(f64, f64)> {
    let f = |w: f64| l(w).norm().ln();
    let (mut a, mut b) = (lo.ln(), hi.ln());
    if f(a.exp()) * f(b.exp()) > 0.0 {
        return None;
    }
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(a.exp()) * f(m.exp()) <= 0.0 {
            b = m;
        } else {
            a = m;
        }
    }
    let w = (0.5 * (a + b)).exp();
    Some((w, std::f64::consts::PI + l(w).arg()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use special::Gamma;

    #[test]
    fn discrete_model_matches_continuous_in_band() {
        // The identification band [0.2, 50] rad/s; s^-0.5 on [0.001, 1000] with 12 pairs.
        let link = IpmcLink::thesis(3).unwrap();
        let f = link.discretize(1e-3, 1e-3, 1e3, 12).unwrap();
        for i in 0..=20 {
            let w = 0.2 * (250.0f64).powf(i as f64 / 20.0);
            let (c, d) = (link.freq_response(w), f.freq_response(w));
            assert!((d - c).norm() / c.norm() < 0.03, "w {w}: {d} vs {c}");
        }
    }

    #[test]
    fn step_response_grows_like_sqrt_t() {
        // For 1/w_h << b-times << t << 1/w_b the step response is a0 t^0.5 / Gamma(1.5).
        let link = IpmcLink::thesis(1).unwrap();
        let ts = 1e-3;
        let mut f = link.discretize(ts, 1e-4, 1e3, 14).unwrap();
        let mut y = 0.0;
        for _ in 0..(4.0 / ts) as usize {
            y = f.step(1.0);
        }
        let t: f64 = 4.0 - ts;
        let exact = link.a0 * t.sqrt() / Gamma::gamma(1.5);
        assert!((y - exact).abs() / exact < 0.02, "{y} vs {exact}");
    }

    #[test]
    fn thesis_design_margins_section_6_2() {
        // Fractional integrator C = 15.62 / s^0.62 on the third-link model [6.9]: designed
        // for crossover 5 rad/s and phase margin 75 deg [6.13]. With the printed (rounded)
        // K and lambda we get 5.08 rad/s and 72.1 deg: the phase of [6.9] at 5 rad/s is
        // -52.0 deg and that of s^-0.62 is -55.8 deg.
        let p = IpmcLink::thesis(3).unwrap();
        let ci = |w: f64| Complex64::new(0.0, w).powf(-0.62) * 15.62;
        let (wc, pm) = crossover_and_margin(|w| ci(w) * p.freq_response(w), 0.01, 1e3).unwrap();
        println!(
            "C_I: crossover {wc:.2} rad/s, phase margin {:.1} deg",
            pm.to_degrees()
        );
        assert!((wc - 5.0).abs() < 0.25, "crossover {wc}");
        assert!(
            (pm.to_degrees() - 72.1).abs() < 0.2,
            "margin {}",
            pm.to_degrees()
        );
        assert!((pm.to_degrees() - 75.0).abs() < 3.5);
        // The controllers' own phases at 5 rad/s, as the thesis states them (Figure 6.12):
        // the PID (8.12, 53.36, 0.61) 44 deg, the fractional integrator 56 deg (lag).
        let pid = |w: f64| Complex64::new(8.12, 0.61 * w - 53.36 / w);
        assert!((pid(5.0).arg().to_degrees() + 44.0).abs() < 1.0);
        assert!((ci(5.0).arg().to_degrees() + 56.0).abs() < 0.5);
        // The PID loop: the thesis reports 38 rad/s and 75 deg; with [6.9] we find
        // 31 rad/s and 54 deg (printed, see docs/joint_control.md).
        let (wc, pm) = crossover_and_margin(|w| pid(w) * p.freq_response(w), 0.01, 1e3).unwrap();
        println!(
            "PID: crossover {wc:.2} rad/s, phase margin {:.1} deg",
            pm.to_degrees()
        );
    }

    #[test]
    fn bad_link_number() {
        // The kind, the field and the allowed values, in the error and its message.
        let e = IpmcLink::thesis(4).unwrap_err();
        assert!(
            matches!(&e, Error::InvalidInput { field, .. } if field == "link"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            "invalid input `link`: IPMC link must be 1, 2 or 3, got 4"
        );
        // Each coefficient is checked, and named, on its own: finite and > 0.
        let good = IpmcLink::thesis(1).unwrap();
        assert!(good.validate().is_ok());
        for (field, bad, shown) in [
            ("ipmc.a0", IpmcLink { a0: 0.0, ..good }, "0"),
            ("ipmc.b2", IpmcLink { b2: -1.0, ..good }, "-1"),
            (
                "ipmc.b1",
                IpmcLink {
                    b1: f64::NAN,
                    ..good
                },
                "NaN",
            ),
        ] {
            let e = bad.validate().unwrap_err();
            assert!(
                matches!(&e, Error::InvalidConfig { field: f, .. } if f == field),
                "{e:?}"
            );
            assert_eq!(
                e.to_string(),
                format!("invalid config field `{field}`: must be a finite number > 0, got {shown}")
            );
        }
    }
}
