//! Discretization of a [`Wave`] onto the rigid tail links: projection [4.13]
//! and fitting [4.16] methods, and the joint-angle reference built on them.

use std::sync::Arc;

use super::fit_table::FitTable;
use super::{Discretization, JointReference, Wave, WaveParams, WaveShape};
use crate::error::{Error, Result, require_positive};
use std::f64::consts::FRAC_PI_2;

/// Minimum number of equal sub-intervals of (x_{j-1}, x_{j-1} + l] scanned for
/// the first sign change of the chord-length residual before the safeguarded
/// Newton refinement (guards against non-monotone chords at large amplitudes).
const FIT_SCAN_MIN: usize = 8;
/// Scan points per wavelength of the wave (spacing lambda / 64).
const FIT_SCAN_PER_WAVELENGTH: f64 = 64.0;
/// Cap on the number of scan points per link.
const FIT_SCAN_MAX: usize = 4096;
/// Maximum safeguarded-Newton iterations per link (bisection alone needs ~60).
const FIT_MAX_ITER: usize = 100;
/// Time step of the finite-difference oracle (tests) as a fraction of the period.
#[cfg(test)]
const FD_STEP_FRACTION: f64 = 1e-4;

/// Joint-angle reference from a [`Wave`] discretized onto the robot's tail links.
///
/// Conventions (MODEL.md sections 1 and 5; 0-based robot link indices, index 0
/// is the tail tip and N-1 the head):
///
/// * Head frame: origin at the joint between the head and the first tail link,
///   x axis from the head toward the tail (along -t_head), rotated by
///   theta_head + pi from the global frame. The tail link j = 1..N-1 counted
///   from the head (robot index N-1-j) spans head-frame x in [x_{j-1}, x_j]
///   (x_0 = 0); its chord angle phi_j = atan2(y_w(x_j) - y_w(x_{j-1}), x_j - x_{j-1})
///   is its angle relative to the head: theta_{N-1-j} - theta_{N-1} = phi_j.
/// * Projection [4.13]: x_j is the cumulative sum of the tail link lengths.
/// * Fitting [4.16]: x_j > x_{j-1} is the first point at which the chord from
///   the previous knot on the wave has exactly the link's length.
/// * Joint angles: alpha_k = theta_{k+1} - theta_k = rel_{k+1} - rel_k with
///   rel_i = theta_i - theta_{N-1} (rel_{N-1} = 0), and the joint next to the
///   head gains the turning offset: alpha_{N-2} = -rel_{N-2} + phi_t.
/// * The wave travels toward the tail, so the robot swims head first; the head
///   stays on the wave axis (only relative angles are produced).
///
/// Time derivatives are analytic for both methods; for the fitting method they
/// follow from the chord constraints by implicit differentiation (one root
/// solve per link and evaluation, see `fitting_derivatives`).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct WaveformReference {
    wave: Wave,
    method: Discretization,
    /// Tail link lengths from the head outward: tail[j-1] is link j (robot index N-1-j).
    tail: Vec<f64>,
    /// Projection knots x_0 = 0, x_j = sum of tail[0..j] (length N).
    x_proj: Vec<f64>,
    /// Fitting scan sub-intervals per tail link (same order as `tail`).
    scan: Vec<usize>,
    /// Per projection knot: the envelope at the current alpha_w and the
    /// sine and cosine of k x_j (so an evaluation needs one `sin_cos`).
    knots: Vec<Knot>,
    /// The fitting method tabulated over one beat ([`WaveformReference::tabulated`]).
    #[serde(
        serialize_with = "crate::env::snapshot::shared::serialize_opt",
        deserialize_with = "crate::env::snapshot::shared::deserialize_opt"
    )]
    table: Option<Arc<FitTable>>,
    /// The table's Fourier coefficients at the current alpha_w.
    coef: Vec<f64>,
    phi_t: f64,
}

/// A projection knot x_j with the parts of y_w(x_j, t) = c_t x_j + E_j sin(k x_j - omega t)
/// that do not depend on t.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct Knot {
    /// c_t x_j (m).
    tilt: f64,
    /// Envelope E_j at the current alpha_w (m).
    amp: f64,
    /// sin(k x_j), cos(k x_j).
    sin_kx: f64,
    cos_kx: f64,
}

impl WaveformReference {
    /// Builds the reference. `params` is validated (prefix `wave`).
    /// `link_lengths`: ALL N link lengths in m in the robot's order: index 0 is
    /// the tail tip, index N-1 the head (N >= 2, each > 0). The tail links
    /// counted from the head outward are indices N-2, N-3, ..., 0; the head
    /// length is only validated.
    pub fn new(params: &WaveParams, link_lengths: &[f64]) -> Result<WaveformReference> {
        let wave = Wave::new(params)?;
        let n = link_lengths.len();
        if n < 2 {
            return Err(Error::config(
                "link_lengths",
                format!("need at least 2 links (head and one tail link), got {n}"),
            ));
        }
        for (i, &l) in link_lengths.iter().enumerate() {
            require_positive(&format!("link_lengths[{i}]"), l)?;
        }
        let tail: Vec<f64> = link_lengths[..n - 1].iter().rev().copied().collect();
        let mut x_proj = Vec::with_capacity(n);
        let mut x = 0.0;
        x_proj.push(x);
        for &l in &tail {
            x += l;
            x_proj.push(x);
        }
        let scan = tail
            .iter()
            .map(|&l| {
                let per_lambda = (FIT_SCAN_PER_WAVELENGTH * l / params.wavelength).ceil();
                (per_lambda.min(FIT_SCAN_MAX as f64) as usize).max(FIT_SCAN_MIN)
            })
            .collect();
        let knots = x_proj
            .iter()
            .map(|&x| {
                let (sin_kx, cos_kx) = (wave.wavenumber() * x).sin_cos();
                Knot {
                    tilt: wave.tilt() * x,
                    amp: wave.amplitude_envelope(x),
                    sin_kx,
                    cos_kx,
                }
            })
            .collect();
        Ok(WaveformReference {
            wave,
            method: params.discretization,
            tail,
            x_proj,
            scan,
            knots,
            table: None,
            coef: Vec::new(),
            phi_t: params.phi_t,
        })
    }

