"""Issue 24's reproducers (the hardening's second pass), each a named error, a correct
result or a documented behaviour: bounded adaptive decisions, untrusted snapshots,
reset options the vector envs cannot honour, an atomic ``set_state``, and a
``flagellum benchmark`` that checks its inputs and outputs before it runs."""

from __future__ import annotations

import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import flagellum.envs  # noqa: F401  (registers the ids)
from flagellum.envs import PATH_ID, SWIM_ID, VESSEL_ID, get_state, set_state
from named_errors import raises_named as _raises_named

ROOT = Path(__file__).resolve().parents[1]
NAN = float("nan")


def raises_named(field: str, *also: str):
    """:func:`named_errors.raises_named` for this file's checks: a prefix of the name, and
    messages under 500 characters."""
    return _raises_named(field, *also, prefix=True, max_len=500)


# -- 1. work limits on adaptive decisions ------------------------------------------------


@pytest.mark.parametrize("env_id", [PATH_ID, VESSEL_ID])
@pytest.mark.parametrize(
    ("kwargs", "field", "bound"),
    [
        ({"max_torque": 100.0}, "max_torque", "0.1]"),
        ({"max_torque": 1000.0}, "max_torque", "0.1]"),
        ({"max_torque": 0.2}, "max_torque", "0.1]"),
        ({"joint_limit_stiffness": 1e3}, "joint_limit_stiffness", "1]"),
        ({"control_dt": 600.0, "max_episode_steps": 2}, "control_dt", "60]"),
        ({"control_dt": 61.0, "max_episode_steps": 2}, "control_dt", "60]"),
    ],
)
def test_path_tasks_bound_the_work_of_a_decision(env_id, kwargs, field, bound) -> None:
    # max_torque=100 took ~10 s a decision, 1000 took 97 s; control_dt went up to 600 s.
    with raises_named(field, bound):
        gym.make(env_id, action_mode="torque", **kwargs)


def test_the_largest_torque_still_steps() -> None:
    e = gym.make(PATH_ID, action_mode="torque", max_torque=0.1)
    e.reset(seed=0)
    obs, reward, terminated, _, info = e.step(np.ones(6, np.float32))
    assert np.isfinite(obs).all() and np.isfinite(reward)
    # Either the decision finished or it ended on the named work limit, never hours.
    assert not terminated or "work limit" in info.get("failure_message", ""), info


# -- 2. untrusted snapshots ---------------------------------------------------------------


def _native(env_id: str, **kwargs):
    env = gym.make(env_id, **kwargs)
    env.reset(seed=2)
    env.step(env.action_space.sample())
    return env.unwrapped._env


@pytest.mark.parametrize("env_id", [SWIM_ID, PATH_ID])
def test_trailing_bytes_and_flipped_bits_are_value_errors(env_id: str) -> None:
    native = _native(env_id)
    state = native.get_state()
    cls = type(native)
    cls.from_state(state)  # the untouched state loads
    with raises_named("state", "trailing"):
        cls.from_state(state + b"\x00")
    flipped = bytearray(state)
    flipped[-1] ^= 1
    with raises_named("state", "checksum"):
        cls.from_state(bytes(flipped))
    with raises_named("state"):
        native.set_state(bytes(flipped))
    with raises_named("state"):
        pickle.loads(pickle.dumps(native).replace(state, bytes(flipped)))


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(
    cut=st.integers(min_value=0, max_value=10**6),
    flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 7)), max_size=4),
    tail=st.binary(max_size=8),
)
def test_mutated_snapshot_bytes_are_value_errors_or_equal(cut, flips, tail) -> None:
    native = _STATE["native"]
    state = _STATE["bytes"]
    b = bytearray(state[: len(state) - cut % 64] if cut % 3 == 0 else state)
    for i, bit in flips:
        b[i % len(b)] ^= 1 << bit
    b += tail
    try:
        loaded = type(native).from_state(bytes(b))
    except ValueError:
        return
    # Accepted only unchanged: the same bytes come back, and it continues.
    assert bytes(b) == state
    assert loaded.get_state() == state


_env = gym.make(PATH_ID)
_env.reset(seed=4)
_env.step(_env.action_space.sample())
_STATE = {"native": _env.unwrapped._env, "bytes": _env.unwrapped._env.get_state()}


