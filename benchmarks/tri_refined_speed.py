"""Cost of one refined 3D evaluation and of one stiff step, on ``paper-screened``'s graded
start mesh, against another git revision measured in the same session.

Usage::

    python benchmarks/tri_refined_speed.py                      # this tree only
    python benchmarks/tri_refined_speed.py --baseline HEAD~3    # and ratios against HEAD~3
    python benchmarks/tri_refined_speed.py --repeat 7 --gap 0.05

The model is what ``python -m vesiclekit run paper-screened --solver 3d`` builds (the
graded mesh of 1672 nodes), its start state lowered to ``--gap`` above the wall.  Every
row is warm (compiled and run once first) and is the median of ``--repeat`` calls, in CPU
seconds of the process (all threads; the machine is shared, so CPU time is the steadier
figure) and in wall seconds:

* ``rhs``: one right-hand side (geometry, traction, single layer, stabilisation), at
  two nearby states in turn;
* ``jacobian``: the frozen-mobility Jacobian (``model.jacobian``);
* ``lu``: the shifted system's factorisation and one solve (``J.shifted_solver``);
* ``step``: one ros34s trial step with its Jacobian and factorisation held (4 rhs,
  4 solves);
* ``step + J + LU``: a step that forms its Jacobian and factorisation first;
* with ``--steps N``, ``run / step``: the CPU and wall seconds per step of the first
  ``N`` steps of a run from a centroid height of 1.1 (gap 0.1), measured once, with the
  run loop's diagnostics, checks and node moves, and its counts of rhs, Jacobians and
  factorisations.

With ``--baseline REV`` the files of ``vesiclekit/`` at ``REV`` are exported to a
temporary directory (``git archive``, the repository itself is not touched; removed
afterwards, so the baseline is compiled again on every run) and the same measurements run
there in a child process, before this tree's, and the table gives the ratios
baseline / this tree (> 1: this tree is faster).

Measured on a shared 2-core machine against the revision before the subtraction constant
became a kernel argument and the kernels were vectorised (``--baseline 1042c24 --steps 20``):
rhs 0.045 against 0.107 CPU s (2.4x), Jacobian 1.29 against 2.47 (1.9x), LU 0.33 (the
same), step 0.25 against 0.51 (2.1x), a step with its Jacobian and LU 1.8 against 3.5
(1.9x), and the first 20 steps of a run 0.44 against 0.79 CPU s per step (1.8x; the same
88 rhs, 1 Jacobian and 6 factorisations).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ROWS = ("rhs", "jacobian", "lu", "step", "step + J + LU")


def _timed(fn, repeat):
    """Median CPU and wall seconds of ``repeat`` calls of ``fn`` (after one warm call)."""
    fn()
    cpu, wall = [], []
    for _ in range(repeat):
        c0, w0 = time.process_time(), time.perf_counter()
        fn()
        cpu.append(time.process_time() - c0)
        wall.append(time.perf_counter() - w0)
    return float(np.median(cpu)), float(np.median(wall))


def run_steps(scene_name: str, steps: int) -> dict:
    """CPU and wall seconds per step of the first ``steps`` steps of a run from h = 1.1."""
    from dataclasses import replace

    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.scene import Scene
    from vesiclekit.tri.model import TriModel

    scene = Scene.preset(scene_name)
    scene = replace(scene, start_height=1.1,
                    numerics=replace(scene.numerics, max_steps=steps))
    model = TriModel(scene)
    model.rhs(0.0, model.initial_state())          # compiled
    c0, w0 = time.process_time(), time.perf_counter()
    summary, _ = simulate(scene, "3d", model=model)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    n = max(int(summary["steps"]), 1)
    return {"run / step": (cpu / n, wall / n),
            "counts": {k: summary.get(k) for k in ("steps", "nfev", "njev", "nlu")}}


def measure(repeat: int, gap: float, scene_name: str) -> dict:
    """The table of this process's ``vesiclekit``: {row: (cpu_s, wall_s)}, and the mesh."""
    from vesiclekit.dynamics.integrators import make_integrator
    from vesiclekit.scene import Scene
    from vesiclekit.tri.model import TriModel

    model = TriModel(Scene.preset(scene_name))
    x = model.initial_state().reshape(-1, 3).copy()
    x[:, 2] += gap - x[:, 2].min()
    y = x.ravel()
    dt = 1e-2

    # two nearby states, taken in turn: the stabilisation's CG starts from the previous
    # call's solution, as between the stages of a run (one state again and again would
    # hand it its answer)
    r = model.rhs(0.0, y)
    states = [y, y + 1e-3 * r]
    turn = [0]

    def rhs():
        model._cache = None
        turn[0] ^= 1
        return model.rhs(0.0, states[turn[0]])

    def jacobian():
        model._cache = None
        return model.jacobian(0.0, y)

    J = jacobian()

    def lu():
        return J.shifted_solver(0.435 * dt)(r)

    integ = make_integrator("ros34s", rtol=1e-4, atol=1e-6, model=model)
    integ.attempt(model.rhs, 0.0, y, dt)         # forms J and W once

    def step():
        model._cache = None
        turn[0] ^= 1
        return integ.attempt(model.rhs, 0.0, states[turn[0]], dt)

    def fresh_step():
        integ._refresh = True
        return step()

    out = {"nodes": int(model.mesh0.n_vertices), "refined": model.refinement is not None}
    for name, fn in zip(ROWS, (rhs, jacobian, lu, step, fresh_step)):
        out[name] = _timed(fn, repeat)
    return out


