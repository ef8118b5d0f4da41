//! Fractional-order tools (MODEL.md section 9): the Grunwald-Letnikov
//! derivative with a fixed memory window, Oustaloup's recursive
//! approximation of s^gamma (continuous and Tustin-discretized), and the
//! Mittag-Leffler function. Shared by the PD^mu joint controller, the IPMC
//! actuator and the cardiovascular model.

pub mod gl;
pub mod mittag_leffler;
pub mod oustaloup;

pub use gl::{GlDerivative, gl_derivative, gl_weights};
pub use mittag_leffler::{mittag_leffler, mittag_leffler_complex, try_mittag_leffler};
pub use num_complex::Complex64;
pub use oustaloup::{Biquad, Oustaloup, OustaloupFilter};
