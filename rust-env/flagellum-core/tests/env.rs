//! The `Swim` environment and its batch: parity of the batch with single
//! environments, determinism, seeding, bounds, failure handling, and physics
//! checks of the task (joint-stop equilibrium, mirror symmetry, stroke reversal).

mod common;

use common::{Bufs, check_parity};
use flagellum_core::Error;
use flagellum_core::config::Model;
use flagellum_core::env::{
    AutoresetMode, BatchEnv, INFO_KEYS, N_INFO, SwimConfig, SwimEnv, obs_bounds,
};
use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};

fn info(key: &str) -> usize {
    INFO_KEYS.iter().position(|k| *k == key).unwrap()
}

fn random_actions(rng: &mut Xoshiro256PlusPlus, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.random_range(-1.0f32..=1.0)).collect()
}

fn short_cfg(steps: u64) -> SwimConfig {
    SwimConfig {
        max_episode_steps: steps,
        ..SwimConfig::default()
    }
}

/// Runs a batch of 5 for `k` steps and checks every row against a single env
/// driven with NEXT_STEP or SAME_STEP semantics by hand ([`check_parity`]).
fn check_swim_parity(cfg: &SwimConfig, mode: AutoresetMode, threads: usize, k: usize) {
    let seeds: Vec<u64> = (0..5).map(|i| 100 + 7 * i).collect();
    let env = SwimEnv::new(cfg.clone()).unwrap();
    let ended = check_parity(&env, mode, threads, &seeds, 9, k);
    assert!(ended >= 5, "the run must cross episode ends, got {ended}");
}

#[test]
fn batch_equals_single_envs_next_step() {
    check_swim_parity(&short_cfg(17), AutoresetMode::NextStep, 1, 60);
    check_swim_parity(&short_cfg(17), AutoresetMode::NextStep, 2, 60);
}

#[test]
fn batch_equals_single_envs_same_step() {
    check_swim_parity(&short_cfg(13), AutoresetMode::SameStep, 2, 60);
    let mut medium = short_cfg(13);
    medium.robot.model = Model::MediumRe;
    check_swim_parity(&medium, AutoresetMode::SameStep, 1, 40);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let cfg = short_cfg(25);
    let m = 37;
    let seeds: Vec<u64> = (0..m as u64).collect();
    let mut runs = Vec::new();
    for threads in [1, 2, 3] {
        let mut batch = BatchEnv::new(&cfg, m, threads, AutoresetMode::NextStep).unwrap();
        let mut b = Bufs::new(m, batch.obs_dim(), N_INFO);
        batch.reset(Some(&seeds), &mut b.view()).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut trace = Vec::new();
        for _ in 0..60 {
            let acts = random_actions(&mut rng, m * batch.action_dim());
            batch.step(&acts, &mut b.view()).unwrap();
            trace.extend_from_slice(&b.obs);
            trace.extend(b.reward.iter().map(|r| *r as f32));
        }
        runs.push(trace);
    }
    assert_eq!(runs[0], runs[1]);
    assert_eq!(runs[0], runs[2]);
}

#[test]
fn seeds_reproduce_and_differ() {
    let mut env = SwimEnv::new(SwimConfig::default()).unwrap();
    let d = env.obs_dim();
    let (mut o1, mut o2, mut o3) = (vec![0f32; d], vec![0f32; d], vec![0f32; d]);
    env.reset(Some(42), &mut o1).unwrap();
    let p1 = env.state().to_vec();
    env.reset(Some(42), &mut o2).unwrap();
    assert_eq!(o1, o2);
    assert_eq!(p1, env.state());
    env.reset(Some(43), &mut o3).unwrap();
    assert_ne!(o1, o3);
    // Unseeded resets continue the stream: a new start each time.
    env.reset(None, &mut o2).unwrap();
    assert_ne!(o1, o2);
    // Reset noise: head angle, joint angles in +-0.1 rad, head position in +-0.1 L.
    let cfg = SwimConfig::default();
    for s in 0..50 {
        env.reset(Some(s), &mut o1).unwrap();
        let z = env.state();
        assert!(z[2].abs() <= 0.1 && (z[1] - z[0]).abs() <= 0.1 && (z[2] - z[1]).abs() <= 0.1);
        let l = env.swimmer().body_length();
        assert!(z[3].abs() <= 0.1 * l && z[4].abs() <= 0.1 * l);
        assert_eq!(env.config().reset_noise_scale, cfg.reset_noise_scale);
    }
}

