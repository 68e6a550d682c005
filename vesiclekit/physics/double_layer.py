r"""The double layer beyond the linear theory: surface potentials, their validity, and the
linear superposition approximation (LSA) between two charged plates.

Surface potential of an isolated plate of charge density :math:`\sigma` in a 1:1
electrolyte of Debye length :math:`\kappa^{-1}`.  The linear (Debye-Hueckel) relation,
paper Eq. 9, is

.. math:: \psi_{lin} = \frac{\sigma}{\varepsilon\kappa};

the nonlinear Poisson-Boltzmann one (Grahame's equation) is

.. math:: \sigma = \frac{2\varepsilon\kappa k_BT}{e}\sinh\frac{e\psi}{2k_BT}
          \quad\Longleftrightarrow\quad
          \psi_G = \frac{2k_BT}{e}\,\mathrm{asinh}\frac{e\psi_{lin}}{2k_BT},

which is below the linear one once :math:`e\psi/k_BT` is of order 1 (at 214 nm the
glass's 0.2 mC/m^2 gives 62 mV linear, 52 mV Grahame).  The linear theory is trusted
below about 40 mV (:data:`LINEAR_LIMIT_V`, paper; about :math:`1.5\,k_BT/e`).

Far from a plate the nonlinear potential decays as that of a linear plate of the
*effective* potential

.. math:: \psi_{eff} = \frac{4k_BT}{e}\tanh\frac{e\psi_0}{4k_BT}, \qquad
          \psi(x) \to \psi_{eff}\, e^{-\kappa x},

from the exact Gouy-Chapman solution :math:`\tanh(e\psi(x)/4k_BT) =
\tanh(e\psi_0/4k_BT)\,e^{-\kappa x}`.  For a weakly charged plate
:math:`\psi_{eff} = \psi_0`; for a highly charged one it saturates at :math:`4k_BT/e`
(103 mV at 25 C) whatever the charge.  This saturation *is* the renormalised vesicle
potential :math:`4k_BT/e` of paper Eq. 11: the membrane's 2.9 mC/m^2 is far in the
saturated regime.

LSA.  Between two plates a gap :math:`h` apart, each one's far field superposed at the
midplane gives the osmotic excess pressure

.. math:: p_{LSA}(h) = 64\,k_BT\,n_\infty\,\tanh\frac{e\psi_1}{4k_BT}
          \tanh\frac{e\psi_2}{4k_BT}\,e^{-\kappa h}
          = 2\varepsilon\kappa^2\,\psi_{eff,1}\psi_{eff,2}\,e^{-\kappa h},

(:math:`n_\infty` the number density of each ion, :math:`\kappa^2 = 2n_\infty e^2/
(\varepsilon k_BT)`), valid for gaps beyond about one Debye length.  Its energy per
area is :math:`W(h) = \int_h^\infty p\,dh' = p(h)/\kappa`; used with the Derjaguin
approximation, as the paper's pressure is, the sphere-plate force is
:math:`2\pi R\,W(h)`.  For small potentials it is the weak-overlap limit of the linear
theory, :math:`2\varepsilon\kappa^2\psi_1\psi_2 e^{-\kappa h}`
(:func:`linear_weak_overlap_pressure`).

The paper's Eq. 12 is not that limit: it decays as :math:`e^{-\kappa h/2}` (the
:math:`\cosh(\kappa h/2)` of the midplane potential of two equal plates, to the first
power), and its strength :math:`\psi_{ie}` is :math:`4\pi` below
:math:`\varepsilon\kappa^2\psi_{ves}\psi_{glass}/2` written in SI units (the
:math:`\varepsilon/8\pi` of Gaussian units with the SI :math:`\psi = \sigma/\varepsilon
\kappa`).  The ``lsa`` model of the scene's ``[electrostatics]`` table therefore
changes three things at once; :func:`contact_pressures` separates them.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import ParameterError, check_number
from .constants import BOLTZMANN, ELEMENTARY_CHARGE, VACUUM_PERMITTIVITY

#: Above this surface potential (V) the linear Poisson-Boltzmann theory is not trusted.
LINEAR_LIMIT_V = 0.040


class LinearDoubleLayerWarning(UserWarning):
    """A scene's surface potential is beyond the linear double layer's range (40 mV)."""


def thermal_voltage(temperature: float = 298.15) -> float:
    r""":math:`k_BT/e` in volts (25.7 mV at 25 C)."""
    check_number("temperature", temperature, gt=0, le=1e4, unit="K")
    return BOLTZMANN * temperature / ELEMENTARY_CHARGE


def linear_potential(sigma: float, debye_length_m: float,
                     relative_permittivity: float = 78.5) -> float:
    r"""Linear surface potential :math:`\psi_{lin} = |\sigma|/(\varepsilon\kappa)` (paper Eq. 9), V."""
    check_number("sigma", sigma, ge=0, le=1.0, unit="C/m^2")
    check_number("debye_length", debye_length_m, gt=0, le=1.0, unit="m")
    check_number("relative_permittivity", relative_permittivity, ge=1, le=1e4)
    return abs(sigma) * debye_length_m / (VACUUM_PERMITTIVITY * relative_permittivity)


def grahame_potential(sigma: float, debye_length_m: float, temperature: float = 298.15,
                      relative_permittivity: float = 78.5) -> float:
    r"""Nonlinear surface potential of an isolated plate (Grahame's equation), V,

    .. math:: \psi_G = \frac{2k_BT}{e}\,\mathrm{asinh}\frac{e\psi_{lin}}{2k_BT}.
    """
    vt = thermal_voltage(temperature)
    return 2.0 * vt * math.asinh(linear_potential(sigma, debye_length_m,
                                                  relative_permittivity) / (2.0 * vt))


def effective_potential(psi: float, temperature: float = 298.15) -> float:
    r"""Far-field (effective) potential :math:`\psi_{eff} = (4k_BT/e)\tanh(e\psi/4k_BT)`, V.

    Saturates at :math:`4k_BT/e` (:func:`vesiclekit.physics.electrostatics.
    renormalised_vesicle_potential`) for a highly charged surface.
    """
    check_number("psi", psi, ge=0, le=100.0, unit="V")
    vt4 = 4.0 * thermal_voltage(temperature)
    return vt4 * math.tanh(psi / vt4)


def lsa_pressure_si(gap, psi_1: float, psi_2: float, debye_length_m: float,
                    temperature: float = 298.15, relative_permittivity: float = 78.5):
    r"""LSA pressure between two plates (Pa), module docstring,

    .. math:: p = 2\varepsilon\kappa^2\,\psi_{eff,1}\psi_{eff,2}\,e^{-\kappa h}
              = 64 k_BT n_\infty \tanh\tfrac{e\psi_1}{4k_BT}\tanh\tfrac{e\psi_2}{4k_BT}
                e^{-\kappa h}.

    ``psi_1``, ``psi_2`` are the surface potentials of the isolated plates (V, >= 0);
    ``gap`` in metres.
    """
    eps = VACUUM_PERMITTIVITY * check_number("relative_permittivity", relative_permittivity,
                                             ge=1, le=1e4)
    kappa = 1.0 / check_number("debye_length", debye_length_m, gt=0, le=1.0, unit="m")
    amp = 2.0 * eps * kappa**2 * effective_potential(psi_1, temperature) \
        * effective_potential(psi_2, temperature)
    from .electrostatics import check_gap
    return amp * np.exp(-kappa * check_gap(gap, "gap (m)"))


def linear_weak_overlap_pressure(gap, psi_1: float, psi_2: float, debye_length_m: float,
                                 relative_permittivity: float = 78.5):
    r"""The linear theory's pressure between two plates far apart (Pa),
    :math:`2\varepsilon\kappa^2\psi_1\psi_2 e^{-\kappa h}`: the small-potential limit of
    :func:`lsa_pressure_si`."""
    from .electrostatics import check_gap
    eps = VACUUM_PERMITTIVITY * check_number("relative_permittivity", relative_permittivity,
                                             ge=1, le=1e4)
    kappa = 1.0 / check_number("debye_length", debye_length_m, gt=0, le=1.0, unit="m")
    check_number("psi_1", psi_1, ge=0, le=100.0, unit="V")
    check_number("psi_2", psi_2, ge=0, le=100.0, unit="V")
    return 2.0 * eps * kappa**2 * psi_1 * psi_2 * np.exp(-kappa * check_gap(gap, "gap (m)"))


def lsa_contact_group(physical, vesicle_potential: float | None = None) -> float:
    r"""The LSA pressure at contact in units of :math:`\kappa_b/R_0^3`,

    .. math:: P = \frac{2\varepsilon\kappa^2\psi_{eff,glass}\psi_{eff,ves}R_0^3}{\kappa_b},

    with the glass's Grahame potential (:func:`grahame_potential`) and, by default, the
    saturated vesicle :math:`\psi_{eff,ves} = 4k_BT/e` (the renormalised potential);
    ``vesicle_potential`` (V) gives a bare vesicle potential instead.

    Parameters
    ----------
    physical : vesiclekit.units.PhysicalParameters
        A charged scene's SI parameters (``debye_length`` not None).
    """
    T, er = physical.temperature, physical.relative_permittivity
    psi_g = effective_potential(grahame_potential(physical.sigma_glass, physical.debye_length,
                                                  T, er), T)
    psi_v = (4.0 * thermal_voltage(T) if vesicle_potential is None
             else effective_potential(vesicle_potential, T))
    eps = VACUUM_PERMITTIVITY * er
    kappa = 1.0 / physical.debye_length
    return 2.0 * eps * kappa**2 * psi_g * psi_v * physical.radius**3 / physical.kappa_b


def lsa_kernel(gap, amplitude: float, kappa_ie: float):
    r""":func:`lsa_pressure` without the checks, for the solvers (a trial stage below the
    wall stays finite through :math:`|h|`)."""
    return amplitude * np.exp(-kappa_ie * np.abs(np.asarray(gap, dtype=float)))


def _checked(gap, amplitude, kappa_ie):
    from .electrostatics import check_gap
    h = check_gap(gap)
    check_number("amplitude", amplitude, ge=0, le=1e20)
    check_number("kappa_ie", kappa_ie, ge=1e-4, le=1e8)
    return h


def lsa_pressure(gap, amplitude: float, kappa_ie: float):
    r"""Dimensionless LSA pressure :math:`P e^{-\kappa_{ie}h}` (units of
    :math:`\kappa_b/R_0^3`, ``gap`` in R0, finite and ``>= 0``; ParameterError otherwise)."""
    return lsa_kernel(_checked(gap, amplitude, kappa_ie), amplitude, kappa_ie)


def lsa_energy_per_area(gap, amplitude: float, kappa_ie: float):
    r""":math:`W(h) = \int_h^\infty P e^{-\kappa_{ie}h'}dh' = (P/\kappa_{ie})e^{-\kappa_{ie}h}`
    (``gap`` as in :func:`lsa_pressure`)."""
    return lsa_kernel(_checked(gap, amplitude, kappa_ie), amplitude, kappa_ie) / kappa_ie


def surface_potentials(physical) -> dict:
    r"""The surface potentials a charged scene implies, in mV.

    ``glass_linear_mV`` (paper Eq. 9, what the linear model uses), ``glass_grahame_mV``
    (nonlinear), ``glass_effective_mV`` (the LSA's far-field value) and
    ``vesicle_renormalised_mV`` (:math:`4k_BT/e`, paper Eq. 11).  Empty for an
    uncharged scene.
    """
    if physical is None or physical.debye_length is None:
        return {}
    T, er = physical.temperature, physical.relative_permittivity
    lin = linear_potential(physical.sigma_glass, physical.debye_length, er)
    gra = grahame_potential(physical.sigma_glass, physical.debye_length, T, er)
    return {"glass_linear_mV": 1e3 * lin, "glass_grahame_mV": 1e3 * gra,
            "glass_effective_mV": 1e3 * effective_potential(gra, T),
            "vesicle_renormalised_mV": 1e3 * 4.0 * thermal_voltage(T)}


def check_linear_double_layer(physical, model: str = "linear") -> dict:
    """Warn (:class:`LinearDoubleLayerWarning`) when a linear-model scene's glass potential
    (paper Eq. 9) exceeds :data:`LINEAR_LIMIT_V`; return :func:`surface_potentials`.

    The vesicle's potential is not tested: the model uses its renormalised value
    :math:`4k_BT/e`, which is by construction the saturated far-field potential of a
    highly charged membrane (module docstring), not a linear-theory potential.  A scene
    with ``model = "lsa"`` is not warned about.
    """
    pots = surface_potentials(physical)
    if pots and model == "linear" and pots["glass_linear_mV"] > 1e3 * LINEAR_LIMIT_V:
        warnings.warn(
            f"the glass potential of this scene is {pots['glass_linear_mV']:.0f} mV (linear, "
            f"paper Eq. 9; {pots['glass_grahame_mV']:.0f} mV by Grahame's equation), above the "
            f"{1e3 * LINEAR_LIMIT_V:.0f} mV where the linear double layer holds: set "
            "[electrostatics] model = \"lsa\" to see the nonlinear pressure",
            LinearDoubleLayerWarning, stacklevel=3)
    return pots


def lsa_sphere_force(gap: float, amplitude: float, kappa_ie: float,
                     mode: str = "normal") -> float:
    r"""Net vertical LSA force on an undeformed unit sphere at this gap (units of
    :math:`\kappa_b/R_0^2`),

    .. math:: F = 2\pi P\,e^{-\kappa_{ie}g}\int_0^2 w(s)\,e^{-\kappa_{ie}s}\,ds,

    :math:`s = 1 + u` the height above the sphere's bottom, :math:`w = (s-1)^2` for the
    normal projection and :math:`w = 1` for the vertical pressure (then
    :math:`F = 2\pi[W(g) - W(g+2)]`, the Derjaguin force up to :math:`e^{-2\kappa_{ie}}`).
    """
    check_number("gap", gap, ge=0, le=1e3)
    k = check_number("kappa_ie", kappa_ie, ge=1e-4, le=1e8)
    if mode == "vertical":
        shape = -math.expm1(-2.0 * k) / k
    else:
        # int_0^2 (s-1)^2 e^{-ks} ds in closed form
        e2 = math.exp(-2.0 * k)
        shape = (1.0 - 2.0 / k + 2.0 / k**2) / k - e2 * (1.0 + 2.0 / k + 2.0 / k**2) / k
    return 2.0 * math.pi * amplitude * math.exp(-k * gap) * shape


def lsa_rigid_sphere_gap(g0: float, amplitude: float, kappa_ie: float,
                         mode: str = "normal") -> float:
    r"""Gap at which the LSA push on an undeformed sphere balances its weight
    :math:`\tfrac43\pi g_0`: :math:`g = \ln(F(0)/\tfrac43\pi g_0)/\kappa_{ie}` exactly
    (:func:`lsa_sphere_force` is :math:`F(0)e^{-\kappa_{ie}g}`).  ValueError when even
    contact cannot hold the weight."""
    check_number("g0", g0, gt=0, le=1e15)
    f0 = lsa_sphere_force(0.0, amplitude, kappa_ie, mode)
    weight = 4.0 * math.pi * g0 / 3.0
    if not f0 > weight:
        raise ParameterError(f"g0 = {g0:.6g} is too heavy: the double layer cannot hold the sphere "
                         "off the wall")
    return math.log(f0 / weight) / kappa_ie
