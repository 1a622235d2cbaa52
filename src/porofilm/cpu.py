"""The CPU cores this process may use, and the number of threads numba kernels run on."""

from __future__ import annotations

import os

from porofilm.validation import check_int_range


def available_cores() -> int:
    """CPU cores this process may run on (its affinity mask where the platform has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:
        return os.cpu_count() or 1


def usable_threads() -> int:
    """The most threads numba kernels can use here: the available cores, within numba's pool."""
    import numba

    return min(available_cores(), numba.config.NUMBA_NUM_THREADS)


def set_kernel_threads(threads: int) -> int:
    """Run numba's parallel kernels on ``threads`` threads (1..:func:`usable_threads`) in the
    calling thread; returns it.

    Several simulations at once should share the cores rather than each take them all: with
    OpenMP threads, two 2-thread runs on a 2-core machine took 210x longer in mechanics than
    two 1-thread runs, threads spinning at each kernel's end for a core held by the other run.
    A run's forces are summed per thread block, so a run resumed on another thread count
    follows its own round-off path.
    """
    import numba

    threads = check_int_range("threads", threads, 1, usable_threads())
    numba.set_num_threads(threads)
    return threads
