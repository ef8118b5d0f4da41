"""``flagellum cvs``: the settled beat of the electrical cardiovascular model and its indices."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..cardio import ELASTANCES, METHODS, build_params, espvr_fit, plot_beat, settled_beat
from .options import add_key_value_option

_ROWS = [
    (
        "systolic / diastolic / mean AP (descending aorta x3)",
        ("ap_sys_mmHg", "ap_dia_mmHg", "ap_mean_mmHg"),
        "mmHg",
    ),
    (
        "systolic / diastolic / mean AoP (ascending aorta x4)",
        ("aop_sys_mmHg", "aop_dia_mmHg", "aop_mean_mmHg"),
        "mmHg",
    ),
    ("stroke volume / cardiac output / EF", ("sv_ml", "co_l_min", "ef_percent"), "ml, l/min, %"),
    ("LVP max / min / end-diastolic", ("lvp_max_mmHg", "lvp_min_mmHg", "lvp_ed_mmHg"), "mmHg"),
    ("LVV max / min", ("lvv_max_ml", "lvv_min_ml"), "ml"),
    ("LAP max / min / mean", ("lap_max_mmHg", "lap_min_mmHg", "lap_mean_mmHg"), "mmHg"),
    (
        "carotid pressure max / min / mean",
        ("lcp_max_mmHg", "lcp_min_mmHg", "lcp_mean_mmHg"),
        "mmHg",
    ),
    ("carotid flow max / min / mean", ("lcf_max_ml_s", "lcf_min_ml_s", "lcf_mean_ml_s"), "ml/s"),
    (
        "end-systolic volume / pressure / elastance",
        ("esv_ml", "esp_mmHg", "es_elastance_mmHg_ml"),
        "ml, mmHg, mmHg/ml",
    ),
    ("total stressed volume", ("vtot_ml",), "ml"),
]


def register(sub: Any) -> None:
    """Adds the ``cvs`` parser."""
    p = sub.add_parser("cvs", help="cardiovascular model: settled beat and hemodynamic indices")
    p.add_argument(
        "--elastance", choices=ELASTANCES, help="normalized elastance (default stergiopulos)"
    )
    p.add_argument("--hr", type=float, help="heart rate (bpm, default 75)")
    p.add_argument("--delta", type=float, help="disease factor in (0, 1] (default 1, healthy)")
    p.add_argument(
        "--beats", type=int, default=20, help="beats simulated; the last is reported (20)"
    )
    add_key_value_option(
        p, help="any model parameter, e.g. R_S=1.3, r_m=0.02, carotid=false, shapes.atilio.a=1.3"
    )
    p.add_argument(
        "--integrator", choices=METHODS, default="rk4", help="rk4 (default) or dormand_prince"
    )
    p.add_argument("--dt", type=float, default=1e-4, help="RK4 step / adaptive step cap (s, 1e-4)")
    p.add_argument("--json", action="store_true", help="print one JSON object (units in the keys)")
    p.add_argument("--plot", metavar="FILE.png", help="save pressures, volume, flows and PV loop")
    p.add_argument(
        "--espvr",
        metavar="KEY=V1,V2,...",
        help="also run a sweep of one parameter (e.g. r_s=0.8,1,1.3) and fit the ESPVR line",
    )
    p.set_defaults(handler=run)


def summary(args: argparse.Namespace) -> tuple[dict[str, Any], Any]:
    """Runs the model for the parsed ``args``; returns (JSON summary, the beat)."""
    params = build_params(args.overrides, elastance=args.elastance, hr=args.hr, delta=args.delta)
    beat = settled_beat(params, beats=args.beats, method=args.integrator, dt_max=args.dt)
    out: dict[str, Any] = {
        "elastance": beat.params["elastance"],
        "carotid": beat.params["carotid"],
        "delta": beat.params["delta"],
        "beats": args.beats,
        "period_s": beat.period_s,
    }
    out.update(beat.indices)
    out["vtot_initial_ml"] = beat.vtot_initial_ml
    out["vtot_drift_ml"] = beat.vtot_drift_ml
    out["beat_change_max_rel"] = max(
        abs(v - beat.previous[k]) / max(abs(v), 1.0) for k, v in beat.indices.items()
    )
    if args.espvr:
        key, sep, values = args.espvr.partition("=")
        try:
            sweep = [float(v) for v in values.split(",") if v.strip()]
        except ValueError:
            sweep = []
        if not sep or len(sweep) < 2:
            raise ValueError(
                f"invalid input `--espvr`: expected KEY=V1,V2,... with two or more numbers, got {args.espvr!r}"
            )
        pts = []
        for v in sweep:
            b = settled_beat(
                build_params(params, **{key.strip(): v}),
                beats=args.beats,
                method=args.integrator,
                dt_max=args.dt,
            )
            pts.append([b.indices["esv_ml"], b.indices["esp_mmHg"]])
        slope, v_int = espvr_fit(pts)
        out["espvr_parameter"] = key.strip()
        out["espvr_values"] = sweep
        out["espvr_points"] = pts
        out["espvr_slope_mmHg_ml"] = slope
        out["espvr_v_intercept_ml"] = v_int
    return out, beat


def run(args: argparse.Namespace) -> int:
    """Prints the indices (table or JSON) and optionally saves the plot."""
    out, beat = summary(args)
    if args.plot:
        plot_beat(beat, args.plot)
    if args.json:
        print(json.dumps(out))
        return 0
    print(
        f"elastance {out['elastance']}, HR {out['hr_bpm']:g} bpm, delta {out['delta']:g}, "
        f"carotid {'on' if out['carotid'] else 'off'}; beat {args.beats} of {args.beats}"
    )
    for label, keys, unit in _ROWS:
        vals = " / ".join(f"{out[k]:.4g}" for k in keys)
        print(f"{label:<55} {vals}  ({unit})")
    print(f"{'V_tot drift over the run':<55} {out['vtot_drift_ml']:.2e}  (ml)")
    if "espvr_slope_mmHg_ml" in out:
        print(
            f"{'ESPVR over ' + out['espvr_parameter'] + ' sweep: slope / V intercept':<55} "
            f"{out['espvr_slope_mmHg_ml']:.4g} / {out['espvr_v_intercept_ml']:.4g}  (mmHg/ml, ml)"
        )
    if args.plot:
        print(f"plot: {args.plot}")
    return 0