    /// The same reference with the fitting method tabulated over one beat and
    /// in alpha_w (`fit_table`: Fourier series in the phase, Chebyshev in
    /// alpha_w, within 1e-8 rad of the exact fit, checked here): evaluations
    /// then cost about as much as the projection method. Unchanged for the
    /// projection method, or if the table cannot reach that accuracy (the
    /// exact fit is kept). [`JointReference::eval`] uses the table;
    /// [`WaveformReference::relative_angles`] and `knots` stay exact.
    pub fn tabulated(mut self) -> WaveformReference {
        if self.method != Discretization::Fitting || self.table.is_some() {
            return self;
        }
        let fractional = self.wave.shape() == WaveShape::Fractional;
        if let Some(table) = FitTable::build(&mut self, fractional) {
            self.coef = vec![0.0; table.coefficients_len()];
            table.coefficients(self.wave.alpha_w(), &mut self.coef);
            self.table = Some(Arc::new(table));
        }
        self
    }

    /// True if the fitting method is tabulated ([`WaveformReference::tabulated`]).
    pub fn is_tabulated(&self) -> bool {
        self.table.is_some()
    }

    /// The continuous wave being discretized.
    pub fn wave(&self) -> &Wave {
        &self.wave
    }

    /// Discretization method in use.
    pub fn method(&self) -> Discretization {
        self.method
    }

    /// Number of links N (head included).
    pub fn n_links(&self) -> usize {
        self.tail.len() + 1
    }

    /// Sets the fractional order alpha_w (clamped to [0, 1], NaN ignored);
    /// only changes the fractional shape. Cheap, for online speed control.
    pub fn set_alpha_w(&mut self, a: f64) {
        if a.is_nan() || a.clamp(0.0, 1.0) == self.wave.alpha_w() {
            return;
        }
        self.wave.set_alpha_w(a);
        for (k, &x) in self.knots.iter_mut().zip(&self.x_proj) {
            k.amp = self.wave.amplitude_envelope(x);
        }
        if let Some(table) = &self.table {
            table.coefficients(self.wave.alpha_w(), &mut self.coef);
        }
    }

    /// Sets the turning offset phi_t in rad (clamped to [-pi/2, pi/2], NaN ignored).
    pub fn set_phi_t(&mut self, phi: f64) {
        if !phi.is_nan() {
            self.phi_t = phi.clamp(-FRAC_PI_2, FRAC_PI_2);
        }
    }

    /// Turning offset phi_t in rad added to the joint next to the head.
    pub fn phi_t(&self) -> f64 {
        self.phi_t
    }

    /// Fractional order alpha_w in [0, 1].
    pub fn alpha_w(&self) -> f64 {
        self.wave.alpha_w()
    }

    /// Walks the tail links from the head outward at time `t` and calls
    /// `f(j, x0, y0, x1, y1)` with the chord ends of link j = 1..N-1 in the head frame.
    #[inline]
    fn for_each_chord(&self, t: f64, mut f: impl FnMut(usize, f64, f64, f64, f64)) {
        let w = &self.wave;
        match self.method {
            Discretization::Projection => {
                let mut x0 = 0.0;
                let mut y0 = w.y(0.0, t);
                for j in 1..self.x_proj.len() {
                    let x1 = self.x_proj[j];
                    let y1 = w.y(x1, t);
                    f(j, x0, y0, x1, y1);
                    x0 = x1;
                    y0 = y1;
                }
            }
            Discretization::Fitting => {
                let mut x0 = 0.0;
                let mut y0 = w.y(0.0, t);
                for (jm1, (&l, &n_scan)) in self.tail.iter().zip(&self.scan).enumerate() {
                    let x1 = fit_chord(w, t, x0, y0, l, n_scan);
                    let y1 = w.y(x1, t);
                    f(jm1 + 1, x0, y0, x1, y1);
                    x0 = x1;
                    y0 = y1;
                }
            }
        }
    }

    /// Knots of the discretization at time t (s): `x[j]`, `y[j]` (m, head frame)
    /// for j = 0..N-1 (`x[0] = 0` at the head joint); link j spans knots j-1..j.
    /// For the fitting method these are the robot's joint positions relative to
    /// the head; for the projection method they are the wave points whose rise
    /// sets the angles. Each slice must have length N.
    pub fn knots(&self, t: f64, x: &mut [f64], y: &mut [f64]) {
        let t = self.reduce(t);
        x[0] = 0.0;
        y[0] = self.wave.y(0.0, t);
        self.for_each_chord(t, |j, _, _, x1, y1| {
            x[j] = x1;
            y[j] = y1;
        });
    }

    /// Tail link angles relative to the head in rad: `out[i] = theta_i - theta_{N-1}`
    /// for i = 0..N-2 (0-based robot link index) at time t (s); `out` has length N-1.
    /// Each value lies in (-pi/2, pi/2).
    pub fn relative_angles(&self, t: f64, out: &mut [f64]) {
        let t = self.reduce(t);
        self.relative_angles_reduced(t, out);
    }

    fn relative_angles_reduced(&self, t: f64, out: &mut [f64]) {
        let nm1 = self.tail.len();
        self.for_each_chord(t, |j, x0, y0, x1, y1| {
            out[nm1 - j] = (y1 - y0).atan2(x1 - x0);
        });
    }

    /// Reduces t to [0, period): the wave is exactly periodic, and this keeps
    /// the finite-difference steps accurate at large t.
    #[inline]
    fn reduce(&self, t: f64) -> f64 {
        super::wrap_period(t, self.wave.period())
    }

    /// Analytic relative angles and their first two time derivatives for the
    /// projection method (each slice length N-1, robot order).
    fn projection_derivatives(
        &self,
        t: f64,
        rel: &mut [f64],
        rel_d: &mut [f64],
        rel_dd: &mut [f64],
    ) {
        let (sw, cw) = libm::sincos(self.wave.omega() * t);
        self.projection_at(sw, cw, rel, rel_d, rel_dd);
    }

