//! The work-size limit of one call of fixed integrator steps: refused up
//! front, naming the argument that sets the work, instead of running for
//! hours (docs/reliability.md). Adaptive runs have their own budget
//! ([`super::DormandPrince::limit_work`]).

use crate::error::{Error, Result};

/// Most fixed integrator steps one call may take (1e8: about 10 minutes of the
/// 6-link robot's torque-driven RK4 at 6 us a step): larger requests are refused
/// up front as [`Error::InvalidInput`] naming the argument.
pub const MAX_STEPS_PER_CALL: f64 = 1e8;

/// Refuses a call of `steps` fixed integrator steps above [`MAX_STEPS_PER_CALL`],
/// naming `field` (the argument that sets the work) and the limit.
pub fn check_work(field: &str, steps: f64, what: &str) -> Result<()> {
    if steps.is_finite() && steps <= MAX_STEPS_PER_CALL {
        Ok(())
    } else {
        Err(Error::input(
            field,
            format!(
                "{what} needs {} integrator steps, more than the limit of {:.0e} per call; split the call or use a larger step",
                crate::error::fmt_num(steps),
                MAX_STEPS_PER_CALL
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn work_limit_names_the_field() {
        let e = check_work("n_steps", 1e12, "this call").unwrap_err();
        assert!(e.to_string().contains("`n_steps`"), "{e}");
        assert!(check_work("n_steps", 1e6, "this call").is_ok());
        assert!(check_work("n_steps", f64::NAN, "this call").is_err());
    }
}
