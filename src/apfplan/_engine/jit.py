"""The time numba spends on one-off work: compiling a kernel, or loading it from its cache.

numba holds its compiler lock while it compiles a kernel for new argument types and
while it loads one from its on-disk cache; a call to a kernel already in memory does not
take it. A :class:`numba.core.event.TimingListener` on the lock's event
(``numba:compiler_lock``, numba's event API) adds up the wall time of the outermost
holds, so the planners can leave that one-off work out of their clocks and report it
beside them: a clock around a call, less :func:`jit_seconds`' growth over it, is the
call's time with warm kernels.
"""

from __future__ import annotations

from numba.core import event

# numba's event API is not annotated
_LOCK = event.TimingListener()  # type: ignore[no-untyped-call]
event.register("numba:compiler_lock", _LOCK)  # type: ignore[no-untyped-call]


def jit_seconds() -> float:
    """Wall time this process has spent compiling kernels or loading them from numba's
    cache since this module was imported, s (0.0 with ``NUMBA_DISABLE_JIT=1``)."""
    return float(_LOCK.duration) if _LOCK.done else 0.0
