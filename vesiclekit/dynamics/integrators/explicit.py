"""Explicit Runge-Kutta methods: the paper's RK2 and three embedded pairs.

Explicit steps are limited by stability, not accuracy, on a stiff membrane
(``dt ~ h^3`` for bending); they serve to reproduce the paper and as references
on smooth, non-stiff problems.
"""
from __future__ import annotations

import numpy as np

from vesiclekit.dynamics.events import check_state_finite
from vesiclekit.dynamics.integrators.base import Integrator, Trial, error_norm

__all__ = ["ExplicitRK", "RK2", "HeunEuler", "BogackiShampine", "DormandPrince"]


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
