"""What users expect of the vector envs and the SB3 adapter beyond stepping: rendering
the path-task batch (per env, and tiled), ``get_attr``/``set_attr``/``env_method`` reaching
the environments, and the batch's threading rule (``min_chunk``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from flagellum.envs import PATH_ID, SWIM_ID, VESSEL_ID, PathFollowingEnv
from flagellum.envs.vector import tile_frames

W, H = 160, 120


def _actions(m: int, a: int, steps: int, seed: int = 5) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(steps, m, a)).astype(np.float32)


def test_path_vector_render_is_each_single_envs_frame_through_an_autoreset():
    m, limit = 3, 3
    venv = gym.make_vec(
        PATH_ID, num_envs=m, render_mode="rgb_array", width=W, height=H, max_episode_steps=limit
    )
    assert venv.metadata["render_modes"] == ["rgb_array"]
    singles = [
        PathFollowingEnv(render_mode="rgb_array", width=W, height=H, max_episode_steps=limit)
        for _ in range(m)
    ]
    venv.reset(seed=10)
    for i, env in enumerate(singles):
        env.reset(seed=10 + i)
    acts = _actions(m, venv.single_action_space.shape[0], limit)

    def check() -> None:
        frames = venv.render()
        assert isinstance(frames, tuple) and len(frames) == m
        for i, env in enumerate(singles):
            assert frames[i].shape == (H, W, 3) and frames[i].dtype == np.uint8
            np.testing.assert_array_equal(frames[i], env.render())

    check()
    for a in acts:  # the first episode, step for step
        venv.step(a)
        for i, env in enumerate(singles):
            env.step(a[i])
        check()
    # The autoreset step (NEXT_STEP): every env starts its next episode (a new path) and
    # the view restarts with it, as a single env reset without a seed.
    _, reward, _, _, info = venv.step(acts[0])
    assert (info["elapsed_steps"] == 0).all() and (reward == 0).all()
    for env in singles:
        env.reset()
    check()
    assert all(len(r.trail) == 1 for r in venv.unwrapped._renderers)
    tiled = venv.unwrapped.render_tiled()
    assert tiled.shape == (2 * H, 2 * W, 3)
    np.testing.assert_array_equal(tiled[H:, W:], 0)  # the fourth cell is empty
    np.testing.assert_array_equal(tiled[H:, :W], singles[2].render())


def test_vessel_vector_render_draws_the_vessel_and_flow():
    venv = gym.make_vec(VESSEL_ID, num_envs=2, render_mode="rgb_array", width=W, height=H)
    venv.reset(seed=0)
    single = gym.make(VESSEL_ID, render_mode="rgb_array", width=W, height=H)
    single.reset(seed=1)
    frames = venv.render()
    np.testing.assert_array_equal(frames[1], single.render())
    assert not np.array_equal(frames[0], frames[1])  # two episodes, two paths


def test_path_vector_render_needs_a_mode_and_a_reset():
    venv = gym.make_vec(PATH_ID, num_envs=2, render_mode="rgb_array")
    with pytest.raises(RuntimeError, match="reset"):
        venv.render()
    quiet = gym.make_vec(PATH_ID, num_envs=2)
    quiet.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert quiet.render() is None


def test_tile_frames_grid():
    frames = [np.full((2, 3, 3), k, dtype=np.uint8) for k in range(1, 6)]
    out = tile_frames(frames, columns=2)
    assert out.shape == (6, 6, 3)
    assert out[0, 0, 0] == 1 and out[0, 3, 0] == 2 and out[2, 0, 0] == 3 and out[4, 0, 0] == 5
    assert out[4, 3, 0] == 0
    assert tile_frames(frames).shape == (4, 9, 3)  # ceil(sqrt(5)) = 3 columns
    with pytest.raises(ValueError, match="same shape"):
        tile_frames([frames[0], np.zeros((3, 3, 3), np.uint8)])
    with pytest.raises(ValueError, match="columns"):
        tile_frames(frames, columns=0)


def test_swim_vector_render_tiled():
    venv = gym.make_vec(SWIM_ID, num_envs=2, render_mode="rgb_array", width=40, height=30)
    venv.reset(seed=0)
    frames = venv.render()
    np.testing.assert_array_equal(venv.unwrapped.render_tiled(columns=1), np.vstack(frames))


def test_min_chunk_path_tasks_thread_from_two_envs_swim_from_nine():
    path = gym.make_vec(PATH_ID, num_envs=2, threads=2).unwrapped
    swim = gym.make_vec(SWIM_ID, num_envs=2, threads=2).unwrapped
    assert path.min_chunk == 1 and swim.min_chunk == 8
    # Two path robots on two threads (now really parallel) give the one-thread results.
    out = []
    for threads in (1, 2):
        venv = gym.make_vec(PATH_ID, num_envs=2, threads=threads, max_episode_steps=2)
        obs, _ = venv.reset(seed=4)
        rows = [obs]
        for a in _actions(2, venv.single_action_space.shape[0], 3):
            o, r, term, trunc, _ = venv.step(a)
            rows += [o, r, term, trunc]
        out.append(rows)
    for x, y in zip(*out, strict=True):
        np.testing.assert_array_equal(x, y)


def test_sb3_get_attr_env_method_set_attr_reach_the_envs():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import PathFollowingSB3VecEnv, SwimSB3VecEnv

    m = 3
    venv = PathFollowingSB3VecEnv(num_envs=m, threads=1)
    venv.seed(20)
    venv.reset()
    singles = [PathFollowingEnv() for _ in range(m)]
    for i, env in enumerate(singles):
        env.reset(seed=20 + i)
    wps = venv.get_attr("waypoints")
    assert len(wps) == m
    for i, env in enumerate(singles):
        np.testing.assert_array_equal(wps[i], env.waypoints)
    assert not np.array_equal(wps[0], wps[1])  # each env its own path, not the adapter's
    a = _actions(m, venv.action_space.shape[0], 1)[0]
    venv.step(a)
    for i, env in enumerate(singles):
        env.step(a[i])
    poses = venv.env_method("link_poses", indices=[2, 0])
    np.testing.assert_array_equal(poses[0], singles[2].link_poses())
    np.testing.assert_array_equal(poses[1], singles[0].link_poses())
    assert venv.get_attr("body_length", 1) == [pytest.approx(singles[1].body_length)]
    # Shared attributes come from the batch; set_attr keeps values per env.
    assert venv.get_attr("observation_space") == [venv.observation_space] * m
    assert venv.get_attr("render_mode") == [None] * m
    venv.set_attr("label", "first", indices=[0])
    venv.set_attr("label", "rest", indices=[1, 2])
    assert venv.get_attr("label") == ["first", "rest", "rest"]
    with pytest.raises(AttributeError):
        venv.set_attr("waypoints", None)
    with pytest.raises(AttributeError):
        venv.get_attr("no_such_attribute")
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * m

    swim = SwimSB3VecEnv(num_envs=2)
    swim.seed(0)
    swim.reset()
    p = swim.env_method("link_poses")
    assert len(p) == 2 and p[0].shape == (3, 3)
    ref = gym.make(SWIM_ID).unwrapped
    ref.reset(seed=1)
    np.testing.assert_array_equal(p[1], ref.link_poses())
