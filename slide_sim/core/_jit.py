"""Numba's ``njit`` when numba is installed, else a no-op decorator (same code, pure Python).

The physics kernels are written as plain scalar Python over numpy arrays so that they run
either way; numba only makes them fast.  ``SLIDE_SIM_DISABLE_JIT=1`` forces pure Python.

The on-disk cache is keyed by the content of every core module.  Numba invalidates a cached
function only when its own file changes, yet a kernel inlines the kernels and the module
constants (the ``P_*`` slots) of other files: after an edit of ``dynamics.py`` alone, the
cached ``integrator.tick`` would go on running the old right-hand side with the old slots,
silently wrong.  A cache folder per content hash of ``slide_sim/core/*.py`` rules that out.
"""

import glob
import hashlib
import os

ENABLED = os.environ.get('SLIDE_SIM_DISABLE_JIT', '') not in ('1', 'true', 'yes')

try:
    if not ENABLED:
        raise ImportError
    import numba
except ImportError:  # pragma: no cover - exercised only without numba
    numba = None


def _source_hash() -> str:
    digest = hashlib.sha256()
    for path in sorted(glob.glob(os.path.join(os.path.dirname(__file__), '*.py'))):
        with open(path, 'rb') as stream:
            digest.update(os.path.basename(path).encode() + b'\0' + stream.read())
    return digest.hexdigest()[:16]


def cache_dir() -> str:
    """Return the folder the kernels of this exact core source are cached in."""
    return os.path.join(os.path.dirname(os.path.abspath(__file__)), '__pycache__',
                        f'numba-{_source_hash()}')


if numba is not None and not os.environ.get('NUMBA_CACHE_DIR'):
    numba.config.CACHE_DIR = cache_dir()


def njit(func):
    """Compile ``func`` in nopython mode with an on-disk cache, or return it unchanged."""
    if numba is None:
        return func
    return numba.njit(cache=True, nogil=True)(func)


def is_cached() -> bool:
    """Say whether kernels for this core source are on disk (False: first use compiles)."""
    if numba is None:
        return True
    folder = numba.config.CACHE_DIR or cache_dir()
    return bool(glob.glob(os.path.join(folder, '**', '*.nbc'), recursive=True))
