//! Grunwald-Letnikov fractional derivative of order mu with a fixed memory
//! window (the "short-memory principle"):
//!
//! ```text
//! D^mu f(t_n) ~= h^-mu sum_{j=0}^{min(n, L)} w_j f(t_n - j h),
//! w_0 = 1, w_j = w_{j-1} (1 - (mu + 1) / j)  (w_j = (-1)^j binom(mu, j)).
//! ```
//!
//! With the whole history (L >= n) it is first-order accurate in h for
//! functions that vanish at t = 0 with their derivatives; a finite window L
//! drops the tail of the history, whose weights decay like j^(-1-mu).

use crate::error::{Error, Result};

/// Largest accepted memory window (samples).
pub const MAX_WINDOW: usize = 10_000_000;

fn check_order(mu: f64) -> Result<()> {
    if mu.is_finite() && (-2.0..=2.0).contains(&mu) {
        Ok(())
    } else {
        Err(Error::config(
            "mu",
            format!("fractional order must be a finite number in [-2, 2], got {mu}"),
        ))
    }
}

fn check_step(h: f64) -> Result<()> {
    crate::error::require_positive("h", h)
}

fn check_window(window: usize) -> Result<()> {
    if (1..=MAX_WINDOW).contains(&window) {
        Ok(())
    } else {
        Err(Error::config(
            "window",
            format!("memory window must be in [1, {MAX_WINDOW}] samples, got {window}"),
        ))
    }
}

/// The first `n` Grunwald-Letnikov binomial weights w_j = (-1)^j binom(mu, j).
pub fn gl_weights(mu: f64, n: usize) -> Vec<f64> {
    let mut w = Vec::with_capacity(n);
    let mut c = 1.0;
    for j in 0..n {
        if j > 0 {
            c *= 1.0 - (mu + 1.0) / j as f64;
        }
        w.push(c);
    }
    w
}

/// Streaming Grunwald-Letnikov derivative: feed one sample per step `h`,
/// get D^mu of the signal at that sample. Holds a ring buffer of the last
/// `window + 1` samples and the precomputed weights; no allocation per step.
/// Samples before the first one fed are taken as zero (the derivative is
/// the one with lower terminal at the first sample minus `h`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct GlDerivative {
    mu: f64,
    scale: f64,
    weights: Vec<f64>,
    ring: Vec<f64>,
    head: usize,
    filled: usize,
}

impl GlDerivative {
    /// Derivative of order `mu` in [-2, 2] (negative orders integrate) with
    /// sample time `h` > 0 and a memory of `window` past samples.
    pub fn new(mu: f64, h: f64, window: usize) -> Result<Self> {
        check_order(mu)?;
        check_step(h)?;
        check_window(window)?;
        Ok(GlDerivative {
            mu,
            scale: h.powf(-mu),
            weights: gl_weights(mu, window + 1),
            ring: vec![0.0; window + 1],
            head: 0,
            filled: 0,
        })
    }

    /// The order mu.
    pub fn order(&self) -> f64 {
        self.mu
    }

    /// Memory window length in samples.
    pub fn window(&self) -> usize {
        self.ring.len() - 1
    }

    /// Forgets the history.
    pub fn reset(&mut self) {
        self.ring.iter_mut().for_each(|v| *v = 0.0);
        self.head = 0;
        self.filled = 0;
    }

    /// Pushes the newest sample `x` and returns D^mu at its time.
    pub fn step(&mut self, x: f64) -> f64 {
        let len = self.ring.len();
        self.head = (self.head + 1) % len;
        self.ring[self.head] = x;
        self.filled = (self.filled + 1).min(len);
        let mut acc = 0.0;
        // j = 0 is the newest sample, j = filled-1 the oldest kept one.
        for (j, w) in self.weights[..self.filled].iter().enumerate() {
            let idx = (self.head + len - j) % len;
            acc += w * self.ring[idx];
        }
        self.scale * acc
    }
}

