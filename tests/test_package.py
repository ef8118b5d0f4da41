"""The package as installed (issue 22): its data found through one function
(:mod:`flagellum.resources`, importlib.resources), the wheel's layout in pyproject, Python
3.10's TOML fallback, ``flagellum benchmark --policy``, rl-zoo3's log folder, the version.
The wheel itself, installed into fresh venvs outside the checkout: scripts/wheel_smoke.sh
(``make wheel-smoke``, in .ci/run)."""

from __future__ import annotations

import importlib.metadata
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import flagellum
from flagellum import resources
from flagellum._toml import tomllib
from flagellum.agents.zoo import DEFAULT_LOG_FOLDER, zoo_args
from flagellum.benchmark.shipped import index_file, load_index
from flagellum.benchmark.suites import benchmarks_dir, suite_names
from named_errors import raises_named

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "py-wrappers" / "flagellum"
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_package_data_links_are_the_repository_directories():
    # The checkout's package data are links into configs/ and agents/policies/ (not copies
    # that would drift); the include glob follows them into the wheel and the sdist (where
    # they become copies, so a wheel built from the sdist has the same data).
    for name, target in (("configs", ROOT / "configs"), ("policies", ROOT / "agents/policies")):
        link = PKG / "_data" / name
        assert link.is_symlink(), link
        assert link.resolve() == target.resolve()
    include = PYPROJECT["tool"]["maturin"]["include"]
    assert {"path": "py-wrappers/flagellum/_data/**/*", "format": ["wheel", "sdist"]} in include


def test_every_kind_resolves_in_the_package_data(monkeypatch):
    monkeypatch.delenv("FLAGELLUM_ROOT", raising=False)
    for kind, parts in resources.KINDS.items():
        d = resources.data_dir(kind)
        assert d.is_dir(), (kind, d)
        assert d.resolve() == ROOT.joinpath(*parts).resolve(), kind
        assert PKG / "_data" in d.parents, d
    assert benchmarks_dir() == resources.data_dir("benchmarks")
    assert index_file() == resources.data_file("policies", "index.toml")
    assert "sharp" in suite_names()
    assert len(load_index()) >= 10


def test_flagellum_root_overrides_the_package_data(monkeypatch, tmp_path):
    (tmp_path / "configs" / "benchmarks").mkdir(parents=True)
    src = ROOT / "configs" / "benchmarks" / "sharp.toml"
    (tmp_path / "configs" / "benchmarks" / "mine.toml").write_text(
        src.read_text().replace('name = "sharp"', 'name = "mine"')
    )
    monkeypatch.setenv("FLAGELLUM_ROOT", str(tmp_path))
    assert suite_names() == ["mine"]
    assert load_index() == []  # no agents/policies under it


def test_unknown_kind_and_unknown_agent_config_name_their_field():
    with raises_named("kind"):
        resources.data_dir("nope")
    with raises_named("config", "ppo_sharp_joint", max_len=1000):  # lists the known names
        resources.agent_config("no_such_config")


def test_agent_config_by_name_or_path(tmp_path):
    shipped = resources.agent_config("ppo_sharp_joint")
    assert shipped == resources.data_file("agents", "ppo_sharp_joint.toml")
    assert resources.agent_config("ppo_sharp_joint.toml") == shipped
    mine = tmp_path / "ppo_sharp_joint.toml"
    mine.write_text("")
    assert resources.agent_config(mine) == mine  # a file wins over a shipped name


def test_no_module_locates_data_but_resources():
    # One function locates the data: no repository-relative path or FLAGELLUM_ROOT elsewhere.
    bad = []
    for p in PKG.rglob("*.py"):
        if p.name == "resources.py" or "_data" in p.parts:
            continue
        text = p.read_text()
        if re.search(r"parents\[\d\]|FLAGELLUM_ROOT\b.*environ|environ.*FLAGELLUM_ROOT", text):
            bad.append(str(p.relative_to(ROOT)))
    assert bad == []


def test_tomllib_comes_from_one_fallback():
    # Python 3.10 has no tomllib: every module imports flagellum._toml's (tomli there).
    bad = [
        str(p.relative_to(ROOT))
        for p in PKG.rglob("*.py")
        if p.name != "_toml.py" and re.search(r"^\s*import tomllib", p.read_text(), re.M)
    ]
    assert bad == []
    deps = PYPROJECT["project"]["dependencies"]
    assert "tomli>=1.1; python_version<'3.11'" in deps
    assert PYPROJECT["project"]["requires-python"] == ">=3.10"


