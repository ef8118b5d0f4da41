"""Gymnasium / SB3 layers of the Swim task: checkers, vector conformance, parity, PPO."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

from flagellum.envs import SWIM_ID, SwimEnv, SwimVectorEnv
from flagellum.envs.swim import INFO_KEYS
from video import assert_records_video


def _rollout_single(env: gym.Env, seed: int, actions: np.ndarray):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    rewards = []
    for a in actions:
        obs, r, term, trunc, _ = env.step(a)
        out.append(obs)
        rewards.append(r)
        assert not term and not trunc
    return np.array(out), np.array(rewards)


def test_registered_ids_make_and_make_vec():
    env = gym.make(SWIM_ID)
    assert isinstance(env.unwrapped, SwimEnv)
    assert env.spec.max_episode_steps == 1000
    venv = gym.make_vec(SWIM_ID, num_envs=3)
    assert isinstance(venv.unwrapped, SwimVectorEnv)
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.num_envs == 3
    env.close()
    venv.close()


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"model": "medium_re"}, {"robot": "six_link"}, {"robot_overrides": {"body.n_links": 5}}],
)
def test_gymnasium_check_env_passes_without_warnings(kwargs):
    env = gym.make(SWIM_ID, render_mode="rgb_array", **kwargs).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env)
    env.close()


def test_sb3_check_env_passes_without_warnings():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = SwimEnv()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_check_env(env, warn=True)


def test_step_types_spaces_and_info():
    env = SwimEnv()
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (9,)
    assert env.observation_space.contains(obs)
    assert set(INFO_KEYS) <= set(info)
    obs2, r, term, trunc, info = env.step(env.action_space.sample())
    assert type(r) is float and type(term) is bool and type(trunc) is bool
    assert obs2 is not obs and not np.shares_memory(obs, obs2)
    assert info["reward_forward"] + info["reward_ctrl"] == pytest.approx(r, rel=1e-12)
    assert info["reward_ctrl"] <= 0.0
    assert info["failure"] == ""


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="control_dt"):
        SwimEnv(control_dt=-0.1)
    with pytest.raises(ValueError, match=r"body\.n_links"):
        SwimEnv(robot_overrides={"body.n_links": 1})
    with pytest.raises(ValueError, match="contrl_dt"):
        SwimEnv(contrl_dt=0.1)
    with pytest.raises(ValueError, match="render_mode"):
        SwimEnv(render_mode="ascii")
    env = SwimEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))


def test_seeding_reproduces_and_differs():
    env = SwimEnv()
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1, 1, size=(30, 2)).astype(np.float32)
    o1, r1 = _rollout_single(env, 5, acts)
    o2, r2 = _rollout_single(env, 5, acts)
    o3, _ = _rollout_single(env, 6, acts)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    assert not np.array_equal(o1, o3)


def test_single_vs_batch_parity_through_python():
    m, steps = 4, 40
    rng = np.random.default_rng(1)
    acts = rng.uniform(-1, 1, size=(steps, m, 2)).astype(np.float32)
    venv = gym.make_vec(SWIM_ID, num_envs=m, threads=2)
    vobs, _ = venv.reset(seed=10)
    traj = [vobs]
    rews = []
    for t in range(steps):
        vobs, r, _term, _trunc, _ = venv.step(acts[t])
        traj.append(vobs)
        rews.append(r)
    traj, rews = np.array(traj), np.array(rews)
    for i in range(m):
        o, r = _rollout_single(SwimEnv(), 10 + i, acts[:, i])
        np.testing.assert_array_equal(traj[:, i], o)
        np.testing.assert_array_equal(rews[:, i], r)


def test_vector_spaces_and_infos():
    venv = gym.make_vec(SWIM_ID, num_envs=5)
    obs, infos = venv.reset(seed=0)
    assert venv.observation_space.shape == (5, 9)
    assert venv.action_space.shape == (5, 2)
    assert venv.single_observation_space.shape == (9,)
    assert obs.dtype == np.float32 and venv.observation_space.contains(obs)
    obs, rew, term, trunc, infos = venv.step(venv.action_space.sample())
    assert rew.shape == (5,) and rew.dtype == np.float64
    assert term.dtype == np.bool_ and trunc.dtype == np.bool_
    for key in INFO_KEYS:
        assert infos[key].shape == (5,)
        assert infos[f"_{key}"].all()
    np.testing.assert_allclose(infos["reward_forward"] + infos["reward_ctrl"], rew, rtol=1e-12)


def test_vector_next_step_autoreset_and_time_limit():
    venv = gym.make_vec(SWIM_ID, num_envs=3, max_episode_steps=6)
    obs, _ = venv.reset(seed=3)
    acts = np.full((3, 2), 0.5, dtype=np.float32)
    for t in range(1, 7):
        obs, rew, term, trunc, infos = venv.step(acts)
        assert trunc.all() == (t == 6) and not term.any()
        np.testing.assert_array_equal(infos["elapsed_steps"], t)
    final = obs.copy()
    # The next step resets: action ignored, reward 0, flags false, a new start.
    obs, rew, term, trunc, infos = venv.step(acts)
    assert not term.any() and not trunc.any()
    np.testing.assert_array_equal(rew, 0.0)
    np.testing.assert_array_equal(infos["elapsed_steps"], 0)
    assert not np.array_equal(obs, final)
    # A reset episode starts like a single env continuing its random stream.
    single = SwimEnv()
    single.reset(seed=3)
    for _ in range(6):
        single.step(acts[0])
    o, _ = single.reset()
    np.testing.assert_array_equal(obs[0], o)


def test_vector_same_step_autoreset():
    venv = gym.make_vec(
        SWIM_ID, num_envs=2, max_episode_steps=4, autoreset_mode=AutoresetMode.SAME_STEP
    )
    assert venv.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    venv.reset(seed=0)
    acts = np.zeros((2, 2), dtype=np.float32)
    acts[:, 0] = 1.0
    for _ in range(3):
        _, _, _, trunc, infos = venv.step(acts)
        assert "final_obs" not in infos and not trunc.any()
    obs, rew, _term, trunc, infos = venv.step(acts)
    assert trunc.all()
    assert infos["_final_obs"].all()
    assert infos["final_info"]["elapsed_steps"].tolist() == [4, 4]
    np.testing.assert_array_equal(infos["elapsed_steps"], 0)
    # The reward is the final step's; the returned obs the new episode's.
    np.testing.assert_allclose(
        rew, infos["final_info"]["reward_forward"] + infos["final_info"]["reward_ctrl"]
    )
    for i in range(2):
        assert not np.array_equal(infos["final_obs"][i], obs[i])
        assert abs(float(obs[i][2])) <= 0.1 + 1e-6  # a fresh start: joint angle within the noise


def test_observations_stay_in_bounds_over_long_random_rollouts():
    venv = gym.make_vec(SWIM_ID, num_envs=64, max_episode_steps=500)
    space = venv.single_observation_space
    venv.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(600):
        acts = np.sign(rng.uniform(-1, 1, size=(64, 2))).astype(np.float32)
        obs, rew, term, _trunc, infos = venv.step(acts)
        assert np.isfinite(obs).all() and np.isfinite(rew).all()
        assert (obs >= space.low).all() and (obs <= space.high).all()
        assert not infos["obs_clipped"].any() and not term.any()


def test_rgb_array_render_and_record_video(tmp_path):
    env = gym.make(SWIM_ID, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    # The head is drawn red, the tail blue.
    assert ((frame[..., 0] > 180) & (frame[..., 2] < 80)).any()
    assert ((frame[..., 2] > 180) & (frame[..., 0] < 80)).any()
    assert_records_video(env, tmp_path / "videos", 10)


def _head_and_axis_in_frame(env: SwimEnv, size: int) -> tuple[np.ndarray, float]:
    """Where the frame must show the head's centre (col, row) and the x axis (row).

    From the camera render.py documents, not from its code: the view is centred on the
    mean link position and spans 2.5 body lengths (purcell: 3 x 0.1 m) over ``size`` px.
    """
    poses = env.link_poses()
    m_per_px = 2.5 * 0.3 / size
    centre = poses[:, 1:3].mean(axis=0)
    mid = (size - 1) / 2
    _, hx, hy = poses[-1]
    head = np.array([mid + (hx - centre[0]) / m_per_px, mid - (hy - centre[1]) / m_per_px])
    return head, mid + centre[1] / m_per_px


def test_rgb_array_frames_follow_the_motion():
    from flagellum.envs.render import AXIS, HEAD

    size = 200
    env = SwimEnv(render_mode="rgb_array", width=size, height=size)
    env.reset(seed=0)
    seen = []
    for _ in range(3):
        frame = env.render()
        head, axis_row = _head_and_axis_in_frame(env, size)
        rows, cols = np.nonzero((frame == HEAD).all(axis=-1))
        # The head capsule (26.7 x 6.7 px) is centred on the head link's centre; the
        # black joint dot on its rear end shifts the red pixels' centroid < 1 px.
        np.testing.assert_allclose([cols.mean(), rows.mean()], head, atol=1.5)
        # The fixed x axis (world y = 0) is the 2 px band of rows around axis_row.
        axis_rows = np.nonzero((frame[:, 0] == AXIS).all(axis=-1))[0]
        assert axis_rows.size and np.abs(axis_rows - axis_row).max() <= 1.0
        seen.append(head)
        for _ in range(25):
            env.step(np.array([1.0, -1.0], dtype=np.float32))
    # The stroke moved the head across the frame between the checks.
    assert np.abs(np.diff(seen, axis=0)).max() > 3.0


def test_human_render_shows_the_rgb_frames_headless():
    # Optional: matplotlib is the `plot`/`envs` extra (only the human window and plots use it).
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    human = SwimEnv(render_mode="human", width=64, height=48)
    rgb = SwimEnv(render_mode="rgb_array", width=64, height=48)
    act = np.array([0.8, -0.3], dtype=np.float32)
    human.reset(seed=5)
    rgb.reset(seed=5)
    for _ in range(3):
        human.step(act)
        rgb.step(act)
    # The window shows exactly the frame rgb_array returns for the same state.
    viewer = human._viewer
    assert viewer is not None
    shown = np.asarray(viewer._im.get_array())
    np.testing.assert_array_equal(shown, rgb.render())
    number = viewer._fig.number
    assert plt.fignum_exists(number)
    human.close()
    assert not plt.fignum_exists(number) and human._viewer is None


def test_sb3_vecenv_adapter_terminal_observation():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import SwimSB3VecEnv

    venv = SwimSB3VecEnv(num_envs=3, max_episode_steps=5)
    venv.seed(7)
    obs = venv.reset()
    assert obs.shape == (3, 9) and obs.dtype == np.float32
    acts = np.full((3, 2), -0.7, dtype=np.float32)
    for t in range(1, 6):
        obs, rew, dones, infos = venv.step(acts)
        assert rew.dtype == np.float32 and dones.dtype == np.bool_
        assert dones.all() == (t == 5)
    for i, info in enumerate(infos):
        assert info["TimeLimit.truncated"] is True
        term = info["terminal_observation"]
        assert term.shape == (9,) and not np.array_equal(term, obs[i])
    # Same seeds -> same first observations as single envs seeded 7 + i.
    venv.seed(7)
    obs = venv.reset()
    for i in range(3):
        o, _ = SwimEnv().reset(seed=7 + i)
        np.testing.assert_array_equal(obs[i], o)


@pytest.mark.torch
def test_short_ppo_run_through_sb3_adapter():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    from flagellum.envs.sb3 import SwimSB3VecEnv

    venv = VecMonitor(SwimSB3VecEnv(num_envs=4, max_episode_steps=50, threads=1))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=512)
    eps = list(model.ep_info_buffer)
    # 4 envs x 512/4 = 128 steps each -> 2 full 50-step episodes per env.
    assert len(eps) == 8
    assert all(e["l"] == 50 for e in eps)
    assert all(np.isfinite(e["r"]) for e in eps)
    obs = venv.reset()
    action, _ = model.predict(obs, deterministic=True)
    assert action.shape == (4, 2)


def test_bench_command_measures_every_case(capsys):
    import json

    from flagellum.cli import main

    code = main(
        [
            "bench",
            "--batch",
            "1,4",
            "--threads",
            "1,2",
            "--seconds",
            "0.02",
            "--no-mujoco",
            "--path-batch",
            "2",
            "--json",
        ]
    )
    assert code == 0
    rows = json.loads(capsys.readouterr().out)
    # single env + 2 batch sizes x 2 thread counts + the Rust batch alone x 2 thread counts,
    # then both path tasks in 4 action modes with ideal actuation and the 3 that take motors
    # with motor actuation: single + the path batch of 2 x 2 threads
    assert len(rows) == 1 + 4 + 2 + 2 * (4 + 3) * (1 + 2)
    assert all(r["steps_per_s"] > 0 for r in rows)
    assert [(r["batch"], r["threads"]) for r in rows[1:5]] == [(1, 1), (4, 1), (1, 2), (4, 2)]
    path = rows[7:]
    assert [(r["batch"], r["threads"]) for r in path[:3]] == [(1, None), (2, 1), (2, 2)]
    modes = ["waveform", "heading", "joint", "torque", "waveform", "heading", "joint"]
    motor = [False] * 4 + [True] * 3
    cases = [r["case"] for r in path[::3]]
    for task, chunk in (("PathFollowing", cases[:7]), ("VesselNavigation", cases[7:])):
        assert [c.split()[0].startswith(task) and c.split()[1].rstrip(",") for c in chunk] == modes
        assert ["motor actuation" in c for c in chunk] == motor
    assert main(["bench", "--seconds", "-1"]) == 2


@pytest.mark.torch
def test_short_sac_run_through_sb3_adapter():
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import SAC

    from flagellum.envs.sb3 import SwimSB3VecEnv

    venv = SwimSB3VecEnv(num_envs=2, max_episode_steps=25, threads=1)
    model = SAC("MlpPolicy", venv, learning_starts=80, batch_size=32, seed=0, device="cpu")
    model.learn(total_timesteps=100)
    buf = model.replay_buffer
    assert model.num_timesteps == 100 and buf.size() == 50
    # 2 envs x 50 steps: two 25-step episodes each, stored as time-outs (SB3 reads
    # TimeLimit.truncated), so they do not cut the bootstrapped value.
    dones = buf.dones[:50].astype(bool)
    assert dones.sum() == 4
    assert (buf.timeouts[:50][dones] == 1.0).all()
    np.testing.assert_array_equal(np.flatnonzero(dones[:, 0]), [24, 49])


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_native_batch_matches_gymnasiums_sync_vector_env(mode):
    # Gymnasium's own SyncVectorEnv over single envs is the reference for the autoreset
    # semantics: same seeds and actions must give the same arrays across episode ends.
    m, steps = 3, 30
    kw = {"num_envs": m, "max_episode_steps": 7}
    sync = gym.make_vec(
        SWIM_ID, vectorization_mode="sync", vector_kwargs={"autoreset_mode": mode}, **kw
    )
    native = gym.make_vec(SWIM_ID, autoreset_mode=mode, threads=2, **kw)
    o_s, _ = sync.reset(seed=21)
    o_n, _ = native.reset(seed=21)
    np.testing.assert_array_equal(o_s, o_n)
    rng = np.random.default_rng(4)
    ends = 0
    for _ in range(steps):
        a = rng.uniform(-1, 1, size=(m, 2)).astype(np.float32)
        out_s = sync.step(a)
        out_n = native.step(a)
        for x, y in zip(out_s[:4], out_n[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        inf_s, inf_n = out_s[4], out_n[4]
        np.testing.assert_array_equal(inf_s["x_position"], inf_n["x_position"])
        np.testing.assert_array_equal(inf_s["elapsed_steps"], inf_n["elapsed_steps"])
        if "final_obs" in inf_s:
            ends += 1
            np.testing.assert_array_equal(inf_s["_final_obs"], inf_n["_final_obs"])
            for i in np.flatnonzero(inf_s["_final_obs"]):
                np.testing.assert_array_equal(inf_s["final_obs"][i], inf_n["final_obs"][i])
        else:
            assert "final_obs" not in inf_n
        ends += int(out_s[3].any())
    assert ends >= 3
    sync.close()
    native.close()
