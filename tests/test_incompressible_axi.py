"""The incompressible membrane in the axisymmetric model: a tension field solved with the
flow (vesiclekit.axi.incompressible).  Checked against exact solutions (a rigid sphere in
free space and near a wall), by the conservation it enforces (the area of every material
element), by energy decay, and by the equilibrium it shares with the mobile membrane."""
import dataclasses

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from vesiclekit import exact
from vesiclekit.axi import model as axi_model
from vesiclekit.axi.incompressible import (element_areas, held_sphere_settling,
                                           material_drift)
from vesiclekit.axi.meridian import eval_odd
from vesiclekit.axi.model import AxiModel
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.physics.tension import IncompressibleMembrane
from vesiclekit.scene import Scene

# the charged presets' glass potential is past the linear double layer's range: said once
pytestmark = pytest.mark.filterwarnings("ignore:the glass potential")


def scene(model="incompressible", g0=21.0, height=3.0, lam=1.0, wall=True, **tension):
    s = Scene.from_dict({"name": "t", "vesicle": {"g0": g0}, "start": {"height": height},
                         "tension": {"model": model, **tension}})
    return s.replace(viscosity_ratio=lam, wall=wall)


def incompressible(s):
    """The scene ``s`` with its tension law made incompressible (same parameters)."""
    return s.replace(tension=IncompressibleMembrane(**dataclasses.asdict(s.tension)))


def stokes_speed(lam):
    """A rigid sphere's settling speed in free space, units R0/t0 (t0 = mu (1+lam)/(drho g R0))."""
    return 2.0 / 9.0 * (1.0 + lam)


# -- free space: the rigid sphere --------------------------------------------------------------
@pytest.mark.parametrize("lam", [1.0, 4.0])
def test_free_sphere_settles_as_a_rigid_sphere_with_a_cos_theta_tension(lam):
    """No wall: the incompressible sphere moves as a rigid body at the Stokes speed, its
    surface at rest in its own frame, its tension Sigma - (g0/3) cos(theta); the mobile
    membrane of the same scene settles at Hadamard-Rybczynski's speed (6/5 of it at lam = 1)."""
    g0 = 21.0
    m = AxiModel(scene(g0=g0, lam=lam, wall=False), resolution=25)
    ev = m.evaluate(m.initial_state())
    g = ev.geometry
    U = m.centroid_velocity(ev)
    assert U == pytest.approx(-stokes_speed(lam), rel=1e-8)
    assert np.abs(ev.velocity - [U, 0.0]).max() < 1e-8          # rigid: u = U e_x
    cos_theta = g.height - g.centroid[0]
    field = ev.traction.field
    np.testing.assert_allclose(field - ev.traction.sigma, -g0 / 3.0 * cos_theta,
                               atol=1e-8 * g0)
    mobile = AxiModel(scene("evans-rawicz", g0=g0, lam=lam, wall=False), resolution=25)
    Um = mobile.centroid_velocity(mobile.evaluate(mobile.initial_state()))
    assert Um == pytest.approx(-exact.hadamard_rybczynski(lam), rel=1e-8)
    assert Um / U == pytest.approx(3 * (1 + lam) / (2 + 3 * lam), rel=1e-8)


# -- near the wall: Brenner --------------------------------------------------------------------
@pytest.mark.parametrize("lam", [1.0, 4.0])
def test_held_sphere_near_the_wall_settles_at_brenners_speed(lam):
    """A sphere held spherical whose membrane cannot dilate locally moves rigidly: Brenner's
    speed at every height, converging with the node count (at a gap of 0.1 from 6e-5 at 25
    nodes to 2e-9 at 49)."""
    errors = {}
    for h in (1.1, 1.25, 1.5, 2.0, 3.0):
        exact_u = -stokes_speed(lam) / exact.brenner_drag(h)
        for N in (25, 49):
            U, _, _ = held_sphere_settling(h, N, lam)
            errors[h, N] = abs(U / exact_u - 1.0)
    assert max(errors.values()) < 2e-4
    assert max(e for (h, N), e in errors.items() if N == 49) < 1e-8
    assert errors[1.1, 49] < 1e-3 * errors[1.1, 25]


