r"""Passive mesh stabilisation (Zinchenko, Rother & Davis 1997).

Only the normal velocity of a membrane is physical; the tangential motion of the
nodes is free.  Moving the nodes with the full fluid velocity lets them drift
into clusters, so the nodes move with

.. math:: \dot x_i = (u_i\cdot n_i)\, n_i + V_i ,\qquad V_i\cdot n_i = 0,

where the tangential field :math:`V` minimises the rate of change of the
neighbour distances,

.. math::

    F(V) = \sum_{\text{edges } ij} \Big(\frac{1}{|x_{ij}|}\frac{d|x_{ij}|}{dt}\Big)^2
         + \epsilon \sum_i \frac{|V_i|^2}{R_g^2}
         = \sum_{ij} \Big(\frac{x_{ij}\cdot(\dot x_i - \dot x_j)}{|x_{ij}|^2}\Big)^2 + \dots,

the relative rate of change of each edge (ZRD's functional, with the edge
weighting :math:`1/|x_{ij}|^2`) plus a tiny Tikhonov term that removes the null
space of length-preserving tangential motions (rigid rotations of a surface of
revolution).  :math:`R_g^2` is the mean squared distance of the nodes from their
centroid, the size of the surface.  The scale matters: the tangential part of a
rigid translation, which the nodes must follow as the vesicle settles, is a smooth
field whose edge terms are :math:`\sim|V|^2/R^2` per edge, so a Tikhonov term
scaled by :math:`1/\bar\ell^2` (the edge length) would damp it by
:math:`\sim\epsilon R^2/\bar\ell^2`, a fraction growing four-fold per icosphere
level: with :math:`\epsilon = 10^{-3}` the nodes would follow 97% of the
translation at level 3 and 89% at level 4, and lag behind the membrane by 0.6
:math:`R_0` over a descent of 6 :math:`R_0` -- enough to stretch the level-4 mesh
to the collapse check.  Scaled by :math:`1/R_g^2` the damping is
:math:`\sim\epsilon` at every level.  With :math:`V_i = T_i \tau_i` (:math:`T_i`
an orthonormal tangent basis, :math:`\tau_i \in \mathbb R^2`) this is the linear
least-squares problem :math:`\min |A\tau + c|^2 + \epsilon|\tau|^2/R_g^2`, solved through its
normal equations by Jacobi-preconditioned conjugate gradients (matrix-free in
:math:`A^TA`, :func:`vesiclekit.tri.stabilize_kernels.stabilizer_cg`), warm started from
the previous call.
"""
from __future__ import annotations

import numpy as np

from vesiclekit.tri.correction_kernels import gyration_size2, tangent_combine, tangent_frames
from vesiclekit.tri.stabilize_kernels import edge_rows, stabilizer_cg
from vesiclekit.tri.tangential_kernels import ldl_from_superlu, tangential_response


def tangent_basis(normals: np.ndarray) -> np.ndarray:
    """Orthonormal tangent vectors ``(N, 2, 3)`` at each node, perpendicular to ``normals``."""
    # t1 = n x e / |n x e|, e the coordinate axis least aligned with n (no degenerate
    # cross product), t2 = n x t1: one numba pass
    return tangent_frames(np.ascontiguousarray(normals, dtype=float))


