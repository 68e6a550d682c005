"""A sweep is checked as a scene is: every value, the pairs a scene refuses together, the
file itself; a row states what was run; failed rows make the command fail; a counted
budget gives the same row every time."""
import json

import pytest

from vesiclekit.errors import ParameterError
from vesiclekit.scene import Scene
from vesiclekit.sweep import Sweep, load_scene_dict, make_tasks, run_sweep
from vesiclekit.sweep_checks import EXCLUSIVE, GRID_CHECKS
from vesiclekit.sweep_run import _input_columns

BASE = {"name": "x", "base": "paper-charged"}

#: a valid value of each grid key, and values of the wrong type for it
GOOD = {"series": "a", "radius_um": 10.0, "g0": 20.0, "debye_nm": 214.0, "salt_mM": 3.0,
        "charged": True, "kappa_kT": 40.0, "viscosity_ratio": 1.0, "start_height": 3.0,
        "solver": "axi", "resolution": 25, "t_end_s": 10.0, "t_end": 5.0}


def _one_line(exc) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_every_grid_key_has_a_check_and_a_good_value():
    assert set(GOOD) == set(GRID_CHECKS)
    Sweep.from_dict({**BASE, "grid": {k: [v] for k, v in GOOD.items()
                                      if k not in ("g0", "salt_mM", "t_end_s")}})


@pytest.mark.parametrize("a, b", [(a, b) for a, b, _ in EXCLUSIVE])
@pytest.mark.parametrize("layout", ["grid", "grids"])
def test_keys_setting_the_same_input_are_refused_together_naming_both(a, b, layout):
    grid = {a: [GOOD[a]], b: [GOOD[b]]}
    spec = ({**BASE, "grid": grid} if layout == "grid" else
            {**BASE, "grids": [{"radius_um": [5.0]}, grid]})
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict(spec)
    text = _one_line(exc)
    where = "grid" if layout == "grid" else "grids[1]"
    assert f"{where}.{a}" in text and f"{where}.{b}" in text and "both" in text


def test_the_pairs_are_the_scene_files_own():
    """Each pair of EXCLUSIVE that is a scene input is one the scene refuses together."""
    scene = load_scene_dict("paper-charged")
    for table, a, b in (("vesicle", "radius_um", "g0"),
                        ("electrostatics", "debye_nm", "salt_mM")):
        d = json.loads(json.dumps(scene))
        d[table][a], d[table][b] = GOOD[a], GOOD[b]
        with pytest.raises(ParameterError, match="both given"):
            Scene.from_dict(d)
        assert (a, b) in [(x, y) for x, y, _ in EXCLUSIVE]


@pytest.mark.parametrize("key", ["debye_nm", "salt_mM"])
def test_uncharged_points_beside_a_debye_length_are_refused(key):
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict({**BASE, "grid": {"charged": [True, False], key: [GOOD[key]]}})
    text = _one_line(exc)
    assert "grid.charged" in text and f"grid.{key}" in text
    # charged points alone may give it
    Sweep.from_dict({**BASE, "grid": {"charged": [True], key: [GOOD[key]]}})


def test_one_end_time_at_the_top_and_a_points_replaces_the_sweeps():
    with pytest.raises(ParameterError, match="t_end and t_end_s"):
        Sweep.from_dict({**BASE, "t_end": 5.0, "t_end_s": 10.0})
    sw = Sweep.from_dict({**BASE, "t_end_s": 10.0, "grids": [{"t_end": [3.0]}, {}]})
    t = make_tasks(sw)
    assert (t[0]["t_end"], t[0]["t_end_s"]) == (3.0, None)
    assert (t[1]["t_end"], t[1]["t_end_s"]) == (None, 10.0)


@pytest.mark.parametrize("values, index", [(["no", 0, False], 0), (["yes"], 0),
                                           ([True, 1], 1), ([False, 0.0], 1),
                                           ([True, "true"], 1), ([None], 0)])
def test_charged_takes_only_booleans_naming_the_index(values, index):
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict({**BASE, "grid": {"charged": values}})
    text = _one_line(exc)
    assert f"grid.charged[{index}]" in text and "true or false" in text