def test_a_batch_from_state_refuses_garbage_and_keeps_working() -> None:
    venv = gym.make_vec(PATH_ID, num_envs=2)
    venv.reset(seed=0)
    native = venv.unwrapped._batch.native
    state = native.get_state()
    with raises_named("state"):
        native.set_state(state[:-3])
    with raises_named("state", "trailing"):
        type(native).from_state(state + b"xyz")
    venv.step(np.zeros((2, 2), np.float32))  # unchanged and usable


# -- 3. reset options of the vector envs and the SB3 adapter ------------------------------


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"waypoints": [[0, 0], [NAN, 0]]}, "options.waypoints"),
        ({"waypoints": [[0, 0], [1, 0]]}, "options.waypoints"),
        ({"nonsense": 1}, "options.nonsense"),
    ],
)
@pytest.mark.parametrize("env_id", [PATH_ID, VESSEL_ID])
def test_vector_envs_refuse_reset_options_they_cannot_honour(env_id, options, field) -> None:
    venv = gym.make_vec(env_id, num_envs=2)
    with raises_named(field):
        venv.reset(seed=0, options=options)
    venv.reset(seed=0, options={})  # empty options are fine
    venv.reset(seed=0, options=None)


def test_swim_vector_env_refuses_any_reset_option() -> None:
    venv = gym.make_vec(SWIM_ID, num_envs=2)
    with raises_named("options.waypoints", "known: none"):
        venv.reset(seed=0, options={"waypoints": [[0, 0], [1, 0]]})


def test_sb3_set_options_is_refused_not_ignored() -> None:
    # Optional: SB3 is the `rl` extra (the envs need none of it; the RLlib venv has none).
    pytest.importorskip("stable_baselines3")
    from flagellum.envs.sb3 import PathFollowingSB3VecEnv, SwimSB3VecEnv

    venv = PathFollowingSB3VecEnv(num_envs=2)
    with raises_named("options.waypoints"):
        venv.set_options({"waypoints": [[0, 0], [NAN, 0]]})
    with raises_named("options.bogus"):
        venv.set_options([{}, {"bogus": 1}])
    venv.set_options(None)
    venv.reset()
    # Options slipped past set_options (SB3's own attribute) are refused at reset.
    venv._options = [{"waypoints": [[0, 0], [1, 0]]}, {}]
    with raises_named("options.waypoints"):
        venv.reset()
    swim = SwimSB3VecEnv(num_envs=2)
    with raises_named("options.x"):
        swim.set_options({"x": 1})


def test_a_bad_autoreset_mode_is_a_named_error() -> None:
    from flagellum.envs.path_vector import PathFollowingVectorEnv

    with raises_named("autoreset_mode", "NEXT_STEP"):
        PathFollowingVectorEnv(num_envs=2, autoreset_mode="whenever")


# -- 4. an atomic set_state ----------------------------------------------------------------


def _episode(env_id: str):
    env = gym.make(env_id, max_episode_steps=50)
    env.reset(seed=7)
    for _ in range(2):
        env.step(np.full(env.action_space.shape, 0.3, np.float32))
    return env


def _continue(env, n=3):
    a = np.full(env.action_space.shape, -0.2, np.float32)
    return [env.step(a)[0].tobytes() for _ in range(n)]


@pytest.mark.parametrize("env_id", [SWIM_ID, PATH_ID])
@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda s: s["env"].__setitem__("np_random", {"bit_generator": "nope"}), "state.np_random"),
        (
            lambda s: s["env"].__setitem__("np_random", {"bit_generator": "PCG64"}),
            "state.np_random",
        ),
        (lambda s: s["env"].__setitem__("seeded", "yes"), "state.seeded"),
        (lambda s: s["env"].__setitem__("np_random_seed", 1.5), "state.np_random_seed"),
        (lambda s: s["env"].__setitem__("injected", 1), "state.injected"),
        (
            lambda s: s["wrappers"][0][1].__setitem__("_max_episode_steps", 3),
            "state.wrappers.TimeLimit._max_episode_steps",
        ),
        (lambda s: s["wrappers"][0][1].__setitem__("step", None), "state.wrappers.TimeLimit.step"),
        (
            lambda s: s["wrappers"][0][1].__setitem__("_elapsed_steps", -4),
            "state.wrappers.TimeLimit._elapsed_steps",
        ),
    ],
)
def test_set_state_checks_everything_before_restoring_anything(env_id, edit, field) -> None:
    env = _episode(env_id)
    snap = get_state(env)
    for _ in range(2):  # move on, so a partial restore would show
        env.step(np.zeros(env.action_space.shape, np.float32))
    twin = _episode(env_id)
    for _ in range(2):
        twin.step(np.zeros(env.action_space.shape, np.float32))
    bad = get_state(env)
    bad["env"] = dict(snap["env"])
    bad["wrappers"] = [(n, dict(a)) for n, a in snap["wrappers"]]
    assert bad["wrappers"][0][0] == "TimeLimit"
    edit(bad)
    with raises_named(field):
        set_state(env, bad)
    # Nothing was restored: the env goes on exactly as its untouched twin, time limit
    # and all, and the good snapshot still restores.
    assert env._max_episode_steps == 50 and callable(env.step)
    assert _continue(env) == _continue(twin)
    set_state(env, snap)


