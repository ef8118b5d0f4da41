"""The PathFollowing Gymnasium environment: checkers, seeding, an LOS law completing it."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from flagellum.envs import PATH_ID, PathFollowingEnv


def test_check_env_passes_without_warnings():
    env = gym.make(PATH_ID).unwrapped
    assert isinstance(env, PathFollowingEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)


def test_sb3_check_env_passes_without_warnings():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(PathFollowingEnv(), warn=True)


def test_seeded_paths_reproduce_and_differ():
    env = PathFollowingEnv()
    o1, _ = env.reset(seed=3)
    w1 = env.waypoints
    o2, _ = env.reset(seed=3)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(w1, env.waypoints)
    env.reset(seed=4)
    assert not np.array_equal(w1, env.waypoints)
    assert w1.shape == (5, 2) and (w1[0] == 0).all()


def test_los_law_on_the_observation_completes_the_default_episode():
    env = gym.make(PATH_ID)
    obs, info = env.reset(seed=0)
    total, steps = 0.0, 0
    cross = []
    while True:
        err = np.arctan2(obs[4], obs[5])  # theta_bar - theta_LOS
        action = np.array([-0.6, np.clip(-1.5 * err / 0.8, -1, 1)], dtype=np.float32)
        obs, r, term, trunc, info = env.step(action)
        total += r
        steps += 1
        cross.append(abs(info["cross_track"]))
        if term or trunc:
            break
    assert info["success"] and info["waypoints_reached"] == 4, info
    assert not trunc
    assert max(cross) < 0.5
    parts = (
        "reward_progress",
        "reward_cross_track",
        "reward_waypoint",
        "reward_corridor",
        "reward_wall",
    )
    assert sum(info[k] for k in parts) + info["reward_energy"] == pytest.approx(r)


def test_make_vec_sync_and_bad_arguments():
    venv = gym.make_vec(PATH_ID, num_envs=2, vectorization_mode="sync")
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, 28)  # 16 + 2 x 6 joints
    obs, rew, _term, _trunc, _ = venv.step(np.zeros((2, 2), dtype=np.float32))
    assert np.isfinite(rew).all()
    venv.close()
    with pytest.raises(ValueError, match="corridor"):
        PathFollowingEnv(corridor=-1.0)
    with pytest.raises(ValueError, match=r"robot\.waveform\.shape"):
        PathFollowingEnv(robot_overrides={"waveform.shape": "harmonic"})
    with pytest.raises(ValueError, match="cooridor"):
        PathFollowingEnv(cooridor=1.0)


def test_los_policy_runs_in_sb3_evaluation_loop():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor

    from flagellum.envs.baseline import LOSPolicy

    env = Monitor(gym.make(PATH_ID))
    env.reset(seed=0)
    policy = LOSPolicy()
    ends = []

    def record(local_vars, _globals):
        if local_vars["done"]:
            ends.append(local_vars["info"])

    rewards, lengths = evaluate_policy(
        policy,
        env,
        n_eval_episodes=3,
        deterministic=True,
        return_episode_rewards=True,
        callback=record,
    )
    # Each episode is a fresh random path; the LOS law completes every one of these.
    assert len(ends) == 3
    assert all(e["success"] and e["waypoints_reached"] == 4 for e in ends), ends
    assert all(n < 600 for n in lengths), lengths
    assert all(np.isfinite(rewards))
    a, _ = policy.predict(np.zeros((3, 28), dtype=np.float32))
    assert a.shape == (3, 2) and a.dtype == np.float32
    with pytest.raises(ValueError, match="observation"):
        policy.predict(np.zeros(9))


def test_the_action_modes_listed_in_python_are_the_cores():
    """flagellum.names.ACTION_MODES (what a shipped policy's index entry may name) equals the
    core's ActionMode: every listed mode builds an env, and the core's own error for an
    unknown mode lists exactly these (the env no longer checks the mode in Python first)."""
    import re

    from flagellum.names import ACTION_MODES

    for mode in ACTION_MODES:
        PathFollowingEnv(action_mode=mode).close()
    with pytest.raises(ValueError, match="action_mode") as err:
        PathFollowingEnv(action_mode="no-such-mode")
    listed = re.findall(r"`(\w+)`", str(err.value).split("expected one of", 1)[1])
    assert tuple(listed) == ACTION_MODES


def test_los_speed_gains_default_to_the_cores_and_a_config_without_them_is_named():
    """The LOS baseline's speed loop reads its defaults from the core's resolved task config
    (no second copy in Python); a task config without them is refused naming the field."""
    from flagellum.envs.baseline import LOSPolicy

    env = PathFollowingEnv()
    speed = env.task_config["speed"]
    pol = LOSPolicy(env)
    assert (pol.v_ref, pol.kp, pol.ki) == (speed["v_ref"], speed["kp"], speed["ki"])
    changed = dict(env.task_config, speed=dict(speed, v_ref=0.031, kp=7.0))
    pol = LOSPolicy(task_config=changed)
    assert (pol.v_ref, pol.kp) == (0.031, 7.0)
    bare = {k: v for k, v in env.task_config.items() if k != "speed"}
    with pytest.raises(ValueError, match=r"task_config\.speed\.v_ref"):
        LOSPolicy(task_config=bare)
    assert LOSPolicy(task_config=bare, v_ref=0.02, kp=10.0, ki=4.0).v_ref == 0.02
