"""The model protocol, run over every registered solver.

Whatever geometry a solver uses, its model, geometry and Stokes solver must satisfy the
Protocols of :mod:`vesiclekit.protocols`, step a small charged case with finite
diagnostics, refuse a state through the wall (or within a force's contact gap) as a
contact, refuse non-finite states as step failures, and keep the volume through
``remesh`` and ``correct``.  A new solver in :data:`vesiclekit.solvers.SOLVERS` is
tested here without a line added.
"""
import math

import numpy as np
import pytest

from vesiclekit import solvers
from vesiclekit.dynamics.base import MembraneModel
from vesiclekit.dynamics.models import make_model
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.dynamics.trajectory import DIAGNOSTICS
from vesiclekit.errors import ContactError, ParameterError, StepFailure
from vesiclekit.protocols import Geometry, Model, ModelHooks, StokesSolver
from vesiclekit.scene import Scene

#: a small but resolving case per solver (axi: meridian nodes; 3d: icosphere level)
SMALL = {"axi": 49, "3d": 2}
NAMES = list(solvers.SOLVERS)


def small_resolution(name):
    return SMALL.get(name, solvers.SOLVERS[name].default_resolution)


_MODELS = {}


def model_of(name):
    """One model per solver on the charged paper scene near the wall (shared: building
    the 3D model compiles and fits)."""
    if name not in _MODELS:
        scene = Scene.preset("paper-charged").replace(start_height=1.6)
        _MODELS[name] = (scene, make_model(name, scene, small_resolution(name)))
    return _MODELS[name]


class _WithContactGap:
    """The scene's terms with a contact gap (as a van der Waals force would set)."""

    def __init__(self, terms, gap):
        self._terms, self.contact_gap = terms, gap

    def __getattr__(self, name):
        return getattr(self._terms, name)


def test_every_solver_is_tested_here():
    assert set(SMALL) == set(solvers.SOLVERS)


@pytest.mark.parametrize("name", NAMES)
def test_registry_entry_is_what_the_modules_use(name):
    entry = solvers.get(name)
    cls = entry.model_class()
    assert issubclass(cls, MembraneModel)
    module = entry.validation_module()
    assert tuple(module.CASES) == entry.cases
    assert module.DEFAULT_RESOLUTION == entry.default_resolution
    assert __import__(cls.__module__, fromlist=["x"]).DEFAULT_RESOLUTION == \
        entry.default_resolution
    lo, hi = entry.resolution_range
    assert lo <= entry.default_resolution <= hi
    # every option of the constructor has a default: a scene may leave any of them out
    opts = solvers.options(name)
    assert opts and all(v is not __import__("inspect").Parameter.empty for v in opts.values())


def test_unknown_solver_is_refused_with_the_choices():
    with pytest.raises(ParameterError, match="axi, 3d"):
        solvers.get("bem")


@pytest.mark.parametrize("name", NAMES)
def test_model_geometry_and_solver_satisfy_the_protocols(name):
    scene, model = model_of(name)
    assert isinstance(model, Model) and isinstance(model, ModelHooks)
    assert isinstance(model.solver, StokesSolver)
    y0 = model.initial_state()
    g = model.geometry(y0)
    assert isinstance(g, Geometry)
    # one meaning of each name: n is the number of nodes, up points away from the wall
    shape = model.shape(y0)
    assert g.n == len(g.points) == len(shape) == len(g.weights) == y0.size // shape.shape[1]
    np.testing.assert_allclose(g.height, g.points @ g.up)
    np.testing.assert_allclose(g.normal_z, g.normals @ g.up)
    assert g.min_height == pytest.approx(scene.start_height - 1.0, abs=2e-3)
    assert g.integrate(np.ones(g.n)) == pytest.approx(g.area, rel=1e-3)
    assert g.area == pytest.approx(4 * math.pi, rel=3e-2)     # flat triangles at level 2: -2%
    assert g.reduced_volume == pytest.approx(1.0, abs=1e-2)
    assert np.mean(g.H) == pytest.approx(1.0, rel=2e-2)          # outward normals, H = 1
    assert model.resolution == small_resolution(name)
    assert model.stable_dt(y0) > 0 and model.dt_limit(y0) > 0
    speeds = model.node_speed(model.rhs(0.0, y0))
    assert speeds.shape == (g.n,) and np.all(np.isfinite(speeds))


