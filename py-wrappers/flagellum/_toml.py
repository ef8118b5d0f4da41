"""``tomllib`` (Python >= 3.11) or its backport ``tomli`` (Python 3.10: a dependency there),
and :func:`read_toml_input`, the one reader of a TOML file given as an input."""

import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


def read_toml_input(p: Path, what: str) -> dict[str, Any]:
    """The TOML file ``p``, given as the input ``what``; a ValueError naming ``what`` when the
    file does not exist or is not valid TOML."""
    try:
        return tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise ValueError(f"invalid input `{what}`: no such file {p}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"invalid input `{what}`: {p} is not valid TOML: {e}") from None


__all__ = ["read_toml_input", "tomllib"]
