"""The sweep layer: same rows on local processes and on Dask, error rows, resume, timeouts."""
import json
import math
from pathlib import Path

import pytest

from vesiclekit.sweep import (Sweep, SweepProgress, read_rows, run_sweep, point_scene_dict,
                              radius_for_g0)
from vesiclekit.units import PhysicalParameters

# two short runs (end time 3 t0, coarse meridian) and one point that cannot be built (its
# value passes the sweep's checks, but the start is inside the wall)
SPEC = {"name": "small", "base": "paper-charged", "resolution": 25, "t_end": 3.0,
        "wall_time_s": 120.0,
        "grids": [{"radius_um": [5.0, 10.0], "start_height": [3.0]}, {"start_height": [0.5]}]}


def _strip(rows):
    # wall time is the one column that depends on the machine
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]


def test_grid_expands_in_order_and_g0_maps_to_radius():
    sw = Sweep.from_dict(SPEC)
    pts = sw.points()
    assert pts == [{"radius_um": 5.0, "start_height": 3.0}, {"radius_um": 10.0, "start_height": 3.0},
                   {"start_height": 0.5}]
    d = point_scene_dict(sw.base, {"g0": 20.0, "charged": False})
    assert "electrostatics" not in d
    p = PhysicalParameters.from_user(radius_um=d["vesicle"]["radius_um"])
    assert p.g0 == pytest.approx(20.0, rel=1e-12)
    assert radius_for_g0(p.g0) == pytest.approx(d["vesicle"]["radius_um"])


@pytest.mark.parametrize("bad, word", [({"grid": {"radius": [1.0]}}, "radius"),
                                       ({"grid": {"radius_um": 3.0}}, "radius_um"),
                                       ({"solver": "fem"}, "solver")])
def test_bad_sweep_names_the_parameter(bad, word):
    spec = {"name": "x", "base": "paper-charged", **bad}
    with pytest.raises(ValueError, match=word):
        Sweep.from_dict(spec)


def test_local_processes_and_dask_give_identical_rows(tmp_path):
    distributed = pytest.importorskip("distributed")
    local = run_sweep(SPEC, out=tmp_path / "local", workers=2)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = run_sweep(SPEC, out=tmp_path / "dask", scheduler=client)
    assert [r["index"] for r in local] == [0, 1, 2]
    assert [r["status"] for r in local] == ["end_time", "end_time", "error"]
    # the failing point is a row naming the parameter, not a crashed sweep
    assert "start.height" in local[2]["message"]
    assert all(0 < r["gap"] < 2.0 for r in local[:2])  # settled from the start gap 2
    assert _strip(local) == _strip(remote)
    # the CSV holds the same rows
    assert _strip(read_rows(tmp_path / "local" / "results.csv")) == _strip(local)


def test_resume_skips_finished_runs_and_reruns_changed_ones(tmp_path):
    out = tmp_path / "s"
    first = run_sweep(SPEC, out=out, workers=1)
    row_file = out / "runs" / first[0]["run"] / "row.json"
    stamp = row_file.stat().st_mtime_ns
    prog = SweepProgress("t", stream=open(tmp_path / "log.txt", "w"), interval=0)
    again = run_sweep(SPEC, out=out, workers=1, progress=prog)
    assert prog.skipped == 2                      # the two finished runs; the error re-runs
    assert row_file.stat().st_mtime_ns == stamp
    assert _strip(again) == _strip(first)
    assert "3/3 runs done (2 resumed)" in prog.line()
    changed = dict(SPEC, t_end=2.0)
    prog2 = SweepProgress("t", stream=open(tmp_path / "log2.txt", "w"), interval=0)
    rows = run_sweep(changed, out=out, workers=1, progress=prog2)
    assert prog2.skipped == 0                     # new inputs: nothing is reused
    assert rows[0]["t_final"] == pytest.approx(2.0)


def test_wall_time_cap_gives_a_timeout_row_with_its_last_state(tmp_path):
    # 37 nodes resolve the start at h = 1.2 (at 25 a remesh past t = 7.5 is refused)
    spec = {"name": "cap", "base": "paper-charged", "resolution": 37, "wall_time_s": 3.0,
            "grid": {"radius_um": [10.0], "debye_nm": [5.5], "start_height": [1.2]}}
    rows = run_sweep(spec, out=tmp_path / "c", workers=1)
    r = rows[0]
    assert r["status"] == "timeout", r
    assert "wall-clock cap of 3 s" in r["message"] and "not an equilibrium" in r["message"]
    assert r["gap"] is not None and 0 < r["gap"] <= 0.2 + 1e-12
    assert (tmp_path / "c" / "runs" / r["run"] / "checkpoint.npz").exists()
    saved = json.loads((tmp_path / "c" / "runs" / r["run"] / "row.json").read_text())
    assert saved["row"]["status"] == "timeout"
    # the same sweep again continues the run from its checkpoint, past where it stopped
    again = run_sweep(spec, out=tmp_path / "c", workers=1)[0]
    assert again["status"] == "timeout", again
    assert again["t_final"] > r["t_final"] and again["steps"] > r["steps"]


