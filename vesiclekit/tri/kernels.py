r"""Stokeslet, Blake-image and stresslet sums on triangulated surfaces (numba).

The point kernels come from :mod:`vesiclekit.greens` (each Green's function is
written there once); this module sums them over the nodes of a closed triangle
mesh, in the unit-:math:`g_0` normalisation (book/reference.md, "Conventions"):
for a traction ``f`` (force per area the membrane exerts on the fluid) the single
layer is

.. math::

    u(x_i) = \frac{1}{4\pi} \sum_j G(x_i, y_j)\cdot f_j\, w_j ,\qquad
    G = \frac{I}{r} + \frac{\mathbf r \mathbf r}{r^3}\;(+\ \text{Blake's images}),

the trapezoidal vertex rule with the 1/3-area weights ``w_j`` of
:func:`vesiclekit.tri.geometry.surface_geometry`.  The double layer is the one of
both solvers (book/reference.md, "Conventions"),

.. math::

    \mathcal D[u](x) = -\frac{1}{8\pi}\,\mathrm{PV}\!\int_S u(y)\cdot T(y, x)\cdot n(y)\, dS(y),
    \qquad \mathcal D[c] = \tfrac12 c \text{ on the surface},

:math:`T(y, x)` the stress at ``y`` of a point force at ``x``
(:func:`vesiclekit.greens.stresslet`, plus :func:`vesiclekit.greens.blake_image_stresslet`
with the wall).  The kernels are applied matrix-free (never stored), parallel over
the targets with ``prange``.

Singularities
-------------
* Normal tractions ``q n`` (everything the membrane produces): Zinchenko's
  subtraction.  Because :math:`\int_S n(y)\cdot G(x, y)\, dS(y) = 0` on a closed
  surface (free space and Blake alike: the kernel is solenoidal in ``y``), the
  integrand can be replaced by :math:`(q(y) - c)\, n(y)\cdot G`, which is bounded
  at ``y = x`` for ``c = q(x)``.  For the free part ``c = q(x_i)``; for the image
  part ``c`` is an argument of the kernel: ``q`` at the node nearest the image point
  :math:`x_i^*` (where the image integrand peaks), as in the authors' code, or on a
  refined mesh a Gaussian average of ``q`` around it (:func:`smooth_image_average`).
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

The model's hot path, the free + image single layer of a normal traction
(:func:`blake_single_layer_normal`), visits each node pair once
(:mod:`vesiclekit.tri.pair_kernels`).  The separate (unfused) image sums and the dense
Blake tensor, used by the tests, the exercises and the widgets, live in
:mod:`vesiclekit.tri.reference_kernels`.

No function here is compiled until it is called: a scene without a wall never
compiles the image kernels.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.greens import blake_image, stokeslet, stresslet
# (the one-pair wrapper of the same name is re-exported below from reference_kernels)
from vesiclekit.greens import blake_image_stresslet as _image_stresslet
from vesiclekit.tri.double_layer_kernels import wall_double_layer
from vesiclekit.tri.kernel_arrays import columns
from vesiclekit.tri.pair_kernels import pair_single_layer_normal

INV_4PI = 1.0 / (4.0 * math.pi)
INV_8PI = 1.0 / (8.0 * math.pi)

# kernel module (numba, > 600 lines): the mesh sums share their pair helpers, so one file

# 8-point Gauss-Legendre rule on [0, 1] for the angular variable of the Duffy map
_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)
DUFFY_T = 0.5 * (_GL_X + 1.0)
DUFFY_W = 0.5 * _GL_W


# ----------------------------------------------------------------------------- free space
@jit
def _ordered_row_sums(terms, out, i, scale):
    """``out[i, k] = scale * sum_j terms[k, j]``, each sum in the order of ``j``."""
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    for j in range(terms.shape[1]):
        s0 += terms[0, j]
        s1 += terms[1, j]
        s2 += terms[2, j]
    out[i, 0] = s0 * scale
    out[i, 1] = s1 * scale
    out[i, 2] = s2 * scale


@jit
def stokeslet_normal(points, normals, weights, q):
    r"""Free-space single layer of a normal traction with Zinchenko's subtraction.

    .. math::

        u_i = \frac{1}{4\pi}\sum_{j \ne i} (q_j - q_i)\, G(x_i - y_j)\cdot n_j\, w_j .

    The term ``j = i`` vanishes (its bounded integrand is multiplied by
    ``q_i - q_i``).  Returns an (N, 3) array.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    px, py, pz = columns(points)
    nx, ny, nz = columns(normals)
    for i in prange(n):
        xi0 = px[i]
        xi1 = py[i]
        xi2 = pz[i]
        qi = q[i]
        # terms without branch (own term at a shifted point, times q_i - q_i = 0), which
        # the compiler vectorises, then added in the plain loop's order
        terms = np.empty((3, n))
        for j in range(n):
            own = 1.0 if j == i else 0.0
            c = (q[j] - qi) * weights[j]
            u0, u1, u2 = stokeslet(xi0 - px[j], xi1 - py[j], xi2 - pz[j] + own,
                                   nx[j], ny[j], nz[j])
            terms[0, j] = c * u0
            terms[1, j] = c * u1
            terms[2, j] = c * u2
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            s0 += terms[0, j]
            s1 += terms[1, j]
            s2 += terms[2, j]
        out[i, 0] = s0 * INV_4PI
        out[i, 1] = s1 * INV_4PI
        out[i, 2] = s2 * INV_4PI
    return out


