//! Classical fixed-step fourth-order Runge-Kutta.

use super::OdeSystem;
use crate::error::{Error, Result};

/// Classical fixed-step 4th-order Runge-Kutta with a preallocated workspace (no allocation per step).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    ytmp: Vec<f64>,
}

impl Rk4 {
    /// Creates an integrator for systems with `dim` state components.
    pub fn new(dim: usize) -> Rk4 {
        Rk4 {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            ytmp: vec![0.0; dim],
        }
    }

    /// Number of state components the workspace is sized for.
    pub fn dim(&self) -> usize {
        self.k1.len()
    }

    fn check_args<S: OdeSystem + ?Sized>(&self, sys: &S, y: &[f64], h: f64) -> Result<()> {
        super::check_dims(self.dim(), sys, y)?;
        if !(h.is_finite() && h > 0.0) {
            return Err(Error::input(
                "h",
                format!("step size must be a finite number > 0, got {h}"),
            ));
        }
        Ok(())
    }

    fn step_unchecked<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<()> {
        crate::interrupt::check()?;
        let half = 0.5 * h;

        sys.rhs(t, y, &mut self.k1)?;
        for ((yt, &yi), &k) in self.ytmp.iter_mut().zip(y.iter()).zip(&self.k1) {
            *yt = yi + half * k;
        }
        sys.rhs(t + half, &self.ytmp, &mut self.k2)?;
        for ((yt, &yi), &k) in self.ytmp.iter_mut().zip(y.iter()).zip(&self.k2) {
            *yt = yi + half * k;
        }
        sys.rhs(t + half, &self.ytmp, &mut self.k3)?;
        for ((yt, &yi), &k) in self.ytmp.iter_mut().zip(y.iter()).zip(&self.k3) {
            *yt = yi + h * k;
        }
        sys.rhs(t + h, &self.ytmp, &mut self.k4)?;

        let sixth = h / 6.0;
        let mut finite = true;
        for ((((yi, k1), k2), k3), k4) in y
            .iter_mut()
            .zip(&self.k1)
            .zip(&self.k2)
            .zip(&self.k3)
            .zip(&self.k4)
        {
            *yi += sixth * (k1 + 2.0 * (k2 + k3) + k4);
            finite &= yi.is_finite();
        }
        if finite {
            return Ok(());
        }
        if let Some((i, v)) = y.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "RK4 step from t = {t} with h = {h} produced non-finite state component y[{i}] = {v}"
            )));
        }
        Ok(())
    }

    /// Advances `y` (length [`Rk4::dim`]) from `t` by `h > 0` in place.
    ///
    /// Returns [`Error::InvalidInput`] for a wrong `y` length or a bad `h`, and
    /// [`Error::Numerical`] (naming the component and time) if the new state is
    /// not finite; errors of the right-hand side are passed through.
    pub fn step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        y: &mut [f64],
        h: f64,
    ) -> Result<()> {
        self.check_args(sys, y, h)?;
        self.step_unchecked(sys, t, y, h)
    }

    /// Takes `n` fixed steps of size `h` from `t0`, updating `y` in place; returns the final time.
    ///
    /// The time of step `k` is computed as `t0 + k * h` (no accumulated round-off).
    pub fn integrate<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t0: f64,
        y: &mut [f64],
        h: f64,
        n: usize,
    ) -> Result<f64> {
        self.check_args(sys, y, h)?;
        for k in 0..n {
            let t = t0 + k as f64 * h;
            self.step_unchecked(sys, t, y, h)?;
        }
        Ok(t0 + n as f64 * h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = -y + sin t, y(0) = 1; exact y = (sin t - cos t) / 2 + 1.5 e^{-t}.
    struct Forced;
    impl OdeSystem for Forced {
        fn dim(&self) -> usize {
            1
        }
        fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
            dydt[0] = -y[0] + t.sin();
            Ok(())
        }
    }

    fn forced_exact(t: f64) -> f64 {
        0.5 * (t.sin() - t.cos()) + 1.5 * (-t).exp()
    }

    fn forced_error(h: f64, t_end: f64) -> f64 {
        let n = (t_end / h).round() as usize;
        let mut rk = Rk4::new(1);
        let mut y = [1.0];
        let t = rk.integrate(&mut Forced, 0.0, &mut y, h, n).unwrap();
        assert!((t - t_end).abs() < 1e-12);
        (y[0] - forced_exact(t_end)).abs()
    }

    #[test]
    fn fourth_order_convergence() {
        let errs: Vec<f64> = [0.2, 0.1, 0.05, 0.025]
            .iter()
            .map(|&h| forced_error(h, 5.0))
            .collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(
                (3.8..=4.2).contains(&order),
                "observed order {order}, errs {errs:?}"
            );
        }
    }

    /// Harmonic oscillator x' = v, v' = -x; exact (cos t, -sin t).
    struct Oscillator;
    impl OdeSystem for Oscillator {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
            dydt[0] = y[1];
            dydt[1] = -y[0];
            Ok(())
        }
    }

    #[test]
    fn fourth_order_convergence_oscillator() {
        let t_end = 2.0 * std::f64::consts::PI;
        let err = |n: usize| {
            let mut rk = Rk4::new(2);
            let mut y = [1.0, 0.0];
            rk.integrate(&mut Oscillator, 0.0, &mut y, t_end / n as f64, n)
                .unwrap();
            ((y[0] - t_end.cos()).powi(2) + (y[1] + t_end.sin()).powi(2)).sqrt()
        };
        let (e1, e2) = (err(50), err(100));
        let order = (e1 / e2).log2();
        assert!((3.8..=4.2).contains(&order), "observed order {order}");
    }

    /// y' = 4 t^3 + 3 t^2 - 2 t + 1, plus a y-dependent pair z1' = 1, z2' = 4 z1^3
    /// (z1 = t, z2 = t^4): all solutions are polynomials of degree <= 4.
    struct Poly;
    impl OdeSystem for Poly {
        fn dim(&self) -> usize {
            3
        }
        fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
            dydt[0] = 4.0 * t.powi(3) + 3.0 * t * t - 2.0 * t + 1.0;
            dydt[1] = 1.0;
            dydt[2] = 4.0 * y[1].powi(3);
            Ok(())
        }
    }

    #[test]
    fn exact_for_quartic_solutions() {
        let mut rk = Rk4::new(3);
        let t0 = -0.7;
        let p = |t: f64| t.powi(4) + t.powi(3) - t * t + t;
        let mut y = [p(t0), t0, t0.powi(4)];
        // Large steps: any truncation error would be visible.
        let t = rk.integrate(&mut Poly, t0, &mut y, 0.45, 7).unwrap();
        assert!(
            (y[0] - p(t)).abs() <= 1e-12 * (1.0 + p(t).abs()),
            "{} vs {}",
            y[0],
            p(t)
        );
        assert!((y[1] - t).abs() <= 1e-13);
        assert!((y[2] - t.powi(4)).abs() <= 1e-12 * (1.0 + t.powi(4)));
    }

    struct NanSys;
    impl OdeSystem for NanSys {
        fn dim(&self) -> usize {
            2
        }
        fn rhs(&mut self, _t: f64, _y: &[f64], dydt: &mut [f64]) -> Result<()> {
            dydt[0] = 0.0;
            dydt[1] = f64::NAN;
            Ok(())
        }
    }

    #[test]
    fn nan_rhs_is_numerical_error() {
        let mut rk = Rk4::new(2);
        let mut y = [1.0, 1.0];
        match rk.step(&mut NanSys, 0.25, &mut y, 0.1) {
            Err(Error::Numerical(msg)) => {
                assert!(msg.contains("y[1]") && msg.contains("0.25"), "{msg}")
            }
            other => panic!("expected Numerical, got {other:?}"),
        }
        let mut y = [1.0, 1.0];
        assert!(matches!(
            rk.integrate(&mut NanSys, 0.0, &mut y, 0.1, 10),
            Err(Error::Numerical(_))
        ));
    }

    #[test]
    fn bad_inputs_are_invalid_input() {
        let mut rk = Rk4::new(2);
        let mut y3 = [1.0, 0.0, 0.0];
        assert!(matches!(
            rk.step(&mut Oscillator, 0.0, &mut y3, 0.1),
            Err(Error::InvalidInput { ref field, .. }) if field == "y"
        ));
        assert!(matches!(
            rk.integrate(&mut Oscillator, 0.0, &mut y3[..1], 0.1, 3),
            Err(Error::InvalidInput { ref field, .. }) if field == "y"
        ));
        let mut y = [1.0, 0.0];
        for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                rk.step(&mut Oscillator, 0.0, &mut y, h),
                Err(Error::InvalidInput { ref field, .. }) if field == "h"
            ));
        }
        assert_eq!(y, [1.0, 0.0]);
        let mut rk1 = Rk4::new(1);
        let mut y1 = [0.0];
        assert!(matches!(
            rk1.step(&mut Oscillator, 0.0, &mut y1, 0.1),
            Err(Error::InvalidInput { ref field, .. }) if field == "sys"
        ));
        assert_eq!(rk.dim(), 2);
    }

    #[test]
    fn zero_steps_is_identity() {
        let mut rk = Rk4::new(2);
        let mut y = [0.3, -0.2];
        let t = rk.integrate(&mut Oscillator, 1.5, &mut y, 0.1, 0).unwrap();
        assert_eq!(t, 1.5);
        assert_eq!(y, [0.3, -0.2]);
    }
}
