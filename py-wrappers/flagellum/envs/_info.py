"""The environments' ``info`` records, typed by the core.

Each env's info values travel from Rust as one f64 row; their names and types (``float``,
``int``, ``bool``, ``failure``) and meanings come from ``_core.info_schema(task)``, so this one converter
serves every env, single or batched, and no key list is kept by hand on this side.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import _core

#: Names of the failure codes of the ``failure`` info value.
FAILURES: tuple[str, ...] = ("", "numerical")


class InfoSchema:
    """The typed info record of one task (``"swim"`` or ``"path"``)."""

    def __init__(self, task: str) -> None:
        schema = _core.info_schema(task)
        self.fields: tuple[tuple[str, str], ...] = tuple((str(k), str(t)) for k, t, _ in schema)
        #: Each key's unit and meaning (the docstrings' info tables).
        self.docs: dict[str, str] = {str(k): str(d) for k, _, d in schema}
        self.keys: tuple[str, ...] = tuple(k for k, _ in self.fields)
        self.int_keys = frozenset(k for k, t in self.fields if t == "int")
        self.bool_keys = frozenset(k for k, t in self.fields if t == "bool")

    def dict(self, values: np.ndarray, message: str | None = None) -> dict[str, Any]:
        """The ``info`` dict of one env from its native info row (Python scalars)."""
        out: dict[str, Any] = {}
        for (key, kind), v in zip(self.fields, values.tolist(), strict=True):
            if kind == "int":
                out[key] = int(v)
            elif kind == "bool":
                out[key] = bool(v)
            elif kind == "failure":
                out[key] = FAILURES[int(v)]
            else:
                out[key] = float(v)
        if message:
            out["failure_message"] = message
        return out
