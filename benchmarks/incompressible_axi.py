"""The incompressible membrane in the axisymmetric model: settling speeds against the
rigid sphere's exact ones, and its cost against the mobile (uniform-tension) membrane.

Run:  python benchmarks/incompressible_axi.py [--quick]

1. Free space: the settling speed of the incompressible sphere over Stokes' (and the
   mobile one over Hadamard-Rybczynski's), lambda = 1 and 4, from one evaluation of the
   model at its starting sphere.
2. Near the wall: a sphere held spherical (vesiclekit.axi.incompressible.
   held_sphere_settling) against Brenner's series, and the sedimenting vesicle of
   g0 = 0.05 (nearly rigid in shape) along its approach, against Brenner (incompressible)
   and Bart (mobile).
3. Cost: CPU seconds of one evaluation (the right-hand side, best of 5) and of one
   Jacobian, both models, interleaved in one process at 25, 49 and 97 nodes; and the
   counts and CPU time of one run of each (paper-charged from h = 3 to t = 5, 49 nodes).
   The ratios are what to read: the machine may be shared.
4. (not with --quick) paper-charged's whole approach with both membranes: velocity
   against height and the relative difference, and the equilibrium gap of each.
"""
from __future__ import annotations

import dataclasses
import sys
import time
import warnings

import numpy as np

from vesiclekit import exact
from vesiclekit.axi.incompressible import held_sphere_settling
from vesiclekit.axi.model import AxiModel
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.physics.tension import IncompressibleMembrane
from vesiclekit.scene import Scene


def scene(model, g0=21.0, height=3.0, lam=1.0, wall=True):
    s = Scene.from_dict({"name": "bench", "vesicle": {"g0": g0}, "start": {"height": height},
                         "tension": {"model": model}})
    return s.replace(viscosity_ratio=lam, wall=wall)


def incompressible(s):
    return s.replace(tension=IncompressibleMembrane(**dataclasses.asdict(s.tension)))


def stokes_speed(lam):
    return 2.0 / 9.0 * (1.0 + lam)


def free_space():
    print("1. free space: settling speed (R0/t0) of the starting sphere, 25 nodes")
    print(f"{'lambda':>6s} {'incompressible':>15s} {'/Stokes-1':>10s} {'mobile':>10s} "
          f"{'/HR-1':>10s} {'mobile/inc':>10s}")
    for lam in (1.0, 4.0):
        U = {}
        for model in ("incompressible", "evans-rawicz"):
            m = AxiModel(scene(model, lam=lam, wall=False), resolution=25)
            U[model] = -m.centroid_velocity(m.evaluate(m.initial_state()))
        ui, um = U["incompressible"], U["evans-rawicz"]
        print(f"{lam:6.1f} {ui:15.10f} {ui / stokes_speed(lam) - 1:10.1e} {um:10.7f} "
              f"{um / exact.hadamard_rybczynski(lam) - 1:10.1e} {um / ui:10.6f}")


def held_sphere(quick):
    print("\n2a. held sphere near the wall vs Brenner: |U/U_Brenner - 1|")
    nodes = (25, 49) if quick else (17, 25, 33, 49, 65)
    print(f"{'h/a':>5s} {'U_Brenner':>10s} " + " ".join(f"{'N=' + str(N):>9s}" for N in nodes))
    for h in (1.1, 1.25, 1.5, 2.0, 3.0, 5.0):
        ref = stokes_speed(1.0) / exact.brenner_drag(h)
        errs = [abs(-held_sphere_settling(h, N)[0] / ref - 1.0) for N in nodes]
        print(f"{h:5.2f} {ref:10.6f} " + " ".join(f"{e:9.1e}" for e in errs))


def sedimentation():
    print("\n2b. sedimenting vesicle, g0 = 0.05, 25 nodes, from h = 3.2 (recorded states "
          "nearest each height)")
    print(f"{'h/a':>5s} {'U_inc':>9s} {'/Brenner-1':>10s} {'U_mob':>9s} {'/Bart-1':>9s} "
          f"{'mob/inc':>8s}")
    runs = {}
    for model in ("incompressible", "evans-rawicz"):
        _, tr = simulate(scene(model, g0=0.05, height=3.2), "axi", resolution=25, t_end=7.5)
        runs[model] = (tr.centroid_height, -tr.velocity, tr.t)
    for h in (3.0, 2.5, 2.0, 1.75, 1.6):
        row = []
        for model in ("incompressible", "evans-rawicz"):
            hh, v, t = runs[model]
            k = int(np.argmin(np.abs(hh - h) + 10.0 * (t < 0.5)))
            ref = (stokes_speed(1.0) / exact.brenner_drag(hh[k]) if model == "incompressible"
                   else exact.bart_settling_velocity(hh[k], 1.0))
            row += [v[k], v[k] / ref - 1.0, hh[k]]
        print(f"{row[2]:5.2f} {row[0]:9.5f} {row[1]:10.1e} {row[3]:9.5f} {row[4]:9.1e} "
              f"{row[3] / row[0]:8.4f}")


