//! Adaptive embedded Dormand-Prince 5(4) with FSAL and step-size control.

use super::OdeSystem;
use crate::error::{Error, Result, fmt_num};

// Butcher tableau of DOPRI5 (Hairer, Norsett & Wanner, Solving ODEs I, Table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;

const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// 5th-order weights (also row 7 of the tableau: FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Error weights b - b_hat (5th minus embedded 4th order).
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

/// About the most attempted (accepted + rejected) Dormand-Prince steps one
/// decision of a path task may take, summed over its sub-steps (2.5e5: a
/// few seconds of the 6-link robot's torque dynamics on one core). Measured
/// on 2026-12-21 (loaded 2-core machine, all-ones torque actions): a default
/// 0.5 s decision takes 1.5-11 ms, one at `max_torque` = 0.1 N m 0.22 s, and
/// a 60 s decision at 0.1 N m, which took 14 s, now ends at this limit. The
/// work limit of an adaptive run, as [`crate::integrate::MAX_STEPS_PER_CALL`]
/// is that of the fixed steps: a decision stiff enough to need more ends as a
/// numerical failure naming the limit instead of running for minutes or hours
/// ([`DormandPrince::limit_work`]).
pub const MAX_STEPS_PER_DECISION: usize = 250_000;

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;
/// Exponent of the elementary controller, 1 / (q + 1) with embedded order q = 4.
const EXPO: f64 = 1.0 / 5.0;

/// Adaptive Dormand-Prince 5(4) (Hairer-Norsett-Wanner coefficients) with FSAL,
/// error control on the mixed RMS norm
/// `err = sqrt(mean_i((e_i / (atol + rtol * max(|y_i|, |y_new_i|)))^2))` and the
/// standard step-size controller (safety 0.9, factor limits `[0.2, 5]`, no growth
/// right after a rejection). Steps are capped to `[h_min, h_max]`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct DormandPrince {
    /// Relative tolerance (>= 0).
    pub rtol: f64,
    /// Absolute tolerance (>= 0; `rtol + atol` must be > 0).
    pub atol: f64,
    /// Largest step size allowed (> 0, may be infinite).
    pub h_max: f64,
    /// Smallest step size allowed; a step below it is a numerical failure.
    pub h_min: f64,
    /// Maximum number of attempted (accepted + rejected) steps per `integrate` call.
    pub max_steps: usize,
    /// Work budget across calls (0 = none): attempted steps earned per second
    /// of integrated time ([`DormandPrince::limit_work`]).
    work_rate: f64,
    /// Most steps the budget holds.
    work_burst: f64,
    /// Steps the budget holds now.
    work_credit: f64,
    k: [Vec<f64>; 7],
    ystage: Vec<f64>,
    ynew: Vec<f64>,
    /// Step size proposed at the end of the previous call (0 = choose automatically).
    h_next: f64,
    /// The previous call succeeded: `k[0]` holds f(t1, y) at its end (FSAL)
    /// and `ynew` that y, for [`DormandPrince::integrate_continued`].
    carried: bool,
}

/// Counters of one [`DormandPrince::integrate`] call.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AdaptiveStats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected steps (error too large or non-finite trial values).
    pub rejected: usize,
    /// Right-hand-side evaluations, including the starting-step estimate.
    pub rhs_evals: usize,
    /// Size of the last accepted step (the final one may be shortened to land on `t1`).
    pub last_h: f64,
}

impl DormandPrince {
    /// Creates an integrator for `dim` components with defaults: rtol 1e-8,
    /// atol 1e-10, h_max = infinity, h_min = 1e-14, max_steps 10_000_000.
    pub fn new(dim: usize) -> DormandPrince {
        Self::with_tolerances(dim, 1e-8, 1e-10)
    }

    /// Like [`DormandPrince::new`] with the given relative and absolute tolerances.
    pub fn with_tolerances(dim: usize, rtol: f64, atol: f64) -> DormandPrince {
        DormandPrince {
            rtol,
            atol,
            h_max: f64::INFINITY,
            h_min: 1e-14,
            max_steps: 10_000_000,
            work_rate: 0.0,
            work_burst: 0.0,
            work_credit: 0.0,
            k: std::array::from_fn(|_| vec![0.0; dim]),
            ystage: vec![0.0; dim],
            ynew: vec![0.0; dim],
            h_next: 0.0,
            carried: false,
        }
    }

