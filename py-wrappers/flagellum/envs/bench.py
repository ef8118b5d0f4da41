"""Throughput of the ``Swim`` task: env-steps per second, single and batched, side by side
with Gymnasium's MuJoCo ``Swimmer-v5`` when ``gymnasium[mujoco]`` is installed; and of
both path tasks in every action mode (one env-step = one 0.5 s decision), single and
through their native batch.

Every case steps with actions drawn in advance (uniform in [-1, 1]) and resets finished
episodes as its API does (``TimeLimit`` at 1000 steps for the single envs, autoreset for
the vector envs); each runs for about ``seconds`` of wall time after a short warm-up.
"""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from .. import _core
from . import PATH_ID, SWIM_ID, VESSEL_ID
from .vector import NativeBatch


@dataclass
class BenchRow:
    """One measured case."""

    case: str
    batch: int
    threads: int | None
    steps_per_s: float
    cpu_us_per_step: float


def _timed(step: Callable[[int], object], n_per_call: int, seconds: float) -> tuple[float, float]:
    """Runs ``step(k)`` (``n_per_call`` env-steps each) for >= ``seconds``; returns env-steps
    per second of wall time and CPU microseconds (all threads of this process) per env-step."""
    for k in range(3):
        step(k)
    calls, t0, c0 = 0, time.perf_counter(), time.process_time()
    elapsed = 0.0
    while elapsed < seconds:
        for _ in range(8):
            step(calls)
            calls += 1
        elapsed = time.perf_counter() - t0
    cpu = time.process_time() - c0
    n = calls * n_per_call
    return n / elapsed, 1e6 * cpu / n


#: The action modes that take ``actuation="motor"`` (the torque mode's action is the torque).
MOTOR_MODES = ("waveform", "heading", "joint")


def bench_single(env_id: str, seconds: float, seed: int = 0, **kwargs: Any) -> tuple[float, float]:
    """One environment through ``gymnasium.make`` (with its default wrappers)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    space = env.action_space
    assert isinstance(space, gym.spaces.Box)  # every case here has continuous actions
    acts = rng.uniform(-1, 1, size=(4096, *space.shape)).astype(space.dtype)

    def step(k: int) -> None:
        _, _, term, trunc, _ = env.step(acts[k % 4096])
        if term or trunc:
            env.reset()

    rate = _timed(step, 1, seconds)
    env.close()
    return rate


def bench_vector(venv: gym.vector.VectorEnv, seconds: float, seed: int = 0) -> tuple[float, float]:
    """A vector environment (autoreset) with pre-drawn actions."""
    venv.reset(seed=seed)
    rng = np.random.default_rng(seed)
    space = venv.action_space
    assert isinstance(space, gym.spaces.Box)  # every case here has continuous actions
    acts = rng.uniform(-1, 1, size=(64, *space.shape)).astype(space.dtype)
    rate = _timed(lambda k: venv.step(acts[k % 64]), venv.num_envs, seconds)
    venv.close()
    return rate


def bench_native(
    config_json: str, m: int, threads: int, seconds: float, seed: int = 0
) -> tuple[float, float]:
    """The Rust batch alone (no Gymnasium layer): the env-step cost in Rust."""
    b = NativeBatch(_core.SwimBatch, config_json, m, threads, "next_step")
    b.reset(list(range(seed, seed + m)))
    rng = np.random.default_rng(seed)
    acts = rng.uniform(-1, 1, size=(16, m, b.action_dim)).astype(np.float32)
    return _timed(lambda k: b.step(acts[k % 16]), m, seconds)


def run(
    batch_sizes: Sequence[int] = (1, 16, 64, 256, 1024),
    threads: Sequence[int] = (1, 2),
    seconds: float = 1.0,
    mujoco: bool = True,
    path_batch_sizes: Sequence[int] = (64, 256),
    path_modes: Sequence[str] = ("waveform", "heading", "joint", "torque"),
) -> list[BenchRow]:
    """Measures every case; Swimmer-v5 rows only if ``mujoco`` and it is installed.
    Both path tasks run in every action mode of ``path_modes``, single and through their
    native batch at ``path_batch_sizes`` on every thread count."""
    from ._config import swim_config

    rows = [BenchRow("Swim, gym.make (single env)", 1, None, *bench_single(SWIM_ID, seconds))]
    for t in threads:
        for m in batch_sizes:
            venv = gym.make_vec(SWIM_ID, num_envs=m, threads=t)
            rows.append(
                BenchRow("Swim, gym.make_vec (native batch)", m, t, *bench_vector(venv, seconds))
            )
    config_json, _ = swim_config()
    for t in threads:
        m = max(batch_sizes)
        rows.append(
            BenchRow("Swim, Rust batch alone", m, t, *bench_native(config_json, m, t, seconds))
        )
    # Every mode with ideal actuation, and the modes that take motors with motor actuation.
    cases = [(mode, "ideal") for mode in path_modes]
    cases += [(mode, "motor") for mode in path_modes if mode in MOTOR_MODES]
    for env_id, name in ((PATH_ID, "PathFollowing-v1"), (VESSEL_ID, "VesselNavigation-v1")):
        for mode, actuation in cases:
            motor = ", motor actuation" if actuation == "motor" else ""
            label = f"{name} {mode}{motor} (0.5 s decisions)"
            kw: dict[str, Any] = {"action_mode": mode, "actuation": actuation}
            rate = bench_single(env_id, seconds, **kw)
            rows.append(BenchRow(f"{label}, gym.make", 1, None, *rate))
            for t in threads:
                for m in path_batch_sizes:
                    venv = gym.make_vec(env_id, num_envs=m, threads=t, **kw)
                    rate = bench_vector(venv, seconds)
                    rows.append(BenchRow(f"{label}, gym.make_vec (native batch)", m, t, *rate))
    if mujoco and importlib.util.find_spec("mujoco") is not None:
        rows.append(
            BenchRow("Swimmer-v5, gym.make (MuJoCo)", 1, None, *bench_single("Swimmer-v5", seconds))
        )
        venv = gym.make_vec("Swimmer-v5", num_envs=16, vectorization_mode="sync")
        rows.append(
            BenchRow("Swimmer-v5, SyncVectorEnv (MuJoCo)", 16, 1, *bench_vector(venv, seconds))
        )
    return rows


def table(rows: Sequence[BenchRow]) -> str:
    """A markdown table with each row's ratios to Swimmer-v5 through SyncVectorEnv (if measured):
    of env-steps per second of wall time, and of CPU time per env-step (the fair one on a
    machine shared with other work)."""
    ref = next((r for r in rows if r.case.startswith("Swimmer-v5, Sync")), None)
    head = "| case | batch | threads | env-steps/s | CPU us per env-step |"
    sep = "| --- | ---: | ---: | ---: | ---: |"
    if ref:
        head += " env-steps/s vs Swimmer-v5 SyncVectorEnv(16) | CPU time vs it |"
        sep += " ---: | ---: |"
    lines = [head, sep]
    for r in rows:
        t = "-" if r.threads is None else str(r.threads)
        line = f"| {r.case} | {r.batch} | {t} | {r.steps_per_s:,.0f} | {r.cpu_us_per_step:.2f} |"
        if ref:
            line += f" {r.steps_per_s / ref.steps_per_s:.2f}x |"
            line += f" {ref.cpu_us_per_step / r.cpu_us_per_step:.2f}x less |"
        lines.append(line)
    return "\n".join(lines)
