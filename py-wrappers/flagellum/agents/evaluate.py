"""Evaluate a trained model against the baselines: ``flagellum evaluate RUN_DIR`` (or
``python -m agents.evaluate RUN_DIR`` from the repository root).

Every policy (the saved model, then the baselines that fit the run's task and action mode)
runs the same seeded episodes on the run's env config. Path tasks: the benchmark's runner
(:func:`flagellum.benchmark.runner.run_policy`, the native batch) and baselines
(``los-thesis``, ``los-tuned`` and ``random`` in the waveform and heading modes, ``random``
in the joint and torque modes), energy the sum of ``info["energy"]``; Swim: one loop
(:func:`run_episodes`) with a random and an open-loop travelling-wave torque policy.
Prints a table and saves a figure (learning curve from ``monitor.csv``, example
trajectories, returns per episode). The model acts through the run's ``vecnormalize.pkl``
if there is one.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..benchmark.metrics import EpisodeMetrics, wilson_interval
from ..benchmark.runner import PolicySpec
from ..benchmark.suites import Suite
from .common import (
    PATH_TASKS,
    VESSEL_ID,
    AgentConfig,
    algorithm_class,
    command_main,
    load_config,
    make_single_env,
)


@dataclass
class Episode:
    """One evaluated episode: return, length (decisions), flags and the head's track."""

    seed: int
    ret: float
    length: int
    success: bool
    terminated: bool
    mean_abs_cross_track: float  # m (PathFollowing), nan on Swim
    energy: float  # J dissipated (PathFollowing) or control cost paid (Swim)
    x_speed: float  # net head x displacement / episode time (m/s)
    xy: np.ndarray = field(repr=False)  # (length + 1, 2) head positions (m)
    waypoints: np.ndarray | None = field(default=None, repr=False)
    metrics: EpisodeMetrics | None = field(default=None, repr=False)  # path tasks


def run_episodes(policy: Any, cfg: AgentConfig, seeds: Sequence[int]) -> list[Episode]:
    """Runs ``policy.predict`` (deterministic) on one env of ``cfg`` for each seed (Swim)."""
    env = make_single_env(cfg)
    dt = control_dt(cfg)
    out = []
    for seed in seeds:
        obs, info = env.reset(seed=int(seed))
        xy = [(info["x_position"], info["y_position"])]
        state, start = None, np.ones(1, dtype=bool)
        ret, n, energy, done = 0.0, 0, 0.0, False
        terminated = False
        while not done:
            action, state = policy.predict(obs[None], state, start, deterministic=True)
            start = np.zeros(1, dtype=bool)
            obs, r, terminated, truncated, info = env.step(action[0])
            done = terminated or truncated
            ret += float(r)
            n += 1
            xy.append((info["x_position"], info["y_position"]))
            energy -= info["reward_ctrl"]
        track = np.asarray(xy)
        out.append(
            Episode(
                seed=int(seed),
                ret=ret,
                length=n,
                success=False,
                terminated=bool(terminated),
                mean_abs_cross_track=float("nan"),
                energy=energy,
                x_speed=float((track[-1, 0] - track[0, 0]) / (n * dt)),
                xy=track,
            )
        )
    env.close()
    return out


def _from_metrics(e: EpisodeMetrics, dt: float) -> Episode:
    xy = e.xy if e.xy is not None else np.zeros((1, 2))
    return Episode(
        seed=e.seed,
        ret=e.ret,
        length=e.decisions,
        success=e.success,
        terminated=e.end != "time limit",
        mean_abs_cross_track=e.mean_abs_cross_track,
        energy=e.energy,
        x_speed=float((xy[-1, 0] - xy[0, 0]) / max(e.decisions * dt, 1e-12)),
        xy=xy,
        waypoints=e.waypoints,
        metrics=e,
    )


def run_suite(cfg: AgentConfig) -> Suite:
    """The run's env config as a benchmark :class:`Suite` (its time limit from
    ``max_episode_steps``, default the registry's 600 decisions)."""
    kw = dict(cfg.env_kwargs)
    steps = int(kw.pop("max_episode_steps", None) or 600)
    path = kw.pop("path", None)
    return Suite(
        name=cfg.suite or "run",
        description="",
        env_id=cfg.env_id,
        time_limit=steps * control_dt(cfg),
        n_eval=1,
        path=dict(path) if isinstance(path, dict) else {},
        env_kwargs=kw if not isinstance(path, str) else {**kw, "path": path},
    )


def run_path_episodes(spec: PolicySpec, cfg: AgentConfig, seeds: Sequence[int]) -> list[Episode]:
    """A policy spec on the run's path task, one episode per seed (the benchmark runner)."""
    from ..benchmark.baselines import run_spec

    dt = control_dt(cfg)
    eps = run_spec(spec, run_suite(cfg), seeds)
    return [_from_metrics(e, dt) for e in eps]


