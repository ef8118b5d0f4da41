//! Tests of the Dormand-Prince integrator: order, tolerance scaling, stiff
//! decay, continuation across calls, the work limits and the input checks.

use super::*;
use std::f64::consts::PI;

/// x' = v, v' = -x; exact (cos t, -sin t) from (1, 0). Records the largest t seen.
struct Oscillator {
    t_max: f64,
}
impl OdeSystem for Oscillator {
    fn dim(&self) -> usize {
        2
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        self.t_max = self.t_max.max(t);
        dydt[0] = y[1];
        dydt[1] = -y[0];
        Ok(())
    }
}

fn oscillator_run(tol: f64) -> (f64, AdaptiveStats, f64) {
    let t1 = 20.0 * PI;
    let mut dp = DormandPrince::with_tolerances(2, tol, tol);
    let mut sys = Oscillator { t_max: 0.0 };
    let mut y = [1.0, 0.0];
    let stats = dp.integrate(&mut sys, 0.0, &mut y, t1).unwrap();
    let err = ((y[0] - t1.cos()).powi(2) + (y[1] + t1.sin()).powi(2)).sqrt();
    (err, stats, sys.t_max)
}

#[test]
fn oscillator_error_scales_with_tolerance() {
    let t1 = 20.0 * PI;
    let (e6, s6, tmax6) = oscillator_run(1e-6);
    let (e10, s10, tmax10) = oscillator_run(1e-10);
    assert!(e6 < 100.0 * 1e-6, "error {e6} at tol 1e-6");
    assert!(e10 < 100.0 * 1e-10, "error {e10} at tol 1e-10");
    assert!(e10 < e6 * 1e-2, "{e10} vs {e6}");
    // Lands exactly on t1 (the last stage is evaluated at t1 itself).
    assert_eq!(tmax6, t1);
    assert_eq!(tmax10, t1);
    assert!(s10.accepted > s6.accepted);
    assert_eq!(s6.rhs_evals, 2 + 6 * (s6.accepted + s6.rejected));
}

#[test]
fn step_count_follows_fifth_order() {
    let (_, s6, _) = oscillator_run(1e-6);
    let (_, s9, _) = oscillator_run(1e-9);
    let ratio = s9.accepted as f64 / s6.accepted as f64;
    assert!(
        (2.5..=6.5).contains(&ratio),
        "accepted {} vs {}: ratio {ratio}, expected ~10^(3/5) = 3.98",
        s9.accepted,
        s6.accepted
    );
}

/// y' = -1000 (y - cos t), y(0) = 0.
struct StiffDecay;
impl OdeSystem for StiffDecay {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        dydt[0] = -1000.0 * (y[0] - t.cos());
        Ok(())
    }
}

fn stiff_exact(t: f64) -> f64 {
    // Particular a cos t + b sin t with b = 1000 / (1e6 + 1), a = 1000 b; plus -a e^{-1000 t}.
    let b = 1000.0 / (1e6 + 1.0);
    let a = 1000.0 * b;
    a * t.cos() + b * t.sin() - a * (-1000.0 * t).exp()
}

#[test]
fn stiff_decay_is_solved_to_tolerance() {
    let mut dp = DormandPrince::with_tolerances(1, 1e-8, 1e-10);
    let mut y = [0.0];
    let stats = dp.integrate(&mut StiffDecay, 0.0, &mut y, 2.0).unwrap();
    let err = (y[0] - stiff_exact(2.0)).abs();
    assert!(err < 1e-6, "error {err}");
    // Stability limits h to ~3.3e-3, so far more steps than accuracy alone needs.
    assert!(stats.accepted > 400, "{stats:?}");

    let mut dp_osc = DormandPrince::with_tolerances(2, 1e-8, 1e-10);
    let mut y2 = [1.0, 0.0];
    let osc = dp_osc
        .integrate(&mut Oscillator { t_max: 0.0 }, 0.0, &mut y2, 2.0)
        .unwrap();
    assert!(stats.accepted > 5 * osc.accepted, "{stats:?} vs {osc:?}");
}

#[test]
fn continues_across_calls() {
    let mut dp = DormandPrince::with_tolerances(2, 1e-10, 1e-12);
    let mut sys = Oscillator { t_max: 0.0 };
    let mut y = [1.0, 0.0];
    let mut t = 0.0;
    for _ in 0..20 {
        dp.integrate(&mut sys, t, &mut y, t + PI / 10.0).unwrap();
        t += PI / 10.0;
    }
    assert!((y[0] - t.cos()).abs() < 1e-8 && (y[1] + t.sin()).abs() < 1e-8);
    dp.reset();
    let s = dp.integrate(&mut sys, t, &mut y, t + 1.0).unwrap();
    assert!(s.accepted > 0 && s.last_h > 0.0);
}

#[test]
fn t1_equal_t0_is_noop_and_backwards_is_invalid() {
    let mut dp = DormandPrince::new(2);
    let mut sys = Oscillator { t_max: 0.0 };
    let mut y = [0.5, 0.25];
    let s = dp.integrate(&mut sys, 1.0, &mut y, 1.0).unwrap();
    assert_eq!(s, AdaptiveStats::default());
    assert_eq!(y, [0.5, 0.25]);
    assert!(matches!(
        dp.integrate(&mut sys, 1.0, &mut y, 0.5),
        Err(Error::InvalidInput { ref field, .. }) if field == "t1"
    ));
}

