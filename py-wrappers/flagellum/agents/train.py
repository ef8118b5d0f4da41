"""Train a Stable-Baselines3 agent from a config: ``flagellum train CONFIG`` (or
``python -m agents.train CONFIG`` from the repository root).

Writes under ``--out`` (default ``runs/<config name>``, git-ignored):

* ``config.toml``: the resolved config of what ran (after ``--timesteps``, ``--seed``,
  a suite's env keywords), loadable by ``flagellum evaluate``; ``run.json``: the command,
  the source config, versions, steps done, wall time and decisions per second, and the
  thread policy (:mod:`flagellum.threads`) with the thread counts in force during training;
* ``monitor.csv`` (one row per finished episode: return, length, wall time, success),
  whose header names the env id;
* ``tb/`` (TensorBoard, on by default: ``rollout/ep_rew_mean``, ``rollout/success_rate``,
  ``eval/...``), ``checkpoints/`` (every ``checkpoint_every`` steps), ``best_model.zip``
  (with ``eval_every``: the best mean evaluation return on training seeds
  ``eval_seed ..``, never an evaluation seed of the benchmark), ``model.zip`` (the final
  model) and ``vecnormalize.pkl`` (with ``vec_normalize``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import platform
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..provenance import git_commit as _git_commit
from ..resources import agent_config
from .common import (
    PATH_TASKS,
    AgentConfig,
    algorithm_class,
    command_main,
    env_seeds,
    load_config,
    make_native_vec,
    make_vec_env,
    success_wrapper,
    thread_policy,
    to_toml,
)


def _eval_callback(cfg: AgentConfig, out: Path, train_env: Any, threads: int) -> Any:
    """An ``EvalCallback`` on the native batch of ``eval_episodes`` envs, reseeded to the
    same training seeds before every evaluation, so the best model is picked on the same
    episodes each time: env i runs exactly one episode, on seed ``eval_seed + i``."""
    from stable_baselines3.common.callbacks import EvalCallback
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    n = cfg.eval_episodes
    eval_env = make_native_vec(cfg, num_envs=n, threads=threads)
    if cfg.env_id in PATH_TASKS:
        eval_env = success_wrapper(eval_env)
    eval_env = VecMonitor(eval_env)  # wrapped like the training env (VecNormalize syncs by layer)
    if isinstance(train_env, VecNormalize):
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False, **_vn_opts(cfg))

    class SeededEvalCallback(EvalCallback):
        """Reseeds the evaluation env before each evaluation."""

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(cfg.eval_seed)
            return super()._on_step()

    return SeededEvalCallback(
        eval_env,
        n_eval_episodes=cfg.eval_episodes,
        eval_freq=max(cfg.eval_every // cfg.n_envs, 1),
        best_model_save_path=str(out),
        log_path=str(out / "eval"),
        deterministic=True,
        verbose=0,
    )


def _vn_opts(cfg: AgentConfig) -> dict[str, Any]:
    opts = dict(cfg.vec_normalize or {})
    opts.pop("norm_reward", None)
    return opts


def train(
    cfg: AgentConfig,
    out: str | Path,
    timesteps: int | None = None,
    progress_bar: bool = False,
    verbose: int = 0,
) -> Path:
    """Trains ``cfg`` for ``timesteps`` (default the config's) steps; returns the model path.

    Writes the resolved config (``config.toml``) before training starts and ``run.json``
    when it ends."""
    from stable_baselines3.common.callbacks import CheckpointCallback
    from stable_baselines3.common.vec_env import VecNormalize

    steps = cfg.total_timesteps if timesteps is None else timesteps
    if steps < 1:
        raise ValueError(f"invalid input `timesteps`: must be >= 1, got {steps}")
    if timesteps is not None and cfg.curriculum:
        # --timesteps scales the whole schedule; the resolved config records the stages run.
        scale = steps / cfg.total_timesteps
        cur = [{**c, "timesteps": max(1, round(c["timesteps"] * scale))} for c in cfg.curriculum]
        if sum(c["timesteps"] for c in cur) >= steps:
            raise ValueError(f"invalid input `timesteps`: {steps} is too few for the curriculum")
        cfg = dataclasses.replace(cfg, curriculum=cur)
    cfg = dataclasses.replace(cfg, total_timesteps=steps)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.toml").write_text(
        "# The resolved config of this run (what actually ran), written by flagellum train.\n"
        + to_toml(cfg.to_dict())
        + "\n"
    )
    policy = thread_policy(cfg).apply()
    threads_seen = threads_callback(policy.env)
    t0 = time.time()
    cls = algorithm_class(cfg.algorithm)
    tb = None
    if cfg.tensorboard:
        try:
            import tensorboard  # noqa: F401

            tb = str(out / "tb")
        except ImportError:
            print("warning: tensorboard is not installed; no TensorBoard log", file=sys.stderr)
    stages = cfg.stages()
    model = None
    venv = None
    evaluator = None
    for i, (n, stage) in enumerate(stages):
        last = i == len(stages) - 1
        monitor = out / ("monitor.csv" if last else f"stage{i}.monitor.csv")
        new = make_vec_env(stage, monitor, threads=policy.env)
        if cfg.vec_normalize is not None:
            opts = dict(cfg.vec_normalize)
            opts.setdefault("gamma", cfg.hyperparams.get("gamma", 0.99))
            norm = VecNormalize(new, **opts)
            if isinstance(venv, VecNormalize):  # carry the statistics across stages
                norm.obs_rms, norm.ret_rms = venv.obs_rms, venv.ret_rms
            new = norm
        if venv is not None:
            venv.close()
        venv = new
        if model is None:
            try:
                model = cls(
                    cfg.policy,
                    venv,
                    seed=cfg.seed,
                    policy_kwargs=cfg.policy_kwargs or None,
                    verbose=verbose,
                    device="cpu",
                    tensorboard_log=tb,
                    **cfg.hyperparams,
                )
            except BaseException:
                venv.close()  # the monitor file
                raise
        else:
            model.set_env(venv)
        callbacks: list[Any] = [threads_seen]
        if cfg.checkpoint_every > 0:
            callbacks.append(
                CheckpointCallback(
                    save_freq=max(cfg.checkpoint_every // cfg.n_envs, 1),
                    save_path=str(out / "checkpoints"),
                    name_prefix="model",
                    save_vecnormalize=cfg.vec_normalize is not None,
                )
            )
        if cfg.eval_every > 0:
            # Model selection on the config's own env (the last stage), training seeds; one
            # callback over every stage so the best model is the best of the whole run.
            if evaluator is None:
                evaluator = _eval_callback(stages[-1][1], out, venv, policy.env)
            callbacks.append(evaluator)
        model.learn(
            n,
            callback=callbacks,
            progress_bar=progress_bar,
            tb_log_name="run",
            reset_num_timesteps=i == 0,
        )
    assert model is not None and venv is not None
    path = out / "model.zip"
    model.save(path)
    if isinstance(venv, VecNormalize):
        venv.save(str(out / "vecnormalize.pkl"))
    venv.close()
    threads = {"policy": policy.as_dict(), "in_force": threads_seen.seen}
    _write_run_json(out, cfg, model.num_timesteps, time.time() - t0, threads)
    return path


def threads_callback(env_threads: int) -> Any:
    """An SB3 callback that records the thread counts in force
    (:func:`flagellum.threads.in_force`) at the start of training and at the end of every
    rollout, i.e. after the batch stepped and right before the updates; its ``seen`` keeps
    the largest count of each entry (what ``run.json`` reports and the tests check)."""
    from stable_baselines3.common.callbacks import BaseCallback

    from ..threads import in_force

    class ThreadsInForce(BaseCallback):
        """Records the thread counts in force during ``learn()``."""

        def __init__(self) -> None:
            super().__init__()
            self.seen: dict[str, Any] = {}

        def _record(self) -> None:
            for k, v in in_force(env_threads).items():
                if isinstance(v, dict):
                    d = self.seen.setdefault(k, {})
                    for kk, vv in v.items():
                        d[kk] = max(d.get(kk, vv), vv) if isinstance(vv, int) else vv
                else:
                    self.seen[k] = max(self.seen.get(k, v), v)

        def _on_training_start(self) -> None:
            self._record()

        def _on_rollout_end(self) -> None:
            self._record()

        def _on_step(self) -> bool:
            return True

    return ThreadsInForce()


def _write_run_json(
    out: Path, cfg: AgentConfig, done: int, wall: float, threads: dict[str, Any]
) -> None:
    import gymnasium
    import stable_baselines3
    import torch

    info = {
        "command": sys.argv,
        "env_id": cfg.env_id,
        "algorithm": cfg.algorithm,
        "seed": cfg.seed,
        "env_streams": [env_seeds(cfg).start, env_seeds(cfg).stop - 1],
        "commit": _git_commit(),
        "timesteps_requested": cfg.total_timesteps,
        "timesteps_done": int(done),
        "wall_time_s": round(wall, 1),
        "decisions_per_s": round(done / wall, 1) if wall > 0 else None,
        "threads": threads,
        "finished_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "versions": {
            "python": platform.python_version(),
            "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__,
            "gymnasium": gymnasium.__version__,
        },
        "best_model": (out / "best_model.zip").exists(),
    }
    prev = out / "run.json"
    if prev.exists():
        try:
            info["source_config"] = json.loads(prev.read_text()).get("source_config")
        except json.JSONDecodeError:
            pass
    prev.write_text(json.dumps(info, indent=2) + "\n")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The command line of ``flagellum train``."""
    p.add_argument(
        "config",
        help="agent config: a TOML file, or a shipped config's name (e.g. ppo_sharp_joint, "
        "configs/agents/ppo_sharp_joint.toml in a checkout)",
    )
    p.add_argument("--out", help="output directory (default runs/<config stem>)")
    p.add_argument("--timesteps", type=int, help="override total_timesteps")
    p.add_argument("--seed", type=int, help="override the training seed (< 10000)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")


def run(args: argparse.Namespace) -> int:
    """Runs ``flagellum train`` from parsed arguments."""
    src = agent_config(args.config)
    cfg = load_config(src, overrides={} if args.seed is None else {"seed": args.seed})
    default_out = Path("runs") / (src.stem + (f"_s{cfg.seed}" if args.seed is not None else ""))
    out = Path(args.out or default_out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "run.json").write_text(
        json.dumps({"source_config": str(src.resolve()), "command": sys.argv}, indent=2) + "\n"
    )
    t0 = time.perf_counter()
    path = train(cfg, out, args.timesteps, not args.no_progress, args.verbose)
    print(f"saved {path} ({time.perf_counter() - t0:.0f} s)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Command line entry point."""
    return command_main("flagellum train", __doc__, add_arguments, run, argv)


if __name__ == "__main__":
    sys.exit(main())
