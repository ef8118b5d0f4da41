//! The fast loop of [`MotorJoints`]: the 10 kHz PID samples and the exact
//! motor steps between them, whole samples as blocks (`drive/motor_block.rs`).

use serde::{Deserialize, Serialize};

use super::MotorJoints;
use crate::drive::motor_block::{LiftedSamples, MAX_BLOCK, SampleModel, ZETA};

/// Exact-step constants for a piece of length `tau` of the joint ODE
/// `w' = -beta w + f0 + f1 s`: w(tau) = e w0 + p1 f0 + p2 f1,
/// alpha(tau) = alpha0 + p1 w0 + p2 f0 + p3 f1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct ExpStep {
    pub(crate) tau: f64,
    pub(crate) e: f64,
    pub(crate) p1: f64,
    pub(crate) p2: f64,
    pub(crate) p3: f64,
}

impl ExpStep {
    pub(crate) fn new(beta: f64, tau: f64) -> ExpStep {
        let x = beta * tau;
        // p1 = (1 - e^-x) / beta, p2 = (tau - p1) / beta, p3 = (tau^2 / 2 - p2) / beta,
        // by series for small x (cancellation).
        let (p1, p2, p3) = if x < 1e-3 {
            let t2 = tau * tau;
            (
                tau * (1.0 - x / 2.0 + x * x / 6.0),
                t2 * (0.5 - x / 6.0 + x * x / 24.0),
                t2 * tau * (1.0 / 6.0 - x / 24.0 + x * x / 120.0),
            )
        } else {
            let p1 = -(-x).exp_m1() / beta;
            let p2 = (tau - p1) / beta;
            (p1, p2, (0.5 * tau * tau - p2) / beta)
        };
        ExpStep {
            tau,
            e: (-x).exp(),
            p1,
            p2,
            p3,
        }
    }
}

impl MotorJoints {
    /// The fast loop over `[t, t + dt]`, quarter `i` of the body step: a
    /// controller sample at every sample instant, the exact joint step
    /// between them.
    pub(super) fn track(&mut self, t: f64, dt: f64, i: usize) {
        let ts = self.cfg.ts;
        let eps = 1e-9 * ts;
        let mut left = dt;
        let mut now = t;
        while left > eps {
            if self.into == 0.0 {
                let tk = self.t_origin + self.samples as f64 * ts;
                // The whole samples strictly inside what is left (n ts < left - eps)
                // as blocks, once the PIDs have a last error.
                let n = (((left - eps) / ts).ceil() as usize).saturating_sub(1);
                if n >= 2 && self.pids[0].linear_state().is_some() {
                    let n = n.min(MAX_BLOCK);
                    self.block(tk, n, t, dt, i);
                    now += n as f64 * ts;
                    left -= n as f64 * ts;
                    self.samples += n as u64;
                    continue;
                }
                self.sample(tk, t, dt, i);
            }
            let mut piece = ts - self.into;
            if piece >= left - eps {
                piece = left;
            }
            let step = if piece == ts {
                self.full
            } else {
                ExpStep::new(self.beta, piece)
            };
            self.step_joints(&step, now);
            now += piece;
            left -= piece;
            self.into += piece;
            if self.into >= ts - eps {
                self.into = 0.0;
                self.samples += 1;
            }
        }
    }

    /// The model of one joint's sample ([`LiftedSamples`]).
    fn sample_model(&self) -> SampleModel {
        let (m, p) = (&self.cfg.dc_motor, &self.pids[0]);
        SampleModel {
            kp: p.kp,
            ki: p.ki,
            kd: p.kd,
            tf: p.tf,
            ts: self.cfg.ts,
            c: self.c,
            j: self.j,
            back_emf: m.k_em * m.gear_ratio,
            resistance: m.resistance,
            rotor_damping: m.damping * m.gear_ratio * m.gear_ratio,
            step: self.full,
        }
    }

