"""The key figures of the report and the bounds they must stay within.

Each bound is ``(section, quantity, method, setting, low, high)`` (``method`` None: any
method): the error of that row lies in ``[low, high]`` (a low bound says a method must stay *bad*: the paper's
Meyer bending traction does not converge). :func:`check` returns what is out of
bounds, or missing; the tests run it on the quick report.
"""
from __future__ import annotations

import math

from vesiclekit.solvers import default_resolution

#: the axisymmetric solver's default meridian nodes, at which its bounds are stated
AXI = default_resolution("axi")

#: (section, quantity, method, setting, low, high)
BOUNDS = [
    ("stokes", "brenner h=1.5", "axisymmetric", AXI, 0.0, 1e-8),
    ("stokes", "brenner h=1.1", "axisymmetric", AXI, 0.0, 1e-7),
    ("stokes", "drop lambda=1 h=1.1", "axisymmetric", AXI, 0.0, 1e-7),
    ("stokes", "drop lambda=3 h=2", "axisymmetric", AXI, 0.0, 1e-8),
    ("stokes", "hr", "axisymmetric", AXI, 0.0, 1e-9),
    # the 3D solver at level 3 (642 nodes): every case within 1% from h/a = 1.5 on
    ("stokes", "hr", "3D", 3, 0.0, 1e-2),
] + [("stokes", f"{case} h={h:g}", "3D", 3, 0.0, 1e-2)
     for case in ("brenner", "drop lambda=1", "drop lambda=3") for h in (1.5, 2.0, 5.0)] + [
    ("geometry", "bending spheroid 1.5", "jet", 4, 0.0, 1.5e-2),
    ("geometry", "bending spheroid 1.5", "jet-cotan", 4, 0.0, 2.5e-2),
    ("geometry", "bending peanut 0.45", "jet", 4, 0.0, 3e-2),
    ("geometry", "bending spheroid 1.5", "meyer", 4, 0.5, math.inf),
    ("geometry", "H jittered 1.5", "jet", 4, 0.0, 1e-3),
    ("integration", "equilibrium gap", "axi ros34", 1e-5, 0.0, 1e-5),
    ("integration", "equilibrium gap", "3D L2 ros34s", 1e-5, 0.0, 1e-4),
    ("integration", "equilibrium gap", "3D L2 rk21", 1e-4, 0.0, 1e-4),
    ("cross-check", "velocity h=3", "3D", 3, 0.0, 1e-2),
    ("cross-check", "velocity h=1.5", "3D", 3, 0.0, 1e-2),
    # the 3D run as "auto" runs it, whichever integrator that picks; with the default
    # quadrature corrections the gap converges from below like the edge length squared
    # (level 2: -1.8e-3, level 3: -3.7e-4, level 4: -9.4e-5 from the axisymmetric gap)
    ("cross-check", "equilibrium gap", None, 2, 0.0, 3e-3),
    ("runs", "equilibrium gap against nodes", "axi", AXI, 0.0, 1e-6),
    ("runs", "stiff-drop against Bart", "axi", AXI, 0.0, 2e-3),
]

#: bounds on the stability section's fitted exponents (name, low, high)
SCALING_BOUNDS = [("spacing_exponent", 2.7, 3.3), ("g0_exponent", 0.9, 1.1)]


def _same(a, b) -> bool:
    try:
        return math.isclose(float(a), float(b), rel_tol=1e-9)
    except (TypeError, ValueError):
        return str(a) == str(b)


def check(rows, sections=None) -> list:
    """Messages for each bound the rows break (``sections``: only bounds of these)."""
    problems = []
    for sec, q, m, setting, lo, hi in BOUNDS:
        if sections is not None and sec not in sections:
            continue
        hit = [r for r in rows if r["section"] == sec and r["quantity"] == q
               and (m is None or r["method"] == m) and _same(r["setting"], setting)]
        if not hit:
            problems.append(f"{sec}: {q}, {m} {setting}: no such row")
            continue
        e = hit[0]["error"]
        if not lo <= e <= hi:
            problems.append(f"{sec}: {q}, {m} {setting}: error {e:.3g} outside [{lo:g}, {hi:g}]")
    if sections is None or "stability" in sections:
        from .stability import fitted_scaling
        sc = fitted_scaling([r for r in rows if r["section"] == "stability"])
        for name, lo, hi in SCALING_BOUNDS:
            v = sc.get(name, math.nan)
            if not lo <= v <= hi:
                problems.append(f"stability: {name} {v:.3g} outside [{lo:g}, {hi:g}]")
    return problems
