"""Agent configs (``configs/agents/*.toml``): reading, validation and building the envs.

A config names the environment (``env_id``, ``[env_kwargs]``), the algorithm
(``algorithm``, ``[hyperparams]``, ``[policy_kwargs]``, ``policy``), ``total_timesteps``,
``n_envs``, ``seed`` and ``checkpoint_every``. Every field is checked on load; a bad one
raises ``ValueError`` naming it (``hyperparams.n_steps``, ``env_kwargs.max_torque``, ...).
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

SWIM_ID = "flagellum/Swim-v0"
PATH_ID = "flagellum/PathFollowing-v1"
VESSEL_ID = "flagellum/VesselNavigation-v0"
#: The path tasks (waypoints, cross-track error, success).
PATH_TASKS = (PATH_ID, VESSEL_ID)
ENV_IDS = (SWIM_ID, PATH_ID, VESSEL_ID)
ALGORITHMS = ("PPO", "A2C", "SAC", "TD3", "DDPG")
_FIELDS = {
    "env_id",
    "env_kwargs",
    "algorithm",
    "policy",
    "hyperparams",
    "policy_kwargs",
    "total_timesteps",
    "n_envs",
    "seed",
    "checkpoint_every",
}
# Keyword arguments the trainer sets itself, not allowed in [hyperparams].
_RESERVED = {"policy", "env", "seed", "policy_kwargs", "verbose", "tensorboard_log", "device"}


@dataclass(frozen=True)
class AgentConfig:
    """A validated agent config (see the module docstring for the fields)."""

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


def _err(name: str, reason: str) -> ValueError:
    return ValueError(f"invalid config field `{name}`: {reason}")


def _int(raw: dict[str, Any], name: str, lo: int, default: int | None = None) -> int:
    if name not in raw:
        if default is None:
            raise _err(name, "missing (required)")
        return default
    v = raw[name]
    if isinstance(v, bool) or not isinstance(v, int) or v < lo:
        raise _err(name, f"must be an integer >= {lo}, got {v!r}")
    return v


def _table(raw: dict[str, Any], name: str) -> dict[str, Any]:
    v = raw.get(name, {})
    if not isinstance(v, dict):
        raise _err(name, f"must be a table, got {v!r}")
    return dict(v)


def algorithm_class(name: str) -> type:
    """The Stable-Baselines3 class of an algorithm name (``PPO``, ``SAC``, ...)."""
    import stable_baselines3 as sb3

    if name not in ALGORITHMS:
        raise _err("algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {name!r}")
    return getattr(sb3, name)


def validate(raw: dict[str, Any], check_env: bool = True) -> AgentConfig:
    """Checks a config mapping and returns it as :class:`AgentConfig`.

    ``check_env`` also builds one environment from ``env_kwargs`` so a bad keyword or value
    fails here (named ``env_kwargs.<name>``) rather than minutes into training.
    """
    unknown = sorted(set(raw) - _FIELDS)
    if unknown:
        raise _err(unknown[0], f"unknown field (allowed: {', '.join(sorted(_FIELDS))})")
    env_id = raw.get("env_id")
    if env_id not in ENV_IDS:
        raise _err("env_id", f"must be one of {', '.join(ENV_IDS)}, got {env_id!r}")
    algo = raw.get("algorithm")
    if not isinstance(algo, str):
        raise _err("algorithm", f"must be one of {', '.join(ALGORITHMS)}, got {algo!r}")
    cls = algorithm_class(algo)
    policy = raw.get("policy", "MlpPolicy")
    if policy != "MlpPolicy":
        raise _err("policy", f"only MlpPolicy fits these vector observations, got {policy!r}")
    hyper = _table(raw, "hyperparams")
    params = inspect.signature(cls.__init__).parameters
    for key in hyper:
        if key in _RESERVED:
            raise _err(f"hyperparams.{key}", "is set by the trainer, not in [hyperparams]")
        if key not in params:
            raise _err(f"hyperparams.{key}", f"not a parameter of {algo}")
    cfg = AgentConfig(
        env_id=env_id,
        algorithm=algo,
        total_timesteps=_int(raw, "total_timesteps", 1),
        n_envs=_int(raw, "n_envs", 1),
        seed=_int(raw, "seed", 0),
        env_kwargs=_table(raw, "env_kwargs"),
        hyperparams=hyper,
        policy_kwargs=_table(raw, "policy_kwargs"),
        policy=policy,
        checkpoint_every=_int(raw, "checkpoint_every", 0, default=0),
    )
    if check_env:
        make_single_env(cfg).close()
    return cfg


def load_config(path: str | Path, check_env: bool = True) -> AgentConfig:
    """Reads and validates a TOML agent config."""
    p = Path(path)
    try:
        raw = tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise ValueError(f"invalid input `config`: no such file {p}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"invalid input `config`: {p} is not valid TOML: {e}") from None
    return validate(raw, check_env)


def _named(e: Exception) -> ValueError:
    msg = str(e)
    return ValueError(f"invalid config field `env_kwargs`: {msg}")


def make_single_env(cfg: AgentConfig, **extra: Any) -> Any:
    """One Gymnasium env of the config (with the registry's time limit)."""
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


def make_vec_env(cfg: AgentConfig, monitor_file: str | Path | None = None) -> Any:
    """The training VecEnv: the task's native batch through its SB3 adapter
    (``SwimSB3VecEnv``, ``PathFollowingSB3VecEnv``, ``VesselNavigationSB3VecEnv``), seeded
    with ``seed`` (env i gets seed + i) and wrapped in ``VecMonitor`` (CSV at
    ``monitor_file``)."""
    from stable_baselines3.common.vec_env import VecMonitor

    from flagellum.envs import sb3

    adapter = {
        SWIM_ID: sb3.SwimSB3VecEnv,
        PATH_ID: sb3.PathFollowingSB3VecEnv,
        VESSEL_ID: sb3.VesselNavigationSB3VecEnv,
    }[cfg.env_id]
    try:
        venv = adapter(num_envs=cfg.n_envs, **cfg.env_kwargs)
    except (TypeError, ValueError) as e:
        raise _named(e) from None
    venv.seed(cfg.seed)
    info_keywords = ("success", "waypoints_reached") if cfg.env_id in PATH_TASKS else ()
    return VecMonitor(
        venv, str(monitor_file) if monitor_file else None, info_keywords=info_keywords
    )
