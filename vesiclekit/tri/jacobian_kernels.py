r"""Kernels of the stiff 3D step's Jacobian (numba): the normal response matrix in one pass.

The normal velocity's response to normal node displacements is

.. math:: A = P\,(S L + (S u) v^T),\qquad P = I - \mathbf 1 w^T/\textstyle\sum_k w_k ,

with ``S`` the dense single layer (N x N), ``L`` the sparse local linearisation of the
traction (a few dozen entries per column: the nodes within three rings), ``u, v``
(N x m) its low-rank global part and ``P`` the removal of the discrete volume flux
(:func:`vesiclekit.tri.implicit.normal_linearisation`).  Formed by sparse-times-dense
products it streams the N x N arrays through memory once per nonzero of ``L``; here
blocks of rows of ``A`` are formed from the same rows of ``S``, held transposed in
cache so that each nonzero of ``L`` is one contiguous multiply-add, and the projection is applied through its row vector
:math:`c^T = w^T(SL + (Su)v^T)/\sum w` computed beforehand from :math:`w^T S` (one
matrix-vector product).
"""
from __future__ import annotations

import numpy as np

from vesiclekit.config import jit, prange


#: rows of ``A`` formed together: two B x N panels (a transposed slice of ``S`` and the
#: result) stay in a core's cache while every column of ``L`` is applied to them
BLOCK = 64


@jit
def _response_rows(S, indptr, indices, data, Su, v, col_mean, out):
    n = S.shape[0]
    m = v.shape[1]
    nblocks = (n + BLOCK - 1) // BLOCK
    for blk in prange(nblocks):
        i0 = blk * BLOCK
        b = min(BLOCK, n - i0)
        # St[k, r] = S[i0 + r, k], contiguous in r; zero-padded to BLOCK columns so that
        # the inner loop has a fixed length (the compiler vectorises it)
        St = np.zeros((n, BLOCK))
        for r in range(b):
            for k in range(n):
                St[k, r] = S[i0 + r, k]
        At = np.zeros((n, BLOCK))    # At[j, r] = A[i0 + r, j]
        for j in range(n):
            for p in range(indptr[j], indptr[j + 1]):
                k = indices[p]
                d = data[p]
                for r in range(BLOCK):
                    At[j, r] += d * St[k, r]
        for r in range(b):
            for j in range(n):
                acc = At[j, r] - col_mean[j]
                for q in range(m):
                    acc += Su[i0 + r, q] * v[j, q]
                out[i0 + r, j] = acc


def normal_response_matrix(S, L, u, v, weights):
    r"""``A = P (S L + (S u) v^T)`` (module docstring), a new C-ordered N x N array.

    Parameters
    ----------
    S : (N, N) array
        The normal single layer.
    L : scipy.sparse matrix (N, N)
        The local part of the traction's linearisation.
    u, v : (N, m) arrays
        Its low-rank part :math:`u v^T`.
    weights : (N,)
        The nodes' areas (the volume flux's weights).
    """
    import scipy.sparse as sp
    S = np.ascontiguousarray(S, dtype=float)
    Lc = sp.csc_matrix(L)
    Lc.sort_indices()
    u = np.ascontiguousarray(u, dtype=float)
    v = np.ascontiguousarray(v, dtype=float)
    w = np.asarray(weights, dtype=float)
    Su = np.ascontiguousarray(S @ u)
    wS = w @ S
    col_mean = (Lc.T @ wS + v @ (wS @ u)) / float(w.sum())
    out = np.empty_like(S)
    _response_rows(S, Lc.indptr.astype(np.int64), Lc.indices.astype(np.int64),
                   np.ascontiguousarray(Lc.data, dtype=float), Su, v,
                   np.ascontiguousarray(col_mean), out)
    return out
