"""Where the 3D drop's settling-speed error comes from: free space against the wall image.

Usage::

    python benchmarks/tri_drop_errors.py                 # levels 2-4, h = 1.5, 2, 3, 5 (~5 min)
    python benchmarks/tri_drop_errors.py --levels 2 3    # faster

For a sphere held spherical (a drop of viscosity ratio 1 whose normal traction is
solved for so that the shape is kept, :func:`vesiclekit.tri.solver.drop_drag`) at
centre height h it prints the relative error of the drag, which is minus the relative
error of the settling speed, against Bart's closed form
(:func:`vesiclekit.exact.bart_drag`), and, in free space, against
Hadamard-Rybczynski (5/6).  The wall column is split by recomputing the image part of
the normal traction's single layer with the upsampled curved-patch quadrature of
:func:`vesiclekit.tri.kernels.blake_image_near_correction` (the solver applies it to
the tangential traction only):

* ``free``: no wall, against 5/6: the free-space quadrature error;
* ``wall``: the solver as the model uses it, against Bart;
* ``img-up(r, a)``: the same with the image part of the normal traction upsampled on
  the triangles within ``r`` sizes of each image point, ``m = a L/d`` sub-divisions.

``wall - free`` is what the wall adds; ``wall - img-up`` is the image quadrature's
share of it.  No time stepping: fixed shapes.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from vesiclekit.exact import bart_drag, hadamard_rybczynski_drag
from vesiclekit.tri import kernels as K
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import icosphere
from vesiclekit.tri.solver import TriStokes, drop_drag


class ImageUpsampled(TriStokes):
    """TriStokes whose image part of the normal traction is also upsampled near the wall."""

    def __init__(self, reach=3.0, alpha=4.0, m_max=24, **kw):
        super().__init__(wall=True, reach=reach, alpha=alpha, m_max=m_max, **kw)

    def single_layer(self, s, q, t=None):
        u = super().single_layer(s, q, t)
        q = np.ascontiguousarray(q, dtype=float)
        qref = np.ascontiguousarray(q[K.nearest_to_image(s.points)])
        zero = np.zeros((s.points.shape[0], 3))
        u += K.blake_image_near_correction(s.points, s.faces, s.face_size, s.normals, q, qref,
                                           zero, self.reach, self.alpha, self.m_max)
        return u


def sphere(level, height):
    m = icosphere(level)
    m = m.with_vertices(m.vertices + np.array([0.0, 0.0, height]))
    return m, surface_geometry(m, "jet-cotan")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--levels", type=int, nargs="+", default=[2, 3, 4])
    p.add_argument("--heights", type=float, nargs="+", default=[1.5, 2.0, 3.0, 5.0])
    p.add_argument("--upsample", default="3:4,8:8",
                   help="reach:alpha pairs for the upsampled image columns")
    a = p.parse_args(argv)
    ups = [tuple(float(v) for v in pair.split(":")) for pair in a.upsample.split(",") if pair]
    hr = hadamard_rybczynski_drag(1.0)
    head = f"{'level':>5s} {'h':>5s} {'free':>9s} {'wall':>9s}" + "".join(
        f" {f'img-up({r:g},{al:g})':>14s}" for r, al in ups) + f" {'s':>6s}"
    print("relative drag error F/F_exact - 1 (= -(U/U_exact - 1) to first order)")
    print(head)
    print("-" * len(head))
    for level in a.levels:
        m, g = sphere(level, 10.0)
        free = drop_drag(m, g, TriStokes(wall=False)) / hr - 1.0
        for h in a.heights:
            t0 = time.perf_counter()
            m, g = sphere(level, h)
            exact = bart_drag(h, 1.0)
            wall = drop_drag(m, g, TriStokes(wall=True)) / exact - 1.0
            cols = [drop_drag(m, g, ImageUpsampled(reach=r, alpha=al, m_max=64)) / exact - 1.0
                    for r, al in ups]
            print(f"{level:5d} {h:5.2f} {free:+9.2e} {wall:+9.2e}"
                  + "".join(f" {c:+14.2e}" for c in cols)
                  + f" {time.perf_counter() - t0:6.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