def _child(src: Path, args) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--json", "--repeat",
           str(args.repeat), "--gap", str(args.gap), "--scene", args.scene,
           "--steps", str(args.steps)]
    res = subprocess.run(cmd, env=env, cwd=str(src), capture_output=True, text=True)
    if res.returncode != 0:
        sys.exit(f"the measurement under {src} failed:\n{res.stderr[-2000:]}")
    return json.loads(res.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--gap", type=float, default=0.1, help="gap of the lowered start state")
    ap.add_argument("--scene", default="paper-screened")
    ap.add_argument("--steps", type=int, default=0,
                    help="also time the first STEPS steps of a run from h = 1.1")
    ap.add_argument("--baseline", default=None, help="git revision to compare with")
    ap.add_argument("--json", action="store_true", help="print this tree's table as JSON")
    args = ap.parse_args()
    if args.json:
        out = measure(args.repeat, args.gap, args.scene)
        if args.steps > 0:
            out.update(run_steps(args.scene, args.steps))
        print(json.dumps(out))
        return
    base = None
    if args.baseline is not None:
        tmp = Path(tempfile.mkdtemp(prefix="vesiclekit-baseline-"))
        try:
            archive = subprocess.run(["git", "-C", str(ROOT), "archive", args.baseline,
                                      "vesiclekit"], capture_output=True, check=True).stdout
            subprocess.run(["tar", "-x", "-C", str(tmp)], input=archive, check=True)
            base = _child(tmp, args)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    ours = _child(ROOT, args)
    print(f"{args.scene}, graded start mesh: {ours['nodes']} nodes, gap {args.gap:g}; "
          f"median of {args.repeat}, CPU s (all threads) / wall s")
    head = f"{'':16s} {'this tree':>18s}"
    if base is not None:
        head += f" {args.baseline:>18s} {'ratio cpu':>10s} {'ratio wall':>10s}"
    print(head)
    for name in ROWS + (("run / step",) if args.steps > 0 else ()):
        c, w = ours[name]
        line = f"{name:16s} {c:8.3f} / {w:7.3f}"
        if base is not None:
            cb, wb = base[name]
            line += f" {cb:8.3f} / {wb:7.3f} {cb / c:10.2f} {wb / w:10.2f}"
        print(line)
    if args.steps > 0:
        print(f"run counts, this tree: {ours['counts']}"
              + ("" if base is None else f"; {args.baseline}: {base['counts']}"))


if __name__ == "__main__":
    main()
