"""Parameter sweeps: one base scene over a grid, on local processes or a Dask cluster.

A sweep is a base scene (a preset name, a TOML path or an inline table) and a
grid of changes to it.  Every point of the grid is one run of
:func:`vesiclekit.dynamics.simulate.simulate`, written to its own folder, and
one row of ``results.csv``.  The rows are sorted by grid index, so the same
inputs give the same table whichever way the runs were scheduled (only
``wall_s`` differs between machines).

Sweep file layout (TOML)::

    name = "gaps"
    base = "paper-charged"      # preset or path; or an inline [scene] table
    solver = "axi"              # "axi" or "3d"
    resolution = 25             # optional (axi: meridian nodes; 3d: level); none: each
                                # point at the solver's default or what its scene needs
    max_steps = 2000            # optional counted budget: accepted steps per run
    wall_time_s = 600.0         # safety net on each run's wall time (s), never a budget
    min_film_nm = 1.0           # stop a physical run whose film is thinner (nm); 0: never
    t_end_s = 3600.0            # optional end time in seconds (physical scenes)
    # t_end = 2000.0            # ... or in t0
    [grid]                      # the product of these lists
    radius_um = [1.0, 10.0, 50.0]
    debye_nm = [214.0, 5.5]

``[[grids]]`` (a list of tables) instead of ``[grid]`` gives the union of
several products, in order.  Grid keys: ``radius_um``, ``g0`` (converted to a
radius for a physical base), ``debye_nm``, ``salt_mM``, ``charged`` (false
drops the electrostatics), ``kappa_kT``, ``viscosity_ratio``,
``start_height``, ``solver``, ``resolution``, ``t_end_s``, ``t_end``, and
``series`` (a label carried into the rows, changing nothing).  A point's
``t_end`` or ``t_end_s`` replaces the sweep's end time.

Every value is checked before any run starts, as the scene checks the input it
sets (:mod:`vesiclekit.sweep_checks`): ``charged`` takes only ``true`` and
``false``, a number is a number in the scene's range, and keys that set the
same input (``radius_um`` and ``g0``, ``debye_nm`` and ``salt_mM``, ``t_end``
and ``t_end_s``; ``charged = false`` beside a Debye length) are refused
together, naming both.  A row's input columns are read from the scene that
ran, never copied from the grid over it.

What can go wrong with a run becomes its row, never a crashed sweep:

* the run's own status (``equilibrium``, ``end_time``, ``contact``,
  ``failed``), with the solver's message;
* ``step_budget``: the run made ``max_steps`` accepted steps before its own
  end; the row holds the last good state (the gap reached so far) and a
  re-run with a larger budget continues from the run's checkpoint;
* ``timeout``: the run passed ``wall_time_s``, a safety net that a run within
  its budget should never reach; the row says so, holds the last good state
  and a re-run continues from the checkpoint;
* ``molecular_film``: the film between the membrane and the wall became
  thinner than ``min_film_nm`` (1 nm, the size of a hydration layer or of a
  lipid headgroup).  Below it a continuous Newtonian film, the premise of the
  lubrication the solvers resolve, no longer exists: the run stops there, a
  physical limit of the continuum model and not a solver failure, and the row
  holds the last state above the limit and the time it was reached (a film
  drained this far is in molecular contact with the glass);
* ``error``: the scene could not be built or the run raised; the row holds the
  exception.

Rows are a function of the inputs, the same on local processes and on a Dask
cluster, for every status but ``timeout`` (how far a run got within the
safety net depends on the machine's speed: hence the budgets are end times and
step counts).  ``python -m vesiclekit sweep`` exits 1 when rows failed
(``error`` or ``failed``) and says how many and where their errors are.

Resolution: a sweep (or point) that gives none runs each point at
:func:`vesiclekit.solvers.choose_resolution`, the solver's default or, where the
point's scene needs more (a thin Debye layer under a large vesicle), that many;
the ``resolution`` column says which.

Resume: a re-run of the same sweep into the same folder skips every point
whose ``row.json`` exists with the same inputs and a final status (anything
but ``timeout``, ``error`` and a ``step_budget`` the new budget raises).  The
inputs are compared, not the code: after changing the solvers, run with
``resume=False`` (``--no-resume``).
"""
from __future__ import annotations

