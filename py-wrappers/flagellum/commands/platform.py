"""``flagellum platform``: the hydraulic piston-pump platform under one of four controllers."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..cardio import CONTROLLERS, REFERENCES, build_params, platform_beat
from ..config import parse_overrides
from .options import add_key_value_option

_KEYS = [
    ("systolic / diastolic / mean AP (x3)", ("ap_sys_mmHg", "ap_dia_mmHg", "ap_mean_mmHg"), "mmHg"),
    ("cardiac output / stroke volume", ("co_l_min", "sv_ml"), "l/min, ml"),
    ("LVP max / end-diastolic", ("lvp_max_mmHg", "lvp_ed_mmHg"), "mmHg"),
    ("LVV max / min", ("lvv_max_ml", "lvv_min_ml"), "ml"),
    ("LAP max / min", ("lap_max_mmHg", "lap_min_mmHg"), "mmHg"),
]


def register(sub: Any) -> None:
    """Adds the ``platform`` parser."""
    p = sub.add_parser(
        "platform", help="hydraulic CVS platform: piston pump tracking an LVP reference"
    )
    p.add_argument(
        "--controller", choices=CONTROLLERS, default="fbl", help="control strategy (fbl)"
    )
    p.add_argument(
        "--reference", choices=REFERENCES, default="elastance", help="LVP reference (elastance)"
    )
    add_key_value_option(
        p,
        "--gain",
        "gains",
        help="platform setting: lambda, alpha, kp, ki, kd, piston_area, chamber_compliance, filter_cutoff",
    )
    add_key_value_option(p, help="circuit parameter, as for `flagellum cvs` (e.g. R_S=1.2, hr=70)")
    p.add_argument(
        "--beats", type=int, default=20, help="beats simulated; the last is reported (20)"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object (units in the keys)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Prints the indices and the LVP tracking MSE."""
    platform: dict[str, Any] = {"controller": args.controller, "reference": args.reference}
    platform.update(dict(parse_overrides(args.gains)))
    beat = platform_beat(build_params(args.overrides), platform, beats=args.beats)
    lam, alpha, kp, ki, kd = beat.gains
    out: dict[str, Any] = {
        "controller": args.controller,
        "reference": args.reference,
        "lambda_1_s": lam,
        "alpha": alpha,
        "kp": kp,
        "ki": ki,
        "kd": kd,
        "mse_mmHg2": beat.mse_mmHg2,
        "max_error_mmHg": beat.max_error_mmHg,
        "vtot_drift_ml": beat.vtot_drift_ml,
    }
    out.update(beat.indices)
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"controller {args.controller}, reference {args.reference}")
    for label, keys, unit in _KEYS:
        print(f"{label:<40} {' / '.join(f'{out[k]:.4g}' for k in keys)}  ({unit})")
    print(
        f"{'LVP tracking MSE / max error':<40} {out['mse_mmHg2']:.4g} / {out['max_error_mmHg']:.4g}  (mmHg^2, mmHg)"
    )
    return 0
