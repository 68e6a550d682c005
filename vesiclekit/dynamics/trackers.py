"""Trackers: what a run does with its accepted steps, beside stepping.

The run loop (:func:`vesiclekit.dynamics.simulate.simulate`) makes one accepted
step at a time and hands it, as a :class:`Step`, to a list of trackers.  A
tracker has

* ``every``: it sees every ``every``-th accepted step (1: all of them);
* ``priority``: trackers run in increasing priority.  The trajectory
  (:class:`TrajectoryTracker`, priority 0) records the step, so a tracker of
  negative priority that ends the run (the molecular-film limit) leaves the
  step out of the trajectory: the last recorded state is the last good one;
* ``initialize(run)`` before the first step, ``handle(step, run)`` per step and
  ``finalize(run)`` once the run has ended (however it ended);
* a way to end the run cleanly: ``handle`` raises :class:`Finished` with a
  status, a message and whether the state is a result (``ok``).  The trackers after
  it still see that step when the trajectory has recorded it (the first
  :class:`Finished` of a step decides the status).

``run`` is the loop's :class:`~vesiclekit.dynamics.simulate.Run` (model,
stepper, integrator, trajectory, scene, ``t_end``).  A lesson or a sweep adds
behaviour by passing its trackers: ``simulate(scene, trackers=[...])``.
"""
from __future__ import annotations

import dataclasses
import math
import sys
import threading
import time

import numpy as np

from vesiclekit.errors import RETRYABLE, VesiclekitError, check_number

#: Accepted steps between refreshes of an explicit integrator's ``dt_max`` from
#: ``model.dt_limit(y)`` (optional model method: the largest step inside the
#: method's stability region; see :meth:`vesiclekit.tri.model.TriModel.dt_limit`).
DT_LIMIT_EVERY = 100


class Finished(Exception):
    """Raised by a tracker's ``handle`` to end the run cleanly.

    Parameters
    ----------
    status : str
        The run's status (``"equilibrium"``, ``"timeout"``, ``"stopped"``, ...).
    message : str or None
        Why, in words.
    ok : bool
        Whether the last recorded state is a result.  A stop that is no physical
        outcome (a wall-clock cap, the user's Stop) is not: the summary's result
        fields are null and the state is kept under ``last_good_state``.
    """

    def __init__(self, status: str, message: str | None = None, ok: bool = True):
        super().__init__(message or status)
        self.status = str(status)
        self.message = message
        self.ok = bool(ok)


@dataclasses.dataclass
class Step:
    """One accepted step as the trackers see it.

    ``t`` (t0), ``y`` (the state; do not modify), ``dt`` (the step taken, 0 for
    the initial state), ``diag`` (the model's diagnostics at ``y``), ``speed``
    (the largest node speed) and ``steps`` (accepted steps of the whole run,
    a resumed run's included).
    """

    t: float
    y: np.ndarray
    dt: float
    diag: dict
    speed: float
    steps: int


class Tracker:
    """The base of the trackers (every method optional; see the module docstring)."""

    every = 1
    priority = 50
    #: Whether :meth:`handle` also sees the initial state (a fresh run's step 0).
    sees_start = False

    def initialize(self, run) -> None:
        """Before the first step."""

    def handle(self, step: Step, run) -> None:
        """One accepted step; raise :class:`Finished` to end the run."""

    def finalize(self, run) -> None:
        """After the last step, whatever the outcome."""


