"""``flagellum baseline``: the LOS nested controller (heading law + speed PI) as a policy
on the path tasks, over seeded episodes: success rate, cross-track error, time, energy."""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..names import PATH_TASK_BY_SHORT_NAME as TASKS


@dataclass(frozen=True)
class EpisodeResult:
    """One LOS episode: outcome, errors (m), duration (s) and energy (J)."""

    task: str
    seed: int
    success: bool
    end: str
    waypoints_reached: int
    mean_abs_cross_track: float
    max_abs_cross_track: float
    time: float
    dissipated_energy: float
    direction: str


def run_episode(env: Any, seed: int, k_ph: float, v_ref: float) -> tuple[EpisodeResult, Any]:
    """Runs :class:`flagellum.envs.baseline.LOSPolicy` on ``env`` for one seeded episode."""
    from ..benchmark.metrics import EpisodeRecorder
    from ..envs.baseline import LOSPolicy

    u = env.unwrapped
    dt = float(u.task_config["control_dt"])
    policy = LOSPolicy(env, k_ph=k_ph, v_ref=v_ref)
    obs, info = env.reset(seed=seed)
    # The benchmark's recorder: the same definitions of end, cross-track and energy.
    rec = EpisodeRecorder(seed, info, u.waypoints, float("inf"), control_dt=dt)
    state, start = None, np.ones(1, dtype=bool)
    while True:
        action, state = policy.predict(obs[None], state, start)
        start[:] = False
        obs, reward, term, trunc, info = env.step(action[0])
        rec.step(reward, term, trunc, info)
        if term or trunc:
            break
    m = rec.finish()
    wps = u.waypoints
    direction = (
        "-"
        if u.task_config.get("vessel") is None
        else ("downstream" if wps[-1, 0] > 0 else "upstream")
    )
    res = EpisodeResult(
        task=env.spec.id if env.spec else "",
        seed=int(seed),
        success=m.success,
        end=m.end,
        waypoints_reached=m.waypoints_reached,
        mean_abs_cross_track=m.mean_abs_cross_track,
        max_abs_cross_track=m.max_abs_cross_track,
        time=m.elapsed,
        dissipated_energy=m.energy,
        direction=direction,
    )
    return res, (m.xy, wps)


def table(results: list[EpisodeResult]) -> str:
    """A markdown table: one row per task (and vessel direction)."""
    lines = [
        "| task | episodes | success | mean abs e_w (m) | max abs e_w (m) | time (s) | energy (J) |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    groups: dict[tuple[str, str], list[EpisodeResult]] = {}
    for r in results:
        groups.setdefault((r.task, r.direction), []).append(r)
    for (task, direction), rs in groups.items():
        name = task if direction == "-" else f"{task} ({direction})"
        ok = [r for r in rs if r.success]
        t = f"{np.mean([r.time for r in ok]):.1f}" if ok else "-"
        lines.append(
            f"| {name} | {len(rs)} | {len(ok)}/{len(rs)} "
            f"| {np.mean([r.mean_abs_cross_track for r in rs]):.3f} "
            f"| {np.max([r.max_abs_cross_track for r in rs]):.3f} | {t} "
            f"| {np.mean([r.dissipated_energy for r in rs]):.3f} |"
        )
    return "\n".join(lines)


def register(sub: Any) -> None:
    """Adds the ``baseline`` subcommand."""
    p = sub.add_parser("baseline", help="LOS nested controller as a policy on the path tasks")
    p.add_argument("--task", choices=[*TASKS, "both"], default="both", help="(%(default)s)")
    p.add_argument("--episodes", type=int, default=10, help="seeds 0..n-1 (%(default)s)")
    p.add_argument("--k-ph", type=float, default=3.0, help="heading gain (%(default)s)")
    p.add_argument("--v-ref", type=float, default=0.025, help="speed set-point m/s (%(default)s)")
    p.add_argument("--plot", metavar="PNG", help="save the tracks to this image")
    p.add_argument("--json", action="store_true", help="print JSON rows instead of the table")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Runs the episodes with a progress bar and prints the table."""
    import gymnasium as gym

    from flagellum.envs import PathFollowingEnv, VesselNavigationEnv  # (registers the ids)

    if not 1 <= args.episodes <= 10_000:
        raise ValueError(f"invalid input `--episodes`: must be in [1, 10000], got {args.episodes}")
    names = list(TASKS) if args.task == "both" else [args.task]
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm ships with the rl extra
        tqdm = None
    results, tracks = [], []
    for name in names:
        env = gym.make(TASKS[name])
        base = env.unwrapped
        assert isinstance(base, (PathFollowingEnv, VesselNavigationEnv))
        vessel = base.task_config.get("vessel")
        radius = None if vessel is None else float(vessel["radius"])
        seeds = range(args.episodes)
        it = tqdm(seeds, desc=TASKS[name], unit="episode") if tqdm else seeds
        for seed in it:
            res, track = run_episode(env, seed, args.k_ph, args.v_ref)
            results.append(res)
            tracks.append((name, res, track, radius))
        env.close()
    if args.json:
        print(json.dumps([asdict(r) for r in results]))
    else:
        print(table(results))
    if args.plot:
        _plot(tracks, args.plot)
    return 0


def _plot(tracks: list, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted({t[0] for t in tracks}, key=list(TASKS).index)
    fig, axes = plt.subplots(1, len(names), figsize=(6 * len(names), 4.5), squeeze=False)
    for ax, name in zip(axes[0], names, strict=True):
        mine = [t for t in tracks if t[0] == name]
        for _, res, (xy, wps), _ in mine[:6]:
            (line,) = ax.plot(xy[:, 0], xy[:, 1], lw=1, label=f"seed {res.seed}: {res.end}")
            ax.plot(wps[:, 0], wps[:, 1], "o--", color=line.get_color(), ms=3, lw=0.6)
        radius = mine[0][3]
        if radius is not None:
            for y in (-radius, radius):
                ax.axhline(y, color="darkred", lw=2)
        ax.set_title(TASKS[name])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_aspect("equal")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
