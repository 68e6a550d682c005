r"""A locally area-incompressible membrane on the triangle mesh: a tension per node.

The tension of an incompressible membrane is a field, the Lagrange multiplier of the
constraint that every membrane element keeps its area up to the uniform dilation the
undulation reservoir allows (:class:`vesiclekit.physics.tension.IncompressibleMembrane`).
On the mesh the area of node :math:`i` is its vertex-rule cell,
:math:`w_i = \tfrac13\sum_{f\ni i} A_f` (the Stokes solver's quadrature weight), and the
field is one tension :math:`\gamma_i` per node.

The area-gradient operator
    :math:`B` (N x 3N), :math:`B_{ij} = \partial w_i/\partial\mathbf x_j`.  A velocity
    :math:`\mathbf u` of the nodes changes the cells at the rates
    :math:`\dot w_i = (B\mathbf u)_i`: :math:`(B\mathbf u)_i/w_i` is the discrete surface
    divergence :math:`\nabla_s\cdot\mathbf u`.  With the gradient of a triangle's area
    with respect to its corner :math:`k`,
    :math:`\partial A_f/\partial\mathbf x_k = \tfrac12\,\hat{\mathbf n}_f\times
    (\mathbf x_{k+2} - \mathbf x_{k+1})` (corners counter-clockwise about the outward
    normal), :math:`(B\mathbf u)_i = \tfrac13\sum_{f\ni i}\sum_{k\in f}
    \partial_k A_f\cdot\mathbf u_k`.
Its adjoint, the tension's force
    the work of the field is :math:`W = \sum_i \gamma_i w_i`, and the force the membrane
    exerts on the fluid at node :math:`j` is :math:`\mathbf F_j = -\partial W/\partial
    \mathbf x_j = -(B^T\gamma)_j`, the traction :math:`\mathbf f_j = \mathbf F_j / w_j`
    (the solver integrates :math:`\sum_j w_j \mathbf f_j`).  In the continuum this is
    :math:`\nabla_s\gamma - 2H\gamma\,\mathbf n`.  Because each :math:`w_i` is invariant
    under translations and rotations, :math:`\sum_j\mathbf F_j = 0` and
    :math:`\sum_j\mathbf x_j\times\mathbf F_j = 0` exactly.  The power of the field on
    the fluid is :math:`\sum_j \mathbf F_j\cdot\mathbf u_j = -\gamma\cdot B\mathbf u`.

The constraint and its Schur complement
    the uniform part of the tension is the scene's Evans-Rawicz traction
    :math:`-2\Sigma H\mathbf n` (exactly the mobile model's, :math:`\Sigma` from the
    current area); the field adds :math:`\gamma` with zero mean,
    :math:`\sum_i w_i\gamma_i = 0`, so that the area-weighted mean tension is
    :math:`\Sigma`.  With :math:`\mathbf u_0 = \mathcal M[\mathbf f_0]` the velocity of
    the other tractions (:math:`\mathcal M` the model's linear Stokes mobility) and the
    uniform dilation rate :math:`\dot\epsilon`,

    .. math::

        \mathbf u = \mathbf u_0 - \mathcal M[W^{-1}B^T\gamma],\qquad
        B\mathbf u = \dot\epsilon\,\mathbf w,\qquad \mathbf w\cdot\gamma = 0,

    that is the bordered system

    .. math::

        \begin{pmatrix} S & \mathbf w\\ \mathbf w^T & 0\end{pmatrix}
        \begin{pmatrix}\gamma\\ \dot\epsilon\end{pmatrix} =
        \begin{pmatrix} B\mathbf u_0\\ 0\end{pmatrix},\qquad
        S = B\,\mathcal M\,W^{-1}B^T .

    :math:`S` is the discrete :math:`B G B^T` of the single layer :math:`G`: symmetric
    and positive semi-definite up to the quadrature's singular corrections.  With the
    orthogonal projection :math:`\Pi = I - \mathbf w\mathbf w^T/|\mathbf w|^2` the
    system is :math:`\Pi S\Pi\gamma = \Pi B\mathbf u_0` on :math:`\gamma\perp\mathbf w`,
    solved by GMRES (one mobility per iteration), right-preconditioned by the inverse of
    the sparse local Schur complement :math:`B\,D\,W^{-1}B^T`, :math:`D` each node's
    self-mobility (:mod:`vesiclekit.tri.incompressible_precond`), and warm started from
    the previous solve's field.  The stiff integrator's Jacobian differentiates the
    velocity with a step of :math:`10^{-6}`, which magnifies the warm start's history
    (within the tolerance) in it: a resumed run forms its Jacobian again from the warm
    start the uninterrupted run formed it with (:meth:`TensionField.begin_jacobian`,
    :meth:`TensionField.resume_state`).
    :math:`\dot\epsilon = \mathbf w\cdot B\mathbf u/|\mathbf w|^2`.
    Because :math:`\mathbf w\cdot\gamma = 0`, the field does no work on the constrained
    flow, :math:`-\gamma\cdot B\mathbf u = -\dot\epsilon\,\mathbf w\cdot\gamma = 0`:
    the energy balance of the mobile model (dissipation = the conservative forces'
    power) holds unchanged, and the energy cannot rise.

The constraint holds for the *fluid* velocity :math:`\mathbf u`, the membrane's material
velocity.  The nodes still move with its normal part and Zinchenko's passive tangential
field (:mod:`vesiclekit.tri.stabilize`); :func:`material_velocity` is the velocity a
material element follows (what conserves the cells' areas).
"""
from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from vesiclekit.errors import StepFailure, check_bool, check_choice, check_int, check_number
from vesiclekit.physics.tractions import Traction
from vesiclekit.tri.incompressible_precond import gmres_with_images