class TrajectoryTracker(Tracker):
    """Records every good state: a row of the time series, the shape every
    ``numerics.save_every`` (t0), the model's extra arrays; and keeps the last good
    state, which the checkpoint saves and a failed run reports."""

    priority = 0
    sees_start = True

    def __init__(self, save_every: float, next_save: float = 0.0):
        self.save_every = save_every
        self.next_save = next_save

    def handle(self, step, run):
        traj, model = run.trajectory, run.model
        traj.record(step.t, step.diag, max_speed=step.speed, dt=step.dt)
        if hasattr(model, "restore_saved"):   # its extra arrays follow a remesh
            traj.set_extra(model.extra_saved())
        run.good = (step.t, np.array(step.y, dtype=float), step.steps)
        snapshot = getattr(run, "resume_snapshot", None)   # what a checkpoint resumes from
        if snapshot is not None:
            run.good_state = snapshot()
        if step.t >= self.next_save - 1e-12 * max(1.0, self.next_save):
            traj.add_shape(step.t, model.shape(step.y))
            self.next_save = step.t + self.save_every


class EquilibriumTracker(Tracker):
    """Ends the run with status ``"equilibrium"`` once the
    :class:`~vesiclekit.dynamics.events.EquilibriumDetector` says the vesicle is at rest."""

    priority = 10

    def __init__(self, detector):
        self.detector = detector

    def handle(self, step, run):
        d, node_dim = step.diag, run.node_dim
        nodes = step.y.reshape(-1, node_dim) if node_dim > 1 else step.y[:, None]
        if self.detector.update(step.t, float(d.get("velocity", np.nan)), step.speed,
                                d.get("centroid_height"), nodes,
                                force_balance=d.get("force_balance")):
            raise Finished("equilibrium")
        if getattr(run, "good_state", None) is not None:   # the window, for a checkpoint
            run.good_state.update(self.detector.resume_state())


class DtLimitTracker(Tracker):
    """Caps an explicit adaptive integrator's step inside its stability region:
    ``dt_max = model.dt_limit(y)`` at the start and every :data:`DT_LIMIT_EVERY` steps, so
    that the step controller cannot park the step on the stability boundary, where a stiff
    mode neither grows nor decays (book/time-stepping.md).  The run loop calls it right
    after the step, before the step's diagnostics (it prepares the next step)."""

    every = DT_LIMIT_EVERY
    priority = -20

    def initialize(self, run):
        self.cap(run)

    def handle(self, step, run):
        self.cap(run)

    @staticmethod
    def applies(model, integrator) -> bool:
        return (callable(getattr(model, "dt_limit", None)) and integrator.adaptive
                and not integrator.stiff)

    @staticmethod
    def cap(run):
        stepper, integ = run.stepper, run.integrator
        try:
            cap = float(run.model.dt_limit(stepper.y))
        except RETRYABLE + (VesiclekitError,):
            return              # keep the previous cap; the error controller still guards
        if math.isfinite(cap) and cap > 0:
            integ.dt_max = cap
        if stepper.dt is not None:
            stepper.dt = min(stepper.dt, integ.dt_max)


class ProgressTracker(Tracker):
    """How far the run has come: :attr:`fraction` in [0, 1], never decreasing.

    The fraction is the larger of ``t / t_end`` (a finite end time) and
    ``steps / max_steps``, so it grows with every step; an equilibrium ends the run
    before either reaches 1, and :meth:`finalize` sets 1.  With ``stderr`` it writes
    a throttled progress line (time, height, gap, dt, steps; at most twice a second on
    a terminal); ``callback(tracker)`` is called after every step (a widget's progress
    bar or status line).
    """

    priority = 20

    def __init__(self, stderr: bool = False, label: str = "", callback=None):
        self.stderr = stderr
        self.label = label
        self.callback = callback
        self.tty = stderr and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
        self.interval = 0.5 if self.tty else 5.0
        self.last = -math.inf
        self.fraction = 0.0
        self.step = None
        self.status = None

    def initialize(self, run):
        self.t_end, self.max_steps = run.t_end, run.numerics.max_steps
        if not self.label:
            self.label = run.label

    def handle(self, step, run):
        f = step.steps / self.max_steps if self.max_steps else 0.0
        if math.isfinite(self.t_end) and self.t_end > 0:
            f = max(f, step.t / self.t_end)
        self.fraction = min(1.0, max(self.fraction, f))
        self.step = step
        self.show(step)
        if self.callback is not None:
            self.callback(self)

    def show(self, step):
        if not self.stderr:
            return
        now = time.monotonic()
        if now - self.last < self.interval:
            return
        self.last = now
        d = step.diag
        line = (f"{self.label}: t = {step.t:.5g}  height = "
                f"{d.get('centroid_height', np.nan):.5g}  gap = {d.get('gap', np.nan):.4g}  "
                f"dt = {step.dt:.3g}  steps = {step.steps}")
        sys.stderr.write(("\r" + line + "\033[K") if self.tty else line + "\n")
        sys.stderr.flush()

    def finalize(self, run):
        self.status = run.status
        if run.status is not None:
            self.fraction = 1.0
        if self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()
        if self.callback is not None:
            self.callback(self)

    def text(self) -> str:
        """The status line: time, gap and steps of the last step (or the final status)."""
        s = self.step
        if s is None:
            return "starting"
        head = f"{self.status}: " if self.status else ""
        return (f"{head}t = {s.t:.4g} t0, gap = {s.diag.get('gap', np.nan):.4g} R0, "
                f"{s.steps} steps ({self.fraction:.0%})")


