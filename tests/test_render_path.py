"""The navigation renderer (flagellum.envs.render_path) against the documented mapping.

Expected pixel positions are computed here from the documented world-to-pixel rule
(equal aspect, m_per_px = max(dx / W, dy / H), centred on the view, column j at
x = cx + (j - (W-1)/2) m_per_px, row i at y = cy - (i - (H-1)/2) m_per_px), not from the
module's own mapping.
"""

from __future__ import annotations

import numpy as np
import pytest

from flagellum.envs import raster
from flagellum.envs import render_path as rp
from flagellum.envs.render_path import draw_navigation

W, H = 640, 480
VIEW = (-0.5, 3.5, -1.5, 1.5)  # 4 m x 3 m: 6.25 mm per pixel on both axes
MPP = 4.0 / W
WAYPOINTS = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 1.0], [3.0, -1.0]])


def to_px(x: float, y: float, view=VIEW, w=W, h=H) -> tuple[float, float]:
    """(column, row) of world (x, y) by the documented rule."""
    xmin, xmax, ymin, ymax = view
    mpp = max((xmax - xmin) / w, (ymax - ymin) / h)
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    return (x - cx) / mpp + (w - 1) / 2, (h - 1) / 2 - (y - cy) / mpp


def chain(head_xy, heading=0.0, n=7, link=0.1, radius=0.012):
    """Poses of a straight n-link chain whose head link is centred at head_xy."""
    t = np.array([np.cos(heading), np.sin(heading)])
    centres = np.asarray(head_xy) - np.outer(np.arange(n - 1, -1, -1) * link, t)
    poses = np.column_stack([np.full(n, heading), centres])
    return poses, np.full(n, link), np.full(n, radius)


def frame(robot_at=(0.5, -1.0), **kw):
    poses, lengths, radii = chain(robot_at, kw.pop("heading", 0.0))
    args = dict(
        poses=poses,
        lengths=lengths,
        radii=radii,
        waypoints=WAYPOINTS,
        target=1,
        acceptance_radius=0.1,
        width=W,
        height=H,
        view=VIEW,
    )
    args.update(kw)
    return draw_navigation(**args)


def colour_mask(img, colour):
    return (img == np.asarray(colour, dtype=np.uint8)).all(axis=-1)


def at(img, x, y, **kw):
    c, r = to_px(x, y, **kw)
    return img[round(r), round(c)]


def test_shape_dtype_and_defaults():
    poses, lengths, radii = chain((0.3, 0.0))
    img = draw_navigation(poses, lengths, radii, WAYPOINTS, 1, 0.1)
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    img = draw_navigation(poses, lengths, radii, WAYPOINTS, 1, 0.1, width=100, height=60)
    assert img.shape == (60, 100, 3)


def test_waypoint_colours_follow_the_target():
    img = frame(target=2)
    assert (at(img, 1.0, 0.0) == rp.WAYPOINT_DONE).all()  # reached
    assert (at(img, 2.0, 1.0) == rp.TARGET).all()  # the target
    assert (at(img, 3.0, -1.0) == rp.WAYPOINT).all()  # still ahead
    img = frame(target=4)  # all reached: no target, no acceptance circle
    assert not colour_mask(img, rp.TARGET).any()
    assert not colour_mask(img, rp.ACCEPTANCE).any()
    assert (at(img, 3.0, -1.0) == rp.WAYPOINT_DONE).all()


def test_reached_segments_dimmer_and_acceptance_circles():
    img = frame(target=2)
    assert (at(img, 0.5, 0.0) == rp.PATH_DONE).all()
    assert (at(img, 1.5, 0.5) == rp.PATH).all()
    assert (at(img, 2.5, 0.0) == rp.PATH).all()
    # The acceptance circle of the target (r = 0.1 m = 16 px) and of the waypoint ahead.
    for wx, wy in ((2.0, 1.0), (3.0, -1.0)):
        assert (at(img, wx, wy + 0.1) == rp.ACCEPTANCE).all()
        assert (at(img, wx - 0.1, wy) == rp.ACCEPTANCE).all()
    # None around the reached waypoint.
    assert not (at(img, 1.0, 0.1) == rp.ACCEPTANCE).all()