@jit
def stokeslet_vector(points, weights, f):
    r"""Free-space single layer of a vector traction, own node left out.

    .. math:: u_i = \frac{1}{4\pi}\sum_{j \ne i} G(x_i - y_j)\cdot f_j\, w_j .

    Add :func:`stokeslet_self_correction` for the triangles around node ``i``.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    px, py, pz = columns(points)
    fx, fy, fz = columns(f)
    for i in prange(n):
        # branch-free terms (the own one at a shifted point, times a zero weight), which
        # the compiler vectorises, then added in the plain loop's order
        terms = np.empty((3, n))
        for j in range(n):
            own = 1.0 if j == i else 0.0
            w = weights[j] * (1.0 - own)
            u0, u1, u2 = stokeslet(px[i] - px[j], py[i] - py[j], pz[i] - pz[j] + own,
                                   fx[j], fy[j], fz[j])
            terms[0, j] = w * u0
            terms[1, j] = w * u1
            terms[2, j] = w * u2
        _ordered_row_sums(terms, out, i, INV_4PI)
    return out


@jit
def stokeslet_self_correction(points, faces, vf_ptr, vf_idx, f, duffy_t, duffy_w):
    r"""Singular correction of the free single layer over the triangles at each node.

    For every triangle ``T = (i, j, k)`` touching node ``i`` the vertex-rule terms
    ``(A_T/3) G(x_i - x_j) . f_j`` (``j != i``) are replaced by the integral over the
    flat triangle with the linearly interpolated traction.  The Duffy map
    ``y = x_i + s (d_j + t (d_k - d_j))`` (``d = x - x_i``) has Jacobian
    ``2 A_T s`` and ``r = s |d(t)|``; the Stokeslet is homogeneous of degree -1, so the
    integrand :math:`2A_T\, G(d(t))\cdot f(s, t)` is smooth; it is linear in ``s``
    (integrated exactly) and Gauss-Legendre in ``t``.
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
                g0 = 0.5 * f[i, 0] + 0.5 * ((1.0 - t) * f[j, 0] + t * f[k, 0])
                g1 = 0.5 * f[i, 1] + 0.5 * ((1.0 - t) * f[j, 1] + t * f[k, 1])
                g2 = 0.5 * f[i, 2] + 0.5 * ((1.0 - t) * f[j, 2] + t * f[k, 2])
                u0, u1, u2 = stokeslet(dj[0] + t * (dk[0] - dj[0]), dj[1] + t * (dk[1] - dj[1]),
                                       dj[2] + t * (dk[2] - dj[2]), g0, g1, g2)
                c_ = 2.0 * area * duffy_w[m]
                acc[0] += c_ * u0
                acc[1] += c_ * u1
                acc[2] += c_ * u2
            # minus the vertex rule of this triangle (node i itself carries nothing)
            for v in (j, k):
                u0, u1, u2 = stokeslet(points[i, 0] - points[v, 0], points[i, 1] - points[v, 1],
                                       points[i, 2] - points[v, 2], f[v, 0], f[v, 1], f[v, 2])
                w = area / 3.0
                acc[0] -= w * u0
                acc[1] -= w * u1
                acc[2] -= w * u2
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