import copy
import csv
import itertools
import json
import os
import uuid
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from .tables import write_csv  # noqa: F401  (the paper's tables use it from here)
from .sweep_progress import SweepProgress, WidgetProgress, _progress_object  # noqa: F401
from .errors import (ParameterError, check_choice, check_int, check_number, check_string,
                     _fmt, _kind)
from .sweep_checks import GRID_CHECKS, check_grid, check_time_keys
from .toml_files import read_toml
from . import solvers as _solvers
from .solvers import NAMES as SOLVER_NAMES

# The run of one point (and the scene checks) import the solvers: only when a sweep runs,
# not when the command line lists its commands.
_FROM_SWEEP_RUN = ("COLUMNS", "_error_row", "_fingerprint", "run_task")


def __getattr__(name):
    if name in _FROM_SWEEP_RUN:
        from . import sweep_run
        return getattr(sweep_run, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: Grid keys a sweep understands (each checked as the scene checks the input it sets).
GRID_KEYS = tuple(GRID_CHECKS)

#: Default wall-clock safety net of each run (s): a run that reaches it says so
#: (status ``timeout``); what a run shows is decided by its end time and ``max_steps``.
WALL_TIME_S = 600.0

#: Statuses that a resumed sweep does not run again.
FINAL_STATUSES = ("equilibrium", "end_time", "contact", "failed", "molecular_film")

#: Default thinnest film (nm) a physical run of a sweep continues below (a hydration
#: layer, a lipid headgroup: the scale where a continuum film ends).
MOLECULAR_FILM_NM = 1.0

#: The file of the rows (columns: :data:`vesiclekit.sweep_run.COLUMNS`, then the grid keys).
RESULTS = "results.csv"
ROW = "row.json"


# --- the sweep description ---------------------------------------------------------

@dataclass
class Sweep:
    """A base scene (the TOML layout of :mod:`vesiclekit.scene`) and a grid over it.

    Build one with :meth:`from_toml`, :meth:`from_dict` or directly; ``grids``
    is a list of dicts of lists, each expanded as a product.
    """
    name: str
    base: dict
    grids: list
    solver: str = "axi"
    resolution: int | None = None
    wall_time_s: float = WALL_TIME_S
    t_end_s: float | None = None
    t_end: float | None = None
    min_film_nm: float = MOLECULAR_FILM_NM
    max_steps: int | None = None

    def __post_init__(self):
        from .scene import check_resolution
        # every value checked as the scene checks its own (vesiclekit.sweep_checks)
        check_string("name", self.name)
        if not isinstance(self.base, dict):
            raise ParameterError(f"base = {_fmt(self.base)} is {_kind(self.base)}: must be a "
                                 "scene table")
        check_choice("solver", self.solver, SOLVER_NAMES)
        self.resolution = check_resolution(self.solver, self.resolution)
        self.wall_time_s = check_number("wall_time_s", self.wall_time_s, gt=0, unit="s")
        self.min_film_nm = check_number("min_film_nm", self.min_film_nm, ge=0, unit="nm")
        if self.max_steps is not None:
            self.max_steps = check_int("max_steps", self.max_steps, ge=1)
        if self.t_end_s is not None:
            self.t_end_s = check_number("t_end_s", self.t_end_s, gt=0, unit="s")
        if self.t_end is not None:
            self.t_end = check_number("t_end", self.t_end, gt=0, allow_inf=True, unit="t0")
        check_time_keys({"t_end": self.t_end, "t_end_s": self.t_end_s})
        if not isinstance(self.grids, list):
            raise ParameterError(f"grids = {_fmt(self.grids)} is {_kind(self.grids)}: must be "
                                 "a list of tables ([[grids]])")
        if not self.grids:
            self.grids = [{}]
        single = len(self.grids) == 1
        for g, grid in enumerate(self.grids):
            check_grid(grid, "grid" if single else f"grids[{g}]")

    @classmethod
    def from_dict(cls, data: dict, name: str | None = None) -> "Sweep":
        """Build from the sweep file layout in the module docstring."""
        if not isinstance(data, dict):
            raise ParameterError(f"sweep = {_fmt(data)} is {_kind(data)}: must be a table in "
                                 "the sweep file layout")
        data = dict(data)
        known = {"name", "base", "scene", "solver", "resolution", "wall_time_s", "t_end_s",
                 "t_end", "grid", "grids", "min_film_nm", "max_steps"}
        unknown = set(data) - known
        if unknown:
            raise ParameterError(f"unknown sweep key(s) {sorted(unknown)}: allowed are "
                                 f"{sorted(known)}")
        if ("base" in data) == ("scene" in data):
            raise ParameterError("a sweep needs exactly one of base = \"preset-or-path\" "
                                 "and an inline [scene] table")
        if "base" in data:
            base = load_scene_dict(check_string("base", data["base"]))
        elif isinstance(data["scene"], dict):
            base = dict(data["scene"])
        else:
            raise ParameterError(f"scene = {_fmt(data['scene'])} is {_kind(data['scene'])}: "
                                 "must be a table ([scene])")
        if "grid" in data and "grids" in data:
            raise ParameterError("give [grid] or [[grids]], not both")
        grids = data.get("grids", [data["grid"]] if "grid" in data else [{}])
        return cls(name=data.get("name", name or "sweep"), base=base, grids=grids,
                   solver=data.get("solver", "axi"), resolution=data.get("resolution"),
                   wall_time_s=data.get("wall_time_s", WALL_TIME_S),
                   t_end_s=data.get("t_end_s"), t_end=data.get("t_end"),
                   min_film_nm=data.get("min_film_nm", MOLECULAR_FILM_NM),
                   max_steps=data.get("max_steps"))

    @classmethod
    def from_toml(cls, path) -> "Sweep":
        """Read a sweep file; every problem with the file or a value is one
        :class:`~vesiclekit.errors.ParameterError` that names the file."""
        data = read_toml(path, "sweep file")
        try:
            return cls.from_dict(data, name=Path(path).stem)
        except ParameterError as exc:
            raise ParameterError(f"sweep file {_fmt(str(path))}: {exc}") from None

    def points(self) -> list:
        """The grid points in order: a list of dicts (one value per grid key)."""
        out = []
        for grid in self.grids:
            keys = list(grid)
            for values in itertools.product(*(grid[k] for k in keys)):
                out.append(dict(zip(keys, values)))
        return out


def load_scene_dict(name_or_path) -> dict:
    """The raw TOML table of a preset (by name) or of a scene file (by path), by the rule
    of :meth:`vesiclekit.scene.Scene.load`: a name ending in ``.toml`` is a file, then a
    preset name is the preset, then an existing path is a file."""
    import tomllib
    from .scene import PRESET_PACKAGE, preset_names
    text = str(name_or_path)
    if not text.lower().endswith(".toml") and text in preset_names():
        return tomllib.loads(resources.files(PRESET_PACKAGE).joinpath(f"{text}.toml")
                             .read_text("utf-8"))
    p = Path(text)
    if text.lower().endswith(".toml") or p.exists():
        return read_toml(p, "scene file")
    raise ParameterError(f"scene {text!r} is not a preset: choose one of "
                         + ", ".join(preset_names()) + " (or give a .toml file)")


def radius_for_g0(g0: float, kappa_kT: float = 40.0, delta_rho: float = 35.0,
                  temperature: float = 298.15) -> float:
    r"""The radius (um) with this :math:`g_0 = \Delta\rho g R_0^4/\kappa_b`."""
    from .physics.constants import BOLTZMANN, STANDARD_GRAVITY
    check_number("g0", g0, gt=0)
    kappa_b = kappa_kT * BOLTZMANN * temperature
    return (g0 * kappa_b / (delta_rho * STANDARD_GRAVITY)) ** 0.25 * 1e6


def point_scene_dict(base: dict, point: dict) -> dict:
    """The scene table of one grid point: ``base`` with the point's changes."""
    d = copy.deepcopy(base)
    ves = d.setdefault("vesicle", {})
    fluid = d.setdefault("fluid", {})
    physical = "radius_um" in ves
    for key, value in point.items():
        if key == "radius_um":
            ves.pop("g0", None)
            ves["radius_um"] = value
        elif key == "g0":
            if physical:
                ves["radius_um"] = radius_for_g0(
                    check_number("g0", value, gt=0), point.get("kappa_kT", ves.get("kappa_kT", 40.0)),
                    fluid.get("delta_rho", 35.0))
            else:
                ves["g0"] = value
        elif key in ("debye_nm", "salt_mM"):
            el = d.get("electrostatics")
            if el is None:
                el = d["electrostatics"] = {}
            el.pop("debye_nm", None)
            el.pop("salt_mM", None)
            el[key] = value
        elif key == "kappa_kT":
            ves["kappa_kT"] = value
        elif key == "viscosity_ratio":
            fluid["viscosity_ratio"] = value
        elif key == "start_height":
            d.setdefault("start", {})["height"] = value
    if point.get("charged") is False:
        d.pop("electrostatics", None)
    elif point.get("charged") is True and "electrostatics" not in d:
        d["electrostatics"] = {}
    return d


# --- the sweep ------------------------------------------------------------------------

def _slug(point: dict) -> str:
    bits = []
    for k, v in point.items():
        v = f"{v:g}" if isinstance(v, float) else str(v).lower()
        bits.append(f"{k}-{v}")
    s = "_".join(bits) or "base"
    return "".join(c if c.isalnum() or c in "-_." else "-" for c in s)[:80]


def _resolution_used(solver: str, scene_dict: dict, resolution, run: str):
    """The resolution the point runs at (:func:`vesiclekit.solvers.choose_resolution`),
    or None when its scene cannot be built (its run then becomes an error row)."""
    try:
        from .scene import Scene
        return _solvers.choose_resolution(solver, Scene.from_dict(scene_dict, name=run),
                                          resolution)
    except Exception:
        return None


def make_tasks(sweep: Sweep, out=None) -> list:
    """One task dict per grid point (see :func:`run_task`), in grid order."""
    from .scene import check_resolution
    from .sweep_run import _fingerprint
    tasks = []
    for i, point in enumerate(sweep.points()):
        run = f"{i:04d}-{_slug(point)}"
        solver = point.get("solver", sweep.solver)
        check_choice("solver", solver, SOLVER_NAMES)
        scene_dict = point_scene_dict(sweep.base, point)
        resolution = point.get("resolution", sweep.resolution)
        check_resolution(solver, resolution)
        # a point's end time (in t0 or in seconds) replaces the sweep's, whichever it gives
        times = point if ("t_end" in point or "t_end_s" in point) else \
            {"t_end": sweep.t_end, "t_end_s": sweep.t_end_s}
        task = {"index": i, "run": run, "point": point,
                "scene": scene_dict, "solver": solver,
                "resolution": resolution,
                "resolution_used": _resolution_used(solver, scene_dict, resolution, run),
                "t_end": times.get("t_end"), "t_end_s": times.get("t_end_s"),
                "wall_time_s": sweep.wall_time_s, "min_film_nm": sweep.min_film_nm,
                "max_steps": sweep.max_steps,
                "run_dir": None if out is None else str(Path(out) / "runs" / run),
                "resume": False}
        task["key"] = _fingerprint(task)
        tasks.append(task)
    return tasks


def read_rows(path) -> list:
    """Rows of a ``results.csv``, numbers as floats and empty cells as None."""
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return [{k: _parse(v) for k, v in r.items()} for r in rows]


def _parse(v):
    if v == "":
        return None
    if v in ("True", "False"):
        return v == "True"
    try:
        return int(v)
    except ValueError:
        pass
    try:
        return float(v)
    except ValueError:
        return v


def write_rows(path, rows: list) -> None:
    """Write sweep rows (sorted by ``index``) as CSV, atomically
    (:func:`vesiclekit.tables.write_csv`)."""
    write_csv(path, sorted(rows, key=lambda r: r["index"]))


def _previous_row(task):
    if task["run_dir"] is None:
        return None
    p = Path(task["run_dir"]) / ROW
    if not p.exists():
        return None
    try:
        saved = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError):
        return None
    return saved if saved.get("key") == task["key"] else None


