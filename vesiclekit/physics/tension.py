r"""Membrane tension from area strain: the Evans-Rawicz law (paper Eq. 6), and compression.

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

Compression (:math:`\alpha < 0`).  Read backwards, Eq. 6 lets the area shrink
without bound as :math:`\Sigma \to -1/(cA)`: the undulation reservoir would absorb
any amount of area at a small negative tension, and a deflated vesicle, whose
bending energy falls as it rounds up, relaxes to a sphere by giving up 7-21 % of
its membrane (reduced volume 0.9-0.7).  A fluid membrane does not do that: the
tension at which the divergence sets in is the buckling threshold of the longest
undulation, and beyond it the excess area is in the resolved shape, not in the
sub-resolution fluctuations.  Under compression the membrane is therefore taken as
area-conserving, the tension being the reaction that holds the area, enforced by
a linear penalty that continues the law in value at :math:`\alpha = 0`:

.. math::  \Sigma = K_c\,\alpha,\qquad K_c = \min(K_{ext}, K_{comp}),\qquad \alpha < 0 .

With the lipid modulus itself (:math:`K_{ext} \sim 10^8`) the area mode of a
deflated vesicle would relax at ~7e5 per t0 (3D, icosphere level 2), which neither
the explicit nor the Rosenbrock integrator can follow in a useful time;
:math:`K_{comp} = 2\times 10^4` keeps that rate (~120 per t0) at the scale of the
mesh bending modes, and a compressive tension :math:`\Sigma` costs a strain of only
:math:`\Sigma/K_{comp}` (5e-5 per unit of :math:`\kappa_b/R_0^2`; a deflated vesicle
of reduced volume 0.7 settling at g0 = 21 needs about -13 at most, -6.6 at rest).
The reaction tension itself does not depend on the penalty (-6.59 and -6.58 with
1e4 and 3e4).

The scalar kernels ``_strain``, ``_tension`` (Eq. 6) and ``_membrane_tension``
(Eq. 6 plus compression) are numba functions, so compiled solvers can call them
too; the public functions accept scalars or arrays.  The solvers use the
membrane law through :class:`EvansRawicz`; :func:`evans_rawicz_strain` and
:func:`evans_rawicz_tension` are Eq. 6 as the paper writes it.
"""
from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np

from ..config import jit
from ..errors import check_number, ParameterError

FOUR_PI = 4.0 * math.pi
#: Penalty modulus of compression, kappa_b/R0^2 (module docstring).
K_COMPRESSION = 2.0e4


@jit
def _strain(sigma, area, kappa_kT, c, K_ext):
    # log1p keeps digits for the tiny tensions of a barely deformed vesicle
    x = c * sigma * area
    if x <= -1.0:
        return -np.inf
    return math.log1p(x) / (8.0 * math.pi * kappa_kT) + sigma / K_ext


@jit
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


@jit
def _membrane_tension(alpha, area, kappa_kT, c, K_ext, K_comp):
    # alpha >= 0: Eq. 6 unchanged; compressed: the area-holding penalty K_c alpha
    if alpha >= 0.0:
        return _tension(alpha, area, kappa_kT, c, K_ext)
    return min(K_ext, K_comp) * alpha


#: which law :func:`_law_array` applies: alpha(Sigma), Sigma(alpha), or the solvers' Sigma(alpha)
STRAIN, TENSION, MEMBRANE = 0, 1, 2


@jit
def _law_array(law, x, area, kappa_kT, c, K_ext, K_comp):
    out = np.empty_like(x)
    for i in range(x.size):
        if law == STRAIN:
            out[i] = _strain(x[i], area[i], kappa_kT, c, K_ext)
        elif law == TENSION:
            out[i] = _tension(x[i], area[i], kappa_kT, c, K_ext)
        else:
            out[i] = _membrane_tension(x[i], area[i], kappa_kT, c, K_ext, K_comp)
    return out


def _apply(law: int, x, a, kappa_kT, c, K_ext, K_comp=math.inf):
    """The scalar law ``law`` at each element of ``x`` (areas ``a``, same shape): a float
    for a scalar, an array of ``x``'s shape otherwise."""
    out = _law_array(law, np.ascontiguousarray(x.ravel()), np.ascontiguousarray(a.ravel()),
                     float(kappa_kT), float(c), float(K_ext), float(K_comp)).reshape(x.shape)
    return float(out) if out.ndim == 0 else out


def _check_law(area, kappa_kT, c, K_ext):
    check_number("kappa_kT", kappa_kT, gt=0, unit="kT")
    check_number("c", c, gt=0)
    check_number("K_ext", K_ext, gt=0)
    _values("area", area, gt=0.0, what=" > 0 (in units of R0^2)")