@jit
def stresslet_double_layer(points, normals, weights, u):
    r"""Free-space double layer :math:`\mathcal D[u]` with the constant-density subtraction.

    .. math::

        \mathcal D[u]_i = \frac{u_i}{2} - \frac{1}{8\pi}\sum_{j\ne i}
            (u_j - u_i)\cdot T(y_j - x_i)\cdot n_j\, w_j ,\qquad
        T(\hat x) = -\frac{6\,\hat x\hat x\hat x}{|\hat x|^5},

    i.e. :math:`-\frac{1}{8\pi}\mathrm{PV}\!\int u(y)\cdot T(y - x)\cdot n(y)\, dS`,
    using :math:`-\frac{1}{8\pi}\mathrm{PV}\!\int T\cdot n\, dS = \frac12 I` on the
    surface (checked in the tests).  The drop equation is
    :math:`u = \mathrm{SL}[f] + 2\tilde\kappa\,\mathcal D[u]`,
    :math:`\tilde\kappa = (\lambda-1)/(\lambda+1)`.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    px, py, pz = columns(points)
    nx, ny, nz = columns(normals)
    ux, uy, uz = columns(u)
    for i in prange(n):
        xi0 = px[i]
        xi1 = py[i]
        xi2 = pz[i]
        ui0 = ux[i]
        ui1 = uy[i]
        ui2 = uz[i]
        # as in stokeslet_normal: branch-free terms (own term times u_i - u_i = 0)
        terms = np.empty((3, n))
        for j in range(n):
            own = 1.0 if j == i else 0.0
            w = weights[j]
            t0, t1, t2 = stresslet(px[j] - xi0, py[j] - xi1, pz[j] - xi2 + own,
                                   ux[j] - ui0, uy[j] - ui1, uz[j] - ui2, nx[j], ny[j], nz[j])
            terms[0, j] = w * t0
            terms[1, j] = w * t1
            terms[2, j] = w * t2
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            s0 += terms[0, j]
            s1 += terms[1, j]
            s2 += terms[2, j]
        out[i, 0] = 0.5 * ui0 - s0 * INV_8PI
        out[i, 1] = 0.5 * ui1 - s1 * INV_8PI
        out[i, 2] = 0.5 * ui2 - s2 * INV_8PI
    return out


# ----------------------------------------------------------------------------- Blake images
@jit
def _add_blake_image(acc, x0, x1, x2, y0, y1, y2, g0, g1, g2):
    """Add the image velocity :func:`vesiclekit.greens.blake_image` (field ``x``, pole ``y``,
    force ``g``) to ``acc``."""
    u0, u1, u2 = blake_image(x0, x1, x2, y0, y1, y2, g0, g1, g2)
    acc[0] += u0
    acc[1] += u1
    acc[2] += u2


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
    r"""Index of the node nearest to each node's mirror image ``(x, y, -z)``: the result
    of :func:`_nearest_to_image_of` (the lowest index among equal distances), with the
    nodes scanned from the lowest up and the scan stopped where no higher node can be
    nearer (:math:`|x_j - \bar x_i| \ge z_j + z_i`)."""
    n = points.shape[0]
    order = np.argsort(points[:, 2], kind="mergesort")
    out = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        x0, x1, x2 = points[i, 0], points[i, 1], points[i, 2]
        best = 1e300
        kbest = n
        for m in range(n):
            j = order[m]
            h = points[j, 2] + x2
            if h > 0.0 and h * h > best:
                break
            d0 = points[j, 0] - x0
            d1 = points[j, 1] - x1
            dd = d0 * d0 + d1 * d1 + h * h
            if dd < best or (dd == best and j < kbest):
                best = dd
                kbest = j
        out[i] = kbest
    return out


@jit
def blake_image_vector(points, weights, f):
    r"""Image part of the Blake single layer of a vector traction (no subtraction).

    .. math:: u_i = \frac{1}{4\pi}\sum_j G^{img}(x_i, y_j)\cdot f_j\, w_j .
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    px, py, pz = columns(points)
    fx, fy, fz = columns(f)
    for i in prange(n):
        terms = np.empty((3, n))
        for j in range(n):
            w = weights[j]
            u0, u1, u2 = blake_image(px[i], py[i], pz[i], px[j], py[j], pz[j],
                                     w * fx[j], w * fy[j], w * fz[j])
            terms[0, j] = u0
            terms[1, j] = u1
            terms[2, j] = u2
        _ordered_row_sums(terms, out, i, INV_4PI)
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