def _dask_client(scheduler):
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError("scheduler needs dask.distributed: pip install 'dask[distributed]' "
                             "(the optional extra vesiclekit[dask])") from None
    if isinstance(scheduler, str):
        return Client(scheduler), True
    return scheduler, False


def _spent(prev, task) -> bool:
    """A ``step_budget`` row whose budget the task does not raise: run again, it would
    end where it is."""
    budget = task.get("max_steps")
    return budget is not None and (prev["row"].get("steps") or 0) >= budget


def _select(tasks, series, resume):
    """The finished rows to keep and the tasks to run: ``(rows, todo)``."""
    rows, todo = {}, []
    for task in tasks:
        if series is not None and task["point"].get("series") not in series:
            prev = _previous_row(task)
            if prev is not None and prev["row"].get("status") in FINAL_STATUSES:
                rows[task["index"]] = prev["row"]
            continue
        prev = _previous_row(task) if resume else None
        status = None if prev is None else prev["row"].get("status")
        if status in FINAL_STATUSES or (status == "step_budget" and _spent(prev, task)):
            rows[task["index"]] = prev["row"]
            continue
        if status in ("timeout", "step_budget"):
            task["resume"] = True      # continued from its checkpoint
        todo.append(task)
    return rows, todo


def _execute(todo, finish, workers, scheduler, name, fn=None):
    """Run the tasks (``fn(task)``, by default :func:`~vesiclekit.sweep_run.run_task`) on a
    Dask cluster, in local processes or here, in the order given; ``finish(task, row)`` for
    each as it comes back (a lost worker's task becomes an error row)."""
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from .sweep_run import _error_row, run_task
    if fn is None:
        fn = run_task
    if scheduler is not None:
        client, own = _dask_client(scheduler)
        try:
            from distributed import as_completed as dask_completed
            # a fresh token per submission: a resumed run must not get an old result
            token = uuid.uuid4().hex[:8]
            futs = {client.submit(fn, t, pure=False,
                                  key=f"vesiclekit-{name}-{t['run']}-{token}"): t for t in todo}
            for fut in dask_completed(futs):
                t = futs[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # a worker lost or killed
                    row = _error_row(t, exc)
                finish(t, row)
        finally:
            if own:
                client.close()
    elif workers == 1:
        for t in todo:
            finish(t, fn(t))
    else:
        import multiprocessing
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx) as ex:
            futs = {ex.submit(fn, t): t for t in todo}
            for fut in as_completed(futs):
                t = futs[fut]
                try:
                    row = fut.result()
                except Exception as exc:  # a worker process died
                    row = _error_row(t, exc)
                finish(t, row)


