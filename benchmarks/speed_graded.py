"""The graded 3D run's cost: ``paper-screened`` on its graded mesh, the remeshing counted.

Usage::

    python benchmarks/speed_graded.py                     # this checkout
    python benchmarks/speed_graded.py --old OLD_CHECKOUT  # and another, side by side
    python benchmarks/speed_graded.py --max-steps 40      # a slice of the run
    python benchmarks/speed_graded.py --t-end 40 --old OLD  # both to the same physical time
    python benchmarks/speed_graded.py --capture DIR       # and keep each look's input in DIR
    python benchmarks/speed_graded.py --replay DIR [--old OLD]  # only the looks, again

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

``--capture DIR`` writes the input of every look (the state and the mesh) to
``DIR/lookNNN.npz``; ``--replay DIR`` only repeats those looks, timed in CPU seconds, and
with ``--old`` compares what each code's remesh gives: the same node count, faces and
positions (the remeshing alone, in seconds instead of minutes).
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


def run(scene_name: str, max_steps: int | None, t_end: float | None = None,
        capture: str | None = None) -> dict:
    """One run of ``scene_name`` on its graded 3D mesh, with the remesh looks counted
    (their inputs written to the folder ``capture`` if given)."""
    import vesiclekit
    import vesiclekit.tri.graded as graded
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.scene import Scene
    warnings.simplefilter("ignore")
    looks = {"looks": 0, "remeshes": 0, "look_cpu": 0.0, "nodes": []}
    look = graded.GradedMesh.remesh_film

    def counted(self, y, mesh, geometry):
        if capture:
            import numpy as np
            np.savez(os.path.join(capture, f"look{looks['looks']:03d}.npz"), y=np.asarray(y),
                     vertices=mesh.vertices, faces=mesh.faces)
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


def replay(scene_name: str, folder: str) -> dict:
    """The captured looks of ``folder`` again (:func:`run` with ``capture``): the CPU
    seconds of each and what it gives (None, or the new nodes and faces)."""
    import glob

    import numpy as np

    from vesiclekit.dynamics.models import make_model
    from vesiclekit.scene import Scene
    from vesiclekit.tri.mesh import TriMesh
    warnings.simplefilter("ignore")
    model = make_model("3d", Scene.preset(scene_name), None)
    out = {"cpu": 0.0, "looks": []}
    for path in sorted(glob.glob(os.path.join(folder, "look*.npz"))):
        d = np.load(path)
        model.mesh0 = TriMesh(d["vertices"], d["faces"])
        model._cache = None
        c0 = time.process_time()
        new = model.graded.remesh_film(d["y"], model.mesh0, model.geometry)
        out["cpu"] += time.process_time() - c0
        out["looks"].append(None if new is None else [new[0].tolist(), new[1].tolist()])
    return out


def main_replay(args) -> None:
    """``--replay``: the captured looks with this code (and ``--old``'s), compared."""
    proc = None
    if args.old:
        cmd = [sys.executable, os.path.abspath(__file__), "--scene", args.scene, "--json",
               "--replay", args.replay]
        proc = subprocess.Popen(cmd, env=dict(os.environ, PYTHONPATH=args.old),
                                stdout=subprocess.PIPE, text=True)
    r = replay(args.scene, args.replay)
    if args.json:
        print(json.dumps(r))
        return
    print(f"{args.scene}: {len(r['looks'])} captured looks replayed, "
          f"{sum(x is not None for x in r['looks'])} remeshes, {r['cpu']:.2f} s CPU")
    if proc is not None:
        other = json.loads(proc.communicate()[0].strip().splitlines()[-1])
        same = sum(a == b for a, b in zip(r["looks"], other["looks"]))
        print(f"  other: {other['cpu']:.2f} s CPU, ratio {r['cpu'] / other['cpu']:.2f}; "
              f"{same} of {len(r['looks'])} looks give the same result (nodes and faces)")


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
    ap.add_argument("--capture", default=None, help="folder for the looks' inputs")
    ap.add_argument("--replay", default=None, help="replay the looks captured in this folder")
    args = ap.parse_args(argv)
    if args.replay:
        main_replay(args)
        return
    if args.capture:
        os.makedirs(args.capture, exist_ok=True)
    other = None
    if args.old:
        cmd = [sys.executable, os.path.abspath(__file__), "--scene", args.scene, "--json"]
        if args.max_steps is not None:
            cmd += ["--max-steps", str(args.max_steps)]
        if args.t_end is not None:
            cmd += ["--t-end", str(args.t_end)]
        env = dict(os.environ, PYTHONPATH=args.old)
        proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True)
    r = run(args.scene, args.max_steps, args.t_end, args.capture)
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
