"""Error against run time: one reproducible report of what every result costs.

``python -m vesiclekit report [--out DIR] [--quick]`` (or :func:`build`) measures seven
sections and writes, into ``DIR``, ``report.md``, one CSV per section
(``stokes.csv``, ``geometry.csv``, ``integration.csv``, ``cross-check.csv``,
``runs.csv``, ``stability.csv``, ``cost.csv``) and the PNG diagrams ``report.md`` shows:

* :mod:`~vesiclekit.report.stokes`: Stokes solves against exact solutions;
* :mod:`~vesiclekit.report.geometry`: the 3D discrete curvature against analytic values;
* :mod:`~vesiclekit.report.integration`: time stepping against a converged reference;
* :mod:`~vesiclekit.report.crosscheck`: 3D against axisymmetric on the same scene;
* :mod:`~vesiclekit.report.runs`: axisymmetric runs against their resolution and known
  answers, and the cost of one evaluation;
* :mod:`~vesiclekit.report.stability`: the explicit step limit against node spacing;
* :mod:`~vesiclekit.report.cost`: one evaluation, one Jacobian, one LU and one step
  against the node count, with the fitted exponents (``cost.csv``, CPU seconds of the
  machine that ran the report).

At the top of ``report.md``, for each quantity, the cheapest measured setting that
reaches an error of 1%, 0.1% and 0.01%. Every row of the CSVs records the machine
(cores, numba threads, numba and numpy versions, load average) and timings are warm
(:mod:`~vesiclekit.report.machine`).  Every section measures with numpy's BLAS on one
thread (:func:`vesiclekit.config.one_blas_thread`), so that its errors and values are the
same whatever the machine's core count; only the timing columns (``wall_s``,
``repeats``) and the machine's own depend on where it ran. ``--quick`` is the short form
(3D to icosphere level 3, fewer tolerances and shapes); the README's results table and the book's
figures come from it (:mod:`~vesiclekit.report.readme`).
"""
from __future__ import annotations

import json
import math
import re
import time
from pathlib import Path

from .._lazy import lazy_module
from .machine import machine

# the sections import the solvers: imported when a report is made, not when the command
# line lists its commands
cost, crosscheck, geometry, integration, runs, stability, stokes, writer = (
    lazy_module(f"{__name__}.{m}")
    for m in ("cost", "crosscheck", "geometry", "integration", "runs", "stability", "stokes",
              "writer"))

#: where the book's copy of the quick report lives (its CSVs and PNGs are committed)
BOOK_DIR = Path(__file__).resolve().parents[2] / "book" / "_report"

#: numpy's BLAS threads while a section measures (:func:`vesiclekit.config.one_blas_thread`)
BLAS_THREADS = 1

#: name -> module, in the order they run (the cross-check reuses integration's runs)
SECTIONS = {"stokes": stokes, "geometry": geometry, "integration": integration,
            "cross-check": crosscheck, "runs": runs, "stability": stability, "cost": cost}

TITLES = {"stokes": "Stokes solves against exact solutions",
          "geometry": "Discrete geometry against analytic curvatures",
          "integration": "Time integration against a converged reference",
          "cross-check": "3D against axisymmetric",
          "runs": "Axisymmetric runs against resolution and known answers",
          "stability": "Explicit stability against node spacing and g0",
          "cost": "Cost against the node count"}


def measure(name: str, quick: bool = False, log=print, made: dict | None = None) -> list:
    """The rows of one section, each stamped with the machine it ran on; ``made``: the
    runs this report has made so far, handed to the sections that reuse runs
    (:func:`vesiclekit.report.integration.run`)."""
    if name not in SECTIONS:
        from vesiclekit.errors import ParameterError
        raise ParameterError(f"section = {name!r} is not a report section: choose one of "
                             + ", ".join(SECTIONS))
    import inspect
    fn = SECTIONS[name].measure
    shared = {"runs": made} if "runs" in inspect.signature(fn).parameters else {}
    from ..config import one_blas_thread
    # one BLAS thread: the errors are then the same whatever the machine's core count
    with one_blas_thread():
        rows = fn(quick=quick, log=log, **shared)
    where = machine()
    for r in rows:
        r.update(where)
    return rows


def figures_of(name: str, quick: bool = False) -> list:
    mod = SECTIONS[name]
    try:
        return mod.figures(quick)
    except TypeError:
        return mod.figures()


