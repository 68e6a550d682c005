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
   ``dt_max = model.dt_limit(y)`` at the start and every :data:`DT_LIMIT_EVERY`
   steps, so that the step controller cannot park the step on the stability
   boundary, where a stiff mode neither grows nor decays (book/time-stepping.md);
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
  exits 1.

The output folder
-----------------
* ``out`` is created and probed for writing before anything is computed;
* ``run.lock`` (pid and host of the run, :class:`RunLock`) is held for the
  whole run, so a second run into the same folder is refused; a lock left by a
  process that no longer runs on this host is taken over;
* a finished run (``summary.json``) is never overwritten without ``force`` and
  never resumed;
* ``force`` replaces the old results only once the new run writes its first
  checkpoint, after the scene, the model and the resolution are validated: a
  refused run leaves them as they were;
* ``resume`` continues a started, unfinished run, and only one with the same
  *digest* (:func:`run_digest`): the sha256 of the canonical JSON of the scene
  (``scene.to_dict()`` without :data:`DIGEST_IGNORES`), solver, resolution,
  integrator and state size.  ``t_end`` and ``max_steps`` may differ: they say
  how far to run, not what is computed.  The counters (steps, rhs evaluations,
  rejections, runtime) of a resumed run cover the whole run.
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import signal
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from vesiclekit.errors import RETRYABLE, VesiclekitError, check_number
from vesiclekit.dynamics.events import (ContactError, EquilibriumDetector, StepFailure,
                                        check_state_finite)
from vesiclekit.dynamics.integrators import (Stepper, choose_integrator, make_integrator)
from vesiclekit.dynamics.models import make_model
from vesiclekit.dynamics.trajectory import (DIAGNOSTICS, OPTIONAL_DIAGNOSTICS, Trajectory,
                                            atomic_savez, atomic_write_text, load_npz)

SUMMARY = "summary.json"
TRAJECTORY = "trajectory.npz"
CHECKPOINT = "checkpoint.npz"
LOCK = "run.lock"
#: Accepted steps between refreshes of an explicit integrator's ``dt_max`` from
#: ``model.dt_limit(y)`` (optional model method: the largest step inside the
#: method's stability region; see :meth:`vesiclekit.tri.model.TriModel.dt_limit`).
DT_LIMIT_EVERY = 100
#: Summary entries that describe the final state: null when the run failed.
RESULT_KEYS = ("t_final",) + DIAGNOSTICS[:3] + ("gap_um",) + DIAGNOSTICS[3:] + ("max_speed",)
#: Parts of ``scene.to_dict()`` left out of the run digest (how far to run, and words).
DIGEST_IGNORES = ("description", "numerics.t_end", "numerics.max_steps")
#: What a checkpoint must hold.
CHECKPOINT_ARRAYS = ("state_y", "state_t", "state_dt", "checkpoint_meta", "t")
_START_OVER = "; pass force=True (--force) to start over"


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


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch system or ``timeout`` ending the job) during a run.

    A ``KeyboardInterrupt``, so the run loop writes its checkpoint before it
    propagates; the command line exits with ``128 + signum`` (143).
    """

    signum = int(signal.SIGTERM)


@contextlib.contextmanager
def _sigterm_as_interrupt(enabled: bool):
    """Turn SIGTERM into :class:`Terminated` while the run loop runs, so the
    checkpoint gets written."""
    old = None
    if enabled and threading.current_thread() is threading.main_thread():
        def handler(signum, frame):
            raise Terminated("SIGTERM")
        try:
            old = signal.signal(signal.SIGTERM, handler)
        except (ValueError, OSError):  # pragma: no cover - exotic platforms
            old = None
    try:
        yield
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def _pid_alive(pid: int) -> bool:
    """True if a process ``pid`` runs on this host (or may: no permission to ask)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


