"""Agent configs (``configs/agents/*.toml``): reading, validation and building the envs.

A config names the environment (``env_id`` and ``[env_kwargs]``, or a benchmark ``suite``
whose env it trains on, with ``[env_kwargs]`` laid over it), the algorithm
(``algorithm``, ``[hyperparams]``, ``[policy_kwargs]``, ``policy``), ``total_timesteps``,
``n_envs``, ``seed`` (the training seed; env i of the batch gets the stream
``seed * n_envs + i`` (:func:`env_seeds`), so runs of one config with different seeds
share no env stream; all below ``eval_seed``, the model-selection seeds, and 10_000, the
benchmark's evaluation seeds), ``checkpoint_every``, ``eval_every`` / ``eval_episodes`` /
``eval_seed`` (the ``EvalCallback`` that keeps the best model, on training seeds),
``vec_normalize`` (false, true or a table of ``VecNormalize`` options),
``tensorboard`` (default true), ``[threads]`` (``env`` and ``torch``: the thread policy of
:mod:`flagellum.threads`, default ``env`` = the usable cores, ``torch`` = 1) and
``[[curriculum]]`` stages (each ``timesteps`` and an
``[curriculum.env_kwargs]`` table laid over ``env_kwargs``: trained in order before the rest
of ``total_timesteps`` runs on the config's own env, e.g. a rising ``vessel.flow_scale``).
Every field is checked on load; a bad one raises
``ValueError`` naming it (``hyperparams.n_steps``, ``env_kwargs.max_torque``, ...).
"""

from __future__ import annotations

import argparse
import copy
import inspect
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from .._toml import read_toml_input
from ..benchmark.suites import EVAL_SEED0, check_training_seeds
from ..names import (
    ALGORITHMS,
    ENV_IDS,
    PATH_ID,
    PATH_TASKS,
    POLICIES,
    SWIM_ID,
    VESSEL_ID,
    algorithm_class,
    current_id,
)

_FIELDS = {
    "env_id",
    "suite",
    "env_kwargs",
    "algorithm",
    "policy",
    "hyperparams",
    "policy_kwargs",
    "total_timesteps",
    "n_envs",
    "seed",
    "checkpoint_every",
    "eval_every",
    "eval_episodes",
    "eval_seed",
    "vec_normalize",
    "tensorboard",
    "threads",
    "curriculum",
}
# Keyword arguments the trainer sets itself, not allowed in [hyperparams].
_RESERVED = {"policy", "env", "seed", "policy_kwargs", "verbose", "tensorboard_log", "device"}
_VECNORM_KEYS = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}


@dataclass(frozen=True)
class AgentConfig:
    """A validated agent config (see the module docstring for the fields).

    ``env_kwargs`` is resolved: with a ``suite``, the suite's env keywords (its ``path``
    and a ``max_episode_steps`` from its time limit) with the config's laid over them.
    """

    env_id: str
    algorithm: str
    total_timesteps: int
    n_envs: int
    seed: int
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    policy: str = "MlpPolicy"
    checkpoint_every: int = 0
    suite: str | None = None
    eval_every: int = 0
    eval_episodes: int = 16
    eval_seed: int = 9_000
    vec_normalize: dict[str, Any] | None = None
    tensorboard: bool = True
    threads: dict[str, int] = field(default_factory=dict)
    curriculum: list[dict[str, Any]] = field(default_factory=list)

    def stages(self) -> list[tuple[int, AgentConfig]]:
        """(timesteps, config) of each training stage: the curriculum's, then the rest of
        ``total_timesteps`` on the config's own env."""
        import dataclasses

        out = []
        for st in self.curriculum:
            kw = _merge(self.env_kwargs, st.get("env_kwargs", {}))
            out.append(
                (int(st["timesteps"]), dataclasses.replace(self, env_kwargs=kw, curriculum=[]))
            )
        rest = self.total_timesteps - sum(n for n, _ in out)
        out.append((rest, dataclasses.replace(self, curriculum=[])))
        return out

    def to_dict(self) -> dict[str, Any]:
        """The config as a plain mapping (``None`` fields dropped), TOML-ready."""
        d = asdict(self)
        return {k: v for k, v in d.items() if v is not None}

    @property
    def action_mode(self) -> str:
        """The path tasks' action mode (``waveform`` unless ``env_kwargs`` says otherwise);
        ``torque`` on Swim."""
        if self.env_id == SWIM_ID:
            return "torque"
        return str(self.env_kwargs.get("action_mode") or "waveform")


def _err(name: str, reason: str) -> ValueError:
    return ValueError(f"invalid config field `{name}`: {reason}")


