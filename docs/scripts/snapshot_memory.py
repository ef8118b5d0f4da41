"""Snapshot size and memory of a VesselNavigation batch (docs/reliability.md, issue 24
item 8): the pickle of 1 and 64 envs, the pickle of N envs, the RSS a fresh batch and
an unpickled one add, the process's peak RSS.

    .venv/bin/python docs/scripts/snapshot_memory.py [N]
"""

from __future__ import annotations

import gc
import pickle
import resource
import sys

from flagellum.envs.path_vector import VesselNavigationVectorEnv


def rss() -> float:
    """Resident set size (MB)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * resource.getpagesize() / 1e6


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    for m in (1, 64):
        v = VesselNavigationVectorEnv(num_envs=m)
        v.reset(seed=0)
        print(f"pickle of {m} env(s): {len(pickle.dumps(v)):,} B")
        v.close()
    gc.collect()
    r0 = rss()
    v = VesselNavigationVectorEnv(num_envs=n)
    v.reset(seed=0)
    fresh = rss() - r0
    blob = pickle.dumps(v)
    print(f"{n} envs: pickle {len(blob):,} B ({len(blob) / n / 1e3:.1f} kB per env)")
    r1 = rss()
    w = pickle.loads(blob)
    unpickled = rss() - r1
    print(
        f"{n} envs: RSS added by a fresh batch {fresh:.1f} MB, by unpickling it {unpickled:.1f} MB"
    )
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    print(f"peak RSS {peak:.0f} MB")
    del w


if __name__ == "__main__":
    main()
