"""The individual-based biofilm simulator (NUFEB v1 model, numba kernels)."""
