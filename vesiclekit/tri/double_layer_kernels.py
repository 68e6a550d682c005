r"""The double layer of the wall-bounded Green's function: the hot loop (numba).

:func:`vesiclekit.tri.kernels.blake_double_layer` (the free stresslet plus the stress of
Blake's image system, ``u`` at the node nearest each image point subtracted) calls
:func:`wall_double_layer`; the plain double loop it must equal bit for bit is
:func:`vesiclekit.tri.reference_kernels.plain_wall_double_layer`.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.greens import blake_image_stresslet as _image_stresslet
from vesiclekit.greens import stresslet
from vesiclekit.tri.kernel_arrays import columns

INV_8PI = 1.0 / (8.0 * math.pi)


@jit
def wall_double_layer(points, normals, weights, u, nearest):
    r"""The loop of :func:`vesiclekit.tri.kernels.blake_double_layer`, the nearest image
    nodes ``nearest`` given:

    .. math::

        \mathcal D[u]_i = \frac{u_i}{2} - \frac{1}{8\pi}\sum_{j} w_j\Big[
            (u_j - u_i)\cdot T(y_j - x_i)\cdot n_j\,[j \ne i]
            + (u_j - u_{k(i)})\cdot T^{img}(y_j, x_i)\cdot n_j\Big].

    As in the single layer's ordered form, each target's terms are formed in a loop
    without a branch or a running sum, which the compiler vectorises (the node's own free
    term at a shifted point, where its density difference ``u_i - u_i = 0`` makes it 0),
    and added up in the order of the plain loop: the same numbers, bit for bit."""
    n = points.shape[0]
    out = np.zeros((n, 3))
    px, py, pz = columns(points)
    nx, ny, nz = columns(normals)
    ux, uy, uz = columns(u)
    for i in prange(n):
        xi0 = px[i]
        xi1 = py[i]
        xi2 = pz[i]
        kbest = nearest[i]
        ui0 = ux[i]
        ui1 = uy[i]
        ui2 = uz[i]
        c0 = ux[kbest]
        c1 = uy[kbest]
        c2 = uz[kbest]
        terms = np.empty((6, n))
        for j in range(n):
            w = weights[j]
            n0 = nx[j]
            n1 = ny[j]
            n2 = nz[j]
            own = 1.0 if j == i else 0.0
            t0, t1, t2 = stresslet(px[j] - xi0, py[j] - xi1, pz[j] - xi2 + own,
                                   ux[j] - ui0, uy[j] - ui1, uz[j] - ui2, n0, n1, n2)
            terms[0, j] = w * t0
            terms[1, j] = w * t1
            terms[2, j] = w * t2
            t0, t1, t2 = _image_stresslet(px[j], py[j], pz[j], xi0, xi1, xi2,
                                          w * (ux[j] - c0), w * (uy[j] - c1),
                                          w * (uz[j] - c2), n0, n1, n2)
            terms[3, j] = t0
            terms[4, j] = t1
            terms[5, j] = t2
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            s0 += terms[0, j]
            s1 += terms[1, j]
            s2 += terms[2, j]
            s0 += terms[3, j]
            s1 += terms[4, j]
            s2 += terms[5, j]
        out[i, 0] = 0.5 * ui0 - s0 * INV_8PI
        out[i, 1] = 0.5 * ui1 - s1 * INV_8PI
        out[i, 2] = 0.5 * ui2 - s2 * INV_8PI
    return out
