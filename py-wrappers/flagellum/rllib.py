"""Ray RLlib (new API stack) on the native batch: PPO on the path tasks, on one machine or a
cluster, and a Ray Tune sweep over training seeds and hyperparameters.

Every env runner builds its environments with ``gymnasium.make_vec(..., vectorization_mode=
VECTOR_ENTRY_POINT)``, i.e. one :class:`flagellum.envs.PathFollowingVectorEnv` per runner
(all its robots step in one Rust call); its ``AutoresetMode.NEXT_STEP`` is the mode RLlib's
``SingleAgentEnvRunner`` assumes. The episode metrics of the LOS baseline
(``flagellum baseline``: success, waypoints reached, mean |cross-track|, time, dissipated
energy) are logged for every finished episode by :class:`PathTaskMetrics`.

Needs ``ray[rllib]`` and torch; Ray pins its own gymnasium (``make rllib-venv`` builds
``.venv-rllib`` with them). Command line (the driver; ``--address`` joins a running cluster,
see ``scripts/ray_local_cluster.sh`` and the README's "More than one machine")::

    python -m flagellum.rllib train --env flagellum/VesselNavigation-v1 --address auto \\
        --env-runners 2 --envs-per-runner 8 --iterations 20 --out runs/rllib_vessel
    python -m flagellum.rllib tune --env flagellum/VesselNavigation-v1 --address auto \\
        --seeds 0,1 --lr 1e-4,3e-4 --iterations 10 --out runs/rllib_tune

Both print one JSON line per iteration (or trial) and write ``results.json`` to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from .names import PATH_TASK_BY_SHORT_NAME as TASKS  # the tasks this module trains on
from .names import current_id

#: LOS-baseline episode metrics, logged as ``env_runners/<name>`` means.
EPISODE_METRICS = (
    "success",
    "waypoints_reached",
    "mean_abs_cross_track",
    "episode_time",
    "dissipated_energy",
)


def episode_metrics(infos: Sequence[Mapping[str, Any]]) -> dict[str, float]:
    """The LOS baseline's episode metrics from an episode's infos (the reset's first),
    computed by the benchmark's :class:`~flagellum.benchmark.metrics.EpisodeRecorder` (one
    definition for every caller): ``success`` and ``waypoints_reached`` from the last info,
    ``mean_abs_cross_track`` (m) over the decisions, ``episode_time`` (s) the last info's
    time, ``dissipated_energy`` (J) the sum of the decisions' ``energy`` (integrated over
    every physics step; without it, the power sampled once a decision)."""
    from .benchmark.metrics import EpisodeRecorder

    steps = list(infos[1:]) or list(infos)
    dt = float(steps[0]["time"]) - float(infos[0]["time"]) if len(infos) > 1 else None
    rec = EpisodeRecorder(0, infos[0], None, float("inf"), keep_track=False, control_dt=dt)
    for info in steps:
        rec.step(0.0, False, False, info)
    m = rec.finish()
    return {
        "success": float(m.success),
        "waypoints_reached": float(m.waypoints_reached),
        "mean_abs_cross_track": m.mean_abs_cross_track,
        "episode_time": m.elapsed,
        "dissipated_energy": m.energy,
    }


def _metrics_callback() -> type:
    from ray.rllib.callbacks.callbacks import RLlibCallback

    class PathTaskMetrics(RLlibCallback):
        """Logs :func:`episode_metrics` of every finished episode (means per iteration), and
        puts the thread policy in force in each env runner when it builds its env."""

        def on_environment_created(self, *, env: Any, **_: Any) -> None:
            # A runner's torch defaults to one thread per core of the machine, beside the
            # other runners and the batch on the same cores: its spinning OpenMP barrier
            # made sampling 10x slower on 2 cores (docs/agents.md). One thread, and the
            # batch's own count, fit the runner's CPUs.
            from .threads import ThreadPolicy, usable_cores

            ThreadPolicy(cores=usable_cores(), env=1, torch=1).apply()

        def on_episode_end(self, *, episode: Any, metrics_logger: Any = None, **_: Any) -> None:
            if metrics_logger is None:
                return
            infos = episode.get_infos()
            if not infos or "success" not in infos[-1]:
                return
            for key, value in episode_metrics(infos).items():
                metrics_logger.log_value(key, value, reduce="mean", window=100)

    return PathTaskMetrics


def ppo_config(
    env_id: str = TASKS["vessel"],
    *,
    env_config: Mapping[str, Any] | None = None,
    env_runners: int = 2,
    envs_per_runner: int = 64,
    cpus_per_runner: float = 1.0,
    seed: int = 0,
    lr: float = 3e-4,
    gamma: float = 0.99,
    lambda_: float = 0.95,
    entropy_coeff: float = 0.0,
    train_batch: int | None = None,
    minibatch: int = 1024,
    epochs: int = 10,
    hidden: Sequence[int] = (64, 64),
    rollout_fragment_length: int | None = None,
) -> Any:
    """A ``PPOConfig`` (new API stack) on a flagellum task's native vector env.

    ``env_runners`` remote env runners (0: sample in the driver), each stepping
    ``envs_per_runner`` robots in one :class:`~flagellum.envs.PathFollowingVectorEnv`
    (``env_config``: its keyword arguments, e.g. ``{"threads": 1, "max_episode_steps":
    200}``; ``threads`` defaults to 1, one core per runner). ``train_batch`` defaults to
    ``rollout_fragment_length`` (default 64 decisions) x envs x runners, so one iteration
    is one fragment of every robot. The defaults (64 robots a runner, minibatches of 1024)
    are the SB3 pipeline's tuning (docs/agents.md, "Training throughput"): RLlib's
    per-step work is paid once per vector step, so more robots per runner amortize it,
    and a minibatch costs about the same whatever its size.

    ``seed`` seeds the networks and the envs, every robot of the run differently: RLlib
    resets runner w's vector env with the config's seed + w, so the config's seed is
    :func:`config_seed` (``seed * (env_runners + 1)``) and the envs get ``seed_stride =
    envs_per_runner``: robot i of runner w starts from ``(config seed + w) * envs + i``,
    distinct across the runners of a run and across the runs of a seed sweep.
    """
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

    kwargs = {"threads": 1, "seed_stride": int(envs_per_runner), **dict(env_config or {})}
    fragment = int(rollout_fragment_length or 64)
    batch = int(train_batch or fragment * envs_per_runner * max(1, env_runners))
    return (
        PPOConfig()
        # The path tasks' actions are in [-1, 1] and the env clips them itself (exactly
        # RLlib's unsquash-and-clip for that box), so RLlib's action connector is skipped:
        # it unsquashed every robot's action one by one, a quarter of a runner's time.
        .environment(
            f"flagellum.envs:{env_id}",
            env_config=kwargs,
            normalize_actions=False,
            clip_actions=False,
        )
        .env_runners(
            num_env_runners=int(env_runners),
            num_envs_per_env_runner=int(envs_per_runner),
            num_cpus_per_env_runner=float(cpus_per_runner),
            gym_env_vectorize_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
            rollout_fragment_length=fragment,
        )
        .training(
            lr=float(lr),
            gamma=float(gamma),
            lambda_=float(lambda_),
            entropy_coeff=float(entropy_coeff),
            train_batch_size_per_learner=batch,
            minibatch_size=min(int(minibatch), batch),
            num_epochs=int(epochs),
        )
        .rl_module(
            model_config=DefaultModelConfig(fcnet_hiddens=list(hidden), vf_share_layers=False)
        )
        .callbacks(_metrics_callback())
        .debugging(seed=config_seed(seed, env_runners))
    )


def config_seed(seed: int, env_runners: int) -> int:
    """RLlib's config seed for training seed ``seed`` (see :func:`ppo_config`)."""
    return int(seed) * (int(env_runners) + 1)


