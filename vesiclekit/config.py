"""One place that decides how hot loops are compiled.

Every numba kernel in vesiclekit is decorated with a plain :func:`jit`; how it
is compiled is a policy decided here, once, from the environment:

``VESICLEKIT_NO_JIT=1``
    the decorator is the identity: kernels run as plain Python (slow, but a
    student can step through them in a debugger, and the test suite checks
    that the package still runs a small case this way).
``VESICLEKIT_JIT_CACHE=0``
    do not cache compiled code on disk (default: cache, so a second run
    starts fast).
``VESICLEKIT_JIT_PARALLEL=0``
    compile every kernel serially, even those with ``prange`` loops
    (default: kernels that use ``prange`` run on ``NUMBA_NUM_THREADS``
    threads).

``fastmath`` stays off: the boundary integrals subtract nearly equal numbers.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

# Busy-waiting OpenMP threads steal the other core from everything else on a
# 2-core machine (a two-thread prange cost 4-8 ms even for an empty loop under
# load); passive waiting brings that to ~0.06 ms.  Must be set before numba
# starts its threads; a user's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numba  # noqa: E402


def _flag(name: str, default: bool) -> bool:
    value = os.environ.get(name)
    if value is None:
        return default
    return value.strip().lower() not in ("0", "false", "no", "off", "")


@dataclass(frozen=True)
class JitPolicy:
    """How :func:`jit` compiles: on or off, disk cache, threads for ``prange``."""
    enabled: bool
    cache: bool
    parallel: bool
    threads: int


#: The policy of this process (read once, at import).
POLICY = JitPolicy(enabled=not _flag("VESICLEKIT_NO_JIT", False),
                   cache=_flag("VESICLEKIT_JIT_CACHE", True),
                   parallel=_flag("VESICLEKIT_JIT_PARALLEL", True),
                   threads=int(numba.config.NUMBA_NUM_THREADS))

#: True when kernels are compiled (the default).
JIT_ENABLED = POLICY.enabled

#: Number of threads numba may use in parallel kernels.
NUM_THREADS = POLICY.threads


def _uses_prange(func) -> bool:
    """True when ``func``'s code names ``prange`` (then it is worth compiling in parallel)."""
    return "prange" in func.__code__.co_names


def _compile(func, **options):
    options.setdefault("fastmath", False)
    options.setdefault("error_model", "numpy")
    parallel = POLICY.parallel and _uses_prange(func)
    return numba.njit(cache=POLICY.cache, parallel=parallel, **options)(func)


def jit(func=None, **options):
    """Compile ``func`` in nopython mode under :data:`POLICY`.

    Use as a plain ``@jit``.  Caching and threading are not chosen per kernel:
    they follow the policy (module docstring), and a kernel is compiled with
    ``parallel=True`` exactly when it uses ``prange`` and the policy allows
    threads.  ``options`` passes numba flags that change what a kernel computes
    (``fastmath`` for a reduction that may be reassociated); ``cache`` and
    ``parallel`` are refused here, since they belong to the policy.
    """
    for key in ("cache", "parallel"):
        if key in options:
            raise TypeError(f"jit({key}=...) is set by vesiclekit.config.POLICY, not per kernel")
    if func is None:
        return lambda f: jit(f, **options)
    if not POLICY.enabled:
        return func
    return _compile(func, **options)


prange = numba.prange if POLICY.enabled else range
