"""The van der Waals attraction to the glass: pressure, energy, table, and what it does
to a screened and to a charged vesicle."""
import math

import numpy as np
import pytest

from vesiclekit.axi.meridian import Meridian
from vesiclekit.physics.constants import BOLTZMANN
from vesiclekit.physics.energy import membrane_energy
from vesiclekit.physics.forces.van_der_waals import (VanDerWaals, hamaker_energy_per_area,
                                                     hamaker_pressure)
from vesiclekit.physics.tension import EvansRawicz
from vesiclekit.physics.tractions import membrane_traction
from vesiclekit.scene import Electrostatics, Scene, Terms

KAPPA_B = 40 * BOLTZMANN * 298.15          # the paper's bending rigidity (J)
VDW = VanDerWaals(1e-20 / KAPPA_B)         # A = 1e-20 J in units of kappa_b


def test_pressure_is_hamakers_and_its_energy_integrates_it():
    h = np.geomspace(1e-3, 1.0, 30)
    A = 0.07
    np.testing.assert_allclose(hamaker_pressure(h, A), -A / (6 * math.pi * h**3), rtol=1e-15)
    # W(h) = Int_h^inf p dh': -dW/dh = p, and W vanishes far away
    d = 1e-6 * h
    fd = -(hamaker_energy_per_area(h + d, A) - hamaker_energy_per_area(h - d, A)) / (2 * d)
    np.testing.assert_allclose(fd, hamaker_pressure(h, A), rtol=1e-8)
    assert abs(hamaker_energy_per_area(1e6, A)) < 1e-13
    # dimensionless form: p kappa_b/R0^3 is -A/(6 pi (h R0)^3) in pascals, for any R0
    for R0 in (1e-6, 1e-5, 5e-5):
        h_m = 214e-9
        p_si = float(hamaker_pressure(h_m / R0, VDW.hamaker)) * KAPPA_B / R0**3
        assert p_si == pytest.approx(-1e-20 / (6 * math.pi * h_m**3), rel=1e-12)


def test_contact_gap_is_where_the_pull_beats_the_films_bending():
    # A/(2 pi h^4) = pi^4/(4 h^2): 0.0199 R0 for 1e-20 J and 40 kT
    h = VDW.contact_gap
    assert VDW.hamaker == pytest.approx(0.0607, rel=1e-3)
    assert h == pytest.approx(0.01992, rel=1e-3)
    assert VDW.hamaker / (2 * math.pi * h**4) == pytest.approx(math.pi**4 / (4 * h * h),
                                                                rel=1e-12)
    terms = Terms(g0=1.0, wall=True, viscosity_ratio=1.0, electrostatics=None,
                  tension=EvansRawicz(), extra_forces=(VDW,))
    assert terms.contact_gap == h


def test_energy_gradient_is_the_traction_and_stiffness_the_slope():
    """dE along a normal displacement phi n is Int p phi dA: the exact gradient of
    Int_V p dV is -p n, which the applied normal projection p n_z n equals where the
    membrane faces the wall."""
    m = Meridian.spheroid(65, 1.3, 0.85, 1.35)     # bottom at 0.05 R0
    terms = Terms(g0=1.0, wall=True, viscosity_ratio=1.0, electrostatics=None,
                  tension=EvansRawicz(), extra_forces=(VDW,))
    z = m.height - m.centroid[0]
    phi = z + 0.3 * z**2
    phi = phi - np.dot(phi, m.weights) / m.area
    eps = 1e-6
    e = [membrane_energy(Meridian(m.points + s * eps * phi[:, None] * m.normals), terms,
                         m.area)["van_der_waals"] for s in (1, -1)]
    dE = (e[0] - e[1]) / (2 * eps)
    work = np.dot(hamaker_pressure(m.height, VDW.hamaker) * phi, m.weights)
    assert abs(work) > 1e-3
    assert dE == pytest.approx(work, rel=1e-6)
    E = membrane_energy(m, terms, m.area)
    assert E["van_der_waals"] < 0 and not E["conservative"]
    # applied as the normal projection, attractive: it pulls the bottom down
    t = membrane_traction(m, terms, m.area, parts=True)
    q = t.parts["van_der_waals"]
    j = int(np.argmin(m.height))
    assert q[j] == pytest.approx(-hamaker_pressure(m.height[j], VDW.hamaker), rel=1e-12)
    assert q[j] > 0          # q n with n = -z: a force on the fluid upward, on the membrane down
    # stiffness: the slope of the pressure at the lowest point
    h0 = float(m.height.min())
    s = VDW.stiffness(m, 10.0)
    fd = (hamaker_pressure(h0 * (1 + 1e-6), VDW.hamaker)
          - hamaker_pressure(h0 * (1 - 1e-6), VDW.hamaker)) / (2e-6 * h0)
    assert s == pytest.approx(fd, rel=1e-8)