    /// Number of state components the workspace is sized for.
    pub fn dim(&self) -> usize {
        self.ynew.len()
    }

    /// Forgets the step size carried over from the previous call, so the next
    /// call selects its initial step with Hairer's starting-step algorithm
    /// (and refills the work budget).
    pub fn reset(&mut self) {
        self.h_next = 0.0;
        self.carried = false;
        self.work_credit = self.work_burst;
    }

    /// A work budget across calls: every call earns `steps / interval`
    /// attempted steps per second it integrates, the budget holds at most
    /// `steps / 2` (refilled by [`DormandPrince::reset`]), and a step with no
    /// budget left is a numerical failure naming the work limit. So any
    /// `interval` of integration (a decision of a path task) takes at most
    /// about `steps` steps, however its work falls among the calls: a stiff
    /// transient may spend what the easy calls before it saved.
    pub fn limit_work(&mut self, steps: usize, interval: f64) {
        let half = steps as f64 / 2.0;
        self.work_rate = half / interval;
        self.work_burst = half;
        self.work_credit = half;
    }

    fn validate<S: OdeSystem + ?Sized>(&self, sys: &S, t0: f64, y: &[f64], t1: f64) -> Result<()> {
        super::check_dims(self.dim(), sys, y)?;
        if !t0.is_finite() {
            return Err(Error::input("t0", format!("must be finite, got {t0}")));
        }
        if !t1.is_finite() || t1 < t0 {
            return Err(Error::input(
                "t1",
                format!("must be finite and >= t0 = {t0}, got {t1}"),
            ));
        }
        if !(self.rtol >= 0.0 && self.rtol.is_finite()) {
            return Err(Error::config(
                "rtol",
                format!("must be a finite number >= 0, got {}", self.rtol),
            ));
        }
        if !(self.atol >= 0.0 && self.atol.is_finite()) {
            return Err(Error::config(
                "atol",
                format!("must be a finite number >= 0, got {}", self.atol),
            ));
        }
        if self.rtol + self.atol <= 0.0 {
            return Err(Error::config("atol", "rtol + atol must be > 0"));
        }
        if self.h_max.is_nan() || self.h_max <= 0.0 {
            return Err(Error::config(
                "h_max",
                format!("must be > 0, got {}", self.h_max),
            ));
        }
        if !(self.h_min >= 0.0 && self.h_min <= self.h_max) {
            return Err(Error::config(
                "h_min",
                format!("must be in [0, h_max = {}], got {}", self.h_max, self.h_min),
            ));
        }
        Ok(())
    }

    /// RMS norm of `v` weighted by `atol + rtol * |y_i|`.
    fn weighted_norm(&self, v: &[f64], y: &[f64]) -> f64 {
        let sum: f64 = v
            .iter()
            .zip(y)
            .map(|(&vi, &yi)| {
                let r = vi / (self.atol + self.rtol * yi.abs());
                r * r
            })
            .sum();
        (sum / v.len().max(1) as f64).sqrt()
    }

