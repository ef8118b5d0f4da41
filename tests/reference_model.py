"""An independent, deliberately naive numpy implementation of the swimmer dynamics.

Link positions come straight from the kinematics of MODEL.md section 1; Jacobians
and their time derivatives are taken by central finite differences of those
positions, and the matrices are assembled densely. It shares nothing with the Rust
core but the equations of MODEL.md, so agreement is a real check.
"""

from __future__ import annotations

import numpy as np


def positions(z: np.ndarray, lengths: np.ndarray) -> np.ndarray:
    """Centres of mass (N, 2): head at q, each link behind the next."""
    n = len(lengths)
    theta, q = z[:n], z[n : n + 2]
    p = np.zeros((n, 2))
    p[n - 1] = q
    for i in range(n - 2, -1, -1):
        ti = np.array([np.cos(theta[i]), np.sin(theta[i])])
        tn = np.array([np.cos(theta[i + 1]), np.sin(theta[i + 1])])
        p[i] = p[i + 1] - lengths[i] / 2 * ti - lengths[i + 1] / 2 * tn
    return p


def jacobians(z: np.ndarray, lengths: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """J (N, 2, N+2) by central differences."""
    n = len(lengths)
    jac = np.zeros((n, 2, n + 2))
    for c in range(n + 2):
        dz = np.zeros(n + 2)
        dz[c] = h
        jac[:, :, c] = (positions(z + dz, lengths) - positions(z - dz, lengths)) / (2 * h)
    return jac


def _frames(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    nrm = np.stack([-np.sin(theta), np.cos(theta)], axis=1)
    return t, nrm


def _diff(n: int) -> np.ndarray:
    d = np.zeros((n - 1, n + 2))
    for k in range(n - 1):
        d[k, k], d[k, k + 1] = -1.0, 1.0
    return d


def low_re_velocity(z, u, links, joints) -> np.ndarray:
    """Solves (R + D^T B D) zdot = D^T (u - K alpha) in fluid at rest."""
    lengths = np.asarray(links["length"])
    n = len(lengths)
    jac = jacobians(z, lengths)
    t, nrm = _frames(z[:n])
    big_r = np.zeros((n + 2, n + 2))
    for i in range(n):
        ri = links["c_par"][i] * np.outer(t[i], t[i]) + links["c_perp"][i] * np.outer(
            nrm[i], nrm[i]
        )
        big_r += jac[i].T @ ri @ jac[i]
        big_r[i, i] += links["c_rot"][i]
    d = _diff(n)
    big_r += d.T @ np.diag(joints["damping"]) @ d
    alpha = d @ z
    act = np.where(joints["actuated"], u, 0.0)
    rhs = d.T @ (act - np.asarray(joints["stiffness"]) * alpha)
    return np.linalg.solve(big_r, rhs)


def medium_re_acceleration(z, zdot, u, links, joints, h: float = 1e-4) -> np.ndarray:
    """Solves M zddot = -sum J^T (m I + A) Jdot zdot - drag - reactive + joints, fluid at rest."""
    lengths = np.asarray(links["length"])
    n = len(lengths)
    jac = jacobians(z, lengths)
    jdot = (jacobians(z + h * zdot, lengths) - jacobians(z - h * zdot, lengths)) / (2 * h)
    t, nrm = _frames(z[:n])
    thd = zdot[:n]
    mass = np.zeros((n + 2, n + 2))
    q = np.zeros(n + 2)
    for i in range(n):
        ti, ni = t[i], nrm[i]
        drag = links["c_par"][i] * np.outer(ti, ti) + links["c_perp"][i] * np.outer(ni, ni)
        added = links["ca_par"][i] * np.outer(ti, ti) + links["ca_perp"][i] * np.outer(ni, ni)
        inertia = links["mass"][i] * np.eye(2) + added
        mass += jac[i].T @ inertia @ jac[i]
        mass[i, i] += links["inertia"][i] + links["ca_rot"][i]
        v = jac[i] @ zdot
        bias = jdot[i] @ zdot
        reactive = -thd[i] * (
            links["ca_par"][i] * (v @ ni) * ti - links["ca_perp"][i] * (v @ ti) * ni
        )
        f = -drag @ v + reactive - inertia @ bias
        q += jac[i].T @ f
        q[i] += -links["c_rot"][i] * thd[i]
    d = _diff(n)
    alpha, alphadot = d @ z, d @ zdot
    act = np.where(joints["actuated"], u, 0.0)
    q += d.T @ (
        act - np.asarray(joints["stiffness"]) * alpha - np.asarray(joints["damping"]) * alphadot
    )
    return np.linalg.solve(mass, q)
