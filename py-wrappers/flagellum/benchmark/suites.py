"""Benchmark suites (``configs/benchmarks/<name>.toml``): loading, validation, building envs,
and the seed rule (evaluation seeds 10_000 and up; training and tuning below).

A suite file has ``name``, ``description``, ``env_id``, ``time_limit`` (s), ``n_eval``
(episodes, 50 to 10_000), a ``[path]`` table (the random path generator's parameters, passed to the
env as its ``path`` keyword) and an ``[env_kwargs]`` table (any other keyword of the env).
Its evaluation seeds are ``10_000 .. 10_000 + n_eval - 1``. A file with ``kind =
"frontier"`` is a sweep: ``sweep`` (a dotted env keyword, e.g. ``vessel.flow_scale``) over
``values``, ``n_eval`` (>= 20) episodes at each value (:class:`Frontier`).
"""

from __future__ import annotations

import copy
import itertools
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._toml import read_toml_input
from ..names import PATH_TASKS, current_id
from ..resources import data_dir

#: The first evaluation seed; training, tuning and model selection use seeds below it.
EVAL_SEED0 = 10_000
#: Fewest evaluation episodes of a suite (the spec) and of a frontier point.
MIN_EVAL = 50
MIN_EVAL_FRONTIER = 20
#: Most evaluation episodes of a suite (or of each frontier point): 10_000, as ``--episodes``.
MAX_EVAL = 10_000
#: The env ids a suite may name (a deprecated alias of one is read as that id).
ENV_IDS = PATH_TASKS
_FIELDS = {
    "name",
    "description",
    "env_id",
    "time_limit",
    "n_eval",
    "path",
    "env_kwargs",
    "kind",
    "sweep",
    "values",
}
# Keys the suite sets itself (not allowed in [env_kwargs]).
_RESERVED = {"path", "max_episode_steps", "render_mode"}


def check_training_seeds(seeds: Iterable[int], what: str = "training") -> None:
    """Raises ``ValueError`` if any of ``seeds`` is an evaluation seed (>= 10_000)."""
    bad = [int(s) for s in seeds if int(s) >= EVAL_SEED0]
    if bad:
        raise ValueError(
            f"invalid input `seed`: {what} seeds must be < {EVAL_SEED0} (seeds from "
            f"{EVAL_SEED0} up are the benchmark's evaluation seeds), got {bad[0]}"
        )
    neg = [int(s) for s in seeds if int(s) < 0]
    if neg:
        raise ValueError(f"invalid input `seed`: must be >= 0, got {neg[0]}")


def benchmarks_dir() -> Path:
    """The suites' directory: ``configs/benchmarks`` of the package data
    (:func:`flagellum.resources.data_dir`)."""
    return data_dir("benchmarks")


def _err(where: str, name: str, reason: str) -> ValueError:
    return ValueError(f"invalid suite field `{name}` in {where}: {reason}")


def _set_dotted(d: dict[str, Any], key: str, value: Any) -> None:
    parts = key.split(".")
    for p in parts[:-1]:
        d = d.setdefault(p, {})
        if not isinstance(d, dict):
            raise ValueError(f"invalid sweep key `{key}`: `{p}` is not a table")
    d[parts[-1]] = value


@dataclass(frozen=True)
class Suite:
    """One benchmark case: an env configuration, a time limit and its evaluation seeds."""

    name: str
    description: str
    env_id: str
    time_limit: float  # s
    n_eval: int
    path: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)

    @property
    def eval_seeds(self) -> range:
        """``10_000 .. 10_000 + n_eval - 1``."""
        return range(EVAL_SEED0, EVAL_SEED0 + self.n_eval)

    def kwargs(self, **overrides: Any) -> dict[str, Any]:
        """The env's keyword arguments (``path`` merged in; ``overrides`` are dotted keys
        laid over them, e.g. ``{"vessel.flow_scale": 0.05, "k_ph": 2.0}``)."""
        kw = copy.deepcopy(self.env_kwargs)
        if self.path:
            kw["path"] = copy.deepcopy(self.path)
        for k, v in overrides.items():
            _set_dotted(kw, k, v)
        return kw

    def control_dt(self, **overrides: Any) -> float:
        """The decision time (s): the ``control_dt`` keyword or the task's default."""
        kw = self.kwargs(**overrides)
        if kw.get("control_dt") is not None:
            return float(kw["control_dt"])
        from flagellum.envs._config import path_defaults

        scene = "vessel_navigation" if "VesselNavigation" in self.env_id else "path_following"
        return float(path_defaults(scene)["control_dt"])

    def max_episode_steps(self, **overrides: Any) -> int:
        """ceil(time_limit / control_dt)."""
        return math.ceil(self.time_limit / self.control_dt(**overrides) - 1e-9)

    def make_env(self, **overrides: Any) -> Any:
        """A Gymnasium env of the suite with its time limit (``max_episode_steps`` =
        ceil(time_limit / control_dt))."""
        import gymnasium as gym

        import flagellum.envs  # noqa: F401  (registers the ids)

        steps = self.max_episode_steps(**overrides)
        return gym.make(self.env_id, max_episode_steps=steps, **self.kwargs(**overrides))

    def to_json(self) -> dict[str, Any]:
        """The suite as a JSON-ready dict (with its evaluation seeds)."""
        return {
            "name": self.name,
            "description": self.description,
            "env_id": self.env_id,
            "time_limit": self.time_limit,
            "n_eval": self.n_eval,
            "eval_seeds": [self.eval_seeds.start, self.eval_seeds.stop - 1],
            "env_kwargs": self.kwargs(),
        }


