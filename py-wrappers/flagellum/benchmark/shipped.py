"""Shipped learned policies: ``agents/policies/index.toml`` and loading them.

Each ``[[policy]]`` entry has ``name``, ``group`` (the configuration: entries of one group
differ only by training seed and are aggregated over seeds; default the name), ``suites``,
``env_id``, ``action_mode``, ``algorithm``, ``file`` (relative to the index, < 2 MB,
``stable_baselines3.<ALGO>.load(file)``), ``training_seed`` (< 10_000), ``timesteps``, an
optional ``vecnormalize`` statistics file, ``[policy.env_kwargs]`` (what it was trained on)
and an optional ``notes``; policies shipped since issue 20 also record ``shipped_step``
(the training step of the shipped file: ``timesteps`` is the run's length), ``commit``,
``config`` (the agent config it was trained from), ``env_streams`` (the first and last env
seed of its training batch) and ``[policy.hyperparams]``. On a suite the policy acts on the suite's env in its
``action_mode``; of its training ``env_kwargs`` only the interface keys
(:data:`INTERFACE_KEYS`: decision time and action scales) are carried over.
"""

from __future__ import annotations

import pickle
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._toml import tomllib
from ..names import ACTION_MODES as ACTION_MODES  # the modes a learned policy may act in
from ..resources import data_file
from .runner import PolicySpec
from .suites import check_training_seeds

MAX_BYTES = 2 * 1024 * 1024
#: Env keywords of a policy's training that define its interface (kept on every suite).
INTERFACE_KEYS = ("control_dt", "phi_max", "heading_max", "joint_max", "max_torque")

_FIELDS = {
    "name",
    "group",
    "suites",
    "env_id",
    "action_mode",
    "algorithm",
    "file",
    "training_seed",
    "timesteps",
    "vecnormalize",
    "env_kwargs",
    "notes",
    "shipped_step",
    "commit",
    "config",
    "env_streams",
    "hyperparams",
}


def index_file() -> Path:
    """The shipped policies' ``index.toml`` (package data: :func:`flagellum.resources.data_file`)."""
    return data_file("policies", "index.toml")


@dataclass(frozen=True)
class ShippedPolicy:
    """One entry of the index (paths resolved)."""

    name: str
    group: str
    suites: tuple[str, ...]
    env_id: str
    action_mode: str
    algorithm: str
    file: Path
    training_seed: int
    timesteps: int
    vecnormalize: Path | None = None
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    notes: str = ""
    shipped_step: int | None = None  # training step of the file (None: not recorded)
    commit: str = ""
    config: str = ""
    env_streams: tuple[int, int] | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)

    def interface(self) -> dict[str, Any]:
        """The env keywords the policy needs on any suite (mode and interface keys)."""
        ov = {k: self.env_kwargs[k] for k in INTERFACE_KEYS if k in self.env_kwargs}
        ov["action_mode"] = self.action_mode
        return ov

    def load(self) -> Any:
        """The SB3 model (through its VecNormalize statistics if any), with ``predict``."""
        from ..names import algorithm_class

        try:
            model = algorithm_class(self.algorithm).load(self.file, device="cpu")
        except Exception as e:  # SB3 raises AssertionError, KeyError, ... on a bad file
            raise ValueError(
                f"invalid policy `{self.name}`: {self.file} cannot be loaded "
                f"({type(e).__name__}: {str(e)[:200]})"
            ) from e
        if self.vecnormalize is None:
            return model
        with open(self.vecnormalize, "rb") as f:
            stats = pickle.load(f)
        stats.training = False
        return NormalizedPolicy(model, stats)

    def spec(self) -> PolicySpec:
        """The policy as a :class:`PolicySpec` (loaded once, on first use)."""
        cache: list[Any] = []

        def make(env: Any) -> Any:
            if not cache:
                cache.append(self.load())
            return cache[0]

        return PolicySpec(
            name=self.group,
            mode=self.action_mode,
            make=make,
            env_overrides={k: v for k, v in self.interface().items() if k != "action_mode"},
            params={
                "algorithm": self.algorithm,
                "timesteps": self.timesteps,
                "shipped_step": self.shipped_step,
                "file": self.file.name,
                "commit": self.commit,
                "config": self.config,
                # Streams recorded: disjoint between the group's seeds (issue 20); none: not
                # known (a user's own model, or an entry without the field), not flagged.
                "streams": "disjoint" if self.env_streams is not None else "unrecorded",
                # The reward's energy term it was trained with (issue 21's Pareto rows).
                "energy_weight": float(self.env_kwargs.get("energy_weight", 0.0)),
            },
            kind="learned",
            seed=self.training_seed,
        )


