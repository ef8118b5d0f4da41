//! Typed errors of the core. Bad input names the field and the allowed range;
//! numerical failure says what failed. The Python binding maps
//! [`Error::InvalidConfig`] / [`Error::InvalidInput`] to `ValueError` and
//! [`Error::Numerical`] to `RuntimeError` and [`Error::Interrupted`] to
//! `KeyboardInterrupt`. Numbers in messages go through [`fmt_num`], so a huge
//! or tiny value prints as `1e300`, not as 301 digits.

use thiserror::Error as ThisError;

/// Every failure the core reports.
#[derive(Debug, Clone, PartialEq, ThisError, serde::Serialize, serde::Deserialize)]
pub enum Error {
    /// A configuration value is missing, malformed or out of range.
    #[error("invalid config field `{field}`: {reason}")]
    InvalidConfig {
        /// Dotted path of the offending field, e.g. `body.lengths[2]`.
        field: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A run-time input (action, torque vector, gait table, state) is malformed.
    #[error("invalid input `{field}`: {reason}")]
    InvalidInput {
        /// Name of the offending argument.
        field: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// The numerics failed (non-finite state, singular matrix, step size underflow).
    #[error("numerical failure: {0}")]
    Numerical(String),
    /// The call was cancelled (Ctrl-C) through [`crate::interrupt`].
    #[error("interrupted")]
    Interrupted,
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::InvalidConfig`].
    pub fn config(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidConfig {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::InvalidInput`].
    pub fn input(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidInput {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// Checks that `value` is finite and strictly positive; names `field` otherwise.
pub fn require_positive(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!("must be a finite number > 0, got {}", fmt_num(value)),
        ))
    }
}

/// Checks that `value` is finite and non-negative; names `field` otherwise.
pub fn require_non_negative(field: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!("must be a finite number >= 0, got {}", fmt_num(value)),
        ))
    }
}

/// Checks that `value` is finite and inside `[lo, hi]`; names `field` otherwise.
pub fn require_in_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(Error::config(
            field,
            format!(
                "must be a finite number in [{}, {}], got {}",
                fmt_num(lo),
                fmt_num(hi),
                fmt_num(value)
            ),
        ))
    }
}

/// A number for a message: plain for 1e-4 <= |v| < 1e7 (and 0), else in
/// scientific notation (`1e-9`, `1e300`); NaN and infinities as Rust prints them.
pub fn fmt_num(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() || a == 0.0 || (1e-4..1e7).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(fmt_num(1e300), "1e300");
        assert_eq!(fmt_num(1e-9), "1e-9");
        assert_eq!(fmt_num(0.25), "0.25");
        assert_eq!(fmt_num(f64::NAN), "NaN");
        let e = require_in_range("sim.dt", f64::MAX, 1e-6, 1.0).unwrap_err();
        assert!(e.to_string().len() < 100, "{e}");
    }
}
