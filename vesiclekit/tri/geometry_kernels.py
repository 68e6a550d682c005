r"""Numba kernels of the cotangent (Meyer) pass over the faces of a triangle mesh.

:func:`face_pass` loops once over the faces and gathers everything the flat
triangles give: corner cotangents, flat and mixed Voronoi areas (Meyer, Desbrun,
Schroeder and Barr 2002), the trapezoidal vertex weights, angle sums (for the
angle-deficit :math:`K`), area-weighted normals, the cotangent Laplacian of the
positions and the enclosed volume and its first moment.  :func:`cotan_laplacian`
applies

.. math:: (\Delta_s f)_i = \frac{1}{2A_i}\sum_{j\in N(i)} (\cot\alpha_{ij}
          + \cot\beta_{ij})(f_j - f_i)

to a vertex field; :func:`mesh_quality_kernel` gives the mesh quality and flat area
the per-step checks read.  The public entry point is
:func:`vesiclekit.tri.geometry.surface_geometry`.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit

__all__ = ["face_pass", "cotan_laplacian", "mesh_quality_kernel",
           "unit_rows"]


@jit
def face_pass(x, faces, n_vertices):
    """One loop over faces: cotangents, flat areas, and the per-vertex sums.

    Returns
    -------
    cot : (M, 3) cotangent of the angle at each corner.
    face_area : (M,) flat triangle areas.
    mixed : (N,) Meyer's mixed Voronoi areas.
    third : (N,) one third of the adjacent triangle areas (trapezoidal weights).
    angle_sum : (N,) sum of the corner angles at each vertex.
    nsum : (N, 3) sum of the area-weighted face normals (cross products / 2).
    lapx : (N, 3) sum_j (cot a + cot b)(x_j - x_i), i.e. 2 A_i (Lap_s x)_i.
    vol6 : six times the enclosed volume, sum_f x0 . (x1 x x2).
    mom24 : (3,) 24 times the first moment of the enclosed volume.
    """
    m = faces.shape[0]
    cot = np.empty((m, 3))
    face_area = np.empty(m)
    mixed = np.zeros(n_vertices)
    third = np.zeros(n_vertices)
    angle_sum = np.zeros(n_vertices)
    nsum = np.zeros((n_vertices, 3))
    lapx = np.zeros((n_vertices, 3))
    vol6 = 0.0
    mom24 = np.zeros(3)
    e = np.empty((3, 3))
    l2 = np.empty(3)
    dots = np.empty(3)
    idx = np.empty(3, dtype=np.int64)
    for f in range(m):
        for k in range(3):
            idx[k] = faces[f, k]
        i0, i1, i2 = idx[0], idx[1], idx[2]
        # edge vectors opposite each corner: e0 = x2 - x1, e1 = x0 - x2, e2 = x1 - x0
        for d in range(3):
            e[0, d] = x[i2, d] - x[i1, d]
            e[1, d] = x[i0, d] - x[i2, d]
            e[2, d] = x[i1, d] - x[i0, d]
        # (x1 - x0) x (x2 - x0) = e2 x (-e1)
        cx = e[2, 1] * (-e[1, 2]) - e[2, 2] * (-e[1, 1])
        cy = e[2, 2] * (-e[1, 0]) - e[2, 0] * (-e[1, 2])
        cz = e[2, 0] * (-e[1, 1]) - e[2, 1] * (-e[1, 0])
        dbl = math.sqrt(cx * cx + cy * cy + cz * cz)   # twice the area
        area = 0.5 * dbl
        face_area[f] = area
        obtuse = -1
        for k in range(3):
            l2[k] = e[k, 0] * e[k, 0] + e[k, 1] * e[k, 1] + e[k, 2] * e[k, 2]
            # angle at corner k between the edges to corners k+1 (-e[k+2]) and k+2 (e[k+1])
            a = (k + 2) % 3
            b = (k + 1) % 3
            dot = -(e[a, 0] * e[b, 0] + e[a, 1] * e[b, 1] + e[a, 2] * e[b, 2])
            dots[k] = dot
            cot[f, k] = dot / dbl
            if dot < 0.0:
                obtuse = k
        for k in range(3):
            vi = idx[k]
            angle_sum[vi] += math.atan2(dbl, dots[k])
            third[vi] += area / 3.0
            nsum[vi, 0] += 0.5 * cx
            nsum[vi, 1] += 0.5 * cy
            nsum[vi, 2] += 0.5 * cz
            if obtuse < 0:
                # Voronoi part: (|x_k - x_{k+1}|^2 cot(k+2) + |x_k - x_{k+2}|^2 cot(k+1)) / 8
                mixed[vi] += (l2[(k + 2) % 3] * cot[f, (k + 2) % 3]
                              + l2[(k + 1) % 3] * cot[f, (k + 1) % 3]) / 8.0
            elif obtuse == k:
                mixed[vi] += area / 2.0
            else:
                mixed[vi] += area / 4.0
            # the edge opposite corner k joins corners k+1 and k+2, weight cot(k)
            va = idx[(k + 1) % 3]
            vb = idx[(k + 2) % 3]
            w = cot[f, k]
            for d in range(3):
                dx = x[vb, d] - x[va, d]
                lapx[va, d] += w * dx
                lapx[vb, d] -= w * dx
        det = (x[i0, 0] * (x[i1, 1] * x[i2, 2] - x[i1, 2] * x[i2, 1])
               - x[i0, 1] * (x[i1, 0] * x[i2, 2] - x[i1, 2] * x[i2, 0])
               + x[i0, 2] * (x[i1, 0] * x[i2, 1] - x[i1, 1] * x[i2, 0]))
        vol6 += det
        for d in range(3):
            mom24[d] += det * (x[i0, d] + x[i1, d] + x[i2, d])
    return cot, face_area, mixed, third, angle_sum, nsum, lapx, vol6, mom24


@jit
def cotan_laplacian(faces, cot, mixed, f):
    """Cotangent Laplace-Beltrami of a vertex field ``f``:
    (1 / 2A_i) sum_j (cot a_ij + cot b_ij)(f_j - f_i)."""
    n = f.shape[0]
    out = np.zeros(n)
    for t in range(faces.shape[0]):
        for k in range(3):
            va = faces[t, (k + 1) % 3]
            vb = faces[t, (k + 2) % 3]
            w = cot[t, k] * (f[vb] - f[va])
            out[va] += w
            out[vb] -= w
    for i in range(n):
        out[i] /= 2.0 * mixed[i]
    return out


@jit
def mesh_quality_kernel(x, faces, edges):
    r"""Mesh quality and flat area in one pass over the faces and one over the edges.

    Returns the smallest and largest corner angle (degrees,
    :math:`\arccos(\mathbf a\cdot\mathbf b/|\mathbf a||\mathbf b|)` between the two edges
    at the corner), the shortest and longest edge, the sum of the edge lengths and the
    area :math:`\sum_f |(x_1 - x_0)\times(x_2 - x_0)|/2`: what
    :meth:`vesiclekit.tri.mesh.TriMesh.quality` and ``face_areas().sum()`` give, in one
    compiled call.
    """
    amin = math.inf
    amax = -math.inf
    area = 0.0
    for f in range(faces.shape[0]):
        for k in range(3):
            p = faces[f, k]
            q = faces[f, (k + 1) % 3]
            r = faces[f, (k + 2) % 3]
            ax = x[q, 0] - x[p, 0]
            ay = x[q, 1] - x[p, 1]
            az = x[q, 2] - x[p, 2]
            bx = x[r, 0] - x[p, 0]
            by = x[r, 1] - x[p, 1]
            bz = x[r, 2] - x[p, 2]
            c = (ax * bx + ay * by + az * bz) / (math.sqrt(ax * ax + ay * ay + az * az)
                                                 * math.sqrt(bx * bx + by * by + bz * bz))
            ang = math.degrees(math.acos(min(1.0, max(-1.0, c))))
            amin = min(amin, ang)
            amax = max(amax, ang)
            if k == 0:
                cx = ay * bz - az * by
                cy = az * bx - ax * bz
                cz = ax * by - ay * bx
                area += 0.5 * math.sqrt(cx * cx + cy * cy + cz * cz)
    emin = math.inf
    emax = 0.0
    esum = 0.0
    for e in range(edges.shape[0]):
        a = edges[e, 0]
        b = edges[e, 1]
        dx = x[b, 0] - x[a, 0]
        dy = x[b, 1] - x[a, 1]
        dz = x[b, 2] - x[a, 2]
        ell = math.sqrt(dx * dx + dy * dy + dz * dz)
        emin = min(emin, ell)
        emax = max(emax, ell)
        esum += ell
    return amin, amax, emin, emax, esum, area


@jit
def unit_rows(v):
    """Each row of ``v`` (N, 3) divided by its Euclidean length (one compiled pass in place
    of numpy's temporaries)."""
    out = np.empty_like(v)
    for i in range(v.shape[0]):
        s = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2])
        out[i, 0] = v[i, 0] / s
        out[i, 1] = v[i, 1] / s
        out[i, 2] = v[i, 2] / s
    return out
