"""scripts/check_dist.py (``make wheel``'s check of dist/) on synthetic dists: a complete
wheel and sdist pass; a wheel of another tag, with byte-code caches, a second extension or a
missing policy, and an sdist lacking a file of the wheel, each fail naming what is wrong."""

from __future__ import annotations

import importlib.util
import io
import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
WHEEL = "flagellum-0.2.0-cp310-abi3-manylinux_2_35_x86_64.whl"
ZIPS = sorted(p.name for p in (ROOT / "agents" / "policies").glob("*.zip"))
_spec = importlib.util.spec_from_file_location("check_dist", ROOT / "scripts" / "check_dist.py")
assert _spec is not None and _spec.loader is not None
check_dist = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_dist)
IN_WHEEL = [*check_dist.WHEEL_NEEDS, *(f"flagellum/_data/policies/{z}" for z in ZIPS)]
IN_SDIST = ["py-wrappers/" + f for f in IN_WHEEL if not f.endswith(".so")]
IN_SDIST += check_dist.SDIST_NEEDS


def _dist(d: Path, wheel: list[str], sdist: list[str], name: str = WHEEL) -> Path:
    d.mkdir()
    with zipfile.ZipFile(d / name, "w") as z:
        for f in wheel:
            z.writestr(f, "x")
    with tarfile.open(d / "flagellum-0.2.0.tar.gz", "w:gz") as t:
        for f in sdist:
            info = tarfile.TarInfo(f"flagellum-0.2.0/{f}")
            info.size = 1
            t.addfile(info, io.BytesIO(b"x"))
    return d


def _check(d: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "check_dist.py"), str(d)],
        capture_output=True, text=True, check=False, timeout=120,
    )  # fmt: skip


def test_a_complete_dist_passes(tmp_path):
    out = _check(_dist(tmp_path / "d", IN_WHEEL, IN_SDIST))
    assert out.returncode == 0, out.stderr
    assert "the sdist has every file of the wheel" in out.stdout


@pytest.mark.parametrize(
    ("wheel", "sdist", "name", "needle"),
    [
        (IN_WHEEL, IN_SDIST, "flagellum-0.2.0-cp311-cp311-linux_x86_64.whl", "cp310-abi3"),
        ([*IN_WHEEL, "flagellum/__pycache__/a.cpython-311.pyc"], IN_SDIST, WHEEL, "byte-code"),
        (
            [*IN_WHEEL, "flagellum/_core.cpython-311-x86_64-linux-gnu.so"],
            IN_SDIST,
            WHEEL,
            "one abi3",
        ),
        (IN_WHEEL[:-1], IN_SDIST, WHEEL, ZIPS[-1]),
        (IN_WHEEL[1:], IN_SDIST, WHEEL, "py.typed"),
        (IN_WHEEL, IN_SDIST[1:], WHEEL, "lacks 1 files of the wheel"),
        (IN_WHEEL, IN_SDIST[:-1], WHEEL, "pyproject.toml"),
    ],
)
def test_an_incomplete_dist_fails_naming_why(tmp_path, wheel, sdist, name, needle):
    out = _check(_dist(tmp_path / "d", wheel, sdist, name))
    assert out.returncode != 0
    assert needle in out.stderr, out.stderr
