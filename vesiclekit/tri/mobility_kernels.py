r"""The normal mobility matrix of the 3D single layer (numba): what the stiff
integrator freezes.

For a normal traction :math:`q\,n` the 3D solver's single layer
(:func:`vesiclekit.tri.kernels.blake_single_layer_normal`) is linear in ``q``; its
normal component at the nodes is

.. math:: u_i\cdot n_i = \sum_j S_{ij}\, q_j ,

with, from Zinchenko's subtraction (free part: :math:`q_j - q_i`; image part:
:math:`q_j - c_i`),

.. math::

    S_{ij} = \frac{w_j}{4\pi}\, n_i\cdot G(x_i, x_j)\, n_j\ (j \ne i),\qquad
    S_{ii} = -\sum_{j\ne i} S_{ij},

plus the image part of Blake's tensor, :math:`S^{img}_{ij} = \frac{w_j}{4\pi}\,
n_i\cdot G^{img}(x_i, x_j)\, n_j - (n_i\cdot\mathbf I_i)\,\Phi_{ij}`, where the
subtraction constant is :math:`c_i = \sum_j\Phi_{ij}q_j` and
:math:`\mathbf I_i = \frac1{4\pi}\sum_j G^{img}(x_i, x_j)\cdot n_j w_j`: :math:`\Phi`
picks the node nearest the mirror point of node ``i`` (uniform meshes), or is the
Gaussian average of :func:`vesiclekit.tri.kernels.smooth_image_average` (refined
meshes).  Both point kernels come from :mod:`vesiclekit.greens`.  ``S`` is exactly the
matrix the matrix-free kernel applies (tested), formed once per Jacobian refresh, in
one pass of :math:`N^2` kernel evaluations.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.errors import ParameterError
from vesiclekit.greens import blake_image, stokeslet
from vesiclekit.tri.kernel_arrays import columns
from vesiclekit.tri.kernels import _image_weight_row, nearest_to_image

INV_4PI = 1.0 / (4.0 * math.pi)


def normal_single_layer_matrix(points, normals, weights, wall, image_width2=None):
    """``S`` (N x N) with ``S @ q = n . SL[q n]`` at the nodes (free space, or Blake's
    tensor when ``wall``), the subtractions of the matrix-free kernels included: with
    ``image_width2`` None the image part subtracts ``q`` at the node nearest each mirror
    point (:func:`vesiclekit.tri.kernels.blake_single_layer_normal`'s default), else the
    Gaussian average of that width (its ``q_ref`` =
    :func:`vesiclekit.tri.kernels.smooth_image_average`)."""
    width2 = -1.0 if image_width2 is None else float(image_width2)
    if width2 < 0.0 and image_width2 is not None:
        raise ParameterError(f"image_width2 = {image_width2!r} is out of range: must be >= 0 "
                         "(or None for the nearest-node subtraction)")
    points = np.ascontiguousarray(points, dtype=float)
    # the nearest image nodes, formed once for all rows
    nearest = nearest_to_image(points) if wall and width2 < 0.0 else \
        np.zeros(points.shape[0], dtype=np.int64)
    return _normal_single_layer_matrix(points, np.ascontiguousarray(normals, dtype=float),
                                       np.ascontiguousarray(weights, dtype=float),
                                       bool(wall), width2, nearest)


@jit
def _normal_single_layer_matrix(points, normals, weights, wall, width2, nearest):
    """The loop of :func:`normal_single_layer_matrix`; ``width2 < 0``: the nearest
    image node, ``nearest[i]``.

    Each row's entries are formed in a loop the compiler vectorises (no branch, no
    running sum; the own free term at a shifted point, then set to 0), the diagonal
    and the image sum added up afterwards in the order of the plain loop."""
    n = points.shape[0]
    S = np.zeros((n, n))
    smooth = wall and width2 >= 0.0
    px, py, pz = columns(points)
    nx, ny, nz = columns(normals)
    for i in prange(n):
        xi0 = px[i]
        xi1 = py[i]
        xi2 = pz[i]
        ni0 = nx[i]
        ni1 = ny[i]
        ni2 = nz[i]
        free = np.empty(n)
        image = np.zeros(n)
        for j in range(n):
            n0 = nx[j]
            n1 = ny[j]
            n2 = nz[j]
            own = 1.0 if j == i else 0.0
            u0, u1, u2 = stokeslet(xi0 - px[j], xi1 - py[j], xi2 - pz[j] + own, n0, n1, n2)
            s = weights[j] * (ni0 * u0 + ni1 * u1 + ni2 * u2) * INV_4PI
            free[j] = 0.0 if j == i else s
        if wall:
            for j in range(n):
                w = weights[j]
                u0, u1, u2 = blake_image(xi0, xi1, xi2, px[j], py[j], pz[j],
                                         w * nx[j], w * ny[j], w * nz[j])
                image[j] = (ni0 * u0 + ni1 * u1 + ni2 * u2) * INV_4PI
        diag = 0.0
        image_sum = 0.0
        for j in range(n):
            S[i, j] = free[j] + image[j]
            diag -= free[j]
            image_sum += image[j]
        S[i, i] += diag
        if smooth:
            # the subtracted constant c_i = sum_j Phi_ij q_j: its row, times n_i . I_i
            row = np.empty(n)
            bits = np.empty(n, dtype=np.int64)
            _image_weight_row(px, py, pz, weights, i, width2, row, bits)
            total = 0.0
            for j in range(n):
                total += row[j]
            scale = image_sum / total
            for j in range(n):
                S[i, j] -= scale * row[j]
        elif wall:
            S[i, nearest[i]] -= image_sum
    return S
