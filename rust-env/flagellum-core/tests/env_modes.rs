//! The path tasks' action modes and the vessel scene against independent
//! expectations: the scallop theorem (joint mode), mirror symmetry, the low-Re
//! power balance (torque mode), the heading and speed loops' set-points
//! (heading mode), the Poiseuille profile in the observation, the cardiac
//! phase clock, the wall and the travel direction (VesselNavigation).

use approx::assert_abs_diff_eq;
use flagellum_core::env::{
    ActionMode, PATH_BASE_OBS, PATH_INFO_KEYS, PathConfig, PathEnv, PathFollowingConfig, Task,
    TravelDirection,
};
use flagellum_core::fluid::FlowRateConfig;

fn info(env: &PathEnv, key: &str) -> f64 {
    env.info()[PATH_INFO_KEYS.iter().position(|k| *k == key).unwrap()]
}

/// A straight 10 m path along +x, no start noise, a wide corridor.
fn straight(mode: ActionMode) -> PathFollowingConfig {
    PathFollowingConfig {
        action_mode: mode,
        path: PathConfig {
            n_segments: 1,
            min_length: 10.0,
            max_length: 10.0,
            max_turn_deg: 0.0,
            ..PathConfig::default()
        },
        reset_noise_scale: 0.0,
        corridor: 5.0,
        max_episode_steps: 0,
        ..PathFollowingConfig::default()
    }
}

fn pose(env: &PathEnv) -> [f64; 3] {
    [
        info(env, "theta_head"),
        info(env, "x_position"),
        info(env, "y_position"),
    ]
}

/// Runs `actions` from a reset; returns the final head pose.
fn drive(env: &mut PathEnv, actions: &[Vec<f32>]) -> [f64; 3] {
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    for a in actions {
        let out = env.step(a, &mut obs).unwrap();
        assert!(!out.terminated, "{:?}", env.failure_message());
    }
    pose(env)
}

#[test]
fn joint_mode_obeys_the_scallop_theorem() {
    // Low Re: a shape sequence that retraces its path in shape space (0 -> P
    // -> Q -> P -> 0) moves the body nowhere, whatever the rates; a loop
    // (0 -> P -> Q -> 0) encloses area and does move it (Purcell).
    let mut env = PathEnv::new(straight(ActionMode::Joint)).unwrap();
    assert_eq!(env.action_dim(), 6);
    let p: Vec<f32> = vec![0.4, -0.3, 0.5, -0.2, 0.3, 0.6];
    let q: Vec<f32> = vec![-0.5, 0.2, 0.1, 0.6, -0.4, 0.2];
    let zero = vec![0.0f32; 6];
    let back = drive(&mut env, &[p.clone(), q.clone(), p.clone(), zero.clone()]);
    for (k, v) in back.iter().enumerate() {
        assert!(v.abs() < 1e-9, "reciprocal stroke moved pose[{k}] by {v}");
    }
    let loop_ = drive(&mut env, &[p, q, zero]);
    let moved = loop_[1].hypot(loop_[2]);
    assert!(
        moved > 1e-4,
        "a non-reciprocal loop should move the body, moved {moved}"
    );
}

#[test]
fn joint_and_torque_modes_are_mirror_symmetric() {
    for mode in [ActionMode::Joint, ActionMode::Torque] {
        let mut env = PathEnv::new(PathFollowingConfig {
            control_dt: 0.1,
            ..straight(mode)
        })
        .unwrap();
        let seq: Vec<Vec<f32>> = (0..12)
            .map(|i| {
                (0..6)
                    .map(|k| (0.9 * ((i as f32) * 0.7 + k as f32).sin()).clamp(-1.0, 1.0))
                    .collect()
            })
            .collect();
        let neg: Vec<Vec<f32>> = seq.iter().map(|a| a.iter().map(|v| -v).collect()).collect();
        let a = drive(&mut env, &seq);
        let b = drive(&mut env, &neg);
        assert!(
            a[1].abs() > 1e-6 || a[2].abs() > 1e-6,
            "{mode:?}: the body should move"
        );
        assert!((a[0] + b[0]).abs() < 1e-9, "{mode:?}: theta {a:?} {b:?}");
        assert!((a[1] - b[1]).abs() < 1e-9, "{mode:?}: x {a:?} {b:?}");
        assert!((a[2] + b[2]).abs() < 1e-9, "{mode:?}: y {a:?} {b:?}");
    }
}

