"""Error against run time against icosphere level for the 3D solver's validation cases.

    python benchmarks/tri_validation.py [--levels 2 3 4] [--heights 2 1.5 1.1]

Each row is ``vesiclekit.validation.validate(case, "3d", ...)`` (fastest of two runs, so
that loading compiled kernels is not counted): value, exact value, relative error,
run time.
"""
from __future__ import annotations

import argparse

from vesiclekit.validation import validate


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, nargs="+", default=[2, 3, 4])
    ap.add_argument("--heights", type=float, nargs="+", default=[2.0, 1.5, 1.1])
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    cases = [("hr", None)] + [(c, h) for c in ("brenner", "drop") for h in args.heights]
    print(f"{'case':8s} {'h/a':>5s} {'level':>5s} {'nodes':>6s} {'value':>12s} {'exact':>12s} "
          f"{'rel.err':>9s} {'time s':>8s}")
    for case, h in cases:
        for level in args.levels:
            r = validate(case, "3d", height=h, viscosity_ratio=1.0, resolution=level,
                         repeat=args.repeat)
            nodes = 10 * 4 ** level + 2
            hs = "-" if h is None else f"{h:g}"
            print(f"{case:8s} {hs:>5s} {level:5d} {nodes:6d} {r['value']:12.6f} "
                  f"{r['reference']:12.6f} {r['rel_error']:9.2e} {r['runtime_s']:8.3f}",
                  flush=True)


if __name__ == "__main__":
    main()