def test_batch_set_state_is_atomic_too() -> None:
    venv = gym.make_vec(PATH_ID, num_envs=2)
    venv.reset(seed=1)
    snap = venv.get_state()
    bad = dict(snap, np_random={"bit_generator": "os.system"})
    with raises_named("state.np_random"):
        venv.set_state(bad)
    with raises_named("state.started"):
        venv.set_state(dict(snap, started=None))
    venv.set_state(snap)


# -- 5. flagellum benchmark checks before it runs ------------------------------------------


def _benchmark(
    *args: str, env: dict | None = None, timeout: float = 120
) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "flagellum.cli", "benchmark", "--no-progress", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


@pytest.mark.parametrize(
    ("args", "env", "needle"),
    [
        (["--suite", ""], None, "`--suite`"),
        (["--suite", " , "], None, "`--suite`"),
        (["--modes", ""], None, "`--modes`"),
        (["--no-learned", "--no-baselines"], None, "nothing would run"),
        (["--index", "/missing/index.toml"], None, "`--index`"),
        (["--json", "/missing/dir/out.json"], None, "`--json`"),
        (["--plot", "/missing/dir/out.png"], None, "`--plot`"),
        (["--suite", "all"], {"FLAGELLUM_ROOT": "/nonexistent"}, "found no suite"),
    ],
)
def test_benchmark_refuses_inputs_that_run_nothing(args, env, needle) -> None:
    t0 = time.perf_counter()
    out = _benchmark(*args, env=env)
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert needle in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert time.perf_counter() - t0 < 60  # refused before any episode


def test_benchmark_names_a_truncated_policy_before_running(tmp_path: Path) -> None:
    src = ROOT / "agents" / "policies"
    index = (src / "index.toml").read_text()
    for p in src.glob("*.zip"):
        (tmp_path / p.name).write_bytes(p.read_bytes())
    victim = tmp_path / "ppo_sharp_waveform_s0.zip"
    victim.write_bytes(victim.read_bytes()[:500])
    (tmp_path / "index.toml").write_text(index)
    out = _benchmark("--suite", "sharp", "--index", str(tmp_path / "index.toml"))
    assert out.returncode == 2, out.stderr
    assert "ppo-sharp-waveform-s0" in out.stderr and "zip" in out.stderr, out.stderr


def test_a_suite_with_absurd_n_eval_is_refused(tmp_path: Path) -> None:
    from flagellum.benchmark import suites

    text = (ROOT / "configs" / "benchmarks" / "still.toml").read_text()
    p = tmp_path / "huge.toml"
    p.write_text(
        text.replace("n_eval = 50", "n_eval = 1000000000000").replace(
            'name = "still"', 'name = "huge"'
        )
    )
    with pytest.raises(ValueError, match=r"n_eval.*10000"):
        suites.load_suite(p, build=False)


def test_zip_check_accepts_the_shipped_policies() -> None:
    from flagellum.benchmark.shipped import load_index

    index = load_index()
    assert index, "no shipped policies"
    assert all(zipfile.is_zipfile(e.file) for e in index)


# -- 7. Ctrl-C in the CLI --------------------------------------------------------------------


#: The CLI's entry point after its imports, which say so on stderr first: the signal is sent
#: once the run has started, however long a loaded machine takes to import. Ctrl-C is given
#: Python's own handler, as in a terminal: a pytest started in the background (`make test &`)
#: has SIGINT ignored, which its children would inherit, so Python would never raise
#: KeyboardInterrupt there.
_CLI_AFTER_IMPORTS = (
    "import signal, sys; signal.signal(signal.SIGINT, signal.default_int_handler); "
    "import flagellum.cli as cli; print('imported', file=sys.stderr, flush=True); "
    "sys.exit(cli.main(sys.argv[1:]))"
)


