r"""The uniform membrane tension as a force plug-in: Laplace's :math:`q_\Sigma = -2\Sigma H`.

The law :math:`\Sigma(A)` is an :class:`~vesiclekit.physics.tension.EvansRawicz` or a
:class:`~vesiclekit.physics.tension.ConstantTension`; the scene and
:class:`~vesiclekit.scene.Terms` store the law, and :class:`Tension` applies it.

The ``[tension]`` table.  Left out, or without ``model``, the membrane is the paper's:
Evans-Rawicz (Eq. 6) with ``c = 0.1`` and ``K_A = 0.2`` N/m (``K_ext = 1.2e8`` in a
dimensionless scene, the same membrane at R0 = 10 um and 40 kT): stated defaults of a
membrane law, each of which a key overrides.  ``model = "constant"`` prescribes the
tension and so needs ``Sigma`` (no value of it is a default); ``Sigma`` with another
model would be computed over, and is refused.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...errors import ParameterError, _fmt, _kind, check_choice
from ..tension import ConstantTension, EvansRawicz, IncompressibleMembrane
from ..tractions import tension_traction
from .base import ForceBase, ranged, value

MODELS = ("evans-rawicz", "constant", "incompressible")


@dataclass(frozen=True)
class Tension(ForceBase):
    """The tension traction of ``law`` and its work :math:`\\int_{A_0}^A\\Sigma\\,dA'`."""
    law: Any
    name = "tension"
    table = True
    scene_field = "tension"
    required = True
    ranges = {
        "tension.c": dict(gt=0.0, le=100.0),
        "tension.K_ext": dict(ge=1e-3, le=1e17),
        "tension.Sigma": dict(ge=-1e15, le=1e15),
    }

    def traction(self, geom, area0):
        sigma = float(self.law.tension(geom.area, area0))
        return tension_traction(geom.H, sigma), None

    def energy(self, geom, area0):
        return float(self.law.energy(geom.area, area0))

    def stiffness(self, geom, k):
        r"""0: at fixed area a mode of wavenumber :math:`k` feels :math:`\Sigma k^2`, below
        the bending :math:`k^4` by :math:`\Sigma/k^2` at the finest spacing; left out of
        the step limits (which keep a factor 2 of margin)."""
        return 0.0

    @property
    def label(self) -> str:
        return f"tension ({self.law.name})"

    # --- the [tension] table -----------------------------------------------------------
    @classmethod
    def keys(cls, physical: bool) -> tuple:
        return ("model", "c", "K_A", "K_ext", "Sigma") if physical else \
            ("model", "c", "K_ext", "Sigma")

    @classmethod
    def physical_inputs(cls, table, context) -> dict:
        from .base import value as _v
        from ...units import USER_RANGES
        from ...errors import check_number
        lo, hi, unit, _ = USER_RANGES["K_A"]
        K_A = _v(table, "tension.K_A", None,
                 lambda n, v: check_number(n, v, ge=lo, le=hi, unit=unit))
        if K_A is not None and "K_ext" in table:
            raise ParameterError("tension.K_A and tension.K_ext are both given: give "
                                 "one of them (K_ext = K_A R0^2/kappa_b)")
        return {} if K_A is None else {"K_A": K_A}

    @classmethod
    def from_table(cls, table, context):
        check = ranged(cls.ranges)
        model = value(table, "tension.model", "evans-rawicz",
                      lambda n, v: check_choice(n, v, MODELS))
        # every key present is checked, also one the chosen model ignores
        c = value(table, "tension.c", 0.1, check)
        K_ext = value(table, "tension.K_ext", None, check)
        Sigma = value(table, "tension.Sigma", None, check)
        if model == "constant":
            if Sigma is None:   # no tension is a natural default of a constant law
                raise ParameterError('tension.Sigma is missing: model = "constant" needs '
                                     "the reduced tension Sigma = sigma R0^2/kappa_b")
            return ConstantTension(Sigma)
        if Sigma is not None:   # a tension the law would compute over: not silently
            raise ParameterError(f"tension.Sigma = {Sigma:.6g} is given but model = "
                                 f"{model!r} computes the tension from the area strain: "
                                 'set model = "constant" to prescribe it, or remove Sigma')
        if K_ext is None:
            K_ext = context.physical.K_ext if context.physical is not None else 1.2e8
        law = IncompressibleMembrane if model == "incompressible" else EvansRawicz
        return law(kappa_kT=context.kappa_kT, c=c, K_ext=K_ext)

    @classmethod
    def to_table(cls, law) -> dict:
        if isinstance(law, EvansRawicz):
            return {"model": law.name, "c": law.c, "K_ext": law.K_ext}
        return {"model": "constant", "Sigma": law.Sigma}

    @classmethod
    def check(cls, law, kappa_kT_range) -> None:
        """Check a law handed to a :class:`~vesiclekit.scene.Scene` directly."""
        check = ranged(cls.ranges)
        if isinstance(law, EvansRawicz):
            check("tension.c", law.c)
            check("tension.K_ext", law.K_ext)
            kappa_kT_range("vesicle.kappa_kT", law.kappa_kT)
        elif isinstance(law, ConstantTension):
            check("tension.Sigma", law.Sigma)
        else:
            raise ParameterError(f"tension = {_fmt(law)} is {_kind(law)}: "
                                 "must be an EvansRawicz or a ConstantTension")