@pytest.mark.parametrize("key", [k for k in GOOD if k not in ("series", "charged", "solver")])
@pytest.mark.parametrize("bad", [True, "abc", "10", None, [1.0]])
def test_numeric_grid_values_must_be_numbers(key, bad):
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict({**BASE, "grid": {key: [GOOD[key], bad]}})
    assert f"grid.{key}[1]" in _one_line(exc)


@pytest.mark.parametrize("key, bad", [("radius_um", -1.0), ("debye_nm", 0.0),
                                      ("salt_mM", 1e9), ("kappa_kT", 0.5),
                                      ("viscosity_ratio", 0.0), ("start_height", float("nan")),
                                      ("g0", -2.0), ("t_end_s", 0.0), ("t_end", -1.0),
                                      ("resolution", 2.5), ("solver", "fem"), ("series", 3)])
def test_grid_values_out_of_the_scenes_range_are_refused_up_front(key, bad):
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict({**BASE, "grid": {key: [bad]}})
    assert f"grid.{key}[0]" in _one_line(exc)


@pytest.mark.parametrize("key", ["wall_time_s", "min_film_nm", "t_end_s", "t_end",
                                 "resolution", "max_steps"])
@pytest.mark.parametrize("bad", [True, "abc", [1.0], -5.0])
def test_sweep_values_are_checked_like_scene_values(key, bad):
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict({**BASE, key: bad})
    assert key in _one_line(exc)


@pytest.mark.parametrize("key, bad", [("name", 3), ("solver", True), ("base", 7),
                                      ("scene", "paper-charged"), ("grids", {"a": 1}),
                                      ("resolution", 3)])
def test_sweep_keys_of_the_wrong_kind_name_the_key(key, bad):
    spec = {k: v for k, v in BASE.items() if not (key == "scene" and k == "base")}
    with pytest.raises(ParameterError) as exc:
        Sweep.from_dict({**spec, key: bad})
    assert key in _one_line(exc) or "resolution" in _one_line(exc)


def _sweep_file_cases(tmp_path):
    folder = tmp_path / "folder.toml"
    folder.mkdir()
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)))
    latin = tmp_path / "latin.toml"
    latin.write_bytes('name = "caf\xe9"\nbase = "paper-charged"\n'.encode("latin-1"))
    nul = tmp_path / "nul.toml"
    nul.write_bytes(b'name = "a"\x00\n')
    return {"folder": folder, "binary": binary, "latin": latin, "nul": nul,
            "missing": tmp_path / "none.toml"}


