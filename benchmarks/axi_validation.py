"""Axisymmetric solver: error against Brenner / Bart versus run time and resolution.

Run:  python benchmarks/axi_validation.py [--quick]

Prints one row per (case, h/a, nodes): the value, its relative error against the
exact series of vesiclekit.exact, and the run time of one solve (best of 3, after
compilation).  For comparison (book/reference.md, "Other codes, as data points"):
Pozrikidis' BEMLIB prtcl_ax reaches 1e-4 with 64 circular-arc elements in ~5 s
(Octave), its compiled version 5e-4 to 7e-4 with 64 straight elements in 0.1 s.
"""
from __future__ import annotations

import sys
import time

from vesiclekit import exact
from vesiclekit.axi.validation import DEFAULT_RESOLUTION, compute


def best_time(fn, repeat=3):
    best, value = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - t0)
    return value, best


def main(quick: bool = False):
    heights = (1.1, 1.5, 2.0, 10.0)
    nodes = (17, 25, 33, 48, 65) if not quick else (17, 33, 48)
    compute("brenner", 2.0, 1.0, 17)  # compile / load the kernels once
    print(f"default resolution: {DEFAULT_RESOLUTION} nodes")
    print(f"{'case':8s} {'h/a':>5s} {'nodes':>5s} {'value':>18s} {'rel_error':>10s} {'time_s':>8s}")
    for case in ("brenner", "drop"):
        for h in heights:
            ref = exact.brenner_drag(h) if case == "brenner" else exact.bart_drag(h, 1.0)
            for N in nodes:
                v, t = best_time(lambda: compute(case, h, 1.0, N))
                print(f"{case:8s} {h:5.2f} {N:5d} {v:18.12f} {abs(v / ref - 1):10.2e} {t:8.4f}")
    v, t = best_time(lambda: compute("hr", None, 1.0, DEFAULT_RESOLUTION))
    print(f"{'hr':8s} {'-':>5s} {DEFAULT_RESOLUTION:5d} {v:18.12f} {abs(v / (8 / 15) - 1):10.2e} {t:8.4f}")
    # viscosity contrast (second-kind equation with the double layer)
    print("\ndrop with viscosity ratio 3 (double layer, Blake image stresslet)")
    for h in heights:
        ref = exact.bart_drag(h, 3.0)
        for N in (33, DEFAULT_RESOLUTION):
            v, t = best_time(lambda: compute("drop", h, 3.0, N), repeat=1 if quick else 2)
            print(f"{'drop L=3':8s} {h:5.2f} {N:5d} {v:18.12f} {abs(v / ref - 1):10.2e} {t:8.4f}")
    # one right-hand side of the dynamics (what the time stepper pays per stage)
    import numpy as np
    from vesiclekit.scene import Scene
    from vesiclekit.axi.model import AxiModel, DEFAULT_RESOLUTION as NM
    print("\nAxiModel.rhs, paper-charged (CPU time per call, best of 5)")
    for hgt in (7.0, 1.3):
        m = AxiModel(Scene.preset("paper-charged").replace(start_height=hgt))
        y = m.initial_state()
        m.rhs(0.0, y)
        best = float("inf")
        for _ in range(5):
            m._cache = None
            t0 = time.process_time()
            m.rhs(0.0, y)
            best = min(best, time.process_time() - t0)
        print(f"  centre height {hgt:4.1f}, {NM} nodes: {best * 1e3:6.2f} ms")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
