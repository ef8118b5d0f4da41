//! Tabulated periodic gaits (the thesis's offline `Theta[N_u][T]` table),
//! interpolated by periodic cubic splines.

use super::JointReference;
use super::spline::{CyclicWork, cubic_segment};
use crate::error::{Error, Result};

/// Smallest time between two knots of a gait table (s).
pub const MIN_INTERVAL: f64 = 1e-6;
/// Longest period of a gait table (s): 11.6 days. Beyond it the spline's cubic
/// terms overflow (a 1e300 s period), and no beat is that slow.
pub const MAX_PERIOD: f64 = 1e6;
/// Largest joint angle of a gait table (rad), 159 turns: a plausibility bound
/// (1e19 rad overflows the spline's derivatives); no joint turns that far.
pub const MAX_ANGLE: f64 = 1e3;

/// An arbitrary periodic gait: joint angles (rad) sampled over one period,
/// interpolated by a periodic cubic spline (C2 across the period boundary), so
/// alpha_dot (rad/s) and alpha_ddot (rad/s^2) are the spline's analytic
/// derivatives. Time wraps modulo the period.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GaitTable {
    n_joints: usize,
    /// Number of sample rows n (spline intervals = n, knots = n + 1).
    n_rows: usize,
    period: f64,
    /// Knot times t_0..t_n with t_n = t_0 + period (length n + 1).
    times: Vec<f64>,
    /// Joint-major knot values: values[k * (n + 1) + i], periodic copy at i = n.
    values: Vec<f64>,
    /// Joint-major second derivatives at the knots, same layout as `values`.
    second: Vec<f64>,
}

impl GaitTable {
    /// Builds the table. `times`: strictly increasing, finite sample times (s)
    /// starting at any t0 and covering one period; `angles_row_major`: rows
    /// (alpha_0..alpha_{n_joints-1}) in rad, one row per time. The last row is
    /// NOT a repeat of the first: the period is `period` if given, else
    /// (t_last - t_0) + (t_last - t_{last-1}).
    ///
    /// Errors ([`Error::InvalidInput`], fields `gait.times`, `gait.angles`,
    /// `gait.period`): fewer than 3 rows, non-finite or non-increasing times,
    /// zero joints, wrong number of values, non-finite angles, a non-positive
    /// or non-finite period, a period not longer than the time span, knots
    /// closer than `MIN_INTERVAL`, a period over `MAX_PERIOD` or an angle
    /// beyond `MAX_ANGLE`.
    pub fn new(
        times: &[f64],
        angles_row_major: &[f64],
        n_joints: usize,
        period: Option<f64>,
    ) -> Result<GaitTable> {
        let n = times.len();
        if n < 3 {
            return Err(Error::input(
                "gait.times",
                format!("need at least 3 sample rows, got {n}"),
            ));
        }
        if let Some(i) = times.iter().position(|t| !t.is_finite()) {
            return Err(Error::input(
                "gait.times",
                format!("times must be finite, got {} at row {i}", times[i]),
            ));
        }
        if let Some(i) = (1..n).find(|&i| times[i] <= times[i - 1]) {
            return Err(Error::input(
                "gait.times",
                format!(
                    "times must be strictly increasing, got {} after {} at row {i}",
                    times[i],
                    times[i - 1]
                ),
            ));
        }
        if n_joints == 0 {
            return Err(Error::input("gait.angles", "need at least 1 joint column"));
        }
        let expected = n * n_joints;
        if angles_row_major.len() != expected {
            let got = angles_row_major.len();
            let cols = if got.is_multiple_of(n) {
                format!("{} columns", got / n)
            } else {
                "a non-integer number of columns".to_string()
            };
            return Err(Error::input(
                "gait.angles",
                format!(
                    "expected {n_joints} columns ({expected} values for {n} rows), got {got} values ({cols})"
                ),
            ));
        }
        if let Some(i) = angles_row_major
            .iter()
            .position(|a| !(a.is_finite() && a.abs() <= MAX_ANGLE))
        {
            return Err(Error::input(
                "gait.angles",
                format!(
                    "angles must be finite and within +-{MAX_ANGLE} rad, got {} at row {}, column {}",
                    angles_row_major[i],
                    i / n_joints,
                    i % n_joints
                ),
            ));
        }
        let span = times[n - 1] - times[0];
        let period = match period {
            Some(p) => {
                if !(p.is_finite() && p > 0.0) {
                    return Err(Error::input(
                        "gait.period",
                        format!("must be a finite number > 0, got {p}"),
                    ));
                }
                if p <= span {
                    return Err(Error::input(
                        "gait.period",
                        format!(
                            "must be longer than the time span t_last - t_0 = {span} \
                             (the last row must not repeat the first), got {p}"
                        ),
                    ));
                }
                p
            }
            None => span + (times[n - 1] - times[n - 2]),
        };
        if period > MAX_PERIOD {
            return Err(Error::input(
                "gait.period",
                format!(
                    "must be at most {MAX_PERIOD} s (the samples' span sets it when not given), \
                     got {period}"
                ),
            ));
        }

        let mut knots = Vec::with_capacity(n + 1);
        knots.extend_from_slice(times);
        knots.push(times[0] + period);
        let h: Vec<f64> = (0..n).map(|i| knots[i + 1] - knots[i]).collect();
        // Knots closer than MIN_INTERVAL give a spline whose derivatives
        // overflow (samples 1e-300 s apart); no gait is sampled that finely.
        if let Some(i) = (0..n - 1).find(|&i| h[i] < MIN_INTERVAL) {
            return Err(Error::input(
                "gait.times",
                format!(
                    "samples must be at least {MIN_INTERVAL} s apart, got {} s between rows {i} and {}",
                    h[i],
                    i + 1
                ),
            ));
        }
        if h[n - 1] < MIN_INTERVAL {
            return Err(Error::input(
                "gait.period",
                format!(
                    "must exceed the time span {span} by at least {MIN_INTERVAL} s, got {period}"
                ),
            ));
        }

        let mut values = vec![0.0; n_joints * (n + 1)];
        let mut second = vec![0.0; n_joints * (n + 1)];
        let mut work = CyclicWork::new(&h);
        for k in 0..n_joints {
            let base = k * (n + 1);
            for i in 0..=n {
                values[base + i] = angles_row_major[(i % n) * n_joints + k];
            }
            work.periodic_second_derivatives(&values[base..base + n], &mut second[base..base + n]);
            second[base + n] = second[base];
        }
        Ok(GaitTable {
            n_joints,
            n_rows: n,
            period,
            times: knots,
            values,
            second,
        })
    }

