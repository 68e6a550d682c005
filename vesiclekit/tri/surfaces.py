r"""Smooth surfaces a graded mesh is projected on: the starting spheroid and the surface
through the nodes of a running membrane.

Both give ``project(points) -> points`` (the closest point, or the point along the
local normal) and ``normals(points)``, which is what the remesher
(:func:`vesiclekit.tri.remesher.adapt_mesh`) asks of a surface.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.errors import check_number


# ============================================================================ smooth surface
class Spheroid:
    r"""A spheroid, its closest-point projection and its outward normals.

    Semi-axis ``a`` along the body axis, ``b`` across it; the body axis is the z axis
    turned by ``rotation`` (3 x 3, body -> world), centre ``center``.
    """

    def __init__(self, a: float, b: float, center=(0.0, 0.0, 0.0), rotation=None):
        self.a = check_number("a", a, gt=0)
        self.b = check_number("b", b, gt=0)
        self.center = np.asarray(center, dtype=float).reshape(3)
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, float)

    def _body(self, x):
        return (np.asarray(x, dtype=float) - self.center) @ self.rotation

    def parameter(self, x):
        """Polar angle ``t`` (from the body axis) of the closest points and the azimuth."""
        p = self._body(x)
        rho = np.hypot(p[:, 0], p[:, 1])
        z = p[:, 2]
        a, b = self.a, self.b
        t = np.arctan2(rho / b, z / a)
        # Newton on (P(t) - q) . P'(t) = 0 with P = (b sin t, a cos t)
        for _ in range(30):
            s, c = np.sin(t), np.cos(t)
            f = (b * s - rho) * b * c - (a * c - z) * a * s
            df = (b * b - a * a) * (c * c - s * s) + rho * b * s + z * a * c
            step = f / np.where(np.abs(df) > 1e-300, df, 1e-300)
            t = np.clip(t - step, 0.0, math.pi)
            if np.max(np.abs(step)) < 1e-15:
                break
        return t, np.arctan2(p[:, 1], p[:, 0])

    def project(self, x):
        """Closest points on the spheroid (N, 3)."""
        t, phi = self.parameter(x)
        rho = self.b * np.sin(t)
        body = np.stack([rho * np.cos(phi), rho * np.sin(phi), self.a * np.cos(t)], axis=1)
        return body @ self.rotation.T + self.center

    def normals(self, x):
        """Outward unit normals at (projected) points."""
        p = self._body(x)
        n = p / np.array([self.b ** 2, self.b ** 2, self.a ** 2])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return n @ self.rotation.T

    def area_volume(self):
        """Exact area and volume."""
        a, b = self.a, self.b
        V = 4.0 / 3.0 * math.pi * b * b * a
        if abs(a - b) < 1e-12 * b:
            return 4.0 * math.pi * b * b, V
        if a > b:   # prolate
            e = math.sqrt(1 - b * b / (a * a))
            A = 2 * math.pi * b * b * (1 + a / (b * e) * math.asin(e))
        else:
            e = math.sqrt(1 - a * a / (b * b))
            A = 2 * math.pi * b * b * (1 + (1 - e * e) / e * math.atanh(e))
        return A, V


class MeshSurface:
    r"""A smooth surface through the nodes of a mesh, for remeshing a membrane whose
    shape is known only by its nodes (during a run).

    At each node :math:`k` a quadric in the tangent frame of its normal
    :math:`\mathbf n_k` (the jet-fitted normal of the model's geometry),

    .. math:: \zeta_k(u, v) = d_1u + d_2v + \tfrac12(a u^2 + 2b uv + c v^2),

    is fitted by least squares to the node's one- and two-ring (it passes through the
    node itself).  A point :math:`\mathbf p` is put on the surface by each of the
    quadrics of its three nearest nodes, along their normals, and the three results are
    averaged with the weights :math:`1/d_k^2`, :math:`d_k` the distance to node
    :math:`k`: a node of the mesh maps to itself, and the surface is continuous between
    the quadrics.  The error of a quadric is of third order in the distance from its
    node, :math:`\sim\kappa' h^3` (below :math:`10^{-6}` for edges of 0.02 on the
    film).
    """

    def __init__(self, x, normals, neighbours):
        from scipy.spatial import cKDTree
        self.x = np.asarray(x, dtype=float)
        n = np.asarray(normals, dtype=float)
        self.n = n / np.linalg.norm(n, axis=1, keepdims=True)
        # a tangent frame at every node
        seed = np.where(np.abs(self.n[:, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        t1 = seed - np.einsum("ij,ij->i", seed, self.n)[:, None] * self.n
        self.t1 = t1 / np.linalg.norm(t1, axis=1, keepdims=True)
        self.t2 = np.ascontiguousarray(np.cross(self.n, self.t1))
        ptr, idx = neighbours
        self.coef = np.zeros((len(self.x), 5))
        for k in range(len(self.x)):
            ring = set(idx[ptr[k]:ptr[k + 1]].tolist())
            two = set(ring)
            for j in ring:
                two.update(idx[ptr[j]:ptr[j + 1]].tolist())
            two.discard(k)
            d = self.x[sorted(two)] - self.x[k]
            u, v, z = d @ self.t1[k], d @ self.t2[k], d @ self.n[k]
            A = np.column_stack([u, v, 0.5 * u * u, u * v, 0.5 * v * v])
            self.coef[k] = np.linalg.lstsq(A, z, rcond=None)[0]
        self.tree = cKDTree(self.x)

    def project_normals(self, p):
        """``p`` (M, 3) put on the surface, and the surface's unit normals there
        (:func:`vesiclekit.tri.remesh_kernels.quadric_points`: the quadrics of the three
        nearest nodes, weighted by :math:`1/d_k^2`)."""
        from vesiclekit.tri.remesh_kernels import quadric_points
        p = np.atleast_2d(np.asarray(p, dtype=float))
        dist, near = self.tree.query(p, k=3)
        return quadric_points(p, near, dist, self.x, self.t1, self.t2, self.n, self.coef)

    def project(self, p):
        """``p`` (M, 3) put on the surface."""
        return self.project_normals(p)[0]

    def normals(self, p):
        """Unit normals of the surface near ``p`` (M, 3)."""
        return self.project_normals(p)[1]


def scene_surface(scene) -> Spheroid:
    """The smooth starting surface of a scene: sphere, or its spheroid (tilted, raised)."""
    from vesiclekit.shapes import rotation_about_x
    if scene.reduced_volume < 1.0:
        a, b = scene.axes
        rot = rotation_about_x(scene.tilt_deg)
    else:
        a = b = 1.0
        rot = np.eye(3)
    return Spheroid(a, b, center=(0.0, 0.0, scene.start_height), rotation=rot)
