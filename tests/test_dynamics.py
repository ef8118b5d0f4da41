"""Torque-driven low- and medium-Re dynamics through the Python API, against an
independent numpy implementation and against invariants."""

from __future__ import annotations

import numpy as np
import pytest

import reference_model as ref
from flagellum import Robot

OVERRIDES = {
    "joints.stiffness": [0.0, 0.01, 0.0, 0.02, 0.0, 0.005],
    "joints.damping": 0.002,
    "joints.actuated": [True, False, True, True, False, True],
}


def _pose(robot: Robot, rng: np.random.Generator) -> np.ndarray:
    alpha = rng.uniform(-0.6, 0.6, robot.n_joints)
    return robot.initial_state(theta_head=rng.uniform(-3, 3), q=(0.3, -0.2), alpha=alpha)


@pytest.mark.parametrize("overrides", [{}, OVERRIDES])
def test_low_re_matches_independent_implementation(overrides):
    robot = Robot("six_link", overrides)
    rng = np.random.default_rng(1)
    for _ in range(5):
        z = _pose(robot, rng)
        u = rng.uniform(-0.02, 0.02, robot.n_joints)
        got = robot.swimmer.rhs(0.0, z, u)
        want = ref.low_re_velocity(z, u, robot.links, robot.joints)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("overrides", [{}, OVERRIDES])
def test_medium_re_matches_independent_implementation(overrides):
    robot = Robot("six_link", {"model": "medium_re", **overrides})
    rng = np.random.default_rng(2)
    n = robot.n_links + 2
    for _ in range(5):
        s = _pose(robot, rng)
        s[n:] = rng.uniform(-0.5, 0.5, n)
        s[n + robot.n_links :] = rng.uniform(-0.05, 0.05, 2)
        u = rng.uniform(-0.02, 0.02, robot.n_joints)
        got = robot.swimmer.rhs(0.0, s, u)
        np.testing.assert_allclose(got[:n], s[n:], rtol=0, atol=0)
        want = ref.medium_re_acceleration(s[:n], s[n:], u, robot.links, robot.joints)
        np.testing.assert_allclose(got[n:], want, rtol=1e-5, atol=1e-6 * np.abs(want).max())


def test_zero_torque_straight_robot_stays_put():
    robot = Robot("six_link")
    z = robot.initial_state(theta_head=0.7, q=(1.0, 2.0))
    out = robot.step(z, np.zeros(robot.n_joints), n_steps=200)
    np.testing.assert_allclose(out, z, atol=1e-15)


@pytest.mark.parametrize("model", ["low_re", "medium_re"])
def test_torque_driven_motion_is_frame_invariant(model):
    robot = Robot("six_link", {"model": model})
    alpha = np.linspace(-0.4, 0.4, robot.n_joints)
    u = np.array([0.01, -0.005, 0.008, 0.0, -0.01, 0.004])
    a = robot.step(robot.initial_state(0.0, (0.0, 0.0), alpha), u, n_steps=500)
    phi, dx, dy = 0.9, 0.3, -0.5
    b = robot.step(robot.initial_state(phi, (dx, dy), alpha), u, n_steps=500)
    n = robot.n_links
    np.testing.assert_allclose(b[:n], a[:n] + phi, atol=1e-10)
    c, s = np.cos(phi), np.sin(phi)
    np.testing.assert_allclose(b[n], dx + c * a[n] - s * a[n + 1], atol=1e-10)
    np.testing.assert_allclose(b[n + 1], dy + s * a[n] + c * a[n + 1], atol=1e-10)


def test_mirror_symmetry_of_torque_driven_motion():
    # Reflecting y -> -y flips every angle and torque.
    robot = Robot("six_link")
    alpha = np.array([0.3, -0.1, 0.2, 0.0, -0.3, 0.15])
    u = np.array([0.01, 0.002, -0.004, 0.006, -0.01, 0.003])
    a = robot.step(robot.initial_state(0.2, (0.0, 0.1), alpha), u, n_steps=300)
    b = robot.step(robot.initial_state(-0.2, (0.0, -0.1), -alpha), -u, n_steps=300)
    n = robot.n_links
    np.testing.assert_allclose(b[:n], -a[:n], atol=1e-12)
    np.testing.assert_allclose(b[n], a[n], atol=1e-12)
    np.testing.assert_allclose(b[n + 1], -a[n + 1], atol=1e-12)


