r"""The linearised normal motion of a triangulated vesicle, for stiff time stepping.

The stiffness of the 3D model sits in one local, well understood part: bending,
tension and the electrostatic and hydrostatic pressures respond to a normal
displacement :math:`\delta_i` of the nodes (node ``i`` moves by :math:`\delta_i n_i`)
like

.. math::

    \delta q \approx \frac{1}{g_0}\Big[-\Delta_s(\Delta_s + 4H^2 - 2K)
        + \Sigma(\Delta_s + 4H^2 - 2K) + p'(z) n_z^2\Big]\delta - n_z\delta + \dots

(on a sphere of radius ``R`` the bending part has the exact eigenvalues
:math:`-l(l+1)(l-1)(l+2)/R^4`), and the fluid turns tractions into normal velocities
through the single layer, a dense matrix ``S`` that changes slowly with the shape
(:mod:`vesiclekit.tri.mobility_kernels`).  The Jacobian formed here is

.. math:: J = \mathcal N A \mathcal N^T + E Q^T,\qquad A = P\, S\, L_q ,

* :math:`L_q = \partial q/\partial\delta`: the derivative of the model's *own* discrete
  traction by coloured forward differences (:func:`traction_linearisation`; the
  continuum formula above, with the cotangent Laplacian, misses the stiffest rate of
  the jet-fitted H by 20%), plus the global tension and centroid terms exactly;
* ``P`` removes the discrete volume flux (:math:`u_n - \langle u_n\rangle`), and
  :math:`\mathcal N` (3N x N) puts a normal value on each node's normal;
* :math:`E Q^T`: J made exact along the six rigid motions (``Q``), where a normal-only
  linearisation is badly wrong (a translation seen as normal displacements crowds the
  nodes and the discrete bending answers).

``J`` leaves out what is not stiff: the change of the mobility with the shape, the
double layer of :math:`\lambda \ne 1`.  The tangential stabilisation, linear in the normal
velocities, is in it (:math:`\mathcal T`, :class:`NormalLinearisation`).  A Rosenbrock-W
method keeps its order for any ``J`` (:mod:`vesiclekit.dynamics.rosenbrock_frozen`).
Its shifted systems reduce to the normal space,

.. math:: (I - c\mathcal N A\mathcal N^T)^{-1} r = r - \mathcal N\mathcal N^T r
          + \mathcal N\,(I_N - cA)^{-1}\mathcal N^T r ,

one dense LU of an N x N matrix (N nodes, not 3N; from a thousand nodes in single
precision, each solve refined to the double-precision residual, :class:`_MixedPrecisionShift`),
and Woodbury's formula for the rank-6 part.  The matrix ``A`` itself is formed in one
blocked pass (:mod:`vesiclekit.tri.jacobian_kernels`).
"""
from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from vesiclekit.dynamics.integrators.rosenbrock import lu_solve as _lu_solve
from vesiclekit.tri.jacobian_kernels import normal_response_matrix
from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix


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
    return DependencyColouring(colour, B)


class DependencyColouring(tuple):
    """``(colour, B)`` of :func:`dependency_colouring`, with the index sets of the
    coloured differences formed once for the mesh (:meth:`groups`)."""

    def __new__(cls, colour, B):
        return super().__new__(cls, (colour, B))

    def groups(self, ring2=None):
        """Per colour: ``(moved, near, rows, cols)``, the nodes displaced together, the
        nodes within two rings of them (``ring2 = (ptr, idx)`` given, else None) and
        the entries ``(rows, cols)`` of the pattern ``B`` whose column is displaced."""
        key = ring2 is not None
        cache = self.__dict__.setdefault("_groups", {})
        if key not in cache:
            colour, B = self
            Bi, Bj = B.nonzero()
            out = []
            for c in range(int(colour.max()) + 1):
                on = colour == c
                moved = np.flatnonzero(on)
                near = None
                if ring2 is not None:
                    ptr, idx = ring2
                    near = np.unique(np.concatenate(
                        [moved] + [idx[ptr[j]:ptr[j + 1]] for j in moved]))
                sel = on[Bj]
                out.append((moved, near, Bi[sel], Bj[sel]))
            cache[key] = out
        return cache[key]