def test_equal_aspect_circle_is_round():
    img = frame(target=3, view=(0.0, 4.0, -1.0, 1.0))  # widened to 4 m x 3 m
    rows, cols = np.nonzero(colour_mask(img, rp.ACCEPTANCE))
    # Only the circle around waypoint 3 (3, -1): both extents 2 r / m_per_px (+ line width).
    width, height = cols.max() - cols.min(), rows.max() - rows.min()
    assert abs(width - height) <= 1
    assert abs(width - 0.2 / MPP) <= 2.5


def test_axis_aligned_vessel_walls_on_predicted_rows():
    img = frame(vessel=(np.array([0.0, 0.2]), np.array([1.0, 0.0]), 0.5), target=4)
    for x in (0.4, 1.6, 2.6):
        col = round(to_px(x, 0.0)[0])
        wall_rows = np.nonzero(colour_mask(img[:, col : col + 1], rp.WALL)[:, 0])[0]
        expected = [to_px(x, 0.7)[1], to_px(x, -0.3)[1]]
        for r in expected:
            assert (img[round(r), col] == rp.WALL).all()
        # Every wall pixel within the wall's half thickness (3 px) + 1 of a predicted row.
        dist = np.min(np.abs(wall_rows[:, None] - np.array(expected)[None, :]), axis=1)
        assert dist.max() <= 4.0
    assert (at(img, 2.6, 0.5) == rp.LUMEN).all()
    assert (at(img, 2.6, -0.6) == rp.BACKGROUND).all()


def test_tilted_vessel_walls_on_predicted_rows():
    ang = np.deg2rad(30.0)
    d = np.array([np.cos(ang), np.sin(ang)])
    radius = 0.4
    view = (-0.5, 3.5, -1.5, 2.0)
    # A short path and the robot near the origin, away from the sampled columns.
    wps = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0]])
    img = frame(vessel=(np.zeros(2), d, radius), waypoints=wps, target=4, view=view)
    off = radius / np.cos(ang)  # vertical distance from the axis to a wall
    for x in (0.6, 1.2, 2.0):
        col = round(to_px(x, 0.0, view=view)[0])
        expected = np.array([to_px(x, x * np.tan(ang) + s * off, view=view)[1] for s in (1, -1)])
        expected = expected[(expected > 0) & (expected < H - 1)]
        wall_rows = np.nonzero(colour_mask(img[:, col : col + 1], rp.WALL)[:, 0])[0]
        assert len(expected) and len(wall_rows)
        for r in expected:
            assert (img[round(r), col] == rp.WALL).all()
        # Vertical half thickness 3 px / cos(30 deg) = 3.5 px, + 1 for rounding.
        dist = np.min(np.abs(wall_rows[:, None] - expected[None, :]), axis=1)
        assert dist.max() <= 3.0 / np.cos(ang) + 1.0


def red_centroid(img):
    rows, cols = np.nonzero(colour_mask(img, raster.HEAD))
    return np.array([cols.mean(), rows.mean()])


def test_head_pixels_at_the_mapped_head_and_follow_a_known_offset():
    img0 = frame(robot_at=(0.5, -1.0), heading=0.3)
    c0 = red_centroid(img0)
    assert np.allclose(c0, to_px(0.5, -1.0), atol=1.0)
    assert colour_mask(img0, raster.TAIL).any()
    offset = np.array([0.137, 0.061])
    img1 = frame(robot_at=(0.5 + offset[0], -1.0 + offset[1]), heading=0.3)
    assert not np.array_equal(img0, img1)
    shift = red_centroid(img1) - c0
    assert np.allclose(shift, [offset[0] / MPP, -offset[1] / MPP], atol=1.0)


def test_robot_at_least_two_pixels_wide_in_a_large_view():
    poses, lengths, radii = chain((10.0, 0.0))
    wps = np.array([[0.0, 0.0], [60.0, 30.0]])
    img = draw_navigation(poses, lengths, radii, wps, 1, 0.1, view=(-5, 65, -20, 40))
    col = round(to_px(10.0, 0.0, view=(-5, 65, -20, 40))[0])
    assert colour_mask(img[:, col : col + 1], raster.HEAD).sum() >= 2


def test_trail_drawn():
    trail = np.array([[0.0, -0.5], [2.0, -0.5]])
    img = frame(trail=trail)
    assert (at(img, 1.3, -0.5) == rp.TRAIL).all()


