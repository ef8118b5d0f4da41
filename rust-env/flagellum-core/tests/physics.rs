//! Invariants of the swimmer dynamics (MODEL.md sections 1-3, 5), each checked
//! against an independent expectation: conservation laws, symmetries and the
//! exact results of resistive force theory.

mod common;

use approx::{assert_abs_diff_eq, assert_relative_eq};
use common::*;
use flagellum_core::config::Model;
use flagellum_core::sim::{RunOptions, run_prescribed};
use flagellum_core::waveform::{GaitTable, JointReference, WaveShape, WaveformReference};
use std::f64::consts::PI;

/// A non-reciprocal two-mode stroke for any chain: a travelling wave of joint angles.
fn travelling(nj: usize, amp: f64, period: f64) -> FnRef {
    let w = 2.0 * PI / period;
    FnRef {
        nj,
        period,
        f: Box::new(move |t, a, ad, add| {
            for k in 0..a.len() {
                let ph = w * t + 0.9 * k as f64;
                a[k] = amp * ph.sin();
                ad[k] = amp * w * ph.cos();
                add[k] = -amp * w * w * ph.sin();
            }
        }),
    }
}

/// A reciprocal stroke: every joint follows one scalar s(t) = sin(w t) along a
/// fixed curve in shape space (time-symmetric about t = T/4).
fn reciprocal(nj: usize, amp: f64, period: f64) -> FnRef {
    let w = 2.0 * PI / period;
    FnRef {
        nj,
        period,
        f: Box::new(move |t, a, ad, add| {
            let (s, c) = (w * t).sin_cos();
            for k in 0..a.len() {
                // alpha_k = amp_k * g(s) with g(s) = s + 0.3 s^2: a curved path, traversed back and forth.
                let ak = amp * (1.0 + 0.2 * k as f64) * if k % 2 == 0 { 1.0 } else { -0.7 };
                a[k] = ak * (s + 0.3 * s * s);
                ad[k] = ak * (1.0 + 0.6 * s) * w * c;
                add[k] = ak * (0.6 * w * w * c * c - (1.0 + 0.6 * s) * w * w * s);
            }
        }),
    }
}

#[test]
fn isotropic_drag_leaves_the_drag_weighted_centroid_fixed() {
    let mut sw = uniform_chain(5, 0.1, 0.03, 0.03, 0.0, Model::LowRe);
    let r = travelling(4, 0.6, 2.0);
    let mut body = [0.3, 0.1, -0.2];
    let (mut a, mut ad, mut add) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
    r.eval(0.0, &mut a, &mut ad, &mut add);
    let c0 = sw
        .drag_weighted_centroid(&sw.pose_to_z(body[0], [body[1], body[2]], &a).unwrap())
        .unwrap();
    let mut moved = 0.0f64;
    for k in 1..=12 {
        let t1 = k as f64 * 0.5;
        run_body(&mut sw, &r, &mut body, t1 - 0.5, t1, 1e-3);
        r.eval(t1, &mut a, &mut ad, &mut add);
        let z = sw.pose_to_z(body[0], [body[1], body[2]], &a).unwrap();
        let c = sw.drag_weighted_centroid(&z).unwrap();
        assert!(
            (c[0] - c0[0]).abs() < 1e-10 && (c[1] - c0[1]).abs() < 1e-10,
            "centroid moved at t={t1}"
        );
        moved = moved.max(((body[1] - 0.1).powi(2) + (body[2] + 0.2).powi(2)).sqrt());
    }
    assert!(moved > 1e-3, "the head itself must move ({moved})");
}