def traction_linearisation(model, y, geom, eps: float = 1e-7):
    r"""The normal traction's response :math:`L_q = \partial q/\partial\delta` to normal
    node displacements (unit-g0 form), as ``(sparse part, u, v)`` with
    :math:`L_q = \text{sparse} + u v^T` (``u, v``: N x 2, the tension and the centroid).

    The local part (bending, tension at fixed :math:`\Sigma`, gravity, electrostatics)
    is taken by forward differences of the model's own discrete traction, all nodes
    of one colour of :func:`dependency_colouring` displaced at once (~70 geometry
    evaluations whatever the level, each refitting the jet only within two rings of
    the displaced nodes for "jet-cotan", the same bits as a full refit), so it is the
    derivative of exactly the operator the model integrates; the tension's dependence on the total area is the rank-one
    part :math:`u = -2H\Sigma'(A)/g_0`, :math:`v = 2H w` (:math:`\delta A = \sum_j 2 H_j
    w_j \delta_j`).
    """
    import dataclasses

    from vesiclekit.physics.tension import ConstantTension
    from vesiclekit.physics.tractions import membrane_traction
    terms, g0, area0 = model.terms, model.g0, model.area0
    A = float(geom.area)
    sigma = float(terms.tension.tension(A, area0))
    # tension at fixed Sigma and no gravity: what is left is local (the uniform tension
    # and the centroid in the hydrostatic pressure are global: added below, exactly)
    frozen = dataclasses.replace(terms, tension=ConstantTension(sigma), g0=0.0)
    colouring = model._colouring()
    x0 = np.asarray(geom.points, dtype=float)
    nrm = np.asarray(geom.normals, dtype=float)
    q0 = membrane_traction(geom, frozen, area0).normal / g0
    n = x0.shape[0]
    h = eps * max(1.0, float(np.max(np.abs(x0))))
    rows, cols, vals = [], [], []
    mesh = getattr(geom, "mesh", None)
    # jet-cotan: only the jets within the fit's 2 rings of the displaced nodes change
    partial = getattr(model, "geometry_method", None) == "jet-cotan" and mesh is not None \
        and mesh.n_vertices == n
    if partial:
        from vesiclekit.tri.geometry import surface_geometry
    for moved, near, r, cl in colouring.groups(mesh.ring(2) if partial else None):
        x = x0.copy()
        x[moved] += h * nrm[moved]
        if partial:
            g = surface_geometry(mesh.with_vertices(x), "jet-cotan", partial=(geom, near))
        else:
            g = model.geometry(x.ravel())
        dq = (membrane_traction(g, frozen, area0).normal / g0 - q0) / h
        rows.append(r)
        cols.append(cl)
        vals.append(dq[r])
    L = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n, n)).tocsr()
    # hydrostatic pressure -(z - z_c) (unit-g0 form): dz_i = n_z delta_i, and the
    # centroid moves by delta z_c = sum_j (z_j - z_c) w_j delta_j / V
    nz = nrm[:, 2]
    L = (L - sp.diags(nz)).tocsr()
    H = np.asarray(geom.H)
    w = np.asarray(geom.weights)
    dA = 1e-7 * A
    dsigma = (float(terms.tension.tension(A + dA, area0)) - sigma) / dA
    zc = float(geom.centroid[2])
    u = np.column_stack([-2.0 * H * dsigma / g0, np.ones(n)])
    v = np.column_stack([2.0 * H * w, (x0[:, 2] - zc) * w / float(geom.volume)])
    return L, u, v