def run_sweep(sweep, out=None, workers: int | None = None, scheduler=None, progress=None,
              resume: bool = True, series=None) -> list:
    """Run every grid point; return the rows sorted by grid index.

    Parameters
    ----------
    sweep : Sweep, dict or path
        The sweep (a dict in the sweep file layout, or a TOML path).
    out : path or None
        Folder for ``results.csv`` and ``runs/<index>-<point>/`` (each run's
        ``summary.json``, ``trajectory.npz``, ``row.json``).  None keeps
        nothing on disk (and cannot resume).
    workers : int or None
        Local processes (default: up to 2, the cores there are); 1 runs in
        this process.  Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address ("tcp://host:8786") or a client: run the
        points on that cluster instead (its workers must see ``out``).
    progress : bool, "text", "widget", callable or progress object
        See :class:`SweepProgress` and :class:`WidgetProgress`.
    resume : bool
        Skip points whose ``row.json`` holds a final status for the same inputs;
        continue ``timeout`` runs from their checkpoints.
    series : str, sequence of str or None
        Run only the points of these series (the ``series`` grid key); the
        others keep their finished rows (returned, and in ``results.csv``) and
        are not run.  None: every point.
    """
    if isinstance(series, str):
        series = (series,)
    if not isinstance(sweep, Sweep):
        sweep = Sweep.from_toml(sweep) if isinstance(sweep, (str, Path)) else \
            Sweep.from_dict(sweep)
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    rows, todo = _select(make_tasks(sweep, out), series, resume)
    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    check_int("workers", workers, ge=1)
    prog = _progress_object(progress, f"sweep {sweep.name}")
    if prog is not None:
        prog.start(len(rows) + len(todo), len(rows), workers)

    def finish(task, row):
        rows[task["index"]] = row
        if task["run_dir"] is not None:
            from .dynamics.trajectory import atomic_write_text
            from .dynamics.output import json_value
            Path(task["run_dir"]).mkdir(parents=True, exist_ok=True)
            atomic_write_text(Path(task["run_dir"]) / ROW, json.dumps(json_value(
                {"key": task["key"], "point": task["point"], "row": row}), default=str) + "\n")
        if out is not None:
            write_rows(Path(out) / RESULTS, list(rows.values()))
        if prog is not None:
            prog.update(row)

    try:
        if todo:
            _execute(todo, finish, workers, scheduler, sweep.name)
    finally:
        if prog is not None:
            prog.close()
    if out is not None and rows:
        write_rows(Path(out) / RESULTS, list(rows.values()))
    return [rows[i] for i in sorted(rows)]


