r"""Numba kernel of the passive mesh stabilisation: the normal equations solved by CG.

:func:`stabilizer_cg` solves

.. math:: (A^TA + \epsilon I)\,\tau = -A^T c,\qquad
          (A\tau)_e = a_e\cdot(T_i\tau_i - T_j\tau_j)\quad (e = ij),

(:class:`vesiclekit.tri.stabilize.PassiveStabilizer`: ``a_e = x_ij/|x_ij|^2``, ``T`` the
tangent bases, ``c_e`` the edge's rate from the normal motion) by Jacobi-preconditioned
conjugate gradients, matrix-free: each product is one pass over the edges.  It is the
iteration of :func:`scipy.sparse.linalg.cg` (same stopping rule,
:math:`|r| < \mathrm{rtol}\,|b|`), without the Python call per product.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit

__all__ = ["edge_rows", "stabilizer_cg"]


@jit
def _edge_rows(ai, aj, ii, jj, tau, out):
    """``out_e = (A tau)_e = ai_e . tau_i + aj_e . tau_j`` (``ai, aj``: (E, 2))."""
    for e in range(ii.shape[0]):
        i, j = ii[e], jj[e]
        out[e] = (ai[e, 0] * tau[2 * i] + ai[e, 1] * tau[2 * i + 1]
                  + aj[e, 0] * tau[2 * j] + aj[e, 1] * tau[2 * j + 1])


@jit
def _normal_product(ai, aj, ii, jj, eps, p, tmp, out):
    """``out = (A^T A + eps I) p``, ``tmp`` (E,) scratch."""
    _edge_rows(ai, aj, ii, jj, p, tmp)
    for k in range(out.shape[0]):
        out[k] = eps * p[k]
    for e in range(ii.shape[0]):
        i, j, s = ii[e], jj[e], tmp[e]
        out[2 * i] += ai[e, 0] * s
        out[2 * i + 1] += ai[e, 1] * s
        out[2 * j] += aj[e, 0] * s
        out[2 * j + 1] += aj[e, 1] * s


@jit
def stabilizer_cg(ai, aj, ii, jj, c, eps, x0, rtol, maxiter):
    r"""Solve :math:`(A^TA + \epsilon I)\tau = -A^Tc` from ``x0``; return
    ``(tau, iterations, |A tau + c|)``, ``iterations = -1`` when ``maxiter`` is reached.

    ``ai, aj`` (E, 2): the rows of ``A`` on the edge's two nodes; ``ii, jj`` (E,): the
    nodes; ``x0`` (2N,): the start."""
    n2 = x0.shape[0]
    ne = ii.shape[0]
    tmp = np.empty(ne)
    diag = np.full(n2, eps)
    b = np.zeros(n2)
    for e in range(ne):
        i, j = ii[e], jj[e]
        diag[2 * i] += ai[e, 0] ** 2
        diag[2 * i + 1] += ai[e, 1] ** 2
        diag[2 * j] += aj[e, 0] ** 2
        diag[2 * j + 1] += aj[e, 1] ** 2
        b[2 * i] -= ai[e, 0] * c[e]
        b[2 * i + 1] -= ai[e, 1] * c[e]
        b[2 * j] -= aj[e, 0] * c[e]
        b[2 * j + 1] -= aj[e, 1] * c[e]
    x = x0.copy()
    bnrm = math.sqrt(np.dot(b, b))
    done = -1
    if bnrm == 0.0:
        x[:] = 0.0
        done = 0
    else:
        tol = rtol * bnrm
        r = np.empty(n2)
        q = np.empty(n2)
        p = np.empty(n2)
        _normal_product(ai, aj, ii, jj, eps, x, tmp, q)
        for k in range(n2):
            r[k] = b[k] - q[k]
        rho_prev = 0.0
        for it in range(maxiter):
            if math.sqrt(np.dot(r, r)) < tol:
                done = it
                break
            z = r / diag
            rho = np.dot(r, z)
            if it > 0:
                beta = rho / rho_prev
                for k in range(n2):
                    p[k] = z[k] + beta * p[k]
            else:
                p[:] = z
            _normal_product(ai, aj, ii, jj, eps, p, tmp, q)
            alpha = rho / np.dot(p, q)
            for k in range(n2):
                x[k] += alpha * p[k]
                r[k] -= alpha * q[k]
            rho_prev = rho
    _edge_rows(ai, aj, ii, jj, x, tmp)
    res = 0.0
    for e in range(ne):
        res += (tmp[e] + c[e]) ** 2
    return x, done, math.sqrt(res)


@jit
def edge_rows(points, tangents, vn, ii, jj):
    r"""The rows of :math:`A` and the rates ``c`` of the edges, one pass over the edges.

    For edge ``e = ij``, :math:`a_e = x_{ij}/|x_{ij}|^2`, the row on node ``i`` is
    :math:`a_e\cdot T_i` and on ``j`` :math:`-a_e\cdot T_j` (``tangents`` (N, 2, 3)), and
    :math:`c_e = a_e\cdot(v_i - v_j)` with ``vn`` (N, 3) the nodes' normal velocities.
    Returns ``(ai (E, 2), aj (E, 2), c (E,))``."""
    ne = ii.shape[0]
    ai = np.empty((ne, 2))
    aj = np.empty((ne, 2))
    c = np.empty(ne)
    for e in range(ne):
        i, j = ii[e], jj[e]
        d0 = points[i, 0] - points[j, 0]
        d1 = points[i, 1] - points[j, 1]
        d2 = points[i, 2] - points[j, 2]
        l2 = d0 * d0 + d1 * d1 + d2 * d2
        a0, a1, a2 = d0 / l2, d1 / l2, d2 / l2
        c[e] = a0 * (vn[i, 0] - vn[j, 0]) + a1 * (vn[i, 1] - vn[j, 1]) + a2 * (vn[i, 2] - vn[j, 2])
        for k in range(2):
            ai[e, k] = a0 * tangents[i, k, 0] + a1 * tangents[i, k, 1] + a2 * tangents[i, k, 2]
            aj[e, k] = -(a0 * tangents[j, k, 0] + a1 * tangents[j, k, 1]
                         + a2 * tangents[j, k, 2])
    return ai, aj, c