/// 10^5 steps of bang-bang and random actions: no NaN, no clipping, no failure.
fn extreme_rollout(cfg: SwimConfig, steps: usize) {
    let mut env = SwimEnv::new(cfg).unwrap();
    let d = env.obs_dim();
    let (lo, hi) = obs_bounds(env.swimmer().n_links());
    let mut obs = vec![0f32; d];
    env.reset(Some(1), &mut obs).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut act = vec![0f32; env.action_dim()];
    for k in 0..steps {
        for a in act.iter_mut() {
            *a = match (k / 13) % 3 {
                0 => {
                    if rng.random::<bool>() {
                        1.0
                    } else {
                        -1.0
                    }
                }
                1 => rng.random_range(-1.0..=1.0),
                _ => rng.random_range(-50.0..=50.0), // out of range: clipped to +-1
            };
        }
        let out = env.step(&act, &mut obs).unwrap();
        assert!(
            !out.terminated,
            "failure at step {k}: {:?}",
            env.failure_message()
        );
        assert!(out.reward.is_finite());
        assert_eq!(env.info()[info("obs_clipped")], 0.0, "clipped at step {k}");
        for i in 0..d {
            assert!(obs[i].is_finite() && obs[i] >= lo[i] && obs[i] <= hi[i]);
        }
        if out.truncated {
            env.reset(None, &mut obs).unwrap();
        }
    }
}

#[test]
fn no_nan_and_in_bounds_low_re() {
    extreme_rollout(SwimConfig::default(), 100_000);
}

#[test]
fn no_nan_and_in_bounds_medium_re() {
    let mut cfg = SwimConfig::default();
    cfg.robot.model = Model::MediumRe;
    extreme_rollout(cfg, 100_000);
}

#[test]
fn no_nan_and_in_bounds_six_link() {
    let cfg = SwimConfig {
        robot: flagellum_core::config::builtin("six_link").unwrap(),
        ..SwimConfig::default()
    };
    extreme_rollout(cfg, 20_000);
}

#[test]
fn numerical_failure_ends_the_episode_without_nan() {
    // A stop far too stiff for the physics step: RK4 diverges.
    let cfg = SwimConfig {
        max_torque: 10.0,
        joint_limit: 0.2,
        frame_skip: 1,
        ..SwimConfig::default()
    };
    let mut env = SwimEnv::new(cfg).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    let mut failed = false;
    for _ in 0..50 {
        let out = env.step(&[1.0, -1.0], &mut obs).unwrap();
        assert!(obs.iter().all(|v| v.is_finite()));
        assert!(out.reward.is_finite());
        if out.terminated {
            failed = true;
            break;
        }
    }
    assert!(failed, "the stiff stop should make RK4 diverge");
    assert_eq!(env.info()[info("failure")], 1.0);
    assert!(env.failure_message().unwrap().contains("numerical failure"));
    assert!(env.state().iter().all(|v| v.is_finite()));
    // Stepping a finished episode is an error, not a silent continuation.
    assert!(matches!(
        env.step(&[0.0, 0.0], &mut obs),
        Err(Error::InvalidInput { .. })
    ));
}

#[test]
fn time_limit_truncates_exactly() {
    let mut env = SwimEnv::new(short_cfg(7)).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    for k in 1..=7 {
        let out = env.step(&[0.3, -0.2], &mut obs).unwrap();
        assert_eq!(out.truncated, k == 7);
        assert!(!out.terminated);
        assert_eq!(env.info()[info("elapsed_steps")], k as f64);
    }
}

#[test]
fn constant_torque_settles_at_limit_plus_torque_over_stiffness() {
    // Low Re, torque held: the stop balances it at alpha_lim + u / k_lim.
    let cfg = SwimConfig {
        reset_noise_scale: 0.0,
        max_episode_steps: 0,
        ..SwimConfig::default()
    };
    let (lim, k) = (cfg.joint_limit, 10.0 * cfg.max_torque);
    let mut env = SwimEnv::new(cfg.clone()).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(None, &mut obs).unwrap();
    for _ in 0..400 {
        env.step(&[1.0, -0.5], &mut obs).unwrap();
    }
    let z = env.state();
    let want = [lim + cfg.max_torque / k, -(lim + 0.5 * cfg.max_torque / k)];
    for (j, w) in want.iter().enumerate() {
        let alpha = z[j + 1] - z[j];
        assert!((alpha - w).abs() < 1e-6, "joint {j}: {alpha} vs {w}");
        assert!((f64::from(obs[2 + j]) - w).abs() < 1e-6);
        // At rest: the joint rates vanish.
        assert!(obs[7 + j].abs() < 1e-4);
    }
}

