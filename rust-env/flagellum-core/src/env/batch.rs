//! M environments stepped in one call, in parallel on a local rayon pool,
//! with autoreset in Rust and no allocation per step. Any [`BatchTask`]
//! (`Swim`, `PathFollowing`) batches: the M environments are clones of one.
//!
//! Autoreset follows Gymnasium 1.x (`gymnasium.vector.AutoresetMode`):
//!
//! * **next step** (default): the step that ends an episode returns its final
//!   observation; the *next* step of that environment ignores its action,
//!   resets it, and returns the first observation with reward 0 and both flags
//!   false.
//! * **same step**: the step that ends an episode resets at once; it returns
//!   the reward and flags of the final step, the first observation of the new
//!   episode, and the final observation and info in `final_obs`/`final_info`
//!   (marked in `final_mask`).
//!
//! An autoreset continues the environment's own random stream, exactly like a
//! single environment reset without a seed, so a batch reproduces M single
//! environments step for step.

use rayon::prelude::*;

use super::snapshot::{self, Snapshot};
use super::swim::{SwimConfig, SwimEnv};
use super::task::BatchTask;

use crate::error::{Error, Result};
use crate::interrupt;

/// Most environments in one batch (2^20).
pub const MAX_ENVS: usize = 1 << 20;

/// Most worker threads a batch restored from a snapshot starts: 4 per
/// usable core (the Python vector envs' bound), so a snapshot from a larger
/// machine (or a tampered one) cannot start 1024 threads here.
pub fn max_threads() -> usize {
    4 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// When a finished environment of a batch is reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum AutoresetMode {
    /// On the step after the one that ended the episode (Gymnasium's default).
    #[default]
    NextStep,
    /// In the step that ended the episode.
    SameStep,
}

impl AutoresetMode {
    /// The mode called `name` ("next_step" or "same_step", Gymnasium's
    /// names); `InvalidInput` on `autoreset` otherwise.
    pub fn parse(name: &str) -> Result<AutoresetMode> {
        match name {
            "next_step" => Ok(AutoresetMode::NextStep),
            "same_step" => Ok(AutoresetMode::SameStep),
            other => Err(Error::input(
                "autoreset",
                format!("must be \"next_step\" or \"same_step\", got {other:?}"),
            )),
        }
    }
}

/// Caller-owned output buffers of [`BatchEnv::step`] and [`BatchEnv::reset`],
/// row-major with one row per environment.
pub struct BatchBuffers<'a> {
    /// Observations, M x obs_dim.
    pub obs: &'a mut [f32],
    /// Rewards, M.
    pub reward: &'a mut [f64],
    /// Terminated flags, M.
    pub terminated: &'a mut [bool],
    /// Truncated flags, M.
    pub truncated: &'a mut [bool],
    /// Info values, M x n_info (the task's [`BatchTask::n_info`], e.g. named
    /// by [`super::INFO_KEYS`] for `Swim`).
    pub info: &'a mut [f64],
    /// Same-step mode: final observations of the episodes that ended, M x obs_dim.
    pub final_obs: &'a mut [f32],
    /// Same-step mode: their final info values, M x n_info.
    pub final_info: &'a mut [f64],
    /// Same-step mode: which rows of `final_obs`/`final_info` are set, M.
    pub final_mask: &'a mut [bool],
}

/// Owned output buffers for a batch of `m` environments with `obs_dim`
/// observations and `n_info` info values each; [`BatchStorage::view`] lends
/// them as the [`BatchBuffers`] the batch writes.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchStorage {
    /// Observations, M x obs_dim.
    pub obs: Vec<f32>,
    /// Rewards, M.
    pub reward: Vec<f64>,
    /// Terminated flags, M.
    pub terminated: Vec<bool>,
    /// Truncated flags, M.
    pub truncated: Vec<bool>,
    /// Info values, M x n_info.
    pub info: Vec<f64>,
    /// Same-step mode: final observations, M x obs_dim.
    pub final_obs: Vec<f32>,
    /// Same-step mode: final info values, M x n_info.
    pub final_info: Vec<f64>,
    /// Same-step mode: which final rows are set, M.
    pub final_mask: Vec<bool>,
}

