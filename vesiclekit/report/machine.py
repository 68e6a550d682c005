"""What every row of the report records about where it ran, and how it is timed.

Timings are *warm*: the caller runs each kernel once before measuring (numba compiles
on the first call, or loads its cache), and :func:`timed` takes the median wall time of
several repeats when one call is short, so a first run on a fresh install does not
distort the diagrams.
"""
from __future__ import annotations

import os
import statistics
import time


def machine() -> dict:
    """Cores, numba threads, numba and numpy versions, and the load when asked.

    The load average says how busy the (possibly shared) machine was: the timings
    are upper bounds of what an idle machine gives.
    """
    import numba
    import numpy as np
    try:
        load = round(os.getloadavg()[0], 2)
    except OSError:  # pragma: no cover - not on every platform
        load = float("nan")
    return {"cores": os.cpu_count(), "numba_threads": numba.get_num_threads(),
            "numba": numba.__version__, "numpy": np.__version__, "load": load}


def timed(fn, *, short: float = 0.3, repeats: int = 3, tiny: float = 0.02):
    """``(value, wall_s, n)``: ``fn()`` run once, and ``repeats`` times in all (median
    wall time) when the first call took less than ``short`` seconds (seven times when
    it took less than ``tiny``: a few milliseconds are the most easily disturbed).

    Call it only after the code ``fn`` runs has been compiled (one untimed call of the
    cheapest setting): then the first call is already warm, and a long call is not
    worth repeating on a shared machine.
    """
    t0 = time.perf_counter()
    value = fn()
    times = [time.perf_counter() - t0]
    if times[0] < short:
        for _ in range((7 if times[0] < tiny else repeats) - 1):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
    return value, statistics.median(times), len(times)


def row(section: str, quantity: str, method: str, setting, label: str, error: float,
        wall_s: float, repeats: int = 1, **extra) -> dict:
    """One measured point: ``error`` (relative, or absolute where the exact value is 0)
    at ``setting`` of ``method``, for ``wall_s`` seconds of wall time.

    ``quantity`` names what is measured (one panel of a diagram, one line of the table
    of cheapest settings); ``label`` is what the diagram writes at the point.
    """
    out = {"section": section, "quantity": quantity, "method": method, "setting": setting,
           "label": label, "error": float(error), "wall_s": float(wall_s), "repeats": repeats}
    out.update(extra)
    return out
