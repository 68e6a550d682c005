r"""Kernel of the stiff 3D step's tangential block (numba): the frozen stabiliser map in one pass.

The passive stabiliser's tangential velocities respond linearly to normal node
velocities ``a`` (:meth:`vesiclekit.tri.stabilize.PassiveStabilizer.response`),

.. math:: \mathbf v_i = \sum_{k=1,2} \tau_{2i+k}\,\mathbf t_{i,k},\qquad
          M\tau = -G a ,\qquad M = A^TA + \epsilon I ,

with ``M`` sparse, symmetric positive definite (2N x 2N) and ``G = A^T C``.  Every stage
solve of the stiff integrator applies this map once, right after a Stokes evaluation has
swept the caches, so its cost is the memory its factors take.  ``M`` is factored without
pivoting in a symmetric ordering, :math:`P M P^T = L D L^T` (:func:`ldl_from_superlu`: SuperLU's
``L`` and the diagonal of its ``U = D L^T``); here the right-hand side, both triangular
sweeps over the one factor ``L`` and the contraction with the tangent bases are one pass,
which reads half the factor data of SuperLU's ``L``-and-``U`` solve.
"""
from __future__ import annotations

import numpy as np

from vesiclekit.config import POLICY, jit


def ldl_from_superlu(lu, M, rtol: float = 1e-9):
    r"""``(perm, ptr, idx, val, d)`` of :math:`P M P^T = L D L^T` from SuperLU's factorisation
    ``lu`` of the symmetric ``M``, done without pivoting in a symmetric ordering (then
    :math:`U = D L^T`), or None when it is not one: the row and column orders differ, or
    its solution of :math:`M\mathbf x = M\mathbf 1` differs from SuperLU's by more than
    ``rtol`` (relative to the largest entry).

    ``ptr, idx, val``: the strictly lower part of ``L`` by columns (CSC, unit diagonal
    left out); ``d`` the diagonal of ``U``; ``perm``: row ``k`` of ``M`` is row
    ``perm[k]`` of :math:`PMP^T`.  None as well without numba (``VESICLEKIT_NO_JIT``): the
    kernels' loops in plain Python are far slower than SuperLU's solve."""
    if not POLICY.enabled or not np.array_equal(lu.perm_r, lu.perm_c):
        return None
    L = lu.L.tocsc()
    d = lu.U.diagonal().copy()
    if not np.all(np.isfinite(d)) or np.any(d == 0.0):
        return None
    n = d.size
    col = np.repeat(np.arange(n), np.diff(L.indptr))
    lower = L.indices > col
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(col[lower], minlength=n), out=ptr[1:])
    factor = (np.ascontiguousarray(lu.perm_r, dtype=np.int64), ptr,
              L.indices[lower].astype(np.int64), np.ascontiguousarray(L.data[lower], dtype=float), d)
    b = M @ np.ones(n)
    z = np.empty(n)
    z[factor[0]] = b
    ldl_solve(*factor[1:], z)
    x = lu.solve(b)
    if not np.max(np.abs(z[factor[0]] - x)) <= rtol * np.max(np.abs(x)):
        return None
    return factor


@jit
def ldl_solve(l_ptr, l_idx, l_val, d, z):
    r""":math:`z \leftarrow (L D L^T)^{-1} z` in place (``L`` unit lower, its strict part
    by columns)."""
    n2 = d.shape[0]
    for j in range(n2):                       # L y = z (by columns)
        zj = z[j]
        for p in range(l_ptr[j], l_ptr[j + 1]):
            z[l_idx[p]] -= l_val[p] * zj
    for j in range(n2):                       # D
        z[j] /= d[j]
    for j in range(n2 - 1, -1, -1):           # L^T x = y (the same columns as rows)
        s = z[j]
        for p in range(l_ptr[j], l_ptr[j + 1]):
            s -= l_val[p] * z[l_idx[p]]
        z[j] = s


@jit
def tangential_response(g_ptr, g_idx, g_val, perm, l_ptr, l_idx, l_val, d, basis, a, out):
    r"""``out (N, 3)`` :math:`= \sum_k \tau_{2i+k}\,\mathbf t_{i,k}`,
    :math:`\tau = -M^{-1} G a`, with ``G`` by rows (CSR ``g_*``), ``M`` as
    :func:`ldl_from_superlu` gives it and ``basis`` (N, 2, 3) the tangent bases."""
    n2 = d.shape[0]
    z = np.empty(n2)
    for k in range(n2):                       # z = P (-G a)
        s = 0.0
        for p in range(g_ptr[k], g_ptr[k + 1]):
            s += g_val[p] * a[g_idx[p]]
        z[perm[k]] = -s
    ldl_solve(l_ptr, l_idx, l_val, d, z)
    n = basis.shape[0]
    for i in range(n):                        # tau = P^T x, onto the tangent bases
        t0 = z[perm[2 * i]]
        t1 = z[perm[2 * i + 1]]
        for c in range(3):
            out[i, c] = t0 * basis[i, 0, c] + t1 * basis[i, 1, c]
