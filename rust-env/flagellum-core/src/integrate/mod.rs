//! ODE integrators: fixed-step classical RK4, adaptive embedded
//! Dormand-Prince 5(4) with error control and a work budget, the [`Stepper`]
//! rule a drive integrates an interval with, and the work-size limit of a
//! call of fixed steps ([`check_work`]).
//!
//! Both work on a caller-owned state slice and preallocated workspaces, so a
//! step allocates nothing.

mod dopri;
mod limits;
mod rk4;
mod stepper;

pub use dopri::{AdaptiveStats, DormandPrince, MAX_STEPS_PER_DECISION};
pub use limits::{MAX_STEPS_PER_CALL, check_work};
pub use rk4::Rk4;
pub use stepper::Stepper;

use crate::error::{Error, Result};

/// A first-order system dy/dt = f(t, y) of fixed dimension.
pub trait OdeSystem {
    /// Number of state components.
    fn dim(&self) -> usize;
    /// Writes f(t, y) into `dydt` (same length as `y`).
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<()>;
}

/// Checks that the state `y` and the system `sys` both have the
/// integrator's `dim` components.
fn check_dims<S: OdeSystem + ?Sized>(dim: usize, sys: &S, y: &[f64]) -> Result<()> {
    for (name, what, len) in [
        ("y", "length", y.len()),
        ("sys", "system dimension", sys.dim()),
    ] {
        if len != dim {
            return Err(Error::input(
                name,
                format!("{what} must equal the integrator dimension {dim}, got {len}"),
            ));
        }
    }
    Ok(())
}
