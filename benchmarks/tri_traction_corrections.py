"""The 3D model with and without the traction corrections of vesiclekit.tri.traction_corrections.

Usage::

    python benchmarks/tri_traction_corrections.py drop   [--levels 2 3] [--corrections ...]
    python benchmarks/tri_traction_corrections.py charged [--levels 2 3 4]

``drop``: ``stiff-drop`` (g0 = 0.05, uncharged) to t = 13.5, the largest deviation of
the centroid velocity from Bart's lambda = 1 drop for h in [1.5, 5], and the largest
|net force of the membrane / weight + 1| (``force_balance`` + 1: the spurious net
force of the elastic tractions).

``charged``: ``paper-charged`` to equilibrium; the gap against the axisymmetric
model's 0.2437092 (49-node meridian, which 65 and 97 nodes confirm).

Each case runs once with the paper's vertex rule (``corrections = []``) and once with
the corrections (``TriModel(..., corrections=...)``, the scene's ``[solver.3d]
corrections``).  Wall times are upper bounds on a shared machine.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import vesiclekit.tri.model as tri_model
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.exact import bart_settling_velocity
from vesiclekit.scene import Scene
from vesiclekit.tri.traction_corrections import CORRECTIONS

AXI_GAP = 0.2437092


def run(scene_name, level, corrections, t_end=None):
    scene = Scene.preset(scene_name)
    model = tri_model.TriModel(scene, level, corrections=corrections)
    w0, c0 = time.perf_counter(), time.process_time()
    s, tr = simulate(scene, "3d", model=model, t_end=t_end)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    return s, tr, wall, cpu


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("case", choices=("drop", "charged"))
    p.add_argument("--levels", type=int, nargs="+", default=None)
    p.add_argument("--corrections", nargs="+", default=None, choices=CORRECTIONS)
    p.add_argument("--only-corrected", action="store_true")
    a = p.parse_args(argv)
    if a.case == "drop":
        levels = a.levels or [2, 3]
        corr = tuple(a.corrections or ("gravity", "net_force"))
        print(f"{'level':>5s} {'corrections':24s} {'status':9s} {'steps':>5s} {'wall s':>7s} "
              f"{'cpu s':>6s} {'max|U/U_Bart-1|':>16s} {'at h':>5s} {'max|F/W+1|':>10s}")
        for level in levels:
            for c in ((corr,) if a.only_corrected else ((), corr)):
                s, tr, wall, cpu = run("stiff-drop", level, c)
                h, u = tr.centroid_height, -tr.velocity
                sel = (h >= 1.5) & (h <= 5.0)
                ub = np.array([bart_settling_velocity(x, 1.0) for x in h[sel]])
                rel = u[sel] / ub - 1.0
                j = int(np.argmax(np.abs(rel)))
                fb = np.max(np.abs(np.asarray(tr.force_balance) + 1.0))
                print(f"{level:5d} {'+'.join(c) or 'none':24s} {s['status']:9s} {s['steps']:5d} "
                      f"{wall:7.1f} {cpu:6.1f} {rel[j]:+16.2e} {h[sel][j]:5.2f} {fb:10.2e}",
                      flush=True)
    else:
        levels = a.levels or [2, 3, 4]
        corr = tuple(a.corrections or CORRECTIONS)
        print(f"{'level':>5s} {'corrections':24s} {'status':12s} {'steps':>5s} {'wall s':>7s} "
              f"{'cpu s':>6s} {'gap':>10s} {'gap/axi-1':>10s}")
        for level in levels:
            for c in ((corr,) if a.only_corrected else ((), corr)):
                s, tr, wall, cpu = run("paper-charged", level, c)
                gap = s.get("gap") or float("nan")
                print(f"{level:5d} {'+'.join(c) or 'none':24s} {s['status']:12s} "
                      f"{s['steps']:5d} {wall:7.1f} {cpu:6.1f} {gap:10.7f} "
                      f"{gap / AXI_GAP - 1:+10.2e}", flush=True)
                if s["status"] != "equilibrium":
                    print(f"      {s.get('message')}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
