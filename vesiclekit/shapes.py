r"""Reference shapes shared by both geometries: spheroids of given reduced volume.

A spheroid has semi-axis ``a`` along its symmetry axis and ``b`` across it:
prolate when ``a > b``, oblate when ``a < b``.  Its reduced volume is
:math:`v = 6\sqrt{\pi}\, V / A^{3/2}` (1 for a sphere).  vesiclekit scales
every starting shape to area :math:`4\pi` (the undeformed sphere of radius
:math:`R_0 = 1`), so deflated vesicles have the same membrane as the sphere.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import check_number, check_choice


def spheroid_area(a: float, b: float) -> float:
    """Surface area of a spheroid with semi-axes ``a`` (axis) and ``b`` (equator)."""
    if abs(a - b) < 1e-12 * b:
        return 4.0 * math.pi * b * b
    if a > b:  # prolate
        e = math.sqrt(1.0 - (b / a) ** 2)
        return 2.0 * math.pi * b * b * (1.0 + a / (b * e) * math.asin(e))
    e = math.sqrt(1.0 - (a / b) ** 2)  # oblate
    return 2.0 * math.pi * b * b * (1.0 + (1.0 - e * e) / e * math.atanh(e))


def spheroid_volume(a: float, b: float) -> float:
    """Volume :math:`4\\pi a b^2/3`."""
    return 4.0 * math.pi * a * b * b / 3.0


def reduced_volume(area: float, volume: float) -> float:
    r"""Reduced volume :math:`v = 6\sqrt{\pi} V / A^{3/2}`."""
    return 6.0 * math.sqrt(math.pi) * volume / area**1.5


def spheroid_axes(reduced_volume_: float, kind: str = "prolate", area: float = 4.0 * math.pi):
    """Semi-axes ``(a, b)`` of the spheroid with this reduced volume and area.

    Parameters
    ----------
    reduced_volume_ : float
        In (0, 1]; 1 gives the sphere.
    kind : {"prolate", "oblate"}
    area : float
        Surface area (4 pi by default).
    """
    v = check_number("reduced_volume", reduced_volume_, gt=0, le=1)
    check_choice("shape", kind, ("prolate", "oblate", "sphere"))
    if v == 1.0 or kind == "sphere":
        r = math.sqrt(area / (4.0 * math.pi))
        return r, r

    from scipy.optimize import brentq  # here: scipy.optimize is slow to import

    def v_of(ratio):  # ratio = a/b
        return reduced_volume(spheroid_area(ratio, 1.0), spheroid_volume(ratio, 1.0))

    if kind == "prolate":
        ratio = brentq(lambda x: v_of(x) - v, 1.0 + 1e-12, 1e4, xtol=1e-14, rtol=1e-14)
    else:
        ratio = brentq(lambda x: v_of(x) - v, 1e-4, 1.0 - 1e-12, xtol=1e-14, rtol=1e-14)
    scale = math.sqrt(area / spheroid_area(ratio, 1.0))
    return ratio * scale, scale


def vertical_half_extent(a: float, b: float, tilt_deg: float = 0.0) -> float:
    r"""Half the vertical extent of a spheroid whose axis is tilted by ``tilt_deg``
    from the vertical: :math:`\sqrt{a^2\cos^2\theta + b^2\sin^2\theta}`."""
    t = math.radians(tilt_deg)
    return math.sqrt((a * math.cos(t)) ** 2 + (b * math.sin(t)) ** 2)


def rotation_about_x(tilt_deg: float) -> np.ndarray:
    """The 3x3 rotation that tilts the vertical (z) axis by ``tilt_deg`` toward y."""
    t = math.radians(tilt_deg)
    c, s = math.cos(t), math.sin(t)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
