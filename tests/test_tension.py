"""The Evans-Rawicz law (paper Eq. 6) and its inverse."""
import math

import numpy as np
import pytest

from vesiclekit.config import jit
from vesiclekit.physics.tension import (evans_rawicz_strain, evans_rawicz_tension, EvansRawicz,
                                        ConstantTension, _tension)

A = 4 * math.pi


def test_inverse_round_trip_over_twelve_decades():
    sigma = np.logspace(-6, 6, 121)
    alpha = evans_rawicz_strain(sigma)
    back = evans_rawicz_tension(alpha)
    np.testing.assert_allclose(back, sigma, rtol=1e-11)


def test_negative_tensions_round_trip():
    low = -1 / (0.1 * A)
    sigma = low * (1 - np.logspace(-10, -0.01, 40))
    back = evans_rawicz_tension(evans_rawicz_strain(sigma))
    np.testing.assert_allclose(back, sigma, rtol=1e-9, atol=1e-13)


def test_entropic_then_elastic_regime():
    kbar, c, K = 40.0, 0.1, 1.2e8
    # small strain: log1p linear regime, Sigma ~ 8 pi kbar alpha / (c A)
    a = 1e-8
    assert evans_rawicz_tension(a) == pytest.approx(8 * math.pi * kbar * a / (c * A), rel=1e-4)
    # thermal reservoir: Sigma grows like exp(8 pi kbar alpha) -- slope of ln Sigma
    # (while Sigma << K_ext / (8 pi kbar) ~ 1e5)
    al = np.array([0.004, 0.0042])
    s = evans_rawicz_tension(al)
    assert np.diff(np.log(s))[0] / 0.0002 == pytest.approx(8 * math.pi * kbar, rel=2e-2)
    # far past the reservoir K_ext takes over: Sigma ~ K_ext alpha
    assert evans_rawicz_tension(0.5) == pytest.approx(K * 0.5, rel=0.05)
    # every strain, however large or negative, gives a finite answer
    for x in (-10.0, -1.0, 1.0, 10.0):
        assert math.isfinite(evans_rawicz_tension(x))
    assert -1 / (c * A) <= evans_rawicz_tension(-10.0) < 0  # approaches the bound


def test_strain_is_monotonic_and_its_derivative_matches():
    sigma = np.logspace(-3, 5, 50)
    alpha = evans_rawicz_strain(sigma)
    assert np.all(np.diff(alpha) > 0)
    h = 1e-6 * sigma
    fd = (evans_rawicz_strain(sigma + h) - evans_rawicz_strain(sigma - h)) / (2 * h)
    exact = 0.1 * A / (8 * math.pi * 40 * (1 + 0.1 * sigma * A)) + 1 / 1.2e8
    np.testing.assert_allclose(fd, exact, rtol=1e-6)


def test_tension_below_the_bound_is_rejected():
    with pytest.raises(ValueError, match="Sigma"):
        evans_rawicz_strain(-1 / (0.1 * A) * 1.01)
    with pytest.raises(ValueError, match="strain"):
        evans_rawicz_tension(float("nan"))
    with pytest.raises(ValueError, match="area"):
        evans_rawicz_tension(0.01, area=-1)


@jit(cache=True)
def _compiled_caller(alpha):
    return _tension(alpha, 4 * math.pi, 40.0, 0.1, 1.2e8)


def test_usable_from_numba():
    assert _compiled_caller(0.003) == pytest.approx(evans_rawicz_tension(0.003), rel=1e-14)


def test_models():
    er = EvansRawicz()
    assert er.tension(A, A) == pytest.approx(0.0, abs=1e-20)
    a = A * 1.004
    s = er.tension(a, A)
    assert er.strain(s, a) == pytest.approx(0.004, rel=1e-12)
    assert ConstantTension(3.0).tension(2 * A, A) == 3.0
    with pytest.raises(ValueError, match="c"):
        EvansRawicz(c=0)
