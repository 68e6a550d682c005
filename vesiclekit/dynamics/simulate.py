"""The run loop: one scene, one model, to equilibrium (or the end time).

:func:`run_scene` is what ``python -m vesiclekit run SCENE`` calls; it writes
``out/summary.json`` and ``out/trajectory.npz``.  :func:`simulate` does the
same and also returns the :class:`~vesiclekit.dynamics.trajectory.Trajectory`
(for notebooks; with ``out=None`` nothing is written).

What the loop does, per accepted step (:class:`~vesiclekit.dynamics.integrators.Stepper`
makes the step, rejecting and shrinking trial steps that are inaccurate,
non-finite, cross the wall or fail one of the model's checks):

1. ``model.diagnostics`` -> one row of the time series;
2. the shape every ``numerics.save_every`` (t0), plus the first and last;
3. events (:mod:`vesiclekit.dynamics.events`): equilibrium, end time (an
   infinite ``t_end`` runs on to equilibrium, ``max_steps`` or a failure),
   ``max_steps``; a :class:`ContactError` that no smaller step avoids ends the
   run with status ``"contact"``; a physics failure that cannot be stepped past
   (:class:`~vesiclekit.errors.StepFailure`, :class:`~vesiclekit.errors.ResolutionLimit`,
   any :class:`~vesiclekit.errors.VesiclekitError`) ends it with ``"failed"`` and the
   reason.  Any other exception is a programming error: it propagates as a
   traceback, after the checkpoint (with ``out``) has saved the good states;
4. progress on stderr (time, height, gap, dt; at most twice a second);
5. for an explicit adaptive integrator and a model with ``dt_limit(y)``
   (:class:`vesiclekit.protocols.ModelHooks`):
   ``dt_max = model.dt_limit(y)`` at the start and every
   :data:`~vesiclekit.dynamics.trackers.DT_LIMIT_EVERY` steps
   (:class:`~vesiclekit.dynamics.trackers.DtLimitTracker`);
6. a checkpoint ``out/checkpoint.npz`` every ``checkpoint_every`` seconds of
   wall time, on Ctrl-C or SIGTERM, and at the end (temp file + rename), from
   which ``resume=True`` continues an unfinished run and appends to the
   trajectory.  The model must be fully described by its state ``y`` (plus
   what ``initial_state`` sets up, such as the reference area A0), which holds
   for both solvers.

Good states and what the summary reports
----------------------------------------
A *good* state is one the stepper accepted (it passed the model's ``remesh``,
``correct`` and ``check``, each of which may refuse a state by raising) and
whose diagnostics are finite.  Only good states enter the trajectory, the saved
shapes and the checkpoint, so the last row of a trajectory is never a
corrupted state.  ``summary["status"]`` is one of

* ``"equilibrium"``, ``"end_time"``: ``ok`` is true and the result fields
  (:data:`RESULT_KEYS`: ``t_final``, ``gap``, ``area_strain``, ``tension``,
  ``velocity`` ...) are the final state.  An ``"end_time"`` whose last state
  is not balanced says why in ``message`` (the net force ``force_balance``
  over the weight, e.g. a film still draining, see
  :class:`~vesiclekit.dynamics.events.EquilibriumDetector`);
* ``"contact"``: a physical outcome, the membrane reached the wall and no
  smaller step avoids it.  ``ok`` is true, the result fields are the last good
  state (the moment of contact, just above the wall) and ``message`` says when;
  the command line says so on stderr and exits 0;
* ``"failed"`` (NaN, a step that shrank to nothing, a state no step makes
  acceptable to the model, ``max_steps``): ``ok`` is false, every result field
  is null so that nothing can read the failure as a result, ``message`` says
  why, and ``last_good_state`` holds the last good state with its time ``t``
  for diagnosis; the command line prints ``run failed: ...`` on stderr and
  exits 1;
* a tracker's own status (``"timeout"``, ``"stopped"``, ``"molecular_film"``, see
  :class:`~vesiclekit.dynamics.trackers.Finished`): ``ok`` says whether the last
  state is a result; when it is not, the summary reads as a failed one (null result
  fields, the state under ``last_good_state``) with the tracker's status.

Trackers
--------
Everything beside the stepping is a tracker (:mod:`vesiclekit.dynamics.trackers`):
the trajectory, the equilibrium test, the progress line, the checkpoint, the
explicit step cap; a sweep adds the molecular-film limit and a wall-clock safety
cap, a widget its progress bar, a Stop button and live plots
(``simulate(scene, trackers=[...])``).  A tracker ends the run cleanly by
raising :class:`~vesiclekit.dynamics.trackers.Finished` with its status.

The output folder
-----------------
:mod:`vesiclekit.dynamics.output`: the lock, the rules for ``force`` and
``resume``, the run digest, the checkpoint and the summary.  The counters
(steps, rhs evaluations, rejections, runtime) of a resumed run cover the whole run.
"""
from __future__ import annotations