class RunLock:
    """Exclusive use of an output folder for one run: the file ``run.lock``.

    The file is created with ``O_CREAT | O_EXCL`` (of two runs starting
    together exactly one gets it) and holds the pid, host and start time of its
    run; :meth:`release` removes it however the run ends.  A lock whose
    process no longer runs on this host is stale and taken over; a lock from
    another host cannot be checked and is respected.

    Raises
    ------
    ValueError
        from :meth:`acquire`, when another run holds the folder (the message
        names it and the lock file).
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / LOCK
        self.held = False
        self.owner = {"pid": os.getpid(), "host": socket.gethostname()}

    def holder(self) -> dict | None:
        """What the lock file says (None when it is unreadable or being written)."""
        try:
            info = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return None
        return info if isinstance(info, dict) else None

    def _stale(self, info) -> bool:
        if not info or info.get("host") != self.owner["host"]:
            return False
        pid = info.get("pid")
        return isinstance(pid, int) and pid > 0 and not _pid_alive(pid)

    def _busy(self, info) -> str:
        if info:
            who = (f"pid {info.get('pid')} on {info.get('host')}, started "
                   f"{info.get('started', '?')}")
        else:
            who = "its lock file cannot be read"
        return (f"out = {str(self.folder)!r} is in use by another run ({who}): wait for it to "
                f"end, or delete {self.path} if no run uses the folder")

    def acquire(self) -> "RunLock":
        """Take the lock, or raise ValueError naming the run that holds it."""
        me = {**self.owner, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
            except FileExistsError:
                info = self.holder()
                if self._stale(info):  # its run died without cleaning up
                    with contextlib.suppress(FileNotFoundError):
                        self.path.unlink()
                    continue
                raise ValueError(self._busy(info)) from None
            except OSError as exc:
                raise ValueError(f"out = {str(self.folder)!r}: cannot create {self.path}: "
                                 f"{exc.strerror or exc}") from None
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(me) + "\n")
            self.held = True
            return self
        raise ValueError(self._busy(self.holder()))

    def release(self) -> None:
        """Remove the lock file if it is still this run's."""
        if not self.held:
            return
        self.held = False
        info = self.holder()
        if info is None or (info.get("pid"), info.get("host")) == (self.owner["pid"],
                                                                     self.owner["host"]):
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def _prepare_folder(out: Path) -> bool:
    """Create ``out`` and prove that files can be written in it, before any work.

    Returns True when the folder was created here (so that a refused run can
    remove it again)."""
    if out.exists() and not out.is_dir():
        raise ValueError(f"out = {str(out)!r} exists and is not a folder")
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".probe-")
        try:
            os.write(fd, b"probe\n")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        where = exc.filename if exc.filename is not None else ""
        where = f" ({os.fspath(where)})" if where and os.fspath(where) != str(out) else ""
        raise ValueError(f"out = {str(out)!r} is not a writable folder: {why}{where}") from None
    return created


def _finished_status(out: Path):
    try:
        return json.loads((out / SUMMARY).read_text()).get("status")
    except (OSError, ValueError, AttributeError):  # unreadable, not JSON, not a table:
        return None                                  # still a finished run's


def load_checkpoint(path):
    """Read ``checkpoint.npz``: ``(arrays, meta, trajectory)``.

    Raises ``ValueError`` naming the file when it is not a valid checkpoint
    (empty, truncated, garbage, or with parts missing or inconsistent).
    """
    path = Path(path)
    data = load_npz(path, "checkpoint", require=CHECKPOINT_ARRAYS, hint=_START_OVER)
    try:
        meta = json.loads(str(data["checkpoint_meta"]))
        if not isinstance(meta, dict):
            raise ValueError("its record is not a table")
        for key in ("steps", "runtime_s", "next_save"):
            if key not in meta:
                raise ValueError(f"its record lacks {key}")
        y = np.asarray(data["state_y"], dtype=float).ravel()
        t = float(np.asarray(data["state_t"], dtype=float).reshape(-1)[0])
        if not y.size or not np.all(np.isfinite(y)) or not math.isfinite(t):
            raise ValueError("its state is empty or not finite")
        traj = Trajectory.from_arrays(data)
        if not len(traj) or traj.last("t") != t:
            raise ValueError("its time series does not end at its state")
    except Exception as exc:  # a damaged file can fail in any way: one message, no traceback
        from vesiclekit.dynamics.trajectory import _reason
        raise ValueError(f"{path} is not a valid checkpoint file ({_reason(exc)})"
                         f"{_START_OVER}") from None
    return data, meta, traj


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