@pytest.mark.parametrize("case", ["folder", "binary", "latin", "nul", "missing"])
def test_a_sweep_file_that_is_no_text_gives_one_line_naming_it(tmp_path, case, capsys):
    from vesiclekit.cli import main
    path = _sweep_file_cases(tmp_path)[case]
    with pytest.raises(ParameterError) as exc:
        Sweep.from_toml(path)
    text = _one_line(exc)
    assert str(path) in text
    assert "Errno" not in text and "codec" not in text and "decode" not in text
    assert main(["sweep", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0]


def test_a_bad_value_in_a_sweep_file_names_the_file_and_the_key(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('base = "paper-charged"\nwall_time_s = true\n')
    with pytest.raises(ParameterError, match=r"s\.toml.*wall_time_s = True is a boolean"):
        Sweep.from_toml(f)
    f.write_text('base = "paper-charged"\n[grid]\ncharged = ["no", 0, false]\n')
    with pytest.raises(ParameterError, match=r"s\.toml.*grid\.charged\[0\] = 'no'"):
        Sweep.from_toml(f)


def _task(point, scene_dict):
    return {"index": 0, "run": "r", "point": point, "solver": "axi", "resolution": None,
            "resolution_used": 49, "t_end_s": None, "scene": scene_dict}


@pytest.mark.parametrize("key, asked", [("debye_nm", 214.0), ("radius_um", 3.0),
                                        ("g0", 1.0), ("kappa_kT", 80.0),
                                        ("viscosity_ratio", 2.0), ("start_height", 5.0),
                                        ("charged", False)])
def test_a_grid_value_is_never_written_over_what_was_run(key, asked):
    """The row's input columns are those of the scene that ran: a grid value that
    disagrees (a point built wrongly, a key the scene did not take) does not replace
    them; one that agrees to round-off keeps its own digits."""
    d = load_scene_dict("paper-charged")
    d["electrostatics"] = {**d["electrostatics"], "salt_mM": 3.0}
    d["electrostatics"].pop("debye_nm", None)
    scene = Scene.from_dict(d)
    row = _input_columns(_task({key: asked, "series": "s"}, d), scene)
    truth = {"debye_nm": scene.physical.debye_length * 1e9,
             "radius_um": scene.physical.radius * 1e6, "g0": scene.g0,
             "kappa_kT": scene.kappa_kT, "viscosity_ratio": scene.viscosity_ratio,
             "start_height": scene.start_height, "charged": True}[key]
    assert row[key] == truth and row[key] != asked
    assert row["series"] == "s"                       # not a scene input: carried
    # agreeing to round-off: the grid's own digits
    close = _input_columns(_task({key: truth * (1 + 1e-13)}, d), scene) \
        if not isinstance(truth, bool) else None
    if close is not None:
        assert close[key] == truth * (1 + 1e-13)


def test_rows_state_the_debye_length_that_ran(tmp_path):
    """Salt, Debye length and no charge through a sweep: each row's debye_nm is the
    scene's (5.55 nm from 3 mM), never the grid's value copied."""
    spec = {**BASE, "resolution": 37, "t_end": 0.2,
            "grids": [{"salt_mM": [3.0]}, {"debye_nm": [100.0]}, {"charged": [False]}]}
    rows = run_sweep(spec, workers=1, progress=False)
    assert [r["status"] for r in rows] == ["end_time"] * 3
    assert rows[0]["debye_nm"] == pytest.approx(5.554, rel=1e-3) and rows[0]["salt_mM"] == 3.0
    assert rows[1]["debye_nm"] == 100.0
    assert rows[2]["debye_nm"] is None and rows[2]["charged"] is False


def test_failed_rows_make_the_command_fail_saying_how_many_and_where(tmp_path, capsys):
    from vesiclekit.cli import main
    f = tmp_path / "two.toml"
    f.write_text('name = "two"\nbase = "paper-charged"\nresolution = 25\nt_end = 0.2\n'
                 '[grid]\nstart_height = [3.0, 0.5, 0.8]\n')
    out = tmp_path / "o"
    assert main(["sweep", str(f), "--out", str(out), "--workers", "1", "--quiet"]) == 1
    cap = capsys.readouterr()
    assert "1 end_time, 2 error" in cap.out
    assert "2 of 3 rows failed (2 error)" in cap.err
    assert str(out / "results.csv") in cap.err and "row.json" in cap.err
    assert "start.height" in cap.err
    ok = tmp_path / "ok.toml"
    ok.write_text('name = "ok"\nbase = "paper-charged"\nresolution = 25\nt_end = 0.2\n')
    assert main(["sweep", str(ok), "--out", str(tmp_path / "p"), "--workers", "1",
                 "--quiet"]) == 0


def test_a_step_budget_gives_the_same_row_every_time_and_a_larger_one_continues(tmp_path):
    spec = {**BASE, "resolution": 25, "max_steps": 6, "grid": {"start_height": [3.0]}}
    first = run_sweep(spec, out=tmp_path / "a", workers=1, progress=False)[0]
    assert first["status"] == "step_budget" and first["steps"] == 6
    assert "step budget of 6 steps" in first["message"] and 0 < first["gap"] < 2.0
    other = run_sweep(spec, out=tmp_path / "b", workers=1, progress=False)[0]
    strip = lambda r: {k: v for k, v in r.items() if k != "wall_s"}   # noqa: E731
    assert strip(other) == strip(first)
    # the same budget again: kept as it is (it would end where it is)
    stamp = (tmp_path / "a" / "runs" / first["run"] / "row.json").stat().st_mtime_ns
    again = run_sweep(spec, out=tmp_path / "a", workers=1, progress=False)[0]
    assert strip(again) == strip(first)
    assert (tmp_path / "a" / "runs" / first["run"] / "row.json").stat().st_mtime_ns == stamp
    # a larger budget continues from the checkpoint
    more = run_sweep({**spec, "max_steps": 9}, out=tmp_path / "a", workers=1,
                     progress=False)[0]
    assert more["status"] == "step_budget" and more["steps"] == 9
    assert more["t_final"] > first["t_final"]
