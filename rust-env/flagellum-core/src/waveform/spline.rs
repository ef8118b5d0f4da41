//! Periodic cubic splines: the shared machinery of [`super::GaitTable`] and of
//! [`PeriodicSpline`], a scalar periodic signal with exact derivatives.

use crate::error::{Error, Result};

/// A scalar periodic signal f(t) sampled at n >= 3 knots over one period and
/// interpolated by a periodic cubic spline (C2 across the period boundary);
/// f' and f'' are the spline's exact derivatives. Time wraps modulo the period.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PeriodicSpline {
    period: f64,
    /// Knot times t_0..t_n, t_n = t_0 + period.
    times: Vec<f64>,
    /// Values at the knots (periodic copy at n).
    values: Vec<f64>,
    /// Second derivatives at the knots (periodic copy at n).
    second: Vec<f64>,
}

impl PeriodicSpline {
    /// A spline through `samples` taken at the equally spaced times
    /// t_i = i period / n, i = 0..n-1 (the last sample is not a repeat of the
    /// first). Errors name `field`: fewer than 3 samples, a non-finite sample,
    /// a non-positive or non-finite period.
    pub fn uniform(field: &str, samples: &[f64], period: f64) -> Result<PeriodicSpline> {
        let n = samples.len();
        if n < 3 {
            return Err(Error::config(
                field,
                format!("need at least 3 samples over the period, got {n}"),
            ));
        }
        if let Some(i) = samples.iter().position(|v| !v.is_finite()) {
            return Err(Error::config(
                field,
                format!("samples must be finite, got {} at index {i}", samples[i]),
            ));
        }
        crate::error::require_positive(&format!("{field}.period"), period)?;
        let times: Vec<f64> = (0..=n).map(|i| period * i as f64 / n as f64).collect();
        let h = vec![period / n as f64; n];
        let mut second = vec![0.0; n + 1];
        CyclicWork::new(&h).periodic_second_derivatives(samples, &mut second[..n]);
        second[n] = second[0];
        let mut values = samples.to_vec();
        values.push(samples[0]);
        Ok(PeriodicSpline {
            period,
            times,
            values,
            second,
        })
    }

    /// The period in s (or whatever unit the times are in).
    pub fn period(&self) -> f64 {
        self.period
    }

    /// (f, f', f'') at t, wrapped into [0, period).
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.values.len() - 1;
        let tau = crate::waveform::wrap_period(t, self.period);
        let i = self
            .times
            .partition_point(|&ti| ti <= tau)
            .saturating_sub(1)
            .min(n - 1);
        let h = self.times[i + 1] - self.times[i];
        cubic_segment(
            h,
            (tau - self.times[i]) / h,
            [self.values[i], self.values[i + 1]],
            [self.second[i], self.second[i + 1]],
        )
    }

    /// Mean of the spline over one period (exact: the integral of each cubic
    /// segment is h (y0 + y1) / 2 - h^3 (M0 + M1) / 24).
    pub fn mean(&self) -> f64 {
        let n = self.values.len() - 1;
        let mut s = 0.0;
        for i in 0..n {
            let h = self.times[i + 1] - self.times[i];
            s += h * (self.values[i] + self.values[i + 1]) / 2.0
                - h * h * h * (self.second[i] + self.second[i + 1]) / 24.0;
        }
        s / self.period
    }
}

