r"""The nonlinear double layer between membrane and glass as a force plug-in: the linear
superposition approximation (LSA), :mod:`vesiclekit.physics.double_layer`.

The pressure on a membrane element at the local height :math:`h` (R0) above the wall,
in units of :math:`\kappa_b/R_0^3`, is

.. math:: p(h) = P\,e^{-\kappa_{ie}h}, \qquad
          P = \frac{64 k_BT n_\infty R_0^3}{\kappa_b}
              \tanh\frac{e\psi_{glass}}{4k_BT}\tanh\frac{e\psi_{ves}}{4k_BT}
            = \frac{2\varepsilon\kappa^2\psi_{eff,glass}\psi_{eff,ves}R_0^3}{\kappa_b},

with the glass's Grahame potential from its charge and the vesicle at the saturated
:math:`\tanh = 1` (:math:`\psi_{eff,ves} = 4k_BT/e`, the paper's renormalised potential:
the LSA's own account of why the renormalised value is :math:`4k_BT/e`).  Energy per area
of wall :math:`W = p/\kappa_{ie}`, over the membrane :math:`E = -\oint W n_z\,dA`.
Derived in :mod:`vesiclekit.physics.double_layer`; the Derjaguin sphere-plate force
:math:`2\pi R W(h)` follows from the same :math:`W`.

Selected by ``[electrostatics] model = "lsa"`` (default ``"linear"``, paper Eq. 12): the
same table, keys and ``mode`` (normal projection or vertical) as
:class:`~vesiclekit.physics.forces.electrostatics.Electrostatics`, of which this is a
subclass, so every solver and tracker that handles the linear pressure handles this
one.  In a dimensionless scene ``psi_ie`` is read as :math:`P`, the pressure at contact
(the linear model's :math:`\psi_{ie}` is its pressure at contact too).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..double_layer import lsa_kernel, lsa_rigid_sphere_gap
from ...errors import ParameterError
from .electrostatics import Electrostatics


@dataclass(frozen=True)
class NonlinearDoubleLayer(Electrostatics):
    r"""LSA pressure :math:`\psi_{ie}\,e^{-\kappa_{ie}h}` (``psi_ie`` = :math:`P`, module
    docstring), applied as the linear one is (``mode``)."""

    name = "nonlinear_double_layer"
    label = "electrostatics (LSA)"
    table = False            # read from and written to the [electrostatics] table
    model = "lsa"

    def pressure(self, gap):
        return lsa_kernel(gap, self.psi_ie, self.kappa_ie)     # unchecked: trial stages

    def energy(self, geom, area0):
        W = lsa_kernel(geom.height, self.psi_ie, self.kappa_ie) / self.kappa_ie
        return float(-np.dot(W * np.asarray(geom.normal_z, dtype=float),
                             np.asarray(geom.weights, dtype=float)))

    def stiffness(self, geom, k):
        r""":math:`P\kappa_{ie}`, the largest :math:`|dp/dh|` (at contact)."""
        return self.psi_ie * self.kappa_ie

    def rigid_sphere_gap(self, g0: float) -> float:
        """The gap at which this pressure holds an undeformed sphere of weight ``g0``."""
        return lsa_rigid_sphere_gap(g0, self.psi_ie, self.kappa_ie, self.mode)

    def rest_gap(self, g0: float):
        """The LSA rigid-sphere rest gap (:meth:`rigid_sphere_gap`), or None when the
        pressure is too weak or too strong for a rigid sphere to balance; the film
        sizing of both solvers reads it."""
        try:
            return float(self.rigid_sphere_gap(g0))
        except ParameterError:
            return None

    def film_pressure(self):
        r"""``(p, reach)`` in "normal" mode: :math:`p(h) = P e^{-\kappa_{ie} h}` reaches
        ``cutoff`` of its contact value at :math:`h = \ln(1/\mathrm{cutoff})/\kappa_{ie}`."""
        if self.mode != "normal":
            return None
        return (self.pressure, lambda cutoff: math.log(1.0 / cutoff) / self.kappa_ie)
