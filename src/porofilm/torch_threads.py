"""Run a block of torch code on a chosen number of threads, restoring the previous count."""

from __future__ import annotations

from contextlib import contextmanager


@contextmanager
def torch_threads(count: int | None):
    """Within the block torch uses ``count`` threads (None: leave it as it is).

    Small GP fits run 3-10x faster on one thread than on two on a loaded 2-core machine.
    """
    if count is None:
        yield
        return
    import torch

    previous = torch.get_num_threads()
    torch.set_num_threads(count)
    try:
        yield
    finally:
        torch.set_num_threads(previous)