class NormalLinearisation:
    r"""The frozen-mobility Jacobian of the 3D model,
    :math:`J = (\mathcal N + \mathcal T) A \mathcal N^T + E Q^T`.

    Parameters
    ----------
    normals : (N, 3)
        Unit normals of the state it was formed at (kept fixed).
    A : (N, N)
        Normal velocity response to normal displacements.
    tangential : callable or None
        ``a (N,) -> (N, 3)``: the passive stabilisation's tangential velocities for the
        normal velocities ``a`` (:math:`\mathcal T`, linear), frozen at the same state.
    Q, E : (3N, m) arrays or None
        A low-rank correction on the rigid motions: ``Q`` orthonormal, and
        ``E = (J_{true} - J_0) Q`` so that ``J Q = J_true Q``.

    ``J @ v`` and ``np.asarray(J)`` (dense 3N x 3N, for small problems and tests) act
    like a matrix; :meth:`shifted_solver` gives :math:`(I - cJ)^{-1}`.
    """

    def __init__(self, normals, A, tangential=None, Q=None, E=None):
        self.normals = np.ascontiguousarray(normals, dtype=float)
        self.A = np.ascontiguousarray(A, dtype=float)
        self.tangential = tangential
        self.Q, self.E = Q, E
        n = self.normals.shape[0]
        self.shape = (3 * n, 3 * n)

    def normal_part(self, v):
        """:math:`\\mathcal N^T v`: the normal component of each node's 3-vector."""
        return np.einsum("ij,ij->i", np.asarray(v).reshape(-1, 3), self.normals)

    def lift(self, a):
        """:math:`(\\mathcal N + \\mathcal T) a`: normal node velocities to flattened
        3-vectors, with the stabilisation's tangential response when there is one
        (``a`` (N,) -> (3N,); a block (N, m) -> (3N, m))."""
        a = np.asarray(a)
        if a.ndim == 2:
            v = a[:, None, :] * self.normals[:, :, None]
            if self.tangential is not None:
                v = v + self.tangential(a)
            return v.reshape(-1, a.shape[1])
        v = a[:, None] * self.normals
        if self.tangential is not None:
            v = v + self.tangential(a)
        return v.ravel()

    def normal_block(self, V):
        """:math:`\\mathcal N^T V` of a block of flattened 3-vectors ``V`` (3N, m)."""
        V = np.asarray(V)
        return np.einsum("ijk,ij->ik", V.reshape(-1, 3, V.shape[1]), self.normals)

    def base_matvec(self, v):
        """:math:`J_0 v` without the low-rank correction."""
        return self.lift(self.A @ self.normal_part(v))

    def __matmul__(self, v):
        v = np.asarray(v, dtype=float)
        if v.ndim != 1:
            return np.column_stack([self @ c for c in v.T])
        out = self.base_matvec(v)
        if self.Q is not None:
            out = out + self.E @ (self.Q.T @ v)
        return out

    def __array__(self, dtype=None, copy=None):
        J = np.column_stack([self @ e for e in np.eye(self.shape[0])])
        return J if dtype is None else J.astype(dtype)

    def shifted_solver(self, c: float):
        r"""A function ``r -> (I - cJ)^{-1} r``.

        One LU of :math:`I_N - cA`: with :math:`\mathcal N^T\mathcal N = I` and
        :math:`\mathcal N^T\mathcal T = 0`,
        :math:`(I - cJ_0)^{-1} r = r + (\mathcal N + \mathcal T)(b - a)`,
        :math:`a = \mathcal N^T r`, :math:`b = (I_N - cA)^{-1} a` (in double
        precision below ``MIXED_PRECISION_MIN_NODES`` nodes, else by a single-precision
        LU refined to double, :class:`_MixedPrecisionShift`); the rank-m correction by
        Woodbury's formula (m more solves, once).
        """
        n = self.A.shape[0]
        solve_normal = (_MixedPrecisionShift(self.A, c) if n >= MIXED_PRECISION_MIN_NODES
                        else _DoubleShift(self.A, c))

        def solve0(r):
            r = np.asarray(r, dtype=float)
            a = self.normal_part(r)
            b = solve_normal(a)
            return r + self.lift(b - a)
        if self.Q is None:
            return solve0
        # W0^{-1} E, its m normal systems solved together (one blocked triangular solve)
        a = self.normal_block(self.E)
        Z = self.E + self.lift(solve_normal(a) - a)
        small = np.eye(self.Q.shape[1]) - c * (self.Q.T @ Z)
        small_lu = scipy.linalg.lu_factor(small, check_finite=False)

        def solve(r):
            x = solve0(r)
            return x + c * (Z @ _lu_solve(small_lu, self.Q.T @ x))
        return solve


#: From this many nodes the normal system is factored in single precision and its solves
#: refined to double (:class:`_MixedPrecisionShift`); below, LAPACK's double LU is cheap.
MIXED_PRECISION_MIN_NODES = 1000


