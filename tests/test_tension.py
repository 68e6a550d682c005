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
    # every strain above -1 (a positive area), however large, gives a finite answer
    for x in (-0.999, -0.5, 1.0, 10.0):
        assert math.isfinite(evans_rawicz_tension(x))
    assert -1 / (c * A) <= evans_rawicz_tension(-0.999) < 0  # approaches the bound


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


@jit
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


# --- compression: the membrane holds its area ------------------------------------------
from vesiclekit.physics.tension import (K_COMPRESSION, _membrane_tension, membrane_tension)


def test_stretched_branch_is_eq6_bit_for_bit():
    alpha = np.concatenate([[0.0], np.logspace(-12, 0, 300)])
    for area in (A, 0.8 * A, 1.3 * A):
        np.testing.assert_array_equal(membrane_tension(alpha, area),
                                      evans_rawicz_tension(alpha, area))
    er = EvansRawicz()
    for x in alpha[::10]:
        area = A * (1 + x)
        assert er.tension(area, A) == _tension((area - A) / A, area, 40.0, 0.1, 1.2e8)


def test_compression_holds_the_area():
    alpha = -np.logspace(-10, -1, 50)
    np.testing.assert_allclose(membrane_tension(alpha), K_COMPRESSION * alpha, rtol=1e-15)
    # continuous in value at zero strain, increasing throughout
    assert membrane_tension(-1e-300) == pytest.approx(0.0, abs=1e-290)
    s = membrane_tension(np.linspace(-1e-3, 1e-3, 201))
    assert np.all(np.diff(s) > 0)
    # Eq. 6 would let the area go: at a compressive tension of -13 (what a vesicle of
    # reduced volume 0.7 needs) its strain is undefined below -1/(cA) = -0.8 ...
    with pytest.raises(ValueError, match="Sigma"):
        evans_rawicz_strain(-13.0)
    # ... the membrane law costs 13/K_comp = 6.5e-4
    assert EvansRawicz().strain(-13.0) == pytest.approx(-13.0 / K_COMPRESSION, rel=1e-15)
    # never stiffer than the lipids themselves
    soft = EvansRawicz(K_ext=500.0)
    assert soft.compression_modulus == 500.0
    assert soft.tension(0.99 * A, A) == pytest.approx(-5.0, rel=1e-12)


def test_compression_parameter_is_checked():
    with pytest.raises(ValueError, match="K_comp"):
        EvansRawicz(K_comp=-1.0)
    with pytest.raises(ValueError, match="K_comp"):
        membrane_tension(-0.1, K_comp=0.0)


@jit
def _compiled_membrane(alpha):
    return _membrane_tension(alpha, 4 * math.pi, 40.0, 0.1, 1.2e8, 2.0e4)


def test_membrane_law_usable_from_numba():
    for a in (-2e-3, 0.0, 3e-3):
        assert _compiled_membrane(a) == membrane_tension(a)


# --- tension work W(A) = int_{A0}^{A} Sigma dA' -----------------------------------------
def test_tension_work_is_the_integral_of_the_tension():
    from scipy.integrate import quad
    er = EvansRawicz()
    for alpha in (1e-4, 3e-3, 1e-2, 0.05, -1e-4, -3e-3):
        area = A * (1 + alpha)
        ref, _ = quad(lambda a: er.tension(a, A), A, area, epsabs=0, epsrel=1e-13, limit=200)
        assert er.energy(area, A) == pytest.approx(ref, rel=1e-10)
    assert er.energy(A, A) == 0.0
    # compressed: closed form K_c A0 alpha^2 / 2
    assert er.energy(0.999 * A, A) == pytest.approx(0.5 * K_COMPRESSION * A * 1e-6, rel=1e-9)
    # dW/dA = Sigma on both branches
    for alpha in (2e-3, 8e-3, -5e-4):
        area, h = A * (1 + alpha), 1e-7 * A
        fd = (er.energy(area + h, A) - er.energy(area - h, A)) / (2 * h)
        assert fd == pytest.approx(er.tension(area, A), rel=1e-6)
    c = ConstantTension(2.5)
    assert c.energy(1.1 * A, A) == pytest.approx(2.5 * 0.1 * A, rel=1e-14)


@pytest.mark.parametrize("kappa_kT, c, K_ext", [(40.0, 0.1, 1.2e8), (10.0, 0.3, 1e6),
                                                (200.0, 0.1, 1e9)])
def test_tension_work_to_rounding_from_tiny_to_lipid_stretching_strains(kappa_kT, c, K_ext):
    # the closed-form integrand in y = ln(1 + c Sigma A) against adaptive quadrature of
    # Sigma(alpha') itself, from the reservoir's exponential to the linear K_ext branch
    from scipy.integrate import quad
    er = EvansRawicz(kappa_kT=kappa_kT, c=c, K_ext=K_ext)
    for alpha in (1e-9, 1e-6, 1e-4, 3e-3, 2e-2, 0.1, 0.5):
        area = A * (1 + alpha)
        strain = (area - A) / A                 # what energy() sees of alpha
        ref, _ = quad(lambda a: _tension(a, A * (1 + a), kappa_kT, c, K_ext), 0.0, strain,
                      epsabs=0, epsrel=1e-13, limit=400)
        assert er.energy(area, A) == pytest.approx(A * ref, rel=1e-12)


@pytest.mark.parametrize("solver, resolution, t_end", [("axi", 33, 1.5), ("3d", 2, 0.5)])
@pytest.mark.parametrize("reduced_volume", [0.9, 0.7])
def test_deflated_vesicle_keeps_its_area(solver, resolution, t_end, reduced_volume):
    """Bending rounds a deflated vesicle up; under Eq. 6 alone it gave up area on the way
    (2.5 % / 1 % at v = 0.9 by these times, 21 % at v = 0.7 later).  The membrane holds it:
    |A - A0|/A0 < 1e-3 throughout, by a compressive reaction tension."""
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.scene import Scene
    scene = Scene.preset("extreme-deflated").replace(reduced_volume=reduced_volume)
    summary, traj = simulate(scene, solver, resolution=resolution, t_end=t_end)
    assert summary["status"] == "end_time"
    strain = np.asarray(traj["area_strain"])
    assert np.max(np.abs(strain)) < 1e-3
    assert np.min(traj["tension"]) < -2.0            # the membrane was compressed
    v = np.asarray(traj["reduced_volume"])
    assert np.max(np.abs(v - v[0])) < 2e-3
