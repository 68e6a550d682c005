"""Linearly implicit Rosenbrock-W methods for stiff membranes: ROS2 and ROS34PW2.

A W-method keeps its order for any matrix in place of the Jacobian, so one
Jacobian (the model's, or forward differences) is reused over many steps; only
the stability margin depends on how close it is.
"""
from __future__ import annotations

import math

import numpy as np
import scipy.linalg
import scipy.linalg.lapack

from vesiclekit.dynamics.events import check_state_finite
from vesiclekit.dynamics.integrators.base import Integrator, Trial, error_norm

__all__ = ["Rosenbrock2", "Rosenbrock34"]


def lu_solve(lu_and_piv, b):
    """``scipy.linalg.lu_solve(lu_and_piv, b, check_finite=False)``: the same LAPACK
    ``getrs``, called directly (a stage solve is a few microseconds of arithmetic, and
    the wrapper's argument handling cost twice that)."""
    lu, piv = lu_and_piv
    b = np.asarray(b)
    if lu.dtype == np.float64 and b.dtype == np.float64:
        getrs = scipy.linalg.lapack.dgetrs
    else:
        getrs, = scipy.linalg.lapack.get_lapack_funcs(("getrs",), (lu, b))
    x, info = getrs(lu, piv, b, trans=0, overwrite_b=False)
    if info != 0:
        raise ValueError(f"illegal value in argument {-info} of the LAPACK getrs")
    return x


