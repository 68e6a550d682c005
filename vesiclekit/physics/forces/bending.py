r"""Helfrich bending as a force plug-in: :math:`q_b = 2(\nabla_s^2H + 2H(H^2 - K))`."""
from __future__ import annotations

from dataclasses import dataclass

from ..energy import bending_energy
from ..tractions import bending_traction
from .base import ForceBase


@dataclass(frozen=True)
class Bending(ForceBase):
    r"""The bending traction and the Helfrich energy :math:`2\int H^2\,dA` (units of
    :math:`\kappa_b`).  Always present unless ``Terms(bending=False)``; no table."""
    name = "bending"
    label = "bending"

    def traction(self, geom, area0):
        return bending_traction(geom.H, geom.K, geom.lap_H), None

    def energy(self, geom, area0):
        return bending_energy(geom.H, geom.weights)

    def stiffness(self, geom, k):
        r""":math:`k^4`: on a flat membrane :math:`H = -\tfrac12\nabla^2\delta`, so a mode
        :math:`\delta\cos kx` feels :math:`q_b = 2\nabla_s^2 H = -k^4\delta`."""
        return k**4
