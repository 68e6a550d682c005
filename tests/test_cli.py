"""The command line: the numbers of the paper come out, and bad input exits 2 in one line."""
import json
import subprocess
import sys

import pytest


def run(*args):
    p = subprocess.run([sys.executable, "-m", "vesiclekit", *args], capture_output=True,
                       text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def test_version_and_help():
    rc, out, _ = run("--version")
    assert rc == 0 and out.startswith("vesiclekit ")
    rc, out, _ = run("--help")
    for sub in ("units", "debye", "tension", "scenes", "run", "validate"):
        assert sub in out


def test_units_json_keys_and_values():
    rc, out, _ = run("units", "--radius-um", "10", "--debye-nm", "214", "--json")
    assert rc == 0
    d = json.loads(out)
    for key in ("g0", "kappa_ie", "psi_ie", "K_ext", "debye_nm", "t0_s", "velocity_scale_um_s"):
        assert key in d
    assert d["g0"] == pytest.approx(20.85, rel=2e-3)
    assert d["kappa_ie"] == pytest.approx(46.73, rel=1e-3)
    rc, out, _ = run("units", "--radius-um", "20", "--json")
    assert json.loads(out)["g0"] == pytest.approx(16 * d["g0"], rel=1e-12)


def test_debye_and_tension():
    rc, out, _ = run("debye", "--salt-mM", "3", "--json")
    assert rc == 0 and json.loads(out)["debye_nm"] == pytest.approx(5.5, rel=0.02)
    rc, out, _ = run("debye", "--salt-mM", "0.002", "--json")
    assert json.loads(out)["debye_nm"] == pytest.approx(214, rel=0.01)
    rc, out, _ = run("tension", "--strain", "0.004", "--json")
    sigma = json.loads(out)["Sigma"]
    from vesiclekit.physics.tension import evans_rawicz_strain
    assert evans_rawicz_strain(sigma) == pytest.approx(0.004, rel=1e-12)


def test_scenes_lists_presets():
    rc, out, _ = run("scenes")
    assert rc == 0
    names = [line.split()[0] for line in out.splitlines()]
    assert {"paper-charged", "paper-screened", "paper-uncharged", "stiff-drop",
            "authors-code"} <= set(names)


@pytest.mark.parametrize("args, word", [
    (("units", "--radius-um", "-1"), "radius_um"),
    (("units", "--debye-nm", "0"), "debye_nm"),
    (("debye", "--salt-mM", "-3"), "salt_mM"),
    (("run", "no-such-scene"), "not a preset"),
    (("units", "--bogus"), "unrecognized"),
])
def test_bad_input_one_line_exit_2(args, word):
    rc, out, err = run(*args)
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and word in err
    assert "Traceback" not in err


def test_malformed_toml_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[vesicle\n")
    rc, _, err = run("run", str(bad))
    assert rc == 2 and "not valid TOML" in err and len(err.strip().splitlines()) == 1


# --- in-process checks (a subprocess costs ~2 s each) -------------------------------

def main_rc(args, capsys):
    """Run ``cli.main`` in this process: (exit status, stdout, stderr)."""
    from vesiclekit import cli
    try:
        rc = cli.main(list(args))
    except SystemExit as exc:  # argparse errors exit from inside the parser
        rc = exc.code
    out, err = capsys.readouterr()
    return rc, out, err


def assert_one_line_error(rc, err, *words):
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("vesiclekit: error: "), err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], (word, lines[0])


def test_negative_numbers_in_exponent_form_are_values(capsys):
    from vesiclekit.cli import build_parser
    from vesiclekit.physics.tension import evans_rawicz_tension
    rc, out, err = main_rc(["tension", "--strain", "-1e-3", "--json"], capsys)
    assert rc == 0, err
    assert json.loads(out)["Sigma"] == pytest.approx(evans_rawicz_tension(-1e-3), rel=1e-12)
    p = build_parser()
    for text, value in (("-1e-3", -1e-3), ("-.5", -0.5), ("-2.5E+1", -25.0), ("-7", -7.0)):
        assert p.parse_args(["tension", "--strain", text]).strain == value
    args = p.parse_args(["run", "paper-charged", "--t-end", "inf"])
    assert args.t_end == float("inf")
    rc, _, err = main_rc(["run", "paper-charged", "--t-end", "-inf"], capsys)
    assert_one_line_error(rc, err, "t_end")


def write(tmp_path, name, text, mode="w"):
    p = tmp_path / name
    (p.write_bytes if mode == "wb" else p.write_text)(text)
    return str(p)


SCENE = '[vesicle]\nradius_um = 10.0\n[start]\nheight = 7.0\n'


@pytest.mark.parametrize("args, words", [
    (("units", "--kappa-kT", "1e-300"), ["kappa_kT", ">= 1"]),
    (("units", "--radius-um", "1e100"), ["radius_um", "<= 1000"]),
    (("units", "--radius-um", "-1e-3"), ["radius_um"]),
    (("units", "--viscosity", "nan"), ["viscosity", "finite"]),
    (("debye", "--salt-mM", "3", "--temperature", "-5"), ["temperature"]),
    (("tension", "--strain", "1e300"), ["strain"]),
    (("tension", "--strain", "0.01", "--K-ext", "1e300"), ["K_ext"]),
    (("tension", "--strain", "x"), ["--strain", "invalid float"]),
    (("run", ""), ["empty"]),
    (("run", "paper-charged", "--resolution", "0"), ["--resolution", ">= 9", "axi"]),
    (("run", "paper-charged", "--resolution", "-5"), ["--resolution", ">= 9"]),
    (("run", "paper-charged", "--solver", "3d", "--resolution", "0"), ["--resolution", "3d"]),
    (("run", "paper-charged", "--resolution", "9.5"), ["--resolution", "invalid int"]),
    (("validate", "hr", "--resolution", "0"), ["--resolution"]),
    (("validate", "brenner", "--height", "1e300"), ["height"]),
    (("run",), ["scene"]),
    (("nonsense",), ["invalid choice"]),
])
def test_bad_arguments_one_line_exit_2(args, words, capsys):
    rc, _, err = main_rc(args, capsys)
    assert_one_line_error(rc, err, *words)


@pytest.mark.parametrize("name, content, words", [
    ("strval.toml", '[vesicle]\nradius_um = "10"\n[start]\nheight = 7\n',
     ["strval.toml", "vesicle.radius_um", "string"]),
    ("list.toml", '[vesicle]\nradius_um = [10]\n[start]\nheight = 7\n',
     ["vesicle.radius_um", "list"]),
    ("scalar.toml", "electrostatics = 5\n" + SCENE, ["electrostatics", "table"]),
    ("wall.toml", SCENE + '[wall]\npresent = "false"\n', ["wall.present", "true or false"]),
    ("kappa.toml", SCENE.replace("radius_um = 10.0", "radius_um = 10.0\nkappa_kT = true"),
     ["vesicle.kappa_kT", "boolean"]),
    ("huge.toml", SCENE.replace("10.0", "1e100"), ["vesicle.radius_um", "<= 1000"]),
    ("v.toml", SCENE + '[vesicle.x]\n', ["vesicle"]),
    ("rv.toml", SCENE.replace("10.0", "10.0\nreduced_volume = 0.01"),
     ["vesicle.reduced_volume", ">= 0.5"]),
    ("res.toml", SCENE + '[numerics]\nresolution = 0\n', ["numerics.resolution"]),
    ("ka.toml", '[vesicle]\ng0 = 1.0\n[tension]\nK_A = -5\n[start]\nheight = 3\n', ["K_A"]),
    ("c.toml", SCENE + '[tension]\nmodel = "constant"\nc = -5\n', ["tension.c"]),
    ("bytes.toml", b'name = "\xff"\n', ["bytes.toml", "UTF-8"]),
    ("broken.toml", '[vesicle\n', ["broken.toml", "not valid TOML"]),
    ("empty.toml", '', ["empty.toml", "radius_um"]),
])
def test_bad_scene_files_one_line_exit_2(tmp_path, name, content, words, capsys):
    path = write(tmp_path, name, content, "wb" if isinstance(content, bytes) else "w")
    rc, _, err = main_rc(["run", path], capsys)
    assert_one_line_error(rc, err, *words)


def test_folders_are_never_scenes(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "out.toml").mkdir()
    rc, _, err = main_rc(["run", "out.toml"], capsys)
    assert_one_line_error(rc, err, "out.toml", "folder")
    rc, _, err = main_rc(["run", str(tmp_path)], capsys)
    assert_one_line_error(rc, err, "folder")
    # an earlier output folder named like the preset: the preset is still found,
    # and the run then fails on its own (here: a refused resolution), not on the folder
    (tmp_path / "paper-charged").mkdir()
    from vesiclekit.scene import Scene
    assert Scene.load("paper-charged").physical is not None
    rc, out, err = main_rc(["run", "--help"], capsys)
    assert rc == 0 and "folder is never a scene" in " ".join(out.split())


def test_scenes_lists_the_extreme_presets(capsys):
    from vesiclekit.scene import preset_names
    rc, out, err = main_rc(["scenes", "--json"], capsys)
    assert rc == 0, err
    rows = json.loads(out)
    extreme = [n for n in preset_names() if n.startswith("extreme-")]
    assert len(extreme) >= 10 and set(extreme) <= set(rows)
    assert all(rows[n]["description"] for n in extreme)


def test_integrator_option_reaches_the_run(capsys):
    """--integrator picks the time integrator (checked like the scene's) and is recorded."""
    rc, _, err = main_rc(["run", "paper-charged", "--integrator", "bogus"], capsys)
    assert rc == 2 and "numerics.integrator" in err and "ros34s" in err
    rc, out, _ = main_rc(["run", "stiff-drop", "--resolution", "17", "--t-end", "0.5",
                          "--integrator", "ros2", "--json", "--quiet"], capsys)
    summary = json.loads(out)
    assert rc == 0 and summary["integrator"] == "ros2" and summary["status"] == "end_time"


def test_user_errors_exit_2_and_bugs_keep_their_traceback(tmp_path, monkeypatch, capsys):
    """A scene with an option the model does not take is a user error (one line, exit 2);
    a bug inside the library is not dressed up as one."""
    from vesiclekit.cli import main
    scene = tmp_path / "opts.toml"
    scene.write_text('name = "opts"\n[vesicle]\ng0 = 20.0\n[start]\nheight = 3.0\n'
                     '[solver.axi]\ngeometry_method = "meyer"\n')
    assert main(["run", str(scene), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "solver.axi.geometry_method is not an option" in err
    import importlib
    sim = importlib.import_module("vesiclekit.dynamics.simulate")

    def buggy(*args, **kw):
        raise TypeError("unsupported operand (a bug)")
    monkeypatch.setattr(sim, "run_scene", buggy)
    with pytest.raises(TypeError, match="a bug"):
        main(["run", "paper-charged", "--quiet"])


def test_an_interrupt_inside_compiled_code_exits_by_its_signal(monkeypatch, capsys):
    """SIGTERM or Ctrl-C that lands in a callback of compiled code reaches the command as
    that code's SystemError with the interrupt behind it: one line, 143 or 130; a
    SystemError with no interrupt behind it is a bug and keeps its traceback."""
    import importlib
    from vesiclekit.cli import main
    sim = importlib.import_module("vesiclekit.dynamics.simulate")

    def wrapped(interrupt):
        def run_scene(*args, **kw):
            try:
                raise interrupt
            except KeyboardInterrupt as exc:
                raise SystemError("returned a result with an exception set") from exc
        return run_scene
    for interrupt, status, word in [(sim.Terminated("SIGTERM"), 143, "terminated"),
                                    (KeyboardInterrupt(), 130, "interrupted")]:
        monkeypatch.setattr(sim, "run_scene", wrapped(interrupt))
        assert main(["run", "paper-charged", "--quiet"]) == status
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and word in err and "Traceback" not in err

    def broken(*args, **kw):
        raise SystemError("a fault of its own")
    monkeypatch.setattr(sim, "run_scene", broken)
    with pytest.raises(SystemError, match="of its own"):
        main(["run", "paper-charged", "--quiet"])


def test_solver_choices_and_resolution_help_come_from_the_registry(capsys):
    from vesiclekit import solvers
    from vesiclekit.cli import main
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    for name, entry in solvers.SOLVERS.items():
        assert name in out
        assert f"{entry.resolution_what} ({entry.resolution_range[0]}-" in out
    assert "default 49" in out
