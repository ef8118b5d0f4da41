"""Shared fixtures of the Python tests."""

from __future__ import annotations

import pytest

from flagellum import Robot


@pytest.fixture(scope="session")
def six_link() -> Robot:
    return Robot("six_link")
