//! The vessel flow field: flux, derivatives, Jeffery rotation in the local
//! shear, dynamic similarity, advection along the axis and wall contact.

mod common;

use common::*;
use flagellum_core::config::Model;
use flagellum_core::fluid::{
    Flow, FlowConfig, FlowField, FlowRate, FlowRateConfig, Physiological, Profile, Vessel,
    first_contact, reynolds, womersley,
};
use flagellum_core::sim::{Integrator, RunOptions, run_prescribed};
use flagellum_core::waveform::PeriodicSpline;
use nalgebra::Vector2;
use std::f64::consts::PI;

const R: f64 = 0.05;

/// A beat-like flow rate table (m^3/s): positive systolic bump on a small mean.
fn beat_samples(n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            let ph = 2.0 * PI * i as f64 / n as f64;
            1e-4 * (0.3 + ph.sin().max(0.0).powi(2) + 0.2 * (2.0 * ph).cos())
        })
        .collect()
}

fn vessel(profile: Profile, dir: [f64; 2], phase: f64) -> Vessel {
    let rate = FlowRate::Periodic(PeriodicSpline::uniform("q", &beat_samples(40), 0.8).unwrap());
    Vessel::new("v", [0.1, -0.02], dir, R, profile, rate, phase).unwrap()
}

#[test]
fn flux_over_the_circular_section_equals_q() {
    // 2 pi int_0^R u(r) r dr = Q at the table's knot times (where Q is the sample).
    let q = beat_samples(40);
    for profile in [Profile::Poiseuille, Profile::Plug] {
        let v = vessel(profile, [1.0, 0.0], 0.0);
        for (i, &qi) in q.iter().enumerate().step_by(7) {
            let t = 0.8 * i as f64 / 40.0;
            let m = 2000; // composite Simpson in r
            let h = R / m as f64;
            let mut s = 0.0;
            for k in 0..=m {
                let r = k as f64 * h;
                let w = if k == 0 || k == m {
                    1.0
                } else if k % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                // Just inside at r = R for the plug profile (u jumps to 0 outside).
                let r_eval = if k == m { r * (1.0 - 1e-15) } else { r };
                s += w * v.axial_velocity(r_eval, t) * r;
            }
            let flux = 2.0 * PI * s * h / 3.0;
            assert!(
                (flux - qi).abs() < 1e-10 * qi,
                "{profile:?} t={t}: {flux} vs {qi}"
            );
        }
    }
}

#[test]
fn gradient_and_time_derivative_match_finite_differences() {
    let v = vessel(Profile::Poiseuille, [0.6, 0.8], 0.13);
    let f = Flow::Vessel(std::sync::Arc::new(v));
    let h = 1e-6;
    for (px, py) in [(0.1, -0.02), (0.13, 0.0), (0.05, 0.01), (-0.2, -0.3)] {
        let p = Vector2::new(px, py);
        for t in [0.0, 0.31, 0.77] {
            let s = f.sample(&p, t);
            let fdt = (f.sample(&p, t + h).velocity - f.sample(&p, t - h).velocity) / (2.0 * h);
            assert!(
                (fdt - s.dvdt).norm() < 1e-7 * (1.0 + s.dvdt.norm()),
                "{p:?} {t}"
            );
            for b in 0..2 {
                let mut dp = Vector2::zeros();
                dp[b] = h;
                let fd =
                    (f.sample(&(p + dp), t).velocity - f.sample(&(p - dp), t).velocity) / (2.0 * h);
                for a in 0..2 {
                    assert!(
                        (fd[a] - s.gradient[(a, b)]).abs() < 1e-7,
                        "{p:?} {t} {a}{b}"
                    );
                }
            }
            // The velocity is along the axis and vanishes at the wall.
            let e = Vector2::new(0.6, 0.8);
            assert!((s.velocity.x * e.y - s.velocity.y * e.x).abs() < 1e-15);
        }
    }
    let v = vessel(Profile::Poiseuille, [0.6, 0.8], 0.13);
    let wall = Vector2::new(0.1, -0.02) + Vector2::new(-0.8, 0.6) * R;
    assert!(v.sample(&wall, 0.3).velocity.norm() < 1e-15);
    assert!(v.inside(&wall) && !v.inside(&(wall * 1.0001 + Vector2::new(-0.8, 0.6) * 1e-4)));
}

