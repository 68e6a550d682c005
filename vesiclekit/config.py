"""One place that decides how hot loops are compiled.

Every numba kernel in vesiclekit is decorated with :func:`jit` from here, as
``@jit(cache=True)``, so compiled code is cached on disk and a second run starts
fast.  Setting the environment variable ``VESICLEKIT_NO_JIT=1`` turns the
decorator into the identity: the kernels then run as plain Python, which is
slow but lets a student step through them in a debugger.
"""
from __future__ import annotations

import os

# Busy-waiting OpenMP threads steal the other core from everything else on a
# 2-core machine (a two-thread prange cost 4-8 ms even for an empty loop under
# load); passive waiting brings that to ~0.06 ms.  Must be set before numba
# starts its threads; a user's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numba  # noqa: E402

#: True when kernels are compiled (the default).
JIT_ENABLED = os.environ.get("VESICLEKIT_NO_JIT", "0") not in ("1", "true", "yes")

#: Number of threads numba may use in ``parallel=True`` kernels.
NUM_THREADS = numba.config.NUMBA_NUM_THREADS


def jit(*args, cache: bool = True, parallel: bool = False, **kwargs):
    """Compile a function in nopython mode (``numba.njit``) with on-disk caching.

    Use as ``@jit(cache=True)`` or ``@jit(cache=True, parallel=True)``.
    ``fastmath`` stays off: the boundary integrals subtract nearly equal numbers.
    """
    if not JIT_ENABLED:
        if args and callable(args[0]):
            return args[0]
        return lambda f: f
    kwargs.setdefault("fastmath", False)
    kwargs.setdefault("error_model", "numpy")
    if args and callable(args[0]):
        return numba.njit(cache=cache, parallel=parallel, **kwargs)(args[0])
    return numba.njit(*args, cache=cache, parallel=parallel, **kwargs)


prange = numba.prange if JIT_ENABLED else range
