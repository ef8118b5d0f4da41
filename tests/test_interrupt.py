"""Ctrl-C inside long Rust calls (issue 12): a child process in a long call gets SIGINT,
raises KeyboardInterrupt within a second, and the object it used still works."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

# The platform, not the package: the test delivers SIGINT to a child process.
pytestmark = pytest.mark.skipif(os.name != "posix", reason="SIGINT delivery is POSIX")

# Each case: set-up, then the long call (each runs for tens of seconds to minutes
# uninterrupted), then a short call on the same object.
CASES = {
    "swim_periods_2000": (
        "from flagellum import Robot\nr = Robot('six_link')",
        "r.swim(periods=2000)",
        "r.swim(periods=1.2, transient_periods=0.2)",
    ),
    "torque_step_1e7": (
        "import numpy as np\nfrom flagellum import Robot\nr = Robot('six_link')\n"
        "s = r.initial_state()",
        "r.step(s, np.zeros(r.n_joints), n_steps=10**7)",
        "r.step(s, np.zeros(r.n_joints), n_steps=10)",
    ),
    "vector_frame_skip_threads2": (
        "import numpy as np, gymnasium as gym, flagellum.envs\n"
        "v = gym.make_vec('flagellum/Swim-v0', num_envs=32, threads=2, frame_skip=100000)\n"
        "v.reset(seed=0)\na = np.zeros(v.action_space.shape, dtype=np.float32)",
        "v.step(a)",
        "v.reset(seed=1)",
    ),
    "single_env_frame_skip": (
        "import numpy as np, gymnasium as gym, flagellum.envs\n"
        "e = gym.make('flagellum/Swim-v0', frame_skip=100000, robot='six_link')\ne.reset(seed=0)",
        "for _ in range(100): e.step(e.action_space.sample())",  # each step ~0.6 s of Rust
        "e.reset(seed=1)",
    ),
    "cvs_small_step": (
        "from flagellum import cardio",
        "cardio.settled_beat(beats=100, dt_max=1e-6)",
        "cardio.settled_beat(beats=2)",
    ),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_sigint_stops_a_long_call_within_a_second(case: str) -> None:
    setup, long_call, short_call = CASES[case]
    script = textwrap.dedent(
        f"""
        import signal, sys, time
        # A child of a background job inherits SIGINT ignored, and Python then installs no
        # KeyboardInterrupt handler: install it, so the test does not depend on its launcher.
        signal.signal(signal.SIGINT, signal.default_int_handler)
        {setup.replace(chr(10), chr(10) + "        ")}
        print("ready", flush=True)
        t0 = time.monotonic()
        try:
            {long_call}
        except KeyboardInterrupt:
            print("interrupted", time.monotonic() - t0, flush=True)
        else:
            print("finished", flush=True)
            sys.exit(3)
        {short_call}
        print("usable", flush=True)
        """
    )
    with subprocess.Popen(
        [sys.executable, "-c", script],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    ) as child:
        try:
            assert child.stdout is not None and child.stderr is not None
            line = child.stdout.readline()
            assert line.strip() == "ready", line + child.stderr.read()
            time.sleep(0.5)  # well inside the long call
            sent = time.monotonic()
            child.send_signal(signal.SIGINT)
            line = child.stdout.readline()
            latency = time.monotonic() - sent
            assert line.startswith("interrupted"), line + child.stderr.read()
            assert latency < 1.0, f"KeyboardInterrupt {latency:.2f} s after SIGINT"
            # read the rest through the same buffered reader (communicate() would skip
            # what readline() already buffered)
            out = child.stdout.read()
            assert child.wait(timeout=60) == 0, child.stderr.read()
            assert "usable" in out, child.stderr.read()
        finally:
            if child.poll() is None:
                child.kill()
