r"""Screened electrostatics between the charged membrane and the charged glass.

Linear Poisson-Boltzmann in the Derjaguin approximation (paper Eqs. 7-12).  Both
surfaces are negative, so the pressure is repulsive.  Inputs in SI units.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, check_choice, check_number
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
    # above ~10 mol/L no salt dissolves; the bounds also keep the result a finite float
    check_number("salt concentration", salt_molar, gt=0, le=10.0, unit="mol/L")
    check_number("temperature", temperature, gt=0, le=1e4, unit="K")
    check_number("relative_permittivity", relative_permittivity, ge=1, le=1e4)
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
    check_number("sigma_glass", sigma_glass, ge=0, le=1.0, unit="C/m^2")
    check_number("debye_length", debye_length_m, gt=0, le=1.0, unit="m")
    check_number("relative_permittivity", relative_permittivity, ge=1, le=1e4)
    return abs(sigma_glass) * debye_length_m / (VACUUM_PERMITTIVITY * relative_permittivity)


def renormalised_vesicle_potential(temperature: float = 298.15) -> float:
    r"""Renormalised potential of the highly charged membrane, :math:`4k_BT/e` (Eq. 11), volts."""
    check_number("temperature", temperature, gt=0, le=1e4, unit="K")
    return 4.0 * BOLTZMANN * temperature / ELEMENTARY_CHARGE


def check_gap(gap, name: str = "gap", positive: bool = False) -> np.ndarray:
    """Return ``gap`` as a float array after checking that every entry is a height above
    the wall: a finite number ``>= 0`` (``> 0`` with ``positive``), in R0.

    The public pressure and energy laws call it; the solvers call the unchecked kernels
    (:func:`derjaguin_kernel`), whose trial stages may dip below the wall.
    """
    from ..errors import _fmt, _kind
    if isinstance(gap, (bool, np.bool_, str, bytes)):
        raise ParameterError(f"{name} = {_fmt(gap)} is {_kind(gap)}: must be a height above "
                             "the wall, a number >= 0 (R0)")
    try:
        h = np.asarray(gap, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_fmt(gap)} is {_kind(gap)}: must be a height above "
                             "the wall, a number >= 0 (R0)") from None
    bad = ~np.isfinite(h) | ((h <= 0) if positive else (h < 0))
    if np.any(bad):
        first = h.ravel()[np.argmax(bad.ravel())]
        where = "" if h.ndim == 0 else f" ({int(bad.sum())} of {h.size} entries)"
        bound = "> 0" if positive else ">= 0"
        raise ParameterError(f"{name} = {_fmt(float(first))}{where} is out of range: must be "
                             f"a finite height above the wall, {bound} (R0)")
    return h


def derjaguin_kernel(gap, psi_ie: float, kappa_ie: float):
    r""":func:`derjaguin_pressure` without the checks, for the solvers' inner loops: a
    trial stage may put a node below the wall, and :math:`|h|` keeps the value finite there
    (the step is then refused by the contact check, not by an overflow)."""
    x = 0.5 * kappa_ie * np.abs(np.asarray(gap, dtype=float))
    e = np.exp(-x)
    return 2.0 * psi_ie * e / (1.0 + e * e)


def derjaguin_pressure(gap, psi_ie: float, kappa_ie: float):
    r"""Dimensionless electrostatic pressure (paper Eq. 12),

    .. math:: p(h) = \frac{\psi_{ie}}{\cosh(\kappa_{ie} h / 2)},\qquad h \ge 0,

    evaluated as :math:`2\psi_{ie} e^{-x}/(1 + e^{-2x})`, :math:`x = \kappa_{ie}h/2`,
    which never overflows (``kappa_ie`` reaches 1e4 for large vesicles in salt).

    Parameters
    ----------
    gap : float or array
        Local height of the membrane above the wall, in R0: finite and ``>= 0``.
    psi_ie, kappa_ie : float
        Strength and inverse range of the pressure, the groups :math:`\psi_{ie}` and
        :math:`\kappa_{ie}` (:attr:`vesiclekit.units.PhysicalParameters.psi_ie`, ``.kappa_ie``),
        in the ranges of a scene (``psi_ie`` in [0, 1e20], ``kappa_ie`` in [1e-4, 1e8]).

    Raises
    ------
    ParameterError
        a gap that is NaN, infinite or negative (below the wall), or a group out of range.
    """
    h = check_gap(gap)
    _check_groups(psi_ie, kappa_ie)
    return derjaguin_kernel(h, psi_ie, kappa_ie)


def sphere_electrostatic_force(gap: float, psi_ie: float, kappa_ie: float,
                               mode: str = "normal") -> float:
    r"""Net vertical electrostatic force on an undeformed unit sphere at this gap.

    With the sphere's centre at height :math:`1 + g` and :math:`u = \cos\theta`,

    .. math::

        F = 2\pi\psi_{ie}\int_{-1}^{1}\frac{w(u)}{\cosh(\kappa_{ie}(1 + g + u)/2)}\,du,

    with :math:`w = u^2` for the normal projection (``mode="normal"``) and
    :math:`w = 1` for the vertical pressure (``mode="vertical"``).  A teaching
    estimate and a check for the solvers: a stiff vesicle rests where
    :math:`F = \tfrac{4}{3}\pi g_0`.
    """
    from scipy.integrate import quad
    check_number("gap", gap, gt=0, le=1e3)
    _check_pressure(psi_ie, kappa_ie, mode)
    w = (lambda u: u * u) if mode == "normal" else (lambda u: 1.0)
    # the integrand lives within a few Debye lengths of the bottom (u = -1)
    width = min(2.0, 40.0 / kappa_ie)
    f = lambda u: w(u) * float(derjaguin_kernel(1.0 + gap + u, 1.0, kappa_ie))
    main, _ = quad(f, -1.0, -1.0 + width, epsabs=0, epsrel=1e-12, limit=200)
    rest = 0.0
    if width < 2.0:
        rest, _ = quad(f, -1.0 + width, 1.0, epsabs=0, epsrel=1e-10, limit=200)
    return 2.0 * math.pi * psi_ie * (main + rest)


def rigid_sphere_equilibrium_gap(g0: float, psi_ie: float, kappa_ie: float,
                                 mode: str = "normal") -> float:
    r"""Gap at which the electrostatic push on an undeformed sphere balances its weight.

    Solves :func:`sphere_electrostatic_force` :math:`(g) = \tfrac43\pi g_0`.  For a
    strongly screened pressure this is close to
    :math:`g \approx (2/\kappa_{ie})\ln(6\psi_{ie}/(g_0\kappa_{ie}))`.
    """
    from scipy.optimize import brentq
    check_number("g0", g0, gt=0, le=1e15)
    _check_pressure(psi_ie, kappa_ie, mode)
    weight = 4.0 * math.pi * g0 / 3.0
    lo, hi = 1e-12, 1.0
    while sphere_electrostatic_force(hi, psi_ie, kappa_ie, mode) > weight:
        hi *= 2.0
        if hi > 1e6:
            raise ParameterError(f"g0 = {g0:.6g} is too light for psi_ie = {psi_ie:.6g}, "
                             f"kappa_ie = {kappa_ie:.6g}: the electrostatic force never "
                             "balances the weight within 1e6 R0")
    if sphere_electrostatic_force(lo, psi_ie, kappa_ie, mode) < weight:
        raise ParameterError(f"g0 = {g0:.6g} is too heavy: the electrostatics cannot hold the "
                         "sphere off the wall")
    return brentq(lambda g: sphere_electrostatic_force(g, psi_ie, kappa_ie, mode) - weight,
                  lo, hi, xtol=1e-14, rtol=1e-12)


def _check_groups(psi_ie, kappa_ie):
    # the ranges of vesiclekit.scene.RANGES (a zero kappa_ie would divide by zero)
    check_number("psi_ie", psi_ie, ge=0, le=1e20)
    check_number("kappa_ie", kappa_ie, ge=1e-4, le=1e8)


def _check_pressure(psi_ie, kappa_ie, mode):
    _check_groups(psi_ie, kappa_ie)
    check_choice("mode", mode, ("normal", "vertical"))
