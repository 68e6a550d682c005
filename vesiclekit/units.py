r"""Physical parameters in SI units, the dimensionless groups, and the way back.

Scaling (REFERENCE.md section 1): length :math:`R_0`; time
:math:`t_0 = \mu(1+\lambda)/(\Delta\rho\, g R_0)`; traction :math:`f_0 = \kappa_b/R_0^3`;
velocity :math:`R_0/t_0 = \Delta\rho\, g R_0^2/(\mu(1+\lambda))`.  The groups are

* :math:`g_0 = \Delta\rho\, g R_0^4/\kappa_b` (a Bond number: gravity against bending),
* :math:`\kappa_{ie} = R_0/\lambda_D` (vesicle size in Debye lengths),
* :math:`\psi_{ie} = R_0^2\kappa_{ie}|\sigma_{glass}| k_BT/(2\pi e\,\kappa_b)` (electrostatic
  pressure at contact, in units of :math:`f_0`),
* :math:`K_{ext} = K_A R_0^2/\kappa_b` (direct stretching, ~1e8).
"""
from __future__ import annotations

from dataclasses import dataclass, asdict, replace
import math

from .errors import check_number, ParameterError
from .physics.constants import BOLTZMANN, ELEMENTARY_CHARGE, STANDARD_GRAVITY
from .physics.electrostatics import debye_length, glass_potential, renormalised_vesicle_potential


