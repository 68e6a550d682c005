r"""Numba kernels of the traction's quadrature corrections and of the passive stabiliser.

Each is one pass over small arrays (a few dozen faces near the wall, the 642 nodes of
a level-3 icosphere), where a chain of numpy calls costs more in set-up than in
arithmetic.  The formulas are those of the calling functions:

- :func:`patch_samples` -- the curved 6-node patches of
  :func:`vesiclekit.tri.film_quadrature.curved_patch_samples`;
- :func:`curved_cell_areas` -- the curved cell areas of the gravity correction
  (:func:`vesiclekit.tri.traction_corrections.weight_consistent_gravity`), its tangents
  written as linear functions of the reference coordinates;
- :func:`near_wall_faces` -- the triangles :func:`vesiclekit.tri.film_quadrature.cell_averaged`
  sub-samples;
- :func:`hat_shares` -- the hat-weighted sums :math:`\sum_T\sum_s \phi_i(y_s)\,q_s w_s`
  of :func:`vesiclekit.tri.film_quadrature.cell_averaged`;
- :func:`net_force_removed` -- :func:`vesiclekit.tri.traction_corrections.remove_net_force`;
- :func:`tangent_frames` and :func:`tangent_combine` -- the tangent bases and the field
  :math:`V_i = T_i\tau_i` of :mod:`vesiclekit.tri.stabilize`.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit


@jit
def _patch_nodes(points, normals, faces, f, X):
    r"""The six nodes ``X`` (6, 3) of face ``f``'s curved patch: its corners, then the
    midpoints of the edges ab, bc, ca lifted by the sagitta
    :math:`(n_a - n_b)\cdot(x_a - x_b)/8` along the edge's mean normal."""
    for k in range(3):
        for d in range(3):
            X[k, d] = points[faces[f, k], d]
    for k in range(3):
        i, j = faces[f, k], faces[f, (k + 1) % 3]
        m0 = normals[i, 0] + normals[j, 0]
        m1 = normals[i, 1] + normals[j, 1]
        m2 = normals[i, 2] + normals[j, 2]
        mn = math.sqrt(m0 * m0 + m1 * m1 + m2 * m2)
        sag = ((normals[i, 0] - normals[j, 0]) * (points[i, 0] - points[j, 0])
               + (normals[i, 1] - normals[j, 1]) * (points[i, 1] - points[j, 1])
               + (normals[i, 2] - normals[j, 2]) * (points[i, 2] - points[j, 2])) / 8.0
        X[3 + k, 0] = 0.5 * (points[i, 0] + points[j, 0]) + sag * (m0 / mn)
        X[3 + k, 1] = 0.5 * (points[i, 1] + points[j, 1]) + sag * (m1 / mn)
        X[3 + k, 2] = 0.5 * (points[i, 2] + points[j, 2]) + sag * (m2 / mn)


@jit
def patch_samples(points, normals, faces, u, v):
    r"""Positions ``y`` (T, S, 3), unit outward normals ``n`` (T, S, 3) and area elements
    ``jac`` (T, S) of the curved patches of ``faces`` at the reference points ``(u, v)``.

    The patch is :math:`x(u, v) = \sum_k N_k(u, v) X_k`, the quadratic shape functions
    :math:`N_k` of the corners and of the edges' lifted midpoints (chord midpoint plus
    the sagitta :math:`(n_a - n_b)\cdot(x_a - x_b)/8` along the mean normal);
    :math:`\mathbf n = \pm x_u\times x_v/|x_u\times x_v|`, the sign that of the corners'
    mean normal, and ``jac`` :math:`= |x_u\times x_v|`.
    """
    nf = faces.shape[0]
    ns = u.shape[0]
    y = np.empty((nf, ns, 3))
    n = np.empty((nf, ns, 3))
    jac = np.empty((nf, ns))
    X = np.empty((6, 3))
    mean_n = np.empty(3)
    for f in range(nf):
        _patch_nodes(points, normals, faces, f, X)
        for d in range(3):
            mean_n[d] = (normals[faces[f, 0], d] + normals[faces[f, 1], d]
                         + normals[faces[f, 2], d])
        for s in range(ns):
            uu, vv = u[s], v[s]
            t = 1.0 - uu - vv
            # shape functions and their derivatives (corners a, b, c; ab, bc, ca)
            s0, s1, s2 = t * (2 * t - 1), uu * (2 * uu - 1), vv * (2 * vv - 1)
            s3, s4, s5 = 4 * t * uu, 4 * uu * vv, 4 * vv * t
            nu0, nu1, nu2 = -(4 * t - 1), 4 * uu - 1, 0.0
            nu3, nu4, nu5 = 4 * (t - uu), 4 * vv, -4 * vv
            nv0, nv1, nv2 = -(4 * t - 1), 0.0, 4 * vv - 1
            nv3, nv4, nv5 = -4 * uu, 4 * uu, 4 * (t - vv)
            tu0 = tu1 = tu2 = 0.0
            tv0 = tv1 = tv2 = 0.0
            for d in range(3):
                y[f, s, d] = (s0 * X[0, d] + s1 * X[1, d] + s2 * X[2, d] + s3 * X[3, d]
                              + s4 * X[4, d] + s5 * X[5, d])
                a = (nu0 * X[0, d] + nu1 * X[1, d] + nu2 * X[2, d] + nu3 * X[3, d]
                     + nu4 * X[4, d] + nu5 * X[5, d])
                b = (nv0 * X[0, d] + nv1 * X[1, d] + nv2 * X[2, d] + nv3 * X[3, d]
                     + nv4 * X[4, d] + nv5 * X[5, d])
                if d == 0:
                    tu0, tv0 = a, b
                elif d == 1:
                    tu1, tv1 = a, b
                else:
                    tu2, tv2 = a, b
            c0 = tu1 * tv2 - tu2 * tv1
            c1 = tu2 * tv0 - tu0 * tv2
            c2 = tu0 * tv1 - tu1 * tv0
            J = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
            # faces are oriented outward; guard against a mesh that is not
            sign = 1.0 / J
            if c0 * mean_n[0] + c1 * mean_n[1] + c2 * mean_n[2] < 0:
                sign = -sign
            n[f, s, 0] = c0 * sign
            n[f, s, 1] = c1 * sign
            n[f, s, 2] = c2 * sign
            jac[f, s] = J
    return y, n, jac