    /// `n` whole samples from the sample instant `tk` in the quarter (t0, d,
    /// i): each joint in one linear map where its PID stays inside the
    /// supply, sample by sample where it does not.
    fn block(&mut self, tk: f64, n: usize, t0: f64, d: f64, i: usize) {
        // Taken out for the loop and put back (no reference count traffic on
        // the maps a batch shares).
        let lifted = match self.lifted.take() {
            Some(maps) => maps,
            None => LiftedSamples::shared(&self.sample_model()),
        };
        let (ts, vmax) = (self.cfg.ts, self.cfg.dc_motor.v_max);
        // The reference as a cubic in s = (t - t0) / d, then in the sample index.
        let (s0, delta) = ((tk - t0) / d, ts / d);
        for k in 0..self.alpha.len() {
            let (a, b) = (&self.reference[i], &self.reference[i + 1]);
            let (ya, yb, ma, mb) = (a.alpha[k], b.alpha[k], d * a.alphadot[k], d * b.alphadot[k]);
            let p = [
                ya,
                ma,
                -3.0 * ya - 2.0 * ma + 3.0 * yb - mb,
                2.0 * ya + ma - 2.0 * yb + mb,
            ];
            let value = p[0] + s0 * (p[1] + s0 * (p[2] + s0 * p[3]));
            let slope = p[1] + s0 * (2.0 * p[2] + 3.0 * s0 * p[3]);
            let curve = p[2] + 3.0 * s0 * p[3];
            let [integral, deriv, e_prev] = self.pids[k].linear_state().expect("started");
            let l0 = self.load[k] + self.load_rate[k] * (tk - self.load_t);
            let zeta: [f64; ZETA] = [
                self.alpha[k],
                self.w[k],
                integral,
                deriv,
                e_prev,
                value,
                slope * delta,
                curve * delta * delta,
                p[3] * delta * delta * delta,
                l0,
                self.load_rate[k] * ts,
            ];
            if let Some(out) = lifted.apply(n, &zeta, vmax) {
                let [alpha, w, integral, deriv, e_prev] = out.state;
                self.alpha[k] = alpha;
                self.w[k] = w;
                self.pids[k].set_linear_state([integral, deriv, e_prev], out.last_voltage);
                self.volts[k] = out.last_voltage;
                self.report.electrical_energy += out.energy;
                self.report.losses += out.losses;
                self.report.max_voltage = self.report.max_voltage.max(out.max_voltage);
                continue;
            }
            for j in 0..n {
                let t = tk + j as f64 * ts;
                let basis = hermite_basis(((t - t0) / d).clamp(0.0, 1.0));
                self.sample_joint(k, &basis, d, i);
                let step = self.full;
                let (energy, losses) = self.step_joint(k, &step, t - self.load_t);
                self.report.electrical_energy += energy;
                self.report.losses += losses;
            }
        }
        self.lifted = Some(lifted);
    }

    /// One controller sample at `tk` in the quarter (t0, d, i):
    /// e = alpha_ref - alpha, V = PID(e), held.
    fn sample(&mut self, tk: f64, t0: f64, d: f64, i: usize) {
        let basis = hermite_basis(((tk - t0) / d).clamp(0.0, 1.0));
        for k in 0..self.alpha.len() {
            self.sample_joint(k, &basis, d, i);
        }
    }

    /// Joint `k`'s controller sample with the quarter's Hermite `basis`.
    fn sample_joint(&mut self, k: usize, basis: &[f64; 4], d: f64, i: usize) {
        let (a, b) = (&self.reference[i], &self.reference[i + 1]);
        let r = basis[0] * a.alpha[k]
            + basis[1] * d * a.alphadot[k]
            + basis[2] * b.alpha[k]
            + basis[3] * d * b.alphadot[k];
        let vmax = self.cfg.dc_motor.v_max;
        let pid = &mut self.pids[k];
        let v = pid.step(r - self.alpha[k]);
        self.report.max_voltage = self.report.max_voltage.max(pid.demand().abs());
        self.volts[k] = v.clamp(-vmax, vmax);
    }

    /// Advances the joints by `step.tau` from time `t` under the held voltages.
    fn step_joints(&mut self, step: &ExpStep, t: f64) {
        let dt_load = t - self.load_t;
        for k in 0..self.alpha.len() {
            let (energy, losses) = self.step_joint(k, step, dt_load);
            self.report.electrical_energy += energy;
            self.report.losses += losses;
        }
    }

    /// Joint `k` by `step.tau` under its held voltage, `dt_load` s after the
    /// load's node: (electrical energy, losses) of the piece (J).
    fn step_joint(&mut self, k: usize, step: &ExpStep, dt_load: f64) -> (f64, f64) {
        let m = &self.cfg.dc_motor;
        let back_emf = m.k_em * m.gear_ratio;
        let (r, b_m) = (m.resistance, m.damping * m.gear_ratio * m.gear_ratio);
        // Copper and damping loss rate R I^2 + B w^2 with I = (V - K w) / R.
        let loss = |v: f64, w: f64| {
            let di = v - back_emf * w;
            di * di / r + b_m * w * w
        };
        let v = self.volts[k];
        let rate = self.load_rate[k];
        let u0 = self.load[k] + rate * dt_load;
        let f0 = (self.c * v - u0) / self.j;
        let f1 = -rate / self.j;
        let w0 = self.w[k];
        let da = step.p1 * w0 + step.p2 * f0 + step.p3 * f1;
        let w1 = step.e * w0 + step.p1 * f0 + step.p2 * f1;
        self.w[k] = w1;
        self.alpha[k] += da;
        let energy = v * (v * step.tau - back_emf * da) / r;
        (energy, 0.5 * step.tau * (loss(v, w0) + loss(v, w1)))
    }
}

/// The cubic Hermite basis (h00, h10, h01, h11) at `s` in [0, 1]: the joint
/// reference over a quarter of a body step is the cubic through the source's
/// angles and rates at its ends.
fn hermite_basis(s: f64) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}
