r"""Time integrators for :math:`\dot{\mathbf y} = \mathbf F(t, \mathbf y)`, one interface.

The state ``y`` holds the node positions of a membrane; ``F`` is the model's
``rhs``: the boundary-integral velocities.  Every integrator here offers

``attempt(rhs, t, y, dt, f0=None) -> Trial``
    one trial step from ``(t, y)`` of size ``dt``.  ``Trial.y`` is the new
    state, ``Trial.error`` the scaled error norm (``<= 1`` means acceptable;
    always 0 for a fixed-step method) and ``Trial.f`` the rhs at the new state
    when the method got it for free (FSAL), else ``None``.
``next_dt(dt, error, accepted) -> dt``
    the step-size controller.
``initial_dt(rhs, t, y, f0)``
    a first step (Hairer, Norsett & Wanner, *Solving ODEs I*, II.4).

and :class:`Stepper` drives any of them: it rejects and shrinks trial steps
that are too inaccurate, non-finite, or fail the model's ``check`` (for
instance a trial stage that dips through the wall), applies the
``remesh``/``correct`` hooks between accepted steps, and only gives up when
the step size reaches its floor.

Which integrator when (measured numbers in ``book/time-stepping.md``):

=========  =======================================  ==========================================
name       method                                    use it for
=========  =======================================  ==========================================
``rk2``    Heun (explicit trapezoid), fixed ``dt``   reproducing the paper (its RK2); tests
``rk21``   Heun with embedded Euler, adaptive        reproducing the paper's 3D RK2, with an
                                                     error-controlled step on top
``rk32``   Bogacki-Shampine 3(2), FSAL, adaptive     non-stiff runs that need accuracy in time
                                                     (far from the wall, stiff vesicles)
``rk54``   Dormand-Prince 5(4), FSAL, adaptive       very tight tolerances on smooth problems
``ros2``   2-stage Rosenbrock-W (Verwer et al.       stiff runs at low accuracy; its error
           1999), L-stable, reused Jacobian          estimate is first order (dt ~ tol^1/2)
``ros34``  ROS34PW2 (Rang & Angermann 2005),         stiff runs: bending (explicit dt ~ h^3),
           4-stage Rosenbrock-W, order 3(2),         electrostatics near the wall, Evans-Rawicz
           L-stable, reused Jacobian                 tension; the default for the axi model
``ros34s`` ROS34PW2 with the model's structured      the 3D model's default: frozen-mobility
           Jacobian (:mod:`.rosenbrock_frozen`)      Jacobian, N x N shifted solves, W reused
=========  =======================================  ==========================================

Measured on ``paper-charged`` (axi, 49 nodes, rtol 1e-5, CPU s): ros34 1.7 s
(140 steps), ros2 6.0 s (882 steps), explicit rk21 ~4 minutes (projected: its
step is held at ~7e-4 by bending).  Keep ``rtol <= equilibrium_velocity``:
looser tolerances leave velocity noise ~ rate x rtol and never look quiet.

``"auto"`` (:func:`choose_integrator`) takes the model's attribute
``preferred_integrator`` when it has one (the 3D model: ``ros34s``, 34x fewer
steps than rk21 on paper-charged at 642 nodes, book/implicit-3d.md); else
``ros34`` when a finite-difference Jacobian is affordable (at most ~1500
unknowns, i.e. the axisymmetric model) and ``rk21`` otherwise.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vesiclekit.errors import RETRYABLE
import scipy.linalg

from vesiclekit.errors import check_choice, check_number
from vesiclekit.dynamics.events import ContactError, StepFailure, check_state_finite

#: Integrators for any rhs, accepted by :func:`make_integrator` (plus ``"auto"``).
INTEGRATORS = ("rk2", "rk21", "rk32", "rk54", "ros2", "ros34")

#: Integrators that need the model's structured ``jacobian(t, y)``: ``ros34s``, ROS34PW2
#: with the 3D model's frozen-mobility Jacobian (:mod:`vesiclekit.dynamics.rosenbrock_frozen`).
MODEL_INTEGRATORS = ("ros34s",)

#: Up to this many unknowns ``"auto"`` chooses the stiff ``ros2``.
AUTO_STIFF_MAX_UNKNOWNS = 1500


@dataclass
class Trial:
    """The outcome of one trial step."""

    y: np.ndarray
    error: float
    f: np.ndarray | None = None


def error_norm(err: np.ndarray, y0: np.ndarray, y1: np.ndarray, rtol: float, atol: float) -> float:
    r"""Scaled RMS error :math:`\sqrt{\frac1n\sum_i (e_i / (a + r\max(|y_{0,i}|, |y_{1,i}|)))^2}`.

    A step is acceptable when this is ``<= 1`` (Hairer, Norsett & Wanner I, eq. II.4.11).
    """
    scale = atol + rtol * np.maximum(np.abs(y0), np.abs(y1))
    with np.errstate(all="ignore"):
        e = float(np.sqrt(np.mean((err / scale) ** 2)))
    return e if math.isfinite(e) else math.inf


class Integrator:
    """Common part: tolerances, counters and the PI step controller.

    Parameters
    ----------
    rtol, atol : float
        Relative and absolute tolerance of the local error (positions in R0).
    dt : float or None
        Fixed-step methods: the step (t0).  Adaptive methods: the first step
        (None = estimated from the rhs).
    dt_max : float
        Largest step allowed (t0).
    safety, fac_min, fac_max : float
        Controller: ``dt_new = dt * clip(safety * err^-alpha * err_prev^beta, fac_min, fac_max)``.
    """

    name = "base"
    order = 1           # order of the propagated solution
    error_order = 0     # order of the embedded solution (0: no estimate)
    adaptive = True
    stiff = False

    def __init__(self, rtol: float = 1e-6, atol: float = 1e-8, dt: float | None = None,
                 dt_max: float = math.inf, safety: float = 0.9, fac_min: float = 0.2,
                 fac_max: float = 5.0):
        self.rtol = check_number("rtol", rtol, gt=0, lt=1)
        self.atol = check_number("atol", atol, gt=0)
        self.dt = None if dt is None else check_number("dt", dt, gt=0, unit="t0")
        self.dt_max = check_number("dt_max", dt_max, gt=0, allow_inf=True)
        self.safety, self.fac_min, self.fac_max = safety, fac_min, fac_max
        self.err_prev = 1e-4
        self.rejected_last = False
        self.nfev = 0
        self.naccept = 0
        self.nreject = 0
        self.nfail = 0      # rejections because a trial raised (NaN, wall crossing)

    # -- bookkeeping -----------------------------------------------------
    def _f(self, rhs, t, y):
        self.nfev += 1
        f = np.asarray(rhs(t, y), dtype=float)
        check_state_finite(f, "rhs")
        return f

    def stats(self) -> dict:
        """Counters: rhs evaluations, accepted and rejected steps."""
        return {"nfev": self.nfev, "naccept": self.naccept, "nreject": self.nreject,
                "nfail": self.nfail}

    def reset(self) -> None:
        """Forget the controller history (after a remesh or a resume)."""
        self.err_prev = 1e-4
        self.rejected_last = False

    def on_failure(self) -> None:
        """Called when a trial step raised (NaN, check failure)."""

    # -- controller ------------------------------------------------------
    def next_dt(self, dt: float, error: float, accepted: bool) -> float:
        r"""PI controller (Gustafsson; Hairer & Wanner II, IV.2):

        .. math:: \Delta t_{n+1} = \Delta t_n\,\mathrm{clip}\big(s\,
                  \varepsilon_n^{-0.7/k}\,\varepsilon_{n-1}^{0.4/k}\big),
                  \qquad k = \text{error\_order} + 1,

        and ``dt * max(fac_min, s eps^(-1/k))`` after a rejection (no growth
        on the step right after a rejection).
        """
        if not self.adaptive:
            # fixed step: after a shrink (a failed trial) grow back toward dt
            nominal = self.dt if self.dt is not None else dt
            return min(nominal, 2.0 * dt)
        k = self.error_order + 1
        if not accepted:
            self.rejected_last = True
            if not math.isfinite(error):
                return dt * self.fac_min
            return dt * max(self.fac_min, self.safety * error ** (-1.0 / k))
        err = max(error, 1e-10)
        fac = self.safety * err ** (-0.7 / k) * self.err_prev ** (0.4 / k)
        fac = min(self.fac_max if not self.rejected_last else 1.0, max(self.fac_min, fac))
        self.err_prev = max(err, 1e-4)
        self.rejected_last = False
        return min(dt * fac, self.dt_max)

    def initial_dt(self, rhs, t: float, y: np.ndarray, f0: np.ndarray) -> float:
        """Starting step (Hairer, Norsett & Wanner I, II.4, 'starting step size')."""
        if not self.adaptive and self.dt is not None:
            return self.dt
        if self.dt is not None:
            return min(self.dt, self.dt_max)
        scale = self.atol + self.rtol * np.abs(y)
        d0 = float(np.sqrt(np.mean((y / scale) ** 2)))
        d1 = float(np.sqrt(np.mean((f0 / scale) ** 2)))
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        try:
            f1 = self._f(rhs, t + h0, y + h0 * f0)
            d2 = float(np.sqrt(np.mean(((f1 - f0) / scale) ** 2))) / h0
        except _RECOVERABLE:
            return min(h0, self.dt_max)
        p = max(self.error_order, 1) + 1
        h1 = (max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15
              else (0.01 / max(d1, d2)) ** (1.0 / p))
        return min(100 * h0, h1, self.dt_max)

    def attempt(self, rhs, t, y, dt, f0=None) -> Trial:  # pragma: no cover - abstract
        raise NotImplementedError


class ExplicitRK(Integrator):
    r"""Explicit (embedded) Runge-Kutta method from a Butcher tableau.

    .. math:: \mathbf k_i = \mathbf F\big(t + c_i\Delta t,\;
              \mathbf y + \Delta t\sum_{j<i} a_{ij}\mathbf k_j\big),\quad
              \mathbf y_{n+1} = \mathbf y + \Delta t\sum_i b_i\mathbf k_i,\quad
              \mathbf e = \Delta t\sum_i (b_i - \hat b_i)\mathbf k_i .

    Explicit: the step is limited by stability, ``dt ~ h^3`` for bending.
    """

    def __init__(self, A, b, c, b_hat=None, *, fsal=False, **kw):
        super().__init__(**kw)
        self.A = np.asarray(A, float)
        self.b = np.asarray(b, float)
        self.c = np.asarray(c, float)
        self.e = None if b_hat is None else self.b - np.asarray(b_hat, float)
        self.fsal = fsal

    def attempt(self, rhs, t, y, dt, f0=None) -> Trial:
        s = len(self.b)
        k = np.empty((s, y.size))
        k[0] = self._f(rhs, t, y) if f0 is None else f0
        for i in range(1, s):
            yi = y + dt * (self.A[i, :i] @ k[:i])
            check_state_finite(yi, "stage")
            k[i] = self._f(rhs, t + self.c[i] * dt, yi)
        y1 = y + dt * (self.b @ k)
        check_state_finite(y1)
        if self.e is None or not self.adaptive:
            err = 0.0
        else:
            err = error_norm(dt * (self.e @ k), y, y1, self.rtol, self.atol)
        return Trial(y1, err, k[-1] if self.fsal else None)


class RK2(ExplicitRK):
    r"""The paper's second-order Runge-Kutta, Heun's method, with a fixed step:

    .. math:: \mathbf y_{n+1} = \mathbf y_n + \tfrac{\Delta t}{2}\big[\mathbf F(t_n,\mathbf y_n)
              + \mathbf F(t_n + \Delta t, \mathbf y_n + \Delta t\,\mathbf F(t_n, \mathbf y_n))\big].

    ``dt`` is fixed (``numerics.dt``, or the model's ``stable_dt``); a trial
    step that fails (NaN, wall crossing) is halved and the step grows back.
    """

    name, order, error_order, adaptive = "rk2", 2, 0, False

    def __init__(self, **kw):
        super().__init__([[0, 0], [1, 0]], [0.5, 0.5], [0, 1], None, **kw)


class HeunEuler(ExplicitRK):
    """Heun's RK2 with the embedded Euler step as error estimate: the paper's
    RK2 with an adaptive, error-controlled step (error order 1)."""

    name, order, error_order = "rk21", 2, 1

    def __init__(self, **kw):
        super().__init__([[0, 0], [1, 0]], [0.5, 0.5], [0, 1], [1.0, 0.0], **kw)


class BogackiShampine(ExplicitRK):
    """Bogacki & Shampine (1989) 3(2) pair, first-same-as-last (3 new rhs per step)."""

    name, order, error_order = "rk32", 3, 2

    def __init__(self, **kw):
        A = [[0, 0, 0, 0], [1 / 2, 0, 0, 0], [0, 3 / 4, 0, 0], [2 / 9, 1 / 3, 4 / 9, 0]]
        super().__init__(A, [2 / 9, 1 / 3, 4 / 9, 0], [0, 1 / 2, 3 / 4, 1],
                         [7 / 24, 1 / 4, 1 / 3, 1 / 8], fsal=True, **kw)


class DormandPrince(ExplicitRK):
    """Dormand & Prince (1980) 5(4) pair, first-same-as-last (6 new rhs per step)."""

    name, order, error_order = "rk54", 5, 4

    def __init__(self, **kw):
        A = np.zeros((7, 7))
        A[1, :1] = [1 / 5]
        A[2, :2] = [3 / 40, 9 / 40]
        A[3, :3] = [44 / 45, -56 / 15, 32 / 9]
        A[4, :4] = [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729]
        A[5, :5] = [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]
        A[6, :6] = [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84]
        b = A[6].copy()
        b_hat = [5179 / 57600, 0, 7571 / 16695, 393 / 640, -92097 / 339200, 187 / 2100, 1 / 40]
        super().__init__(A, b, [0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1, 1], b_hat, fsal=True, **kw)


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
    eigenvalues that make W nearly singular (measured in the tests' forced
    oscillator), and on the toy settling problem it saved nothing.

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
        k1 = scipy.linalg.lu_solve(self.lu, f0, check_finite=False)
        check_state_finite(k1, "stage")
        y_mid = y + dt * k1
        f1 = self._f(rhs, t + dt, y_mid)
        k2 = scipy.linalg.lu_solve(self.lu, f1 - 2.0 * k1, check_finite=False)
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
        return scipy.linalg.lu_solve(self.lu, r, check_finite=False)

    def _error(self, dk, y, y1):
        return error_norm(dk, y, y1, self.rtol, self.atol)


_CLASSES = {"rk2": RK2, "rk21": HeunEuler, "rk32": BogackiShampine,
            "rk54": DormandPrince, "ros2": Rosenbrock2, "ros34": Rosenbrock34}


def make_integrator(name: str, *, rtol: float = 1e-6, atol: float = 1e-8,
                    dt: float | None = None, **kw) -> Integrator:
    """Build an integrator by name (one of :data:`INTEGRATORS` or :data:`MODEL_INTEGRATORS`;
    not ``"auto"``).

    ``rk2`` needs ``dt``.
    """
    check_choice("integrator", name, INTEGRATORS + MODEL_INTEGRATORS)
    if name == "rk2" and dt is None:
        raise ValueError("integrator = 'rk2' is a fixed-step method: it needs a time step "
                         "dt > 0 (numerics.dt), or choose an adaptive integrator "
                         "('rk21', 'rk32', 'rk54', 'ros2' or 'auto')")
    if name == "ros34s":
        # its own module (it subclasses Rosenbrock34): imported when asked for
        from vesiclekit.dynamics.rosenbrock_frozen import FrozenRosenbrock34
        return FrozenRosenbrock34(rtol=rtol, atol=atol, dt=dt, **kw)
    return _CLASSES[name](rtol=rtol, atol=atol, dt=dt, **kw)


def choose_integrator(name: str, model=None, n_unknowns: int | None = None) -> str:
    """Resolve ``"auto"``: the model's ``preferred_integrator`` if it has one,
    else ``ros34`` up to :data:`AUTO_STIFF_MAX_UNKNOWNS` unknowns (a
    finite-difference Jacobian costs ``n`` rhs and pays for itself many times
    over on a stiff membrane) and ``rk21`` beyond (the 3D model: the paper's
    RK2 with an adaptive step)."""
    if name != "auto":
        check_choice("integrator", name, INTEGRATORS + MODEL_INTEGRATORS + ("auto",))
        return name
    pref = getattr(model, "preferred_integrator", None)
    if pref:
        return check_choice("preferred_integrator", pref, INTEGRATORS + MODEL_INTEGRATORS)
    if n_unknowns is not None and n_unknowns > AUTO_STIFF_MAX_UNKNOWNS:
        return "rk21"
    return "ros34"


# ---------------------------------------------------------------------------
# driving an integrator
# ---------------------------------------------------------------------------
_RECOVERABLE = RETRYABLE  # the retry policy is errors.py's


@dataclass
class StepInfo:
    """What :meth:`Stepper.advance` reports about one accepted step."""

    t: float
    dt: float
    error: float
    rejected: int
    remeshed: bool


@dataclass
class Stepper:
    r"""Advance a state with one integrator, robustly.

    Each :meth:`advance` makes one *accepted* step.  A trial step is rejected,
    and ``dt`` shrunk, when its error norm exceeds 1, when it produces a
    non-finite state, or when ``rhs`` or ``check`` raise (NaN, a stage or the
    new state crossing the wall: :class:`ContactError`).  Only when ``dt``
    falls below ``dt_min`` does the stepper give up: with the last
    :class:`ContactError` (a real contact) or with :class:`StepFailure`.
    Between accepted steps ``y <- correct(remesh(y))``.

    Parameters
    ----------
    integrator : Integrator
    rhs : callable ``rhs(t, y)``
    t, y : float, array
        Initial time and state (the state is checked first).
    remesh, correct, check : callable or None
        The model's hooks.
    dt : float or None
        First step (None: the integrator decides).
    dt_min_rel : float
        Give up when ``dt < dt_min_rel * max(1, |t|)``.
    max_rejects : int
        Consecutive rejections allowed within one step.
    """

    integrator: Integrator
    rhs: object
    t: float
    y: np.ndarray
    remesh: object = None
    correct: object = None
    check: object = None
    dt: float | None = None
    dt_min_rel: float = 1e-12
    max_rejects: int = 80
    f: np.ndarray | None = field(default=None, repr=False)
    steps: int = 0

    def __post_init__(self):
        self.y = np.array(self.y, dtype=float).ravel()
        check_state_finite(self.y, "initial state")

    def current_f(self) -> np.ndarray:
        """rhs at the current state (cached between steps when still valid)."""
        if self.f is None:
            self.f = self.integrator._f(self.rhs, self.t, self.y)
        return self.f

    def advance(self, t_stop: float = math.inf) -> StepInfo:
        """Make one accepted step, not beyond ``t_stop``; return its :class:`StepInfo`.

        Raises
        ------
        ContactError
            every trial step down to ``dt_min`` touched or crossed the wall.
        StepFailure
            no acceptable step down to ``dt_min`` for any other reason.
        """
        integ = self.integrator
        if self.dt is None:
            self.dt = integ.initial_dt(self.rhs, self.t, self.y, self.current_f())
        dt = self.dt
        if self.t + 1.01 * dt >= t_stop:  # land exactly on t_stop, no sliver step
            dt = t_stop - self.t
        dt_min = self.dt_min_rel * max(1.0, abs(self.t))
        last = None
        rejected = 0
        accepted = None
        while dt >= dt_min and rejected <= self.max_rejects:
            try:
                trial = integ.attempt(self.rhs, self.t, self.y, dt, f0=self.current_f())
                if integ.adaptive and not trial.error <= 1.0:
                    last = None
                    rejected += 1
                    integ.nreject += 1
                    dt = integ.next_dt(dt, trial.error, accepted=False)
                    continue
                y = trial.y
                changed = False
                for hook in (self.remesh, self.correct):
                    if hook is not None:
                        y2 = np.asarray(hook(y), dtype=float).ravel()
                        if y2 is not y and not np.array_equal(y2, y):
                            changed = True
                            y = y2
                if changed:
                    check_state_finite(y, "state after remesh/correct")
                if self.check is not None:
                    self.check(y)
                accepted = (trial, y, changed)
                break
            except _RECOVERABLE as exc:
                # NaN, a model error, or a stage/state through the wall: smaller step
                last = exc
                rejected += 1
                integ.nreject += 1
                integ.nfail += 1
                integ.on_failure()
                dt *= 0.25
        if accepted is None:
            if isinstance(last, ContactError):
                raise last.at_time(self.t) if not math.isfinite(last.t) else last
            why = (f"{type(last).__name__}: {last}" if last is not None
                   else "the error estimate stays above tolerance")
            raise StepFailure(f"step size fell to {dt:.3g} at t = {self.t:.6g} after "
                              f"{rejected} rejected trial steps; last problem: {why}")
        trial, y, changed = accepted
        integ.naccept += 1
        self.steps += 1
        self.t = self.t + dt
        self.f = None if changed else trial.f
        if y.size != self.y.size and hasattr(integ, "invalidate"):
            integ.invalidate()
        self.y = y
        self.dt = integ.next_dt(dt, trial.error, accepted=True)
        return StepInfo(self.t, dt, trial.error, rejected, changed)


def integrate(integrator: Integrator, rhs, t0: float, y0, t1: float, *, remesh=None,
              correct=None, check=None, dt: float | None = None, max_steps: int = 10**7):
    """Integrate from ``t0`` to ``t1`` with :class:`Stepper`; return ``(t, y)`` arrays
    at the accepted steps (``t`` includes ``t0``)."""
    st = Stepper(integrator, rhs, t0, y0, remesh=remesh, correct=correct, check=check,
                 dt=dt if dt is not None else integrator.dt)
    ts, ys = [st.t], [st.y.copy()]
    while st.t < t1 - 1e-14 * max(1.0, abs(t1)):
        if st.steps >= max_steps:
            raise StepFailure(f"max_steps = {max_steps} reached at t = {st.t:.6g}")
        st.advance(t1)
        ts.append(st.t)
        ys.append(st.y.copy())
    return np.array(ts), np.array(ys)


def fixed_steps(integrator: Integrator, rhs, t0: float, y0, t1: float, n: int) -> np.ndarray:
    """``n`` equal steps of any integrator (error control off); returns the final state.

    Used to measure the order of convergence of each method.
    """
    y = np.array(y0, dtype=float)
    dt = (t1 - t0) / n
    f = None
    for i in range(n):
        trial = integrator.attempt(rhs, t0 + i * dt, y, dt, f0=f)
        y, f = trial.y, trial.f
    return y
