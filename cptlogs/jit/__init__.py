"""Compiled kernels: numba's cache kept in step with the sources across files (``cache``),
and kernels run interpreted while that is cheaper than loading them compiled (``tiered``)."""
