//! Joint controllers (MODEL.md section 6.1, thesis [4.35-4.46]) and the
//! closed-loop joint-tracking simulation: each actuated joint follows its
//! reference alpha_ref(t) through a sampled controller (zero-order hold) and
//! an actuator, the robot integrated by RK4.
//!
//! * `pid.rs`, `pdmu.rs`, `pfl.rs`: the control laws;
//! * `spec.rs`: which controller with which parameters ([`ControllerSpec`]),
//!   building the laws from it;
//! * `plant.rs`: the swimmer plus actuator as the ODE the loop integrates;
//! * `closed_loop.rs`: the sampled loop, one controller sample at a time;
//! * `tracking.rs`: a whole run ([`run_tracking`]), its trace and summary;
//! * [`ipmc`]: the IPMC robot's per-link loops (its own controllers on the
//!   identified link models, Table 6.6) and the swimming they produce.

mod closed_loop;
pub mod ipmc;
mod pdmu;
mod pfl;
mod pid;
mod plant;
mod spec;
mod tracking;

pub(crate) use closed_loop::{ClosedLoop, Sample};
pub use pdmu::{FracDerivative, PdMu};
pub use pfl::{JointResponse, Pfl};
pub use pid::Pid;
pub use spec::{ControllerSpec, JointController, PdMuMethod, PdMuParams, PflParams, PidParams};
pub use tracking::{TrackingOptions, TrackingSummary, TrackingTrace, run_tracking};

use crate::error::{Error, Result};

/// Output saturation |u| <= limit (None: unbounded); names `field` if the
/// bound is not finite and > 0.
pub(crate) fn check_limit(field: &str, limit: Option<f64>) -> Result<()> {
    match limit {
        Some(l) if !(l.is_finite() && l > 0.0) => Err(Error::config(
            field,
            format!("output limit must be a finite number > 0, got {l}"),
        )),
        _ => Ok(()),
    }
}

/// Applies an optional symmetric saturation.
#[inline]
pub(crate) fn saturate(u: f64, limit: Option<f64>) -> f64 {
    match limit {
        Some(l) => u.clamp(-l, l),
        None => u,
    }
}
