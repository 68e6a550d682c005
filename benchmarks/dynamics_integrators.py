"""Which integrator when: error against run time, measured in one run.

Usage::

    python benchmarks/dynamics_integrators.py            # toy model only (~1 min)
    python benchmarks/dynamics_integrators.py --axi      # + the axisymmetric model
    python benchmarks/dynamics_integrators.py --axi --scene stiff-drop --resolution 64

Part 1, the toy (:class:`vesiclekit.dynamics.models.SettlingToy`): a ring
settling onto a repulsive wall (equilibrium gap ln(A)/kappa known exactly)
whose shape relaxes at rate ``stiffness`` -- the stand-in for bending, whose
explicit stability limit scales like h^3.  For each stiffness and integrator:
status, accepted steps, rhs evaluations, wall time, error of the equilibrium
gap.  Explicit runs are capped at ``--max-steps``.

Part 2 (``--axi``): the same table for a real scene with the axisymmetric
model; the reference gap is a ros34 run at rtol = 1e-8.  ``ros34-fd`` is
ros34 with a finite-difference Jacobian instead of the model's
frozen-mobility one.  Times are CPU seconds of the process (the machine is
shared; wall time is in the summaries).
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace
from types import SimpleNamespace

from vesiclekit.dynamics.integrators import INTEGRATORS, REGISTRY
from vesiclekit.dynamics.models import SettlingToy
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Numerics

#: every adaptive integrator that runs on any rhs (rk21, rk32, rk54, ros2, ros34)
ALL = tuple(n for n in INTEGRATORS if REGISTRY[n].adaptive)


def row(label, integ, s, err):
    print(f"{label:>14s} {integ:>9s} {s['status']:>12s} {s['steps']:>8d} {s['nfev']:>9d} "
          f"{s.get('njev', 0):>5d} {s['cpu_s']:>8.2f} {s['t_final']:>9.4g} {err:>10.2e}",
          flush=True)


def header(title):
    print(f"\n{title}")
    print(f"{'case':>14s} {'integ':>9s} {'status':>12s} {'steps':>8s} {'nfev':>9s} "
          f"{'njev':>5s} {'cpu_s':>8s} {'t_final':>9s} {'gap_err':>10s}")


class _NoJacobian:
    """A model seen without its ``jacobian``: ros34 falls back to finite differences."""

    def __init__(self, model):
        self._model = model

    def __getattr__(self, name):
        if name == "jacobian":
            raise AttributeError(name)
        return getattr(self._model, name)


def toy_part(max_steps):
    header("toy: ring settling onto a repulsive wall (A = 50, kappa = 20), n = 64 nodes, "
           "rtol = 1e-5")
    for stiffness in (1e2, 1e4, 1e6):
        for integ in ALL:
            scene = SimpleNamespace(name="toy", physical=None, numerics=Numerics(
                t_end=200.0, rtol=1e-5, atol=1e-8, equilibrium_velocity=1e-5,
                equilibrium_time=2.0, max_steps=max_steps))
            model = SettlingToy(height=7.0, n=64, repulsion=50.0, kappa=20.0,
                                stiffness=stiffness, perturbation=0.05)
            s, _ = simulate(scene, model=model, integrator=integ)
            row(f"stiff={stiffness:.0e}", integ, s, abs(s["gap"] - model.equilibrium_gap))


def axi_part(scene_name, resolution, integrators, max_steps):
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.scene import Scene
    scene = Scene.preset(scene_name)
    ref_scene = replace(scene, numerics=replace(scene.numerics, rtol=1e-8, atol=1e-10))
    ref, _ = simulate(ref_scene, "axi", resolution=resolution, integrator="ros34")
    print(f"\nreference ({scene_name}, ros34, rtol 1e-8): status {ref['status']}, gap "
          f"{ref['gap']:.10g}, t_final {ref['t_final']:.4g}, {ref['steps']} steps, "
          f"{ref['cpu_s']:.1f} cpu-s", flush=True)
    header(f"axi model, scene {scene_name}, resolution {ref['resolution']}, "
           f"rtol = {scene.numerics.rtol:g} (explicit runs capped at {max_steps} steps)")
    for integ in integrators:
        sc = replace(scene, numerics=replace(scene.numerics, max_steps=max_steps))
        model = make_model("axi", sc, resolution)
        name = integ
        if integ == "ros34-fd":
            model, name = _NoJacobian(model), "ros34"
        s, _ = simulate(sc, model=model, integrator=name, solver="axi")
        err = abs(s["gap"] - ref["gap"]) if s["gap"] is not None else math.nan
        row(scene_name, integ, s, err)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--axi", action="store_true", help="also run the axisymmetric model")
    p.add_argument("--scene", default="paper-charged")
    p.add_argument("--resolution", type=int, default=None)
    p.add_argument("--integrators", default="ros34,ros34-fd,ros2,rk21")
    p.add_argument("--max-steps", type=int, default=100_000)
    p.add_argument("--no-toy", action="store_true")
    a = p.parse_args(argv)
    if not a.no_toy:
        toy_part(a.max_steps)
    if a.axi:
        axi_part(a.scene, a.resolution, a.integrators.split(","), a.max_steps)
    return 0


if __name__ == "__main__":
    sys.exit(main())