#[test]
fn wrong_length_is_invalid_input() {
    let mut dp = DormandPrince::new(2);
    let mut y = [1.0, 0.0, 0.0];
    assert!(matches!(
        dp.integrate(&mut Oscillator { t_max: 0.0 }, 0.0, &mut y, 1.0),
        Err(Error::InvalidInput { ref field, .. }) if field == "y"
    ));
}

struct NanAfter {
    t_bad: f64,
}
impl OdeSystem for NanAfter {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()> {
        dydt[0] = if t >= self.t_bad { f64::NAN } else { -y[0] };
        Ok(())
    }
}

#[test]
fn nan_rhs_is_numerical_error() {
    let mut dp = DormandPrince::new(1);
    let mut y = [1.0];
    // NaN from the very first evaluation.
    assert!(matches!(
        dp.integrate(&mut NanAfter { t_bad: -1.0 }, 0.0, &mut y, 1.0),
        Err(Error::Numerical(_))
    ));
    // NaN appearing mid-run: steps shrink until h_min, then a Numerical error.
    let mut y = [1.0];
    match dp.integrate(&mut NanAfter { t_bad: 0.5 }, 0.0, &mut y, 1.0) {
        Err(Error::Numerical(msg)) => assert!(msg.contains("h_min"), "{msg}"),
        other => panic!("expected Numerical, got {other:?}"),
    }
    assert!(y[0].is_finite());
}

#[test]
fn max_steps_is_reported() {
    let mut dp = DormandPrince::new(1);
    dp.max_steps = 10;
    let mut y = [0.0];
    match dp.integrate(&mut StiffDecay, 0.0, &mut y, 1.0) {
        Err(Error::Numerical(msg)) => assert!(msg.contains("work limit"), "{msg}"),
        other => panic!("expected Numerical, got {other:?}"),
    }
}

#[test]
fn the_work_limit_message_is_short_and_names_the_limit() {
    let mut dp = DormandPrince::new(1);
    dp.max_steps = 10;
    let mut y = [0.0];
    let Err(Error::Numerical(msg)) = dp.integrate(&mut StiffDecay, 0.1, &mut y, 0.3) else {
        panic!("expected a Numerical error");
    };
    assert!(msg.contains("work limit of 10 steps"), "{msg}");
    // Times print short (issue 24: a failure printed ~70 zeros).
    assert!(msg.len() < 300 && !msg.contains("00000"), "{msg}");
}

#[test]
fn the_work_budget_spans_calls_and_refills_on_reset() {
    // 4000 steps per 2 s of integration: the stiff decay needs ~1500 per
    // 2 s at this tolerance, so 2 s in 0.1 s calls pass...
    let mut dp = DormandPrince::with_tolerances(1, 1e-8, 1e-10);
    dp.limit_work(4000, 2.0);
    let mut y = [0.0];
    for k in 0..20 {
        let t0 = 0.1 * k as f64;
        dp.integrate(&mut StiffDecay, t0, &mut y, t0 + 0.1).unwrap();
    }
    // ...and a budget of 100 steps per 2 s fails within the first second,
    // naming the limit, whichever call the work falls in.
    dp.limit_work(100, 2.0);
    dp.reset();
    let mut y = [0.0];
    let mut failed = None;
    for k in 0..20 {
        let t0 = 0.1 * k as f64;
        if let Err(e) = dp.integrate(&mut StiffDecay, t0, &mut y, t0 + 0.1) {
            failed = Some((k, e.to_string()));
            break;
        }
    }
    let (k, msg) = failed.expect("the budget was exceeded");
    assert!(
        k < 10 && msg.contains("work limit of 100 steps per 2 s"),
        "{k}: {msg}"
    );
}

#[test]
fn continued_calls_reuse_the_last_derivative_only_on_the_same_state() {
    let (mut a, mut b) = (
        DormandPrince::with_tolerances(2, 1e-9, 1e-9),
        DormandPrince::with_tolerances(2, 1e-9, 1e-9),
    );
    let mut sys = Oscillator { t_max: 0.0 };
    let (mut ya, mut yb) = ([1.0, 0.0], [1.0, 0.0]);
    // The first call has nothing to continue: the same work either way.
    let sa = a.integrate(&mut sys, 0.0, &mut ya, 1.0).unwrap();
    let sb = b.integrate_continued(&mut sys, 0.0, &mut yb, 1.0).unwrap();
    assert_eq!((sa, ya), (sb, yb));
    for k in 1..5 {
        let (t0, t1) = (k as f64, k as f64 + 1.0);
        let sa = a.integrate(&mut sys, t0, &mut ya, t1).unwrap();
        let sb = b.integrate_continued(&mut sys, t0, &mut yb, t1).unwrap();
        // The reused f(t0, y) is the one a fresh call evaluates: same steps.
        assert_eq!(sb.rhs_evals + 1, sa.rhs_evals);
        assert_eq!(ya, yb);
    }
    // A state changed between the calls is evaluated afresh.
    yb[0] += 1e-3;
    ya[0] += 1e-3;
    let sa = a.integrate(&mut sys, 5.0, &mut ya, 6.0).unwrap();
    let sb = b.integrate_continued(&mut sys, 5.0, &mut yb, 6.0).unwrap();
    assert_eq!((sa, ya), (sb, yb));
    // So is the first call after a reset.
    b.reset();
    let sb = b.integrate_continued(&mut sys, 6.0, &mut yb, 7.0).unwrap();
    a.reset();
    let sa = a.integrate(&mut sys, 6.0, &mut ya, 7.0).unwrap();
    assert_eq!((sa, ya), (sb, yb));
}
