"""The 3D film resolution, resume exactness, bursts of the tangential modes, and a resolved
time to rest (the 3D model's resolution floor, the checkpoint's integrator and model state,
the equilibrium test's physical speeds)."""
import tempfile

import numpy as np
import pytest
from recorders import interrupt_at

from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Scene


def _deflated(v=0.95):
    d = Scene.preset("paper-charged").to_dict()
    d["vesicle"]["reduced_volume"] = v
    return Scene.from_dict(d)


@pytest.mark.parametrize("solver, resolution", [("3d", 2), ("axi", 33)])
def test_an_interrupted_run_resumes_as_the_uninterrupted_one(solver, resolution):
    # the frozen Jacobian (where it was formed, its age, the step of its W), the step
    # controller's last error and the stabiliser's warm start are in the checkpoint: the
    # resumed run takes the same steps to round-off
    sc = _deflated()
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        s1, tr1 = simulate(sc, solver, out=a, resolution=resolution, t_end=3.0)
        with pytest.raises(KeyboardInterrupt):
            simulate(sc, solver, out=b, resolution=resolution, t_end=3.0,
                     trackers=[interrupt_at(1.5)])
        s2, tr2 = simulate(sc, solver, out=b, resolution=resolution, t_end=3.0, resume=True)
    assert s2["resumed"] and s1["status"] == s2["status"] == "end_time"
    assert s1["steps"] == s2["steps"]
    diff = np.abs(np.asarray(tr1.shapes[-1]) - np.asarray(tr2.shapes[-1])).max()
    assert diff < 1e-10
    assert abs(s1["gap"] - s2["gap"]) < 1e-10


# -- the film a uniform 3D mesh resolves ------------------------------------------------------
def _point(radius_um, debye_nm, height=None):
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    d = point_scene_dict(load_scene_dict("paper-charged"),
                         {"radius_um": radius_um, "debye_nm": debye_nm})
    if height is not None:
        d["start"]["height"] = height
    return Scene.from_dict(d)


def test_the_flattened_patch_estimate_follows_the_weight():
    from vesiclekit.tri.sizing import contact_patch_radius
    # a 1 um vesicle is far lighter than 2 pi kappa_b/R0: bending keeps it round
    assert contact_patch_radius(_point(1.0, 2.0).terms()) == 0.0
    # a 40 um one flattens a patch of ~0.5 R0 (the axisymmetric rest shape at 100 nm is
    # within 1e-4 R0 of flat out to r = 0.3 and leaves the 0.015 R0 layer at r = 0.5)
    a = contact_patch_radius(_point(40.0, 100.0).terms())
    assert 0.4 < a < 0.6
    # heavier flattens more, lighter less
    assert contact_patch_radius(_point(10.0, 100.0).terms()) < a


@pytest.mark.filterwarnings("ignore::vesiclekit.physics.double_layer.LinearDoubleLayerWarning")
def test_a_coarse_uniform_mesh_under_a_flattened_film_warns():
    import warnings

    from vesiclekit import solvers
    from vesiclekit.dynamics.models import make_model
    heavy = _point(40.0, 100.0)
    lights = (_point(1.0, 2.0), Scene.preset("paper-charged"))
    # level 2 ends 7 % below the converged gap there; level 3 agrees with the axi gap
    assert solvers.minimum_resolution("3d", heavy) == 3
    with pytest.warns(UserWarning, match=r"resolution = 2 .*resolution >= 3"):
        make_model("3d", heavy, 2)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        assert make_model("3d", heavy, 3).resolution == 3
        # given no level the model grades its mesh toward the film and the run keeps
        # the default level (its coarse edge)
        model = make_model("3d", heavy)
        assert model.refinement is not None and model.resolution == 3
        assert solvers.choose_resolution("3d", heavy) == 3
        # round films are integrated on the curved patches: level 2 places the gap of a
        # 1 um vesicle at 2 nm (-0.2 %) and of the paper's (-0.18 %)
        for light in lights:
            assert solvers.minimum_resolution("3d", light) == 2
            make_model("3d", light, 2)