#[test]
fn small_rod_near_the_wall_turns_like_jefferys_rod_in_the_local_shear() {
    // A straight rigid rod (prescribed zero joint angles) centred at offset s0
    // from the axis: theta' = -gamma sin^2(theta) with gamma = du/ds(s0).
    let rate = FlowRate::Constant(2e-4);
    let v = Vessel::new(
        "v",
        [0.0, 0.0],
        [1.0, 0.0],
        R,
        Profile::Poiseuille,
        rate,
        0.0,
    )
    .unwrap();
    let u_mean = 2e-4 / (PI * R * R);
    let l = 0.002; // four 2 mm links: an 8 mm rod, R = 50 mm
    for s0 in [0.6 * R, 0.85 * R] {
        for theta in [0.0f64, 0.4, 1.0, 2.3, -0.7] {
            let mut sw = uniform_chain(4, l, 0.03, 0.06, 0.0, Model::LowRe);
            sw.set_flow(Flow::Vessel(std::sync::Arc::new(v.clone())));
            // Head centre such that the rod's centre (joint 1-2) is at (0, s0).
            let zero = FnRef {
                nj: 3,
                period: 1.0,
                f: Box::new(|_, a, ad, add| {
                    a.fill(0.0);
                    ad.fill(0.0);
                    add.fill(0.0);
                }),
            };
            let sn = theta.sin();
            let z = sw.pose_to_z(theta, [0.0, s0], &[0.0; 3]).unwrap();
            let p = sw.link_positions(&z).unwrap();
            let centre_s = (p[1][1] + p[2][1]) / 2.0;
            let gamma = -4.0 * u_mean * centre_s / (R * R);
            let body = [theta, 0.0, s0];
            let mut d = [0.0; 3];
            sw.prescribed_rhs(0.0, &body, &[0.0; 3], &[0.0; 3], &[0.0; 3], &mut d)
                .unwrap();
            let expect = -gamma * sn * sn;
            assert!(
                (d[0] - expect).abs() < 1e-9 * gamma.abs(),
                "s0={s0} theta={theta}: {} vs {expect}",
                d[0]
            );
            // Same through the ODE adaptor.
            let mut b = body;
            run_body(&mut sw, &zero, &mut b, 0.0, 1e-3, 1e-4);
            assert!((b[0] - theta - expect * 1e-3).abs() < 1e-6 * gamma.abs() + 1e-12);
        }
    }
}

