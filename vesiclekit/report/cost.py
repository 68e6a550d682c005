r"""What one evaluation, one Jacobian, one LU and one step cost against the node count.

``paper-charged`` near the wall (centre height :math:`1.35 R_0`), at each resolution of
the axisymmetric meridian (25 to 97 nodes) and of the 3D icosphere (levels 2 and up, and
the graded mesh of ``paper-screened`` in the full report), timed in CPU seconds of the
process (every thread) on the machine that ran the report:

* ``evaluation``: one right-hand side (tractions, Stokes solve, node velocities);
* ``Jacobian``: the model's Jacobian of the node velocities at that state;
* ``LU``: the factorisation of the stiff integrator's :math:`W = I - \gamma\Delta t J`
  and one solve with it (the 3D model's structured solver, ``shifted_solver``, which may
  factor on its first solve);
* ``step``: one attempted step of the stiff integrator (ROS34PW2, four stages) with the
  Jacobian and the factorisation kept, then the remesh, the volume correction, the checks
  and the diagnostics of an accepted step.

With the cost of each part against the node count :math:`N` the section fits
:math:`\mathrm{cost}\propto N^p` by least squares (over the uniform resolutions; the
graded mesh is a point of its own).  A dense Stokes solve predicts :math:`p = 2` for an
evaluation with direct quadrature sums, :math:`p = 3` for a Jacobian assembled as
:math:`N` columns of an :math:`O(N^2)` evaluation and for a dense LU.  The rows are
measurements of this machine (``cpu_s``; ``wall_s`` beside it): they decide no result of
the toolkit, and on a shared machine they are upper bounds.
"""
from __future__ import annotations

import math
import time

import numpy as np

from .machine import row

SECTION = "cost"
#: where the vesicle is when timed: a film a third of a radius thick
HEIGHT = 1.35
#: the parts timed, in the order of the table
PARTS = ("evaluation", "Jacobian", "LU", "step")
#: above this many unknowns a dense Jacobian and LU are not formed (the 3D level 5:
#: 30 726 unknowns, a 7.5 GB matrix): that row times the evaluation only
MAX_DENSE = 9000


def settings(quick: bool) -> dict:
    """The resolutions of each geometry: ``{"axi": [...], "3d": [...], "graded": bool}``
    (the same in the quick report: the whole section takes under a minute of CPU)."""
    return {"axi": [25, 33, 49, 65, 81, 97], "3d": [2, 3, 4, 5], "graded": True}


def _cpu(fn, repeats: int) -> tuple:
    """``(cpu_s, wall_s)``: the median over ``repeats`` calls (the code warm)."""
    cpu, wall = [], []
    for _ in range(max(1, repeats)):
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return float(np.median(cpu)), float(np.median(wall))


def _repeats(first_s: float) -> int:
    """More repeats of a short call (a few ms are the most easily disturbed)."""
    return 7 if first_s < 0.02 else 3 if first_s < 0.3 else 1


def _factor(J, c: float, r: np.ndarray):
    """The stiff integrator's factorisation of :math:`I - cJ` and one solve with it (a
    structured solver may factor on its first solve): the model's own where its Jacobian
    has one, a dense LU otherwise."""
    if hasattr(J, "shifted_solver"):
        return J.shifted_solver(c)(r)
    import scipy.linalg
    A = np.asarray(J, dtype=float)
    lu = scipy.linalg.lu_factor(np.eye(A.shape[0]) - c * A, check_finite=False)
    return scipy.linalg.lu_solve(lu, r, check_finite=False)


def part_costs(solver: str, resolution, scene="paper-charged", height: float = HEIGHT,
               dt: float = 0.05) -> dict:
    """CPU and wall seconds of each of :data:`PARTS` for one model (``resolution`` None:
    the graded mesh the scene asks for).  Returns ``{"N", "unknowns", part: (cpu_s,
    wall_s) or None}`` (None: not formed, above :data:`MAX_DENSE` unknowns)."""
    import warnings
    from ..config import one_blas_thread
    from ..dynamics.integrators import make_integrator
    from ..dynamics.models import make_model
    from ..scene import Scene
    from ..solvers import get
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = Scene.preset(scene) if isinstance(scene, str) else scene
        sc = sc.replace(start_height=height)
        model = make_model(solver, sc, resolution)
    y = np.asarray(model.initial_state(), dtype=float)
    out = {"N": int(np.asarray(model.shape(y)).shape[0]), "unknowns": int(y.size)}
    # a new state each call (scaled by 1 + 1e-9 k): a model may remember its last one
    states = iter([y * (1.0 + 1e-9 * k) for k in range(1, 64)])
    with one_blas_thread():
        model.rhs(0.0, y)                                    # compile, fill caches
        first, _ = _cpu(lambda: model.rhs(0.0, next(states)), 1)
        out["evaluation"] = _cpu(lambda: model.rhs(0.0, next(states)), _repeats(first))
        if y.size > MAX_DENSE:
            out.update(Jacobian=None, LU=None, step=None)
            return out
        J = model.jacobian(0.0, y)                           # compile, untimed
        out["Jacobian"] = _cpu(lambda: model.jacobian(0.0, y), 1)
        integ = make_integrator(get(solver).reference_integrator, model=model,
                                rtol=sc.numerics.rtol, atol=sc.numerics.atol)
        c = getattr(integ, "gamma", 0.5) * dt
        r = model.rhs(0.0, y)
        first, _ = _cpu(lambda: _factor(J, c, r), 1)
        out["LU"] = _cpu(lambda: _factor(J, c, r), _repeats(first))

        def step():
            trial = integ.attempt(model.rhs, 0.0, y, dt)
            y1 = model.remesh(trial.y)
            y1 = model.correct(y1)
            model.check(y1)
            model.diagnostics(dt, y1)
        step()            # the first attempt forms the Jacobian and the factorisation
        first, _ = _cpu(step, 1)
        out["step"] = _cpu(step, _repeats(first))
    return out