def arrow_pixels(speed, vmax=0.05, vessel=None):
    img = frame(flow=(speed, vmax), vessel=vessel, target=4)
    rows, cols = np.nonzero(colour_mask(img, rp.ARROW))
    return np.column_stack([cols, rows]).astype(float)


def test_flow_arrow_scales_with_speed_and_flips_with_sign():
    plus, minus = arrow_pixels(0.05), arrow_pixels(-0.05)
    half_p, half_m = arrow_pixels(0.025), arrow_pixels(-0.025)
    assert len(plus) and len(minus)
    assert plus[:, 0].mean() > minus[:, 0].mean()  # + points along +x (the default axis)
    # Mirror images about the common anchor: equal pixel counts, equal extents.
    assert len(plus) == len(minus)
    assert abs(np.ptp(plus[:, 0]) - np.ptp(minus[:, 0])) <= 1
    full = plus[:, 0].max() - minus[:, 0].min()  # tip to tip = 2 L(1)
    half = half_p[:, 0].max() - half_m[:, 0].min()  # 2 L(0.5)
    assert abs(half / full - 0.5) <= 2.0 / full
    # Faster than the beat's largest speed is shown at full length; zero draws no arrow.
    assert np.array_equal(arrow_pixels(0.08), plus)
    assert len(arrow_pixels(0.0)) == 0


def test_flow_arrow_along_the_tilted_vessel():
    ang = np.deg2rad(40.0)
    d = np.array([np.cos(ang), np.sin(ang)])
    vessel = (np.array([0.0, 0.0]), d, 0.3)
    plus, minus = arrow_pixels(0.05, vessel=vessel), arrow_pixels(-0.05, vessel=vessel)
    v = plus.mean(axis=0) - minus.mean(axis=0)
    # Image rows grow downwards: the world direction (dx, dy) is (dx, -dy) in (col, row).
    got = np.arctan2(-v[1], v[0])
    assert abs(got - ang) < np.deg2rad(3.0)


def test_cardiac_phase_bar_fills_in_proportion():
    counts = {p: colour_mask(frame(cardiac_phase=p), rp.PHASE).sum() for p in (0.25, 0.5, 1.0)}
    assert counts[1.0] > 0
    assert abs(counts[0.5] / counts[1.0] - 0.5) < 0.03
    assert abs(counts[0.25] / counts[1.0] - 0.25) < 0.03
    assert not colour_mask(frame(), rp.PHASE).any()
    assert not colour_mask(frame(), rp.PANEL).any()


def test_scale_bar_and_grid_one_metre_in_a_four_metre_view():
    img = frame(target=4)
    # 4 m across 640 px: the 1-2-5 grid step >= 4/6 m is 1 m = 160 px, the scale bar too.
    bottom = colour_mask(img[H - 30 :], rp.TEXT)
    longest = 0
    for row in bottom:
        runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], row.astype(int), [0]]))))
        longest = max(longest, runs[::2].max() if len(runs) else 0)
    assert abs(longest - 1.0 / MPP) <= 1
    # Its label "1 m" above it in the 5-row font at twice the size: 8 + 9 lit cells, 4 px each.
    assert colour_mask(img[H - 30 : H - 19], rp.TEXT).sum() == 4 * (8 + 9)
    # Grid lines at whole metres (x = 2 m, y = -0.5 m is not one).
    c, r = to_px(2.0, -1.3)  # x = 2 m falls between two pixel columns: either may carry it
    near = img[round(r), int(np.floor(c)) : int(np.floor(c)) + 2]
    assert colour_mask(near, rp.GRID).sum() == 1
    assert (at(img, 2.5, -1.3) == rp.BACKGROUND).all()


def test_default_view_contains_every_waypoint_and_the_robot():
    rng = np.random.default_rng(3)
    wps = np.cumsum(rng.uniform(-1.0, 1.0, size=(6, 2)), axis=0)
    poses, lengths, radii = chain(wps[0] + [0.2, 0.0])
    view = rp.default_view(poses, lengths, wps, 0.1)
    xmin, xmax, ymin, ymax = view
    assert (wps[:, 0] > xmin).all() and (wps[:, 0] < xmax).all()
    assert (wps[:, 1] > ymin).all() and (wps[:, 1] < ymax).all()
    img = draw_navigation(poses, lengths, radii, wps, 2, 0.1)
    assert np.array_equal(img, draw_navigation(poses, lengths, radii, wps, 2, 0.1, view=view))
    # Every waypoint's dot is drawn where the documented mapping puts it, inside the frame.
    colours = (rp.WAYPOINT_DONE, rp.TARGET, rp.WAYPOINT)
    for i, (x, y) in enumerate(wps):
        c, r = to_px(x, y, view=view)
        assert 0 <= c < W and 0 <= r < H
        px = img[round(r), round(c)]
        assert (
            any((px == col).all() for col in colours) or i == 0
        )  # the start may lie under the robot


