r"""Screened electrostatics between the charged membrane and the charged glass.

Linear Poisson-Boltzmann in the Derjaguin approximation (paper Eqs. 7-12).  Both
surfaces are negative, so the pressure is repulsive.  Inputs in SI units.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import check_number
from .constants import BOLTZMANN, ELEMENTARY_CHARGE, AVOGADRO, VACUUM_PERMITTIVITY


def debye_length(salt_molar: float, temperature: float = 298.15,
                 relative_permittivity: float = 78.5) -> float:
    r"""Debye length of a 1:1 electrolyte (paper Eq. 7), in metres.

    .. math:: \lambda_D = \kappa^{-1} = \sqrt{\varepsilon_0\varepsilon_r k_B T / (2 e^2 N_A C)}

    with :math:`C` in mol/m^3.  At 25 C this is 0.304 nm / sqrt(C in mol/L).

    Parameters
    ----------
    salt_molar : float
        Salt concentration in mol/L (> 0).
    """
    check_number("salt concentration", salt_molar, gt=0, unit="mol/L")
    check_number("temperature", temperature, gt=0, unit="K")
    check_number("relative_permittivity", relative_permittivity, gt=0)
    c_m3 = 1000.0 * salt_molar
    kT = BOLTZMANN * temperature
    eps = VACUUM_PERMITTIVITY * relative_permittivity
    return math.sqrt(eps * kT / (2.0 * ELEMENTARY_CHARGE**2 * AVOGADRO * c_m3))


def glass_potential(sigma_glass: float, debye_length_m: float,
                    relative_permittivity: float = 78.5) -> float:
    r"""Surface potential of the glass (paper Eq. 9), in volts (magnitude).

    .. math:: \Psi_{glass} = \sigma_{glass}/(\varepsilon_0\varepsilon_r\kappa)

    Parameters
    ----------
    sigma_glass : float
        Surface charge density magnitude in C/m^2 (0.2 mC/m^2 = 2e-4).
    debye_length_m : float
        Debye length in metres.
    """
    check_number("sigma_glass", sigma_glass, ge=0, unit="C/m^2")
    check_number("debye_length", debye_length_m, gt=0, unit="m")
    return abs(sigma_glass) * debye_length_m / (VACUUM_PERMITTIVITY * relative_permittivity)


def renormalised_vesicle_potential(temperature: float = 298.15) -> float:
    r"""Renormalised potential of the highly charged membrane, :math:`4k_BT/e` (Eq. 11), volts."""
    check_number("temperature", temperature, gt=0, unit="K")
    return 4.0 * BOLTZMANN * temperature / ELEMENTARY_CHARGE


def derjaguin_pressure(gap, psi_ie: float, kappa_ie: float):
    r"""Dimensionless electrostatic pressure (paper Eq. 12),

    .. math:: p(h) = \frac{\psi_{ie}}{\cosh(\kappa_{ie} h / 2)},

    evaluated as :math:`2\psi_{ie} e^{-x}/(1 + e^{-2x})`, :math:`x = \kappa_{ie}|h|/2`,
    which never overflows (``kappa_ie`` reaches 1e4 for large vesicles in salt).

    Parameters
    ----------
    gap : float or array
        Local height of the membrane above the wall, in R0.
    psi_ie, kappa_ie : float
        Strength and inverse range of the pressure (:class:`vesiclekit.units.Groups`).
    """
    x = 0.5 * kappa_ie * np.abs(np.asarray(gap, dtype=float))
    e = np.exp(-x)
    return 2.0 * psi_ie * e / (1.0 + e * e)
