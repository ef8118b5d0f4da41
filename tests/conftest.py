"""Shared fixtures of the Python tests."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest

from flagellum import Robot


@pytest.fixture(scope="session")
def six_link() -> Robot:
    return Robot("six_link")


@pytest.fixture(scope="module")
def swim_vec() -> Iterator[Any]:
    """A native Swim batch of 4 robots on one thread, reset with seed 0 (one per test module)."""
    import gymnasium as gym

    import flagellum.envs  # noqa: F401  (registers the ids)

    v = gym.make_vec("flagellum/Swim-v0", num_envs=4, threads=1)
    v.reset(seed=0)
    yield v
    v.close()
