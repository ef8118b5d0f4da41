//! Discrete PID in parallel form [4.35] with a filtered derivative and
//! clamping anti-windup:
//!
//! ```text
//! u = K_p e + K_i int e dt + K_d s / (T_f s + 1) e
//! ```
//!
//! sampled every `ts` (backward Euler for the derivative filter, forward Euler
//! for the integral). While the output saturates, the integral stops growing in
//! the direction that deepens the saturation.

use super::{check_limit, saturate};
use crate::error::{Result, require_non_negative, require_positive};

/// One PID channel.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pid {
    /// Proportional gain K_p.
    pub kp: f64,
    /// Integral gain K_i (1/s).
    pub ki: f64,
    /// Derivative gain K_d (s).
    pub kd: f64,
    /// Derivative filter time constant T_f (s), 0 for a plain backward difference.
    pub tf: f64,
    /// Sample time (s).
    pub ts: f64,
    /// Output saturation |u| <= limit.
    pub limit: Option<f64>,
    integral: f64,
    deriv: f64,
    e_prev: Option<f64>,
    /// The last sample's output before the saturation.
    #[serde(default)]
    raw: f64,
}

impl Pid {
    /// A PID with gains >= 0, filter T_f >= 0, sample time > 0 and optional limit.
    pub fn new(kp: f64, ki: f64, kd: f64, tf: f64, ts: f64, limit: Option<f64>) -> Result<Self> {
        require_non_negative("pid.kp", kp)?;
        require_non_negative("pid.ki", ki)?;
        require_non_negative("pid.kd", kd)?;
        require_non_negative("pid.tf", tf)?;
        require_positive("pid.ts", ts)?;
        check_limit("pid.limit", limit)?;
        Ok(Pid {
            kp,
            ki,
            kd,
            tf,
            ts,
            limit,
            integral: 0.0,
            deriv: 0.0,
            e_prev: None,
            raw: 0.0,
        })
    }

