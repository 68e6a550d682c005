r"""The van der Waals attraction between the membrane and the glass.

Non-retarded Hamaker pressure between two half-spaces a distance :math:`h` apart,

.. math:: p_{vdW}(h) = -\frac{A}{6\pi h^3},

with :math:`A` the Hamaker constant of glass and lipid across water (of order
:math:`10^{-20}` J).  In units of the bending pressure :math:`\kappa_b/R_0^3`, with
:math:`h` in :math:`R_0`,

.. math:: \tilde p(\tilde h) = -\frac{\tilde A}{6\pi\tilde h^3},\qquad
          \tilde A = A/\kappa_b,

independent of the radius (:math:`\tilde A = 0.061` for :math:`A = 10^{-20}` J and
:math:`\kappa_b = 40\,k_BT`).  It is applied like the electrostatic pressure, as its
normal projection :math:`p\,n_z\,n`, so it pulls the membrane where it faces the wall.
Its energy per area of wall is :math:`W(h) = \int_h^\infty p\,dh' = -\tilde A/(12\pi h^2)`
and over the closed membrane :math:`E = -\oint W n_z\,dA = \int_V p\,dV`
(:mod:`vesiclekit.physics.energy`).

Contact.  Nothing in the model resists an :math:`h^{-3}` pull for ever: the film of
lateral size :math:`\ell = \sqrt{2h}` under a vesicle of unit curvature bends back
with the stiffness :math:`k^4 = \pi^4/(4h^2)` of its softest mode
(:math:`k = \pi/\ell`), while the attraction pulls harder on the closer parts with
:math:`dp/dh = \tilde A/(2\pi h^4)`.  Below the gap where the two are equal,

.. math:: h_c = \sqrt{2\tilde A/\pi^5} \approx 0.081\sqrt{\tilde A}

(0.020 R0, 200 nm at R0 = 10 um, for 1e-20 J), the film is linearly unstable and
jumps into molecular contact: the membrane counts as adhered (``contact_gap``).
The double layer's own stiffness is left out: a screened one is spent long before
(:math:`\psi_{ie}\kappa_{ie}e^{-\kappa_{ie}h/2}` is 1e-2 at 200 nm with a 5.5 nm
Debye length), and the paper's charged vesicle rests ten times further out.

Off unless the scene has a ``[van_der_waals]`` table: ``hamaker_J`` (J) in a
physical scene, ``hamaker`` (:math:`A/\kappa_b`) in a dimensionless one.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ...errors import ParameterError, check_number
from .base import ForceBase, ranged

#: Hamaker constants of real interfaces across water span 1e-21 to 1e-19 J; above
#: 1e-18 J nothing is water-like.  The dimensionless bound holds that over 1 kT.
RANGES = {"van_der_waals.hamaker": dict(ge=0.0, le=1e3, unit="kappa_b")}
HAMAKER_J_RANGE = dict(ge=0.0, le=1e-18, unit="J")


def _pressure(h, hamaker):
    return -hamaker / (6.0 * math.pi * h**3)


def _energy_per_area(h, hamaker):
    return -hamaker / (12.0 * math.pi * h * h)


def _checked(gap, hamaker):
    from ..electrostatics import check_gap
    check_number("hamaker", hamaker, ge=0.0)
    return check_gap(gap, positive=True)


def hamaker_pressure(gap, hamaker: float):
    r"""Non-retarded van der Waals pressure :math:`-\tilde A/(6\pi h^3)` (attractive, < 0).

    ``gap`` must be finite and ``> 0`` (the pressure diverges at contact) and ``hamaker``
    ``>= 0``; either may be in R0 and :math:`\kappa_b`, or in m and J (then Pa)."""
    return _pressure(_checked(gap, hamaker), hamaker)


def hamaker_energy_per_area(gap, hamaker: float):
    r"""Interaction energy per area of wall :math:`W(h) = \int_h^\infty p\,dh' = -\tilde A/(12\pi h^2)`
    (``gap`` and ``hamaker`` as in :func:`hamaker_pressure`)."""
    return _energy_per_area(_checked(gap, hamaker), hamaker)


@dataclass(frozen=True)
class VanDerWaals(ForceBase):
    r"""The Hamaker attraction to the wall, ``hamaker`` :math:`= A/\kappa_b` (module docstring)."""
    hamaker: float

    name = "van_der_waals"
    part = "van_der_waals"
    label = "van der Waals"
    table = True
    conservative = False          # the normal projection, like the electrostatics
    needs_wall = True
    ranges = RANGES

    def __post_init__(self):
        object.__setattr__(self, "hamaker",
                           check_number("van_der_waals.hamaker", self.hamaker,
                                        **RANGES["van_der_waals.hamaker"]))

    @property
    def contact_gap(self) -> float:
        r""":math:`h_c = \sqrt{2\tilde A/\pi^5}`: below it the attraction beats the film's bending."""
        return math.sqrt(2.0 * self.hamaker / math.pi**5)

    def _height(self, geom):
        # below the contact gap the run has ended; the floor keeps trial stages finite
        return np.maximum(np.asarray(geom.height, dtype=float), 0.5 * self.contact_gap)

    def traction(self, geom, area0):
        return _pressure(self._height(geom), self.hamaker) * geom.normal_z, None

    def energy(self, geom, area0):
        W = _energy_per_area(self._height(geom), self.hamaker)
        return float(-np.dot(W * np.asarray(geom.normal_z), np.asarray(geom.weights)))

    def stiffness(self, geom, k):
        r"""The largest :math:`|dp/dh| = \tilde A/(2\pi h^4)` over the membrane's heights."""
        h = float(np.min(self._height(geom)))
        return self.hamaker / (2.0 * math.pi * h**4)

    # --- the [van_der_waals] table ---------------------------------------------------------
    @classmethod
    def keys(cls, physical: bool) -> tuple:
        return ("hamaker_J",) if physical else ("hamaker",)

    @classmethod
    def from_table(cls, table, context):
        key = "hamaker_J" if context.physical_scene else "hamaker"
        if key not in table:
            raise ParameterError(f"van_der_waals.{key} is missing: "
                                 + ("the Hamaker constant in J (about 1e-20)"
                                    if context.physical_scene else
                                    "the Hamaker constant in units of kappa_b"))
        if context.physical_scene:
            A = check_number("van_der_waals.hamaker_J", table[key], **HAMAKER_J_RANGE)
            return cls(A / context.physical.kappa_b)
        return cls(ranged(RANGES)("van_der_waals.hamaker", table[key]))

    @classmethod
    def to_table(cls, force) -> dict:
        return {"hamaker": force.hamaker}
