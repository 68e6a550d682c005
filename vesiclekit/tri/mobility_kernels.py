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
