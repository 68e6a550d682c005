r"""The energy of the membrane forces, for both geometries.

Every traction of :mod:`vesiclekit.physics.tractions` that is conservative is
:math:`f = -\delta E/\delta x`, the force per area the membrane exerts on the
fluid.  In Stokes flow the power the membrane puts into the fluid is dissipated,
:math:`\int f\cdot u\,dA \ge 0`, so along a run

.. math:: \frac{dE}{dt} = -\int_S f\cdot\dot x\,dA \le 0 :

the energy of a scene whose forces are all conservative never increases (it is
a Lyapunov function of the dynamics).  Units of :math:`\kappa_b`, with

.. math::

    E = \underbrace{2\int_S H^2\,dA}_{\text{bending}}
      + \underbrace{\int_{A_0}^{A}\Sigma(A')\,dA'}_{\text{tension work}}
      + \underbrace{g_0 V z_c}_{\text{gravity}}
      \;\Big[+ \underbrace{\int_V p(z)\,dV}_{\text{electrostatic}}\Big].

* Bending: the Helfrich energy :math:`(\kappa_b/2)\int(2H)^2dA` (the Gaussian
  term is a topological constant); its gradient is
  :math:`2(\nabla_s^2H + 2H(H^2 - K))\,n`.
* Tension: with :math:`\delta A = \int 2H\,\delta x\cdot n\,dA`, the gradient of
  :math:`W(A)` is :math:`\Sigma\,2H n`, i.e. the traction :math:`-2\Sigma H n`.
  ``terms.tension.energy(area, area0)``: exact for a constant tension and for the
  compressed branch, quadrature to 1e-12 for Evans-Rawicz.
* Gravity: :math:`g_0 V z_c = g_0\int_V z\,dV` varies by :math:`g_0\int z\,\delta x\cdot n\,dA`;
  its gradient is the hydrostatic traction :math:`-g_0 z\,n` (applied as
  :math:`-g_0(z - z_c)n`, which differs by a uniform pressure that does no work at
  fixed volume) and its net force :math:`-g_0 V\hat z` the weight.
* Electrostatics, Derjaguin: the interaction energy per area of wall is
  :math:`W(h) = \int_h^\infty p\,dh' = (4\psi_{ie}/\kappa_{ie})\arctan e^{-\kappa_{ie}h/2}`.
  Counted per area of the wall (the projection of the membrane), over the closed
  surface it is :math:`E_{el} = -\oint W(h)\,n_z\,dA = \int_V p(z)\,dV`
  (divergence theorem, :math:`\partial_z W = -p`), whose exact gradient is the
  traction :math:`-p\,n`.  Neither applied mode is that:

  - ``"normal"`` applies :math:`p\,n_z\,n = -p\,n + p(1 + n_z)\,n`;
  - ``"vertical"`` applies :math:`p\,\hat z = -p\,n + p(\hat z + n)`.

  Both equal :math:`-p\,n` where the membrane faces the wall squarely
  (:math:`n = -\hat z`).  With :math:`\theta` the tilt of the membrane from the
  wall, the normal mode differs at second order (:math:`1 + n_z \approx \theta^2/2`),
  the vertical one at first order but tangentially (:math:`\hat z + n \approx \theta t`;
  its normal part is the normal mode's).  Neither is the gradient of
  :math:`E_{el}`, nor of the area-weighted form :math:`\int W\,dA`, whose gradient
  :math:`(p\,n_z - 2HW)\,n` has an extra curvature term; the normal mode has a
  nonzero curl in shape space (tests/test_energy.py), so it is the gradient of no
  energy at all.
  :math:`E_{el}` is therefore reported under its own name, and a charged scene's
  ``conservative`` flag is False: its total energy decreases only up to the power of
  those differences.

* Van der Waals (:mod:`vesiclekit.physics.forces.van_der_waals`): the same
  construction with :math:`W(h) = -\tilde A/(12\pi h^2)`, applied as the normal
  projection too, so not conservative either.

Each force plug-in (:mod:`vesiclekit.physics.forces`) gives its own term;
:func:`membrane_energy` sums them.  Only the names both geometries provide are used: ``H, weights, area, volume,
centroid, height, normal_z, up``.
"""
from __future__ import annotations

import numpy as np


def bending_energy(H, weights) -> float:
    r"""Helfrich energy :math:`2\int H^2 dA \approx 2\sum_i H_i^2 w_i` (:math:`8\pi` on a sphere)."""
    H = np.asarray(H, dtype=float)
    return float(2.0 * np.dot(H * H, np.asarray(weights, dtype=float)))


def gravitational_energy(volume: float, centroid, up, g0: float) -> float:
    r"""Potential energy :math:`g_0 V z_c` of the excess weight (units of :math:`\kappa_b`)."""
    return float(g0) * float(volume) * float(np.dot(np.asarray(centroid), np.asarray(up)))


def derjaguin_energy_per_area(gap, psi_ie: float, kappa_ie: float):
    r"""Interaction energy per area of wall :math:`W(h) = \int_h^\infty p(h')\,dh'`,

    .. math:: W(h) = \frac{4\psi_{ie}}{\kappa_{ie}}\arctan e^{-\kappa_{ie}|h|/2},

    for the pressure :math:`p = \psi_{ie}/\cosh(\kappa_{ie}h/2)` of
    :func:`~vesiclekit.physics.electrostatics.derjaguin_pressure`; no overflow for
    any :math:`\kappa_{ie}h`.
    """
    x = 0.5 * kappa_ie * np.abs(np.asarray(gap, dtype=float))
    return 4.0 * psi_ie / kappa_ie * np.arctan(np.exp(-x))


def electrostatic_energy(height, normal_z, weights, psi_ie: float, kappa_ie: float) -> float:
    r"""Derjaguin energy per area of wall over the closed membrane,
    :math:`E_{el} = -\oint W(h)\,n_z\,dA = \int_V p(z)\,dV` (module docstring)."""
    W = derjaguin_energy_per_area(height, psi_ie, kappa_ie)
    return float(-np.dot(W * np.asarray(normal_z, dtype=float), np.asarray(weights, dtype=float)))


def membrane_energy(geom, terms, area0: float) -> dict:
    r"""Each energy of the scene's forces on one geometry, and their sum.

    Parameters
    ----------
    geom : geometry
        Provides ``H, weights, area, volume, centroid, height, normal_z, up``.
    terms : vesiclekit.scene.Terms
        As for :func:`~vesiclekit.physics.tractions.membrane_traction`.
    area0 : float
        Reference area of the tension work.

    Returns
    -------
    dict
        One entry per force that has an energy, keyed by its ``part`` name:
        ``bending`` (0.0 when bending is off), ``tension``, ``gravity`` and, when the
        scene has them, ``electrostatic`` (:math:`\int_V p\,dV`) and ``van_der_waals``,
        all in units of :math:`\kappa_b`; ``total``, the sum of those present;
        ``conservative``, True when every applied traction is the exact gradient of
        ``total`` (no electrostatics, no van der Waals).
    """
    out = {"bending": 0.0}
    conservative = True
    for force in terms.forces:
        e = force.energy(geom, area0)
        if e is not None:
            out[force.part] = float(e)
        conservative = conservative and force.conservative
    out["total"] = float(sum(out.values()))
    out["conservative"] = conservative
    return out
