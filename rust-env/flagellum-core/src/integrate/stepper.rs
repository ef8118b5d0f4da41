//! How a drive integrates its ODE across an interval: fixed RK4 steps no
//! longer than a bound (landing exactly on the interval's end), or adaptive
//! Dormand-Prince 5(4) steps under a tolerance.

use super::{DormandPrince, OdeSystem, Rk4};
use crate::error::{Error, Result};

/// The integration rule of a drive, with its preallocated workspace.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub enum Stepper {
    /// Classical RK4 with equal steps of at most `h` s per interval.
    Fixed {
        /// Largest step (s).
        h: f64,
        /// Workspace.
        rk4: Rk4,
    },
    /// Dormand-Prince 5(4) with error control (its step size carries over
    /// from one interval to the next).
    Adaptive(DormandPrince),
}

impl Stepper {
    /// Fixed RK4 steps of at most `h` s on a `dim`-component state; a bad
    /// `h` is refused naming `field`, the config field it came from.
    pub fn fixed(field: &str, dim: usize, h: f64) -> Result<Stepper> {
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::config(field, format!("must be > 0, got {h}")));
        }
        Ok(Stepper::Fixed {
            h,
            rk4: Rk4::new(dim),
        })
    }

    /// Adaptive steps with relative and absolute tolerances `rtol`, `atol`
    /// and steps of at most `h_max` s.
    pub fn adaptive(dim: usize, rtol: f64, atol: f64, h_max: f64) -> Stepper {
        let mut dp = DormandPrince::with_tolerances(dim, rtol, atol);
        dp.h_max = h_max;
        Stepper::Adaptive(dp)
    }

    /// Adaptive steps as [`Stepper::adaptive`] for decisions of `interval`
    /// s, each allowed about [`super::dopri::MAX_STEPS_PER_DECISION`]
    /// attempted steps however they fall among its sub-steps
    /// ([`DormandPrince::limit_work`]), so one decision's work is bounded
    /// whatever the stiffness.
    pub fn adaptive_decision(
        dim: usize,
        rtol: f64,
        atol: f64,
        h_max: f64,
        interval: f64,
    ) -> Stepper {
        let mut dp = DormandPrince::with_tolerances(dim, rtol, atol);
        dp.h_max = h_max;
        dp.limit_work(super::dopri::MAX_STEPS_PER_DECISION, interval);
        Stepper::Adaptive(dp)
    }

    /// Integrates `y` in place from `t0` over `dt > 0` s.
    pub fn advance<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        dt: f64,
    ) -> Result<()> {
        match self {
            Stepper::Fixed { h, rk4 } => {
                // The 1e-9 slack keeps an interval of exactly k h at k steps.
                let n = (dt / *h * (1.0 - 1e-9)).ceil().max(1.0) as usize;
                rk4.integrate(sys, t0, y, dt / n as f64, n).map(|_| ())
            }
            Stepper::Adaptive(dp) => dp.integrate(sys, t0, y, t0 + dt).map(|_| ()),
        }
    }

    /// [`Stepper::advance`] when the system's derivative at (`t0`, `y`) is
    /// the one the previous advance ended on (the caller vouches for it):
    /// adaptive steps reuse it ([`DormandPrince::integrate_continued`]);
    /// fixed steps are unchanged.
    pub fn advance_continued<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        dt: f64,
    ) -> Result<()> {
        match self {
            Stepper::Adaptive(dp) => dp.integrate_continued(sys, t0, y, t0 + dt).map(|_| ()),
            Stepper::Fixed { .. } => self.advance(sys, t0, y, dt),
        }
    }

    /// Forgets the adaptive step size carried over (a new episode).
    pub fn reset(&mut self) {
        if let Stepper::Adaptive(dp) = self {
            dp.reset();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = cos t.
    struct Cos;
    impl OdeSystem for Cos {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, _y: &[f64], dydt: &mut [f64]) -> Result<()> {
            dydt[0] = t.cos();
            Ok(())
        }
    }

    #[test]
    fn both_rules_land_on_the_interval_end() {
        for mut s in [
            Stepper::fixed("dt", 1, 0.05).unwrap(),
            Stepper::adaptive(1, 1e-10, 1e-12, 0.1),
        ] {
            let mut y = [0.0];
            s.advance(&mut Cos, 0.0, &mut y, 0.5).unwrap();
            s.advance(&mut Cos, 0.5, &mut y, 0.25).unwrap();
            // sin(0.75); RK4 at h = 0.05 is exact to ~h^4/2880.
            assert!((y[0] - 0.75f64.sin()).abs() < 1e-8, "{y:?}");
        }
        let e = Stepper::fixed("fixed_dt", 1, 0.0).unwrap_err().to_string();
        assert!(e.contains("`fixed_dt`"), "{e}");
    }
}
