"""Turn anticipation (``los-anticipate``), the heading-mode LOS offset and the CMA-ES search
of the LOS baselines (issue 20), against independent expectations: the tangent geometry of
a circular arc, a kinematic vehicle of bounded turning radius, the env's own theta_LOS."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import flagellum.envs  # noqa: F401
from flagellum.benchmark import baselines as bl
from flagellum.benchmark import suites
from flagellum.envs.anticipate import reference_offset, switch_distance
from flagellum.envs.baseline import HeadingLOSPolicy, LOSPolicy

PATH_ID = "flagellum/PathFollowing-v1"


def test_switch_distance_is_the_tangent_length_of_the_turning_arc():
    # An arc of radius R tangent to two lines meeting at angle dpsi touches each at
    # R tan(dpsi / 2) from the corner: 90 deg -> R, 60 deg -> R / sqrt(3).
    assert switch_distance(np.pi / 2, 1.0) == pytest.approx(1.0)
    assert switch_distance(-np.pi / 3, 1.2) == pytest.approx(1.2 / np.sqrt(3))
    assert switch_distance(0.0, 1.2) == 0.0 and switch_distance(np.pi / 2, 0.0) == 0.0
    # Capped so that the arc has left the current line by at most c where it crosses the
    # waypoint's half-plane: R - sqrt(R^2 - d^2) = c.
    r, c = 1.2, 0.4
    d = switch_distance(np.pi / 2, r, corridor=c)
    assert r - np.sqrt(r**2 - d**2) == pytest.approx(c)
    with pytest.raises(ValueError, match="radius"):
        switch_distance(1.0, -1.0)


def _obs(e, s, rel, turn):
    """A path-task observation with cross-track e, along-track left s (units of L = 1),
    theta_bar - beta = rel and the next turn."""
    o = np.zeros((1, 16))
    o[0, 0], o[0, 1] = e, s
    o[0, 2], o[0, 3] = np.sin(rel), np.cos(rel)
    o[0, 11], o[0, 12] = np.sin(turn), np.cos(turn)
    return o


def test_reference_is_plain_los_far_from_the_turn_and_the_next_segments_within_it():
    # Far from the waypoint: atan(-e / Delta).
    ref = reference_offset(_obs(0.1, 3.0, 0.0, np.pi / 2), 1.0, 0.3, radius=1.0)
    assert ref[0] == pytest.approx(np.arctan(-0.1 / 0.3))
    # On the path 0.5 m before a 90 deg left turn with R = 1: inside the switch distance the
    # reference is the next segment's LOS: its line is 0.5 m to the left-ahead, so
    # e' = sin(90) 0.5 = 0.5 and theta_ref - beta = 90 deg + atan(-0.5 / 0.3).
    ref = reference_offset(_obs(0.0, 0.5, 0.0, np.pi / 2), 1.0, 0.3, radius=1.0)
    assert ref[0] == pytest.approx(np.pi / 2 + np.arctan(-0.5 / 0.3))
    # No anticipation on the last segment (sin 0, cos 1).
    ref = reference_offset(_obs(0.0, 0.1, 0.0, 0.0), 1.0, 0.3, radius=1.0)
    assert ref[0] == pytest.approx(0.0)


def _fly(radius, turn_deg=90.0, r_min=1.0, leg=3.0, speed=0.05, dt=0.5):
    """A kinematic vehicle (constant speed, turning radius >= r_min, heading first-order
    toward the reference within the rate limit) on a two-segment path with the env's
    half-plane switching; returns the largest distance from the path polyline."""
    turn = np.radians(turn_deg)
    w = np.array([[0.0, 0.0], [leg, 0.0], [leg + leg * np.cos(turn), leg * np.sin(turn)]])
    x, y, th, k = 0.0, 0.0, 0.0, 1
    worst = 0.0
    for _ in range(4000):
        a, b = w[k - 1], w[k]
        beta = np.arctan2(*(b - a)[::-1])
        c, s_ = np.cos(beta), np.sin(beta)
        dx, dy = x - b[0], y - b[1]
        along, e = c * dx + s_ * dy, -s_ * dx + c * dy
        if k == 1 and along >= 0:  # the env's half-plane switch
            k = 2
            continue
        nxt = (turn if k == 1 else 0.0) - 0.0
        obs = _obs(e, -along, th - beta, nxt if k == 1 else 0.0)
        ref = beta + reference_offset(obs, 1.0, 0.3, radius=radius)[0]
        err = np.arctan2(np.sin(ref - th), np.cos(ref - th))
        rate = np.clip(err / dt, -speed / r_min, speed / r_min)
        th += rate * dt
        x += speed * np.cos(th) * dt
        y += speed * np.sin(th) * dt
        seg = [(w[0], w[1]), (w[1], w[2])]
        dist = min(_seg_dist(np.array([x, y]), p, q) for p, q in seg)
        worst = max(worst, dist)
        if k == 2 and np.hypot(x - w[2][0], y - w[2][1]) < 0.1:
            break
    return worst


def _seg_dist(p, a, b):
    t = np.clip(np.dot(p - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_anticipation_cuts_the_overshoot_of_a_vehicle_with_a_turning_radius():
    """Waiting for the waypoint, a vehicle of turning radius 1 m overshoots a 90 deg corner
    by about R; steering for the next segment at the tangent distance keeps it within a
    fraction of that (the arc lies inside the corner)."""
    plain = _fly(radius=0.0)
    ahead = _fly(radius=1.0)
    assert plain > 0.6  # about R: the turning radius
    assert ahead < 0.5 * plain


def test_heading_los_offset_is_the_envs_theta_los():
    """With the env's look-ahead the heading policy's offset is theta_LOS - beta as the env
    computes it (observations 2-5, from Rust), step after step."""
    env = gym.make(PATH_ID, action_mode="heading")
    obs, _ = env.reset(seed=3)
    pol = HeadingLOSPolicy(env)
    for _ in range(12):
        a, _ = pol.predict(obs)
        obs, *_ = env.step(a)
        ref = np.arctan2(obs[2], obs[3]) - np.arctan2(obs[4], obs[5])
        ref = np.arctan2(np.sin(ref), np.cos(ref))
        assert pol.offset(obs[None])[0] == pytest.approx(ref, abs=1e-5)
    env.close()


def test_waveform_los_without_anticipation_is_unchanged_and_with_it_is_checked():
    env = gym.make(PATH_ID)
    obs, _ = env.reset(seed=0)
    plain = LOSPolicy(env, k_ph=2.0)
    tiny = LOSPolicy(env, k_ph=2.0, radius=0.0, shrink=1.0)
    o = obs[None].astype(np.float64)
    np.testing.assert_array_equal(plain.phi_t(o), tiny.phi_t(o))
    with pytest.raises(ValueError, match="radius"):
        LOSPolicy(env, radius=-1.0)
    with pytest.raises(ValueError, match="shrink"):
        HeadingLOSPolicy(gym.make(PATH_ID, action_mode="heading"), shrink=0.0)


def test_search_never_scores_below_its_start_and_records_its_history():
    s = suites.Suite("short", "", PATH_ID, 6.0, 50, env_kwargs={"path": {"n_segments": 2}})
    res = bl.search(
        s,
        "waveform",
        "los-anticipate",
        seeds=range(0, 3),
        budget=6,
        popsize=2,
        starts=[{"radius": 0.0, "shrink": 1.0}],
    )
    hist = res["history"]
    assert len(hist) >= 3 and hist[0]["k_ph_per_L"] == 2.0  # the thesis's gains first
    assert hist[1]["radius"] == 0.0 and hist[1]["shrink"] == 1.0  # then the given start
    assert res["training_score"] == max(h["score"] for h in hist) >= hist[0]["score"]
    for h in hist:  # every point inside the searched box
        for k in bl.SEARCHED["los-anticipate"]:
            lo, hi, _ = bl.SPACE[k]
            assert lo - 1e-9 <= h[k] <= hi + 1e-9
    with pytest.raises(ValueError, match="tuning seeds"):
        bl.search(s, "waveform", seeds=[10_000], budget=4, popsize=2)
    with pytest.raises(ValueError, match="baseline"):
        bl.search(s, "waveform", "los-magic")
    specs = bl.baselines("short", "waveform", tuned={}, anticipate={"short/waveform": res})
    assert [sp.name for sp in specs] == ["los-thesis", "los-anticipate", "random"]
