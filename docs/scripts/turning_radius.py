"""The 6-link robot's turning radius in the waveform mode at full turning offset
(phi_t = phi_max), against the fractional order alpha_w: the geometric limit every
waveform-mode policy on the `sharp` suite lives with (docs/benchmark.md).

Holds the action (alpha_w, phi_t = +1) on PathFollowing-v1 for 80 s (the corridor opened
wide), samples the head once per beat (2 s, so the beat's wiggle drops out) after a 10 s
transient, and fits a circle (algebraic least squares, Kasa) to the samples.

    .venv/bin/python docs/scripts/turning_radius.py
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import flagellum.envs  # noqa: F401
from flagellum import _core


def circle_fit(xy: np.ndarray) -> float:
    """Radius of the least-squares circle through the points (Kasa's linear fit)."""
    x, y = xy[:, 0], xy[:, 1]
    a = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    (cx, cy, c), *_ = np.linalg.lstsq(a, x**2 + y**2, rcond=None)
    return float(np.sqrt(c + cx**2 + cy**2))


def turning(alpha_action: float, seconds: float = 80.0) -> tuple[float, float, float, float, float]:
    """(radius m, speed mm/s, turn rate deg/s, observed alpha_w, observed phi_t / phi_max)."""
    env = gym.make("flagellum/PathFollowing-v1", action_mode="waveform", corridor=100.0)
    obs, info = env.reset(seed=0)
    n_joints = (obs.size - len(_core.path_obs_names(0))) // 2
    names = _core.path_obs_names(n_joints)
    ia, ip = names.index("alpha_w"), names.index("phi_t")
    period = 2.0
    pts, thetas, times = [], [], []
    a = np.array([alpha_action, 1.0], dtype=np.float32)
    while info["time"] < seconds:
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break
        t = info["time"]
        if t >= 10.0 and abs(t / period - round(t / period)) < 1e-6:
            pts.append((info["x_position"], info["y_position"]))
            thetas.append(info["theta_head"])
            times.append(t)
    xy = np.array(pts)
    r = circle_fit(xy)
    rate = np.degrees(abs(np.unwrap(thetas)[-1] - thetas[0]) / (times[-1] - times[0]))
    speed = 1e3 * np.radians(rate) * r
    return r, speed, rate, float(obs[ia]), float(obs[ip])


def main() -> None:
    print(
        "| alpha_w action | alpha_w | phi_t (rad) | radius (m) | speed (mm/s) | turn rate (deg/s) |"
    )
    print("| ---: | ---: | ---: | ---: | ---: | ---: |")
    for act in (-1.0, -0.5, 0.0, 0.5, 1.0):
        r, v, w, alpha, phi = turning(act)
        print(f"| {act:+.1f} | {alpha:.2f} | {phi:.2f} | {r:.2f} | {v:.1f} | {w:.2f} |")


if __name__ == "__main__":
    main()
