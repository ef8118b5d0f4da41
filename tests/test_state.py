"""Pickling, deep copies and ``get_state`` / ``set_state`` (issue 11): every env, vector
env and SB3 adapter carries its whole native state, so a copy or a restored snapshot
continues bit for bit: the same observations, rewards, flags and infos under the same
actions, the same next episode from a reset without a seed (the random generators
travel too), and the same truncation step under ``TimeLimit``."""

from __future__ import annotations

import copy
import pickle
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

from flagellum import _core
from flagellum.envs import PATH_ID, SWIM_ID, VESSEL_ID, get_state, set_state

IDS = [SWIM_ID, PATH_ID, VESSEL_ID]


def _actions(shape: tuple[int, ...], n: int, seed: int = 3) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(n, *shape)).astype(np.float32)


def _same(a: Any, b: Any) -> bool:
    """Equal to the bit: arrays by bytes, dicts key by key, floats by identity of value."""
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, (tuple, list)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, float):
        return np.float64(a).tobytes() == np.float64(b).tobytes()
    return a == b


def _run(env: gym.Env, actions: np.ndarray) -> list[Any]:
    """Steps ``env`` through ``actions`` (resetting without a seed when an episode ends,
    and once at the end): everything that came back."""
    out: list[Any] = []
    for a in actions:
        step = env.step(a)
        out.append(step)
        if step[2] or step[3]:
            out.append(env.reset())
    out.append(env.reset())
    out.append(env.step(actions[0]))
    return out


def _started(env_id: str, steps: int, **kwargs: Any) -> gym.Env:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=11)
    for a in _actions(env.action_space.shape, steps, seed=1):
        env.step(a)
    return env


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize(
    "clone",
    [
        pytest.param(lambda e: pickle.loads(pickle.dumps(e)), id="pickle"),
        pytest.param(copy.deepcopy, id="deepcopy"),
    ],
)
def test_a_copied_env_continues_bit_for_bit(env_id: str, clone: Callable[[Any], Any]) -> None:
    env = _started(env_id, 3, max_episode_steps=6)
    twin = clone(env)
    assert twin.unwrapped._env is not env.unwrapped._env
    acts = _actions(env.action_space.shape, 5)
    # 6-step episodes: the copies truncate at the same step, then reset without a seed.
    original = _run(env, acts)
    assert any(r[3] for r in original if len(r) == 5), "no truncation in the run"
    assert _same(_run(twin, acts), original)


@pytest.mark.parametrize("env_id", IDS)
def test_get_state_restores_the_episode_into_the_same_or_a_fresh_env(env_id: str) -> None:
    env = _started(env_id, 2, max_episode_steps=5)
    state = get_state(env)
    acts = _actions(env.action_space.shape, 4)
    original = _run(env, acts)
    set_state(env, state)
    assert _same(_run(env, acts), original)
    fresh = gym.make(env_id, max_episode_steps=5)
    set_state(fresh, pickle.loads(pickle.dumps(state)))
    assert _same(_run(fresh, acts), original)
    # The unwrapped env's own snapshot restores the same way.
    base = env.unwrapped
    set_state(env, state)
    inner = base.get_state()
    first = base.step(acts[0])
    base.set_state(inner)
    assert _same(base.step(acts[0]), first)


def test_snapshots_of_another_config_kind_or_shape_are_refused() -> None:
    env = gym.make(PATH_ID)
    env.reset(seed=1)
    other = gym.make(PATH_ID, acceptance_radius=0.2)
    other.reset(seed=1)
    with pytest.raises(ValueError, match=r"`state`.*another config"):
        set_state(env, get_state(other))
    with pytest.raises(ValueError, match="`state`"):
        env.unwrapped.set_state(gym.make(SWIM_ID).unwrapped.get_state())
    with pytest.raises(ValueError, match="`state`"):
        env.unwrapped.set_state({"native": b"garbage", "kind": "PathFollowingEnv", "version": 1})
    with pytest.raises(ValueError, match="wrappers"):
        set_state(env.unwrapped, get_state(env))
    # The native classes: another task's bytes name what they are.
    with pytest.raises(ValueError, match="SwimEnv"):
        _core.PathEnv.from_state(gym.make(SWIM_ID).unwrapped._env.get_state())


