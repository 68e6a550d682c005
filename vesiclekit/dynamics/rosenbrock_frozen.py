r"""ROS34PW2 with a structured, frozen Jacobian: stiff steps for the 3D model.

The 3D membrane is stiff through bending (explicit steps :math:`\Delta t \sim h^3`
in the node spacing ``h``), tension and the electrostatic pressure, all acting through
the single-layer operator.  This integrator is the Rosenbrock-W method ROS34PW2
(:class:`vesiclekit.dynamics.integrators.rosenbrock.Rosenbrock34`: order 3, embedded order 2,
L-stable) with two changes that make it affordable for thousands of nodes:

* the Jacobian is whatever the model's ``jacobian(t, y)`` returns, used only through
  ``J @ v`` and ``J.shifted_solver(c) -> (r -> (I - cJ)^{-1} r)``.  For the 3D model
  that is the frozen-mobility linearisation of the normal motion
  (:class:`vesiclekit.tri.implicit.NormalLinearisation`), whose shifted systems are
  N x N instead of 3N x 3N; a plain matrix works too (dense LU);
* ``W = I - \gamma\,\Delta t_W J`` is factored at a step ``\Delta t_W`` and reused while
  :math:`\Delta t/\Delta t_W` stays within ``refactor_band``.  The method then uses
  :math:`J' = (\Delta t_W/\Delta t) J` in place of ``J`` -- still a W-method, of order 3
  for any matrix, so nothing is lost but a little of the stability margin of an
  exact Jacobian;
* the stages are solved in the variables :math:`\mathbf u = \Gamma\mathbf k`
  (:meth:`FrozenRosenbrock34._transformed_tableau`), which need no product with ``J``.

Error control, rejections, refreshing the Jacobian after failures or
``jac_max_age`` accepted steps: as
:class:`~vesiclekit.dynamics.integrators.rosenbrock.Rosenbrock2`.  Registered as
``ros34s`` in :data:`vesiclekit.dynamics.integrators.registry.REGISTERED`.
"""
from __future__ import annotations

import os

import numpy as np
import scipy.linalg

from vesiclekit.config import blas_threads
from vesiclekit.errors import ParameterError
from vesiclekit.dynamics.events import check_state_finite
from vesiclekit.dynamics.integrators.base import Trial, error_norm
from vesiclekit.dynamics.integrators.rosenbrock import Rosenbrock34




def serial_blas():
    """A context in which BLAS/LAPACK run on one thread (:func:`vesiclekit.config.blas_threads`).

    The stiff step's dense work (an N x N LU, triangular solves, products) is small
    enough that OpenBLAS's threads cost more than they bring: beside other busy
    processes a 642 x 642 LU takes ~20 times the CPU time on two threads that it takes
    on one, and their spinning takes cores from the numba kernels between calls.
    ``VESICLEKIT_STIFF_BLAS_THREADS=k`` sets another count (0: BLAS's own), for a
    quiet machine and thousands of nodes, where a threaded LU can pay."""
    threads = int(os.environ.get("VESICLEKIT_STIFF_BLAS_THREADS", "1"))
    return blas_threads(threads if threads > 0 else None)


class _DenseJacobian:
    """A plain matrix with the interface of the structured Jacobians."""

    def __init__(self, J):
        self.J = np.asarray(J, dtype=float)

    def __matmul__(self, v):
        return self.J @ v

    def shifted_solver(self, c):
        lu = scipy.linalg.lu_factor(np.eye(self.J.shape[0]) - c * self.J, check_finite=False)
        return lambda r: scipy.linalg.lu_solve(lu, r, check_finite=False)


