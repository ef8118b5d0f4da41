//! What the native batch needs of an environment ([`BatchTask`]), and its
//! implementations for [`SwimEnv`] and [`PathEnv`], delegating to their own
//! public methods.

use super::path::{PathEnv, PathOutcome};
use super::swim::{StepOutcome, SwimEnv};
use crate::error::Result;

/// An environment the batch can step.
///
/// Every instance of a batch is a clone of one built environment; the
/// dimensions come from the environment itself, never from a constant of its
/// task, so a robot-dependent observation or a mode-dependent action needs no
/// change here.
pub trait BatchTask: Send + Clone {
    /// Observation values per step.
    fn obs_dim(&self) -> usize;
    /// Action values per step.
    fn action_dim(&self) -> usize;
    /// Info values per step (the length of [`BatchTask::info`]).
    fn n_info(&self) -> usize;
    /// Starts an episode, writing its first observation: `Some(seed)` reseeds
    /// the environment's generator, `None` continues its stream.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()>;
    /// One decision with `action`, writing the next observation; returns its
    /// reward and whether it ended the episode (terminated or truncated).
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome>;
    /// The info values of the last step (or reset).
    fn info(&self) -> &[f64];
    /// Fewest environments a parallel task of the batch steps: a batch of at
    /// most this many steps in the caller's thread, a larger one is split into
    /// tasks of at least this many, so a worker's wake-up (microseconds) never
    /// costs more than its work. 8 by default (a `Swim` step is tens of
    /// microseconds).
    fn min_chunk(&self) -> usize {
        8
    }
}

impl BatchTask for SwimEnv {
    fn obs_dim(&self) -> usize {
        SwimEnv::obs_dim(self)
    }

    fn action_dim(&self) -> usize {
        SwimEnv::action_dim(self)
    }

    fn n_info(&self) -> usize {
        SwimEnv::info(self).len()
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        SwimEnv::reset(self, seed, obs)
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome> {
        SwimEnv::step(self, action, obs)
    }

    fn info(&self) -> &[f64] {
        SwimEnv::info(self)
    }
}

impl From<PathOutcome> for StepOutcome {
    fn from(o: PathOutcome) -> StepOutcome {
        StepOutcome {
            reward: o.reward,
            terminated: o.terminated,
            truncated: o.truncated,
        }
    }
}

impl BatchTask for PathEnv {
    fn obs_dim(&self) -> usize {
        PathEnv::obs_dim(self)
    }

    fn action_dim(&self) -> usize {
        PathEnv::action_dim(self)
    }

    fn n_info(&self) -> usize {
        PathEnv::info(self).len()
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<()> {
        PathEnv::reset(self, seed, obs)
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome> {
        PathEnv::step(self, action, obs).map(StepOutcome::from)
    }

    fn info(&self) -> &[f64] {
        PathEnv::info(self)
    }

    /// A decision is milliseconds of swimming: every robot is worth a task, so
    /// two robots already use two threads.
    fn min_chunk(&self) -> usize {
        1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::builtin;
    use crate::env::{ActionMode, PathFollowingConfig, SwimConfig};

    /// Drives `env` through [`BatchTask`] only and checks the contract the
    /// batch relies on against numbers that do not come from the trait:
    /// the dimensions of the robot and mode, reseeding versus continuing the
    /// generator, and truncation (not termination) at the time limit after
    /// `limit` decisions.
    fn obeys_the_batch_contract<E: BatchTask>(
        mut env: E,
        obs_dim: usize,
        action_dim: usize,
        limit: u64,
    ) {
        assert_eq!(env.obs_dim(), obs_dim);
        assert_eq!(env.action_dim(), action_dim);
        let mut first = vec![0f32; obs_dim];
        let mut obs = vec![0f32; obs_dim];
        env.reset(Some(3), &mut first).unwrap();
        assert_eq!(env.info().len(), env.n_info());
        // `None` continues the stream: a new random start.
        env.reset(None, &mut obs).unwrap();
        assert_ne!(obs, first);
        // `Some(seed)` reseeds: the same start again.
        env.reset(Some(3), &mut obs).unwrap();
        assert_eq!(obs, first);
        let act = vec![0.5f32; action_dim];
        for k in 1..=limit {
            let out = env.step(&act, &mut obs).unwrap();
            assert!(out.reward.is_finite());
            assert!(!out.terminated, "decision {k}");
            assert_eq!(out.truncated, k == limit, "decision {k}");
            assert_eq!(env.info().len(), env.n_info());
        }
        assert_ne!(obs, first);
    }

    #[test]
    fn swim_obeys_the_batch_contract() {
        // A 5-link robot: 2 N + 3 = 13 observations, N - 1 = 4 joint torques.
        let mut robot = builtin("purcell").unwrap();
        robot.body.n_links = 5;
        let cfg = SwimConfig {
            robot,
            max_episode_steps: 4,
            ..SwimConfig::default()
        };
        obeys_the_batch_contract(SwimEnv::new(cfg).unwrap(), 13, 4, 4);
    }

    #[test]
    fn path_obeys_the_batch_contract() {
        // The 7-link robot in joint mode: the base observation plus the 6
        // joint angles and rates; one reference per joint.
        let cfg = PathFollowingConfig {
            action_mode: ActionMode::Joint,
            max_episode_steps: 2,
            ..PathFollowingConfig::default()
        };
        let env = PathEnv::new(cfg).unwrap();
        obeys_the_batch_contract(env, crate::env::PATH_BASE_OBS + 2 * 6, 6, 2);
    }

    #[test]
    fn path_outcome_keeps_its_flags() {
        let end = |terminated, truncated| {
            StepOutcome::from(PathOutcome {
                reward: -0.25,
                terminated,
                truncated,
            })
        };
        let t = end(true, false);
        assert_eq!((t.reward, t.terminated, t.truncated), (-0.25, true, false));
        let t = end(false, true);
        assert_eq!((t.reward, t.terminated, t.truncated), (-0.25, false, true));
    }
}
