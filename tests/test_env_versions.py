"""Env versions (issue 23): ``flagellum/VesselNavigation-v1`` is the env; the old id
``flagellum/VesselNavigation-v0`` is a deprecated alias that makes the same env and batch
with a ``DeprecationWarning`` naming v1, and the config, suite and policy-index readers
take it as v1."""

from __future__ import annotations

import copy
import warnings

import gymnasium as gym
import numpy as np
import pytest

from flagellum._toml import tomllib
from flagellum.benchmark import shipped, suites
from flagellum.envs import VESSEL_ID, VesselNavigationEnv, VesselNavigationVectorEnv
from flagellum.names import DEPRECATED_IDS, ENV_IDS

V0 = "flagellum/VesselNavigation-v0"


def _ours(record: list[warnings.WarningMessage]) -> list[warnings.WarningMessage]:
    """flagellum's own deprecation warnings (Gymnasium adds its "out of date" one)."""
    return [
        w for w in record if "is deprecated: use flagellum/VesselNavigation-v1" in str(w.message)
    ]


def _rollout(env, seed: int, steps: int = 4) -> np.ndarray:
    obs, _ = env.reset(seed=seed)
    trace = [obs]
    for t in range(steps):
        act = np.full(env.action_space.shape, 0.3 * (-1) ** t, dtype=env.action_space.dtype)
        obs, *_ = env.step(act)
        trace.append(obs)
    return np.array(trace)


def test_v1_is_the_current_id_and_v0_its_alias():
    assert VESSEL_ID == "flagellum/VesselNavigation-v1"
    assert VESSEL_ID in ENV_IDS and V0 not in ENV_IDS
    assert DEPRECATED_IDS == {V0: VESSEL_ID}
    new, old = gym.spec(VESSEL_ID), gym.spec(V0)
    assert old.max_episode_steps == new.max_episode_steps == 600
    assert old.kwargs == new.kwargs


def test_v1_makes_the_env_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(VESSEL_ID)
        venv = gym.make_vec(VESSEL_ID, num_envs=2)
    assert type(env.unwrapped) is VesselNavigationEnv and env.spec.id == VESSEL_ID
    assert type(venv.unwrapped) is VesselNavigationVectorEnv
    env.close()
    venv.close()


def test_v0_warns_naming_v1_and_makes_the_same_env():
    with pytest.warns(DeprecationWarning) as record:
        old = gym.make(V0, action_mode="heading")
    ours = _ours(record)
    assert len(ours) == 1, [str(w.message) for w in record]
    msg = str(ours[0].message)
    assert "flagellum/VesselNavigation-v1" in msg and "vessel.n_segments" in msg, msg
    assert ours[0].filename == __file__  # attributed to the caller, not to gymnasium
    new = gym.make(VESSEL_ID, action_mode="heading")
    assert type(old.unwrapped) is type(new.unwrapped) is VesselNavigationEnv
    assert old.observation_space == new.observation_space
    assert old.action_space == new.action_space
    for seed in (0, 5):
        np.testing.assert_array_equal(_rollout(old, seed), _rollout(new, seed))
        np.testing.assert_array_equal(old.unwrapped.waypoints, new.unwrapped.waypoints)
    old.close()
    new.close()


def test_v0_make_vec_warns_and_steps_the_same_batch():
    with pytest.warns(DeprecationWarning) as record:
        old = gym.make_vec(V0, num_envs=3)
    assert len(_ours(record)) == 1
    new = gym.make_vec(VESSEL_ID, num_envs=3)
    assert type(old.unwrapped) is type(new.unwrapped) is VesselNavigationVectorEnv
    np.testing.assert_array_equal(_rollout(old, 11), _rollout(new, 11))
    old.close()
    new.close()


def test_readers_take_v0_as_v1_with_the_warning():
    raw = tomllib.loads((suites.benchmarks_dir() / "vessel.toml").read_text())
    assert raw["env_id"] == VESSEL_ID
    with pytest.warns(DeprecationWarning, match="use flagellum/VesselNavigation-v1"):
        suite = suites.validate({**copy.deepcopy(raw), "env_id": V0}, build=False)
    assert suite.env_id == VESSEL_ID

    index = shipped.index_file()
    entry = next(e for e in tomllib.loads(index.read_text())["policy"] if e["env_id"] == VESSEL_ID)
    with pytest.warns(DeprecationWarning, match="use flagellum/VesselNavigation-v1"):
        policy = shipped.parse_entry({**entry, "env_id": V0}, index.parent, "test")
    assert policy.env_id == VESSEL_ID

    pytest.importorskip("stable_baselines3")
    from flagellum.agents import common

    cfg = {"env_id": V0, "algorithm": "PPO", "total_timesteps": 32, "n_envs": 2, "seed": 0}
    with pytest.warns(DeprecationWarning, match="use flagellum/VesselNavigation-v1"):
        assert common.validate(cfg, check_env=False).env_id == VESSEL_ID
