//! Snapshots restore an environment bit for bit (issue 11): saved mid-episode
//! and loaded, an environment continues with exactly the observations,
//! rewards and infos of the original under the same actions, in every action
//! mode of both path tasks, in `Swim`, and in a batch with autoresets pending;
//! its random generator continues too (the next episode's path is the
//! original's). Snapshots of another kind, config or size are refused.

mod common;

use common::Bufs;
use flagellum_core::env::{
    ActionMode, AutoresetMode, BatchEnv, BatchTask, PathEnv, PathFollowingConfig, Snapshot,
    SwimConfig, SwimEnv,
};
use rand::{RngExt, SeedableRng};

/// Everything a step returns, as bits.
type Record = (Vec<u32>, u64, bool, bool, Vec<u64>);

/// `k` decisions of seeded random actions (generator `seed`), then a reset
/// without a seed and two more decisions: what came back, as bits.
fn continue_run<E: BatchTask>(env: &mut E, k: usize, seed: u64) -> Vec<Record> {
    let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut obs = vec![0.0f32; env.obs_dim()];
    let mut out = vec![];
    let mut record = |env: &E, obs: &[f32], r: f64, t: bool, u: bool| {
        out.push((
            obs.iter().map(|v| v.to_bits()).collect(),
            r.to_bits(),
            t,
            u,
            env.info().iter().map(|v| v.to_bits()).collect(),
        ));
    };
    for i in 0..k + 2 {
        if i == k {
            env.reset(None, &mut obs).unwrap();
            record(env, &obs, 0.0, false, false);
        }
        let a: Vec<f32> = (0..env.action_dim())
            .map(|_| rng.random_range(-1.0f32..=1.0))
            .collect();
        let o = env.step(&a, &mut obs).unwrap();
        record(env, &obs, o.reward, o.terminated, o.truncated);
    }
    out
}

/// Steps `env` into an episode, saves it, and checks that the loaded copy
/// and a fresh environment restored from the bytes both continue exactly as
/// the original.
fn check_restores<E: BatchTask + Snapshot>(mut env: E, label: &str) {
    let mut obs = vec![0.0f32; env.obs_dim()];
    env.reset(Some(5), &mut obs).unwrap();
    let zero = vec![0.3f32; env.action_dim()];
    for _ in 0..3 {
        env.step(&zero, &mut obs).unwrap();
    }
    let bytes = env.save_state().unwrap();
    let mut fresh = env.clone();
    fresh.reset(Some(99), &mut obs).unwrap();
    fresh.restore_state(&bytes).unwrap();
    let mut loaded = E::load_state(&bytes).unwrap();
    let original = continue_run(&mut env, 4, 17);
    assert_eq!(
        continue_run(&mut loaded, 4, 17),
        original,
        "{label}: loaded"
    );
    assert_eq!(
        continue_run(&mut fresh, 4, 17),
        original,
        "{label}: restored"
    );
    // Saving is a pure read: the same state saves to the same bytes.
    assert_eq!(loaded.save_state().unwrap(), env.save_state().unwrap());
}

#[test]
fn path_tasks_restore_bit_for_bit_in_every_mode() {
    for (task, base) in [
        ("PathFollowing", PathFollowingConfig::default()),
        ("VesselNavigation", PathFollowingConfig::vessel_navigation()),
    ] {
        for mode in [
            ActionMode::Waveform,
            ActionMode::Heading,
            ActionMode::Joint,
            ActionMode::Torque,
        ] {
            let cfg = PathFollowingConfig {
                action_mode: mode,
                corridor: 100.0,
                ..base.clone()
            };
            check_restores(PathEnv::new(cfg).unwrap(), &format!("{task} {mode:?}"));
        }
    }
}

#[test]
fn swim_restores_bit_for_bit() {
    check_restores(SwimEnv::new(SwimConfig::default()).unwrap(), "Swim");
}

