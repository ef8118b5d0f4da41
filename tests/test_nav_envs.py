"""The path tasks through Gymnasium: every registered id and action mode passes the
checkers; VesselNavigation's seeding, bounds, wall and LOS baseline; extreme actions."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from flagellum.envs import PATH_ID, VESSEL_ID, PathFollowingEnv, VesselNavigationEnv
from flagellum.envs.baseline import LOSPolicy
from video import assert_records_video

MODES = ("waveform", "heading", "joint", "torque")
DIMS = {"waveform": 2, "heading": 1, "joint": 6, "torque": 6}


@pytest.mark.parametrize("env_id", [PATH_ID, VESSEL_ID])
@pytest.mark.parametrize("mode", MODES)
def test_checkers_pass_on_every_id_and_mode(env_id, mode):
    env = gym.make(env_id, action_mode=mode).unwrapped
    assert env.action_space.shape == (DIMS[mode],)
    extra = 3 if env_id == VESSEL_ID else 0
    assert env.observation_space.shape == (16 + 12 + extra,)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    sb3 = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3.check_env(env, warn=True)


def test_vessel_seeding_reproduces_path_phase_and_episode():
    env = VesselNavigationEnv()
    runs = []
    for seed in (7, 7, 8):
        obs, info = env.reset(seed=seed)
        trace = [obs]
        for _ in range(3):
            obs, *_ = env.step(np.array([-0.6, 0.2], dtype=np.float32))
            trace.append(obs)
        runs.append((env.waypoints, info["cardiac_phase"], np.array(trace)))
    (w1, p1, t1), (w2, p2, t2), (w3, p3, _t3) = runs
    np.testing.assert_array_equal(w1, w2)
    np.testing.assert_array_equal(t1, t2)
    assert p1 == p2
    assert p1 != p3 and not np.array_equal(w1, w3)


def test_vessel_rollouts_stay_in_bounds_and_report_flow():
    env = gym.make(VESSEL_ID)
    rng = np.random.default_rng(0)
    obs, info = env.reset(seed=1)
    space = env.observation_space
    peak = env.unwrapped._peak_flow
    assert 0.03 < peak < 0.07  # the scaled aortic beat's systolic centre-line speed (m/s)
    for _ in range(40):
        obs, _r, term, trunc, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert space.contains(obs), obs
        assert abs(info["flow_speed"]) <= peak + 1e-9
        assert 0.0 <= info["cardiac_phase"] < 1.0
        if term or trunc:
            obs, info = env.reset()
    env.close()


def test_wall_hit_terminates_with_its_penalty():
    env = VesselNavigationEnv(vessel={"radius": 0.2, "direction": "downstream"})
    env.reset(seed=0)
    for _ in range(600):
        _, r, term, _trunc, info = env.step(np.array([-0.6, 1.0], dtype=np.float32))
        if term:
            break
    assert term and info["wall_hit"] and not info["success"]
    assert info["reward_wall"] == -10.0 and info["wall_clearance"] < 0.0
    terms = [k for k in info if k.startswith("reward_")]
    assert sum(info[k] for k in terms) == pytest.approx(r)


@pytest.mark.parametrize("direction", ["downstream", "upstream"])
def test_los_policy_navigates_the_vessel(direction):
    env = VesselNavigationEnv(vessel={"direction": direction})
    policy = LOSPolicy()
    obs, info = env.reset(seed=3)
    state, start = None, np.ones(1, dtype=bool)
    cross = []
    for _ in range(600):
        action, state = policy.predict(obs[None], state, start)
        start[:] = False
        obs, _, term, trunc, info = env.step(action[0])
        cross.append(abs(info["cross_track"]))
        if term or trunc:
            break
    assert info["success"] and not info["wall_hit"], info
    assert max(cross) < 0.2
    sign = 1.0 if direction == "downstream" else -1.0
    assert sign * info["x_position"] > 1.8


def test_extreme_torque_actions_never_leak_nan():
    env = PathFollowingEnv(action_mode="torque", control_dt=0.05, corridor=50.0)
    rng = np.random.default_rng(1)
    env.reset(seed=0)
    for _ in range(2000):
        a = rng.choice([-1.0, 1.0], size=6).astype(np.float32)
        obs, r, term, trunc, info = env.step(a)
        assert np.isfinite(obs).all() and np.isfinite(r)
        assert env.observation_space.contains(obs)
        if term or trunc:
            assert info["failure"] == "" or "failure_message" in info
            env.reset()


def test_bad_arguments_name_the_field():
    with pytest.raises(ValueError, match="action_mode"):
        PathFollowingEnv(action_mode="fly")
    with pytest.raises(ValueError, match=r"vessel\.flow_scale"):
        VesselNavigationEnv(vessel={"flow_scale": 3.0})
    with pytest.raises(ValueError, match=r"robot\.fluid\.flow"):
        VesselNavigationEnv(
            robot_overrides={"fluid.flow.kind": "uniform", "fluid.flow.velocity": [0.01, 0.0]}
        )
    env = PathFollowingEnv(action_mode="heading")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.zeros(2, dtype=np.float32))


@pytest.mark.parametrize("env_id", [PATH_ID, VESSEL_ID])
def test_render_shows_the_scene_and_records_video(env_id, tmp_path):
    env = gym.make(env_id, render_mode="rgb_array", width=320, height=240)
    env.reset(seed=0)
    f0 = env.render()
    assert f0.shape == (240, 320, 3) and f0.dtype == np.uint8
    # The head is drawn red, the tail blue (render.py's colours).
    assert ((f0[..., 0] > 180) & (f0[..., 1] < 80) & (f0[..., 2] < 80)).any()
    assert ((f0[..., 2] > 180) & (f0[..., 0] < 80)).any()
    for _ in range(4):
        env.step(np.array([-0.6, 0.5], dtype=np.float32))
    assert not np.array_equal(f0, env.render())
    assert_records_video(env, tmp_path / "v", 6)


def test_baseline_command_reports_the_los_episodes(capsys, tmp_path):
    from flagellum.cli import main

    png = tmp_path / "tracks.png"
    assert main(["baseline", "--task", "vessel", "--episodes", "2", "--plot", str(png)]) == 0
    out = capsys.readouterr().out
    assert "| flagellum/VesselNavigation-v1" in out and "success" in out
    assert png.stat().st_size > 10_000
    assert main(["baseline", "--task", "path", "--episodes", "1", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rows[0]["task"] == PATH_ID and rows[0]["end"] == "success"
    assert main(["baseline", "--episodes", "0"]) == 2