# --- command line ----------------------------------------------------------------------

def add_parser(sub) -> None:
    """Register ``python -m vesiclekit sweep`` on the CLI's subparsers."""
    s = sub.add_parser("sweep", help="run one base scene over a grid (local processes or Dask)")
    s.add_argument("sweep", help="sweep file (.toml), see vesiclekit.sweep")
    s.add_argument("--out", default=None, help="folder for results.csv and runs/ "
                   "(default: sweeps/NAME)")
    s.add_argument("--workers", type=int, default=None, help="local processes (default 2)")
    s.add_argument("--scheduler", default=None, help="Dask scheduler address: run there")
    s.add_argument("--no-resume", action="store_true", help="run every point again")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr")
    s.add_argument("--json", action="store_true", help="print the rows as JSON")
    s.set_defaults(func=cmd_sweep)


#: Row statuses a sweep's command line counts as failed rows (exit status 1).
FAILED_STATUSES = ("error", "failed")


def failure_report(rows: list, out) -> str | None:
    """None when no row failed; else one paragraph: how many rows failed
    (:data:`FAILED_STATUSES`), where their errors are written and the first few."""
    bad = [r for r in rows if r.get("status") in FAILED_STATUSES]
    if not bad:
        return None
    where = (f"the message column of {Path(out) / RESULTS} and runs/<run>/{ROW}"
             if out is not None else "the rows' message")
    lines = [f"{len(bad)} of {len(rows)} rows failed ("
             + ", ".join(f"{sum(r['status'] == s for r in bad)} {s}" for s in FAILED_STATUSES
                         if any(r["status"] == s for r in bad))
             + f"): their errors are in {where}"]
    lines += [f"  {r['run']}: {r.get('message')}" for r in bad[:3]]
    if len(bad) > 3:
        lines.append(f"  ... and {len(bad) - 3} more")
    return "\n".join(lines)


def cmd_sweep(args) -> int:
    """``python -m vesiclekit sweep``: exit 0 when every row holds its run's outcome, 1
    when rows failed (an error or a failed run; said on stderr, with where)."""
    import sys
    sweep = Sweep.from_toml(args.sweep)
    out = args.out or str(Path("sweeps") / sweep.name)
    rows = run_sweep(sweep, out=out, workers=args.workers, scheduler=args.scheduler,
                     progress=not (args.quiet or args.json), resume=not args.no_resume)
    if args.json:
        from .dynamics.output import json_value
        print(json.dumps(json_value(rows), default=str))
    else:
        counts = {}
        for r in rows:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        print(f"{len(rows)} runs -> {Path(out) / RESULTS}: "
              + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    report = failure_report(rows, out)
    if report is None:
        return 0
    print(report, file=sys.stderr)
    return 1
