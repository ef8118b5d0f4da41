"""Reproduces the cardiovascular-model results of docs/cardio.md.

Tables 6.7/6.8 (printed as Markdown), Figure 6.17 (waveforms), Figure 6.18 (PV loops under
preload R_M and afterload R_S sweeps with the ESPVR line) and Figure 5.10 (the four
normalized elastances). Run from the repository root after ``make build``:

    .venv/bin/python docs/scripts/cardio_report.py
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from flagellum import cardio

IMG = Path(__file__).resolve().parents[1] / "img"

# Thesis Tables 6.7 and 6.8: (label, our key, thesis model value, clinical range)
TABLE_67 = [
    ("Heart rate (bpm)", "hr_bpm", 68, "50 - 90"),
    ("Systolic AP (mmHg)", "ap_sys_mmHg", 112, "90 - 140"),
    ("Diastolic AP (mmHg)", "ap_dia_mmHg", 77, "60 - 90"),
    ("Mean AP (mmHg)", "ap_mean_mmHg", 92, "70 - 105"),
    ("Cardiac output (l/min)", "co_l_min", 5.90, "4 - 8"),
    ("Stroke volume (ml)", "sv_ml", 78.71, "60 - 100"),
]
TABLE_68 = [
    ("Systolic LVP (mmHg)", "lvp_max_mmHg", 117, "100 - 140"),
    ("Diastolic LVP (mmHg)", "lvp_ed_mmHg", 7, "4 - 15"),
    ("Max LVV (ml)", "lvv_max_ml", 137, "77 - 195"),
    ("Min LVV (ml)", "lvv_min_ml", 67, "19 - 72"),
    ("Systolic LAP (mmHg)", "lap_max_mmHg", 12, "~ 12"),
    ("Diastolic LAP (mmHg)", "lap_min_mmHg", 7, "~ 12"),
]
R_M_SWEEP = (0.005, 0.02, 0.05, 0.1)
R_S_SWEEP = (0.8, 1.0, 1.3, 1.6)


def tables(beats: dict[str, cardio.SettledBeat]) -> None:
    kinds = list(beats)
    for name, rows in (("Table 6.7", TABLE_67), ("Table 6.8", TABLE_68)):
        print(f"\n{name}\n")
        print("| index | " + " | ".join(kinds) + " | thesis model | clinical |")
        print("| --- |" + " --- |" * (len(kinds) + 2))
        for label, key, thesis, rng in rows:
            ours = " | ".join(f"{beats[k].indices[key]:.4g}" for k in kinds)
            print(f"| {label} | {ours} | {thesis} | {rng} |")
    print("\nAoP (ascending aorta x4) sys/dia/mean, EF, V_tot:")
    for k, b in beats.items():
        i = b.indices
        print(
            f"  {k}: {i['aop_sys_mmHg']:.1f}/{i['aop_dia_mmHg']:.1f}/{i['aop_mean_mmHg']:.1f} mmHg, "
            f"EF {i['ef_percent']:.1f} %, LVP min {i['lvp_min_mmHg']:.2f}, "
            f"LCP {i['lcp_max_mmHg']:.1f}/{i['lcp_min_mmHg']:.1f}/{i['lcp_mean_mmHg']:.1f}, "
            f"LCF {i['lcf_max_ml_s']:.1f}/{i['lcf_min_ml_s']:.1f}/{i['lcf_mean_ml_s']:.2f} ml/s, "
            f"V_tot {i['vtot_ml']:.6f} ml (drift {b.vtot_drift_ml:.1e})"
        )


def waveforms(beat: cardio.SettledBeat) -> None:
    w, t = beat.waveforms, beat.waveforms["t"]
    fig, ax = plt.subplots(1, 3, figsize=(14, 4))
    for key, lab in (
        ("lvp", "LVP"),
        ("aop", "AoP (x4)"),
        ("ap", "AP (x3)"),
        ("lap", "LAP"),
        ("lcp", "LCP"),
    ):
        ax[0].plot(t, w[key], label=lab)
    ax[0].set(xlabel="t (s)", ylabel="mmHg", title="pressures")
    ax[0].legend(fontsize=8)
    ax[1].plot(t, w["lvv"], "k")
    ax[1].set(xlabel="t (s)", ylabel="ml", title="LV volume")
    ax[2].plot(t, w["f"], label="aortic flow x5")
    ax[2].plot(t, w["lcf"], label="carotid flow x7")
    ax[2].axhline(0, color="0.7", lw=0.5)
    ax[2].set(xlabel="t (s)", ylabel="ml/s", title="flows")
    ax[2].legend(fontsize=8)
    fig.suptitle("Settled beat (beat 20), Stergiopulos elastance, Table 5.5 parameters")
    fig.tight_layout()
    fig.savefig(IMG / "cardio_waveforms.png", dpi=110)
    plt.close(fig)


def sweeps() -> None:
    fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
    for a, (key, values, title) in zip(
        ax,
        (("r_m", R_M_SWEEP, "(a) preload: R_M"), ("r_s", R_S_SWEEP, "(b) afterload: R_S")),
        strict=True,
    ):
        pts = []
        for v in values:
            b = cardio.settled_beat({key: v})
            w, i = b.waveforms, b.indices
            a.plot(
                w["lvv"],
                w["lvp"],
                label=f"{key.upper()} = {v:g}: SV {i['sv_ml']:.1f}, EDV {i['lvv_max_ml']:.1f}",
            )
            a.plot(i["esv_ml"], i["esp_mmHg"], "ko", ms=4)
            pts.append((i["esv_ml"], i["esp_mmHg"]))
        slope, v_int = cardio.espvr_fit(pts)
        vv = np.linspace(v_int, max(p[0] for p in pts) + 10, 10)
        a.plot(
            vv,
            slope * (vv - v_int),
            "k--",
            label=f"ESPVR fit: {slope:.3f} mmHg/ml, V = {v_int:.1f} ml at 0",
        )
        print(
            f"{title}: ESPVR slope {slope:.4f} mmHg/ml, intercept {v_int:.2f} ml; points {np.round(pts, 2).tolist()}"
        )
        a.set(xlabel="LVV (ml)", ylabel="LVP (mmHg)", title=title, xlim=(0, 150), ylim=(0, 135))
        a.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(IMG / "cardio_pv_sweeps.png", dpi=110)
    plt.close(fig)


def elastances() -> None:
    t = np.linspace(0, 2.5, 2001)
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for kind in cardio.ELASTANCES:
        e = cardio.normalized_elastance(kind, t)
        ax.plot(t, e, label=f"{kind} (peak {e.max():.3f} at t_n = {t[e.argmax()]:.2f})")
    ax.set(xlabel="t_n = t / T_max", ylabel="E_n", title="Normalized elastances (Figure 5.10)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(IMG / "cardio_elastances.png", dpi=110)
    plt.close(fig)


# Table 6.10 (thesis, elastance reference): SAP, DAP, MAP, CO, SV, LVP sys/dia, LVV max/min, LAP sys/dia
TABLE_610 = {
    "fbl": (107.6, 71.2, 83.33, 5.47, 73, 116.2, 6.42, 138, 65, 13.12, 8.74),
    "fbl-fd": (108.2, 71.56, 83.77, 5.50, 73.34, 117, 6.15, 138.2, 64.96, 13.05, 8.5),
    "pid": (107.8, 71.28, 83.45, 5.48, 73.1, 116.2, 6.16, 138.3, 65.21, 13.03, 8.56),
    "fpd": (107, 71.05, 83, 5.44, 72.57, 115.1, 6.58, 137.9, 65.33, 13.04, 8.79),
}
KEYS_610 = (
    "ap_sys_mmHg",
    "ap_dia_mmHg",
    "ap_mean_mmHg",
    "co_l_min",
    "sv_ml",
    "lvp_max_mmHg",
    "lvp_ed_mmHg",
    "lvv_max_ml",
    "lvv_min_ml",
    "lap_max_mmHg",
    "lap_min_mmHg",
)


def platform() -> None:
    print("\nTable 6.10 (ours / thesis)\n")
    print(
        "| reference | controller | SAP | DAP | MAP | CO | SV | LVP sys | LVP dia | LVV max | LVV min | LAP sys | LAP dia | MSE (mmHg^2) |"
    )
    print("| --- | --- |" + " --- |" * 12)
    fig, ax = plt.subplots(1, 2, figsize=(13, 4.2))
    for a, ref in zip(ax, ("elastance", "electrical"), strict=True):
        for c in cardio.CONTROLLERS:
            b = cardio.platform_beat(platform={"controller": c, "reference": ref})
            i = b.indices
            cells = " | ".join(
                f"{i[k]:.4g} / {t:g}" if ref == "elastance" else f"{i[k]:.4g}"
                for k, t in zip(KEYS_610, TABLE_610[c], strict=True)
            )
            print(f"| {ref} | {c} | {cells} | {b.mse_mmHg2:.3g} |")
            w = b.waveforms
            if c == cardio.CONTROLLERS[0]:
                a.plot(w["t"], w["lvp_ref"], "k--", lw=1.2, label="reference (FBL run)")
            a.plot(w["t"], w["lvp"], label=f"{c} (MSE {b.mse_mmHg2:.3g})")
        a.set(xlabel="t (s)", ylabel="LVP (mmHg)", title=f"reference from the {ref}")
        a.legend(fontsize=8)
    fig.suptitle("Platform LVP tracking, settled beat (Figures 6.19-6.21)")
    fig.tight_layout()
    fig.savefig(IMG / "cardio_platform.png", dpi=110)
    plt.close(fig)


def main() -> None:
    IMG.mkdir(exist_ok=True)
    beats = {k: cardio.settled_beat({"elastance": k}) for k in cardio.ELASTANCES}
    tables(beats)
    waveforms(beats["stergiopulos"])
    sweeps()
    elastances()
    for d in (0.8, 0.6):
        i = cardio.settled_beat({"delta": d}).indices
        print(
            f"delta {d}: SV {i['sv_ml']:.2f} ml, MAP {i['ap_mean_mmHg']:.1f} mmHg, LVP max {i['lvp_max_mmHg']:.1f}"
        )
    off = cardio.settled_beat({"carotid": False}).indices
    print(
        f"carotid off: SV {off['sv_ml']:.2f} ml, AP {off['ap_sys_mmHg']:.1f}/{off['ap_dia_mmHg']:.1f}, V_tot {off['vtot_ml']:.3f}"
    )
    platform()


if __name__ == "__main__":
    main()
