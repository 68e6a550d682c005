"""The run loop with the real axisymmetric model: physics checks of whole runs."""
import warnings
from dataclasses import replace

import numpy as np
import pytest

from vesiclekit.exact import bart_settling_velocity
from vesiclekit.dynamics.simulate import run_scene, simulate
from vesiclekit.dynamics.trajectory import Trajectory
from vesiclekit.scene import Scene


def scene_with(name, **numerics):
    s = Scene.preset(name)
    return replace(s, numerics=replace(s.numerics, **numerics))


def test_stiff_drop_early_settling_follows_bart_and_integrators_agree():
    """A stiff vesicle far from the wall settles like Bart's lambda = 1 drop, at every
    accepted step; the stiff integrators ros34 and ros2 agree on where it is at t = 2."""
    heights = {}
    for integ in ("ros34", "ros2"):
        s, tr = simulate(scene_with("stiff-drop", integrator=integ), "axi", resolution=33,
                         t_end=2.0)
        assert s["status"] == "end_time" and s["t_final"] == pytest.approx(2.0)
        ub = np.array([bart_settling_velocity(h, 1.0) for h in tr.centroid_height[1:]])
        np.testing.assert_allclose(-tr.velocity[1:], ub, rtol=3e-4)
        assert abs(s["volume_error"]) < 1e-10
        heights[integ] = s["centroid_height"]
    assert heights["ros34"] == pytest.approx(heights["ros2"], abs=2e-5)


def test_axi_outputs_on_disk(tmp_path):
    out = tmp_path / "axi"
    summary = run_scene(scene_with("paper-charged", save_every=0.2), "axi", out=out,
                        resolution=33, progress=False, t_end=0.5)
    assert summary["status"] == "end_time" and summary["resolution"] == 33
    assert summary["integrator"] == "ros34"
    assert summary["gap_um"] == pytest.approx(10.0 * summary["gap"], rel=1e-9)
    tr = Trajectory.load(out / "trajectory.npz")
    assert tr.shapes.shape == (len(tr.shape_times), 33, 2)
    assert tr.shape_times[-1] == pytest.approx(0.5)
    assert "meridian_t" in tr.keys()
    # the saved meridian is the state: its lowest point is the recorded gap (nodes
    # resolve the bottom pole exactly for a sphere-like shape)
    assert tr.shapes[-1][:, 0].min() == pytest.approx(tr.gap[-1], abs=1e-6)


@pytest.mark.slow
def test_paper_charged_reaches_equilibrium_converged_in_time():
    """paper-charged from h = 7: equilibrium, volume kept, small strain, and the
    equilibrium gap independent of the time tolerance (1e-5 vs 1e-7) to 1e-7."""
    s1, tr = simulate(scene_with("paper-charged"), "axi")
    assert s1["status"] == "equilibrium", s1
    assert abs(s1["volume_error"]) < 1e-8
    assert 0 < s1["area_strain"] < 0.01
    assert s1["steps"] < 400
    s2, _ = simulate(scene_with("paper-charged", rtol=1e-7, atol=1e-10), "axi")
    assert s2["status"] == "equilibrium"
    assert s1["gap"] == pytest.approx(s2["gap"], abs=1e-7)
    assert np.all(np.diff(tr.centroid_height) < 1e-6)  # it settles, never bounces up


@pytest.mark.slow
def test_stiff_drop_follows_bart_between_h_5_and_1_5():
    """Issue 3's target: within 0.5 % of Bart's lambda = 1 curve for h in [1.5, 5]."""
    s, tr = simulate(scene_with("stiff-drop"), "axi", t_end=12.6)
    h = tr.centroid_height
    sel = (h >= 1.5) & (h <= 5.0)
    assert sel.sum() > 10
    ub = np.array([bart_settling_velocity(x, 1.0) for x in h[sel]])
    np.testing.assert_allclose(-tr.velocity[sel], ub, rtol=5e-3)


def test_paper_uncharged_film_is_remeshed_without_corrupting_the_shape():
    """paper-uncharged drains a dimpled film from t ~ 30 on: the remesh that clusters
    nodes at its rim once raised the area by 11.6% (tension 1.3e7, the run failed at
    t = 34.3 and reported that state).  Through t = 36 every accepted state keeps its
    area strain near the 0.47% that the tension law gives, and every saved shape passes
    the model's checks."""
    from vesiclekit.axi.model import AxiModel
    scene = Scene.preset("paper-uncharged")
    model = AxiModel(scene)
    s, tr = simulate(scene, "axi", model=model, t_end=36.0)
    assert s["status"] == "end_time", s
    assert s["gap"] < 0.02                              # the film has formed
    assert np.all(np.abs(tr.area_strain) < 0.006)
    assert np.all(tr.tension < 200.0)
    assert abs(s["volume_error"]) < 1e-10
    for y in tr.shapes:
        assert model.shape_problem(model.geometry(y.ravel())) == ""


