"""The env docstrings' observation and info tables, generated from the core's tables
(``_core.obs_table``, ``_core.info_schema``), so the documentation, the names and the
bounds come from one place and cannot drift apart."""

from __future__ import annotations

from .. import _core
from ._info import InfoSchema


def _index(fixed: int, per_joint: int) -> str:
    """The index ``fixed + per_joint * J`` written symbolically."""
    if per_joint == 0:
        return str(fixed)
    j = "J" if per_joint == 1 else f"{per_joint}J"
    return j if fixed == 0 else f"{fixed}+{j}"


def _bound(low: float, high: float) -> str:
    def num(v: float) -> str:
        return "pi" if abs(v - 3.14159265) < 1e-6 else f"{v:g}"

    return f"[0, {num(high)}]" if low == 0.0 else num(high)


def obs_doc_table(task: str) -> str:
    """The observation table of ``task`` ("swim" or "path") as Markdown rows: index
    (symbolic in the joint count J), name, meaning, unit, bound."""
    rows = ["| index | name | observation | unit | bound |", "| --- | --- | --- | --- | --- |"]
    fixed, per_joint = 0, 0
    for name, group, doc, unit, low, high in _core.obs_table(task):
        bound = _bound(low, high)
        doc = doc.replace("|", "\\|")
        if group == "per_joint":
            first = _index(fixed, per_joint)
            last = _index(fixed - 1, per_joint + 1)
            rows.append(f"| {first} .. {last} | ``{name}_k`` | {doc} | {unit} | {bound} |")
            per_joint += 1
            continue
        label = f"{doc} (VesselNavigation only)" if group == "vessel" else doc
        rows.append(f"| {_index(fixed, per_joint)} | ``{name}`` | {label} | {unit} | {bound} |")
        fixed += 1
    return "\n".join("    " + r for r in rows)


def info_doc_table(task: str) -> str:
    """The info table of ``task`` ("swim" or "path") as Markdown rows: key, type, meaning."""
    schema = InfoSchema(task)
    rows = ["| key | type | meaning |", "| --- | --- | --- |"]
    for key, kind in schema.fields:
        doc = schema.docs[key].replace("|", "\\|")
        rows.append(f"| ``{key}`` | {kind} | {doc} |")
    return "\n".join("    " + r for r in rows)