#[test]
fn reciprocal_stroke_gives_no_net_displacement() {
    let mut sw = six_link();
    let r = reciprocal(6, 0.4, 2.0);
    let mut body = [0.0, 0.0, 0.0];
    let mut excursion = 0.0f64;
    for k in 1..=20 {
        let t1 = k as f64 * 0.1;
        run_body(&mut sw, &r, &mut body, t1 - 0.1, t1, 1e-3);
        excursion = excursion.max(body[1].abs().max(body[2].abs()));
    }
    assert!(
        excursion > 1e-3,
        "the body does move during the stroke ({excursion})"
    );
    assert!(
        body[0].abs() < 1e-9 && body[1].abs() < 1e-9 && body[2].abs() < 1e-9,
        "{body:?}"
    );
}

/// SE(2) composition helpers: g = (phi, x, y).
fn se2_inverse(g: [f64; 3]) -> [f64; 3] {
    let (s, c) = g[0].sin_cos();
    [-g[0], -(c * g[1] + s * g[2]), -(-s * g[1] + c * g[2])]
}

#[test]
fn reversing_a_stroke_reverses_the_displacement() {
    let mut sw = six_link();
    let fwd = travelling(6, 0.5, 2.0);
    let rev = FnRef {
        nj: 6,
        period: 2.0,
        f: Box::new(move |t, a, ad, add| {
            fwd_eval(-t, a, ad, add);
            for v in ad.iter_mut() {
                *v = -*v;
            }
        }),
    };
    fn fwd_eval(t: f64, a: &mut [f64], ad: &mut [f64], add: &mut [f64]) {
        travelling(6, 0.5, 2.0).eval(t, a, ad, add);
    }
    let mut g = [0.0; 3];
    run_body(&mut sw, &fwd, &mut g, 0.0, 2.0, 1e-3);
    let mut h = [0.0; 3];
    run_body(&mut sw, &rev, &mut h, 0.0, 2.0, 1e-3);
    // The reversed stroke retraces the forward one: its net motion is the inverse.
    let inv = se2_inverse(g);
    assert!(g[1].hypot(g[2]) > 1e-3, "forward stroke swims");
    for c in 0..3 {
        assert_abs_diff_eq!(h[c], inv[c], epsilon = 1e-9);
    }
}

#[test]
fn translating_or_rotating_the_start_rotates_and_translates_the_trajectory() {
    let cfg = six_link_config();
    let lengths = cfg.resolve().unwrap().0.length;
    let r = WaveformReference::new(&cfg.waveform, &lengths).unwrap();
    let mut sw = six_link();
    let mut g = [0.0; 3];
    run_body(&mut sw, &r, &mut g, 0.0, 3.0, 1e-3);
    let (phi, x0, y0) = (1.1, 0.4, -0.7);
    let mut h = [phi, x0, y0];
    run_body(&mut sw, &r, &mut h, 0.0, 3.0, 1e-3);
    let (s, c) = phi.sin_cos();
    let expect = [
        g[0] + phi,
        x0 + c * g[1] - s * g[2],
        y0 + s * g[1] + c * g[2],
    ];
    for k in 0..3 {
        assert_abs_diff_eq!(h[k], expect[k], epsilon = 1e-10);
    }
}

#[test]
fn joint_power_equals_dissipation_at_low_re() {
    // Torque-driven, with springs and dampers: u . alphadot = P_fluid + B alphadot^2 + K alpha alphadot.
    let mut cfg = six_link_config();
    cfg.joints.stiffness = Some(flagellum_core::config::PerItem::Each(vec![
        0.0, 0.01, 0.02, 0.0, 0.05, 0.1,
    ]));
    cfg.joints.damping = Some(flagellum_core::config::PerItem::Same(0.003));
    let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let z = sw
        .pose_to_z(0.4, [0.2, 0.1], &[0.3, -0.2, 0.5, 0.1, -0.4, 0.25])
        .unwrap();
    let u = [0.01, -0.02, 0.005, 0.03, -0.01, 0.002];
    let mut zdot = vec![0.0; 9];
    sw.low_re_velocity(0.0, &z, &u, &mut zdot).unwrap();
    let p = sw.power(0.0, &z, &zdot, &u).unwrap();
    let joint: f64 = p.joint.iter().sum();
    let spring: f64 = (0..6)
        .map(|k| {
            cfg.joints.stiffness.as_ref().map_or(0.0, |s| match s {
                flagellum_core::config::PerItem::Each(v) => v[k],
                flagellum_core::config::PerItem::Same(v) => *v,
            }) * (z[k + 1] - z[k])
                * (zdot[k + 1] - zdot[k])
        })
        .sum();
    assert!(p.dissipated > 0.0);
    let balance = joint - (p.dissipated + p.damper + spring);
    assert!(
        balance.abs() < 1e-12 * joint.abs().max(1e-6),
        "joint {joint}, fluid {}, damper {}, spring {spring}",
        p.dissipated,
        p.damper
    );
}

