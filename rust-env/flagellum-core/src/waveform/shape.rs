//! The continuous travelling wave y_w(x, t) (classical [2.9], fractional [3.58]).

use super::{WaveParams, WaveShape};
use crate::error::Result;
use std::f64::consts::PI;

/// y_w and its partial derivatives at one point (x, t) (see [`Wave::jet`]).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WaveJet {
    /// y_w in m.
    pub y: f64,
    /// dy_w/dx (dimensionless).
    pub y_x: f64,
    /// dy_w/dt in m/s.
    pub y_t: f64,
    /// d^2 y_w/dx^2 in 1/m.
    pub y_xx: f64,
    /// d^2 y_w/(dx dt) in 1/s.
    pub y_xt: f64,
    /// d^2 y_w/dt^2 in m/s^2.
    pub y_tt: f64,
}

/// The continuous wave y_w(x, t) in the head frame (MODEL.md section 5).
///
/// Head frame: origin at the joint between the head and the first tail link,
/// x axis from the head toward the tail (along -t_head), y axis completing a
/// right-handed frame (the frame is the global one rotated by theta_head + pi).
/// x is in m from the head (x = 0) toward the tail; y_w in m. The wave travels
/// toward the tail (phase k (x - V_p t)), so the swimmer swims head first:
///
/// * classical [2.9]: y = c_t x + (c0 + c1 x + c2 x^2) sin(k (x - V_p t)),
/// * fractional [3.58]: y = c_t x + c3 x^alpha_w sin(k (x - V_p t)),
///
/// with k = 2 pi / lambda and V_p = lambda f. The coefficients follow the
/// amplitude-matching rules with the wave span L = n_w lambda: harmonic
/// c0 = c0'; linear c1 = c0' / L [4.9]; quadratic c1, c2 from [4.10-4.11] with
/// lambda replaced by L (the tail-end amplitude equals c0' when m_q = 1);
/// fractional c3 = c0' / L^alpha_w [4.12] (alpha_w = 0 is harmonic, 1 linear).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Wave {
    shape: WaveShape,
    /// c0' in m.
    amplitude: f64,
    /// Wave span n_w lambda in m.
    span: f64,
    /// Wavenumber 2 pi / lambda in rad/m.
    k: f64,
    /// Angular frequency k V_p = 2 pi f in rad/s.
    omega: f64,
    period: f64,
    c_t: f64,
    c0: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    alpha_w: f64,
}

impl Wave {
    /// Builds the wave from validated parameters (validated here with the
    /// prefix `wave`); precomputes all coefficients.
    pub fn new(p: &WaveParams) -> Result<Wave> {
        p.validate("wave")?;
        let span = p.n_waves * p.wavelength;
        let a = p.amplitude;
        let (c0, c1, c2) = match p.shape {
            WaveShape::Harmonic => (a, 0.0, 0.0),
            WaveShape::Linear => (0.0, a / span, 0.0),
            WaveShape::Quadratic => {
                let (n, m) = (p.n_q, p.m_q);
                let g = m / (m - n);
                let c1 = a / (n * span) + g * (a / (m * span) - n * a / (m * m * span));
                let c2 = g * (a / (m * m * span * span) - a / (n * m * span * span));
                (0.0, c1, c2)
            }
            WaveShape::Fractional => (0.0, 0.0, 0.0),
        };
        let mut w = Wave {
            shape: p.shape,
            amplitude: a,
            span,
            k: 2.0 * PI / p.wavelength,
            omega: 2.0 * PI * p.frequency,
            period: 1.0 / p.frequency,
            c_t: p.c_t,
            c0,
            c1,
            c2,
            c3: 0.0,
            alpha_w: p.alpha_w,
        };
        w.set_alpha_w(p.alpha_w);
        Ok(w)
    }

    /// Amplitude growth law of this wave.
    pub fn shape(&self) -> WaveShape {
        self.shape
    }

    /// Fractional order alpha_w in [0, 1] (only used by the fractional shape).
    pub fn alpha_w(&self) -> f64 {
        self.alpha_w
    }

    /// Wave span n_w lambda in m (the x at which the amplitude is matched to c0').
    pub fn span(&self) -> f64 {
        self.span
    }

    /// Wavenumber k = 2 pi / lambda in rad/m.
    pub fn wavenumber(&self) -> f64 {
        self.k
    }

    /// Phase speed V_p = lambda f in m/s (toward the tail, +x).
    pub fn phase_speed(&self) -> f64 {
        self.omega / self.k
    }

