"""Where flagellum finds its data files: the one place that locates them.

The package data is ``flagellum/_data/`` (found through :mod:`importlib.resources`):

* ``configs/`` - the benchmark suites and tuned LOS gains (``benchmarks/``), the agent configs
  (``agents/``), the robot configs (``robots/``) and rl-zoo3's hyperparameters (``zoo/``);
* ``policies/`` - the shipped learned policies (``*.zip``) and their ``index.toml``.

In a source checkout ``py-wrappers/flagellum/_data/configs`` and ``.../policies`` are symbolic
links to the repository's ``configs/`` and ``agents/policies/`` (so an editable install reads and
writes the repository's files); in a wheel or an sdist they are copies of them.

``FLAGELLUM_ROOT`` (optional) overrides the package data with a directory laid out as the
repository: ``$FLAGELLUM_ROOT/configs`` and ``$FLAGELLUM_ROOT/agents/policies``.
"""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

#: The kinds of data :func:`data_dir` locates, and where each lies under ``FLAGELLUM_ROOT``.
KINDS: dict[str, tuple[str, ...]] = {
    "benchmarks": ("configs", "benchmarks"),
    "agents": ("configs", "agents"),
    "robots": ("configs", "robots"),
    "zoo": ("configs", "zoo"),
    "policies": ("agents", "policies"),
}
# Where each kind lies under the package's _data/ (the layout of the wheel).
_PACKAGE: dict[str, tuple[str, ...]] = {
    "benchmarks": ("configs", "benchmarks"),
    "agents": ("configs", "agents"),
    "robots": ("configs", "robots"),
    "zoo": ("configs", "zoo"),
    "policies": ("policies",),
}


def data_dir(kind: str) -> Path:
    """The directory of one kind of data (a key of :data:`KINDS`): under ``FLAGELLUM_ROOT`` if
    that is set, else the package data. The directory may be missing (under a
    ``FLAGELLUM_ROOT`` that lacks it); callers say what they looked for."""
    if kind not in KINDS:
        raise ValueError(f"invalid input `kind`: {kind!r} (known: {', '.join(KINDS)})")
    root = os.environ.get("FLAGELLUM_ROOT")
    if root:
        return Path(root).joinpath(*KINDS[kind])
    base = resources.files("flagellum").joinpath("_data")
    if not isinstance(base, Path):  # pragma: no cover - a zipped install (never a wheel's)
        raise RuntimeError(
            f"flagellum's package data is not on the file system ({base!r}): install the "
            "package unzipped, or set FLAGELLUM_ROOT to a checkout"
        )
    return base.joinpath(*_PACKAGE[kind])


def data_file(kind: str, name: str) -> Path:
    """``name`` inside :func:`data_dir` of ``kind`` (e.g. ``data_file("policies",
    "index.toml")``)."""
    return data_dir(kind) / name


def agent_config(name: str | Path, field: str = "config") -> Path:
    """An agent config: an existing file, else a shipped one by name (``ppo_sharp_joint`` or
    ``ppo_sharp_joint.toml`` in ``configs/agents``). Raises ``ValueError`` naming ``field``."""
    p = Path(name)
    if p.is_file():
        return p
    stem = str(name)
    q = data_file("agents", stem if stem.endswith(".toml") else stem + ".toml")
    if "/" not in stem and q.is_file():
        return q
    known = sorted(f.stem for f in data_dir("agents").glob("*.toml"))
    raise ValueError(
        f"invalid input `{field}`: no config file {str(name)!r} and no shipped agent config "
        f"of that name (known: {', '.join(known) or 'none found'})"
    )