    /// [`WaveformReference::projection_derivatives`] given the sine and
    /// cosine of omega t (shared by the two waves of a blend).
    fn projection_at(
        &self,
        sw: f64,
        cw: f64,
        rel: &mut [f64],
        rel_d: &mut [f64],
        rel_dd: &mut [f64],
    ) {
        let nm1 = self.tail.len();
        // y = c_t x + E sin p, p = k x - omega t: with (s, c) = sin_cos(omega t),
        // sin p = sin(kx) c - cos(kx) s and cos p = cos(kx) c + sin(kx) s, so
        // y_t = -omega E cos p and y_tt = -omega^2 E sin p need no further trig.
        let omega = self.wave.omega();
        let at = |k: &Knot| {
            let sp = k.sin_kx * cw - k.cos_kx * sw;
            let cp = k.cos_kx * cw + k.sin_kx * sw;
            (
                k.tilt + k.amp * sp,
                -omega * k.amp * cp,
                -omega * omega * k.amp * sp,
            )
        };
        let mut x0 = 0.0;
        let (mut y0, mut yt0, mut ytt0) = at(&self.knots[0]);
        for j in 1..self.x_proj.len() {
            let x1 = self.x_proj[j];
            let (y1, yt1, ytt1) = at(&self.knots[j]);
            let i = nm1 - j;
            (rel[i], rel_d[i], rel_dd[i]) = chord_slope(x1 - x0, y1 - y0, yt1 - yt0, ytt1 - ytt0);
            x0 = x1;
            y0 = y1;
            yt0 = yt1;
            ytt0 = ytt1;
        }
        // The angles from the slopes in a loop of their own (no spills around the calls).
        for r in rel.iter_mut() {
            *r = libm::atan(*r);
        }
    }

    /// True if `other` discretizes the same wave by projection on the same
    /// knots, up to alpha_w and phi_t (so the two can share the phase's trig).
    fn shares_projection_knots(&self, other: &WaveformReference) -> bool {
        let (a, b) = (&self.wave, &other.wave);
        self.method == Discretization::Projection
            && other.method == Discretization::Projection
            && self.table.is_none()
            && other.table.is_none()
            && a.omega() == b.omega()
            && a.period() == b.period()
            && a.wavenumber() == b.wavenumber()
            && a.tilt() == b.tilt()
            && self.x_proj == other.x_proj
    }

    /// [`JointReference::eval`] of `self` into `out` and of `other` into
    /// `other_out` (each `[alpha, alpha_dot, alpha_ddot]`) at the same time
    /// `t`: one sine and cosine of the phase when both project the same wave
    /// onto the same knots at different alpha_w (the two ends of a command
    /// ramp's blend), else two evaluations. Allocation-free.
    pub fn eval_pair(
        &self,
        other: &WaveformReference,
        t: f64,
        out: [&mut [f64]; 3],
        other_out: [&mut [f64]; 3],
    ) {
        let [a, ad, add] = out;
        let [b, bd, bdd] = other_out;
        if !self.shares_projection_knots(other) {
            self.eval(t, a, ad, add);
            other.eval(t, b, bd, bdd);
            return;
        }
        let (sw, cw) = libm::sincos(self.wave.omega() * self.reduce(t));
        self.projection_at(sw, cw, a, ad, add);
        other.projection_at(sw, cw, b, bd, bdd);
        for (v, offset) in [(a, self.phi_t), (ad, 0.0), (add, 0.0)] {
            rel_to_joints(v, offset);
        }
        for (v, offset) in [(b, other.phi_t), (bd, 0.0), (bdd, 0.0)] {
            rel_to_joints(v, offset);
        }
    }

    /// Analytic relative angles and their first two time derivatives for the
    /// fitting method (each slice length N-1, robot order).
    ///
    /// Knot j (x_j, y_j = y_w(x_j, t)) is fixed by the chord constraint
    /// g_j = d^2 + e^2 - l_j^2 = 0 with d = x_j - x_{j-1}, e = y_j - y_{j-1};
    /// x_0 = 0 is fixed. Along the knot, y_j' = y_x x_j' + y_t and
    /// y_j'' = y_x x_j'' + c_j with c_j = y_xx x_j'^2 + 2 y_xt x_j' + y_tt
    /// (partials at (x_j, t)). Differentiating g_j once and twice in t:
    ///
    /// * d d' + e e' = 0  =>  x_j' (d + e y_x) = d x_{j-1}' - e (y_t - y_{j-1}'),
    /// * d'^2 + e'^2 + d d'' + e e'' = 0  =>
    ///   x_j'' (d + e y_x) = d x_{j-1}'' - e (c_j - y_{j-1}'') - d'^2 - e'^2,
    ///
    /// solved from the head outward. d + e y_x = g_j'(x_j) / 2 is the Newton
    /// derivative, > 0 at the simple root the fit selects (it vanishes only at
    /// a tangential crossing, where the fitted shape jumps). Then with
    /// r^2 = d^2 + e^2, phi_j = atan2(e, d), phi_j' = (d e' - e d') / r^2 and
    /// phi_j'' = (d e'' - e d'') / r^2 - 2 (d e' - e d') (d d' + e e') / r^4.
    /// The wave's partials are only needed at x_j > 0, so the fractional
    /// shape's singular slope at the head (x = 0) never enters: there only
    /// y_t and y_tt are used, and x_0' = x_0'' = 0.
    fn fitting_derivatives(&self, t: f64, rel: &mut [f64], rel_d: &mut [f64], rel_dd: &mut [f64]) {
        let w = &self.wave;
        let nm1 = self.tail.len();
        let (mut x0, mut xd0, mut xdd0) = (0.0, 0.0, 0.0);
        let mut y0 = w.y(0.0, t);
        let mut yd0 = w.dy_dt(0.0, t);
        let mut ydd0 = w.d2y_dt2(0.0, t);
        for (jm1, (&l, &n_scan)) in self.tail.iter().zip(&self.scan).enumerate() {
            let x1 = fit_chord(w, t, x0, y0, l, n_scan);
            let jet = w.jet(x1, t);
            let y1 = jet.y;
            let d = x1 - x0;
            let e = y1 - y0;
            let den = d + e * jet.y_x;
            let xd1 = (d * xd0 - e * (jet.y_t - yd0)) / den;
            let yd1 = jet.y_x * xd1 + jet.y_t;
            let (dd, ed) = (xd1 - xd0, yd1 - yd0);
            let c = jet.y_xx * xd1 * xd1 + 2.0 * jet.y_xt * xd1 + jet.y_tt;
            let xdd1 = (d * xdd0 - e * (c - ydd0) - dd * dd - ed * ed) / den;
            let ydd1 = jet.y_x * xdd1 + c;
            let (ddd, edd) = (xdd1 - xdd0, ydd1 - ydd0);
            let r2 = d * d + e * e;
            let cross = d * ed - e * dd;
            let i = nm1 - (jm1 + 1);
            rel[i] = e.atan2(d);
            rel_d[i] = cross / r2;
            rel_dd[i] = (d * edd - e * ddd) / r2 - 2.0 * cross * (d * dd + e * ed) / (r2 * r2);
            (x0, xd0, xdd0) = (x1, xd1, xdd1);
            (y0, yd0, ydd0) = (y1, yd1, ydd1);
        }
    }