# one numba loop over targets, near faces and sub-triangles: split, it would pass the
# per-face samples through arrays the hot loop now keeps in registers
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
            _add_blake_image(acc, xi0, xi1, xi2, points[a, 0], points[a, 1], points[a, 2],
                               wv * ga[0], wv * ga[1], wv * ga[2])
            _add_blake_image(acc, xi0, xi1, xi2, points[b, 0], points[b, 1], points[b, 2],
                               wv * gb[0], wv * gb[1], wv * gb[2])
            _add_blake_image(acc, xi0, xi1, xi2, points[c, 0], points[c, 1], points[c, 2],
                               wv * gc[0], wv * gc[1], wv * gc[2])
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
                            _add_blake_image(acc, xi0, xi1, xi2, y[0], y[1], y[2], g0, g1, g2)
        out[i, 0] = acc[0] * INV_4PI
        out[i, 1] = acc[1] * INV_4PI
        out[i, 2] = acc[2] * INV_4PI
    return out


def blake_single_layer_normal(points, normals, weights, q, q_ref=None):
    r"""Free + image single layer of a normal traction in one pass (the model's hot path).

    .. math::

        u_i = \frac{1}{4\pi}\sum_{j \ne i} (q_j - q_i)\, G(x_i - y_j)\cdot n_j\, w_j
            + \frac{1}{4\pi}\sum_j (q_j - c_i)\, G^{img}(x_i, y_j)\cdot n_j\, w_j ,

    with ``c = q_ref``, the constant subtracted from the image part at each target.  The
    image point of a node lies below the wall, outside the membrane, so any constant is
    exact in the continuum; the quadrature wants the value of ``q`` where the image
    integrand peaks.  ``None`` (the uniform mesh's choice): ``q`` at the node nearest
    each mirror point, :func:`nearest_to_image`.  The refined model passes the smooth
    Gaussian average :func:`smooth_image_average`, which does not jump as the membrane
    moves.  Same sums as :func:`stokeslet_normal` +
    :func:`~vesiclekit.tri.reference_kernels.blake_image_normal`, each node pair visited
    once (:func:`vesiclekit.tri.pair_kernels.pair_single_layer_normal`).
    """
    if q_ref is None:
        q_ref = q[nearest_to_image(points)]
    return pair_single_layer_normal(points, normals, weights, q,
                                    np.ascontiguousarray(q_ref, dtype=np.float64))


# ---------------------------------------------------------------- smooth image subtraction
#: Gaussian weights below exp(-CUTOFF) are left out of the smooth image average.
IMAGE_WEIGHT_CUTOFF = 30.0
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_INV_LN2 = 1.44269504088896338700e+00


@jit
def _image_weight_row(px, py, pz, weights, i, width2, row, bits):
    r"""Unnormalised weights of node ``i``'s smooth image average into ``row``:
    :math:`w_j e^{-s_j}`, :math:`s_j = (d_{ij}^2 - d_{i,min}^2)/\epsilon_i^2`, zero for
    :math:`s_j \ge` ``IMAGE_WEIGHT_CUTOFF`` (``bits``: an int64 work row).

    The exponential is written out, :math:`e^{-s} = 2^k e^r` with
    :math:`k = \mathrm{round}(-s/\ln 2)`, :math:`|r| \le \ln 2/2` and the Taylor series of
    :math:`e^r` to degree 13 (within one unit in the last place of libm's), and
    :math:`2^k` put together from its exponent bits: libm's ``exp`` is a call the
    compiler cannot vectorise, and this loop is most of the average's cost.
    """
    n = px.shape[0]
    x0 = px[i]
    x1 = py[i]
    x2 = -pz[i]
    for j in range(n):
        d0 = px[j] - x0
        d1 = py[j] - x1
        d2 = pz[j] - x2
        row[j] = d0 * d0 + d1 * d1 + d2 * d2
    dmin = 1e300
    for j in range(n):
        dmin = min(dmin, row[j])
    eps2 = 0.25 * dmin + width2
    for j in range(n):
        s = (row[j] - dmin) / eps2
        x = -min(s, IMAGE_WEIGHT_CUTOFF)
        k = math.floor(x * _INV_LN2 + 0.5)
        r = (x - k * _LN2_HI) - k * _LN2_LO
        e = 1.0 / 6227020800.0
        e = e * r + 1.0 / 479001600.0
        e = e * r + 1.0 / 39916800.0
        e = e * r + 1.0 / 3628800.0
        e = e * r + 1.0 / 362880.0
        e = e * r + 1.0 / 40320.0
        e = e * r + 1.0 / 5040.0
        e = e * r + 1.0 / 720.0
        e = e * r + 1.0 / 120.0
        e = e * r + 1.0 / 24.0
        e = e * r + 1.0 / 6.0
        e = e * r + 0.5
        e = e * r + 1.0
        e = e * r + 1.0
        bits[j] = (np.int64(k) + 1023) << 52          # the float 2^k
        row[j] = weights[j] * e if s < IMAGE_WEIGHT_CUTOFF else 0.0
    scale = bits.view(np.float64)
    for j in range(n):
        row[j] *= scale[j]