#[test]
fn prescribed_joint_power_equals_dissipation() {
    let cfg = six_link_config();
    let mut sw = six_link();
    let lengths = cfg.resolve().unwrap().0.length;
    let r = WaveformReference::new(&cfg.waveform, &lengths).unwrap();
    let opts = RunOptions {
        periods: 1.0,
        transient_periods: 0.0,
        samples_per_period: 20,
        ..Default::default()
    };
    let (traj, _) = run_prescribed(&mut sw, &r, &opts).unwrap();
    for s in 0..traj.time.len() {
        let joint: f64 = traj.joint_power[s * 6..(s + 1) * 6].iter().sum();
        let diss = traj.dissipated_power[s];
        assert!(diss >= 0.0);
        assert_relative_eq!(joint, diss, max_relative = 1e-9, epsilon = 1e-18);
    }
}

#[test]
fn long_filament_matches_the_infinite_travelling_wave_result() {
    // Tangent angle psi(s, t) = psi0 cos(k s - w t) on a free chain of equal links,
    // several wavelengths long: U / V = (r - 1) S / (1 + (r - 1) S), S = (1 - J0(2 psi0)) / 2,
    // V = (w / k) J0(psi0).
    let (n, l) = (60, 0.025);
    let (c_par, ratio) = (0.02, 2.0);
    let mut sw = uniform_chain(n, l, c_par, ratio * c_par, 0.0, Model::LowRe);
    let lambda = 0.5; // 20 links per wavelength, 3 wavelengths on the chain
    let (kk, period) = (2.0 * PI / lambda, 2.0);
    let w = 2.0 * PI / period;
    let psi0: f64 = 0.5;
    // Arclength of link i's centre from the tail tip; the wave travels toward the tail
    // (decreasing s) so the chain swims toward the head.
    let r = FnRef {
        nj: n - 1,
        period,
        f: Box::new(move |t, a, ad, add| {
            for k in 0..a.len() {
                let (s0, s1) = ((k as f64 + 0.5) * l, (k as f64 + 1.5) * l);
                let ph = |s: f64| kk * s + w * t;
                a[k] = psi0 * (ph(s1).cos() - ph(s0).cos());
                ad[k] = -psi0 * w * (ph(s1).sin() - ph(s0).sin());
                add[k] = -psi0 * w * w * (ph(s1).cos() - ph(s0).cos());
            }
        }),
    };
    let mut body = [0.0; 3];
    run_body(&mut sw, &r, &mut body, 0.0, period, 2e-3);
    let start = body;
    run_body(&mut sw, &r, &mut body, period, 3.0 * period, 2e-3);
    let disp = (body[1] - start[1]).hypot(body[2] - start[2]);
    let speed = disp / (2.0 * period);
    let s_avg = (1.0 - bessel_j0(2.0 * psi0)) / 2.0;
    let v = (w / kk) * bessel_j0(psi0);
    let expect = v * (ratio - 1.0) * s_avg / (1.0 + (ratio - 1.0) * s_avg);
    let rel = (speed - expect).abs() / expect;
    eprintln!(
        "long filament: chain {speed:.6} m/s, infinite-filament RFT {expect:.6} m/s, rel {rel:.4}"
    );
    assert!(
        rel < 0.05,
        "chain {speed:.5} m/s vs RFT {expect:.5} m/s (rel {rel:.3})"
    );
}