def _int(raw: Mapping[str, Any], name: str, lo: int, default: int | None = None) -> int:
    if name not in raw:
        if default is None:
            raise _err(name, "missing (required)")
        return default
    v = raw[name]
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise _err(name, f"must be an integer >= {lo}, got {v!r}")
    return v


def _table(raw: Mapping[str, Any], name: str) -> dict[str, Any]:
    v = raw.get(name, {})
    if not isinstance(v, dict):
        raise _err(name, f"must be a table, got {v!r}")
    return copy.deepcopy(dict(v))


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def suite_env(name: str) -> tuple[str, dict[str, Any]]:
    """The env id and keyword arguments (with ``max_episode_steps``) of a benchmark suite."""
    from ..benchmark.suites import Suite, load_suite

    s = load_suite(name, build=False)
    if not isinstance(s, Suite):
        raise _err("suite", f"{name!r} is a frontier; name one of its points' settings instead")
    kw = s.kwargs()
    kw["max_episode_steps"] = s.max_episode_steps()
    return s.env_id, kw


def validate(raw: Mapping[str, Any], check_env: bool = True) -> AgentConfig:
    """Checks a config mapping and returns it as :class:`AgentConfig`.

    ``check_env`` also builds one environment from ``env_kwargs`` so a bad keyword or value
    fails here (named ``env_kwargs.<name>``) rather than minutes into training.
    """
    unknown = sorted(set(raw) - _FIELDS)
    if unknown:
        raise _err(unknown[0], f"unknown field (allowed: {', '.join(sorted(_FIELDS))})")
    env_kwargs = _table(raw, "env_kwargs")
    suite = raw.get("suite")
    env_id = current_id(raw.get("env_id"))
    if suite is not None:
        if not isinstance(suite, str):
            raise _err("suite", f"must be a suite name, got {suite!r}")
        try:
            sid, skw = suite_env(suite)
        except ValueError as e:
            raise _err("suite", str(e)) from None
        if env_id is not None and env_id != sid:
            raise _err("env_id", f"suite {suite!r} is on {sid}, got {env_id!r}")
        env_id = sid
        env_kwargs = _merge(skw, env_kwargs)
    if env_id not in ENV_IDS:
        raise _err("env_id", f"must be one of {', '.join(ENV_IDS)}, got {env_id!r}")
    algo = raw.get("algorithm")
    if not isinstance(algo, str):
        raise _err("algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {algo!r}")
    cls = algorithm_class(algo)
    allowed = POLICIES.get(algo, ("MlpPolicy",))
    policy = raw.get("policy", allowed[0])
    if policy not in allowed:
        raise _err("policy", f"must be one of {', '.join(allowed)} for {algo}, got {policy!r}")
    hyper = _table(raw, "hyperparams")
    params = inspect.signature(cls.__init__).parameters
    for key in hyper:
        if key in _RESERVED:
            raise _err(f"hyperparams.{key}", "is set by the trainer, not in [hyperparams]")
        if key not in params:
            raise _err(f"hyperparams.{key}", f"not a parameter of {algo}")
    vn = raw.get("vec_normalize", False)
    if isinstance(vn, bool):
        vec_norm: dict[str, Any] | None = {} if vn else None
    elif isinstance(vn, dict):
        bad = sorted(set(vn) - _VECNORM_KEYS)
        if bad:
            raise _err(
                f"vec_normalize.{bad[0]}", f"not an option ({', '.join(sorted(_VECNORM_KEYS))})"
            )
        vec_norm = dict(vn)
    else:
        raise _err("vec_normalize", f"must be true, false or a table, got {vn!r}")
    tb = raw.get("tensorboard", True)
    if not isinstance(tb, bool):
        raise _err("tensorboard", f"must be true or false, got {tb!r}")
    threads = _table(raw, "threads")
    if "threads" in env_kwargs:
        raise _err("env_kwargs.threads", "the batch's threads are set in [threads] (env = N)")
    for key, v in threads.items():
        if key not in ("env", "torch"):
            raise _err(f"threads.{key}", "unknown (allowed: env, torch)")
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise _err(f"threads.{key}", f"must be an integer >= 1, got {v!r}")
    cur = raw.get("curriculum", [])
    if not isinstance(cur, list) or not all(isinstance(c, dict) for c in cur):
        raise _err("curriculum", "must be an array of tables ([[curriculum]])")
    stages = []
    for i, c in enumerate(cur):
        bad = sorted(set(c) - {"timesteps", "env_kwargs"})
        if bad:
            raise _err(f"curriculum[{i}].{bad[0]}", "unknown (allowed: timesteps, env_kwargs)")
        _int(c, "timesteps", 1)
        if not isinstance(c.get("env_kwargs", {}), dict):
            raise _err(f"curriculum[{i}].env_kwargs", "must be a table")
        stages.append(copy.deepcopy(c))
    cfg = AgentConfig(
        env_id=env_id,
        algorithm=algo,
        total_timesteps=_int(raw, "total_timesteps", 1),
        n_envs=_int(raw, "n_envs", 1),
        seed=_int(raw, "seed", 0),
        env_kwargs=env_kwargs,
        hyperparams=hyper,
        policy_kwargs=_table(raw, "policy_kwargs"),
        policy=policy,
        checkpoint_every=_int(raw, "checkpoint_every", 0, default=0),
        suite=suite,
        eval_every=_int(raw, "eval_every", 0, default=0),
        eval_episodes=_int(raw, "eval_episodes", 1, default=16),
        eval_seed=_int(raw, "eval_seed", 0, default=9_000),
        vec_normalize=vec_norm,
        tensorboard=tb,
        threads=threads,
        curriculum=stages,
    )
    if stages and sum(c["timesteps"] for c in stages) >= cfg.total_timesteps:
        raise _err("curriculum", "its stages must leave timesteps for the config's own env")
    streams = env_seeds(cfg)
    try:
        check_training_seeds(streams)
    except ValueError:
        raise _err(
            "seed",
            f"the env streams seed * n_envs .. (seed + 1) * n_envs - 1 must be < {EVAL_SEED0} "
            f"(evaluation seeds), got seed {cfg.seed} x n_envs {cfg.n_envs}",
        ) from None
    if (
        cfg.eval_every > 0
        and streams.start < cfg.eval_seed + cfg.eval_episodes
        and (cfg.eval_seed < streams.stop)
    ):
        raise _err(
            "seed",
            f"the env streams {streams.start}..{streams.stop - 1} (seed * n_envs + i) overlap "
            f"the model-selection seeds {cfg.eval_seed}..{cfg.eval_seed + cfg.eval_episodes - 1}"
            " (eval_seed): pick a smaller seed or move eval_seed",
        )
    if cfg.eval_every > 0 and cfg.eval_seed + cfg.eval_episodes > EVAL_SEED0:
        raise _err(
            "eval_seed",
            f"model selection runs on training seeds: eval_seed + eval_episodes must be <= "
            f"{EVAL_SEED0}, got {cfg.eval_seed} + {cfg.eval_episodes}",
        )
    if check_env:
        for i, (_, st) in enumerate(cfg.stages()):
            try:
                make_single_env(st).close()
            except ValueError as e:
                where = f"curriculum[{i}]." if i < len(stages) else ""
                raise ValueError(f"{where}{e}") from None
    return cfg


