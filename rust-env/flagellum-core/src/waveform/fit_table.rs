//! The fitting discretization [4.16] tabulated over one beat: the thesis's
//! offline `Theta[N_u][T]` table, made exact to ~1e-10 rad and continuous in
//! the fractional order alpha_w.
//!
//! The fitted link angles relative to the head, rel_i(t; alpha_w), are periodic
//! in t (the wave is y_w = c_t x + E(x; alpha_w) sin(k x - omega t)) and smooth
//! in both arguments wherever the chord fit is (no tangential crossing).
//! So each is stored as a truncated Fourier series in the beat phase
//! theta = omega t,
//!
//! ```text
//! rel_i(t) = a_i0 + sum_{k=1..K} (a_ik cos k theta + b_ik sin k theta),
//! ```
//!
//! whose coefficients are themselves Chebyshev series in alpha_w on
//! [ALPHA_MIN, 1] = [0.2, 1] (17 nodes; one node for the classical shapes,
//! which have no alpha_w), plus the exact coefficients at alpha_w = 0, where
//! the fractional wave jumps to the harmonic one. Between 0 and ALPHA_MIN the
//! shape steepens too fast with alpha_w for the series and the exact fit is used.
//! Setting alpha_w (once per gait command) sums the Chebyshev series into the
//! Fourier coefficients; an evaluation is one `sin_cos` and a recurrence over
//! the K harmonics, with the rates and accelerations analytic (k omega,
//! (k omega)^2 factors). The exact fit costs ~10 scan points and 2-4 Newton
//! steps per link and evaluation; the table costs about as much as the
//! projection method.
//!
//! The table is built from exact fits on a grid (P = 128 phases per node) and
//! checked against exact fits at off-grid points (phases and alpha_w between
//! the nodes) before it is used: if the angles differ by more than
//! [`TABLE_TOLERANCE`] (a wave so steep that the fit jumps, say), no table is
//! built and the exact fit is used.

use std::f64::consts::PI;

use super::WaveformReference;

/// Phase samples per beat and node (the DFT length; harmonics up to P/2 - 1).
const PHASES: usize = 128;
/// Chebyshev nodes in alpha_w for the fractional shape.
const ALPHA_NODES: usize = 17;
/// Smallest alpha_w of the Chebyshev range [ALPHA_MIN, 1]: below it the
/// fitted shape changes fast with alpha_w (the head's envelope c3 x^alpha_w
/// steepens into the jump at alpha_w = 0: 17 nodes reach 3e-9 rad on
/// [0.2, 1] but only 1e-5 on [0.05, 1]), and the exact fit is used instead.
pub(crate) const ALPHA_MIN: f64 = 0.2;
/// Harmonics whose largest coefficient is below this are dropped (rad).
const TRUNCATION: f64 = 1e-13;
/// Largest accepted difference between the table and the exact fit (rad),
/// over the check points; above it the exact fit is used.
pub(crate) const TABLE_TOLERANCE: f64 = 1e-8;

/// Fourier-Chebyshev table of the fitted relative angles (see the module docs).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct FitTable {
    /// Relative angles N-1 (robot order, index 0 the tail tip).
    n_rel: usize,
    /// Harmonics K kept.
    harmonics: usize,
    /// Chebyshev nodes M (1: no alpha_w dependence).
    nodes: usize,
    /// Chebyshev coefficients, `[(i * (2K + 1) + c) * M + m]`, c = 0 for a_i0,
    /// 2k - 1 for a_ik and 2k for b_ik.
    cheb: Vec<f64>,
    /// The Fourier coefficients at alpha_w = 0 exactly (fractional shape): the
    /// envelope c3 x^alpha_w is 0 at the head for every alpha_w > 0 but c0' at
    /// alpha_w = 0 (0^0 = 1), so the shape jumps there and the Chebyshev series
    /// (smooth on (0, 1]) gives the alpha_w -> 0+ limit.
    zero: Option<Vec<f64>>,
}

