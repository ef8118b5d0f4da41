//! Closed-loop guidance on the simulated 6-link robot (prescribed shape,
//! projection discretization [4.13] to keep the runs fast; RK4 at dt = 1 ms).
//! Each test checks against an expectation that does not come from the
//! controller's own output: geometry, symmetry, the open-loop speed map or
//! MODEL.md's published turning rate.

use approx::assert_relative_eq;
use flagellum_core::Error;
use flagellum_core::config::{RobotConfig, builtin};
use flagellum_core::follow::{
    FollowConfig, StepSchedule, TrialConfig, TrialKind, from_json, run_follow, run_trial,
};
use flagellum_core::guidance::PathSpec;
use flagellum_core::sim::{RunOptions, run_prescribed};
use flagellum_core::swimmer::Swimmer;
use flagellum_core::waveform::{Discretization, WaveShape, WaveformReference};

fn six_link(shape: WaveShape) -> RobotConfig {
    let mut r = builtin("six_link").unwrap();
    r.waveform.discretization = Discretization::Projection;
    r.waveform.shape = shape;
    r
}

/// Net change of the beat-averaged head angle between two times (rad).
fn heading_change(rec: &flagellum_core::follow::GuidedRecord, t0: f64, t1: f64) -> f64 {
    let at = |t: f64| rec.time.iter().position(|&s| s >= t - 1e-9).unwrap();
    rec.mean_theta[at(t1)] - rec.mean_theta[at(t0)]
}

#[test]
fn positive_phi_t_turns_counter_clockwise_at_the_published_rate() {
    // MODEL.md section 5: phi_t > 0 turns the robot counter-clockwise; for the
    // 6-link robot with the harmonic wave, phi_t = 5 deg turns it roughly 0.2 deg/s.
    let robot = six_link(WaveShape::Harmonic);
    let phi = 5f64.to_radians();
    let trial = |value: f64| TrialConfig {
        kind: TrialKind::PhiT,
        schedule: StepSchedule(vec![[0.0, 1e9, value]]),
        duration: 42.0,
        ..Default::default()
    };
    let plus = run_trial(&robot, &trial(phi)).unwrap();
    let minus = run_trial(&robot, &trial(-phi)).unwrap();
    let zero = run_trial(&robot, &trial(0.0)).unwrap();
    let (dp, dm, dz) = (
        heading_change(&plus, 2.0, 42.0),
        heading_change(&minus, 2.0, 42.0),
        heading_change(&zero, 2.0, 42.0),
    );
    let rate = dp.to_degrees() / 40.0;
    println!(
        "phi_t = +5 deg: {rate:.4} deg/s; -5 deg: {:.4} deg/s; 0: {:.2e} rad",
        dm.to_degrees() / 40.0,
        dz
    );
    assert!(dp > 0.0 && dm < 0.0, "dp = {dp}, dm = {dm}");
    // MODEL.md's "roughly 0.2 deg/s" within 10 %: tight enough to tell the
    // projection discretization from the fitting one (0.31 deg/s).
    assert_relative_eq!(rate, 0.2, max_relative = 0.1);
    // And the measured 0.206 deg/s docs/guidance.md reports: a deterministic
    // fixed-step run, so 1 % only allows for floating-point summation order.
    assert_relative_eq!(rate, 0.206, max_relative = 0.01);
    // Mirror symmetry: the harmonic wave's mirror image is the same wave half a
    // period later, so -phi_t turns by the opposite amount (up to the start-up).
    assert!((dp + dm).abs() < 0.05 * dp.abs(), "dp = {dp}, dm = {dm}");
    // No offset, no net turning.
    assert!(dz.abs() < 0.02 * dp.abs(), "dz = {dz}");
    // The robot swims forward meanwhile (head first along +x at the start).
    assert!(zero.head_pose.last().unwrap()[1] > 1.0);
}

