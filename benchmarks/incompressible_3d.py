"""Cost per step of the incompressible membrane against the mobile one, 3D, in one run.

Usage::

    python benchmarks/incompressible_3d.py              # levels 2 and 3, t_end 0.5
    python benchmarks/incompressible_3d.py --levels 2 --t-end 1.0
    python benchmarks/incompressible_3d.py --scene paper-charged --levels 2 --t-end 60

For each level the same scene (by default the paper's uncharged vesicle from height 3 R0,
lambda = 1; ``--scene`` another preset from its own start)
runs with ``[tension] model = "evans-rawicz"`` (mobile) and ``"incompressible"`` to the
same physical end time with the default stiff integrator.  Printed per run: steps, rhs
evaluations, CPU seconds, CPU per step, mobility applications per evaluation (the
incompressible membrane's Schur system costs one per GMRES iteration) and the final
centroid height and velocity; then the ratio of the CPU per step and per evaluation,
incompressible over mobile.  A warm-up evaluation at level 2 compiles the kernels first,
so that no run pays for the compilation.  CPU time, not wall time: the ratios are
meaningful on a shared machine, the absolute seconds less so.
"""
from __future__ import annotations

import argparse
import time

from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Scene
from vesiclekit.tri.model import TriModel


def scene(model: str, height: float | None, preset: str = "paper-uncharged") -> Scene:
    d = Scene.preset(preset).to_dict()
    d["tension"]["model"] = model
    if height is not None:
        d["start"]["height"] = height
    return Scene.from_dict(d)


def run(model: str, level: int, t_end: float, height: float | None, preset: str) -> dict:
    s = scene(model, height, preset)
    m = TriModel(s, resolution=level)
    cpu = time.process_time()
    summary, _ = simulate(s, "3d", resolution=level, t_end=t_end, model=m)
    cpu = time.process_time() - cpu
    field = m.tension_field
    return {"model": model, "level": level, "steps": summary["steps"],
            "evaluations": m.n_evaluations, "cpu_s": cpu,
            "cpu_per_step": cpu / max(summary["steps"], 1),
            "cpu_per_eval": cpu / max(m.n_evaluations, 1),
            "mobilities_per_eval": 1.0 if field is None else
            field.n_mobilities / max(m.n_evaluations, 1),
            "height": summary["centroid_height"], "velocity": summary["velocity"],
            "ok": summary["ok"], "status": summary["status"]}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--levels", type=int, nargs="+", default=[2, 3])
    p.add_argument("--t-end", type=float, default=0.5)
    p.add_argument("--height", type=float, default=None,
                   help="start height (R0); default 3 for paper-uncharged, else the preset's")
    p.add_argument("--scene", default="paper-uncharged")
    a = p.parse_args(argv)
    if a.height is None and a.scene == "paper-uncharged":
        a.height = 3.0
    for model in ("evans-rawicz", "incompressible"):   # compile the kernels of both paths
        m = TriModel(scene(model, a.height, a.scene), resolution=2)
        m.rhs(0.0, m.initial_state())
    print(f"{'model':>15} {'lev':>3} {'steps':>5} {'evals':>5} {'cpu_s':>8} {'cpu/step':>9} "
          f"{'mob/eval':>8} {'z_c':>8} {'velocity':>9}")
    for level in a.levels:
        rows = [run(model, level, a.t_end, a.height, a.scene)
                for model in ("evans-rawicz", "incompressible")]
        for r in rows:
            print(f"{r['model']:>15} {r['level']:>3} {r['steps']:>5} {r['evaluations']:>5} "
                  f"{r['cpu_s']:>8.2f} {r['cpu_per_step']:>9.3f} "
                  f"{r['mobilities_per_eval']:>8.1f} {r['height']:>8.4f} "
                  f"{r['velocity']:>9.4f}  {r['status']}{'' if r['ok'] else ' (not ok)'}")
        mob, inc = rows
        print(f"level {level}: CPU per step incompressible/mobile = "
              f"{inc['cpu_per_step'] / mob['cpu_per_step']:.2f}, per evaluation = "
              f"{inc['cpu_per_eval'] / mob['cpu_per_eval']:.2f}", flush=True)


if __name__ == "__main__":
    main()
