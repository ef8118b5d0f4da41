"""Train a Stable-Baselines3 agent from a config: ``python -m agents.train CONFIG``.

Writes under ``--out`` (default ``runs/<config name>``, git-ignored): ``config.toml`` (a
copy), ``monitor.csv`` (one row per finished episode: return, length, wall time),
``checkpoints/`` (every ``checkpoint_every`` steps) and ``model.zip`` (the final model).
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from .common import AgentConfig, algorithm_class, load_config, make_vec_env


def train(
    cfg: AgentConfig,
    out: str | Path,
    timesteps: int | None = None,
    progress_bar: bool = False,
    verbose: int = 0,
) -> Path:
    """Trains ``cfg`` for ``timesteps`` (default the config's) steps; returns the model path."""
    from stable_baselines3.common.callbacks import CheckpointCallback

    steps = cfg.total_timesteps if timesteps is None else timesteps
    if steps < 1:
        raise ValueError(f"invalid input `timesteps`: must be >= 1, got {steps}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    venv = make_vec_env(cfg, out / "monitor.csv")
    cls = algorithm_class(cfg.algorithm)
    model = cls(
        cfg.policy,
        venv,
        seed=cfg.seed,
        policy_kwargs=cfg.policy_kwargs or None,
        verbose=verbose,
        device="cpu",
        **cfg.hyperparams,
    )
    callbacks = []
    if cfg.checkpoint_every > 0:
        callbacks.append(
            CheckpointCallback(
                save_freq=max(cfg.checkpoint_every // cfg.n_envs, 1),
                save_path=str(out / "checkpoints"),
                name_prefix="model",
            )
        )
    model.learn(steps, callback=callbacks or None, progress_bar=progress_bar)
    path = out / "model.zip"
    model.save(path)
    venv.close()
    return path


def main(argv: Sequence[str] | None = None) -> int:
    """Command line entry point."""
    p = argparse.ArgumentParser(prog="python -m agents.train", description=__doc__.splitlines()[0])
    p.add_argument("config", help="agent config, e.g. configs/agents/ppo_swim.toml")
    p.add_argument("--out", help="output directory (default runs/<config stem>)")
    p.add_argument("--timesteps", type=int, help="override total_timesteps")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    args = p.parse_args(argv)
    try:
        cfg = load_config(args.config)
        out = Path(args.out or Path("runs") / Path(args.config).stem)
        out.mkdir(parents=True, exist_ok=True)
        if not (out / "config.toml").exists() or not (out / "config.toml").samefile(args.config):
            shutil.copyfile(args.config, out / "config.toml")
        t0 = time.perf_counter()
        path = train(cfg, out, args.timesteps, not args.no_progress, args.verbose)
    except (ValueError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"saved {path} ({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
