"""One place that decides how hot loops are compiled and whether on threads.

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
    compile the kernels that use ``prange`` serially (default: on
    ``NUMBA_NUM_THREADS`` threads, in a script and in a Jupyter kernel alike).

Threads stay on in a notebook too: a lesson-sized ``prange`` kernel costs
about the same on one thread as on two, a few hundred nodes more and two
threads win, also beside more busy processes than cores, since idle workers
sleep (below) instead of taking a core.  Stalls of a headless notebook run
with an idle kernel are not the threads' doing but the Jupyter client's
(book/threads-and-kernels.md).  The choice never changes a result: every
``prange`` loop in the package computes independent entries (one target, or
one chunk of vertices, per iteration) and sums each entry in the same order
on one thread, so serial and threaded kernels agree to the last bit.

``VESICLEKIT_BLAS_THREADS=k``
    the threads of numpy's and scipy's BLAS/LAPACK (OpenBLAS) in this process (0: the
    library's own choice).  Default: one thread inside a Jupyter kernel, the library's own
    choice elsewhere.  A lesson's dense algebra is small (a 642 x 642 eigenproblem, the
    LU of a stiff step), and OpenBLAS's threads wait for each other actively: beside
    other busy processes on the same cores, which is the rule on a classroom machine or
    a shared JupyterHub, a threaded call can take several times as long as a serial one
    and its spinning threads slow everything else.  The runs (:func:`blas_threads`) and
    the sweeps (:func:`one_blas_thread`) limit BLAS themselves, whatever this setting.

``OMP_WAIT_POLICY=passive`` (set here unless the user set it) makes idle
OpenMP workers sleep instead of spinning, so they do not take a core from the
kernel or the other users between parallel regions.

``fastmath`` stays off: the boundary integrals subtract nearly equal numbers.

At exit the interpreter's last garbage collections would walk numba's typing and
target registries (hundreds of thousands of objects, all alive until the end) again
and again, at about the CPU cost of importing numba.  An exit handler
registered here freezes the objects first (:func:`gc.freeze`): the modules are still
cleared and their objects freed by reference counting; only the walks are skipped.
"""
from __future__ import annotations

import atexit
import contextlib
import gc
import os
import sys
import types
from dataclasses import dataclass

# Spinning OpenMP workers take a core from everyone else between parallel regions.
# Read by libgomp when numba first loads it; a user's own setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "passive")

import numba  # noqa: E402

# Handlers run last-registered first: whatever a program registers after this import
# (its own clean-up) still runs before the freeze (module docstring).
atexit.register(gc.freeze)


def _flag_value(value: str) -> bool:
    return value.strip().lower() not in ("0", "false", "no", "off", "")


@dataclass(frozen=True)
class JitPolicy:
    """How :func:`jit` compiles: on or off, disk cache, ``prange`` on threads or not,
    and the number of threads a parallel kernel uses."""
    enabled: bool
    cache: bool
    parallel: bool
    threads: int


def make_policy(environ=None) -> JitPolicy:
    """The policy an environment (default ``os.environ``) asks for."""
    environ = os.environ if environ is None else environ
    parallel = _flag_value(environ.get("VESICLEKIT_JIT_PARALLEL", "1"))
    return JitPolicy(enabled=not _flag_value(environ.get("VESICLEKIT_NO_JIT", "0")),
                     cache=_flag_value(environ.get("VESICLEKIT_JIT_CACHE", "1")),
                     parallel=parallel,
                     threads=int(numba.config.NUMBA_NUM_THREADS) if parallel else 1)


#: The policy of this process (read once, at import).
POLICY = make_policy()


def interactive_blas_threads(environ=None, modules=None):
    """The BLAS thread count this process runs with (module docstring), or None for
    the library's own: ``VESICLEKIT_BLAS_THREADS`` if set, else 1 in a Jupyter kernel."""
    environ = os.environ if environ is None else environ
    modules = sys.modules if modules is None else modules
    value = environ.get("VESICLEKIT_BLAS_THREADS")
    if value is not None and value.strip() != "":
        n = int(value)
        return n if n > 0 else None
    return 1 if "ipykernel" in modules else None


def _uses_prange(func) -> bool:
    """True when ``func``'s code names ``prange`` (then it is worth compiling in parallel)."""
    return "prange" in func.__code__.co_names


def _serial_twin(func):
    """``func`` under another qualified name, so its serial build is cached apart.

    numba's disk cache keys a kernel by module, qualified name, line and
    argument types, not by ``parallel``: without a name of its own, a serial
    build would load the parallel machine code a threaded run left in the
    cache, and the policy would be silently ignored.
    """
    twin = types.FunctionType(func.__code__, func.__globals__, func.__name__,
                              func.__defaults__, func.__closure__)
    twin.__qualname__ = f"{func.__qualname__}__serial"
    twin.__doc__ = func.__doc__
    twin.__module__ = func.__module__
    twin.__kwdefaults__ = func.__kwdefaults__
    return twin


def _compile(func, **options):
    options.setdefault("fastmath", False)
    options.setdefault("error_model", "numpy")
    uses_prange = _uses_prange(func)
    parallel = POLICY.parallel and uses_prange
    if uses_prange and not parallel:
        func = _serial_twin(func)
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


_BLAS_CONTROLLER = []   # threadpoolctl's controller, found once (finding the libraries costs)


def _controller():
    if not _BLAS_CONTROLLER:
        import scipy.linalg  # noqa: F401  (scipy's own OpenBLAS must be loaded to be seen)
        from threadpoolctl import ThreadpoolController
        _BLAS_CONTROLLER.append(ThreadpoolController())
    return _BLAS_CONTROLLER[0]


@contextlib.contextmanager
def blas_threads(n):
    """Inside, the BLAS libraries (numpy's and scipy's OpenBLAS) use at most ``n`` threads.

    For the small dense algebra of the axisymmetric model (matrices of ~100 rows:
    the Jacobian's products, the LU of the W-matrix), handing a product of ~1e6 flops
    to a second thread costs more than the product itself, and far more when the
    cores are busy (the threads wait for each other).  ``None`` leaves the libraries
    as they are.
    """
    if n is None:
        yield
        return
    with _controller().limit(limits=int(n), user_api="blas"):
        yield


def one_blas_thread():
    """A context in which numpy's BLAS and LAPACK run on one thread.

    OpenBLAS splits a product or a factorisation differently on one thread than on two,
    which changes the last bits of the result; an adaptive step controller turns those
    into another sequence of steps (an equilibrium gap differing at 1e-9, an error of the
    report in its third digit).  On one thread everywhere a run gives the same numbers
    whatever the core count, on a laptop, a local process or a Dask worker (which runs
    its tasks on one BLAS thread, ``distributed.nanny.pre-spawn-environ``).  The sweeps
    and the report measure inside it; their cores go to runs side by side and to the
    numba kernels, whose threads never change a result (module docstring).
    """
    return blas_threads(1)


def apply_interactive_blas_policy():
    """Limit this process's BLAS threads as :func:`interactive_blas_threads` says (called
    once, when :mod:`vesiclekit` is imported); the limit stays for the process."""
    n = interactive_blas_threads()
    if n is not None:
        _controller().limit(limits=n, user_api="blas")
    return n


apply_interactive_blas_policy()
