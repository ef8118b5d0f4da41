"""``make wheel``'s check of dist/: one abi3 wheel and one sdist of the same version; the
wheel holds the package, its data (the suites, agent, robot and zoo configs, the tuned LOS
gains, the shipped policies and their index), py.typed, the stub and one extension
(``_core.abi3.so``); the sdist holds every file of the wheel's package (so a build from it
ships the same) and the Rust sources. Prints the wheel's tag and size."""

from __future__ import annotations

import sys
import tarfile
import zipfile
from pathlib import Path

#: Files the wheel must hold (besides every shipped policy of agents/policies/).
WHEEL_NEEDS = (
    "flagellum/py.typed",
    "flagellum/_core.pyi",
    "flagellum/_core.abi3.so",
    "flagellum/_data/configs/benchmarks/sharp.toml",
    "flagellum/_data/configs/benchmarks/los_tuned.json",
    "flagellum/_data/configs/agents/ppo_sharp_joint.toml",
    "flagellum/_data/configs/robots/six_link.toml",
    "flagellum/_data/configs/zoo/ppo.yml",
    "flagellum/_data/policies/index.toml",
)
#: Files the sdist must hold to build (besides every file of the wheel's package).
SDIST_NEEDS = ("Cargo.toml", "Cargo.lock", "rust-env/flagellum-py/Cargo.toml", "pyproject.toml")


def main(dist: str) -> int:
    d = Path(dist)
    wheels = sorted(d.glob("*.whl"))
    sdists = sorted(d.glob("*.tar.gz"))
    if len(wheels) != 1 or len(sdists) != 1:
        sys.exit(f"check_dist: expected one wheel and one sdist in {d}, got {wheels + sdists}")
    wheel, sdist = wheels[0], sdists[0]
    name, version, *tag = wheel.stem.split("-")
    if not tag or not (tag[0] == "cp310" and tag[1] == "abi3"):
        sys.exit(f"check_dist: {wheel.name} is not a cp310-abi3 wheel")
    with zipfile.ZipFile(wheel) as z:
        listed = [n for n in z.namelist() if n.startswith("flagellum/")]
    files = set(listed)
    if len(files) != len(listed):
        sys.exit(f"check_dist: {wheel.name} holds a file twice")
    caches = sorted(f for f in files if "__pycache__" in f or f.endswith(".pyc"))
    if caches:
        sys.exit(f"check_dist: {wheel.name} ships byte-code caches: {caches[:3]}")
    missing = sorted(set(WHEEL_NEEDS) - files)
    if missing:
        sys.exit(f"check_dist: {wheel.name} lacks {missing}")
    exts = sorted(f for f in files if f.endswith(".so"))
    if exts != ["flagellum/_core.abi3.so"]:
        sys.exit(f"check_dist: {wheel.name} has the extensions {exts} (one abi3 expected)")
    repo = Path(__file__).resolve().parents[1]
    zips = {p.name for p in (repo / "agents" / "policies").glob("*.zip")}
    shipped = {Path(f).name for f in files if f.startswith("flagellum/_data/policies/")}
    if not zips <= shipped:
        sys.exit(f"check_dist: {wheel.name} lacks the policies {sorted(zips - shipped)}")
    with tarfile.open(sdist) as t:
        root = f"{name}-{version}/"
        names = {m.name.removeprefix(root) for m in t.getmembers() if m.isfile()}
    pkg = "py-wrappers/flagellum/"
    in_sdist = {n.removeprefix(pkg) for n in names if n.startswith(pkg)}
    lack = sorted(
        f
        for f in files
        if f != "flagellum/_core.abi3.so" and f[len("flagellum/") :] not in in_sdist
    )
    if lack:
        sys.exit(f"check_dist: {sdist.name} lacks {len(lack)} files of the wheel: {lack[:5]}")
    for f in SDIST_NEEDS:
        if f not in names:
            sys.exit(f"check_dist: {sdist.name} lacks {f}")
    mb = wheel.stat().st_size / 1e6
    print(
        f"check_dist: {wheel.name} ({mb:.1f} MB, {len(files)} files), {sdist.name} "
        f"({sdist.stat().st_size / 1e6:.1f} MB): the sdist has every file of the wheel"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "dist"))
