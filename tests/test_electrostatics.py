"""Derjaguin pressure on a sphere: decay rate, force balance, the two modes."""
import math

import numpy as np
import pytest

from vesiclekit.physics.electrostatics import (sphere_electrostatic_force,
                                               rigid_sphere_equilibrium_gap)


def test_force_decays_like_exp_minus_kappa_gap_over_2():
    kappa = 200.0
    g = np.array([0.05, 0.06, 0.07])
    F = [sphere_electrostatic_force(x, 1.0, kappa) for x in g]
    rate = -np.polyfit(g, np.log(F), 1)[0]
    assert rate == pytest.approx(kappa / 2, rel=1e-3)


def test_flat_contact_limit():
    # for kappa >> 1 only the bottom cap feels the pressure: F -> 2 pi psi (2/kappa) * 2 e^{-kappa g/2}
    kappa, g = 5000.0, 0.002
    F = sphere_electrostatic_force(g, 1.0, kappa, mode="vertical")
    assert F == pytest.approx(8 * math.pi / kappa * math.exp(-kappa * g / 2), rel=1e-3)
    assert sphere_electrostatic_force(g, 1.0, kappa, "normal") == pytest.approx(F, rel=2e-3)


def test_equilibrium_gap_balances_the_weight():
    g0, psi, kappa = 20.85, 23209.5, 46.73
    gap = rigid_sphere_equilibrium_gap(g0, psi, kappa)
    assert sphere_electrostatic_force(gap, psi, kappa) == pytest.approx(4 * math.pi * g0 / 3,
                                                                       rel=1e-9)
    # heavier vesicles sit closer (paper: the gap falls as g0 grows)
    assert rigid_sphere_equilibrium_gap(4 * g0, psi, kappa) < gap
    # the closed-form estimate for a strongly screened pressure
    est = 2 / kappa * math.log(6 * psi / (g0 * kappa))
    assert rigid_sphere_equilibrium_gap(g0, psi, kappa, "vertical") == pytest.approx(est,
                                                                                     rel=1e-4)


def test_too_heavy_is_a_clear_error():
    with pytest.raises(ValueError, match="too heavy"):
        rigid_sphere_equilibrium_gap(1e9, 1.0, 10.0)