def test_a_film_thinner_than_a_molecule_stops_the_run_as_a_physical_limit(tmp_path):
    """The stop is the sweep's: a film below min_film_nm ends the run with status
    molecular_film, the row holding the last state above the limit and its time (here a
    limit of 1.5 um, so that an uncharged 10 um vesicle reaches it in a few steps)."""
    spec = {"name": "film", "base": "paper-uncharged", "resolution": 25, "t_end": 50.0,
            "wall_time_s": 120.0, "min_film_nm": 1500.0,
            "grid": {"radius_um": [10.0], "start_height": [1.3]}}
    rows = run_sweep(spec, out=tmp_path / "f", workers=1)
    r = rows[0]
    assert r["status"] == "molecular_film", r
    assert "continuum" in r["message"] and "1500 nm" in r["message"]
    assert r["gap_um"] * 1e3 >= 1500.0 and r["gap_um"] * 1e3 < 3000.0
    assert 0 < r["t_final"] < 50.0 and r["t_final_s"] > 0
    # a final status: the resumed sweep keeps the row and runs nothing
    again = run_sweep(spec, out=tmp_path / "f", workers=1)
    assert _strip(again) == _strip(rows)
    # without the limit the same run goes on past it
    free = run_sweep({**spec, "min_film_nm": 0.0, "t_end": r["t_final"] + 1.0}, workers=1)[0]
    assert free["status"] == "end_time" and free["gap_um"] * 1e3 < 1500.0
    with pytest.raises(ValueError, match="min_film_nm"):
        Sweep.from_dict({**spec, "min_film_nm": -1.0})


def test_sweep_cli_writes_results(tmp_path, capsys):
    from vesiclekit.cli import main
    f = tmp_path / "one.toml"
    f.write_text('name = "one"\nbase = "paper-charged"\nresolution = 25\nt_end = 1.0\n'
                 '[grid]\nradius_um = [10.0]\n')
    assert main(["sweep", str(f), "--out", str(tmp_path / "o"), "--workers", "1",
                 "--quiet"]) == 0
    assert "1 end_time" in capsys.readouterr().out
    head = (tmp_path / "o" / "results.csv").read_text().splitlines()[0].split(",")
    for col in ("index", "radius_um", "g0", "status", "gap", "gap_um", "area_strain",
                "tension", "t_equilibrium", "wall_s", "message"):
        assert col in head
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "b"\nbase = "no-such-preset"\n')
    assert main(["sweep", str(bad)]) == 2


def test_notebook_progress_widget_counts_runs():
    pytest.importorskip("ipywidgets")
    from vesiclekit.sweep import WidgetProgress
    prog = WidgetProgress("w")
    spec = {"name": "w", "base": "paper-charged", "grid": {"start_height": [0.5, 0.8]}}
    rows = run_sweep(spec, workers=1, progress=prog)
    assert [r["status"] for r in rows] == ["error", "error"]
    assert prog.bar.value == prog.bar.max == 2
    assert "2/2 runs done" in prog.text.value and "2 not at equilibrium" in prog.text.value


def test_series_runs_only_its_points_and_keeps_the_others_rows(tmp_path):
    # two series: "a" (one short run), "b" (a point that cannot be built, an error row)
    spec = {"name": "series", "base": "paper-charged", "resolution": 25, "t_end": 1.0,
            "grids": [{"series": ["a"], "radius_um": [10.0]},
                      {"series": ["b"], "start_height": [0.5]}]}
    out = tmp_path / "s"
    only_b = run_sweep(spec, out=out, workers=1, series="b", progress=False)
    assert [(r["series"], r["status"]) for r in only_b] == [("b", "error")]
    assert not (out / "runs" / "0000-series-a_radius_um-10").exists()
    both = run_sweep(spec, out=out, workers=1, progress=False)
    assert [r["status"] for r in both] == ["end_time", "error"]
    stamp = (out / "runs" / both[0]["run"] / "row.json").stat().st_mtime_ns
    # a later series-only run returns the finished rows of the others, without running them
    again = run_sweep(spec, out=out, workers=1, series=("b",), progress=False)
    assert [r["series"] for r in again] == ["a", "b"]
    assert _strip(again[:1]) == _strip(both[:1])
    assert (out / "runs" / both[0]["run"] / "row.json").stat().st_mtime_ns == stamp
    assert [r["series"] for r in read_rows(out / "results.csv")] == ["a", "b"]
