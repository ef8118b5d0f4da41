//! The path tasks' accuracy-controlled integration against the reference, a
//! fixed RK4 step of 1e-4 s (issue 9): from a seeded state, 40 decisions of
//! seeded random actions with the defaults stay within 1e-5 m of head position
//! and 1e-5 rad of head angle of it, in every action mode of both tasks. And
//! the energy integrated over every physics step equals the fine-step one.

use flagellum_core::env::{ActionMode, PathEnv, PathFollowingConfig, path_info_index};
use rand::{RngExt, SeedableRng};

/// (theta_head, x, y) and the decision's dissipated energy after each of 40 decisions.
fn run(mut cfg: PathFollowingConfig, fixed_dt: Option<f64>) -> Vec<[f64; 4]> {
    cfg.fixed_dt = fixed_dt;
    cfg.max_episode_steps = 0;
    cfg.corridor = 100.0;
    let mut env = PathEnv::new(cfg).unwrap();
    let mut obs = vec![0.0; env.obs_dim()];
    env.reset(Some(7), &mut obs).unwrap();
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(11);
    let idx = ["theta_head", "x_position", "y_position", "energy"].map(path_info_index);
    let mut out = vec![];
    for _ in 0..40 {
        let a: Vec<f32> = (0..env.action_dim())
            .map(|_| rng.random_range(-1.0f32..=1.0))
            .collect();
        let o = env.step(&a, &mut obs).unwrap();
        assert!(o.reward.is_finite());
        out.push(idx.map(|i| env.info()[i]));
        if o.terminated || o.truncated {
            break;
        }
    }
    out
}

fn check(cfg: PathFollowingConfig, label: &str) {
    let reference = run(cfg.clone(), Some(1e-4));
    let default = run(cfg, None);
    assert_eq!(reference.len(), default.len(), "{label}: episode lengths");
    assert!(
        reference.len() >= 20,
        "{label}: ended after {} decisions",
        reference.len()
    );
    let (mut pos, mut ang, mut energy) = (0.0f64, 0.0f64, 0.0f64);
    for (r, d) in reference.iter().zip(&default) {
        ang = ang.max((r[0] - d[0]).abs());
        pos = pos.max((r[1] - d[1]).hypot(r[2] - d[2]));
        assert!(r[3] > 0.0, "{label}: a decision dissipated {} J", r[3]);
        energy = energy.max((r[3] - d[3]).abs() / r[3]);
    }
    assert!(pos < 1e-5, "{label}: head position off by {pos:e} m");
    assert!(ang < 1e-5, "{label}: head angle off by {ang:e} rad");
    // Each decision's dissipated energy to 0.1 % of the fine-step integral.
    assert!(
        energy < 1e-3,
        "{label}: a decision's energy off by {energy:e} (relative)"
    );
    println!("{label}: {pos:.1e} m, {ang:.1e} rad, energy {energy:.1e} relative");
}

#[test]
fn path_following_default_integration_matches_the_fine_step() {
    for mode in [
        ActionMode::Waveform,
        ActionMode::Heading,
        ActionMode::Joint,
        ActionMode::Torque,
    ] {
        let cfg = PathFollowingConfig {
            action_mode: mode,
            ..PathFollowingConfig::default()
        };
        check(cfg, &format!("PathFollowing {mode:?}"));
    }
}

#[test]
fn vessel_navigation_default_integration_matches_the_fine_step() {
    for mode in [
        ActionMode::Waveform,
        ActionMode::Heading,
        ActionMode::Joint,
        ActionMode::Torque,
    ] {
        let cfg = PathFollowingConfig {
            action_mode: mode,
            ..PathFollowingConfig::vessel_navigation()
        };
        check(cfg, &format!("VesselNavigation {mode:?}"));
    }
}

/// The episode clock counts sub-steps instead of summing them: after k
/// decisions `info["time"]` is k control_dt to the last bit (the old sum of
/// 0.05 s steps drifted by ~5e-14 s a decision), on both tasks, with and
/// without a cardiac phase offset.
#[test]
fn the_episode_clock_does_not_drift() {
    for mut cfg in [
        PathFollowingConfig::default(),
        PathFollowingConfig::vessel_navigation(),
    ] {
        cfg.max_episode_steps = 0;
        cfg.corridor = 100.0;
        let mut env = PathEnv::new(cfg.clone()).unwrap();
        let mut obs = vec![0.0; env.obs_dim()];
        env.reset(Some(3), &mut obs).unwrap();
        let t = path_info_index("time");
        for k in 1..=300 {
            let o = env.step(&[0.0, 0.0], &mut obs).unwrap();
            let time = env.info()[t];
            if o.terminated {
                // The last decision stops at the sub-step that ended the episode.
                let h = cfg.inner_dt;
                assert_eq!(time, (time / h).round() * h, "decision {k}");
                assert!(time <= k as f64 * cfg.control_dt);
                break;
            }
            assert_eq!(time, k as f64 * cfg.control_dt, "decision {k}");
        }
    }
}
