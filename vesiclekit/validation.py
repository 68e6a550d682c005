"""Validation cases against exact solutions, and the error each result carries.

``validate(case, solver, height, viscosity_ratio, resolution)`` runs one case on
one solver and returns the JSON-ready dictionary printed by
``python -m vesiclekit validate``.  Each registered solver
(:data:`vesiclekit.solvers.SOLVERS`) names a validation module with
``compute(case, height, viscosity_ratio, resolution) -> float`` and the cases it
computes; this module knows the references and does the timing.

Cases
-----
hr
    A spherical drop settling in free space: ``value`` is U* (8/15 for lambda = 1).
brenner
    A rigid sphere translating toward the wall: ``value`` is F/(6 pi mu a U).
drop
    A spherical drop of viscosity ratio L held spherical, translating toward the
    wall (Bart's problem): ``value`` is F/(6 pi mu a U).
"""
from __future__ import annotations

import time

from . import exact
from . import solvers as _registry
from .errors import check_choice, check_number, check_int, ParameterError

#: every validation case of a registered solver (in the order they are first listed)
CASES = tuple(dict.fromkeys(c for entry in _registry.SOLVERS.values() for c in entry.cases))


def reference(case: str, height: float | None, viscosity_ratio: float = 1.0) -> float:
    """The exact value of a validation case."""
    check_choice("case", case, CASES)
    if case == "hr":
        return exact.hadamard_rybczynski(viscosity_ratio)
    if case == "brenner":
        return exact.brenner_drag(height)
    return exact.bart_drag(height, viscosity_ratio)


def solver_module(solver: str):
    """The validation module of a solver, with a clear error if it is not there."""
    return _registry.get(solver).validation_module()


def validate(case: str, solver: str = "axi", height: float | None = None,
             viscosity_ratio: float = 1.0, resolution: int | None = None,
             repeat: int = 1) -> dict:
    """Run one validation case and compare with its exact solution.

    Parameters
    ----------
    case : {"hr", "brenner", "drop"}
    solver : {"axi", "3d"}
    height : float
        Centre height over radius (needed by brenner and drop, > 1; ignored by hr).
    viscosity_ratio : float
        lambda (hr, drop; brenner is rigid).
    resolution : int or None
        Solver resolution (axi: nodes; 3d: icosphere level); None = default.
    repeat : int
        Run this many times and report the fastest (the first run in a process
        may include loading compiled kernels).

    Returns
    -------
    dict with keys case, solver, height, viscosity_ratio, resolution, value,
    reference, rel_error, runtime_s.
    """
    check_choice("case", case, CASES)
    entry = _registry.get(solver)
    if case not in entry.cases:
        raise ParameterError(f"case = {case!r} is not a validation case of the {entry.label} "
                             f"solver ({solver!r}): its cases are " + ", ".join(entry.cases))
    lam = check_number("viscosity_ratio", viscosity_ratio, gt=0)
    repeat = check_int("repeat", repeat, ge=1)
    if case == "hr":
        height = None
    else:
        if height is None:
            raise ParameterError(f"--height is needed for case {case!r}: the centre's height "
                                 "over the radius, > 1")
        height = check_number("height", height, gt=1, unit="radii")
    if case == "brenner":
        lam = None
    if resolution is not None:
        resolution = check_int("resolution", resolution, ge=0)
    module = solver_module(solver)
    ref = reference(case, height, 1.0 if lam is None else lam)
    best = float("inf")
    value = float("nan")
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = float(module.compute(case, height, 1.0 if lam is None else lam, resolution))
        best = min(best, time.perf_counter() - t0)
    return {
        "case": case,
        "solver": solver,
        "height": height,
        "viscosity_ratio": lam,
        "resolution": resolution if resolution is not None else entry.default_resolution,
        "value": value,
        "reference": ref,
        "rel_error": abs(value - ref) / abs(ref),
        "runtime_s": best,
    }