    /// Tabulates any [`JointReference`] over one period at `samples` equally
    /// spaced times t_i = i T / samples (i = 0..samples-1), the thesis's
    /// offline `Theta[N_u][T]` table. Needs `samples >= 3` (field `gait.samples`).
    pub fn tabulate(reference: &dyn JointReference, samples: usize) -> Result<GaitTable> {
        if samples < 3 {
            return Err(Error::input(
                "gait.samples",
                format!("need at least 3 samples, got {samples}"),
            ));
        }
        let nj = reference.n_joints();
        let period = reference.period();
        let mut times = Vec::with_capacity(samples);
        let mut angles = vec![0.0; samples * nj];
        let mut d = vec![0.0; nj];
        let mut dd = vec![0.0; nj];
        for i in 0..samples {
            let t = period * i as f64 / samples as f64;
            times.push(t);
            reference.eval(t, &mut angles[i * nj..(i + 1) * nj], &mut d, &mut dd);
        }
        GaitTable::new(&times, &angles, nj, Some(period))
    }

    /// Knot times t_0..t_{n-1} of the table in s (without the wrap-around knot).
    pub fn times(&self) -> &[f64] {
        &self.times[..self.n_rows]
    }
}

impl JointReference for GaitTable {
    fn n_joints(&self) -> usize {
        self.n_joints
    }

    fn period(&self) -> f64 {
        self.period
    }

