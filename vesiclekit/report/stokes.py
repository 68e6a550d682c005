r"""Stokes solves against exact solutions: error against wall time, both solvers.

The cases are those of :mod:`vesiclekit.validation`: ``hr`` (a drop in free space,
Hadamard-Rybczynski :math:`U^* = \frac23(1+\lambda)^2/(2+3\lambda)`), ``brenner`` (a
rigid sphere moving toward the wall, Brenner's series for :math:`F/6\pi\mu aU`) and
``drop`` (a drop held spherical, Bart's series) at :math:`\lambda = 1` and
:math:`\lambda \ne 1`, at centre heights :math:`h/a` = 1.1, 1.5, 2 and 5. The
axisymmetric solver is run over meridian node counts, the 3D solver over icosphere
levels. Error: :math:`|v/v_{exact} - 1|`.
"""
from __future__ import annotations

from vesiclekit.solvers import SOLVERS, get
from vesiclekit.validation import validate

from .machine import row, timed

SECTION = "stokes"
HEIGHTS = (1.1, 1.5, 2.0, 5.0)
#: the viscosity ratio of the drop with a viscosity contrast (second-kind equation)
LAMBDA = 3.0


def settings(quick: bool) -> dict:
    """Resolutions per registered solver (meridian nodes, icosphere levels, ...), each
    list holding the solver's default resolution (:meth:`vesiclekit.solvers.Solver.study`)."""
    return {name: entry.study(quick) for name, entry in SOLVERS.items()}


def cases(level: int | None = None, quick: bool = False, cost: tuple | None = (4, 5),
          known=None):
    """``(case, height, viscosity_ratio, quantity name)`` of the section.

    From the resolution ``cost[1]`` on (the 3D level 5: 10242 nodes, 1-4 minutes a
    solve) only the cases away from contact are run, so that the full report stays
    within its budget; the quick report runs ``cost[0]`` and finer (level 4: 2562
    nodes, seconds a solve) on the free drop and the rigid sphere at h = 1.5 and 2
    only, so that it stays within its 3 minutes (:attr:`vesiclekit.solvers.Solver.
    study_cost`; None: every case).  ``known``: the cases the solver computes (all
    if None).
    """
    out = [("hr", None, 1.0, "hr")]
    for h in HEIGHTS:
        out.append(("brenner", h, 1.0, f"brenner h={h:g}"))
    for h in HEIGHTS:
        out.append(("drop", h, 1.0, f"drop lambda=1 h={h:g}"))
    for h in HEIGHTS:
        out.append(("drop", h, LAMBDA, f"drop lambda={LAMBDA:g} h={h:g}"))
    if known is not None:
        out = [c for c in out if c[0] in known]
    if level is None or cost is None:
        return out
    if level >= cost[1]:
        keep = {"hr", "brenner h=1.5", "brenner h=2", "drop lambda=1 h=2"}
        out = [c for c in out if c[3] in keep]
    elif quick and level >= cost[0]:
        keep = {"hr", "brenner h=1.5", "brenner h=2"}
        out = [c for c in out if c[3] in keep]
    return out


def measure(quick: bool = False, log=print, *, resolutions=None, quantities=None) -> list:
    """The rows of the section (see the module docstring).

    ``resolutions`` (``{"axi": nodes, "3d": levels}``) and ``quantities`` (names as in
    :func:`cases`) restrict it, for a lesson.
    """
    rows = []
    for solver, resolutions in (resolutions or settings(quick)).items():
        # compile (or load) every kernel the cases use, untimed
        entry = get(solver)
        for case, h, lam, _ in cases(known=entry.cases):
            if h in (None, 2.0):
                validate(case, solver, height=h, viscosity_ratio=lam,
                         resolution=resolutions[0])
        method = entry.label
        for res in resolutions:
            for case, h, lam, quantity in cases(res, quick, entry.study_cost, entry.cases):
                if quantities is not None and quantity not in quantities:
                    continue
                r, wall, n = timed(lambda: validate(case, solver, height=h, viscosity_ratio=lam,
                                                    resolution=res))
                label = entry.tag(res)
                rows.append(row(SECTION, quantity, method, res, label, r["rel_error"], wall, n,
                                value=r["value"], reference=r["reference"], family=method))
            log(f"  stokes: {method} {res} done")
    return rows


#: the diagrams of the section: file name, title, the quantities shown (one panel each)
def figures() -> list:
    qs = [c[3] for c in cases()]
    return [("stokes-brenner.png", "Rigid sphere toward the wall (Brenner) and a free drop (HR)",
             [q for q in qs if q.startswith("brenner") or q == "hr"]),
            ("stokes-drop.png", "Drop held spherical toward the wall (Bart)",
             [q for q in qs if q.startswith("drop")])]