def test_ctrl_c_in_the_cli_is_one_line_and_exit_130() -> None:
    with subprocess.Popen(
        [sys.executable, "-c", _CLI_AFTER_IMPORTS, "swim", "six_link", "--periods", "2000"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    ) as p:
        assert p.stderr is not None
        assert p.stderr.readline().strip() == "imported"
        time.sleep(1.0)
        assert p.poll() is None, "the run ended before the signal"
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    assert p.returncode == 130, err
    assert err.strip() == "flagellum: interrupted", err


# -- 6, 7. plausibility, actions, messages ----------------------------------------------------


@pytest.mark.parametrize(
    "action",
    [
        np.ones(6, np.complex128),
        np.ones(6, bool),
        ["0.5"] * 6,
        np.ones((6, 1), np.float32),
        np.ones(5, np.float32),
        [object()] * 6,
    ],
    ids=["complex", "bool", "strings", "column", "short", "objects"],
)
def test_single_envs_refuse_coerced_actions(action) -> None:
    env = gym.make(PATH_ID, action_mode="torque").unwrapped
    env.reset(seed=0)
    with raises_named("action"):
        env.step(action)
    swim = gym.make(SWIM_ID).unwrapped
    swim.reset(seed=0)
    with raises_named("action"):
        swim.step(np.ones((2, 1)))
    env.step(np.zeros(6, np.float32))  # still usable
    env.step([0.1] * 6)  # lists of floats are fine


@pytest.mark.parametrize("env_id", [SWIM_ID, PATH_ID])
def test_seeds_beyond_64_bits_are_refused_not_wrapped(env_id: str) -> None:
    env = gym.make(env_id)
    with raises_named("seed", "2**64"):
        env.reset(seed=2**64)
    with raises_named("seed"):
        gym.make_vec(env_id, num_envs=2).reset(seed=[0, 2**64])
    env.reset(seed=2**64 - 1)


def test_swim_refuses_reset_options() -> None:
    with raises_named("options.waypoints"):
        gym.make(SWIM_ID).reset(seed=0, options={"waypoints": [[0, 0], [1, 0]]})


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"vessel": {"radius": 1e-4}}, "vessel.radius"),
        ({"vessel": {"radius": 1e300}}, "vessel.radius"),
        ({"vessel": {"flow_rate": {"kind": "constant", "value": 1e6}}}, "vessel.flow_rate.value"),
        ({"acceptance_radius": 1e300}, "acceptance_radius"),
        ({"corridor": 1e300}, "corridor"),
        ({"lookahead": 1e300}, "lookahead"),
        ({"wall_penalty": 1e308}, "wall_penalty"),
    ],
)
def test_implausible_path_task_fields_are_refused(kwargs: dict, field: str) -> None:
    with raises_named(field):
        gym.make(VESSEL_ID, **kwargs)


def test_far_waypoints_and_empty_lengths_name_their_field() -> None:
    from flagellum import Robot

    env = gym.make(PATH_ID)
    with raises_named("options.waypoints[1]", "1000000 m"):
        env.reset(seed=0, options={"waypoints": [[0, 0], [1e15, 0]]})
    with raises_named("body.lengths"):
        Robot("six_link", {"body.lengths": []})
    with raises_named("samples_per_period"):
        Robot("six_link").swim(periods=2, samples_per_period=-1)


# -- 8. shared tables in snapshots ----------------------------------------------------------


def _vessel_vec(n: int):
    venv = gym.make_vec(VESSEL_ID, num_envs=n)
    venv.reset(seed=0)
    venv.step(np.full((n, venv.single_action_space.shape[0]), 0.3, np.float32))
    return venv


def test_a_pickled_vessel_batch_holds_the_flow_table_once() -> None:
    # Most of a one-env snapshot is the vessel's flow table (and the gait's), which
    # every env of a batch shares: each further env adds less than half of it. (It
    # added all of it, 36 kB, when every env carried its own copy.)
    one, sixteen, many = (len(pickle.dumps(_vessel_vec(n))) for n in (1, 16, 64))
    assert (many - sixteen) / 48 < one / 2, (one, sixteen, many)