    /// Updates alpha_w (clamped to [0, 1]; NaN is ignored) and the coefficient
    /// c3 = c0' / (n_w lambda)^alpha_w. Cheap, for online speed control; it only
    /// changes the fractional shape.
    pub fn set_alpha_w(&mut self, alpha_w: f64) {
        if alpha_w.is_nan() {
            return;
        }
        self.alpha_w = alpha_w.clamp(0.0, 1.0);
        self.c3 = self.amplitude / self.span.powf(self.alpha_w);
    }

    /// Amplitude envelope in m at x (m): c0 + c1 x + c2 x^2 (classical) or
    /// c3 x^alpha_w (fractional, x clamped to >= 0, with 0^0 = 1).
    #[inline]
    pub fn amplitude_envelope(&self, x: f64) -> f64 {
        match self.shape {
            WaveShape::Fractional => self.c3 * x.max(0.0).powf(self.alpha_w),
            _ => self.c0 + x * (self.c1 + self.c2 * x),
        }
    }

    /// d(envelope)/dx (dimensionless). For the fractional shape at x <= 0 with
    /// 0 < alpha_w < 1 the derivative is +infinity.
    #[inline]
    fn envelope_slope(&self, x: f64) -> f64 {
        match self.shape {
            WaveShape::Fractional => {
                let a = self.alpha_w;
                if a == 0.0 {
                    0.0
                } else if a == 1.0 {
                    self.c3
                } else if x > 0.0 {
                    self.c3 * a * x.powf(a - 1.0)
                } else {
                    f64::INFINITY
                }
            }
            _ => self.c1 + 2.0 * self.c2 * x,
        }
    }

    /// d^2(envelope)/dx^2 in 1/m at x > 0: 2 c2 (classical) or
    /// c3 alpha_w (alpha_w - 1) x^(alpha_w - 2) (fractional; zero for
    /// alpha_w in {0, 1}, -infinity at x <= 0 for 0 < alpha_w < 1).
    #[inline]
    fn envelope_curvature(&self, x: f64) -> f64 {
        match self.shape {
            WaveShape::Fractional => {
                let a = self.alpha_w;
                if a == 0.0 || a == 1.0 {
                    0.0
                } else if x > 0.0 {
                    self.c3 * a * (a - 1.0) * x.powf(a - 2.0)
                } else {
                    f64::NEG_INFINITY
                }
            }
            _ => 2.0 * self.c2,
        }
    }

    /// y_w and all its partial derivatives up to second order at (x, t), with
    /// one sine/cosine evaluation: for y = c_t x + E(x) sin p, p = k x - omega t,
    ///
    /// * y_x = c_t + E' sin p + k E cos p,  y_t = -omega E cos p,
    /// * y_xx = (E'' - k^2 E) sin p + 2 k E' cos p,
    /// * y_xt = omega (k E sin p - E' cos p),  y_tt = -omega^2 E sin p.
    ///
    /// `y` equals [`Wave::y`] bit for bit. Meant for x > 0 (the fractional
    /// shape's slope and curvature are singular at x = 0).
    #[inline]
    pub fn jet(&self, x: f64, t: f64) -> WaveJet {
        let (s, c) = self.phase(x, t).sin_cos();
        let e = self.amplitude_envelope(x);
        let e1 = self.envelope_slope(x);
        let e2 = self.envelope_curvature(x);
        let (k, w) = (self.k, self.omega);
        WaveJet {
            y: self.c_t * x + e * s,
            y_x: self.c_t + e1 * s + e * k * c,
            y_t: -w * e * c,
            y_xx: (e2 - k * k * e) * s + 2.0 * k * e1 * c,
            y_xt: w * (k * e * s - e1 * c),
            y_tt: -w * w * e * s,
        }
    }

    /// Angular frequency omega = 2 pi f in rad/s.
    #[inline]
    pub fn omega(&self) -> f64 {
        self.omega
    }

    /// Linear tilt coefficient c_t (dimensionless slope).
    #[inline]
    pub fn tilt(&self) -> f64 {
        self.c_t
    }

    /// Phase k (x - V_p t) in rad.
    #[inline]
    pub(crate) fn phase(&self, x: f64, t: f64) -> f64 {
        self.k * x - self.omega * t
    }