@pytest.mark.parametrize("name", NAMES)
def test_a_few_steps_with_finite_diagnostics(name):
    scene, model = model_of(name)
    summary, traj = simulate(scene.replace(numerics={"t_end": 0.02}), name,
                             resolution=small_resolution(name))
    assert summary["status"] == "end_time", summary
    assert summary["steps"] >= 2 and len(traj) == summary["steps"] + 1
    d = model.diagnostics(0.0, model.initial_state())
    assert set(DIAGNOSTICS) <= set(d)
    for k, v in d.items():
        assert math.isfinite(float(v)), k
    for k in DIAGNOSTICS:
        assert np.all(np.isfinite(traj[k])), k
    # the geometry's own diagnostics reach the trajectory as series
    for k in set(d) - set(DIAGNOSTICS):
        assert k in traj.model_series and np.all(np.isfinite(traj[k])), k
    assert traj["velocity"][-1] < 0                                 # settling
    assert abs(traj["volume_error"]).max() < 1e-6


@pytest.mark.parametrize("name", NAMES)
def test_check_refuses_the_wall_and_non_finite_states(name):
    scene, model = model_of(name)
    y0 = model.initial_state()
    model.check(y0)
    k = model.height_axis
    through = model.shape(y0)
    through[:, k] -= scene.start_height - 0.5          # the bottom half through the wall
    with pytest.raises(ContactError, match="wall"):
        model.check(through.ravel())
    bad = y0.copy()
    bad[3] = np.nan
    with pytest.raises(StepFailure, match="non-finite"):
        model.check(bad)
    with pytest.raises(StepFailure):
        model.rhs(0.0, bad)


@pytest.mark.parametrize("name", NAMES)
def test_contact_gap_of_a_force_comes_before_the_resolution_checks(name, monkeypatch):
    scene, model = model_of(name)
    y0 = model.initial_state()
    k = model.height_axis
    near = model.shape(y0)
    near[:, k] -= near[:, k].min() - 1e-5              # lowest node 1e-5 above the wall
    monkeypatch.setattr(model, "terms", _WithContactGap(model.terms, 1e-3))
    with pytest.raises(ContactError, match="contact gap") as err:
        model.check(near.ravel())
    assert err.value.gap == pytest.approx(1e-5)
    model.check(y0)                                     # far from the wall: no contact


@pytest.mark.parametrize("name", NAMES)
def test_remesh_and_correct_keep_the_volume(name):
    scene, model = model_of(name)
    y0 = model.initial_state()
    g0 = model.geometry(y0)
    c = g0.centroid
    x = model.shape(y0)
    x = c + (x - c) * (1.0 + 1e-5)                      # volume up by 3e-5
    y = model.correct(model.remesh(x.ravel()))
    assert abs(model.geometry(y).volume - model.volume0) <= 10 * model.volume_rtol * \
        model.volume0
    # a drift beyond what one step may do is refused, not corrected
    x = c + (model.shape(y0) - c) * 1.05
    with pytest.raises(StepFailure, match="volume drifted"):
        model.correct(x.ravel())
    y = model.remesh(y0)
    assert model.geometry(y).volume == pytest.approx(model.volume0, rel=1e-4)


@pytest.mark.parametrize("name", NAMES)
def test_scene_solver_options_reach_the_model(name):
    opts = solvers.options(name)
    key, default = next((k, v) for k, v in opts.items()
                        if isinstance(v, (int, float)) and not isinstance(v, bool))
    value = default * 2
    scene = Scene.preset("paper-charged").replace(start_height=1.6,
                                                  solver={name: {key: value}})
    model = make_model(name, scene, small_resolution(name))
    assert value in (getattr(model, key, None), getattr(model.solver, key, None))
    with pytest.raises(ParameterError, match=f"solver.{name}.no_such_option"):
        scene.replace(solver={name: {"no_such_option": 1}})
    with pytest.raises(ParameterError, match="no_such_option is not an option"):
        make_model(name, scene, small_resolution(name), no_such_option=1)
