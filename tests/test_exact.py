"""Exact solutions: the reference values and the limits they must reach."""
import numpy as np
import pytest

from vesiclekit import exact


@pytest.mark.parametrize("h, value", [(1.1, 11.45916), (1.5, 3.205390), (2.0, 2.125536),
                                      (10.0, 1.126194)])
def test_brenner_values(h, value):
    assert exact.brenner_drag(h) == pytest.approx(value, abs=6e-6)


@pytest.mark.parametrize("h, value", [(2.0, 0.290479), (3.0, 0.369643), (5.0, 0.434139)])
def test_bart_settling_values(h, value):
    assert exact.bart_settling_velocity(h, 1.0) == pytest.approx(value, abs=6e-7)


def test_hadamard_rybczynski():
    assert exact.hadamard_rybczynski(1.0) == pytest.approx(8 / 15)
    # the rigid sphere, 4/9 of drho g a^2 / mu, is the lambda -> inf limit of U (1+lam)^-1
    lam = 1e9
    assert exact.hadamard_rybczynski(lam) / (1 + lam) == pytest.approx(2 / 9, rel=1e-8)


def test_brenner_far_field_and_lubrication():
    # far field: error of the 3-term expansion falls like (a/h)^4 or faster
    hs = np.array([20.0, 40.0, 80.0])
    err = [abs(exact.brenner_drag(h) / exact.brenner_far_field(h) - 1) for h in hs]
    assert np.polyfit(np.log(hs), np.log(err), 1)[0] < -3.5
    # lubrication: K (h - a)/a -> 1 as the gap closes
    gaps = np.array([1e-2, 1e-3, 1e-4])
    ratio = [exact.brenner_drag(1 + e) * e for e in gaps]
    assert abs(ratio[-1] - 1) < abs(ratio[0] - 1) and abs(ratio[-1] - 1) < 0.01


def test_bart_limits():
    for h in (1.2, 2.0, 5.0):
        assert exact.bart_drag(h, 1e10) == pytest.approx(exact.brenner_drag(h), rel=1e-8)
    for lam in (0.1, 1.0, 10.0):
        assert exact.bart_drag(1e4, lam) == pytest.approx(exact.hadamard_rybczynski_drag(lam),
                                                          rel=2e-4)
    # far field: U/U_HR = 1 - (3/8)(2+3l)/(1+l) a/h + O(a/h)^3
    lam = 1.0
    for h in (50.0, 100.0):
        u = exact.bart_settling_velocity(h, lam) / exact.hadamard_rybczynski(lam)
        coef = (1 - u) * h
        assert coef == pytest.approx(3 / 8 * 5 / 2, rel=2e-2)
    # a drop meets less resistance than a rigid sphere at every height
    for h in (1.05, 1.5, 3.0):
        assert exact.bart_drag(h, 1.0) < exact.brenner_drag(h)


def test_heights_must_be_above_contact():
    with pytest.raises(ValueError, match="h_over_a"):
        exact.brenner_drag(0.9)