impl FitTable {
    /// Tabulates the exact fitting reference `exact` (its method must be
    /// fitting; its alpha_w is changed and restored). `fractional`: the shape
    /// depends on alpha_w. None if the table misses the exact fit by more than
    /// [`TABLE_TOLERANCE`] at the check points.
    pub(crate) fn build(exact: &mut WaveformReference, fractional: bool) -> Option<FitTable> {
        let n_rel = exact.n_links() - 1;
        let nodes = if fractional { ALPHA_NODES } else { 1 };
        let alpha0 = exact.alpha_w();
        let period = exact.wave().period();
        let kmax = PHASES / 2 - 1;
        let width = 2 * kmax + 1;
        // Fourier coefficients per node: [m][i][c].
        let extra = usize::from(fractional);
        let mut fourier = vec![0.0; (nodes + extra) * n_rel * width];
        let mut rel = vec![0.0; n_rel];
        let mut samples = vec![0.0; PHASES * n_rel];
        let trig: Vec<(f64, f64)> = (0..PHASES)
            .map(|j| (2.0 * PI * j as f64 / PHASES as f64).sin_cos())
            .collect();
        for m in 0..nodes + extra {
            exact.set_alpha_w(if m < nodes { node(m, nodes) } else { 0.0 });
            for p in 0..PHASES {
                // theta = omega t = 2 pi p / P.
                exact.relative_angles(period * p as f64 / PHASES as f64, &mut rel);
                samples[p * n_rel..(p + 1) * n_rel].copy_from_slice(&rel);
            }
            for i in 0..n_rel {
                let out = &mut fourier[(m * n_rel + i) * width..(m * n_rel + i + 1) * width];
                for p in 0..PHASES {
                    let v = samples[p * n_rel + i];
                    out[0] += v / PHASES as f64;
                    for k in 1..=kmax {
                        let (s, c) = trig[(k * p) % PHASES];
                        out[2 * k - 1] += 2.0 * v * c / PHASES as f64;
                        out[2 * k] += 2.0 * v * s / PHASES as f64;
                    }
                }
            }
        }
        let harmonics = (1..=kmax)
            .rev()
            .find(|&k| {
                fourier
                    .chunks_exact(width)
                    .any(|f| f[2 * k - 1].hypot(f[2 * k]) > TRUNCATION)
            })
            .unwrap_or(0);
        let kept = 2 * harmonics + 1;
        // Chebyshev transform over the nodes for every (i, c).
        let mut cheb = vec![0.0; n_rel * kept * nodes];
        for i in 0..n_rel {
            for c in 0..kept {
                for j in 0..nodes {
                    let mut s = 0.0;
                    for m in 0..nodes {
                        let f = fourier[(m * n_rel + i) * width + c];
                        s += f * (PI * j as f64 * (m as f64 + 0.5) / nodes as f64).cos();
                    }
                    let scale = if j == 0 { 1.0 } else { 2.0 };
                    cheb[(i * kept + c) * nodes + j] = scale * s / nodes as f64;
                }
            }
        }
        let zero = (extra == 1).then(|| {
            let mut z = vec![0.0; n_rel * kept];
            for i in 0..n_rel {
                let f = &fourier[(nodes * n_rel + i) * width..];
                z[i * kept..(i + 1) * kept].copy_from_slice(&f[..kept]);
            }
            z
        });
        let table = FitTable {
            n_rel,
            harmonics,
            nodes,
            cheb,
            zero,
        };
        let err = table.max_error(exact);
        if std::env::var_os("FLAGELLUM_DEBUG_TABLE").is_some() {
            eprintln!(
                "fit table: {} harmonics, {} nodes, max error {err:e}",
                harmonics, nodes
            );
        }
        let ok = err <= TABLE_TOLERANCE;
        exact.set_alpha_w(alpha0);
        ok.then_some(table)
    }