class CheckpointTracker(Tracker):
    """Writes the checkpoint every ``interval_s`` seconds of wall time (when to save is a
    matter of the machine, never of the result; the loop also saves at the end and on an
    interrupt)."""

    priority = 30

    def __init__(self, interval_s: float):
        self.interval_s = interval_s

    def initialize(self, run):
        self.last = time.perf_counter()

    def handle(self, step, run):
        if time.perf_counter() - self.last > self.interval_s:
            run.save_checkpoint()
            self.last = time.perf_counter()


class MolecularFilmLimit(Tracker):
    """Ends the run with status ``"molecular_film"`` when the film to the wall becomes
    thinner than ``min_film_nm`` (a hydration layer, a lipid headgroup): the continuum
    model ends there.  It runs before the trajectory records the step, so the run keeps
    the last state above the limit (``last_good_state``)."""

    priority = -10
    #: the film (nm) an open-ended run of a draining scene stops at (:func:`open_end`)
    DEFAULT_NM = 1.0

    def __init__(self, min_film_nm: float, radius_m: float, note: str = ""):
        self.min_film_nm = check_number("min_film_nm", min_film_nm, gt=0)
        self.min_gap = self.min_film_nm * 1e-9 / check_number("radius_m", radius_m, gt=0)
        self.note = note

    def handle(self, step, run):
        gap = step.diag.get("gap")
        if gap is not None and gap < self.min_gap:
            raise Finished("molecular_film", ok=False, message=(
                f"the film to the wall is {gap / self.min_gap * self.min_film_nm:.3g} nm "
                f"at t = {step.t:.6g}, thinner than {self.min_film_nm:g} nm (a hydration "
                "layer, a lipid headgroup): the continuum film ends there, a physical limit "
                "of the model; the vesicle is in molecular contact with the glass"
                + (f" ({self.note})" if self.note else "")))


def no_rest(scene) -> tuple | None:
    """Why ``scene`` has no state of rest, as ``(kind, words)``, or None when it may have
    one (a repulsion at the wall that can hold the weight, or a force that ends the run
    in contact).  ``kind`` is ``"no_wall"`` (it sediments without end), ``"drains"``
    (nothing holds it off the wall: the film thins without end, ever more slowly) or
    ``"stationary"`` (the vertical double-layer force leaves a steady flow along the
    membrane: a stationary shape whose net force is not zero, see
    :class:`~vesiclekit.physics.forces.Electrostatics`)."""
    if not scene.wall:
        return "no_wall", "without a wall nothing stops its sedimentation"
    forces = [f for f in (scene.electrostatics, *scene.extra_forces) if f is not None]
    if any(f.contact_gap > 0 for f in forces):
        return None                          # an attraction ends it in contact
    for f in forces:
        film = f.film_pressure()
        if film is not None and float(film[0](0.0)) > 0:
            return None
    if any(getattr(f, "mode", None) == "vertical" and getattr(f, "psi_ie", 0) > 0
           for f in forces):
        return "stationary", ("its vertical double-layer force leaves a steady flow along "
                              "the membrane, a stationary shape that is never at rest")
    return "drains", ("nothing holds it off the wall (no repulsion): its film drains "
                      "without end")


