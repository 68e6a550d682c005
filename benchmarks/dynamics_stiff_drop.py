"""The stiff-drop scene against Bart's lambda = 1 drop: settling velocity along the run.

Usage::

    python benchmarks/dynamics_stiff_drop.py [--resolution N] [--integrator ros34]

Runs ``stiff-drop`` (g0 = 0.05: the vesicle stays spherical to ~1e-6) with the
axisymmetric model from h = 6 until the centre passes h = 1.45 and prints, at
the accepted steps, the centroid velocity against Bart's closed form
(``vesiclekit.exact.bart_settling_velocity``), and the largest deviation for
h in [1.5, 5] (issue 3's target: 0.5 %).
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np

from vesiclekit.dynamics.simulate import simulate
from vesiclekit.exact import bart_settling_velocity
from vesiclekit.scene import Scene


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--resolution", type=int, default=None)
    p.add_argument("--integrator", default="auto")
    p.add_argument("--t-end", type=float, default=12.6, help="t0; h = 1.45 is near 12.5")
    a = p.parse_args(argv)
    scene = Scene.preset("stiff-drop")
    scene = replace(scene, numerics=replace(scene.numerics, integrator=a.integrator))
    s, tr = simulate(scene, "axi", resolution=a.resolution, t_end=a.t_end)
    h, u = tr.centroid_height, -tr.velocity
    ub = np.array([bart_settling_velocity(x, 1.0) for x in h])
    rel = (u - ub) / ub
    print(f"stiff-drop, axi, resolution {s['resolution']}, {s['integrator']}: {s['steps']} steps, "
          f"{s['cpu_s']:.2f} cpu-s, status {s['status']}, max area strain "
          f"{np.max(np.abs(tr.area_strain)):.1e}")
    print(f"{'t':>8s} {'h':>8s} {'U':>10s} {'U_Bart':>10s} {'rel_err':>10s}")
    for i in range(0, len(tr), max(1, len(tr) // 20)):
        print(f"{tr.t[i]:8.3f} {h[i]:8.4f} {u[i]:10.6f} {ub[i]:10.6f} {rel[i]:+10.2e}")
    sel = (h >= 1.5) & (h <= 5.0)
    print(f"max |U/U_Bart - 1| for h in [1.5, 5]: {np.max(np.abs(rel[sel])):.2e} "
          f"({int(sel.sum())} accepted steps)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