import contextlib
import math
import time
from pathlib import Path

import numpy as np

from vesiclekit.config import blas_threads
from vesiclekit.errors import ParameterError, VesiclekitError, check_number, interrupt_behind
from vesiclekit.dynamics.events import ContactError, EquilibriumDetector, StepFailure
from vesiclekit.dynamics.integrators import (Stepper, choose_integrator, integrator_class,
                                             make_integrator)
from vesiclekit.dynamics.models import make_model
from vesiclekit.dynamics.output import (CHECKPOINT, LOCK, SUMMARY, TRAJECTORY,  # noqa: F401
                                        CheckpointError, OutputFolder, RunLock, json_value, prepare_folder,
                                        run_digest, run_identity, scene_name)
from vesiclekit.dynamics.trackers import (CheckpointTracker, DtLimitTracker,
                                          EquilibriumTracker, Finished, ProgressTracker, Step,
                                          TrajectoryTracker, open_end)
from vesiclekit.dynamics import carry
from vesiclekit.dynamics.interrupts import (Terminated, raise_if_terminated,  # noqa: F401
                                            sigterm_as_interrupt)
from vesiclekit.dynamics.trajectory import DIAGNOSTICS, OPTIONAL_DIAGNOSTICS, Trajectory

#: Summary entries that describe the final state: null when the run has no result.
RESULT_KEYS = ("t_final",) + DIAGNOSTICS[:3] + ("gap_um",) + DIAGNOSTICS[3:] + ("max_speed",)


