r"""Validation cases of the 3D solver, called by :func:`vesiclekit.validation.validate`.

``compute(case, height, viscosity_ratio, resolution) -> float``:

``"hr"``
    a spherical drop with :math:`f = -z\,n` in free space; returns the settling
    speed :math:`U^*` (Hadamard-Rybczynski: :math:`\frac23(1+\lambda)^2/(2+3\lambda)`).
``"brenner"``
    a rigid sphere translating toward the wall, centre at ``height``; returns
    :math:`F/(6\pi\mu a U)` (first-kind equation for the traction vector).
``"drop"``
    a drop held spherical moving toward the wall (Bart 1968); returns
    :math:`F/(6\pi\mu a U)`; for ``viscosity_ratio != 1`` with the wall-bounded
    (Blake) double layer.

``resolution`` is the icosphere level (default 3: 642 nodes, 1280 triangles).
"""
from __future__ import annotations

from vesiclekit.errors import ParameterError, check_choice, check_int, check_number
from vesiclekit.solvers import SOLVERS
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import icosphere
from vesiclekit.tri.solver import TriStokes, centroid_velocity, drop_drag, rigid_sphere_drag

#: icosphere level used when no resolution is given (the registry's, as for runs)
DEFAULT_RESOLUTION = SOLVERS["3d"].default_resolution
#: the cases computed here (the registry's list)
CASES = SOLVERS["3d"].cases


def sphere_geometry(level: int, height: float = 0.0):
    """Geometry of the unit icosphere of ``level`` with its centre at ``z = height``."""
    mesh = icosphere(level)
    if height:
        v = mesh.vertices.copy()
        v[:, 2] += height
        mesh = mesh.with_vertices(v)
    return surface_geometry(mesh)


def compute(case: str, height: float | None = None, viscosity_ratio: float = 1.0,
            resolution: int | None = None) -> float:
    """Value of one validation case (see the module docstring)."""
    check_choice("case", case, CASES)
    lam = check_number("viscosity_ratio", viscosity_ratio, gt=0)
    level = DEFAULT_RESOLUTION if resolution is None else check_int("resolution", resolution,
                                                                    ge=1, le=5)
    if case == "hr":
        geom = sphere_geometry(level)
        u = TriStokes(wall=False, viscosity_ratio=lam).velocity(geom, -geom.height)
        return float(-centroid_velocity(geom, u)[2])
    if height is None:
        raise ParameterError(f"height is needed for case {case!r}: the centre's height over "
                             "the radius, > 1")
    h = check_number("height", height, gt=1, unit="radii")
    geom = sphere_geometry(level, h)
    if case == "brenner":
        return rigid_sphere_drag(geom.mesh, geom, TriStokes(wall=True), tol=1e-6)
    return drop_drag(geom.mesh, geom, TriStokes(wall=True, viscosity_ratio=lam), tol=1e-6)
