"""The thread policy: how many threads torch and the native batch get, chosen together.

Training alternates two kinds of parallel work on the same cores: the native batch steps
its robots on a rayon pool (work-stealing: a worker that the OS deschedules loses only its
own share), and torch runs the policy's forward and backward passes on its OpenMP pool
(static chunks and a spinning barrier: one descheduled thread stalls every op for a
scheduler time slice). Both pools alive at once oversubscribe the cores: torch's idle
OpenMP workers spin for a while after each op, on the cores the batch's workers need, and
on a loaded machine each barrier waits for a time slice (a 64x64 layer measured at 4.5 ms
a call under load 3-5, issue 19). The runnable threads while the batch steps are

* the batch's workers: ``env`` when ``env > 1`` (the caller blocks meanwhile), else the
  caller itself;
* torch's ``torch - 1`` OpenMP workers, spinning after the last op;

so the policy is **never oversubscribed** when ``env + torch - 1 <= cores``. The default
gives every core to the batch and one thread to torch (``env = cores, torch = 1``): the
networks here are small (64x64 to 256x256, minibatches of a few thousand rows), which one
thread runs at nearly the speed of two (docs/agents.md, "Training throughput"), and one
torch thread has no barrier to stall. BLAS and OpenMP pools loaded by other libraries
(numpy's OpenBLAS) are held to ``torch`` threads through threadpoolctl when it is installed.

:func:`resolve` picks the counts (explicit values are checked against the rule and
refused, naming the field, when they would oversubscribe); :meth:`ThreadPolicy.apply`
puts the torch and BLAS counts in force; :func:`in_force` reads back what is in force
(``run.json`` records both).
"""

from __future__ import annotations

import os
import sys
from dataclasses import asdict, dataclass
from typing import Any


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity; ``os.cpu_count()`` elsewhere)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class ThreadPolicy:
    """Thread counts for one process that trains or evaluates on a native batch.

    ``cores``: the usable cores; ``env``: the native batch's worker threads (1: the
    caller's thread); ``torch``: torch's intra-op threads (also numpy's BLAS pool);
    ``torch_interop``: torch's inter-op threads (1: SB3 and our runners issue one op at a
    time).
    """

    cores: int
    env: int
    torch: int
    torch_interop: int = 1

    @property
    def runnable(self) -> int:
        """Threads that can be runnable at once while the batch steps (module docstring)."""
        return self.env + self.torch - 1

    @property
    def oversubscribed(self) -> bool:
        """True when more threads can run at once than there are cores."""
        return self.runnable > self.cores

    def as_dict(self) -> dict[str, int]:
        """The counts as a plain mapping (``run.json``)."""
        return asdict(self)

    def apply(self) -> ThreadPolicy:
        """Sets torch's thread counts (if torch is importable) and limits the BLAS/OpenMP
        pools of already loaded libraries (threadpoolctl, if installed); returns self.

        torch's inter-op pool can only be sized before its first parallel work; when that
        has happened, the count in force is kept (:func:`in_force` reports it)."""
        torch = _torch()
        if torch is not None:
            torch.set_num_threads(self.torch)
            if torch.get_num_interop_threads() != self.torch_interop:
                try:
                    torch.set_num_interop_threads(self.torch_interop)
                except RuntimeError:  # already started: only the first call may size it
                    pass
        try:
            from threadpoolctl import threadpool_limits
        except ImportError:
            return self
        # Held for the process's life: the limiter is not used as a context manager.
        threadpool_limits(limits=self.torch, user_api="blas")
        return self


def _torch() -> Any:
    """torch if it is importable (imported on demand: the envs do not need it)."""
    if "torch" in sys.modules:
        return sys.modules["torch"]
    try:
        import torch
    except ImportError:
        return None
    return torch


def _count(name: str, value: Any, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= hi:
        raise ValueError(
            f"invalid config field `{name}`: must be an integer in [1, {hi}], got {value!r}"
        )
    return value


def resolve(
    env: int | None = None,
    torch: int | None = None,
    cores: int | None = None,
    num_envs: int | None = None,
) -> ThreadPolicy:
    """The thread policy for ``cores`` (default: :func:`usable_cores`).

    Unset counts follow the default rule: ``torch = 1`` and ``env = cores`` (at most
    ``num_envs``, when given: a worker without a robot only wakes up), or, when only
    ``torch`` is set, ``env = cores - torch + 1``. Explicit counts that would oversubscribe
    (``env + torch - 1 > cores``) raise ``ValueError`` naming ``threads.env`` /
    ``threads.torch`` and the allowed range.
    """
    cores = usable_cores() if cores is None else _count("threads.cores", cores, 1 << 16)
    if torch is None:
        torch_n = 1
    else:
        torch_n = _count("threads.torch", torch, cores)
    if env is None:
        env_n = max(1, cores - torch_n + 1)
        if num_envs is not None:
            env_n = max(1, min(env_n, int(num_envs)))
    else:
        env_n = _count("threads.env", env, cores)
        if env_n + torch_n - 1 > cores:
            field = "threads.torch" if torch is not None else "threads.env"
            allowed = cores - (env_n if torch is not None else torch_n) + 1
            raise ValueError(
                f"invalid config field `{field}`: env {env_n} + torch {torch_n} - 1 threads "
                f"would oversubscribe {cores} cores; must be an integer in [1, {allowed}]"
            )
    return ThreadPolicy(cores=cores, env=env_n, torch=torch_n)


def fit_torch_to(env_threads: int, cores: int | None = None) -> int | None:
    """Lowers torch's intra-op threads, if torch is loaded, so that a batch on
    ``env_threads`` workers does not oversubscribe (``env + torch - 1 <= cores``); a count
    that already fits is kept. Returns torch's count in force (None without torch).

    The native batches' SB3 adapters call this when they are built, so that
    ``PPO("MlpPolicy", PathFollowingSB3VecEnv(64))`` is right without any setting."""
    torch = sys.modules.get("torch")
    if torch is None:
        return None
    cores = usable_cores() if cores is None else cores
    fit = max(1, cores - max(1, int(env_threads)) + 1)
    if torch.get_num_threads() > fit:
        torch.set_num_threads(fit)
    return int(torch.get_num_threads())


def in_force(env_threads: int | None = None) -> dict[str, Any]:
    """The thread counts in force now: torch's intra- and inter-op threads, each loaded
    BLAS/OpenMP pool's (threadpoolctl), the batch's ``env_threads`` when given, the usable
    cores and the thread variables of the environment (``OMP_NUM_THREADS``, ...)."""
    out: dict[str, Any] = {"cores": usable_cores()}
    torch = sys.modules.get("torch")
    if torch is not None:
        out["torch"] = int(torch.get_num_threads())
        out["torch_interop"] = int(torch.get_num_interop_threads())
    if env_threads is not None:
        out["env"] = int(env_threads)
    try:
        from threadpoolctl import threadpool_info

        out["pools"] = {
            f"{p['user_api']}:{p['internal_api']}": int(p["num_threads"]) for p in threadpool_info()
        }
    except ImportError:
        pass
    out["variables"] = {
        k: os.environ[k]
        for k in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS", "RAYON_NUM_THREADS")
        if k in os.environ
    }
    return out


def add_arguments(p: Any) -> None:
    """``--env-threads`` and ``--torch-threads`` for a command that trains or evaluates."""
    p.add_argument(
        "--env-threads",
        type=int,
        help="native batch worker threads (default: the usable cores less torch's extra ones)",
    )
    p.add_argument("--torch-threads", type=int, help="torch intra-op threads (default 1)")