    /// Relative angles and their time derivatives by 5-point central finite
    /// differences with step h = FD_STEP_FRACTION * period: the engine's former
    /// fitting path, kept as the test oracle of `fitting_derivatives`.
    ///
    /// Trade-off: the truncation error of both stencils is O((omega h)^4 / 30)
    /// per harmonic omega; with h = 1e-4 period it is ~5e-15 relative on the
    /// fundamental and stays below ~1e-9 for the strongly non-sinusoidal angles of
    /// large-amplitude fitted waves (harmonics up to ~10x the beat frequency).
    /// Round-off (the fitted angles are accurate to a few ulps) grows as
    /// eps / h for the first and ~5 eps / h^2 for the second derivative:
    /// ~1e-12 rad/s and ~1e-7 rad/s^2 for T = 2 s. A larger step (1e-3 period)
    /// lowers the round-off but its truncation error reaches ~1e-5 relative at
    /// large amplitudes; a smaller one (1e-5) makes alpha_ddot noisy (~1e-5).
    #[cfg(test)]
    fn fd_derivatives(&self, t: f64, rel: &mut [f64], rel_d: &mut [f64], rel_dd: &mut [f64]) {
        let h = FD_STEP_FRACTION * self.wave.period();
        let wd = 1.0 / (12.0 * h);
        let wdd = 1.0 / (12.0 * h * h);
        rel_d.fill(0.0);
        rel_dd.fill(0.0);
        // (offset in steps, first-derivative weight, second-derivative weight)
        for (s, cd, cdd) in [
            (-2.0, 1.0, -1.0),
            (-1.0, -8.0, 16.0),
            (1.0, 8.0, 16.0),
            (2.0, -1.0, -1.0),
        ] {
            self.relative_angles_reduced(t + s * h, rel);
            for ((d, dd), &r) in rel_d.iter_mut().zip(rel_dd.iter_mut()).zip(rel.iter()) {
                *d += cd * wd * r;
                *dd += cdd * wdd * r;
            }
        }
        self.relative_angles_reduced(t, rel);
        for (dd, &r) in rel_dd.iter_mut().zip(rel.iter()) {
            *dd -= 30.0 * wdd * r;
        }
    }
}

/// The angle phi = atan2(e, d) of a chord with constant run d > 0 and rise e
/// (rates e', e''), as its slope tan phi = e / d (the caller takes the
/// atan: with d > 0, atan2(e, d) = atan(e / d), about half the cost), and its
/// first two time derivatives: phi' = d e' / r^2, phi'' = d e'' / r^2 -
/// 2 d e e'^2 / r^4 with r^2 = d^2 + e^2.
#[inline]
fn chord_slope(d: f64, e: f64, ed: f64, edd: f64) -> (f64, f64, f64) {
    let inv_r2 = 1.0 / (d * d + e * e);
    (
        e / d,
        d * ed * inv_r2,
        d * inv_r2 * (edd - 2.0 * e * ed * ed * inv_r2),
    )
}

/// Converts relative angles rel_i (i = 0..N-2, rel_{N-1} = 0) in place into
/// joint quantities v_k = rel_{k+1} - rel_k, plus `offset` on the last joint.
#[inline]
fn rel_to_joints(v: &mut [f64], offset: f64) {
    let n = v.len();
    for k in 0..n - 1 {
        v[k] = v[k + 1] - v[k];
    }
    v[n - 1] = offset - v[n - 1];
}