class Rosenbrock2(Integrator):
    r"""ROS2, the two-stage L-stable Rosenbrock-W method of Verwer, Spee, Blom &
    Hundsdorfer (SIAM J. Sci. Comput. 20, 1999), for stiff problems:

    .. math:: W = I - \gamma\Delta t\,J,\qquad \gamma = 1 + 1/\sqrt 2,

              W\mathbf k_1 = \mathbf F(t_n, \mathbf y_n),\qquad
              W\mathbf k_2 = \mathbf F(t_n + \Delta t, \mathbf y_n + \Delta t\,\mathbf k_1) - 2\mathbf k_1,

              \mathbf y_{n+1} = \mathbf y_n + \tfrac32\Delta t\,\mathbf k_1 + \tfrac12\Delta t\,\mathbf k_2 .

    It is second order for *any* matrix ``J`` (a W-method), so the Jacobian
    ``J ~ dF/dy`` can be a finite-difference approximation that is reused
    over many steps; only stability depends on it being close.  The error
    estimate compares with the embedded linearly implicit Euler step
    :math:`\mathbf y_n + \Delta t\,\mathbf k_1`:
    :math:`\mathbf e = \tfrac12\Delta t(\mathbf k_1 + \mathbf k_2)`.

    Cost per step: 2 rhs, one LU of ``W`` (``n^3/3`` flops, ~2 ms at n = 400)
    and 2 triangular solves.  A fresh Jacobian costs ``n`` rhs; it is
    recomputed after a failed trial or a second rejection in a row (if it is
    not fresh), after
    ``jac_max_age`` accepted steps, or when the state size changes.
    Optionally (``broyden=True``) it follows the state between refreshes by
    Broyden rank-one updates; off by default: on non-autonomous or strongly
    rotating problems the secant update can give J spurious positive
    eigenvalues that make W nearly singular (the forced oscillator of
    tests/test_dynamics_integrators.py shows it), and a settling problem, whose
    Jacobian changes slowly, gains little from it.

    Parameters
    ----------
    jac : callable, optional
        ``jac(t, y) -> (n, n)`` exact Jacobian; default: forward differences.
    jac_max_age : int
        Accepted steps before the Jacobian is refreshed anyway.
    broyden : bool
        Update the Jacobian between refreshes by Broyden's secant formula
        (default False, see above).
    """

    name, order, error_order, stiff = "ros2", 2, 1, True
    uses_jacobian = True
    gamma = 1.0 + 1.0 / math.sqrt(2.0)

    def __init__(self, jac=None, jac_max_age: int = 40, broyden: bool = False, **kw):
        kw.setdefault("fac_max", 4.0)
        super().__init__(**kw)
        self.jac = jac
        self.broyden = bool(broyden)
        self._last = None
        self._rejects_in_row = 0
        self.jac_max_age = int(jac_max_age)
        self.J = None
        self.J_age = 0
        self.lu = None
        self.lu_dt = None
        self.njev = 0
        self.nlu = 0
        self._refresh = True

    def stats(self) -> dict:
        s = super().stats()
        s.update(njev=self.njev, nlu=self.nlu)
        return s

    def resume_state(self) -> dict:
        """The controller's state and where the Jacobian in use was formed (the state
        ``jac_y`` at ``jac_t``), its age and the step its ``W`` was factored at: a
        resumed run forms the same ``J`` and ``W`` again (:meth:`restore_state`)."""
        out = super().resume_state()
        out["rejects_in_row"] = self._rejects_in_row
        if self.J is not None and not self._refresh and getattr(self, "_J_at", None):
            out.update(jac_t=self._J_at[0], jac_y=self._J_at[1], J_age=self.J_age,
                       lu_dt=self.lu_dt)
        return out

    def restore_state(self, state: dict, rhs=None) -> None:
        super().restore_state(state, rhs)
        self._rejects_in_row = int(state.get("rejects_in_row", 0))
        if "jac_y" not in state or rhs is None:
            self._refresh = True
            return
        t = float(state["jac_t"])
        y = np.asarray(state["jac_y"], dtype=float).ravel()
        # forming it again is work done (counted as every evaluation is)
        f0 = self._f(rhs, t, y) if self.jac is None else None
        self._refresh = True
        self.J = None
        self._prepare(rhs, t, y, float(state["lu_dt"]), f0)
        self._last = None
        self.J_age = int(state["J_age"])

    def invalidate(self) -> None:
        """Drop the Jacobian (it will be recomputed on the next step)."""
        self._refresh = True

    def on_failure(self) -> None:
        if self.J_age > 0:
            self._refresh = True

    def next_dt(self, dt, error, accepted):
        if not accepted:
            # one rejection is usually just a step too long for the accuracy; a second
            # one in a row, with an old Jacobian, points at the Jacobian
            self._rejects_in_row += 1
            if self._rejects_in_row >= 2 and self.J_age > 0:
                self._refresh = True
        else:
            self._rejects_in_row = 0
            self.J_age += 1
            if self.J_age >= self.jac_max_age:
                self._refresh = True
        return super().next_dt(dt, error, accepted)

    def _jacobian(self, rhs, t, y, f0):
        r"""Forward differences :math:`J_{:,j} = (\mathbf F(\mathbf y + \delta_j\mathbf e_j)
        - \mathbf F(\mathbf y))/\delta_j`, :math:`\delta_j = \sqrt{\epsilon}\max(|y_j|, 10^{-3}... )`."""
        self.njev += 1
        if self.jac is not None:
            return np.asarray(self.jac(t, y), dtype=float)
        n = y.size
        J = np.empty((n, n))
        typical = max(float(np.max(np.abs(y))), 1e-3) if n else 1.0
        for j in range(n):
            delta = math.sqrt(np.finfo(float).eps) * max(abs(y[j]), 1e-2 * typical)
            yj = y.copy()
            yj[j] += delta
            delta = yj[j] - y[j]  # the increment actually representable
            J[:, j] = (self._f(rhs, t, yj) - f0) / delta
        return J

    def _prepare(self, rhs, t, y, dt, f0):
        r"""Refresh the Jacobian if asked to, else update it by Broyden's rank-one
        secant formula from the last accepted state,

        .. math:: J \leftarrow J + \frac{(\Delta\mathbf F - J\Delta\mathbf y)\,
                  \Delta\mathbf y^T}{\Delta\mathbf y^T\Delta\mathbf y},

        so that J follows the state along the direction it moves in (free: a
        W-method keeps its order for any J); then factor W = I - gamma dt J."""
        if self._refresh or self.J is None or self.J.shape[0] != y.size:
            self._J_at = (float(t), np.array(y, dtype=float))   # for resume_state
            self.J = self._jacobian(rhs, t, y, f0)
            check_state_finite(self.J, "Jacobian")
            self.J_age = 0
            self.lu = None
            self._refresh = False
        elif self.broyden and self._last is not None and self._last[0].shape == y.shape:
            dy = y - self._last[0]
            dd = float(dy @ dy)
            if dd > 0 and self._last[0] is not y:
                r = (f0 - self._last[1]) - self.J @ dy
                if np.all(np.isfinite(r)):
                    self.J += np.outer(r / dd, dy)
                    self.lu = None
        self._last = (y, f0)
        if self.lu is None or self.lu_dt != dt:
            W = np.eye(y.size) - (self.gamma * dt) * self.J
            self.lu = scipy.linalg.lu_factor(W, check_finite=False)
            self.lu_dt = dt
            self.nlu += 1

    def attempt(self, rhs, t, y, dt, f0=None) -> Trial:
        f0 = self._f(rhs, t, y) if f0 is None else f0
        self._prepare(rhs, t, y, dt, f0)
        k1 = lu_solve(self.lu, f0)
        check_state_finite(k1, "stage")
        y_mid = y + dt * k1
        f1 = self._f(rhs, t + dt, y_mid)
        k2 = lu_solve(self.lu, f1 - 2.0 * k1)
        y1 = y + dt * (1.5 * k1 + 0.5 * k2)
        check_state_finite(y1)
        err = error_norm(0.5 * dt * (k1 + k2), y, y1, self.rtol, self.atol)
        return Trial(y1, err, None)


