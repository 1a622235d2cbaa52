"""Parallel kernels with a one-thread twin: the same source compiled without ``parallel``.

Entering a parallel region costs the calling thread a wait for a worker, and under numba's
workqueue layer on a loaded machine that wait (0.1-0.2 ms of wall time a call, which CPU time
does not show) can exceed a small kernel's work (docs/performance.md, "One-thread passes
outside a parallel region"). A run whose kernels have one thread calls the twin instead.
"""

from __future__ import annotations

import types

import numba
from numba import njit


def parallel_kernel(one_thread=None, **options):
    """Decorator: compile the function with ``parallel=True`` (returned) and without it, as the
    returned kernel's ``one_thread`` attribute, where ``prange`` runs as ``range``; or take
    ``one_thread``, a compiled function of the same arguments and results written for one
    thread, as that attribute.

    For kernels without fast-math flags and without a reduction across a ``prange``: both then
    compile to the same IEEE operations in the same order and give the same bits. Arithmetic
    that needs fast-math flags goes in the functions such a kernel calls, compiled once and
    shared by both (``forces.particle_forces`` and its ``_block_forces``). The twin's qualified
    name ends in ``_one_thread``, so that numba caches the two apart.
    """
    if "parallel" in options or "fastmath" in options:
        raise ValueError("parallel_kernel sets parallel itself and takes no fastmath")

    def decorate(py_func):
        kernel = njit(cache=True, parallel=True, **options)(py_func)
        if one_thread is not None:
            kernel.one_thread = one_thread
            return kernel
        twin = types.FunctionType(py_func.__code__, py_func.__globals__, py_func.__name__, py_func.__defaults__,
                                  py_func.__closure__)
        twin.__qualname__ = f"{py_func.__qualname__}_one_thread"
        twin.__doc__ = py_func.__doc__
        kernel.one_thread = njit(cache=True, **options)(twin)
        return kernel

    return decorate


def kernel_for(kernel, threads: int):
    """``kernel.one_thread`` for kernels running on ``threads`` == 1, else ``kernel`` (a
    :func:`parallel_kernel`)."""
    return kernel.one_thread if threads == 1 else kernel


def for_kernel_threads(kernel):
    """:func:`kernel_for` the calling thread's numba kernel threads (about 1.5 us to ask;
    a caller in a per-step loop keeps the count it read at a neighbour-list build)."""
    return kernel_for(kernel, numba.get_num_threads())