impl BatchStorage {
    /// Zeroed buffers for `m` environments.
    pub fn new(m: usize, obs_dim: usize, n_info: usize) -> BatchStorage {
        BatchStorage {
            obs: vec![0.0; m * obs_dim],
            reward: vec![0.0; m],
            terminated: vec![false; m],
            truncated: vec![false; m],
            info: vec![0.0; m * n_info],
            final_obs: vec![0.0; m * obs_dim],
            final_info: vec![0.0; m * n_info],
            final_mask: vec![false; m],
        }
    }

    /// The buffers as the batch's output.
    pub fn view(&mut self) -> BatchBuffers<'_> {
        BatchBuffers {
            obs: &mut self.obs,
            reward: &mut self.reward,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            info: &mut self.info,
            final_obs: &mut self.final_obs,
            final_info: &mut self.final_info,
            final_mask: &mut self.final_mask,
        }
    }
}

/// One environment of the batch with its autoreset bookkeeping and the
/// scalar results of its last step.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct Slot<E> {
    env: E,
    pending_reset: bool,
    reward: f64,
    terminated: bool,
    truncated: bool,
    final_set: bool,
    /// The final info of the episode that ended in this step (same-step
    /// mode), n_info values allocated once.
    final_info: Vec<f64>,
    error: Option<Error>,
}

impl<E: BatchTask> Slot<E> {
    fn step(&mut self, mode: AutoresetMode, action: &[f32], obs: &mut [f32], fin: &mut [f32]) {
        self.final_set = false;
        self.error = None;
        if self.pending_reset {
            self.pending_reset = false;
            self.reward = 0.0;
            self.terminated = false;
            self.truncated = false;
            self.error = self.env.reset(None, obs).err();
            return;
        }
        match self.env.step(action, obs) {
            Ok(out) => {
                self.reward = out.reward;
                self.terminated = out.terminated;
                self.truncated = out.truncated;
                if out.terminated || out.truncated {
                    match mode {
                        AutoresetMode::NextStep => self.pending_reset = true,
                        AutoresetMode::SameStep => {
                            fin.copy_from_slice(obs);
                            self.final_info.copy_from_slice(self.env.info());
                            self.final_set = true;
                            self.error = self.env.reset(None, obs).err();
                        }
                    }
                }
            }
            Err(e) => self.error = Some(e),
        }
    }
}

/// A batch of M environments of one task with per-robot seeds (by default
/// [`SwimEnv`]s).
pub struct BatchEnv<E: BatchTask = SwimEnv> {
    slots: Vec<Slot<E>>,
    pool: Option<rayon::ThreadPool>,
    mode: AutoresetMode,
    obs_dim: usize,
    act_dim: usize,
    n_info: usize,
    /// The task's [`BatchTask::min_chunk`].
    min_chunk: usize,
}

impl BatchEnv<SwimEnv> {
    /// `num_envs` copies of the `Swim` environment of `cfg`, stepped on
    /// `threads` worker threads (1: in the caller's thread, no pool).
    pub fn new(
        cfg: &SwimConfig,
        num_envs: usize,
        threads: usize,
        mode: AutoresetMode,
    ) -> Result<BatchEnv<SwimEnv>> {
        BatchEnv::from_env(SwimEnv::new(cfg.clone())?, num_envs, threads, mode)
    }
}

impl<E: BatchTask> BatchEnv<E> {
    /// `num_envs` clones of the built environment `env`, stepped on `threads`
    /// worker threads (1: in the caller's thread, no pool). Dimensions come
    /// from `env`.
    pub fn from_env(
        env: E,
        num_envs: usize,
        threads: usize,
        mode: AutoresetMode,
    ) -> Result<BatchEnv<E>> {
        if num_envs == 0 || num_envs > MAX_ENVS {
            return Err(Error::config(
                "num_envs",
                format!("must be in [1, 1048576], got {num_envs}"),
            ));
        }
        if threads == 0 || threads > 1024 {
            return Err(Error::config(
                "threads",
                format!("must be in [1, 1024], got {threads}"),
            ));
        }
        let n_info = env.n_info();
        let slot = Slot {
            env,
            pending_reset: false,
            reward: 0.0,
            terminated: false,
            truncated: false,
            final_set: false,
            final_info: vec![0.0; n_info],
            error: None,
        };
        BatchEnv::assemble(vec![slot; num_envs], threads, mode)
    }

