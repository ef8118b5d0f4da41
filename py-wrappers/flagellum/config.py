"""Robot configs: built-in names, TOML/JSON files or dicts, ``key=value`` overrides.

Validation happens in the Rust core (``_core.resolve_config``), which rejects
unknown fields and out-of-range values with a message naming the field's
dotted path and the allowed range; this module loads and merges, and
:func:`to_json` is the one path from Python values to the core's JSON: numpy
scalars and arrays become numbers and lists, NaN and infinities raise
``ValueError`` naming the field (and, from the core, its range), and any other
type (dates, objects, complex numbers) raises ``ValueError`` naming the field
and the types a config takes.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._toml import tomllib

ConfigLike = str | Path | Mapping[str, Any]


#: A finite stand-in for NaN/inf, large enough that every range check of the core
#: refuses it and reports the field's allowed range.
_SENTINEL = 1e300


def _field(path: str) -> str:
    return path or "config"


def _clean(value: Any, path: str, bad: list[tuple[str, float]]) -> Any:
    """``value`` as plain JSON types; non-finite floats are replaced by the sentinel and
    recorded in ``bad``; other types raise ``ValueError`` naming ``path``."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not np.isfinite(v):
            bad.append((path, v))
            return _SENTINEL if not v < 0 else -_SENTINEL
        return v
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "biuf":
            raise ValueError(
                f"invalid config field `{_field(path)}`: expected numbers, got a numpy array "
                f"of dtype {value.dtype}"
            )
        value = value.tolist()
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ValueError(
                    f"invalid config field `{_field(path)}`: keys must be strings, got {k!r}"
                )
            out[k] = _clean(v, f"{path}.{k}" if path else k, bad)
        return out
    if isinstance(value, (list, tuple)):
        return [_clean(v, f"{path}[{i}]", bad) for i, v in enumerate(value)]
    raise ValueError(
        f"invalid config field `{_field(path)}`: expected a number, string, boolean, list or "
        f"table, got {type(value).__module__}.{type(value).__qualname__} ({value!r:.60})"
    )


def to_json(cfg: Mapping[str, Any], validate: Any = None, prefix: str = "") -> str:
    """The JSON text of a config dict for the core (see the module docstring).

    A NaN or infinity raises ``ValueError`` naming its dotted field; when ``validate``
    (a callable taking JSON text, raising ``ValueError``) is given, the message is the
    core's own for that field, with the allowed range."""
    bad: list[tuple[str, float]] = []
    clean = _clean(cfg, prefix, bad)
    if bad:
        path, v = bad[0]
        msg = f"invalid config field `{_field(path)}`: must be a finite number, got {v}"
        if validate is not None:
            try:
                validate(json.dumps(clean))
            except ValueError as e:
                text = str(e)
                if f"`{path}`" in text and "1e300" in text:
                    msg = text.replace("-1e300", str(v)).replace("1e300", str(v))
        raise ValueError(msg)
    return json.dumps(clean)


def _resolve_check(text: str) -> None:
    _core.resolve_config(text)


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
    kind = "json" if path.suffix == ".json" else "toml"
    try:
        raw = json.loads(text) if kind == "json" else tomllib.loads(text)
    except (json.JSONDecodeError, tomllib.TOMLDecodeError) as e:
        raise ValueError(f"invalid config field `<{kind}>`: {path}: {e}") from None
    if not isinstance(raw, dict) or not raw:
        raise ValueError(
            f"invalid config field `<{kind}>`: {path} holds no table of config fields "
            "(an empty file would silently be the default robot)"
        )
    return raw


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
    resolved, _, _ = _core.resolve_config(to_json(cfg, _resolve_check))
    return json.loads(resolved)


def resolve_parameters(cfg: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Per-link and per-joint parameters after defaults (drag from geometry, etc.)."""
    _, links, joints = _core.resolve_config(to_json(dict(cfg), _resolve_check))
    return json.loads(links), json.loads(joints)
