"""Numba's ``njit`` when numba is installed, else a no-op decorator (same code, pure Python).

The physics kernels are written as plain scalar Python over numpy arrays so that they run
either way; numba only makes them fast.  ``SLIDE_SIM_DISABLE_JIT=1`` forces pure Python.
"""

import os

ENABLED = os.environ.get('SLIDE_SIM_DISABLE_JIT', '') not in ('1', 'true', 'yes')

try:
    if not ENABLED:
        raise ImportError
    import numba
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None


def njit(func):
    """Compile ``func`` in nopython mode with an on-disk cache, or return it unchanged."""
    if numba is None:
        return func
    return numba.njit(cache=True, nogil=True)(func)
