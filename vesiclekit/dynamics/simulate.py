"""The run loop: one scene, one model, to equilibrium (or the end time).

:func:`run_scene` is what ``python -m vesiclekit run SCENE`` calls; it writes
``out/summary.json`` and ``out/trajectory.npz``.  :func:`simulate` does the
same and also returns the :class:`~vesiclekit.dynamics.trajectory.Trajectory`
(for notebooks; with ``out=None`` nothing is written).

What the loop does, per accepted step (:class:`~vesiclekit.dynamics.integrators.Stepper`
makes the step, rejecting and shrinking trial steps that are inaccurate,
non-finite or cross the wall):

1. ``model.diagnostics`` -> one row of the time series;
2. the shape every ``numerics.save_every`` (t0), plus the first and last;
3. events (:mod:`vesiclekit.dynamics.events`): equilibrium, end time,
   ``max_steps``; a :class:`ContactError` that no smaller step avoids ends the
   run with status ``"contact"``; anything else that cannot be stepped past
   ends it with ``"failed"`` and the reason -- the summary then reports the
   last good state;
4. progress on stderr (time, height, gap, dt; at most twice a second);
5. for an explicit adaptive integrator and a model with ``dt_limit(y)``:
   ``dt_max = model.dt_limit(y)`` at the start and every :data:`DT_LIMIT_EVERY`
   steps, so that the step controller cannot park the step on the stability
   boundary, where a stiff mode neither grows nor decays (book/time-stepping.md);
6. a checkpoint ``out/checkpoint.npz`` every ``checkpoint_every`` seconds of
   wall time and at the end (temp file + rename), from which ``resume=True``
   continues and appends to the trajectory.  The model must be fully
   described by its state ``y`` (plus what ``initial_state`` sets up, such
   as the reference area A0), which holds for both solvers.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np

from vesiclekit.errors import check_number
from vesiclekit.dynamics.events import (ContactError, EquilibriumDetector, StepFailure,
                                        check_state_finite)
from vesiclekit.dynamics.integrators import (Stepper, choose_integrator, make_integrator)
from vesiclekit.dynamics.models import make_model
from vesiclekit.dynamics.trajectory import DIAGNOSTICS, Trajectory, atomic_savez, atomic_write_text

SUMMARY = "summary.json"
TRAJECTORY = "trajectory.npz"
CHECKPOINT = "checkpoint.npz"
#: Accepted steps between refreshes of an explicit integrator's ``dt_max`` from
#: ``model.dt_limit(y)`` (optional model method: the largest step inside the
#: method's stability region; see :meth:`vesiclekit.tri.model.TriModel.dt_limit`).
DT_LIMIT_EVERY = 100


def _jsonable(v):
    """Plain JSON values: numpy scalars -> float/int, NaN/inf -> None."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


class _Progress:
    """Throttled one-line progress on stderr."""

    def __init__(self, enabled: bool, label: str):
        self.enabled = enabled
        self.label = label
        self.tty = enabled and hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
        self.interval = 0.5 if self.tty else 5.0
        self.last = -math.inf

    def show(self, t, h, gap, dt, steps, force=False):
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self.last < self.interval:
            return
        self.last = now
        line = (f"{self.label}: t = {t:.5g}  height = {h:.5g}  gap = {gap:.4g}  "
                f"dt = {dt:.3g}  steps = {steps}")
        sys.stderr.write(("\r" + line + "\033[K") if self.tty else line + "\n")
        sys.stderr.flush()

    def done(self):
        if self.enabled and self.tty:
            sys.stderr.write("\n")
            sys.stderr.flush()


@contextlib.contextmanager
def _sigterm_as_interrupt(enabled: bool):
    """Turn SIGTERM (a batch system or ``timeout`` ending the job) into
    KeyboardInterrupt while the run loop runs, so the checkpoint gets written."""
    old = None
    if enabled and threading.current_thread() is threading.main_thread():
        def handler(signum, frame):
            raise KeyboardInterrupt("SIGTERM")
        try:
            old = signal.signal(signal.SIGTERM, handler)
        except (ValueError, OSError):  # pragma: no cover - exotic platforms
            old = None
    try:
        yield
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def _node_speed(model, f, d):
    """Largest node speed max_i |dx_i/dt| from a rhs vector ``f``."""
    fn = getattr(model, "node_speed", None)
    if fn is not None:
        return float(np.max(fn(f)))
    if d > 1 and f.size % d == 0:
        return float(np.max(np.linalg.norm(f.reshape(-1, d), axis=1)))
    return float(np.max(np.abs(f)))