#: Right preconditioners of the Schur system (:meth:`TensionField._preconditioner`).
PRECONDITIONERS = ("local", "cells")


def face_area_gradients(points, faces) -> np.ndarray:
    r"""The gradients :math:`\partial A_f/\partial\mathbf x_k` of each face's area with
    respect to its three corners, (F, 3, 3):
    :math:`\tfrac12\hat{\mathbf n}_f\times(\mathbf x_{k+2} - \mathbf x_{k+1})`."""
    x = np.asarray(points, dtype=float)[np.asarray(faces)]          # (F, 3, 3)
    n = np.cross(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    opposite = np.roll(x, -2, axis=1) - np.roll(x, -1, axis=1)      # x_{k+2} - x_{k+1}
    return 0.5 * np.cross(n[:, None, :], opposite)


class AreaGradient:
    r"""The operator :math:`B_{ij} = \partial w_i/\partial\mathbf x_j` of the vertex-rule
    cell areas :math:`w_i = \frac13\sum_{f\ni i}A_f` and its adjoint.

    Parameters
    ----------
    points : (N, 3)
    faces : (F, 3) int, counter-clockwise about the outward normal.
    """

    def __init__(self, points, faces):
        self.faces = np.asarray(faces, dtype=np.int64)
        self.n = int(np.asarray(points).shape[0])
        self.grad = face_area_gradients(points, self.faces)

    def rates(self, u) -> np.ndarray:
        r""":math:`(B\mathbf u)_i = \dot w_i = \frac13\sum_{f\ni i}\sum_{k\in f}
        \partial_k A_f\cdot\mathbf u_k`, (N,)."""
        u = np.asarray(u, dtype=float).reshape(self.n, 3)
        face_rate = np.einsum("fkc,fkc->f", self.grad, u[self.faces])
        return np.bincount(self.faces.ravel(), weights=np.repeat(face_rate, 3) / 3.0,
                           minlength=self.n)

    def forces(self, gamma) -> np.ndarray:
        r""":math:`(B^T\gamma)_j = \sum_{f\ni j}\bar\gamma_f\,\partial_j A_f`,
        :math:`\bar\gamma_f` the mean of the face's corner values, (N, 3): the gradient
        of the work :math:`\sum_i\gamma_i w_i` (the force on the fluid is minus this)."""
        gamma = np.asarray(gamma, dtype=float)
        g_face = gamma[self.faces].mean(axis=1)
        contrib = (g_face[:, None, None] * self.grad).reshape(-1, 3)
        idx = self.faces.ravel()
        return np.stack([np.bincount(idx, weights=contrib[:, c], minlength=self.n)
                         for c in range(3)], axis=1)


def field_traction(area_gradient: AreaGradient, weights, gamma) -> np.ndarray:
    r"""The traction of the tension field, :math:`\mathbf f_j = -(B^T\gamma)_j/w_j`, (N, 3)."""
    return -area_gradient.forces(gamma) / np.asarray(weights, dtype=float)[:, None]


def with_field(traction: Traction, extra, normals) -> Traction:
    """``traction`` with the traction ``extra`` (N, 3) added: its normal component to the
    normal part (what the solver's singularity subtraction and the graded mesh's mobility
    fix act on), the tangential rest to the vector part."""
    qn = np.einsum("ij,ij->i", extra, normals)
    tangential = extra - qn[:, None] * normals
    vec = tangential if traction.vector is None else traction.vector + tangential
    return Traction(traction.normal + qn, vec, traction.sigma, traction.parts)


class TensionField:
    r"""The per-node tension field of an incompressible membrane, solved with the velocity.

    Parameters
    ----------
    mobility : callable
        ``mobility(g, traction) -> u`` (N, 3): the model's Stokes velocity of a
        :class:`~vesiclekit.physics.tractions.Traction`, linear in it.
    tol : float
        GMRES relative tolerance of the projected Schur system (module docstring).
    maxiter : int
        Largest number of GMRES iterations (restart 80).
    preconditioner : {"local", "cells"}
        The GMRES's right preconditioner: the factorised local Schur complement
        (:mod:`vesiclekit.tri.incompressible_precond`), or the scale :math:`w_i^{1/2}` of
        :math:`S`'s diagonal (the cells' linear size).
    warm_start : bool
        Start each GMRES from the previous solve's field (about half the iterations on a
        settling vesicle).  The field then depends, within the tolerance, on the solves
        before it; what a resumed run needs to repeat the uninterrupted one is carried
        (:meth:`resume_state`, :meth:`begin_jacobian`).  False: from zero, the field a
        function of the state alone.

    After :meth:`velocity`, ``last`` holds the field of the last solve: ``gamma``
    (zero-mean part, unit-g0 form), ``dilation`` (:math:`\dot\epsilon`), ``iterations``
    and ``residual`` (the constraint's relative residual); ``n_mobilities`` and
    ``n_iterations`` count the mobility applications and GMRES iterations of all solves.
    """

    def __init__(self, mobility, *, tol: float = 1e-8, maxiter: int = 2000,
                 preconditioner: str = "local", warm_start: bool = True):
        self.mobility = mobility
        self.tol = check_number("tol", tol, gt=0, lt=1)
        self.maxiter = check_int("maxiter", maxiter, ge=1)
        self.preconditioner = check_choice("preconditioner", preconditioner, PRECONDITIONERS)
        self.warm_start = check_bool("warm_start", warm_start)
        self.last = None
        self.n_mobilities = 0   # counted mobility applications (the cost)
        self.n_iterations = 0   # counted GMRES iterations
        self._warm = None
        self._jacobian_warm = None

    def _apply(self, g, traction):
        self.n_mobilities += 1
        return np.asarray(self.mobility(g, traction), dtype=float)

    def solve(self, g, traction):
        r"""``(u, gamma, dilation)``: the constrained velocity (N, 3), the zero-mean field
        :math:`\gamma` (N,) and :math:`\dot\epsilon` for the traction ``traction`` (unit-g0
        form) on the geometry ``g``."""
        B = AreaGradient(g.points, g.mesh.faces)
        w = np.asarray(g.weights, dtype=float)
        ww = float(w @ w)
        zero = np.zeros_like(w)
        blank = Traction(zero, None, 0.0, {})

        def project(v):
            return v - w * (w @ v) / ww

        def schur(z):
            """(S gamma, u) for gamma = Pi P^-1 z: the field's Schur product and the
            velocity of minus its traction, M[W^-1 B^T gamma]."""
            gamma = project(precond(z))
            u = self._apply(g, with_field(blank, -field_traction(B, w, gamma), g.normals))
            return project(B.rates(u)), u

        u0 = self._apply(g, traction)
        b = project(B.rates(u0))
        iterations = 0
        if float(np.linalg.norm(b)) == 0.0:
            gamma, u = zero, u0
        else:
            precond, unprecond = self._preconditioner(B, g.normals, w)
            x0 = None
            if self.warm_start and self._warm is not None and self._warm.shape == w.shape:
                x0 = unprecond(project(self._warm))
            z, u_field, iterations, converged = gmres_with_images(
                schur, b, tol=self.tol, restart=80, maxiter=self.maxiter, x0=x0)
            self.n_iterations += iterations
            if not converged:
                raise StepFailure(f"incompressible-membrane tension GMRES did not converge "
                                  f"in {iterations} iterations")
            gamma = project(precond(z))
            self._warm = gamma.copy() if self.warm_start else None
            u = u0 - u_field     # the field's velocity, from the Krylov vectors' own
        rates = B.rates(u)
        dilation = float(w @ rates) / ww
        residual = float(np.linalg.norm(rates - dilation * w) / max(np.linalg.norm(B.rates(u0)),
                                                                   1e-300))
        self.last = {"gamma": gamma, "dilation": dilation, "residual": residual,
                     "iterations": iterations, "points": g.points}
        return u, gamma, dilation

    # -- what a run carries (vesiclekit.dynamics.carry): with a warm start the field is a
    # function of the solves before it, and the stiff integrator's Jacobian, which
    # differentiates the velocity with a step of 1e-6, magnifies that history.  A resumed
    # run forms its Jacobian again from the warm start the uninterrupted run formed it with.
    def begin_jacobian(self) -> None:
        """Note the warm start a Jacobian is formed from (the model's ``jacobian``)."""
        self._jacobian_warm = None if self._warm is None else self._warm.copy()

    def resume_state(self) -> dict:
        """The warm starts of the next solve and of the Jacobian in use (empty without a
        warm start)."""
        if not self.warm_start:
            return {}
        return {"warm": self._warm, "jacobian_warm": getattr(self, "_jacobian_warm", None)}

    def restore_jacobian_start(self, state: dict) -> None:
        """Before the Jacobian is formed again on resuming: its warm start."""
        self._warm = self._fitting(state.get("jacobian_warm"))

    def restore_resume_state(self, state: dict) -> None:
        """After it: the warm start of the next solve."""
        self._warm = self._fitting(state.get("warm"))

    def _fitting(self, v):
        if not self.warm_start or v is None or np.ndim(v) != 1:
            return None
        return np.array(v, dtype=float)

    def _preconditioner(self, B, normals, w):
        """The right preconditioner ``z -> gamma`` of the Schur system and its inverse
        (for a warm start): the factorised local Schur complement
        (:mod:`vesiclekit.tri.incompressible_precond`), or the cells' linear size
        :math:`w_i^{1/2}`, the scale of :math:`S`'s diagonal."""
        if self.preconditioner == "local":
            from vesiclekit.tri.incompressible_precond import LocalSchur
            local = LocalSchur(B, normals, w)
            return local.solve, local.matrix.dot
        p = np.sqrt(w / w.mean())
        return (lambda z: z / p), (lambda gamma: p * gamma)

    def velocity(self, g, traction) -> np.ndarray:
        """The constrained velocity (N, 3) alone (:meth:`solve`)."""
        return self.solve(g, traction)[0]

    def tension(self, g, sigma: float, g0: float) -> np.ndarray:
        r"""The whole tension field :math:`\Sigma + g_0\gamma` (units of
        :math:`\kappa_b/R_0^2`) of the last solve, if it was on ``g``'s nodes."""
        last = self.last
        if last is None or last["points"].shape != g.points.shape or \
                not np.array_equal(last["points"], g.points):
            return None
        return float(sigma) + float(g0) * last["gamma"]


def material_velocity(model, y) -> np.ndarray:
    r"""The velocity a material element of the membrane follows at the state ``y``,
    :math:`\mathbf u - \bar u_n\mathbf n` (N, 3): the fluid velocity at the nodes less the
    discrete volume flux the node motion removes as well (flattened, as the state)."""
    ev = model.evaluate(y)
    return (ev.velocity - ev.un_mean * ev.geometry.normals).ravel()


def held_sphere_drag(g, mobility, *, viscosity_ratio: float = 1.0, tol: float = 1e-9,
                     maxiter: int = 2000) -> float:
    r"""Drag ratio :math:`F/(6\pi\mu a U)` of an incompressible membrane held in its shape,
    moving down at :math:`U = 1`: a rigid body (the validation against Stokes and Brenner).

    Unknowns: a normal traction :math:`q` (the reaction that holds the shape) and the
    zero-mean tension field :math:`\gamma`, found together by one GMRES on

    .. math::

        \mathbf n_i\cdot\mathbf u_i + \langle q\rangle = -n_{z,i},\qquad
        \Pi B\mathbf u + \mathbf w\,\frac{\mathbf w\cdot\gamma}{|\mathbf w|^2} = 0,\qquad
        \mathbf u = \mathcal M[q\mathbf n - W^{-1}B^T\gamma],

    (the mean :math:`\langle q\rangle` removes the uniform pressure, which moves nothing;
    the second term makes :math:`\mathbf w\cdot\gamma = 0`).  The field exerts no net
    force, so :math:`F_z = \sum_i w_i q_i n_{z,i}` and, in the unit-g0 form, the ratio
    is :math:`-(1+\lambda)F_z/(6\pi)` (as
    :func:`vesiclekit.tri.solver.drop_drag`, the mobile membrane's).
    """
    B = AreaGradient(g.points, g.mesh.faces)
    w = np.asarray(g.weights, dtype=float)
    nrm = np.asarray(g.normals, dtype=float)
    ww, area, n = float(w @ w), float(w.sum()), w.size
    def op(x):
        q, gamma = x[:n], x[n:]
        proj = gamma - w * (w @ gamma) / ww
        tr = with_field(Traction(q.copy(), None, 0.0, {}), field_traction(B, w, proj), nrm)
        u = np.asarray(mobility(g, tr), dtype=float)
        rates = B.rates(u)
        r1 = np.einsum("ij,ij->i", u, nrm) + (q @ w) / area
        r2 = rates - w * (w @ rates) / ww + w * (w @ gamma) / ww
        return np.concatenate([r1, r2])
    b = np.concatenate([-nrm[:, 2], np.zeros(n)])
    A = LinearOperator((2 * n, 2 * n), matvec=op, dtype=float)
    x, info = gmres(A, b, rtol=tol, atol=0.0, restart=200, maxiter=max(1, maxiter // 200))
    if info != 0:
        raise StepFailure(f"held-sphere GMRES did not converge (info {info})")
    Fz = float(np.dot(x[:n] * nrm[:, 2], w))
    return -(1.0 + float(viscosity_ratio)) * Fz / (6.0 * np.pi)
