"""Snapshots of the environments: ``get_state()`` / ``set_state()`` and pickling.

The native part of a snapshot is the core's (``_core.PathEnv.get_state()`` and the
like): the whole Rust state as bytes (config, robot, integrator, episode, random
generator), restored bit for bit. The Python layers add the little they keep
themselves: whether the env was seeded, Gymnasium's ``np_random`` and, for a path
task, the last info. A snapshot is a plain dict of bytes, numbers and dicts, so it
pickles, and restoring it into an environment of the same config continues the
episode exactly (checkpoints, tree search, debugging). Pickling and ``copy.deepcopy``
of the environments go through the same native state, never through a re-created
env. A human-mode window is not part of the state: an unpickled env opens its own.

:func:`get_state` / :func:`set_state` also take an env from ``gymnasium.make``: they
save and restore the ``TimeLimit`` wrapper's step count (and the state of
``OrderEnforcing`` and the env checker) with the env, so a restored episode truncates where the original would have.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

#: The format of the Python layer's snapshot dict.
STATE_VERSION = 1


def rng_state(rng: np.random.Generator | None) -> dict[str, Any] | None:
    """A numpy generator's bit-generator state (a plain dict), or None."""
    return None if rng is None else dict(rng.bit_generator.state)


#: The bit generators a saved ``np_random`` may name (numpy's own).
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "MT19937", "Philox", "SFC64")


def rng_from_state(state: Any, field: str = "state.np_random") -> np.random.Generator | None:
    """The generator :func:`rng_state` saved, or None; ``ValueError`` naming ``field``
    for anything else (only numpy's bit generators are built, never another name)."""
    if state is None:
        return None
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in _BIT_GENERATORS:
        raise ValueError(
            f"invalid input `{field}`: expected a numpy bit-generator state "
            f"({', '.join(_BIT_GENERATORS)}) or None, got {str(state)[:80]}"
        )
    bit_generator = getattr(np.random, name)()
    try:
        bit_generator.state = state
    except (TypeError, ValueError, KeyError, OverflowError) as e:
        raise ValueError(f"invalid input `{field}`: not a valid {name} state ({e})") from e
    return np.random.Generator(bit_generator)


def _present(state: dict[str, Any], key: str) -> Any:
    if key not in state:
        raise ValueError(
            f"invalid input `state`: expected the dict get_state() returns (no `{key}`)"
        )
    return state[key]


def _optional_int(state: dict[str, Any], key: str) -> int | None:
    v = _present(state, key)
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ValueError(f"invalid input `state.{key}`: expected an int or None, got {v!r:.80}")
    return int(v)


def _checked_bool(state: dict[str, Any], key: str) -> bool:
    v = _present(state, key)
    if not isinstance(v, (bool, np.bool_)):
        raise ValueError(f"invalid input `state.{key}`: expected a bool, got {v!r:.80}")
    return bool(v)


def _native_bytes(state: dict[str, Any]) -> bytes:
    v = state["native"]
    if not isinstance(v, (bytes, bytearray, memoryview)):
        raise ValueError(f"invalid input `state.native`: expected bytes, got {type(v).__name__}")
    return bytes(v)


def check_python_state(
    state: dict[str, Any], current: dict[str, Any], base: tuple[str, ...]
) -> dict[str, Any]:
    """The Python layer's entries of ``state``, checked against the live object's own
    (``current``, from ``_python_state()``): the same keys, each of the same type; a
    missing or extra key (other than ``base``) is a ``ValueError`` naming it."""
    extra = sorted(set(state) - set(current) - set(base))
    if extra:
        raise ValueError(f"invalid input `state.{str(extra[0])[:40]}`: unknown entry")
    out = {}
    for key, value in current.items():
        _present(state, key)
        got = state[key]
        if key.startswith("np_random"):  # checked by rng_from_state / _optional_int
            out[key] = got
            continue
        if value is not None and not isinstance(got, type(value)):
            raise ValueError(
                f"invalid input `state.{key}`: expected {type(value).__name__}, got "
                f"{type(got).__name__}"
            )
        if isinstance(got, list) and not all(isinstance(x, dict) for x in got):
            raise ValueError(f"invalid input `state.{key}`: expected a list of dicts")
        out[key] = got
    return out