    /// The batch of `slots` (at least one) on `threads` worker threads.
    fn assemble(slots: Vec<Slot<E>>, threads: usize, mode: AutoresetMode) -> Result<BatchEnv<E>> {
        let first = &slots[0].env;
        let (obs_dim, act_dim, n_info) = (first.obs_dim(), first.action_dim(), first.n_info());
        let min_chunk = first.min_chunk().max(1);
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| Error::config("threads", format!("cannot start the pool: {e}")))?,
            )
        } else {
            None
        };
        Ok(BatchEnv {
            slots,
            pool,
            mode,
            obs_dim,
            act_dim,
            n_info,
            min_chunk,
        })
    }

    /// Number of environments M.
    pub fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Observation values per environment.
    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    /// Action values per environment.
    pub fn action_dim(&self) -> usize {
        self.act_dim
    }

    /// Info values per environment.
    pub fn n_info(&self) -> usize {
        self.n_info
    }

    /// Worker threads (1: the caller's thread).
    pub fn threads(&self) -> usize {
        self.pool.as_ref().map_or(1, |p| p.current_num_threads())
    }

    /// The autoreset mode.
    pub fn autoreset_mode(&self) -> AutoresetMode {
        self.mode
    }

    /// Environment `i` (for rendering and inspection).
    pub fn env(&self, i: usize) -> Option<&E> {
        self.slots.get(i).map(|s| &s.env)
    }

    /// Environment `i`, mutably (for queries that refresh a cache, such as
    /// the path tasks' link poses; stepping it directly bypasses the batch's
    /// autoreset bookkeeping).
    pub fn env_mut(&mut self, i: usize) -> Option<&mut E> {
        self.slots.get_mut(i).map(|s| &mut s.env)
    }

    /// Fewest environments a parallel task steps ([`BatchTask::min_chunk`]):
    /// a batch of at most this many steps in the caller's thread.
    pub fn min_chunk(&self) -> usize {
        self.min_chunk
    }

    fn check(&self, name: &str, len: usize, per_env: usize) -> Result<()> {
        let want = self.slots.len() * per_env;
        if len == want {
            Ok(())
        } else {
            Err(Error::input(
                name,
                format!(
                    "expected {want} values ({} envs x {per_env}), got {len}",
                    self.slots.len()
                ),
            ))
        }
    }

    fn check_buffers(&self, b: &BatchBuffers<'_>) -> Result<()> {
        self.check("obs", b.obs.len(), self.obs_dim)?;
        self.check("reward", b.reward.len(), 1)?;
        self.check("terminated", b.terminated.len(), 1)?;
        self.check("truncated", b.truncated.len(), 1)?;
        self.check("info", b.info.len(), self.n_info)?;
        self.check("final_obs", b.final_obs.len(), self.obs_dim)?;
        self.check("final_info", b.final_info.len(), self.n_info)?;
        self.check("final_mask", b.final_mask.len(), 1)
    }

    /// Resets every environment: `seeds` gives one seed per environment, or
    /// `None` continues every environment's random stream. Writes the first
    /// observations and infos; rewards and flags are zeroed.
    pub fn reset(&mut self, seeds: Option<&[u64]>, b: &mut BatchBuffers<'_>) -> Result<()> {
        self.check_buffers(b)?;
        if let Some(s) = seeds {
            self.check("seeds", s.len(), 1)?;
        }
        let (d, k) = (self.obs_dim, self.n_info);
        for (i, ((slot, obs), info)) in self
            .slots
            .iter_mut()
            .zip(b.obs.chunks_mut(d))
            .zip(b.info.chunks_mut(k))
            .enumerate()
        {
            slot.env.reset(seeds.map(|s| s[i]), obs)?;
            slot.pending_reset = false;
            info.copy_from_slice(slot.env.info());
        }
        b.reward.fill(0.0);
        b.terminated.fill(false);
        b.truncated.fill(false);
        b.final_mask.fill(false);
        Ok(())
    }

    /// Steps every environment with its row of `actions` (M x action_dim), in
    /// parallel, with autoreset. Errors (a bad action) leave the buffers of the
    /// other environments written and name the first failing environment.
    pub fn step(&mut self, actions: &[f32], b: &mut BatchBuffers<'_>) -> Result<()> {
        self.check_buffers(b)?;
        self.check("actions", actions.len(), self.act_dim)?;
        if let Some(i) = actions.iter().position(|a| !a.is_finite()) {
            return Err(Error::input(
                "actions",
                format!(
                    "env {}, element {} is not finite ({})",
                    i / self.act_dim,
                    i % self.act_dim,
                    actions[i]
                ),
            ));
        }
        let (d, a, mode, chunk) = (self.obs_dim, self.act_dim, self.mode, self.min_chunk);
        match &self.pool {
            Some(pool) if self.slots.len() > chunk => {
                // The workers carry the caller's cancellation token; a caller
                // inside an interrupt scope keeps polling (Ctrl-C) meanwhile.
                let token = interrupt::token();
                let slots = &mut self.slots;
                let (obs, fin) = (&mut *b.obs, &mut *b.final_obs);
                let mut work = || {
                    slots
                        .par_iter_mut()
                        .zip(actions.par_chunks(a))
                        .zip(obs.par_chunks_mut(d))
                        .zip(fin.par_chunks_mut(d))
                        .with_min_len(chunk)
                        .for_each_init(
                            || interrupt::TokenGuard::install(token.as_ref()),
                            |_, (((slot, act), obs), fin)| slot.step(mode, act, obs, fin),
                        );
                };
                if token.is_some() {
                    let latch = interrupt::Latch::default();
                    let done = &latch;
                    pool.in_place_scope(move |s| {
                        s.spawn(move |_| {
                            let _set = done.set_on_drop();
                            work();
                        });
                        interrupt::wait_polling(done);
                    });
                } else {
                    pool.install(work);
                }
            }
            _ => {
                for (((slot, act), obs), fin) in self
                    .slots
                    .iter_mut()
                    .zip(actions.chunks(a))
                    .zip(b.obs.chunks_mut(d))
                    .zip(b.final_obs.chunks_mut(d))
                {
                    slot.step(mode, act, obs, fin);
                }
            }
        }
        let k = self.n_info;
        let mut first_error = None;
        for (i, slot) in self.slots.iter_mut().enumerate() {
            b.reward[i] = slot.reward;
            b.terminated[i] = slot.terminated;
            b.truncated[i] = slot.truncated;
            b.final_mask[i] = slot.final_set;
            b.info[i * k..(i + 1) * k].copy_from_slice(slot.env.info());
            if slot.final_set {
                b.final_info[i * k..(i + 1) * k].copy_from_slice(&slot.final_info);
            }
            if first_error.is_none()
                && let Some(e) = slot.error.take()
            {
                first_error = Some((i, e));
            }
        }
        match first_error {
            None => Ok(()),
            Some((i, Error::InvalidInput { field, reason })) => {
                Err(Error::input(field, format!("env {i}: {reason}")))
            }
            Some((i, e)) => Err(Error::Numerical(format!("env {i}: {e}"))),
        }
    }
}

