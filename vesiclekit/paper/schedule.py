"""All of the paper's sweeps as one queue: each distinct run once, the longest first.

``python -m vesiclekit paper`` runs several sweeps (the main one, Fig. 8's, the two
membranes' approaches of :mod:`vesiclekit.paper.claims_incompressible`).  Run one after
another, each sweep's last long run leaves the other workers idle, and a run two figures
share (Fig. 5's charged R0 = 10 um approach is the mobile membrane's) is computed twice.
:func:`run_sweeps` instead

* builds every sweep's tasks (:func:`vesiclekit.sweep.make_tasks`) and keeps the finished
  ones of a resumed folder (the sweep's own rule);
* runs each distinct run once: two tasks with the same inputs (the same fingerprint:
  scene, solver, resolution, end time, film limit) and the same budget of steps are one run, whose folder and row are
  copied to the other sweep's folder under that sweep's own index and name;
* submits the runs longest first (:func:`expected_cost`) to the sweep's executor (local
  processes or a Dask cluster, :func:`vesiclekit.sweep._execute`), so that the workers
  finish together;
* writes each sweep's ``results.csv`` and each run's ``row.json`` exactly as
  :func:`vesiclekit.sweep.run_sweep` does, and ``costs.csv``: each run's CPU time, wall
  time and steps on the machine that ran it.

The order and the sharing change no row: a run is a function of its inputs, and the
rows are sorted by grid index.  ``costs.csv`` is a measurement of the machine (its CPU
and wall columns); it decides nothing but, on a later run into the same folder, the
order in which the runs are submitted.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import time
from pathlib import Path

#: the timing table of a run of the paper: one row per run that ran
COSTS = "costs.csv"


def timed_run_task(task: dict) -> dict:
    """:func:`vesiclekit.sweep.run_task` with the CPU time of the process that ran it
    (seconds, all its threads) in the row's ``cpu_s`` (a timing column, as ``wall_s``)."""
    from ..sweep import run_task
    c0 = time.process_time()
    row = run_task(task)
    return {**row, "cpu_s": time.process_time() - c0}


def expected_cost(task: dict, known: dict | None = None) -> float:
    r"""A rank of a run's cost, to submit the longest first (it decides no result).

    ``known`` maps run fingerprints to the CPU seconds a previous run into the same
    folder measured; otherwise a model of the run: work per step grows as the square of
    the nodes (dense solves), and the number of steps with how far the run goes:
    an uncharged run follows its draining film to its end time
    (:math:`\propto \log(1 + t_\mathrm{end}/t_0)`), a short Debye length holds the steps
    of a charged run small under a large vesicle (:math:`\propto R_0/\lambda_D`), and the
    incompressible membrane adds the tension field's solve to every step.
    """
    if known and task["key"] in known:
        return float(known[task["key"]])
    scene = task["scene"]
    nodes = float(task.get("resolution_used") or task.get("resolution") or 49)
    cost = (nodes / 49.0) ** 2
    ves = scene.get("vesicle", {})
    radius = float(ves.get("radius_um", 10.0))
    el = scene.get("electrostatics")
    if el is None:
        t_end = task.get("t_end")
        if task.get("t_end_s") is not None:
            t_end = float(task["t_end_s"]) * radius / 8.74   # t0 = 8.74 s / R0[um] in 1 M glucose
        cost *= 1.0 + math.log1p((t_end or 100.0) / 10.0)
    else:
        # a monovalent salt's Debye length, 0.304 nm / sqrt(c / 1 M)
        debye = float(el.get("debye_nm") or (0.304 / math.sqrt(el["salt_mM"] * 1e-3)
                                             if el.get("salt_mM") else 214.0))
        cost *= 1.0 + 2.0 * radius / max(debye, 1.0)
    if scene.get("tension", {}).get("model") == "incompressible":
        cost *= 6.0
    return cost


def _known_costs(out: Path) -> dict:
    p = out / COSTS
    if not p.exists():
        return {}
    from ..sweep import read_rows
    try:
        return {r["key"]: r["cpu_s"] for r in read_rows(p)
                if r.get("key") and isinstance(r.get("cpu_s"), (int, float))}
    except (OSError, ValueError, KeyError):
        return {}


def _write_row(task: dict, row: dict) -> None:
    """A run's ``row.json``, as :func:`vesiclekit.sweep.run_sweep` writes it."""
    from ..dynamics.trajectory import atomic_write_text
    from ..dynamics.output import json_value
    from ..sweep import ROW
    if task["run_dir"] is None:
        return
    Path(task["run_dir"]).mkdir(parents=True, exist_ok=True)
    atomic_write_text(Path(task["run_dir"]) / ROW, json.dumps(json_value(
        {"key": task["key"], "point": task["point"], "row": row}), default=str) + "\n")