def check_state(state: Any, kind: str) -> dict[str, Any]:
    """``state`` as a snapshot dict of ``kind``, or ``ValueError`` naming ``state``."""
    if not isinstance(state, dict) or "native" not in state:
        raise ValueError(
            f"invalid input `state`: expected the dict get_state() returns, got "
            f"{type(state).__name__}"
        )
    if state.get("kind") != kind or state.get("version") != STATE_VERSION:
        raise ValueError(
            f"invalid input `state`: a snapshot of {str(state.get('kind'))[:60]!r} (version "
            f"{str(state.get('version'))[:20]!r}), expected {kind!r} (version {STATE_VERSION})"
        )
    return state


#: The entries of every env's and every batch's snapshot dict.
_ENV_KEYS = ("kind", "version", "native", "seeded", "np_random", "np_random_seed")
_BATCH_KEYS = ("kind", "version", "native", "started")


class EnvSnapshot:
    """``get_state`` / ``set_state`` and pickling of a single env whose native env is
    ``self._env`` (mixed into :class:`SwimEnv` and the path tasks)."""

    _env: Any
    _seeded: bool
    _np_random: np.random.Generator | None
    _np_random_seed: int | None
    _viewer: Any

    def _python_state(self) -> dict[str, Any]:
        """The Python layer's own episode state (the subclass adds to it)."""
        return {}

    def _restore_python_state(self, state: dict[str, Any]) -> None:
        """Restores :meth:`_python_state` (the subclass restores its own)."""

    def get_state(self) -> dict[str, Any]:
        """The whole state of the environment (the native state as bytes, the seeding
        and the random generators): :meth:`set_state` continues from it bit for bit."""
        return {
            "kind": type(self).__name__,
            "version": STATE_VERSION,
            "native": self._env.get_state(),
            "seeded": self._seeded,
            "np_random": rng_state(self._np_random),
            "np_random_seed": self._np_random_seed,
            **self._python_state(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores :meth:`get_state`'s snapshot, which must come from an environment of
        the same class and config (``ValueError`` naming ``state`` otherwise)."""
        # Everything is checked before anything is restored (issue 24): a bad entry
        # leaves the env as it was. The native env checks its bytes itself and either
        # restores them whole or raises.
        state = check_state(state, type(self).__name__)
        native = _native_bytes(state)
        seeded = _checked_bool(state, "seeded")
        rng = rng_from_state(_present(state, "np_random"))
        seed = _optional_int(state, "np_random_seed")
        own = check_python_state(state, self._python_state(), _ENV_KEYS)
        self._env.set_state(native)
        self._seeded = seeded
        self._np_random = rng
        self._np_random_seed = seed
        self._restore_python_state(own)

    def __getstate__(self) -> dict[str, Any]:
        # The native env pickles itself (its whole state); a window does not travel.
        return {**self.__dict__, "_viewer": None}


class BatchSnapshot:
    """``get_state`` / ``set_state`` of a native batch holder (the vector envs and the
    SB3 adapters, whose :class:`~flagellum.envs.vector.NativeBatch` is ``self._batch``):
    every robot's state, the autoresets pending and whether the batch was started."""

    _batch: Any
    _started: bool

    def _python_state(self) -> dict[str, Any]:
        """The Python layer's own state (the subclass adds to it)."""
        return {}

    def _restore_python_state(self, state: dict[str, Any]) -> None:
        """Restores :meth:`_python_state` (the subclass restores its own)."""

    def get_state(self) -> dict[str, Any]:
        """The whole state of every environment of the batch: :meth:`set_state`
        continues from it bit for bit (the thread count stays the restoring batch's)."""
        return {
            "kind": type(self).__name__,
            "version": STATE_VERSION,
            "native": self._batch.native.get_state(),
            "started": self._started,
            **self._python_state(),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restores :meth:`get_state`'s snapshot, which must come from a batch of the same
        class, size and config (``ValueError`` naming ``state`` otherwise)."""
        state = check_state(state, type(self).__name__)
        native = _native_bytes(state)
        started = _checked_bool(state, "started")
        own = check_python_state(state, self._python_state(), _BATCH_KEYS)
        if "np_random" in own:
            rng_from_state(own["np_random"])
        if "np_random_seed" in own:
            _optional_int(own, "np_random_seed")
        self._batch.native.set_state(native)
        self._started = started
        self._restore_python_state(own)


#: The state ``gymnasium.make``'s wrappers keep of an episode, by wrapper class (the
#: attributes a Gymnasium version has; the env checker's are which checks it has run).
_WRAPPER_STATE: dict[type, tuple[str, ...]] = {
    gym.wrappers.TimeLimit: ("_elapsed_steps",),
    gym.wrappers.OrderEnforcing: ("_has_reset",),
    gym.wrappers.PassiveEnvChecker: (
        "checked_reset",
        "checked_step",
        "checked_render",
        "checked_data_reuse",
        "_previous_data",
    ),
}


def _wrappers(env: gym.Env) -> list[gym.Wrapper]:
    """The wrappers around ``env``, outermost first."""
    out = []
    while isinstance(env, gym.Wrapper):
        out.append(env)
        env = env.env
    return out


def _wrapper_name(w: gym.Wrapper) -> str:
    """The wrapper's name in a snapshot: the Gymnasium class it is (a subclass such as
    rl_zoo3's ``PatchedTimeLimit``, which importing rl_zoo3 puts in ``gymnasium.make``'s
    place, is a ``TimeLimit``), else its own class name. So a snapshot taken with rl_zoo3
    imported restores into an env made without it, and the other way round."""
    return next((k.__name__ for k in _WRAPPER_STATE if isinstance(w, k)), type(w).__name__)


def _wrapper_state(w: gym.Wrapper) -> dict[str, Any]:
    names = next((v for k, v in _WRAPPER_STATE.items() if isinstance(w, k)), ())
    return {n: getattr(w, n) for n in names if hasattr(w, n)}


def _flagellum_env(env: gym.Env) -> EnvSnapshot:
    """The flagellum env under ``env``'s wrappers (``ValueError`` for any other env)."""
    base = env.unwrapped
    if not isinstance(base, EnvSnapshot):
        raise ValueError(
            f"invalid input `env`: {type(base).__name__} has no get_state(); expected a "
            f"flagellum environment"
        )
    return base


def get_state(env: gym.Env) -> dict[str, Any]:
    """The state of a flagellum env, bare or from ``gymnasium.make`` (with the step count
    of its ``TimeLimit`` and whether ``OrderEnforcing`` saw a reset); restore it with
    :func:`set_state`."""
    return {
        "env": _flagellum_env(env).get_state(),
        "wrappers": [(_wrapper_name(w), _wrapper_state(w)) for w in _wrappers(env)],
    }


def set_state(env: gym.Env, state: dict[str, Any]) -> None:
    """Restores :func:`get_state`'s snapshot into ``env`` (the same wrappers and config)."""
    if not isinstance(state, dict) or "env" not in state or "wrappers" not in state:
        raise ValueError("invalid input `state`: expected the dict get_state(env) returns")
    base = _flagellum_env(env)
    chain = _wrappers(env)
    names = [_wrapper_name(w) for w in chain]
    saved = [name for name, _ in state["wrappers"]]
    if names != saved:
        raise ValueError(
            f"invalid input `state`: saved through the wrappers {saved}, this env has {names}"
        )
    # Checked before anything is restored: only the attributes `_WRAPPER_STATE` names
    # (never `_max_episode_steps`, never a method such as `step`), of the right type.
    for w, (name, attrs) in zip(chain, state["wrappers"], strict=True):
        allowed = next((v for k, v in _WRAPPER_STATE.items() if isinstance(w, k)), ())
        if not isinstance(attrs, dict):
            raise ValueError(f"invalid input `state.wrappers.{name}`: expected a dict")
        for attr, value in attrs.items():
            if attr not in allowed:
                raise ValueError(
                    f"invalid input `state.wrappers.{name}.{str(attr)[:40]}`: not part of "
                    f"a {name}'s saved state (known: {', '.join(allowed) or 'none'})"
                )
            ok_count = (
                isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 0
            )
            if attr == "_elapsed_steps" and not (value is None or ok_count):
                raise ValueError(
                    f"invalid input `state.wrappers.{name}._elapsed_steps`: expected an "
                    f"int >= 0, got {value!r:.40}"
                )
            if (
                attr != "_elapsed_steps"
                and attr != "_previous_data"
                and not isinstance(value, (bool, np.bool_))
            ):
                raise ValueError(
                    f"invalid input `state.wrappers.{name}.{attr}`: expected a bool, got "
                    f"{value!r:.40}"
                )
    base.set_state(state["env"])
    for w, (_, attrs) in zip(chain, state["wrappers"], strict=True):
        for name, value in attrs.items():
            setattr(w, name, value)