    /// Spline value and analytic derivatives at t (s), wrapped into
    /// [t_0, t_0 + period). Each slice has length n_joints. Allocation-free.
    fn eval(&self, t: f64, alpha: &mut [f64], alpha_dot: &mut [f64], alpha_ddot: &mut [f64]) {
        let n = self.n_rows;
        let t0 = self.times[0];
        let tau = t0 + (t - t0).rem_euclid(self.period);
        // Interval i with times[i] <= tau < times[i + 1], clamped to 0..n-1.
        let i = self
            .times
            .partition_point(|&ti| ti <= tau)
            .saturating_sub(1)
            .min(n - 1);
        let h = self.times[i + 1] - self.times[i];
        let b = (tau - self.times[i]) / h;
        for k in 0..self.n_joints {
            let base = k * (n + 1) + i;
            (alpha[k], alpha_dot[k], alpha_ddot[k]) = cubic_segment(
                h,
                b,
                [self.values[base], self.values[base + 1]],
                [self.second[base], self.second[base + 1]],
            );
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waveform::{Discretization, WaveParams, WaveShape, WaveformReference};
    use std::f64::consts::PI;

    const T: f64 = 1.7;
    const NJ: usize = 3;

    fn sinus_table(n: usize, t0: f64) -> GaitTable {
        let times: Vec<f64> = (0..n).map(|i| t0 + T * i as f64 / n as f64).collect();
        let mut ang = Vec::with_capacity(n * NJ);
        for &t in &times {
            for k in 0..NJ {
                ang.push(0.3 * (2.0 * PI * t / T + k as f64).sin());
            }
        }
        GaitTable::new(&times, &ang, NJ, None).unwrap()
    }

    #[test]
    fn reproduces_a_sinusoid_with_derivatives_and_wraps() {
        let g = sinus_table(64, 0.25);
        assert!((g.period() - T).abs() < 1e-12);
        assert_eq!(g.n_joints(), NJ);
        let w = 2.0 * PI / T;
        let (mut a, mut ad, mut add) = ([0.0; NJ], [0.0; NJ], [0.0; NJ]);
        for i in 0..500 {
            // Off-grid points, including outside [t0, t0 + T) (wrap both ways).
            let t = -3.0 + 0.01731 * i as f64;
            g.eval(t, &mut a, &mut ad, &mut add);
            for k in 0..NJ {
                let ph = w * t + k as f64;
                assert!((a[k] - 0.3 * ph.sin()).abs() < 1e-5, "t={t}");
                assert!((ad[k] - 0.3 * w * ph.cos()).abs() < 1e-3 * 0.3 * w);
                assert!((add[k] + 0.3 * w * w * ph.sin()).abs() < 1e-3 * 0.3 * w * w);
            }
        }
        // Exactly on knots the table values are reproduced.
        g.eval(0.25, &mut a, &mut ad, &mut add);
        assert!((a[1] - 0.3 * (2.0 * PI * 0.25 / T + 1.0).sin()).abs() < 1e-14);
    }

    #[test]
    fn non_uniform_times_and_explicit_period() {
        // Non-uniform sampling; the spline still interpolates the samples and is periodic.
        let times = [0.0, 0.1, 0.35, 0.5, 0.8, 1.2, 1.5];
        let period = 1.7;
        let f = |t: f64| 0.2 * (2.0 * PI * t / period).cos();
        let ang: Vec<f64> = times.iter().map(|&t| f(t)).collect();
        let g = GaitTable::new(&times, &ang, 1, Some(period)).unwrap();
        let (mut a, mut ad, mut add) = ([0.0], [0.0], [0.0]);
        for &t in &times {
            g.eval(t, &mut a, &mut ad, &mut add);
            assert!((a[0] - f(t)).abs() < 1e-14);
        }
        // C2 continuity across the period boundary.
        let e = 1e-9;
        let (mut b, mut bd, mut bdd) = ([0.0], [0.0], [0.0]);
        g.eval(period - e, &mut a, &mut ad, &mut add);
        g.eval(period + e, &mut b, &mut bd, &mut bdd);
        assert!((a[0] - b[0]).abs() < 1e-8);
        assert!((ad[0] - bd[0]).abs() < 1e-7);
        assert!((add[0] - bdd[0]).abs() < 1e-6);
        // Derivatives are consistent with the values.
        let h = 1e-5;
        let t = 0.61;
        g.eval(t, &mut a, &mut ad, &mut add);
        g.eval(t + h, &mut b, &mut bd, &mut bdd);
        let (mut c, mut cd, mut cdd) = ([0.0], [0.0], [0.0]);
        g.eval(t - h, &mut c, &mut cd, &mut cdd);
        assert!((ad[0] - (b[0] - c[0]) / (2.0 * h)).abs() < 1e-8);
        assert!((add[0] - (bd[0] - cd[0]) / (2.0 * h)).abs() < 1e-6);
    }

    fn field_of(r: Result<GaitTable>) -> String {
        match r {
            Err(Error::InvalidInput { field, .. }) => field,
            other => panic!("expected input error, got {other:?}"),
        }
    }

    #[test]
    fn rejects_malformed_input() {
        let t3 = [0.0, 0.5, 1.0];
        let a3 = [0.0, 0.1, 0.2];
        assert_eq!(
            field_of(GaitTable::new(&[0.0, 1.0], &[0.0, 0.1], 1, None)),
            "gait.times"
        );
        assert_eq!(
            field_of(GaitTable::new(&[0.0, 1.0, 1.0], &a3, 1, None)),
            "gait.times"
        );
        assert_eq!(
            field_of(GaitTable::new(&[0.0, 2.0, 1.0], &a3, 1, None)),
            "gait.times"
        );
        assert_eq!(
            field_of(GaitTable::new(&[0.0, f64::NAN, 1.0], &a3, 1, None)),
            "gait.times"
        );
        assert_eq!(
            field_of(GaitTable::new(&t3, &[0.0, f64::NAN, 0.2], 1, None)),
            "gait.angles"
        );
        assert_eq!(field_of(GaitTable::new(&t3, &a3, 2, None)), "gait.angles");
        assert_eq!(field_of(GaitTable::new(&t3, &a3, 0, None)), "gait.angles");
        assert_eq!(
            field_of(GaitTable::new(&t3, &a3, 1, Some(0.0))),
            "gait.period"
        );
        assert_eq!(
            field_of(GaitTable::new(&t3, &a3, 1, Some(-1.0))),
            "gait.period"
        );
        assert_eq!(
            field_of(GaitTable::new(&t3, &a3, 1, Some(f64::NAN))),
            "gait.period"
        );
        assert_eq!(
            field_of(GaitTable::new(&t3, &a3, 1, Some(1.0))),
            "gait.period"
        );
        assert!(GaitTable::new(&t3, &a3, 1, Some(1.2)).is_ok());
        // Past the plausibility bounds the spline overflows (found by proptest:
        // angles of 1e19 rad over a 1e300 s period): refused, named.
        assert_eq!(
            field_of(GaitTable::new(&t3, &a3, 1, Some(1e300))),
            "gait.period"
        );
        assert_eq!(
            field_of(GaitTable::new(&[0.0, 1e300, 2e300], &a3, 1, None)),
            "gait.period"
        );
        assert_eq!(
            field_of(GaitTable::new(&t3, &[0.0, 1e19, 0.2], 1, None)),
            "gait.angles"
        );
        assert!(GaitTable::new(&t3, &[0.0, MAX_ANGLE, 0.2], 1, Some(MAX_PERIOD)).is_ok());
        // The width message says expected vs got columns.
        match GaitTable::new(&t3, &[0.0; 6], 1, None) {
            Err(Error::InvalidInput { reason, .. }) => {
                assert!(
                    reason.contains("expected 1 columns") && reason.contains("2 columns"),
                    "{reason}"
                );
            }
            other => panic!("{other:?}"),
        }
        let g = sinus_table(8, 0.0);
        assert_eq!(field_of(GaitTable::tabulate(&g, 2)), "gait.samples");
    }

    #[test]
    fn tabulated_waveform_reference_agrees() {
        for (shape, method) in [
            (WaveShape::Harmonic, Discretization::Fitting),
            (WaveShape::Fractional, Discretization::Fitting),
            (WaveShape::Quadratic, Discretization::Projection),
        ] {
            let p = WaveParams {
                shape,
                discretization: method,
                alpha_w: 0.2,
                ..Default::default()
            };
            let r = WaveformReference::new(&p, &[0.1; 7]).unwrap();
            let g = GaitTable::tabulate(&r, 256).unwrap();
            assert_eq!(g.n_joints(), 6);
            assert_eq!(g.period(), r.period());
            let (mut a, mut ad, mut add) = ([0.0; 6], [0.0; 6], [0.0; 6]);
            let (mut b, mut bd, mut bdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
            let (mut e_dd, mut m_dd) = (0.0f64, 0.0f64);
            for i in 0..300 {
                let t = 0.0137 * i as f64;
                r.eval(t, &mut a, &mut ad, &mut add);
                g.eval(t, &mut b, &mut bd, &mut bdd);
                for k in 0..6 {
                    assert!((a[k] - b[k]).abs() < 1e-6, "{shape:?} t={t} k={k}");
                    // Spline derivatives converge as h^3 and h^2.
                    assert!((ad[k] - bd[k]).abs() < 1e-4 * (1.0 + ad[k].abs()));
                    e_dd = e_dd.max((add[k] - bdd[k]).abs());
                    m_dd = m_dd.max(add[k].abs());
                }
            }
            assert!(e_dd < 2e-3 * m_dd, "{shape:?}: {e_dd} vs max {m_dd}");
        }
    }
}
