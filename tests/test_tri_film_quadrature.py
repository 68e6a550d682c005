"""Cell-averaged film pressure and the traction corrections of the 3D model (fixed shapes)."""
import math

import numpy as np
import pytest

from vesiclekit.errors import ParameterError
from vesiclekit.physics.electrostatics import derjaguin_pressure, sphere_electrostatic_force
from vesiclekit.tri.film_quadrature import (cell_averaged, curved_cell_areas,
                                            electrostatic_normal_traction, reference_rule)
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import icosphere
from vesiclekit.tri.traction_corrections import (corrected_traction, remove_net_force,
                                                 weight_consistent_gravity)

# the paper's charged vesicle, R0 = 10 um, 214 nm: a pressure patch ~0.15 R0 wide
PSI, KAPPA = 23209.509849377355, 46.72897196261682
GAP = 0.2437


def _sphere(level, height, rotate=False):
    m = icosphere(level)
    v = m.vertices
    if rotate:   # no node at the lowest point
        a = 0.3
        v = v @ np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)],
                          [0, math.sin(a), math.cos(a)]]).T
    m = m.with_vertices(v + np.array([0.0, 0.0, height]))
    return m, surface_geometry(m, "jet-cotan")


def _push(g, q):
    return float(np.sum(g.weights * q * g.normals[:, 2]))


def test_reference_rule_integrates_quadratics():
    u, v, w = reference_rule(3)
    assert w.sum() == pytest.approx(0.5)
    # int u^2 over the reference triangle = 1/12, int u v = 1/24
    assert np.dot(w, u * u) == pytest.approx(1 / 12, rel=1e-12)
    assert np.dot(w, u * v) == pytest.approx(1 / 24, rel=1e-12)
    with pytest.raises(ParameterError, match="m"):
        reference_rule(0)


@pytest.mark.parametrize("rotate", [False, True])
def test_film_push_converges_at_fourth_order(rotate):
    """The push of p(h) n_z on a sphere at the paper's gap against the exact 1D integral:
    the cell averages converge like l^4 (error /16 per level) wherever the nodes sit; the
    vertex rule is 10-60 times worse at level 3 and depends on the nodes' placement."""
    exact = sphere_electrostatic_force(GAP, PSI, KAPPA)
    err, vertex = [], []
    for level in (2, 3):
        m, g = _sphere(level, 1.0 + GAP, rotate)
        q = electrostatic_normal_traction(g, PSI, KAPPA)
        err.append(abs(_push(g, q) / exact - 1.0))
        qv = derjaguin_pressure(g.points[:, 2], PSI, KAPPA) * g.normals[:, 2]
        vertex.append(abs(_push(g, qv) / exact - 1.0))
    assert err[1] < 3e-4
    assert err[0] / err[1] > 12.0            # observed order >= 3.6
    assert vertex[1] > 8 * err[1]


def test_cell_average_keeps_far_values_and_integrates_constants():
    m, g = _sphere(2, 1.2)
    vals = np.arange(g.points.shape[0], dtype=float)
    out = cell_averaged(g.points, g.normals, m.faces, g.weights, vals,
                        lambda y, n: np.ones(y.shape[:-1]), reach=0.5)
    far = np.all(g.points[m.faces][:, :, 2].min(axis=1)[:, None] > 0.5, axis=1)
    untouched = np.setdiff1d(np.arange(vals.size), m.faces[~far].ravel())
    assert np.array_equal(out[untouched], vals[untouched])
    # everywhere: the average of 1 is the curved cell area over the flat one
    ones = cell_averaged(g.points, g.normals, m.faces, g.weights, vals,
                         lambda y, n: np.ones(y.shape[:-1]))
    w_curved = curved_cell_areas(g.points, g.normals, m.faces)
    assert np.allclose(ones * g.weights, w_curved)


def test_curved_cell_areas_converge_to_the_sphere():
    errs = []
    for level in (2, 3):
        m, g = _sphere(level, 5.0)
        errs.append(abs(curved_cell_areas(g.points, g.normals, m.faces).sum() / (4 * math.pi) - 1))
        flat = abs(g.weights.sum() / (4 * math.pi) - 1)
    assert errs[1] < 3e-5 < 1e-3 < flat          # flat: 4.8e-3 at level 3
    assert errs[0] / errs[1] > 12.0


def test_gravity_weight_and_net_force():
    m, g = _sphere(3, 4.0)
    zc = g.centroid[2]
    q = -(g.points[:, 2] - zc)
    w = lambda qq: -_push(g, qq) / (4 * math.pi / 3) - 1.0
    assert abs(w(q)) > 4e-3                                  # the flat rule's deficit
    assert abs(w(weight_consistent_gravity(q, g))) < 5e-5
    rng = np.random.default_rng(3)
    noise = rng.standard_normal(q.size)
    fixed = remove_net_force(noise, g.normals, g.weights)
    mean = np.dot(g.weights, fixed) / g.weights.sum()
    assert np.allclose(g.normals.T @ (g.weights * (fixed - mean)), 0.0, atol=1e-12)
    assert np.allclose(remove_net_force(fixed, g.normals, g.weights), fixed)


def test_corrected_traction_checks_its_input():
    from vesiclekit.physics.tractions import membrane_traction
    from vesiclekit.scene import Scene
    scene = Scene.preset("paper-charged")
    terms = scene.terms()
    m, g = _sphere(2, 1.3)
    t = membrane_traction(g, terms, float(g.area), parts=True)
    c = corrected_traction(t, g, terms)
    assert set(c.parts) == set(t.parts)
    assert np.allclose(c.normal, sum(c.parts.values()))
    with pytest.raises(ParameterError, match="corrections"):
        corrected_traction(t, g, terms, ("nonsense",))
    with pytest.raises(ParameterError, match="parts"):
        corrected_traction(membrane_traction(g, terms, float(g.area)), g, terms)


def test_kernels_agree_with_the_numpy_formulas():
    """The numba passes compute the curved patches' formulas written out in numpy: the
    cell areas (tangents linear in (u, v)) to rounding, and the tangent frames are
    orthonormal and perpendicular to the normals."""
    from vesiclekit.tri.correction_kernels import curved_cell_areas as areas_kernel
    from vesiclekit.tri.mesh import ellipsoid
    from vesiclekit.tri.stabilize import tangent_basis
    g = surface_geometry(ellipsoid(2, 1.2, 1.0, 0.8))
    faces = np.ascontiguousarray(g.mesh.faces, dtype=np.int64)
    ref = curved_cell_areas(g.points, g.normals, faces, m=2)
    fast = areas_kernel(np.ascontiguousarray(g.points), np.ascontiguousarray(g.normals),
                        faces, *reference_rule(2))
    assert np.allclose(fast, ref, rtol=1e-13, atol=0)
    T = tangent_basis(g.normals)
    gram = np.einsum("nkd,nld->nkl", T, T)
    assert np.allclose(gram, np.eye(2)[None], atol=1e-14)
    assert np.max(np.abs(np.einsum("nkd,nd->nk", T, g.normals))) < 1e-14
