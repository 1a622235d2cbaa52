"""Where evaluations run: in this process, in local worker processes, or on a Dask cluster.

Every executor has the same small interface, used only by the study loop (the only writer
to the study): ``submit(key, objective, params, seed)``, ``poll(timeout) -> [(key,
Outcome)]``, ``abort(key)`` for an evaluation past its time limit, ``capacity`` (how many
may run at once) and ``close()``. Evaluations are wrapped by :func:`evaluate`, which runs on
the worker and measures the wall time and host there.
"""

from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from multiprocessing.connection import Connection
from multiprocessing.connection import wait as wait_connections

from porofilm.cpu import set_kernel_threads, usable_threads
from porofilm.errors import InputError, SchedulerUnreachableError
from porofilm.evaluation import Objective, as_evaluation_result
from porofilm.validation import check_int_range


@dataclass(frozen=True)
class Outcome:
    """What one evaluation gave: a finite value with its info and named quantities
    (:attr:`porofilm.evaluation.EvaluationResult.quantities`), or an error message."""

    value: float | None
    info: Mapping[str, object] = field(default_factory=dict)
    error: str | None = None
    wall_s: float = 0.0
    host: str = ""
    worker: str = ""
    quantities: Mapping[str, float] = field(default_factory=dict)


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"pid:{os.getpid()}"


def evaluate(objective: Objective, params: Mapping[str, int | float], seed: int) -> Outcome:
    """Run ``objective(params, seed)``; an exception or a non-finite value becomes an error."""
    start = time.perf_counter()
    host, worker = socket.gethostname(), _worker_name()
    try:
        result = as_evaluation_result(objective(dict(params), int(seed)))
        value = float(result.value)
    except Exception as exc:  # any failure of the objective is recorded, never raised
        last = traceback.format_exception_only(type(exc), exc)[-1].strip()
        return Outcome(None, {}, last, time.perf_counter() - start, host, worker)
    wall = time.perf_counter() - start
    quantities = dict(result.quantities)
    if not math.isfinite(value):
        return Outcome(None, dict(result.info), f"objective returned {value}", wall, host, worker, quantities)
    return Outcome(value, dict(result.info), None, wall, host, worker, quantities)


def _evaluate_on_threads(threads: int, objective: Objective, params: Mapping[str, int | float], seed: int) -> Outcome:
    """:func:`evaluate` with this thread's numba kernels on ``threads`` threads (at most
    :func:`porofilm.cpu.usable_threads`)."""
    set_kernel_threads(min(threads, usable_threads()))
    return evaluate(objective, params, seed)


class InlineExecutor:
    """Runs each evaluation in this process at submission; no time limit can be enforced."""

    capacity = 1
    enforces_timeout = False

    def __init__(self) -> None:
        self._done: list[tuple[int, Outcome]] = []

    def submit(self, key: int, objective: Objective, params: Mapping[str, int | float], seed: int) -> None:
        self._done.append((key, evaluate(objective, params, seed)))

    def poll(self, timeout: float | None) -> list[tuple[int, Outcome]]:
        done, self._done = self._done, []
        return done

    def abort(self, key: int) -> None:
        pass

    def close(self) -> None:
        pass


def _worker_loop(connection) -> None:
    """Serve (key, objective, params, seed) messages until EOF or None."""
    while True:
        try:
            message = connection.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        key, objective, params, seed = message
        connection.send((key, evaluate(objective, params, seed)))