@jit
def smooth_image_average(points, weights, q, width2):
    r"""The subtraction constant of the image part, smooth in the node positions:
    :math:`c_i = \sum_j \phi_{ij} q_j/\sum_j\phi_{ij}`,
    :math:`\phi_{ij} = w_j\exp(-(d_{ij}^2 - d_{i,min}^2)/\epsilon_i^2)`, with
    :math:`d_{ij}` the distance of node ``j`` from node ``i``'s mirror image and
    :math:`\epsilon_i^2 = d_{i,min}^2/4 + ` ``width2`` (the ``q_ref`` of
    :func:`blake_single_layer_normal` on a refined mesh; weights below
    ``exp(-IMAGE_WEIGHT_CUTOFF)`` left out, :func:`_image_weight_row`)."""
    n = points.shape[0]
    px, py, pz = columns(points)
    out = np.zeros(n)
    for i in prange(n):
        row = np.empty(n)
        bits = np.empty(n, dtype=np.int64)
        _image_weight_row(px, py, pz, weights, i, width2, row, bits)
        # four running sums, not one: the chain of dependent additions was the bound
        t0 = 0.0
        t1 = 0.0
        t2 = 0.0
        t3 = 0.0
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        a3 = 0.0
        m4 = n - n % 4
        for j in range(0, m4, 4):
            t0 += row[j]
            t1 += row[j + 1]
            t2 += row[j + 2]
            t3 += row[j + 3]
            a0 += row[j] * q[j]
            a1 += row[j + 1] * q[j + 1]
            a2 += row[j + 2] * q[j + 2]
            a3 += row[j + 3] * q[j + 3]
        for j in range(m4, n):
            t0 += row[j]
            a0 += row[j] * q[j]
        out[i] = ((a0 + a1) + (a2 + a3)) / ((t0 + t1) + (t2 + t3))
    return out


# ----------------------------------------------------------------------------- Blake double layer
def blake_double_layer(points, normals, weights, u, nearest=None):
    r"""Double layer of the wall-bounded Green's function, free + image in one pass.

    .. math::

        \mathcal D[u]_i = \frac{u_i}{2} - \frac{1}{8\pi}\sum_{j} w_j\Big[
            (u_j - u_i)\cdot T(y_j - x_i)\cdot n_j\,[j \ne i]
            + (u_j - c_i)\cdot T^{img}(y_j, x_i)\cdot n_j\Big],

    the free part of :func:`stresslet_double_layer` plus the stress of Blake's image
    system (:func:`vesiclekit.greens.blake_image_stresslet`, the stress at the source
    ``y_j`` of a point force at the target ``x_i``).  The image stress is regular inside
    the closed surface (its singularity lies below the wall) and divergence-free, so
    :math:`\int_S c\cdot T^{img}\cdot n\, dS = 0` for any constant ``c`` (indeed for
    any rigid-body motion); ``c_i`` is ``u`` at the node nearest the image point of
    ``x_i`` (where the integrand peaks): it changes nothing in the continuum and
    reduces the quadrature error near the wall.  Same sums as
    :func:`stresslet_double_layer` +
    :func:`~vesiclekit.tri.reference_kernels.blake_image_double_layer`.  ``nearest``:
    the nearest image nodes, :func:`nearest_to_image` of ``points`` (formed here if
    None; a solver passes the geometry's, formed once).
    """
    if nearest is None:
        nearest = nearest_to_image(points)
    return wall_double_layer(points, normals, weights, u,
                             np.ascontiguousarray(nearest, dtype=np.int64))
