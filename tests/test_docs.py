"""The docs run as written: every ``python`` block of the quick start (docs/index.md) and of
the README, and the ``get_state`` example of docs/envs.md, each in a fresh interpreter outside the checkout;
the suite example of docs/howto.md loads as a suite."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from flagellum.benchmark.suites import Suite, load_suite

DOCS = Path(__file__).resolve().parents[1] / "docs"


def blocks(page: str, lang: str) -> list[str]:
    """The fenced ``lang`` blocks of a docs page (relative to docs/)."""
    return re.findall(rf"^```{lang}\n(.*?)^```", (DOCS / page).read_text(), re.M | re.S)


QUICK_START = blocks("index.md", "python") + blocks("../README.md", "python")


def test_the_quick_start_has_its_blocks():
    assert len(QUICK_START) >= 5


@pytest.mark.parametrize("i", range(len(QUICK_START)))
def test_quick_start_block_runs(i, tmp_path):
    out = subprocess.run(
        [sys.executable, "-c", QUICK_START[i]],
        capture_output=True, text=True, cwd=tmp_path, timeout=300, check=False,
    )  # fmt: skip
    assert out.returncode == 0, f"block {i}:\n{QUICK_START[i]}\n{out.stderr}"


def test_envs_get_state_example_runs(tmp_path):
    (code,) = [b for b in blocks("envs.md", "python") if "get_state(env)" in b]
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True, text=True, cwd=tmp_path, timeout=300, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr


def test_howto_suite_example_is_a_suite(tmp_path):
    (toml,) = blocks("howto.md", "toml")
    p = tmp_path / "mine.toml"
    p.write_text(toml)
    s = load_suite(p)
    assert isinstance(s, Suite) and s.name == "mine" and s.n_eval == 50
