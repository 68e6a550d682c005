"""``python -m vesiclekit paper`` (``fit`` is in :mod:`vesiclekit.experiment.cli`)."""
from __future__ import annotations

import json

from vesiclekit.solvers import SOLVERS


def add_parsers(sub) -> None:
    """Register the ``paper`` subcommand on the CLI's subparsers."""
    from . import figures as F
    p = sub.add_parser(
        "paper", help="regenerate the paper's figures, tables and claims",
        description="Regenerate the paper's figures, CSV tables and claims.md: Figs. 5, 7, "
        "8, 9, the measurements, the paper's instruments emulated on the runs (the "
        "light-sheet series and images at g0 = 3, Fig. 5 against its mirror-centroid gap, "
        "the confocal section and its 70% gap reading over Fig. 7, charged against "
        "uncharged strains), the claims and the mobile against the incompressible "
        "membrane, in one queue of runs (each distinct run once, the longest first; "
        "costs.csv gives each run's CPU time). Every point ends by its own status (at "
        "rest, its end time, a molecular film); budgets are counted steps and physical end "
        "times, so the tables do not depend on the machine. --quick: a coarse grid in minutes.")
    p.add_argument("--solver", choices=tuple(SOLVERS), default="axi")
    p.add_argument("--out", default="paper-results", help="folder (default paper-results)")
    p.add_argument("--quick", action="store_true", help="a coarse grid (minutes)")
    p.add_argument("--workers", type=int, default=None, help="local processes (default 2)")
    p.add_argument("--scheduler", default=None, help="Dask scheduler address: run there")
    p.add_argument("--no-resume", action="store_true",
                   help="run every point again (default: reuse finished runs in OUT/sweep)")
    p.add_argument("--only", choices=("fig7", "fig8"), default=None,
                   help="run one figure's sweep alone: fig7 its points of the main sweep; "
                   "fig8 its sweep with no count of steps, continuing any run a budget "
                   "stopped")
    p.add_argument("--max-steps", type=int, default=None,
                   help="budget of accepted steps of each run (default: the figures' own, "
                   f"{F.MAIN_STEPS} for Figs. 5, 7 and 9, {F.FIG8_STEPS_FIRST} for the first "
                   f"pass of Fig. 8, none with --only fig8; --quick {F.MAIN_STEPS_QUICK} and "
                   f"{F.FIG8_STEPS_QUICK})")
    p.add_argument("--wall-s", type=float, default=None,
                   help="wall-clock safety net of each run in seconds (default "
                   f"{F.SAFETY_NET_S:g}, {F.FIG8_SAFETY_NET_S:g} with --only fig8): a run it "
                   "stops is marked, never a result")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print the claims as JSON")
    p.set_defaults(func=cmd_paper)


def cmd_paper(args) -> int:
    from .run import run_paper
    res = run_paper(args.out, solver=args.solver, quick=args.quick, workers=args.workers,
                    scheduler=args.scheduler, progress=not (args.quiet or args.json),
                    resume=not args.no_resume, only=args.only, wall_s=args.wall_s,
                    max_steps=args.max_steps)
    if args.json:
        print(json.dumps({"out": res["out"], "wall_s": res["wall_s"], "counts": res["counts"],
                          "claims": [{"name": c.name, "verdict": c.verdict, "ours": c.ours,
                                      "condition": c.condition} for c in res["claims"]]}))
    else:
        print(f"{res['out']}: " + " ".join(res["files"]))
        for c in res["claims"]:
            print(f"  {c.verdict:13s} {c.name}: {c.ours}")
        print(f"{len(res['rows'])} runs ("
              + ", ".join(f"{n} {s}" for s, n in sorted(res["counts"].items()))
              + f") in {res['wall_s']:.0f} s")
    return 0