def test_segments_far_beyond_the_frame_are_clipped():
    # A 2 km path segment across a 2 cm wide view: the line is exactly the row of y = 0.
    view = (-0.01, 0.01, -0.0075, 0.0075)
    wps = np.array([[-1000.0, 0.0], [1000.0, 0.0]])
    poses, lengths, radii = chain((5.0, 5.0))
    img = draw_navigation(poses, lengths, radii, wps, 1, 0.1, view=view)
    rows, cols = np.nonzero(colour_mask(img, rp.PATH))
    r0 = to_px(0.0, 0.0, view=view)[1]  # 239.5: the 3 px line covers rows 239 +- 1 or 240 +- 1
    assert np.abs(rows - r0).max() <= 1.5 + 0.5
    assert set(cols.tolist()) == set(range(W))  # across the whole frame


def test_default_view_shows_nearby_walls_but_not_a_huge_vessel():
    poses, lengths, _radii = chain((0.5, 0.0))
    wall_x = np.array([1.0, 0.0])
    near = rp.default_view(poses, lengths, WAYPOINTS, 0.1, vessel=(np.zeros(2), wall_x, 1.5))
    assert near[2] < -1.5 and near[3] > 1.5
    far = rp.default_view(poses, lengths, WAYPOINTS, 0.1, vessel=(np.zeros(2), wall_x, 50.0))
    assert far == rp.default_view(poses, lengths, WAYPOINTS, 0.1)


POSES, LENGTHS, RADII = chain((0.5, 0.0))
GOOD = dict(
    poses=POSES, lengths=LENGTHS, radii=RADII, waypoints=WAYPOINTS, target=1, acceptance_radius=0.1
)
BAD = [
    ("poses", POSES[:, :2]),
    ("poses", np.where(np.arange(21).reshape(7, 3) == 4, np.nan, POSES)),
    ("lengths", LENGTHS[:-1]),
    ("lengths", -LENGTHS),
    ("radii", np.full(7, np.inf)),
    ("waypoints", WAYPOINTS[:1]),
    ("waypoints", WAYPOINTS.T),
    ("target", 0),
    ("target", 5),
    ("target", 1.5),
    ("acceptance_radius", -0.1),
    ("acceptance_radius", float("nan")),
    ("trail", np.array([[0.0, np.nan]])),
    ("trail", np.zeros((3, 3))),
    ("vessel", (np.zeros(2), np.array([2.0, 0.0]), 0.3)),
    ("vessel", (np.zeros(2), np.array([1.0, 0.0]), 0.0)),
    ("vessel", (np.zeros(3), np.array([1.0, 0.0]), 0.3)),
    ("vessel", (np.zeros(2), np.array([1.0, 0.0]))),
    ("flow", (float("inf"), 0.05)),
    ("flow", (0.01, -0.05)),
    ("cardiac_phase", 1.5),
    ("cardiac_phase", float("nan")),
    ("width", 0),
    ("height", 10.5),
    ("view", (1.0, 0.0, 0.0, 1.0)),
    ("view", (0.0, 1.0, 0.0)),
]


@pytest.mark.parametrize(("name", "value"), BAD, ids=[f"{n}-{i}" for i, (n, _) in enumerate(BAD)])
def test_bad_input_names_the_argument(name, value):
    with pytest.raises(ValueError, match=f"`{name}`"):
        draw_navigation(**dict(GOOD, **{name: value}))


