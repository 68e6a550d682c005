"""One grid point of a sweep: its run (:func:`run_task`, what a worker process or a Dask
worker executes) and its row; :mod:`vesiclekit.sweep` re-exports :func:`run_task`.

The run carries up to three trackers beside the run loop's own: the counted budget
(:class:`StepBudget`, ``max_steps`` accepted steps, status ``step_budget``), the
molecular-film limit (:class:`~vesiclekit.dynamics.trackers.MolecularFilmLimit`, status
``molecular_film``) and the wall-clock safety net
(:class:`~vesiclekit.dynamics.trackers.WallClockCap`, status ``timeout``), which a run
within its budget does not reach and whose row says so.  Each of the first two ends a
run at the same state on every machine; numpy's BLAS runs on one thread
(:func:`vesiclekit.config.one_blas_thread`) so that the steps themselves are the same too.
"""
from __future__ import annotations

import hashlib
import json
import math
import signal
import threading
import time
from pathlib import Path

from .errors import ParameterError
from . import solvers as _solvers
from .config import one_blas_thread
from .dynamics.trackers import Finished, Tracker

#: The columns of ``results.csv`` before the grid keys (in this order).
COLUMNS = ("index", "run", "series", "solver", "resolution", "radius_um", "debye_nm", "charged",
           "kappa_kT", "viscosity_ratio", "g0", "kappa_ie", "psi_ie", "start_height",
           "t_end", "t_end_s", "status", "gap", "gap_um", "area_strain", "tension",
           "centroid_height", "velocity", "reduced_volume", "t_final", "t_final_s",
           "t_equilibrium", "t_equilibrium_s", "steps", "wall_s", "message")


class _HardTimeout(BaseException):
    """The last resort when a run does not come back to the run loop in time."""


class StepBudget(Tracker):
    """A counted budget: ends the run after ``max_steps`` accepted steps (the whole run's,
    a resumed run's earlier steps included) with status ``"step_budget"``.  Not a result
    (``ok`` false): the row holds the last state and says where the budget left it, the
    same on every machine."""

    priority = 41

    def __init__(self, max_steps: int):
        self.max_steps = int(max_steps)

    def handle(self, step, run):
        if step.steps >= self.max_steps:
            raise Finished("step_budget", ok=False, message=(
                f"step budget of {self.max_steps} steps reached at t = {step.t:.6g}: the "
                "run's own end (equilibrium, end time) was not reached"))


