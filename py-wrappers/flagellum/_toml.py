"""``tomllib`` (Python >= 3.11) or its backport ``tomli`` (Python 3.10: a dependency there)."""

import sys

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["tomllib"]
