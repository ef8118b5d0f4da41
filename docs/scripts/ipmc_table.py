"""Reproduces the shape of the thesis's Table 6.6: each IPMC link tracks Table 6.5's linear
Carangiform reference under the PID (8.12, 53.36, 0.61) and C_I* = 15.62 / s^0.62 (4 Oustaloup
pairs on [0.001, 100] rad/s, Tustin at 1 ms); IAE and ITAE per link, then the swimming speed of
`ipmc_3link` with the ideal and the achieved joint angles. Rewrites the block between the
`ipmc_table` markers in docs/joint_control.md.

Run: .venv/bin/python docs/scripts/ipmc_table.py
"""

from __future__ import annotations

import re
from pathlib import Path

from flagellum._core import ipmc_robot_run

THESIS = {  # Table 6.6: (IAE C_I, IAE PID, ITAE C_I, ITAE PID) per link
    1: (4.67, 0.68, 434.90, 42.0),
    2: (13.87, 2.28, 1283.50, 140.75),
    3: (18.04, 3.97, 1861.70, 269.74),
}
DOC = Path(__file__).resolve().parents[1] / "joint_control.md"


def table() -> str:
    """The markdown block: Table 6.6 (ours in mm s and mm s^2) and the speeds."""
    pid, fi, ideal = (ipmc_robot_run(c) for c in ("pid", "fi", "ideal"))
    lines = [
        "| link | IAE C_I* ours / thesis | IAE PID ours / thesis "
        "| ITAE C_I* ours / thesis | ITAE PID ours / thesis |",
        "| --- | --- | --- | --- | --- |",
    ]
    for q in (1, 2, 3):
        t = THESIS[q]
        lines.append(
            f"| {q} | {fi['iae'][q - 1] * 1e3:.3g} / {t[0]} "
            f"| {pid['iae'][q - 1] * 1e3:.3g} / {t[1]} "
            f"| {fi['itae'][q - 1] * 1e3:.4g} / {t[2]} "
            f"| {pid['itae'][q - 1] * 1e3:.4g} / {t[3]} |"
        )
    bl = 0.03
    lines += [
        "",
        "Swimming speed of `ipmc_3link`: ideal discretized gait "
        f"{ideal['forward_speed'] * 1e6:.2f} um/s "
        f"({ideal['forward_speed'] / bl:.3g} body lengths/s),",
        f"with the PID's achieved angles {pid['forward_speed'] * 1e6:.2f} um/s, "
        f"with C_I*'s {fi['forward_speed'] * 1e6:.2f} um/s.",
    ]
    return "\n".join(lines)


def main() -> None:
    """Prints the block and writes it into docs/joint_control.md."""
    block = table()
    print(block)
    text = DOC.read_text()
    pat = re.compile(r"(<!-- ipmc_table:begin[^\n]*-->\n).*?(\n<!-- ipmc_table:end -->)", re.S)
    if not pat.search(text):
        raise RuntimeError("ipmc_table markers missing in docs/joint_control.md")
    DOC.write_text(pat.sub(lambda m: m.group(1) + block + m.group(2), text))


if __name__ == "__main__":
    main()