def _fingerprint(task: dict) -> str:
    keys = ("scene", "solver", "resolution", "t_end", "t_end_s", "min_film_nm")
    given = {k: task.get(k) for k in keys}
    chosen = task.get("resolution_used")
    if task.get("resolution") is None and chosen is not None \
            and chosen != _solvers.default_resolution(task["solver"]):
        # a point the solver's default does not resolve runs at more nodes: another
        # run; a point at the default keeps the key of a run that names none
        given["resolution_used"] = chosen
    text = json.dumps(given, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def _finite(v):
    if v is None:
        return None
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _same(asked, computed) -> bool:
    """True when a grid value and the scene's value of it agree to round-off (the
    grid's 10.0 is the row's 10.0, not 9.999999999999998 from SI units and back)."""
    numbers = all(isinstance(v, (int, float)) and not isinstance(v, bool)
                  for v in (asked, computed))
    return numbers and math.isclose(asked, computed, rel_tol=1e-9, abs_tol=0.0)


def _input_columns(task: dict, scene) -> dict:
    """The input columns of a row: what was run, read from the scene that ran.

    A grid value is written only where the scene does not give the column (``series``,
    ``salt_mM``), or, for a column it gives, where the two agree to round-off (then the
    grid's own digits).  A grid value that disagrees with what was run never replaces
    it.  Without a scene (it could not be built: an error row) the columns are the grid
    point as asked."""
    row = {"index": task["index"], "run": task["run"], "solver": task["solver"],
           "resolution": (task.get("resolution") if task.get("resolution") is not None
                          else task.get("resolution_used")), "start_height": None, "charged": None,
           "t_end": None, "t_end_s": task.get("t_end_s")}
    if scene is None:
        row.update(task["point"])
        return row
    phys = scene.physical
    row.update(g0=scene.g0, kappa_kT=scene.kappa_kT, viscosity_ratio=scene.viscosity_ratio,
               start_height=scene.start_height, charged=scene.charged)
    if scene.electrostatics is not None:
        row.update(kappa_ie=scene.electrostatics.kappa_ie, psi_ie=scene.electrostatics.psi_ie)
    if phys is not None:
        row["radius_um"] = phys.radius * 1e6
        row["debye_nm"] = (phys.debye_length * 1e9 if scene.charged
                           and phys.debye_length is not None else None)
    computed = set(row)
    for key, value in task["point"].items():
        if key not in computed:
            row[key] = value
        elif _same(value, row[key]):
            row[key] = value
    return row


def run_task(task: dict) -> dict:
    """Run one grid point and return its row (never raises for a bad run).

    ``task`` holds ``index``, ``run`` (folder name), ``point``, ``scene`` (the
    scene table), ``solver``, ``resolution``, ``t_end``/``t_end_s``,
    ``max_steps`` (None: no count), ``wall_time_s`` (the safety net),
    ``min_film_nm``, ``run_dir`` (or None) and ``resume`` (continue from the run's
    checkpoint).  The row's ``status`` is the run's own, or ``step_budget``,
    ``molecular_film``, ``timeout`` or ``error``.
    """
    wall0 = time.perf_counter()
    cap = float(task["wall_time_s"])
    scene = None
    old_handler = None
    use_alarm = (threading.current_thread() is threading.main_thread()
                 and hasattr(signal, "SIGALRM"))
    try:
        from .scene import Scene
        from .dynamics.models import make_model
        from .dynamics.simulate import simulate
        from .dynamics.trackers import MolecularFilmLimit, WallClockCap
        scene = Scene.from_dict(task["scene"], name=task["run"])
        t_end = task.get("t_end")
        if task.get("t_end_s") is not None:
            if scene.physical is None:
                raise ParameterError("t_end_s needs a physical scene (vesicle.radius_um); "
                                     "give t_end in t0 instead")
            t_end = float(task["t_end_s"]) / scene.physical.t0
        row = _input_columns(task, scene)
        row["t_end"] = t_end if t_end is not None else scene.numerics.t_end
        if use_alarm:
            def _alarm(signum, frame):
                raise _HardTimeout(f"wall time cap {cap:g} s overrun: the run did not return")
            old_handler = signal.signal(signal.SIGALRM, _alarm)
            signal.alarm(int(cap * 1.5 + 30))
        model = make_model(task["solver"], scene, task.get("resolution"))
        film_nm = float(task.get("min_film_nm") or 0.0)
        trackers = [WallClockCap(cap, status="timeout")]
        if task.get("max_steps") is not None:
            trackers.append(StepBudget(task["max_steps"]))
        if film_nm > 0 and scene.physical is not None and scene.wall:
            trackers.append(MolecularFilmLimit(film_nm, scene.physical.radius))
        run_dir = task.get("run_dir")
        resume = bool(task.get("resume")) and run_dir is not None
        if resume:
            # the summary a capped stop wrote is no result (the row says timeout): set it
            # aside so that the run loop continues from the checkpoint, which it keeps
            summary_path = Path(run_dir) / "summary.json"
            if summary_path.exists() and (Path(run_dir) / "checkpoint.npz").exists():
                summary_path.replace(Path(run_dir) / "summary-timeout.json")
        with one_blas_thread():
            summary, _ = simulate(scene, task["solver"], out=run_dir, model=model,
                                  resolution=task.get("resolution"), t_end=t_end,
                                  resume=resume, force=not resume, progress=False,
                                  trackers=trackers)
        status, message = summary.get("status"), summary.get("message")
        if status == "timeout":
            message = f"stopped by the wall-clock safety net, not a result: {message}"
        # a run stopped by the wall-time cap or the molecular film carries no result of its
        # own: its row holds the last good state the run reached (a failed run's row holds
        # no state at all)
        state = summary
        if status in ("timeout", "step_budget", "molecular_film") \
                and not summary.get("ok", True):
            state = {**summary, **(summary.get("last_good_state") or {})}
            state["t_final"] = state.get("t")
        t_final = _finite(state.get("t_final"))
        row.update(status=status, message=message or None,
                   **{k: _finite(state.get(k)) for k in
                      ("gap", "gap_um", "area_strain", "tension", "centroid_height",
                       "velocity", "reduced_volume")},
                   t_final=t_final, steps=summary.get("steps"))
        if row["resolution"] is None:
            row["resolution"] = summary.get("resolution")
        # a time to rest the run did not resolve (the summary's message says why) is no
        # equilibrium time: t_final only bounds it
        rested = status == "equilibrium" and summary.get("rest_time_resolved") is not False
        if rested:
            row["t_equilibrium"] = t_final
        if scene.physical is not None and t_final is not None:
            row["t_final_s"] = scene.physical.time_s(t_final)
            if rested:
                row["t_equilibrium_s"] = row["t_final_s"]
    except _HardTimeout as exc:
        row = _input_columns(task, scene)
        row.update(status="timeout", message=str(exc))
    except Exception as exc:
        # Broad on purpose, per point: a point whose scene cannot be built, or whose run
        # raises (even a bug: simulate lets those through, after its checkpoint), becomes
        # an error row with the exception's type and message, so that the other points'
        # finished rows are never lost with it.  The row says "error", never a result.
        row = _input_columns(task, scene)
        row.update(status="error", message=f"{type(exc).__name__}: {exc}".splitlines()[0])
    finally:
        if use_alarm and old_handler is not None:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old_handler)
    row["wall_s"] = time.perf_counter() - wall0
    return {c: row.get(c) for c in _ordered(row)}


def _ordered(row):
    return list(COLUMNS) + [k for k in row if k not in COLUMNS]



def _error_row(task, exc):
    row = _input_columns(task, None)
    row.update(status="error", message=f"{type(exc).__name__}: {exc}".splitlines()[0])
    return {c: row.get(c) for c in _ordered(row)}