def summarize(result: Mapping[str, Any]) -> dict[str, Any]:
    """The numbers of one ``Algorithm.train()`` result worth a line of log."""
    runners = result.get("env_runners", {})
    # An iteration whose runners returned nothing in time (RLlib's sample timeout, e.g. on
    # an overloaded machine) reports NaN counts: 0 here.
    out: dict[str, Any] = {
        "iteration": _count(result.get("training_iteration")),
        "env_steps": _count(result.get("num_env_steps_sampled_lifetime")),
        "iter_env_steps": _count(runners.get("num_env_steps_sampled")),
        "iter_seconds": _num(result.get("time_this_iter_s")) or 0.0,
        "episodes": _count(runners.get("num_episodes_lifetime", runners.get("num_episodes"))),
        "episode_return_mean": _num(runners.get("episode_return_mean")),
        "episode_len_mean": _num(runners.get("episode_len_mean")),
    }
    for key in EPISODE_METRICS:
        out[key] = _num(runners.get(key))
    # Where an iteration's time went (s): sampling on the runners, the learner's update,
    # the weights' broadcast.
    timers = result.get("timers", {})
    for key, name in (
        ("env_runner_sampling_timer", "sample_seconds"),
        ("learner_update_timer", "learn_seconds"),
        ("synch_weights", "sync_seconds"),
    ):
        if key in timers:
            out[name] = _num(timers[key])
    return out


