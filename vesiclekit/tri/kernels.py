r"""Stokeslet, Blake-image and stresslet kernels on triangulated surfaces (numba).

Everything is in the "unit-g0" normalisation shared by all vesiclekit solvers
(``book/architecture.md``): for a traction ``f`` (force per area the membrane exerts
on the fluid) the single layer is

.. math::

    u(x_i) = \frac{1}{4\pi} \sum_j f_j \cdot G(x_i, y_j)\, w_j ,\qquad
    G = \frac{I}{r} + \frac{\mathbf r \mathbf r}{r^3}\;(+\ \text{Blake images}),

the trapezoidal vertex rule with the 1/3-area weights ``w_j`` of
:func:`vesiclekit.tri.geometry.surface_geometry`.  The kernels are applied
matrix-free (never stored), parallel over the targets with ``prange``.

Singularities
-------------
* Normal tractions ``q n`` (everything the membrane produces): Zinchenko's
  subtraction.  Because :math:`\int_S n(y)\cdot G(x, y)\, dS(y) = 0` on a closed
  surface (free space and Blake alike: the kernel is solenoidal in ``y``), the
  integrand can be replaced by :math:`(q(y) - c)\, n(y)\cdot G`, which is bounded
  at ``y = x`` for ``c = q(x)``.  For the free part ``c = q(x_i)``; for the image
  part ``c`` is ``q`` at the node nearest the image point :math:`x_i^*` (where
  the image integrand peaks), as in the authors' code.
* Non-normal tractions (a ``vector`` part, e.g. vertical electrostatics, or the
  unknown traction of a rigid particle): the node's own term is dropped and the
  triangles around it are integrated with a Duffy (polar) map on the flat
  triangle with linearly interpolated traction, which removes the ``1/r``
  singularity exactly (:func:`stokeslet_self_correction`).
* Near-singular image integrals: when the gap to the wall is smaller than the
  node spacing, :math:`1/|x - y^*|` varies on the scale of the gap and the
  vertex rule misses it.  :func:`blake_image_near_correction` replaces the vertex
  rule on the triangles near the image point by a subdivided 3-point rule on
  ``m x m`` sub-triangles, ``m ~ 4 L / d`` (``L`` the triangle size, ``d`` the
  distance to the image point), and adds the difference.

Blake's tensor (wall z = 0, source y at height h = y_3, image y* = (y1, y2, -y3),
X = x - y*, s = diag(1, 1, -1)) in the unit normalisation is

.. math::

    G^B_{ij} g_j = S(r) g - S(X) g - 2 h x_3\, PD(X) (s g)
        - \frac{2h}{|X|^3}\big(X (s g)_3 - e_3\, X\cdot (s g)\big),

with :math:`S(X) = I/|X| + XX/|X|^3` and :math:`PD(X) = I/|X|^3 - 3XX/|X|^5`
(Blake 1971; Pozrikidis 1992 sec. 2.5, rearranged using
:math:`2h^2 - 2h X_3 = -2 h x_3`).  The tests check that it vanishes on the
wall, is solenoidal and obeys :math:`G_{ij}(x, y) = G_{ji}(y, x)`.

No function here is compiled until it is called: a scene without a wall never
compiles the image kernels.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange

INV_4PI = 1.0 / (4.0 * math.pi)

# 8-point Gauss-Legendre rule on [0, 1] for the angular variable of the Duffy map
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
DUFFY_T = 0.5 * (_GL_X + 1.0)
DUFFY_W = 0.5 * _GL_W


# ----------------------------------------------------------------------------- free space
@jit
def stokeslet_normal(points, normals, weights, q):
    r"""Free-space single layer of a normal traction with Zinchenko's subtraction.

    .. math::

        u_i = \frac{1}{4\pi}\sum_{j \ne i} (q_j - q_i)
              \Big[\frac{n_j}{r} + \frac{\mathbf r (\mathbf r\cdot n_j)}{r^3}\Big] w_j,
        \qquad \mathbf r = x_i - y_j .

    The term ``j = i`` vanishes (its bounded integrand is multiplied by
    ``q_i - q_i``).  Returns an (N, 3) array.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        qi = q[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            if j == i:
                continue
            r0 = xi0 - points[j, 0]
            r1 = xi1 - points[j, 1]
            r2 = xi2 - points[j, 2]
            r2s = r0 * r0 + r1 * r1 + r2 * r2
            ir = 1.0 / math.sqrt(r2s)
            c = (q[j] - qi) * weights[j] * ir
            rn = (r0 * normals[j, 0] + r1 * normals[j, 1] + r2 * normals[j, 2]) * ir * ir
            s0 += c * (normals[j, 0] + r0 * rn)
            s1 += c * (normals[j, 1] + r1 * rn)
            s2 += c * (normals[j, 2] + r2 * rn)
        out[i, 0] = s0 * INV_4PI
        out[i, 1] = s1 * INV_4PI
        out[i, 2] = s2 * INV_4PI
    return out


@jit
def stokeslet_vector(points, weights, f):
    r"""Free-space single layer of a vector traction, own node left out.

    .. math::

        u_i = \frac{1}{4\pi}\sum_{j \ne i}
              \Big[\frac{f_j}{r} + \frac{\mathbf r (\mathbf r\cdot f_j)}{r^3}\Big] w_j .

    Add :func:`stokeslet_self_correction` for the triangles around node ``i``.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            if j == i:
                continue
            r0 = points[i, 0] - points[j, 0]
            r1 = points[i, 1] - points[j, 1]
            r2 = points[i, 2] - points[j, 2]
            ir = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
            c = weights[j] * ir
            rf = (r0 * f[j, 0] + r1 * f[j, 1] + r2 * f[j, 2]) * ir * ir
            s0 += c * (f[j, 0] + r0 * rf)
            s1 += c * (f[j, 1] + r1 * rf)
            s2 += c * (f[j, 2] + r2 * rf)
        out[i, 0] = s0 * INV_4PI
        out[i, 1] = s1 * INV_4PI
        out[i, 2] = s2 * INV_4PI
    return out


@jit
def stokeslet_self_correction(points, faces, vf_ptr, vf_idx, f, duffy_t, duffy_w):
    r"""Singular correction of the free single layer over the triangles at each node.

    For every triangle ``T = (i, j, k)`` touching node ``i`` the vertex-rule terms
    ``(A_T/3) f_j . G(x_i, x_j)`` (``j != i``) are replaced by the integral over the
    flat triangle with the linearly interpolated traction.  The Duffy map
    ``y = x_i + s (d_j + t (d_k - d_j))`` (``d = x - x_i``) has Jacobian
    ``2 A_T s`` and ``r = s |d(t)|``, so the integrand

    .. math::

        2A_T \Big[\frac{f(s,t)}{|d|} + \frac{d\,(d\cdot f(s,t))}{|d|^3}\Big]

    is smooth; it is linear in ``s`` (integrated exactly) and Gauss-Legendre in ``t``.
    Returns the (N, 3) correction, already divided by ``4 pi``.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    nt = duffy_t.shape[0]
    for i in prange(n):
        acc = np.zeros(3)
        for p in range(vf_ptr[i], vf_ptr[i + 1]):
            t_ = vf_idx[p]
            a = faces[t_, 0]
            b = faces[t_, 1]
            c = faces[t_, 2]
            # rotate so that the corners are (i, j, k) in orientation order
            if a == i:
                j = b
                k = c
            elif b == i:
                j = c
                k = a
            else:
                j = a
                k = b
            dj = points[j] - points[i]
            dk = points[k] - points[i]
            cr0 = dj[1] * dk[2] - dj[2] * dk[1]
            cr1 = dj[2] * dk[0] - dj[0] * dk[2]
            cr2 = dj[0] * dk[1] - dj[1] * dk[0]
            area = 0.5 * math.sqrt(cr0 * cr0 + cr1 * cr1 + cr2 * cr2)
            # exact integral: int_0^1 int_0^1 2A [G(d)(f)] ds dt with f linear in s:
            # int_0^1 f ds = 0.5 f_i + 0.5 * ((1-t) f_j + t f_k)
            for m in range(nt):
                t = duffy_t[m]
                d0 = dj[0] + t * (dk[0] - dj[0])
                d1 = dj[1] + t * (dk[1] - dj[1])
                d2 = dj[2] + t * (dk[2] - dj[2])
                idd = 1.0 / math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
                g0 = 0.5 * f[i, 0] + 0.5 * ((1.0 - t) * f[j, 0] + t * f[k, 0])
                g1 = 0.5 * f[i, 1] + 0.5 * ((1.0 - t) * f[j, 1] + t * f[k, 1])
                g2 = 0.5 * f[i, 2] + 0.5 * ((1.0 - t) * f[j, 2] + t * f[k, 2])
                dg = (d0 * g0 + d1 * g1 + d2 * g2) * idd * idd
                c_ = 2.0 * area * duffy_w[m] * idd
                acc[0] += c_ * (g0 + d0 * dg)
                acc[1] += c_ * (g1 + d1 * dg)
                acc[2] += c_ * (g2 + d2 * dg)
            # minus the vertex rule of this triangle (node i itself carries nothing)
            for v in (j, k):
                r0 = points[i, 0] - points[v, 0]
                r1 = points[i, 1] - points[v, 1]
                r2 = points[i, 2] - points[v, 2]
                ir = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
                rf = (r0 * f[v, 0] + r1 * f[v, 1] + r2 * f[v, 2]) * ir * ir
                w = area / 3.0 * ir
                acc[0] -= w * (f[v, 0] + r0 * rf)
                acc[1] -= w * (f[v, 1] + r1 * rf)
                acc[2] -= w * (f[v, 2] + r2 * rf)
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


@jit
def stresslet_double_layer(points, normals, weights, u):
    r"""Free-space double layer with the constant-density subtraction.

    .. math::

        D[u]_i = \frac{6}{4\pi}\sum_{j\ne i}
            \frac{\mathbf r\cdot(u_j - u_i)\;(\mathbf r\cdot n_j)}{r^5}\,\mathbf r\, w_j
            \;-\; u_i ,\qquad \mathbf r = x_i - y_j ,

    i.e. :math:`\frac{1}{4\pi}\mathrm{PV}\!\int u(y)\cdot T(y - x)\cdot n(y)\, dS`
    with :math:`T(\hat x) = -6\hat x\hat x\hat x/|\hat x|^5` (Pozrikidis 1992,
    Eq. 5.3.x), using :math:`\frac{1}{4\pi}\mathrm{PV}\!\int T\cdot n\, dS = -I`
    on the surface (checked in the tests).  The drop equation is
    :math:`u = \mathrm{SL}[f] + \frac{1-\lambda}{1+\lambda} D[u]`.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            if j == i:
                continue
            r0 = points[i, 0] - points[j, 0]
            r1 = points[i, 1] - points[j, 1]
            r2 = points[i, 2] - points[j, 2]
            r2s = r0 * r0 + r1 * r1 + r2 * r2
            ir2 = 1.0 / r2s
            ir5 = ir2 * ir2 / math.sqrt(r2s)
            ru = (r0 * (u[j, 0] - u[i, 0]) + r1 * (u[j, 1] - u[i, 1])
                  + r2 * (u[j, 2] - u[i, 2]))
            rn = r0 * normals[j, 0] + r1 * normals[j, 1] + r2 * normals[j, 2]
            c = 6.0 * ru * rn * ir5 * weights[j]
            s0 += c * r0
            s1 += c * r1
            s2 += c * r2
        out[i, 0] = s0 * INV_4PI - u[i, 0]
        out[i, 1] = s1 * INV_4PI - u[i, 1]
        out[i, 2] = s2 * INV_4PI - u[i, 2]
    return out


# ----------------------------------------------------------------------------- Blake images
@jit
def _blake_image_apply(x0, x1, x2, y0, y1, y2, g0, g1, g2, out):
    r"""Add the image part of Blake's tensor, :math:`(G^B - S(r))\cdot g`, to ``out``.

    Source ``y`` (height ``h = y2``), target ``x``, ``X = x - y*``.
    """
    h = y2
    X0 = x0 - y0
    X1 = x1 - y1
    X2 = x2 + y2
    R2 = X0 * X0 + X1 * X1 + X2 * X2
    iR = 1.0 / math.sqrt(R2)
    iR2 = iR * iR
    iR3 = iR * iR2
    # -S(X) g
    Xg = X0 * g0 + X1 * g1 + X2 * g2
    a = Xg * iR3
    u0 = -(g0 * iR + X0 * a)
    u1 = -(g1 * iR + X1 * a)
    u2 = -(g2 * iR + X2 * a)
    # s g = (g0, g1, -g2)
    sg2 = -g2
    Xsg = X0 * g0 + X1 * g1 + X2 * sg2
    # -2 h x3 PD(X) (s g),   PD = I/R^3 - 3 X X / R^5
    c = -2.0 * h * x2
    b = 3.0 * Xsg * iR2
    u0 += c * iR3 * (g0 - X0 * b)
    u1 += c * iR3 * (g1 - X1 * b)
    u2 += c * iR3 * (sg2 - X2 * b)
    # -2 h (X (sg)_3 - e3 X.(sg)) / R^3
    d = -2.0 * h * iR3
    u0 += d * X0 * sg2
    u1 += d * X1 * sg2
    u2 += d * (X2 * sg2 - Xsg)
    out[0] += u0
    out[1] += u1
    out[2] += u2


@jit
def blake_tensor(x, y):
    """Full Blake tensor ``G^B(x, y)`` (3 x 3, unit normalisation) for tests and teaching.

    ``u_i = G[i, j] g_j`` is the velocity at ``x`` of a point force ``g`` at ``y``.
    """
    G = np.zeros((3, 3))
    r0 = x[0] - y[0]
    r1 = x[1] - y[1]
    r2 = x[2] - y[2]
    r = math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
    rv = (r0, r1, r2)
    tmp = np.zeros(3)
    for j in range(3):
        g = np.zeros(3)
        g[j] = 1.0
        tmp[:] = 0.0
        _blake_image_apply(x[0], x[1], x[2], y[0], y[1], y[2], g[0], g[1], g[2], tmp)
        for i in range(3):
            G[i, j] = tmp[i] + (1.0 if i == j else 0.0) / r + rv[i] * rv[j] / r ** 3
    return G


@jit
def _nearest_to_image_of(points, i):
    """Index of the node nearest to node ``i``'s mirror image ``(x, y, -z)``."""
    x0, x1, x2 = points[i, 0], points[i, 1], points[i, 2]
    best = 1e300
    kbest = 0
    for j in range(points.shape[0]):
        d0 = points[j, 0] - x0
        d1 = points[j, 1] - x1
        d2 = points[j, 2] + x2
        dd = d0 * d0 + d1 * d1 + d2 * d2
        if dd < best:
            best = dd
            kbest = j
    return kbest


@jit
def nearest_to_image(points):
    """Index of the node nearest to each node's mirror image ``(x, y, -z)``."""
    n = points.shape[0]
    out = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        out[i] = _nearest_to_image_of(points, i)
    return out


@jit
def blake_image_normal(points, normals, weights, q, q_ref):
    r"""Image part of the Blake single layer of a normal traction, subtracted.

    .. math::

        u_i = \frac{1}{4\pi}\sum_j (q_j - c_i)\, (G^B - S)(x_i, y_j)\cdot n_j\, w_j ,

    with ``c_i = q_ref[i]`` (``q`` at the node nearest the image point of ``x_i``);
    exact in the continuum because the image part alone also integrates ``n`` to zero.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        acc = np.zeros(3)
        ci = q_ref[i]
        for j in range(n):
            c = (q[j] - ci) * weights[j]
            if c == 0.0:
                continue
            _blake_image_apply(points[i, 0], points[i, 1], points[i, 2],
                               points[j, 0], points[j, 1], points[j, 2],
                               c * normals[j, 0], c * normals[j, 1], c * normals[j, 2], acc)
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


@jit
def blake_image_vector(points, weights, f):
    r"""Image part of the Blake single layer of a vector traction (no subtraction).

    .. math:: u_i = \frac{1}{4\pi}\sum_j (G^B - S)(x_i, y_j)\cdot f_j\, w_j .
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        acc = np.zeros(3)
        for j in range(n):
            w = weights[j]
            _blake_image_apply(points[i, 0], points[i, 1], points[i, 2],
                               points[j, 0], points[j, 1], points[j, 2],
                               w * f[j, 0], w * f[j, 1], w * f[j, 2], acc)
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


@jit
def _lifted_midpoint(xa, xb, na, nb):
    """Midpoint of a curved edge: chord midpoint + sagitta ``(n_a-n_b).(x_a-x_b)/8`` along
    the mean normal (the normal curvature along the edge estimated from the normals)."""
    m = 0.5 * (xa + xb)
    nm = na + nb
    nm = nm / math.sqrt(nm[0] * nm[0] + nm[1] * nm[1] + nm[2] * nm[2])
    sag = ((na[0] - nb[0]) * (xa[0] - xb[0]) + (na[1] - nb[1]) * (xa[1] - xb[1])
           + (na[2] - nb[2]) * (xa[2] - xb[2])) / 8.0
    return m + sag * nm


@jit
def blake_image_near_correction(points, faces, face_size, normals, q, q_ref, fvec,
                                reach, alpha, m_max):
    r"""Upsampled image quadrature on the triangles near each node's image point.

    For target ``i`` and triangle ``T`` with ``|x_i^* - c_T| < reach L_T``
    (``c_T`` the centroid, ``L_T`` the longest side), the density

    .. math:: g(y) = (q(y) - c_i)\, n(y) + f_{vec}(y)

    (linear in the barycentric coordinates) is integrated against the image kernel
    over the curved 6-node patch (edge midpoints lifted by the sagitta estimated
    from the vertex normals; the wall gap of a flat triangle is too large by
    ``L^2/8R``, a 5% error at gap 0.1 on 642 nodes) with a 3-point rule on ``m^2``
    sub-triangles, ``m = ceil(alpha L_T / d)``,
    ``d = x_{i,3} + \min_T y_3`` (a lower bound of the distance to the image
    point), ``m <= m_max``; the triangle's vertex-rule share
    ``(A_T/3) sum_v g_v . G(x_i, y_v)`` is subtracted.  Returns the (N, 3)
    correction, already divided by ``4 pi``; zero rows for targets far from the wall.
    """
    n = points.shape[0]
    nf = faces.shape[0]
    out = np.zeros((n, 3))
    lmax = 0.0
    hmin = 1e300
    for t in range(nf):
        if face_size[t] > lmax:
            lmax = face_size[t]
    for k in range(n):
        if points[k, 2] < hmin:
            hmin = points[k, 2]
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        if xi2 + hmin > reach * lmax:
            continue
        acc = np.zeros(3)
        ci = q_ref[i]
        for t in range(nf):
            a = faces[t, 0]
            b = faces[t, 1]
            c = faces[t, 2]
            L = face_size[t]
            cx = (points[a, 0] + points[b, 0] + points[c, 0]) / 3.0 - xi0
            cy = (points[a, 1] + points[b, 1] + points[c, 1]) / 3.0 - xi1
            cz = (points[a, 2] + points[b, 2] + points[c, 2]) / 3.0 + xi2
            if cx * cx + cy * cy + cz * cz > (reach * L) ** 2:
                continue
            dmin = xi2 + min(points[a, 2], min(points[b, 2], points[c, 2]))
            m = int(math.ceil(alpha * L / max(dmin, 1e-12)))
            if m < 2:
                m = 2
            if m > m_max:
                m = m_max
            e1 = points[b] - points[a]
            e2 = points[c] - points[a]
            cr0 = e1[1] * e2[2] - e1[2] * e2[1]
            cr1 = e1[2] * e2[0] - e1[0] * e2[2]
            cr2 = e1[0] * e2[1] - e1[1] * e2[0]
            area = 0.5 * math.sqrt(cr0 * cr0 + cr1 * cr1 + cr2 * cr2)
            ga = (q[a] - ci) * normals[a] + fvec[a]
            gb = (q[b] - ci) * normals[b] + fvec[b]
            gc = (q[c] - ci) * normals[c] + fvec[c]
            # vertex rule share (flat 1/3-area weights), subtracted
            wv = -area / 3.0
            _blake_image_apply(xi0, xi1, xi2, points[a, 0], points[a, 1], points[a, 2],
                               wv * ga[0], wv * ga[1], wv * ga[2], acc)
            _blake_image_apply(xi0, xi1, xi2, points[b, 0], points[b, 1], points[b, 2],
                               wv * gb[0], wv * gb[1], wv * gb[2], acc)
            _blake_image_apply(xi0, xi1, xi2, points[c, 0], points[c, 1], points[c, 2],
                               wv * gc[0], wv * gc[1], wv * gc[2], acc)
            # curved (6-node quadratic) patch: edge midpoints lifted by the sagitta
            # (n_a - n_b).(x_a - x_b)/8 along the mean normal (exact to O(L^4) on a sphere)
            mab = _lifted_midpoint(points[a], points[b], normals[a], normals[b])
            mbc = _lifted_midpoint(points[b], points[c], normals[b], normals[c])
            mca = _lifted_midpoint(points[c], points[a], normals[c], normals[a])
            ws = 1.0 / (2.0 * m * m) / 3.0
            for iu in range(m):
                for iv in range(m - iu):
                    for up in range(2):
                        if up == 1 and iv == m - iu - 1:
                            continue
                        for qp in range(3):
                            if up == 0:
                                # sub-triangle (iu, iv), (iu+1, iv), (iu, iv+1)
                                if qp == 0:
                                    bu = iu + 2.0 / 3.0
                                    bv = iv + 1.0 / 6.0
                                elif qp == 1:
                                    bu = iu + 1.0 / 6.0
                                    bv = iv + 2.0 / 3.0
                                else:
                                    bu = iu + 1.0 / 6.0
                                    bv = iv + 1.0 / 6.0
                            else:
                                # sub-triangle (iu+1, iv+1), (iu, iv+1), (iu+1, iv)
                                if qp == 0:
                                    bu = iu + 1.0 / 3.0
                                    bv = iv + 5.0 / 6.0
                                elif qp == 1:
                                    bu = iu + 5.0 / 6.0
                                    bv = iv + 1.0 / 3.0
                                else:
                                    bu = iu + 5.0 / 6.0
                                    bv = iv + 5.0 / 6.0
                            u_ = bu / m
                            v_ = bv / m
                            w_ = 1.0 - u_ - v_
                            na = w_ * (2.0 * w_ - 1.0)
                            nb = u_ * (2.0 * u_ - 1.0)
                            nc = v_ * (2.0 * v_ - 1.0)
                            nab = 4.0 * w_ * u_
                            nbc = 4.0 * u_ * v_
                            nca = 4.0 * v_ * w_
                            # d/du and d/dv of the shape functions (w = 1 - u - v)
                            da_u = -(4.0 * w_ - 1.0)
                            db_u = 4.0 * u_ - 1.0
                            dab_u = 4.0 * (w_ - u_)
                            dbc_u = 4.0 * v_
                            dca_u = -4.0 * v_
                            dc_v = 4.0 * v_ - 1.0
                            dab_v = -4.0 * u_
                            dbc_v = 4.0 * u_
                            dca_v = 4.0 * (w_ - v_)
                            y = np.empty(3)
                            tu = np.empty(3)
                            tv = np.empty(3)
                            for k in range(3):
                                y[k] = (na * points[a, k] + nb * points[b, k] + nc * points[c, k]
                                        + nab * mab[k] + nbc * mbc[k] + nca * mca[k])
                                tu[k] = (da_u * points[a, k] + db_u * points[b, k]
                                         + dab_u * mab[k] + dbc_u * mbc[k] + dca_u * mca[k])
                                tv[k] = (da_u * points[a, k] + dc_v * points[c, k]
                                         + dab_v * mab[k] + dbc_v * mbc[k] + dca_v * mca[k])
                            j0 = tu[1] * tv[2] - tu[2] * tv[1]
                            j1 = tu[2] * tv[0] - tu[0] * tv[2]
                            j2 = tu[0] * tv[1] - tu[1] * tv[0]
                            jac = math.sqrt(j0 * j0 + j1 * j1 + j2 * j2)
                            wq = ws * jac
                            g0 = wq * (w_ * ga[0] + u_ * gb[0] + v_ * gc[0])
                            g1 = wq * (w_ * ga[1] + u_ * gb[1] + v_ * gc[1])
                            g2 = wq * (w_ * ga[2] + u_ * gb[2] + v_ * gc[2])
                            _blake_image_apply(xi0, xi1, xi2, y[0], y[1], y[2], g0, g1, g2, acc)
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


@jit
def blake_single_layer_normal(points, normals, weights, q):
    r"""Free + image single layer of a normal traction in one pass (the model's hot path).

    Same sums as :func:`stokeslet_normal` + :func:`blake_image_normal` with
    ``q_ref = q[nearest_to_image(points)]``: for each target the nearest node to its
    image point is found first, then one loop over the sources accumulates both parts,
    sharing the loads.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        kbest = _nearest_to_image_of(points, i)
        qi = q[i]
        ci = q[kbest]
        acc = np.zeros(3)
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            n2 = normals[j, 2]
            if j != i:
                r0 = xi0 - points[j, 0]
                r1 = xi1 - points[j, 1]
                r2 = xi2 - points[j, 2]
                ir = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
                c = (q[j] - qi) * weights[j] * ir
                rn = (r0 * n0 + r1 * n1 + r2 * n2) * ir * ir
                s0 += c * (n0 + r0 * rn)
                s1 += c * (n1 + r1 * rn)
                s2 += c * (n2 + r2 * rn)
            c2 = (q[j] - ci) * weights[j]
            _blake_image_apply(xi0, xi1, xi2, points[j, 0], points[j, 1], points[j, 2],
                               c2 * n0, c2 * n1, c2 * n2, acc)
        out[i, 0] = (s0 + acc[0]) * INV_4PI
        out[i, 1] = (s1 + acc[1]) * INV_4PI
        out[i, 2] = (s2 + acc[2]) * INV_4PI
    return out


# ----------------------------------------------------------------------------- Blake stresslet
@jit
def _image_grad_contract(a0, a1, a2, b0, b1, b2, R0, R1, R2, h, iR2, iR3, iR5, iR7, out):
    r"""Add :math:`C_j(a, b) = \sum_{ik} a_i b_k\, \partial_{k} G^{img}_{ij}` to ``out``.

    ``G^img_ij(y, x)`` is the image part of Blake's tensor seen from the field point
    ``y`` for a point force at ``x`` (height ``h``), written with ``R = y - x^*``
    (Blake 1971, as in :mod:`vesiclekit.axi.kernels`):

    .. math::

        G^{img}_{ij} = -\Big(\frac{\delta_{ij}}{R} + \frac{R_iR_j}{R^3}\Big)
            + 2h\,m_j\Big[h\Big(\frac{\delta_{ij}}{R^3} - \frac{3R_iR_j}{R^5}\Big)
            + \frac{\delta_{i3}R_j - \delta_{ij}R_3 - R_i\delta_{3j}}{R^3}
            + \frac{3R_iR_3R_j}{R^5}\Big],\qquad m = (1, 1, -1),

    differentiated analytically in ``y`` (``h`` fixed).
    """
    aR = a0 * R0 + a1 * R1 + a2 * R2
    bR = b0 * R0 + b1 * R1 + b2 * R2
    ab = a0 * b0 + a1 * b1 + a2 * b2
    Rv = (R0, R1, R2)
    av = (a0, a1, a2)
    bv = (b0, b1, b2)
    for j in range(3):
        Rj = Rv[j]
        aj = av[j]
        bj = bv[j]
        d3j = 1.0 if j == 2 else 0.0
        mj = -1.0 if j == 2 else 1.0
        # -S(R): derivative of -(delta_ij/R + R_i R_j/R^3)
        g = aj * bR * iR3 - (ab * Rj + aR * bj) * iR3 + 3.0 * aR * bR * Rj * iR5
        # h PD(R)
        B = h * (-3.0 * aj * bR * iR5 - 3.0 * (ab * Rj + aR * bj) * iR5
                 + 15.0 * aR * bR * Rj * iR7)
        # delta_i3 R_j / R^3
        B += a2 * (bj * iR3 - 3.0 * Rj * bR * iR5)
        # -(delta_ij R_3 + R_i delta_3j) / R^3
        B -= (aj * b2 + ab * d3j) * iR3 - 3.0 * (aj * R2 + aR * d3j) * bR * iR5
        # 3 R_i R_3 R_j / R^5
        B += 3.0 * ((ab * R2 * Rj + aR * b2 * Rj + aR * R2 * bj) * iR5
                    - 5.0 * aR * R2 * bR * Rj * iR7)
        out[j] += g + 2.0 * h * mj * B


@jit
def _blake_image_stresslet_generic(x0, x1, x2, y0, y1, y2, u0, u1, u2, n0, n1, n2, out):
    r"""Add :math:`u_i\,T^{img}_{ijk}(y, x)\,n_k` (a vector in ``j``) to ``out``, term by term
    (the derivation; the hot path uses the simplified :func:`_blake_image_stresslet_apply`).

    :math:`T_{ijk} = -\delta_{ik}P_j + \partial_kG_{ij} + \partial_iG_{kj}` is the
    stress at the field point ``y`` of a unit point force ``e_j`` at the target ``x``
    (unit normalisation: stress = T g / (8 pi)), image part only, with the image
    pressure :math:`P_j = -2R_j/R^3 - 4h\,m_j(\delta_{3j}/R^3 - 3R_3R_j/R^5)`,
    ``R = y - x^*``, ``h = x_3``.  Hence
    :math:`u\cdot T\cdot n = -(u\cdot n)P + C(u, n) + C(n, u)`
    (:func:`_image_grad_contract`).  Regular for ``x, y`` above the wall.
    """
    h = x2
    R0 = y0 - x0
    R1 = y1 - x1
    R2 = y2 + x2
    R2s = R0 * R0 + R1 * R1 + R2 * R2
    iR2 = 1.0 / R2s
    iR = math.sqrt(iR2)
    iR3 = iR * iR2
    iR5 = iR3 * iR2
    iR7 = iR5 * iR2
    un = u0 * n0 + u1 * n1 + u2 * n2
    # -(u.n) P_j
    P0 = -2.0 * R0 * iR3 - 4.0 * h * (-3.0 * R2 * R0 * iR5)
    P1 = -2.0 * R1 * iR3 - 4.0 * h * (-3.0 * R2 * R1 * iR5)
    P2 = -2.0 * R2 * iR3 + 4.0 * h * (iR3 - 3.0 * R2 * R2 * iR5)
    out[0] -= un * P0
    out[1] -= un * P1
    out[2] -= un * P2
    _image_grad_contract(u0, u1, u2, n0, n1, n2, R0, R1, R2, h, iR2, iR3, iR5, iR7, out)
    _image_grad_contract(n0, n1, n2, u0, u1, u2, R0, R1, R2, h, iR2, iR3, iR5, iR7, out)


@jit
def _blake_image_stresslet_apply(x0, x1, x2, y0, y1, y2, u0, u1, u2, n0, n1, n2, out):
    r"""Add :math:`u_i\,T^{img}_{ijk}(y, x)\,n_k` to ``out``, simplified form.

    Summing the terms of :func:`_blake_image_stresslet_generic` (the 1/R^3 terms and
    those in :math:`u_3 n\cdot R + n_3 u\cdot R` cancel), with ``R = y - x^*``,
    ``h = x_3``, :math:`p = (u\cdot R)(n\cdot R)`,
    :math:`Q = u\,(n\cdot R) + n\,(u\cdot R)`, :math:`m = (1, 1, -1)`:

    .. math::

        u\cdot T^{img}\cdot n = \frac{6pR}{R^5}
            + 2h\,m\circ\Big[\frac{6y_3\,(Q + (u\cdot n)R)}{R^5}
                              - \frac{30\,y_3\,p\,R}{R^7}
                              - \frac{6\,(u\cdot n)\,R_3 R}{R^5}\Big]
            - \frac{12\,h\,p}{R^5}\,e_3 ,

    (the first term is minus the free stresslet of the image point; ``m o`` multiplies
    componentwise).  The tests check it against the generic form.
    """
    h = x2
    R0 = y0 - x0
    R1 = y1 - x1
    R2 = y2 + x2
    R2s = R0 * R0 + R1 * R1 + R2 * R2
    iR2 = 1.0 / R2s
    iR5 = iR2 * iR2 * math.sqrt(iR2)
    iR7 = iR5 * iR2
    uR = u0 * R0 + u1 * R1 + u2 * R2
    nR = n0 * R0 + n1 * R1 + n2 * R2
    un = u0 * n0 + u1 * n1 + u2 * n2
    p = uR * nR
    a = 6.0 * p * iR5
    b = 2.0 * h * (6.0 * y2 * iR5)
    c = 2.0 * h * (un * (6.0 * y2 - 6.0 * R2) * iR5 - 30.0 * y2 * p * iR7)
    out[0] += a * R0 + b * (u0 * nR + n0 * uR) + c * R0
    out[1] += a * R1 + b * (u1 * nR + n1 * uR) + c * R1
    out[2] += (a * R2 - b * (u2 * nR + n2 * uR) - c * R2 - 12.0 * h * p * iR5)


@jit
def blake_image_stresslet(x, y, u, nrm):
    """``u . T^img(y, x) . n`` (3,) for one pair, for tests (see
    :func:`_blake_image_stresslet_apply`)."""
    out = np.zeros(3)
    _blake_image_stresslet_apply(x[0], x[1], x[2], y[0], y[1], y[2], u[0], u[1], u[2],
                                 nrm[0], nrm[1], nrm[2], out)
    return out


@jit
def blake_image_stresslet_generic(x, y, u, nrm):
    """The same from the term-by-term derivation (:func:`_blake_image_stresslet_generic`)."""
    out = np.zeros(3)
    _blake_image_stresslet_generic(x[0], x[1], x[2], y[0], y[1], y[2], u[0], u[1], u[2],
                                   nrm[0], nrm[1], nrm[2], out)
    return out


@jit
def blake_image_double_layer(points, normals, weights, u, u_ref):
    r"""Image part of the wall-bounded double layer, with a constant subtracted.

    .. math::

        D^{img}[u]_i = \frac{1}{4\pi}\sum_j (u_j - c_i)\cdot T^{img}(y_j, x_i)\cdot n_j\, w_j ,

    the Blake-image completion of :func:`stresslet_double_layer` (same
    normalisation: the full wall double layer is the free one plus this).  The image
    stress is regular inside the closed surface (its singularity lies below the wall)
    and divergence-free, so :math:`\int_S c\cdot T^{img}\cdot n\, dS = 0` for any
    constant ``c`` (indeed for any rigid-body motion); ``c_i = u_ref[i]`` (``u`` at
    the node nearest the image point of ``x_i``, where the integrand peaks) changes
    nothing in the continuum and reduces the quadrature error near the wall.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        acc = np.zeros(3)
        c0 = u_ref[i, 0]
        c1 = u_ref[i, 1]
        c2 = u_ref[i, 2]
        for j in range(n):
            w = weights[j]
            _blake_image_stresslet_apply(points[i, 0], points[i, 1], points[i, 2],
                                         points[j, 0], points[j, 1], points[j, 2],
                                         w * (u[j, 0] - c0), w * (u[j, 1] - c1),
                                         w * (u[j, 2] - c2),
                                         normals[j, 0], normals[j, 1], normals[j, 2], acc)
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


@jit
def blake_double_layer(points, normals, weights, u):
    r"""Free + image double layer of the wall-bounded Green's function in one pass.

    Same sums as :func:`stresslet_double_layer` +
    :func:`blake_image_double_layer` with ``u_ref = u[nearest_to_image(points)]``:
    per target the node nearest its image point is found first, then one loop over
    the sources accumulates both parts, sharing the loads.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        kbest = _nearest_to_image_of(points, i)
        ui0 = u[i, 0]
        ui1 = u[i, 1]
        ui2 = u[i, 2]
        c0 = u[kbest, 0]
        c1 = u[kbest, 1]
        c2 = u[kbest, 2]
        acc = np.zeros(3)
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            w = weights[j]
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            n2 = normals[j, 2]
            if j != i:
                r0 = xi0 - points[j, 0]
                r1 = xi1 - points[j, 1]
                r2 = xi2 - points[j, 2]
                r2s = r0 * r0 + r1 * r1 + r2 * r2
                ir2 = 1.0 / r2s
                ir5 = ir2 * ir2 / math.sqrt(r2s)
                ru = r0 * (u[j, 0] - ui0) + r1 * (u[j, 1] - ui1) + r2 * (u[j, 2] - ui2)
                rn = r0 * n0 + r1 * n1 + r2 * n2
                c = 6.0 * ru * rn * ir5 * w
                s0 += c * r0
                s1 += c * r1
                s2 += c * r2
            _blake_image_stresslet_apply(xi0, xi1, xi2, points[j, 0], points[j, 1],
                                         points[j, 2], w * (u[j, 0] - c0),
                                         w * (u[j, 1] - c1), w * (u[j, 2] - c2),
                                         n0, n1, n2, acc)
        out[i, 0] = (s0 + acc[0]) * INV_4PI - ui0
        out[i, 1] = (s1 + acc[1]) * INV_4PI - ui1
        out[i, 2] = (s2 + acc[2]) * INV_4PI - ui2
    return out