@jit
def curved_cell_areas(points, normals, faces, u, v, ws):
    r"""Areas :math:`w'_i = \int_S\phi_i\,dS` of the nodes' shares of the curved 6-node
    patches of ``faces`` (:func:`vesiclekit.tri.film_quadrature.curved_cell_areas`), one
    pass over the faces.

    The patch is quadratic, so its tangents are linear in the reference coordinates:
    with the corners :math:`X_0, X_1, X_2` and the lifted midpoints :math:`X_3, X_4, X_5`
    of the edges 01, 12, 20,

    .. math::
        x_u &= (4X_3 - 3X_0 - X_1) + 4u\,(X_0 + X_1 - 2X_3) + 4v\,(X_0 - X_3 + X_4 - X_5),\\
        x_v &= (4X_5 - 3X_0 - X_2) + 4u\,(X_0 - X_3 + X_4 - X_5) + 4v\,(X_0 + X_2 - 2X_5),

    and the area element :math:`|x_u\times x_v|` at the samples ``(u, v)`` (weights
    ``ws``) is shared among the corners by the hats :math:`(1 - u - v, u, v)`.
    """
    out = np.zeros(points.shape[0])
    X = np.empty((6, 3))
    A = np.empty((3, 3))     # x_u = A[0] + u A[1] + v A[2]
    B = np.empty((3, 3))     # x_v = B[0] + u A[2] + v B[2]
    for f in range(faces.shape[0]):
        _patch_nodes(points, normals, faces, f, X)
        for d in range(3):
            A[0, d] = 4.0 * X[3, d] - 3.0 * X[0, d] - X[1, d]
            A[1, d] = 4.0 * (X[0, d] + X[1, d] - 2.0 * X[3, d])
            A[2, d] = 4.0 * (X[0, d] - X[3, d] + X[4, d] - X[5, d])
            B[0, d] = 4.0 * X[5, d] - 3.0 * X[0, d] - X[2, d]
            B[2, d] = 4.0 * (X[0, d] + X[2, d] - 2.0 * X[5, d])
        sa = 0.0
        sb = 0.0
        sc = 0.0
        for s in range(u.shape[0]):
            uu, vv = u[s], v[s]
            tu0 = A[0, 0] + uu * A[1, 0] + vv * A[2, 0]
            tu1 = A[0, 1] + uu * A[1, 1] + vv * A[2, 1]
            tu2 = A[0, 2] + uu * A[1, 2] + vv * A[2, 2]
            tv0 = B[0, 0] + uu * A[2, 0] + vv * B[2, 0]
            tv1 = B[0, 1] + uu * A[2, 1] + vv * B[2, 1]
            tv2 = B[0, 2] + uu * A[2, 2] + vv * B[2, 2]
            c0 = tu1 * tv2 - tu2 * tv1
            c1 = tu2 * tv0 - tu0 * tv2
            c2 = tu0 * tv1 - tu1 * tv0
            jw = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) * ws[s]
            sa += jw * (1.0 - uu - vv)
            sb += jw * uu
            sc += jw * vv
        out[faces[f, 0]] += sa
        out[faces[f, 1]] += sb
        out[faces[f, 2]] += sc
    return out


@jit
def near_wall_faces(z, faces, reach):
    r"""The faces to sub-sample and the nodes whose value they replace: ``touched`` (N,)
    marks every corner of a face whose lowest corner is below ``reach``; the returned
    indices (in order) are the faces with a touched corner (all the faces around a
    touched node, whose integrals make its cell average)."""
    nf = faces.shape[0]
    touched = np.zeros(z.shape[0], dtype=np.bool_)
    for f in range(nf):
        if min(z[faces[f, 0]], z[faces[f, 1]], z[faces[f, 2]]) < reach:
            touched[faces[f, 0]] = True
            touched[faces[f, 1]] = True
            touched[faces[f, 2]] = True
    sel = np.empty(nf, dtype=np.int64)
    count = 0
    for f in range(nf):
        if touched[faces[f, 0]] or touched[faces[f, 1]] or touched[faces[f, 2]]:
            sel[count] = f
            count += 1
    return sel[:count], touched


