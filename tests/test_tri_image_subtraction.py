"""The image subtraction of the 3D single layer: one kernel pass with the subtraction
constant as an argument.

* handed the traction at the node nearest each mirror point, the hot kernel is the
  nearest-node kernel to rounding (it visits each node pair once and sums in another
  order; the uniform model's velocity with it);
* handed the smooth (Gaussian) constant, the kernel and the normal single-layer matrix of
  the frozen Jacobian equal the old form, a correction layered on the nearest-node kernel
  (the oracles of :mod:`vesiclekit.tri.reference_kernels`), to round-off;
* the refined model's velocity is that layered form.
"""
import numpy as np
import pytest

from vesiclekit.scene import Scene
from vesiclekit.tri import remesher, sizing, surfaces
from vesiclekit.tri import kernels as K
from vesiclekit.tri import reference_kernels as R
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import TriMesh, icosphere
from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix
from vesiclekit.tri.model import TriModel
from vesiclekit.tri.solver import TriStokes, split_traction, surface_data

WIDTH2 = 0.02 ** 2


@pytest.fixture(scope="module")
def graded():
    """A level-2 sphere graded toward its bottom, 0.05 above the wall: its geometry."""
    s = icosphere(2)
    x, f, _ = remesher.adapt_mesh(s.vertices, s.faces,
                            sizing.FilmSizing(0.05, None, max_edge=0.3, grading=0.25),
                            surfaces.Spheroid(1.0, 1.0))
    return surface_data(surface_geometry(TriMesh(x + [0.0, 0.0, 1.05], f), "jet-cotan"))


@pytest.fixture(scope="module")
def uniform():
    """The level-3 icosphere 0.02 above the wall."""
    m = icosphere(3)
    return surface_data(surface_geometry(m.with_vertices(m.vertices + [0.0, 0.0, 1.02]),
                                         "jet-cotan"))


def _rough(p):
    """A traction that varies by thousands from node to node, like the screened film's."""
    return 3000.0 * np.sin(40.0 * p[:, 0]) * np.cos(35.0 * p[:, 1]) + 50.0 * p[:, 2]


def _rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("mesh", ["uniform", "graded"])
def test_nearest_node_constant_is_the_nearest_node_kernel(mesh, request):
    s = request.getfixturevalue(mesh)
    q = np.ascontiguousarray(_rough(s.points))
    old = R.nearest_image_single_layer(s.points, s.normals, s.weights, q)
    q_ref = np.ascontiguousarray(q[K.nearest_to_image(s.points)])
    u = K.blake_single_layer_normal(s.points, s.normals, s.weights, q, q_ref)
    assert _rel(u, old) < 1e-13
    # the default constant is the nearest node's
    assert np.array_equal(K.blake_single_layer_normal(s.points, s.normals, s.weights, q), u)
    assert np.array_equal(TriStokes(wall=True).single_layer(s, q), u)


def test_smooth_constant_in_the_kernel_equals_the_layered_correction(graded):
    s = graded
    q = np.ascontiguousarray(_rough(s.points))
    c = K.smooth_image_average(s.points, s.weights, q, WIDTH2)
    # the constant is the Gaussian average of the oracle
    assert _rel(c, R.smooth_image_weight_matrix(s.points, s.weights, WIDTH2) @ q) < 1e-13
    one_pass = K.blake_single_layer_normal(s.points, s.normals, s.weights, q, c)
    layered = R.layered_smooth_single_layer(s.points, s.normals, s.weights, q, WIDTH2)
    assert _rel(one_pass, layered) < 1e-12
    # the solver with the smooth width is that kernel
    u = TriStokes(wall=True, image_width2=WIDTH2).single_layer(s, q)
    assert np.array_equal(u, one_pass)
    # and it differs from the nearest-node subtraction (the test can fail)
    assert _rel(TriStokes(wall=True).single_layer(s, q), layered) > 1e-4
    # a uniform pressure still moves nothing
    p = np.full(len(q), 3.0)
    u_p = TriStokes(wall=True, image_width2=WIDTH2).single_layer(s, p)
    assert np.abs(u_p).max() < 1e-12


def test_smooth_normal_single_layer_matrix_equals_the_layered_matrix(graded):
    s = graded
    S_near = normal_single_layer_matrix(s.points, s.normals, s.weights, True)
    S = normal_single_layer_matrix(s.points, s.normals, s.weights, True, WIDTH2)
    layered = R.layered_smooth_single_layer_matrix(S_near, s.points, s.normals, s.weights,
                                                   WIDTH2)
    assert _rel(S, layered) < 1e-12
    # and it is the matrix of the one-pass kernel
    q = np.ascontiguousarray(_rough(s.points))
    u = K.blake_single_layer_normal(s.points, s.normals, s.weights, q,
                                    K.smooth_image_average(s.points, s.weights, q, WIDTH2))
    un = np.einsum("ij,ij->i", u, s.normals)
    assert _rel(S @ q, un) < 1e-12
    # the nearest-node matrix is unchanged
    assert np.array_equal(normal_single_layer_matrix(s.points, s.normals, s.weights, True,
                                                     None), S_near)


def _near_wall(model, lift):
    y = model.initial_state().reshape(-1, 3).copy()
    y[:, 2] += lift
    return y.ravel()


def test_uniform_model_velocity_is_the_nearest_node_kernels(monkeypatch):
    model = TriModel(Scene.preset("paper-charged"), 2)
    y = _near_wall(model, -5.6)
    f = model.rhs(0.0, y)
    # the same rhs with the nearest-node oracle in place of the hot kernel
    monkeypatch.setattr(K, "blake_single_layer_normal",
                        lambda p, n, w, q, *a: R.nearest_image_single_layer(p, n, w, q))
    model._cache = None
    assert _rel(model.rhs(0.0, y), f) < 1e-13


def test_refined_model_velocity_equals_the_layered_form():
    model = TriModel(Scene.preset("paper-screened"), 2, refine=True)
    assert model._image_width2 is not None and model.solver.image_width2 == model._image_width2
    g = model.geometry(_near_wall(model, -5.9))
    tr = model.traction(g)
    q, t = split_traction(tr, g.normals)
    assert t is None      # normal electrostatics: the whole traction is subtracted
    u = model.solver.velocity(g, tr)
    layered = R.layered_smooth_single_layer(g.points, g.normals, g.weights, q,
                                            model._image_width2)
    assert _rel(u, layered) < 1e-12


def test_bad_image_width_is_refused():
    from vesiclekit.errors import ParameterError
    with pytest.raises(ParameterError, match="image_width2"):
        TriStokes(wall=True, image_width2=-1e-4)
    x = icosphere(1).vertices + [0.0, 0.0, 2.0]
    with pytest.raises(ParameterError, match="image_width2"):
        normal_single_layer_matrix(x, x - [0.0, 0.0, 2.0], np.ones(len(x)), True, -1.0)
