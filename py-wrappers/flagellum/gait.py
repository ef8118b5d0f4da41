"""Gait tables from CSV files: first column time over one period, then one column per joint (rad)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import _core


def _numeric_row(line: str) -> bool:
    try:
        [float(v) for v in line.split(",")]
    except ValueError:
        return False
    return True


def read_gait_csv(path: str | Path, n_joints: int, period: float | None = None) -> _core.Gait:
    """Reads a gait CSV (``#`` comments and one header row allowed) for a robot with ``n_joints``."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"invalid input `gait`: no such file {path}")
    lines = [
        ln for ln in path.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if lines and not _numeric_row(lines[0]):
        lines = lines[1:]  # header row (a row of numbers, NaN included, is data)
    try:
        rows = [[float(v) for v in ln.split(",")] for ln in lines]
    except ValueError as e:
        raise ValueError(f"invalid input `gait`: {path}: {e}") from None
    for i, r in enumerate(rows):
        for j, v in enumerate(r):
            if not np.isfinite(v):
                raise ValueError(
                    f"invalid input `gait`: {path}: data row {i}, column {j} is not finite ({v})"
                )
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