#[test]
fn similarity_keeps_reynolds_and_womersley_numbers() {
    // Human descending aorta (R 10 mm, blood 3.5 mPa s, 1060 kg/m^3, 75 bpm) to a
    // 25 mm platform tube with the thesis's fluid (0.1 Pa s, 964 kg/m^3).
    let phys = Physiological {
        radius: 0.01,
        viscosity: 3.5e-3,
        density: 1060.0,
        heart_rate: 75.0,
    };
    let (rm, mum, rhom) = (0.025, 0.1, 964.0);
    let sc = phys.scales_to(rm, mum, rhom).unwrap();
    let u_p = 0.2; // m/s mean velocity
    let re_p = reynolds(u_p, phys.radius, phys.viscosity, phys.density);
    let re_m = reynolds(u_p * sc.velocity, rm, mum, rhom);
    let wo_p = womersley(phys.period(), phys.radius, phys.viscosity, phys.density);
    let wo_m = womersley(phys.period() * sc.time, rm, mum, rhom);
    assert!((re_p - re_m).abs() < 1e-12 * re_p, "{re_p} {re_m}");
    assert!((wo_p - wo_m).abs() < 1e-12 * wo_p, "{wo_p} {wo_m}");
    // Independent values: Re_p = 0.2 * 0.02 * 1060 / 3.5e-3, Wo_p = 0.01 sqrt(2 pi 1.25 / nu).
    assert!((re_p - 1211.428571428).abs() < 1e-6);
    assert!((wo_p - 0.01 * (2.5 * PI * 1060.0 / 3.5e-3).sqrt()).abs() < 1e-12);

    // Through the config: the built vessel's mean velocity at corresponding
    // phases is the physiological one times the velocity scale.
    let ml_s: Vec<f64> = beat_samples(50).iter().map(|q| q * 1e6 * 0.5).collect();
    let cfg = FlowConfig::Vessel {
        radius: rm,
        axis_point: [0.0, 0.0],
        axis_direction: [1.0, 0.0],
        profile: Profile::Poiseuille,
        phase: 0.0,
        flow_rate: FlowRateConfig::Physiological {
            samples_ml_s: ml_s.clone(),
            similarity: phys,
        },
    };
    let f = cfg.build_in(mum, rhom).unwrap();
    let v = f.vessel().unwrap();
    let t_m = phys.period() * sc.time;
    for i in [0, 7, 31] {
        let u_phys = ml_s[i] * 1e-6 / (PI * phys.radius * phys.radius);
        let (u_m, _) = v.mean_velocity(t_m * i as f64 / 50.0);
        assert!((u_m - u_phys * sc.velocity).abs() < 1e-12 * u_phys * sc.velocity);
    }
    // Without the fluid the physiological rate cannot be built.
    assert!(cfg.build().is_err());
}

#[test]
fn rod_on_the_axis_is_swept_at_twice_the_mean_velocity() {
    // A straight rod along the axis samples u(0) = 2 U(t): over whole beats its
    // displacement is 2 mean(Q) T / (pi R^2), mean(Q) = the samples' mean (the
    // periodic spline's integral equals the trapezoidal sum).
    let q = beat_samples(40);
    let q_mean = q.iter().sum::<f64>() / q.len() as f64;
    let period = 0.8;
    let rate = FlowRate::Periodic(PeriodicSpline::uniform("q", &q, period).unwrap());
    for profile in [Profile::Poiseuille, Profile::Plug] {
        let v = Vessel::new("v", [0.0, 0.0], [1.0, 0.0], R, profile, rate.clone(), 0.0).unwrap();
        let mut sw = uniform_chain(4, 0.004, 0.03, 0.06, 0.0, Model::LowRe);
        sw.set_flow(Flow::Vessel(std::sync::Arc::new(v)));
        let zero = FnRef {
            nj: 3,
            period,
            f: Box::new(|_, a, ad, add| {
                a.fill(0.0);
                ad.fill(0.0);
                add.fill(0.0);
            }),
        };
        let opts = RunOptions {
            periods: 3.0,
            transient_periods: 1.0,
            samples_per_period: 40,
            integrator: Integrator::Rk4 { dt: 1e-3 },
            theta0: 0.0,
        };
        let (traj, sum) = run_prescribed(&mut sw, &zero, &opts).unwrap();
        let k = if profile == Profile::Plug { 1.0 } else { 2.0 };
        let expect = k * q_mean * 2.0 * period / (PI * R * R);
        let dx = sum.net_displacement[0];
        assert!(
            (dx - expect).abs() < 1e-9 * expect,
            "{profile:?}: {dx} vs {expect}"
        );
        assert!(sum.net_displacement[1].abs() < 1e-15);
        assert_eq!(traj.wall_clearance.len(), traj.time.len());
        assert!(sum.wall_contact_time.is_none());
        // Clearance on the axis: R - (rod radius 0.01).
        assert!((traj.wall_clearance[0] - (R - 0.01)).abs() < 1e-15);
    }
}

