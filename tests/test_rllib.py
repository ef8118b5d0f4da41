"""Ray RLlib (new API stack) on the native batch: the env runner builds our vector env
through the vector entry point and its episodes are exactly the single envs' (NEXT_STEP
autoreset is what it assumes); PPO trains on a real two-node Ray cluster started with
``ray start`` (scripts/ray_local_cluster.sh, loopback only), and a Ray Tune sweep over
seeds runs there. Needs ray[rllib] (``make test-rllib`` builds .venv-rllib and runs these
in a network namespace with only loopback up)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

# Optional: Ray RLlib has its own venv (make test-rllib, .venv-rllib: Ray pins its own
# gymnasium); in the main .venv this module skips.
pytest.importorskip("ray.rllib")

from gymnasium.vector import AutoresetMode

from flagellum.envs import PATH_ID, PathFollowingEnv, PathFollowingVectorEnv
from flagellum.rllib import config_seed, deterministic_success, episode_metrics, ppo_config

pytestmark = [
    pytest.mark.rllib,
    # Ray and torch warn about their own deprecations at import and build time.
    pytest.mark.filterwarnings("ignore::DeprecationWarning"),
    pytest.mark.filterwarnings("ignore::FutureWarning"),
    pytest.mark.filterwarnings("ignore::UserWarning"),
]

ROOT = Path(__file__).resolve().parents[1]


def test_env_runner_episodes_are_the_single_envs_episodes():
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    m, limit, seed = 3, 3, 7
    config = ppo_config(
        PATH_ID,
        env_config={"max_episode_steps": limit},
        env_runners=0,
        envs_per_runner=m,
        seed=seed,
    )
    runner = SingleAgentEnvRunner(config=config)
    venv = runner.env.unwrapped
    assert isinstance(venv, PathFollowingVectorEnv)  # the vector entry point, not SyncVectorEnv
    assert venv.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert venv.seed_stride == m
    # Three episodes per env; the autoreset steps are not timesteps.
    episodes = runner.sample(num_timesteps=3 * m * limit, random_actions=True)
    done = [ep for ep in episodes if ep.is_done]
    assert len(done) == 3 * m
    # Env i of the local runner (worker 0) starts from config_seed * m + i, then continues
    # its stream: replaying each episode's actions on single envs seeded so gives the same
    # observations, rewards and flags, bit for bit. A same-step assumption would have
    # recorded the reset observation with a zero reward as a step of the old episode.
    singles = [PathFollowingEnv(max_episode_steps=limit) for _ in range(m)]
    firsts = [env.reset(seed=config_seed(seed, 0) * m + i)[0] for i, env in enumerate(singles)]
    matched = 0
    pending = list(done)
    for _ in range(3):
        for i, env in enumerate(singles):
            ep = next(e for e in pending if np.array_equal(e.get_observations(0), firsts[i]))
            pending.remove(ep)
            assert len(ep) == limit and ep.is_truncated and not ep.is_terminated
            infos = ep.get_infos()
            assert [int(x["elapsed_steps"]) for x in infos] == list(range(limit + 1))
            for t, a in enumerate(ep.get_actions()):
                obs, reward, term, trunc, _ = env.step(a)
                np.testing.assert_array_equal(ep.get_observations(t + 1), obs)
                assert ep.get_rewards(t) == reward
            assert trunc and not term
            firsts[i] = env.reset()[0]
            matched += 1
    assert matched == 3 * m and not pending
    runner.stop()


def test_deterministic_success_is_the_single_envs_success_of_the_policy_mean():
    """The RLlib time-to-solve's evaluation (one native batch, the Gaussian's mean) against
    the same policy stepped on single envs one seed at a time; then its early rejection:
    with a target allowing one failure, two failed first episodes end it at 2 episodes."""
    import ray
    import torch

    # Short paths and a 10 s limit: an untrained policy finishes some episodes, not all.
    kw = {
        "max_episode_steps": 20,
        "path": {"n_segments": 2, "min_length": 0.075, "max_length": 0.25},
    }
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        algo = ppo_config(
            PATH_ID, env_config=kw, env_runners=0, envs_per_runner=2, seed=3
        ).build_algo()
        module = algo.get_module()
        wins = []
        for s in range(9000, 9008):
            env = PathFollowingEnv(**kw)
            obs, _ = env.reset(seed=s)
            while True:
                with torch.no_grad():
                    out = module.forward_inference({"obs": torch.from_numpy(obs[None])})
                a = out["action_dist_inputs"].numpy()[0, : env.action_space.shape[0]]
                obs, _, term, trunc, info = env.step(a.astype(np.float32))
                if term or trunc:
                    wins.append(bool(info["success"]))
                    break
        assert 0 < sum(wins) < len(wins), wins  # a mixed outcome, or the test proves nothing
        assert deterministic_success(algo, PATH_ID, kw, 8, 9000) == (sum(wins) / 8, 8)
        # Rejection: find two failures in a row and start there (target 0.8 of 5 allows one).
        k = next(i for i in range(7) if not wins[i] and not wins[i + 1])
        assert deterministic_success(algo, PATH_ID, kw, 5, 9000 + k, target=0.8) == (0.0, 2)
        algo.stop()
    finally:
        ray.shutdown()


def test_episode_metrics_are_the_baselines():
    infos = [
        {"time": 0.0, "success": False, "waypoints_reached": 0, "cross_track": 0.3,
         "dissipated_power": 9.0},
        {"time": 0.5, "success": False, "waypoints_reached": 1, "cross_track": -0.2,
         "dissipated_power": 2.0},
        {"time": 1.0, "success": True, "waypoints_reached": 2, "cross_track": 0.1,
         "dissipated_power": 4.0},
    ]  # fmt: skip
    out = episode_metrics(infos)
    assert out == pytest.approx(
        {
            "success": 1.0,
            "waypoints_reached": 2.0,
            "mean_abs_cross_track": 0.15,
            "episode_time": 1.0,
            "dissipated_energy": 3.0,
        }
    )
    # With the env's integrated `energy` per decision (every real info has it), its sum: the
    # benchmark's definition, not the power sampled once a decision.
    exact = [dict(i, energy=e) for i, e in zip(infos, (0.0, 1.25, 1.5), strict=True)]
    assert episode_metrics(exact)["dissipated_energy"] == pytest.approx(2.75)


def _cluster(tmp_path: Path, *commands: list[str]) -> subprocess.CompletedProcess:
    """Runs ``commands`` one after the other as drivers of a 2-node local Ray cluster."""
    bin_dir = Path(sys.executable).parent
    script = " && ".join(" ".join(f"'{a}'" for a in c) for c in commands)
    env = dict(os.environ, RAY=str(bin_dir / "ray"))
    return subprocess.run(
        ["bash", str(ROOT / "scripts" / "ray_local_cluster.sh"), "2", "1", "bash", "-c", script],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=540,
    )


def test_ppo_and_a_tune_sweep_on_a_two_node_cluster(tmp_path):
    py = sys.executable
    common = ["--envs-per-runner", "2", "--iterations", "2", "--fragment", "16"]
    train = [py, "-m", "flagellum.rllib", "train", "--env", "vessel", "--env-runners", "2",
             "--env-config", '{"max_episode_steps": 12}', "--out", "train", *common]  # fmt: skip
    tune = [py, "-m", "flagellum.rllib", "tune", "--env", "path", "--env-runners", "0",
            "--seeds", "0,1", "--env-config", '{"max_episode_steps": 12}', "--out",
            str(tmp_path / "tune"), *common]  # fmt: skip
    out = _cluster(tmp_path, train, tune)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-5000:]

    run = json.loads((tmp_path / "train" / "results.json").read_text())
    assert run["cluster"]["nodes"] == 2 and run["cluster"]["node_ips"] == ["127.0.0.1"]
    assert len(run["runner_nodes"]) == 2 and len(set(run["runner_nodes"])) == 2  # one per node
    hist = run["history"]
    assert [h["iteration"] for h in hist] == [1, 2]
    # 2 runners x 2 robots x 16 decisions per iteration.
    assert [h["env_steps"] for h in hist] == [64, 128]
    last = hist[-1]
    assert last["episodes"] >= 4  # every robot ended an episode (12 decisions each)
    assert 0 < last["episode_len_mean"] <= 12
    assert 0.0 <= last["success"] <= 1.0
    assert 0 < last["episode_time"] <= 12 * 0.5 + 1e-9
    assert last["dissipated_energy"] > 0 and last["mean_abs_cross_track"] >= 0

    sweep = json.loads((tmp_path / "tune" / "results.json").read_text())
    trials = sweep["trials"]
    assert sorted(t["seed"] for t in trials) == [0, 1]
    assert all(t["error"] is None for t in trials)
    assert all(t["iteration"] == 2 and t["env_steps"] == 64 for t in trials)
    # Different seeds, different robots' paths and policies: different returns.
    assert trials[0]["episode_return_mean"] != trials[1]["episode_return_mean"]
