r"""The screened double-layer repulsion between membrane and glass as a force plug-in.

The dimensionless Derjaguin pressure :math:`p = \psi_{ie}/\cosh(\kappa_{ie}h/2)`
(paper Eq. 12, :func:`vesiclekit.physics.electrostatics.derjaguin_pressure`), pushing
the membrane away from the wall.  Table ``[electrostatics]``: a physical scene gives
``debye_nm`` or ``salt_mM`` and ``sigma_glass_mC`` (the groups follow from
:class:`vesiclekit.units.PhysicalParameters`), a dimensionless one ``kappa_ie`` and
``psi_ie``; both may give ``mode`` and ``model`` (``"linear"``, this pressure, or
``"lsa"``, the nonlinear double layer of
:mod:`vesiclekit.physics.forces.nonlinear_double_layer`).

Required and default keys.  The screening (``debye_nm`` or ``salt_mM``; ``kappa_ie``)
and, in a dimensionless scene, the strength ``psi_ie`` have no default: a table without
them is refused, naming the key.  ``sigma_glass_mC`` defaults to the paper's glass,
0.2 mC/m^2, ``mode`` to ``"normal"`` (as the authors' code) and ``model`` to
``"linear"`` (paper Eq. 12): stated defaults of the paper's experiment.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError, check_choice, check_number
from .. import tractions
from ..energy import electrostatic_energy
from .base import ForceBase, ranged, value

MODES = ("normal", "vertical")
MODELS = ("linear", "lsa")

RANGES = {
    "electrostatics.kappa_ie": dict(ge=1e-4, le=1e8),
    "electrostatics.psi_ie": dict(ge=0.0, le=1e20),
}


@dataclass(frozen=True)
class Electrostatics(ForceBase):
    r"""The dimensionless Derjaguin pressure :math:`\psi_{ie}/\cosh(\kappa_{ie}h/2)`.

    ``mode`` is "normal" (apply the normal projection :math:`p\,n_z\,n`, as the
    authors' code) or "vertical" (:math:`p\hat z`, paper Eq. 12).  Energy
    :math:`\int_V p\,dV` (:func:`vesiclekit.physics.energy.electrostatic_energy`),
    of which neither mode is the exact gradient.

    The vertical form adds the tangential traction :math:`p(\hat z - n_z n)`, which a
    membrane of uniform tension does not oppose: it drives a steady flow along the
    membrane, and a run comes to a stationary shape whose net force is not zero (it ends
    at its end time, not at equilibrium;
    :func:`vesiclekit.paper.claims_experiment.vertical_force_shares`).
    """
    psi_ie: float
    kappa_ie: float
    mode: str = "normal"

    name = "electrostatics"
    part = "electrostatic"
    label = "electrostatics"
    table = True
    conservative = False
    needs_wall = True
    scene_field = "electrostatics"
    ranges = RANGES
    model = "linear"

    def __post_init__(self):
        check = ranged(RANGES)
        object.__setattr__(self, "psi_ie", check("electrostatics.psi_ie", self.psi_ie))
        object.__setattr__(self, "kappa_ie", check("electrostatics.kappa_ie", self.kappa_ie))
        check_choice("electrostatics.mode", self.mode, MODES)

    def pressure(self, gap):
        """The Derjaguin pressure at the local height ``gap`` (R0)."""
        # looked up at call time: tests watch tractions.electrostatic_pressure
        return tractions.electrostatic_pressure(gap, self.psi_ie, self.kappa_ie)

    def traction(self, geom, area0):
        p = self.pressure(geom.height)
        if self.mode == "vertical":
            return None, p[:, None] * np.asarray(geom.up)[None, :]
        return p * geom.normal_z, None

    def energy(self, geom, area0):
        return electrostatic_energy(geom.height, geom.normal_z, geom.weights,
                                    self.psi_ie, self.kappa_ie)

    @property
    def film_layer(self) -> float:
        r""":math:`6/\kappa_{ie}`: a membrane that high above the wall feels
        :math:`\operatorname{sech}3 \approx 0.1` of the contact pressure."""
        return 6.0 / self.kappa_ie

    def rest_gap(self, g0: float):
        """The gap at which a rigid sphere of weight ``g0`` rests on this pressure
        (:func:`vesiclekit.physics.electrostatics.rigid_sphere_equilibrium_gap`), or
        None when the pressure is too weak or too strong for it to balance."""
        from vesiclekit.physics.electrostatics import rigid_sphere_equilibrium_gap
        try:
            return float(rigid_sphere_equilibrium_gap(g0, self.psi_ie, self.kappa_ie,
                                                      self.mode))
        except ParameterError:      # too heavy or too light for a rigid sphere to balance
            return None

    def film_pressure(self):
        r"""``(p, reach)`` when the traction is :math:`p(h)\,n_z\,\mathbf n` ("normal"
        mode): the pressure as a function of the height, and ``reach(cutoff)``, the
        height below which it exceeds ``cutoff`` of its contact value; None otherwise."""
        if self.mode != "normal":
            return None
        from vesiclekit.physics.electrostatics import derjaguin_kernel
        return (lambda h: derjaguin_kernel(h, self.psi_ie, self.kappa_ie),
                lambda cutoff: 2.0 / self.kappa_ie * math.log(2.0 / cutoff))

    def stiffness(self, geom, k):
        r""":math:`\psi_{ie}\kappa_{ie}/4`, the largest :math:`|dp/dh|` at any gap
        (:math:`\sinh x/\cosh^2 x \le 1/2`)."""
        return 0.25 * self.psi_ie * self.kappa_ie

    def rigid_sphere_gap(self, g0: float) -> float:
        """The gap at which this pressure holds an undeformed sphere of weight ``g0``
        (:func:`vesiclekit.physics.electrostatics.rigid_sphere_equilibrium_gap`)."""
        from ..electrostatics import rigid_sphere_equilibrium_gap
        return rigid_sphere_equilibrium_gap(g0, self.psi_ie, self.kappa_ie, self.mode)

    # --- the [electrostatics] table --------------------------------------------------------
    @classmethod
    def keys(cls, physical: bool) -> tuple:
        return ("debye_nm", "salt_mM", "sigma_glass_mC", "mode", "model") if physical else \
            ("kappa_ie", "psi_ie", "mode", "model")

    @classmethod
    def physical_inputs(cls, table, context) -> dict:
        from ...units import USER_RANGES

        def user(dotted, v):
            lo, hi, unit, _ = USER_RANGES[dotted.rsplit(".", 1)[1]]
            return check_number(dotted, v, ge=lo, le=hi, unit=unit)
        out = {key: value(table, f"electrostatics.{key}", None, user)
               for key in ("debye_nm", "salt_mM", "sigma_glass_mC")}
        if out["debye_nm"] is not None and out["salt_mM"] is not None:
            raise ParameterError("electrostatics.debye_nm and electrostatics.salt_mM are "
                                 "both given: give one of them")
        if out["debye_nm"] is None and out["salt_mM"] is None:
            # the screening is what the experiment varies: no value of it is a default
            raise ParameterError("electrostatics.debye_nm is missing: a charged scene "
                                 "gives its screening, debye_nm (the Debye length, nm) or "
                                 "salt_mM (a 1:1 salt, mM); leave out [electrostatics] "
                                 "for an uncharged scene")
        out["charged"] = True
        return out

    @classmethod
    def from_table(cls, table, context):
        from ..double_layer import check_linear_double_layer, lsa_contact_group
        mode = value(table, "electrostatics.mode", "normal",
                     lambda n, v: check_choice(n, v, MODES))
        model = value(table, "electrostatics.model", "linear",
                      lambda n, v: check_choice(n, v, MODELS))
        # each double-layer model is a subclass naming its ``model`` (one file each):
        # found by that name, so this module imports none of them
        cls = next(c for c in (Electrostatics, *Electrostatics.__subclasses__())
                   if c.model == model)
        if context.physical is not None:
            p = context.physical
            check_linear_double_layer(p, model)
            amplitude = lsa_contact_group(p) if model == "lsa" else p.psi_ie
            return cls(amplitude, p.kappa_ie, mode)
        for key in ("kappa_ie", "psi_ie"):
            if key not in table:
                raise ParameterError(f"electrostatics.{key} is missing: a "
                                     "dimensionless scene gives kappa_ie and psi_ie")
        check = ranged(RANGES)
        return cls(check("electrostatics.psi_ie", table["psi_ie"]),
                   check("electrostatics.kappa_ie", table["kappa_ie"]), mode)

    @classmethod
    def to_table(cls, es) -> dict:
        return {"kappa_ie": es.kappa_ie, "psi_ie": es.psi_ie, "mode": es.mode,
                "model": es.model}
