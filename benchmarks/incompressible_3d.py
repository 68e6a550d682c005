"""Cost per step of the incompressible membrane against the mobile one, 3D, in one run.

Usage::

    python benchmarks/incompressible_3d.py              # levels 2 and 3, t_end 0.5
    python benchmarks/incompressible_3d.py --levels 2 --t-end 1.0
    python benchmarks/incompressible_3d.py --scene paper-charged --levels 2 --t-end 60
    python benchmarks/incompressible_3d.py --validate --levels 2 3 4   # the rigid sphere
    python benchmarks/incompressible_3d.py --first --levels 2 3 4      # the first solve
    python benchmarks/incompressible_3d.py --first --scene paper-screened --levels 3 --graded

``--validate`` prints instead, per level, the free sphere (settling speed of both membranes
against Stokes and Hadamard-Rybczynski, the surface speed in the sphere's frame, the tension
field's cos(theta) slope over -g0/3 and its rms departure from the fit, GMRES iterations) and
the sphere held in its shape at heights 2 and 3 (drag over Brenner's, the mobile drop's over
Bart's); heights above level 3 are skipped at level 4 (minutes each).

For each level the same scene (by default the paper's uncharged vesicle from height 3 R0,
lambda = 1; ``--scene`` another preset from its own start)
runs with ``[tension] model = "evans-rawicz"`` (mobile) and ``"incompressible"`` to the
same physical end time with the default stiff integrator.  Printed per run: steps, rhs
evaluations, CPU seconds, CPU per step, mobility applications per evaluation (the
incompressible membrane's Schur system costs one per GMRES iteration), GMRES iterations
per evaluation and the final centroid height and velocity; then the ratio of the CPU per
step and per evaluation, incompressible over mobile.  The incompressible membrane runs
once per field solve of ``--variants``: by default ``local+warm`` (the model's solve,
preconditioned by the factorised local Schur complement,
:mod:`vesiclekit.tri.incompressible_precond`, warm started from the previous solve) and
``cells+warm`` (preconditioned by the cells' linear size instead); ``local`` and ``cells``
start each solve from zero.
``--first`` prints instead the iterations and CPU seconds of the field's first solve, at the
scene's start, with each preconditioner from a zero start.  A warm-up evaluation at level 2 compiles the kernels first,
so that no run pays for the compilation.  CPU time, not wall time: the ratios are
meaningful on a shared machine, the absolute seconds less so.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from vesiclekit import exact
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Scene
from vesiclekit.tri.model import TriModel


def scene(model: str, height: float | None, preset: str = "paper-uncharged") -> Scene:
    d = Scene.preset(preset).to_dict()
    d["tension"]["model"] = model
    if height is not None:
        d["start"]["height"] = height
    return Scene.from_dict(d)


#: The incompressible membrane's field solves compared: the Schur system right-preconditioned
#: by the factorised local Schur complement (the model's default) or by the cells' linear size,
#: each warm started from the previous solve or started from zero.
VARIANTS = {"local+warm": {"preconditioner": "local", "warm_start": True},
            "cells+warm": {"preconditioner": "cells", "warm_start": True},
            "local": {"preconditioner": "local", "warm_start": False},
            "cells": {"preconditioner": "cells", "warm_start": False}}


def first_solve(level: int | None, height: float | None, preset: str) -> dict:
    """GMRES iterations and CPU seconds of the field's solve at the scene's start, from
    zero, with each preconditioner (``level`` None: the scene's default mesh, graded
    toward the film when it has a wall)."""
    m = TriModel(scene("incompressible", height, preset), resolution=level)
    g = m.geometry(m.initial_state())
    traction = m.traction(g)
    field = m.tension_field
    field.warm_start = False    # each from zero
    out = {"nodes": m.mesh0.n_vertices}
    for pc in ("cells", "local"):
        field.preconditioner = pc
        cpu = time.process_time()
        field.velocity(g, traction)
        out[pc] = (field.last["iterations"], time.process_time() - cpu)
    return out


def run(model: str, level: int, t_end: float, height: float | None, preset: str,
        variant: str = "local+warm") -> dict:
    s = scene(model, height, preset)
    m = TriModel(s, resolution=level)
    if m.tension_field is not None:
        for key, value in VARIANTS[variant].items():
            setattr(m.tension_field, key, value)
    cpu = time.process_time()
    summary, _ = simulate(s, "3d", resolution=level, t_end=t_end, model=m)
    cpu = time.process_time() - cpu
    field = m.tension_field
    label = model if field is None else f"inc:{variant}"
    return {"model": label, "level": level, "steps": summary["steps"],
            "evaluations": m.n_evaluations, "cpu_s": cpu,
            "cpu_per_step": cpu / max(summary["steps"], 1),
            "cpu_per_eval": cpu / max(m.n_evaluations, 1),
            "mobilities_per_eval": 1.0 if field is None else
            field.n_mobilities / max(m.n_evaluations, 1),
            "iterations_per_eval": 0.0 if field is None else
            field.n_iterations / max(m.n_evaluations, 1),
            "height": summary["centroid_height"], "velocity": summary["velocity"],
            "ok": summary["ok"], "status": summary["status"]}


def free_sphere(level: int) -> dict:
    out = {}
    for model in ("evans-rawicz", "incompressible"):
        s = Scene.from_dict({"name": "free", "vesicle": {"g0": 21.0}, "start": {"height": 3.0},
                             "tension": {"model": model}}).replace(wall=False)
        m = TriModel(s, resolution=level)
        y = m.initial_state()
        ev, U = m.evaluate(y), -m.diagnostics(0.0, y)["velocity"]
        out[model] = U
        if m.tension_field is not None:
            g = ev.geometry
            r = g.points - g.centroid
            cos_t = r[:, 2] / np.linalg.norm(r, axis=1)
            field = m.tension_field.tension(g, ev.traction.sigma, m.g0)
            slope, mean = np.polyfit(cos_t, field, 1)
            out["surface"] = float(np.max(np.linalg.norm(ev.velocity - [0, 0, -U], axis=1)) / U)
            out["slope"] = slope / (-m.g0 / 3.0)
            out["fit_rms"] = float(np.std(field - (mean + slope * cos_t)) / (m.g0 / 3.0))
            out["iterations"] = m.tension_field.last["iterations"]
    return out


def held_sphere(level: int, height: float) -> tuple:
    from vesiclekit.tri.incompressible import held_sphere_drag
    from vesiclekit.tri.solver import drop_drag
    s = Scene.from_dict({"name": "held", "vesicle": {"g0": 21.0}, "start": {"height": height},
                         "tension": {"model": "incompressible"}})
    m = TriModel(s, resolution=level)
    g = m.geometry(m.initial_state())
    return (held_sphere_drag(g, m.mobile_velocity) / exact.brenner_drag(height),
            drop_drag(g.mesh, g, m.solver) / exact.bart_drag(height))


def validate(levels) -> None:
    print(f"{'lev':>3} {'U_inc':>8} {'U_mobile':>8} {'surface':>8} {'slope':>7} {'fit_rms':>8} "
          f"{'iters':>5}   (Stokes {4 / 9:.5f}, HR {exact.hadamard_rybczynski():.5f})")
    for level in levels:
        r = free_sphere(level)
        print(f"{level:>3} {r['incompressible']:>8.5f} {r['evans-rawicz']:>8.5f} "
              f"{r['surface']:>8.4f} {r['slope']:>7.4f} {r['fit_rms']:>8.4f} "
              f"{r['iterations']:>5}", flush=True)
    for level in levels:
        if level > 3:
            continue
        for height in (2.0, 3.0):
            held, drop = held_sphere(level, height)
            print(f"level {level} h = {height:g}: held sphere / Brenner = {held:.5f}, "
                  f"held drop / Bart = {drop:.5f}", flush=True)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--levels", type=int, nargs="+", default=[2, 3])
    p.add_argument("--t-end", type=float, default=0.5)
    p.add_argument("--height", type=float, default=None,
                   help="start height (R0); default 3 for paper-uncharged, else the preset's")
    p.add_argument("--scene", default="paper-uncharged")
    p.add_argument("--variants", nargs="+", default=["local+warm", "cells+warm"],
                   choices=list(VARIANTS), help="the field solves to compare")
    p.add_argument("--first", action="store_true",
                   help="the iterations of the first field solve with each preconditioner")
    p.add_argument("--graded", action="store_true",
                   help="with --first: the scene's default (graded) mesh too")
    p.add_argument("--validate", action="store_true", help="the rigid-sphere figures instead")
    a = p.parse_args(argv)
    if a.validate:
        validate(a.levels)
        return
    if a.height is None and a.scene == "paper-uncharged":
        a.height = 3.0
    if a.first:
        print(f"{'mesh':>8} {'nodes':>6} {'it cells':>8} {'it local':>8} {'cpu cells':>9} "
              f"{'cpu local':>9}")
        for level in a.levels + ([None] if a.graded else []):
            r = first_solve(level, a.height, a.scene)
            print(f"{'default' if level is None else level:>8} {r['nodes']:>6} "
                  f"{r['cells'][0]:>8} {r['local'][0]:>8} {r['cells'][1]:>9.2f} "
                  f"{r['local'][1]:>9.2f}", flush=True)
        return
    for model in ("evans-rawicz", "incompressible"):   # compile the kernels of both paths
        m = TriModel(scene(model, a.height, a.scene), resolution=2)
        m.rhs(0.0, m.initial_state())
    print(f"{'model':>15} {'lev':>3} {'steps':>5} {'evals':>5} {'cpu_s':>8} {'cpu/step':>9} "
          f"{'it/eval':>7} {'mob/eval':>8} {'z_c':>8} {'velocity':>9}")
    for level in a.levels:
        rows = [run("evans-rawicz", level, a.t_end, a.height, a.scene)] + \
            [run("incompressible", level, a.t_end, a.height, a.scene, v) for v in a.variants]
        for r in rows:
            print(f"{r['model']:>15} {r['level']:>3} {r['steps']:>5} {r['evaluations']:>5} "
                  f"{r['cpu_s']:>8.2f} {r['cpu_per_step']:>9.3f} "
                  f"{r['iterations_per_eval']:>7.1f} {r['mobilities_per_eval']:>8.1f} "
                  f"{r['height']:>8.4f} {r['velocity']:>9.4f}  "
                  f"{r['status']}{'' if r['ok'] else ' (not ok)'}")
        mob = rows[0]
        for inc in rows[1:]:
            print(f"level {level}: CPU per step {inc['model']}/mobile = "
                  f"{inc['cpu_per_step'] / mob['cpu_per_step']:.2f}, per evaluation = "
                  f"{inc['cpu_per_eval'] / mob['cpu_per_eval']:.2f}", flush=True)


if __name__ == "__main__":
    main()
