"""rl-baselines3-zoo on our ids: ``python -m rl_zoo3.train --algo ppo --env
flagellum/VesselNavigation-v1 --gym-packages flagellum.envs --conf-file configs/zoo/ppo.yml``
trains with the hyperparameters we ship (a few hundred decisions here)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from flagellum.envs import PATH_ID, SWIM_ID, VESSEL_ID

ROOT = Path(__file__).resolve().parents[1]
CONF = ROOT / "configs" / "zoo" / "ppo.yml"


def _zoo(module: str, tmp_path: Path, steps: int, params: list[str], *extra: str):
    """Runs the zoo's train (``module``) on VesselNavigation with our conf file, in tmp_path."""
    cmd = [
        sys.executable, "-m", module,
        "--algo", "ppo",
        "--env", VESSEL_ID,
        "--conf-file", str(CONF),
        "--log-folder", str(tmp_path),
        "--seed", "3",
        "-n", str(steps),
        "--eval-freq", "-1",
        "--env-kwargs", "max_episode_steps:8",
        *extra,
        "-params", *params,
    ]  # fmt: skip
    out = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]


def test_zoo_file_is_keyed_by_our_env_ids_and_evaluates_nothing():
    conf = yaml.safe_load(CONF.read_text())
    assert set(conf) == {PATH_ID, VESSEL_ID, SWIM_ID}
    for hp in conf.values():
        assert hp["policy"] == "MlpPolicy" and isinstance(hp["policy_kwargs"], dict)
        assert hp["n_steps"] * hp["n_envs"] % hp["batch_size"] == 0
    assert conf[SWIM_ID]["gamma"] == 0.9999 and conf[VESSEL_ID]["gamma"] == 0.99


@pytest.mark.torch
def test_rl_zoo3_trains_ppo_on_vessel_navigation_with_our_conf_file(tmp_path):
    # Optional: rl_zoo3 is the `zoo` extra.
    pytest.importorskip("rl_zoo3")
    # Small enough for a test: 2 envs x 32 decisions per update, one epoch.
    params = ["n_envs:2", "n_steps:32", "batch_size:32", "n_epochs:1"]
    _zoo("rl_zoo3.train", tmp_path, 64, params, "--gym-packages", "flagellum.envs")
    runs = list((tmp_path / "ppo").glob("*_1"))
    assert len(runs) == 1, list((tmp_path / "ppo").iterdir())
    run = runs[0]
    assert list(run.glob("*.zip"))  # the trained model
    # The zoo saved the hyperparameters it used: ours, with the test's overrides.
    configs = list(run.rglob("config.yml"))
    assert configs, list(run.rglob("*"))
    used = dict(yaml.load(configs[0].read_text(), Loader=yaml.UnsafeLoader))
    assert used["gamma"] == 0.99 and used["learning_rate"] == pytest.approx(3e-4)
    assert used["n_envs"] == 2 and used["n_steps"] == 32
    assert used["policy_kwargs"] == {"net_arch": [64, 64]}
    monitor = list(run.rglob("*.monitor.csv"))
    assert monitor and VESSEL_ID in monitor[0].read_text().splitlines()[0]


@pytest.mark.torch
def test_zoo_on_the_native_batch_trains_and_logs_one_monitor(tmp_path):
    # flagellum.agents.zoo: the zoo's n_envs envs are one native batch, so the run holds a
    # single VecMonitor file (not one Monitor file per env, as with DummyVecEnv) whose
    # columns carry the path task's success.
    # Optional: rl_zoo3 is the `zoo` extra.
    pytest.importorskip("rl_zoo3")
    _zoo(
        "flagellum.agents.zoo",
        tmp_path,
        96,
        ["n_envs:4", "n_steps:16", "batch_size:32", "n_epochs:1"],
    )
    (run,) = list((tmp_path / "ppo").glob("*_1"))
    assert list(run.glob("*.zip"))
    monitors = sorted(p.name for p in run.rglob("*monitor.csv"))
    assert monitors == ["monitor.csv"], monitors
    lines = (run / "monitor.csv").read_text().splitlines()
    assert VESSEL_ID in lines[0] and lines[1].split(",")[:4] == ["r", "l", "t", "is_success"]
    # 96 decisions round up to two whole rollouts of 4 envs x 16 = 128 decisions: 32 per env,
    # four 8-decision episodes each.
    rows = [r.split(",") for r in lines[2:]]
    assert len(rows) == 16 and all(int(r[1]) == 8 for r in rows)