def write_section(name: str, rows, out: Path, quick: bool = False) -> list:
    """The CSV and PNGs of one section; returns the PNG file names."""
    out = Path(out)
    writer.write_csv(rows, out / f"{name}.csv")
    if name == "stability":
        writer.stability_figure(rows, stability.fitted_scaling(rows), out / "stability.png")
        return ["stability.png"]
    if name == "cost":
        cost.figure(rows, out / "cost.png")
        return ["cost.png"]
    names = []
    for fname, title, quantities in figures_of(name, quick):
        writer.figure(rows, quantities, title, out / fname)
        names.append(fname)
    return names


def build(out="report", quick: bool = False, sections=None, log=print) -> dict:
    """Measure the sections and write the report into ``out`` (created).

    Returns ``{"rows": {section: rows}, "seconds": {section: s}, "total_s": s,
    "out": Path}``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    names = list(SECTIONS) if sections is None else list(sections)
    for n in names:
        if n not in SECTIONS:
            from vesiclekit.errors import ParameterError
            raise ParameterError(f"section = {n!r} is not a report section: choose from "
                                 + ", ".join(SECTIONS))
    t_start = time.perf_counter()
    made = {}        # runs are shared within one report, not across reports
    rows, seconds, pngs = {}, {}, {}
    for n in names:
        t0 = time.perf_counter()
        log(f"report: {n} ...")
        rows[n] = measure(n, quick, log, made)
        seconds[n] = time.perf_counter() - t0
        pngs[n] = write_section(n, rows[n], out, quick)
        # after each section, so that a report stopped later keeps what it finished
        (out / "report.md").write_text(markdown(rows, seconds, pngs, quick,
                                                time.perf_counter() - t_start))
        log(f"report: {n} done in {seconds[n]:.0f} s")
    # the times as timing.json keeps them, so that --from-csv renders the same page
    seconds = {k: round(v, 1) for k, v in seconds.items()}
    total = round(time.perf_counter() - t_start, 1)
    if sections is not None:
        # some sections into a folder that holds a report of the same kind: the others
        # are kept (their CSVs, diagrams and times), the page shows them all
        rows, seconds, pngs, total = _with_kept(out, quick, rows, seconds, pngs, total)
    (out / "report.md").write_text(markdown(rows, seconds, pngs, quick, total))
    # the table alone, for pages that include it (.txt: not a page of its own in the book)
    all_rows = [r for n in rows for r in rows[n]]
    (out / "cheapest.txt").write_text(writer.cheapest_table(all_rows) + "\n")
    (out / "timing.json").write_text(json.dumps(
        {"quick": quick, "total_s": round(total, 1), "blas_threads": BLAS_THREADS,
         "sections_s": {k: round(v, 1) for k, v in seconds.items()}, **machine()}, indent=1)
        + "\n")
    return {"rows": rows, "seconds": seconds, "total_s": total, "out": out}


def _with_kept(out: Path, quick: bool, rows, seconds, pngs, total):
    """``rows, seconds, pngs, total`` with the sections a report in ``out`` of the same
    kind (quick or full) holds and this build did not measure, in the order of
    :data:`SECTIONS`."""
    try:
        timing = json.loads((out / "timing.json").read_text())
    except (OSError, ValueError):
        return rows, seconds, pngs, total
    if bool(timing.get("quick")) != quick:
        return rows, seconds, pngs, total
    kept = {n: writer.read_csv(out / f"{n}.csv") for n in SECTIONS
            if n not in rows and (out / f"{n}.csv").exists()}
    if not kept:
        return rows, seconds, pngs, total
    old_s = timing.get("sections_s", {})
    for n in kept:
        pngs[n] = ([f"{n}.png"] if n in ("stability", "cost")
                   else [f[0] for f in figures_of(n, quick)])
        seconds[n] = old_s.get(n, math.nan)
    order = [n for n in SECTIONS if n in rows or n in kept]
    rows = {n: rows[n] if n in rows else kept[n] for n in order}
    seconds = {n: seconds[n] for n in order}
    total = round(sum(v for v in seconds.values() if math.isfinite(v)), 1)
    return rows, seconds, pngs, total


def render(out, figures: bool = True) -> dict:
    """Rewrite ``report.md``, the table of cheapest settings and (``figures``) the diagrams
    in ``out`` from its CSVs and ``timing.json``, measuring nothing (after a change of the
    writer)."""
    out = Path(out)
    try:
        timing = json.loads((out / "timing.json").read_text())
    except (OSError, ValueError) as exc:
        from vesiclekit.errors import ParameterError
        raise ParameterError(f"{out} holds no report to render (timing.json: {exc})") from None
    rows = {n: writer.read_csv(out / f"{n}.csv") for n in SECTIONS if (out / f"{n}.csv").exists()}
    quick = bool(timing.get("quick"))
    if figures:
        pngs = {n: write_section(n, rs, out, quick) for n, rs in rows.items()}
    else:
        pngs = {n: [f"{n}.png"] if n in ("stability", "cost") else
                [f[0] for f in figures_of(n, quick)] for n in rows}
    seconds = {n: timing.get("sections_s", {}).get(n, math.nan) for n in rows}
    where = {k: timing.get(k) for k in writer.MACHINE + ("blas_threads",)}
    total = timing.get("total_s", math.nan)
    (out / "report.md").write_text(markdown(rows, seconds, pngs, quick, total, where))
    all_rows = [r for n in rows for r in rows[n]]
    (out / "cheapest.txt").write_text(writer.cheapest_table(all_rows) + "\n")
    return {"rows": rows, "seconds": seconds, "total_s": total, "out": out}


def markdown(rows: dict, seconds: dict, pngs: dict, quick: bool, total: float,
             where: dict | None = None) -> str:
    """The text of ``report.md`` (``where``: the machine, default this one now)."""
    m = where or machine()
    # measured here now: on one BLAS thread (measure); rendered: as timing.json says
    blas = m.get("blas_threads", BLAS_THREADS) if where is None else where.get("blas_threads")
    all_rows = [r for n in rows for r in rows[n]]
    cmd = "python -m vesiclekit report" + (" --quick" if quick else "")
    # orphan: the book shows the folder's diagrams from its own chapter; this page is
    # built too (when the folder is book/_report) but needs no place in the contents
    lines = ["---", "orphan: true", "---", "",
             f"# Error against run time{' (quick)' if quick else ''}", "",
             f"`{cmd}`: {total:.0f} s of wall time on {m['cores']} cores, "
             f"{m['numba_threads']} numba threads, "
             + ("numpy's BLAS on one thread (so that the errors do not depend on the core "
                "count), " if blas == 1 else "")
             + f"numba {m['numba']}, numpy {m['numpy']} "
             f"(load average {m['load']} at the end; every CSV row records its own). "
             "Timings are warm (compiled first, then the median of three repeats for calls "
             "under 0.3 s, of seven under 20 ms). Every time in this report is a measurement of "
             "the machine that ran it, not a result of the toolkit: no error, value or "
             "status depends on it, and on a shared machine the times are upper bounds.",
             "",
             "## The cheapest setting reaching each error", "",
             "Cheapest by the wall time measured on the machine that ran the report.", "",
             writer.cheapest_table(all_rows), ""]
    for n, rs in rows.items():
        mod = SECTIONS[n]
        intro = (mod.__doc__ or "").strip().split("\n\n")[0].replace("\n", " ")
        intro = re.sub(r":math:`([^`]*)`", r"$\1$", intro)
        lines += [f"## {TITLES[n]}", "", intro, "",
                  f"Data: `{n}.csv`; measured in {seconds[n]:.0f} s.", ""]
        lines += [f"![{n}]({p})" for p in pngs[n]] + [""]
        if n == "stability":
            sc = stability.fitted_scaling(rs)
            if sc:
                p, q = sc.get("spacing_exponent", math.nan), sc.get("g0_exponent", math.nan)
                lines += [f"Measured exponents: dt ~ ds^{p:.2f} (predicted 3), dt ~ g0^{q:.2f} "
                          f"(predicted 1); C = {sc['C']:.3g}.", ""]
            cols = ("quantity", "method", "label", "g0", "spacing", "dt")
            lines += [writer.rows_table(rs, cols=cols), ""]
            continue
        if n == "cost":
            lines += [cost.table(rs), ""]
            continue
        lines += [writer.rows_table(rs), ""]
    return "\n".join(lines)
