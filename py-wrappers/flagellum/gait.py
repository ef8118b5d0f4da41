"""Gait tables from CSV files: first column time over one period, then one column per joint (rad)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _core


def read_gait_csv(path: str | Path, n_joints: int, period: float | None = None) -> _core.Gait:
    """Reads a gait CSV (``#`` comments and one header row allowed) for a robot with ``n_joints``."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"invalid input `gait`: no such file {path}")
    lines = [
        ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if lines and any(c.isalpha() for c in lines[0].replace("e", "").replace("E", "")):
        lines = lines[1:]  # header row
    try:
        rows = [[float(v) for v in ln.split(",")] for ln in lines]
    except ValueError as e:
        raise ValueError(f"invalid input `gait`: {path}: {e}") from None
    widths = {len(r) for r in rows}
    if len(widths) > 1:
        raise ValueError(
            f"invalid input `gait`: {path}: rows have different widths {sorted(widths)}"
        )
    table = np.asarray(rows, dtype=np.float64)
    if table.ndim != 2 or table.shape[0] < 3:
        raise ValueError(f"invalid input `gait`: {path}: needs at least 3 rows of numbers")
    if table.shape[1] != n_joints + 1:
        raise ValueError(
            f"invalid input `gait`: {path} has {table.shape[1]} columns, expected 1 time column "
            f"+ {n_joints} joint columns = {n_joints + 1}"
        )
    return _core.Gait(np.ascontiguousarray(table[:, 0]), np.ascontiguousarray(table[:, 1:]), period)