def _scene_name(scene) -> str:
    return str(getattr(scene, "name", type(scene).__name__))


def simulate(scene, solver: str = "axi", *, out=None, resolution: int | None = None,
             resume: bool = False, force: bool = False, progress: bool = False,
             t_end: float | None = None, model=None, integrator: str | None = None,
             checkpoint_every: float = 30.0):
    """Run ``scene`` to equilibrium or its end time; return ``(summary, Trajectory)``.

    Parameters
    ----------
    scene : Scene
        Uses ``scene.name``, ``scene.numerics`` (``t_end``, ``integrator``,
        ``rtol``, ``atol``, ``dt``, ``equilibrium_velocity``,
        ``equilibrium_time``, ``save_every``, ``max_steps``) and
        ``scene.physical`` (for ``gap_um``).
    solver : {"axi", "3d"}
    out : path or None
        Folder for ``summary.json``, ``trajectory.npz`` and ``checkpoint.npz``;
        None writes nothing.
    resolution : int or None
        Passed to :func:`~vesiclekit.dynamics.models.make_model`.
    resume : bool
        Continue from ``out/checkpoint.npz`` (fresh start if there is none).
    force : bool
        Overwrite existing results in ``out``.
    progress : bool
        Progress line on stderr.
    t_end : float or None
        Overrides ``scene.numerics.t_end`` (t0).
    model : object, optional
        A ready model (implementing the protocol of
        :mod:`vesiclekit.dynamics.models`) instead of building one.
    integrator : str, optional
        Overrides ``scene.numerics.integrator``.
    checkpoint_every : float
        Wall-clock seconds between checkpoints (only with ``out``).

    Returns
    -------
    summary : dict
        ``scene, solver, status, message, steps, runtime_s, t_final,
        centroid_height, velocity, gap, gap_um, area_strain, tension,
        reduced_volume, volume_error, resolution, integrator`` and counters.
    trajectory : Trajectory
    """
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    numerics = scene.numerics
    t_end = check_number("t_end", numerics.t_end if t_end is None else t_end, gt=0,
                         allow_inf=True)
    out = None if out is None else Path(out)
    ckpt = None
    if out is not None:
        if out.exists() and not out.is_dir():
            raise ValueError(f"out = {str(out)!r} exists and is not a folder")
        if (out / SUMMARY).exists() and not (resume or force):
            raise ValueError(f"{out / SUMMARY} already exists: pass resume=True (--resume) to "
                             f"continue that run or force=True (--force) to overwrite it")
        if (out / CHECKPOINT).exists() and not (out / SUMMARY).exists() \
                and not (resume or force):
            raise ValueError(f"{out / CHECKPOINT} holds an unfinished run: pass resume=True "
                             f"(--resume) to continue it or force=True (--force) to start over")
        if resume and (out / SUMMARY).exists() and not (out / CHECKPOINT).exists():
            raise ValueError(f"cannot resume in {out}: summary.json exists but there is no "
                             f"{CHECKPOINT}; pass force=True (--force) to start over")
        if resume and (out / CHECKPOINT).exists():
            with np.load(out / CHECKPOINT, allow_pickle=False) as data:
                ckpt = {k: data[k] for k in data.files}
        elif force:
            for name in (SUMMARY, TRAJECTORY, CHECKPOINT):
                if (out / name).exists():
                    (out / name).unlink()
        out.mkdir(parents=True, exist_ok=True)

    if model is None:
        model = make_model(solver, scene, resolution)
    y = np.asarray(model.initial_state(), dtype=float).ravel()
    shape0 = np.asarray(model.shape(y))
    node_dim = shape0.shape[1] if (shape0.ndim == 2 and shape0.size == y.size) else 1
    res_used = getattr(model, "resolution", None)
    res_used = resolution if res_used is None else res_used

    name = choose_integrator(integrator or numerics.integrator, model, y.size)
    dt_fixed = numerics.dt
    if name == "rk2" and dt_fixed is None and hasattr(model, "stable_dt"):
        dt_fixed = float(model.stable_dt(y))
    kw = {}
    if name in ("ros2", "ros34", "ros34s") and callable(getattr(model, "jacobian", None)):
        kw["jac"] = model.jacobian
    integ = make_integrator(name, rtol=numerics.rtol, atol=numerics.atol, dt=dt_fixed, **kw)

    meta = {"scene": _scene_name(scene), "solver": solver, "resolution": res_used,
            "integrator": name, "n_unknowns": int(y.size)}
    traj = Trajectory(meta)
    traj.set_extra(getattr(model, "extra_saved", lambda: {})())
    detector = EquilibriumDetector(numerics.equilibrium_velocity, numerics.equilibrium_time)
    t = 0.0
    dt0 = dt_fixed
    steps_before = 0
    runtime_before = 0.0
    next_save = 0.0
    if ckpt is not None:
        cm = json.loads(str(ckpt["checkpoint_meta"]))
        for key in ("scene", "solver", "n_unknowns"):
            if cm.get(key) != meta[key]:
                raise ValueError(f"cannot resume from {out / CHECKPOINT}: it belongs to "
                                 f"{key} = {cm.get(key)!r}, this run has {meta[key]!r}")
        traj = Trajectory.from_arrays(ckpt)
        traj.meta.update(meta)
        y = np.asarray(ckpt["state_y"], dtype=float)
        t = float(ckpt["state_t"])
        dt0 = float(ckpt["state_dt"]) if math.isfinite(float(ckpt["state_dt"])) else dt0
        steps_before = int(cm["steps"])
        runtime_before = float(cm["runtime_s"])
        next_save = float(cm["next_save"])
        since = cm.get("equilibrium_since")
        detector.restore(math.nan if since is None else float(since))

    stepper = Stepper(integ, model.rhs, t, y, remesh=getattr(model, "remesh", None),
                      correct=getattr(model, "correct", None), check=model.check, dt=dt0)
    # explicit adaptive steps capped inside the stability region (model.dt_limit)
    dt_limit = getattr(model, "dt_limit", None)
    dt_limit = dt_limit if (callable(dt_limit) and integ.adaptive and not integ.stiff) else None

    def cap_dt():
        try:
            cap = float(dt_limit(stepper.y))
        except (ValueError, ArithmeticError, RuntimeError):
            return              # keep the previous cap; the error controller still guards
        if math.isfinite(cap) and cap > 0:
            integ.dt_max = cap
        if stepper.dt is not None:
            stepper.dt = min(stepper.dt, integ.dt_max)
    label = f"{meta['scene']} [{solver}, {name}]"
    prog = _Progress(progress, label)
    status, message = None, None
    last_ckpt = time.perf_counter()

    def save_checkpoint():
        cm = {**meta, "steps": steps_before + stepper.steps,
              "runtime_s": runtime_before + time.perf_counter() - wall0,
              "next_save": next_save, "equilibrium_since": detector.state()}
        atomic_savez(out / CHECKPOINT, state_y=stepper.y, state_t=np.array(stepper.t),
                     state_dt=np.array(np.nan if stepper.dt is None else stepper.dt),
                     checkpoint_meta=np.array(json.dumps(_jsonable(cm))), **traj.to_arrays())

    def observe(dt_step):
        """Diagnostics, shapes and the equilibrium test at the current state."""
        nonlocal next_save
        diag = model.diagnostics(stepper.t, stepper.y)
        bad = [k for k in DIAGNOSTICS if k in diag and diag[k] is not None
               and not math.isfinite(float(diag[k]))]
        if bad:
            raise StepFailure(f"diagnostics {', '.join(bad)} are not finite at "
                              f"t = {stepper.t:.6g}")
        speed = _node_speed(model, stepper.current_f(), node_dim)
        traj.record(stepper.t, diag, max_speed=speed, dt=dt_step)
        if stepper.t >= next_save - 1e-12 * max(1.0, next_save):
            traj.add_shape(stepper.t, model.shape(stepper.y))
            next_save = stepper.t + numerics.save_every
        return diag, speed

    with _sigterm_as_interrupt(out is not None):
        try:
            if ckpt is None:
                try:
                    model.check(stepper.y)
                except ContactError as exc:
                    raise exc.at_time(0.0) if not math.isfinite(exc.t) else exc
                observe(0.0)
            if dt_limit is not None:
                cap_dt()
            while status is None:
                if t_end - stepper.t <= 1e-12 * max(1.0, abs(t_end)):
                    status = "end_time"
                    break
                if steps_before + stepper.steps >= numerics.max_steps:
                    status = "failed"
                    message = (f"max_steps = {numerics.max_steps} reached at t = {stepper.t:.6g} "
                               f"before equilibrium or t_end = {t_end:g}")
                    break
                info = stepper.advance(t_end)
                if dt_limit is not None and stepper.steps % DT_LIMIT_EVERY == 0:
                    cap_dt()
                diag, speed = observe(info.dt)
                nodes = stepper.y.reshape(-1, node_dim) if node_dim > 1 else stepper.y[:, None]
                if detector.update(stepper.t, float(diag.get("velocity", np.nan)), speed,
                                   diag.get("centroid_height"), nodes):
                    status = "equilibrium"
                prog.show(stepper.t, diag.get("centroid_height", np.nan), diag.get("gap", np.nan),
                          info.dt, steps_before + stepper.steps)
                if out is not None and time.perf_counter() - last_ckpt > checkpoint_every:
                    save_checkpoint()
                    last_ckpt = time.perf_counter()
        except ContactError as exc:
            status = "contact"
            message = str(exc.at_time(stepper.t) if not math.isfinite(exc.t) else exc)
        except KeyboardInterrupt:
            if out is not None:
                save_checkpoint()
            prog.done()
            raise
        except Exception as exc:  # a failed run reports why, and keeps what it had
            status = "failed"
            message = f"{type(exc).__name__}: {exc}"
    prog.done()

    if len(traj) and (not len(traj.shape_times) or traj.shape_times[-1] < stepper.t):
        try:
            traj.add_shape(stepper.t, model.shape(stepper.y))
        except Exception:  # pragma: no cover - the shape of a good state
            pass
    last = {k: traj.last(k) for k in DIAGNOSTICS + ("max_speed",)} if len(traj) else {}
    gap = last.get("gap", math.nan)
    physical = getattr(scene, "physical", None)
    gap_um = None
    if physical is not None and math.isfinite(gap):
        gap_um = float(physical.gap_um(gap))
    runtime = runtime_before + time.perf_counter() - wall0
    summary = {
        "scene": meta["scene"], "solver": solver, "status": status, "message": message,
        "steps": steps_before + stepper.steps, "runtime_s": runtime,
        "cpu_s": time.process_time() - cpu0,
        "t_final": traj.last("t") if len(traj) else stepper.t,
        "centroid_height": last.get("centroid_height"), "velocity": last.get("velocity"),
        "gap": gap, "gap_um": gap_um, "area_strain": last.get("area_strain"),
        "tension": last.get("tension"), "reduced_volume": last.get("reduced_volume"),
        "volume_error": last.get("volume_error"), "max_speed": last.get("max_speed"),
        "resolution": res_used, "integrator": name, "n_unknowns": int(y.size),
        "t_end": t_end, "resumed": ckpt is not None, "equilibrium_test": detector.how,
        **integ.stats(),
    }
    summary = _jsonable(summary)
    traj.meta.update(status=status)
    if out is not None:
        save_checkpoint()
        traj.save(out / TRAJECTORY)
        atomic_write_text(out / SUMMARY, json.dumps(summary, indent=2) + "\n")
    return summary, traj


def run_scene(scene, solver: str = "axi", out=None, resolution: int | None = None,
              resume: bool = False, force: bool = False, progress: bool = True,
              t_end: float | None = None) -> dict:
    """Run a scene and return its summary (what ``vesiclekit run`` prints).

    Writes ``out/summary.json``, ``out/trajectory.npz`` and
    ``out/checkpoint.npz`` when ``out`` is given; refuses (ValueError) to
    overwrite an existing ``summary.json`` unless ``resume`` or ``force``.
    See :func:`simulate` for the parameters and the summary keys.
    """
    summary, _ = simulate(scene, solver, out=out, resolution=resolution, resume=resume,
                          force=force, progress=progress, t_end=t_end)
    return summary