def open_end(scene, t_end: float, trackers=()) -> list:
    """The trackers a run needs to end at all: none for a finite ``t_end`` or a scene
    that can come to rest; for an infinite one on a physical scene whose film drains
    (:func:`no_rest`), a :class:`MolecularFilmLimit` at :attr:`MolecularFilmLimit.DEFAULT_NM`
    (status ``"molecular_film"``, said in a warning and in the summary's message).

    Raises
    ------
    ParameterError
        ``t_end = inf`` on a scene that has no rest and no such limit: without a wall,
        a stationary vertical-mode scene, or a dimensionless draining one (no radius, so
        no molecular scale).
    """
    from vesiclekit.errors import ParameterError
    if math.isfinite(t_end) or not callable(getattr(scene, "terms", None)):
        return []                            # a stand-in scene says nothing of its physics
    why = no_rest(scene)
    if why is None or (why[0] == "drains"
                       and any(isinstance(tr, MolecularFilmLimit) for tr in trackers)):
        return []
    kind, words = why
    physical = getattr(scene, "physical", None)
    if kind != "drains" or physical is None:
        hint = (", or give the scene in physical units (vesicle.radius_um): its run then "
                "stops where the film reaches molecular thickness"
                if kind == "drains" else "")
        raise ParameterError(f"t_end = inf on scene {scene.name!r}: {words}, so the run "
                             f"would never end: give a finite t_end (--t-end){hint}")
    nm = MolecularFilmLimit.DEFAULT_NM
    note = (f"t_end = inf: {words}, so the run stops where the film is {nm:g} nm thin")
    import warnings
    warnings.warn(f"{note} (status molecular_film)", stacklevel=3)
    return [MolecularFilmLimit(nm, physical.radius, note=note)]


class WallClockCap(Tracker):
    """A safety net: ends the run after ``max_wall_s`` seconds of wall-clock time with a
    status that says so (``"timeout"`` unless told otherwise), never as a result.  The
    cap is checked after each accepted step; the state reached is kept under
    ``last_good_state``."""

    priority = 40

    def __init__(self, max_wall_s: float, status: str = "timeout"):
        self.max_wall_s = check_number("max_wall_s", max_wall_s, gt=0)
        self.status = status
        self.hit = False

    def initialize(self, run):
        self.deadline = time.monotonic() + self.max_wall_s

    def handle(self, step, run):
        if time.monotonic() > self.deadline:
            self.hit = True
            raise Finished(self.status, ok=False, message=(
                f"wall-clock cap of {self.max_wall_s:g} s reached at t = {step.t:.6g}: not "
                "an equilibrium"))


class StopTracker(Tracker):
    """Ends the run with status ``"stopped"`` at the next accepted step after
    :meth:`stop` (a widget's Stop button; safe to call from another thread)."""

    priority = 45

    def __init__(self):
        self.event = threading.Event()

    def stop(self) -> None:
        self.event.set()

    def handle(self, step, run):
        if self.event.is_set():
            raise Finished("stopped", ok=False, message=(
                f"stopped by the user at t = {step.t:.6g}: not an equilibrium"))


class CallbackTracker(Tracker):
    """Calls ``function(step, run)`` every ``every`` accepted steps (a live plot, a log)."""

    def __init__(self, function, every: int = 1, sees_start: bool = False):
        self.function = function
        self.every = int(every)
        self.sees_start = bool(sees_start)

    def handle(self, step, run):
        self.function(step, run)