# -- a state at rest is not held off by a parked step ----------------------------------------
def test_the_sway_guard_keeps_the_step_below_the_parked_one():
    from vesiclekit.dynamics.integrators import SwayGuard
    g = SwayGuard(8)
    step = np.array([1.0, -0.5])
    for k in range(9):   # reversing increments at dt = 1: parked
        parked = g.parked(step * (-1) ** k, 1.0)
    assert parked and g.cap == 0.5
    drift = np.array([1.0, 1.0])
    caps = [g.cap]
    for _ in range(300):   # a quiet stretch: the cap grows back, but not onto the limit
        g.parked(drift, min(g.cap, 1.0))
        caps.append(g.cap)
    assert max(caps) < 0.95 and caps[-1] > 0.8


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::vesiclekit.physics.double_layer.LinearDoubleLayerWarning")
def test_a_light_vesicle_at_rest_in_3d_ends_as_an_equilibrium():
    # 1 um, Debye 2 nm, level 2: the step controller used to climb back onto the stability
    # limit of the frozen W every 1.6 t0, each burst of node speeds (7e-3) resetting the
    # equilibrium window, and the run never ended
    s, _ = simulate(_point(1.0, 2.0, height=1.045), "3d", resolution=2, t_end=40.0)
    assert s["status"] == "equilibrium" and s["t_final"] < 20.0
    assert abs(s["gap"] - 0.0381623) < 1e-6


# -- a time to rest is resolved or flagged ----------------------------------------------------
def test_settled_at_is_where_the_shape_stops_changing():
    from vesiclekit.dynamics.events import rest_time, settled_at
    t = np.linspace(0.0, 100.0, 101)
    z = 1.0 + np.exp(-t / 2.0)                   # at rest (within 5e-5) from t = 20
    assert settled_at(t, z, None, 5e-5) == 20.0
    assert rest_time(t[:31], z[:31], None, np.ones(31), 1e-5, 5.0)["rest_time_resolved"]
    # the test passed at t = 100, long after: the time is a bound, not a result
    late = rest_time(t, z, None, np.ones(101), 1e-5, 5.0)
    assert late == {"settled_at": 20.0, "rest_time_resolved": False}


@pytest.mark.filterwarnings("ignore::vesiclekit.physics.double_layer.LinearDoubleLayerWarning")
def test_a_coarse_meridian_flags_its_time_to_rest():
    # 12 um at 25 nodes: the shape is at rest from t = 21 (as at 49 and 97 nodes), but its
    # nodes slide along the stationary curve at ~5e-5 and the averaged test passes only at
    # t = 310; 49 nodes pass at t = 28.8
    sc = _point(12.0, 214.0)
    coarse, _ = simulate(sc, "axi", resolution=25)
    fine, _ = simulate(sc, "axi", resolution=49)
    assert coarse["status"] == fine["status"] == "equilibrium"
    assert fine["rest_time_resolved"] is True and coarse["rest_time_resolved"] is False
    assert "bounds the time to rest" in coarse["message"]
    assert abs(coarse["settled_at"] - fine["settled_at"]) < 1.0
    assert fine["t_final"] - fine["settled_at"] < 10.0


@pytest.mark.filterwarnings("ignore::vesiclekit.physics.double_layer.LinearDoubleLayerWarning")
def test_a_resumed_run_passes_the_averaged_test_when_the_uninterrupted_one_does():
    # the averaged test's window (anchor state, force impulse) is in the checkpoint
    sc = _point(12.0, 214.0)
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        s1, _ = simulate(sc, "axi", out=a, resolution=25)
        with pytest.raises(KeyboardInterrupt):
            simulate(sc, "axi", out=b, resolution=25, trackers=[interrupt_at(300.0)])
        s2, _ = simulate(sc, "axi", out=b, resolution=25, resume=True)
    assert s1["equilibrium_test"] == s2["equilibrium_test"] == "averaged"
    assert s1["t_final"] == s2["t_final"] and s1["steps"] == s2["steps"]