class Rosenbrock34(Rosenbrock2):
    r"""ROS34PW2, the four-stage Rosenbrock-W method of Rang & Angermann (BIT 45, 2005):
    order 3 with an embedded order-2 solution, L-stable and stiffly accurate,
    designed for stiff parabolic problems with an approximate Jacobian.

    In Hairer & Wanner's form, with :math:`W = I - \gamma\Delta t\,J`:

    .. math:: W\,\mathbf k_i = \Delta t\,\mathbf F\Big(t + c_i\Delta t,\;
              \mathbf y_n + \sum_{j<i}\alpha_{ij}\mathbf k_j\Big)
              + \Delta t\,J\sum_{j<i}\gamma_{ij}\mathbf k_j,\qquad
              \mathbf y_{n+1} = \mathbf y_n + \sum_i b_i\mathbf k_i,

    error :math:`\sum_i (b_i - \hat b_i)\mathbf k_i`.  Its error estimate is
    of order 2 (ROS2's is of order 1), so at a tolerance ``tol`` it takes steps
    ``~ tol^(1/3)`` instead of ``~ tol^(1/2)``: many fewer steps for 4 rhs
    each.  The rhs is taken as autonomous (``dF/dt`` is neglected, true for
    every vesiclekit model) unless ``autonomous=False``, when ``dF/dt`` is
    estimated by a forward difference (one more rhs per step).
    """

    name, order, error_order = "ros34", 3, 2
    gamma = 4.3586652150845900e-1
    alpha = np.array([[0, 0, 0, 0],
                      [8.7173304301691801e-1, 0, 0, 0],
                      [8.4457060015369423e-1, -1.1299064236484185e-1, 0, 0],
                      [0, 0, 1, 0]])
    gammas = np.array([[0, 0, 0, 0],
                       [-8.7173304301691801e-1, 0, 0, 0],
                       [-9.0338057013044082e-1, 5.4180672388095326e-2, 0, 0],
                       [2.4212380706095346e-1, -1.2232505839045147, 5.4526025533510214e-1, 0]])
    b = np.array([2.4212380706095346e-1, -1.2232505839045147, 1.5452602553351020,
                  4.3586652150845900e-1])
    b_hat = np.array([3.7810903145819369e-1, -9.6042292212423178e-2, 0.5,
                      2.1793326075422950e-1])

    def __init__(self, jac=None, jac_max_age: int = 40, autonomous: bool = True,
                 broyden: bool = False, **kw):
        super().__init__(jac=jac, jac_max_age=jac_max_age, broyden=broyden, **kw)
        self.autonomous = autonomous
        self.c = self.alpha.sum(axis=1)
        self.gamma_sum = self.gammas.sum(axis=1) + self.gamma

    def attempt(self, rhs, t, y, dt, f0=None) -> Trial:
        f0 = self._f(rhs, t, y) if f0 is None else f0
        self._prepare(rhs, t, y, dt, f0)
        ft = None
        if not self.autonomous:
            eps = math.sqrt(np.finfo(float).eps) * max(1.0, abs(t))
            ft = (self._f(rhs, t + eps, y) - f0) / eps
        s = len(self.b)
        k = np.zeros((s, y.size))
        for i in range(s):
            if i == 0:
                fi = f0
            else:
                yi = y + self.alpha[i, :i] @ k[:i]
                check_state_finite(yi, "stage")
                fi = self._f(rhs, t + self.c[i] * dt, yi)
            r = dt * fi
            if i > 0:
                r = r + self._jacobian_dt(dt) * (self.J @ (self.gammas[i, :i] @ k[:i]))
            if ft is not None:
                r = r + self.gamma_sum[i] * dt * dt * ft
            k[i] = self._solve_w(r)
            check_state_finite(k[i], "stage")
        y1 = y + self.b @ k
        check_state_finite(y1)
        return Trial(y1, self._error((self.b - self.b_hat) @ k, y, y1), None)

    # the three places where a W-method with a structured, reused W differs
    # (vesiclekit.dynamics.rosenbrock_frozen): which dt multiplies J in the stages,
    # how W is solved, and what the error is measured against
    def _jacobian_dt(self, dt):
        return dt

    def _solve_w(self, r):
        return lu_solve(self.lu, r)

    def _error(self, dk, y, y1):
        return error_norm(dk, y, y1, self.rtol, self.atol)