def run_identity(scene, solver: str, resolution, integrator: str, n_unknowns: int) -> dict:
    """What a run computes, as plain JSON values: the input of :func:`run_digest`.

    ``{"scene": scene.to_dict() without DIGEST_IGNORES, "solver", "resolution",
    "integrator", "n_unknowns"}``; a stand-in scene without ``to_dict`` (tests,
    notebooks) contributes its name and numerics.
    """
    to_dict = getattr(scene, "to_dict", None)
    if callable(to_dict):
        described = to_dict()
    else:
        numerics = getattr(scene, "numerics", None)
        described = {"name": _scene_name(scene),
                     "numerics": (dataclasses.asdict(numerics)
                                  if dataclasses.is_dataclass(numerics) else {})}
    described = json.loads(json.dumps(_jsonable(described), default=str))
    for dotted in DIGEST_IGNORES:
        *parents, leaf = dotted.split(".")
        table = described
        for key in parents:
            table = table.get(key) if isinstance(table, dict) else None
        if isinstance(table, dict):
            table.pop(leaf, None)
    return {"scene": described, "solver": str(solver), "resolution": _jsonable(resolution),
            "integrator": str(integrator), "n_unknowns": int(n_unknowns)}


def run_digest(identity: dict) -> str:
    """sha256 of the canonical JSON (sorted keys, no spaces) of :func:`run_identity`."""
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False,
                      default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _flatten(table, prefix=""):
    flat = {}
    for key, value in table.items():
        if isinstance(value, dict) and value:
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


#: SI inputs of a physical scene, shown in the units of the scene file.
_USER_UNITS = {"scene.physical.radius": ("scene.physical.radius_um", 1e6),
               "scene.physical.debye_length": ("scene.physical.debye_nm", 1e9),
               "scene.physical.sigma_glass": ("scene.physical.sigma_glass_mC", 1e3)}


def identity_differences(then: dict, now: dict, limit: int = 8) -> list:
    """What differs between two :func:`run_identity` records, for a message.

    ``["scene.physical.radius_um = 10 in the checkpoint, 12 now",
    "scene.vesicle.g0 = 20.85 in the checkpoint, 43.23 now", ...]``: the
    physical inputs first (what a user edits), then the rest.
    """
    a, b = _flatten(then), _flatten(now)

    def show(key, table):
        if key not in table:
            return "(not set)"
        value = table[key]
        if key in _USER_UNITS and isinstance(value, (int, float)):
            return f"{value * _USER_UNITS[key][1]:.6g}"
        if isinstance(value, float):
            return f"{value:.10g}"
        return json.dumps(value, default=str)

    keys = [k for k in sorted(set(a) | set(b)) if a.get(k, ...) != b.get(k, ...)]
    keys.sort(key=lambda k: not k.startswith("scene.physical."))
    diffs = [f"{_USER_UNITS.get(k, (k,))[0]} = {show(k, a)} in the checkpoint, "
             f"{show(k, b)} now" for k in keys]
    if len(diffs) > limit:
        diffs = diffs[:limit] + [f"and {len(diffs) - limit} more"]
    return diffs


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
        ``max_steps`` or a failure).
    model : object, optional
        A ready model (implementing :class:`vesiclekit.protocols.Model`) instead of
        building one.
    integrator : str, optional
        Overrides ``scene.numerics.integrator``.
    checkpoint_every : float
        Wall-clock seconds between checkpoints (only with ``out``).

    Returns
    -------
    summary : dict
        ``scene, solver, status, ok, message``, the result fields
        :data:`RESULT_KEYS` (null when the run failed), ``last_good_state``
        (failed runs only, else null), ``steps, runtime_s, cpu_s, resolution,
        integrator, n_unknowns, t_end`` (``"inf"`` for an infinite one),
        ``resumed, equilibrium_test, digest`` and the integrator's counters.
        Plain JSON values (NaN and inf become null).
    trajectory : Trajectory

    Raises
    ------
    ValueError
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
    t_end = check_number("t_end", scene.numerics.t_end if t_end is None else t_end, gt=0,
                         allow_inf=True)
    if resume and force:
        raise ValueError("resume and force exclude each other: resume continues an unfinished "
                         "run, force replaces the results with a new one")
    if out is not None and not str(out).strip():
        raise ValueError(f"out = {str(out)!r} is empty: it must name a folder for the results")
    out = None if out is None else Path(out)
    if out is None:
        return _simulate(scene, solver, None, resolution, resume, force, progress, t_end, model,
                         integrator, checkpoint_every)
    # SIGTERM from here on ends the run like Ctrl-C: checkpoint (if any), lock released
    with _sigterm_as_interrupt(True):
        created = _prepare_folder(out)
        try:
            with RunLock(out):
                return _simulate(scene, solver, out, resolution, resume, force, progress,
                                 t_end, model, integrator, checkpoint_every)
        except BaseException:
            if created:  # a refused run leaves no trace: not even the folder it made
                with contextlib.suppress(OSError):
                    out.rmdir()  # only if empty
            raise


