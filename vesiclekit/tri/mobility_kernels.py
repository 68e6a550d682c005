r"""The normal mobility matrix of the 3D single layer (numba): what the stiff
integrator freezes.

For a normal traction :math:`q\,n` the 3D solver's single layer
(:func:`vesiclekit.tri.kernels.blake_single_layer_normal`) is linear in ``q``; its
normal component at the nodes is

.. math:: u_i\cdot n_i = \sum_j S_{ij}\, q_j ,

with, from Zinchenko's subtraction (free part: :math:`q_j - q_i`; image part:
:math:`q_j - q_{k(i)}`, ``k(i)`` the node nearest the image point of node ``i``),

.. math::

    S_{ij} = \frac{w_j}{4\pi}\, n_i\cdot G(x_i, x_j)\, n_j\ (j \ne i),\qquad
    S_{ii} = -\sum_{j\ne i} S_{ij},

plus the same construction for the image part of Blake's tensor (both point kernels
from :mod:`vesiclekit.greens`).  ``S`` is
exactly the matrix the matrix-free kernel applies (tested), formed once per
Jacobian refresh: :math:`N^2` kernel evaluations.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.greens import blake_image, stokeslet
from vesiclekit.tri.kernels import _nearest_to_image_of

INV_4PI = 1.0 / (4.0 * math.pi)


@jit
def normal_single_layer_matrix(points, normals, weights, wall):
    """``S`` (N x N) with ``S @ q = n . SL[q n]`` at the nodes (free space, or Blake's
    tensor when ``wall``), the subtractions of the matrix-free kernels included."""
    n = points.shape[0]
    S = np.zeros((n, n))
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        ni0 = normals[i, 0]
        ni1 = normals[i, 1]
        ni2 = normals[i, 2]
        diag = 0.0
        image_sum = 0.0
        kbest = 0
        if wall:
            kbest = _nearest_to_image_of(points, i)
        for j in range(n):
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            n2 = normals[j, 2]
            s = 0.0
            if j != i:
                u0, u1, u2 = stokeslet(xi0 - points[j, 0], xi1 - points[j, 1],
                                       xi2 - points[j, 2], n0, n1, n2)
                s = weights[j] * (ni0 * u0 + ni1 * u1 + ni2 * u2) * INV_4PI
                diag -= s
            if wall:
                w = weights[j]
                u0, u1, u2 = blake_image(xi0, xi1, xi2, points[j, 0], points[j, 1], points[j, 2],
                                         w * n0, w * n1, w * n2)
                g = (ni0 * u0 + ni1 * u1 + ni2 * u2) * INV_4PI
                s += g
                image_sum += g
            S[i, j] += s
        S[i, i] += diag
        if wall:
            S[i, kbest] -= image_sum
    return S


# ---------------------------------------------------------------- smooth image subtraction
@jit
def image_normal_sums(points, normals, weights):
    r"""The image single layer of a unit normal traction at each node,
    :math:`\mathbf I_i = \frac1{4\pi}\sum_j G^{img}(\mathbf x_i, \mathbf x_j)\cdot\mathbf n_j w_j`
    (N x 3), and the node nearest each node's mirror image (N,): the constant the
    subtraction of :func:`vesiclekit.tri.kernels.blake_single_layer_normal` multiplies."""
    n = points.shape[0]
    out = np.zeros((n, 3))
    kbest = np.zeros(n, dtype=np.int64)
    for i in prange(n):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for j in range(n):
            w = weights[j]
            u0, u1, u2 = blake_image(points[i, 0], points[i, 1], points[i, 2],
                                     points[j, 0], points[j, 1], points[j, 2],
                                     w * normals[j, 0], w * normals[j, 1], w * normals[j, 2])
            a0 += u0
            a1 += u1
            a2 += u2
        out[i, 0] = a0 * INV_4PI
        out[i, 1] = a1 * INV_4PI
        out[i, 2] = a2 * INV_4PI
        kbest[i] = _nearest_to_image_of(points, i)
    return out, kbest


#: Gaussian weights below exp(-CUTOFF) are left out of the smooth image average.
IMAGE_WEIGHT_CUTOFF = 30.0


@jit
def _image_weight_row(points, weights, i, width2, row):
    """Unnormalised weights of node ``i``'s smooth image average into ``row``; their sum."""
    n = points.shape[0]
    x0 = points[i, 0]
    x1 = points[i, 1]
    x2 = -points[i, 2]
    dmin = 1e300
    for j in range(n):
        d0 = points[j, 0] - x0
        d1 = points[j, 1] - x1
        d2 = points[j, 2] - x2
        dd = d0 * d0 + d1 * d1 + d2 * d2
        row[j] = dd
        if dd < dmin:
            dmin = dd
    eps2 = 0.25 * dmin + width2
    total = 0.0
    for j in range(n):
        s = (row[j] - dmin) / eps2
        if s < IMAGE_WEIGHT_CUTOFF:
            row[j] = weights[j] * math.exp(-s)
            total += row[j]
        else:
            row[j] = 0.0
    return total


@jit
def smooth_image_average(points, weights, q, width2):
    r"""The subtraction constant of the image part, smooth in the node positions:
    :math:`c_i = \sum_j \phi_{ij} q_j/\sum_j\phi_{ij}`,
    :math:`\phi_{ij} = w_j\exp(-(d_{ij}^2 - d_{i,min}^2)/\epsilon_i^2)`, with
    :math:`d_{ij}` the distance of node ``j`` from node ``i``'s mirror image and
    :math:`\epsilon_i^2 = d_{i,min}^2/4 + ` ``width2``."""
    n = points.shape[0]
    out = np.zeros(n)
    for i in prange(n):
        row = np.empty(n)
        total = _image_weight_row(points, weights, i, width2, row)
        acc = 0.0
        for j in range(n):
            acc += row[j] * q[j]
        out[i] = acc / total
    return out


@jit
def smooth_image_weights(points, weights, width2):
    """The matrix :math:`\\Phi` (N x N, rows summing to 1) of :func:`smooth_image_average`."""
    n = points.shape[0]
    out = np.zeros((n, n))
    for i in prange(n):
        row = np.empty(n)
        total = _image_weight_row(points, weights, i, width2, row)
        for j in range(n):
            out[i, j] = row[j] / total
    return out
