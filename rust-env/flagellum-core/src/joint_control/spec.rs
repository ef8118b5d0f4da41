//! Which joint controller drives the joints, with which parameters
//! ([`ControllerSpec`]), and building the per-joint control laws from it.

use super::{PdMu, Pfl, Pid};
use crate::error::Result;

/// Which joint controller, with its parameters (the same on every joint).
#[derive(Debug, Clone, PartialEq)]
pub enum ControllerSpec {
    /// PID [4.35] with derivative filter T_f (s).
    Pid {
        /// K_p.
        kp: f64,
        /// K_i.
        ki: f64,
        /// K_d.
        kd: f64,
        /// Derivative filter time constant (s).
        tf: f64,
    },
    /// PD^mu [4.38] by Grunwald-Letnikov with a memory window of `window` samples.
    PdMuGl {
        /// K_p.
        kp: f64,
        /// K_d.
        kd: f64,
        /// mu in (0, 1].
        mu: f64,
        /// Memory window (samples).
        window: usize,
    },
    /// PD^mu [4.38] by an `n`-pair Oustaloup filter on [w_b, w_h] (Tustin).
    PdMuOustaloup {
        /// K_p.
        kp: f64,
        /// K_d.
        kd: f64,
        /// mu in (0, 1].
        mu: f64,
        /// Lower band edge (rad/s).
        w_b: f64,
        /// Upper band edge (rad/s).
        w_h: f64,
        /// Pole/zero pairs.
        n: usize,
    },
    /// Partial feedback linearization with an outer PD (torque actuator only).
    Pfl {
        /// Outer K_p.
        kp: f64,
        /// Outer K_d (medium Re).
        kd: f64,
    },
}

impl ControllerSpec {
    /// The thesis's PID tuned by ITAE (Table 6.1): K_p 466.69, K_i 25.56, K_d 3.43.
    pub fn thesis_pid() -> Self {
        ControllerSpec::Pid {
            kp: 466.69,
            ki: 25.56,
            kd: 3.43,
            tf: 1e-3,
        }
    }

    /// The thesis's PD^mu tuned by ITAE (Table 6.1): K_p 499.68, K_d 30.31, mu 0.78,
    /// realized by a 4-pair Oustaloup filter on [0.01, 100] rad/s as in Section 6.2's setup.
    pub fn thesis_pdmu() -> Self {
        ControllerSpec::PdMuOustaloup {
            kp: 499.68,
            kd: 30.31,
            mu: 0.78,
            w_b: 0.01,
            w_h: 100.0,
            n: 4,
        }
    }

    /// Short name (`pid`, `pdmu`, `pfl`).
    pub fn name(&self) -> &'static str {
        match self {
            ControllerSpec::Pid { .. } => "pid",
            ControllerSpec::PdMuGl { .. } | ControllerSpec::PdMuOustaloup { .. } => "pdmu",
            ControllerSpec::Pfl { .. } => "pfl",
        }
    }
}

/// The control law of every joint, built from a [`ControllerSpec`].
pub(crate) enum Law {
    /// One PID per joint.
    Pid(Vec<Pid>),
    /// One PD^mu per joint.
    PdMu(Vec<PdMu>),
    /// The whole-chain partial feedback linearization.
    Pfl(Pfl),
}

/// One law per joint (PFL: one for the chain) at sample time `ts`, output bound `limit`.
pub(crate) fn build_law(
    spec: &ControllerSpec,
    nj: usize,
    ts: f64,
    limit: Option<f64>,
) -> Result<Law> {
    Ok(match *spec {
        ControllerSpec::Pid { kp, ki, kd, tf } => Law::Pid(
            (0..nj)
                .map(|_| Pid::new(kp, ki, kd, tf, ts, limit))
                .collect::<Result<_>>()?,
        ),
        ControllerSpec::PdMuGl { kp, kd, mu, window } => Law::PdMu(
            (0..nj)
                .map(|_| PdMu::with_gl(kp, kd, mu, ts, window, limit))
                .collect::<Result<_>>()?,
        ),
        ControllerSpec::PdMuOustaloup {
            kp,
            kd,
            mu,
            w_b,
            w_h,
            n,
        } => Law::PdMu(
            (0..nj)
                .map(|_| PdMu::with_oustaloup(kp, kd, mu, ts, w_b, w_h, n, limit))
                .collect::<Result<_>>()?,
        ),
        ControllerSpec::Pfl { kp, kd } => Law::Pfl(Pfl::new(kp, kd)?),
    })
}
