//! How a path task integrates a decision, per drive (docs/benchmarks.md,
//! "Integration of the path tasks").
//!
//! Every rule integrates each sub-step (`inner_dt`, where the waypoints, the
//! wall and the heading loop are sampled) on its own, so a step never
//! straddles the kink of a command ramp. Checked against a fixed RK4 step of
//! 1e-4 s (`tests/env_accuracy.rs`): 40 seeded random decisions of every mode
//! and task stay within 1e-5 m and 1e-5 rad of it.
//!
//! * `waveform` and `joint` (low Re, prescribed shape): fixed RK4 with
//!   [`WAVEFORM_STEPS`] / [`JOINT_STEPS`] steps per sub-step. The body
//!   ODE is not stiff (its state only integrates the balance's rates), and
//!   its smoothness is set by the beat and by the one smoothstep per decision.
//!   The joint mode keeps 4 steps: with 2 it meets the 1e-5 bound, but a
//!   retraced stroke then moves the body by 2.4e-9 m, over the scallop-theorem
//!   test's 1e-9 (`tests/env_modes.rs`).
//! * `heading`: the heading loop re-commands the gait at every sub-step, so the
//!   command ramps over 0.05 s and its second derivative is 100x larger, by
//!   an amount that depends on how far the command moves: adaptive
//!   Dormand-Prince 5(4) with [`HEADING_RTOL`] / [`HEADING_ATOL`] (a fixed
//!   step needed 8 RK4 steps per sub-step for the worst ramp; the adaptive
//!   one costs 2.4x fewer instructions per decision at 4e-6 m of the
//!   reference; rtol 1e-6 came within 9e-6 m, too near the 1e-5 bound).
//! * `torque`: the spring stops make the dynamics stiff where they engage
//!   (stiffness / rotational drag ~ 10^3 1/s) and non-smooth at the limit,
//!   where a fixed step loses its order: adaptive Dormand-Prince 5(4) with
//!   [`TORQUE_RTOL`] / [`TORQUE_ATOL`], which takes long steps while the
//!   joints are inside their limits and short ones at a stop.
//! * medium Re (any mode): adaptive, as the body's inertia may be stiff for a
//!   small robot.
//!
//! `fixed_dt` forces fixed RK4 of that step in every mode (the reference).

use super::super::nav_config::{ActionMode, PathFollowingConfig};
use crate::config::Model;
use crate::error::Result;
use crate::integrate::Stepper;

/// RK4 steps per sub-step in the waveform mode.
pub const WAVEFORM_STEPS: f64 = 1.0;
/// Relative tolerance of the heading mode's adaptive steps.
pub const HEADING_RTOL: f64 = 3e-7;
/// Absolute tolerance of the heading mode's adaptive steps (rad, m, J).
pub const HEADING_ATOL: f64 = 3e-9;
/// RK4 steps per sub-step in the joint mode.
pub const JOINT_STEPS: f64 = 4.0;
/// Relative tolerance of the torque mode's adaptive steps.
pub const TORQUE_RTOL: f64 = 1e-8;
/// Absolute tolerance of the torque mode's adaptive steps (rad, m, J).
pub const TORQUE_ATOL: f64 = 1e-10;

/// The stepper of a drive with a `dim`-component state.
pub fn stepper(cfg: &PathFollowingConfig, dim: usize) -> Result<Stepper> {
    let sub = cfg.sub_dt();
    // Every adaptive rule shares the work limit of one decision (issue 24).
    let adaptive = |rtol, atol| Stepper::adaptive_decision(dim, rtol, atol, sub, cfg.control_dt);
    if let Some(h) = cfg.fixed_dt {
        return Stepper::fixed("fixed_dt", dim, h);
    }
    if cfg.robot.model == Model::MediumRe {
        return Ok(adaptive(TORQUE_RTOL, TORQUE_ATOL));
    }
    match cfg.action_mode {
        ActionMode::Waveform => Stepper::fixed("inner_dt", dim, sub / WAVEFORM_STEPS),
        ActionMode::Heading => Ok(adaptive(HEADING_RTOL, HEADING_ATOL)),
        ActionMode::Joint => Stepper::fixed("inner_dt", dim, sub / JOINT_STEPS),
        ActionMode::Torque => Ok(adaptive(TORQUE_RTOL, TORQUE_ATOL)),
    }
}