class NormalizedPolicy:
    """An SB3 model acting on raw observations through saved ``VecNormalize`` statistics."""

    def __init__(self, model: Any, stats: Any) -> None:
        self.model, self.stats = model, stats

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Any, Any]:
        """``model.predict`` on the normalized observation."""
        obs = self.stats.normalize_obs(observation)
        return self.model.predict(obs, state, episode_start, deterministic=deterministic)


def _err(where: str, name: str, reason: str) -> ValueError:
    return ValueError(f"invalid policy index field `{name}` in {where}: {reason}")


def _check_zip(path: Path, where: str, name: str) -> None:
    """An SB3 policy file must be a whole zip with its ``data`` entry: a truncated or
    corrupt one is named here, before any episode (it failed mid-run with SB3's
    ``AssertionError: No data found``)."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            bad = z.testzip()
            names = z.namelist()
    except (zipfile.BadZipFile, OSError, EOFError) as e:
        raise _err(where, "file", f"policy {name!r}: {path} is not a readable zip ({e})") from None
    if bad is not None:
        raise _err(where, "file", f"policy {name!r}: {path} is corrupt (entry {bad!r})")
    if "data" not in names:
        raise _err(where, "file", f"policy {name!r}: {path} holds no SB3 `data` entry")


def parse_entry(raw: Mapping[str, Any], base: Path, where: str) -> ShippedPolicy:
    """Checks one ``[[policy]]`` entry (files relative to ``base``)."""
    from ..names import ALGORITHMS, PATH_TASKS, current_id

    unknown = sorted(set(raw) - _FIELDS)
    if unknown:
        raise _err(where, unknown[0], f"unknown field (allowed: {', '.join(sorted(_FIELDS))})")
    for key in ("name", "env_id", "action_mode", "algorithm", "file"):
        if not isinstance(raw.get(key), str) or not raw[key]:
            raise _err(where, key, f"must be a non-empty string, got {raw.get(key)!r}")
    env_id = current_id(raw["env_id"])
    if env_id not in PATH_TASKS:
        raise _err(where, "env_id", f"must be one of {PATH_TASKS}, got {env_id!r}")
    if raw["algorithm"] not in ALGORITHMS:
        raise _err(where, "algorithm", f"must be one of {ALGORITHMS}, got {raw['algorithm']!r}")
    if raw["action_mode"] not in ACTION_MODES:
        raise _err(where, "action_mode", f"unknown mode {raw['action_mode']!r}")
    suites = raw.get("suites")
    if not isinstance(suites, list) or not suites or not all(isinstance(s, str) for s in suites):
        raise _err(where, "suites", f"must be a non-empty list of suite names, got {suites!r}")
    for key in ("training_seed", "timesteps"):
        v = raw.get(key)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise _err(where, key, f"must be an integer >= 0, got {v!r}")
    try:
        check_training_seeds([raw["training_seed"]])
    except ValueError as e:
        raise _err(where, "training_seed", str(e)) from None
    path = base / raw["file"]
    if not path.is_file():
        raise _err(where, "file", f"no such file {path}")
    if path.stat().st_size > MAX_BYTES:
        raise _err(where, "file", f"{path} is larger than 2 MB")
    _check_zip(path, where, raw["name"])
    vn = raw.get("vecnormalize")
    vn_path = None
    if vn is not None:
        vn_path = base / str(vn)
        if not vn_path.is_file():
            raise _err(where, "vecnormalize", f"no such file {vn_path}")
    kw = raw.get("env_kwargs", {})
    if not isinstance(kw, dict):
        raise _err(where, "env_kwargs", f"must be a table, got {kw!r}")
    hp = raw.get("hyperparams", {})
    if not isinstance(hp, dict):
        raise _err(where, "hyperparams", f"must be a table, got {hp!r}")
    step = raw.get("shipped_step")
    if step is not None and (
        isinstance(step, bool) or not isinstance(step, int) or not 0 <= step <= raw["timesteps"]
    ):
        raise _err(where, "shipped_step", f"must be an integer in [0, timesteps], got {step!r}")
    for key in ("commit", "config"):
        if not isinstance(raw.get(key, ""), str):
            raise _err(where, key, f"must be a string, got {raw[key]!r}")
    streams = raw.get("env_streams")
    if streams is not None:
        if (
            not isinstance(streams, list)
            or len(streams) != 2
            or not all(isinstance(x, int) and not isinstance(x, bool) for x in streams)
            or not 0 <= streams[0] <= streams[1]
        ):
            raise _err(where, "env_streams", f"must be [first, last] seeds, got {streams!r}")
        try:
            check_training_seeds(streams)
        except ValueError as e:
            raise _err(where, "env_streams", str(e)) from None
    return ShippedPolicy(
        name=raw["name"],
        group=str(raw.get("group", raw["name"])),
        suites=tuple(suites),
        env_id=env_id,
        action_mode=raw["action_mode"],
        algorithm=raw["algorithm"],
        file=path,
        training_seed=int(raw["training_seed"]),
        timesteps=int(raw["timesteps"]),
        vecnormalize=vn_path,
        env_kwargs=dict(kw),
        notes=str(raw.get("notes", "")),
        shipped_step=step,
        commit=str(raw.get("commit", "")),
        config=str(raw.get("config", "")),
        env_streams=None if streams is None else (int(streams[0]), int(streams[1])),
        hyperparams=dict(hp),
    )


def load_index(path: str | Path | None = None) -> list[ShippedPolicy]:
    """Every entry of the index (none if the file does not exist)."""
    p = Path(path) if path is not None else index_file()
    if not p.exists():
        return []
    try:
        raw = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"invalid policy index {p}: not valid TOML: {e}") from None
    entries = raw.get("policy", [])
    if not isinstance(entries, list):
        raise ValueError(f"invalid policy index {p}: `policy` must be an array of tables")
    out = [parse_entry(e, p.parent, f"{p} (policy {i})") for i, e in enumerate(entries)]
    names = [e.name for e in out]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"invalid policy index {p}: duplicate name {sorted(dup)[0]!r}")
    return out


def for_suite(suite: str, index: list[ShippedPolicy]) -> dict[str, list[ShippedPolicy]]:
    """The index's policies listing ``suite``, grouped by configuration (``group``)."""
    out: dict[str, list[ShippedPolicy]] = {}
    for e in index:
        if suite in e.suites:
            out.setdefault(e.group, []).append(e)
    return out


