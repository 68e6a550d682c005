r"""The wall-bounded single layer of a normal traction summed over node pairs (numba).

The hot kernel of the 3D model,

.. math::

    u_i = \frac{1}{4\pi}\sum_{j \ne i} (q_j - q_i)\, G(x_i - x_j)\cdot n_j\, w_j
        + \frac{1}{4\pi}\sum_j (q_j - c_i)\, G^{img}(x_i, x_j)\cdot n_j\, w_j

(:func:`vesiclekit.tri.kernels.blake_single_layer_normal`), visits each unordered pair
``i < j`` once.  Both parts are reciprocal: the Stokeslet is even and symmetric,
:math:`G(x_j - x_i) = G(x_i - x_j)`, and Blake's image part obeys
:math:`G^{img}(x_j, x_i) = G^{img}(x_i, x_j)^T` (the image separations
:math:`x_i - x_j^*` and :math:`x_j - x_i^*` differ only in the sign of their horizontal
components).  One pair therefore costs one free and one image inverse distance, and
gives the term of ``i`` from ``j`` and the term of ``j`` from ``i``.  Each term is the
same floating-point number as the ordered double loop's
(:func:`vesiclekit.tri.reference_kernels.ordered_pair_single_layer`); only the order of
the sums differs, which moves the result by rounding (a few units of 1e-15 relative).

Work is split into a fixed number of row blocks (:data:`N_BLOCKS`, with about equal
numbers of pairs), not into threads: each block adds its terms ``j <- i`` into its own
copy of the output, and the copies are added in block order, so one thread and many give
the same bits.  Inside a row the loops index with unsigned integers: a signed index that
the compiler cannot prove non-negative makes it keep numpy's wrap-around test, and the
loop is then not vectorised.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.greens import blake_image_separated
from vesiclekit.tri.kernel_arrays import columns

INV_4PI = 1.0 / (4.0 * math.pi)

#: Row blocks of the pair loop: a block per ``prange`` iteration (enough for 8+ threads
#: to share the work evenly, few enough that the blocks' output copies stay small).
N_BLOCKS = 16


@jit
def pair_blocks(n, n_blocks):
    """Row boundaries ``b`` (``n_blocks + 1`` of them) such that rows ``b[k]..b[k+1]-1``
    hold about ``n (n - 1) / (2 n_blocks)`` pairs ``j > i`` (row ``i`` holds ``n - 1 - i``)."""
    total = n * (n - 1) // 2
    bounds = np.zeros(n_blocks + 1, dtype=np.int64)
    k = 1
    done = 0
    for i in range(n):
        while k < n_blocks and done >= (k * total) // n_blocks:
            bounds[k] = i
            k += 1
        done += n - 1 - i
    while k <= n_blocks:
        bounds[k] = n
        k += 1
    return bounds


@jit
def _pair_row(i, px, py, pz, nx, ny, nz, weights, q, q_ref, row, col):
    """The pairs ``(i, j)``, ``j > i``: the terms of ``i`` from ``j`` into ``row[:, j]``,
    those of ``j`` from ``i`` added to ``col[:, j]`` (times ``4 pi``)."""
    n = px.shape[0]
    xi0 = px[i]
    xi1 = py[i]
    xi2 = pz[i]
    mi0 = nx[i]
    mi1 = ny[i]
    mi2 = nz[i]
    qi = q[i]
    ci = q_ref[i]
    wi = weights[i]
    for j in range(np.uint64(i + 1), np.uint64(n)):
        n0 = nx[j]
        n1 = ny[j]
        n2 = nz[j]
        qj = q[j]
        wj = weights[j]
        zj = pz[j]
        r0 = xi0 - px[j]
        r1 = xi1 - py[j]
        r2 = xi2 - zj
        # free Stokeslet G(r) g = (g + r (r.g)/r^2)/r, the same r for both directions
        ir = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2)
        ir2 = ir * ir
        cij = (qj - qi) * wj
        cji = (qi - qj) * wi
        a = (r0 * n0 + r1 * n1 + r2 * n2) * ir2
        b = (r0 * mi0 + r1 * mi1 + r2 * mi2) * ir2
        # images: R = x_i - x_j^* = (r0, r1, z_i + z_j) and x_j - x_i^* = (-r0, -r1, same)
        X2 = xi2 + zj
        iR = 1.0 / math.sqrt(r0 * r0 + r1 * r1 + X2 * X2)
        e = (qj - ci) * wj
        v0, v1, v2 = blake_image_separated(r0, r1, X2, iR, zj, xi2, e * n0, e * n1, e * n2)
        f = (qi - q_ref[j]) * wi
        s0, s1, s2 = blake_image_separated(-r0, -r1, X2, iR, xi2, zj,
                                           f * mi0, f * mi1, f * mi2)
        row[0, j] = cij * (ir * (n0 + r0 * a)) + v0
        row[1, j] = cij * (ir * (n1 + r1 * a)) + v1
        row[2, j] = cij * (ir * (n2 + r2 * a)) + v2
        col[0, j] += cji * (ir * (mi0 + r0 * b)) + s0
        col[1, j] += cji * (ir * (mi1 + r1 * b)) + s1
        col[2, j] += cji * (ir * (mi2 + r2 * b)) + s2


@jit
def _halving_sum(row, lo, n):
    """``sum(row[lo:n])`` by halving (the upper half added onto the lower, repeatedly):
    pairwise summation in loops without a running sum, which the compiler vectorises.
    Overwrites ``row[lo:n]``."""
    m = n - lo
    if m <= 0:
        return 0.0
    while m > 1:
        h = m // 2
        shift = np.uint64(m - h)
        for t in range(np.uint64(lo), np.uint64(lo + h)):
            row[t] += row[t + shift]
        m -= h
    return row[lo]


@jit
def pair_single_layer_normal(points, normals, weights, q, q_ref):
    """The single layer of the module docstring (free + Blake image, ``q_ref`` the image
    part's subtraction constant at each target), (N, 3), one visit per node pair."""
    n = points.shape[0]
    px, py, pz = columns(points)
    nx, ny, nz = columns(normals)
    bounds = pair_blocks(n, N_BLOCKS)
    cols = np.zeros((N_BLOCKS, 3, n))      # terms j <- i of each block's rows i
    rows = np.zeros((3, n))                # terms i <- j, j > i
    for blk in prange(N_BLOCKS):
        col = cols[blk]
        row = np.empty((3, n))
        for i in range(bounds[blk], bounds[blk + 1]):
            # the node's own image term (regular: its image pole lies below the wall)
            zi = pz[i]
            e = (q[i] - q_ref[i]) * weights[i]
            v0, v1, v2 = blake_image_separated(0.0, 0.0, zi + zi, 1.0 / (zi + zi), zi, zi,
                                               e * nx[i], e * ny[i], e * nz[i])
            col[0, i] += v0
            col[1, i] += v1
            col[2, i] += v2
            _pair_row(i, px, py, pz, nx, ny, nz, weights, q, q_ref, row, col)
            for k in range(3):
                rows[k, i] = _halving_sum(row[k], i + 1, n)
    out = np.empty((n, 3))
    for i in range(n):      # serial: a second parallel region costs more than it saves
        for k in range(3):
            s = rows[k, i]
            for blk in range(N_BLOCKS):
                s += cols[blk, k, i]
            out[i, k] = s * INV_4PI
    return out
