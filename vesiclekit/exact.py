r"""Exact solutions the solvers are checked against (book/reference.md,
"Exact solutions").

All drags are :math:`F/(6\pi\mu a U)`; settling velocities are in vesiclekit's
units :math:`R_0/t_0` with :math:`t_0 = \mu(1+\lambda)/(\Delta\rho\, g R_0)`.

* Hadamard-Rybczynski: a spherical drop settling in unbounded fluid.
* Brenner (1961): a rigid sphere moving normal to a no-slip plane, in bispherical
  coordinates, :math:`\cosh\alpha = h/a`.
* Bart (1968): a spherical drop (held spherical) of viscosity ratio
  :math:`\lambda` moving normal to the plane, the same series with Brenner's
  bracket replaced by :math:`\Delta_n - 1`.

The terms are rescaled by :math:`e^{-(2n+1)\alpha}` so that no hyperbolic
function overflows, and the series is summed until its terms no longer change
the sum (near contact, :math:`h/a \to 1`, that takes many terms).
"""
from __future__ import annotations

import math

import numpy as np

from .errors import check_number


def hadamard_rybczynski(viscosity_ratio: float = 1.0) -> float:
    r"""Settling velocity of a spherical drop in free space, in units :math:`R_0/t_0`.

    .. math:: U^* = \frac{2}{3}\frac{(1+\lambda)^2}{2 + 3\lambda}

    (the dimensional :math:`U = \frac{2}{3}\frac{\Delta\rho g a^2}{\mu}\frac{1+\lambda}{2+3\lambda}`
    divided by :math:`R_0/t_0`): 8/15 for :math:`\lambda = 1`.
    """
    lam = check_number("viscosity_ratio", viscosity_ratio, ge=0)
    return 2.0 / 3.0 * (1.0 + lam) ** 2 / (2.0 + 3.0 * lam)


def hadamard_rybczynski_drag(viscosity_ratio: float = 1.0) -> float:
    r"""Free-space drag of a drop, :math:`F/(6\pi\mu a U) = (2+3\lambda)/(3(1+\lambda))`."""
    lam = check_number("viscosity_ratio", viscosity_ratio, ge=0)
    return (2.0 + 3.0 * lam) / (3.0 * (1.0 + lam))


def _bispherical_sum(h_over_a, bracket):
    h = check_number("h_over_a", h_over_a, gt=1)
    alpha = math.acosh(h)
    total = 0.0
    n = 1
    while True:
        m = 2 * n + 1
        term = n * (n + 1) / ((2 * n - 1) * (2 * n + 3)) * bracket(m, alpha)
        total += term
        if abs(term) <= 1e-17 * abs(total) or n > 200000:
            break
        n += 1
    return 4.0 / 3.0 * math.sinh(alpha) * total


def brenner_drag(h_over_a: float) -> float:
    r"""Brenner's drag on a rigid sphere moving normal to a wall.

    .. math::

        \frac{F}{6\pi\mu a U} = \frac{4}{3}\sinh\alpha\sum_{n\ge1}
        \frac{n(n+1)}{(2n-1)(2n+3)}\left[\frac{2\sinh((2n+1)\alpha)
        + (2n+1)\sinh 2\alpha}{4\sinh^2((n+\tfrac12)\alpha) - (2n+1)^2\sinh^2\alpha}
        - 1\right]

    Parameters
    ----------
    h_over_a : float
        Centre height over radius, > 1.  Values: 1.1 -> 11.45916, 1.5 -> 3.205390,
        2 -> 2.125536, 10 -> 1.126194.
    """
    def bracket(m, a):
        e = math.exp(-m * a)
        num = (1.0 - e * e) + m * math.sinh(2 * a) * e
        den = (1.0 - e) ** 2 - m * m * math.sinh(a) ** 2 * e
        return num / den - 1.0
    return _bispherical_sum(h_over_a, bracket)


def bart_drag(h_over_a: float, viscosity_ratio: float = 1.0) -> float:
    r"""Drag on a spherical drop of viscosity ratio :math:`\lambda` moving normal to a wall.

    Brenner's series with the bracket :math:`\Delta_n - 1`, :math:`m = 2n+1`:

    .. math::

        \Delta_n = \frac{\lambda[2\sinh m\alpha + m\sinh 2\alpha]
                         + 2[\cosh m\alpha + \cosh 2\alpha]}
                        {\lambda[4\sinh^2(m\alpha/2) - m^2\sinh^2\alpha]
                         + 2\sinh m\alpha - m\sinh 2\alpha}

    It tends to :func:`brenner_drag` as :math:`\lambda\to\infty` and to
    :func:`hadamard_rybczynski_drag` far from the wall.
    """
    lam = check_number("viscosity_ratio", viscosity_ratio, ge=0)

    def bracket(m, a):
        e = math.exp(-m * a)
        s2 = math.sinh(2 * a)
        num = lam * ((1.0 - e * e) + m * s2 * e) + (1.0 + e * e) + 2.0 * math.cosh(2 * a) * e
        den = lam * ((1.0 - e) ** 2 - m * m * math.sinh(a) ** 2 * e) + (1.0 - e * e) - m * s2 * e
        return num / den - 1.0
    return _bispherical_sum(h_over_a, bracket)


def bart_settling_velocity(h_over_a: float, viscosity_ratio: float = 1.0) -> float:
    r"""Settling velocity of a spherical drop toward a wall, in units :math:`R_0/t_0`.

    :math:`U^*(h) = U^*_{HR}\, F_{HR}/F(h)`: for :math:`\lambda = 1`, h = 2 -> 0.290479,
    3 -> 0.369643, 5 -> 0.434139.
    """
    return (hadamard_rybczynski(viscosity_ratio) * hadamard_rybczynski_drag(viscosity_ratio)
            / bart_drag(h_over_a, viscosity_ratio))


def brenner_far_field(h_over_a: float) -> float:
    r"""Far-field expansion :math:`1/(1 - \frac98 (a/h) + \frac12 (a/h)^3)` of Brenner's drag."""
    x = 1.0 / check_number("h_over_a", h_over_a, gt=1)
    return 1.0 / (1.0 - 9.0 / 8.0 * x + 0.5 * x**3)


def vectorize(func):
    """Apply one of the scalar solutions above to an array of heights."""
    return np.vectorize(func, otypes=[float])
