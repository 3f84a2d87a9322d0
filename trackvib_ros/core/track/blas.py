"""One BLAS thread around the small dense linear algebra of the track model.

Two OpenBLAS threads on matrices of 20-150 unknowns are slower than one (measured here:
the ladder track's Floquet analysis 1.1 s with two threads, 60 ms with one).
"""
from __future__ import annotations

import contextlib

try:
    from threadpoolctl import threadpool_limits
except ImportError:  # pragma: no cover - threadpoolctl is a declared dependency
    threadpool_limits = None


def single_blas_thread():
    """Context manager limiting BLAS to one thread (no-op without threadpoolctl)."""
    if threadpool_limits is None:
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")