def _count(v: Any) -> int:
    f = _num(v)
    return 0 if f is None else int(f)


def _num(v: Any) -> float | None:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return None
    return f if np.isfinite(f) else None


def cluster_info() -> dict[str, Any]:
    """Alive nodes and CPUs of the connected Ray cluster."""
    import ray

    nodes = [n for n in ray.nodes() if n.get("Alive")]
    return {
        "nodes": len(nodes),
        "node_ips": sorted({n["NodeManagerAddress"] for n in nodes}),
        "cpus": float(ray.cluster_resources().get("CPU", 0.0)),
    }


def _init(address: str | None) -> None:
    import ray

    from .threads import ThreadPolicy, usable_cores

    # The learner runs in the driver, alternating with the runners' sampling on the same
    # cores: one torch thread (flagellum.threads). Ray gives each 1-CPU runner actor
    # OMP_NUM_THREADS=1, so the runners' torch is single-threaded too.
    ThreadPolicy(cores=usable_cores(), env=1, torch=1).apply()
    # A local Ray (no address) would start its workers, the env runners that sample, at
    # nice 15, starved by any other work on the machine: nice 0 unless set otherwise
    # (scripts/ray_local_cluster.sh does the same for `ray start`).
    if address is None:
        os.environ.setdefault("RAY_worker_niceness", "0")
    # The runners import flagellum from the driver's environment (same machine or image).
    ray.init(address=address, log_to_driver=False, include_dashboard=False)