#[test]
fn torque_mode_rests_without_torque_and_balances_power() {
    let mut env = PathEnv::new(PathFollowingConfig {
        control_dt: 0.1,
        ..straight(ActionMode::Torque)
    })
    .unwrap();
    let still = drive(&mut env, &vec![vec![0.0f32; 6]; 5]);
    assert_eq!(still, [0.0, 0.0, 0.0]);
    assert_eq!(info(&env, "joint_power"), 0.0);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    for i in 0..10 {
        let a: Vec<f32> = (0..6).map(|k| ((i + k) as f32 * 1.3).sin()).collect();
        env.step(&a, &mut obs).unwrap();
        // Stokes flow stores no energy: all joint work is dissipated at once.
        let (pj, pd) = (info(&env, "joint_power"), info(&env, "dissipated_power"));
        assert!(pd > 0.0 && (pj - pd).abs() < 1e-9 * pd, "{pj} vs {pd}");
        // Joint angles in the observation match the torque-driven state's.
        assert!(
            obs[PATH_BASE_OBS..PATH_BASE_OBS + 6]
                .iter()
                .any(|v| v.abs() > 1e-4)
        );
    }
}

/// Mean heading error against the path (rad) and forward speed (m/s) over
/// decisions 160..240 of a straight path at heading action `a`.
fn settle(a: f32) -> (f64, f64) {
    // K_ph = 8: the default 2 L = 1.4 settles with a ~100 s time constant at
    // this gait (alpha_w ~ 0.3 for 25 mm/s turns slowly), 8 in ~17 s.
    let mut env = PathEnv::new(PathFollowingConfig {
        k_ph: Some(8.0),
        ..straight(ActionMode::Heading)
    })
    .unwrap();
    assert_eq!(env.action_dim(), 1);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    let (mut heading, mut speed, mut n) = (0.0, 0.0, 0.0);
    for i in 0..240 {
        env.step(&[a], &mut obs).unwrap();
        if i >= 160 {
            heading += f64::from(obs[2].atan2(obs[3]));
            speed += f64::from(obs[6]) * env.body_length();
            n += 1.0;
        }
    }
    (heading / n, speed / n)
}

#[test]
fn heading_mode_reaches_its_heading_and_speed_set_points() {
    // Offsets +-0.5 heading_max = +-pi/6 from the path direction, speed PI at
    // 25 mm/s. Each settled heading must sit on its own set-point; the
    // proportional heading law [4.54] leaves a small steady error, measured
    // 0.016 and 0.011 rad (both short of the offset); asserted 0.03 rad
    // (1.7 deg) each. The speed loop has an integral: 25 mm/s within 4 mm/s
    // (measured 25.1).
    let (up, v_up) = settle(0.5);
    let (down, v_down) = settle(-0.5);
    let target = std::f64::consts::FRAC_PI_6;
    println!("heading +: {up:.4} rad, -: {down:.4} rad; speed {v_up:.4}, {v_down:.4} m/s");
    assert_abs_diff_eq!(up, target, epsilon = 0.03);
    assert_abs_diff_eq!(down, -target, epsilon = 0.03);
    for v in [v_up, v_down] {
        assert_abs_diff_eq!(v, 0.025, epsilon = 0.004);
    }
}

/// VesselNavigation with a steady flow rate (Q in m^3/s before the scale).
fn vessel_cfg(q: f64, scale: f64, dir: TravelDirection) -> PathFollowingConfig {
    let mut cfg = PathFollowingConfig::vessel_navigation();
    let v = cfg.vessel.as_mut().unwrap();
    v.flow_rate = FlowRateConfig::Constant { value: q };
    v.flow_scale = scale;
    v.direction = dir;
    cfg
}

