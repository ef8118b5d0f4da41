"""One synthetic frame of the navigation renderer (no env needed), for the README.

A straight 7-link chain (the thesis's 6-link robot: six 0.1 m tail links and a 0.1 m head)
heading to the second waypoint of a 4-segment path inside a tilted vessel of radius
0.25 m (the scaled platform vessel of docs/vessel.md), with a made-up trail and the flow
at 60 % of its peak, a third into the beat. Also prints the time per frame (wall clock and
the thread's CPU time, which a loaded machine inflates less).

Run: .venv/bin/python docs/scripts/render_path_demo.py   (writes docs/img/render_path.png)
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from flagellum.envs.render_path import draw_navigation

OUT = Path(__file__).resolve().parents[1] / "img" / "render_path.png"


def scene() -> dict:
    """The keyword arguments of the demo frame."""
    n = 7
    lengths = np.full(n, 0.1)
    radii = np.full(n, 0.012)
    heading = 0.4
    t = np.array([np.cos(heading), np.sin(heading)])
    tail_tip = np.array([0.35, -0.02])
    head_centre = tail_tip + (n - 0.5) * 0.1 * t
    # Link i's centre sits (n - 1 - i) link lengths behind the head's centre.
    centres = head_centre - np.outer(np.arange(n - 1, -1, -1) * 0.1, t)
    poses = np.column_stack([np.full(n, heading), centres])
    waypoints = np.array([[0.0, 0.0], [0.6, 0.0], [1.3, 0.35], [1.9, 0.3], [2.5, 0.55]])
    # The head's past positions: wiggling from its start (0.05 m ahead of the origin) to
    # where the tail tip is now, then along the body (the head went where the body is).
    s = np.linspace(0.0, 1.0, 40)[:, None]
    start = np.array([0.05, 0.0])
    wiggle = 0.02 * np.sin(3 * np.pi * s) * np.array([0.0, 1.0])
    trail = np.concatenate(
        [start + s * (tail_tip - start) + wiggle, tail_tip + s * (head_centre - tail_tip)]
    )
    axis_dir = np.array([np.cos(0.2), np.sin(0.2)])
    return dict(
        poses=poses,
        lengths=lengths,
        radii=radii,
        waypoints=waypoints,
        target=2,
        acceptance_radius=0.1,
        trail=trail,
        vessel=(np.array([0.0, 0.0]), axis_dir, 0.25),
        flow=(0.6 * 0.05, 0.05),
        cardiac_phase=0.33,
    )


def main() -> None:
    kw = scene()
    frame = draw_navigation(**kw)
    reps = 100
    wall, cpu = [], []
    for _ in range(reps):
        t0, c0 = time.perf_counter(), time.thread_time()
        draw_navigation(**kw)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.thread_time() - c0)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    OUT.parent.mkdir(parents=True, exist_ok=True)
    plt.imsave(OUT, frame)
    print(
        f"wrote {OUT} ({frame.shape[1]}x{frame.shape[0]}); per frame: wall median "
        f"{np.median(wall) * 1e3:.2f} ms (best {min(wall) * 1e3:.2f}), CPU median "
        f"{np.median(cpu) * 1e3:.2f} ms (best {min(cpu) * 1e3:.2f})"
    )


if __name__ == "__main__":
    main()
