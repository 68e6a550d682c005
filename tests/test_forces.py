"""Forces as plug-ins: the registry, the protocol, and results identical to the sums
written out by hand."""
import dataclasses
import math

import numpy as np
import pytest

from vesiclekit.axi.meridian import Meridian
from vesiclekit.physics.electrostatics import derjaguin_pressure
from vesiclekit.physics.energy import (bending_energy, electrostatic_energy,
                                       gravitational_energy, membrane_energy)
from vesiclekit.physics.forces import FORCES, Force, SceneContext
from vesiclekit.physics.tension import ConstantTension, EvansRawicz
from vesiclekit.physics.tractions import membrane_traction
from vesiclekit.scene import RANGES, TABLES, Electrostatics, Scene, Terms
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import icosphere


def axi_geometry():
    m = Meridian.spheroid(49, 1.3, 0.85, 1.4)
    return m


def tri_geometry():
    s = icosphere(2)
    v = s.vertices * np.array([0.85, 0.9, 1.3])
    v[:, 2] += 1.4
    return surface_geometry(s.with_vertices(v), "jet-cotan")


def hand_sum(g, terms, area0):
    """The traction of the paper's forces as one formula (the sum before plug-ins)."""
    H = np.asarray(g.H)
    sigma = float(terms.tension.tension(g.area, area0))
    q = (2.0 * (np.asarray(g.lap_H) + 2.0 * H * (H * H - np.asarray(g.K))) if terms.bending
         else np.zeros_like(H))
    q = q + (-2.0 * sigma * H)
    q = q + (-terms.g0 * (np.asarray(g.height) - float(np.dot(g.centroid, g.up))))
    vector = None
    es = terms.electrostatics
    if es is not None:
        p = derjaguin_pressure(g.height, es.psi_ie, es.kappa_ie)
        if es.mode == "vertical":
            vector = p[:, None] * np.asarray(g.up)[None, :]
        else:
            q = q + p * g.normal_z
    return q, vector, sigma


CASES = [
    dict(es=None, tension=EvansRawicz(), bending=True),
    dict(es=Electrostatics(50.0, 10.0), tension=EvansRawicz(), bending=True),
    dict(es=Electrostatics(50.0, 10.0, "vertical"), tension=ConstantTension(3.0),
         bending=True),
    dict(es=Electrostatics(9e5, 1818.0), tension=ConstantTension(-1.0), bending=False),
]


@pytest.mark.parametrize("make", [axi_geometry, tri_geometry], ids=["axi", "3d"])
@pytest.mark.parametrize("case", range(len(CASES)))
def test_plug_in_tractions_are_bit_identical_to_the_hand_sum(make, case):
    c = CASES[case]
    g = make()
    terms = Terms(g0=3.0, wall=True, viscosity_ratio=1.0, electrostatics=c["es"],
                  tension=c["tension"], bending=c["bending"])
    area0 = g.area / 1.002
    t = membrane_traction(g, terms, area0, parts=True)
    q, vector, sigma = hand_sum(g, terms, area0)
    assert np.array_equal(t.normal, q) and t.sigma == sigma
    assert (t.vector is None) == (vector is None)
    if vector is not None:
        assert np.array_equal(t.vector, vector)
    np.testing.assert_allclose(sum(t.parts.values()), t.normal if vector is None else
                               t.normal + np.einsum("ij,ij->i", vector, g.normals),
                               rtol=1e-12, atol=1e-9)
    e = membrane_energy(g, terms, area0)
    want = {"bending": bending_energy(g.H, g.weights) if c["bending"] else 0.0,
            "tension": float(terms.tension.energy(g.area, area0)),
            "gravity": gravitational_energy(g.volume, g.centroid, g.up, 3.0)}
    if c["es"] is not None:
        want["electrostatic"] = electrostatic_energy(g.height, g.normal_z, g.weights,
                                                     c["es"].psi_ie, c["es"].kappa_ie)
    assert {k: e[k] for k in want} == want
    assert e["total"] == float(sum(want.values()))
    assert e["conservative"] == (c["es"] is None)