/// Finds the first x in (x0, x0 + l] where the chord from (x0, y0) to
/// (x, y_w(x, t)) has length l: scan `n_scan` equal sub-intervals for the first
/// sign change of g(x) = (x - x0)^2 + (y_w(x) - y0)^2 - l^2 (g(x0) = -l^2 < 0
/// and g(x0 + l) >= 0 always), then safeguarded Newton (bisection fallback) to
/// ~1 ulp. A pair of roots closer than the scan spacing can be missed.
fn fit_chord(w: &Wave, t: f64, x0: f64, y0: f64, l: f64, n_scan: usize) -> f64 {
    // Bracket [a, b] with g(a) < 0 <= g(b). The scan points are equally spaced,
    // so the phase advances by k l / n_scan per point and its sine follows by
    // rotation (two trig calls per link instead of one per point).
    let mut a = x0;
    let mut b = x0 + l;
    let (mut ga, mut gb) = (-l * l, f64::NAN);
    let step = l / n_scan as f64;
    let (sd, cd) = (w.wavenumber() * step).sin_cos();
    let (mut s, mut c) = w.phase(x0 + step, t).sin_cos();
    for i in 1..=n_scan {
        let xi = if i == n_scan {
            x0 + l
        } else {
            x0 + l * (i as f64) / (n_scan as f64)
        };
        let dx = xi - x0;
        let dy = w.y_with_sine(xi, s) - y0;
        let gi = dx * dx + dy * dy - l * l;
        if gi >= 0.0 {
            if gi == 0.0 {
                return xi;
            }
            b = xi;
            gb = gi;
            break;
        }
        a = xi;
        ga = gi;
        (s, c) = (s * cd + c * sd, c * cd - s * sd);
    }
    // Start from the secant point of the bracket (the midpoint if degenerate).
    let secant = a - ga * (b - a) / (gb - ga);
    let mut x = if secant > a && secant < b {
        secant
    } else {
        0.5 * (a + b)
    };
    let mut dx_old = b - a;
    for _ in 0..FIT_MAX_ITER {
        let ddx = x - x0;
        let dy = w.y(x, t) - y0;
        let gx = ddx * ddx + dy * dy - l * l;
        if gx == 0.0 {
            return x;
        }
        if gx < 0.0 {
            a = x;
        } else {
            b = x;
        }
        let dg = 2.0 * (ddx + dy * w.dy_dx(x, t));
        let newton = x - gx / dg;
        let step_ok = newton.is_finite()
            && newton > a
            && newton < b
            && (2.0 * gx).abs() <= (dx_old * dg).abs();
        let xn = if step_ok { newton } else { 0.5 * (a + b) };
        dx_old = (xn - x).abs();
        x = xn;
        let tol = 2.0 * f64::EPSILON * x.abs().max(l);
        if dx_old <= tol || b - a <= tol {
            break;
        }
    }
    x
}

impl JointReference for WaveformReference {
    fn n_joints(&self) -> usize {
        self.tail.len()
    }

    fn period(&self) -> f64 {
        self.wave.period()
    }

