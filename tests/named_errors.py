"""``raises_named``: the check the hardening tests share, that a ``ValueError`` names its field."""

from __future__ import annotations

import pytest


def raises_named(field: str, *also: str, prefix: bool = False, max_len: int = 400):
    """pytest.raises(ValueError) whose message names `field` (backquoted; with ``prefix``,
    any name that starts with it, e.g. `options.x` for `options`), contains each of
    ``also`` and stays under ``max_len`` characters."""
    name = f"`{field}" if prefix else f"`{field}`"

    class _Check:
        def __enter__(self):
            self._cm = pytest.raises(ValueError)
            self.info = self._cm.__enter__()
            return self.info

        def __exit__(self, *exc):
            out = self._cm.__exit__(*exc)
            msg = str(self.info.value)
            assert name in msg, msg
            for s in also:
                assert s in msg, msg
            assert len(msg) < max_len, msg
            return out

    return _Check()