#[test]
fn snapshots_of_another_kind_config_or_garbage_are_refused() {
    let path = PathEnv::new(PathFollowingConfig::default()).unwrap();
    let swim = SwimEnv::new(SwimConfig::default()).unwrap();
    let msg = |e: flagellum_core::error::Error| e.to_string();

    let err = msg(PathEnv::load_state(&swim.save_state().unwrap()).unwrap_err());
    assert!(err.contains("`state`") && err.contains("SwimEnv"), "{err}");

    let other = PathEnv::new(PathFollowingConfig {
        acceptance_radius: 0.2,
        ..PathFollowingConfig::default()
    })
    .unwrap();
    let mut target = path.clone();
    let err = msg(target
        .restore_state(&other.save_state().unwrap())
        .unwrap_err());
    assert!(err.contains("another config"), "{err}");

    for garbage in [&b""[..], b"not a snapshot", &[0xa1, 0x61, 0x61, 0x01]] {
        let err = msg(PathEnv::load_state(garbage).unwrap_err());
        assert!(err.contains("`state`"), "{err}");
    }
    // A truncated snapshot is an error, not a panic.
    let bytes = path.save_state().unwrap();
    assert!(PathEnv::load_state(&bytes[..bytes.len() / 2]).is_err());
}

/// Steps of a batch with fixed actions: every buffer, as bits.
fn batch_run<E: BatchTask + Snapshot>(batch: &mut BatchEnv<E>, steps: usize) -> Vec<Vec<u64>> {
    let (m, d, n) = (batch.num_envs(), batch.obs_dim(), batch.n_info());
    let mut b = Bufs::new(m, d, n);
    let acts: Vec<f32> = (0..m * batch.action_dim())
        .map(|j| ((j % 5) as f32 - 2.0) / 2.0)
        .collect();
    let mut out = vec![];
    for _ in 0..steps {
        batch.step(&acts, &mut b.view()).unwrap();
        let mut row: Vec<u64> = b.obs.iter().map(|v| v.to_bits() as u64).collect();
        row.extend(b.reward.iter().map(|v| v.to_bits()));
        row.extend(b.info.iter().map(|v| v.to_bits()));
        row.extend(b.terminated.iter().chain(&b.truncated).map(|&v| v as u64));
        out.push(row);
    }
    out
}

#[test]
fn a_batch_restores_bit_for_bit_with_autoresets_pending() {
    let env = PathEnv::new(PathFollowingConfig {
        max_episode_steps: 2,
        ..PathFollowingConfig::vessel_navigation()
    })
    .unwrap();
    for threads in [1, 2] {
        let mut batch =
            BatchEnv::from_env(env.clone(), 3, threads, AutoresetMode::NextStep).unwrap();
        let mut b = Bufs::new(3, batch.obs_dim(), batch.n_info());
        batch.reset(Some(&[1, 2, 3]), &mut b.view()).unwrap();
        // Two decisions end every episode: the next step is the pending autoreset.
        batch_run(&mut batch, 2);
        let bytes = batch.save_state().unwrap();
        let mut loaded = BatchEnv::<PathEnv>::load_state(&bytes).unwrap();
        assert_eq!(loaded.threads(), threads);
        let mut restored = BatchEnv::from_env(env.clone(), 3, 1, AutoresetMode::NextStep).unwrap();
        restored.restore_state(&bytes).unwrap();
        let original = batch_run(&mut batch, 5);
        assert_eq!(
            batch_run(&mut loaded, 5),
            original,
            "{threads} threads: loaded"
        );
        assert_eq!(
            batch_run(&mut restored, 5),
            original,
            "{threads} threads: restored"
        );
    }
    let batch = BatchEnv::from_env(env.clone(), 3, 1, AutoresetMode::NextStep).unwrap();
    let mut smaller = BatchEnv::from_env(env, 2, 1, AutoresetMode::NextStep).unwrap();
    let err = smaller
        .restore_state(&batch.save_state().unwrap())
        .unwrap_err()
        .to_string();
    assert!(err.contains("3 environments"), "{err}");
}
