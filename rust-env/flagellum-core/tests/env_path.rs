//! The `PathFollowing` environment: seeding, progress bookkeeping, success,
//! corridor exit, and an LOS law acting through the observation completing
//! the default episode.

use flagellum_core::env::{
    PATH_INFO_KEYS, PathConfig, PathEnv, PathFollowingConfig, Task, path_obs_bounds,
};

fn info(env: &PathEnv, key: &str) -> f64 {
    env.info()[PATH_INFO_KEYS.iter().position(|k| *k == key).unwrap()]
}

/// Runs `policy(obs) -> action` to the episode's end; returns (steps, return).
pub fn run(env: &mut PathEnv, seed: u64, policy: impl Fn(&[f32]) -> Vec<f32>) -> (u64, f64) {
    let mut obs = vec![0f32; env.obs_dim()];
    let (lo, hi) = path_obs_bounds(6, env.vessel().is_some());
    env.reset(Some(seed), &mut obs).unwrap();
    let mut ret = 0.0;
    loop {
        let out = env.step(&policy(&obs), &mut obs).unwrap();
        ret += out.reward;
        for i in 0..obs.len() {
            assert!(
                obs[i].is_finite() && obs[i] >= lo[i] && obs[i] <= hi[i],
                "obs[{i}] = {}",
                obs[i]
            );
        }
        if out.terminated || out.truncated {
            return (info(env, "elapsed_steps") as u64, ret);
        }
    }
}

/// The LOS law [4.53-4.54] acting on the observation: phi_t = -K (theta_bar - theta_LOS).
fn los_policy(obs: &[f32]) -> Vec<f32> {
    let err = obs[4].atan2(obs[5]);
    vec![-0.6, (-1.5 * err / 0.8).clamp(-1.0, 1.0)]
}

#[test]
fn los_law_completes_the_default_episode() {
    let mut env = PathEnv::new(PathFollowingConfig::default()).unwrap();
    let (steps, ret) = run(&mut env, 0, los_policy);
    assert_eq!(
        info(&env, "success"),
        1.0,
        "after {steps} steps, return {ret}"
    );
    assert_eq!(info(&env, "waypoints_reached"), 4.0);
    assert!(ret > 4.0, "four bonuses plus progress, got {ret}");
    println!(
        "LOS: {steps} decisions ({} s), return {ret:.3}",
        steps as f64 * 0.5
    );
}

#[test]
fn straight_path_progress_adds_up_and_succeeds() {
    let cfg = PathFollowingConfig {
        path: PathConfig {
            n_segments: 1,
            min_length: 0.6,
            max_length: 0.6,
            max_turn_deg: 0.0,
            ..PathConfig::default()
        },
        reset_noise_scale: 0.0,
        cross_track_weight: 0.0,
        ..PathFollowingConfig::default()
    };
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0f32; env.obs_dim()];
    env.reset(Some(3), &mut obs).unwrap();
    assert_eq!(env.waypoints(), vec![[0.0, 0.0], [0.6, 0.0]]);
    let l = env.body_length();
    let mut progress = 0.0;
    let mut last_along = 0.0;
    loop {
        let out = env.step(&[-1.0, 0.0], &mut obs).unwrap();
        progress += info(&env, "reward_progress");
        if out.terminated {
            break;
        }
        last_along = info(&env, "along_track");
        assert!(!out.truncated);
    }
    assert_eq!(info(&env, "success"), 1.0);
    assert_eq!(info(&env, "reward_waypoint"), 1.0);
    // The summed progress is the net along-track distance (m / L); the last
    // decision crossed into the acceptance circle (r_a = 0.1 m) or the half-plane.
    assert!(
        progress * l > last_along && progress * l > 0.6 - 0.1 - 1e-9,
        "{progress}"
    );
    // Straight stroke, no turning offset: the head stays near the line, up to
    // the gait's recoil veer (docs/vessel.md) and the start transient of alpha_w
    // 0.5 -> 0 over the first decision (measured 7.3 cm after 0.6 m).
    let e = info(&env, "cross_track");
    assert!(e.abs() < 0.1, "cross-track {e}");
}

#[test]
fn full_turn_leaves_the_corridor() {
    let mut env = PathEnv::new(PathFollowingConfig::default()).unwrap();
    let (steps, ret) = run(&mut env, 1, |_| vec![-1.0, 1.0]);
    assert_eq!(info(&env, "success"), 0.0);
    assert_eq!(info(&env, "reward_corridor"), -10.0, "after {steps} steps");
    assert!(info(&env, "cross_track").abs() > 0.5);
    assert!(ret < 0.0);
}

#[test]
fn seeds_reproduce_paths_and_episodes() {
    let mut env = PathEnv::new(PathFollowingConfig::default()).unwrap();
    let mut a = vec![0f32; env.obs_dim()];
    let mut b = vec![0f32; env.obs_dim()];
    env.reset(Some(5), &mut a).unwrap();
    let p5 = env.waypoints();
    let o5: Vec<_> = (0..4)
        .map(|_| {
            env.step(&[0.0, 0.3], &mut a).unwrap();
            a.clone()
        })
        .collect();
    env.reset(Some(5), &mut b).unwrap();
    assert_eq!(env.waypoints(), p5);
    let o5b: Vec<_> = (0..4)
        .map(|_| {
            env.step(&[0.0, 0.3], &mut b).unwrap();
            b.clone()
        })
        .collect();
    assert_eq!(o5, o5b);
    env.reset(Some(6), &mut b).unwrap();
    assert_ne!(env.waypoints(), p5);
    assert_eq!(p5.len(), 5);
}

#[test]
fn bad_config_is_named() {
    let e = PathFollowingConfig::from_json_for(r#"{"control_dt": 0}"#, Task::PathFollowing)
        .and_then(PathEnv::new)
        .err()
        .unwrap();
    assert!(e.to_string().contains("control_dt"), "{e}");
    let e = PathFollowingConfig::from_json_for(
        r#"{"robot": {"waveform": {"shape": "harmonic"}}}"#,
        Task::PathFollowing,
    )
    .and_then(PathEnv::new)
    .err()
    .unwrap();
    assert!(e.to_string().contains("robot.waveform.shape"), "{e}");
}
