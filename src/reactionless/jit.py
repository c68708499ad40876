"""Compiled kernels of the hot path (issue 13): ``numba`` in nopython mode, cached on disk.

:func:`kernel` compiles a function of plain floats and NumPy arrays with ``numba.njit``. The
machine code is cached (``cache=True``) so that only the first run on a machine pays the
compilation (seconds); later processes load it in milliseconds. Where the cache is written:
numba's own rules, first match wins: ``NUMBA_CACHE_DIR`` if set, else the ``__pycache__`` beside
the source when writable (a source tree, an editable install), else the user-wide cache
(``~/.cache/numba``; a read-only ``site-packages``). When none of them can be used, the kernel is
compiled in every process instead (still correct, only slower to start), never an error.

No ``fastmath``: the kernels keep IEEE semantics (no reassociation, NaN and inf propagate as in
NumPy), so a kernel's result depends on its inputs alone, bit for bit (the planner's determinism).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numba

__all__ = ["kernel"]

F = TypeVar("F", bound=Callable[..., Any])


def kernel(fn: F) -> F:
    """``numba.njit(cache=True)(fn)``, or ``numba.njit(fn)`` where no cache locator is usable
    (the module docstring)."""
    try:
        return numba.njit(cache=True)(fn)  # type: ignore[return-value]
    except RuntimeError:  # "cannot cache function ...: no locator available"
        return numba.njit(fn)  # type: ignore[return-value]
