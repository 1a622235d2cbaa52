"""Numba kernels: pure functions on arrays, no I/O and no Python objects."""
