"""The reachability bound behind docs/benchmark.md's `sharp` analysis, against the
single-turn limits of an ideal car (flagellum.benchmark.feasibility)."""

import numpy as np
import pytest

from flagellum.benchmark.feasibility import feasible, suite_paths, turns_deg

# Coarser than the analysis's defaults, for speed; the windows below are wide.
FAST = {"ds": 0.02, "grid": (0.02, np.radians(2.0))}
TURN_90 = np.array([[0.0, 0.0], [1.5, 0.0], [1.5, 1.5]])


def test_a_straight_path_is_feasible():
    assert feasible(np.array([[0.0, 0.0], [2.0, 0.0]]), 1.23, **FAST)


def test_a_right_angle_is_feasible_when_one_arc_fits():
    # One arc of R begun d before the corner crosses the corner's half-plane at
    # y = R (1 - cos asin(d / R)) and ends R - d beside the new segment: both <= 0.5 m
    # for d in [0.73, 0.99] m at R = 1.23 m.
    assert feasible(TURN_90, 1.23, **FAST)


@pytest.mark.parametrize("radius", [3.5, 4.0])
def test_a_right_angle_is_infeasible_for_a_wide_turner(radius):
    # To cross the corner's half-plane at heading phi and then head along the new
    # segment the car sweeps R (1 - cos phi) and R (1 - sin phi) sideways, each within
    # the corridor's 1 m width: impossible for every phi once R > 1 / (1 - cos 45 deg)
    # = 3.41 m.
    assert not feasible(TURN_90, radius, **FAST)


def test_a_narrower_corridor_is_never_easier():
    zigzag = np.array([[0.0, 0.0], [0.8, 0.0], [1.3, 0.5], [2.1, 0.5]])
    wide = feasible(zigzag, 1.23, corridor=0.5, **FAST)
    narrow = feasible(zigzag, 1.23, corridor=0.05, **FAST)
    assert wide and not narrow


def test_turns_deg():
    np.testing.assert_allclose(turns_deg(TURN_90), [90.0])


def test_suite_paths_names_a_frontier_instead_of_failing_on_it():
    # A frontier has no make_env: suite_paths raised AttributeError on one (found by mypy).
    with pytest.raises(ValueError, match=r"`suite`.*frontier"):
        suite_paths("upstream-frontier", range(1))
    assert len(suite_paths("sharp", range(2))) == 2
