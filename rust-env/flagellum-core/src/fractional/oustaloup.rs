//! Oustaloup's recursive approximation of s^gamma over the band [w_b, w_h]
//! with N real zeros and N real poles:
//!
//! ```text
//! G(s) = K prod_{k=1}^{N} (s + w'_k) / (s + w_k),   K = w_h^gamma,
//! w'_k = w_b (w_h/w_b)^((2k - 1 - gamma) / (2N)),   (zeros)
//! w_k  = w_b (w_h/w_b)^((2k - 1 + gamma) / (2N)),   (poles)
//! ```
//!
//! so that |G| runs from w_b^gamma at DC to w_h^gamma at high frequency and the
//! phase is close to gamma pi / 2 inside the band. This is the form the thesis
//! uses (its [6.14]: "four poles and four zeros"). The discrete filter maps
//! each section by Tustin's rule s = (2/T)(z - 1)/(z + 1) and cascades them
//! in second-order sections (transposed direct form II).

use num_complex::Complex64;

use crate::error::{Error, Result};

/// Largest accepted number of pole/zero pairs.
pub const MAX_POLES: usize = 64;

/// The continuous Oustaloup approximation of s^gamma.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Oustaloup {
    /// Fractional order gamma (negative: integrator).
    pub gamma: f64,
    /// Lower band edge w_b (rad/s).
    pub w_b: f64,
    /// Upper band edge w_h (rad/s).
    pub w_h: f64,
    /// Zero frequencies w'_k (rad/s): G has zeros at s = -w'_k.
    pub zeros: Vec<f64>,
    /// Pole frequencies w_k (rad/s): G has poles at s = -w_k.
    pub poles: Vec<f64>,
    /// Gain K = w_h^gamma.
    pub gain: f64,
}

impl Oustaloup {
    /// Approximates s^`gamma`, gamma in [-1, 1], over `[w_b, w_h]` (0 < w_b < w_h)
    /// with `n` pole/zero pairs (1..=64).
    pub fn new(gamma: f64, w_b: f64, w_h: f64, n: usize) -> Result<Self> {
        if !(gamma.is_finite() && (-1.0..=1.0).contains(&gamma)) {
            return Err(Error::config(
                "gamma",
                format!("fractional order must be a finite number in [-1, 1], got {gamma}"),
            ));
        }
        crate::error::require_positive("w_b", w_b)?;
        crate::error::require_positive("w_h", w_h)?;
        if w_h <= w_b {
            return Err(Error::config(
                "w_h",
                format!("upper band edge must exceed w_b = {w_b}, got {w_h}"),
            ));
        }
        if !(1..=MAX_POLES).contains(&n) {
            return Err(Error::config(
                "n",
                format!("number of poles must be in [1, {MAX_POLES}], got {n}"),
            ));
        }
        let ratio = w_h / w_b;
        let nn = 2.0 * n as f64;
        let zeros = (1..=n)
            .map(|k| w_b * ratio.powf((2.0 * k as f64 - 1.0 - gamma) / nn))
            .collect();
        let poles = (1..=n)
            .map(|k| w_b * ratio.powf((2.0 * k as f64 - 1.0 + gamma) / nn))
            .collect();
        Ok(Oustaloup {
            gamma,
            w_b,
            w_h,
            zeros,
            poles,
            gain: w_h.powf(gamma),
        })
    }

    /// G(j w).
    pub fn freq_response(&self, w: f64) -> Complex64 {
        self.eval(Complex64::new(0.0, w))
    }

    /// G(s) at a complex `s`.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        self.zeros
            .iter()
            .zip(&self.poles)
            .fold(Complex64::new(self.gain, 0.0), |g, (z, p)| {
                g * (s + z) / (s + p)
            })
    }

    /// Numerator and denominator polynomial coefficients, highest power
    /// first, with the gain in the numerator.
    pub fn polynomials(&self) -> (Vec<f64>, Vec<f64>) {
        let expand = |roots: &[f64]| {
            let mut c = vec![1.0];
            for r in roots {
                let mut next = vec![0.0; c.len() + 1];
                for (i, ci) in c.iter().enumerate() {
                    next[i] += ci;
                    next[i + 1] += ci * r;
                }
                c = next;
            }
            c
        };
        let num = expand(&self.zeros).iter().map(|c| c * self.gain).collect();
        (num, expand(&self.poles))
    }

    /// The Tustin discretization with sample time `ts` > 0.
    pub fn discretize(&self, ts: f64) -> Result<OustaloupFilter> {
        OustaloupFilter::new(self, ts)
    }
}

/// One second-order section y/u = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2),
/// transposed direct form II.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Biquad {
    /// Numerator coefficients b0, b1, b2.
    pub b: [f64; 3],
    /// Denominator coefficients a1, a2 (a0 = 1).
    pub a: [f64; 2],
    s1: f64,
    s2: f64,
}

impl Biquad {
    /// A section with the given coefficients and zero state.
    pub fn new(b: [f64; 3], a: [f64; 2]) -> Self {
        Biquad {
            b,
            a,
            s1: 0.0,
            s2: 0.0,
        }
    }

