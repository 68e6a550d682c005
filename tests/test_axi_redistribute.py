"""A node redistribution of the meridian keeps the curve: its area and volume
(:func:`vesiclekit.axi.redistribute.conserve_area_volume`), and it is not taken when the
new nodes resolve the curve far worse than the current ones
(:meth:`vesiclekit.axi.clustering.NodeClustering.resolves_as_well`)."""
from __future__ import annotations

import pathlib

import numpy as np
import pytest

from vesiclekit.axi.meridian import Meridian
from vesiclekit.axi.redistribute import conserve_area_volume, height_weight

STATE = pathlib.Path(__file__).parent / "data" / "axi_film_r32.4um_debye5.5nm_t1823.85.txt"
TOL = 1e-13


def rel(a, b):
    return abs(a - b) / abs(b)


@pytest.fixture(scope="module")
def film():
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.scene import Scene
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    scene = Scene.from_dict(point_scene_dict(load_scene_dict("paper-charged"), {
        "radius_um": 32.4, "debye_nm": 5.5, "start_height": 3.0}))
    model = make_model("axi", scene, resolution=61)
    y = np.loadtxt(STATE).ravel()
    return model, y, model.geometry(y)


@pytest.mark.parametrize("shape", [(1.3, 0.8), (0.7, 1.2), (1.0, 1.0)],
                         ids=["prolate", "oblate", "sphere"])
@pytest.mark.parametrize("cluster", [0.0, 3.0])
def test_a_redistribution_keeps_area_and_volume(shape, cluster):
    """Redistributed (plain or clustered at the bottom pole) and corrected, a spheroid
    has its area and volume to 1e-13; a sphere, whose area cannot be moved at fixed
    volume to first order, its volume, and an area at the interpolation error."""
    a, b = shape
    g = Meridian.spheroid(49, a, b, 2.0)
    new = g.redistribute(cluster=cluster, cluster_width=0.3)
    fixed, both = conserve_area_volume(new, g.area, g.volume)
    assert rel(fixed.volume, g.volume) < TOL
    if a != b:
        assert both
        assert rel(fixed.area, g.area) < TOL
    else:
        # restoring the volume moves the area by 2 H dV: it stays at the interpolation
        # error's order (a first-order area mode would have to be large, and is refused)
        assert rel(fixed.area, g.area) < 3.0 * max(rel(new.area, g.area), TOL)
    # only a small normal displacement: the nodes stay where the redistribution put them
    assert np.max(np.abs(fixed.points - new.points)) < 1e-5
    assert abs(fixed.points[0, 1]) < 1e-15 and abs(fixed.points[-1, 1]) < 1e-15


def test_the_film_keeps_area_volume_and_gap(film):
    """The flattened film state (gap 0.0028 R0, tension ~7000): the raw redistribution
    changes the area by ~1e-7 (order one in the tension), the corrected one keeps area
    and volume to 1e-13 and, with the height weight, leaves the gap where the
    redistribution put it."""
    model, _, g = film
    new = model._redistributed(g)
    assert rel(new.area, g.area) > 1e-8
    fixed, both = conserve_area_volume(new, g.area, g.volume, weight=height_weight)
    assert both
    assert rel(fixed.area, g.area) < TOL
    assert rel(fixed.volume, g.volume) < TOL
    assert abs(fixed.min_height - new.min_height) < 1e-2 * abs(new.min_height - g.min_height)
    tension = [model.diagnostics(0.0, m.points.ravel())["tension"] for m in (g, fixed)]
    assert rel(tension[1], tension[0]) < 1e-9


def test_a_far_worse_redistribution_of_the_film_is_not_taken(film):
    """The wanted distribution of the film state has an interpolation error 50 times
    that of its nodes (a sawtooth of the fourth derivative that kicks the bending
    force twenty-fold): within the comfortable margin, but it is refused and the
    nodes are kept."""
    model, y, g = film
    new = model._redistributed(g)
    assert new.resolution_error > 10.0 * g.resolution_error
    assert not model.resolves_as_well(new, g)
    assert model.remesh(y) is y