#[test]
fn small_amplitude_harmonic_tail_tends_to_the_rft_speed() {
    // U = ((c_perp - c_par) / c_par) (b k)^2 V_p / 2 for a long tail; a chain of 60
    // short links carrying 4 wavelengths (b k = 0.1), the head one link of 61.
    let mut cfg = six_link_config();
    cfg.body.n_links = 61;
    cfg.body.length = 0.01;
    cfg.body.head_length = Some(0.01);
    cfg.body.c_par = Some(flagellum_core::config::PerItem::Same(0.004));
    cfg.body.c_perp = Some(flagellum_core::config::PerItem::Same(0.008));
    cfg.waveform.shape = WaveShape::Harmonic;
    cfg.waveform.wavelength = 0.15;
    cfg.waveform.n_waves = 4.0;
    let b = 0.0024;
    cfg.waveform.amplitude = b;
    let (links, _) = cfg.resolve().unwrap();
    let r = WaveformReference::new(&cfg.waveform, &links.length).unwrap();
    let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let opts = RunOptions {
        periods: 3.0,
        transient_periods: 1.0,
        samples_per_period: 20,
        ..Default::default()
    };
    let (_, sum) = run_prescribed(&mut sw, &r, &opts).unwrap();
    let k = 2.0 * PI / 0.15;
    let vp = 0.15 * 0.5;
    let expect = (2.0 - 1.0) * (b * k).powi(2) * vp / 2.0;
    assert!(
        sum.forward_speed > 0.0,
        "swims head first, against the wave"
    );
    let rel = (sum.forward_speed - expect).abs() / expect;
    eprintln!(
        "small amplitude: chain {:.6} m/s, RFT {expect:.6} m/s, rel {rel:.4}",
        sum.forward_speed
    );
    assert!(
        rel < 0.08,
        "{} vs {expect} (rel {rel:.3})",
        sum.forward_speed
    );
}

#[test]
fn medium_re_tends_to_low_re_as_masses_vanish() {
    let r = travelling(4, 0.5, 2.0);
    let mut low = uniform_chain(5, 0.1, 0.03, 0.06, 0.0, Model::LowRe);
    // Start the medium-Re body with the low-Re body velocity (no start-up lag).
    let (mut a, mut ad, mut add) = (vec![0.0; 4], vec![0.0; 4], vec![0.0; 4]);
    r.eval(0.0, &mut a, &mut ad, &mut add);
    let mut v0 = [0.0; 3];
    low.prescribed_rhs(0.0, &[0.0; 3], &a, &ad, &add, &mut v0)
        .unwrap();
    let mut g = [0.0; 3];
    run_body(&mut low, &r, &mut g, 0.0, 2.0, 1e-3);
    let mut errs = vec![];
    for eps in [1e-3, 1e-4] {
        let mut med = uniform_chain(5, 0.1, 0.03, 0.06, eps, Model::MediumRe);
        let mut h = [0.0, 0.0, 0.0, v0[0], v0[1], v0[2]];
        run_body(&mut med, &r, &mut h, 0.0, 2.0, 1e-4);
        errs.push((0..3).map(|c| (h[c] - g[c]).abs()).fold(0.0, f64::max));
    }
    let moved = g[1].hypot(g[2]);
    assert!(moved > 1e-2, "{g:?}");
    assert!(
        errs[0] / errs[1] > 5.0,
        "difference shrinks like the mass: {errs:?}"
    );
    assert!(errs[1] < 1e-3 * moved, "{errs:?} vs motion {moved}");
}