#[test]
fn los_on_a_straight_path_from_an_offset_start_settles_to_a_bounded_oscillation() {
    let robot = six_link(WaveShape::Harmonic);
    let e0 = 0.3;
    let cfg = FollowConfig {
        path: PathSpec::Waypoints(vec![[0.0, 0.0], [20.0, 0.0]]),
        start: Some([0.0, e0]),
        start_heading: Some(0.0),
        t_max: 200.0,
        ..Default::default()
    };
    let res = run_follow(&robot, &cfg).unwrap();
    let rec = &res.record;
    let e = &rec.cross_track;
    let window = |t0: f64, t1: f64| -> (f64, f64) {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (t, v) in rec.time.iter().zip(e) {
            if *t >= t0 && *t <= t1 {
                lo = lo.min(*v);
                hi = hi.max(*v);
            }
        }
        (lo, hi)
    };
    let (lo, hi) = window(150.0, 200.0);
    let mean_late: f64 = {
        let v: Vec<f64> = rec
            .time
            .iter()
            .zip(e)
            .filter(|(t, _)| **t >= 150.0)
            .map(|(_, v)| *v)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    println!(
        "cross-track over [150, 200] s: [{lo:.4}, {hi:.4}] m, mean {mean_late:.4} m; max |e| {:.3}",
        res.metrics.max_abs_cross_track
    );
    // Starts 0.3 m left of the path and is steered right (phi_t < 0 first).
    let first_active = rec.phi_t.iter().position(|p| *p != 0.0).unwrap();
    assert!(rec.phi_t[first_active] < 0.0);
    // The head's own sideways recoil in straight open-loop swimming: the
    // spread of its lateral position about the (linear) mean line over 50 s.
    let open = run_trial(
        &robot,
        &TrialConfig {
            duration: 100.0,
            ..Default::default()
        },
    )
    .unwrap();
    let (ts, ys): (Vec<f64>, Vec<f64>) = open
        .time
        .iter()
        .zip(&open.head_pose)
        .filter(|(t, _)| **t >= 50.0)
        .map(|(t, p)| (*t, p[2]))
        .unzip();
    let n = ts.len() as f64;
    let (tm, ym) = (ts.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let slope = ts
        .iter()
        .zip(&ys)
        .map(|(t, y)| (t - tm) * (y - ym))
        .sum::<f64>()
        / ts.iter().map(|t| (t - tm).powi(2)).sum::<f64>();
    let recoil = ts
        .iter()
        .zip(&ys)
        .map(|(t, y)| (y - ym - slope * (t - tm)).abs())
        .fold(0.0, f64::max);
    println!("open-loop head recoil: +-{recoil:.4} m");
    // Settles: the late oscillation is no larger than the recoil (+20 %), is an
    // oscillation about the path (both signs, centred), and the beat-averaged
    // head position lies on the path.
    assert!(
        lo > -1.2 * recoil && hi < 1.2 * recoil,
        "[{lo}, {hi}] vs {recoil}"
    );
    assert!(recoil < 0.06, "recoil {recoil}");
    assert!(lo < 0.0 && hi > 0.0);
    assert!(mean_late.abs() < 0.01, "mean {mean_late}");
    let avg_off = rec
        .time
        .iter()
        .zip(&rec.mean_position)
        .filter(|(t, _)| **t >= 150.0)
        .map(|(_, p)| p[1].abs())
        .fold(0.0, f64::max);
    println!("beat-averaged head |e| over [150, 200] s <= {avg_off:.4} m");
    assert!(avg_off < 0.01, "averaged offset {avg_off}");
    // The heading settles on the path direction.
    let th = rec.mean_theta.last().unwrap();
    assert!(th.abs() < 0.03, "mean heading {th}");
}

#[test]
fn speed_pi_settles_the_beat_averaged_speed_at_a_reachable_set_point() {
    let robot = six_link(WaveShape::Fractional);
    let v_ref = 0.025;
    let mut cfg = FollowConfig {
        path: PathSpec::Waypoints(vec![[0.0, 0.0], [20.0, 0.0]]),
        t_max: 120.0,
        ..Default::default()
    };
    cfg.guidance.speed.enabled = true;
    cfg.guidance.speed.v_ref = v_ref;
    let res = run_follow(&robot, &cfg).unwrap();
    let rec = &res.record;
    let late: Vec<usize> = (0..rec.time.len())
        .filter(|&i| rec.time[i] >= 90.0)
        .collect();
    let vmax = late
        .iter()
        .map(|&i| (rec.forward_speed[i] - v_ref).abs())
        .fold(0.0, f64::max);
    let a_end = *rec.alpha_w.last().unwrap();
    let a_spread = late
        .iter()
        .map(|&i| (rec.alpha_w[i] - a_end).abs())
        .fold(0.0, f64::max);
    println!(
        "speed error over [90, 120] s <= {:.3} mm/s; alpha_w = {a_end:.4} (spread {a_spread:.4})",
        vmax * 1e3
    );
    assert!(vmax < 5e-4, "speed error {vmax}");
    assert!(a_end > 0.05 && a_end < 0.95 && a_spread < 0.03);
    // Independent check on the open-loop speed map: swimming straight at the
    // settled alpha_w gives the set-point speed.
    let mut open = robot.clone();
    open.waveform.alpha_w = a_end;
    let mut sw = Swimmer::from_config(&open).unwrap();
    let reference = WaveformReference::new(&open.waveform, &sw.links().length).unwrap();
    let (_, s) = run_prescribed(&mut sw, &reference, &RunOptions::default()).unwrap();
    println!(
        "open loop at alpha_w = {a_end:.4}: {:.3} mm/s",
        s.forward_speed * 1e3
    );
    assert!(
        (s.forward_speed - v_ref).abs() < 1e-3,
        "{}",
        s.forward_speed
    );
}

#[test]
fn thesis_path_is_completed_and_energy_balances() {
    // Figure 6.7's waypoints, default controller, harmonic wave.
    let robot = six_link(WaveShape::Harmonic);
    let res = run_follow(&robot, &FollowConfig::default()).unwrap();
    let m = &res.metrics;
    println!("{}", serde_json::to_string(m).unwrap());
    assert_eq!((m.reached, m.total), (6, 6));
    assert!(m.completed && m.time < 400.0, "time {}", m.time);
    // At low Re all joint work is dissipated in the fluid (MODEL.md section 3).
    assert!((m.energy - m.dissipated_energy).abs() < 1e-9 * m.energy);
    assert!(m.energy > 0.0 && m.path_length_swum > 0.5 * m.path_length);
    assert!(m.max_abs_cross_track >= m.mean_abs_cross_track);
    // Waypoints are switched in order, one at a time.
    let t = &res.record.target;
    assert!(t.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1));
}

#[test]
fn bad_configs_name_the_field() {
    let robot = six_link(WaveShape::Harmonic);
    let field = |r: flagellum_core::Result<flagellum_core::follow::FollowResult>| match r {
        Err(Error::InvalidConfig { field, .. }) => field,
        Err(e) => panic!("{e:?}"),
        Ok(_) => panic!("accepted"),
    };
    let mut c = FollowConfig::default();
    c.guidance.heading.lookahead = -1.0;
    assert_eq!(field(run_follow(&robot, &c)), "guidance.heading.lookahead");
    let mut c = FollowConfig::default();
    c.guidance.acceptance_radius = 0.0;
    assert_eq!(field(run_follow(&robot, &c)), "guidance.acceptance_radius");
    let c = FollowConfig {
        path: PathSpec::Waypoints(vec![[0.0, 0.0]]),
        ..Default::default()
    };
    assert_eq!(field(run_follow(&robot, &c)), "path.waypoints");
    let mut c = FollowConfig::default();
    c.guidance.speed.enabled = true;
    assert_eq!(field(run_follow(&robot, &c)), "guidance.speed.enabled");
    let c = FollowConfig {
        t_max: 0.0,
        ..Default::default()
    };
    assert_eq!(field(run_follow(&robot, &c)), "t_max");
    match from_json::<FollowConfig>(r#"{"guidance": {"heading": {"lookahed": 0.3}}}"#) {
        Err(Error::InvalidConfig { field, .. }) => assert_eq!(field, "guidance.heading.lookahed"),
        other => panic!("{other:?}"),
    }
    let c: FollowConfig = from_json(
        r#"{"path": {"waypoints": [[0, 0], [1, 0]]}, "guidance": {"heading": {"k_ph": 2.0}}}"#,
    )
    .unwrap();
    assert_eq!(c.guidance.heading.k_ph, Some(2.0));
}