def test_sedimenting_vesicle_follows_brenner_and_the_mobile_one_bart():
    """A light vesicle (g0 = 0.05: it stays spherical to ~1e-4) settling from h = 3.2:
    the incompressible membrane follows Brenner's rigid sphere, the mobile one Bart's drop
    (both to 1e-3 at every recorded state after t = 0.5), the energy never rises, and the field's range
    is in the trajectory and the summary."""
    runs = {}
    for model, law in (("incompressible", exact.brenner_drag), ("evans-rawicz", None)):
        s, tr = simulate(scene(model, g0=0.05, height=3.2), "axi", resolution=25, t_end=6.0)
        assert s["status"] == "end_time", s
        after = tr.t > 0.5         # past the start's transient (the shape adjusting)
        h, v = tr.centroid_height[after], tr.velocity[after]
        assert h.min() < 2.0
        if law is not None:
            ref = np.array([-stokes_speed(1.0) / law(x) for x in h])
        else:
            ref = np.array([-exact.bart_settling_velocity(x, 1.0) for x in h])
        np.testing.assert_allclose(v, ref, rtol=1e-3)
        assert np.all(np.diff(tr.energy) <= 1e-10 * np.abs(tr.energy[1:]))
        runs[model] = (s, tr)
    s, tr = runs["incompressible"]
    assert "tension_min" in tr.keys() and s["tension_min"] == pytest.approx(tr.tension_min[-1])
    # the field's range: about 2 g0/3, the rigid sphere's
    assert s["tension_max"] - s["tension_min"] == pytest.approx(2 * 0.05 / 3, rel=0.1)
    assert "tension_min" not in runs["evans-rawicz"][1].keys()
    assert "tension_min" not in runs["evans-rawicz"][0]


# -- conservation --------------------------------------------------------------------------------
def _material_area_change(model_name, T=0.5, N=25):
    """Largest change of a material element's share of the area over a sedimentation
    (h = 2 to a gap of about 0.9, g0 = 1), the material points advected with the membrane
    velocity (:func:`material_drift`) together with the nodes (LSODA, rtol 1e-8)."""
    m = AxiModel(scene(model_name, g0=1.0, height=2.0), resolution=N)
    y0 = m.initial_state()
    t0 = m.geometry(y0).t.copy()

    def rhs(t, z):
        ev = m.evaluate(z[:2 * N])
        g = ev.geometry
        drift = material_drift(g, ev.velocity, ev.dydt.reshape(N, 2))
        return np.concatenate([ev.dydt, eval_odd(g.spectral["Aodd"] @ drift, z[2 * N:])])

    sol = solve_ivp(rhs, (0.0, T), np.concatenate([y0, t0]), method="LSODA", rtol=1e-8,
                    atol=1e-10)
    assert sol.status == 0
    z = sol.y[:, -1]
    g0, g1 = m.geometry(y0), m.geometry(z[:2 * N])
    share0 = element_areas(g0, t0) / g0.area
    share1 = element_areas(g1, z[2 * N:]) / g1.area
    return float(np.max(np.abs(share1 / share0 - 1.0))), g1.area / g0.area - 1.0


def test_every_material_element_keeps_its_share_of_the_area():
    """The incompressible membrane keeps each material element's share of the area to the
    integrator's tolerance (the reservoir's dilation is uniform); the mobile one lets the
    surface flow from the bottom to the top, by 20% in the same sedimentation."""
    local, total = _material_area_change("incompressible")
    assert total > 1e-5                   # the area did change (the reservoir gave some)
    assert local < 1e-7
    mobile, _ = _material_area_change("evans-rawicz")
    assert mobile > 0.05


# -- the equilibrium ----------------------------------------------------------------------------
def test_equilibrium_gap_is_the_same_for_both_membranes():
    """The charged vesicle at rest is a force balance, which holds whether the membrane can
    flow or not: from h = 1.5 both models come to rest at the same gap (to 1e-5, the
    equilibrium test's tolerance; 33 nodes), the field uniform there."""
    sc = Scene.preset("paper-charged").replace(start_height=1.5)
    gaps = {}
    for name, s in (("mobile", sc), ("incompressible", incompressible(sc))):
        summary, tr = simulate(s, "axi", resolution=33)
        assert summary["status"] == "equilibrium", summary
        assert abs(summary["force_balance"]) < 1e-5
        gaps[name] = summary["gap"]
    assert gaps["incompressible"] == pytest.approx(gaps["mobile"], abs=1e-5)
    assert summary["tension_max"] - summary["tension_min"] < 1e-4 * summary["tension"]
    assert summary["tension_min"] <= summary["tension"] <= summary["tension_max"]
    # while it fell the field was far from uniform (the weight is carried by it)
    assert np.max(tr.tension_max - tr.tension_min) > 1.0


@pytest.mark.slow
def test_paper_charged_from_seven_radii_rests_at_the_mobile_gap():
    """The preset's whole approach, from h = 7: the same equilibrium gap for both."""
    sc = Scene.preset("paper-charged")
    s1, _ = simulate(sc, "axi")
    s2, _ = simulate(incompressible(sc), "axi")
    assert s1["status"] == s2["status"] == "equilibrium"
    assert s2["gap"] == pytest.approx(s1["gap"], abs=1e-5)