@dataclass(frozen=True)
class Frontier:
    """A sweep of one env keyword (``sweep``) over ``values``: one :class:`Suite` each."""

    name: str
    description: str
    base: Suite
    sweep: str
    values: tuple[float, ...]

    def points(self, n_eval: int | None = None) -> list[Suite]:
        """The suite at each value (named ``<name>@<value>``)."""
        out = []
        for v in self.values:
            kw = copy.deepcopy(self.base.env_kwargs)
            _set_dotted(kw, self.sweep, v)
            out.append(
                Suite(
                    name=f"{self.name}@{v:g}",
                    description=f"{self.base.description} ({self.sweep} = {v:g})",
                    env_id=self.base.env_id,
                    time_limit=self.base.time_limit,
                    n_eval=self.base.n_eval if n_eval is None else n_eval,
                    path=copy.deepcopy(self.base.path),
                    env_kwargs=kw,
                )
            )
        return out


def validate(raw: Mapping[str, Any], where: str = "suite", build: bool = True) -> Suite | Frontier:
    """Checks a suite mapping and returns a :class:`Suite` or :class:`Frontier`; ``build``
    also builds its env(s) so a bad keyword fails here, named."""
    unknown = sorted(set(raw) - _FIELDS)
    if unknown:
        raise _err(where, unknown[0], f"unknown field (allowed: {', '.join(sorted(_FIELDS))})")
    kind = raw.get("kind", "suite")
    if kind not in ("suite", "frontier"):
        raise _err(where, "kind", f"must be 'suite' or 'frontier', got {kind!r}")
    name = raw.get("name")
    if not isinstance(name, str) or not name or "@" in name:
        raise _err(where, "name", f"must be a non-empty string without '@', got {name!r}")
    env_id = current_id(raw.get("env_id"))
    if env_id not in ENV_IDS:
        raise _err(where, "env_id", f"must be one of {', '.join(ENV_IDS)}, got {env_id!r}")
    tl = raw.get("time_limit")
    if isinstance(tl, bool) or not isinstance(tl, (int, float)) or not (0 < tl < 1e6):
        raise _err(where, "time_limit", f"must be a number of seconds > 0, got {tl!r}")
    lo = MIN_EVAL if kind == "suite" else MIN_EVAL_FRONTIER
    n = raw.get("n_eval")
    if isinstance(n, bool) or not isinstance(n, int) or not lo <= n <= MAX_EVAL:
        raise _err(where, "n_eval", f"must be an integer in [{lo}, {MAX_EVAL}], got {n!r}")
    path = raw.get("path", {})
    kwargs = raw.get("env_kwargs", {})
    for key, v in (("path", path), ("env_kwargs", kwargs)):
        if not isinstance(v, dict):
            raise _err(where, key, f"must be a table, got {v!r}")
    reserved = sorted(set(kwargs) & _RESERVED)
    if reserved:
        raise _err(where, f"env_kwargs.{reserved[0]}", "is set by the suite ([path], time_limit)")
    suite = Suite(
        name=name,
        description=str(raw.get("description", "")),
        env_id=env_id,
        time_limit=float(tl),
        n_eval=n,
        path=dict(path),
        env_kwargs=dict(kwargs),
    )
    if kind == "suite":
        for key in ("sweep", "values"):
            if key in raw:
                raise _err(where, key, "only a frontier (kind = 'frontier') sweeps")
        out: Suite | Frontier = suite
        cases = [suite]
    else:
        sweep, values = raw.get("sweep"), raw.get("values")
        if not isinstance(sweep, str) or not sweep:
            raise _err(where, "sweep", f"must be a dotted env keyword, got {sweep!r}")
        if (
            not isinstance(values, list)
            or not values
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)
            or any(b <= a for a, b in itertools.pairwise(values))
        ):
            raise _err(where, "values", f"must be an ascending list of numbers, got {values!r}")
        out = Frontier(name, suite.description, suite, sweep, tuple(float(v) for v in values))
        cases = out.points()
    if build:
        for case in cases:
            try:
                case.make_env().close()
            except (TypeError, ValueError) as e:
                raise ValueError(f"invalid suite `{name}` ({where}): env_kwargs: {e}") from None
    return out


def load_suite(name_or_path: str | Path, build: bool = True) -> Suite | Frontier:
    """A suite by name (``configs/benchmarks/<name>.toml``) or by file path."""
    p = Path(name_or_path)
    if p.suffix != ".toml":
        p = benchmarks_dir() / f"{name_or_path}.toml"
        if not p.exists():
            names = ", ".join(suite_names()) or "none found"
            raise ValueError(f"invalid input `suite`: no suite {name_or_path!r} (known: {names})")
    raw = read_toml_input(p, "suite")
    out = validate(raw, str(p), build)
    if p.parent == benchmarks_dir() and out.name != p.stem:
        raise ValueError(f"invalid suite field `name` in {p}: must match the file name {p.stem!r}")
    return out


def suite_names() -> list[str]:
    """The shipped suites' names (the frontier last)."""
    d = benchmarks_dir()
    if not d.is_dir():
        return []
    names = sorted(p.stem for p in d.glob("*.toml"))
    order = ["still", "sharp", "current", "vessel", "vessel-upstream", "vessel-upstream-hard"]
    return sorted(names, key=lambda n: (n not in order, order.index(n) if n in order else 0, n))


def load_all(build: bool = True) -> dict[str, Suite | Frontier]:
    """Every shipped suite by name."""
    return {n: load_suite(n, build) for n in suite_names()}
