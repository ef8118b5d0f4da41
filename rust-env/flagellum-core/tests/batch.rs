//! The batch generic over its task: a `PathFollowing` batch reproduces M
//! single `PathEnv`s with the same seeds step for step in both autoreset
//! modes and on 1 and 2 threads, the dimensions come from the task, and a
//! step allocates nothing (counted by `allocation-counter`'s allocator).

mod common;

use common::{Bufs, check_parity};
use flagellum_core::env::{
    AutoresetMode, BatchEnv, BatchTask, PathEnv, PathFollowingConfig, SwimConfig, SwimEnv,
};

fn short_path(steps: u64) -> PathEnv {
    PathEnv::new(PathFollowingConfig {
        max_episode_steps: steps,
        ..PathFollowingConfig::default()
    })
    .unwrap()
}

#[test]
fn path_batch_equals_single_envs_in_both_modes_and_thread_counts() {
    let env = short_path(2);
    let seeds: Vec<u64> = (0..16).map(|i| 40 + 3 * i).collect();
    for mode in [AutoresetMode::NextStep, AutoresetMode::SameStep] {
        for threads in [1, 2] {
            // 16 envs: two parallel chunks of >= 8, so 2 threads really split the
            // work; 2-decision episodes end twice per env in 5 steps in either mode.
            let ended = check_parity(&env, mode, threads, &seeds, 2, 5);
            assert_eq!(ended, 32, "{mode:?}, {threads} threads");
        }
    }
}

#[test]
fn path_batch_dimensions_and_errors_come_from_the_task() {
    let env = short_path(0);
    let mut batch = BatchEnv::from_env(env.clone(), 2, 1, AutoresetMode::NextStep).unwrap();
    assert_eq!(batch.num_envs(), 2);
    assert_eq!(batch.env(1).unwrap().body_length(), env.body_length());
    assert!(batch.env(2).is_none());
    let (d, a, n) = (env.obs_dim(), env.action_dim(), env.n_info());
    let mut b = Bufs::new(2, d, n);
    batch.reset(None, &mut b.view()).unwrap();
    // Two envs' waypoints are the same config's but each env is its own copy.
    assert!(!batch.env(0).unwrap().waypoints().is_empty());
    let short = vec![0.0; 2 * a - 1];
    assert!(batch.step(&short, &mut b.view()).is_err());
    let mut wrong = Bufs::new(2, d, n + 1);
    let err = batch
        .reset(None, &mut wrong.view())
        .unwrap_err()
        .to_string();
    assert!(err.contains("info"), "{err}");
    assert!(BatchEnv::from_env(env, 0, 1, AutoresetMode::NextStep).is_err());
}

/// Allocations made by `steps` steps of a batch of `m` clones of `env` (in
/// the caller's thread: 1 thread) after a warm-up, across episode ends.
fn step_allocations<E: BatchTask>(env: &E, mode: AutoresetMode, m: usize, steps: usize) -> u64 {
    let mut batch = BatchEnv::from_env(env.clone(), m, 1, mode).unwrap();
    let (d, a, n) = (batch.obs_dim(), batch.action_dim(), batch.n_info());
    let mut b = Bufs::new(m, d, n);
    let acts: Vec<f32> = (0..m * a).map(|j| ((j % 7) as f32 - 3.0) / 3.0).collect();
    batch.reset(None, &mut b.view()).unwrap();
    batch.step(&acts, &mut b.view()).unwrap();
    let mut view = b.view();
    let info = allocation_counter::measure(|| {
        for _ in 0..steps {
            batch.step(&acts, &mut view).unwrap();
        }
    });
    info.count_total
}

/// Allocations made by `steps` steps of `m` single clones of `env`, driven
/// like the batch of [`step_allocations`] (no episode may end).
fn single_allocations<E: BatchTask>(env: &E, m: usize, steps: usize) -> u64 {
    let (d, a) = (env.obs_dim(), env.action_dim());
    let mut singles = vec![env.clone(); m];
    let mut obs = vec![0f32; d];
    let acts: Vec<f32> = (0..m * a).map(|j| ((j % 7) as f32 - 3.0) / 3.0).collect();
    for e in &mut singles {
        e.reset(None, &mut obs).unwrap();
    }
    let mut step_all = |singles: &mut [E]| {
        for (e, act) in singles.iter_mut().zip(acts.chunks(a)) {
            let out = e.step(act, &mut obs).unwrap();
            assert!(!(out.terminated || out.truncated));
        }
    };
    step_all(&mut singles);
    allocation_counter::measure(|| {
        for _ in 0..steps {
            step_all(&mut singles);
        }
    })
    .count_total
}

#[test]
fn batch_steps_allocate_nothing() {
    let swim = SwimEnv::new(SwimConfig {
        max_episode_steps: 7,
        ..SwimConfig::default()
    })
    .unwrap();
    for mode in [AutoresetMode::NextStep, AutoresetMode::SameStep] {
        // 50 steps cross 7 episode ends of every env, the resets included.
        assert_eq!(step_allocations(&swim, mode, 16, 50), 0, "Swim, {mode:?}");
    }
    // A path-task decision allocates nothing either (resets do: a new path).
    let path = short_path(0);
    for mode in [AutoresetMode::NextStep, AutoresetMode::SameStep] {
        assert_eq!(
            step_allocations(&path, mode, 3, 2),
            0,
            "PathFollowing, {mode:?}"
        );
    }
}

#[test]
fn path_decisions_allocate_nothing_in_any_mode_or_task() {
    use flagellum_core::env::ActionMode;
    for vessel in [false, true] {
        for mode in [
            ActionMode::Waveform,
            ActionMode::Heading,
            ActionMode::Joint,
            ActionMode::Torque,
        ] {
            let base = if vessel {
                PathFollowingConfig::vessel_navigation()
            } else {
                PathFollowingConfig::default()
            };
            let env = PathEnv::new(PathFollowingConfig {
                action_mode: mode,
                max_episode_steps: 0,
                ..base
            })
            .unwrap();
            let n = single_allocations(&env, 2, 3);
            assert_eq!(
                n, 0,
                "vessel={vessel} {mode:?}: {n} allocations in 6 decisions"
            );
        }
    }
}