def cpu(fn, repeat):
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def cost(quick):
    print("\n3a. CPU s per evaluation and per Jacobian (best of 5), paper-charged at h = 1.4")
    print(f"{'N':>4s} {'rhs_mob':>9s} {'rhs_inc':>9s} {'ratio':>6s} {'jac_mob':>8s} "
          f"{'jac_inc':>8s} {'ratio':>6s}")
    base = Scene.preset("paper-charged").replace(start_height=1.4)
    for N in ((25, 49) if quick else (25, 49, 97)):
        models = {k: AxiModel(s, resolution=N) for k, s in
                  (("mob", base), ("inc", incompressible(base)))}
        y = models["mob"].initial_state()
        t = {}
        for what in ("rhs", "jac"):
            for k, m in models.items():
                def call(m=m, what=what):
                    m._cache = None          # a fresh evaluation each time
                    m.rhs(0.0, y) if what == "rhs" else m.jacobian(0.0, y)
                call()
                t[what, k] = cpu(call, 5 if what == "rhs" else 2)
        print(f"{N:4d} {t['rhs', 'mob']:9.4f} {t['rhs', 'inc']:9.4f} "
              f"{t['rhs', 'inc'] / t['rhs', 'mob']:6.2f} {t['jac', 'mob']:8.3f} "
              f"{t['jac', 'inc']:8.3f} {t['jac', 'inc'] / t['jac', 'mob']:6.2f}")
    print("\n3b. one run each: paper-charged from h = 3 to t = 5, 49 nodes")
    print(f"{'model':>15s} {'steps':>6s} {'nfev':>6s} {'njev':>5s} {'cpu_s':>7s} "
          f"{'cpu/step':>9s} {'h_final':>8s}")
    per_step = {}
    s3 = base.replace(start_height=3.0)
    for name, s in (("mobile", s3), ("incompressible", incompressible(s3))):
        t0 = time.process_time()
        summ, _ = simulate(s, "axi", resolution=49, t_end=5.0)
        c = time.process_time() - t0
        per_step[name] = c / summ["steps"]
        print(f"{name:>15s} {summ['steps']:6d} {summ['nfev']:6d} {summ['njev']:5d} {c:7.2f} "
              f"{per_step[name]:9.4f} {summ['centroid_height']:8.4f}")
    print(f"cpu per step, incompressible / mobile: "
          f"{per_step['incompressible'] / per_step['mobile']:.2f}")


def paper_approach():
    print("\n4. paper-charged from h = 7 to rest (49 nodes): velocity against height, "
          "mobile and incompressible")
    sc = Scene.preset("paper-charged")
    runs = {}
    for name, s in (("mobile", sc), ("incompressible", incompressible(sc))):
        summ, tr = simulate(s, "axi")
        runs[name] = tr
        print(f"{name:>15s}: {summ['status']} at gap {summ['gap']:.8f} R0, t = "
              f"{summ['t_final']:.2f} t0, {summ['steps']} steps")
    print(f"{'h/a':>5s} {'v_mobile':>9s} {'v_inc':>9s} {'mob/inc-1':>9s}")
    for h in (6.0, 5.0, 4.0, 3.0, 2.0, 1.5, 1.3):
        v = [np.interp(h, runs[k].centroid_height[::-1], runs[k].velocity[::-1])
             for k in ("mobile", "incompressible")]
        print(f"{h:5.2f} {-v[0]:9.5f} {-v[1]:9.5f} {v[0] / v[1] - 1:9.4f}")


def main(quick: bool = False):
    warnings.simplefilter("ignore")
    free_space()
    held_sphere(quick)
    sedimentation()
    cost(quick)
    if not quick:
        paper_approach()


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