def _graded(r) -> bool:
    """Whether a row is the graded mesh's (True, or "True" read back from the CSV)."""
    return r.get("graded") in (True, "True")


def fitted_exponents(rows) -> dict:
    """``{(method, part): p}``: least squares of log cost against log N over the
    uniform resolutions of each geometry (the graded row left out)."""
    fits = {}
    for m in dict.fromkeys(r["method"] for r in rows):
        for part in PARTS:
            pts = [(r["nodes"], r["cpu_s"]) for r in rows if r["method"] == m
                   and r["quantity"] == f"one {part}" and not _graded(r)
                   and isinstance(r.get("cpu_s"), (int, float)) and r["cpu_s"] > 0]
            if len(pts) >= 2:
                x, yv = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
                fits[(m, part)] = float(np.polyfit(x, yv, 1)[0])
    return fits


def measure(quick: bool = False, log=print) -> list:
    """The section's rows: one per geometry, resolution and part."""
    from ..solvers import get
    st = settings(quick)
    cases = [("axi", n, False) for n in st["axi"]] + [("3d", lv, False) for lv in st["3d"]]
    if st["graded"]:
        cases.append(("3d", None, True))
    rows = []
    for solver, res, graded in cases:
        scene = "paper-screened" if graded else "paper-charged"
        c = part_costs(solver, res, scene)
        label = "graded" if graded else get(solver).tag(res)
        for part in PARTS:
            if c[part] is None:
                continue
            cpu, wall = c[part]
            rows.append(row(SECTION, f"one {part}", get(solver).short, res if res else c["N"],
                            label, math.nan, wall, nodes=c["N"], unknowns=c["unknowns"],
                            cpu_s=cpu, scene=scene, graded=graded))
        log(f"  cost: {solver} {label} (N = {c['N']}): " + ", ".join(
            f"{p} {1e3 * c[p][0]:.3g} ms" for p in PARTS if c[p] is not None))
    return rows


def table(rows) -> str:
    """The markdown table: one line per geometry and resolution, the CPU ms of each part,
    then the fitted exponents."""
    fits = fitted_exponents(rows)
    head = ("| geometry | resolution | N | " + " | ".join(f"one {p} (CPU ms)" for p in PARTS)
            + " |")
    lines = [head, "|---|---|---|" + "---|" * len(PARTS)]
    seen = {}
    for r in rows:
        seen.setdefault((r["method"], r["label"]), {"N": r["nodes"]})[r["quantity"]] = r["cpu_s"]
    for (m, label), d in seen.items():
        cells = [f"{1e3 * d[f'one {p}']:.3g}" if f"one {p}" in d else "-" for p in PARTS]
        lines.append(f"| {m} | {label} | {d['N']} | " + " | ".join(cells) + " |")
    for m in dict.fromkeys(r["method"] for r in rows):
        cells = [f"p = {fits[(m, p)]:.2f}" if (m, p) in fits else "-" for p in PARTS]
        lines.append(f"| {m} | fitted cost ~ N^p | | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def figure(rows, path):
    """CPU time of each part against N, log-log, one panel per geometry."""
    from .writer import _plt
    plt = _plt()
    fits = fitted_exponents(rows)
    methods = list(dict.fromkeys(r["method"] for r in rows))
    with plt.rc_context({"font.size": 7}):
        fig, axes = plt.subplots(1, len(methods), figsize=(3.6 * len(methods), 2.9),
                                 squeeze=False)
        for ax, m in zip(axes.flat, methods):
            for i, part in enumerate(PARTS):
                pts = [r for r in rows if r["method"] == m and r["quantity"] == f"one {part}"]
                uni = [r for r in pts if not _graded(r)]
                if not pts:
                    continue
                p = fits.get((m, part))
                ax.loglog([r["nodes"] for r in uni], [r["cpu_s"] for r in uni], "o-", ms=3.5,
                          color=f"C{i}", label=part + (f" (p = {p:.2f})" if p is not None else ""))
                for r in pts:
                    if _graded(r):
                        ax.loglog([r["nodes"]], [r["cpu_s"]], "s", ms=6, mfc="none",
                                  color=f"C{i}")
                        ax.annotate("graded", (r["nodes"], r["cpu_s"]), fontsize="small",
                                    xytext=(4, -3), textcoords="offset points", color=f"C{i}")
            ax.set_title(m, fontsize="medium")
            ax.set_xlabel("nodes N")
            ax.set_ylabel("CPU time on the machine that ran the report (s)")
            ax.legend(fontsize="small", frameon=False)
        fig.suptitle("Cost against the node count (paper-charged near the wall)", fontsize=9)
        fig.tight_layout()
        fig.savefig(path, dpi=72)
    plt.close(fig)
    return path
