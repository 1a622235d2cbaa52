"""The CPU cores this process may use, and the number of threads numba kernels run on."""

from __future__ import annotations

import os

from porofilm.validation import check_int_range

PARTICLES_PER_THREAD = 16384
"""Automatic thread choice: one kernel thread per this many particles (at least one). Below
two such blocks a parallel kernel launch costs more than it saves, and on a shared machine
each launch ends in a barrier that waits for a core another process may hold."""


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
    calling thread; returns it. For a simulation this is the most its automatic choice may use
    (:class:`KernelThreads`).

    Several simulations at once should share the cores rather than each take them all: with
    OpenMP threads, two 2-thread runs on a 2-core machine took 210x longer in mechanics than
    two 1-thread runs, threads spinning at each kernel's end for a core held by the other run.
    Results do not depend on the thread count.
    """
    import numba

    threads = check_int_range("threads", threads, 1, usable_threads())
    numba.set_num_threads(threads)
    return threads


def automatic_threads(particles: int, cap: int) -> int:
    """Kernel threads for ``particles`` particles, at most ``cap``: one per
    :data:`PARTICLES_PER_THREAD` particles, at least one."""
    return max(1, min(int(cap), int(particles) // PARTICLES_PER_THREAD))


class KernelThreads:
    """The numba thread count of one run, set in the calling thread while the run advances.

    ``fixed``: a thread count; None: :func:`automatic_threads` of the particle count, capped by
    the calling thread's numba thread count when the run starts. Used as a context manager,
    it restores that count at the end.
    """

    def __init__(self, fixed: int | None):
        self.fixed = fixed
        self.current: int | None = None
        self.previous = 1
        self.cap = 1

    def __enter__(self) -> KernelThreads:
        import numba

        self.previous = numba.get_num_threads()
        self.cap = self.previous
        return self

    def adapt(self, particles: int) -> int:
        """Set (if it changed) and return the thread count for ``particles`` particles."""
        import numba

        wanted = self.fixed if self.fixed is not None else automatic_threads(particles, self.cap)
        wanted = min(wanted, numba.config.NUMBA_NUM_THREADS)
        if wanted != self.current:
            numba.set_num_threads(wanted)
            self.current = wanted
        return wanted

    def __exit__(self, *exc) -> None:
        import numba

        numba.set_num_threads(self.previous)
