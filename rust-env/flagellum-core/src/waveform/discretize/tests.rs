//! Tests of the discretization: chords on the wave, periodicity, the
//! travelling wave, derivatives against finite differences, the tabulated fits.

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
            let chord = |x: f64| ((x - xs[j - 1]).powi(2) + (w.y(x, t) - ys[j - 1]).powi(2)).sqrt();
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