#[test]
fn first_contact_of_a_constructed_trajectory() {
    // One tilted link (length 0.02, radius 0.003, angle 0.5) moving across a
    // vessel of radius R along +y at 0.01 m/s: its upper end touches when
    // y_c + 0.01 sin(0.5) + 0.003 = R.
    let v = Vessel::new(
        "v",
        [0.0, 0.0],
        [1.0, 0.0],
        R,
        Profile::Plug,
        FlowRate::Constant(0.0),
        0.0,
    )
    .unwrap();
    let times: Vec<f64> = (0..=100).map(|i| 0.1 * i as f64).collect();
    let clear: Vec<f64> = times
        .iter()
        .map(|&t| v.chain_clearance(&[0.5, 0.3, 0.01 * t], &[0.02], &[0.003]))
        .collect();
    let expect = (R - 0.01 * 0.5f64.sin() - 0.003) / 0.01;
    let got = first_contact(&times, &clear).unwrap();
    assert!((got - expect).abs() < 1e-12, "{got} vs {expect}");
    assert!(first_contact(&times[..30], &clear[..30]).is_none());
    // Downward motion: the lower end hits the other wall.
    let clear: Vec<f64> = times
        .iter()
        .map(|&t| v.chain_clearance(&[0.5, 0.3, -0.01 * t], &[0.02], &[0.003]))
        .collect();
    assert!((first_contact(&times, &clear).unwrap() - expect).abs() < 1e-12);
}

#[test]
fn a_swimmer_heading_for_the_wall_reports_contact() {
    // The 6-link robot in a vessel without flow (Q = 0, the fluid at rest)
    // swims exactly as in still fluid; the contact time the run reports must
    // equal the one found from the still-fluid trajectory by direct geometry.
    let mut cfg = six_link_config();
    cfg.fluid.flow = FlowConfig::Vessel {
        radius: 0.35,
        axis_point: [0.0, -0.15],
        axis_direction: [1.0, 0.0],
        profile: Profile::Poiseuille,
        phase: 0.0,
        flow_rate: FlowRateConfig::Constant { value: 0.0 },
    };
    let (links, _) = cfg.resolve().unwrap();
    let reference =
        flagellum_core::waveform::WaveformReference::new(&cfg.waveform, &links.length).unwrap();
    let opts = RunOptions {
        periods: 20.0,
        transient_periods: 0.0,
        samples_per_period: 50,
        theta0: 0.3,
        ..Default::default()
    };
    let mut sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let (_, sum) = run_prescribed(&mut sw, &reference, &opts).unwrap();
    let mut still = six_link();
    let (traj, _) = run_prescribed(&mut still, &reference, &opts).unwrap();
    let n = links.length.len();
    let mut clear = Vec::new();
    for pose in traj.link_pose.chunks(3 * n) {
        let mut c = f64::INFINITY;
        for i in 0..n {
            let (th, y) = (pose[3 * i], pose[3 * i + 2]);
            for sgn in [-1.0, 1.0] {
                let ye = y + sgn * 0.5 * links.length[i] * th.sin();
                c = c.min(0.35 - (ye + 0.15).abs() - links.radius[i]);
            }
        }
        clear.push(c);
    }
    let expect = first_contact(&traj.time, &clear).expect("the robot reaches the wall");
    let got = sum.wall_contact_time.expect("contact reported");
    assert!((got - expect).abs() < 1e-12, "{got} vs {expect}");
    assert!(got > 1.0, "{got}");
}