def env_seeds(cfg: AgentConfig) -> range:
    """The env seeds (streams) of a training run: env i of training seed S gets
    ``S * n_envs + i``. With the old ``S + i`` seeds 0-4 of a 16-env run shared 12-15 of
    their 16 streams (issue 20); these never overlap between the seeds of one config."""
    return range(cfg.seed * cfg.n_envs, (cfg.seed + 1) * cfg.n_envs)


def load_config(
    path: str | Path, check_env: bool = True, overrides: Mapping[str, Any] | None = None
) -> AgentConfig:
    """Reads and validates a TOML agent config (top-level ``overrides`` laid over it, e.g.
    ``{"seed": 3}``)."""
    p = Path(path)
    raw = read_toml_input(p, "config")
    raw.update(overrides or {})
    return validate(raw, check_env)


def _named(e: Exception) -> ValueError:
    msg = str(e)
    return ValueError(f"invalid config field `env_kwargs`: {msg}")


def make_single_env(cfg: AgentConfig, **extra: Any) -> Any:
    """One Gymnasium env of the config (with the registry's or the config's time limit)."""
    import gymnasium as gym

    import flagellum.envs  # noqa: F401  (registers the ids)

    kwargs = dict(cfg.env_kwargs)
    steps = kwargs.pop("max_episode_steps", None)
    if steps is not None:
        extra["max_episode_steps"] = steps
    try:
        return gym.make(cfg.env_id, **kwargs, **extra)
    except (TypeError, ValueError) as e:
        raise _named(e) from None


