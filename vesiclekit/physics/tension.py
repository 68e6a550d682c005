r"""Membrane tension from area strain: the Evans-Rawicz law (paper Eq. 6).

A vesicle membrane stores excess area in thermal undulations.  Pulling on it
first smooths them out (a logarithmic, entropic response) and only at much
higher tension stretches the lipids directly (a linear, elastic response):

.. math::

    \alpha = \frac{A - A_0}{A_0}
           = \frac{1}{8\pi\bar\kappa}\ln(1 + c\,\Sigma A) + \frac{\Sigma}{K_{ext}},

with :math:`\bar\kappa = \kappa_b/k_BT`, :math:`\Sigma = \sigma R_0^2/\kappa_b` the
reduced tension, :math:`A` the dimensionless area and :math:`K_{ext} = K_A R_0^2/\kappa_b`.
The log term makes :math:`\Sigma` grow like :math:`e^{8\pi\bar\kappa\alpha}`: a strain
error of 1e-3 changes the tension by about e.  :math:`\Sigma > -1/(cA)`.

The scalar kernels ``_strain`` and ``_tension`` are numba functions, so compiled
solvers can call them too; the public functions accept scalars or arrays.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..config import jit
from ..errors import check_number, ParameterError

FOUR_PI = 4.0 * math.pi


@jit(cache=True)
def _strain(sigma, area, kappa_kT, c, K_ext):
    # log1p keeps digits for the tiny tensions of a barely deformed vesicle
    x = c * sigma * area
    if x <= -1.0:
        return -np.inf
    return math.log1p(x) / (8.0 * math.pi * kappa_kT) + sigma / K_ext


@jit(cache=True)
def _tension(alpha, area, kappa_kT, c, K_ext):
    # Solve g(y) = y/a + expm1(y)/B - alpha = 0 for y = ln(1 + c Sigma A).
    # g is increasing and convex, so Newton started to the right of the root
    # decreases monotonically onto it: no bracketing or damping is needed.
    a = 8.0 * math.pi * kappa_kT
    B = c * area * K_ext
    if alpha >= 0.0:
        y = min(a * alpha, math.log1p(B * alpha))
    else:
        y = alpha / (1.0 / a + 1.0 / B)
    for _ in range(200):
        g = y / a + math.expm1(y) / B - alpha
        dg = 1.0 / a + math.exp(y) / B
        step = g / dg
        y -= step
        if abs(step) <= 1e-15 * (1.0 + abs(y)):
            break
    return math.expm1(y) / (c * area)


@jit(cache=True)
def _strain_array(sigma, area, kappa_kT, c, K_ext):
    out = np.empty_like(sigma)
    for i in range(sigma.size):
        out[i] = _strain(sigma[i], area[i], kappa_kT, c, K_ext)
    return out


@jit(cache=True)
def _tension_array(alpha, area, kappa_kT, c, K_ext):
    out = np.empty_like(alpha)
    for i in range(alpha.size):
        out[i] = _tension(alpha[i], area[i], kappa_kT, c, K_ext)
    return out


def _check_law(area, kappa_kT, c, K_ext):
    check_number("kappa_kT", kappa_kT, gt=0, unit="kT")
    check_number("c", c, gt=0)
    check_number("K_ext", K_ext, gt=0)
    a = np.asarray(area, dtype=float)
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise ParameterError(f"area = {a.min() if a.size else a!s} is out of range: must be > 0 "
                             "(in units of R0^2)")


def evans_rawicz_strain(Sigma, area=FOUR_PI, kappa_kT=40.0, c=0.1, K_ext=1.2e8):
    r"""Area strain from tension, :math:`\alpha(\Sigma)` of Eq. 6.

    Parameters
    ----------
    Sigma : float or array
        Reduced tension :math:`\sigma R_0^2/\kappa_b`, must exceed :math:`-1/(cA)`.
    area : float or array
        Dimensionless membrane area :math:`A` (4 pi for the unit sphere).
    kappa_kT : float
        Bending rigidity in units of kT (:math:`\bar\kappa`).
    c : float
        Topology coefficient of the log term (0.1 in the authors' code).
    K_ext : float
        Dimensionless direct-stretching modulus :math:`K_A R_0^2/\kappa_b`.
    """
    _check_law(area, kappa_kT, c, K_ext)
    s = np.asarray(Sigma, dtype=float)
    a = np.broadcast_to(np.asarray(area, dtype=float), s.shape)
    if not np.all(np.isfinite(s)):
        raise ParameterError("Sigma holds a non-finite value: must be finite")
    low = -1.0 / (c * a)
    if np.any(s <= low):
        i = np.argmax((s <= low).ravel())
        raise ParameterError(f"Sigma = {s.ravel()[i]:.6g} is out of range: must be > -1/(c A) = "
                             f"{low.ravel()[i]:.6g}")
    out = _strain_array(np.ascontiguousarray(s.ravel()), np.ascontiguousarray(a.ravel()),
                        float(kappa_kT), float(c), float(K_ext)).reshape(s.shape)
    return float(out) if out.ndim == 0 else out


def evans_rawicz_tension(alpha, area=FOUR_PI, kappa_kT=40.0, c=0.1, K_ext=1.2e8):
    r"""Tension from area strain, the inverse :math:`\Sigma(\alpha)` of Eq. 6.

    Works for every finite strain: negative strains (tension tends to
    :math:`-1/(cA)`), the thermal-reservoir regime, and strains past it where
    :math:`K_{ext}` takes over and :math:`\Sigma \approx K_{ext}\alpha`.
    Parameters as in :func:`evans_rawicz_strain`.
    """
    _check_law(area, kappa_kT, c, K_ext)
    s = np.asarray(alpha, dtype=float)
    if not np.all(np.isfinite(s)):
        raise ParameterError("strain holds a non-finite value: must be finite")
    a = np.broadcast_to(np.asarray(area, dtype=float), s.shape)
    out = _tension_array(np.ascontiguousarray(s.ravel()), np.ascontiguousarray(a.ravel()),
                         float(kappa_kT), float(c), float(K_ext)).reshape(s.shape)
    return float(out) if out.ndim == 0 else out


# short names used across the package
area_strain = evans_rawicz_strain
tension_from_strain = evans_rawicz_tension


@dataclass(frozen=True)
class EvansRawicz:
    """Uniform tension from the Evans-Rawicz law, recomputed from the area strain.

    ``tension(area, area0)`` returns :math:`\\Sigma(\\alpha)` with
    :math:`\\alpha = (A - A_0)/A_0`, ``A0`` the initial (discrete) area.
    """
    kappa_kT: float = 40.0
    c: float = 0.1
    K_ext: float = 1.2e8

    def __post_init__(self):
        _check_law(1.0, self.kappa_kT, self.c, self.K_ext)

    name = "evans-rawicz"

    def tension(self, area: float, area0: float) -> float:
        alpha = (area - area0) / area0
        return float(_tension(alpha, area, self.kappa_kT, self.c, self.K_ext))

    def strain(self, Sigma: float, area: float = FOUR_PI) -> float:
        return evans_rawicz_strain(Sigma, area, self.kappa_kT, self.c, self.K_ext)


@dataclass(frozen=True)
class ConstantTension:
    """A fixed reduced tension ``Sigma`` whatever the area (a drop-like membrane)."""
    Sigma: float = 0.0

    name = "constant"

    def __post_init__(self):
        check_number("Sigma", self.Sigma)

    def tension(self, area: float, area0: float) -> float:
        return float(self.Sigma)