def test_every_registered_force_follows_the_protocol():
    assert list(FORCES)[:4] == ["bending", "tension", "gravity", "electrostatics"]
    g = axi_geometry()
    for name, cls in FORCES.items():
        assert cls.name == name
        if cls.table:
            # its table is part of the layout, with its keys and its ranges
            assert set(cls.keys(True)) | set(cls.keys(False)) == set(TABLES[name])
            assert all(key in RANGES for key in cls.ranges)
    terms = Scene.preset("paper-charged").terms()
    for force in terms.forces:
        assert isinstance(force, Force)
        q, vector = force.traction(g, g.area)
        assert q is None or q.shape == (g.H.size,)
        assert vector is None or vector.shape == g.normals.shape
        assert math.isfinite(force.stiffness(g, 10.0)) and force.stiffness(g, 10.0) >= 0
        assert force.contact_gap == 0.0


def test_stiffness_and_contact_gap_of_the_terms():
    g = axi_geometry()
    es = Electrostatics(50.0, 10.0)
    terms = Terms(g0=3.0, wall=True, viscosity_ratio=1.0, electrostatics=es,
                  tension=EvansRawicz())
    k = 40.0
    # bending k^4 (flat membrane) plus the steepest slope psi kappa / 4 of the Derjaguin
    # pressure; tension and gravity are far below at this k and left out
    assert terms.stiffness(g, k) == pytest.approx(k**4 + 0.25 * 50.0 * 10.0, rel=1e-15)
    h = np.linspace(0.0, 2.0, 20001)
    slope = np.max(np.abs(np.gradient(derjaguin_pressure(h, 50.0, 10.0), h)))
    assert slope == pytest.approx(0.25 * 50.0 * 10.0, rel=1e-4)
    assert terms.contact_gap == 0.0
    assert dataclasses.replace(terms, bending=False).stiffness(g, k) == 0.25 * 50.0 * 10.0


def test_axi_stable_dt_is_the_bending_and_double_layer_limit():
    """The axi step limit reads the forces' stiffness: the numbers of the formula
    0.5/(k^3/g0 + psi kappa/(4 g0 k)) it had before, to the last bits."""
    from vesiclekit.axi.model import AxiModel
    for name in ("paper-charged", "paper-uncharged"):
        m = AxiModel(Scene.preset(name), 49)
        y = m.initial_state()
        k = math.pi / float(np.min(np.diff(m.geometry(y).arclength)))
        rate = k**3 / m.g0
        es = m.terms.electrostatics
        if es is not None:
            rate += 0.25 * es.psi_ie * es.kappa_ie / (m.g0 * k)
        assert m.stable_dt(y) == pytest.approx(0.5 / rate, rel=1e-15)


def test_scene_tables_come_from_the_registry():
    s = Scene.preset("paper-charged")
    d = s.to_dict()
    assert {"tension", "electrostatics"} <= set(d) and "van_der_waals" not in d
    assert s.extra_forces == () and s.terms().extra_forces == ()
    for name, cls in FORCES.items():
        if cls.table and name in d:
            ctx = SceneContext(False, "a dimensionless scene", s.kappa_kT)
            assert cls.from_table(d[name], ctx) == s.force_value(cls)
    # a force that needs the wall is refused without one, naming it
    with pytest.raises(ValueError, match="electrostatics needs a wall"):
        Scene.from_dict({"vesicle": {"g0": 1.0}, "wall": {"present": False},
                         "electrostatics": {"kappa_ie": 10.0, "psi_ie": 1.0},
                         "start": {"height": 3.0}})
    # unknown keys in a force table are named with the allowed ones
    with pytest.raises(ValueError, match=r"'hamaker_j'.*allowed are hamaker_J"):
        Scene.from_dict({"vesicle": {"radius_um": 10.0}, "van_der_waals": {"hamaker_j": 1},
                         "start": {"height": 3.0}})