def thread_policy(cfg: AgentConfig, cores: int | None = None) -> Any:
    """The :class:`flagellum.threads.ThreadPolicy` of a config on this machine (its
    ``[threads]`` table, the default rule for what it leaves unset)."""
    from ..threads import resolve

    return resolve(
        env=cfg.threads.get("env"), torch=cfg.threads.get("torch"), cores=cores, num_envs=cfg.n_envs
    )


def make_native_vec(
    cfg: AgentConfig, num_envs: int | None = None, threads: int | None = None, infos: str = "final"
) -> Any:
    """The task's native batch through its SB3 adapter (``SwimSB3VecEnv``,
    ``PathFollowingSB3VecEnv``, ``VesselNavigationSB3VecEnv``) on ``threads`` workers
    (default: the config's thread policy), with ``spec`` set to the registered env's so
    monitors and loggers name the real env id. ``infos="final"``: info dicts only for the
    envs whose episode ended (all that training and model selection read)."""
    import gymnasium as gym

    import flagellum.envs  # noqa: F401
    from flagellum.envs import sb3

    adapter = {
        SWIM_ID: sb3.SwimSB3VecEnv,
        PATH_ID: sb3.PathFollowingSB3VecEnv,
        VESSEL_ID: sb3.VesselNavigationSB3VecEnv,
    }[cfg.env_id]
    if threads is None:
        threads = thread_policy(cfg).env
    try:
        venv = adapter(
            num_envs=num_envs or cfg.n_envs, threads=threads, infos=infos, **cfg.env_kwargs
        )
    except (TypeError, ValueError) as e:
        raise _named(e) from None
    venv.spec = gym.spec(cfg.env_id)
    return venv


def success_wrapper(venv: Any) -> Any:
    """``venv`` with ``info["is_success"]`` (from the path tasks' ``success``) in the infos
    of finished episodes, so SB3 logs ``rollout/success_rate`` and ``eval/success_rate``."""
    from stable_baselines3.common.vec_env import VecEnvWrapper

    class VecSuccessInfo(VecEnvWrapper):
        """Copies ``success`` to ``is_success`` in every info that has it."""

        def reset(self) -> Any:
            return self.venv.reset()

        def step_wait(self) -> Any:
            obs, rewards, dones, infos = self.venv.step_wait()
            for info in infos:
                if "success" in info:
                    info["is_success"] = bool(info["success"])
            return obs, rewards, dones, infos

    return VecSuccessInfo(venv)


def make_vec_env(
    cfg: AgentConfig, monitor_file: str | Path | None = None, threads: int | None = None
) -> Any:
    """The training VecEnv: the native batch (:func:`make_native_vec`), env i seeded with
    the stream ``seed * n_envs + i`` (:func:`env_seeds`), ``is_success`` in its infos (path tasks), wrapped in
    ``VecMonitor`` (CSV at ``monitor_file``, header naming the env id)."""
    from stable_baselines3.common.vec_env import VecMonitor

    venv = make_native_vec(cfg, threads=threads)
    venv.seed(env_seeds(cfg).start)
    info_keywords: tuple[str, ...] = ()
    if cfg.env_id in PATH_TASKS:
        venv = success_wrapper(venv)
        info_keywords = ("success", "waypoints_reached")
    return VecMonitor(
        venv, str(monitor_file) if monitor_file else None, info_keywords=info_keywords
    )


# -- writing a resolved config back as TOML ------------------------------------------------


def _toml_value(v: Any) -> str:
    import json

    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        if isinstance(v, float) and not math.isfinite(v):
            return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _key(k: str) -> str:
    import re

    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _toml_value(k)


def to_toml(d: Mapping[str, Any], _prefix: str = "") -> str:
    """A TOML document of a mapping (scalars first, then one table per nested mapping)."""
    lines = [f"{_key(k)} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, Mapping)]
    for k, v in d.items():
        if isinstance(v, Mapping):
            name = f"{_prefix}{_key(k)}"
            lines.append("")
            lines.append(f"[{name}]")
            body = to_toml(v, name + ".")
            if body:
                lines.append(body)
    return "\n".join(lines).strip("\n")


def command_main(
    prog: str,
    doc: str,
    add_arguments: Callable[[argparse.ArgumentParser], None],
    run: Callable[[argparse.Namespace], int],
    argv: Sequence[str] | None = None,
) -> int:
    """A command's entry point: parses ``argv`` with ``add_arguments``, calls ``run``, and
    turns a ``ValueError`` or ``RuntimeError`` into ``error: ...`` on stderr and exit 2."""
    p = argparse.ArgumentParser(prog=prog, description=doc.splitlines()[0])
    add_arguments(p)
    args = p.parse_args(argv)
    try:
        return run(args)
    except (ValueError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