def control_dt(cfg: AgentConfig) -> float:
    """The decision time (s) of the config's env (its kwarg or the task's default)."""
    if cfg.env_kwargs.get("control_dt") is not None:
        return float(cfg.env_kwargs["control_dt"])
    if cfg.env_id in PATH_TASKS:
        from flagellum.envs.path import PATH_DEFAULTS, VESSEL_DEFAULTS

        defaults = VESSEL_DEFAULTS if cfg.env_id == VESSEL_ID else PATH_DEFAULTS
        return float(defaults["control_dt"])
    from flagellum.envs._config import SWIM_DEFAULTS

    return float(SWIM_DEFAULTS["control_dt"])


def baselines(cfg: AgentConfig, seed: int = 0) -> dict[str, Any]:
    """The baselines that fit the run's task and action mode, by name: on the path tasks
    :class:`PolicySpec`s (``los-thesis``, ``los-tuned`` and ``los-anticipate`` where the
    run's suite was searched, in the waveform and heading modes; ``random`` in every mode); on Swim, policies (random and
    the open-loop travelling wave)."""
    if cfg.env_id in PATH_TASKS:
        from ..benchmark.baselines import baselines as specs

        return {f"{s.name} ({s.mode})": s for s in specs(cfg.suite or "", cfg.action_mode)}
    from ..policies import RandomPolicy, TravellingWavePolicy

    env = make_single_env(cfg)
    dim = int(env.action_space.shape[0])
    env.close()
    dt = control_dt(cfg)
    return {
        "random": RandomPolicy(dim, seed),
        "travelling wave (2 Hz)": TravellingWavePolicy(dim, dt, frequency=2.0),
    }


@dataclass(frozen=True)
class Row:
    """Aggregates of one policy's episodes."""

    name: str
    episodes: int
    success_rate: float
    mean_return: float
    std_return: float
    mean_abs_cross_track: float
    mean_time_to_finish: float  # s over the successful episodes, nan if none
    mean_energy: float
    mean_x_speed: float
    success_interval: tuple[float, float] = (float("nan"), float("nan"))
    median_time: float = float("nan")  # s over the successful episodes
    median_energy: float = float("nan")  # J over the successful episodes


def summarize(name: str, eps: Sequence[Episode], dt: float) -> Row:
    """The table row of a policy's episodes."""
    rets = np.array([e.ret for e in eps])
    fin = [e.length * dt for e in eps if e.success]
    k = sum(e.success for e in eps)
    ok_energy = [e.energy for e in eps if e.success]
    return Row(
        name=name,
        episodes=len(eps),
        success_rate=float(np.mean([e.success for e in eps])),
        mean_return=float(rets.mean()),
        std_return=float(rets.std()),
        mean_abs_cross_track=float(np.mean([e.mean_abs_cross_track for e in eps])),
        mean_time_to_finish=float(np.mean(fin)) if fin else float("nan"),
        mean_energy=float(np.mean([e.energy for e in eps])),
        mean_x_speed=float(np.mean([e.x_speed for e in eps])),
        success_interval=wilson_interval(int(k), len(eps)),
        median_time=float(np.median(fin)) if fin else float("nan"),
        median_energy=float(np.median(ok_energy)) if ok_energy else float("nan"),
    )