    /// y_w at x given the sine of the phase there (for scans that advance the
    /// phase by rotation): c_t x + envelope(x) sin_phase.
    #[inline]
    pub(crate) fn y_with_sine(&self, x: f64, sin_phase: f64) -> f64 {
        self.c_t * x + self.amplitude_envelope(x) * sin_phase
    }

    /// Transverse displacement y_w(x, t) in m at head-frame x (m) and time t (s).
    #[inline]
    pub fn y(&self, x: f64, t: f64) -> f64 {
        self.c_t * x + self.amplitude_envelope(x) * self.phase(x, t).sin()
    }

    /// Analytic slope dy_w/dx (dimensionless) at (x, t). Infinite at x = 0 for
    /// the fractional shape with 0 < alpha_w < 1 (unless the sine vanishes).
    #[inline]
    pub fn dy_dx(&self, x: f64, t: f64) -> f64 {
        let (s, c) = self.phase(x, t).sin_cos();
        let ds = self.envelope_slope(x);
        let growth = if ds.is_infinite() && s == 0.0 {
            0.0
        } else {
            ds * s
        };
        self.c_t + growth + self.amplitude_envelope(x) * self.k * c
    }

    /// Analytic time derivative dy_w/dt in m/s at (x, t).
    #[inline]
    pub fn dy_dt(&self, x: f64, t: f64) -> f64 {
        -self.omega * self.amplitude_envelope(x) * self.phase(x, t).cos()
    }

    /// Analytic second time derivative d^2 y_w/dt^2 in m/s^2 at (x, t).
    #[inline]
    pub fn d2y_dt2(&self, x: f64, t: f64) -> f64 {
        -self.omega * self.omega * self.amplitude_envelope(x) * self.phase(x, t).sin()
    }

