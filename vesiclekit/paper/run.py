"""``python -m vesiclekit paper``: every figure, table and claim in one folder.

:func:`run_paper` runs the paper's sweep (:func:`vesiclekit.paper.figures.paper_sweep`)
and writes into ``out``:

* ``fig5.png fig7.png fig8.png fig9.png measurement.png``;
* ``fig5.csv fig5_reference.csv fig7.csv fig8.csv fig9.csv measurement.csv``
  (one row per point, named columns);
* the paper's instruments on the same runs (:mod:`vesiclekit.paper.instrument_figures`):
  ``fig5_spim.png spim.csv spim_rest.csv`` (the light-sheet series, Fig. 5 against the
  estimated gap, and the charged vesicle's rest: true gap and estimate), ``fig4.png fig4.csv`` (its image sequence), ``fig6.png`` and ``confocal.png
  confocal.csv`` (the confocal section and the 70 % gap measurement over Fig. 7's
  shapes), ``fig9_populations.png fig9_populations.csv`` (charged against uncharged
  strains);
* ``claims.md`` (and ``claims.csv``);
* ``incompressible.png incompressible.csv`` and ``incompressible/`` (the paper's approach
  with the mobile and the incompressible membrane,
  :mod:`vesiclekit.paper.claims_incompressible`);
* ``sweep/``, ``sweep-fig8/`` and ``incompressible/<membrane>/`` (each sweep's
  ``results.csv`` and each run's folder; a re-run resumes from them), and ``costs.csv``
  (each run's CPU and wall time on the machine that ran it: a timing table, no result).

Every budget that decides what a figure shows is physical (an end time, the 1 nm
film) or counted (accepted steps per run, :data:`~vesiclekit.paper.figures.MAIN_STEPS`
and the Fig. 8 budgets there): the tables are functions of their inputs, the same on
local processes and on a Dask cluster (``scheduler``) apart from their timing columns
(``wall_s``).  Wall-clock time only stops a run as a safety net
(:data:`~vesiclekit.paper.figures.SAFETY_NET_S`), and a run it stops is marked so.

The full run is the main sweep (Figs. 5, 7 and 9, the measurements and the claims),
the Fig. 8 sweep to the hour and the two membranes' approaches, in one queue
(:mod:`vesiclekit.paper.schedule`: each distinct run once, the longest first, each
run's CPU time in ``costs.csv``).  Every point ends by its own status: at rest, at its
end time, or where its film drained below a molecule; the counted budgets are there so
that a solver change that slows a run shows as a marked point, not an endless run.
``only="fig8"`` runs the Fig. 8 sweep alone, with no count of steps, continuing any of
its runs that a budget stopped, and writes ``fig8.png`` and ``fig8.csv`` (the other
outputs need the main sweep).  ``only="fig7"`` runs the Fig. 7 points of the main
sweep alone, in ``sweep/``, with the main sweep's budget, and writes ``fig7.png`` and
``fig7.csv``; a later full run reuses them.
"""
from __future__ import annotations

import time
from dataclasses import asdict
from pathlib import Path

from ..dynamics.trajectory import atomic_write_text
from ..sweep import write_csv
from . import figures as F
from . import instrument_figures as I
from .claims import all_claims, claims_markdown


#: what ``only`` may name: one figure's sweep alone
ONLY = ("fig7", "fig8")


def write_table(path, rows: list) -> None:
    """Rows (dicts) as CSV with named columns, atomically (:func:`vesiclekit.sweep.write_csv`)."""
    write_csv(path, rows)