def test_without_the_table_nothing_changes_and_zero_changes_no_bit():
    s = Scene.preset("paper-charged")
    assert "van_der_waals" not in s.to_dict() and s.terms().extra_forces == ()
    m = Meridian.spheroid(49, 1.2, 0.9, 1.25)
    es = Electrostatics(s.electrostatics.psi_ie, s.electrostatics.kappa_ie)
    base = Terms(g0=s.g0, wall=True, viscosity_ratio=1.0, electrostatics=es,
                 tension=EvansRawicz())
    zero = Terms(g0=s.g0, wall=True, viscosity_ratio=1.0, electrostatics=es,
                 tension=EvansRawicz(), extra_forces=(VanDerWaals(0.0),))
    a, b = (membrane_traction(m, t, m.area / 1.001) for t in (base, zero))
    assert np.array_equal(a.normal, b.normal) and a.vector is None and b.vector is None
    assert not np.array_equal(
        a.normal, membrane_traction(m, Terms(g0=s.g0, wall=True, viscosity_ratio=1.0,
                                             electrostatics=es, tension=EvansRawicz(),
                                             extra_forces=(VDW,)), m.area / 1.001).normal)


def test_table_round_trip_and_presets():
    s = Scene.preset("screened-van-der-waals")
    (vdw,) = s.extra_forces
    assert vdw.hamaker == pytest.approx(1e-20 / s.physical.kappa_b, rel=1e-15)
    d = s.to_dict()
    assert d["van_der_waals"] == {"hamaker": vdw.hamaker}
    back = Scene.from_dict(d)
    d.pop("physical")
    assert back.terms() == s.terms() and back.to_dict() == d
    assert "van der Waals" in s.terms().names
    c = Scene.preset("charged-van-der-waals")
    assert c.terms().contact_gap == vdw.contact_gap
    assert Scene.preset("paper-charged").terms().contact_gap == 0.0


@pytest.mark.parametrize("table, words", [
    ({"hamaker_J": -1e-20}, ["van_der_waals.hamaker_J", ">= 0"]),
    ({"hamaker_J": float("nan")}, ["van_der_waals.hamaker_J", "finite"]),
    ({"hamaker_J": 1e-15}, ["van_der_waals.hamaker_J", "<= 1e-18"]),
    ({"hamaker_J": "1e-20"}, ["van_der_waals.hamaker_J", "string"]),
    ({}, ["van_der_waals.hamaker_J", "missing"]),
    ({"hamaker": 0.06}, ["hamaker", "allowed are hamaker_J"]),
])
def test_bad_input_is_refused_naming_the_key(table, words):
    data = {"vesicle": {"radius_um": 10.0}, "electrostatics": {"debye_nm": 5.5},
            "van_der_waals": table, "start": {"height": 3.0}}
    with pytest.raises(ValueError) as info:
        Scene.from_dict(data)
    for word in words:
        assert word in str(info.value)


def test_bad_dimensionless_input_and_no_wall():
    base = {"vesicle": {"g0": 20.0}, "start": {"height": 3.0}}
    for value, word in ((-0.1, ">= 0"), (float("nan"), "finite"), (1e9, "<= 1000")):
        with pytest.raises(ValueError, match="van_der_waals.hamaker") as info:
            Scene.from_dict(dict(base, van_der_waals={"hamaker": value}))
        assert word in str(info.value)
    with pytest.raises(ValueError, match="hamaker_J.*allowed are hamaker"):
        Scene.from_dict(dict(base, van_der_waals={"hamaker_J": 1e-20}))
    with pytest.raises(ValueError, match="van_der_waals needs a wall"):
        Scene.from_dict(dict(base, wall={"present": False}, van_der_waals={"hamaker": 0.06}))
    with pytest.raises(ValueError, match="van_der_waals.hamaker"):
        VanDerWaals(-1.0)


def _run(scene, solver, resolution, t_end):
    from vesiclekit.dynamics.simulate import simulate
    summary, _ = simulate(scene, solver, resolution=resolution, t_end=t_end)
    return summary


def test_screened_vesicle_adheres_axi():
    """5.5 nm of screening cannot hold off the attraction: the run ends as a contact at
    the adhesion gap, not as a failure or a resolution limit."""
    s = Scene.preset("screened-van-der-waals").replace(start_height=1.1)
    out = _run(s, "axi", 49, 200.0)
    assert out["status"] == "contact", out
    gap = s.terms().contact_gap
    # the run ends at the last state outside the adhesion gap, within a step of it
    assert 0.9 * gap < out["gap"] <= 1.001 * gap
    assert "adhesion gap" in out["message"]


@pytest.mark.slow
def test_screened_vesicle_adheres_3d():
    """The same on the level-2 mesh: the adhesion gap (0.020) lies above the 0.003 it
    resolves, so the run ends as a contact, not at the resolution limit (25-50 s)."""
    s = Scene.preset("screened-van-der-waals").replace(start_height=1.1)
    out = _run(s, "3d", 2, 200.0)
    assert out["status"] == "contact", out
    gap = s.terms().contact_gap
    assert 0.9 * gap < out["gap"] <= 1.001 * gap


def test_charged_vesicle_keeps_its_gap():
    """At 214 nm the double layer holds the vesicle 2.4 um off the glass, where the
    attraction is 0.1 % of the repulsion: the equilibrium gap moves in by under 0.1 %
    (0.89 nm here, 0.92 nm at 49 nodes from 7 radii): behind an energy barrier, no
    contact."""
    base = Scene.preset("paper-charged").replace(start_height=1.3)
    plain = _run(base, "axi", 33, 400.0)
    vdw = _run(Scene.preset("charged-van-der-waals").replace(start_height=1.3), "axi", 33,
               400.0)
    assert plain["status"] == vdw["status"] == "equilibrium", (plain, vdw)
    shift = vdw["gap"] - plain["gap"]
    assert -1e-3 * plain["gap"] < shift < 0
