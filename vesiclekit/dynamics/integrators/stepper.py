"""Driving an integrator: accepted steps, rejections, hooks, and the give-up rule.

:class:`Stepper` works with any :class:`~vesiclekit.dynamics.integrators.base.Integrator`.
It retries a trial step with a smaller ``dt`` on an error estimate above
tolerance and on the failures listed in :data:`vesiclekit.errors.RETRYABLE` (a
stage through the wall, a non-finite state, a failed model check, a singular
linear system); any other exception propagates.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vesiclekit.dynamics.events import check_state_finite
from vesiclekit.dynamics.integrators.base import Integrator
from vesiclekit.errors import RETRYABLE, ContactError, StepFailure

__all__ = ["StepInfo", "Stepper", "SwayGuard", "integrate", "fixed_steps"]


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

    A remesh that redistributes the nodes changes what each unknown means, so
    a Jacobian kept from before it belongs to other coordinates.  A model says
    so through a ``layout_version`` attribute (the owner of the ``remesh`` hook,
    or ``layout_version`` given here as a callable): when the count moves during
    an accepted step the integrator's Jacobian is dropped
    (:meth:`~vesiclekit.dynamics.integrators.base.Integrator.invalidate`), as on
    a change of the state size.  Small node motions that keep the meaning of
    the unknowns (a volume correction, a relaxation toward the film) leave the
    count alone.

    **A step parked on a stability limit.**  An adaptive method whose stability
    region ends at a finite step (an explicit pair; a W-method whose ``J`` leaves a
    mode out) lets its error controller drift to that end: where a mode's
    amplification is -1, the mode neither grows nor decays, the error estimate
    stays at the controller's target and the state sways with period two, at
    speeds far above any equilibrium threshold, for as long as the run goes.
    Overdamped (Stokes) dynamics have no oscillation of their own, let alone one
    locked to the step sequence, so :class:`SwayGuard` watches the accepted
    increments: ``sway_steps`` (8) in a row, each reversing the last
    (:math:`\cos\angle(\Delta y_n, \Delta y_{n-1}) < -1/2`), with no rejection and no
    redistribution between them, is a parked step.  The stepper then drops the
    integrator's Jacobian and caps the step at half the parked one, inside the
    stability region, where the swaying mode decays; the cap is lifted slowly
    (by 2% per accepted step after ``sway_steps`` quiet ones).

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
    layout_version : callable or None
        ``layout_version() -> int``, the number of node redistributions so far
        (default: the ``layout_version`` attribute of the ``remesh`` hook's model,
        when it has one).
    sway_steps : int
        Reversing increments in a row that mark a parked step (0: no guard).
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
    layout_version: object = None
    sway_steps: int = 8

    def __post_init__(self):
        self.y = np.array(self.y, dtype=float).ravel()
        check_state_finite(self.y, "initial state")
        self.sway = SwayGuard(self.sway_steps)
        if self.layout_version is None:
            owner = getattr(self.remesh, "__self__", None)
            if isinstance(getattr(owner, "layout_version", None), int):
                self.layout_version = lambda: owner.layout_version

    def _remeshes(self) -> int:
        return 0 if self.layout_version is None else int(self.layout_version())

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
        dt = min(self.dt, self.sway.cap)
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
                count = self._remeshes()
                for hook in (self.remesh, self.correct):
                    if hook is not None:
                        y2 = np.asarray(hook(y), dtype=float).ravel()
                        if y2 is not y and not np.array_equal(y2, y):
                            changed = True
                            y = y2
                redistributed = self._remeshes() != count
                if changed:
                    check_state_finite(y, "state after remesh/correct")
                if self.check is not None:
                    self.check(y)
                accepted = (trial, y, changed, redistributed)
                break
            except RETRYABLE as exc:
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
        trial, y, changed, redistributed = accepted
        integ.naccept += 1
        self.steps += 1
        self.t = self.t + dt
        self.f = None if changed else trial.f
        if redistributed or y.size != self.y.size:
            integ.invalidate()
        step = trial.y - self.y if trial.y.size == self.y.size else None
        if self.sway.parked(step, dt, clean=(rejected == 0 and not redistributed)):
            integ.nsway += 1
            integ.invalidate()
        self.y = y
        self.dt = integ.next_dt(dt, trial.error, accepted=True)
        return StepInfo(self.t, dt, trial.error, rejected, changed)


class SwayGuard:
    r"""Detect a step parked where a mode's amplification is -1, and cap the step below it.

    ``parked(step, dt, clean)`` is called with each accepted increment
    :math:`\Delta y_n` (before remesh and correction) and returns True when the last
    ``n`` clean increments each reversed the one before,
    :math:`\Delta y_n\cdot\Delta y_{n-1} < -\tfrac12|\Delta y_n||\Delta y_{n-1}|`;
    :attr:`cap` is then half the parked step.  An increment after a rejection or a
    redistribution starts the count again.  After ``n`` accepted steps without a
    reversal the cap grows by 2% per step (the stability limit moves with the state), but
    only up to a *ceiling*, ``below`` (0.8) of the smallest parked step, above which it
    creeps by ``creep`` (0.05%) per quiet step: lifted to the parked step again, the cap
    would let the step controller climb back onto the limit, the mode grows until the next
    detection, and a state at rest would burst every few tens of steps (a 1 um vesicle at
    level 2 every 1.6 t0, each burst of node speeds resetting the equilibrium window).
    """

    def __init__(self, n: int = 8, shrink: float = 0.5, relax: float = 1.02,
                 below: float = 0.8, creep: float = 1.0005):
        self.n = int(n)
        self.shrink, self.relax = shrink, relax
        self.below, self.creep = below, creep
        self.ceiling = math.inf
        self.cap = math.inf
        self.count = 0
        self.quiet = 0
        self.detections = 0
        self._last = None

    def resume_state(self) -> dict:
        """The guard's count, cap and last increment (a checkpoint keeps them)."""
        out = {"sway_cap": self.cap, "sway_ceiling": self.ceiling,
               "sway_count": self.count, "sway_quiet": self.quiet,
               "sway_detections": self.detections}
        if self._last is not None:
            out["sway_last"] = self._last
        return out

    def restore_state(self, state: dict) -> None:
        self.cap = float(state.get("sway_cap", self.cap))
        self.ceiling = float(state.get("sway_ceiling", self.ceiling))
        self.count = int(state.get("sway_count", self.count))
        self.quiet = int(state.get("sway_quiet", self.quiet))
        self.detections = int(state.get("sway_detections", self.detections))
        last = state.get("sway_last")
        self._last = None if last is None else np.array(last, dtype=float)

    def parked(self, step, dt: float, clean: bool = True) -> bool:
        if self.n <= 0 or step is None:
            return False
        last, self._last = self._last, np.asarray(step, dtype=float).copy()
        reversed_ = False
        if clean and last is not None and last.shape == step.shape:
            a, b = float(np.linalg.norm(step)), float(np.linalg.norm(last))
            reversed_ = a > 0 and b > 0 and float(step @ last) < -0.5 * a * b
        self.count = self.count + 1 if reversed_ else 0
        if self.count >= self.n:
            self.cap = self.shrink * dt
            self.ceiling = min(self.ceiling, self.below * dt)
            self.count = 0
            self.quiet = 0
            self.detections += 1
            return True
        self.quiet = 0 if reversed_ else self.quiet + 1
        if math.isfinite(self.cap) and self.quiet >= self.n:
            if self.cap < self.ceiling:
                self.cap = min(self.cap * self.relax, self.ceiling)
            else:   # at the ceiling: the limit may have moved, slowly
                self.cap = self.ceiling = self.ceiling * self.creep
        return False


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
