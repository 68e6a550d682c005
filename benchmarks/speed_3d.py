"""Where a 3D run's time goes: the split of a step, the run's cost, and how it scales.

Usage::

    python benchmarks/speed_3d.py                                # paper-charged, level 3, ros34s
    python benchmarks/speed_3d.py --level 4
    python benchmarks/speed_3d.py --scene paper-screened --graded
    python benchmarks/speed_3d.py --integrator rk21 --max-steps 60   # the explicit step
    python benchmarks/speed_3d.py --old OLD_CHECKOUT             # the same on other code, side by side
    python benchmarks/speed_3d.py --scaling                      # one evaluation/Jacobian/LU/step vs N

A run is timed warm: the numba kernels are compiled by a short run first, then the run is
repeated (``--repeats``) and the median kept.  Times are CPU seconds of the process
(``time.process_time``: all its threads, so a kernel on two threads counts twice its wall
time) unless the column says wall: CPU time is what another busy process on the machine
does not change much.  The split attributes each CPU second to the innermost timed part,
except that everything inside the Jacobian and inside the checks counts as theirs:

geometry      surface geometry (jet fit, cotangent pass) of the evaluations
forces        the scene's tractions (bending, tension, gravity, electrostatics)
corrections   the quadrature corrections of the traction (gravity, net force, film)
Stokes solve  the single layer (and double layer) velocity, the mobility fix
stabiliser    Zinchenko's tangential velocities (the CG solve)
Jacobian      the stiff step's linearisation (mobility matrix, traction response, rigid part)
factorisation W = I - c J factored (the LU of the normal system and its Woodbury part)
dt limit      the power iteration that caps an explicit step
checks        the per-step checks of a state (resolution, area, mesh, energy)
correct       the volume correction and remeshing between steps
diagnostics   the recorded diagnostics of each accepted step
recording     the trackers (trajectory, equilibrium)
rest          everything else: the integrator's stages and solves, the run loop

``--old PATH`` runs this same script in a subprocess with ``PYTHONPATH=PATH`` (so the same
instrumentation times the other code) and prints both and the ratios, measured in one session.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np

PARTS = ["geometry", "forces", "corrections", "Stokes solve", "stabiliser", "Jacobian",
         "factorisation", "dt limit", "checks", "correct", "diagnostics", "recording"]
#: parts whose inner calls count as theirs
ABSORBING = {"Jacobian", "checks", "dt limit"}


class Split:
    """CPU time per part, innermost timed call first (see the module docstring)."""

    def __init__(self):
        self.cpu = dict.fromkeys(PARTS, 0.0)
        self.calls = dict.fromkeys(PARTS, 0)
        self.stack = []     # [part, start]
        self.patched = []

    def wrap(self, owner, attr, part):
        fn = getattr(owner, attr, None)
        if fn is None:
            return
        split = self

        def timed(*args, **kw):
            if any(p in ABSORBING for p, _ in split.stack):
                return fn(*args, **kw)
            now = time.process_time()
            if split.stack:   # pause the enclosing part
                outer = split.stack[-1]
                split.cpu[outer[0]] += now - outer[1]
            split.stack.append([part, now])
            try:
                return fn(*args, **kw)
            finally:
                p, t0 = split.stack.pop()
                now = time.process_time()
                split.cpu[p] += now - t0
                split.calls[p] += 1
                if split.stack:
                    split.stack[-1][1] = now
        self.patched.append((owner, attr, owner.__dict__.get(attr, None)))
        setattr(owner, attr, timed)

    def install(self):
        import vesiclekit.tri.model as tm
        from vesiclekit.dynamics import simulate as sim
        from vesiclekit.dynamics import trackers
        from vesiclekit.tri import implicit, stabilize, traction_corrections
        M = tm.TriModel
        for attr, part in (("geometry", "geometry"), ("traction", "forces"),
                           ("fluid_velocity", "Stokes solve"), ("jacobian", "Jacobian"),
                           ("check", "checks"), ("correct", "correct"), ("remesh", "correct"),
                           ("diagnostics", "diagnostics"), ("stiffest_rate", "dt limit")):
            self.wrap(M, attr, part)
        self.wrap(traction_corrections, "corrected_traction", "corrections")
        self.wrap(stabilize.PassiveStabilizer, "tangential_velocity", "stabiliser")
        self.wrap(implicit.NormalLinearisation, "shifted_solver", "factorisation")
        try:
            from vesiclekit.dynamics import rosenbrock_frozen as rf
            self.wrap(rf._DenseJacobian, "shifted_solver", "factorisation")
        except ImportError:
            pass
        for name in dir(trackers):
            cls = getattr(trackers, name)
            if isinstance(cls, type) and "handle" in cls.__dict__:
                self.wrap(cls, "handle", "recording")
        del sim

    def uninstall(self):
        for owner, attr, old in reversed(self.patched):
            if old is None:
                delattr(owner, attr)
            else:
                setattr(owner, attr, old)
        self.patched = []


def _scene(name, max_steps=None):
    from vesiclekit.scene import Scene
    scene = Scene.preset(name)
    if max_steps is not None:
        scene = replace(scene, numerics=replace(scene.numerics, max_steps=int(max_steps)))
    return scene


def _model(scene, level, graded):
    from vesiclekit.dynamics.models import make_model
    return make_model("3d", scene, None if graded else level)


def one_run(scene_name, level, graded, integrator, t_end, max_steps):
    """One timed run: (cpu, wall, split, result dict)."""
    import warnings

    from vesiclekit.dynamics.simulate import simulate
    warnings.simplefilter("ignore")
    scene = _scene(scene_name, max_steps)
    model = _model(scene, level, graded)
    split = Split()
    split.install()
    try:
        c0, w0 = time.process_time(), time.perf_counter()
        summary, tr = simulate(scene, "3d", model=model, integrator=integrator, t_end=t_end)
        cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    finally:
        split.uninstall()
    s = summary if isinstance(summary, dict) else getattr(summary, "__dict__", {})
    counters = s
    result = {"status": s.get("status"),
              "accepted": int(counters.get("naccept", 0)),
              "rejected": int(counters.get("nreject", 0)),
              "jacobians": int(counters.get("njev", 0)), "lu": int(counters.get("nlu", 0)),
              "evaluations": int(model.n_evaluations), "nodes": int(model.mesh0.n_vertices),
              "gap": float(tr.gap[-1]), "t": float(tr.t[-1])}
    return cpu, wall, split, result


def measure(args):
    """Warm, then the median of ``repeats`` runs (by CPU time)."""
    one_run(args.scene, args.level, args.graded, args.integrator, args.warm_t_end, 3)
    runs = [one_run(args.scene, args.level, args.graded, args.integrator, args.t_end,
                    args.max_steps) for _ in range(args.repeats)]
    runs.sort(key=lambda r: r[0])
    cpu, wall, split, result = runs[len(runs) // 2]
    parts = {p: split.cpu[p] for p in PARTS}
    parts["rest"] = cpu - sum(parts.values())
    return {"cpu": cpu, "wall": wall, "parts": parts,
            "calls": {p: split.calls[p] for p in PARTS}, **result,
            "vesiclekit": sys.modules["vesiclekit"].__file__}


def print_run(label, r, other=None):
    n = max(r["accepted"], 1)
    print(f"\n{label}: {r['vesiclekit']}")
    print(f"  nodes {r['nodes']}, status {r['status']}, accepted steps {r['accepted']}, "
          f"rejected {r['rejected']}, evaluations {r['evaluations']}, Jacobians "
          f"{r['jacobians']}, LU {r['lu']}, gap {r['gap']:.7f} at t {r['t']:.4g}")
    print(f"  run: {r['cpu']:.2f} s CPU, {r['wall']:.2f} s wall; "
          f"{1e3 * r['cpu'] / n:.1f} ms CPU per accepted step")
    head = f"  {'part':14s} {'CPU s':>8s} {'ms/step':>8s} {'calls':>6s} {'share':>6s}"
    if other is not None:
        head += f" {'other s':>8s} {'ratio':>6s}"
    print(head)
    for p in PARTS + ["rest"]:
        v = r["parts"][p]
        line = (f"  {p:14s} {v:8.3f} {1e3 * v / n:8.2f} {r['calls'].get(p, 0):6d} "
                f"{100 * v / r['cpu']:5.1f}%")
        if other is not None:
            o = other["parts"][p]
            line += f" {o:8.3f} {(v / o if o > 1e-4 else math.nan):6.2f}"
        print(line)


# ------------------------------------------------------------------------- scaling
def _cpu(fn, repeats=3):
    fn()   # warm (compile, caches)
    ts = []
    for _ in range(repeats):
        c0 = time.process_time()
        fn()
        ts.append(time.process_time() - c0)
    return float(np.median(ts))


def scaling(args):
    """One evaluation, one Jacobian, one LU and one stiff step against the node count."""
    import warnings

    import contextlib

    from vesiclekit.dynamics.rosenbrock_frozen import FrozenRosenbrock34
    try:   # the stiff step's dense algebra runs on one BLAS thread: time it so
        from vesiclekit.dynamics.rosenbrock_frozen import serial_blas
    except ImportError:
        serial_blas = contextlib.nullcontext
    warnings.simplefilter("ignore")
    rows = []
    cases = [(lvl, False) for lvl in args.levels] + ([(None, True)] if args.graded_row else [])
    for lvl, graded in cases:
        scene = _scene(args.graded_scene if graded else args.scene)
        model = _model(scene, lvl, graded)
        y = model.initial_state()
        n = model.mesh0.n_vertices

        def evaluation():
            model._cache = None
            model.rhs(0.0, y)
        row = {"case": f"graded ({args.graded_scene})" if graded else f"level {lvl}", "N": n,
               "evaluation": _cpu(evaluation)}
        if n <= args.max_dense:
            with serial_blas():
                row["Jacobian"] = _cpu(lambda: model.jacobian(0.0, y), repeats=1)
                J = model.jacobian(0.0, y)
                row["LU"] = _cpu(lambda: J.shifted_solver(0.01), repeats=3)
            f0 = model.rhs(0.0, y)

            def step():
                integ = FrozenRosenbrock34(jac=model.jacobian, rtol=scene.numerics.rtol,
                                           atol=scene.numerics.atol)
                integ.J = J
                integ.J.shape = (y.size, y.size)
                integ._refresh = False
                integ.attempt(model.rhs, 0.0, y, 0.01, f0=f0.copy())
            row["step"] = _cpu(step, repeats=1)
        rows.append(row)
        print(f"  {row['case']:24s} N {n:6d}  " + "  ".join(
            f"{k} {1e3 * row[k]:9.1f} ms" for k in ("evaluation", "Jacobian", "LU", "step")
            if k in row), flush=True)
    print("\nfitted exponents (cost ~ N^p over the uniform levels):")
    uni = [r for r in rows if r["case"].startswith("level")]
    for k in ("evaluation", "Jacobian", "LU", "step"):
        pts = [(r["N"], r[k]) for r in uni if k in r and r[k] > 0]
        if len(pts) >= 2:
            p = np.polyfit(np.log([a for a, _ in pts]), np.log([b for _, b in pts]), 1)[0]
            print(f"  {k:10s} p = {p:.2f}  (from N = {pts[0][0]}..{pts[-1][0]})")
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scene", default="paper-charged")
    ap.add_argument("--level", type=int, default=3)
    ap.add_argument("--graded", action="store_true", help="the graded mesh (no level)")
    ap.add_argument("--integrator", default=None, help="default: the scene's (auto: ros34s)")
    ap.add_argument("--t-end", type=float, default=None, help="default: the scene's")
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--warm-t-end", type=float, default=0.05)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--old", default=None, help="PYTHONPATH of the code to compare with")
    ap.add_argument("--json", action="store_true", help="print the result as JSON only")
    ap.add_argument("--scaling", action="store_true")
    ap.add_argument("--levels", type=int, nargs="+", default=[2, 3, 4, 5])
    ap.add_argument("--no-graded-row", dest="graded_row", action="store_false")
    ap.add_argument("--graded-scene", default="paper-screened",
                    help="the scene of the graded row (graded by default)")
    ap.add_argument("--max-dense", type=int, default=3000,
                    help="largest N for the dense Jacobian/LU/step rows (level 5: 10242 "
                         "nodes, an 0.8 GB matrix)")
    args = ap.parse_args(argv)
    if args.scaling:
        print(f"scaling, {args.scene}, CPU ms (median of 3; Jacobian and step: one):")
        scaling(args)
        return
    r = measure(args)
    if args.json:
        print("JSON " + json.dumps(r))
        return
    print(f"{args.scene} 3D {'graded' if args.graded else f'level {args.level}'}, integrator "
          f"{args.integrator or 'scene default'}; CPU times (all threads), machine load "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    other = None
    if args.old:
        cmd = [sys.executable, os.path.abspath(__file__), "--json"] + [
            a for a in (argv if argv is not None else sys.argv[1:])
            if not a.startswith("--old") and a != args.old]
        env = {**os.environ, "PYTHONPATH": args.old}
        out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
        other = json.loads(out.split("JSON ", 1)[1])
    print_run("this code", r, other)
    if other is not None:
        print_run("other code", other)
        print(f"\nratio this/other: run CPU {r['cpu'] / other['cpu']:.3f}, per accepted step "
              f"{(r['cpu'] / max(r['accepted'], 1)) / (other['cpu'] / max(other['accepted'], 1)):.3f}"
              f"; gap {r['gap']:.7f} vs {other['gap']:.7f} (difference "
              f"{abs(r['gap'] - other['gap']):.2e}), steps {r['accepted']} vs "
              f"{other['accepted']}")


if __name__ == "__main__":
    main()
