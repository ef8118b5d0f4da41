"""Where a result came from: the source commit a training run or a benchmark ran on."""

from __future__ import annotations

import subprocess
from pathlib import Path


def git_commit() -> str | None:
    """The source checkout's commit (``+dirty`` with uncommitted changes to tracked files),
    or None outside a git checkout (an installed wheel) or without git."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if head.returncode != 0:
            return None
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
