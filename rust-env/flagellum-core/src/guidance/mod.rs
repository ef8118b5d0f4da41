//! The nested path-following controller, the classical baseline (MODEL.md
//! section 6, thesis Sections 4.3-4.4, Algorithm 1, eqs 4.47-4.54).
//!
//! From the outside in:
//! * [`WaypointManager`]: Algorithm 1, the segment w_{k-1} -> w_k to follow and
//!   the switch to the next one on entering the acceptance region (circle of
//!   radius r_a or the half-plane past the waypoint).
//! * [`los`]: the path frame (along-track s_w, cross-track e_w positive left of
//!   the path), the line-of-sight heading reference theta_ref = beta + atan(-e_w / Delta)
//!   [4.53] and the proportional law phi_t = K_ph (theta_ref - mean theta_N) [4.54].
//! * [`SpeedPi`]: the PI on the beat-averaged forward speed setting alpha_w [4.47].
//! * [`BeatAverager`]: moving averages over one beat period (the head oscillates).
//! * [`NestedController`]: all of them at one control sample time, giving the
//!   gait command (phi_t, alpha_w) to an [`InnerLoop`] (the joint level, in
//!   [`crate::drive`]: [`crate::drive::PrescribedLoop`], ideal joint servos
//!   that follow the waveform exactly, or [`crate::drive::TorqueLoop`], joint
//!   controllers and actuators tracking it, Figure 4.11).
//!
//! The closed-loop runs that compose these with a joint level are in
//! [`crate::follow`], above both.
//!
//! Angles in rad wrapped to (-pi, pi], lengths in m, times in s.

mod averager;
mod inner;
pub mod los;
mod nested;
mod path;
mod speed;

pub use averager::BeatAverager;
pub use inner::{GaitCommand, InnerLoop};
pub use nested::{ControllerConfig, ControllerOutput, HeadingConfig, NestedController};
pub use path::{
    BUILTIN_PATHS, Path, PathSpec, RandomPathConfig, THESIS_PATH, WaypointManager, axis_path,
};
pub use speed::{SpeedConfig, SpeedPi};

use std::f64::consts::{PI, TAU};

/// Wraps an angle (rad) to (-pi, pi]. Non-finite input is returned unchanged.
pub fn wrap_angle(a: f64) -> f64 {
    if !a.is_finite() {
        return a;
    }
    let w = (a + PI).rem_euclid(TAU) - PI; // in [-pi, pi)
    if w <= -PI { w + TAU } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_maps_into_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-12);
        assert!((wrap_angle(0.1 + TAU) - 0.1).abs() < 1e-12);
        assert!((wrap_angle(-0.1 - 5.0 * TAU) + 0.1).abs() < 1e-12);
        // Just across +-pi: the difference of two nearby angles stays small.
        let a = PI - 0.01;
        let b = -PI + 0.01;
        assert!((wrap_angle(b - a) - 0.02).abs() < 1e-12);
        assert!((wrap_angle(a - b) + 0.02).abs() < 1e-12);
        for i in -50..50 {
            let x = i as f64 * 0.37;
            let w = wrap_angle(x);
            assert!(w > -PI && w <= PI);
            // Same direction.
            assert!((w.sin() - x.sin()).abs() < 1e-12 && (w.cos() - x.cos()).abs() < 1e-12);
        }
        assert!(wrap_angle(f64::NAN).is_nan());
    }
}
