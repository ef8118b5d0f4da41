"""rl-baselines3-zoo on the native batches: ``python -m flagellum.agents.zoo ARGS`` (logs
under ``runs/zoo`` unless ``-f``/``--log-folder`` is given: :func:`zoo_args`).

The same command line as ``python -m rl_zoo3.train`` (``--algo ppo --env
flagellum/VesselNavigation-v1 --conf-file configs/zoo/ppo.yml ...``; ``--gym-packages
flagellum.envs`` is implied), but the zoo's ``n_envs`` environments are one native Rust batch
(:mod:`flagellum.envs.sb3`) instead of a ``DummyVecEnv`` of single envs, for the training
env and the evaluation env alike. What the zoo wraps around its envs is kept: a
``VecMonitor`` writing ``monitor.csv`` in the run's folder (with ``is_success`` from the
path tasks' ``success``, so the zoo logs success rates), the zoo's ``vec_env_wrapper``,
``VecNormalize`` and frame stacking. Seeds: env i of a run seeded S gets S + i, as in the
zoo. The thread policy (:mod:`flagellum.threads`) holds unless ``--num-threads`` says
otherwise.

Why not ``ExperimentManager.default_vec_env_cls``: the zoo would still build (and log) a
single env per slot and hand the batch those envs; the batch builds its robots itself.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import Any


def _adapters() -> dict[str, Any]:
    from flagellum.envs import sb3

    return {
        "flagellum/Swim-v0": sb3.SwimSB3VecEnv,
        "flagellum/PathFollowing-v1": sb3.PathFollowingSB3VecEnv,
        "flagellum/VesselNavigation-v1": sb3.VesselNavigationSB3VecEnv,
    }


def native_experiment_manager() -> type:
    """rl_zoo3's ``ExperimentManager`` with ``create_envs`` building our native batch for
    our env ids (any other id falls back to the zoo's own)."""
    import gymnasium as gym
    from rl_zoo3.exp_manager import ExperimentManager
    from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor

    from .common import PATH_TASKS, success_wrapper

    class NativeExperimentManager(ExperimentManager):
        """Builds the zoo's envs as one native batch (module docstring)."""

        def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> Any:
            env_id = self.env_name.gym_id
            adapter = _adapters().get(env_id)
            if adapter is None:
                return super().create_envs(n_envs, eval_env, no_log)
            log_dir = None if eval_env or no_log else self.save_path
            kwargs = dict(self.eval_env_kwargs if eval_env else self.env_kwargs)
            spec = gym.spec(env_id)
            kwargs.setdefault("max_episode_steps", spec.max_episode_steps)
            venv: Any = adapter(num_envs=n_envs, infos="final", **kwargs)
            venv.spec = spec
            venv.seed(self.seed)
            keywords: tuple[str, ...] = ()
            if env_id in PATH_TASKS:
                venv = success_wrapper(venv)
                keywords = ("is_success",)
            if log_dir is not None:
                os.makedirs(log_dir, exist_ok=True)
            venv = VecMonitor(
                venv,
                None if log_dir is None else os.path.join(log_dir, "monitor.csv"),
                info_keywords=keywords,
            )
            if self.vec_env_wrapper is not None:
                venv = self.vec_env_wrapper(venv)
            venv = self._maybe_normalize(venv, eval_env)
            if self.frame_stack is not None:
                venv = VecFrameStack(venv, self.frame_stack)
            return venv

    return NativeExperimentManager


#: rl_zoo3's log folder when the command line names none (the zoo's own default, ``logs/``,
#: would land in the working directory; ``runs/`` is git-ignored in a checkout).
DEFAULT_LOG_FOLDER = "runs/zoo"


def zoo_args(args: Sequence[str]) -> list[str]:
    """The zoo's command line: ``args`` with ``--gym-packages flagellum.envs`` and
    ``--log-folder runs/zoo`` added unless they are given."""
    out = list(args)
    if "--gym-packages" not in out:
        out += ["--gym-packages", "flagellum.envs"]
    given = {a.split("=", 1)[0] for a in out}
    if not given & {"-f", "--log-folder"}:
        out += ["--log-folder", DEFAULT_LOG_FOLDER]
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Runs rl_zoo3's ``train`` with :func:`native_experiment_manager`."""
    try:
        import rl_zoo3.train as zoo_train
    except ImportError:
        print("error: rl-baselines3-zoo is not installed (pip install rl_zoo3)", file=sys.stderr)
        return 2
    import flagellum.envs  # noqa: F401  (registers the ids)

    args = zoo_args(sys.argv[1:] if argv is None else argv)
    zoo_train.ExperimentManager = native_experiment_manager()
    old = sys.argv
    sys.argv = ["flagellum.agents.zoo", *args]
    try:
        zoo_train.train()
    finally:
        sys.argv = old
    return 0


if __name__ == "__main__":
    sys.exit(main())
