"""A local worker process: ``python -m porofilm.optimize.worker FD THREADS`` serves evaluations
on the socket FD, running numba kernels on THREADS threads."""

from __future__ import annotations

import sys
from multiprocessing.connection import Connection

import numba

from porofilm.optimize.executors import _worker_loop

if __name__ == "__main__":
    numba.set_num_threads(min(int(sys.argv[2]), numba.config.NUMBA_NUM_THREADS))
    _worker_loop(Connection(int(sys.argv[1])))