def test_another_libraries_env_is_refused_by_get_state_and_set_state() -> None:
    # set_state used to reach `env.unwrapped.set_state` and raise AttributeError for an env
    # that is not flagellum's (found by mypy): both name `env` with a ValueError now.
    state = get_state(gym.make(SWIM_ID))
    other = gym.make("CartPole-v1")
    with pytest.raises(ValueError, match=r"`env`.*expected a flagellum environment"):
        get_state(other)
    with pytest.raises(ValueError, match=r"`env`.*expected a flagellum environment"):
        set_state(other, state)


def test_native_classes_pickle_and_keep_their_task() -> None:
    vessel = gym.make(VESSEL_ID).unwrapped._env
    assert vessel.task == "vessel_navigation"
    vessel.reset(5)
    twin = pickle.loads(pickle.dumps(vessel))
    assert isinstance(twin, _core.PathEnv) and twin.task == "vessel_navigation"
    assert twin.get_state() == vessel.get_state()
    a = np.array([0.2, -0.4], dtype=np.float32)
    assert _same(twin.step(a), vessel.step(a))


def _vec_run(venv: Any, acts: np.ndarray) -> list[Any]:
    return [venv.step(a) for a in acts]


@pytest.mark.parametrize("env_id", [SWIM_ID, VESSEL_ID])
def test_a_vector_env_copies_and_restores_with_autoresets_pending(env_id: str) -> None:
    venv = gym.make_vec(env_id, num_envs=3, max_episode_steps=2, threads=2)
    venv.reset(seed=4)
    acts = _actions(venv.action_space.shape, 5)
    # Two-step episodes: after two steps every env's autoreset is pending.
    _vec_run(venv, acts[:2])
    state = venv.get_state()
    twin = pickle.loads(pickle.dumps(venv))
    deep = copy.deepcopy(venv)
    assert twin.threads == venv.threads
    original = _vec_run(venv, acts)
    assert _same(_vec_run(twin, acts), original)
    assert _same(_vec_run(deep, acts), original)
    venv.set_state(state)
    assert _same(_vec_run(venv, acts), original)
    smaller = gym.make_vec(env_id, num_envs=2, max_episode_steps=2)
    with pytest.raises(ValueError, match="`state`"):
        smaller.set_state(state)


def test_the_sb3_adapter_pickles_and_restores() -> None:
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import PathFollowingSB3VecEnv

    venv = PathFollowingSB3VecEnv(num_envs=2, max_episode_steps=3)
    venv.seed(8)
    venv.reset()
    acts = _actions((2, 2), 5)

    def run(v: Any) -> list[Any]:
        return [v.step(a) for a in acts]

    run(venv)
    state = venv.get_state()
    twin = pickle.loads(pickle.dumps(venv))
    original = run(venv)
    assert _same(run(twin), original)
    venv.set_state(state)
    assert _same(run(venv), original)
    assert twin.env_method("link_poses", indices=[1])[0].shape == (7, 3)


def test_a_time_limit_subclass_snapshots_as_time_limit() -> None:
    """rl_zoo3 replaces gymnasium's TimeLimit by a subclass (PatchedTimeLimit) when imported:
    a snapshot taken through the subclass restores into a plain ``gymnasium.make`` env, and
    the truncation still comes at the saved step count."""

    class PatchedTimeLimit(gym.wrappers.TimeLimit):
        pass

    limit = 5
    patched = PatchedTimeLimit(gym.make(PATH_ID).env, max_episode_steps=limit)
    patched.reset(seed=3)
    acts = _actions(patched.action_space.shape, limit)
    for a in acts[:3]:
        patched.step(a)
    state = get_state(patched)
    assert state["wrappers"][0][0] == "TimeLimit"
    fresh = gym.make(PATH_ID, max_episode_steps=limit)
    fresh.reset(seed=0)
    set_state(fresh, state)
    # Two more steps reach the limit of 5: truncated on the second, not before.
    assert not fresh.step(acts[3])[3]
    assert fresh.step(acts[4])[3]
