r"""Green's functions of Stokes flow, each written once: point kernels (numba).

Every solver of vesiclekit builds its boundary integrals from these functions:
the 3D kernels (:mod:`vesiclekit.tri.kernels`) sum them over the nodes, the
axisymmetric ring kernels (:mod:`vesiclekit.axi.kernels`) integrate them over
the azimuth.

Convention (book/reference.md, "Conventions"): the unit-:math:`g_0` form, with
:math:`1/(4\pi)` outside the kernels.  A point force :math:`\mathbf g` at the
pole :math:`\mathbf y` drives at the field point :math:`\mathbf x`

.. math::

    \mathbf u = \frac{1}{4\pi}\,\mathbf G\cdot\mathbf g,\qquad
    p = \frac{1}{4\pi}\,\tfrac12\mathbf P\cdot\mathbf g,\qquad
    \sigma_{ik} = \frac{1}{4\pi}\,\tfrac12 T_{ijk}\,g_j ,

which is the usual :math:`1/(8\pi\mu)` normalisation with :math:`\mu = 1/2`.  In
these kernel units the stress and the pressure belong together as

.. math::

    T_{ijk} = -\delta_{ik}P_j + \partial_k G_{ij} + \partial_i G_{kj},
    \qquad \nabla^2 G_{ij} = \partial_i P_j,\qquad \partial_i G_{ij} = 0,

(derivatives in the field point; ``tests/test_greens.py`` checks all three by
finite differences, the no-slip condition on the wall and the reciprocity of
Blake's tensor).

Free space, :math:`\mathbf r = \mathbf x - \mathbf y`:

.. math::

    G = \frac{I}{r} + \frac{\mathbf r\mathbf r}{r^3},\qquad
    P = \frac{2\mathbf r}{r^3},\qquad
    T = -\frac{6\,\mathbf r\mathbf r\mathbf r}{r^5}.

Above the no-slip plane :math:`z = 0` (Blake 1971), with the image pole
:math:`\mathbf y^* = (y_1, y_2, -y_3)`, :math:`h = y_3`,
:math:`\mathbf R = \mathbf x - \mathbf y^*` and :math:`m = (1, 1, -1)`, Blake's
tensor is :math:`G^B = G(\mathbf r) + G^{img}`,

.. math::

    G^{img}_{ij} = -\Big(\frac{\delta_{ij}}{R} + \frac{R_iR_j}{R^3}\Big)
        + 2h\,m_j\Big[h\Big(\frac{\delta_{ij}}{R^3} - \frac{3R_iR_j}{R^5}\Big)
        + \frac{\delta_{i3}R_j - \delta_{ij}R_3 - R_i\delta_{3j}}{R^3}
        + \frac{3R_iR_3R_j}{R^5}\Big],

    P^{img}_j = -\frac{2R_j}{R^3} - 4h\,m_j\Big(\frac{\delta_{3j}}{R^3}
        - \frac{3R_3R_j}{R^5}\Big),

the mirror Stokeslet, a Stokeslet doublet and a source dipole at the image
pole.  :math:`T^{img}` follows from them by the relation above.

The functions take and return plain floats (a vector as three of them): called
from another numba kernel they compile inline, with no arrays allocated.
"""
from __future__ import annotations

import math

from vesiclekit.config import jit


# ----------------------------------------------------------------------------- free space
@jit
def stokeslet(r0, r1, r2, g0, g1, g2):
    r"""Free Stokeslet :math:`G(\mathbf r)\cdot\mathbf g`.

    .. math:: G(\mathbf r)\cdot\mathbf g = \frac{\mathbf g}{r}
              + \frac{\mathbf r\,(\mathbf r\cdot\mathbf g)}{r^3}

    Parameters
    ----------
    r0, r1, r2 : float
        :math:`\mathbf r = \mathbf x - \mathbf y`, field point minus pole (not 0).
    g0, g1, g2 : float
        The point force :math:`\mathbf g`.

    Returns
    -------
    u0, u1, u2 : float
        The velocity times :math:`4\pi` (module docstring).  :math:`G` is
        symmetric and even in :math:`\mathbf r`, so :math:`G(\mathbf x, \mathbf y)
        = G(\mathbf y, \mathbf x)^T`.
    """
    ir = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    rg = (r0 * g0 + r1 * g1 + r2 * g2) * ir * ir
    return ir * (g0 + r0 * rg), ir * (g1 + r1 * rg), ir * (g2 + r2 * rg)