def _as_twin(row: dict, task: dict) -> dict:
    """The row of ``task`` from its twin's (the same inputs): the task's own index, run
    name and grid labels."""
    twin = {**row, "index": task["index"], "run": task["run"]}
    if "series" in task["point"]:
        twin["series"] = task["point"]["series"]
    return twin


def run_sweeps(sweeps: dict, out, workers: int | None = None, scheduler=None,
               progress=None, resume: bool = True, series=None) -> dict:
    """Run several sweeps as one queue (see the module docstring).

    Parameters
    ----------
    sweeps : dict
        ``{folder: sweep}`` (a sweep dict, file or :class:`~vesiclekit.sweep.Sweep`);
        each runs into ``out/folder`` as :func:`vesiclekit.sweep.run_sweep` would.
    out : path
        The paper's folder (``costs.csv`` goes there).
    workers, scheduler, progress, resume, series
        As in :func:`vesiclekit.sweep.run_sweep` (``series`` applies to every sweep).

    Returns ``{folder: rows}`` (each sweep's rows sorted by grid index, without the
    timing column ``cpu_s``).
    """
    from ..errors import check_int
    from ..sweep import (Sweep, _execute, _progress_object, _select, make_tasks,
                         write_rows, RESULTS)
    if isinstance(series, str):
        series = (series,)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if workers is None:
        workers = min(2, os.cpu_count() or 1)
    check_int("workers", workers, ge=1)
    rows, todo, folders = {}, [], {}
    for folder, sweep in sweeps.items():
        if not isinstance(sweep, Sweep):
            sweep = Sweep.from_toml(sweep) if isinstance(sweep, (str, Path)) else \
                Sweep.from_dict(sweep)
        folders[folder] = out / folder
        folders[folder].mkdir(parents=True, exist_ok=True)
        done, tasks = _select(make_tasks(sweep, folders[folder]), series, resume)
        rows[folder] = done
        todo += [(folder, t) for t in tasks]
    # one run per distinct input; its twins (the same key in another sweep or grid) wait
    # (and the same counted budget: a row is where its run's budget left it)
    first, twins = {}, {}
    for folder, t in todo:
        same = (t["key"], t.get("max_steps"))
        if same in first:
            twins.setdefault(id(first[same][1]), []).append((folder, t))
        else:
            first[same] = (folder, t)
    known = _known_costs(out)
    queue = sorted(first.values(), key=lambda ft: -expected_cost(ft[1], known))
    prog = _progress_object(progress, "paper")
    if prog is not None:
        prog.start(sum(len(r) for r in rows.values()) + len(todo),
                   sum(len(r) for r in rows.values()), workers)
    costs = []
    where = {id(t): folder for folder, t in queue}

    def finish(task, row):
        cpu = row.pop("cpu_s", None)
        folder = where[id(task)]
        costs.append({"folder": folder, "run": task["run"], "key": task["key"],
                      "status": row.get("status"), "steps": row.get("steps"),
                      "resolution": row.get("resolution"), "cpu_s": cpu,
                      "wall_s": row.get("wall_s"), "shared_with": ";".join(
                          f"{f}/{t['run']}" for f, t in twins.get(id(task), []))})
        for f, t in [(folder, task)] + twins.get(id(task), []):
            r = row if t is task else _as_twin(row, t)
            if t is not task and task["run_dir"] and t["run_dir"]:
                shutil.copytree(task["run_dir"], t["run_dir"], dirs_exist_ok=True)
            _write_row(t, r)
            rows[f][t["index"]] = r
            write_rows(folders[f] / RESULTS, list(rows[f].values()))
            if prog is not None:
                prog.update(r)
        write_costs()     # as the runs come back: a long paper shows where its time goes

    t0 = time.perf_counter()

    def write_costs():
        from ..tables import write_csv
        write_csv(out / COSTS, sorted(costs, key=lambda c: -(c["cpu_s"] or 0)) + [
            {"folder": "(all)", "run": f"{len(costs)} runs on "
             + (f"{workers} local workers" if scheduler is None else "a Dask cluster"),
             "cpu_s": sum(c["cpu_s"] or 0 for c in costs),
             "wall_s": time.perf_counter() - t0}])

    try:
        if queue:
            _execute([t for _, t in queue], finish, workers, scheduler, "paper",
                     fn=timed_run_task)
    finally:
        if prog is not None:
            prog.close()
    for folder, r in rows.items():
        if r:
            write_rows(folders[folder] / RESULTS, list(r.values()))
    if costs:
        write_costs()
    return {folder: [r[i] for i in sorted(r)] for folder, r in rows.items()}
