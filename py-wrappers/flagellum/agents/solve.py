"""Time-to-solve: how long training from scratch takes to reach a success rate.

``flagellum bench --train CONFIG`` trains a path-task agent config (``configs/agents/``)
from scratch for each of several training seeds and stops when the deterministic
policy's success on the config's model-selection episodes (training seeds
``eval_seed .. eval_seed + eval_episodes - 1``, never evaluation seeds) first reaches the
target (default 90 %). Each evaluation runs after a whole rollout and its update, every
``eval_every`` decisions; its wall time counts in the time to solve (it is part of what a
user waits for) and is also reported apart; an evaluation stops early, exactly, once its
first episodes have failed more than the target allows (:func:`success_rate`). The
machine's cores, load and the thread policy in force are printed with the figures.
"""

from __future__ import annotations

import dataclasses
import os
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .common import (
    PATH_TASKS,
    AgentConfig,
    algorithm_class,
    make_native_vec,
    make_vec_env,
    thread_policy,
)
from .train import threads_callback


@dataclass
class SolveRun:
    """One training seed's run: ``solved`` at ``decisions`` after ``wall_s`` seconds (of
    which ``eval_s`` evaluating), or not solved within the budget; ``curve`` holds
    (decisions, wall s, success) at every evaluation, ``train_curve`` (decisions, wall s,
    success of the last 100 training episodes) at the end of every rollout."""

    seed: int
    solved: bool
    decisions: int
    wall_s: float
    eval_s: float
    curve: list[tuple[int, float, float]] = field(default_factory=list)
    train_curve: list[tuple[int, float, float]] = field(default_factory=list)

    @property
    def train_decisions_per_s(self) -> float:
        """Training decisions per second of wall time outside the evaluations."""
        busy = self.wall_s - self.eval_s
        return self.decisions / busy if busy > 0 else float("nan")


def success_rate(
    model: Any,
    cfg: AgentConfig,
    episodes: int,
    seed: int,
    threads: int,
    target: float | None = None,
) -> tuple[float, int]:
    """Deterministic success of ``model`` over ``episodes`` episodes, episode i on seed
    ``seed + i`` of the config's own env (one episode each, stepped in one batch); returns
    (success rate, episodes run), with the early rejection of :func:`staged_success`."""
    return staged_success(
        lambda seeds: _episodes(model, cfg, seeds, threads), episodes, seed, target
    )


def staged_success(
    run: Callable[[range], int], episodes: int, seed: int, target: float | None = None
) -> tuple[float, int]:
    """Success over the episodes on seeds ``seed .. seed + episodes - 1``, where ``run(seeds)``
    plays one episode per seed and returns its successes; returns (success rate, episodes run).

    With a ``target``, the episodes run in two batches: the first ``f + 1``, where ``f`` is
    the most failures the target allows (``floor(episodes (1 - target))``), then the rest.
    When the first batch fails entirely, the target is out of reach whatever the others do,
    so they are not run (an exact early rejection: a policy that fails its episodes at the
    time limit costs ``f + 1`` episodes, not ``episodes``). Shared by the SB3 and the RLlib
    time-to-solve."""
    first = episodes
    if target is not None:
        first = min(episodes, int(np.floor(episodes * (1.0 - target) + 1e-9)) + 1)
    wins = run(range(seed, seed + first))
    if first < episodes and wins > 0:
        wins += run(range(seed + first, seed + episodes))
        first = episodes
    return wins / first, first


def _episodes(model: Any, cfg: AgentConfig, seeds: range, threads: int) -> int:
    """Successes of one deterministic episode per seed, stepped in one batch."""
    n = len(seeds)
    venv = make_native_vec(cfg, num_envs=n, threads=min(threads, n))
    venv.seed(seeds.start)
    obs = venv.reset()
    done = np.zeros(n, dtype=bool)
    success = np.zeros(n, dtype=bool)
    while not done.all():
        action, _ = model.predict(obs, deterministic=True)
        obs, _, dones, infos = venv.step(action)
        for i in np.nonzero(dones & ~done)[0]:
            done[i] = True
            success[i] = bool(infos[i].get("success", False))
    venv.close()
    return int(success.sum())