    /// Beat period 1 / f in s.
    pub fn period(&self) -> f64 {
        self.period
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(shape: WaveShape) -> WaveParams {
        WaveParams {
            shape,
            ..Default::default()
        }
    }

    #[test]
    fn tail_end_amplitude_matches_c0_prime() {
        // Table 4.1: c0' = 0.094 m, lambda = 0.6 m, n_w = 1, n_q = 0.9, m_q = 1.
        for shape in [
            WaveShape::Harmonic,
            WaveShape::Linear,
            WaveShape::Quadratic,
            WaveShape::Fractional,
        ] {
            let w = Wave::new(&params(shape)).unwrap();
            let e = w.amplitude_envelope(0.6);
            assert!((e - 0.094).abs() < 1e-14, "{shape:?}: {e}");
        }
        // Two waves on the flagellum: the span is 1.2 m.
        let p = WaveParams {
            n_waves: 2.0,
            ..params(WaveShape::Quadratic)
        };
        let w = Wave::new(&p).unwrap();
        assert!((w.amplitude_envelope(1.2) - 0.094).abs() < 1e-14);
    }

    #[test]
    fn quadratic_coefficients_by_hand() {
        // [4.10-4.11] with L = 0.6, n = 0.9, m = 1: c1 = c0 (1/0.9 + 10 (1 - 0.9)) / L,
        // c2 = 10 c0 (1 - 1/0.9) / L^2, and the envelope is zero at the head.
        let w = Wave::new(&params(WaveShape::Quadratic)).unwrap();
        let c0 = 0.094;
        let l = 0.6;
        let c1 = c0 * (1.0 / 0.9 + 1.0) / l;
        let c2 = 10.0 * c0 * (1.0 - 1.0 / 0.9) / (l * l);
        let x = 0.37;
        assert!((w.amplitude_envelope(x) - (c1 * x + c2 * x * x)).abs() < 1e-14);
        assert_eq!(w.amplitude_envelope(0.0), 0.0);
    }

    #[test]
    fn fractional_limits_are_harmonic_and_linear() {
        let h = Wave::new(&params(WaveShape::Harmonic)).unwrap();
        let l = Wave::new(&params(WaveShape::Linear)).unwrap();
        let f0 = Wave::new(&WaveParams {
            alpha_w: 0.0,
            ..params(WaveShape::Fractional)
        })
        .unwrap();
        let mut f1 = f0.clone();
        f1.set_alpha_w(1.0);
        for i in 0..=20 {
            let x = 0.6 * i as f64 / 20.0;
            for t in [0.0, 0.3, 1.7] {
                assert!((f0.y(x, t) - h.y(x, t)).abs() < 1e-15);
                assert!((f1.y(x, t) - l.y(x, t)).abs() < 1e-15);
            }
        }
        let mut f = f0.clone();
        f.set_alpha_w(3.0);
        assert_eq!(f.alpha_w(), 1.0);
        f.set_alpha_w(-1.0);
        assert_eq!(f.alpha_w(), 0.0);
    }

    #[test]
    fn y_is_the_formula() {
        let p = WaveParams {
            c_t: 0.1,
            ..params(WaveShape::Harmonic)
        };
        let w = Wave::new(&p).unwrap();
        let (x, t) = (0.25, 0.7);
        let k = 2.0 * PI / 0.6;
        let vp = 0.6 * 0.5;
        let expect = 0.1 * x + 0.094 * (k * (x - vp * t)).sin();
        assert!((w.y(x, t) - expect).abs() < 1e-15);
    }

    #[test]
    fn dy_dx_and_time_derivatives_match_finite_differences() {
        for shape in [
            WaveShape::Harmonic,
            WaveShape::Linear,
            WaveShape::Quadratic,
            WaveShape::Fractional,
        ] {
            let p = WaveParams {
                c_t: -0.05,
                alpha_w: 0.3,
                ..params(shape)
            };
            let w = Wave::new(&p).unwrap();
            let h = 1e-5;
            for &x in &[0.05, 0.2, 0.45, 0.6] {
                for &t in &[0.0, 0.4, 1.3] {
                    let fd = (w.y(x + h, t) - w.y(x - h, t)) / (2.0 * h);
                    assert!((w.dy_dx(x, t) - fd).abs() < 1e-7, "{shape:?} x={x}");
                    let fdt = (w.y(x, t + h) - w.y(x, t - h)) / (2.0 * h);
                    assert!((w.dy_dt(x, t) - fdt).abs() < 1e-7);
                    let h2 = 1e-4;
                    let fdtt = (w.y(x, t + h2) - 2.0 * w.y(x, t) + w.y(x, t - h2)) / (h2 * h2);
                    assert!((w.d2y_dt2(x, t) - fdtt).abs() < 1e-5);
                }
            }
        }
    }

    #[test]
    fn jet_matches_the_scalar_functions_and_finite_differences() {
        for shape in [
            WaveShape::Harmonic,
            WaveShape::Linear,
            WaveShape::Quadratic,
            WaveShape::Fractional,
        ] {
            for alpha_w in [0.0, 0.3, 1.0] {
                let p = WaveParams {
                    c_t: -0.05,
                    alpha_w,
                    ..params(shape)
                };
                let w = Wave::new(&p).unwrap();
                let h = 1e-4;
                for &x in &[0.03, 0.2, 0.45, 0.6] {
                    for &t in &[0.0, 0.4, 1.3] {
                        let j = w.jet(x, t);
                        assert_eq!(j.y.to_bits(), w.y(x, t).to_bits());
                        assert!((j.y_x - w.dy_dx(x, t)).abs() < 1e-14);
                        assert!((j.y_t - w.dy_dt(x, t)).abs() < 1e-15);
                        assert!((j.y_tt - w.d2y_dt2(x, t)).abs() < 1e-15);
                        // 5-point central differences of the analytic first derivatives.
                        let d5 = |f: &dyn Fn(f64) -> f64| {
                            (f(-2.0 * h) - 8.0 * f(-h) + 8.0 * f(h) - f(2.0 * h)) / (12.0 * h)
                        };
                        let fxx = d5(&|s| w.dy_dx(x + s, t));
                        let fxt = d5(&|s| w.dy_dt(x + s, t));
                        let ftx = d5(&|s| w.dy_dx(x, t + s));
                        let tol = 1e-6 * (1.0 + j.y_xx.abs());
                        assert!(
                            (j.y_xx - fxx).abs() < tol,
                            "{shape:?} x={x} {} {fxx}",
                            j.y_xx
                        );
                        assert!((j.y_xt - fxt).abs() < 1e-6, "{shape:?} x={x}");
                        assert!((j.y_xt - ftx).abs() < 1e-6, "{shape:?} x={x}");
                    }
                }
            }
        }
    }

    #[test]
    fn wave_travels_toward_the_tail() {
        // A crest at x at time t is found at x + V_p dt at time t + dt.
        let w = Wave::new(&params(WaveShape::Harmonic)).unwrap();
        let vp = w.phase_speed();
        assert!((vp - 0.3).abs() < 1e-15);
        let (x, t, dt) = (0.1, 0.2, 0.5);
        assert!((w.y(x, t) - w.y(x + vp * dt, t + dt)).abs() < 1e-14);
    }
}
