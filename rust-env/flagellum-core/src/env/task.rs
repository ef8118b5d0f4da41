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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::{PathFollowingConfig, SwimConfig};

    /// Steps `env` through the trait and a clone of it through its own
    /// methods (via `own`), asserting equal observations, outcomes and infos.
    fn same_as_own<E: BatchTask>(
        mut env: E,
        own: impl Fn(&mut E, &[f32], &mut [f32]) -> StepOutcome,
        steps: usize,
    ) {
        let (d, a) = (env.obs_dim(), env.action_dim());
        let mut twin = env.clone();
        let (mut o1, mut o2) = (vec![0f32; d], vec![0f32; d]);
        env.reset(Some(3), &mut o1).unwrap();
        twin.reset(Some(3), &mut o2).unwrap();
        assert_eq!(o1, o2);
        assert_eq!(env.info().len(), env.n_info());
        for k in 0..steps {
            let act: Vec<f32> = (0..a).map(|j| ((k + j) as f32 * 0.7).sin()).collect();
            let r1 = env.step(&act, &mut o1).unwrap();
            let r2 = own(&mut twin, &act, &mut o2);
            assert_eq!((r1, &o1, env.info()), (r2, &o2, twin.info()));
        }
    }

    #[test]
    fn swim_delegates_to_its_own_methods() {
        let env = SwimEnv::new(SwimConfig::default()).unwrap();
        assert_eq!(BatchTask::obs_dim(&env), 2 * 3 + 3);
        assert_eq!(BatchTask::n_info(&env), super::super::swim::N_INFO);
        same_as_own(env, |e, a, o| SwimEnv::step(e, a, o).unwrap(), 20);
    }

    #[test]
    fn path_delegates_to_its_own_methods() {
        let env = PathEnv::new(PathFollowingConfig::default()).unwrap();
        assert_eq!(BatchTask::n_info(&env), crate::env::PATH_N_INFO);
        same_as_own(
            env,
            |e, a, o| {
                let p = PathEnv::step(e, a, o).unwrap();
                StepOutcome {
                    reward: p.reward,
                    terminated: p.terminated,
                    truncated: p.truncated,
                }
            },
            3,
        );
    }
}
