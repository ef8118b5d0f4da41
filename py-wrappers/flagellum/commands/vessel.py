"""``flagellum vessel``: swim a robot in a straight vessel (plug or Poiseuille flow)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import numpy as np

from ..config import parse_overrides
from ..robot import Robot
from ..vessel import (
    DESCENDING_AORTA,
    constant_rate,
    physiological_rate,
    reynolds,
    similarity_scales,
    vessel_flow,
    womersley,
)
from .options import add_key_value_option


def register(sub: Any) -> None:
    """Adds the ``vessel`` subcommand."""
    p = sub.add_parser(
        "vessel",
        help="swim a robot in a straight vessel with pulsatile flow; reports wall contact",
    )
    p.add_argument("robot", nargs="?", default="six_link", help="config name or file")
    p.add_argument("--radius", type=float, default=0.3, help="lumen radius R in m (0.3)")
    p.add_argument("--profile", choices=["poiseuille", "plug"], default="poiseuille")
    p.add_argument("--q", type=float, default=0.0, help="steady flow rate in m^3/s (0)")
    p.add_argument(
        "--q-samples",
        type=Path,
        help="file with one physiological beat of Q in ml/s (one value a line, equally "
        "spaced over 60/HR s), scaled to the platform keeping Re and Wo",
    )
    p.add_argument("--heart-rate", type=float, default=DESCENDING_AORTA["heart_rate"])
    p.add_argument("--phys-radius", type=float, default=DESCENDING_AORTA["radius"], help="m (0.01)")
    p.add_argument("--offset", type=float, default=0.0, help="robot start off the axis, m")
    p.add_argument("--theta0", type=float, default=0.0, help="initial head angle, rad")
    p.add_argument("--periods", type=float, default=6.0)
    p.add_argument("--transient", type=float, default=1.0)
    add_key_value_option(p, dest="set")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Runs the swim and prints the summary with the wall contact time."""
    if args.q_samples is not None:
        try:
            q = [float(v) for v in args.q_samples.read_text().split()]
        except (OSError, ValueError) as e:
            raise ValueError(f"invalid input `--q-samples`: {e}") from None
        phys = dict(DESCENDING_AORTA, heart_rate=args.heart_rate, radius=args.phys_radius)
        rate = physiological_rate(q, phys)
    else:
        rate = constant_rate(args.q)
    flow = vessel_flow(args.radius, rate, args.profile, axis_point=(0.0, -args.offset))
    overrides: dict[str, Any] = dict(parse_overrides(args.set))
    overrides["fluid.flow"] = flow
    robot = Robot(args.robot, overrides)
    res = robot.swim(periods=args.periods, transient_periods=args.transient)
    fluid = robot.config.get("fluid", {})
    mu, rho = fluid.get("viscosity", 0.1), fluid.get("density", 964.0)
    out: dict[str, Any] = {"robot": robot.config["name"], "vessel_radius": args.radius}
    if args.q_samples is not None:
        sc = similarity_scales(phys, args.radius, mu, rho)
        period = 60.0 / args.heart_rate * sc["time"]
        q_mean = float(np.mean(q)) * 1e-6 * sc["flow_rate"]
        out["scales"] = sc
        out["beat_period"] = period
        out["womersley"] = womersley(period, args.radius, mu, rho)
    else:
        q_mean = args.q
    u_mean = q_mean / (np.pi * args.radius**2)
    out["mean_flow_velocity"] = u_mean
    out["reynolds"] = reynolds(u_mean, args.radius, mu, rho)
    out.update(res.summary)
    if args.json:
        print(json.dumps(out))
    else:
        contact = out["wall_contact_time"]
        print(f"robot        {out['robot']} in a vessel of radius {args.radius:g} m")
        print(f"flow         mean {u_mean * 1e3:.4g} mm/s, Re {out['reynolds']:.4g}")
        print(f"forward      {out['forward_speed'] * 1e3:.3f} mm/s (along the mean heading)")
        print("wall contact " + ("none" if contact is None else f"at t = {contact:.4g} s"))
    return 0
