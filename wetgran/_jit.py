"""The one place where numba JIT options live.

Every kernel in :mod:`wetgran.md` is decorated with :data:`jit` (or :func:`jit_options`),
so that caching, fastmath and error-model choices are made here and nowhere else.
Setting ``NUMBA_DISABLE_JIT=1`` turns all kernels into plain Python (used by the test
suite to check the kernels' logic without compilation).
"""
from __future__ import annotations

import numba

#: Options shared by all kernels. ``cache=True`` writes compiled code next to the
#: module so that a second process does not pay the compile time again.
JIT_OPTIONS: dict = dict(nopython=True, cache=True, fastmath=False, error_model="numpy", nogil=True)


def jit_options(**overrides) -> dict:
    """Return the shared JIT options, updated with ``overrides``."""
    opts = dict(JIT_OPTIONS)
    opts.update(overrides)
    return opts


jit = numba.njit(**{k: v for k, v in JIT_OPTIONS.items() if k != "nopython"})

#: Same options, inlined at the numba-IR level into every caller (``inline="always"``):
#: for small helpers called once or more per event with many array arguments, where a
#: real call (argument marshalling and reference counting of each array) costs more than
#: the work; used by the pair-histogram hooks of the event loop.
jit_inline = numba.njit(**{k: v for k, v in jit_options(inline="always").items() if k != "nopython"})
