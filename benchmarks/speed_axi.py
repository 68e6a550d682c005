"""How long the axisymmetric solver takes for a whole sedimentation, and where the time goes.

    python benchmarks/speed_axi.py                     # this checkout
    python benchmarks/speed_axi.py --old /path/old     # and an older checkout, side by side
    python benchmarks/speed_axi.py --scaling           # cost against the node count

A *run* is ``simulate(Scene.preset("paper-charged"))`` at the default resolution, to
equilibrium.  Each measurement is warm: one run first (numba compiles or loads its
cache, the quadrature plan is built), then the median of ``--repeats`` runs, in CPU
time of the process (``time.process_time``, which counts every thread, so a machine
shared with other work changes it much less than the wall time) and in wall time.
The split of a run comes from one more run with timers around the parts
(geometry, forces, the Stokes solve's sums, the Jacobian, the factorisation, the
checks, the diagnostics, the recording): each timer counts its own time without the
timed parts it calls, so the rows add up to the run (the timers cost a few percent
more, which the row "integrator and the rest" absorbs).

With ``--old PATH`` the same measurement runs in subprocesses with ``PYTHONPATH=PATH``
and with this checkout, alternately, and the table gives both and their ratio.
The wall time of ``import vesiclekit`` plus one run is measured in a fresh
interpreter (``python -c``), timed from outside.

``--scaling`` times, at N = 25..97 meridian nodes on a vesicle near the wall: one
evaluation (tractions, Stokes solve, node velocities), one Jacobian, one LU of the
W-matrix, and one step (the four stages of ROS34PW2 with the Jacobian kept, the
remesh, the volume correction, the checks and the diagnostics), with the exponent of
a power-law fit ``cost ~ N^p``.
"""
from __future__ import annotations

import argparse
import collections
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time
import warnings

ROOT = pathlib.Path(__file__).resolve().parent.parent
PRESET = "paper-charged"

#: (row, module, attribute[, class]) of the timed parts; a part missing from a checkout
#: is skipped (the old code has no one-pass sampling, for instance)
PARTS = [
    ("geometry", "vesiclekit.axi.meridian", "Meridian", "__init__"),
    ("forces", "vesiclekit.dynamics.base", "membrane_traction", None),
    ("forces", "vesiclekit.axi.model", "membrane_traction", None),
    ("stokes: sampling the density", "vesiclekit.axi.solver", "AxiStokes", "_sample"),
    ("stokes: sampling the density", "vesiclekit.axi.sampling", "contract_rows", None),
    ("stokes: free far field", "vesiclekit.axi.kernels", "free_far_apply", None),
    ("stokes: free far field", "vesiclekit.axi.ring_sums", "free_far_sum", None),
    ("stokes: free local (singular) rule", "vesiclekit.axi.kernels", "free_local_apply", None),
    ("stokes: free local (singular) rule", "vesiclekit.axi.ring_sums", "free_local_sum",
     None),
    ("stokes: wall images", "vesiclekit.axi.kernels", "image_apply", None),
    ("stokes: wall images", "vesiclekit.axi.ring_sums", "image_sum", None),
    ("stokes: sampling, local tables", "vesiclekit.axi.sampling", "sample_local", None),
    # one call that samples both (the density at the shared points and the local tables)
    ("stokes: sampling, local tables", "vesiclekit.axi.sampling", "sample_density", None),
    ("stokes: the rest of the solve", "vesiclekit.axi.solver", "AxiStokes", "single_layer"),
    ("stokes: single-layer matrix", "vesiclekit.axi.solver", "AxiStokes",
     "single_layer_matrix"),
    ("node velocities", "vesiclekit.axi.model", "AxiModel", "node_velocity"),
    ("jacobian (own work)", "vesiclekit.axi.model", "AxiModel", "jacobian"),
    ("factorisation (LU)", "scipy.linalg", "lu_factor", None),
    ("stage solves", "scipy.linalg", "lu_solve", None),
    ("stage solves", "vesiclekit.dynamics.integrators.rosenbrock", "lu_solve", None),
    ("remesh", "vesiclekit.axi.model", "AxiModel", "remesh"),
    ("volume correction", "vesiclekit.dynamics.base", "MembraneModel", "correct"),
    ("checks", "vesiclekit.dynamics.base", "MembraneModel", "check"),
    ("diagnostics", "vesiclekit.dynamics.base", "MembraneModel", "diagnostics"),
    ("recording", "vesiclekit.dynamics.trackers", "TrajectoryTracker", "handle"),
]