@jit
def hat_shares(faces, qw, hats, n_nodes):
    r"""Each node's :math:`\sum_{T\ni i}\sum_s \phi_i(y_{Ts})\,(qw)_{Ts}`: the integrand
    times the weights ``qw`` (T, S), shared among the corners by ``hats`` (S, 3)."""
    out = np.zeros(n_nodes)
    for f in range(faces.shape[0]):
        for k in range(3):
            acc = 0.0
            for s in range(qw.shape[1]):
                acc += qw[f, s] * hats[s, k]
            out[faces[f, k]] += acc
    return out


@jit
def net_force_removed(q, normals, weights):
    r""":math:`q_i - \mathbf n_i\cdot\boldsymbol\lambda` with
    :math:`\sum_i w_i\mathbf n_i(\mathbf n_i - \bar{\mathbf n})^T\boldsymbol\lambda
    = \sum_i w_i (q_i - \bar q)\mathbf n_i` (the means weighted by ``weights``), solved
    by Gaussian elimination with partial pivoting."""
    N = q.shape[0]
    W = 0.0
    wq = 0.0
    wn = np.zeros(3)
    for i in range(N):
        W += weights[i]
        wq += weights[i] * q[i]
        for d in range(3):
            wn[d] += weights[i] * normals[i, d]
    qbar = wq / W
    A = np.zeros((3, 4))
    for i in range(N):
        wi = weights[i]
        r = wi * (q[i] - qbar)
        for a in range(3):
            na = wi * normals[i, a]
            A[a, 3] += r * normals[i, a]
            for b in range(3):
                A[a, b] += na * (normals[i, b] - wn[b] / W)
    for c in range(3):
        p = c
        for r in range(c + 1, 3):
            if abs(A[r, c]) > abs(A[p, c]):
                p = r
        if p != c:
            for k in range(4):
                A[c, k], A[p, k] = A[p, k], A[c, k]
        for r in range(c + 1, 3):
            m = A[r, c] / A[c, c]
            for k in range(c, 4):
                A[r, k] -= m * A[c, k]
    lam = np.zeros(3)
    for c in range(2, -1, -1):
        acc = A[c, 3]
        for k in range(c + 1, 3):
            acc -= A[c, k] * lam[k]
        lam[c] = acc / A[c, c]
    out = np.empty(N)
    for i in range(N):
        out[i] = q[i] - (normals[i, 0] * lam[0] + normals[i, 1] * lam[1]
                         + normals[i, 2] * lam[2])
    return out


@jit
def tangent_frames(normals):
    r"""Orthonormal tangents ``(N, 2, 3)``: :math:`t_1 = n\times e/|n\times e|`, ``e`` the
    coordinate axis least aligned with ``n`` (the first of equals), :math:`t_2 = n\times t_1`."""
    N = normals.shape[0]
    T = np.empty((N, 2, 3))
    for i in range(N):
        n0, n1, n2 = normals[i, 0], normals[i, 1], normals[i, 2]
        k = 0
        if abs(n1) < abs(n0):
            k = 1
        if abs(n2) < min(abs(n0), abs(n1)):
            k = 2
        # n x e_k
        if k == 0:
            a0, a1, a2 = 0.0, n2, -n1
        elif k == 1:
            a0, a1, a2 = -n2, 0.0, n0
        else:
            a0, a1, a2 = n1, -n0, 0.0
        L = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
        a0 /= L
        a1 /= L
        a2 /= L
        T[i, 0, 0], T[i, 0, 1], T[i, 0, 2] = a0, a1, a2
        T[i, 1, 0] = n1 * a2 - n2 * a1
        T[i, 1, 1] = n2 * a0 - n0 * a2
        T[i, 1, 2] = n0 * a1 - n1 * a0
    return T


@jit
def tangent_combine(tau, T):
    r""":math:`V_i = \tau_{2i}\,t_{1,i} + \tau_{2i+1}\,t_{2,i}`, (N, 3)."""
    N = T.shape[0]
    V = np.empty((N, 3))
    for i in range(N):
        for d in range(3):
            V[i, d] = tau[2 * i] * T[i, 0, d] + tau[2 * i + 1] * T[i, 1, d]
    return V


@jit
def gyration_size2(x):
    r""":math:`R_g^2 = \frac1N\sum_i|x_i - \bar x|^2`."""
    N = x.shape[0]
    c = np.zeros(3)
    for i in range(N):
        for d in range(3):
            c[d] += x[i, d]
    for d in range(3):
        c[d] /= N
    acc = 0.0
    for i in range(N):
        for d in range(3):
            e = x[i, d] - c[d]
            acc += e * e
    return acc / N