    /// Hairer's starting-step algorithm (HNW I, II.4); expects f(t0, y0) in `k[0]`.
    fn initial_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &[f64],
        stats: &mut AdaptiveStats,
    ) -> Result<f64> {
        let d0 = self.weighted_norm(y, y);
        let d1 = self.weighted_norm(&self.k[0], y);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(self.h_max);
        for ((ys, &yi), &fi) in self.ystage.iter_mut().zip(y).zip(&self.k[0]) {
            *ys = yi + h0 * fi;
        }
        {
            let (head, tail) = self.k.split_at_mut(1);
            sys.rhs(t0 + h0, &self.ystage, &mut tail[0])?;
            stats.rhs_evals += 1;
            for (d, &f0) in tail[0].iter_mut().zip(&head[0]) {
                *d -= f0;
            }
        }
        let d2 = self.weighted_norm(&self.k[1], y) / h0;
        let dmax = if d2.is_finite() { d1.max(d2) } else { d1 };
        let h1 = if dmax <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dmax).powf(EXPO)
        };
        let h = (100.0 * h0).min(h1).min(self.h_max);
        Ok(if h.is_finite() && h > 0.0 { h } else { h0 })
    }

    /// Integrates `y` in place from `t0` to `t1 >= t0`, landing exactly on `t1`.
    ///
    /// The initial step is the step size proposed at the end of the previous
    /// call, or Hairer's automatic estimate on the first call (or after
    /// [`DormandPrince::reset`]). `t1 == t0` is a no-op.
    ///
    /// Errors: [`Error::InvalidInput`] for a wrong `y` length, non-finite times
    /// or `t1 < t0`; [`Error::InvalidConfig`] for bad tolerances or caps;
    /// [`Error::Numerical`] for a non-finite state or derivative, a step size
    /// below `h_min`, or more than `max_steps` attempted steps. Right-hand-side
    /// errors are passed through. On error `y` holds the last accepted state.
    pub fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        t1: f64,
    ) -> Result<AdaptiveStats> {
        self.carried = false;
        self.integrate_from(sys, t0, y, t1, false)
    }

    /// [`DormandPrince::integrate`] continuing the previous call: the caller
    /// vouches that `sys` at (`t0`, `y`) has the derivative it had at the end
    /// of that call (the same system, or one whose change at `t0` is
    /// continuous, e.g. a command ramp starting where the last one ended),
    /// so the first stage reuses it (first same as last across calls: one
    /// right-hand side fewer). Falls back to evaluating it if the previous
    /// call failed, was reset, or ended on another `y` (compared exactly).
    pub fn integrate_continued<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        t1: f64,
    ) -> Result<AdaptiveStats> {
        let reuse = self.carried && y == self.ynew.as_slice();
        self.carried = false;
        self.integrate_from(sys, t0, y, t1, reuse)
    }

    /// The integration loop; `reuse`: `k[0]` already holds f(t0, y).
    fn integrate_from<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        t1: f64,
        reuse: bool,
    ) -> Result<AdaptiveStats> {
        self.validate(sys, t0, y, t1)?;
        let mut stats = AdaptiveStats::default();
        if t1 == t0 {
            return Ok(stats);
        }
        if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::input(
                "y",
                format!("initial state component y[{i}] is not finite ({v})"),
            ));
        }

        if !reuse {
            sys.rhs(t0, y, &mut self.k[0])?;
            stats.rhs_evals += 1;
            check_finite(&self.k[0], "derivative dy/dt", t0)?;
        }

        let mut h = if self.h_next > 0.0 && self.h_next.is_finite() {
            self.h_next.min(self.h_max)
        } else {
            self.initial_step(sys, t0, y, &mut stats)?
        };

        let mut t = t0;
        let mut reject = false;
        let mut steps = 0usize;
        let budgeted = self.work_rate > 0.0;
        if budgeted {
            let earned = self.work_rate * (t1 - t0);
            self.work_credit =
                (self.work_credit.min(self.work_burst) + earned).min(2.0 * self.work_burst);
        }
        loop {
            if budgeted {
                if self.work_credit < 1.0 {
                    return Err(Error::Numerical(format!(
                        "Dormand-Prince reached its work limit of {} steps per {} at t = {} s (step size {} s): \
                         the system is too stiff; lower the torques or stiffnesses",
                        fmt_num(2.0 * self.work_burst),
                        fmt_interval(self.work_burst / self.work_rate),
                        fmt_num(t),
                        fmt_num(h)
                    )));
                }
                self.work_credit -= 1.0;
            }
            if steps >= self.max_steps {
                return Err(Error::Numerical(format!(
                    "Dormand-Prince reached its work limit of {} steps at t = {} s of [{}, {}] \
                     (step size {} s): the system is too stiff for this interval; \
                     lower the torques or stiffnesses, or shorten the interval",
                    self.max_steps,
                    fmt_num(t),
                    fmt_num(t0),
                    fmt_num(t1),
                    fmt_num(h)
                )));
            }
            if h < self.h_min {
                return Err(Error::Numerical(format!(
                    "Dormand-Prince step size {} s fell below h_min = {} s at t = {} s (target t1 = {} s)",
                    fmt_num(h),
                    fmt_num(self.h_min),
                    fmt_num(t),
                    fmt_num(t1)
                )));
            }
            steps += 1;
            crate::interrupt::check()?;

            // Shorten the step to land exactly on t1 (avoiding a tiny remainder).
            let last = t + 1.01 * h >= t1;
            let h_try = if last { t1 - t } else { h };
            let t_new = if last { t1 } else { t + h_try };

            self.stages(sys, t, y, h_try, t_new)?;
            stats.rhs_evals += 6;

            // Error estimate e = h * sum_j E_j k_j, normed against max(|y|, |y_new|).
            let [k1, _, k3, k4, k5, k6, k7] = &self.k;
            let mut sum = 0.0;
            for i in 0..y.len() {
                let e = h_try
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
                let sk = self.atol + self.rtol * y[i].abs().max(self.ynew[i].abs());
                let r = e / sk;
                sum += r * r;
            }
            let err = (sum / y.len().max(1) as f64).sqrt();
            let finite = err.is_finite() && self.ynew.iter().all(|v| v.is_finite());

            if finite && err <= 1.0 {
                stats.accepted += 1;
                stats.last_h = h_try;
                y.copy_from_slice(&self.ynew);
                self.k.swap(0, 6); // FSAL: f(t_new, y_new) is k1 of the next step.
                t = t_new;

                let mut fac = if err > 0.0 {
                    SAFETY * err.powf(-EXPO)
                } else {
                    FAC_MAX
                };
                fac = fac.clamp(FAC_MIN, FAC_MAX);
                if reject {
                    fac = fac.min(1.0);
                }
                let h_prop = (h_try * fac).min(self.h_max);
                if last {
                    // Carry over the un-shortened step if the last step was cut short.
                    self.h_next = h_prop.max(h).min(self.h_max);
                    self.carried = true;
                    return Ok(stats);
                }
                h = h_prop;
                reject = false;
            } else {
                stats.rejected += 1;
                let fac = if finite {
                    (SAFETY * err.powf(-EXPO)).clamp(FAC_MIN, 1.0)
                } else {
                    FAC_MIN
                };
                h = h_try * fac;
                reject = true;
            }
        }
    }

    /// Evaluates stages 2..7 for a step of size `h` from `(t, y)` (`k[0]` holds
    /// f(t, y)), writing the 5th-order solution to `ynew` and f(t_new, ynew) to `k[6]`.
    fn stages<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &[f64],
        h: f64,
        t_new: f64,
    ) -> Result<()> {
        let n = y.len();
        let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
        let ys = &mut self.ystage;

        for i in 0..n {
            ys[i] = y[i] + h * A21 * k1[i];
        }
        sys.rhs(t + C2 * h, ys, k2)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
        }
        sys.rhs(t + C3 * h, ys, k3)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
        }
        sys.rhs(t + C4 * h, ys, k4)?;
        for i in 0..n {
            ys[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
        }
        sys.rhs(t + C5 * h, ys, k5)?;
        for i in 0..n {
            ys[i] =
                y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
        }
        sys.rhs(t_new, ys, k6)?;
        for i in 0..n {
            self.ynew[i] =
                y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
        }
        sys.rhs(t_new, &self.ynew, k7)?;
        Ok(())
    }
}

/// "1 s", "0.5 s": the budget's interval for a message.
fn fmt_interval(seconds: f64) -> String {
    format!("{} s of integration", fmt_num(seconds))
}

fn check_finite(v: &[f64], what: &str, t: f64) -> Result<()> {
    match v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        Some((i, x)) => Err(Error::Numerical(format!(
            "Dormand-Prince: non-finite {what} component [{i}] = {x} at t = {} s",
            fmt_num(t)
        ))),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests;