def _simulate(scene, solver, out, resolution, resume, force, progress, t_end, model,
              integrator, checkpoint_every):
    """:func:`simulate` once ``out`` is ready and locked."""
    wall0 = time.perf_counter()
    cpu0 = time.process_time()
    numerics = scene.numerics
    ckpt = None
    replace_old = False  # old results in out, to go when the new run first writes
    if out is not None:
        finished = (out / SUMMARY).exists()
        started = (out / CHECKPOINT).exists()
        if finished and not force:
            if resume:
                raise ValueError(
                    f"cannot resume in {out}: the run there is finished (status "
                    f"{_finished_status(out)!r} in {SUMMARY}) and a finished run is not "
                    f"resumed; to run it again from the start pass force=True (--force) "
                    f"instead of resume")
            raise ValueError(f"{out / SUMMARY} already exists: a finished run is not "
                             f"overwritten; pass force=True (--force) to replace it")
        if started and not finished and not (resume or force):
            raise ValueError(f"{out / CHECKPOINT} holds an unfinished run: pass resume=True "
                             f"(--resume) to continue it or force=True (--force) to start over")
        if resume and started:
            ckpt = load_checkpoint(out / CHECKPOINT)
        replace_old = force and any((out / n).exists() for n in (SUMMARY, TRAJECTORY,
                                                                 CHECKPOINT))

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
    integ = make_integrator(name, rtol=numerics.rtol, atol=numerics.atol, dt=dt_fixed,
                            model=model)

    identity = run_identity(scene, solver, res_used, name, y.size)
    digest = run_digest(identity)
    meta = {"scene": _scene_name(scene), "solver": solver, "resolution": res_used,
            "integrator": name, "n_unknowns": int(y.size), "digest": digest}
    traj = Trajectory(meta)
    traj.set_extra(getattr(model, "extra_saved", lambda: {})())
    detector = EquilibriumDetector(numerics.equilibrium_velocity, numerics.equilibrium_time,
                                   equilibrium_force=numerics.equilibrium_force)
    t = 0.0
    dt0 = dt_fixed
    steps_before = 0
    runtime_before = 0.0
    cpu_before = 0.0
    counts_before = {}
    next_save = 0.0
    if ckpt is not None:
        data, cm, traj = ckpt
        path = out / CHECKPOINT
        if cm.get("digest") is None:
            raise ValueError(f"cannot resume from {path}: it records no run digest, so it "
                             f"cannot be shown to belong to this scene{_START_OVER}")
        if cm["digest"] != digest:
            diffs = identity_differences(cm.get("identity") or {}, identity)
            raise ValueError(f"cannot resume from {path}: it belongs to another run ("
                             + ("; ".join(diffs) or "digest differs") + ")" + _START_OVER)
        traj.meta.update(meta)
        y = np.asarray(data["state_y"], dtype=float).ravel()
        t = float(np.asarray(data["state_t"]).reshape(-1)[0])
        if t_end - t <= 1e-12 * max(1.0, abs(t_end)):
            raise ValueError(f"t_end = {t_end:g} is not after the time t = {t:.6g} of the "
                             f"checkpoint {path}: pass a later t_end (--t-end) to continue "
                             f"the run")
        dt_saved = float(np.asarray(data["state_dt"]).reshape(-1)[0])
        dt0 = dt_saved if math.isfinite(dt_saved) and dt_saved > 0 else dt0
        steps_before = int(cm["steps"])
        runtime_before = float(cm["runtime_s"])
        cpu_before = float(cm.get("cpu_s", 0.0))
        counts_before = {k: int(v) for k, v in (cm.get("counters") or {}).items()}
        next_save = float(cm["next_save"])
        since = cm.get("equilibrium_since")
        detector.restore(math.nan if since is None else float(since))
        # a model that remeshes with a new node count continues on the checkpoint's mesh
        restore_saved = getattr(model, "restore_saved", None)
        if restore_saved is not None:
            restore_saved(traj.extra, y)

    stepper = Stepper(integ, model.rhs, t, y, remesh=getattr(model, "remesh", None),
                      correct=getattr(model, "correct", None), check=model.check, dt=dt0)
    # the last good state: accepted by the stepper, finite diagnostics, recorded
    good_t, good_y = (t, y.copy()) if ckpt is not None else (None, None)
    good_steps = steps_before  # accepted steps up to the last good state
    # explicit adaptive steps capped inside the stability region (model.dt_limit)
    dt_limit = getattr(model, "dt_limit", None)
    dt_limit = dt_limit if (callable(dt_limit) and integ.adaptive and not integ.stiff) else None

    def cap_dt():
        try:
            cap = float(dt_limit(stepper.y))
        except RETRYABLE + (VesiclekitError,):
            return              # keep the previous cap; the error controller still guards
        if math.isfinite(cap) and cap > 0:
            integ.dt_max = cap
        if stepper.dt is not None:
            stepper.dt = min(stepper.dt, integ.dt_max)
    label = f"{meta['scene']} [{solver}, {name}]"
    prog = _Progress(progress, label)
    status, message = None, None
    last_ckpt = time.perf_counter()

    def counters() -> dict:
        now = integ.stats()
        return {k: counts_before.get(k, 0) + int(now.get(k, 0))
                for k in list(now) + [k for k in counts_before if k not in now]}

    def retire_old(keep=()):
        """Remove the results a forced run replaces (after its first write)."""
        nonlocal replace_old
        if replace_old:
            for fname in (SUMMARY, TRAJECTORY, CHECKPOINT):
                if fname not in keep:
                    with contextlib.suppress(FileNotFoundError):
                        (out / fname).unlink()
            replace_old = False

    def save_checkpoint() -> bool:
        """Write the checkpoint at the last good state (False: none yet)."""
        if good_y is None:
            return False
        cm = {**meta, "identity": identity, "steps": good_steps,
              "runtime_s": runtime_before + time.perf_counter() - wall0,
              "cpu_s": cpu_before + time.process_time() - cpu0, "counters": counters(),
              "next_save": next_save, "equilibrium_since": detector.state(),
              "status": status}
        atomic_savez(out / CHECKPOINT, state_y=good_y, state_t=np.array(good_t),
                     state_dt=np.array(np.nan if stepper.dt is None else stepper.dt),
                     checkpoint_meta=np.array(json.dumps(_jsonable(cm))), **traj.to_arrays())
        retire_old(keep=(CHECKPOINT,))
        return True

    def observe(dt_step):
        """Diagnostics, shapes and the equilibrium test at the current state."""
        nonlocal next_save, good_t, good_y, good_steps
        diag = model.diagnostics(stepper.t, stepper.y)
        bad = [k for k in DIAGNOSTICS if k not in OPTIONAL_DIAGNOSTICS and k in diag
               and diag[k] is not None and not math.isfinite(float(diag[k]))]
        if bad:
            raise StepFailure(f"diagnostics {', '.join(bad)} are not finite at "
                              f"t = {stepper.t:.6g}")
        speed = _node_speed(model, stepper.current_f(), node_dim)
        traj.record(stepper.t, diag, max_speed=speed, dt=dt_step)
        if hasattr(model, "restore_saved"):   # its extra arrays follow a remesh
            traj.set_extra(model.extra_saved())
        good_t, good_y = stepper.t, np.array(stepper.y, dtype=float)
        good_steps = steps_before + stepper.steps
        if stepper.t >= next_save - 1e-12 * max(1.0, next_save):
            traj.add_shape(stepper.t, model.shape(stepper.y))
            next_save = stepper.t + numerics.save_every
        return diag, speed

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
            # an infinite end time is never reached (inf - t <= inf would say it is)
            if math.isfinite(t_end) and \
                    t_end - stepper.t <= 1e-12 * max(1.0, abs(t_end)):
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
                               diag.get("centroid_height"), nodes,
                               force_balance=diag.get("force_balance")):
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
    except VesiclekitError as exc:
        # a physics failure no smaller step avoids (StepFailure), a mesh that no longer
        # resolves the membrane (ResolutionLimit): the run reports why, keeps what it had
        status = "failed"
        message = f"{type(exc).__name__}: {exc}"
    except Exception:
        # anything else is a bug (TypeError, IndexError, a plain ValueError): it is not a
        # result and surfaces as a traceback, after the checkpoint keeps the good states
        if out is not None:
            with contextlib.suppress(OSError):
                save_checkpoint()
        prog.done()
        raise
    prog.done()
    if status == "end_time" and message is None:
        message = detector.why_not()  # e.g. slow, but the film is still draining
    if status == "failed":
        message = (f"{message} (the last good state, t = {good_t:.6g}, is under "
                   f"last_good_state)" if good_t is not None else
                   f"{message} (no good state was reached)")

    if good_y is not None and (not len(traj.shape_times) or traj.shape_times[-1] < good_t):
        with contextlib.suppress(Exception):  # the shape of a good state; never fatal
            traj.add_shape(good_t, model.shape(good_y))
    state = {k: (traj.last(k) if len(traj) else None) for k in DIAGNOSTICS + ("max_speed",)}
    state["t_final"] = traj.last("t") if len(traj) else None
    physical = getattr(scene, "physical", None)
    gap = state.get("gap")
    state["gap_um"] = (float(physical.gap_um(gap)) if physical is not None and gap is not None
                       and math.isfinite(gap) else None)
    ok = status != "failed"
    result = {k: (state[k] if ok else None) for k in RESULT_KEYS}
    last_good = None
    if not ok and len(traj):
        last_good = {"t": state["t_final"],
                     **{k: state[k] for k in RESULT_KEYS if k != "t_final"}}
    summary = {
        "scene": meta["scene"], "solver": solver, "status": status, "ok": ok,
        "message": message, **result, "last_good_state": last_good,
        "steps": good_steps,  # the accepted steps the trajectory holds
        "runtime_s": runtime_before + time.perf_counter() - wall0,
        "cpu_s": cpu_before + time.process_time() - cpu0,
        "resolution": res_used, "integrator": name, "n_unknowns": int(y.size),
        "t_end": t_end if math.isfinite(t_end) else "inf", "resumed": ckpt is not None,
        "equilibrium_test": detector.how, "digest": digest, **counters(),
    }
    summary = _jsonable(summary)
    traj.meta.update(status=status, ok=ok, message=message)
    if out is not None:
        if not save_checkpoint():
            retire_old()
        traj.save(out / TRAJECTORY)
        atomic_write_text(out / SUMMARY, json.dumps(summary, indent=2) + "\n")
    return summary, traj


def run_scene(scene, solver: str = "axi", out=None, resolution: int | None = None,
              resume: bool = False, force: bool = False, progress: bool = True,
              t_end: float | None = None) -> dict:
    """Run a scene and return its summary (what ``vesiclekit run`` prints).

    Writes ``out/summary.json``, ``out/trajectory.npz`` and
    ``out/checkpoint.npz`` when ``out`` is given; refuses (ValueError) to
    overwrite a finished run unless ``force``, and resumes only an unfinished
    one with the same digest.
    See :func:`simulate` for the parameters and the summary keys.
    """
    summary, _ = simulate(scene, solver, out=out, resolution=resolution, resume=resume,
                          force=force, progress=progress, t_end=t_end)
    return summary