    /// Clears the integral, the derivative filter and the previous error.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.deriv = 0.0;
        self.e_prev = None;
        self.raw = 0.0;
    }

    /// The last sample's output before the saturation (0 before the first).
    pub fn demand(&self) -> f64 {
        self.raw
    }

    /// (Integral, filtered derivative, last error) once a sample has run: the
    /// state the next sample's output is linear in (`drive/motor_block.rs`);
    /// None before the first sample.
    pub fn linear_state(&self) -> Option<[f64; 3]> {
        self.e_prev.map(|e| [self.integral, self.deriv, e])
    }

    /// Sets the state [`Pid::linear_state`] names, and the last output
    /// before the saturation, after samples computed elsewhere.
    pub fn set_linear_state(&mut self, state: [f64; 3], raw: f64) {
        [self.integral, self.deriv] = [state[0], state[1]];
        self.e_prev = Some(state[2]);
        self.raw = raw;
    }

    /// The integral term's current value.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// One sample: error `e` in, (saturated) command out.
    pub fn step(&mut self, e: f64) -> f64 {
        let prev = self.e_prev.unwrap_or(e);
        // D(s) = s / (T_f s + 1), backward Euler: (T_f + ts) d_k = T_f d_{k-1} + e_k - e_{k-1}.
        self.deriv = (self.tf * self.deriv + (e - prev)) / (self.tf + self.ts);
        self.e_prev = Some(e);
        let raw = self.kp * e + self.integral + self.kd * self.deriv;
        self.raw = raw;
        let u = saturate(raw, self.limit);
        let winding = u != raw && (e * raw) > 0.0;
        if !winding {
            self.integral += self.ki * self.ts * e;
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// First-order plant y' = (k u - y) / tau, held input over each sample,
    /// integrated exactly.
    fn plant_step(y: f64, u: f64, k: f64, tau: f64, ts: f64) -> f64 {
        let a = (-ts / tau).exp();
        a * y + (1.0 - a) * k * u
    }

    #[test]
    fn pi_step_matches_analytic_closed_loop() {
        // Continuous PI on k/(tau s + 1): Y/R = k (Kp s + Ki) / (tau s^2 + (1 + k Kp) s + k Ki).
        let (k, tau, kp, ki) = (2.0, 0.5, 1.5, 3.0);
        let ts = 1e-5;
        let mut pid = Pid::new(kp, ki, 0.0, 0.0, ts, None).unwrap();
        // Poles: tau s^2 + (1 + k kp) s + k ki = 0.
        let (a2, a1, a0) = (tau, 1.0 + k * kp, k * ki);
        let disc = a1 * a1 - 4.0 * a2 * a0;
        assert!(disc > 0.0);
        let (s1, s2) = (
            (-a1 + disc.sqrt()) / (2.0 * a2),
            (-a1 - disc.sqrt()) / (2.0 * a2),
        );
        // Step response: y = 1 + c1 e^{s1 t} + c2 e^{s2 t}, residues of k(Kp s + Ki)/(a2 s (s - s1)(s - s2)).
        let res = |s: f64, other: f64| k * (kp * s + ki) / (a2 * s * (s - other));
        let (c1, c2) = (res(s1, s2), res(s2, s1));
        let mut y = 0.0;
        let mut worst: f64 = 0.0;
        for n in 0..(3.0 / ts) as usize {
            let t = n as f64 * ts;
            let exact = 1.0 + c1 * (s1 * t).exp() + c2 * (s2 * t).exp();
            worst = worst.max((y - exact).abs());
            let u = pid.step(1.0 - y);
            y = plant_step(y, u, k, tau, ts);
        }
        assert!(worst < 1e-4, "max deviation from the analytic step {worst}");
        assert!((y - 1.0).abs() < 1e-6, "steady-state error {}", 1.0 - y);
    }

    #[test]
    fn pid_with_saturation_reaches_zero_error_without_windup() {
        // A load disturbance d: y' = (k (u + d) - y) / tau; the integral must cancel it.
        let (k, tau, d, ts) = (1.0, 0.2, -0.3, 1e-3);
        let mut pid = Pid::new(4.0, 10.0, 0.05, 0.01, ts, Some(1.5)).unwrap();
        let mut y = 0.0;
        let mut overshoot: f64 = 0.0;
        for _ in 0..20_000 {
            let u = pid.step(1.0 - y);
            assert!(u.abs() <= 1.5);
            y = plant_step(y, u + d, k, tau, ts);
            overshoot = overshoot.max(y - 1.0);
        }
        assert!((y - 1.0).abs() < 1e-6);
        // At rest k (u + d) = y = 1: the integral holds u = 1 - d.
        assert!(
            (pid.integral() - (1.0 - d)).abs() < 1e-5,
            "integral {}",
            pid.integral()
        );
        // Without anti-windup the saturated start would overshoot far more.
        let mut naive = Pid::new(4.0, 10.0, 0.05, 0.01, ts, None).unwrap();
        let (mut yn, mut on): (f64, f64) = (0.0, 0.0);
        for _ in 0..20_000 {
            let u = naive.step(1.0 - yn).clamp(-1.5, 1.5);
            yn = plant_step(yn, u + d, k, tau, ts);
            on = on.max(yn - 1.0);
        }
        assert!(
            overshoot < on,
            "anti-windup overshoot {overshoot} vs naive {on}"
        );
    }

    #[test]
    fn filtered_derivative_of_a_ramp() {
        // e = t: the filter output is 1 - e^{-t/T_f} (to discretization error).
        let (tf, ts) = (0.01, 1e-5);
        let mut pid = Pid::new(0.0, 0.0, 1.0, tf, ts, None).unwrap();
        let mut out = 0.0;
        for n in 0..=(0.05 / ts) as usize {
            out = pid.step(n as f64 * ts);
        }
        assert!((out - (1.0 - (-0.05f64 / tf).exp())).abs() < 2e-3);
    }

    #[test]
    fn bad_gains_name_the_field() {
        assert!(
            matches!(Pid::new(-1.0, 0.0, 0.0, 0.0, 0.1, None), Err(crate::Error::InvalidConfig { field, .. }) if field == "pid.kp")
        );
        assert!(Pid::new(1.0, 0.0, 0.0, 0.0, 0.0, None).is_err());
        assert!(Pid::new(1.0, 0.0, 0.0, 0.0, 0.1, Some(0.0)).is_err());
    }
}