class PassiveStabilizer:
    r"""Tangential node velocities that minimise the rate of change of edge lengths.

    Parameters
    ----------
    edges : (E, 2) int array
        The mesh edges (each undirected edge once).
    epsilon : float
        Weight of the Tikhonov term (relative to the edge terms).
    rtol : float
        CG relative tolerance (the tangential field only shapes the mesh: 1e-5 is ample).
    """

    def __init__(self, edges, epsilon: float = 1e-3, rtol: float = 1e-5):
        self.edges = np.asarray(edges, dtype=np.int64)
        self._i = np.ascontiguousarray(self.edges[:, 0])
        self._j = np.ascontiguousarray(self.edges[:, 1])
        self.epsilon = float(epsilon)
        self.rtol = float(rtol)
        self._tau = None
        self.last_residual = 0.0

    def tangential_velocity(self, points, normals, normal_velocity) -> np.ndarray:
        r"""Return ``V`` (N, 3), tangential, for the node velocities ``(u.n) n + V``.

        Parameters
        ----------
        points, normals : (N, 3)
        normal_velocity : (N,)
            :math:`u_i\cdot n_i`.
        """
        x = np.ascontiguousarray(points, dtype=float)
        nrm = np.ascontiguousarray(normals, dtype=float)
        un = np.asarray(normal_velocity, dtype=float)
        N = x.shape[0]
        T = tangent_basis(nrm)                      # (N, 2, 3)
        # d(ln|x_ij|)/dt = a . (xdot_i - xdot_j), a = x_ij/|x_ij|^2
        ai, aj, c = edge_rows(x, T,
                              np.ascontiguousarray(un[:, None] * nrm), self._i, self._j)
        # the surface's size, not the edge length: see the module docstring
        size2 = gyration_size2(x)
        eps = self.epsilon / size2
        x0 = self._tau if (self._tau is not None and self._tau.shape[0] == 2 * N) \
            else np.zeros(2 * N)
        tau, iterations, residual = stabilizer_cg(ai, aj, self._i, self._j, c, eps, x0,
                                                  self.rtol, 2000)
        if iterations < 0:
            raise RuntimeError("mesh stabilisation CG did not converge in 2000 iterations")
        self._tau = tau
        self.last_residual = float(residual)
        return tangent_combine(tau, T)

    def response(self, points, normals):
        r"""The linear map :math:`a \mapsto V(a)` from normal node velocities ``a`` (N,)
        to the tangential velocities (N, 3), frozen at ``points`` and ``normals``: the
        tangential block of the stiff integrator's Jacobian
        (:class:`vesiclekit.tri.implicit.NormalLinearisation`).

        :math:`V = T\tau`, :math:`(A^TA + \epsilon I)\tau = -A^T C a`, with
        :math:`(Ca)_e = a_e\cdot(a_i n_i - a_j n_j)` the edges' rates from the normal
        motion: the least-squares problem of :meth:`tangential_velocity` with its
        right-hand side written as a matrix.  The map must be linear to the accuracy of
        the Jacobian's products and is applied at every stage solve, so the sparse normal
        matrix is factorised once (a direct solve, exact to rounding; a Cholesky-like LU
        without pivoting, M being positive definite), and the model's
        stabiliser, with its warm start, is left as it is."""
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu
        x = np.ascontiguousarray(points, dtype=float)
        n = np.ascontiguousarray(normals, dtype=float)
        N = x.shape[0]
        T = tangent_basis(n)
        ai, aj, _ = edge_rows(x, T, np.zeros_like(x), self._i, self._j)
        i, j = self._i, self._j
        ne = i.shape[0]
        rows = np.repeat(np.arange(ne), 4)
        cols = np.column_stack([2 * i, 2 * i + 1, 2 * j, 2 * j + 1]).ravel()
        A = sp.csr_matrix((np.column_stack([ai, aj]).ravel(), (rows, cols)), shape=(ne, 2 * N))
        d = x[i] - x[j]
        a_e = d / np.sum(d * d, axis=1)[:, None]
        C = sp.csr_matrix((np.column_stack([np.sum(a_e * n[i], axis=1),
                                            -np.sum(a_e * n[j], axis=1)]).ravel(),
                           (np.repeat(np.arange(ne), 2), np.column_stack([i, j]).ravel())),
                          shape=(ne, N))
        size2 = gyration_size2(x)     # the stabiliser's own epsilon scale
        M = (A.T @ A + (self.epsilon / size2) * sp.identity(2 * N)).tocsc()
        # M is symmetric positive definite: no pivoting is needed, and SuperLU's symmetric
        # mode keeps the minimum-degree ordering of M + M^T on both sides (the unsymmetric
        # default lets partial pivoting undo it: several times the fill and the time)
        lu = splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options={"SymmetricMode": True})
        G = (A.T @ C).tocsr()
        # one vector (each stage solve): one fused pass over the L D L^T factor
        ldl = ldl_from_superlu(lu, M)
        G_csr = (G.indptr.astype(np.int64), G.indices.astype(np.int64), G.data)

        def tangential(a):
            # a (N,) -> (N, 3); a block (N, m) -> (N, 3, m), solved together
            a = np.asarray(a, dtype=float)
            if a.ndim == 1 and ldl is not None:
                out = np.empty((N, 3))
                tangential_response(*G_csr, *ldl, T, a, out)
                return out
            tau = -lu.solve(G @ a)
            if a.ndim == 2:
                return np.einsum("nkm,nkj->njm", tau.reshape(N, 2, a.shape[1]), T)
            return np.einsum("nk,nkj->nj", tau.reshape(N, 2), T)
        return tangential