#[test]
fn zero_action_from_straight_pose_stays_put() {
    let cfg = SwimConfig {
        reset_noise_scale: 0.0,
        ..SwimConfig::default()
    };
    let mut env = SwimEnv::new(cfg).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(None, &mut obs).unwrap();
    for _ in 0..20 {
        let out = env.step(&[0.0, 0.0], &mut obs).unwrap();
        assert_eq!(out.reward, 0.0);
    }
    assert!(env.state().iter().all(|v| *v == 0.0));
}

/// Net x displacement of the head under torques u_k = sin(w t + k phase).
fn stroke_displacement(cfg: &SwimConfig, phase: f64, mirror: bool) -> (f64, f64, Vec<f64>) {
    let mut env = SwimEnv::new(cfg.clone()).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(None, &mut obs).unwrap();
    let s = if mirror { -1.0 } else { 1.0 };
    let w = 2.0 * std::f64::consts::PI / 1.0;
    let mut rewards = 0.0;
    for k in 0..500 {
        let t = k as f64 * cfg.control_dt;
        let a = [
            (s * (w * t).sin()) as f32,
            (s * (w * t + phase).sin()) as f32,
        ];
        rewards += env.step(&a, &mut obs).unwrap().reward;
    }
    let z = env.state().to_vec();
    (z[3], rewards, z)
}

#[test]
fn mirror_symmetry_and_stroke_reversal() {
    let cfg = SwimConfig {
        reset_noise_scale: 0.0,
        ctrl_cost_weight: 0.0,
        max_episode_steps: 0,
        ..SwimConfig::default()
    };
    let (dx, ret, z) = stroke_displacement(&cfg, 1.2, false);
    // Mirroring every torque mirrors the motion about the x axis.
    let (dxm, _, zm) = stroke_displacement(&cfg, 1.2, true);
    assert!((dx - dxm).abs() < 1e-12 * dx.abs().max(1e-3));
    for i in 0..3 {
        assert!((z[i] + zm[i]).abs() < 1e-9, "angle {i}");
    }
    assert!((z[4] + zm[4]).abs() < 1e-9);
    // A travelling torque wave swims, and the sum of rewards is the net
    // progress in body lengths per second of decisions.
    let l = 0.3;
    assert!(dx.abs() > 0.01 * l, "dx = {dx}");
    let ctrl_dt = cfg.control_dt;
    assert!((ret * ctrl_dt * l - dx).abs() < 1e-9 * l, "{ret} vs {dx}");
    // Reversing the phase lag reverses the direction (a Purcell-type
    // swimmer: the reversed stroke sequence swims the other way).
    let (dxr, _, _) = stroke_displacement(&cfg, -1.2, false);
    assert!(dx * dxr < 0.0, "{dx} vs {dxr}");
}

#[test]
fn bad_config_and_inputs_are_named() {
    let e = SwimConfig::from_json(r#"{"control_dt": -1}"#)
        .and_then(SwimEnv::new)
        .unwrap_err();
    assert!(e.to_string().contains("control_dt"), "{e}");
    let e = SwimConfig::from_json(r#"{"contrl_dt": 1}"#).unwrap_err();
    assert!(e.to_string().contains("contrl_dt"), "{e}");
    let e = SwimConfig::from_json(r#"{"robot": {"body": {"n_links": 1}}}"#)
        .and_then(SwimEnv::new)
        .unwrap_err();
    assert!(e.to_string().contains("body.n_links"), "{e}");
    let mut env = SwimEnv::new(SwimConfig::default()).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(Some(0), &mut obs).unwrap();
    assert!(env.step(&[f32::NAN, 0.0], &mut obs).is_err());
    assert!(env.step(&[0.0], &mut obs).is_err());
    let mut batch = BatchEnv::new(&SwimConfig::default(), 3, 2, AutoresetMode::NextStep).unwrap();
    let mut b = Bufs::new(3, batch.obs_dim(), N_INFO);
    batch.reset(None, &mut b.view()).unwrap();
    let e = batch.step(&[0.0; 5], &mut b.view()).unwrap_err();
    assert!(e.to_string().contains("actions"), "{e}");
    assert!(BatchEnv::new(&SwimConfig::default(), 0, 1, AutoresetMode::NextStep).is_err());
}