class FrozenRosenbrock34(Rosenbrock34):
    r"""ROS34PW2 (Rang & Angermann 2005) with a structured Jacobian and a reused ``W``.

    Parameters
    ----------
    jac : callable
        ``jac(t, y)`` -> an object with ``@`` and ``shifted_solver(c)`` (for instance
        :meth:`vesiclekit.tri.model.TriModel.jacobian`) or an (n, n) array.
    jac_max_age : int
        Accepted steps before the Jacobian is formed again.
    refactor_band : (float, float)
        ``W`` is factored again when :math:`\Delta t/\Delta t_W` leaves this interval
        (default 0.3 to 2: the step controller's usual changes and a rejection or two
        keep the factorisation; at a few thousand nodes the LU is the dearest part of
        a step).  The ends are not symmetric: a step shorter than :math:`\Delta t_W`
        works with :math:`J' = sJ`, :math:`s = \Delta t_W/\Delta t > 1`, which only damps
        the stiffest modes less (ROS34PW2's amplification as :math:`\lambda\Delta t\to
        -\infty` is -0.71 at s = 2, -0.45 at s = 3.3, -0.12 at s = 5), while a longer one
        (s < 1) soon amplifies them (-0.21 at s = 0.67, -1.3 at s = 0.6, -6.5 at s = 0.5):
        the upper end trades a few rejected steps for fewer factorisations.
    length_scale : float
        The error of a coordinate is measured against
        ``atol + rtol max(|y_i|, length_scale)``: node coordinates pass through zero on
        every closed membrane, and a tolerance relative to a coordinate near 0 asks for
        1e-8 R0 there, which would hold the step far below what the settling needs.
        Default 1 (R0, the vesicle's radius).
    """

    name = "ros34s"
    needs_jacobian = True

    def __init__(self, jac=None, jac_max_age: int = 20, refactor_band=(0.3, 2.0),
                 length_scale: float = 1.0, **kw):
        if jac is None:
            raise ParameterError("integrator = 'ros34s' needs a model with a jacobian(t, y) "
                             "method (the 3D model has one); choose 'ros34' or 'rk21'")
        super().__init__(jac=jac, jac_max_age=jac_max_age, **kw)
        self.refactor_band = (float(refactor_band[0]), float(refactor_band[1]))
        self.solve = None
        self.length_scale = float(length_scale)

    def _transformed_tableau(self):
        r"""The method in the variables :math:`\mathbf u = \Gamma\mathbf k` (Hairer &
        Wanner, *Solving ODEs II*, IV.7): with :math:`M = \Delta t_W J` (the matrix of
        the factored ``W = I - \gamma M``) the stages
        :math:`\mathbf k_i - M\sum_{j\le i}\Gamma_{ij}\mathbf k_j = \Delta t\,\mathbf F_i`
        become

        .. math:: W\mathbf u_i = \gamma\Big(\Delta t\,\mathbf F\big(\mathbf y +
                  \sum_{j<i} a_{ij}\mathbf u_j\big) + \sum_{j<i} c_{ij}\mathbf u_j\Big),
                  \qquad a = \alpha\Gamma^{-1},\quad c = -\Gamma^{-1}\ (j < i),

        :math:`\mathbf y_{n+1} = \mathbf y_n + b\,\Gamma^{-1}\mathbf u`: the same
        step, without a product with ``J`` per stage."""
        tab = getattr(self, "_tableau", None)
        if tab is None:
            G = self.gammas + self.gamma * np.eye(len(self.b))
            Gi = np.linalg.inv(G)
            a = self.alpha @ Gi
            c = -np.tril(Gi, -1)
            tab = self._tableau = (a, c, self.b @ Gi, (self.b - self.b_hat) @ Gi)
        return tab

    def attempt(self, rhs, t, y, dt, f0=None):
        with serial_blas():
            if not self.autonomous:
                return super().attempt(rhs, t, y, dt, f0)
            f0 = self._f(rhs, t, y) if f0 is None else f0
            self._prepare(rhs, t, y, dt, f0)
            a, c, m, e = self._transformed_tableau()
            s = len(self.b)
            u = np.zeros((s, y.size))
            for i in range(s):
                if i == 0:
                    fi = f0
                else:
                    yi = y + a[i, :i] @ u[:i]
                    check_state_finite(yi, "stage")
                    fi = self._f(rhs, t + self.c[i] * dt, yi)
                r = dt * fi
                if i > 0:
                    r = r + c[i, :i] @ u[:i]
                u[i] = self._solve_w(self.gamma * r)
                check_state_finite(u[i], "stage")
            y1 = y + m @ u
            check_state_finite(y1)
            return Trial(y1, self._error(e @ u, y, y1), None)

    def _prepare(self, rhs, t, y, dt, f0):
        if self._refresh or self.J is None or self.J.shape[0] != y.size:
            self.njev += 1
            self._J_at = (float(t), np.array(y, dtype=float))   # for resume_state
            J = self.jac(t, y)
            if isinstance(J, np.ndarray):
                check_state_finite(J, "Jacobian")
                J = _DenseJacobian(J)
            self.J = J
            if not hasattr(self.J, "shape"):
                self.J.shape = (y.size, y.size)
            self.J_age = 0
            self.solve = None
            self._refresh = False
        lo, hi = self.refactor_band
        if self.solve is None or not (lo <= dt / self.lu_dt <= hi):
            self.solve = self.J.shifted_solver(self.gamma * dt)
            self.lu_dt = dt
            self.nlu += 1

    def _jacobian_dt(self, dt):
        # dt J' = dt_W J: the matrix the reused W was factored with
        return self.lu_dt

    def _solve_w(self, r):
        return self.solve(r)

    def _error(self, dk, y, y1):
        # positions: relative to the size of the body (R0 = 1), not to each coordinate,
        # which passes through 0 on every vesicle (scale atol there, 1e-8 R0)
        floor = np.full_like(y, self.length_scale)
        return error_norm(dk, floor, np.maximum(np.abs(y), np.abs(y1)), self.rtol, self.atol)
