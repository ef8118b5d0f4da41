//! The two-parameter Mittag-Leffler function
//! E_{alpha,beta}(z) = sum_k z^k / Gamma(alpha k + beta), evaluated with the
//! `mittagleffler` crate (Garrappa's 2015 Laplace-inversion method, good to
//! about machine precision; the crate takes closed forms for alpha = 1, 2 at
//! beta = 1, 2).

use mittagleffler::MittagLeffler;
use num_complex::Complex64;

use crate::error::{Error, Result};

/// E_{alpha,beta}(z) for real z. Returns NaN when the function cannot be
/// evaluated (alpha <= 0 or non-finite arguments); use
/// [`try_mittag_leffler`] for a checked call.
pub fn mittag_leffler(alpha: f64, beta: f64, z: f64) -> f64 {
    try_mittag_leffler(alpha, beta, z).unwrap_or(f64::NAN)
}

/// E_{alpha,beta}(z) for complex z (NaN on failure, as [`mittag_leffler`]).
pub fn mittag_leffler_complex(alpha: f64, beta: f64, z: Complex64) -> Complex64 {
    if check(alpha, beta).is_err() || !(z.re.is_finite() && z.im.is_finite()) {
        return Complex64::new(f64::NAN, f64::NAN);
    }
    z.mittag_leffler(alpha, beta)
        .unwrap_or(Complex64::new(f64::NAN, f64::NAN))
}

fn check(alpha: f64, beta: f64) -> Result<()> {
    if !(alpha.is_finite() && alpha > 0.0 && alpha <= 10.0) {
        return Err(Error::input(
            "alpha",
            format!("Mittag-Leffler order must be a finite number in (0, 10], got {alpha}"),
        ));
    }
    if !beta.is_finite() {
        return Err(Error::input("beta", format!("must be finite, got {beta}")));
    }
    Ok(())
}

/// Checked E_{alpha,beta}(z) for real z: alpha in (0, 10], beta and z finite.
pub fn try_mittag_leffler(alpha: f64, beta: f64, z: f64) -> Result<f64> {
    check(alpha, beta)?;
    if !z.is_finite() {
        return Err(Error::input("z", format!("must be finite, got {z}")));
    }
    match z.mittag_leffler(alpha, beta) {
        Some(v) if v.re.is_finite() => Ok(v.re),
        _ => Err(Error::Numerical(format!(
            "Mittag-Leffler E_({alpha},{beta})({z}) did not evaluate"
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use mittagleffler::{GarrappaMittagLeffler, MittagLefflerAlgorithm};
    use special::{Error as _, Gamma};

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// Garrappa's general algorithm, bypassing the crate's closed forms.
    fn garrappa(alpha: f64, beta: f64, z: f64) -> f64 {
        GarrappaMittagLeffler::default()
            .evaluate(Complex64::new(z, 0.0), alpha, beta)
            .unwrap()
            .re
    }

    #[test]
    fn e1_is_exp() {
        for &z in &[-20.0, -5.0, -1.0, -0.1, 0.0, 0.5, 2.0, 5.0] {
            assert!(rel(mittag_leffler(1.0, 1.0, z), z.exp()) < 1e-14);
            let g = garrappa(1.0, 1.0, z);
            assert!(
                (g - z.exp()).abs() < 1e-14 * z.exp().max(1e-2),
                "garrappa E_1({z}) = {g}"
            );
        }
    }

    #[test]
    fn e2_of_minus_square_is_cos() {
        for &z in &[0.1, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0] {
            let c = f64::cos(z);
            assert!((mittag_leffler(2.0, 1.0, -z * z) - c).abs() < 1e-14);
            let g = garrappa(2.0, 1.0, -z * z);
            assert!((g - c).abs() < 1e-12, "garrappa E_2(-{z}^2) = {g} vs {c}");
        }
    }

    #[test]
    fn e_half_is_scaled_erfc() {
        // E_{1/2}(-z) = exp(z^2) erfc(z); no closed form in the crate, so this is Garrappa's.
        for &z in &[0.0f64, 0.1, 0.5, 1.0, 2.0, 3.0, 5.0] {
            let expect = (z * z).exp() * f64::compl_error(z);
            let got = mittag_leffler(0.5, 1.0, -z);
            assert!(rel(got, expect) < 1e-13, "E_1/2(-{z}) = {got} vs {expect}");
        }
        // and for positive arguments exp(z^2) erfc(-z)
        for &z in &[0.5f64, 1.0, 2.0] {
            let expect = (z * z).exp() * f64::compl_error(-z);
            assert!(rel(mittag_leffler(0.5, 1.0, z), expect) < 1e-13);
        }
    }

    #[test]
    fn value_at_zero_and_series() {
        // E_{a,b}(0) = 1 / Gamma(b); small |z| against the power series.
        for &(a, b) in &[(0.3, 1.0), (0.7, 1.3), (1.5, 2.0), (0.9, 0.5)] {
            assert!(rel(mittag_leffler(a, b, 0.0), 1.0 / Gamma::gamma(b)) < 1e-13);
            let z: f64 = -0.4;
            let series: f64 = (0..60)
                .map(|k| z.powi(k) / Gamma::gamma(a * k as f64 + b))
                .sum();
            assert!(rel(mittag_leffler(a, b, z), series) < 1e-12, "a {a} b {b}");
        }
    }

    #[test]
    fn complex_argument() {
        // E_1(i x) = exp(i x)
        let v = mittag_leffler_complex(1.0, 1.0, Complex64::new(0.0, 1.2));
        assert!((v - Complex64::new(0.0, 1.2).exp()).norm() < 1e-14);
        assert!(
            mittag_leffler_complex(0.0, 1.0, Complex64::new(0.0, 1.0))
                .re
                .is_nan()
        );
    }

    #[test]
    fn bad_input() {
        assert!(
            matches!(try_mittag_leffler(0.0, 1.0, 1.0), Err(Error::InvalidInput { field, .. }) if field == "alpha")
        );
        assert!(
            matches!(try_mittag_leffler(0.5, f64::NAN, 1.0), Err(Error::InvalidInput { field, .. }) if field == "beta")
        );
        assert!(try_mittag_leffler(0.5, 1.0, f64::INFINITY).is_err());
        assert!(mittag_leffler(-1.0, 1.0, 1.0).is_nan());
    }
}
