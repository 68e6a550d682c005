r"""Membrane tractions from geometric quantities, for both geometries.

One sign convention for the whole project (book/reference.md, "Conventions"): outward
normal :math:`n`, :math:`H = (C_1 + C_2)/2 > 0` on a sphere, :math:`K = C_1 C_2`,
and :math:`f` is the force per area that the membrane exerts on the fluid,
:math:`f = -\delta E/\delta x` with :math:`E = 2\int H^2 dS` (units of
:math:`\kappa_b`) plus the tension work.  Everything is in units of
:math:`\kappa_b/R_0^3`:

.. math::

    f = \Big[\underbrace{2(\nabla_s^2 H + 2H(H^2 - K))}_{\text{bending}}
        \underbrace{- 2\Sigma H}_{\text{tension}}
        \underbrace{- g_0 (z - z_c)}_{\text{gravity}}\Big] n
        + f_{elec}.

The paper's Eq. 5 gives bending and tension the same sign; that is a slip, and
the sign here is checked by finite differences of the discrete energy in the
tests.  A geometry is any object with the attributes ``H``, ``K``, ``lap_H``,
``normals``, ``height``, ``normal_z``, ``up``, ``area`` and ``centroid``: the
axisymmetric :class:`~vesiclekit.axi.meridian.Meridian` and the triangulated
surface both are.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .electrostatics import derjaguin_kernel


def bending_traction(H, K, lap_H):
    r"""Normal bending traction :math:`q_b = 2(\nabla_s^2 H + 2H(H^2 - K))`.

    Zero on a sphere; at the tips of a prolate spheroid :math:`\nabla_s^2 H < 0`,
    so :math:`q_b < 0` and the tips are pulled in.
    """
    H = np.asarray(H)
    return 2.0 * (np.asarray(lap_H) + 2.0 * H * (H * H - np.asarray(K)))


def tension_traction(H, Sigma):
    r"""Normal tension traction :math:`q_\Sigma = -2\Sigma H` (Laplace's law: a
    positive tension pulls the membrane inward)."""
    return -2.0 * Sigma * np.asarray(H)


def gravity_traction(height, g0, reference=0.0):
    r"""Normal gravity traction :math:`q_g = -g_0 (z - z_{ref})`.

    The hydrostatic jump across the membrane of a vesicle heavier than the
    outer fluid.  Its integral is :math:`\int q_g n\, dS = -g_0 V \hat z` for any
    ``reference``: a uniform pressure moves nothing (the integral of
    :math:`n\cdot G` over a closed surface vanishes), so ``reference`` is set to
    the centroid height to keep the discrete integrals well conditioned.
    """
    return -g0 * (np.asarray(height) - reference)


def electrostatic_pressure(gap, psi_ie, kappa_ie):
    r"""Derjaguin pressure :math:`\psi_{ie}/\cosh(\kappa_{ie} h/2)` (paper Eq. 12), repulsive."""
    return derjaguin_kernel(gap, psi_ie, kappa_ie)   # unchecked: trial stages


@dataclass
class Traction:
    """The force per area on the fluid, split for the Stokes solvers.

    Attributes
    ----------
    normal : ndarray (N,)
        The scalar ``q`` of the normal part ``q n`` (singularity subtraction
        applies to this part).
    vector : ndarray (N, d) or None
        A non-normal part (the vertical electrostatic pressure), or None.
    sigma : float
        The uniform reduced tension that was used.
    parts : dict
        Each term's normal traction by name, when asked for.
    """
    normal: np.ndarray
    vector: np.ndarray | None = None
    sigma: float = 0.0
    parts: dict = field(default_factory=dict)

    def total(self, normals) -> np.ndarray:
        """The full traction vectors ``q n + vector`` at the nodes."""
        f = self.normal[:, None] * np.asarray(normals)
        if self.vector is not None:
            f = f + self.vector
        return f

    def scaled(self, factor: float) -> "Traction":
        """This traction times ``factor`` (the dynamics passes ``f/g0`` to the solvers)."""
        return Traction(self.normal * factor,
                        None if self.vector is None else self.vector * factor,
                        self.sigma, {k: v * factor for k, v in self.parts.items()})


_GEOMETRY = ("H", "K", "lap_H", "normals", "height", "normal_z", "area")


def _check_traction_arguments(geom, terms, area0) -> float:
    """The argument types of :func:`membrane_traction`, named when wrong (cheap: it runs
    in every right-hand side)."""
    from ..errors import ParameterError, _fmt, _kind, check_number
    if not (hasattr(terms, "forces") and hasattr(terms, "tension")):
        raise ParameterError(f"terms = {_fmt(terms)} is {_kind(terms)}: must be a "
                             "vesiclekit.scene.Terms (scene.terms())")
    missing = [a for a in _GEOMETRY if not hasattr(geom, a)]
    if missing:
        raise ParameterError(f"geom = {_fmt(geom)} is {_kind(geom)} without "
                             f"{', '.join(missing)}: must be a membrane geometry (a Meridian, "
                             "vesiclekit.surface_geometry(mesh))")
    if isinstance(area0, float) and 0.0 < area0 < float("inf"):
        return area0
    return check_number("area0", area0, gt=0, unit="R0^2")


def membrane_traction(geom, terms, area0: float, parts: bool = False) -> Traction:
    r"""All the tractions a scene asks for, on one geometry.

    Parameters
    ----------
    geom : geometry
        Provides ``H, K, lap_H, normals, height, normal_z, up, area, centroid``.
    terms : vesiclekit.scene.Terms
        What the scene contains: ``terms.forces``, the force plug-ins
        (:mod:`vesiclekit.physics.forces`) in the order of the sum, and
        ``terms.tension``, the law :math:`\Sigma(A)` reported in ``Traction.sigma``.
    area0 : float
        Reference area for the strain :math:`\alpha = (A - A_0)/A_0`.
    parts : bool
        Also return each force's normal traction in ``Traction.parts``, keyed by its
        ``part`` name (``bending``, ``tension``, ``gravity``, ``electrostatic``, ...).

    Notes
    -----
    Each force gives a normal traction :math:`q` (applied as :math:`q\,n`; the 3D
    singularity subtraction needs this part) and optionally a non-normal vector.
    Electrostatics (paper Eq. 12) is the vertical pressure :math:`p(h)\hat z`.  With
    ``mode = "normal"`` (the default, as in the authors' code) only its normal
    projection :math:`p\, n_z\, n` is applied; it equals :math:`p\hat z` where the
    membrane faces the wall and keeps the whole traction normal.  With
    ``mode = "vertical"`` the full :math:`p\hat z` goes to ``Traction.vector``.  A
    force the scene does not ask for is never evaluated.
    """
    from .forces.base import normal_part
    area0 = _check_traction_arguments(geom, terms, area0)
    sigma = float(terms.tension.tension(geom.area, area0))
    q = np.zeros_like(np.asarray(geom.H, dtype=float))
    vector = None
    split = {}
    for force in terms.forces:
        qf, vf = force.traction(geom, area0)
        if qf is not None:
            q = q + qf
        if vf is not None:
            vector = vf if vector is None else vector + vf
        if parts:
            split[force.part] = normal_part(qf, vf, geom.normals)
    return Traction(q, vector, sigma, split)