/// A batch's snapshot as written: every slot (environment and autoreset
/// bookkeeping), the autoreset mode and the thread count.
#[derive(serde::Serialize)]
struct BatchStateRef<'a, E> {
    slots: &'a [Slot<E>],
    mode: AutoresetMode,
    threads: usize,
}

/// A batch's snapshot as read.
#[derive(serde::Deserialize)]
struct BatchState<E> {
    slots: Vec<Slot<E>>,
    mode: AutoresetMode,
    threads: usize,
}

impl<E: BatchTask + Snapshot> BatchEnv<E> {
    /// What a batch snapshot's header calls this batch.
    fn kind() -> String {
        format!("batch of {}", E::KIND)
    }

    /// The whole batch as bytes ([`Snapshot`]): every environment, the
    /// pending autoresets, the mode and the thread count.
    pub fn save_state(&self) -> Result<Vec<u8>> {
        snapshot::encode(
            &Self::kind(),
            &BatchStateRef {
                slots: &self.slots,
                mode: self.mode,
                threads: self.threads(),
            },
        )
    }

    /// A batch from [`BatchEnv::save_state`]'s bytes (its worker pool started
    /// anew with the saved thread count, at most [`max_threads`]: the count
    /// changes the speed, never the results). Checked as untrusted input
    /// ([`Snapshot::load_state`]): every slot must hold an environment of the
    /// first slot's config with its shape, and a slot's bookkeeping must fit.
    pub fn load_state(bytes: &[u8]) -> Result<BatchEnv<E>> {
        let (st, threads) = Self::checked(bytes)?;
        BatchEnv::assemble(st.slots, threads.min(max_threads()), st.mode)
    }