def simulate(scene, solver: str = "axi", *, out=None, resolution: int | None = None,
             resume: bool = False, force: bool = False, progress: bool = False,
             t_end: float | None = None, model=None, integrator: str | None = None,
             checkpoint_every: float = 30.0, trackers=()):
    """Run ``scene`` to equilibrium or its end time; return ``(summary, Trajectory)``.

    Parameters
    ----------
    scene : Scene, str or path
        A scene, a preset name or a TOML file (:meth:`~vesiclekit.scene.Scene.load`).
        Uses ``scene.name``, ``scene.numerics`` (``t_end``, ``integrator``,
        ``rtol``, ``atol``, ``dt``, ``equilibrium_velocity``,
        ``equilibrium_time``, ``equilibrium_force``, ``save_every``, ``max_steps``),
        ``scene.physical`` (for ``gap_um``) and ``scene.to_dict()`` (for the
        run digest).
    solver : {"axi", "3d"}
    out : path or None
        Folder for ``summary.json``, ``trajectory.npz`` and ``checkpoint.npz``
        (created; locked with ``run.lock`` while the run goes); None writes
        nothing.
    resolution : int or None
        Passed to :func:`~vesiclekit.dynamics.models.make_model`.
    resume : bool
        Continue the unfinished run in ``out`` from its checkpoint (a fresh
        start if there is none); refused for a finished run and for a
        checkpoint with another digest.
    force : bool
        Replace the results in ``out`` (once the new run writes its first
        checkpoint).  Excludes ``resume``.
    progress : bool
        Progress line on stderr.
    t_end : float or None
        Overrides ``scene.numerics.t_end`` (t0; ``inf``: until equilibrium,
        ``max_steps`` or a failure).  A scene that never comes to rest refuses ``inf``,
        except a physical one whose film drains: it stops at the molecular film
        (:func:`~vesiclekit.dynamics.trackers.open_end`, status ``"molecular_film"``).
    model : object, optional
        A ready model (implementing :class:`vesiclekit.protocols.Model`) instead of
        building one.
    integrator : str, optional
        Overrides ``scene.numerics.integrator``.
    checkpoint_every : float
        Wall-clock seconds between checkpoints (only with ``out``).
    trackers : sequence of Tracker
        Further trackers (:mod:`vesiclekit.dynamics.trackers`): each sees the accepted
        steps and may end the run with its own status.

    Returns
    -------
    summary : dict
        ``scene, solver, status, ok, message``, the result fields
        :data:`RESULT_KEYS` (null when the run failed), ``last_good_state``
        (failed runs only, else null), ``steps, runtime_s, cpu_s, resolution,
        integrator, n_unknowns, t_end`` (``"inf"`` for an infinite one),
        ``resumed, equilibrium_test``, ``settled_at`` and ``rest_time_resolved`` (an
        equilibrium: when the shape came to rest, and whether the test passed within
        about a window of it, :func:`vesiclekit.dynamics.events.rest_time`; else
        null), ``digest`` and the integrator's counters.
        Plain JSON values (NaN and inf become null).
    trajectory : Trajectory

    Raises
    ------
    ParameterError
        bad input, an unusable ``out`` (not a folder, not writable, locked by
        another run, holding results that are not to be replaced), or a
        checkpoint that cannot be resumed -- all before anything is computed
        or any file changes.
    KeyboardInterrupt
        Ctrl-C, or :class:`Terminated` on SIGTERM, after the checkpoint is
        written.
    Exception
        any exception that is not a :class:`~vesiclekit.errors.VesiclekitError`
        (a bug in a model or an integrator: ``TypeError``, ``IndexError``, ...),
        as it is, after the checkpoint is written (with ``out``); it is never
        retried, nor turned into a ``"failed"`` summary.
    """
    scene = _scene_argument(scene)
    _check_arguments(solver=solver, out=out, resolution=resolution, resume=resume,
                     force=force, progress=progress, integrator=integrator,
                     checkpoint_every=checkpoint_every, trackers=trackers)
    t_end = check_number("t_end", scene.numerics.t_end if t_end is None else t_end, gt=0,
                         allow_inf=True)
    trackers = tuple(trackers) + tuple(open_end(scene, t_end, trackers))  # an end at all
    if resume and force:
        raise ParameterError("resume and force exclude each other: resume continues an "
                             "unfinished run, force replaces the results with a new one")
    if out is not None and not str(out).strip():
        raise ParameterError(f"out = {str(out)!r} is empty: it must name a folder for the "
                             "results")
    args = (solver, resolution, t_end, model, integrator, progress, checkpoint_every,
            tuple(trackers))
    if out is None:
        return _simulate(scene, None, *args)
    out = Path(out)
    # SIGTERM from here on ends the run like Ctrl-C: checkpoint (if any), lock released
    with sigterm_as_interrupt():
        created = prepare_folder(out)
        try:
            with RunLock(out):
                return _simulate(scene, OutputFolder(out, resume, force), *args)
        except BaseException:
            if created:  # a refused run leaves no trace: not even the folder it made
                with contextlib.suppress(OSError):
                    out.rmdir()  # only if empty
            raise


def _scene_argument(scene):
    """A :class:`~vesiclekit.scene.Scene` from what the caller named: a scene (or a
    stand-in with ``numerics``), a preset name or a TOML path (:meth:`Scene.load`)."""
    import os
    from vesiclekit.errors import _fmt, _kind
    from vesiclekit.scene import Numerics, Scene
    if isinstance(scene, (str, os.PathLike)):
        return Scene.load(scene)
    if not isinstance(getattr(scene, "numerics", None), Numerics):
        raise ParameterError(f"scene = {_fmt(scene)} is {_kind(scene)}: must be a Scene, a "
                             "preset name (vesiclekit.preset_names()) or a path to a .toml "
                             "file")
    return scene


def _check_arguments(solver, out, resolution, resume, force, progress, integrator,
                     checkpoint_every, trackers) -> None:
    """The types of :func:`simulate`'s arguments, each named when it is wrong."""
    import os
    from vesiclekit.errors import _fmt, _kind, check_bool, check_int, check_string
    check_string("solver", solver)      # which names: the registry, in make_model
    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise ParameterError(f"out = {_fmt(out)} is {_kind(out)}: must be a path (a folder "
                             "for the results) or None")
    if resolution is not None:          # its range: the solver's, in make_model
        check_int("resolution", resolution, ge=0)
    for name, value in (("resume", resume), ("force", force), ("progress", progress)):
        check_bool(name, value)
    if integrator is not None:
        check_string("integrator", integrator)
    check_number("checkpoint_every", checkpoint_every, gt=0, allow_inf=True, unit="s")
    if isinstance(trackers, (str, bytes)) or not hasattr(trackers, "__iter__"):
        raise ParameterError(f"trackers = {_fmt(trackers)} is {_kind(trackers)}: must be a "
                             "list of trackers (vesiclekit.dynamics.trackers)")
    for tr in trackers:
        if not callable(getattr(tr, "handle", None)):
            raise ParameterError(f"trackers holds {_fmt(tr)}: a tracker has handle(step, "
                                 "run) (vesiclekit.dynamics.trackers.Tracker)")