class _DoubleShift:
    """``a -> (I_N - cA)^{-1} a`` (``a``: (N,) or (N, m)) by one dense LU in double precision."""

    def __init__(self, A, c):
        n = A.shape[0]
        # I - cA formed in one fresh array and factored in place: at a few thousand
        # nodes every extra N x N temporary (an identity, a copy for LAPACK) costs a
        # sizeable part of the LU itself
        W = np.multiply(A, -c, order="F")   # LAPACK's order: no copy
        W[np.diag_indices(n)] += 1.0
        self.lu = scipy.linalg.lu_factor(W, overwrite_a=True, check_finite=False)

    def __call__(self, a):
        return _lu_solve(self.lu, np.asarray(a, dtype=float, order="F"))


class _MixedPrecisionShift:
    r"""``a -> (I_N - cA)^{-1} a`` (``a``: (N,) or (N, m)): LU in single precision, solves
    refined to double.

    The factorisation of :math:`W = I - cA` is the dearest part of a stiff step at a few
    thousand nodes; in single precision it takes less than half the time (half the
    memory traffic, twice the SIMD width).  Each solve is then refined against the
    double-precision residual (Wilkinson's iterative refinement),

    .. math:: \mathbf b_{k+1} = \mathbf b_k + \widetilde W^{-1}(\mathbf a - W\mathbf b_k),
              \qquad W\mathbf b_k = \mathbf b_k - c\,(A\mathbf b_k),

    which contracts the error by about :math:`\epsilon_{32}\,\kappa(W)` per sweep
    (:math:`\epsilon_{32} = 6\cdot10^{-8}`): the solve is the double-precision
    :math:`W^{-1}`, a fixed linear map, to ~1e-9, as a W-method needs.  Refinement stops
    once the last correction is below ``REFINE_RTOL`` of the solution (the error left is
    about its square); should it not contract (:math:`\kappa(W)` near
    :math:`1/\epsilon_{32}`), the matrix is factored in double precision instead.
    """

    #: relative size of the last correction at which the refinement stops
    REFINE_RTOL = 3e-5
    MAX_SWEEPS = 6

    def __init__(self, A, c):
        n = A.shape[0]
        self.A, self.c = A, float(c)
        W = np.multiply(A, np.float32(-c), dtype=np.float32, order="F", casting="same_kind")
        W[np.diag_indices(n)] += np.float32(1.0)
        self.lu = scipy.linalg.lu_factor(W, overwrite_a=True, check_finite=False)
        self.double = None
        self.sweeps = 0

    def _solve32(self, r):
        return _lu_solve(self.lu, np.asarray(r, dtype=np.float32, order="F")).astype(float)

    def __call__(self, a):
        a = np.asarray(a, dtype=float)
        if self.double is not None:
            return self.double(a)
        b = self._solve32(a)
        last = np.inf
        for _ in range(self.MAX_SWEEPS):
            d = self._solve32(a - b + self.c * (self.A @ b))
            b += d
            self.sweeps += 1
            # relative to each right-hand side (a block's columns are solved together)
            size = np.max(np.abs(d), axis=0) / np.maximum(np.max(np.abs(b), axis=0), 1e-300)
            if np.all(size <= self.REFINE_RTOL):
                return b
            if np.any(size >= 0.5 * last):   # not contracting: W is too ill-conditioned
                break
            last = size
        self.double = _DoubleShift(self.A, self.c)
        return self.double(a)


def rigid_motions(points) -> np.ndarray:
    """Orthonormal basis (3N x 6) of the rigid translations and rotations of ``points``."""
    return np.linalg.qr(_rigid_columns(points))[0]


def _rigid_columns(points) -> np.ndarray:
    r"""The translations along x, y, z and the rotations about axes through the mean
    node, :math:`\mathbf e_k\times(\mathbf x_i - \bar{\mathbf x})`, as 3N x 6 columns."""
    x = np.asarray(points, dtype=float)
    d = x - x.mean(axis=0)
    cols = []
    for k in range(3):
        t = np.zeros_like(x)
        t[:, k] = 1.0
        cols.append(t.ravel())
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1.0
        cols.append(np.cross(e, d).ravel())
    return np.column_stack(cols)