    /// The batch state of `bytes`, checked, and its thread count.
    fn checked(bytes: &[u8]) -> Result<(BatchState<E>, usize)> {
        let got = snapshot::decode_value(&Self::kind(), bytes)?;
        let st: BatchState<E> = snapshot::read_decoded(&got)?;
        if st.slots.is_empty() || st.slots.len() > MAX_ENVS || st.threads == 0 || st.threads > 1024
        {
            return Err(Error::input(
                "state",
                format!(
                    "holds {} environments on {} threads; needs 1-{MAX_ENVS} environments and 1-1024 threads",
                    st.slots.len(),
                    st.threads
                ),
            ));
        }
        let first = &st.slots[0].env;
        let key = first.config_key()?;
        let fresh = first
            .reference()
            .map_err(snapshot::invalid_config_in_state)?;
        let n_info = fresh.n_info();
        let want = snapshot::to_value_with_tables(&Slot {
            env: fresh,
            pending_reset: false,
            reward: 0.0,
            terminated: false,
            truncated: false,
            final_set: false,
            final_info: vec![0.0; n_info],
            error: None,
        })?;
        snapshot::check_tables(&got.tables, &want.tables)?;
        let want = want.body;
        let slots = match &got.body {
            ciborium::Value::Map(m) => m
                .iter()
                .find(|(k, _)| k.as_text() == Some("slots"))
                .and_then(|(_, v)| v.as_array()),
            _ => None,
        };
        let Some(slots) = slots else {
            return Err(Error::input("state", "holds no slots"));
        };
        for (i, (slot, value)) in st.slots.iter().zip(slots).enumerate() {
            if i > 0 && slot.env.config_key()? != key {
                return Err(Error::input(
                    "state",
                    format!(
                        "holds environments of different configs (slot {i} differs from slot 0)"
                    ),
                ));
            }
            snapshot::check_shape(&format!("slots[{i}]"), "", value, &want)?;
        }
        let threads = st.threads;
        Ok((st, threads))
    }

    /// Replaces every environment's state by the snapshot's, which must come
    /// from a batch of as many environments of the same config (else
    /// `InvalidInput` on `state`, and the batch is unchanged); the thread
    /// count stays this batch's.
    pub fn restore_state(&mut self, bytes: &[u8]) -> Result<()> {
        let (st, _) = Self::checked(bytes)?;
        if st.slots.len() != self.slots.len() {
            return Err(Error::input(
                "state",
                format!(
                    "comes from a batch of {} environments, this one has {}",
                    st.slots.len(),
                    self.slots.len()
                ),
            ));
        }
        if st.slots[0].env.config_key()? != self.slots[0].env.config_key()? {
            return Err(Error::input(
                "state",
                format!("comes from a batch of {} of another config", E::KIND),
            ));
        }
        self.slots = st.slots;
        self.mode = st.mode;
        Ok(())
    }
}