def test_human_viewer_and_record_video_take_the_frames(tmp_path):
    # Optional: matplotlib is the `plot`/`envs` extra (only the human window and plots use it).
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    from flagellum.envs.render import HumanViewer

    viewer = HumanViewer("render_path test")
    viewer.show(frame())
    viewer.show(frame(robot_at=(0.6, -1.0)))
    viewer.close()

    # Optional: moviepy is the `envs` extra (only gymnasium's RecordVideo uses it).
    pytest.importorskip("moviepy")
    import gymnasium as gym
    from gymnasium import spaces

    from video import assert_records_video

    class Dot(gym.Env):
        metadata = {"render_modes": ["rgb_array"], "render_fps": 4}  # noqa: RUF012

        def __init__(self):
            self.render_mode = "rgb_array"
            self.observation_space = spaces.Box(-10, 10, (2,), np.float32)
            self.action_space = spaces.Box(-1, 1, (2,), np.float32)
            self.p = np.zeros(2)

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            self.p = np.zeros(2)
            return self.p.astype(np.float32), {}

        def step(self, action):
            self.p = self.p + 0.05 * np.asarray(action, dtype=np.float64)
            return self.p.astype(np.float32), 0.0, False, False, {}

        def render(self):
            return frame(robot_at=self.p, width=160, height=120, view=None)

    assert_records_video(Dot(), tmp_path / "videos", 6)


@pytest.mark.parametrize(("w", "h"), [(16, 16), (37, 101), (160, 120), (1000, 200)])
def test_any_frame_size_with_everything_on(w, h):
    poses, lengths, radii = chain((50.0, 50.0))  # off-screen robot
    img = draw_navigation(
        poses,
        lengths,
        radii,
        WAYPOINTS,
        2,
        0.0,  # no acceptance circles
        trail=np.array([[0.3, 0.2]]),  # a single point
        vessel=(np.zeros(2), np.array([0.0, 1.0]), 0.4),  # vertical axis
        flow=(-0.2, 0.1),
        cardiac_phase=1.0,
        width=w,
        height=h,
        view=VIEW,
    )
    assert img.shape == (h, w, 3) and img.dtype == np.uint8
    assert not colour_mask(img, raster.HEAD).any()


def test_navigation_renderer_trail_and_fixed_view():
    poses, lengths, radii = chain((0.2, 0.0))
    nr = rp.NavigationRenderer(lengths, radii, width=W, height=H, trail_length=3)
    with pytest.raises(RuntimeError, match="reset"):
        nr.frame(poses, 1)
    with pytest.raises(RuntimeError, match="reset"):
        nr.record(poses)
    nr.reset(poses, WAYPOINTS, 0.1)
    view0 = nr.view
    assert view0 == rp.default_view(poses, lengths, WAYPOINTS, 0.1)
    heads = []
    for k in range(4):
        p = poses.copy()
        p[:, 1] += 0.1 * k
        heads.append(p[-1, 1:3])
        img = nr.frame(p, 1, flow=(0.01, 0.02), cardiac_phase=0.5)
    assert nr.view == view0  # the robot stayed inside: no zooming
    assert np.allclose(nr.trail, heads[-3:])  # the last trail_length head positions
    nr.record(p)  # the same pose again: not a new trail point
    assert np.allclose(nr.trail, heads[-3:])
    kw = dict(trail=nr.trail, flow=(0.01, 0.02), cardiac_phase=0.5, view=view0)
    expected = draw_navigation(p, lengths, radii, WAYPOINTS, 1, 0.1, **kw)
    assert np.array_equal(img, expected)
    # Leaving the view refits it around the robot.
    far = poses.copy()
    far[:, 1] += 10.0
    nr.frame(far, 1)
    xmin, xmax = nr.view[:2]
    assert xmax > far[:, 1].max() + 0.05 and xmin < WAYPOINTS[:, 0].min()
    nr.reset(poses, WAYPOINTS, 0.1)
    assert len(nr.trail) == 0 and nr.view == view0
    for k in range(5):  # recorded every step, drawn once: the trail has every step
        p = poses.copy()
        p[:, 2] += 0.01 * k
        nr.record(p)
    nr.frame(p, 1)
    assert np.allclose(nr.trail[:, 1], [0.02, 0.03, 0.04])
    with pytest.raises(ValueError, match="`vessel`"):
        nr.reset(poses, WAYPOINTS, 0.1, vessel=(np.zeros(2), np.array([0.5, 0.0]), 0.3))
    with pytest.raises(ValueError, match="`trail_length`"):
        rp.NavigationRenderer(lengths, radii, trail_length=-1)