# ---------------------------------------------------------------------------------------
# in the measuring process
# ---------------------------------------------------------------------------------------
def _scene():
    from vesiclekit.scene import Scene
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Scene.preset(PRESET)


def one_run(scene=None):
    """One run of the preset: (cpu s, wall s, summary, model)."""
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.dynamics.simulate import simulate
    scene = scene or _scene()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        c0, w0 = time.process_time(), time.perf_counter()
        model = make_model("axi", scene)
        summary, _ = simulate(scene, "axi", model=model)
        return time.process_time() - c0, time.perf_counter() - w0, summary, model


class Timers:
    """Exclusive CPU time per row: a timed call's time less that of the timed calls in it."""

    def __init__(self):
        self.time = collections.defaultdict(float)
        self.calls = collections.Counter()
        self._stack = []
        self._undo = []

    def wrap(self, row, func):
        clock, stack = time.process_time, self._stack

        def timed(*args, **kwargs):
            t0 = clock()
            stack.append(0.0)
            try:
                return func(*args, **kwargs)
            finally:
                dt = clock() - t0
                inner = stack.pop()
                self.time[row] += dt - inner
                self.calls[row] += 1
                if stack:
                    stack[-1] += dt
        return timed

    def install(self):
        import importlib
        for row, modname, attr, method in PARTS:
            try:
                mod = importlib.import_module(modname)
                owner = getattr(mod, attr) if method else mod
                name = method or attr
                orig = owner.__dict__[name] if method else getattr(mod, name)
            except (ImportError, AttributeError, KeyError):
                continue
            setattr(owner, name, self.wrap(row, orig))
            self._undo.append((owner, name, orig))

    def remove(self):
        for owner, name, orig in reversed(self._undo):
            setattr(owner, name, orig)
        self._undo.clear()


def measure(repeats: int) -> dict:
    """Warm run, ``repeats`` plain runs, one timed run: the numbers of one checkout."""
    scene = _scene()
    one_run(scene)                                   # compile / load caches, build plans
    cpu, wall = [], []
    for _ in range(repeats):
        c, w, summary, model = one_run(scene)
        cpu.append(c)
        wall.append(w)
    timers = Timers()
    timers.install()
    try:
        c_timed, _, _, _ = one_run(scene)
    finally:
        timers.remove()
    split = dict(timers.time)
    split["integrator and the rest"] = c_timed - sum(split.values())
    return {"cpu_s": statistics.median(cpu), "wall_s": statistics.median(wall),
            "cpu_all": cpu, "steps": summary["steps"], "nfev": summary.get("nfev"),
            "evaluations": model.n_evaluations, "njev": summary.get("njev"),
            "nlu": summary.get("nlu"), "status": summary["status"], "gap": summary["gap"],
            "t_final": summary["t_final"], "split": split, "calls": dict(timers.calls),
            "timed_cpu_s": c_timed}


IMPORT_AND_RUN = ("import vesiclekit\n"
                  "from vesiclekit.scene import Scene\n"
                  "from vesiclekit.dynamics.simulate import simulate\n"
                  "import warnings; warnings.simplefilter('ignore')\n"
                  f"simulate(Scene.preset({PRESET!r}))\n")