def user_policy(
    file: str | Path, action_mode: str, algorithm: str, suites: Mapping[str, Any]
) -> ShippedPolicy:
    """A user's own SB3 model (``flagellum benchmark --policy FILE --mode M --algorithm A``)
    as an index entry for the named ``suites`` (``{name: Suite}``, all on one env), checked
    like an entry of ``index.toml`` (its name is the file's stem; training seed and
    timesteps are unknown and given as 0)."""
    from ..names import ALGORITHMS

    path = Path(file).expanduser()
    if not path.is_file():
        raise ValueError(f"invalid input `--policy`: no such file {path}")
    if action_mode not in ACTION_MODES:
        raise ValueError(f"invalid input `--mode`: {action_mode!r} (one of {ACTION_MODES})")
    if algorithm not in ALGORITHMS:
        raise ValueError(f"invalid input `--algorithm`: {algorithm!r} (one of {ALGORITHMS})")
    env_ids = sorted({getattr(s, "env_id", None) or s.base.env_id for s in suites.values()})
    if len(env_ids) != 1:
        raise ValueError(
            f"invalid input `--suite`: with `--policy` every suite must be on one env (the "
            f"policy's), got {', '.join(env_ids)}"
        )
    raw = {
        "name": path.stem,
        "suites": list(suites),
        "env_id": env_ids[0],
        "action_mode": action_mode,
        "algorithm": algorithm,
        "file": path.name,
        "training_seed": 0,
        "timesteps": 0,
    }
    return parse_entry(raw, path.parent, "--policy")
