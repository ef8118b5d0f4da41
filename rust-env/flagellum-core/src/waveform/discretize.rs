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
        serialize_with = "crate::shared_table::serialize_opt",
        deserialize_with = "crate::shared_table::deserialize_opt"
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
mod tests;