def rigid_response(model, y, eps: float = 1e-6):
    r"""The model's exact response to the six rigid motions: ``(Q, JQ)``, ``Q`` the
    orthonormal basis of :func:`rigid_motions` and ``JQ`` :math:`= \partial\mathbf F/
    \partial\mathbf y\; Q`.

    Half of it is known without an evaluation: the wall (a horizontal plane) and
    gravity make the model invariant under horizontal translations,
    :math:`J\mathbf t_x = J\mathbf t_y = 0`, and equivariant under rotations about
    the vertical, :math:`\mathbf F(R\mathbf y) = R\mathbf F(\mathbf y)`, so the
    rotation about :math:`\mathbf e_z` gives :math:`\mathbf e_z\times\mathbf F_i`
    at each node.  The vertical translation and the two tilts are forward differences
    of the rhs (4 evaluations with F itself; their truncation error, ~1e-6 relative at
    ``eps`` = 1e-6, is far below what a W-method asks of its matrix), the tangential
    stabiliser solved tightly
    so that its CG tolerance does not pollute the differences.  With ``C = QR`` (the raw columns),
    :math:`JQ = (JC) R^{-1}`.
    """
    y = np.asarray(y, dtype=float).ravel()
    C = _rigid_columns(y.reshape(-1, 3))
    Q, R = np.linalg.qr(C)
    JC = np.zeros_like(C)
    stab_model = model.stabilizer
    old_rtol = None if stab_model is None else stab_model.rtol
    if stab_model is not None:
        stab_model.rtol = 1e-12
    try:
        # F itself solved tightly too: at the stabiliser's own tolerance it would
        # depend on the CG's warm start, and J would not be a function of the state
        model._cache = None
        f0 = model.rhs(0.0, y).reshape(-1, 3)
        JC[:, 5] = np.cross(np.array([0.0, 0.0, 1.0]), f0).ravel()
        for k in (2, 3, 4):
            size = float(np.linalg.norm(C[:, k]))
            q = C[:, k] / size
            JC[:, k] = size * (model.rhs(0.0, y + eps * q) - f0.ravel()) / eps
    finally:
        if stab_model is not None:
            stab_model.rtol = old_rtol
        model._cache = None
    return Q, scipy.linalg.solve_triangular(R, JC.T, trans="T", lower=False).T


def normal_linearisation(model, y) -> NormalLinearisation:
    r"""Form :math:`A = P S L_q` for ``model`` (a TriModel) at the state ``y``."""
    geom = model.geometry(y)
    p = np.ascontiguousarray(geom.points, dtype=float)
    nrm = np.ascontiguousarray(geom.normals, dtype=float)
    w = np.ascontiguousarray(geom.weights, dtype=float)
    S = normal_single_layer_matrix(p, nrm, w, bool(model.terms.wall),
                                   getattr(model, "_image_width2", None))
    L, u, v = traction_linearisation(model, y, geom)
    # P (S L + (S u) v^T), P: no discrete volume flux, u_n - <u_n> (area average)
    SL = normal_response_matrix(S, L, u, v, w)
    # the passive tangential field is linear in u.n: without its response in J the
    # tangential motion that the stiff normal velocities drive is integrated explicitly,
    # and its error holds the step (vesiclekit.tri.stabilize.PassiveStabilizer.response)
    tangential = None if model.stabilizer is None else model.stabilizer.response(p, nrm)
    J = NormalLinearisation(nrm, SL, tangential)
    # A normal-only linearisation is badly wrong along rigid motions: a translation
    # seen as normal displacements n.e crowds the nodes, and the discrete bending
    # traction answers (|J0 e_z| of order 10 where the model's response is ~0); the state
    # moves along exactly that direction.  Make J exact there (rigid_response).
    Q, JQ = rigid_response(model, y)
    E = JQ - J.lift(J.A @ J.normal_block(Q))        # J0 Q as one block
    J = NormalLinearisation(nrm, SL, tangential, Q, E)
    J.traction_response = (L, u, v)   # for corrections formed on top (tri.mobility_fix)
    return J
