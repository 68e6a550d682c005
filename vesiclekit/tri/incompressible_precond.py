r"""The incompressible membrane's Schur system: its sparse preconditioner and its GMRES.

The tension field :math:`\gamma` of :mod:`vesiclekit.tri.incompressible` solves
:math:`\Pi S\Pi\gamma = \Pi B\mathbf u_0` with :math:`S = B\,\mathcal M\,W^{-1}B^T`, one
Stokes mobility :math:`\mathcal M` per GMRES iteration.  Two things make :math:`S` badly
conditioned, and a cell-size scaling of its diagonal cures neither:

* the near-null space of :math:`B^T`.  The force :math:`B^T\gamma` sees :math:`\gamma`
  only through its face means :math:`\bar\gamma_f`, so node-to-node oscillating patterns
  of the tension (the equal-order pressure modes of a finite-element Stokes problem) exert
  almost no force and are barely seen by the flow: :math:`S` has small eigenvalues along
  them, the more the finer the mesh;
* the spread of the mobility itself over the scales of the mesh (the single layer is of
  order :math:`-1`, :math:`S` of order :math:`+1`).

The first is a property of :math:`B` alone and is captured exactly by the sparse
operator

.. math::

    P = B\,D\,W^{-1}B^T,\qquad
    D_i = \frac{a_i}{2}\Big(\hat{\mathbf n}_i\hat{\mathbf n}_i^T
          + \tfrac32\,(I - \hat{\mathbf n}_i\hat{\mathbf n}_i^T)\Big),
    \qquad a_i = \sqrt{w_i/\pi},

with :math:`D` the *local* mobility of each node: the single layer
:math:`\frac{1}{4\pi}\int G\,\mathrm dA` (the solver's normalisation) of a uniform
traction on a flat disc of the cell's area, at its centre --
:math:`\frac{1}{4\pi}\int_0^a\!\!\int_0^{2\pi}\frac{1}{r}(I + \hat{\mathbf r}\hat{\mathbf r})
\,r\,\mathrm d\phi\,\mathrm dr` is :math:`a/2` along the normal and :math:`3a/4` in the
plane.  :math:`P` is a surface operator like :math:`-\nabla_s\cdot(a\nabla_s)` (plus the
curvature's :math:`4H^2 a`), symmetric positive definite, with the stencil of the
two-ring of each node; it is factorised once (sparse LU) per geometry, and
:math:`P^{-1}` is the right preconditioner of the GMRES.  What is left between
:math:`S` and :math:`P` is the nonlocal part of the mobility, a smooth spread of the
long-wavelength modes that GMRES resolves in a few iterations more per level.

:func:`gmres_with_images` is the GMRES: it keeps the velocity of each Krylov vector's
traction, so that the constrained velocity is had without a further mobility.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

#: Normal and in-plane self-mobility of a flat disc of radius a, over a (solver units).
DISC_NORMAL, DISC_TANGENTIAL = 0.5, 0.75


def area_gradient_matrix(area_gradient) -> sp.csr_matrix:
    r"""The operator :math:`B` (N x 3N) of
    :class:`~vesiclekit.tri.incompressible.AreaGradient` as a sparse matrix:
    :math:`B_{i,3k+c} = \frac13\sum_{f\ni i,k}(\partial_k A_f)_c`."""
    faces, grad, n = area_gradient.faces, area_gradient.grad, area_gradient.n
    F = faces.shape[0]
    # row: the cell i (each corner of f), column: 3 k + c (each corner k of f, each c)
    rows = np.repeat(faces, 9, axis=1).reshape(F, 3, 3, 3)              # [f, i, k, c]
    cols = (3 * faces[:, None, :, None] + np.arange(3)[None, None, None, :])
    cols = np.broadcast_to(cols, (F, 3, 3, 3))
    vals = np.broadcast_to(grad[:, None, :, :] / 3.0, (F, 3, 3, 3))
    return sp.csr_matrix((vals.ravel(), (rows.ravel(), cols.ravel())), shape=(n, 3 * n))


def local_mobility(normals, weights) -> sp.csr_matrix:
    r"""The block-diagonal local mobility :math:`D\,W^{-1}` (3N x 3N) of the module
    docstring: each node's disc self-mobility over its cell area."""
    nrm = np.asarray(normals, dtype=float)
    w = np.asarray(weights, dtype=float)
    a = np.sqrt(w / np.pi)
    nn = nrm[:, :, None] * nrm[:, None, :]
    blocks = (DISC_TANGENTIAL * np.eye(3)[None] + (DISC_NORMAL - DISC_TANGENTIAL) * nn) \
        * (a / w)[:, None, None]
    n = w.size
    return sp.bsr_matrix((blocks, np.arange(n), np.arange(n + 1)), shape=(3 * n, 3 * n)).tocsr()


