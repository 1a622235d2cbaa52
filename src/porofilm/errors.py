"""Exceptions that porofilm raises for bad input and failed runs."""

from __future__ import annotations


class InputError(ValueError):
    """A user-supplied value is outside what porofilm accepts.

    The message always names the offending field and the allowed range, e.g.
    ``"box.lx_m = -1e-06 is invalid: must be > 0 m"``. The command-line interface
    turns it into exit code 2.
    """

    def __init__(self, field: str, value: object, allowed: str):
        self.field = field
        self.value = value
        self.allowed = allowed
        super().__init__(f"{field} = {value!r} is invalid: {allowed}")


class SimulationError(RuntimeError):
    """A simulation became unphysical (NaN, a particle through a wall) and was stopped."""


class ClusterStartError(RuntimeError):
    """A batch cluster gave no worker within its start time limit; the study was not begun."""


class SchedulerUnreachableError(RuntimeError):
    """A well-formed Dask scheduler address that answered no connection within the time limit."""