def _values(name: str, x, gt=None, what: str = "") -> np.ndarray:
    """``x`` as a float array after checking every entry is a finite number (``> gt``)."""
    from ..errors import _fmt, _kind
    if isinstance(x, (bool, np.bool_, str, bytes)):
        raise ParameterError(f"{name} = {_fmt(x)} is {_kind(x)}: must be a number{what}")
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_fmt(x)} is {_kind(x)}: must be a number{what}") \
            from None
    bad = ~np.isfinite(a) if gt is None else ~(np.isfinite(a) & (a > gt))
    if np.any(bad):
        first = float(a.ravel()[np.argmax(bad.ravel())])
        where = "" if a.ndim == 0 else f" ({int(bad.sum())} of {a.size} entries)"
        raise ParameterError(f"{name} = {first:.6g}{where} is out of range: must be a finite "
                             f"number{what}")
    return a


#: a strain -1 is no area left: A = A0 (1 + alpha) > 0
_STRAIN_RANGE = " > -1 (an area strain (A - A0)/A0: at -1 no area is left)"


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
    s = _values("Sigma", Sigma)
    a = np.broadcast_to(np.asarray(area, dtype=float), s.shape)
    low = -1.0 / (c * a)
    if np.any(s <= low):
        i = np.argmax((s <= low).ravel())
        raise ParameterError(f"Sigma = {s.ravel()[i]:.6g} is out of range: must be > -1/(c A) = "
                             f"{low.ravel()[i]:.6g}")
    return _apply(STRAIN, s, a, kappa_kT, c, K_ext)


def evans_rawicz_tension(alpha, area=FOUR_PI, kappa_kT=40.0, c=0.1, K_ext=1.2e8):
    r"""Tension from area strain, the inverse :math:`\Sigma(\alpha)` of Eq. 6.

    Works for every finite strain above -1 (below it the area :math:`A_0(1 + \alpha)`
    would be negative: a ParameterError): negative strains (tension tends to
    :math:`-1/(cA)`), the thermal-reservoir regime, and strains past it where
    :math:`K_{ext}` takes over and :math:`\Sigma \approx K_{ext}\alpha`.
    Parameters as in :func:`evans_rawicz_strain`.
    """
    _check_law(area, kappa_kT, c, K_ext)
    s = _values("strain", alpha, gt=-1.0, what=_STRAIN_RANGE)
    a = np.broadcast_to(np.asarray(area, dtype=float), s.shape)
    return _apply(TENSION, s, a, kappa_kT, c, K_ext)


def membrane_tension(alpha, area=FOUR_PI, kappa_kT=40.0, c=0.1, K_ext=1.2e8,
                     K_comp=K_COMPRESSION):
    r"""Tension from area strain as the solvers apply it: Eq. 6 when stretched, the
    area-holding penalty :math:`\Sigma = \min(K_{ext}, K_{comp})\,\alpha` when compressed.

    Equal to :func:`evans_rawicz_tension` (bit for bit) for :math:`\alpha \ge 0`;
    continuous in value at :math:`\alpha = 0`.  Parameters as in
    :func:`evans_rawicz_strain`, plus ``K_comp``, the penalty modulus of compression
    (module docstring).
    """
    _check_law(area, kappa_kT, c, K_ext)
    check_number("K_comp", K_comp, gt=0)
    s = _values("strain", alpha, gt=-1.0, what=_STRAIN_RANGE)
    a = np.broadcast_to(np.asarray(area, dtype=float), s.shape)
    return _apply(MEMBRANE, s, a, kappa_kT, c, K_ext, K_comp)


# short names used across the package
area_strain = evans_rawicz_strain
tension_from_strain = evans_rawicz_tension


#: Gauss-Legendre rule of :func:`_stretched_work` on [-1, 1], made on first use
_GAUSS_16 = []


def _stretched_work(y_end, area0, kappa_kT, c, K_ext):
    r"""The tension work :math:`W = A_0\int_0^\alpha\Sigma\,d\alpha'` of a stretched
    membrane, integrated in :math:`y = \ln(1 + c\Sigma A)` from 0 to ``y_end``.

    On the path :math:`A = A_0(1 + \alpha)` Eq. 6 reads
    :math:`\alpha(1 + \alpha) = (y/a)(1 + \alpha) + (e^y - 1)/B_0` with
    :math:`a = 8\pi\bar\kappa`, :math:`B_0 = cK_{ext}A_0`: a quadratic for
    :math:`\alpha(y)`, whose implicit derivative is

    .. math::  \frac{d\alpha}{dy} = \frac{(1 + \alpha)/a + e^y/B_0}{1 + 2\alpha - y/a},
               \qquad \Sigma = \frac{e^y - 1}{cA_0(1 + \alpha)},

    so :math:`W = A_0\int_0^{y_{end}}\Sigma\,\frac{d\alpha}{dy}\,dy` has an integrand in
    closed form, smooth (at most :math:`\sim e^{2y}`) where :math:`\Sigma(\alpha)` itself
    grows like :math:`e^{a\alpha}`.  16-point Gauss-Legendre on panels of length at most
    2 in :math:`y` integrates it to rounding error.
    """
    if not _GAUSS_16:
        _GAUSS_16.extend(np.polynomial.legendre.leggauss(16))
    x, w = _GAUSS_16
    a, B0 = 8.0 * math.pi * kappa_kT, c * K_ext * area0
    panels = max(1, math.ceil(y_end / 2.0))
    half = 0.5 * y_end / panels
    y = (np.arange(1, 2 * panels, 2) * half)[:, None] + half * x
    q, r = 1.0 - y / a, y / a + np.expm1(y) / B0
    root = np.sqrt(q * q + 4.0 * r)
    # the root of alpha^2 + q alpha - r = 0 without cancellation for either sign of q
    alpha = np.where(q > 0.0, 2.0 * r / (q + root), 0.5 * (root - q))
    dalpha = ((1.0 + alpha) / a + np.exp(y) / B0) / (1.0 + 2.0 * alpha - y / a)
    sigma = np.expm1(y) / (c * area0 * (1.0 + alpha))
    return float(area0 * np.sum(half * w * sigma * dalpha))


