"""The graded 3D run's cost: ``paper-screened`` on its graded mesh, the remeshing counted.

Usage::

    python benchmarks/speed_graded.py                     # this checkout
    python benchmarks/speed_graded.py --old OLD_CHECKOUT  # and another, side by side
    python benchmarks/speed_graded.py --max-steps 40      # a slice of the run
    python benchmarks/speed_graded.py --t-end 40 --old OLD  # both to the same physical time

One run to the scene's own end (its equilibrium test) or to ``--t-end``, timed in CPU seconds of the
process (``time.process_time``).  Counted: accepted and rejected steps, Jacobians, LU
factorisations, evaluations, the between-steps looks at the mesh
(:meth:`vesiclekit.tri.graded.GradedMesh.remesh_film`), the remeshes adopted, and the
CPU seconds inside the looks (the remeshing itself: target, smooth surface, split,
collapse, flip, relaxation).  ``--old PATH`` runs the same script with
``PYTHONPATH=PATH`` in a second process at the same time as this one (both share the
machine alike) and prints both with their ratio.  The run amplifies rounding (the
stabiliser's CG stops at a relative 1e-5, each remesh decides by thresholds), so two
codes that compute the same quantities to rounding part after a few dozen steps and the
time the equilibrium test fires differs between them; ``--t-end`` compares the cost of
the same physical time.  The first run of a checkout also
compiles its numba kernels (cached on disk after it): run twice for warm figures.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from dataclasses import replace


def run(scene_name: str, max_steps: int | None, t_end: float | None = None) -> dict:
    """One run of ``scene_name`` on its graded 3D mesh, with the remesh looks counted."""
    import vesiclekit
    import vesiclekit.tri.graded as graded
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.scene import Scene
    warnings.simplefilter("ignore")
    looks = {"looks": 0, "remeshes": 0, "look_cpu": 0.0, "nodes": []}
    look = graded.GradedMesh.remesh_film

    def counted(self, y, mesh, geometry):
        c0 = time.process_time()
        out = look(self, y, mesh, geometry)
        looks["look_cpu"] += time.process_time() - c0
        looks["looks"] += 1
        if out is not None:
            looks["remeshes"] += 1
            looks["nodes"].append(len(out[0]))
        return out

    graded.GradedMesh.remesh_film = counted
    scene = Scene.preset(scene_name)
    if max_steps is not None:
        scene = replace(scene, numerics=replace(scene.numerics, max_steps=int(max_steps)))
    model = make_model("3d", scene, None)
    n0 = int(model.mesh0.n_vertices)
    c0, w0 = time.process_time(), time.perf_counter()
    summary, tr = simulate(scene, "3d", model=model, t_end=t_end)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    return {"vesiclekit": vesiclekit.__file__, "status": summary["status"],
            "accepted": int(summary.get("naccept", 0)),
            "rejected": int(summary.get("nreject", 0)),
            "jacobians": int(summary.get("njev", 0)), "lu": int(summary.get("nlu", 0)),
            "evaluations": int(model.n_evaluations), "start_nodes": n0,
            "end_nodes": int(model.mesh0.n_vertices), "gap": float(tr.gap[-1]),
            "t": float(tr.t[-1]), "cpu": cpu, "wall": wall, **looks}


ROWS = [("status", "{}"), ("accepted", "{}"), ("rejected", "{}"), ("evaluations", "{}"),
        ("jacobians", "{}"), ("lu", "{}"), ("looks", "{}"), ("remeshes", "{}"),
        ("start_nodes", "{}"), ("end_nodes", "{}"), ("gap", "{:.9f}"), ("t", "{:.4f}"),
        ("look_cpu", "{:.2f}"), ("cpu", "{:.2f}"), ("wall", "{:.2f}")]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default="paper-screened")
    ap.add_argument("--max-steps", type=int, default=None)
    ap.add_argument("--t-end", type=float, default=None, help="physical end time (t0)")
    ap.add_argument("--old", default=None, help="PYTHONPATH of the code to compare with")
    ap.add_argument("--json", action="store_true", help="print the result as JSON only")
    args = ap.parse_args(argv)
    other = None
    if args.old:
        cmd = [sys.executable, os.path.abspath(__file__), "--scene", args.scene, "--json"]
        if args.max_steps is not None:
            cmd += ["--max-steps", str(args.max_steps)]
        if args.t_end is not None:
            cmd += ["--t-end", str(args.t_end)]
        env = dict(os.environ, PYTHONPATH=args.old)
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)
    r = run(args.scene, args.max_steps, args.t_end)
    if args.old:
        out, _ = proc.communicate()
        other = json.loads(out.strip().splitlines()[-1])
    if args.json:
        print(json.dumps(r))
        return
    print(f"{args.scene}, 3D graded mesh"
          + (f", at most {args.max_steps} steps" if args.max_steps else "")
          + (f", to t = {args.t_end:g}" if args.t_end is not None else ""))
    head = f"  {'':12s} {'this':>14s}"
    if other:
        head += f" {'other':>14s} {'ratio':>7s}"
    print(head)
    for key, fmt in ROWS:
        line = f"  {key:12s} {fmt.format(r[key]):>14s}"
        if other:
            line += f" {fmt.format(other[key]):>14s}"
            if key in ("look_cpu", "cpu", "wall") and other[key] > 0:
                line += f" {r[key] / other[key]:7.2f}"
        print(line)
    print(f"  remeshed to  {r['nodes']}")
    if other:
        print(f"  other        {other['nodes']}")
        print(f"  this: {r['vesiclekit']}\n  other: {other['vesiclekit']}")


if __name__ == "__main__":
    main()
