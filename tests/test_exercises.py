"""Every worked solution passes its check, and every check rejects a wrong answer."""
import importlib.util
import math
from pathlib import Path

import pytest

from vesiclekit import checks

SOL = Path(__file__).resolve().parents[1] / "exercises" / "solutions"


def load(name):
    spec = importlib.util.spec_from_file_location(name, SOL / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_exercise_1_solutions_pass():
    s = load("ex01_units")
    assert checks.check_g0(5.0, s.g0(5.0))
    assert checks.check_debye_function(s.debye_nm)
    assert checks.check_unit_bond_radius(s.unit_bond_radius_um())
    assert checks.check_tension_inverse(s.sigma_of_strain)
    assert checks.check_rigid_gap(s.rigid_gap)


def test_checks_reject_wrong_answers(capsys):
    assert not checks.check_g0(5.0, 1.0)
    assert not checks.check_debye_function(lambda c: 0.304 / c)       # wrong power
    assert not checks.check_unit_bond_radius(10.0)
    assert not checks.check_tension_inverse(lambda a: a * 1e3)         # linearised law
    assert not checks.check_rigid_gap(lambda g0, p, k: 1 / k)
    assert not checks.check_debye_function(lambda c: 1 / 0)           # a crash is a hint
    assert "not yet" in capsys.readouterr().out


def test_exercise_3_solutions_pass():
    s = load("ex03_curvature")
    assert checks.check_icosphere_orders(*s.icosphere_orders())
    assert checks.check_angle_deficits(s.angle_deficits)
    assert checks.check_prolate_tip_traction(1.5, s.prolate_tip_traction(1.5))
    assert checks.check_prolate_tip_traction(0.6, s.prolate_tip_traction(0.6))   # oblate: pushed
    assert checks.check_lap_h_orders(*s.lap_h_orders())


def test_exercise_3_checks_reject_wrong_answers(capsys):
    s = load("ex03_curvature")
    assert not checks.check_icosphere_orders(1.0, 2.0)              # first order area
    assert not checks.check_icosphere_orders(-2.0, -2.0)            # slope sign flipped
    # the sum of angles instead of the deficit
    assert not checks.check_angle_deficits(lambda v, f: 2 * math.pi - s.angle_deficits(v, f))
    assert not checks.check_angle_deficits(lambda v, f: s.angle_deficits(v, f)[:-1])
    assert not checks.check_prolate_tip_traction(1.5, -s.prolate_tip_traction(1.5))
    assert "wrong sign" in capsys.readouterr().out
    assert not checks.check_prolate_tip_traction(1.5, "tips pulled in")
    assert not checks.check_lap_h_orders(1.0, 1.5)                  # "Meyer converges"
    assert "not yet" in capsys.readouterr().out