def run_env(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    """The env id and vector-env keywords of the command line: ``--suite`` (a benchmark
    suite's env, path distribution and time limit) with ``--env-config`` laid over it, or
    ``--env`` with ``--env-config``."""
    extra = json.loads(args.env_config)
    if getattr(args, "suite", None):
        from .benchmark.suites import Suite, load_suite

        suite = load_suite(args.suite, build=False)
        if not isinstance(suite, Suite):
            raise ValueError(f"invalid input `--suite`: {args.suite!r} is a frontier, not a suite")
        kwargs = suite.kwargs()
        kwargs["max_episode_steps"] = suite.max_episode_steps()
        return suite.env_id, {**kwargs, **extra}
    return _env_id(args.env), extra


def deterministic_success(
    algo: Any,
    env_id: str,
    env_kwargs: Mapping[str, Any],
    episodes: int,
    seed: int,
    target: float | None = None,
) -> tuple[float, int]:
    """Success of the algorithm's policy acting deterministically (the mean of its Gaussian)
    on one episode per seed ``seed .. seed + episodes - 1`` of ``env_id`` (one native batch,
    one thread), with the SB3 time-to-solve's exact early rejection
    (:func:`flagellum.agents.solve.staged_success`); returns (success, episodes run)."""
    import torch

    from .agents.solve import staged_success

    module = algo.get_module()
    kwargs = {**dict(env_kwargs), "threads": 1}
    kwargs.pop("seed_stride", None)

    def run(seeds: range) -> int:
        venv: Any = gym.make_vec(
            env_id,
            num_envs=len(seeds),
            vectorization_mode=gym.VectorizeMode.VECTOR_ENTRY_POINT,
            **kwargs,
        )
        obs, _ = venv.reset(seed=list(seeds))
        done = np.zeros(len(seeds), dtype=bool)
        success = np.zeros(len(seeds), dtype=bool)
        while not done.all():
            with torch.no_grad():
                out = module.forward_inference({"obs": torch.from_numpy(obs)})
            mean = out["action_dist_inputs"].numpy()[:, : venv.single_action_space.shape[0]]
            obs, _, term, trunc, infos = venv.step(mean.astype(np.float32))
            for i in np.nonzero((term | trunc) & ~done)[0]:
                done[i] = True
                success[i] = bool(infos["success"][i])
        venv.close()
        return int(success.sum())

    return staged_success(run, episodes, seed, target)


def _args_config(args: argparse.Namespace, **extra: Any) -> Any:
    """The PPO config of the command line's env and runner arguments (``extra``: more
    :func:`ppo_config` keywords)."""
    env_id, env_config = run_env(args)
    return ppo_config(
        env_id,
        env_config=env_config,
        env_runners=args.env_runners,
        envs_per_runner=args.envs_per_runner,
        cpus_per_runner=args.cpus_per_runner,
        gamma=args.gamma,
        rollout_fragment_length=args.fragment,
        minibatch=args.minibatch,
        epochs=args.epochs,
        **extra,
    )


def train(args: argparse.Namespace) -> dict[str, Any]:
    """PPO for ``args.iterations`` iterations; returns the run record (also in results.json)."""
    import ray

    _init(args.address)
    cluster = cluster_info()
    config = _args_config(args, seed=args.seed, lr=args.lr[0])
    algo = config.build_algo()
    runner_nodes = _runner_nodes(algo)
    print(json.dumps({"cluster": cluster, "runner_nodes": runner_nodes}), flush=True)
    env_id, env_config = run_env(args)
    history = []
    solved: dict[str, Any] | None = None
    eval_s = 0.0
    next_eval = args.eval_every
    start = time.perf_counter()
    try:
        for _ in range(args.iterations):
            row = summarize(algo.train())
            if args.solve is not None and row["env_steps"] >= next_eval:
                # After the update: the policy a user would get at this point.
                next_eval = row["env_steps"] + args.eval_every
                t = time.perf_counter()
                rate, n = deterministic_success(
                    algo, env_id, env_config, args.eval_episodes, args.eval_seed, args.solve
                )
                eval_s += time.perf_counter() - t
                row["eval_success"], row["eval_episodes_run"] = rate, n
                row["eval_seconds"] = eval_s
            row["wall_seconds"] = time.perf_counter() - start
            history.append(row)
            print(json.dumps(row), flush=True)
            if args.solve is not None and row.get("eval_success", 0.0) >= args.solve:
                solved = {
                    "decisions": row["env_steps"],
                    "wall_seconds": row["wall_seconds"],
                    "eval_seconds": eval_s,
                }
                break
    finally:
        algo.stop()
        ray.shutdown()
    wall = time.perf_counter() - start
    steps = history[-1]["env_steps"] if history else 0
    record = {
        "command": " ".join(sys.argv),
        "env": env_id,
        "suite": getattr(args, "suite", None),
        "solve": None
        if args.solve is None
        else {
            "target": args.solve,
            "eval_every": args.eval_every,
            "eval_episodes": args.eval_episodes,
            "eval_seed": args.eval_seed,
            "solved": solved,
        },
        "env_config": env_config,
        "seed": args.seed,
        "lr": args.lr[0],
        "gamma": args.gamma,
        "env_runners": args.env_runners,
        "envs_per_runner": args.envs_per_runner,
        "fragment": args.fragment,
        "minibatch": args.minibatch,
        "epochs": args.epochs,
        "cluster": cluster,
        "runner_nodes": runner_nodes,
        "wall_seconds": wall,
        "env_steps": steps,
        "env_steps_per_s": steps / wall if wall > 0 else 0.0,
        "history": history,
    }
    _write(args.out, record)
    return record


def _runner_nodes(algo: Any) -> list[str]:
    """The node id of every remote env runner (which node samples)."""
    group = algo.env_runner_group
    try:
        ids = group.foreach_env_runner(
            lambda _runner: __import__("ray").get_runtime_context().get_node_id(),
            local_env_runner=False,
        )
    except Exception:  # pragma: no cover - API drift between Ray versions
        return []
    return [str(i) for i in ids]


def tune_sweep(args: argparse.Namespace) -> dict[str, Any]:
    """A Ray Tune grid over ``args.seeds`` x ``args.lr`` x ``args.entropy``; one trial per point."""
    import ray
    from ray import tune

    _init(args.address)
    cluster = cluster_info()
    config = _args_config(args)
    config.training(
        lr=tune.grid_search(list(args.lr)), entropy_coeff=tune.grid_search(list(args.entropy))
    )
    config.debugging(seed=tune.grid_search([config_seed(x, args.env_runners) for x in args.seeds]))
    storage = Path(args.out or "runs/rllib_tune").resolve()
    tuner = tune.Tuner(
        config.algo_class,
        param_space=config,
        run_config=tune.RunConfig(
            name="sweep",
            storage_path=str(storage),
            stop={"training_iteration": int(args.iterations)},
            verbose=0,
        ),
        tune_config=tune.TuneConfig(max_concurrent_trials=args.concurrent or None),
    )
    start = time.perf_counter()
    grid = tuner.fit()
    wall = time.perf_counter() - start
    trials = []
    for res in grid:
        cfg = res.config
        row = {
            "seed": int(cfg.get("seed")) // (args.env_runners + 1),
            "lr": cfg.get("lr"),
            "entropy_coeff": cfg.get("entropy_coeff"),
            "error": None if res.error is None else str(res.error)[:300],
        }
        if res.metrics:
            row.update(summarize(res.metrics))
        trials.append(row)
        print(json.dumps(row), flush=True)
    ray.shutdown()
    record = {
        "command": " ".join(sys.argv),
        "env": _env_id(args.env),
        "env_config": json.loads(args.env_config),
        "iterations": args.iterations,
        "cluster": cluster,
        "wall_seconds": wall,
        "trials": trials,
    }
    _write(str(storage), record)
    return record


def _env_id(name: str) -> str:
    return str(current_id(TASKS.get(name, name)))


def _write(out: str | None, record: Mapping[str, Any]) -> None:
    if not out:
        return
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "results.json"), "w") as f:
        json.dump(record, f, indent=2)


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v]


