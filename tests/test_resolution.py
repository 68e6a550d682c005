"""The resolution a run uses when none is given: the solver's default, or what the scene needs."""
import dataclasses
import warnings

import pytest

from vesiclekit import solvers
from vesiclekit.axi.model import minimum_resolution
from vesiclekit.dynamics.models import make_model
from vesiclekit.scene import Scene


def _from_sweep(radius_um, debye_nm):
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    point = {"radius_um": radius_um}
    if debye_nm is None:
        point["charged"] = False
    else:
        point["debye_nm"] = debye_nm
    return Scene.from_dict(point_scene_dict(load_scene_dict("paper-charged"), point))


def test_default_scene_keeps_the_default():
    sc = Scene.preset("paper-charged")
    assert minimum_resolution(sc) <= solvers.default_resolution("axi")
    assert solvers.choose_resolution("axi", sc) == solvers.default_resolution("axi") == 49


@pytest.mark.parametrize("radius_um, need", [(21.0, 50), (32.4, 61), (50.0, 76)])
def test_thin_debye_layer_under_a_large_vesicle_gets_more_nodes(radius_um, need):
    sc = _from_sweep(radius_um, 5.5)
    assert minimum_resolution(sc) == need
    assert solvers.choose_resolution("axi", sc) == need
    # the model built with no resolution is built at it, and does not warn
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = make_model("axi", sc)
    assert model.resolution == need and model.N == need


def test_light_or_uncharged_vesicles_keep_the_default():
    for sc in (_from_sweep(13.6, 5.5), _from_sweep(50.0, 214.0), _from_sweep(50.0, None)):
        assert minimum_resolution(sc) < 49
        assert solvers.choose_resolution("axi", sc) == 49


def test_an_explicit_resolution_is_used_as_given_with_the_warning():
    sc = _from_sweep(50.0, 5.5)
    assert solvers.choose_resolution("axi", sc, 49) == 49
    with pytest.warns(UserWarning, match="resolution >= 76"):
        model = make_model("axi", sc, 49)
    assert model.N == 49
    # a scene's own numerics.resolution is asked for too
    sc33 = sc.replace(numerics=dataclasses.replace(sc.numerics, resolution=33))
    assert solvers.choose_resolution("axi", sc33) == 33


def test_the_choice_is_capped_by_the_solver_range(monkeypatch):
    sc = _from_sweep(50.0, 5.5)
    entry = solvers.SOLVERS["axi"]
    monkeypatch.setitem(solvers.SOLVERS, "axi",
                        dataclasses.replace(entry, resolution_range=(9, 60)))
    assert solvers.choose_resolution("axi", sc) == 60


def test_3d_keeps_its_level_when_its_graded_default_resolves_the_film():
    # a uniform icosphere would need level 3 under the flattened patch of a 50 um
    # vesicle; given no level the model grades its mesh toward the film instead
    sc = _from_sweep(50.0, 5.5)
    assert solvers.minimum_resolution("3d", sc) == 3
    assert solvers.choose_resolution("3d", sc) == solvers.default_resolution("3d")


def test_sweep_tasks_carry_the_chosen_resolution_and_keep_old_keys():
    from vesiclekit.sweep import Sweep, _fingerprint, make_tasks
    sw = Sweep.from_dict({"name": "res", "base": "paper-charged",
                          "grid": {"radius_um": [10.0, 50.0], "debye_nm": [5.5]}})
    t10, t50 = make_tasks(sw)
    assert t10["resolution"] is None and t10["resolution_used"] == 49
    assert t50["resolution"] is None and t50["resolution_used"] == 76
    # a point at the default has the key of a task that names no resolution at all
    bare = {k: v for k, v in t10.items() if k not in ("key", "resolution_used")}
    assert t10["key"] == _fingerprint(bare)
    # a point that needs more nodes is another run than one at the default
    bare50 = {k: v for k, v in t50.items() if k not in ("key", "resolution_used")}
    assert t50["key"] != _fingerprint(bare50)
    # an explicit resolution wins, and is the key as before
    sw49 = Sweep.from_dict({"name": "res", "base": "paper-charged", "resolution": 49,
                            "grid": {"radius_um": [50.0], "debye_nm": [5.5]}})
    (t,) = make_tasks(sw49)
    assert t["resolution_used"] == 49


def test_sweep_row_records_the_chosen_resolution(tmp_path):
    from vesiclekit.sweep import run_sweep
    rows = run_sweep({"name": "res", "base": "paper-charged", "wall_time_s": 3.0,
                      "grid": {"radius_um": [50.0], "debye_nm": [5.5]}},
                     out=tmp_path, workers=1, progress=False)
    (row,) = rows
    assert row["resolution"] == 76, row
    assert row["status"] in ("timeout", "equilibrium"), row


def test_a_3d_run_given_no_level_keeps_the_models_own_default_the_graded_mesh():
    # the 3D model grades its mesh only when no level is asked for: the registry's
    # choice must not turn "nothing asked" into an explicit level 3
    sc = Scene.preset("paper-screened")
    graded = make_model("3d", sc)
    assert graded.refinement is not None and graded.mesh0.n_vertices > 642
    uniform = make_model("3d", sc, resolution=3)
    assert uniform.refinement is None and uniform.mesh0.n_vertices == 642