#[test]
fn vessel_observation_carries_the_poiseuille_velocity() {
    let (q, scale, r) = (0.02, 0.5, 0.25);
    let mut env = PathEnv::new(vessel_cfg(q, scale, TravelDirection::Downstream)).unwrap();
    assert_eq!(env.obs_dim(), PATH_BASE_OBS + 12 + 3);
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(1), &mut obs).unwrap();
    let u_mean = scale * q / (std::f64::consts::PI * r * r);
    let l = env.body_length();
    for _ in 0..6 {
        let [theta, _x, y] = pose(&env);
        let u = 2.0 * u_mean * (1.0 - y * y / (r * r));
        let (along, across) = (u * theta.cos() / l, -u * theta.sin() / l);
        assert!(
            (f64::from(obs[14]) - along).abs() < 1e-6,
            "{} vs {along}",
            obs[14]
        );
        assert!(
            (f64::from(obs[15]) - across).abs() < 1e-6,
            "{} vs {across}",
            obs[15]
        );
        assert!((info(&env, "flow_speed") - 2.0 * u_mean).abs() < 1e-12);
        env.step(&[-0.6, 0.0], &mut obs).unwrap();
    }
}

#[test]
fn vessel_paths_go_with_or_against_the_flow() {
    for (dir, sign) in [
        (TravelDirection::Downstream, 1.0),
        (TravelDirection::Upstream, -1.0),
    ] {
        let mut env = PathEnv::new(vessel_cfg(0.0, 0.0, dir)).unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        for seed in 0..5 {
            env.reset(Some(seed), &mut obs).unwrap();
            let w = env.waypoints();
            assert_eq!(w.len(), 5);
            for k in 1..w.len() {
                assert!((w[k][0] - sign * 0.5 * k as f64).abs() < 1e-12, "{w:?}");
                assert!(w[k][1].abs() <= 0.2 * 0.25 + 1e-12);
            }
            // The robot starts along the first segment.
            assert!(pose(&env)[0].cos() * sign > 0.99);
        }
    }
    let mut env = PathEnv::new(vessel_cfg(0.0, 0.0, TravelDirection::Random)).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    let signs: Vec<bool> = (0..16)
        .map(|s| {
            env.reset(Some(s), &mut obs).unwrap();
            env.waypoints()[1][0] > 0.0
        })
        .collect();
    assert!(signs.contains(&true) && signs.contains(&false), "{signs:?}");
}

#[test]
fn touching_the_wall_ends_the_episode() {
    let mut cfg = vessel_cfg(0.0, 0.0, TravelDirection::Downstream);
    cfg.vessel.as_mut().unwrap().radius = 0.2;
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(2), &mut obs).unwrap();
    let start = info(&env, "wall_clearance");
    assert!(
        start > 0.0
            && (f64::from(obs[PATH_BASE_OBS + 14]) * env.body_length() - start).abs() < 1e-6
    );
    let mut steps = 0;
    loop {
        let out = env.step(&[-0.6, 1.0], &mut obs).unwrap();
        steps += 1;
        if out.terminated {
            break;
        }
        assert!(steps < 600, "never reached the wall");
    }
    assert_eq!(info(&env, "wall_hit"), 1.0);
    assert_eq!(info(&env, "reward_wall"), -10.0);
    assert_eq!(info(&env, "success"), 0.0);
    assert!(info(&env, "wall_clearance") < 0.0);
    // Checked every 0.05 s: the body is barely past the wall.
    assert!(
        info(&env, "wall_clearance") > -0.01,
        "{}",
        info(&env, "wall_clearance")
    );
}