class ProcessExecutor:
    """A pool of ``workers`` local processes, each one evaluation at a time.

    Workers are fresh interpreters (``python -m porofilm.optimize.worker``) that share this
    process's import path, so the calling script is never re-imported. An evaluation past its
    time limit is stopped by killing its process; a replacement starts on the next submission.
    A process that dies mid-evaluation yields an error.

    Each worker runs its numba kernels on ``threads_per_worker`` threads, by default the
    available cores divided among the workers (at least 1). Without this, every worker would
    start a thread per core: on a 2-core machine two simulations with two OpenMP threads each
    ran 210x slower in mechanics than one thread each (:func:`porofilm.cpu.set_kernel_threads`).
    """

    enforces_timeout = True

    def __init__(self, workers: int = 1, threads_per_worker: int | None = None):
        self.capacity = check_int_range("workers", workers, 1, 4096)
        if threads_per_worker is None:
            threads_per_worker = max(1, usable_threads() // self.capacity)
        self.threads_per_worker = check_int_range("threads_per_worker", threads_per_worker, 1, usable_threads())
        self._idle: list[tuple[subprocess.Popen, Connection]] = []
        self._busy: dict[int, tuple[subprocess.Popen, Connection]] = {}

    def _start(self) -> tuple[subprocess.Popen, Connection]:
        parent, child = socket.socketpair()
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(p for p in sys.path if p)
        process = subprocess.Popen(
            [sys.executable, "-m", "porofilm.optimize.worker", str(child.fileno()), str(self.threads_per_worker)],
            pass_fds=(child.fileno(),),
            env=env,
            stdin=subprocess.DEVNULL,
        )
        child.close()
        return process, Connection(parent.detach())

    def submit(self, key: int, objective: Objective, params: Mapping[str, int | float], seed: int) -> None:
        if len(self._busy) >= self.capacity:
            raise RuntimeError("all workers are busy")
        process, connection = self._idle.pop() if self._idle else self._start()
        connection.send((key, objective, dict(params), int(seed)))
        self._busy[key] = (process, connection)

    def poll(self, timeout: float | None) -> list[tuple[int, Outcome]]:
        if not self._busy:
            return []
        by_connection = {connection: key for key, (_, connection) in self._busy.items()}
        ready = wait_connections(list(by_connection), timeout)
        done = []
        for connection in ready:
            key = by_connection[connection]
            process, _ = self._busy.pop(key)
            try:
                _, outcome = connection.recv()
            except (EOFError, OSError):
                code = process.wait(timeout=5)
                connection.close()
                outcome = Outcome(None, {}, f"worker process died (exit code {code})", 0.0, socket.gethostname(), f"pid:{process.pid}")
            else:
                self._idle.append((process, connection))
            done.append((key, outcome))
        return done

    def abort(self, key: int) -> None:
        process, connection = self._busy.pop(key)
        process.kill()
        process.wait(timeout=5)
        connection.close()

    def close(self) -> None:
        for process, connection in list(self._busy.values()) + self._idle:
            try:
                connection.send(None)
            except (BrokenPipeError, OSError):
                pass
            connection.close()
        for process, _ in list(self._busy.values()) + self._idle:
            try:
                process.wait(timeout=2)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        self._busy.clear()
        self._idle.clear()


def check_scheduler_address(address: str) -> str:
    """Return ``address`` if it reads PROTOCOL://HOST:PORT (tcp, tls, ws, wss) with a host that
    resolves; else raise InputError. Nothing is connected to."""
    allowed = "must read tcp://HOST:PORT (or tls://, ws://, wss://) with a port in 1..65535 and a known host"
    if not isinstance(address, str) or "://" not in address:
        raise InputError("dask_scheduler", address, allowed)
    protocol, _, location = address.partition("://")
    if protocol not in ("tcp", "tls", "ws", "wss"):
        raise InputError("dask_scheduler", address, allowed)
    host, sep, port = location.rpartition(":")
    host = host.strip("[]")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InputError("dask_scheduler", address, allowed)
    try:
        socket.getaddrinfo(host, int(port))
    except (socket.gaierror, UnicodeError, OSError) as error:
        raise InputError("dask_scheduler", address, f"names a host that does not resolve ({error}): {allowed}") from None
    return address


class DaskExecutor:
    """Evaluations as tasks on a Dask cluster (``dask.distributed``).

    client: a connected ``distributed.Client`` (its cluster is the caller's to close unless
    ``owns_client``). capacity: evaluations at once; by default the cluster's thread count.
    An evaluation past its time limit is cancelled; Dask cannot stop a task already running,
    so its worker thread stays busy until the objective returns.
    kernel_threads: threads for each evaluation's numba kernels (default 1: a Dask worker
    does not know how many other workers share its host, and runs that each take every core
    oversubscribe it; see :class:`ProcessExecutor`).
    """

    enforces_timeout = True

    def __init__(self, client, capacity: int | None = None, owns_client: bool = False, kernel_threads: int = 1):
        self.client = client
        self._owns = owns_client
        self.kernel_threads = check_int_range("kernel_threads", kernel_threads, 1, 4096)
        if capacity is None:
            capacity = max(1, sum(client.nthreads().values()))
        self.capacity = check_int_range("workers", capacity, 1, 1 << 20)
        self._futures: dict[int, object] = {}

    @classmethod
    def connect(cls, address: str, capacity: int | None = None, timeout_s: float = 30.0) -> DaskExecutor:
        """Connect to the scheduler at ``address`` (checked first, :func:`check_scheduler_address`);
        no answer within ``timeout_s`` raises SchedulerUnreachableError."""
        from distributed import Client

        check_scheduler_address(address)
        try:
            client = Client(address, timeout=timeout_s)
        except (OSError, TimeoutError) as error:
            raise SchedulerUnreachableError(
                f"no Dask scheduler answered at {address} within {timeout_s:g} s ({error}); "
                "check that it is running and that this machine can reach it"
            ) from None
        return cls(client, capacity, owns_client=True)

    def submit(self, key: int, objective: Objective, params: Mapping[str, int | float], seed: int) -> None:
        self._futures[key] = self.client.submit(
            _evaluate_on_threads, self.kernel_threads, objective, dict(params), int(seed), pure=False
        )

    def poll(self, timeout: float | None) -> list[tuple[int, Outcome]]:
        from distributed import wait

        if not self._futures:
            return []
        try:
            wait(list(self._futures.values()), timeout=timeout, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return []
        done = []
        for key, future in list(self._futures.items()):
            if not future.done():
                continue
            del self._futures[key]
            try:
                outcome = future.result()
            except Exception as exc:  # the task itself failed (e.g. its worker died)
                outcome = Outcome(None, {}, f"dask task failed: {type(exc).__name__}: {exc}")
            done.append((key, outcome))
        return done

    def abort(self, key: int) -> None:
        self._futures.pop(key).cancel()

    def close(self) -> None:
        for future in self._futures.values():
            future.cancel()
        self._futures.clear()
        if self._owns:
            self.client.close()
