r"""The node geometry of a meridian in one compiled pass (numba).

:class:`~vesiclekit.axi.meridian.Meridian` evaluates the same formulas (its module
docstring): the cosine and sine coefficients of the nodes, their first and second
t-derivatives at the nodes, :math:`s'`, the normal, :math:`\kappa_s, \kappa_\phi, H, K`,
:math:`\nabla_s^2 H` through the cosine series of :math:`H`, the surface weights, area,
volume and centroid, and the cumulative arclength from the cosine series of :math:`s'`.
A run builds a meridian for every trial state; done as some sixty small numpy
operations on 49 nodes the calls cost more than the arithmetic, so they are one
compiled function here.  Every operation is the one numpy did, in the same order
(the matrix-vector products and dot products go to the same BLAS), so the numbers
are the same to the last bit; only the surface area, a numpy sum, is left to the
caller.
"""
from __future__ import annotations

import math

import numpy as np

from ..config import jit


@jit
def meridian_derivatives(px, ps, Aeven, Aodd, Ccos, Csin, SinC, CosS, kc, ks, kc2, ks2, fa,
                         fb):
    r"""The coefficients ``a, b`` of the nodes ``(px, ps)`` (times the filter ``fa, fb``)
    and ``(6, N)`` rows :math:`x, \sigma, x', x'', \sigma', \sigma''` at the nodes,
    then :math:`s'`."""
    N = px.size
    rows = np.empty((7, N))
    a = np.dot(Aeven, px) * fa
    b = np.dot(Aodd, ps) * fb
    rows[0] = np.dot(Ccos, a)
    rows[1] = np.dot(Csin, b)
    rows[2] = -np.dot(SinC, a * kc)
    rows[3] = -np.dot(Ccos, a * kc2)
    rows[4] = np.dot(CosS, b * ks)
    rows[5] = -np.dot(Csin, b * ks2)
    rows[2, 0] = 0.0     # parity: x' is odd
    rows[2, N - 1] = 0.0
    for i in range(N):
        rows[6, i] = math.hypot(rows[2, i], rows[4, i])
    return a, b, rows


@jit
def meridian_geometry(a, b, rows, sp3, Aeven, SinC, Ccos, Sint, kc, kc2, v, t):
    r"""The geometry of the nodes ``(px, ps)`` (module docstring).

    ``a, b, rows`` from :func:`meridian_derivatives`, ``sp3`` :math:`s'^3` (numpy's
    power, which rounds differently from two products); ``Aeven`` ... ``t`` are
    :func:`~vesiclekit.axi.meridian.spectral_matrices`' tables, ``kc2`` the squared
    wavenumbers.

    Returns
    -------
    out : (17, N) array
        :math:`x, \sigma, x', \sigma', s', n_x, n_\sigma, \kappa_s, \kappa_\phi, H, K,
        \nabla_s^2 H`, the surface weights, the cumulative arclength, and the cosine
        coefficients of :math:`x`, :math:`H` and :math:`s'`.
    scal : (3,) array
        Volume, centroid height, length; all NaN when :math:`s' \le 0` at a node
        (a degenerate curve).
    """
    N = a.size
    out = np.zeros((17, N))
    scal = np.full(3, np.nan)
    x, s, x1, x2, s1, s2, sp = rows[0], rows[1], rows[2], rows[3], rows[4], rows[5], rows[6]
    for i in range(N):
        if not sp[i] > 0.0:
            return out, scal
    nx, ns, kap_s, kap_p, H, K = out[5], out[6], out[7], out[8], out[9], out[10]
    for i in range(N):
        nx[i] = -s1[i] / sp[i]
        ns[i] = x1[i] / sp[i]
        kap_s[i] = (s1[i] * x2[i] - x1[i] * s2[i]) / sp3[i]
    for i in range(1, N - 1):
        kap_p[i] = ns[i] / s[i]
    kap_p[0] = kap_s[0]
    kap_p[N - 1] = kap_s[N - 1]
    for i in range(N):
        H[i] = 0.5 * (kap_s[i] + kap_p[i])
        K[i] = kap_s[i] * kap_p[i]
    # derivatives of H through its own cosine series
    cH = np.dot(Aeven, H)
    Ht = -np.dot(SinC, cH * kc)
    Htt = -np.dot(Ccos, cH * kc2)
    Ht[0] = 0.0
    Ht[N - 1] = 0.0
    lap = out[11]
    Hss = np.empty(N)
    for i in range(N):
        spt = (x1[i] * x2[i] + s1[i] * s2[i]) / sp[i] if 0 < i < N - 1 else 0.0
        Hss[i] = (Htt[i] - Ht[i] * spt / sp[i]) / (sp[i] * sp[i])
    for i in range(1, N - 1):
        lap[i] = Hss[i] + s1[i] * Ht[i] / (s[i] * (sp[i] * sp[i]))
    lap[0] = 2.0 * Hss[0]
    lap[N - 1] = 2.0 * Hss[N - 1]
    w = out[12]
    for i in range(N):
        w[i] = 2.0 * math.pi * v[i] * s[i] * sp[i]
    s2x1 = s * s * x1
    volume = math.pi * np.dot(v, s2x1)
    scal[0] = volume
    scal[1] = math.pi * np.dot(v, s2x1 * x) / volume
    # arclength s(t) = a0 t + sum a_k sin(kt)/k of the cosine series of s'
    cs = np.dot(Aeven, sp)
    arc = cs[0] * t + np.dot(Sint, cs[1:])
    scal[2] = cs[0] * math.pi
    arc[0] = 0.0
    arc[N - 1] = scal[2]
    out[0] = x
    out[1] = s
    out[2] = x1
    out[3] = s1
    out[4] = sp
    out[13] = arc
    out[14] = a
    out[15] = cH
    out[16] = cs
    return out, scal
