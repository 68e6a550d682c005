r"""Numba kernels of the remeshing during a run: the smooth surface's projection and the
graded sizing.

:func:`quadric_points` evaluates the quadrics of :class:`vesiclekit.tri.surfaces.MeshSurface`
at points whose three nearest nodes are known: node :math:`k`'s quadric in its tangent
frame :math:`(\mathbf t_1, \mathbf t_2, \mathbf n)`,

.. math:: \zeta_k(u, v) = d_1u + d_2v + \tfrac12(a u^2 + 2b uv + c v^2),

puts :math:`\mathbf p` at :math:`\mathbf x_k + u\mathbf t_1 + v\mathbf t_2 + \zeta_k\mathbf n`
with the normal :math:`\mathbf n - \zeta_{k,u}\mathbf t_1 - \zeta_{k,v}\mathbf t_2`
(normalised); the three results are averaged with the weights :math:`1/d_k^2`.  The
remesher calls it for one point at a time (a split's midpoint, a collapse's new faces),
where numpy's per-call cost was most of the remeshing.

:func:`graded_sizing` is :class:`vesiclekit.tri.sizing.ShapeSizing`'s grading,
:math:`h_i \leftarrow \min(h_i,\ \min_f (h_f + \gamma|\mathbf x_i - \mathbf x_f|))` over
the fine nodes :math:`f`, without the chunked N x F distance matrix.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit

__all__ = ["quadric_points", "graded_sizing"]


@jit
def _quadric_points(p, near, dist, x, t1, t2, n, coef, q_out, n_out):
    for i in range(p.shape[0]):
        # weights 1/d^2, or the node itself when p is one (distance below 1e-14)
        exact = False
        for k in range(near.shape[1]):
            if dist[i, k] < 1e-14:
                exact = True
        wsum = 0.0
        w = np.empty(near.shape[1])
        for k in range(near.shape[1]):
            if exact:
                w[k] = 1.0 if dist[i, k] < 1e-14 else 0.0
            else:
                w[k] = 1.0 / max(dist[i, k] * dist[i, k], 1e-300)
            wsum += w[k]
        qx = qy = qz = 0.0
        nx = ny = nz = 0.0
        for k in range(near.shape[1]):
            j = near[i, k]
            dx, dy, dz = p[i, 0] - x[j, 0], p[i, 1] - x[j, 1], p[i, 2] - x[j, 2]
            u = dx * t1[j, 0] + dy * t1[j, 1] + dz * t1[j, 2]
            v = dx * t2[j, 0] + dy * t2[j, 1] + dz * t2[j, 2]
            c0, c1, c2, c3, c4 = coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3], coef[j, 4]
            z = c0 * u + c1 * v + 0.5 * c2 * u * u + c3 * u * v + 0.5 * c4 * v * v
            zu = c0 + c2 * u + c3 * v
            zv = c1 + c3 * u + c4 * v
            wk = w[k] / wsum
            # the point on quadric k and its normal
            ax = x[j, 0] + u * t1[j, 0] + v * t2[j, 0] + z * n[j, 0]
            ay = x[j, 1] + u * t1[j, 1] + v * t2[j, 1] + z * n[j, 1]
            az = x[j, 2] + u * t1[j, 2] + v * t2[j, 2] + z * n[j, 2]
            mx = n[j, 0] - zu * t1[j, 0] - zv * t2[j, 0]
            my = n[j, 1] - zu * t1[j, 1] - zv * t2[j, 1]
            mz = n[j, 2] - zu * t1[j, 2] - zv * t2[j, 2]
            m = math.sqrt(mx * mx + my * my + mz * mz)
            qx += wk * ax
            qy += wk * ay
            qz += wk * az
            nx += wk * mx / m
            ny += wk * my / m
            nz += wk * mz / m
        q_out[i, 0], q_out[i, 1], q_out[i, 2] = qx, qy, qz
        s = math.sqrt(nx * nx + ny * ny + nz * nz)
        n_out[i, 0], n_out[i, 1], n_out[i, 2] = nx / s, ny / s, nz / s


def quadric_points(p, near, dist, x, t1, t2, n, coef):
    """Points ``p`` (M, 3) put on the weighted quadrics of their nearest nodes ``near``
    (M, K) at distances ``dist`` (M, K), and the surface's unit normals there.

    Parameters
    ----------
    x, t1, t2, n : arrays (N, 3)
        The nodes and their tangent frames.
    coef : array (N, 5)
        The quadrics' coefficients :math:`(d_1, d_2, a, b, c)`.

    Returns
    -------
    q, normals : arrays (M, 3)
    """
    p = np.ascontiguousarray(p, dtype=float)
    q = np.empty_like(p)
    nn = np.empty_like(p)
    _quadric_points(p, np.ascontiguousarray(near, dtype=np.int64),
                    np.ascontiguousarray(dist, dtype=float), x, t1, t2, n, coef, q, nn)
    return q, nn


@jit
def _graded_sizing(x, h0, fine, grading, h):
    for i in range(x.shape[0]):
        best = h0[i]
        for a in range(fine.shape[0]):
            f = fine[a]
            dx, dy, dz = x[i, 0] - x[f, 0], x[i, 1] - x[f, 1], x[i, 2] - x[f, 2]
            c = h0[f] + grading * math.sqrt(dx * dx + dy * dy + dz * dz)
            if c < best:
                best = c
        h[i] = best


def graded_sizing(x, h, grading, max_edge):
    r"""The targets ``h`` (N,) at nodes ``x`` (N, 3) limited so that none grows faster than
    ``grading`` per unit distance from a finer one: :math:`h_i \leftarrow \min_j(h_j +
    \gamma|\mathbf x_i - \mathbf x_j|)` over the nodes below ``max_edge`` (a node at
    the largest target cannot lower another)."""
    x = np.ascontiguousarray(x, dtype=float)
    h = np.ascontiguousarray(h, dtype=float)
    fine = np.flatnonzero(h < max_edge).astype(np.int64)
    out = np.empty_like(h)
    _graded_sizing(x, h, fine, float(grading), out)
    return out