def test_a_draining_film_is_remeshed_with_the_field():
    """The uncharged vesicle from h = 1.1: the film thins to a gap of 0.06, the nodes are
    redistributed to cluster at it, and every saved state stays a trusted shape, at its
    volume, with an energy that never rises."""
    sc = incompressible(Scene.preset("paper-uncharged").replace(start_height=1.1))
    m = AxiModel(sc, resolution=33)
    s, tr = simulate(sc, "axi", model=m, t_end=6.0)
    assert s["status"] == "end_time", s
    assert s["gap"] < 0.07 and m.layout_version > 0
    assert abs(s["volume_error"]) < 1e-10
    assert np.all(np.diff(tr.energy) <= 1e-10 * np.abs(tr.energy[1:]))
    for y in tr.shapes:
        assert m.shape_problem(m.geometry(y.ravel())) == ""
    assert np.all(tr.tension_min < tr.tension) and np.all(tr.tension < tr.tension_max)


# -- the stiff stepper, checkpoints, the mobile path -------------------------------------------
def test_jacobian_matches_finite_differences():
    """The frozen constrained mobility holds the stiff part of the incompressible rhs."""
    sc = incompressible(Scene.preset("paper-charged").replace(start_height=1.4))
    m = AxiModel(sc, resolution=25)
    y = m.initial_state()
    J = m.jacobian(0.0, y)
    for j in (6, 20, 31):
        e = 1e-6
        yp, ym = y.copy(), y.copy()
        yp[j] += e
        ym[j] -= e
        col = (m.rhs(0, yp) - m.rhs(0, ym)) / (2 * e)
        assert np.abs(col - J[:, j]).max() < 3e-2 * np.abs(col).max()
    g = m.geometry(y)
    d = (np.cos(16 * g.t)[:, None] * g.normals).ravel()
    e = 1e-7
    col = (m.rhs(0, y + e * d) - m.rhs(0, y - e * d)) / (2 * e)
    assert np.abs(col - J @ d).max() < 3e-3 * np.abs(col).max()


class Interrupted(AxiModel):
    """The incompressible model, interrupted by Ctrl-C at its ``stop_at``-th evaluation."""
    stop_at = 30

    def _compute(self, y):
        if self.n_evaluations >= self.stop_at:
            raise KeyboardInterrupt
        return super()._compute(y)


def test_an_interrupted_run_resumes_from_its_checkpoint(tmp_path):
    s = scene(g0=21.0, height=2.0)
    s = s.replace(numerics=dataclasses.replace(s.numerics, t_end=1.0))
    straight, tr0 = simulate(s, "axi", resolution=25)
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        simulate(s, "axi", model=Interrupted(s, resolution=25), out=out)
    from vesiclekit.dynamics.trajectory import Trajectory
    ck = Trajectory.load(out / "checkpoint.npz")
    assert 0.0 < ck.t[-1] < 1.0 and "tension_max" in ck.keys()
    resumed, tr = simulate(s, "axi", resolution=25, out=out, resume=True)
    assert resumed["resumed"] and resumed["status"] == "end_time"
    assert resumed["centroid_height"] == pytest.approx(straight["centroid_height"], abs=1e-6)
    assert resumed["tension_max"] == pytest.approx(straight["tension_max"], rel=1e-4)
    assert len(tr.tension_min) == len(tr.t)


def test_a_mobile_scene_computes_nothing_of_the_field(monkeypatch):
    """Without the incompressible law the model never builds a tension field, and its rhs
    and Jacobian mobility are the solver's, bit for bit."""
    def refuse(*args, **kw):
        raise AssertionError("a tension field was built for a mobile membrane")
    monkeypatch.setattr(axi_model, "TensionField", refuse)
    sc = Scene.preset("paper-charged").replace(start_height=1.4)
    m = AxiModel(sc, resolution=25)
    y = m.initial_state()
    ev = m.evaluate(y)
    m.jacobian(0.0, y)
    assert m.extra_diagnostics(y, ev) == {}
    g = m.geometry(y)
    from vesiclekit.physics.tractions import membrane_traction
    u = m.solver.velocity(g, membrane_traction(g, m.terms, m.area0).scaled(1.0 / m.g0))
    np.testing.assert_array_equal(ev.velocity, u)
    M = m.solver.single_layer_matrix(g).reshape(2 * m.N, 2 * m.N)
    np.testing.assert_array_equal(m._frozen_mobility(g), M)


def test_other_models_still_refuse_a_tension_field():
    """The flag is the axi model's: the base class keeps refusing the law."""
    from vesiclekit.dynamics.base import MembraneModel
    from vesiclekit.errors import ParameterError
    assert AxiModel.local_tension and not MembraneModel.local_tension
    with pytest.raises(ParameterError, match="incompressible"):
        MembraneModel(scene())
