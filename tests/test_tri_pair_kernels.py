"""The single layer summed over unordered node pairs equals the ordered double loop; the
vectorised wall-bounded double layer is its plain double loop.

:func:`vesiclekit.tri.pair_kernels.pair_single_layer_normal` evaluates each pair once
and uses the reciprocity of the Stokeslet and of Blake's image tensor for the second
direction; the terms are the ordered loop's numbers, only the order of the sums changes,
so the two agree to rounding on uniform and graded meshes, with any subtraction
constant, and the result does not depend on how the nodes are numbered.
"""
import numpy as np
import pytest

from vesiclekit.tri import kernels as K
from vesiclekit.tri import reference_kernels as R
from vesiclekit.tri import remesher, sizing, surfaces
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import TriMesh, icosphere
from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix
from vesiclekit.tri.pair_kernels import N_BLOCKS, pair_blocks, pair_single_layer_normal
from vesiclekit.tri.solver import TriStokes, surface_data


def _uniform(level, lift):
    m = icosphere(level)
    return surface_data(surface_geometry(m.with_vertices(m.vertices + [0.0, 0.0, lift]),
                                         "jet-cotan"))


@pytest.fixture(scope="module")
def graded():
    s = icosphere(2)
    x, f, _ = remesher.adapt_mesh(s.vertices, s.faces,
                                  sizing.FilmSizing(0.05, None, max_edge=0.3, grading=0.25),
                                  surfaces.Spheroid(1.0, 1.0))
    return surface_data(surface_geometry(TriMesh(x + [0.0, 0.0, 1.05], f), "jet-cotan"))


def _rough(p):
    return 3000.0 * np.sin(40.0 * p[:, 0]) * np.cos(35.0 * p[:, 1]) + 50.0 * p[:, 2]


def _rel(a, b):
    return float(np.abs(a - b).max() / np.abs(b).max())


@pytest.mark.parametrize("case", ["level2", "level3", "graded"])
def test_pair_kernel_equals_the_ordered_loop(case, request):
    s = request.getfixturevalue("graded") if case == "graded" else \
        _uniform(int(case[-1]), 1.02)
    q = np.ascontiguousarray(_rough(s.points))
    rng = np.random.default_rng(4)
    for q_ref in (np.ascontiguousarray(q[s.nearest_image]),
                  np.ascontiguousarray(q + 100.0 * rng.standard_normal(q.size))):
        old = R.ordered_pair_single_layer(s.points, s.normals, s.weights, q, q_ref)
        new = pair_single_layer_normal(s.points, s.normals, s.weights, q, q_ref)
        if q_ref is not None and np.array_equal(q_ref, q[s.nearest_image]):
            # the ordered loop is the nearest-node oracle itself, bit for bit
            assert np.array_equal(old, R.nearest_image_single_layer(s.points, s.normals,
                                                                    s.weights, q))
        assert _rel(new, old) < 1e-13
        # but not bit for bit: the sums run in another order (the test can tell)
        assert not np.array_equal(new, old) or s.points.shape[0] < 200


def test_pair_kernel_does_not_depend_on_the_numbering():
    s = _uniform(3, 1.05)
    q = np.ascontiguousarray(_rough(s.points))
    q_ref = np.ascontiguousarray(q[s.nearest_image])
    u = pair_single_layer_normal(s.points, s.normals, s.weights, q, q_ref)
    perm = np.random.default_rng(7).permutation(q.size)
    up = pair_single_layer_normal(np.ascontiguousarray(s.points[perm]),
                                  np.ascontiguousarray(s.normals[perm]),
                                  np.ascontiguousarray(s.weights[perm]),
                                  np.ascontiguousarray(q[perm]),
                                  np.ascontiguousarray(q_ref[perm]))
    assert _rel(up, u[perm]) < 1e-13


def test_a_uniform_pressure_moves_nothing():
    s = _uniform(3, 1.05)
    p = np.full(s.points.shape[0], 2.5)
    u = K.blake_single_layer_normal(s.points, s.normals, s.weights, p)
    assert np.abs(u).max() < 1e-13