/// Value, first and second derivative of the cubic spline segment of length h
/// at relative position b = (t - t_i) / h in [0, 1], with end values y and end
/// second derivatives m.
#[inline]
pub(crate) fn cubic_segment(h: f64, b: f64, y: [f64; 2], m: [f64; 2]) -> (f64, f64, f64) {
    let a = 1.0 - b;
    let f = a * y[0] + b * y[1] + ((a * a * a - a) * m[0] + (b * b * b - b) * m[1]) * h * h / 6.0;
    let d = (y[1] - y[0]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m[0]
        + (3.0 * b * b - 1.0) / 6.0 * h * m[1];
    (f, d, a * m[0] + b * m[1])
}

/// Scratch space of the cyclic tridiagonal solver (Sherman-Morrison).
pub(crate) struct CyclicWork {
    /// Interval lengths h_i (knot i to i + 1), n of them.
    h: Vec<f64>,
    sub: Vec<f64>,
    diag: Vec<f64>,
    rhs: Vec<f64>,
    bb: Vec<f64>,
    u: Vec<f64>,
    z: Vec<f64>,
    gam: Vec<f64>,
}

impl CyclicWork {
    /// Workspace for the periodic spline on intervals `h` (n >= 3, each > 0).
    pub(crate) fn new(h: &[f64]) -> Self {
        let n = h.len();
        CyclicWork {
            h: h.to_vec(),
            sub: (0..n).map(|i| h[(i + n - 1) % n]).collect(),
            diag: (0..n).map(|i| 2.0 * (h[(i + n - 1) % n] + h[i])).collect(),
            rhs: vec![0.0; n],
            bb: vec![0.0; n],
            u: vec![0.0; n],
            z: vec![0.0; n],
            gam: vec![0.0; n],
        }
    }

    /// Second derivatives M_i of the periodic cubic spline through the knot
    /// values `y` (n of them, y_n = y_0): for i = 0..n-1 (indices mod n)
    /// h_{i-1} M_{i-1} + 2 (h_{i-1} + h_i) M_i + h_i M_{i+1}
    ///   = 6 ((y_{i+1} - y_i) / h_i - (y_i - y_{i-1}) / h_{i-1}).
    pub(crate) fn periodic_second_derivatives(&mut self, y: &[f64], m: &mut [f64]) {
        let n = self.h.len();
        let h = &self.h;
        for i in 0..n {
            let im1 = (i + n - 1) % n;
            let ip1 = (i + 1) % n;
            self.rhs[i] = 6.0 * ((y[ip1] - y[i]) / h[i] - (y[i] - y[im1]) / h[im1]);
        }
        let (sub, diag, sup, rhs) = (
            std::mem::take(&mut self.sub),
            std::mem::take(&mut self.diag),
            std::mem::take(&mut self.h),
            std::mem::take(&mut self.rhs),
        );
        self.solve(&sub, &diag, &sup, &rhs, m);
        (self.sub, self.diag, self.h, self.rhs) = (sub, diag, sup, rhs);
    }

    /// Solves the cyclic tridiagonal system: row i is
    /// sub[i] x_{i-1} + diag[i] x_i + sup[i] x_{i+1} = rhs[i] (indices mod n, n >= 3).
    fn solve(&mut self, sub: &[f64], diag: &[f64], sup: &[f64], rhs: &[f64], x: &mut [f64]) {
        let n = diag.len();
        let alpha = sup[n - 1]; // row n-1, column 0
        let beta = sub[0]; // row 0, column n-1
        let gamma = -diag[0];
        self.bb.copy_from_slice(diag);
        self.bb[0] = diag[0] - gamma;
        self.bb[n - 1] = diag[n - 1] - alpha * beta / gamma;
        tridiag(sub, &self.bb, sup, rhs, x, &mut self.gam);
        self.u.fill(0.0);
        self.u[0] = gamma;
        self.u[n - 1] = alpha;
        tridiag(sub, &self.bb, sup, &self.u, &mut self.z, &mut self.gam);
        let fact =
            (x[0] + beta * x[n - 1] / gamma) / (1.0 + self.z[0] + beta * self.z[n - 1] / gamma);
        for (xi, zi) in x.iter_mut().zip(&self.z) {
            *xi -= fact * zi;
        }
    }
}

/// Thomas algorithm for the (non-cyclic) tridiagonal system with sub-diagonal
/// `a` (a[0] unused), diagonal `b`, super-diagonal `c` (c[n-1] unused).
fn tridiag(a: &[f64], b: &[f64], c: &[f64], r: &[f64], x: &mut [f64], gam: &mut [f64]) {
    let n = b.len();
    let mut bet = b[0];
    x[0] = r[0] / bet;
    for j in 1..n {
        gam[j] = c[j - 1] / bet;
        bet = b[j] - a[j] * gam[j];
        x[j] = (r[j] - a[j] * x[j - 1]) / bet;
    }
    for j in (0..n - 1).rev() {
        x[j] -= gam[j + 1] * x[j + 1];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn uniform_spline_reproduces_a_periodic_signal_and_its_mean() {
        let p = 0.8;
        let w = 2.0 * PI / p;
        let f = |t: f64| 3.0 + (w * t).sin() + 0.5 * (2.0 * w * t + 0.3).cos();
        let s: Vec<f64> = (0..200).map(|i| f(p * i as f64 / 200.0)).collect();
        let sp = PeriodicSpline::uniform("q", &s, p).unwrap();
        assert_eq!(sp.period(), p);
        for i in 0..300 {
            let t = -1.0 + 0.01337 * i as f64;
            let (v, d, dd) = sp.eval(t);
            assert!((v - f(t)).abs() < 1e-6, "t={t}");
            let fd = w * (w * t).cos() - w * (2.0 * w * t + 0.3).sin();
            assert!((d - fd).abs() < 1e-3 * w);
            let fdd = -w * w * (w * t).sin() - 2.0 * w * w * (2.0 * w * t + 0.3).cos();
            assert!((dd - fdd).abs() < 1e-2 * w * w);
        }
        assert!((sp.mean() - 3.0).abs() < 1e-9);
        // Exact derivative of the spline itself (not of f): central differences.
        let h = 1e-6;
        let (_, d, dd) = sp.eval(0.3123);
        let fd = (sp.eval(0.3123 + h).0 - sp.eval(0.3123 - h).0) / (2.0 * h);
        let fdd = (sp.eval(0.3123 + h).1 - sp.eval(0.3123 - h).1) / (2.0 * h);
        assert!((d - fd).abs() < 1e-6 && (dd - fdd).abs() < 1e-4);
    }

    #[test]
    fn uniform_spline_rejects_bad_input() {
        for (s, p) in [
            (vec![1.0, 2.0], 1.0),
            (vec![1.0, f64::NAN, 2.0], 1.0),
            (vec![1.0; 4], 0.0),
        ] {
            let e = PeriodicSpline::uniform("fluid.flow.flow_rate", &s, p).unwrap_err();
            assert!(e.to_string().contains("fluid.flow.flow_rate"), "{e}");
        }
    }
}
