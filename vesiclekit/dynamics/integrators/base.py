"""The common part of every integrator: trial steps, error norm, step-size control.

An integrator is a subclass of :class:`Integrator` that sets the class attributes
(``name``, ``order``, ``error_order``, ``adaptive``, ``stiff``, ``uses_jacobian``,
``needs_jacobian``) and implements :meth:`Integrator.attempt`; it may refine
:meth:`~Integrator.next_dt`, :meth:`~Integrator.on_failure`,
:meth:`~Integrator.invalidate` and :meth:`~Integrator.stats`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vesiclekit.dynamics.events import check_state_finite
from vesiclekit.errors import RETRYABLE, check_number

__all__ = ["Trial", "error_norm", "Integrator"]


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

    #: The name :func:`~vesiclekit.dynamics.integrators.make_integrator` knows it by.
    name = "base"
    #: Order of the propagated solution.
    order = 1
    #: Order of the embedded solution (0: no error estimate).
    error_order = 0
    #: False for a fixed-step method: it needs ``dt``.
    adaptive = True
    #: Stable for stiff problems (the run loop then does not cap ``dt`` by the model's
    #: explicit step limit).
    stiff = False
    #: Accepts ``jac=`` (the model's ``jacobian(t, y)`` is passed when it has one).
    uses_jacobian = False
    #: Cannot run without the model's ``jacobian(t, y)``.
    needs_jacobian = False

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
        self.nsway = 0      # steps found parked on a stability limit (Stepper's SwayGuard)

    # -- bookkeeping -----------------------------------------------------
    def _f(self, rhs, t, y):
        self.nfev += 1
        f = np.asarray(rhs(t, y), dtype=float)
        check_state_finite(f, "rhs")
        return f

    def stats(self) -> dict:
        """Counters: rhs evaluations, accepted and rejected steps."""
        return {"nfev": self.nfev, "naccept": self.naccept, "nreject": self.nreject,
                "nfail": self.nfail, "nsway": self.nsway}

    def on_failure(self) -> None:
        """Called when a trial step raised (NaN, check failure)."""

    def resume_state(self) -> dict:
        """What the integrator carries from one accepted step to the next (the
        controller's last error, the step cap): a checkpoint keeps it, so that a
        resumed run takes the steps the uninterrupted one takes.  Values are numbers
        or arrays (:meth:`restore_state` takes them back)."""
        return {"err_prev": self.err_prev, "rejected_last": self.rejected_last,
                "dt_max": self.dt_max}

    def restore_state(self, state: dict, rhs=None) -> None:
        """Take back a :meth:`resume_state` (``rhs``: the model's, for what must be
        formed again)."""
        self.err_prev = float(state.get("err_prev", self.err_prev))
        self.rejected_last = bool(state.get("rejected_last", self.rejected_last))
        self.dt_max = float(state.get("dt_max", self.dt_max))

    def invalidate(self) -> None:
        """Called when the state changes size (a remesh): drop what depends on it."""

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
        except RETRYABLE:
            return min(h0, self.dt_max)
        p = max(self.error_order, 1) + 1
        h1 = (max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15
              else (0.01 / max(d1, d2)) ** (1.0 / p))
        return min(100 * h0, h1, self.dt_max)

    def attempt(self, rhs, t, y, dt, f0=None) -> Trial:  # pragma: no cover - abstract
        raise NotImplementedError