def table(rows: Sequence[Row], env_id: str) -> str:
    """A Markdown table of the rows (columns fitting the task)."""
    if env_id in PATH_TASKS:
        head = (
            "| policy | episodes | success [95 % CI] | mean return | mean \\|e_w\\| (cm) "
            "| median time to finish (s) | median energy (mJ) |"
        )
        lines = [head, "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for r in rows:
            lo, hi = r.success_interval
            lines.append(
                f"| {r.name} | {r.episodes} | {r.success_rate:.0%} [{lo:.0%}, {hi:.0%}] "
                f"| {r.mean_return:.2f} +- {r.std_return:.2f} | {100 * r.mean_abs_cross_track:.1f} "
                f"| {r.median_time:.0f} | {1e3 * r.median_energy:.2f} |"
            )
    else:
        head = "| policy | episodes | mean return | head x-speed (mm/s) | control cost |"
        lines = [head, "| --- | ---: | ---: | ---: | ---: |"]
        for r in rows:
            lines.append(
                f"| {r.name} | {r.episodes} | {r.mean_return:.2f} +- {r.std_return:.2f} | "
                f"{1e3 * r.mean_x_speed:.2f} | {r.mean_energy:.4f} |"
            )
    return "\n".join(lines)


def read_monitor(path: Path) -> np.ndarray:
    """The (return, length) rows of an SB3 monitor CSV, shape (episodes, 2)."""
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return np.array([(float(r["r"]), float(r["l"])) for r in rows]).reshape(-1, 2)


def plot(results: dict[str, list[Episode]], env_id: str, monitor: Path | None, path: Path) -> None:
    """Saves the learning curve (if ``monitor`` exists), example tracks and returns."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    curve = read_monitor(monitor) if monitor is not None and monitor.exists() else None
    data = curve if curve is not None and len(curve) > 0 else None
    n = 2 + (data is not None)
    fig, axes = plt.subplots(1, n, figsize=(5 * n, 4))
    k = 0
    if data is not None:
        ax = axes[0]
        steps = np.cumsum(data[:, 1])
        ax.plot(steps, data[:, 0], ".", ms=2, alpha=0.3, label="episodes")
        w = max(len(data) // 20, 1)
        if len(data) >= w:
            smooth = np.convolve(data[:, 0], np.ones(w) / w, mode="valid")
            ax.plot(steps[w - 1 :], smooth, "-", label=f"mean of {w}")
        ax.set_xlabel("environment steps")
        ax.set_ylabel("episode return")
        ax.set_title("learning curve")
        ax.legend()
        k = 1
    ax = axes[k]
    for i, (name, eps) in enumerate(results.items()):
        e = eps[0]
        if env_id in PATH_TASKS and i == 0 and e.waypoints is not None:
            ax.plot(e.waypoints[:, 0], e.waypoints[:, 1], "k--o", ms=3, lw=1, label="path")
        if env_id in PATH_TASKS:
            ax.plot(e.xy[:, 0], e.xy[:, 1], label=name)
        else:
            t = np.arange(len(e.xy))
            ax.plot(t, 1e3 * (e.xy[:, 0] - e.xy[0, 0]), label=name)
    if env_id in PATH_TASKS:
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_title(f"head track, seed {next(iter(results.values()))[0].seed}")
    else:
        ax.set_xlabel("decision")
        ax.set_ylabel("head x - x0 (mm)")
        ax.set_title(f"head progress, seed {next(iter(results.values()))[0].seed}")
    ax.legend(fontsize=8)
    ax = axes[k + 1]
    for name, eps in results.items():
        ax.plot([e.seed for e in eps], [e.ret for e in eps], "o-", ms=3, label=name)
    ax.set_xlabel("seed")
    ax.set_ylabel("episode return")
    ax.set_title("evaluation returns")
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def evaluate(
    run_dir: str | Path,
    episodes: int = 10,
    seed: int = 1000,
    model_file: str = "model.zip",
    plot_path: str | Path | None = None,
) -> tuple[list[Row], dict[str, list[Episode]]]:
    """Evaluates ``run_dir``'s model and the baselines on seeds ``seed .. seed+episodes-1``."""
    run = Path(run_dir)
    if episodes < 1:
        raise ValueError(f"invalid input `episodes`: must be >= 1, got {episodes}")
    cfg = load_config(run / "config.toml")
    model_path = run / model_file
    if not model_path.exists():
        raise ValueError(f"invalid input `run_dir`: no {model_file} in {run}")
    model: Any = algorithm_class(cfg.algorithm).load(model_path, device="cpu")
    stats = run / "vecnormalize.pkl"
    if stats.exists():
        import pickle

        from ..benchmark.shipped import NormalizedPolicy

        with open(stats, "rb") as f:
            vn = pickle.load(f)
        vn.training = False
        model = NormalizedPolicy(model, vn)
    seeds = list(range(seed, seed + episodes))
    name = f"{cfg.algorithm} ({run.name})"
    if cfg.env_id in PATH_TASKS:
        mine = PolicySpec(name, cfg.action_mode, lambda env: model, kind="learned")
        specs = {name: mine, **baselines(cfg, seed)}
        results = {n: run_path_episodes(sp, cfg, seeds) for n, sp in specs.items()}
    else:
        policies = {name: model, **baselines(cfg, seed)}
        results = {n: run_episodes(p, cfg, seeds) for n, p in policies.items()}
    dt = control_dt(cfg)
    rows = [summarize(name, eps, dt) for name, eps in results.items()]
    plot(results, cfg.env_id, run / "monitor.csv", Path(plot_path or run / "evaluation.png"))
    return rows, results


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command line of ``flagellum evaluate``."""
    p.add_argument("run_dir", help="a training output directory (config.toml, model.zip)")
    p.add_argument("--episodes", type=int, default=10, help="episodes per policy (%(default)s)")
    p.add_argument("--seed", type=int, default=1000, help="first episode seed (%(default)s)")
    p.add_argument("--model", default="model.zip", help="model file in RUN_DIR (%(default)s)")
    p.add_argument("--plot", help="figure path (default RUN_DIR/evaluation.png)")


def run(args: argparse.Namespace) -> int:
    """Runs ``flagellum evaluate`` from parsed arguments (under the thread policy,
    :mod:`flagellum.threads`: the policies' inference beside the batch's workers)."""
    from ..threads import resolve

    resolve().apply()
    rows, _ = evaluate(args.run_dir, args.episodes, args.seed, args.model, args.plot)
    cfg = load_config(Path(args.run_dir) / "config.toml", check_env=False)
    print(table(rows, cfg.env_id))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Command line entry point."""
    return command_main("flagellum evaluate", __doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