#[test]
fn torque_driven_medium_re_tends_to_low_re() {
    let u = [0.002, -0.001, 0.0015, 0.0005];
    let mut low = uniform_chain(5, 0.1, 0.03, 0.06, 0.0, Model::LowRe);
    let z0 = low
        .pose_to_z(0.2, [0.0, 0.0], &[0.1, -0.2, 0.3, 0.0])
        .unwrap();
    let mut z = z0.clone();
    let mut rk = flagellum_core::integrate::Rk4::new(7);
    let mut sys = flagellum_core::sim::TorqueSystem {
        swimmer: &mut low,
        torque: &u,
    };
    rk.integrate(&mut sys, 0.0, &mut z, 1e-3, 1000).unwrap();
    let mut errs = vec![];
    for eps in [1e-4, 1e-5] {
        let mut med = uniform_chain(5, 0.1, 0.03, 0.06, eps, Model::MediumRe);
        let mut s = z0.clone();
        s.resize(14, 0.0);
        let mut rk = flagellum_core::integrate::Rk4::new(14);
        let mut sys = flagellum_core::sim::TorqueSystem {
            swimmer: &mut med,
            torque: &u,
        };
        rk.integrate(&mut sys, 0.0, &mut s, 5e-5, 20000).unwrap();
        errs.push((0..7).map(|c| (s[c] - z[c]).abs()).fold(0.0, f64::max));
    }
    let moved = (0..7).map(|c| (z[c] - z0[c]).abs()).fold(0.0, f64::max);
    assert!(moved > 1e-2, "torques change the shape ({moved})");
    assert!(errs[0] / errs[1] > 5.0, "{errs:?}");
    assert!(errs[1] < 0.01 * moved, "{errs:?}");
}

fn six_link_speed(shape: WaveShape, alpha_w: f64) -> f64 {
    let mut cfg = six_link_config();
    cfg.waveform.shape = shape;
    cfg.waveform.alpha_w = alpha_w;
    let (links, _) = cfg.resolve().unwrap();
    let r = WaveformReference::new(&cfg.waveform, &links.length).unwrap();
    let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let opts = RunOptions {
        periods: 3.0,
        transient_periods: 1.0,
        samples_per_period: 20,
        ..Default::default()
    };
    run_prescribed(&mut sw, &r, &opts).unwrap().1.forward_speed
}

#[test]
fn thesis_ordering_of_waveform_speeds() {
    let h = six_link_speed(WaveShape::Harmonic, 0.0);
    let q = six_link_speed(WaveShape::Quadratic, 0.0);
    let l = six_link_speed(WaveShape::Linear, 0.0);
    let fr: Vec<f64> = [0.2, 0.5, 0.8]
        .iter()
        .map(|a| six_link_speed(WaveShape::Fractional, *a))
        .collect();
    assert!(
        h > q && q > l && l > 0.0,
        "harmonic {h}, quadratic {q}, linear {l}"
    );
    assert!(
        fr.iter().all(|v| *v < h && *v > l),
        "fractional {fr:?} within [{l}, {h}]"
    );
    assert!(
        fr[0] > fr[1] && fr[1] > fr[2],
        "speed falls as alpha_w grows: {fr:?}"
    );
}

#[test]
fn more_links_swim_faster() {
    // Same 0.6 m tail cut into 3, 4, 6, 8, 12 links (head 0.1 m), harmonic wave.
    let mut speeds = vec![];
    for nu in [3usize, 4, 6, 8, 12] {
        let mut cfg = six_link_config();
        cfg.body.n_links = nu + 1;
        cfg.body.length = 0.6 / nu as f64;
        cfg.body.head_length = Some(0.1);
        let c = flagellum_core::config::rft_c_par(0.1, 0.1, 0.0125);
        cfg.body.c_par = Some(flagellum_core::config::PerItem::Each(
            (0..=nu)
                .map(|i| if i == nu { c } else { c * 6.0 / nu as f64 })
                .collect(),
        ));
        let (links, _) = cfg.resolve().unwrap();
        let r = WaveformReference::new(&cfg.waveform, &links.length).unwrap();
        let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
        let opts = RunOptions {
            periods: 3.0,
            transient_periods: 1.0,
            samples_per_period: 20,
            ..Default::default()
        };
        speeds.push(run_prescribed(&mut sw, &r, &opts).unwrap().1.forward_speed);
    }
    for w in speeds.windows(2) {
        assert!(w[1] > w[0], "{speeds:?}");
    }
}

