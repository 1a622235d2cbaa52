"""A local worker process: ``python -m porofilm.optimize.worker FD THREADS`` serves evaluations
on the socket FD, running numba kernels on THREADS threads."""

from __future__ import annotations

import sys
from multiprocessing.connection import Connection

from porofilm.cpu import set_kernel_threads
from porofilm.optimize.executors import _worker_loop

if __name__ == "__main__":
    set_kernel_threads(int(sys.argv[2]))
    _worker_loop(Connection(int(sys.argv[1])))