@jit
def stokeslet_pressure(r0, r1, r2, g0, g1, g2):
    r"""Pressure of the free Stokeslet, :math:`\mathbf P\cdot\mathbf g =
    2\,\mathbf r\cdot\mathbf g/r^3` (twice :math:`4\pi p`; module docstring).

    ``r0, r1, r2`` is :math:`\mathbf x - \mathbf y`, ``g0, g1, g2`` the force.
    """
    r2s = r0 * r0 + r1 * r1 + r2 * r2
    return 2.0 * (r0 * g0 + r1 * g1 + r2 * g2) / (r2s * math.sqrt(r2s))


@jit
def stresslet(r0, r1, r2, a0, a1, a2, b0, b1, b2):
    r"""Free stresslet contracted on both sides, :math:`a_i T_{ijk}(\mathbf r) b_k`.

    .. math:: a_i T_{ijk} b_k = -\frac{6\,(\mathbf a\cdot\mathbf r)
              (\mathbf b\cdot\mathbf r)}{r^5}\, r_j

    :math:`T_{ijk}` is the stress (times :math:`8\pi`) at :math:`\mathbf x` of a unit
    point force :math:`\mathbf e_j` at :math:`\mathbf y`, :math:`\mathbf r = \mathbf x -
    \mathbf y`; symmetric in :math:`i, k`.  A double layer contracts it with the
    density (``a``) and the normal (``b``) at the source, the point force sitting at
    the target.

    Returns
    -------
    t0, t1, t2 : float
        The vector in :math:`j`.
    """
    r2s = r0 * r0 + r1 * r1 + r2 * r2
    ir2 = 1.0 / r2s
    ir5 = ir2 * ir2 / math.sqrt(r2s)
    c = -6.0 * (a0 * r0 + a1 * r1 + a2 * r2) * (b0 * r0 + b1 * r1 + b2 * r2) * ir5
    return c * r0, c * r1, c * r2


# ----------------------------------------------------------------------------- Blake's images
@jit
def blake_image(x0, x1, x2, y0, y1, y2, g0, g1, g2):
    r"""Image part of Blake's tensor, :math:`G^{img}(\mathbf x, \mathbf y)\cdot\mathbf g`.

    The formula of the module docstring, arranged with :math:`s = \mathrm{diag}(1, 1, -1)`,
    :math:`PD(\mathbf R) = I/R^3 - 3\mathbf R\mathbf R/R^5` and
    :math:`2h^2 - 2hR_3 = -2hx_3` as

    .. math::

        G^{img}\cdot\mathbf g = -G(\mathbf R)\cdot\mathbf g
            - 2hx_3\,PD(\mathbf R)\cdot(s\mathbf g)
            - \frac{2h}{R^3}\big(\mathbf R\,(s\mathbf g)_3
                                 - \mathbf e_3\,\mathbf R\cdot(s\mathbf g)\big)

    (Pozrikidis 1992, sec. 2.5).  With the free Stokeslet it vanishes for
    :math:`x_3 = 0`.

    Parameters
    ----------
    x0, x1, x2 : float
        Field point (above the wall).
    y0, y1, y2 : float
        Pole, at height :math:`h = y_2 > 0`.
    g0, g1, g2 : float
        The point force.

    Returns
    -------
    u0, u1, u2 : float
        The image velocity times :math:`4\pi`.
    """
    X0 = x0 - y0
    X1 = x1 - y1
    X2 = x2 + y2
    iR = 1.0 / math.sqrt(X0 * X0 + X1 * X1 + X2 * X2)
    return blake_image_separated(X0, X1, X2, iR, y2, x2, g0, g1, g2)


@jit
def blake_image_separated(X0, X1, X2, iR, h, x2, g0, g1, g2):
    r""":func:`blake_image` from the separation of the field point and the image pole,
    :math:`\mathbf R = \mathbf x - \mathbf y^*` with :math:`1/R` given, the pole's
    height :math:`h` and the field point's :math:`x_3`.

    A kernel that sums both :math:`G^{img}(\mathbf x_i, \mathbf y_j)` and
    :math:`G^{img}(\mathbf x_j, \mathbf y_i)` (whose :math:`\mathbf R` differ only by
    the sign of the horizontal components, :math:`|\mathbf R|` being the same) takes one
    square root for both.  Returns the image velocity times :math:`4\pi`.
    """
    iR2 = iR * iR
    iR3 = iR * iR2
    # -G(R) g
    Xg = X0 * g0 + X1 * g1 + X2 * g2
    a = Xg * iR3
    u0 = -(g0 * iR + X0 * a)
    u1 = -(g1 * iR + X1 * a)
    u2 = -(g2 * iR + X2 * a)
    # s g = (g0, g1, -g2)
    sg2 = -g2
    Xsg = X0 * g0 + X1 * g1 + X2 * sg2
    # -2 h x3 PD(R) (s g)
    c = -2.0 * h * x2
    b = 3.0 * Xsg * iR2
    u0 += c * iR3 * (g0 - X0 * b)
    u1 += c * iR3 * (g1 - X1 * b)
    u2 += c * iR3 * (sg2 - X2 * b)
    # -2 h (R (sg)_3 - e3 R.(sg)) / R^3
    d = -2.0 * h * iR3
    u0 += d * X0 * sg2
    u1 += d * X1 * sg2
    u2 += d * (X2 * sg2 - Xsg)
    return u0, u1, u2


