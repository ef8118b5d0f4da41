//! Reinforcement-learning environments on the engine (`shared/spec/ENVS.md`).
//!
//! * [`SwimEnv`]: the `Swim` task, joint torques in, "swim as fast as you can
//!   along +x" out, configured like MuJoCo's Swimmer by default.
//! * [`PathEnv`]: the `PathFollowing` and `VesselNavigation` tasks in the
//!   `waveform`, `heading`, `joint` and `torque` action modes ([`Drive`]).
//! * [`BatchEnv`]: M independent environments of any [`BatchTask`] stepped in
//!   one call, in parallel on a local rayon pool, writing into caller-provided
//!   flat buffers, with autoreset handled here.
//!
//! * [`Snapshot`]: an environment's or a batch's whole state as bytes,
//!   restored bit for bit (pickling, `get_state` / `set_state`).
//!
//! Every environment is a plain struct with no global state (`Send`), seeded
//! per episode with a portable generator (xoshiro256++), so a batch of M gives
//! exactly the results of M single environments with the same seeds.

mod batch;
mod info;
mod nav_config;
mod obs_table;
mod path;
pub(crate) mod snapshot;
mod swim;
mod task;
mod task_id;

pub use crate::drive::{Drive, JointServo, TorqueDrive};
pub use batch::{AutoresetMode, BatchBuffers, BatchEnv, BatchStorage, MAX_ENVS, max_threads};
pub use info::{
    InfoField, InfoKind, PATH_INFO, PATH_INFO_KEYS, PATH_N_INFO, SWIM_INFO, path_info_index,
};
pub use nav_config::{
    ActionMode, Actuation, CurrentConfig, MAX_PATH_CONTROL_DT, MAX_PATH_TORQUE, PathConfig,
    PathFollowingConfig, TravelDirection, VesselTask,
};
pub use obs_table::{ObsField, ObsGroup};
pub use path::{PATH_BASE_OBS, PATH_OBS, PathEnv, PathOutcome, path_obs_bounds, path_obs_names};
pub use snapshot::Snapshot;
pub use swim::{
    Failure, INFO_KEYS, N_INFO, SWIM_OBS, StepOutcome, SwimConfig, SwimEnv, obs_bounds, obs_names,
};
pub use task::BatchTask;
pub use task_id::Task;
