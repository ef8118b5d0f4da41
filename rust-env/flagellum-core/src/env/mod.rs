//! Reinforcement-learning environments on the engine (`shared/spec/ENVS.md`).
//!
//! * [`SwimEnv`]: the `Swim` task, joint torques in, "swim as fast as you can
//!   along +x" out, configured like MuJoCo's Swimmer by default.
//! * [`PathEnv`]: the `PathFollowing` task, waveform action mode (alpha_w,
//!   phi_t) on the prescribed-shape joint level of the guidance module.
//! * [`BatchEnv`]: M independent environments of any [`BatchTask`] stepped in
//!   one call, in parallel on a local rayon pool, writing into caller-provided
//!   flat buffers, with autoreset handled here.
//!
//! Every environment is a plain struct with no global state (`Send`), seeded
//! per episode with a portable generator (xoshiro256++), so a batch of M gives
//! exactly the results of M single environments with the same seeds.

mod batch;
mod path;
mod swim;
mod task;

pub use batch::{AutoresetMode, BatchBuffers, BatchEnv};
pub use path::{
    PATH_INFO_KEYS, PATH_N_INFO, PATH_OBS_DIM, PathEnv, PathFollowingConfig, PathOutcome,
    path_obs_bounds,
};
pub use swim::{
    Failure, INFO_KEYS, N_INFO, StepOutcome, SwimConfig, SwimEnv, obs_bounds, obs_names,
};
pub use task::BatchTask;