def test_extras_fit_their_users():
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert any(d.startswith("gymnasium") for d in extras["envs"])
    assert any(d.startswith("moviepy") for d in extras["envs"])  # gymnasium's RecordVideo
    assert "flagellum[envs]" in extras["rl"]
    assert any(d.startswith("stable-baselines3") for d in extras["rl"])


def test_one_version_everywhere():
    cargo = tomllib.loads((ROOT / "Cargo.toml").read_text())
    v = PYPROJECT["project"]["version"]
    assert v == "0.2.0"
    assert cargo["workspace"]["package"]["version"] == v
    assert flagellum.__version__ == v
    assert importlib.metadata.version("flagellum") == v
    assert f"## {v}" in (ROOT / "CHANGELOG.md").read_text()


def test_the_extension_is_abi3():
    from flagellum import _core

    assert Path(_core.__file__).name == "_core.abi3.so", _core.__file__
    py = tomllib.loads((ROOT / "rust-env" / "flagellum-py" / "Cargo.toml").read_text())
    assert "abi3-py310" in py["dependencies"]["pyo3"]["features"]


def test_py_typed_ships():
    assert (PKG / "py.typed").is_file()
    assert (PKG / "_core.pyi").is_file()


def test_zoo_logs_under_runs_unless_told():
    assert zoo_args(["--algo", "ppo"])[-2:] == ["--log-folder", DEFAULT_LOG_FOLDER]
    assert DEFAULT_LOG_FOLDER.startswith("runs/")
    for given in (["-f", "x"], ["--log-folder", "x"], ["--log-folder=x"]):
        out = zoo_args(given)
        assert DEFAULT_LOG_FOLDER not in out, out
        assert out[-2:] == ["--gym-packages", "flagellum.envs"]


def _benchmark(*args: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "FLAGELLUM_ROOT"}
    return subprocess.run(
        [sys.executable, "-m", "flagellum.cli", "benchmark", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env=env,
        timeout=600,
        check=False,
    )


POLICY = ROOT / "agents" / "policies" / "ppo_sharp_waveform_s0.zip"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--policy", str(POLICY)], "`--mode`"),
        (["--mode", "waveform"], "`--mode`"),
        (["--policy", str(POLICY), "--mode", "wave"], "`--mode`"),
        (["--policy", str(POLICY), "--mode", "waveform", "--algorithm", "XX"], "`--algorithm`"),
        (["--policy", "/missing.zip", "--mode", "waveform"], "`--policy`"),
        (
            ["--policy", str(POLICY), "--mode", "waveform", "--index", str(index_file())],
            "`--policy`",
        ),
        (["--policy", str(POLICY), "--mode", "waveform", "--no-learned"], "`--no-learned`"),
        (["--policy", str(ROOT / "pyproject.toml"), "--mode", "waveform"], "`file`"),
        (["--suite", "sharp,vessel", "--policy", str(POLICY), "--mode", "waveform"], "`--suite`"),
    ],
)
def test_benchmark_policy_refuses_bad_input(args, needle, tmp_path):
    out = _benchmark("--suite", "sharp", *args, cwd=tmp_path)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert needle in out.stderr and "Traceback" not in out.stderr, out.stderr


@pytest.mark.torch
def test_benchmark_own_policy_against_the_baselines_without_an_index(tmp_path):
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    out = _benchmark(
        "--suite", "sharp", "--episodes", "1", "--modes", "waveform", "--no-progress",
        "--policy", str(POLICY), "--mode", "waveform", "--json", str(tmp_path / "b.json"),
        cwd=tmp_path,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    # The per-policy table (suite, actuation, policy, mode, ...), not the verdicts below it.
    cells = [r.split("|") for r in out.stdout.splitlines() if r.startswith("| sharp | ideal |")]
    names = [c[3].strip() for c in cells if c[4].strip() == "waveform"]
    assert names == [
        "los-anticipate",
        "los-thesis",
        "los-tuned",
        "random",
        "ppo_sharp_waveform_s0",
    ], names
    assert "ppo_sharp_heading" not in out.stdout  # no shipped policy from the index