def _simulate(scene, folder, *args):
    """:func:`simulate` once the output folder (or None) is ready and locked: step until a
    tracker, the end time or a failure ends the run."""
    run = Run(scene, args[0], folder, *args[1:])
    # a model of small dense matrices runs its algebra on one BLAS thread (config.py)
    with blas_threads(getattr(run.model, "blas_threads", None)):
        return _loop(run, folder)


def _loop(run, folder):
    """Step ``run`` until a tracker, the end time or a failure ends it; its results."""
    try:
        run.start()
        while True:
            run.advance()
            raise_if_terminated()
    except Finished as fin:
        run.status, run.message, run.ok = fin.status, fin.message, fin.ok
    except ContactError as exc:
        run.status = "contact"
        run.message = str(exc.at_time(run.stepper.t) if not math.isfinite(exc.t) else exc)
    except KeyboardInterrupt:
        run.save_checkpoint()
        run.finalize_trackers()
        raise
    except VesiclekitError as exc:
        # a physics failure no smaller step avoids (StepFailure), a mesh that no longer
        # resolves the membrane (ResolutionLimit): the run reports why, keeps what it had
        run.status, run.ok = "failed", False
        run.message = f"{type(exc).__name__}: {exc}"
    except Exception as exc:
        # anything else is a bug (TypeError, IndexError, a plain ValueError): it is not a
        # result and surfaces as a traceback, after the checkpoint keeps the good states;
        # an interrupt that compiled code reported as its own error is the interrupt
        with contextlib.suppress(OSError):
            run.save_checkpoint()
        run.finalize_trackers()
        interrupt = interrupt_behind(exc)
        if interrupt is not None:
            raise interrupt from None
        raise
    run.finalize_trackers()
    summary = run.summary()
    if folder is not None:
        if not run.save_checkpoint():
            folder.retire_old()
        folder.write_results(summary, run.trajectory)
    return summary, run.trajectory


