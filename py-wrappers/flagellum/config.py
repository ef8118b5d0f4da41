"""Robot configs: built-in names, TOML/JSON files or dicts, ``key=value`` overrides.

Validation happens in the Rust core (``_core.resolve_config``), which rejects
unknown fields and out-of-range values with a message naming the field's
dotted path and the allowed range; this module only loads and merges.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import tomllib

from . import _core

ConfigLike = str | Path | Mapping[str, Any]


def builtin_names() -> list[str]:
    """Names of the built-in robot configs (``configs/robots/*.toml``)."""
    return list(_core.builtin_names())


def _load_raw(robot: ConfigLike) -> dict[str, Any]:
    if isinstance(robot, Mapping):
        return copy.deepcopy(dict(robot))
    name = str(robot)
    if name in builtin_names():
        return tomllib.loads(_core.builtin_toml(name))
    path = Path(name)
    if not path.is_file():
        raise ValueError(
            f"invalid config field `robot`: {name!r} is neither a built-in config "
            f"({', '.join(builtin_names())}) nor a file"
        )
    text = path.read_text()
    if path.suffix == ".json":
        try:
            return json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"invalid config field `<json>`: {path}: {e}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"invalid config field `<toml>`: {path}: {e}") from None


def parse_value(text: str) -> Any:
    """Parses an override's value: JSON (numbers, lists, true/false, quoted strings), else a bare string."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def apply_override(cfg: dict[str, Any], key: str, value: Any) -> None:
    """Sets ``cfg[a][b][c] = value`` for ``key = "a.b.c"``, creating tables as needed."""
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise ValueError(f"invalid override `{key}`: expected a dotted key such as body.n_links")
    node = cfg
    for i, p in enumerate(parts[:-1]):
        child = node.setdefault(p, {})
        if not isinstance(child, dict):
            raise ValueError(
                f"invalid override `{key}`: `{'.'.join(parts[: i + 1])}` is a value, not a table"
            )
        node = child
    node[parts[-1]] = value


def parse_overrides(items: Iterable[str]) -> list[tuple[str, Any]]:
    """Splits ``key=value`` strings (the CLI's ``--set``)."""
    out = []
    for item in items:
        if "=" not in item:
            raise ValueError(f"invalid override `{item}`: expected key=value")
        key, _, value = item.partition("=")
        out.append((key.strip(), parse_value(value.strip())))
    return out


def load_config(
    robot: ConfigLike = "six_link",
    overrides: Iterable[str] | Mapping[str, Any] = (),
) -> dict[str, Any]:
    """Loads, overrides and validates a robot config; returns it with every default filled in.

    ``robot`` is a built-in name, a ``.toml``/``.json`` path or a dict; ``overrides`` are
    ``"key=value"`` strings or a ``{dotted_key: value}`` mapping.
    """
    cfg = _load_raw(robot)
    pairs = overrides.items() if isinstance(overrides, Mapping) else parse_overrides(overrides)
    for key, value in pairs:
        apply_override(cfg, key, value)
    resolved, _, _ = _core.resolve_config(json.dumps(cfg, allow_nan=True))
    return json.loads(resolved)


def resolve_parameters(cfg: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Per-link and per-joint parameters after defaults (drag from geometry, etc.)."""
    _, links, joints = _core.resolve_config(json.dumps(dict(cfg), allow_nan=True))
    return json.loads(links), json.loads(joints)
