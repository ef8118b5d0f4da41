"""The env docstrings' observation and info tables are generated from the core's tables:
read back from the docstrings, every row's index (evaluated for the robot's joint count)
names the observation the env really puts there (the core's names), with the bound the
env's observation space really has, and the info table lists every info key in the order
the env returns them."""

from __future__ import annotations

import math
import re
from collections.abc import Callable

import gymnasium as gym
import numpy as np
import pytest

from flagellum import _core
from flagellum.envs import PathFollowingEnv, SwimEnv, VesselNavigationEnv
from flagellum.envs.path import INFO_KEYS

ROW = re.compile(r"^\s*\| ([0-9J+ .]+) \| ``(\w+)`` \| .* \| (\S+|\[0, \S+\]) \|$")


def _eval(index: str, joints: int) -> int:
    """``16+2J`` and the like for ``joints`` joints."""
    total = 0
    for term in index.split("+"):
        term = term.strip()
        if term.endswith("J"):
            total += (int(term[:-1]) if term[:-1] else 1) * joints
        else:
            total += int(term)
    return total


def _bounds(text: str) -> tuple[float, float]:
    """(low, high) of a bound cell: ``1``, ``pi`` or ``[0, 100]``."""
    high_text = text.strip("[]").split(",")[-1].strip()
    high = math.pi if high_text == "pi" else float(high_text)
    return (0.0 if text.startswith("[0,") else -high), high


@pytest.mark.parametrize(
    ("cls", "make", "joints", "names"),
    [
        (SwimEnv, SwimEnv, 2, None),
        (PathFollowingEnv, VesselNavigationEnv, 6, lambda: _core.path_obs_names(6, True)),
    ],
)
def test_observation_rows_name_what_the_env_puts_there(
    cls: type, make: Callable[[], gym.Env], joints: int, names: Callable[[], list[str]] | None
) -> None:
    rows = [m.groups() for m in map(ROW.match, cls.__doc__.splitlines()) if m]
    assert rows, "no observation table in the docstring"
    env = make()
    space = env.observation_space
    full: list[str] = []
    for index, name, bound in rows:
        first, _, last = index.partition("..")
        a, b = _eval(first, joints), _eval(last or first, joints)
        assert a == len(full), f"{name}: row at {a}, expected {len(full)}"
        if last:  # a per-joint row: ``name_k`` for k = 0 .. J-1
            assert name.endswith("_k"), name
            full += [f"{name[:-2]}_{k}" for k in range(b - a + 1)]
        else:
            full.append(name)
        low, high = _bounds(bound)
        np.testing.assert_allclose(space.high[a : b + 1], high, rtol=1e-6, err_msg=name)
        np.testing.assert_allclose(space.low[a : b + 1], low, rtol=1e-6, err_msg=name)
    assert len(full) == space.shape[0]
    if names is not None:
        assert full == names()
    else:  # Swim: the head's cos, sin first (MODEL.md), then the joint angles
        assert full[:3] == ["cos_theta_head", "sin_theta_head", "alpha_0"]


def test_the_info_table_lists_every_key_in_order() -> None:
    keys = re.findall(
        r"^\s*\| ``(\w+)`` \| (?:float|int|bool|failure) \|", PathFollowingEnv.__doc__, re.M
    )
    assert tuple(keys) == INFO_KEYS
    _, info = PathFollowingEnv().reset(seed=0)
    assert tuple(info) == INFO_KEYS