class Run:
    """One run in progress: what the trackers see and the loop's bookkeeping.

    Attributes for trackers: ``scene``, ``numerics``, ``solver``, ``model``,
    ``integrator``, ``stepper``, ``trajectory``, ``t_end``, ``label``, ``node_dim``,
    ``status`` (None while it runs) and :meth:`save_checkpoint`.
    """

    def __init__(self, scene, solver, folder, resolution, t_end, model, integrator,
                 progress, checkpoint_every, trackers):
        self.wall0, self.cpu0 = time.perf_counter(), time.process_time()
        self.scene, self.solver, self.folder, self.t_end = scene, solver, folder, t_end
        self.numerics = numerics = scene.numerics
        from vesiclekit.scene import scene_values
        with scene_values(scene):   # a value of a scene file a solver refuses names the file
            self.model = model = make_model(solver, scene, resolution) if model is None \
                else model
        y = np.asarray(model.initial_state(), dtype=float).ravel()
        shape0 = np.asarray(model.shape(y))
        self.node_dim = shape0.shape[1] if (shape0.ndim == 2 and shape0.size == y.size) else 1
        used = getattr(model, "resolution", None)
        self.resolution = resolution if used is None else used
        name = choose_integrator(integrator or numerics.integrator, model, y.size)
        dt = numerics.dt
        if dt is None and not integrator_class(name).adaptive and hasattr(model, "stable_dt"):
            dt = float(model.stable_dt(y))   # a fixed-step method: the model's stable step
        self.integrator = make_integrator(name, rtol=numerics.rtol, atol=numerics.atol, dt=dt,
                                          model=model)
        self.identity = run_identity(scene, solver, self.resolution, name, y.size)
        self.digest = run_digest(self.identity)
        self.meta = {"scene": scene_name(scene), "solver": solver,
                     "resolution": self.resolution, "integrator": name,
                     "n_unknowns": int(y.size), "digest": self.digest}
        self.label = f"{self.meta['scene']} [{solver}, {name}]"
        self.trajectory = Trajectory(self.meta)
        self.trajectory.set_extra(getattr(model, "extra_saved", lambda: {})())
        self.detector = EquilibriumDetector(numerics.equilibrium_velocity,
                                            numerics.equilibrium_time,
                                            equilibrium_force=numerics.equilibrium_force)
        self.status, self.message, self.ok = None, None, True
        self.good = None      # (t, y, steps) of the last good state
        self.before = {"steps": 0, "runtime_s": 0.0, "cpu_s": 0.0, "counters": {}}
        self.resumed = folder is not None and folder.checkpoint is not None
        t, next_save = 0.0, 0.0
        if self.resumed:
            t, y, dt, next_save = self._resume(y, dt)
        self.stepper = Stepper(self.integrator, model.rhs, t, y,
                               remesh=getattr(model, "remesh", None),
                               correct=getattr(model, "correct", None), check=model.check,
                               dt=dt)
        if self.resumed:
            self._restore_snapshot()
        self.good_state = None   # resume_snapshot() at the last good state
        self.recorder = TrajectoryTracker(numerics.save_every, next_save)
        own = [self.recorder, EquilibriumTracker(self.detector),
               ProgressTracker(progress, self.label)]
        # the explicit step cap acts between the step and its diagnostics (not a tracker
        # of the step: it prepares the next one)
        self.dt_cap = DtLimitTracker() if DtLimitTracker.applies(model, self.integrator) \
            else None
        if folder is not None:
            own.append(CheckpointTracker(checkpoint_every))
        self.trackers = sorted(own + list(trackers), key=lambda tr: tr.priority)

    def _resume(self, y, dt):
        """Continue from the output folder's checkpoint: ``(t, y, dt, next_save)``."""
        self.folder.check_resume(self.digest, self.identity, self.t_end)
        data, cm, traj = self.folder.checkpoint
        traj.meta.update(self.meta)
        self.trajectory = traj
        y = np.asarray(data["state_y"], dtype=float).ravel()
        t = float(np.asarray(data["state_t"]).reshape(-1)[0])
        dt_saved = float(np.asarray(data["state_dt"]).reshape(-1)[0])
        dt = dt_saved if math.isfinite(dt_saved) and dt_saved > 0 else dt
        self.before = {"steps": int(cm["steps"]), "runtime_s": float(cm["runtime_s"]),
                       "cpu_s": float(cm.get("cpu_s", 0.0)),
                       "counters": {k: int(v) for k, v in (cm.get("counters") or {}).items()}}
        since = cm.get("equilibrium_since")
        self.detector.restore(math.nan if since is None else float(since))
        # a model that remeshes with a new node count continues on the checkpoint's mesh
        restore_saved = getattr(self.model, "restore_saved", None)
        if restore_saved is not None:
            try:
                restore_saved(traj.extra, y)
            except Exception as exc:  # a state that does not fit the saved mesh
                raise CheckpointError(f"{self.folder.path / CHECKPOINT} is not a valid "
                                      f"checkpoint file (state_y: {exc}); pass force=True "
                                      "(--force) to start over") from None
        self.good = (t, y.copy(), self.before["steps"])
        self._restore = carry.stored(data)
        return t, y, dt, float(cm["next_save"])

    def resume_snapshot(self) -> dict:
        """What the run carries from one accepted step to the next
        (:func:`vesiclekit.dynamics.carry.snapshot`)."""
        return carry.snapshot(self.integrator, self.stepper, self.model)

    def _restore_snapshot(self) -> None:
        """Give the checkpoint's snapshot back (:func:`vesiclekit.dynamics.carry.restore`)."""
        carry.restore(getattr(self, "_restore", None), self.integrator, self.stepper,
                       self.model, self.detector)
        self._restore = None

    # -- the loop ------------------------------------------------------------------------------
    def start(self) -> None:
        """Check and record the initial state (a fresh run) and initialize the trackers
        (each before its first ``handle``)."""
        early = [tr for tr in self.trackers if tr.sees_start and not self.resumed]
        for tr in early:
            tr.initialize(self)
        if not self.resumed:
            try:
                self.model.check(self.stepper.y)
            except ContactError as exc:
                raise exc.at_time(0.0) if not math.isfinite(exc.t) else exc
            self._hand(self.observe(0.0), start=True)
        for tr in self.trackers:
            if tr not in early:
                tr.initialize(self)
        if self.dt_cap is not None:
            self.dt_cap.initialize(self)

    def advance(self) -> None:
        """One accepted step, handed to the trackers; :class:`Finished` at the end time
        or ``max_steps``."""
        st, t_end, max_steps = self.stepper, self.t_end, self.numerics.max_steps
        # an infinite end time is never reached (inf - t <= inf would say it is)
        if math.isfinite(t_end) and t_end - st.t <= 1e-12 * max(1.0, abs(t_end)):
            raise Finished("end_time")
        if self.before["steps"] + st.steps >= max_steps:
            raise Finished("failed", ok=False, message=(
                f"max_steps = {max_steps} reached at t = {st.t:.6g} before equilibrium or "
                f"t_end = {t_end:g}"))
        info = st.advance(t_end)
        if self.dt_cap is not None and st.steps % self.dt_cap.every == 0:
            self.dt_cap.cap(self)
        self._hand(self.observe(info.dt))

    def observe(self, dt: float) -> Step:
        """The current state as a :class:`Step` (StepFailure: diagnostics not finite)."""
        st, model = self.stepper, self.model
        diag = model.diagnostics(st.t, st.y)
        bad = [k for k in DIAGNOSTICS if k not in OPTIONAL_DIAGNOSTICS and k in diag
               and diag[k] is not None and not math.isfinite(float(diag[k]))]
        if bad:
            raise StepFailure(f"diagnostics {', '.join(bad)} are not finite at "
                              f"t = {st.t:.6g}")
        speed = _node_speed(model, st.current_f(), self.node_dim)
        return Step(st.t, st.y, dt, diag, speed, self.before["steps"] + st.steps)

    def _hand(self, step: Step, start: bool = False) -> None:
        """Hand ``step`` to the trackers due, in priority order.  The first
        :class:`Finished` ends the run: raised before the trajectory recorded the step,
        at once (the step is not kept); after it, once every tracker has seen the step."""
        n, finished, recorded = self.stepper.steps, None, False
        for tr in self.trackers:
            if finished is not None and not recorded:
                break
            if tr.sees_start if start else n % tr.every == 0:
                try:
                    tr.handle(step, self)
                except Finished as fin:
                    finished = finished or fin
            recorded = recorded or tr is self.recorder
        if finished is not None:
            raise finished

    def finalize_trackers(self) -> None:
        for tr in self.trackers:
            tr.finalize(self)

    # -- what the run keeps ---------------------------------------------------------------------
    def counters(self) -> dict:
        """The integrator's counters, a resumed run's earlier ones included."""
        now, before = self.integrator.stats(), self.before["counters"]
        return {k: before.get(k, 0) + int(now.get(k, 0))
                for k in list(now) + [k for k in before if k not in now]}

    def times(self) -> dict:
        return {"runtime_s": self.before["runtime_s"] + time.perf_counter() - self.wall0,
                "cpu_s": self.before["cpu_s"] + time.process_time() - self.cpu0}

    def save_checkpoint(self) -> bool:
        """Write the checkpoint at the last good state (False: no folder, or no good state
        yet)."""
        if self.folder is None or self.good is None:
            return False
        t, y, steps = self.good
        record = {**self.meta, "identity": self.identity, "steps": steps, **self.times(),
                  "counters": self.counters(), "next_save": self.recorder.next_save,
                  "equilibrium_since": self.detector.state(), "status": self.status}
        self.folder.save_checkpoint(y, t, self.stepper.dt, record, self.trajectory,
                                    resume=carry.to_store(self.good_state))
        return True

    def field_range(self) -> dict:
        """``tension_min``, ``tension_max`` of the last recorded state, when the model
        solves a tension field (an incompressible membrane); nothing otherwise."""
        traj = self.trajectory
        return {k: (traj.last(k) if self.ok and self.status != "failed" else None)
                for k in ("tension_min", "tension_max") if k in traj.model_series}

    def _rest_time(self, traj) -> dict:
        """:func:`vesiclekit.dynamics.events.rest_time` of the trajectory."""
        from vesiclekit.dynamics.events import rest_time
        num = self.numerics
        gap = traj["gap"] if "gap" in traj.keys() else None
        return rest_time(traj["t"], traj["centroid_height"], gap, traj["dt"],
                         num.equilibrium_velocity, num.equilibrium_time)

    def summary(self) -> dict:
        """The summary of the ended run (see :func:`simulate`)."""
        traj, status, message = self.trajectory, self.status, self.message
        ok = self.ok and status != "failed"
        good_t = None if self.good is None else self.good[0]
        if status == "end_time" and message is None:
            message = self.detector.why_not()  # e.g. slow, but the film is still draining
        if not ok:
            message = (f"{message} (the last good state, t = {good_t:.6g}, is under "
                       f"last_good_state)" if good_t is not None else
                       f"{message} (no good state was reached)")
        if self.good is not None and (not len(traj.shape_times)
                                      or traj.shape_times[-1] < good_t):
            with contextlib.suppress(Exception):  # the shape of a good state; never fatal
                traj.add_shape(good_t, self.model.shape(self.good[1]))
        state = {k: (traj.last(k) if len(traj) else None) for k in DIAGNOSTICS + ("max_speed",)}
        state["t_final"] = traj.last("t") if len(traj) else None
        physical, gap = getattr(self.scene, "physical", None), state.get("gap")
        state["gap_um"] = (float(physical.gap_um(gap)) if physical is not None
                           and gap is not None and math.isfinite(gap) else None)
        last_good = None
        if not ok and len(traj):
            last_good = {"t": state["t_final"],
                         **{k: state[k] for k in RESULT_KEYS if k != "t_final"}}
        rest = {"settled_at": None, "rest_time_resolved": None}
        if status == "equilibrium" and ok and len(traj):
            rest = self._rest_time(traj)
            if rest["rest_time_resolved"] is False and message is None:
                message = (f"the equilibrium test passed at t = {state['t_final']:.6g}, but "
                           f"the shape had come to rest at t = {rest['settled_at']:.6g} (gap "
                           "and centroid height within equilibrium_velocity x "
                           "equilibrium_time of their final values): node speeds of "
                           f"{state['max_speed']:.3g} R0/t0 stayed at the level of the "
                           "discretisation, so t_final only bounds the time to rest from "
                           "above; use a finer resolution to resolve it")
        t_end = self.t_end
        summary = {
            "scene": self.meta["scene"], "solver": self.solver, "status": status, "ok": ok,
            "message": message, **{k: (state[k] if ok else None) for k in RESULT_KEYS},
            "last_good_state": last_good,
            "steps": self.before["steps"] if self.good is None else self.good[2],
            **self.times(), "resolution": self.resolution,
            "integrator": self.meta["integrator"], "n_unknowns": self.meta["n_unknowns"],
            "t_end": t_end if math.isfinite(t_end) else "inf", "resumed": self.resumed,
            "equilibrium_test": self.detector.how, **rest, "digest": self.digest,
            **self.counters(), **self.field_range(),
        }
        traj.meta.update(status=status, ok=ok, message=message)
        return json_value(summary)


def _node_speed(model, f, d):
    """Largest node speed max_i |dx_i/dt| from a rhs vector ``f``."""
    fn = getattr(model, "node_speed", None)
    if fn is not None:
        return float(np.max(fn(f)))
    if d > 1 and f.size % d == 0:
        return float(np.max(np.linalg.norm(f.reshape(-1, d), axis=1)))
    return float(np.max(np.abs(f)))


def run_scene(scene, solver: str = "axi", out=None, resolution: int | None = None,
              resume: bool = False, force: bool = False, progress: bool = True,
              t_end: float | None = None, trackers=()) -> dict:
    """Run a scene and return its summary (what ``vesiclekit run`` prints).

    Writes ``out/summary.json``, ``out/trajectory.npz`` and
    ``out/checkpoint.npz`` when ``out`` is given; refuses (ValueError) to
    overwrite a finished run unless ``force``, and resumes only an unfinished
    one with the same digest; ``trackers`` add behaviour to the loop.
    See :func:`simulate` for the parameters and the summary keys.
    """
    summary, _ = simulate(scene, solver, out=out, resolution=resolution, resume=resume,
                          force=force, progress=progress, t_end=t_end, trackers=trackers)
    return summary
