"""The paper's figures and the report's errors are functions of their inputs: the same on
local processes and on a Dask cluster, whatever the BLAS thread count (slow)."""
import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest

#: columns that time a run: the only ones allowed to differ between two runs
TIMING = {"wall_s", "repeats"}
#: columns that describe the machine a report row ran on
MACHINE = {"cores", "numba_threads", "numba", "numpy", "load"}
#: tables of timings alone (the paper's costs.csv: each run's CPU and wall time)
TIMING_TABLES = {"costs.csv"}


def _tables(folder: Path, drop=TIMING) -> dict:
    out = {}
    for p in sorted(folder.rglob("*.csv")):
        if p.name in TIMING_TABLES:
            continue
        with open(p, newline="") as fh:
            out[str(p.relative_to(folder))] = [{k: v for k, v in r.items() if k not in drop}
                                               for r in csv.DictReader(fh)]
    return out


@pytest.mark.slow
def test_paper_quick_is_the_same_on_local_processes_and_on_a_dask_cluster(tmp_path):
    """Every CSV of ``paper --quick`` (the figures' tables, the claims, each sweep's
    results.csv) is identical, digit for digit, apart from the runs' wall times; and no
    run was stopped by wall-clock time."""
    distributed = pytest.importorskip("distributed")
    from vesiclekit.paper.run import run_paper
    from vesiclekit.sweep import read_rows
    run_paper(tmp_path / "local", quick=True, workers=2, progress=False, resume=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        run_paper(tmp_path / "dask", quick=True, scheduler=client, progress=False,
                  resume=False)
    local, dask = _tables(tmp_path / "local"), _tables(tmp_path / "dask")
    assert local.keys() == dask.keys() and len(local) >= 12
    for name in local:
        assert local[name] == dask[name], name
    rows = [r for p in sorted((tmp_path / "local").rglob("results.csv")) for r in read_rows(p)]
    assert rows and not [r["run"] for r in rows if r["status"] == "timeout"]
    # every run ends by its own status: at rest, its end time or a molecular film, never
    # a budget or an error
    assert {r["status"] for r in rows} <= {"equilibrium", "end_time", "molecular_film"}
    # each distinct run once: Fig. 5's R0 = 10 um runs are the mobile membrane's and
    # Fig. 8's uncharged one
    costs = read_rows(tmp_path / "local" / "costs.csv")
    assert len([c for c in costs if c["folder"] != "(all)"]) < len(rows)


@pytest.mark.slow
def test_report_quick_errors_do_not_depend_on_the_blas_threads(tmp_path):
    """``report --quick --section runs`` (equilibrium runs against resolution, the stiff
    drop against Bart, the rest against g0) on a machine whose BLAS has one thread and on
    one where it has two: the same errors and values in every row."""
    tables = []
    for n in (1, 2):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": str(n), "OMP_NUM_THREADS": str(n)}
        out = tmp_path / f"blas{n}"
        subprocess.run([sys.executable, "-m", "vesiclekit", "report", "--quick", "--section",
                        "runs", "--out", str(out), "--quiet"], env=env, check=True,
                       capture_output=True, timeout=1800)
        tables.append(_tables(out, TIMING | MACHINE)["runs.csv"])
    assert len(tables[0]) > 5
    assert tables[0] == tables[1]