@dataclass(frozen=True)
class PhysicalParameters:
    """A vesicle experiment in SI units, with the paper's defaults (REFERENCE.md sec. 7).

    Parameters
    ----------
    radius : float
        R0, radius of the undeformed sphere (m). Default 10 um.
    delta_rho : float
        Density excess inside over outside (kg/m^3): 1 M sucrose in 1 M glucose, 35.
    gravity : float
        Gravitational acceleration (m/s^2).
    temperature : float
        (K).
    kappa_kT : float
        Bending rigidity kappa_b in units of kT (40).
    K_A : float
        Direct area-stretching modulus (N/m), 0.2.
    viscosity : float
        Outer viscosity mu (Pa s), 1e-3.
    viscosity_ratio : float
        lambda = inner/outer viscosity (1 in the paper).
    sigma_glass : float
        Magnitude of the glass surface charge (C/m^2), 0.2 mC/m^2; the
        interaction is repulsive (both surfaces are negative).
    relative_permittivity : float
        Of water, 78.5.
    debye_length : float or None
        (m); None means no electrostatics.
    """
    radius: float = 10e-6
    delta_rho: float = 35.0
    gravity: float = STANDARD_GRAVITY
    temperature: float = 298.15
    kappa_kT: float = 40.0
    K_A: float = 0.2
    viscosity: float = 1.0e-3
    viscosity_ratio: float = 1.0
    sigma_glass: float = 0.2e-3
    relative_permittivity: float = 78.5
    debye_length: float | None = 214e-9

    def __post_init__(self):
        check_number("radius", self.radius, gt=0, unit="m")
        check_number("delta_rho", self.delta_rho, gt=0, unit="kg/m^3")
        check_number("gravity", self.gravity, gt=0, unit="m/s^2")
        check_number("temperature", self.temperature, gt=0, unit="K")
        check_number("kappa_kT", self.kappa_kT, gt=0, unit="kT")
        check_number("K_A", self.K_A, gt=0, unit="N/m")
        check_number("viscosity", self.viscosity, gt=0, unit="Pa s")
        check_number("viscosity_ratio", self.viscosity_ratio, gt=0)
        check_number("sigma_glass", self.sigma_glass, ge=0, unit="C/m^2")
        check_number("relative_permittivity", self.relative_permittivity, gt=0)
        if self.debye_length is not None:
            check_number("debye_length", self.debye_length, gt=0, unit="m")

    @classmethod
    def from_user(cls, radius_um=None, debye_nm=None, salt_mM=None, kappa_kT=None,
                  delta_rho=None, sigma_glass_mC=None, viscosity=None, viscosity_ratio=None,
                  temperature=None, K_A=None, charged=True):
        """Build from the units people use: um, nm, mM, mC/m^2, kT.

        Give at most one of ``debye_nm`` and ``salt_mM`` (a 1:1 electrolyte);
        with neither, the paper's 214 nm is used when ``charged``.
        """
        kw = {}
        if radius_um is not None:
            kw["radius"] = check_number("radius_um", radius_um, gt=0, unit="um") * 1e-6
        if debye_nm is not None and salt_mM is not None:
            raise ParameterError("debye_nm and salt_mM are both given: give one of them")
        if temperature is not None:
            kw["temperature"] = check_number("temperature", temperature, gt=0, unit="K")
        if debye_nm is not None:
            kw["debye_length"] = check_number("debye_nm", debye_nm, gt=0, unit="nm") * 1e-9
        elif salt_mM is not None:
            c = check_number("salt_mM", salt_mM, gt=0, unit="mM") * 1e-3
            kw["debye_length"] = debye_length(c, kw.get("temperature", 298.15))
        elif not charged:
            kw["debye_length"] = None
        for name, value, key in (("kappa_kT", kappa_kT, "kappa_kT"),
                                 ("delta_rho", delta_rho, "delta_rho"),
                                 ("viscosity", viscosity, "viscosity"),
                                 ("viscosity_ratio", viscosity_ratio, "viscosity_ratio"),
                                 ("K_A", K_A, "K_A")):
            if value is not None:
                kw[key] = float(value)
        if sigma_glass_mC is not None:
            kw["sigma_glass"] = check_number("sigma_glass_mC", sigma_glass_mC, ge=0,
                                             unit="mC/m^2") * 1e-3
        return cls(**kw)

    def replace(self, **changes) -> "PhysicalParameters":
        return replace(self, **changes)

    # --- energies and scales -------------------------------------------------
    @property
    def kT(self) -> float:
        return BOLTZMANN * self.temperature

    @property
    def kappa_b(self) -> float:
        """Bending rigidity (J)."""
        return self.kappa_kT * self.kT

    @property
    def charged(self) -> bool:
        return self.debye_length is not None and self.sigma_glass > 0

    @property
    def g0(self) -> float:
        r""":math:`g_0 = \Delta\rho\, g R_0^4/\kappa_b`."""
        return self.delta_rho * self.gravity * self.radius**4 / self.kappa_b

    @property
    def kappa_ie(self) -> float | None:
        r""":math:`\kappa_{ie} = R_0/\lambda_D` (None without electrostatics)."""
        return None if self.debye_length is None else self.radius / self.debye_length

    @property
    def psi_ie(self) -> float | None:
        r""":math:`\psi_{ie} = R_0^2 \kappa_{ie} |\sigma_{glass}| k_BT/(2\pi e \kappa_b)`."""
        if self.debye_length is None:
            return None
        return (self.radius**2 * self.kappa_ie * self.sigma_glass * self.kT
                / (2.0 * math.pi * ELEMENTARY_CHARGE * self.kappa_b))

    @property
    def K_ext(self) -> float:
        r""":math:`K_{ext} = K_A R_0^2/\kappa_b`."""
        return self.K_A * self.radius**2 / self.kappa_b

    @property
    def t0(self) -> float:
        r"""Time unit :math:`t_0 = \mu(1+\lambda)/(\Delta\rho\, g R_0)` (s)."""
        return self.viscosity * (1.0 + self.viscosity_ratio) / (self.delta_rho * self.gravity
                                                                * self.radius)

    @property
    def velocity_scale(self) -> float:
        r"""Velocity unit :math:`R_0/t_0` (m/s)."""
        return self.radius / self.t0

    @property
    def glass_potential(self) -> float | None:
        """Glass surface potential (V), paper Eq. 9."""
        if self.debye_length is None:
            return None
        return glass_potential(self.sigma_glass, self.debye_length, self.relative_permittivity)

    @property
    def vesicle_potential(self) -> float:
        """Renormalised vesicle potential 4kT/e (V), paper Eq. 11."""
        return renormalised_vesicle_potential(self.temperature)

    # --- back to physical units ---------------------------------------------
    def gap_um(self, h: float) -> float:
        """A length in R0 (a gap) in micrometres."""
        return h * self.radius * 1e6

    def time_s(self, t: float) -> float:
        """A time in t0 in seconds."""
        return t * self.t0

    def velocity_um_s(self, u: float) -> float:
        """A velocity in R0/t0 in micrometres per second."""
        return u * self.velocity_scale * 1e6

    def groups(self) -> dict:
        """The dimensionless groups and scales as one flat dictionary (the CLI's JSON)."""
        return {
            "g0": self.g0,
            "kappa_ie": self.kappa_ie,
            "psi_ie": self.psi_ie,
            "K_ext": self.K_ext,
            "debye_nm": None if self.debye_length is None else self.debye_length * 1e9,
            "t0_s": self.t0,
            "velocity_scale_um_s": self.velocity_scale * 1e6,
            "radius_um": self.radius * 1e6,
            "kappa_kT": self.kappa_kT,
            "viscosity_ratio": self.viscosity_ratio,
            "glass_potential_mV": None if self.glass_potential is None
            else self.glass_potential * 1e3,
            "vesicle_potential_mV": self.vesicle_potential * 1e3,
        }

    def as_dict(self) -> dict:
        return asdict(self)