def import_and_run(path, repeats: int = 3) -> dict:
    """Wall (and CPU) time of ``import vesiclekit`` plus one run in a fresh interpreter."""
    env = dict(os.environ, PYTHONPATH=str(path))
    wall, cpu = [], []
    for _ in range(repeats):
        before = os.times()
        w0 = time.perf_counter()
        # run in the checkout: ``python -c`` puts the working directory first on sys.path
        subprocess.run([sys.executable, "-c", IMPORT_AND_RUN], env=env, check=True, cwd=path,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        wall.append(time.perf_counter() - w0)
        after = os.times()
        cpu.append(after.children_user + after.children_system
                   - before.children_user - before.children_system)
    return {"wall_s": statistics.median(wall), "cpu_s": statistics.median(cpu)}


def child(path, repeats, scaling_rows=False):
    """Run :func:`measure` (or :func:`scaling`) with ``PYTHONPATH=path`` in a subprocess."""
    env = dict(os.environ, PYTHONPATH=str(path))
    cmd = [sys.executable, __file__, "--child", "--repeats", str(repeats)]
    out = subprocess.run(cmd + (["--scaling"] if scaling_rows else []),
                         env=env, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------------------
# tables
# ---------------------------------------------------------------------------------------
def print_split(results: dict):
    names = list(results)
    rows = []
    for r in results.values():
        rows += [k for k in r["split"] if k not in rows]
    print(f"\nsplit of one run ({PRESET}, CPU ms; one timed run each)")
    print(f"{'part':40s}" + "".join(f"{n:>14s}" for n in names))
    for row in rows:
        vals = [results[n]["split"].get(row) for n in names]
        if all(v is None or abs(v) < 5e-4 for v in vals):
            continue
        print(f"{row:40s}" + "".join(f"{1e3 * v:14.0f}" if v is not None else f"{'-':>14s}"
                                     for v in vals))


def print_totals(results: dict, imports: dict):
    names = list(results)
    ratio = len(names) == 2
    print(f"\n{PRESET}, axi, default resolution (median of the repeats)")
    head = f"{'':34s}" + "".join(f"{n:>14s}" for n in names)
    print(head + (f"{'ratio':>10s}" if ratio else ""))

    def line(label, vals, fmt):
        s = f"{label:34s}" + "".join(fmt.format(v) for v in vals)
        if ratio and vals[1]:
            s += f"{vals[0] / vals[1]:10.2f}"
        print(s)
    line("run, CPU s", [results[n]["cpu_s"] for n in names], "{:14.3f}")
    line("run, wall s", [results[n]["wall_s"] for n in names], "{:14.3f}")
    line("steps", [results[n]["steps"] for n in names], "{:14d}")
    line("evaluations (Stokes solves)", [results[n]["evaluations"] for n in names], "{:14d}")
    line("rhs calls (nfev)", [results[n]["nfev"] for n in names], "{:14d}")
    line("Jacobians", [results[n]["njev"] for n in names], "{:14d}")
    line("CPU ms per evaluation", [1e3 * results[n]["cpu_s"] / results[n]["evaluations"]
                                   for n in names], "{:14.2f}")
    line("import + run, wall s (fresh python)", [imports[n]["wall_s"] for n in names],
         "{:14.3f}")
    line("import + run, CPU s", [imports[n]["cpu_s"] for n in names], "{:14.3f}")
    for n in names:
        r = results[n]
        print(f"  {n}: status {r['status']}, gap {r['gap']:.10f} R0 at t = {r['t_final']:.6g}")
    new = results[names[-1]]
    print(f"target: run <= 0.5 s ({'met' if new['cpu_s'] <= 0.5 else 'not met'} in CPU time, "
          f"{'met' if new['wall_s'] <= 0.5 else 'not met'} in wall time); import + run "
          f"< 2 s wall ({'met' if imports[names[-1]]['wall_s'] < 2.0 else 'not met'})")


# ---------------------------------------------------------------------------------------
# cost against the node count
# ---------------------------------------------------------------------------------------
def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        c0 = time.process_time()
        fn()
        times.append(time.process_time() - c0)
    return statistics.median(times)


def scaling(nodes=(25, 33, 49, 65, 81, 97), repeats=5, height=1.35):
    """CPU time of one evaluation, Jacobian, LU, step against N: rows (N, 4 times)."""
    import contextlib
    from vesiclekit import config
    from vesiclekit.dynamics.models import make_model
    base = _scene()
    scene = base.replace(start_height=height)
    rows = []
    for N in nodes:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            model = make_model("axi", scene, N)
        # the BLAS threads a run of this model uses (simulate sets them)
        limit = getattr(config, "blas_threads", None)
        with (limit(getattr(model, "blas_threads", None)) if limit
              else contextlib.nullcontext()):
            rows.append(_scaling_row(model, N, repeats))
    return rows


def _scaling_row(model, N, repeats):
    """One row of :func:`scaling`: (N, evaluation, Jacobian, LU, step) in CPU s."""
    import numpy as np
    import scipy.linalg
    from vesiclekit.dynamics.integrators import make_integrator
    y = model.initial_state()
    integ = make_integrator("ros34", model=model)
    dt = 0.05

    def evaluation():
        model._cache = None
        model.evaluate(y)
    J = model.jacobian(0.0, y)

    def lu():
        scipy.linalg.lu_factor(np.eye(y.size) - integ.gamma * dt * J, check_finite=False)

    def step():
        model._cache = None
        integ.J, integ._refresh, integ.lu = J, False, None
        trial = integ.attempt(model.rhs, 0.0, y, dt)
        y1 = model.correct(model.remesh(trial.y))
        model.check(y1)
        model.diagnostics(dt, y1)
    evaluation()
    step()
    return (N, _median_time(evaluation, repeats),
            _median_time(lambda: model.jacobian(0.0, y), max(1, repeats // 2)),
            _median_time(lu, repeats), _median_time(step, repeats))


def print_scaling(tables: dict, repeats=5, height=1.35):
    """The rows of :func:`scaling` per checkout, the fitted exponents, the ratios."""
    import numpy as np
    names = list(tables)
    cols = ("evaluation", "Jacobian", "LU", "step")
    print(f"\ncost against the node count ({PRESET}, start height {height} R0, CPU ms, "
          f"median of {repeats})")
    for name, rows in tables.items():
        print(f"{name}:")
        print(f"{'N':>6s}" + "".join(f"{c:>12s}" for c in cols))
        for N, *t in rows:
            print(f"{N:6d}" + "".join(f"{1e3 * v:12.3f}" for v in t))
        logN = np.log([r[0] for r in rows])
        fits = [np.polyfit(logN, np.log([max(r[c], 1e-9) for r in rows]), 1)[0]
                for c in (1, 2, 3, 4)]
        print(f"{'p':>6s}" + "".join(f"{p:12.2f}" for p in fits) +
              "   (cost ~ N^p, least squares)")
    if len(names) == 2:
        old, new = (tables[n] for n in names)
        print(f"ratio {names[0]}/{names[1]}:")
        for ro, rn in zip(old, new):
            print(f"{ro[0]:6d}" + "".join(f"{a / b:12.2f}" for a, b in zip(ro[1:], rn[1:])))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", help="a checkout of older code, measured side by side")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=2,
                    help="alternating subprocess rounds per checkout with --old")
    ap.add_argument("--scaling", action="store_true", help="cost against the node count")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(scaling() if args.scaling else measure(args.repeats)))
        return
    if args.scaling:
        tables = {}
        if args.old:
            tables["old"] = child(pathlib.Path(args.old).resolve(), args.repeats, True)
            tables["new"] = child(ROOT, args.repeats, True)
        else:
            tables["this checkout"] = scaling()
        print_scaling(tables)
        return
    if args.old:
        paths = {"old": pathlib.Path(args.old).resolve(), "new": ROOT}
        got = {n: [] for n in paths}
        for _ in range(args.rounds):
            for n, p in paths.items():
                got[n].append(child(p, args.repeats))
        results = {}
        for n, runs in got.items():
            best = dict(runs[-1])
            best["cpu_s"] = statistics.median(c for r in runs for c in r["cpu_all"])
            best["wall_s"] = statistics.median(r["wall_s"] for r in runs)
            results[n] = best
        imports = {n: import_and_run(p) for n, p in paths.items()}
    else:
        results = {"this checkout": measure(args.repeats)}
        imports = {"this checkout": import_and_run(ROOT)}
    print_split(results)
    print_totals(results, imports)


if __name__ == "__main__":
    main()
