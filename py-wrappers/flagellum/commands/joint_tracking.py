"""``flagellum swim ... --controller {pid,pdmu,pfl}``: torque-driven tracking of the waveform
through a joint controller and an actuator, reporting per-joint ITAE/IAE and power."""

from __future__ import annotations

import argparse
from typing import Any

from ..joint_tracking import track_joints
from ..robot import Robot
from .options import add_joint_controller_options, gains_json


def add_swim_args(swim: argparse.ArgumentParser) -> None:
    """Adds the closed-loop options to the ``swim`` parser."""
    add_joint_controller_options(
        swim, "track the waveform through this joint controller (torque-driven dynamics)"
    )


def run_swim(args: argparse.Namespace, overrides: list[str]) -> dict[str, Any]:
    """Runs ``swim --controller``; the periods/transient options count beat periods."""
    if args.gait:
        raise ValueError("invalid input `--gait`: --controller tracks the config's waveform")
    gains = gains_json(args)
    robot = Robot(args.robot, overrides)
    period = 1.0 / float(robot.config["waveform"]["frequency"])
    res = track_joints(
        robot,
        controller=args.controller,
        actuator=args.actuator,
        gains=gains,
        duration=args.periods * period,
        ts=args.ts,
        transient=args.transient * period,
    )
    out: dict[str, Any] = {
        "robot": robot.config["name"],
        "model": robot.config["model"],
        "n_links": robot.n_links,
        "waveform": robot.config["waveform"]["shape"],
    }
    out.update(res.summary)
    return out


def print_swim(out: dict[str, Any]) -> None:
    """Human-readable report of a tracking run."""
    print(f"robot        {out['robot']} ({out['n_links']} links, {out['model']})")
    print(f"controller   {out['controller']} through {out['actuator']} actuators")
    print("joint        " + " ".join(f"{k + 1:>9d}" for k in range(len(out["itae"]))))
    print("ITAE (e-3)   " + " ".join(f"{v * 1e3:9.3f}" for v in out["itae"]))
    print("IAE (e-3)    " + " ".join(f"{v * 1e3:9.3f}" for v in out["iae"]))
    print("max|e| (deg) " + " ".join(f"{v * 57.29578:9.3f}" for v in out["max_abs_error"]))
    if out["actuator"] == "dc":
        print(f"electrical   {out['mean_electrical_power']:.4g} W")
    print(f"mechanical   {out['mean_joint_power'] * 1e3:.4g} mW (joints)")
    print(f"propulsive   {out['propulsive_power'] * 1e6:.4g} uW")
    if out["actuator"] == "dc":
        print(f"efficiency   {out['efficiency']:.4g}")
    print(f"forward      {out['forward_speed'] * 1e3:.3f} mm/s")
