"""End-to-end training throughput: decisions per second of ``learn()`` beside the env's own.

:func:`measure` trains an agent config for a number of decisions (no evaluation, no
checkpoints, no TensorBoard: the pipeline alone) and times the rollouts (batch steps and
the policy's inference) apart from the updates; then it steps the same native batch (same
number of envs and threads, random actions) alone for the same number of decisions. The
ratio of the two rates is how much of the env's speed training keeps.
"""

from __future__ import annotations

import dataclasses
import os
import time
from typing import Any

import numpy as np

from .common import (
    AgentConfig,
    algorithm_class,
    env_seeds,
    make_native_vec,
    make_vec_env,
    thread_policy,
)
from .train import threads_callback


def measure(cfg: AgentConfig, timesteps: int) -> dict[str, Any]:
    """Trains ``cfg`` for ``timesteps`` decisions and steps its batch alone; returns the
    rates (decisions/s), the time in rollouts and in updates, the ratio, the thread
    policy and counts in force, and the load average before and after."""
    from stable_baselines3.common.callbacks import BaseCallback

    if timesteps < 1:
        raise ValueError(f"invalid input `timesteps`: must be >= 1, got {timesteps}")
    cfg = dataclasses.replace(cfg, tensorboard=False, curriculum=[])
    policy = thread_policy(cfg).apply()
    load0 = os.getloadavg()
    cpu0 = time.process_time()
    venv = make_vec_env(cfg, None, threads=policy.env)
    model = algorithm_class(cfg.algorithm)(
        cfg.policy,
        venv,
        seed=cfg.seed,
        policy_kwargs=cfg.policy_kwargs or None,
        verbose=0,
        device="cpu",
        **cfg.hyperparams,
    )
    spans = {"rollout": 0.0}

    class Timer(BaseCallback):
        """Sums the wall time of the rollouts (the rest of learn() is the updates)."""

        def _on_rollout_start(self) -> None:
            self.t = time.perf_counter()

        def _on_rollout_end(self) -> None:
            spans["rollout"] += time.perf_counter() - self.t

        def _on_step(self) -> bool:
            return True

    seen = threads_callback(policy.env)
    t0 = time.perf_counter()
    model.learn(timesteps, callback=[seen, Timer()])
    wall = time.perf_counter() - t0
    cpu = time.process_time() - cpu0
    done = int(model.num_timesteps)
    venv.close()
    adapter_rate, env_rate = batch_rate(cfg, done, policy.env)
    train_rate = done / wall
    return {
        "config_env": cfg.env_id,
        "action_mode": cfg.action_mode,
        "n_envs": cfg.n_envs,
        "hyperparams": dict(cfg.hyperparams),
        "net_arch": cfg.policy_kwargs.get("net_arch"),
        "decisions": done,
        "wall_s": round(wall, 2),
        "cpu_s": round(cpu, 2),
        "rollout_s": round(spans["rollout"], 2),
        "update_s": round(wall - spans["rollout"], 2),
        "train_decisions_per_s": round(train_rate, 1),
        "env_decisions_per_s": round(env_rate, 1),
        "adapter_decisions_per_s": round(adapter_rate, 1),
        "ratio": round(train_rate / env_rate, 4),
        "threads": {"policy": policy.as_dict(), "in_force": seen.seen},
        "load_before": [round(x, 2) for x in load0],
        "load_after": [round(x, 2) for x in os.getloadavg()],
    }


def batch_rate(cfg: AgentConfig, decisions: int, threads: int) -> tuple[float, float]:
    """Decisions/s of the config's native batch alone over ``decisions`` (random actions
    in [-1, 1]): through the SB3 adapter's ``step`` (the Python layer training uses) and
    through the native batch's own ``step`` (the env's rate)."""
    venv = make_native_vec(cfg, threads=threads, infos="final")
    venv.seed(env_seeds(cfg).start)
    venv.reset()
    rng = np.random.default_rng(0)
    n = venv.num_envs
    steps = max(1, decisions // n)
    acts = rng.uniform(-1, 1, (min(steps, 256), n, venv.action_space.shape[0])).astype(np.float32)
    rates = []
    for step in (venv.step, venv._batch.step):
        t0 = time.perf_counter()
        for k in range(steps):
            step(acts[k % len(acts)])
        rates.append(steps * n / (time.perf_counter() - t0))
    venv.close()
    return rates[0], rates[1]


def throughput_table(name: str, row: dict[str, Any]) -> str:
    """One measurement as a short markdown table."""
    return "\n".join(
        [
            f"training throughput: {name} ({row['n_envs']} envs, {row['action_mode']} mode), "
            f"threads {row['threads']['policy']}, load {row['load_before'][0]:.1f} before / "
            f"{row['load_after'][0]:.1f} after",
            "",
            "| decisions | wall (s) | rollouts (s) | updates (s) | CPU (s) | train decisions/s "
            "| batch alone: adapter / native decisions/s | ratio to native |",
            "| ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
            f"| {row['decisions']:,} | {row['wall_s']:.1f} | {row['rollout_s']:.1f} | "
            f"{row['update_s']:.1f} | {row['cpu_s']:.1f} | {row['train_decisions_per_s']:,.0f} | "
            f"{row['adapter_decisions_per_s']:,.0f} / {row['env_decisions_per_s']:,.0f} | "
            f"{row['ratio']:.0%} |",
        ]
    )
