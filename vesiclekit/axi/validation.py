"""Validation cases of the axisymmetric solver (called by :mod:`vesiclekit.validation`).

``compute(case, height, viscosity_ratio, resolution) -> float``

* ``"hr"``: settling velocity U* of a spherical drop in free space under
  :math:`f = -(x-x_c)n` (reported positive, downward speed; 8/15 for lambda = 1);
* ``"brenner"``: :math:`F/(6\\pi\\mu a U)` of a rigid sphere, centre at ``height``;
* ``"drop"``: the same for a spherical drop of viscosity ratio lambda held spherical.

``resolution`` is the number of meridian nodes (None: :data:`DEFAULT_RESOLUTION`).
The errors against the exact values: the Stokes section of
``python -m vesiclekit report`` (or ``python benchmarks/axi_validation.py``).
"""
from __future__ import annotations

from ..errors import check_choice, check_int, check_number
from ..solvers import SOLVERS
from .meridian import Meridian
from .solver import AxiStokes, drop_drag, rigid_sphere_drag, settling_velocity

#: meridian nodes used when no resolution is given (the registry's, as for runs)
DEFAULT_RESOLUTION = SOLVERS["axi"].default_resolution

#: the cases computed here (the registry's list)
CASES = SOLVERS["axi"].cases


def compute(case: str, height: float | None = None, viscosity_ratio: float = 1.0,
            resolution: int | None = None) -> float:
    """The value of one validation case (see the module docstring)."""
    check_choice("case", case, CASES)
    N = DEFAULT_RESOLUTION if resolution is None else check_int("resolution", resolution, ge=9)
    lam = check_number("viscosity_ratio", viscosity_ratio, gt=0)
    if case == "hr":
        geom = Meridian.sphere(N, 0.0)
        return -settling_velocity(geom, AxiStokes(wall=False, viscosity_ratio=lam))
    h = check_number("height", height, gt=1, unit="radii")
    if case == "brenner":
        return rigid_sphere_drag(h, N)
    return drop_drag(h, N, viscosity_ratio=lam)
