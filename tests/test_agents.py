"""Agent configs, a tiny training run and the evaluation against the baselines (agents/)."""

from __future__ import annotations

import csv
import importlib
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
common = importlib.import_module("agents.common")
train_mod = importlib.import_module("agents.train")
evaluate_mod = importlib.import_module("agents.evaluate")
policies = importlib.import_module("agents.policies")

pytestmark = pytest.mark.torch

SWIM = {
    "env_id": "flagellum/Swim-v0",
    "algorithm": "PPO",
    "total_timesteps": 256,
    "n_envs": 4,
    "seed": 3,
    "env_kwargs": {"max_episode_steps": 50},
    "hyperparams": {"n_steps": 64, "batch_size": 64, "n_epochs": 1},
    "policy_kwargs": {"net_arch": [16]},
}


def _write(path: Path, cfg: dict) -> Path:
    def val(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)

    lines = [f"{k} = {val(v)}" for k, v in cfg.items() if not isinstance(v, dict)]
    for k, v in cfg.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            lines += [f"{kk} = {val(vv)}" for kk, vv in v.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("name", ["ppo_swim", "ppo_path", "sac_path"])
def test_shipped_configs_load(name):
    cfg = common.load_config(ROOT / "configs" / "agents" / f"{name}.toml")
    assert cfg.total_timesteps > 0 and cfg.n_envs >= 1


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"n_env": 4}, "n_env"),
        ({"total_timesteps": 0}, "total_timesteps"),
        ({"n_envs": "4"}, "n_envs"),
        ({"env_id": "Swimmer-v5"}, "env_id"),
        ({"algorithm": "DQN"}, "algorithm"),
        ({"hyperparams": {"n_stepz": 8}}, "hyperparams.n_stepz"),
        ({"hyperparams": {"seed": 8}}, "hyperparams.seed"),
        ({"env_kwargs": {"max_torque": -1.0}}, "max_torque"),
        ({"env_kwargs": {"max_torqe": 1.0}}, "max_torqe"),
    ],
)
def test_config_errors_name_the_field(tmp_path, change, field):
    with pytest.raises(ValueError, match=rf"`?{field}"):
        common.load_config(_write(tmp_path / "c.toml", {**SWIM, **change}))


def test_missing_config_and_bad_toml(tmp_path):
    with pytest.raises(ValueError, match="no such file"):
        common.load_config(tmp_path / "nope.toml")
    (tmp_path / "bad.toml").write_text("env_id = \n")
    with pytest.raises(ValueError, match="not valid TOML"):
        common.load_config(tmp_path / "bad.toml")


def test_travelling_wave_policy_counts_per_episode():
    p = policies.TravellingWavePolicy(2, control_dt=0.25, frequency=1.0, phase_lag=np.pi / 2)
    obs = np.zeros((2, 7), np.float32)
    a0, s = p.predict(obs, None, np.array([True, True]))
    a1, s = p.predict(obs, s, np.array([False, True]))
    # t = 0.25 s: sin(pi/2) = 1 on joint 0, sin(0) = 0 on joint 1; a restarted env is at t = 0.
    np.testing.assert_allclose(a1[0], [1.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(a1[1], a0[1], atol=0)
    np.testing.assert_allclose(a0[0], [0.0, -1.0], atol=1e-6)


def test_train_writes_model_and_monitor_and_evaluate_is_consistent(tmp_path):
    cfg_path = _write(tmp_path / "config.toml", SWIM)
    assert train_mod.main([str(cfg_path), "--out", str(tmp_path), "--no-progress"]) == 0
    assert (tmp_path / "model.zip").exists()
    with open(tmp_path / "monitor.csv") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    # 4 envs x 64 steps with 50-step episodes: each env finishes exactly one episode.
    assert len(rows) == 4 and all(int(r["l"]) == 50 for r in rows)

    rows, results = evaluate_mod.evaluate(tmp_path, episodes=3, seed=10)
    assert [r.name for r in rows][1:] == ["random", "travelling wave (2 Hz)"]
    assert all(r.episodes == 3 for r in rows)
    assert (tmp_path / "evaluation.png").stat().st_size > 10_000
    length = 0.3  # Purcell's body (3 x 0.1 m)
    for eps in results.values():
        assert [e.seed for e in eps] == [10, 11, 12]
        for e in eps:
            assert e.length == 50
            # Sum of forward rewards = net head progress / (L dt); the rest is the control cost.
            np.testing.assert_allclose(e.ret + e.energy, e.x_speed * e.length / length, rtol=1e-4)
    # Same seeds, same starts, whatever the policy.
    starts = [[e.xy[0] for e in eps] for eps in results.values()]
    np.testing.assert_array_equal(starts[0], starts[1])
    # The open-loop stroke swims forward, faster than random torques.
    wave, rand = rows[2], rows[1]
    assert wave.mean_x_speed > 0 and wave.mean_x_speed > abs(rand.mean_x_speed)
    text = evaluate_mod.table(rows, "flagellum/Swim-v0")
    assert text.count("\n") == 1 + len(rows)


def test_path_following_los_row_completes_seed_0(tmp_path):
    cfg = {
        "env_id": "flagellum/PathFollowing-v1",
        "algorithm": "PPO",
        "total_timesteps": 32,
        "n_envs": 1,
        "seed": 0,
        "hyperparams": {"n_steps": 32, "batch_size": 32, "n_epochs": 1},
        "policy_kwargs": {"net_arch": [8]},
    }
    _write(tmp_path / "config.toml", cfg)
    train_mod.train(common.load_config(tmp_path / "config.toml"), tmp_path)
    rows, results = evaluate_mod.evaluate(tmp_path, episodes=1, seed=0)
    los = rows[1]
    assert los.name.startswith("LOS") and los.episodes == 1
    # The LOS law completes the default path of seed 0 (docs/envs.md: all 4 waypoints).
    assert los.success_rate == 1.0
    ep = results[los.name][0]
    assert ep.mean_abs_cross_track < 0.5 and ep.waypoints.shape == (5, 2)
    # SB3's own evaluation loop on the same seed gives the same episode.
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from flagellum.envs.baseline import LOSPolicy

    venv = DummyVecEnv(
        [lambda: Monitor(common.make_single_env(common.load_config(tmp_path / "config.toml")))]
    )
    venv.seed(0)
    rets, lens = evaluate_policy(LOSPolicy(), venv, n_eval_episodes=1, return_episode_rewards=True)
    assert lens[0] == ep.length
    assert rets[0] == pytest.approx(ep.ret, rel=1e-5)
    assert los.mean_time_to_finish == pytest.approx(0.5 * ep.length)
    assert "| 100% |" in evaluate_mod.table(rows, "flagellum/PathFollowing-v1")
