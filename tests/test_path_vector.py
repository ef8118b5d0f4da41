"""The native PathFollowing batch: Gymnasium vector env (parity with single envs through
Gymnasium's SyncVectorEnv in both autoreset modes and on 1 and 2 threads, autoreset
semantics, time limit, registry) and the Stable-Baselines3 adapter (terminal observations,
time-out flags, a short PPO run). One PathFollowing decision costs milliseconds, so the
batches are small and the episodes a few decisions long."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from flagellum.envs import PATH_ID, PathFollowingEnv, PathFollowingVectorEnv

# The action and observation sizes are the env's (they depend on the robot and mode).
_SPACES = PathFollowingEnv()
A = _SPACES.action_space.shape[0]


def _acts(values, m: int) -> np.ndarray:
    """M rows of the action that starts with ``values`` (the rest zero)."""
    row = np.zeros(A, dtype=np.float32)
    row[: len(values)] = values
    return np.tile(row, (m, 1))


def _single_rollout(seed: int, actions: np.ndarray, max_steps: int):
    """One PathFollowingEnv (native time limit) seeded ``seed``, reset on its own after
    every episode end: per step (obs, reward, terminated, truncated, info), and the first
    observation after each reset."""
    env = PathFollowingEnv(max_episode_steps=max_steps)
    obs, _ = env.reset(seed=seed)
    steps, resets = [], []
    for a in actions:
        out = env.step(a)
        steps.append(out)
        if out[2] or out[3]:
            resets.append(env.reset()[0])
    return obs, steps, resets


def _assert_infos_equal(ref: dict, got: dict, rows: np.ndarray) -> None:
    """Same keys, value types and values (bit for bit) on ``rows``."""
    keys = [k for k in ref if not k.startswith("_") and k not in ("final_obs", "final_info")]
    assert keys, "no info keys"
    for key in keys:
        assert key in got, key
        r, g = np.asarray(ref[key])[rows], np.asarray(got[key])[rows]
        assert r.dtype.kind == g.dtype.kind, (key, r.dtype, g.dtype)
        np.testing.assert_array_equal(r, g, err_msg=key)
        assert np.asarray(got[f"_{key}"])[rows].all()


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_batch_equals_single_envs_step_for_step_on_1_and_2_threads(mode):
    # Gymnasium's SyncVectorEnv over single PathFollowingEnvs is the reference. 16 envs:
    # on 2 threads the batch really splits in two parallel chunks (of >= 8 envs).
    m, steps, limit = 16, 5, 2
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, size=(steps, m, A)).astype(np.float32)
    sync = gym.make_vec(
        PATH_ID,
        num_envs=m,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": mode},
        max_episode_steps=limit,
    )
    ref = [sync.reset(seed=11)] + [sync.step(a) for a in actions]
    sync.close()
    for threads in (1, 2):
        venv = gym.make_vec(
            PATH_ID, num_envs=m, autoreset_mode=mode, threads=threads, max_episode_steps=limit
        )
        assert isinstance(venv, PathFollowingVectorEnv)
        obs, info = venv.reset(seed=11)
        np.testing.assert_array_equal(obs, ref[0][0])
        _assert_infos_equal(ref[0][1], info, np.arange(m))
        ends = 0
        for a, out_s in zip(actions, ref[1:], strict=True):
            out_n = venv.step(a)
            for x, y in zip(out_s[:4], out_n[:4], strict=True):
                assert x.dtype == y.dtype
                np.testing.assert_array_equal(x, y)
            inf_s, inf_n = out_s[4], out_n[4]
            _assert_infos_equal(inf_s, inf_n, np.arange(m))
            if "final_obs" in inf_s:
                mask = inf_s["_final_obs"]
                ends += int(mask.sum())
                np.testing.assert_array_equal(mask, inf_n["_final_obs"])
                np.testing.assert_array_equal(mask, inf_n["_final_info"])
                for i in np.flatnonzero(mask):
                    np.testing.assert_array_equal(inf_s["final_obs"][i], inf_n["final_obs"][i])
                _assert_infos_equal(inf_s["final_info"], inf_n["final_info"], mask)
            else:
                assert "final_obs" not in inf_n
                ends += int(out_n[3].sum())
        assert ends == 2 * m, (threads, ends)  # every env ends 2 episodes in 5 steps
        venv.close()


def test_make_vec_gives_the_native_batch_with_the_registered_limit():
    venv = gym.make_vec(PATH_ID, num_envs=3)
    assert type(venv) is PathFollowingVectorEnv
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    single = _SPACES
    assert venv.single_observation_space == single.observation_space
    assert venv.single_action_space == single.action_space
    assert venv.observation_space.shape == (3, *single.observation_space.shape)
    assert venv.action_space.shape == (3, *single.action_space.shape)
    assert gym.spec(PATH_ID).max_episode_steps == 600
    # Seeds s + i: env i follows the path of a single env seeded s + i; paths differ.
    venv.reset(seed=4)
    for i in range(3):
        single.reset(seed=4 + i)
        np.testing.assert_array_equal(venv.waypoints(i), single.waypoints)
    assert not np.array_equal(venv.waypoints(0), venv.waypoints(1))
    assert venv.body_length == pytest.approx(0.7)
    with pytest.raises(IndexError):
        venv.waypoints(3)
    venv.close()


def test_next_step_autoreset_and_time_limit():
    seed, limit = 2, 3
    acts = _acts([0.2, -0.4], 2)
    _, ref, resets = _single_rollout(seed, acts[:1].repeat(limit, 0), limit)
    venv = PathFollowingVectorEnv(num_envs=2, max_episode_steps=limit, threads=1)
    obs, info = venv.reset(seed=seed)
    assert (info["elapsed_steps"] == 0).all()
    for t in range(1, limit + 1):
        obs, rew, term, trunc, info = venv.step(acts)
        # The time limit truncates exactly at `limit` decisions, in Rust.
        assert not term.any() and trunc.all() == (t == limit) and not (t < limit and trunc.any())
        assert (info["elapsed_steps"] == t).all()
        np.testing.assert_array_equal(obs[0], ref[t - 1][0])
        assert rew[0] == ref[t - 1][1]
    final = obs.copy()
    # The step after the end ignores the action: a fresh episode, reward 0, no flags.
    obs, rew, term, trunc, info = venv.step(-acts)
    assert (rew == 0).all() and not term.any() and not trunc.any()
    assert (info["elapsed_steps"] == 0).all() and (info["waypoint"] == 1).all()
    np.testing.assert_array_equal(obs[0], resets[0])
    assert not np.array_equal(obs[0], final[0])
    venv.close()


def test_same_step_autoreset_reports_final_obs_and_info():
    seed, limit = 5, 2
    a = _acts([-0.3, 0.5], 1)
    _, ref, resets = _single_rollout(seed, a.repeat(limit, 0), limit)
    venv = PathFollowingVectorEnv(
        num_envs=1, max_episode_steps=limit, autoreset_mode=AutoresetMode.SAME_STEP, threads=1
    )
    venv.reset(seed=seed)
    obs, rew, term, trunc, info = venv.step(a)
    assert "final_obs" not in info and not trunc[0]
    obs, rew, term, trunc, info = venv.step(a)
    assert trunc[0] and not term[0] and rew[0] == ref[-1][1]
    assert info["_final_obs"][0] and info["_final_info"][0]
    np.testing.assert_array_equal(info["final_obs"][0], ref[-1][0])
    assert info["final_info"]["elapsed_steps"][0] == limit
    assert info["final_info"]["x_position"][0] == ref[-1][4]["x_position"]
    # The returned observation already starts the next episode.
    np.testing.assert_array_equal(obs[0], resets[0])
    assert info["elapsed_steps"][0] == 0


def test_copy_flag_and_bad_arguments():
    venv = PathFollowingVectorEnv(num_envs=2, threads=1, copy=False, max_episode_steps=5)
    o1, _ = venv.reset(seed=0)
    o2, *_ = venv.step(_acts([], 2))
    assert o1 is o2  # the native buffer, overwritten in place
    venv = PathFollowingVectorEnv(num_envs=2, threads=1, max_episode_steps=5)
    o1, _ = venv.reset(seed=0)
    o2, *_ = venv.step(_acts([], 2))
    assert not np.shares_memory(o1, o2)
    with pytest.raises(RuntimeError, match="reset"):
        PathFollowingVectorEnv(num_envs=1).step(_acts([], 1))
    with pytest.raises(ValueError, match="not finite"):
        venv.step(_acts([np.nan], 2))
    with pytest.raises(ValueError, match="cooridor"):
        PathFollowingVectorEnv(cooridor=1.0)
    with pytest.raises(ValueError, match="corridor"):
        PathFollowingVectorEnv(corridor=-1.0)
    with pytest.raises(ValueError, match="num_envs"):
        PathFollowingVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="autoreset_mode"):
        PathFollowingVectorEnv(autoreset_mode=AutoresetMode.DISABLED)
    with pytest.raises(ValueError, match="render_mode"):
        PathFollowingVectorEnv(render_mode="human")


def test_sb3_adapter_terminal_observation_and_time_limit_flag():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import PathFollowingSB3VecEnv

    limit = 3
    a = _acts([0.5, 0.1], 1)
    venv = PathFollowingSB3VecEnv(num_envs=2, max_episode_steps=limit, threads=1)
    venv.seed(9)
    obs = venv.reset()
    assert obs.shape == (2, *venv.observation_space.shape) and obs.dtype == np.float32
    assert venv.reset_infos[1]["elapsed_steps"] == 0
    for t in range(1, limit + 1):
        obs, rew, dones, infos = venv.step(a.repeat(2, 0))
        assert rew.dtype == np.float32 and dones.dtype == np.bool_
        assert dones.all() == (t == limit) and dones.any() == (t == limit)
    for i, info in enumerate(infos):
        _, ref, resets = _single_rollout(9 + i, a.repeat(limit, 0), limit)
        assert info["TimeLimit.truncated"] is True
        np.testing.assert_array_equal(info["terminal_observation"], ref[-1][0])
        rest = {
            k: v
            for k, v in info.items()
            if k not in ("terminal_observation", "TimeLimit.truncated")
        }
        assert rest == ref[-1][4] and rest["elapsed_steps"] == limit
        np.testing.assert_array_equal(obs[i], resets[0])
    # A termination (leaving a 1 mm corridor at once) is not a time-out.
    venv = PathFollowingSB3VecEnv(num_envs=2, max_episode_steps=limit, threads=1, corridor=1e-3)
    venv.seed(0)
    venv.reset()
    _, _, dones, infos = venv.step(a.repeat(2, 0))
    assert dones.all()
    for info in infos:
        assert info["TimeLimit.truncated"] is False and info["reward_corridor"] == -10.0
        assert info["terminal_observation"].shape == venv.observation_space.shape


@pytest.mark.torch
def test_sb3_adapter_final_infos_equal_the_full_ones_where_episodes_end():
    # infos="final" (what training uses) builds only finished envs' dicts: on the same
    # seeds and actions they equal "all" mode's, and every other env gets an empty dict.
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import PathFollowingSB3VecEnv

    acts = np.random.default_rng(3).uniform(-1, 1, (7, 3, A)).astype(np.float32)
    runs = {}
    for mode in ("all", "final"):
        venv = PathFollowingSB3VecEnv(num_envs=3, max_episode_steps=3, threads=2, infos=mode)
        venv.seed(11)
        venv.reset()
        runs[mode] = [venv.step(a) for a in acts]
        runs[mode + "_reset_infos"] = [dict(i) for i in venv.reset_infos]
    ended = 0
    for (o1, r1, d1, i1), (o2, r2, d2, i2) in zip(runs["all"], runs["final"], strict=True):
        np.testing.assert_array_equal(o1, o2)
        np.testing.assert_array_equal(r1, r2)
        np.testing.assert_array_equal(d1, d2)
        for k in range(3):
            if d1[k]:
                ended += 1
                assert i2[k].keys() == i1[k].keys()
                np.testing.assert_array_equal(
                    i2[k]["terminal_observation"], i1[k]["terminal_observation"]
                )
                assert {x: v for x, v in i2[k].items() if x != "terminal_observation"} == {
                    x: v for x, v in i1[k].items() if x != "terminal_observation"
                }
            else:
                assert i2[k] == {} and "x_position" in i1[k]
    assert ended == 6  # every env ended twice (3-decision limit, 7 steps)
    assert runs["all_reset_infos"] == runs["final_reset_infos"]
    with pytest.raises(ValueError, match="`infos`"):
        PathFollowingSB3VecEnv(num_envs=1, infos="some")


def test_two_ppo_iterations_through_the_sb3_adapter():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from flagellum.envs.sb3 import PathFollowingSB3VecEnv

    venv = VecMonitor(PathFollowingSB3VecEnv(num_envs=2, max_episode_steps=4, threads=2))
    model = PPO("MlpPolicy", venv, n_steps=8, batch_size=16, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=32)
    assert model.num_timesteps == 32
    eps = list(model.ep_info_buffer)
    # 2 envs x 16 steps = four 4-decision episodes each (none can leave the 0.5 m corridor
    # or reach a waypoint 0.5 m away in 2 s).
    assert len(eps) == 8
    assert all(e["l"] == 4 for e in eps)
    assert all(np.isfinite(e["r"]) and abs(e["r"]) < 1.0 for e in eps)
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (2, A)


@pytest.mark.parametrize("mode", ["joint", "torque", "heading"])
def test_vessel_batch_equals_single_envs_in_every_action_mode(mode):
    # VesselNavigation through make_vec (native) against SyncVectorEnv over single envs,
    # on 2 threads, in the modes whose action sizes differ from the waveform mode's.
    from flagellum.envs import VESSEL_ID, VesselNavigationVectorEnv

    m, steps = 9, 3
    kw = {"action_mode": mode, "control_dt": 0.1, "max_episode_steps": 2}
    sync = gym.make_vec(VESSEL_ID, num_envs=m, vectorization_mode="sync", **kw)
    venv = gym.make_vec(VESSEL_ID, num_envs=m, threads=2, **kw)
    assert isinstance(venv, VesselNavigationVectorEnv)
    assert venv.single_observation_space == sync.single_observation_space
    assert venv.single_action_space == sync.single_action_space
    rng = np.random.default_rng(5)
    actions = rng.uniform(-1, 1, size=(steps, *venv.action_space.shape)).astype(np.float32)
    o_s, i_s = sync.reset(seed=2)
    o_n, i_n = venv.reset(seed=2)
    np.testing.assert_array_equal(o_s, o_n)
    _assert_infos_equal(i_s, i_n, np.arange(m))
    for a in actions:
        ref, got = sync.step(a), venv.step(a)
        for r, g in zip(ref[:4], got[:4], strict=True):
            np.testing.assert_array_equal(r, g)
        _assert_infos_equal(ref[4], got[4], np.arange(m))
    sync.close()
    venv.close()


def test_vessel_sb3_adapter_reports_episode_ends():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import VesselNavigationSB3VecEnv

    venv = VesselNavigationSB3VecEnv(num_envs=3, max_episode_steps=2, threads=2)
    obs = venv.reset()
    assert obs.shape == (3, 31)
    for _ in range(2):
        obs, rew, dones, infos = venv.step(np.zeros((3, 2), dtype=np.float32))
    assert dones.all() and rew.dtype == np.float32
    assert all(i["TimeLimit.truncated"] and i["terminal_observation"].shape == (31,) for i in infos)
    venv.close()
