"""The paper's queue (vesiclekit.paper.schedule): each distinct run once, the longest first,
the rows as each sweep alone gives them."""
import json

from vesiclekit.paper import schedule
from vesiclekit.sweep import Sweep, make_tasks, read_rows, run_sweep


def _sweep(name, radii, series):
    # a counted budget of 3 steps: a second of work, the same rows on every machine
    return {"name": name, "base": "paper-charged", "max_steps": 3, "resolution": 25,
            "grids": [{"series": [series], "radius_um": radii, "start_height": [2.0]}]}


def test_a_run_two_sweeps_share_is_computed_once_and_rows_are_each_sweeps_own(tmp_path):
    a, b = _sweep("a", [5.0, 10.0], "first"), _sweep("b", [10.0], "second")
    rows = schedule.run_sweeps({"a": a, "b/inner": b}, tmp_path, workers=1, progress=False)
    costs = read_rows(tmp_path / schedule.COSTS)
    runs = [c for c in costs if c["folder"] != "(all)"]
    assert len(runs) == 2                     # three tasks, two distinct runs
    shared = [c for c in runs if c["shared_with"]]
    assert len(shared) == 1 and "b/inner/0000" in shared[0]["shared_with"]
    assert all(c["cpu_s"] > 0 and c["steps"] == 3 for c in runs)
    # the twin's row: its own index, name and series; the state of the one run
    (twin,) = rows["b/inner"]
    ten = [r for r in rows["a"] if r["radius_um"] == 10.0][0]
    assert (twin["index"], twin["series"]) == (0, "second") and twin["run"].startswith("0000")
    assert twin["gap"] == ten["gap"] and twin["steps"] == ten["steps"] == 3
    saved = json.loads((tmp_path / "b/inner/runs" / twin["run"] / "row.json").read_text())
    assert saved["row"]["series"] == "second"
    assert (tmp_path / "b/inner/runs" / twin["run"] / "trajectory.npz").exists()
    # the same as the sweep alone gives, apart from the timing column
    alone = run_sweep(b, out=tmp_path / "alone", workers=1, progress=False)
    drop = ("wall_s", "run")
    assert [{k: v for k, v in r.items() if k not in drop} for r in alone] == \
        [{k: v for k, v in r.items() if k not in drop} for r in rows["b/inner"]]
    # a resumed run of the queue runs nothing
    again = schedule.run_sweeps({"a": a, "b/inner": b}, tmp_path, workers=1, progress=False)
    assert again == rows


def test_different_budgets_are_different_runs(tmp_path):
    a, b = _sweep("a", [10.0], "x"), {**_sweep("b", [10.0], "x"), "max_steps": 2}
    schedule.run_sweeps({"a": a, "b": b}, tmp_path, workers=1, progress=False)
    runs = [c for c in read_rows(tmp_path / schedule.COSTS) if c["folder"] != "(all)"]
    assert sorted(c["steps"] for c in runs) == [2, 3]


def test_the_longest_runs_are_ranked_first():
    from vesiclekit.paper import figures as F
    tasks = make_tasks(Sweep.from_dict(F.paper_sweep("axi")))
    cost = {t["run"]: schedule.expected_cost(t) for t in tasks}
    by = {t["run"]: t for t in tasks}
    uncharged = [r for r in cost if by[r]["scene"].get("electrostatics") is None
                 and by[r]["t_end_s"] == 3600.0]
    charged_214 = [r for r in cost if by[r]["point"].get("debye_nm") == 214.0]
    thin = [r for r in cost if by[r]["point"].get("debye_nm") == 5.5]
    # the uncharged hour and the 5.5 nm film under the largest vesicle before any 214 nm run
    assert min(cost[r] for r in uncharged) > max(cost[r] for r in charged_214)
    big_thin = max(thin, key=lambda r: by[r]["point"]["radius_um"])
    assert cost[big_thin] > max(cost[r] for r in charged_214)
    # a cost measured before ranks a run as measured
    t = tasks[0]
    assert schedule.expected_cost(t, {t["key"]: 123.0}) == 123.0


def test_fig8s_salt_under_the_largest_vesicle_is_ranked_first():
    from vesiclekit.paper import figures as F
    tasks = make_tasks(Sweep.from_dict(F.fig8_sweep("axi", alone=False)))
    top = max(tasks, key=schedule.expected_cost)
    assert top["point"]["series"] == "fig8-salt" and top["point"]["radius_um"] == 50.0
