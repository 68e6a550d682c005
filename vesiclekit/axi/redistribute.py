r"""Keeping the area and the volume of a meridian through a node redistribution.

A redistribution (:meth:`~vesiclekit.axi.meridian.Meridian.redistribute`) only
moves nodes along the curve, but the new nodes interpolate a slightly
different curve: its area and volume differ from the old ones by the
interpolation error (about :math:`10^{-7}` relative at 61 nodes on a
flattened film).  Where the tension law is steep that is not harmless: at an
area strain of 1 % the Evans-Rawicz tension has
:math:`d\Sigma/d\alpha \approx 8\pi\bar\kappa\,\Sigma`, millions of
:math:`\kappa_b/R_0^2`, and an area error of :math:`10^{-7}` kicks the
tension by order one.

:func:`conserve_area_volume` puts both back with a small normal displacement
of two modes,

.. math:: \delta_j = a + b\,\phi_j,\qquad \phi = H - \bar H,\qquad
          \bar H = \frac1A\int_S H\,dS ,

whose first variations are

.. math:: \delta V = \int_S \delta\,dS = aA,\qquad
          \delta A = \int_S 2H\,\delta\,dS = 2a\bar H A + 2b\int_S \phi^2\,dS ,

(outward normal, :math:`H = (\kappa_s + \kappa_\phi)/2 > 0` on a sphere): the
uniform mode moves the volume, the mean-free curvature mode (the steepest
change of the area at fixed volume) the area.  The 2x2 system is solved and the
step repeated (Newton) until both are exact to round-off.  On a sphere
:math:`\phi = 0`: a sphere has the least area for its volume and no small
displacement changes the area alone; the area mode is then left out when it
would move the membrane by more than ``max_move``, or when a Newton step
with it does not reduce the errors, and only the volume is restored (the area
error of a redistributed near-sphere is second order and its tension soft).
Near a wall both modes are multiplied by a weight that vanishes at the lowest
point (:func:`height_weight`): the film's gap, on which the forces depend
steeply, is left as the redistribution made it.
"""
from __future__ import annotations

import numpy as np

from .meridian import Meridian

#: a correction (of the volume after a step, of area and volume after a redistribution)
#: must move the membrane by less than this share of its gap: small against the film it
#: acts across
VOLUME_MOVE_SHARE = 0.1
#: Newton passes of the area-volume correction (two reach round-off from 1e-7)
PASSES = 4
#: relative error in area and volume at which the correction stops
STOP = 1e-14


def height_weight(g: Meridian) -> np.ndarray:
    r"""The weight :math:`w = ((x - x_{min})/(x_{max} - x_{min}))^2` of the height
    :math:`x` above the lowest point: the correction then leaves a film at a
    wall where it is (:math:`w \sim 10^{-8}` at a height of :math:`10^{-4}`
    above the lowest point), where moving the membrane by the interpolation
    error would change the gap and the steep forces of the film."""
    x = g.height
    lo = min(float(g.min_height), float(np.min(x)))
    return ((x - lo) / (float(np.max(x)) - lo)) ** 2


def _normal_move(g: Meridian, dA: float, dV: float, max_move: float, area_mode: bool,
                 weight=None):
    """The node displacement along the normals that changes the area by ``dA`` and
    the volume by ``dV`` to first order (module docstring), and whether the area
    mode was used (not when ``area_mode`` is False or when it would move a node by
    more than ``max_move``)."""
    w = np.ones(g.N) if weight is None else weight(g)
    W = g.integrate(w)
    Hw = g.integrate(w * g.H) / W
    phi = w * (g.H - Hw)
    a = dV / W
    stiff = 2.0 * g.integrate(w * (g.H - Hw) ** 2)
    # the area left after the uniform mode's share 2 a W Hw
    rest = dA - 2.0 * a * Hw * W
    if area_mode and stiff > 0.0:
        b = rest / stiff
        move = a * w + b * phi
        if float(np.max(np.abs(move))) <= max_move:
            return move, True
    return a * w, False


def conserve_area_volume(new: Meridian, area: float, volume: float,
                         max_move: float = np.inf, weight=None, passes: int = PASSES,
                         **kw) -> tuple[Meridian, bool]:
    r"""``new`` with its nodes moved along the normals so that its area is ``area``
    and its volume ``volume`` (to round-off, :data:`STOP`), the poles on the axis.

    Parameters
    ----------
    new : Meridian
        The redistributed curve.
    area, volume : float
        The area and volume of the curve before the redistribution.
    max_move : float
        Largest normal displacement the area mode may make (a length in
        :math:`R_0`); beyond it only the volume is restored (a near-sphere).
    weight : callable or None
        ``weight(g)``: node values :math:`w \ge 0` of a smooth weight that
        multiplies both modes (:math:`\delta = w\,(a + b\,(H - \bar H_w))`,
        :math:`\bar H_w = \int wH\,dS/\int w\,dS`), to keep the
        correction away from where the membrane must not move (a thin film at a
        wall); None: :math:`w = 1`.
    passes : int
        Newton passes.
    **kw
        Passed to :class:`~vesiclekit.axi.meridian.Meridian` (e.g. ``filter_order``).

    Returns
    -------
    (Meridian, bool)
        The corrected curve, and whether the area was restored too.
    """
    g = new
    both = True

    def error(h):
        return max(abs(area - h.area) / area, abs(volume - h.volume) / volume)

    for _ in range(passes):
        dA, dV = area - g.area, volume - g.volume
        if abs(dA) <= STOP * area and abs(dV) <= STOP * volume:
            break
        if not both and abs(dV) <= STOP * volume:
            break
        move, used = _normal_move(g, dA, dV, max_move, both, weight)
        p = g.points + move[:, None] * g.normals
        p[0, 1] = p[-1, 1] = 0.0
        trial = Meridian(p, **kw)
        if used and not error(trial) < error(g):
            # the area mode is outside its linear range (a near-sphere): the
            # volume alone is restored
            both = False
            move, _ = _normal_move(g, dA, dV, max_move, False, weight)
            p = g.points + move[:, None] * g.normals
            p[0, 1] = p[-1, 1] = 0.0
            trial = Meridian(p, **kw)
        g, both = trial, both and used
    return g, both