    /// Largest |table - exact fit| of the relative angles (rad) at off-grid
    /// phases and alpha_w values (changes `exact`'s alpha_w).
    pub(crate) fn max_error(&self, exact: &mut WaveformReference) -> f64 {
        let period = exact.wave().period();
        let mut coef = vec![0.0; self.coefficients_len()];
        let (mut rel, mut tab) = (vec![0.0; self.n_rel], vec![0.0; self.n_rel]);
        let (mut d, mut dd) = (vec![0.0; self.n_rel], vec![0.0; self.n_rel]);
        let alphas: &[f64] = if self.nodes > 1 {
            &[0.0, ALPHA_MIN, 0.213, 0.37, 0.5, 0.663, 0.94, 1.0]
        } else {
            &[0.5]
        };
        let mut worst: f64 = 0.0;
        let debug = std::env::var_os("FLAGELLUM_DEBUG_TABLE").is_some();
        for &a in alphas {
            let before = worst;
            exact.set_alpha_w(a);
            self.coefficients(a, &mut coef);
            for p in 0..37 {
                let t = period * (p as f64 + 0.31) / 37.0;
                exact.relative_angles(t, &mut rel);
                self.eval(&coef, 2.0 * PI / period, t, &mut tab, &mut d, &mut dd);
                for (x, y) in rel.iter().zip(&tab) {
                    worst = worst.max((x - y).abs());
                }
            }
            if debug {
                eprintln!("  alpha {a}: {worst:e} (before {before:e})");
            }
        }
        if worst.is_nan() { f64::INFINITY } else { worst }
    }

    /// Length of the Fourier coefficient vector of one alpha_w.
    pub(crate) fn coefficients_len(&self) -> usize {
        self.n_rel * (2 * self.harmonics + 1)
    }

    /// The Fourier coefficients at `alpha_w` in [0, 1] (Clenshaw sums of the
    /// Chebyshev series), `[i * (2K + 1) + c]`.
    pub(crate) fn coefficients(&self, alpha_w: f64, out: &mut [f64]) {
        if let (Some(z), true) = (&self.zero, alpha_w <= 0.0) {
            out.copy_from_slice(z);
            return;
        }
        let m = self.nodes;
        // Nodes x_m = cos(pi (m + 1/2) / M) map to alpha_w = (1 - x) / 2.
        let x = to_cheb(alpha_w.clamp(ALPHA_MIN, 1.0));
        for (o, c) in out.iter_mut().zip(self.cheb.chunks_exact(m)) {
            let (mut b1, mut b2) = (0.0, 0.0);
            for &cj in c[1..].iter().rev() {
                (b1, b2) = (2.0 * x * b1 - b2 + cj, b1);
            }
            *o = x * b1 - b2 + c[0];
        }
    }

    /// Relative angles and their first two time derivatives at time `t` from
    /// the Fourier coefficients `coef` (beat angular frequency `omega`).
    pub(crate) fn eval(
        &self,
        coef: &[f64],
        omega: f64,
        t: f64,
        rel: &mut [f64],
        rel_d: &mut [f64],
        rel_dd: &mut [f64],
    ) {
        let width = 2 * self.harmonics + 1;
        let (s1, c1) = (omega * t).sin_cos();
        for (i, f) in coef.chunks_exact(width).enumerate() {
            rel[i] = f[0];
            rel_d[i] = 0.0;
            rel_dd[i] = 0.0;
        }
        let (mut s, mut c) = (s1, c1);
        for k in 1..=self.harmonics {
            let kw = k as f64 * omega;
            for (i, f) in coef.chunks_exact(width).enumerate() {
                let (a, b) = (f[2 * k - 1], f[2 * k]);
                let even = a * c + b * s;
                rel[i] += even;
                rel_d[i] += kw * (b * c - a * s);
                rel_dd[i] -= kw * kw * even;
            }
            (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
        }
    }
}

/// Chebyshev node m of M, x_m = cos(pi (m + 1/2) / M), mapped to alpha_w in
/// [ALPHA_MIN, 1] (0.5 for a single node).
fn node(m: usize, nodes: usize) -> f64 {
    if nodes == 1 {
        return 0.5;
    }
    let x = (PI * (m as f64 + 0.5) / nodes as f64).cos();
    ALPHA_MIN + 0.5 * (1.0 - x) * (1.0 - ALPHA_MIN)
}

/// alpha_w in [ALPHA_MIN, 1] to the Chebyshev variable x in [-1, 1] (inverse of `node`).
fn to_cheb(alpha_w: f64) -> f64 {
    1.0 - 2.0 * (alpha_w - ALPHA_MIN) / (1.0 - ALPHA_MIN)
}

/// True if the table covers `alpha_w` (the fractional range [ALPHA_MIN, 1]
/// and alpha_w = 0; any value for a classical shape).
pub(crate) fn covers(table: &FitTable, alpha_w: f64) -> bool {
    table.nodes == 1 || alpha_w >= ALPHA_MIN || (alpha_w <= 0.0 && table.zero.is_some())
}
