"""``flagellum follow``: nested line-of-sight path following on a waypoint path."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..guidance import _merge, follow, follow_config_from_path_arg, plot_follow
from ..robot import Robot
from .options import add_joint_controller_options, add_key_value_option, gains_json


def register(sub: Any) -> None:
    """Adds the ``follow`` parser."""
    p = sub.add_parser(
        "follow",
        help="nested LOS path following on a waypoint path (ideal servos, or --controller)",
        description=__doc__,
    )
    p.add_argument(
        "robot", nargs="?", default="six_link", help="built-in config or a .toml/.json file"
    )
    add_key_value_option(
        p, help="override a robot config field, e.g. waveform.discretization=projection"
    )
    p.add_argument(
        "--path",
        default="thesis",
        help="thesis (Figure 6.7), random:SEED, a CSV of x,y waypoints, or a .toml/.json "
        "follow config ([path], [guidance], t_max, ...); default %(default)s",
    )
    g = p.add_argument_group("controller (override the config)")
    g.add_argument("--lookahead", type=float, help="LOS lookahead Delta (m)")
    g.add_argument("--k-ph", type=float, help="heading gain K_ph (default 2 x body length)")
    g.add_argument("--phi-max", type=float, help="phi_t saturation (rad)")
    g.add_argument("--acceptance-radius", type=float, help="acceptance circle r_a (m)")
    g.add_argument("--no-half-plane", action="store_true", help="accept on the circle only")
    g.add_argument("--control-dt", type=float, help="control sample time (s)")
    g.add_argument("--speed-ref", type=float, help="enable the speed PI at this speed (m/s)")
    g.add_argument("--kp-speed", type=float, help="speed PI proportional gain (per m/s)")
    g.add_argument("--ki-speed", type=float, help="speed PI integral gain (per m)")
    j = p.add_argument_group("joint level (default: ideal servos, the prescribed shape)")
    add_joint_controller_options(
        j, "track the commanded waveform through this joint controller (Figure 4.11)"
    )
    p.add_argument("--t-max", type=float, help="give up after this time (s)")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--plot", metavar="FILE.png", help="draw the path, trajectory, heading, phi_t")
    p.set_defaults(handler=run)


def _config(args: argparse.Namespace) -> dict[str, Any]:
    cfg = follow_config_from_path_arg(args.path)
    guidance: dict[str, Any] = {}
    heading: dict[str, Any] = {}
    speed: dict[str, Any] = {}
    for key, dest, val in (
        ("lookahead", heading, args.lookahead),
        ("k_ph", heading, args.k_ph),
        ("phi_max", heading, args.phi_max),
        ("acceptance_radius", guidance, args.acceptance_radius),
        ("control_dt", guidance, args.control_dt),
        ("v_ref", speed, args.speed_ref),
        ("kp", speed, args.kp_speed),
        ("ki", speed, args.ki_speed),
    ):
        if val is not None:
            dest[key] = val
    if args.speed_ref is not None:
        speed["enabled"] = True
    if args.no_half_plane:
        guidance["half_plane"] = False
    if heading:
        guidance["heading"] = heading
    if speed:
        guidance["speed"] = speed
    extra: dict[str, Any] = {"guidance": guidance} if guidance else {}
    if args.t_max is not None:
        extra["t_max"] = args.t_max
    return _merge(cfg, extra)


def run(args: argparse.Namespace) -> int:
    """Runs ``flagellum follow``."""
    overrides = list(args.overrides)
    if args.speed_ref is not None and not any(o.startswith("waveform.shape=") for o in overrides):
        overrides.append('waveform.shape="fractional"')
    if args.actuator and not args.controller:
        raise ValueError("invalid input `--actuator`: needs --controller")
    gains = gains_json(args)
    robot = Robot(args.robot, overrides)
    res = follow(
        robot,
        _config(args),
        controller=args.controller,
        actuator=args.actuator,
        gains=gains,
        ts=args.ts,
    )
    m = res["metrics"]
    if args.plot:
        plot_follow(res, args.plot)
    if args.json:
        out = {"robot": robot.config["name"], "k_ph": res["k_ph"], "controller": args.controller}
        out.update(m)
        print(json.dumps(out))
    else:
        print(f"robot        {robot.config['name']} ({robot.n_links} links)")
        print(
            f"waypoints    reached {m['reached']} of {m['total']}"
            + (" (completed)" if m["completed"] else " (not completed)")
            + f" in {m['time']:.1f} s"
        )
        print(
            f"cross-track  mean {m['mean_abs_cross_track'] * 1e3:.1f} mm, max {m['max_abs_cross_track'] * 1e3:.1f} mm"
        )
        print(
            f"swum         {m['path_length_swum']:.3f} m (path {m['path_length']:.3f} m), mean speed {m['mean_speed'] * 1e3:.2f} mm/s"
        )
        print(f"joint work   {m['energy']:.4g} J (mechanical)")
        if m["electrical_energy"] is not None:
            print(f"electrical   {m['electrical_energy']:.4g} J (motors)")
    return 0
