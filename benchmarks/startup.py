"""What a fresh Python pays before and around the first run: imports and first calls.

    python benchmarks/startup.py                    # this checkout
    python benchmarks/startup.py --old /path/old    # and an older checkout, side by side

Every row is measured in fresh interpreters (``python -c`` or ``python -m``), timed from
outside (wall time, and the CPU time of the child from ``os.times``), the median of
``--repeats`` processes; with ``--old`` the two checkouts alternate, process by process,
so that a machine busy with other work slows both alike, and the column ``CPU new/old``
of the fresh-process rows is the median of the ratios of such pairs.  CPU time is the
figure to compare on a shared machine: wall time counts the waits for a core.

Rows
----
``python -c pass``
    the interpreter alone (the floor under every other row).
``import vesiclekit``
    a plain import of the package.
``import + run``
    ``import vesiclekit`` and ``simulate(Scene.preset("paper-charged"))`` to
    equilibrium: what a student's script or a notebook's first cell waits for.
``start-up overhead``
    measured inside one fresh process: ``import vesiclekit``, the rest of the imports a
    run needs and the first run, less a second run of the same scene (each part is
    printed too).  What remains is the cost of starting: the modules, numba loading each
    cached kernel from disk, the tables built once (not the interpreter's exit, which
    the fresh-process rows include).
``python -m vesiclekit --help`` and ``python -m vesiclekit run paper-charged``
    the command line.

The numba disk cache is warmed first (one run in each checkout), so the rows measure
loading the cache, not compiling.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent
PRESET = "paper-charged"

RUN = ("from vesiclekit.scene import Scene\n"
       "from vesiclekit.dynamics.simulate import simulate\n"
       "import warnings; warnings.simplefilter('ignore')\n"
       f"simulate(Scene.preset({PRESET!r}))\n")

#: inside one process: import, first run, second run (CPU and wall of each), and which
#: heavy modules a plain import loaded
PROBE = f"""
import json, sys, time, warnings
P, W = time.process_time, time.perf_counter
c0, w0 = P(), W()
import vesiclekit
c1, w1 = P(), W()
plain = sorted(sys.modules)
from vesiclekit.scene import Scene
from vesiclekit.dynamics.simulate import simulate
warnings.simplefilter('ignore')
simulate(Scene.preset({PRESET!r}))
c2, w2 = P(), W()
simulate(Scene.preset({PRESET!r}))
c3, w3 = P(), W()
print(json.dumps({{"import_cpu": c1 - c0, "import_wall": w1 - w0,
                   "first_cpu": c2 - c1, "first_wall": w2 - w1,
                   "second_cpu": c3 - c2, "second_wall": w3 - w2, "modules": plain}}))
"""

COMMANDS = {
    "python -c pass": ["-c", "pass"],
    "import vesiclekit": ["-c", "import vesiclekit"],
    "import + run": ["-c", "import vesiclekit\n" + RUN],
    "python -m vesiclekit --help": ["-m", "vesiclekit", "--help"],
    "python -m vesiclekit run paper-charged": ["-m", "vesiclekit", "run", PRESET, "--quiet"],
}

HEAVY = ("numba", "scipy", "scipy.linalg", "scipy.integrate", "scipy.optimize", "matplotlib",
         "pandas", "ipywidgets", "dask", "distributed")


def _env(path):
    # the child runs in the checkout (cwd), since ``-c`` and ``-m`` put the working
    # directory first on sys.path
    return dict(os.environ, PYTHONPATH=str(path))


def timed(path, args) -> tuple[float, float]:
    """Wall and CPU seconds of one fresh ``python args`` with ``PYTHONPATH=path``."""
    before = os.times()
    w0 = time.perf_counter()
    subprocess.run([sys.executable, *args], env=_env(path), cwd=path, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - w0
    after = os.times()
    return wall, (after.children_user + after.children_system
                  - before.children_user - before.children_system)


def probe(path) -> dict:
    out = subprocess.run([sys.executable, "-c", PROBE], env=_env(path), cwd=path, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old", help="an older checkout to measure side by side")
    ap.add_argument("--repeats", type=int, default=5, help="fresh processes per row")
    args = ap.parse_args(argv)
    paths = {"new": ROOT}
    if args.old:
        paths = {"old": pathlib.Path(args.old).resolve(), "new": ROOT}
    for path in paths.values():                      # warm the numba disk caches
        subprocess.run([sys.executable, "-c", "import vesiclekit\n" + RUN], env=_env(path),
                       cwd=path, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rows = {row: {n: [] for n in paths} for row in COMMANDS}
    probes = {n: [] for n in paths}
    for _ in range(args.repeats):
        for row, cmd in COMMANDS.items():
            for name, path in paths.items():
                rows[row][name].append(timed(path, cmd))
        for name, path in paths.items():
            probes[name].append(probe(path))

    names = list(paths)
    med = statistics.median
    head = f"{'median of ' + str(args.repeats) + ' fresh processes':44s}"
    head += "".join(f"{n + ' wall':>11s}{n + ' CPU':>10s}" for n in names)
    if len(names) == 2:
        head += f"{'CPU new/old':>13s}"   # per pair of processes (rows) or of medians
    print(head)

    def line(label, pairs, ratio=None):
        text = f"{label:44s}" + "".join(f"{w:11.3f}{c:10.3f}" for w, c in pairs)
        if len(pairs) == 2 and pairs[0][1] > 0:
            text += f"{pairs[1][1] / pairs[0][1] if ratio is None else ratio:13.2f}"
        print(text)

    for row in COMMANDS:
        # the ratio: the median of the ratios of processes run one after the other, which
        # a machine whose load changes during the measurement disturbs least
        ratio = None
        if len(names) == 2:
            ratio = med(new[1] / old[1] for old, new in zip(rows[row][names[0]],
                                                            rows[row][names[1]]) if old[1] > 0)
        line(row + ", s", [(med(w for w, _ in rows[row][n]), med(c for _, c in rows[row][n]))
                           for n in names], ratio)
    for key, label in (("import", "in-process: import vesiclekit, s"),
                       ("first", "in-process: the rest of the imports + first run, s"),
                       ("second", "in-process: second run, s")):
        line(label, [(med(p[key + "_wall"] for p in probes[n]),
                      med(p[key + "_cpu"] for p in probes[n])) for n in names])
    # what a plain import does differs between checkouts: the overhead counts both parts
    line("start-up overhead (import + first - second), s",
         [(med(p["import_wall"] + p["first_wall"] - p["second_wall"] for p in probes[n]),
           med(p["import_cpu"] + p["first_cpu"] - p["second_cpu"] for p in probes[n]))
          for n in names])
    for n in names:
        mods = probes[n][0]["modules"]
        heavy = [m for m in HEAVY if m in mods]
        ours = [m for m in mods if m.startswith("vesiclekit")]
        print(f"  {n}: a plain import loads {len(mods)} modules ({len(ours)} of vesiclekit); "
              f"of the heavy ones: {', '.join(heavy) or 'none'}")
    new = med(w for w, _ in rows["import + run"][names[-1]])
    print(f"target: import + run < 2 s wall ({'met' if new < 2.0 else 'not met'}: {new:.2f} s)")


if __name__ == "__main__":
    main()