/// Batch Grunwald-Letnikov derivative of uniformly sampled `samples` (step
/// `h`) with a memory of `window` past samples; element n is D^mu at t_n.
pub fn gl_derivative(mu: f64, h: f64, samples: &[f64], window: usize) -> Result<Vec<f64>> {
    check_order(mu)?;
    check_step(h)?;
    check_window(window)?;
    if let Some(i) = samples.iter().position(|v| !v.is_finite()) {
        return Err(Error::input(
            "samples",
            format!("element {i} is not finite"),
        ));
    }
    let w = gl_weights(mu, window.min(samples.len()) + 1);
    let scale = h.powf(-mu);
    Ok((0..samples.len())
        .map(|n| {
            let m = n.min(window);
            scale * (0..=m).map(|j| w[j] * samples[n - j]).sum::<f64>()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use special::Gamma;

    /// D^mu t^p = Gamma(p+1) / Gamma(p+1-mu) t^(p-mu) (Riemann-Liouville, lower terminal 0).
    fn exact(p: f64, mu: f64, t: f64) -> f64 {
        Gamma::gamma(p + 1.0) / Gamma::gamma(p + 1.0 - mu) * t.powf(p - mu)
    }

    fn error_at_one(p: f64, mu: f64, n: usize) -> f64 {
        let h = 1.0 / n as f64;
        let f: Vec<f64> = (0..=n).map(|k| (k as f64 * h).powf(p)).collect();
        let d = gl_derivative(mu, h, &f, n + 1).unwrap();
        (d[n] - exact(p, mu, 1.0)).abs()
    }

    #[test]
    fn weights_are_signed_binomials() {
        let w = gl_weights(0.5, 4);
        // (-1)^j binom(1/2, j): 1, -1/2, -1/8, -1/16
        for (a, b) in w.iter().zip([1.0, -0.5, -0.125, -0.0625]) {
            assert!((a - b).abs() < 1e-15);
        }
        // integer order 1 is the backward difference
        assert_eq!(gl_weights(1.0, 3), vec![1.0, -1.0, 0.0]);
    }

    #[test]
    fn power_law_converges_first_order() {
        for &(p, mu) in &[(2.0, 0.5), (1.5, 0.3), (3.0, 0.8), (2.0, 1.5), (2.0, -0.5)] {
            let e1 = error_at_one(p, mu, 1000);
            let e2 = error_at_one(p, mu, 2000);
            let rel = e2 / exact(p, mu, 1.0).abs();
            assert!(rel < 2e-3, "p {p} mu {mu}: rel err {rel}");
            let rate = (e1 / e2).log2();
            assert!((0.85..1.3).contains(&rate), "p {p} mu {mu}: order {rate}");
            println!("GL t^{p}, mu {mu}: rel err {rel:.2e}, order {rate:.2}");
        }
    }

    #[test]
    fn streaming_matches_batch_and_window_truncates() {
        let (mu, h, window) = (0.6, 0.01, 50);
        let f: Vec<f64> = (0..300).map(|k| (0.03 * k as f64).sin()).collect();
        let batch = gl_derivative(mu, h, &f, window).unwrap();
        let mut s = GlDerivative::new(mu, h, window).unwrap();
        for (x, b) in f.iter().zip(&batch) {
            assert!((s.step(*x) - b).abs() < 1e-12);
        }
        // The windowed value equals the full-history one minus the dropped tail.
        let full = gl_derivative(mu, h, &f, 1000).unwrap();
        let w = gl_weights(mu, 300);
        let n = 299;
        let tail: f64 = (window + 1..=n).map(|j| w[j] * f[n - j]).sum::<f64>() * h.powf(-mu);
        assert!((full[n] - batch[n] - tail).abs() < 1e-10);
        s.reset();
        assert_eq!(s.step(0.0), 0.0);
    }

    #[test]
    fn windowed_derivative_of_sine_is_close() {
        // Steady state of D^mu sin(w t) is w^mu sin(w t + mu pi / 2); a window
        // of several periods gets within a few percent of the amplitude.
        let (mu, h, w) = (0.5, 1e-3, 2.0 * std::f64::consts::PI);
        let n = 20_000;
        let f: Vec<f64> = (0..n).map(|k| (w * k as f64 * h).sin()).collect();
        let d = gl_derivative(mu, h, &f, 5000).unwrap();
        let mut worst: f64 = 0.0;
        for (k, dk) in d.iter().enumerate().skip(n - 1000) {
            let t = k as f64 * h;
            let e = w.powf(mu) * (w * t + mu * std::f64::consts::FRAC_PI_2).sin();
            worst = worst.max((dk - e).abs());
        }
        assert!(worst / w.powf(mu) < 0.02, "rel err {}", worst / w.powf(mu));
    }

    #[test]
    fn bad_input_names_the_field() {
        assert!(
            matches!(GlDerivative::new(2.5, 0.1, 10), Err(Error::InvalidConfig { field, .. }) if field == "mu")
        );
        assert!(
            matches!(GlDerivative::new(0.5, 0.0, 10), Err(Error::InvalidConfig { field, .. }) if field == "h")
        );
        assert!(
            matches!(GlDerivative::new(0.5, 0.1, 0), Err(Error::InvalidConfig { field, .. }) if field == "window")
        );
        assert!(gl_derivative(0.5, 0.1, &[1.0, f64::NAN], 10).is_err());
    }
}