def _ints(text: str) -> list[int]:
    return [int(v) for v in text.split(",") if v]


def parser() -> argparse.ArgumentParser:
    """The command line of ``python -m flagellum.rllib``."""
    p = argparse.ArgumentParser(
        prog="python -m flagellum.rllib", description=__doc__.split("\n")[0]
    )
    sub = p.add_subparsers(dest="command", required=True)
    for name, helptext in (("train", "PPO on one task"), ("tune", "a Ray Tune sweep")):
        s = sub.add_parser(name, help=helptext)
        s.add_argument("--env", default="vessel", help="task id or short name: path, vessel")
        s.add_argument(
            "--suite",
            default=None,
            help="a benchmark suite (its env, paths and time limit; overrides --env), "
            'e.g. vessel-upstream-hard with --env-config \'{"action_mode": "waveform"}\'',
        )
        s.add_argument(
            "--env-config",
            default="{}",
            help="JSON keyword arguments of the vector env, e.g. '{\"max_episode_steps\": 200}'",
        )
        s.add_argument(
            "--address",
            default=os.environ.get("RAY_ADDRESS"),
            help="Ray cluster to join (HOST:PORT or auto; default $RAY_ADDRESS, else a local Ray)",
        )
        s.add_argument("--env-runners", type=int, default=2)
        s.add_argument("--envs-per-runner", type=int, default=64)
        s.add_argument("--minibatch", type=int, default=1024, help="SGD minibatch (decisions)")
        s.add_argument(
            "--cpus-per-runner",
            type=float,
            default=1.0,
            help="CPUs Ray reserves per env runner (give the batch as many threads: "
            "--env-config '{\"threads\": k}')",
        )
        s.add_argument("--fragment", type=int, default=64, help="decisions per env per sample")
        s.add_argument("--iterations", type=int, default=10)
        s.add_argument("--gamma", type=float, default=0.99)
        s.add_argument("--epochs", type=int, default=10, help="SGD epochs per iteration")
        s.add_argument("--out", default=None, help="folder for results.json")
        if name == "train":
            s.add_argument("--seed", type=int, default=0)
            s.add_argument("--lr", type=_floats, default=[3e-4])
            s.add_argument(
                "--solve",
                type=float,
                default=None,
                help="time to solve: evaluate the deterministic policy every --eval-every "
                "decisions on the model-selection seeds and stop once its success reaches this",
            )
            s.add_argument("--eval-every", type=int, default=16_384)
            s.add_argument("--eval-episodes", type=int, default=16)
            s.add_argument(
                "--eval-seed", type=int, default=9_000, help="first model-selection seed"
            )
        else:
            s.add_argument("--seeds", type=_ints, default=[0, 1])
            s.add_argument("--lr", type=_floats, default=[3e-4])
            s.add_argument("--entropy", type=_floats, default=[0.0])
            s.add_argument("--concurrent", type=int, default=0, help="max trials at once")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m flagellum.rllib``."""
    p = parser()
    args = p.parse_args(argv)
    try:
        if args.command == "train":
            train(args)
        else:
            tune_sweep(args)
    except ValueError as e:  # bad input, named by the code that found it: one line, exit 2
        p.error(str(e))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
