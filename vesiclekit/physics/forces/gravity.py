r"""The excess weight as a force plug-in: the hydrostatic jump :math:`q_g = -g_0(z - z_c)`."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..energy import gravitational_energy
from ..tractions import gravity_traction
from .base import ForceBase


@dataclass(frozen=True)
class Gravity(ForceBase):
    r"""Gravity on a vesicle heavier than the outer fluid by the Bond number ``g0``
    (from ``[vesicle]``; no table of its own).  Energy :math:`g_0 V z_c`."""
    g0: float
    name = "gravity"
    label = "gravity"

    def traction(self, geom, area0):
        zc = float(np.dot(geom.centroid, geom.up))
        return gravity_traction(geom.height, self.g0, zc), None

    def energy(self, geom, area0):
        return gravitational_energy(geom.volume, geom.centroid, geom.up, self.g0)

    def stiffness(self, geom, k):
        r"""0: the true value :math:`g_0|n_z| \le g_0` is below the bending stiffness
        :math:`k^4` of the finest mode by :math:`g_0/k^4` and is left out of the step limits."""
        return 0.0