def _lift_over_weight(model, y):
    """Electrostatic lift over weight from the separate tractions (not the diagnostic)."""
    from vesiclekit.physics.tractions import membrane_traction
    g = model.geometry(y)
    tr = membrane_traction(g, model.terms, model.area0, parts=True)
    up = g.normals[:, 0]
    return g.integrate(tr.parts["electrostatic"] * up) / -g.integrate(tr.parts["gravity"] * up)


def test_paper_charged_equilibrium_is_a_force_balance():
    """paper-charged ends at equilibrium at the gap it always had; there the net vertical
    membrane force vanishes (|F_z|/(g0 V) ~ 1e-6, far below equilibrium_force = 1e-4), and
    while the film drains it is the part of the weight the repulsion does not yet carry,
    lift/weight - 1, computed here from the separate tractions.  (Bending and tension
    integrate to zero on a closed surface; at single states just after a remesh their
    quadrature on 49 nodes leaves up to ~1 % of the weight, which the Stokes solve feels
    too and which relaxes within a few steps.)"""
    from vesiclekit.axi.model import AxiModel
    scene = scene_with("paper-charged")
    model = AxiModel(scene)
    s, tr = simulate(scene, "axi", model=model)
    assert s["status"] == "equilibrium", s
    assert s["gap"] == pytest.approx(0.24370918, abs=1e-6)
    assert abs(s["force_balance"]) < 1e-5
    assert s["message"] is None
    # far from the wall nothing but the fluid holds it up
    assert tr.force_balance[0] == pytest.approx(-1.0, abs=1e-9)
    draining = [i for i, t in enumerate(tr.shape_times)
                if -0.9 < np.interp(t, tr.t, tr.force_balance) < -1e-3]
    assert len(draining) >= 5
    close = 0
    for i in draining:
        k = int(np.argmin(np.abs(tr.t - tr.shape_times[i])))
        assert tr.t[k] == pytest.approx(tr.shape_times[i], abs=1e-12)
        expected = _lift_over_weight(model, tr.shapes[i].ravel()) - 1.0
        assert tr.force_balance[k] == pytest.approx(expected, abs=2e-2)
        close += abs(tr.force_balance[k] - expected) < 1e-4
    assert close >= 0.75 * len(draining)


@pytest.mark.slow
def test_large_screened_vesicle_drains_without_equilibrium():
    """R0 = 50 um, 5.5 nm Debye length: by t = 700 the film drains at a few 1e-6 R0/t0,
    below equilibrium_velocity, but the lubrication pressure still carries ~98 % of the
    weight.  It is not an equilibrium: the run ends at its end time and says why."""
    import tomllib
    from importlib import resources
    d = tomllib.loads(resources.files("vesiclekit.presets")
                      .joinpath("paper-screened.toml").read_text("utf-8"))
    d["vesicle"]["radius_um"] = 50.0
    scene = Scene.from_dict(d, name="screened-50")
    with warnings.catch_warnings():
        # the node count the solver chooses for this scene resolves its film: no warning
        warnings.simplefilter("error", UserWarning)
        s, tr = simulate(scene, "axi", t_end=700.0)
    assert s["status"] == "end_time" and s["ok"], s
    assert abs(s["velocity"]) < 1e-5
    assert -1.0 < s["force_balance"] < -0.9
    assert "film is still draining" in s["message"]


@pytest.mark.slow
def test_heavy_vesicle_falls_through_at_high_node_counts():
    """R0 = 50 um in 3 mM salt (Fig. 8) from 7 radii at 75 nodes, the count its layer asks
    for: the vesicle falls at 0.3 R0/t0 with its rear flattened.  With a fixed restoring
    tangential rate the nodes grew a tangential sawtooth from t ~ 10 (a rate of 2.7 per t0,
    fed by the nodes moving along their tilted normals) and the run failed at t = 11.9;
    with the rate following |u_n| / ds the curve stays resolved and the fall agrees with
    65 nodes."""
    from vesiclekit.axi.meridian import Meridian
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    scene = Scene.from_dict(point_scene_dict(load_scene_dict("paper-charged"), {
        "radius_um": 50.0, "salt_mM": 3.0, "start_height": 7.0}), name="fig8-salt-50um")
    heights = {}
    for n in (65, 75):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # 65: below minimum_resolution
            s, tr = simulate(scene, "axi", resolution=n, t_end=14.0)
        assert s["status"] == "end_time" and s["ok"], s
        assert s["gap"] < 1.0
        assert Meridian(tr.shapes[-1]).resolution_error < 1e-5
        heights[n] = s["centroid_height"]
    assert heights[75] == pytest.approx(heights[65], abs=1e-4)