def run_paper(out="paper-results", solver: str = "axi", quick: bool = False,
              workers: int | None = None, scheduler=None, progress=True,
              resume: bool = True, only: str | None = None,
              wall_s: float | None = None, max_steps: int | None = None) -> dict:
    """Run the paper's sweep and write figures, tables and ``claims.md`` into ``out``.

    ``max_steps`` replaces every sweep's budget of accepted steps per run (None: the
    figures' own, above); ``wall_s`` every sweep's wall-clock safety net per run (s;
    None: :data:`~vesiclekit.paper.figures.SAFETY_NET_S`, six hours for Fig. 8 alone).
    Returns a dict with the rows, the claims and the file names written.
    """
    from .schedule import run_sweeps
    from ..errors import check_choice, check_int, check_number
    if only is not None:
        check_choice("only", only, ONLY)
    if wall_s is not None:
        wall_s = check_number("wall_s", wall_s, gt=0, unit="s")
    if max_steps is not None:
        max_steps = check_int("max_steps", max_steps, ge=1)
    wall0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sweep_dir = out / "sweep"
    series = None
    if only is None:
        sweeps = F.paper_sweeps(solver, quick)
    elif only == "fig8":
        sweeps = {"sweep-fig8": F.fig8_sweep(solver, quick, alone=True)}
    else:
        # the Fig. 7 points of the main sweep, in its folder (the others are not run)
        sweeps, series = {"sweep": F.paper_sweep(solver, quick)}, ("fig7",)
    if only is None:
        # the two membranes' approaches (the claims'), in the same queue as the figures'
        from .claims_incompressible import MODELS, approach_sweep
        sweeps.update({f"incompressible/{m}": approach_sweep(m, solver, quick) for m in MODELS})
    for folder, sweep in list(sweeps.items()):
        if wall_s is not None:
            sweep = {**sweep, "wall_time_s": wall_s}
        if max_steps is not None:
            sweep = {**sweep, "max_steps": max_steps}
        sweeps[folder] = sweep
    # one queue over every sweep: each distinct run once, the longest first
    # (Figs. 5, 7, 9 and the measurements read trajectories from sweep/; Fig. 8 only rows)
    by_folder = run_sweeps(sweeps, out, workers=workers, scheduler=scheduler,
                           progress=progress, resume=resume, series=series)
    rows = [r for folder, rs in by_folder.items() if not folder.startswith("incompressible")
            for r in rs]
    sweep_s = time.perf_counter() - wall0
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    if only is not None:   # one figure's sweep: its table and plot, no claims
        table = getattr(F, f"{only}_table")(rows)
        write_table(out / f"{only}.csv", table)
        getattr(F, f"plot_{only}")(table, out / f"{only}.png")
        return {"rows": rows, "claims": [], "files": [f"{only}.csv", f"{only}.png"],
                "out": str(out), "wall_s": time.perf_counter() - wall0, "counts": counts}

    t5 = F.fig5_table(rows, sweep_dir)
    write_table(out / "fig5.csv", t5)
    gaps = sorted({round(r["gap"], 6) for r in t5 if r["gap"] > 0}) or [1.0]
    write_table(out / "fig5_reference.csv", F.reference_curves(
        [g for g in gaps[:: max(1, len(gaps) // 200)]]))
    F.plot_fig5(t5, out / "fig5.png")
    t7 = F.fig7_table(rows)
    write_table(out / "fig7.csv", t7)
    F.plot_fig7(t7, out / "fig7.png")
    t8 = F.fig8_table(rows)
    write_table(out / "fig8.csv", t8)
    F.plot_fig8(t8, out / "fig8.png")
    t9 = F.fig9_table(rows)
    write_table(out / "fig9.csv", t9)
    F.plot_fig9(t9, out / "fig9.png")
    tm = F.measurement_table(rows, sweep_dir, solver)
    write_table(out / "measurement.csv", tm)
    F.plot_measurement(tm, out / "measurement.png")
    # the paper's instruments on the same runs (vesiclekit.instruments)
    ts = I.spim_table(rows, sweep_dir, solver)
    write_table(out / "spim.csv", ts)
    rest = I.spim_summary(rows, sweep_dir, solver)
    if rest:
        write_table(out / "spim_rest.csv", [rest])
    I.plot_fig5_spim(rows, sweep_dir, ts, out / "fig5_spim.png", solver)
    write_table(out / "fig4.csv", I.plot_fig4(rows, sweep_dir, out / "fig4.png", solver))
    tc = I.confocal_table(rows, sweep_dir, solver)
    write_table(out / "confocal.csv", tc)
    I.plot_confocal_gaps(tc, out / "confocal.png")
    I.plot_fig6(rows, sweep_dir, out / "fig6.png", solver)
    t9p = I.fig9_populations_table(rows)
    write_table(out / "fig9_populations.csv", t9p)
    I.plot_fig9_populations(t9p, out / "fig9_populations.png")

    claims = all_claims(rows, sweep_dir, solver, quick)
    header = (f"Solver `{solver}`, {'quick (coarse) grid' if quick else 'full grid'}: "
              f"{len(rows)} runs (" + ", ".join(f"{n} {s}" for s, n in sorted(counts.items()))
              + f"); sweep wall time {sweep_s:.0f} s. Runs that did not reach their intended "
              "end (equilibrium, or the one hour of Fig. 8) are marked in the figures and "
              "listed with their status in the CSV tables: x for a run stopped by its "
              "budget of steps (step_budget) or a failure, a star for one the wall-clock "
              "safety net stopped (timeout), a triangle for a film drained below 1 nm "
              "(molecular contact, where the continuum model ends). The budgets are "
              "counted steps and physical end times: these tables are the same on any "
              "machine.")
    atomic_write_text(out / "claims.md", claims_markdown(claims, header) + "\n")
    write_table(out / "claims.csv", [asdict(c) for c in claims])
    files = sorted(p.name for p in out.iterdir() if p.is_file())
    return {"rows": rows, "claims": claims, "files": files, "out": str(out),
            "wall_s": time.perf_counter() - wall0, "counts": counts}