def test_an_unpickled_vessel_batch_continues_bit_identically() -> None:
    venv = _vessel_vec(4)
    copy = pickle.loads(pickle.dumps(venv))
    rng = np.random.default_rng(0)
    for _ in range(3):
        action = rng.uniform(-1, 1, (4, venv.single_action_space.shape[0])).astype(np.float32)
        a, b = venv.step(action), copy.step(action)
        assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()


# -- 7. one env from two threads; the IPMC robot in Swim-v0 ---------------------------------


@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
def test_one_env_used_from_two_threads_is_a_named_error(vector: bool) -> None:
    import threading

    if vector:
        env = gym.make_vec(SWIM_ID, num_envs=2, frame_skip=100000)
        native, action = env.unwrapped._batch.native, np.zeros((2, 2), np.float32)
    else:
        env = gym.make(SWIM_ID, frame_skip=100000)
        native, action = env.unwrapped._env, np.zeros(2, np.float32)
    env.reset(seed=0)
    started, done = threading.Event(), threading.Event()

    def long_step() -> None:
        started.set()
        try:
            env.step(action)
        finally:
            done.set()

    worker = threading.Thread(target=long_step)
    worker.start()
    started.wait()
    seen = None
    while seen is None and not done.is_set():
        try:
            native.get_state()  # fine until the worker's step holds the env
        except RuntimeError as e:
            seen = str(e)
    worker.join()
    # PyO3's own message was only "Already borrowed".
    assert seen is not None, "the second thread never saw the env in use"
    assert "in use by another thread" in seen and "not thread-safe" in seen, seen
    assert "one environment per thread" in seen and "vector environment" in seen, seen
    env.step(action)  # usable again once the other thread is done


def test_the_ipmc_robot_swims_in_swim_v0() -> None:
    # It diverged in the first decision of any non-zero action: the 1e-3 N m torque
    # sized for purcell turns its 10 mm joints at ~1e6 rad/s.
    env = gym.make(SWIM_ID, robot="ipmc_3link")
    env.reset(seed=1)
    rng = np.random.default_rng(1)
    for i in range(200):
        a = rng.choice([-1.0, 1.0], 2) if i % 2 else rng.uniform(-1, 1, 2)
        obs, _, terminated, _, info = env.step(a.astype(np.float32))
        # Finite and within the documented observation bounds (nothing clipped).
        assert np.isfinite(obs).all() and not terminated and not info["obs_clipped"], info
    # A travelling torque wave (1 Hz) moves the 30 mm robot more than a tenth of its length.
    env.reset(seed=0)
    for k in range(100):
        phase = 2 * np.pi * k * 0.04
        wave = np.array([np.sin(phase), np.sin(phase - np.pi / 2)], np.float32)
        _, _, terminated, _, info = env.step(wave)
        assert not terminated, info
    assert abs(info["x_position"]) > 0.003, info
    venv = gym.make_vec(SWIM_ID, num_envs=2, robot="ipmc_3link")
    venv.reset(seed=0)
    obs = venv.step(np.ones((2, 2), np.float32))[0]
    assert np.isfinite(obs).all()
    # An explicit max_torque wins; purcell's still ends the episode as a named failure.
    big = gym.make(SWIM_ID, robot="ipmc_3link", max_torque=1e-3)
    big.reset(seed=0)
    _, _, terminated, _, info = big.step(np.full(2, 0.5, np.float32))
    assert terminated and info["failure"] == "numerical", info


# -- 6. plausibility bounds of the Robot API ----------------------------------------------


def test_robot_waveform_overrides_and_torques_are_bounded() -> None:
    from flagellum import Robot

    robot = Robot("six_link")
    # frequency=1e9 swam at 7.6e7 m/s: the overrides were never checked.
    with raises_named("waveform.frequency", "1000"):
        robot.waveform(frequency=1e9)
    with raises_named("waveform.amplitude"):
        robot.waveform(amplitude=100.0)
    robot.waveform(shape="linear", frequency=2.0)  # plausible overrides still work
    # A torque of 1e300 was integrated into a 1e301 state.
    state = robot.initial_state()
    with raises_named("torque", "1e3"):
        robot.step(state, np.full(robot.n_joints, 1e300))
    with raises_named("torques", "1e3"):
        robot.rollout(state, np.full((2, robot.n_joints), -2e3))
    assert np.isfinite(robot.step(state, np.full(robot.n_joints, 1e-3))).all()