    /// Joint angles alpha_k (rad), rates (rad/s) and accelerations (rad/s^2)
    /// at time t (s); each slice has length N-1. Allocation-free.
    fn eval(&self, t: f64, alpha: &mut [f64], alpha_dot: &mut [f64], alpha_ddot: &mut [f64]) {
        let t = self.reduce(t);
        match (&self.table, self.method) {
            (Some(table), _) if super::fit_table::covers(table, self.wave.alpha_w()) => {
                let omega = self.wave.omega();
                table.eval(&self.coef, omega, t, alpha, alpha_dot, alpha_ddot);
            }
            (_, Discretization::Projection) => {
                self.projection_derivatives(t, alpha, alpha_dot, alpha_ddot)
            }
            (_, Discretization::Fitting) => {
                self.fitting_derivatives(t, alpha, alpha_dot, alpha_ddot)
            }
        }
        rel_to_joints(alpha, self.phi_t);
        rel_to_joints(alpha_dot, 0.0);
        rel_to_joints(alpha_ddot, 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::waveform::WaveShape;

    const N: usize = 7; // the 6-link robot of Table 5.1 plus the head

    fn lengths() -> Vec<f64> {
        // Unequal lengths to check the ordering (index 0 = tail tip, N-1 = head).
        vec![0.08, 0.09, 0.1, 0.11, 0.1, 0.12, 0.05]
    }

    fn make(shape: WaveShape, method: Discretization, amplitude: f64) -> WaveformReference {
        let p = WaveParams {
            shape,
            amplitude,
            discretization: method,
            alpha_w: 0.3,
            ..Default::default()
        };
        WaveformReference::new(&p, &lengths()).unwrap()
    }

    /// Independent wave formula for the tests (harmonic/linear only).
    fn y_indep(shape: WaveShape, a: f64, x: f64, t: f64) -> f64 {
        let k = 2.0 * std::f64::consts::PI / 0.6;
        let env = match shape {
            WaveShape::Harmonic => a,
            WaveShape::Linear => a * x / 0.6,
            _ => unreachable!(),
        };
        env * (k * (x - 0.3 * t)).sin()
    }

    #[test]
    fn projection_reproduces_atan2_of_rise() {
        let ls = lengths();
        for shape in [WaveShape::Harmonic, WaveShape::Linear] {
            let r = make(shape, Discretization::Projection, 0.094);
            let mut rel = vec![0.0; N - 1];
            let mut xs = vec![0.0; N];
            let mut ys = vec![0.0; N];
            for &t in &[0.0, 0.33, 1.21] {
                r.relative_angles(t, &mut rel);
                r.knots(t, &mut xs, &mut ys);
                let mut x0 = 0.0;
                for j in 1..N {
                    let l = ls[N - 1 - j];
                    let x1 = x0 + l;
                    assert!((xs[j] - xs[j - 1] - l).abs() < 1e-15);
                    let rise = y_indep(shape, 0.094, x1, t) - y_indep(shape, 0.094, x0, t);
                    let expect = rise.atan2(l);
                    assert!((rel[N - 1 - j] - expect).abs() < 1e-13, "{shape:?} j={j}");
                    x0 = x1;
                }
            }
        }
    }

    #[test]
    fn fitting_chords_have_link_length_and_lie_on_wave() {
        let ls = lengths();
        for shape in [
            WaveShape::Harmonic,
            WaveShape::Linear,
            WaveShape::Quadratic,
            WaveShape::Fractional,
        ] {
            // Table 4.1 amplitude and a large one (steep wave).
            for amp in [0.094, 0.3] {
                let r = make(shape, Discretization::Fitting, amp);
                let w = r.wave().clone();
                let mut xs = vec![0.0; N];
                let mut ys = vec![0.0; N];
                let mut rel = vec![0.0; N - 1];
                for i in 0..40 {
                    let t = 2.0 * i as f64 / 40.0;
                    r.knots(t, &mut xs, &mut ys);
                    r.relative_angles(t, &mut rel);
                    for j in 1..N {
                        let l = ls[N - 1 - j];
                        let dx = xs[j] - xs[j - 1];
                        let dy = ys[j] - ys[j - 1];
                        assert!(dx > 0.0);
                        assert!(((dx * dx + dy * dy).sqrt() - l).abs() < 1e-10);
                        assert!((ys[j] - w.y(xs[j], t)).abs() < 1e-15);
                        assert!((rel[N - 1 - j] - dy.atan2(dx)).abs() < 1e-14);
                    }
                }
            }
        }
    }

    #[test]
    fn fitting_takes_first_root_for_non_monotone_chord() {
        // A very steep short wave (lambda = 0.1 m, amplitude 0.2 m) on 0.1 m links:
        // the chord length from a knot is not monotone in x.
        let p = WaveParams {
            amplitude: 0.2,
            wavelength: 0.1,
            discretization: Discretization::Fitting,
            ..Default::default()
        };
        let ls = vec![0.1; 4];
        let r = WaveformReference::new(&p, &ls).unwrap();
        let w = r.wave().clone();
        let mut xs = vec![0.0; 4];
        let mut ys = vec![0.0; 4];
        for i in 0..50 {
            let t = 2.0 * i as f64 / 50.0;
            r.knots(t, &mut xs, &mut ys);
            for j in 1..4 {
                let chord =
                    |x: f64| ((x - xs[j - 1]).powi(2) + (w.y(x, t) - ys[j - 1]).powi(2)).sqrt();
                assert!((chord(xs[j]) - 0.1).abs() < 1e-10);
                // No earlier crossing on a fine grid.
                for m in 1..2000 {
                    let x = xs[j - 1] + (xs[j] - xs[j - 1]) * m as f64 / 2000.0;
                    assert!(chord(x) < 0.1 + 1e-9, "t={t} j={j}");
                }
            }
        }
    }

    #[test]
    fn small_amplitude_methods_agree_to_second_order() {
        let mut rp = vec![0.0; N - 1];
        let mut rf = vec![0.0; N - 1];
        let mut errs = Vec::new();
        for amp in [1e-3, 5e-4] {
            let p = make(WaveShape::Harmonic, Discretization::Projection, amp);
            let f = make(WaveShape::Harmonic, Discretization::Fitting, amp);
            let mut e: f64 = 0.0;
            for i in 0..20 {
                let t = 0.1 * i as f64;
                p.relative_angles(t, &mut rp);
                f.relative_angles(t, &mut rf);
                for (a, b) in rp.iter().zip(&rf) {
                    e = e.max((a - b).abs());
                }
            }
            // Angles are O(k amp) ~ 1e-2; the difference must be O(amp^2).
            assert!(e < 20.0 * amp * amp, "amp={amp} err={e}");
            errs.push(e);
        }
        // Halving the amplitude shrinks the gap by >= ~4x (second order or better).
        assert!(errs[1] < 0.3 * errs[0], "{errs:?}");
    }

    #[test]
    fn joint_angles_sum_to_relative_angles_and_phi_t_only_on_last_joint() {
        for method in [Discretization::Projection, Discretization::Fitting] {
            let mut r = make(WaveShape::Quadratic, method, 0.094);
            let (mut a, mut ad, mut add) = (vec![0.0; N - 1], vec![0.0; N - 1], vec![0.0; N - 1]);
            let mut rel = vec![0.0; N - 1];
            let t = 0.77;
            r.eval(t, &mut a, &mut ad, &mut add);
            r.relative_angles(t, &mut rel);
            for i in 0..N - 1 {
                let s: f64 = a[i..].iter().sum();
                assert!((rel[i] + s).abs() < 1e-14);
            }
            let a0 = a.clone();
            r.set_phi_t(0.1);
            assert_eq!(r.phi_t(), 0.1);
            r.eval(t, &mut a, &mut ad, &mut add);
            for k in 0..N - 2 {
                assert_eq!(a[k], a0[k]);
            }
            assert!((a[N - 2] - a0[N - 2] - 0.1).abs() < 1e-15);
            r.set_phi_t(10.0);
            assert_eq!(r.phi_t(), FRAC_PI_2);
        }
    }

    #[test]
    fn reference_is_periodic() {
        for method in [Discretization::Projection, Discretization::Fitting] {
            let r = make(WaveShape::Fractional, method, 0.094);
            let tp = r.period();
            assert_eq!(tp, 2.0);
            let mut b1 = [vec![0.0; N - 1], vec![0.0; N - 1], vec![0.0; N - 1]];
            let mut b2 = b1.clone();
            for &t in &[0.0, 0.4, 1.9, 13.3] {
                let [a, ad, add] = &mut b1;
                r.eval(t, a, ad, add);
                let [c, cd, cdd] = &mut b2;
                r.eval(t + tp, c, cd, cdd);
                // alpha and alpha_dot to round-off; alpha_ddot of the fitting method is a
                // finite difference with ~1e-7 rad/s^2 round-off noise.
                for (q, tol) in [(0, 1e-12), (1, 1e-9), (2, 1e-6)] {
                    for k in 0..N - 1 {
                        let (u, v) = (b1[q][k], b2[q][k]);
                        assert!((u - v).abs() < tol, "{method:?} q={q} t={t} {u} {v}");
                    }
                }
            }
        }
    }

    #[test]
    fn wave_travels_toward_the_tail_in_the_link_angles() {
        // Equal links, small harmonic wave: link angle phi_j(t) ~ A k cos(k(x_mid_j - V_p t)),
        // so link j+1 at t + l / V_p equals link j at t.
        let p = WaveParams {
            amplitude: 1e-4,
            discretization: Discretization::Projection,
            ..Default::default()
        };
        let r = WaveformReference::new(&p, &[0.1; 5]).unwrap();
        let mut r1 = [0.0; 4];
        let mut r2 = [0.0; 4];
        let dt = 0.1 / 0.3;
        let t = 0.25;
        r.relative_angles(t, &mut r1);
        r.relative_angles(t + dt, &mut r2);
        // Robot index 3 is the head-adjacent link (j = 1), index 2 is j = 2.
        for j in 1..4 {
            assert!((r1[4 - j] - r2[4 - j - 1]).abs() < 1e-12);
        }
        // And it is not the same one period-fraction earlier (i.e. not a backward wave).
        r.relative_angles(t - dt, &mut r2);
        assert!((r1[3] - r2[2]).abs() > 1e-5);
    }

    fn check_derivatives(r: &WaveformReference, tol_d: f64, tol_dd: f64) {
        let n = r.n_joints();
        let (mut a, mut ad, mut add) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut b, mut bd, mut bdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let h = 1e-4;
        let mut fp = vec![vec![0.0; n]; 5];
        for i in 0..15 {
            let t = 0.13 * i as f64;
            r.eval(t, &mut a, &mut ad, &mut add);
            // Independent 5-point differences of eval's alpha at a different step
            // (and 5-point of the returned alpha_dot for the second derivative).
            for (m, s) in [-2.0, -1.0, 0.0, 1.0, 2.0].iter().enumerate() {
                r.eval(t + s * h, &mut b, &mut bd, &mut bdd);
                fp[m].copy_from_slice(&b);
            }
            let (mut dmax, mut ddmax) = (1e-30f64, 1e-30f64);
            for k in 0..n {
                let fd = (fp[0][k] - 8.0 * fp[1][k] + 8.0 * fp[3][k] - fp[4][k]) / (12.0 * h);
                dmax = dmax.max(ad[k].abs());
                ddmax = ddmax.max(add[k].abs());
                assert!(
                    (ad[k] - fd).abs() < tol_d * (1.0 + ad[k].abs()),
                    "dot k={k} t={t}"
                );
            }
            for k in 0..n {
                let mut g = [0.0; 5];
                for (m, s) in [-2.0, -1.0, 0.0, 1.0, 2.0].iter().enumerate() {
                    r.eval(t + s * h, &mut b, &mut bd, &mut bdd);
                    g[m] = bd[k];
                }
                let fdd = (g[0] - 8.0 * g[1] + 8.0 * g[3] - g[4]) / (12.0 * h);
                assert!(
                    (add[k] - fdd).abs() < tol_dd * (1.0 + add[k].abs()),
                    "ddot k={k} t={t}"
                );
            }
            assert!(dmax > 1e-3 && ddmax > 1e-3);
        }
    }

    #[test]
    fn derivatives_match_finite_differences_projection() {
        for shape in [WaveShape::Harmonic, WaveShape::Fractional] {
            for amp in [0.094, 0.3] {
                let r = make(shape, Discretization::Projection, amp);
                check_derivatives(&r, 1e-9, 1e-8);
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences_fitting() {
        for shape in [
            WaveShape::Harmonic,
            WaveShape::Quadratic,
            WaveShape::Fractional,
        ] {
            for amp in [0.094, 0.2] {
                let r = make(shape, Discretization::Fitting, amp);
                check_derivatives(&r, 1e-7, 1e-6);
            }
        }
    }

    /// Times for the oracle tests: edges of the period (0, just after 0, just
    /// before T, T itself, negative and large t) plus pseudo-random ones.
    fn oracle_times(period: f64) -> Vec<f64> {
        let mut ts = vec![
            0.0,
            1e-12,
            period * (1.0 - 1e-12),
            period,
            -0.3 * period,
            1e4 * period + 0.123,
        ];
        let mut u: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..40 {
            u = u
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ts.push(period * (u >> 11) as f64 / (1u64 << 53) as f64);
        }
        ts
    }

    #[test]
    fn fitting_analytic_derivatives_match_the_finite_difference_oracle() {
        // Every shape (fractional at alpha_w = 0, 0.3, 0.5, 1), Table 4.1 and large
        // amplitudes, a tilted wave, a short-wavelength wave.
        let mut cases = Vec::new();
        for shape in [WaveShape::Harmonic, WaveShape::Linear, WaveShape::Quadratic] {
            cases.push((shape, 0.5, 0.094, 0.0, 0.6));
        }
        for a in [0.0, 0.3, 0.5, 1.0] {
            cases.push((WaveShape::Fractional, a, 0.094, 0.0, 0.6));
        }
        cases.push((WaveShape::Harmonic, 0.5, 0.2, 0.0, 0.6));
        cases.push((WaveShape::Quadratic, 0.5, 0.2, 0.1, 0.6));
        cases.push((WaveShape::Fractional, 0.3, 0.2, -0.1, 0.6));
        cases.push((WaveShape::Linear, 0.5, 0.05, 0.0, 0.25));
        let (mut worst_d, mut worst_dd) = (0.0f64, 0.0f64);
        for (shape, alpha_w, amplitude, c_t, wavelength) in cases {
            let tol_d = if wavelength < 0.5 { 2e-8 } else { 1e-9 };
            let p = WaveParams {
                shape,
                amplitude,
                alpha_w,
                c_t,
                wavelength,
                discretization: Discretization::Fitting,
                ..Default::default()
            };
            let r = WaveformReference::new(&p, &lengths()).unwrap();
            let n = r.n_joints();
            let (mut a, mut ad, mut add) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut b, mut bd, mut bdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for t in oracle_times(r.period()) {
                let tr = r.reduce(t);
                r.fitting_derivatives(tr, &mut a, &mut ad, &mut add);
                r.fd_derivatives(tr, &mut b, &mut bd, &mut bdd);
                for k in 0..n {
                    // The angle is the same root solve: identical bits.
                    assert_eq!(a[k].to_bits(), b[k].to_bits(), "{shape:?} t={t}");
                    let ed = (ad[k] - bd[k]).abs() / (1.0 + ad[k].abs());
                    let edd = (add[k] - bdd[k]).abs() / (1.0 + add[k].abs());
                    worst_d = worst_d.max(ed);
                    worst_dd = worst_dd.max(edd);
                    // The oracle's own error: ~1e-12 (rates), ~1e-7 (accelerations).
                    // The oracle's own error: ~1e-12 (rates), ~1e-7 (accelerations)
                    // from round-off, plus its truncation on steep short waves.
                    assert!(
                        ed < tol_d,
                        "{shape:?} a={alpha_w} t={t} k={k} {} {}",
                        ad[k],
                        bd[k]
                    );
                    assert!(
                        edd < 1e-6,
                        "{shape:?} a={alpha_w} t={t} k={k} {} {}",
                        add[k],
                        bdd[k]
                    );
                }
            }
        }
        // Where the oracle and the analytic rates differ most (the steep short
        // wave), the gap is the oracle's O(h^4) truncation: it shrinks ~16x per
        // halving of the step toward the analytic value.
        let p = WaveParams {
            shape: WaveShape::Linear,
            amplitude: 0.05,
            wavelength: 0.25,
            ..Default::default()
        };
        let r = WaveformReference::new(&p, &lengths()).unwrap();
        let n = r.n_joints();
        let t = 0.8168978314327933;
        let (mut a, mut ad, mut add) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        r.fitting_derivatives(t, &mut a, &mut ad, &mut add);
        let gap = |h: f64| {
            let mut f = vec![vec![0.0; n]; 5];
            for (m, s) in [-2.0, -1.0, 0.0, 1.0, 2.0].iter().enumerate() {
                r.relative_angles_reduced(t + s * h, &mut f[m]);
            }
            ((f[0][0] - 8.0 * f[1][0] + 8.0 * f[3][0] - f[4][0]) / (12.0 * h) - ad[0]).abs()
        };
        let (g1, g2) = (gap(2e-4), gap(1e-4));
        assert!(g1 > 1e-9 && g2 < g1 / 10.0, "{g1:e} {g2:e}");
        println!("analytic vs FD oracle: rates {worst_d:.2e}, accelerations {worst_dd:.2e}");
    }

    #[test]
    fn projection_and_fitting_derivative_paths_agree_via_fd() {
        // The projection reference's analytic derivatives vs the FD path applied to it.
        let r = make(WaveShape::Linear, Discretization::Projection, 0.094);
        let n = r.n_joints();
        let (mut a, mut ad, mut add) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut b, mut bd, mut bdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let t = 0.61;
        r.projection_derivatives(t, &mut a, &mut ad, &mut add);
        r.fd_derivatives(t, &mut b, &mut bd, &mut bdd);
        for k in 0..n {
            assert!((a[k] - b[k]).abs() < 1e-15);
            assert!((ad[k] - bd[k]).abs() < 1e-8);
            assert!((add[k] - bdd[k]).abs() < 1e-7);
        }
    }

    #[test]
    fn rejects_bad_links() {
        let p = WaveParams::default();
        assert!(matches!(
            WaveformReference::new(&p, &[0.1]),
            Err(Error::InvalidConfig { .. })
        ));
        match WaveformReference::new(&p, &[0.1, -0.1, 0.1]) {
            Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "link_lengths[1]"),
            other => panic!("{other:?}"),
        }
        let bad = WaveParams {
            frequency: 0.0,
            ..Default::default()
        };
        match WaveformReference::new(&bad, &[0.1, 0.1]) {
            Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "wave.frequency"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn set_alpha_w_changes_fractional_wave() {
        let mut r = make(WaveShape::Fractional, Discretization::Fitting, 0.094);
        let mut r1 = vec![0.0; N - 1];
        let mut r2 = vec![0.0; N - 1];
        r.relative_angles(0.3, &mut r1);
        r.set_alpha_w(0.9);
        assert_eq!(r.alpha_w(), 0.9);
        r.relative_angles(0.3, &mut r2);
        assert!(r1.iter().zip(&r2).any(|(a, b)| (a - b).abs() > 1e-3));
    }

    #[test]
    fn tabulated_fitting_matches_the_exact_fit() {
        // Table 4.1 waves on the 6-link robot and on unequal links: angles,
        // rates and accelerations of the table against the exact chord fit
        // with its implicit derivatives, at phases and alpha_w off the grid.
        for (shape, ls) in [
            (WaveShape::Fractional, vec![0.1; 7]),
            (WaveShape::Fractional, lengths()),
            (WaveShape::Harmonic, lengths()),
            (WaveShape::Quadratic, vec![0.1; 7]),
        ] {
            let p = WaveParams {
                shape,
                discretization: Discretization::Fitting,
                ..Default::default()
            };
            let mut exact = WaveformReference::new(&p, &ls).unwrap();
            let mut tab = exact.clone().tabulated();
            assert!(tab.is_tabulated(), "{shape:?}");
            let nj = ls.len() - 1;
            let mut e = [vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]];
            let mut g = [vec![0.0; nj], vec![0.0; nj], vec![0.0; nj]];
            let mut worst = [0.0f64; 3];
            for a in [0.0, 0.13, 0.2, 0.5, 0.77, 1.0] {
                exact.set_alpha_w(a);
                tab.set_alpha_w(a);
                for k in 0..23 {
                    let t = 0.087 * k as f64 + 0.013;
                    let [ea, ed, edd] = &mut e;
                    exact.eval(t, ea, ed, edd);
                    let [ga, gd, gdd] = &mut g;
                    tab.eval(t, ga, gd, gdd);
                    for q in 0..3 {
                        for (x, y) in e[q].iter().zip(&g[q]) {
                            worst[q] = worst[q].max((x - y).abs());
                        }
                    }
                }
            }
            // Rates and accelerations scale with omega = pi and omega^2 per harmonic.
            assert!(worst[0] < 1e-8, "{shape:?} angles {worst:?}");
            assert!(worst[1] < 1e-6, "{shape:?} rates {worst:?}");
            assert!(worst[2] < 1e-4, "{shape:?} accelerations {worst:?}");
        }
    }

    #[test]
    fn tabulated_projection_is_unchanged() {
        let r = make(WaveShape::Fractional, Discretization::Projection, 0.094);
        let t = r.clone().tabulated();
        assert!(!t.is_tabulated());
    }
}