@pytest.mark.parametrize("n", [1, 2, 5, 17, 162, 2562])
def test_pair_blocks_share_the_pairs(n):
    b = pair_blocks(n, N_BLOCKS)
    assert b[0] == 0 and b[-1] == n and np.all(np.diff(b) >= 0)
    pairs = np.array([sum(n - 1 - i for i in range(b[k], b[k + 1]))
                      for k in range(N_BLOCKS)])
    assert pairs.sum() == n * (n - 1) // 2
    if n > 1000:      # about equal shares: within one row of the mean
        assert pairs.max() - pairs.min() <= 2 * n


def test_nearest_image_nodes_passed_or_formed_give_the_same_operators():
    s = _uniform(2, 1.05)
    u = np.ascontiguousarray(np.random.default_rng(3).standard_normal(s.points.shape))
    assert np.array_equal(K.blake_double_layer(s.points, s.normals, s.weights, u),
                          K.blake_double_layer(s.points, s.normals, s.weights, u,
                                               s.nearest_image))
    assert np.array_equal(TriStokes(viscosity_ratio=3.0).double_layer_operator(s)(u),
                          K.blake_double_layer(s.points, s.normals, s.weights, u))
    # the matrix subtracts at the same nodes: it is the kernel's matrix
    S = normal_single_layer_matrix(s.points, s.normals, s.weights, True)
    q = np.ascontiguousarray(_rough(s.points))
    un = np.einsum("ij,ij->i", K.blake_single_layer_normal(s.points, s.normals, s.weights, q),
                   s.normals)
    assert _rel(S @ q, un) < 1e-12


@pytest.mark.parametrize("level", [2, 3])
def test_vectorised_wall_double_layer_is_the_plain_loop_bit_for_bit(level):
    s = _uniform(level, 1.05)
    u = np.ascontiguousarray(np.random.default_rng(level).standard_normal(s.points.shape))
    plain = R.plain_wall_double_layer(s.points, s.normals, s.weights, u, s.nearest_image)
    assert np.array_equal(K.blake_double_layer(s.points, s.normals, s.weights, u), plain)
    # and a rigid motion gives D[c + w x x] = (c + w x x)/2 to the quadrature's accuracy
    rigid = np.ascontiguousarray([0.1, -0.2, 0.3] + np.cross([0.4, -0.3, 0.2], s.points))
    d = K.blake_double_layer(s.points, s.normals, s.weights, rigid)
    assert np.abs(d - 0.5 * rigid).max() < 0.05 * np.abs(rigid).max()


def _dense_stokeslet(p, g, skip_own=True):
    """sum_j G(x_i - x_j) . g_j by numpy broadcasting (another summation order)."""
    r = p[:, None, :] - p[None, :, :]
    r2 = np.einsum("ijk,ijk->ij", r, r)
    np.fill_diagonal(r2, 1.0)
    ir = 1.0 / np.sqrt(r2)
    rg = np.einsum("ijk,jk->ij", r, g)
    u = ir[:, :, None] * (g[None, :, :] + r * (rg * ir * ir)[:, :, None])
    if skip_own:
        u[np.arange(len(p)), np.arange(len(p))] = 0.0
    return u.sum(axis=1) / (4.0 * np.pi)


def test_vectorised_free_kernels_equal_a_dense_evaluation():
    s = _uniform(2, 1.05)
    rng = np.random.default_rng(5)
    q = np.ascontiguousarray(_rough(s.points))
    f = np.ascontiguousarray(rng.standard_normal(s.points.shape))
    w = s.weights
    # Zinchenko's subtraction: sum_j (q_j - q_i) G . n_j w_j
    dense = (_dense_stokeslet(s.points, (q * w)[:, None] * s.normals)
             - q[:, None] * _dense_stokeslet(s.points, w[:, None] * s.normals))
    assert _rel(K.stokeslet_normal(s.points, s.normals, w, q), dense) < 1e-11
    assert _rel(K.stokeslet_vector(s.points, w, f),
                _dense_stokeslet(s.points, w[:, None] * f)) < 1e-12
    # the image part: Blake's image velocity of each pair, own node included
    from vesiclekit.greens import blake_image
    img = np.zeros_like(f)
    for i in range(len(w)):
        for j in range(len(w)):
            img[i] += blake_image(*s.points[i], *s.points[j], *(w[j] * f[j]))
    assert _rel(K.blake_image_vector(s.points, w, f), img / (4.0 * np.pi)) < 1e-12