@dataclass(frozen=True)
class EvansRawicz:
    r"""Uniform tension from the area strain: Evans-Rawicz when stretched, area-holding
    when compressed (:func:`membrane_tension`).

    ``tension(area, area0)`` returns :math:`\Sigma(\alpha)` with
    :math:`\alpha = (A - A_0)/A_0`, ``A0`` the initial (discrete) area;
    ``energy(area, area0)`` the work :math:`W(A) = \int_{A_0}^{A}\Sigma\,dA'`
    stored by the tension, whose gradient is the tension traction.
    """
    kappa_kT: float = 40.0
    c: float = 0.1
    K_ext: float = 1.2e8
    K_comp: float = K_COMPRESSION

    def __post_init__(self):
        _check_law(1.0, self.kappa_kT, self.c, self.K_ext)
        check_number("K_comp", self.K_comp, gt=0)

    name = "evans-rawicz"

    @property
    def compression_modulus(self) -> float:
        """The modulus :math:`K_c = \\min(K_{ext}, K_{comp})` of the compressed branch."""
        return min(self.K_ext, self.K_comp)

    def tension(self, area: float, area0: float) -> float:
        alpha = (area - area0) / area0
        return float(_membrane_tension(alpha, area, self.kappa_kT, self.c, self.K_ext,
                                       self.K_comp))

    def strain(self, Sigma: float, area: float = FOUR_PI) -> float:
        """The strain at which the membrane has tension ``Sigma`` (inverse of :meth:`tension`)."""
        if Sigma < 0:
            check_number("Sigma", Sigma)
            return float(Sigma) / self.compression_modulus
        return evans_rawicz_strain(Sigma, area, self.kappa_kT, self.c, self.K_ext)

    def energy(self, area: float, area0: float) -> float:
        r"""Tension work :math:`W = \int_{A_0}^{A}\Sigma(A')\,dA' = A_0\int_0^\alpha
        \Sigma(\alpha')\,d\alpha'` (units of :math:`\kappa_b`).

        Compressed: :math:`W = K_c A_0 \alpha^2/2` exactly.  Stretched: the integral
        on the path :math:`A' = A_0(1 + \alpha')` (the law depends on the current area
        through :math:`c\Sigma A`), by :func:`_stretched_work`.
        """
        area, area0 = float(area), float(area0)
        alpha = (area - area0) / area0
        if alpha <= 0.0:
            return 0.5 * self.compression_modulus * area0 * alpha * alpha
        y_end = math.log1p(self.c * self.tension(area, area0) * area)
        return _stretched_work(y_end, area0, self.kappa_kT, self.c, self.K_ext)


@dataclass(frozen=True)
class IncompressibleMembrane(EvansRawicz):
    r"""A locally area-incompressible membrane whose mean tension follows Evans-Rawicz.

    The tension is a field :math:`\gamma(\mathbf x)` on the membrane, the Lagrange
    multiplier of the constraint that every membrane element keeps its area up to the
    uniform dilation the undulation reservoir allows,

    .. math::  \nabla_s\cdot\mathbf u = \frac{1}{A}\frac{dA}{dt}
               \quad\text{on the membrane},

    with the mean :math:`\langle\gamma\rangle = \Sigma(\alpha)` of Eq. 6 (as
    :class:`EvansRawicz`, whose parameters it has).  The mean must come from the
    reservoir: a uniform tension on a sphere is a uniform pressure, which drives no
    flow, so the constraint alone leaves it free; the dilation :math:`\dot A/A` the
    reservoir allows is uniform, with or without excess area.  The solvers that support
    it (the axisymmetric one, :mod:`vesiclekit.axi.incompressible`) solve the field
    with the velocity; :meth:`tension` is the mean.  ``local`` tells a solver that the
    tension is a field, not a number.
    """
    name = "incompressible"
    local = True


@dataclass(frozen=True)
class ConstantTension:
    """A fixed reduced tension ``Sigma`` whatever the area (a drop-like membrane)."""
    Sigma: float = 0.0

    name = "constant"

    def __post_init__(self):
        check_number("Sigma", self.Sigma)

    def tension(self, area: float, area0: float) -> float:
        return float(self.Sigma)

    def energy(self, area: float, area0: float) -> float:
        r"""Tension work :math:`W = \Sigma (A - A_0)` (units of :math:`\kappa_b`)."""
        return float(self.Sigma) * (float(area) - float(area0))