fn purcell_loop(eps: f64, period: f64, sign: f64) -> FnRef {
    let w = 2.0 * PI / period;
    FnRef {
        nj: 2,
        period,
        f: Box::new(move |t, a, ad, add| {
            let (s, c) = (w * t).sin_cos();
            a[0] = eps * c;
            a[1] = sign * eps * s;
            ad[0] = -eps * w * s;
            ad[1] = sign * eps * w * c;
            add[0] = -eps * w * w * c;
            add[1] = -sign * eps * w * w * s;
        }),
    }
}

#[test]
fn purcell_small_loop_law_and_reciprocal_stroke() {
    let cfg = flagellum_core::config::builtin("purcell").unwrap();
    let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let ratio = sw.links().c_perp[0] / sw.links().c_par[0];
    let length = sw.body_length();
    let eps = 0.04;
    let mut g = [0.0; 3];
    run_body(
        &mut sw,
        &purcell_loop(eps, 2.0, 1.0),
        &mut g,
        0.0,
        2.0,
        1e-3,
    );
    let area = PI * eps * eps;
    let expect = (ratio - 1.0) * 5.0 / 243.0 * area;
    let got = g[1].hypot(g[2]) / length;
    eprintln!(
        "purcell small loop: |dx|/L = {got:.6e}, law {expect:.6e}, ratio {:.4}",
        got / expect
    );
    assert!(
        (got - expect).abs() / expect < 0.03,
        "|dx|/L = {got:.4e}, small-loop law {expect:.4e}"
    );
    // Traversing the loop the other way swims the other way.
    let mut h = [0.0; 3];
    run_body(
        &mut sw,
        &purcell_loop(eps, 2.0, -1.0),
        &mut h,
        0.0,
        2.0,
        1e-3,
    );
    assert!(g[1] * h[1] < 0.0, "{g:?} vs {h:?}");
    // A reciprocal stroke (both joints in phase along a line) goes nowhere.
    let recip = reciprocal(2, 0.5, 2.0);
    let mut k = [0.0; 3];
    run_body(&mut sw, &recip, &mut k, 0.0, 2.0, 1e-3);
    assert!(k.iter().all(|v| v.abs() < 1e-10), "{k:?}");
}

#[test]
fn purcell_square_stroke_swims_through_a_gait_table() {
    // The classic square stroke of amplitude 0.5 rad, as a sampled gait.
    let (m, period) = (200usize, 4.0);
    let mut times = vec![];
    let mut angles = vec![];
    for i in 0..m {
        let t = i as f64 * period / m as f64;
        let u = 4.0 * t / period; // 0..4 around the square's edges
        let (a1, a2) = match u {
            u if u < 1.0 => (0.5 - u, 0.5),
            u if u < 2.0 => (-0.5, 0.5 - (u - 1.0)),
            u if u < 3.0 => (-0.5 + (u - 2.0), -0.5),
            u => (0.5, -0.5 + (u - 3.0)),
        };
        times.push(t);
        angles.extend([a1, a2]);
    }
    let gait = GaitTable::new(&times, &angles, 2, Some(period)).unwrap();
    let cfg = flagellum_core::config::builtin("purcell").unwrap();
    let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let mut g = [0.0; 3];
    run_body(&mut sw, &gait, &mut g, 0.0, period, 1e-3);
    let got = g[1].hypot(g[2]) / sw.body_length();
    // Below the small-loop law with the square's area (larger strokes fall below it), same order.
    let law = 5.0 / 243.0 * 1.0;
    assert!(
        got > 0.3 * law && got < law,
        "square stroke |dx|/L = {got:.4e}, law {law:.4e}"
    );
}
