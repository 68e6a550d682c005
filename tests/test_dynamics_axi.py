"""The run loop with the real axisymmetric model: physics checks of whole runs."""
from dataclasses import replace

import numpy as np
import pytest

from vesiclekit.exact import bart_settling_velocity
from vesiclekit.scene import Scene

pytest.importorskip("vesiclekit.axi.model")

from vesiclekit.dynamics.simulate import run_scene, simulate  # noqa: E402
from vesiclekit.dynamics.trajectory import Trajectory  # noqa: E402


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
