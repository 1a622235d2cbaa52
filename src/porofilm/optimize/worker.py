"""A local worker process: ``python -m porofilm.optimize.worker FD`` serves evaluations on FD."""

from __future__ import annotations

import sys
from multiprocessing.connection import Connection

from porofilm.optimize.executors import _worker_loop

if __name__ == "__main__":
    _worker_loop(Connection(int(sys.argv[1])))
