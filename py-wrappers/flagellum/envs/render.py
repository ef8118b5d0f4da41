"""Top-view rasterizer of a swimmer (pure numpy, no display needed).

The camera follows the robot's mean link position; a grid of lines every quarter
body length fixed in the fluid shows the motion, the x axis (the direction the
``Swim`` task rewards) is darker, the head is drawn in red and the tail links in blue.
"""

from __future__ import annotations

import numpy as np

BACKGROUND = np.array([245, 245, 240], dtype=np.uint8)
GRID = np.array([215, 215, 210], dtype=np.uint8)
AXIS = np.array([150, 150, 150], dtype=np.uint8)
TAIL = np.array([40, 90, 200], dtype=np.uint8)
HEAD = np.array([210, 50, 40], dtype=np.uint8)
JOINT = np.array([20, 20, 20], dtype=np.uint8)


def draw_swimmer(
    poses: np.ndarray,
    lengths: np.ndarray,
    radii: np.ndarray,
    width: int = 480,
    height: int = 480,
    span: float | None = None,
) -> np.ndarray:
    """Draws links (N, 3) = (theta, x, y) with their lengths and radii (m).

    ``span`` is the world width shown (m), default 2.5 body lengths. Returns an
    RGB ``uint8`` image of shape (height, width, 3).
    """
    poses = np.asarray(poses, dtype=np.float64)
    lengths = np.asarray(lengths, dtype=np.float64)
    radii = np.asarray(radii, dtype=np.float64)
    body = float(lengths.sum())
    span = 2.5 * body if span is None else float(span)
    m_per_px = span / width
    centre = poses[:, 1:3].mean(axis=0)
    xs = centre[0] + (np.arange(width) - (width - 1) / 2) * m_per_px
    ys = centre[1] - (np.arange(height) - (height - 1) / 2) * m_per_px
    img = np.empty((height, width, 3), dtype=np.uint8)
    img[:] = BACKGROUND
    step = body / 4
    gx = np.abs((xs + step / 2) % step - step / 2) < 0.75 * m_per_px
    gy = np.abs((ys + step / 2) % step - step / 2) < 0.75 * m_per_px
    img[:, gx] = GRID
    img[gy, :] = GRID
    img[np.abs(ys) < 1.0 * m_per_px, :] = AXIS
    px, py = np.meshgrid(xs, ys)
    n = len(lengths)
    ends = []
    for i in range(n):
        th, x, y = poses[i]
        t = np.array([np.cos(th), np.sin(th)])
        a = np.array([x, y]) - 0.5 * lengths[i] * t
        b = np.array([x, y]) + 0.5 * lengths[i] * t
        ends.append(b)
        ab = b - a
        s = np.clip(((px - a[0]) * ab[0] + (py - a[1]) * ab[1]) / (ab @ ab), 0.0, 1.0)
        d2 = (px - a[0] - s * ab[0]) ** 2 + (py - a[1] - s * ab[1]) ** 2
        r = max(radii[i], 1.5 * m_per_px)
        img[d2 <= r * r] = HEAD if i == n - 1 else TAIL
    for b in ends[:-1]:
        d2 = (px - b[0]) ** 2 + (py - b[1]) ** 2
        img[d2 <= (2.0 * m_per_px) ** 2] = JOINT
    return img


class HumanViewer:
    """Shows frames in a matplotlib window (no window under a non-interactive backend)."""

    def __init__(self, title: str = "flagellum") -> None:
        import matplotlib
        import matplotlib.pyplot as plt

        self._plt = plt
        self._fig, ax = plt.subplots(num=title)
        ax.set_axis_off()
        self._im = None
        self._ax = ax
        self._interactive = matplotlib.get_backend().lower() not in ("agg", "pdf", "svg", "ps")
        if self._interactive:
            plt.show(block=False)

    def show(self, frame: np.ndarray) -> None:
        """Draws one frame and lets the GUI process its events."""
        if self._im is None:
            self._im = self._ax.imshow(frame)
        else:
            self._im.set_data(frame)
        self._fig.canvas.draw_idle()
        self._fig.canvas.flush_events()

    def close(self) -> None:
        """Closes the window."""
        self._plt.close(self._fig)