#[test]
fn vessel_config_from_toml_and_bad_input_named() {
    let base = r#"
[fluid.flow]
kind = "vessel"
radius = 0.05
axis_direction = [0.0, 2.0]
profile = "plug"
phase = 0.1
[fluid.flow.flow_rate]
kind = "table"
period = 0.8
samples = [1e-5, 3e-5, 2e-5, 1e-5]
"#;
    let cfg = flagellum_core::config::RobotConfig::from_toml(base).unwrap();
    let sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let v = sw.flow().vessel().expect("a vessel");
    assert_eq!(v.profile(), Profile::Plug);
    assert!((v.direction() - Vector2::new(0.0, 1.0)).norm() < 1e-15);
    // Knots every 0.2 s; with the 0.1 s phase, t = 0.1 s reads knot 1.
    assert!((v.flow_rate(0.1).0 - 3e-5).abs() < 1e-18);
    for (bad, field) in [
        (
            base.replace("radius = 0.05", "radius = -1.0"),
            "fluid.flow.radius",
        ),
        (
            base.replace("axis_direction = [0.0, 2.0]", "axis_direction = [0.0, 0.0]"),
            "fluid.flow.axis_direction",
        ),
        (
            base.replace(
                "samples = [1e-5, 3e-5, 2e-5, 1e-5]",
                "samples = [1e-5, 3e-5]",
            ),
            "fluid.flow.flow_rate.samples",
        ),
        (
            base.replace("period = 0.8", "period = 0.0"),
            "fluid.flow.flow_rate.period",
        ),
    ] {
        let cfg = flagellum_core::config::RobotConfig::from_toml(&bad).unwrap();
        let e = cfg.resolve().unwrap_err().to_string();
        assert!(e.contains(field), "{e} lacks {field}");
    }
    let unknown = base.replace("profile = \"plug\"", "profile = \"turbulent\"");
    assert!(flagellum_core::config::RobotConfig::from_toml(&unknown).is_err());
}

#[test]
fn cardio_flow_rate_carries_the_cardiac_output_to_the_platform() {
    // The descending-aorta flow of the cardiovascular model's settled beat,
    // mapped from a 10 mm aorta with blood to a 0.25 m tube of the robot's
    // fluid. Independent expectation: the mean platform flow rate is the
    // model's cardiac output SV / t_c (from its own indices, not from the
    // sampled flow) times the similarity flow scale, and the platform beat
    // lasts t_c times the time scale.
    let toml = r#"
[fluid.flow]
kind = "vessel"
radius = 0.25
[fluid.flow.flow_rate]
kind = "cardio"
[fluid.flow.flow_rate.vessel]
radius = 0.01
"#;
    let cfg = flagellum_core::config::RobotConfig::from_toml(toml).unwrap();
    let sw = flagellum_core::swimmer::Swimmer::from_config(&cfg).unwrap();
    let v = sw.flow().vessel().expect("a vessel");
    let p = flagellum_core::cardio::CvsParams::default();
    let beat = flagellum_core::cardio::settled_beat(&p, &Default::default()).unwrap();
    let phys = Physiological {
        radius: 0.01,
        viscosity: 3.5e-3,
        density: 1060.0,
        heart_rate: p.hr,
    };
    let sc = phys
        .scales_to(0.25, cfg.fluid.viscosity, cfg.fluid.density)
        .unwrap();
    let period = beat.period() * sc.time;
    let n = 20_000;
    let mean_q: f64 = (0..n)
        .map(|k| v.flow_rate(period * k as f64 / n as f64).0)
        .sum::<f64>()
        / n as f64;
    let expect = beat.indices.sv_ml / beat.period() * 1e-6 * sc.flow_rate;
    assert!(
        (mean_q / expect - 1.0).abs() < 2e-3,
        "mean platform Q {mean_q} vs {expect}"
    );
    // Periodic with the scaled beat.
    for t in [0.013, 0.4, 1.7] {
        let (a, b) = (v.flow_rate(t).0, v.flow_rate(t + period).0);
        assert!((a - b).abs() <= 1e-9 * expect.abs().max(a.abs()));
    }
    // A bad cardiovascular parameter is named with its full path.
    let bad = format!("{toml}[fluid.flow.flow_rate.model]\nr_s = -1.0\n");
    let cfg = flagellum_core::config::RobotConfig::from_toml(&bad).unwrap();
    let e = cfg.resolve().unwrap_err().to_string();
    assert!(e.contains("fluid.flow.flow_rate.model.r_s"), "{e}");
}
