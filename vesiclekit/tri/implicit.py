r"""The linearised normal motion of a triangulated vesicle, for stiff time stepping.

The stiffness of the 3D model sits in one linear, local and well understood part:
bending, tension and the electrostatic pressure respond to a normal displacement
:math:`\delta_i` of the nodes (node ``i`` moves by :math:`\delta_i n_i`) through

.. math::

    \delta q = \frac{1}{g_0}\Big[-\Delta_s(\Delta_s + D)\,\delta
               + \Sigma\,(\Delta_s + D)\,\delta
               - 2H\,\Sigma'(A)\,\delta A
               + \big(p'(z)\, n_z^2 - g_0 n_z\big)\,\delta\Big],
    \qquad D = 4H^2 - 2K,\quad \delta A = \sum_j 2H_j w_j\delta_j,

(:math:`\delta H = -\tfrac12(\Delta_s + 4H^2 - 2K)\,\delta`; on a sphere of radius
``R`` the bending part has the exact eigenvalues
:math:`-l(l+1)(l-1)(l+2)/R^4` on the spherical harmonics), and the fluid turns the
traction into normal velocities through the single layer, a dense but *frozen*
matrix ``S`` (:mod:`vesiclekit.tri.mobility_kernels`).  With the discrete volume
flux removed (``P``: :math:`u_n - \langle u_n\rangle`),

.. math:: J = \mathcal N\, A\, \mathcal N^T,\qquad A = P\, S\, L_q ,

where :math:`\mathcal N` (3N x N) puts a normal value on each node's normal and
:math:`\Delta_s` is the cotangent Laplace-Beltrami operator (the one the model's
``lap_H`` uses, symmetric negative semi-definite).  ``J`` leaves out what is not
stiff: the change of the mobility with the shape, the double layer of
:math:`\lambda \ne 1`, the tangential stabilisation, lower-order curvature terms.
A Rosenbrock-W method keeps its order for any ``J``
(:mod:`vesiclekit.dynamics.rosenbrock_frozen`); ``J`` only has to hold the stiff
modes.  Its shifted systems reduce to the normal space:

.. math:: (I - cJ)^{-1} r = r - \mathcal N\mathcal N^T r
          + \mathcal N\,(I_N - cA)^{-1}\mathcal N^T r ,

one dense LU of an N x N matrix (N = number of nodes, not 3N).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix


def cotangent_laplacian(points, faces, areas) -> sp.csr_matrix:
    r"""Sparse cotangent Laplace-Beltrami operator
    :math:`(\Delta_s f)_i = \frac{1}{2A_i}\sum_j (\cot\alpha_{ij} + \cot\beta_{ij})(f_j - f_i)`
    with the vertex areas ``areas`` (Meyer's mixed areas, as the model's geometry)."""
    x = np.asarray(points, dtype=float)
    f = np.asarray(faces, dtype=np.int64)
    n = x.shape[0]
    rows, cols, vals = [], [], []
    for k in range(3):
        a, b, c = f[:, k], f[:, (k + 1) % 3], f[:, (k + 2) % 3]
        u = x[b] - x[a]
        v = x[c] - x[a]
        cot = np.einsum("ij,ij->i", u, v) / np.linalg.norm(np.cross(u, v), axis=1)
        # the angle at corner a weights the opposite edge (b, c)
        rows += [b, c]
        cols += [c, b]
        vals += [cot, cot]
    rows, cols, vals = np.concatenate(rows), np.concatenate(cols), np.concatenate(vals)
    C = sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    C = C - sp.diags(np.asarray(C.sum(axis=1)).ravel())
    return (sp.diags(0.5 / np.asarray(areas, dtype=float)) @ C).tocsr()


def dependency_colouring(mesh, reach: int = 3):
    r"""Colour the nodes so that no node's traction depends on two nodes of one colour.

    The normal traction at a node depends on the positions within ``reach`` rings
    (jet fit of n, H, K over the 2-ring, the cotangent Laplacian of H over the
    1-ring: 3 rings).  Two nodes may share a colour when no node lies within
    ``reach`` rings of both (graph distance > 2 ``reach``); greedy colouring of that
    conflict graph.  Returns ``(colour (N,), B)`` with ``B`` the sparse pattern
    "node i depends on node j".
    """
    adj = sp.csr_matrix(mesh.adjacency)
    n = adj.shape[0]
    step = (adj + sp.identity(n, format="csr")).tocsr()
    step.data[:] = 1.0
    B = sp.identity(n, format="csr")
    for _ in range(reach):
        B = (B @ step).tocsr()
        B.data[:] = 1.0
    conflict = (B.T @ B).tocsr()
    colour = -np.ones(n, dtype=np.int64)
    for i in range(n):
        used = colour[conflict.indices[conflict.indptr[i]:conflict.indptr[i + 1]]]
        c = 0
        taken = set(used[used >= 0].tolist())
        while c in taken:
            c += 1
        colour[i] = c
    return colour, B


def traction_linearisation(model, y, geom, eps: float = 1e-7):
    r"""The normal traction's response :math:`L_q = \partial q/\partial\delta` to normal
    node displacements (unit-g0 form), as ``(sparse part, u, v)`` with
    :math:`L_q = \text{sparse} + u v^T`.

    The local part (bending, tension at fixed :math:`\Sigma`, gravity, electrostatics)
    is taken by forward differences of the model's own discrete traction, all nodes
    of one colour of :func:`dependency_colouring` displaced at once (~100 geometry
    evaluations whatever the level), so it is the derivative of exactly the operator
    the model integrates; the tension's dependence on the total area is the rank-one
    part :math:`u = -2H\Sigma'(A)/g_0`, :math:`v = 2H w` (:math:`\delta A = \sum_j 2 H_j
    w_j \delta_j`).
    """
    import dataclasses

    from vesiclekit.physics.tension import ConstantTension
    from vesiclekit.physics.tractions import membrane_traction
    terms, g0, area0 = model.terms, model.g0, model.area0
    A = float(geom.area)
    sigma = float(terms.tension.tension(A, area0))
    frozen = dataclasses.replace(terms, tension=ConstantTension(sigma))
    colour, B = model._colouring()
    x0 = np.asarray(geom.points, dtype=float)
    nrm = np.asarray(geom.normals, dtype=float)
    q0 = membrane_traction(geom, frozen, area0).normal / g0
    n = x0.shape[0]
    h = eps * max(1.0, float(np.max(np.abs(x0))))
    rows, cols, vals = [], [], []
    Bi, Bj = B.nonzero()
    for c in range(int(colour.max()) + 1):
        on = colour == c
        x = x0 + h * on[:, None] * nrm
        g = model.geometry(x.ravel())
        dq = (membrane_traction(g, frozen, area0).normal / g0 - q0) / h
        sel = on[Bj]
        rows.append(Bi[sel])
        cols.append(Bj[sel])
        vals.append(dq[Bi[sel]])
    L = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n, n)).tocsr()
    H = np.asarray(geom.H)
    dA = 1e-7 * A
    dsigma = (float(terms.tension.tension(A + dA, area0)) - sigma) / dA
    return L, -2.0 * H * dsigma / g0, 2.0 * H * np.asarray(geom.weights)


class NormalLinearisation:
    r"""The frozen-mobility Jacobian :math:`J = \mathcal N A \mathcal N^T` of the 3D model.

    Parameters
    ----------
    normals : (N, 3)
        Unit normals of the state it was formed at (kept fixed).
    A : (N, N)
        Normal velocity response to normal displacements.

    ``J @ v`` and ``np.asarray(J)`` (dense 3N x 3N, for small problems and tests) act
    like a matrix; :meth:`shifted_solver` gives :math:`(I - cJ)^{-1}`.
    """

    def __init__(self, normals, A):
        self.normals = np.ascontiguousarray(normals, dtype=float)
        self.A = np.ascontiguousarray(A, dtype=float)
        n = self.normals.shape[0]
        self.shape = (3 * n, 3 * n)

    def normal_part(self, v):
        """:math:`\\mathcal N^T v`: the normal component of each node's 3-vector."""
        return np.einsum("ij,ij->i", np.asarray(v).reshape(-1, 3), self.normals)

    def lift(self, a):
        """:math:`\\mathcal N a`: normal values to flattened 3-vectors."""
        return (np.asarray(a)[:, None] * self.normals).ravel()

    def __matmul__(self, v):
        v = np.asarray(v, dtype=float)
        if v.ndim != 1:
            return np.column_stack([self @ c for c in v.T])
        return self.lift(self.A @ self.normal_part(v))

    def __array__(self, dtype=None, copy=None):
        Nm = np.zeros((self.shape[0], self.normals.shape[0]))
        i = np.arange(self.normals.shape[0])
        for d in range(3):
            Nm[3 * i + d, i] = self.normals[:, d]
        J = Nm @ self.A @ Nm.T
        return J if dtype is None else J.astype(dtype)

    def shifted_solver(self, c: float):
        r"""A function ``r -> (I - cJ)^{-1} r`` (one LU of :math:`I_N - cA`)."""
        n = self.A.shape[0]
        lu = scipy.linalg.lu_factor(np.eye(n) - c * self.A, check_finite=False)

        def solve(r):
            r = np.asarray(r, dtype=float)
            a = self.normal_part(r)
            b = scipy.linalg.lu_solve(lu, a, check_finite=False)
            return r + self.lift(b - a)
        return solve


def normal_linearisation(model, y) -> NormalLinearisation:
    r"""Form :math:`A = P S L_q` for ``model`` (a TriModel) at the state ``y``."""
    geom = model.geometry(y)
    p = np.ascontiguousarray(geom.points, dtype=float)
    nrm = np.ascontiguousarray(geom.normals, dtype=float)
    w = np.ascontiguousarray(geom.weights, dtype=float)
    S = normal_single_layer_matrix(p, nrm, w, bool(model.terms.wall))
    L, u, v = traction_linearisation(model, y, geom)
    SL = (L.T @ S.T).T + np.outer(S @ u, v)
    # no discrete volume flux: u_n - <u_n> (area average)
    SL -= np.outer(np.ones(p.shape[0]), (w @ SL) / w.sum())
    return NormalLinearisation(nrm, SL)
