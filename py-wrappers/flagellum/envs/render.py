"""Top view of the ``Swim`` task (pure numpy, no display needed) and the human-mode viewer.

The camera follows the robot's mean link position; a grid of lines every quarter
body length fixed in the fluid shows the motion, the x axis (the direction the
``Swim`` task rewards) is darker, the head is drawn in red and the tail links in blue
(:func:`.raster.draw_links`, shared with the navigation scene of :mod:`.render_path`).
:class:`HumanViewer` shows the frames of either renderer in a matplotlib window, and
:class:`FrameOutput` gives a single env's frame to its render mode.
"""

from __future__ import annotations

import numpy as np

from .raster import BACKGROUND, GRID, HEAD, JOINT, TAIL, PixelMap, draw_links

AXIS = np.array([150, 150, 150], dtype=np.uint8)

__all__ = [
    "AXIS",
    "BACKGROUND",
    "GRID",
    "HEAD",
    "JOINT",
    "TAIL",
    "FrameOutput",
    "HumanViewer",
    "draw_swimmer",
]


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
    pm = PixelMap(float(centre[0]), float(centre[1]), m_per_px, width, height)
    draw_links(img, pm, poses, lengths, radii, 1.5, 2.0)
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


class FrameOutput:
    """The render modes of a single env (mixed into :class:`~flagellum.envs.swim.SwimEnv` and
    the path tasks): ``rgb_array`` returns the frame, ``human`` shows it in a
    :class:`HumanViewer` opened on first use, which :meth:`close` closes."""

    render_mode: str | None
    _viewer: HumanViewer | None

    def _output(self, frame: np.ndarray, title: str) -> np.ndarray | None:
        """``frame`` in ``rgb_array`` mode; in ``human`` mode shows it (window ``title``)."""
        if self.render_mode == "rgb_array":
            return frame
        if self._viewer is None:
            self._viewer = HumanViewer(title)
        self._viewer.show(frame)
        return None

    def close(self) -> None:
        """Closes the human-mode window, if any."""
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