    /// Tustin image of the first-order section (s + z) / (s + p) with sample time `ts`.
    fn tustin_first_order(z: f64, p: f64, ts: f64) -> ([f64; 2], [f64; 2]) {
        let c = 2.0 / ts;
        // (c (1 - q) + z (1 + q)) / (c (1 - q) + p (1 + q)), q = z^-1
        let d0 = c + p;
        ([(c + z) / d0, (z - c) / d0], [1.0, (p - c) / d0])
    }

    /// Product of two Tustin first-order sections as one biquad.
    fn from_pair(a: ([f64; 2], [f64; 2]), b: Option<([f64; 2], [f64; 2])>) -> Self {
        match b {
            Some((nb, db)) => Biquad::new(
                [
                    a.0[0] * nb[0],
                    a.0[0] * nb[1] + a.0[1] * nb[0],
                    a.0[1] * nb[1],
                ],
                [a.1[1] + db[1], a.1[1] * db[1]],
            ),
            None => Biquad::new([a.0[0], a.0[1], 0.0], [a.1[1], 0.0]),
        }
    }

    /// One sample through the section.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        let y = self.b[0] * u + self.s1;
        self.s1 = self.b[1] * u - self.a[0] * y + self.s2;
        self.s2 = self.b[2] * u - self.a[1] * y;
        y
    }

    /// H(e^{j w ts}) of the section.
    pub fn freq_response(&self, w: f64, ts: f64) -> Complex64 {
        let q = Complex64::from_polar(1.0, -w * ts);
        (self.b[0] + self.b[1] * q + self.b[2] * q * q) / (1.0 + self.a[0] * q + self.a[1] * q * q)
    }

    /// Zeroes the state.
    pub fn reset(&mut self) {
        self.s1 = 0.0;
        self.s2 = 0.0;
    }
}

/// The Tustin-discretized Oustaloup filter: a gain and a cascade of
/// second-order sections. `step(u)` advances one sample, no allocation.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OustaloupFilter {
    /// Overall gain K.
    pub gain: f64,
    /// Cascaded sections.
    pub sections: Vec<Biquad>,
    /// Sample time (s).
    pub ts: f64,
}

impl OustaloupFilter {
    /// Discretizes `cont` by Tustin's rule with sample time `ts` > 0.
    pub fn new(cont: &Oustaloup, ts: f64) -> Result<Self> {
        crate::error::require_positive("ts", ts)?;
        let firsts: Vec<_> = cont
            .zeros
            .iter()
            .zip(&cont.poles)
            .map(|(z, p)| Biquad::tustin_first_order(*z, *p, ts))
            .collect();
        let sections = firsts
            .chunks(2)
            .map(|c| Biquad::from_pair(c[0], c.get(1).copied()))
            .collect();
        Ok(OustaloupFilter {
            gain: cont.gain,
            sections,
            ts,
        })
    }

    /// Convenience: approximates s^gamma on [w_b, w_h] with `n` pairs and
    /// discretizes it with sample time `ts`.
    pub fn design(gamma: f64, w_b: f64, w_h: f64, n: usize, ts: f64) -> Result<Self> {
        Oustaloup::new(gamma, w_b, w_h, n)?.discretize(ts)
    }

    /// Feeds one input sample, returns the output sample.
    #[inline]
    pub fn step(&mut self, u: f64) -> f64 {
        self.sections
            .iter_mut()
            .fold(self.gain * u, |x, s| s.step(x))
    }

    /// Discrete frequency response H(e^{j w ts}).
    pub fn freq_response(&self, w: f64) -> Complex64 {
        self.sections
            .iter()
            .fold(Complex64::new(self.gain, 0.0), |h, s| {
                h * s.freq_response(w, self.ts)
            })
    }

