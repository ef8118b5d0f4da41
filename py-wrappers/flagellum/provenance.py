"""Where a result came from: the source commit a training run or a benchmark ran on."""

from __future__ import annotations

import subprocess
from pathlib import Path


def _git(here: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        ["git", "-C", str(here), *args], capture_output=True, text=True, timeout=10
    )


def git_commit() -> str | None:
    """The commit of the source checkout this package is imported from (``+dirty`` with
    uncommitted changes to tracked files), or None when it is not imported from a git
    checkout (an installed wheel, even one in a virtual environment inside a checkout:
    this file must be tracked by that checkout) or git is missing."""
    here = Path(__file__).resolve().parent
    try:
        if _git(here, "ls-files", "--error-unmatch", Path(__file__).name).returncode != 0:
            return None
        head = _git(here, "rev-parse", "HEAD")
        if head.returncode != 0:
            return None
        dirty = _git(here, "status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")
