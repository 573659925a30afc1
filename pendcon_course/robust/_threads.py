"""Single-threaded BLAS for the small dense problems of this package.

The matrices here are 10-60 states: a multithreaded BLAS spends more time waking threads than
computing (measured: SB10AD on the 12-state Fig. 4.1 plant 21 ms per call with 2 OpenBLAS threads on a
loaded machine, 3 ms with one). :func:`single_thread` limits BLAS to one thread inside a ``with``
block if ``threadpoolctl`` is installed, and does nothing otherwise.
"""
from __future__ import annotations

import contextlib

__all__ = ["single_thread"]


def single_thread():
    """Context manager: BLAS/OpenMP limited to one thread (no-op without threadpoolctl)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        return contextlib.nullcontext()
    return threadpool_limits(limits=1)