    /// Zeroes the state of every section.
    pub fn reset(&mut self) {
        self.sections.iter_mut().for_each(Biquad::reset);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    /// Worst magnitude (relative) and phase (rad) error against (j w)^gamma
    /// on a log grid of [lo, hi].
    fn band_error(o: &Oustaloup, lo: f64, hi: f64) -> (f64, f64) {
        let (mut em, mut ep) = (0.0f64, 0.0f64);
        for i in 0..=200 {
            let w = lo * (hi / lo).powf(i as f64 / 200.0);
            let g = o.freq_response(w);
            em = em.max((g.norm() / w.powf(o.gamma) - 1.0).abs());
            ep = ep.max((g.arg() - o.gamma * FRAC_PI_2).abs());
        }
        (em, ep)
    }

    #[test]
    fn magnitude_and_phase_inside_band() {
        // 10 pairs over 5 decades. The error comes from the band edges (it does
        // not shrink with N and grows with |gamma|): within [10 w_b, w_h / 10]
        // |G| is within 0.5 % and the phase within 7 % of gamma pi / 2, two
        // decades in 0.1 % and 0.8 %.
        for &gamma in &[0.5, -0.5, 0.3, -0.62, 0.9] {
            let o = Oustaloup::new(gamma, 1e-2, 1e3, 10).unwrap();
            let (em, ep) = band_error(&o, 1e-1, 1e2);
            let (cm, cp) = band_error(&o, 1.0, 1e1);
            println!(
                "gamma {gamma}: [10 w_b, w_h/10] |G| {em:.2e}, phase {:.3} deg; [100 w_b, w_h/100] |G| {cm:.2e}, phase {:.3} deg",
                ep.to_degrees(),
                cp.to_degrees()
            );
            let ideal = gamma.abs() * FRAC_PI_2;
            assert!(em < 5e-3, "gamma {gamma}: magnitude error {em}");
            assert!(ep < 0.07 * ideal, "gamma {gamma}: phase error {ep}");
            assert!(cm < 1e-3, "gamma {gamma}: central magnitude error {cm}");
            assert!(
                cp < 0.008 * ideal,
                "gamma {gamma}: central phase error {cp}"
            );
        }
        // Band-edge gains are exact by construction.
        let o = Oustaloup::new(0.5, 1e-2, 1e3, 5).unwrap();
        assert!((o.freq_response(1e-9).norm() - 0.1).abs() < 1e-6);
        assert!((o.freq_response(1e9).norm() / 1e3f64.sqrt() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn more_poles_are_more_accurate() {
        let e = |n| band_error(&Oustaloup::new(0.5, 1e-2, 1e2, n).unwrap(), 1e-1, 1e1).1;
        assert!(e(8) < e(4) && e(4) < e(2));
    }

    #[test]
    fn matches_thesis_fractional_integrator() {
        // Thesis [6.14]: 15.62 / s^0.62 with 4 poles/zeros on [0.001, 100] rad/s.
        let num = [32.08, 1981.0, 6511.0, 1196.0, 11.7];
        let den = [36.47, 372.9, 202.9, 6.175, 0.01];
        let poly =
            |c: &[f64], s: Complex64| c.iter().fold(Complex64::new(0.0, 0.0), |a, ci| a * s + ci);
        let o = Oustaloup::new(-0.62, 1e-3, 1e2, 4).unwrap();
        for &w in &[0.01, 0.1, 1.0, 5.0, 10.0] {
            let s = Complex64::new(0.0, w);
            let thesis = poly(&num, s) / poly(&den, s);
            let ours = 15.62 * o.freq_response(w);
            let rel = (ours - thesis).norm() / thesis.norm();
            assert!(rel < 0.03, "w {w}: {ours} vs thesis {thesis}");
        }
        let (n, d) = o.polynomials();
        // Normalized like the thesis (leading den 36.47): compare the s^3 den coefficient.
        let scale = 36.47 / d[0];
        assert!((d[1] * scale / 372.9 - 1.0).abs() < 0.05);
        assert!((15.62 * n[0] / d[0] - 32.08 / 36.47).abs() < 0.03);
    }

    #[test]
    fn tustin_filter_matches_continuous_sine_response() {
        let o = Oustaloup::new(0.5, 1.0, 1e3, 6).unwrap();
        let ts = 1e-4;
        let mut f = o.discretize(ts).unwrap();
        let w = 30.0;
        // Steady state after 20 s: fit y = A sin + B cos over the last 2 s.
        let n = (20.0 / ts) as usize;
        let m = (2.0 / ts) as usize;
        let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..n {
            let t = k as f64 * ts;
            let y = f.step((w * t).sin());
            if k >= n - m {
                let (s, c) = (w * t).sin_cos();
                ss += s * s;
                sc += s * c;
                cc += c * c;
                ys += y * s;
                yc += y * c;
            }
        }
        let det = ss * cc - sc * sc;
        let a = (ys * cc - yc * sc) / det;
        let b = (yc * ss - ys * sc) / det;
        let measured = Complex64::new(a, b); // y = |G| sin(wt + phi) => a = |G| cos phi, b = |G| sin phi
        let g = o.freq_response(w);
        assert!((measured - g).norm() / g.norm() < 2e-3, "{measured} vs {g}");
        // The discrete response equals the continuous one at the Tustin-warped frequency.
        let wd = 500.0;
        let warped = 2.0 / ts * (wd * ts / 2.0).tan();
        assert!(
            (f.freq_response(wd) - o.freq_response(warped)).norm()
                < 1e-9 * o.freq_response(warped).norm()
        );
        f.reset();
        assert_eq!(f.step(0.0), 0.0);
    }

    #[test]
    fn bad_input_names_the_field() {
        let field = |r: Result<Oustaloup>| match r {
            Err(Error::InvalidConfig { field, .. }) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(field(Oustaloup::new(1.5, 1.0, 10.0, 4)), "gamma");
        assert_eq!(field(Oustaloup::new(0.5, 0.0, 10.0, 4)), "w_b");
        assert_eq!(field(Oustaloup::new(0.5, 10.0, 1.0, 4)), "w_h");
        assert_eq!(field(Oustaloup::new(0.5, 1.0, 10.0, 0)), "n");
        assert!(
            Oustaloup::new(0.5, 1.0, 10.0, 2)
                .unwrap()
                .discretize(0.0)
                .is_err()
        );
    }
}