def time_to_solve(
    cfg: AgentConfig,
    seed: int,
    target: float = 0.9,
    eval_every: int | None = None,
    max_timesteps: int | None = None,
    progress: Callable[[SolveRun], None] | None = None,
    gate: float = 0.0,
) -> SolveRun:
    """Trains ``cfg`` with training seed ``seed`` until the success on its model-selection
    episodes reaches ``target``, evaluating every ``eval_every`` decisions (default the
    config's ``eval_every``, else one rollout) and at most ``max_timesteps`` decisions
    (default the config's ``total_timesteps``). ``progress`` is called after each
    evaluation.

    ``gate`` skips an evaluation while the success of the last 100 training episodes
    (stochastic actions; SB3's ``ep_success_buffer``) is below it: a policy that fails its
    training episodes is not worth 16 deterministic episodes run to the time limit. The
    skipped evaluation is tried again at the next rollout. 0 evaluates every time."""
    from stable_baselines3.common.callbacks import BaseCallback

    if cfg.env_id not in PATH_TASKS:
        raise ValueError(
            f"invalid input `config`: time-to-solve needs a path task, got {cfg.env_id}"
        )
    if not 0.0 < target <= 1.0:
        raise ValueError(f"invalid input `target`: must be in (0, 1], got {target}")
    cfg = dataclasses.replace(cfg, seed=seed, tensorboard=False, curriculum=[])
    policy = thread_policy(cfg).apply()
    budget = cfg.total_timesteps if max_timesteps is None else max_timesteps
    rollout = int(cfg.hyperparams.get("n_steps", 2048)) * cfg.n_envs
    every = max(int(eval_every or cfg.eval_every or rollout), 1)
    run = SolveRun(seed=seed, solved=False, decisions=0, wall_s=0.0, eval_s=0.0)

    class StopWhenSolved(BaseCallback):
        """Evaluates after every update once ``every`` more decisions have been taken."""

        def __init__(self) -> None:
            super().__init__()
            self.next_eval = every
            self.t0 = time.perf_counter()

        def _on_step(self) -> bool:
            return not run.solved  # False ends learn() at once

        def _on_rollout_end(self) -> None:
            buf = self.model.ep_success_buffer
            rate = sum(buf) / len(buf) if buf else 0.0
            wall = time.perf_counter() - self.t0
            run.train_curve.append((self.model.num_timesteps, round(wall, 3), round(rate, 4)))

        def _on_rollout_start(self) -> None:
            # Runs after the previous rollout's update: the policy the user would get.
            n = self.model.num_timesteps
            if n < self.next_eval:
                return
            buf = self.model.ep_success_buffer
            if gate > 0 and (not buf or sum(buf) / len(buf) < gate):
                return
            self.next_eval = n + every
            t = time.perf_counter()
            rate, _ = success_rate(
                self.model, cfg, cfg.eval_episodes, cfg.eval_seed, policy.env, target
            )
            run.eval_s += time.perf_counter() - t
            run.wall_s = time.perf_counter() - self.t0
            run.decisions = n
            run.curve.append((n, run.wall_s, rate))
            if progress is not None:
                progress(run)
            run.solved = rate >= target

    stopper = StopWhenSolved()
    venv = make_vec_env(cfg, None, threads=policy.env)
    model = algorithm_class(cfg.algorithm)(
        cfg.policy,
        venv,
        seed=seed,
        policy_kwargs=cfg.policy_kwargs or None,
        verbose=0,
        device="cpu",
        **cfg.hyperparams,
    )
    stopper.t0 = time.perf_counter()
    model.learn(budget, callback=[threads_callback(policy.env), stopper])
    if not run.solved:
        run.wall_s = time.perf_counter() - stopper.t0
        run.decisions = model.num_timesteps
    venv.close()
    return run


@dataclass
class SolveReport:
    """Every seed's run of one config, with the machine it ran on."""

    config: str
    target: float
    gate: float
    runs: list[SolveRun]
    cores: int
    load_before: tuple[float, float, float]
    load_after: tuple[float, float, float]
    threads: dict[str, Any]

    def _median(self, field: str) -> float | None:
        """Median of a run field over seeds; None unless every seed solved."""
        if not self.runs or not all(r.solved for r in self.runs):
            return None
        return statistics.median(getattr(r, field) for r in self.runs)

    def median_wall(self) -> float | None:
        """Median wall time to solve over seeds; None unless every seed solved."""
        return self._median("wall_s")

    def median_decisions(self) -> float | None:
        """Median decisions to solve over seeds; None unless every seed solved."""
        return self._median("decisions")

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        d = dataclasses.asdict(self)
        d["median_wall_s"] = self.median_wall()
        d["median_decisions"] = self.median_decisions()
        return d


def solve_report(
    cfg: AgentConfig,
    name: str,
    seeds: Sequence[int],
    target: float = 0.9,
    eval_every: int | None = None,
    max_timesteps: int | None = None,
    progress: Callable[[SolveRun], None] | None = None,
    gate: float = 0.0,
) -> SolveReport:
    """:func:`time_to_solve` for each training seed, with the machine's cores and load."""
    from ..threads import in_force

    before = os.getloadavg()
    runs = [time_to_solve(cfg, s, target, eval_every, max_timesteps, progress, gate) for s in seeds]
    pol = thread_policy(cfg)
    return SolveReport(
        config=name,
        target=target,
        gate=gate,
        runs=runs,
        cores=pol.cores,
        load_before=before,
        load_after=os.getloadavg(),
        threads={"policy": pol.as_dict(), "in_force": in_force(pol.env)},
    )


def table(report: SolveReport) -> str:
    """The report as a markdown table, one row per seed and a median row."""
    lines = [
        f"time to {report.target:.0%} success on the model-selection episodes: {report.config}"
        + (
            f" (evaluated once {report.gate:.0%} of training episodes succeed)"
            if report.gate
            else ""
        ),
        f"cores {report.cores}, load {report.load_before[0]:.1f} before / "
        f"{report.load_after[0]:.1f} after, threads {report.threads['policy']}",
        "",
        "| seed | solved | decisions | wall (s) | of it evaluating (s) | train decisions/s |",
        "| ---: | :---: | ---: | ---: | ---: | ---: |",
    ]
    for r in report.runs:
        lines.append(
            f"| {r.seed} | {'yes' if r.solved else 'no'} | {r.decisions:,} | {r.wall_s:.1f} | "
            f"{r.eval_s:.1f} | {r.train_decisions_per_s:,.0f} |"
        )
    mw, md = report.median_wall(), report.median_decisions()
    if mw is None or md is None:
        lines.append("| median | not every seed solved | - | - | - | - |")
    else:
        lines.append(f"| median | all | {md:,.0f} | {mw:.1f} | - | - |")
    return "\n".join(lines)
