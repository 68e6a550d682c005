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