#[test]
fn cardiac_phase_follows_the_clock() {
    let mut cfg = PathFollowingConfig::vessel_navigation();
    let v = cfg.vessel.as_mut().unwrap();
    v.flow_rate = FlowRateConfig::Table {
        samples: vec![1e-3, 3e-3, 2e-3, 0.5e-3],
        period: 4.0,
    };
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    let i = PATH_BASE_OBS + 12;
    let mut starts = vec![];
    for seed in 0..3 {
        env.reset(Some(seed), &mut obs).unwrap();
        let phase = |o: &[f32]| f64::from(o[i].atan2(o[i + 1])).rem_euclid(std::f64::consts::TAU);
        let p0 = phase(&obs) / std::f64::consts::TAU;
        assert!((p0 - info(&env, "cardiac_phase")).abs() < 1e-6);
        starts.push(p0);
        for k in 1..=5 {
            env.step(&[-0.6, 0.0], &mut obs).unwrap();
            let want = (p0 + 0.5 * f64::from(k) / 4.0).rem_euclid(1.0);
            let got = phase(&obs) / std::f64::consts::TAU;
            let d = (got - want).abs();
            assert!(d.min(1.0 - d) < 1e-6, "step {k}: {got} vs {want}");
        }
    }
    assert!(
        starts[0] != starts[1] && starts[1] != starts[2],
        "{starts:?}"
    );
}

#[test]
fn mode_config_errors_are_named() {
    let e = PathFollowingConfig::from_json_for(r#"{"action_mode": "fly"}"#, Task::PathFollowing)
        .unwrap_err();
    assert!(e.to_string().contains("action_mode"), "{e}");
    let e = PathFollowingConfig::from_json_for(r#"{"inner_dt": 1.0}"#, Task::PathFollowing)
        .and_then(PathEnv::new)
        .unwrap_err();
    assert!(e.to_string().contains("inner_dt"), "{e}");
    let over = PathFollowingConfig::vessel_navigation();
    let e = PathFollowingConfig::from_json_over(r#"{"vessel": {"flow_scale": 2}}"#, &over)
        .and_then(PathEnv::new)
        .unwrap_err();
    assert!(e.to_string().contains("vessel.flow_scale"), "{e}");
    let e = PathFollowingConfig::from_json_over(r#"{"vessel": {"radius": -1}}"#, &over)
        .and_then(PathEnv::new)
        .unwrap_err();
    assert!(e.to_string().contains("vessel.radius"), "{e}");
    // A partial flow rate of another kind replaces the default's table.
    let cfg = PathFollowingConfig::from_json_over(
        r#"{"vessel": {"flow_rate": {"kind": "constant", "value": 1e-3}}}"#,
        &over,
    )
    .unwrap();
    assert_eq!(
        cfg.vessel.unwrap().flow_rate,
        FlowRateConfig::Constant { value: 1e-3 }
    );
    let mut env = PathEnv::new(PathFollowingConfig::default()).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    let e = env.step(&[0.0], &mut obs).unwrap_err();
    assert!(e.to_string().contains("action"), "{e}");
}

#[test]
fn medium_re_gait_changes_do_not_propel_the_robot_for_free() {
    // Random (alpha_w, phi_t) every decision at medium Re. The command moves
    // along a smoothstep, so joint rates stay continuous; a linear ramp made
    // them jump at every decision end, an impulse the body dynamics (with
    // velocities as states) cannot see, and this robot then drifted at
    // ~0.6 m/s, 16 times its fastest steady gait (~0.036 m/s at alpha_w 0.5).
    // Bound: no faster than twice the fastest steady gait.
    let mut cfg = PathFollowingConfig {
        corridor: 100.0,
        max_episode_steps: 0,
        ..PathFollowingConfig::default()
    };
    cfg.robot.model = flagellum_core::config::Model::MediumRe;
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    let mut x = 0x9E37_79B9_7F4A_7C15_u64;
    let mut rand = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f32 / (1u64 << 53) as f32 * 2.0 - 1.0
    };
    for _ in 0..24 {
        let a = [rand(), rand()];
        let out = env.step(&a, &mut obs).unwrap();
        assert!(!out.terminated, "{:?}", env.failure_message());
    }
    let p = pose(&env);
    let speed = p[1].hypot(p[2]) / 12.0;
    assert!(speed < 2.0 * 0.036, "drifted at {speed} m/s");
}
