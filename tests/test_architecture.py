"""The layering docs/architecture.md states, checked against the code: the Rust core's
modules use only those above them in its table, and the Python package has no import
cycle (imports inside functions included)."""

from __future__ import annotations

import ast
import re
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CORE = ROOT / "rust-env" / "flagellum-core" / "src"
PACKAGE = ROOT / "py-wrappers" / "flagellum"
#: The one upward edge the architecture page names: `config` re-exports swimmer::params.
ALLOWED_UPWARD = {("config", "swimmer")}


def core_order() -> list[str]:
    """The core's modules, bottom-up, from the architecture page's table."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("## The core", 1)[1].split("\n## ", 1)[0]
    names = re.findall(r"^\| `([a-z_]+)(?:\.rs|/)` \|", section, flags=re.M)
    assert len(names) >= 10, names
    return names


def rust_files(module: str) -> list[Path]:
    d = CORE / module
    return sorted(d.rglob("*.rs")) if d.is_dir() else [CORE / f"{module}.rs"]


def test_the_table_lists_every_core_module() -> None:
    listed = set(core_order())
    on_disk = {p.stem for p in CORE.iterdir() if p.suffix == ".rs" or p.is_dir()}
    on_disk -= {"lib"}
    assert listed == on_disk


def test_core_modules_use_only_those_above_them() -> None:
    order = core_order()
    upward = []
    for i, module in enumerate(order):
        later = set(order[i + 1 :])
        for path in rust_files(module):
            for n, line in enumerate(path.read_text().splitlines(), 1):
                if line.lstrip().startswith("//"):
                    continue
                for used in re.findall(r"crate::([a-z_]+)", line):
                    if used in later and (module, used) not in ALLOWED_UPWARD:
                        upward.append(f"{path.relative_to(CORE)}:{n}: {module} -> {used}")
    assert not upward, "\n".join(upward)


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def is_submodule(dotted: str) -> bool:
    """A module file of any kind (``.py``, a stub, the compiled extension) or a package."""
    *pkg, last = dotted.split(".")
    d = PACKAGE.parent.joinpath(*pkg)
    return (d / last).is_dir() or any(d.glob(f"{last}.*"))


def python_imports() -> dict[str, set[str]]:
    """Module -> the package modules it imports, at any depth of its code."""
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = defaultdict(set)
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = package.split(".")
                    base = parts[: len(parts) - (node.level - 1)]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                for alias in node.names:
                    sub = f"{stem}.{alias.name}"
                    if sub in files:
                        targets.append(sub)
                    elif not is_submodule(sub) and stem in files:
                        # A name defined in `stem` (a compiled submodule such as
                        # `_core` is no edge to the package's own code).
                        targets.append(stem)
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names if a.name in files]
            graph[name].update(t for t in targets if t != name)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_python_package_has_no_import_cycle() -> None:
    graph = python_imports()
    assert len(graph) > 30
    assert cycles(graph) == []


def test_the_cycle_check_finds_a_cycle() -> None:
    """The check can fail: a two-module loop and a three-module loop are found."""
    g = {"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"e"}, "e": {"c"}, "f": {"a"}}
    assert cycles(g) == [["a", "b"], ["c", "d", "e"]]
