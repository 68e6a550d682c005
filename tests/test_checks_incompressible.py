"""Exercise 5.5: the drop-against-sphere ratio and the two membranes' speeds; the worked
solutions pass their checks and the checks reject the wrong answers a student is likely to
give."""
import importlib.util
from pathlib import Path

import pytest

from vesiclekit import checks
from vesiclekit.exact import bart_settling_velocity, brenner_drag

SOL = Path(__file__).resolve().parents[1] / "exercises" / "solutions" / "ex05_stokes.py"


@pytest.fixture(scope="module")
def sol():
    spec = importlib.util.spec_from_file_location("ex05_stokes", SOL)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_drop_sphere_ratio_is_accepted_and_its_usual_mistakes_rejected(sol, capsys):
    assert checks.check_drop_sphere_ratio(sol.speed_ratio)
    assert sol.speed_ratio(1.0) == pytest.approx(1.2) and sol.speed_ratio(1e9) == pytest.approx(1)
    capsys.readouterr()
    # the reciprocal (sphere over drop)
    assert not checks.check_drop_sphere_ratio(lambda lam: 1.0 / sol.speed_ratio(lam))
    assert "a drop settles faster" in capsys.readouterr().out
    # the lambda = 1 number for every lambda
    assert not checks.check_drop_sphere_ratio(lambda lam: 1.2)
    assert "does not depend on lambda" in capsys.readouterr().out
    # the viscous limit wrong: (2 + 3 lam)/(2 + 2 lam) goes to 3/2, not 1
    assert not checks.check_drop_sphere_ratio(lambda lam: (2 + 3 * lam) / (2 + 2 * lam))
    out = capsys.readouterr().out
    assert "solid sphere" in out and "6/5" not in out          # the hint keeps the answer
    assert not checks.check_drop_sphere_ratio(lambda lam: 1 / 0)
    assert not checks.check_drop_sphere_ratio("1.2")


def test_the_membrane_speed_ratio_lies_between_free_space_and_the_wall(sol, capsys):
    r = sol.membrane_speed_ratio(3.0)
    assert checks.check_membrane_speed_ratio(3.0, r)
    # the incompressible vesicle is a rigid sphere, the mobile one a drop: with the wall
    # the ratio exceeds free space's 6/5, and at t = 0 it is the exact spheres' to 2%
    bart_brenner = bart_settling_velocity(3.0) * brenner_drag(3.0) / (4 / 9)
    assert 1.2 < r and r == pytest.approx(bart_brenner, rel=0.02)
    capsys.readouterr()
    assert not checks.check_membrane_speed_ratio(3.0, 1.0 / r)
    assert "incompressible over the mobile" in capsys.readouterr().out
    assert not checks.check_membrane_speed_ratio(3.0, 1.2)
    assert "free-space ratio" in capsys.readouterr().out
    assert not checks.check_membrane_speed_ratio(3.0, None)
