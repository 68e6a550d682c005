"""Tests of the compiled geometry passes behind the 3D model's evaluation and per-step
checks: the mesh-quality pass against the plain numpy definitions, the jet fit on one
thread against the threaded fit, and the jet Laplacian of a fit of its own degree or ring
(:func:`vesiclekit.tri.jet_kernels.jet_laplacian`) converging to the exact
Laplace-Beltrami operator."""
import numpy as np
import pytest

from vesiclekit.tri import jet_kernels
from vesiclekit.tri.geometry import jittered_spheroid, surface_geometry
from vesiclekit.tri.geometry_kernels import face_pass, mesh_quality_kernel
from vesiclekit.tri.mesh import icosphere
from vesiclekit.tri.state_checks import _quality_and_area


@pytest.mark.parametrize("level", [2, 3])
def test_quality_pass_matches_the_mesh_definitions(level):
    mesh, _ = jittered_spheroid(level, 1.6, 0.2)
    q = mesh.quality()
    fast = _quality_and_area(mesh)
    for key in ("min_angle_deg", "max_angle_deg", "edge_ratio", "min_edge", "mean_edge"):
        assert fast[key] == pytest.approx(q[key], rel=1e-13, abs=1e-12), key
    assert fast["area"] == pytest.approx(float(mesh.face_areas().sum()), rel=1e-13)
    # a jittered mesh is not equilateral: the pass sees the spread of angles and edges
    assert fast["min_angle_deg"] < 50.0 < 70.0 < fast["max_angle_deg"]
    assert fast["edge_ratio"] > 1.5


def test_quality_pass_of_the_icosahedron_is_exact():
    amin, amax, emin, emax, esum, area = mesh_quality_kernel(*_mesh_arrays(icosphere(0)))
    edge = 4.0 / np.sqrt(10.0 + 2.0 * np.sqrt(5.0))      # the icosahedron's, in the unit sphere
    assert amin == pytest.approx(60.0, abs=1e-10) and amax == pytest.approx(60.0, abs=1e-10)
    assert emin == pytest.approx(edge, rel=1e-13) and emax == pytest.approx(edge, rel=1e-13)
    assert esum == pytest.approx(30 * edge, rel=1e-13)
    assert area == pytest.approx(20 * np.sqrt(3.0) / 4.0 * edge ** 2, rel=1e-13)


def _mesh_arrays(mesh):
    return mesh.vertices, mesh.faces, mesh.edges


@pytest.mark.parametrize("with_stencil", [False, True])
def test_jet_fit_on_one_thread_equals_the_threaded_fit(with_stencil, monkeypatch):
    mesh, _ = jittered_spheroid(3, 1.6, 0.2)
    x = mesh.vertices
    nsum = face_pass(x, mesh.faces, mesh.n_vertices)[5]
    n_area = nsum / np.linalg.norm(nsum, axis=1, keepdims=True)
    ptr, idx = mesh.ring(2)
    nodes = np.arange(mesh.n_vertices, dtype=np.int64)
    args = (x, ptr, idx, n_area, 4, 2, with_stencil, nodes)
    monkeypatch.setattr(jet_kernels, "PARALLEL_MIN_NODES", 10 ** 9)
    serial = jet_kernels.jet_surface(*args)
    monkeypatch.setattr(jet_kernels, "PARALLEL_MIN_NODES", 1)
    threaded = jet_kernels.jet_surface(*args)
    for a, b in zip(serial, threaded):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("options, order", [({"laplacian_degree": 3}, 1.7),
                                            ({"laplacian_rings": 3}, 3.5)])
def test_jet_laplacian_of_its_own_fit_converges(options, order):
    """On the unit sphere Lap_s z = -2 z (z is a degree-1 spherical harmonic); the fit of
    z by a cubic over the 2-ring converges at second order, the quartic over the 3-ring
    at fourth (the fitted polynomial's truncation)."""
    errors, spacing = [], []
    for level in (2, 3, 4):
        mesh = icosphere(level)
        z = mesh.vertices[:, 2].copy()
        g = surface_geometry(mesh, "jet", **options)
        errors.append(float(np.abs(g.laplace_beltrami(z) + 2.0 * z).max()))
        spacing.append(float(mesh.edge_lengths().mean()))
    slope = np.polyfit(np.log(spacing), np.log(errors), 1)[0]
    assert slope > order, (errors, slope)