@jit
def blake_image_pressure(x0, x1, x2, y0, y1, y2, g0, g1, g2):
    r"""Pressure of Blake's image system, :math:`\mathbf P^{img}\cdot\mathbf g`
    (twice :math:`4\pi p`; formula in the module docstring).

    Arguments as :func:`blake_image`: field point ``x``, pole ``y`` (height
    :math:`h = y_2`), force ``g``.
    """
    h = y2
    R0 = x0 - y0
    R1 = x1 - y1
    R2 = x2 + y2
    R2s = R0 * R0 + R1 * R1 + R2 * R2
    iR3 = 1.0 / (R2s * math.sqrt(R2s))
    iR5 = iR3 / R2s
    RgS = R0 * g0 + R1 * g1 - R2 * g2          # R . (m g)
    return (-2.0 * (R0 * g0 + R1 * g1 + R2 * g2) * iR3
            + 4.0 * h * g2 * iR3 + 12.0 * h * R2 * RgS * iR5)


@jit
def blake_image_stresslet(x0, x1, x2, y0, y1, y2, a0, a1, a2, b0, b1, b2):
    r"""Stress of Blake's image system contracted on both sides,
    :math:`a_i T^{img}_{ijk}(\mathbf x, \mathbf y)\, b_k`.

    :math:`T^{img}_{ijk} = -\delta_{ik}P^{img}_j + \partial_kG^{img}_{ij} +
    \partial_iG^{img}_{kj}` (derivatives in the field point ``x``; symmetric in
    :math:`i, k`) is the stress at ``x`` of a unit point force :math:`\mathbf e_j` at
    the pole ``y``.  Summing its terms (the :math:`1/R^3` terms cancel, and so do
    those in :math:`a_3\,\mathbf b\cdot\mathbf R + b_3\,\mathbf a\cdot\mathbf R`), with
    :math:`\mathbf R = \mathbf x - \mathbf y^*`, :math:`h = y_3`,
    :math:`p = (\mathbf a\cdot\mathbf R)(\mathbf b\cdot\mathbf R)`,
    :math:`\mathbf Q = \mathbf a(\mathbf b\cdot\mathbf R) + \mathbf b(\mathbf a\cdot\mathbf R)`:

    .. math::

        \mathbf a\cdot T^{img}\cdot\mathbf b = \frac{6p\mathbf R}{R^5}
            + 2h\,m\circ\Big[\frac{6x_3(\mathbf Q + (\mathbf a\cdot\mathbf b)\mathbf R)}{R^5}
                              - \frac{30\,x_3\,p\,\mathbf R}{R^7}
                              - \frac{6(\mathbf a\cdot\mathbf b)R_3\mathbf R}{R^5}\Big]
            - \frac{12\,h\,p}{R^5}\,\mathbf e_3

    (the first term is minus the free stresslet of the image pole; :math:`m\circ`
    multiplies componentwise).  Regular for ``x`` and ``y`` above the wall.

    Returns
    -------
    t0, t1, t2 : float
        The vector in :math:`j`.
    """
    h = y2
    R0 = x0 - y0
    R1 = x1 - y1
    R2 = x2 + y2
    R2s = R0 * R0 + R1 * R1 + R2 * R2
    iR2 = 1.0 / R2s
    iR5 = iR2 * iR2 * math.sqrt(iR2)
    iR7 = iR5 * iR2
    aR = a0 * R0 + a1 * R1 + a2 * R2
    bR = b0 * R0 + b1 * R1 + b2 * R2
    ab = a0 * b0 + a1 * b1 + a2 * b2
    p = aR * bR
    a = 6.0 * p * iR5
    b = 2.0 * h * (6.0 * x2 * iR5)
    c = 2.0 * h * (ab * (6.0 * x2 - 6.0 * R2) * iR5 - 30.0 * x2 * p * iR7)
    return (a * R0 + b * (a0 * bR + b0 * aR) + c * R0,
            a * R1 + b * (a1 * bR + b1 * aR) + c * R1,
            a * R2 - b * (a2 * bR + b2 * aR) - c * R2 - 12.0 * h * p * iR5)