class LocalSchur:
    r"""The factorised :math:`P = B\,D\,W^{-1}B^T` of one geometry (module docstring).

    Parameters
    ----------
    area_gradient : AreaGradient
        :math:`B` of the geometry.
    normals, weights : (N, 3), (N,)
        Its unit normals and vertex-rule cell areas.
    """

    def __init__(self, area_gradient, normals, weights):
        B = area_gradient_matrix(area_gradient)
        self.matrix = (B @ local_mobility(normals, weights) @ B.T).tocsc()
        # symmetric: a minimum-degree ordering of P itself, pivots on the diagonal
        self._lu = splu(self.matrix, permc_spec="MMD_AT_PLUS_A",
                        options={"SymmetricMode": True})

    def solve(self, r) -> np.ndarray:
        r""":math:`P^{-1} r`."""
        return self._lu.solve(np.asarray(r, dtype=float))


def gmres_with_images(apply, b, *, tol: float, restart: int = 80, maxiter: int = 2000,
                      x0=None):
    r"""GMRES for :math:`A z = b` that also returns the image :math:`T z` of the solution
    under a second linear map :math:`T` evaluated with :math:`A`.

    ``apply(v) -> (A v, T v)``.  The field's solve needs the constrained velocity as well
    as the field, and both are the same combination :math:`z = \sum_k y_k v_k` of the
    Krylov vectors: keeping :math:`T v_k` (the velocity of each vector's traction) gives
    :math:`T z = \sum_k y_k\,T v_k` without applying the mobility again.  Arnoldi with
    classical Gram-Schmidt done twice, Givens rotations for the residual (the least-squares
    residual :math:`|\beta e_1 - \bar H y|`), restarted every ``restart`` iterations.

    Parameters
    ----------
    apply : callable
        ``v (n,) -> (A v (n,), T v (any shape))``, both linear in ``v``.
    b : (n,)
    tol : float
        Stop when the residual is below ``tol |b|``.
    x0 : (n,), optional
        A start (one more application, for its residual and image); zero by default.

    Returns
    -------
    z, Tz, iterations, converged
    """
    b = np.asarray(b, dtype=float)
    n = b.size
    target = tol * float(np.linalg.norm(b))
    if x0 is None:
        z, image, r = np.zeros(n), None, b.copy()
    else:
        az, image = apply(x0)
        z, image, r = np.array(x0, dtype=float), np.asarray(image, dtype=float), b - az
    iterations = 0
    while True:
        beta = float(np.linalg.norm(r))
        if beta <= target or iterations >= maxiter:
            return z, image, iterations, beta <= target
        m = min(restart, maxiter - iterations)
        V = np.zeros((m + 1, n))
        AV = np.zeros((m, n))
        H = np.zeros((m + 1, m))
        cs, sn = np.zeros(m), np.zeros(m)
        g = np.zeros(m + 1)
        g[0] = beta
        V[0] = r / beta
        images = []
        k = 0
        while k < m:
            av, tv = apply(V[k])
            AV[k] = av
            images.append(np.asarray(tv, dtype=float))
            w = av.copy()
            h = V[:k + 1] @ w
            w -= h @ V[:k + 1]
            h2 = V[:k + 1] @ w          # once more: orthogonal to round-off
            w -= h2 @ V[:k + 1]
            H[:k + 1, k] = h + h2
            H[k + 1, k] = float(np.linalg.norm(w))
            if H[k + 1, k] > 0.0:
                V[k + 1] = w / H[k + 1, k]
            for j in range(k):          # the previous rotations on the new column
                H[j, k], H[j + 1, k] = (cs[j] * H[j, k] + sn[j] * H[j + 1, k],
                                        -sn[j] * H[j, k] + cs[j] * H[j + 1, k])
            rho = float(np.hypot(H[k, k], H[k + 1, k]))
            cs[k], sn[k] = (1.0, 0.0) if rho == 0.0 else (H[k, k] / rho, H[k + 1, k] / rho)
            H[k, k], H[k + 1, k] = rho, 0.0
            g[k], g[k + 1] = cs[k] * g[k], -sn[k] * g[k]
            k += 1
            iterations += 1
            if abs(g[k]) <= target:     # (a breakdown, H[k+1, k] = 0, lands here too)
                break
        y = np.linalg.solve(np.triu(H[:k, :k]), g[:k]) if k else np.zeros(0)
        z = z + y @ V[:k]
        step = sum(c * t for c, t in zip(y, images))
        image = step if image is None else image + step
        r = r - y @ AV[:k]