def test_power_balance_through_python_api():
    robot = Robot("six_link", OVERRIDES)
    rng = np.random.default_rng(3)
    z = _pose(robot, rng)
    u = rng.uniform(-0.02, 0.02, robot.n_joints)
    zdot = robot.swimmer.rhs(0.0, z, u)
    p = robot.swimmer.power(0.0, z, zdot, u)
    alpha, alphadot = np.diff(z[: robot.n_links]), np.diff(zdot[: robot.n_links])
    spring = float(np.sum(np.asarray(robot.joints["stiffness"]) * alpha * alphadot))
    act = np.asarray(robot.joints["actuated"])
    joint = float(np.sum(np.where(act, p["joint"], 0.0)))
    assert p["dissipated"] > 0
    assert joint == pytest.approx(p["dissipated"] + p["damper"] + spring, rel=1e-9)


def test_passive_spring_relaxes_to_straight_at_medium_re():
    robot = Robot(
        "six_link", {"model": "medium_re", "joints.stiffness": 0.05, "joints.damping": 0.01}
    )
    s = robot.initial_state(alpha=np.full(robot.n_joints, 0.3))
    s = robot.step(s, np.zeros(robot.n_joints), n_steps=20000, dt=1e-3)
    alpha = np.diff(s[: robot.n_links])
    assert np.max(np.abs(alpha)) < 1e-3


def _mechanical_energy(robot: Robot, s: np.ndarray) -> float:
    """Kinetic energy of links and added mass plus spring energy, from the independent model."""
    n = robot.n_links
    z, zdot = s[: n + 2], s[n + 2 :]
    jac = ref.jacobians(z, np.asarray(robot.links["length"]))
    lk = robot.links
    e = 0.0
    for i in range(n):
        t = np.array([np.cos(z[i]), np.sin(z[i])])
        nr = np.array([-np.sin(z[i]), np.cos(z[i])])
        m = (
            lk["mass"][i] * np.eye(2)
            + lk["ca_par"][i] * np.outer(t, t)
            + lk["ca_perp"][i] * np.outer(nr, nr)
        )
        v = jac[i] @ zdot
        e += 0.5 * v @ m @ v + 0.5 * (lk["inertia"][i] + lk["ca_rot"][i]) * zdot[i] ** 2
    alpha = np.diff(z[:n])
    return e + 0.5 * float(np.sum(np.asarray(robot.joints["stiffness"]) * alpha**2))


def test_medium_re_energy_balance_with_added_mass():
    # Free vibration of a sprung chain: the mechanical energy (inertia + added mass +
    # springs) lost equals the energy dissipated by the fluid.
    robot = Robot("six_link", {"model": "medium_re", "joints.stiffness": 0.02})
    s0 = robot.initial_state(alpha=np.array([0.5, -0.4, 0.3, -0.2, 0.4, -0.3]))
    k, dt = 3000, 1e-3
    out = robot.rollout(s0, np.zeros((k, robot.n_joints)), substeps=1, dt=dt)
    n = robot.n_links + 2
    last = out["state"][-1]
    p_end = robot.swimmer.power(k * dt, last[:n], last[n:], np.zeros(robot.n_joints))["dissipated"]
    p = np.append(out["dissipated_power"], p_end)
    dissipated = float(np.sum(0.5 * (p[1:] + p[:-1])) * dt)
    e0, e1 = _mechanical_energy(robot, s0), _mechanical_energy(robot, last)
    assert e1 < 0.5 * e0
    assert e0 - e1 == pytest.approx(dissipated, rel=1e-4)
