"""The stiff 3D step's linear algebra, formed the fast way, is the same algebra.

* the normal response matrix ``A = P (S L + (S u) v^T)`` of the blocked kernel equals
  the sparse and dense products it replaces, and its rows carry no volume flux;
* the single-precision LU with solves refined against the double residual solves
  ``(I - cA) b = a`` to ~1e-10 (the error contracts by eps_32 kappa per sweep), is a
  linear map, and hands over to the double LU when it cannot contract;
* the stabiliser's tangential block factored without pivoting solves its normal
  equations to rounding.
"""
import numpy as np
import pytest
import scipy.sparse as sp

from vesiclekit.scene import Scene
from vesiclekit.tri import implicit
from vesiclekit.tri.jacobian_kernels import normal_response_matrix
from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix
from vesiclekit.tri.model import TriModel


@pytest.fixture(scope="module")
def state2():
    model = TriModel(Scene.preset("paper-charged"), 2)
    y = model.initial_state().reshape(-1, 3).copy()
    y[:, 2] -= 5.6                              # gap 0.4: the wall and the charges act
    y = y.ravel()
    return model, y, model.geometry(y)


def test_response_matrix_is_the_products(state2):
    model, y, g = state2
    p, n, w = (np.ascontiguousarray(a, dtype=float) for a in (g.points, g.normals, g.weights))
    S = normal_single_layer_matrix(p, n, w, True)
    L, u, v = implicit.traction_linearisation(model, y, g)
    A = normal_response_matrix(S, L, u, v, w)
    SL = np.asarray(S @ L.toarray()) + (S @ u) @ v.T
    ref = SL - np.outer(np.ones(len(w)), (w @ SL) / w.sum())
    assert np.max(np.abs(A - ref)) < 1e-12 * np.max(np.abs(ref))
    assert np.max(np.abs(w @ A)) < 1e-12 * np.max(np.abs(A)) * w.sum()
    # a block size that does not divide N, and an L with empty columns
    L2 = sp.random(len(w), len(w), density=0.01, random_state=1, format="csr")
    A2 = normal_response_matrix(S, L2, u[:, :1], v[:, :1], w)
    SL2 = S @ L2.toarray() + (S @ u[:, :1]) @ v[:, :1].T
    ref2 = SL2 - np.outer(np.ones(len(w)), (w @ SL2) / w.sum())
    assert np.max(np.abs(A2 - ref2)) < 1e-12 * np.max(np.abs(ref2))


@pytest.mark.parametrize("c", [1e-3, 0.3, 30.0])
def test_mixed_precision_solve_is_the_double_solve(state2, c):
    model, y, _ = state2
    A = model.jacobian(0.0, y).A
    W = np.eye(len(A)) - c * A
    rng = np.random.default_rng(4)
    a1, a2 = rng.standard_normal((2, len(A)))
    mixed = implicit._MixedPrecisionShift(A, c)
    exact = np.linalg.solve(W, a1)
    b1 = mixed(a1)
    assert mixed.double is None                  # refined, not handed over
    assert np.max(np.abs(b1 - exact)) < 1e-9 * np.max(np.abs(exact))
    # the unrefined single-precision solve is much worse: the refinement does the work
    raw = mixed._solve32(a1)
    assert np.max(np.abs(raw - exact)) > 1e3 * np.max(np.abs(b1 - exact))
    # linear (a W-method needs a fixed linear map)
    lin = mixed(a1 + 2.0 * a2) - b1 - 2.0 * mixed(a2)
    assert np.max(np.abs(lin)) < 1e-9 * np.max(np.abs(exact))


def test_mixed_precision_hands_over_when_it_cannot_contract():
    rng = np.random.default_rng(5)
    n = 60
    Qa, _ = np.linalg.qr(rng.standard_normal((n, n)))
    Qb, _ = np.linalg.qr(rng.standard_normal((n, n)))
    W = Qa @ np.diag(np.logspace(0, -9, n)) @ Qb     # kappa 1e9 > 1/eps_32
    c = 1.0
    A = (np.eye(n) - W) / c
    a = rng.standard_normal(n)
    mixed = implicit._MixedPrecisionShift(A, c)
    b = mixed(a)
    assert mixed.double is not None
    assert np.linalg.norm(W @ b - a) < 1e-6 * np.linalg.norm(a)


def test_shifted_solver_with_mixed_precision_inverts_i_minus_cj(state2, monkeypatch):
    model, y, _ = state2
    monkeypatch.setattr(implicit, "MIXED_PRECISION_MIN_NODES", 0)
    J = model.jacobian(0.0, y)
    Jd = np.asarray(J)
    v = np.random.default_rng(0).standard_normal(y.size)
    for c in (1e-3, 0.3):
        x = J.shifted_solver(c)(v)
        assert np.linalg.norm(x - c * (Jd @ x) - v) < 1e-9 * np.linalg.norm(v)


def test_tangential_block_solves_its_normal_equations(state2):
    model, y, g = state2
    p, n = np.asarray(g.points, dtype=float), np.asarray(g.normals, dtype=float)
    stab = model.stabilizer
    a = np.random.default_rng(6).standard_normal(len(p))
    V = stab.response(p, n)(a)
    # the same field from the stabiliser's own least-squares problem, solved tightly
    old_rtol, old_tau = stab.rtol, stab._tau
    stab.rtol, stab._tau = 1e-13, None
    try:
        V_cg = stab.tangential_velocity(p, n, a)
    finally:
        stab.rtol, stab._tau = old_rtol, old_tau
    assert np.max(np.abs(V - V_cg)) < 1e-8 * np.max(np.abs(V_cg))


def test_tangential_block_of_one_vector_is_that_of_a_one_column_block(state2):
    # one vector goes through the fused L D L^T kernel, a block through SuperLU's solve:
    # the same map to rounding (M = A^T A + eps I is well conditioned)
    model, y, g = state2
    p, n = np.asarray(g.points, dtype=float), np.asarray(g.normals, dtype=float)
    tangential = model.stabilizer.response(p, n)
    a = np.random.default_rng(8).standard_normal(len(p))
    V = tangential(a)
    V_block = tangential(a[:, None])[:, :, 0]
    assert np.max(np.abs(V - V_block)) < 1e-11 * np.max(np.abs(V_block))


def test_ldl_factor_is_refused_for_a_pivoted_factorisation():
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    from vesiclekit.config import POLICY
    from vesiclekit.tri.tangential_kernels import ldl_from_superlu
    if not POLICY.enabled:
        pytest.skip("without numba the tangential map keeps SuperLU's solve")
    M = sp.csc_matrix(np.array([[4.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 2.0]]))
    sym = splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
               options={"SymmetricMode": True})
    perm, ptr, idx, val, d = ldl_from_superlu(sym, M)
    Ls = sp.csc_matrix((val, idx, ptr), shape=M.shape) + sp.identity(3)
    P = sp.csr_matrix((np.ones(3), (perm, np.arange(3))), shape=M.shape)
    assert np.allclose((Ls @ sp.diags(d) @ Ls.T).toarray(), (P @ M @ P.T).toarray())
    # an unsymmetric matrix factored with pivoting is no L D L^T
    B = sp.csc_matrix(np.array([[0.0, 2.0, 0.0], [1.0, 0.0, 3.0], [0.0, 1.0, 1.0]]))
    assert ldl_from_superlu(splu(B), B) is None


@pytest.mark.parametrize("mixed", [False, True])
def test_a_block_of_right_hand_sides_is_solved_column_by_column(state2, mixed):
    model, y, _ = state2
    A = model.jacobian(0.0, y).A
    shift = (implicit._MixedPrecisionShift if mixed else implicit._DoubleShift)(A, 0.3)
    R = np.random.default_rng(7).standard_normal((len(A), 6))
    R[:, 2] *= 1e-8                         # each column refined to its own size
    X = shift(R)
    for k in range(R.shape[1]):
        xk = shift(R[:, k])
        assert np.max(np.abs(X[:, k] - xk)) < 1e-9 * np.max(np.abs(xk))


def test_lift_of_a_block_is_the_lift_of_its_columns(state2):
    model, y, _ = state2
    J = model.jacobian(0.0, y)
    a = np.random.default_rng(8).standard_normal((y.size // 3, 4))
    V = J.lift(a)
    assert V.shape == (y.size, 4)
    for k in range(4):
        assert np.max(np.abs(V[:, k] - J.lift(a[:, k]))) < 1e-12 * np.max(np.abs(V))
    assert np.allclose(J.normal_block(V), a, rtol=0, atol=1e-12 * np.max(np.abs(a)))


def test_colour_groups_cover_the_dependency_pattern_once(state2):
    """The coloured differences' index sets: the displaced nodes partition the mesh, the
    entries taken from each difference are exactly the pattern B, and no traction row
    depends on two nodes displaced together (else the difference would mix them)."""
    model, _, _ = state2
    colouring = model._colouring()
    colour, B = colouring
    n = colour.size
    groups = colouring.groups(model.mesh0.ring(2))
    moved = np.concatenate([g[0] for g in groups])
    assert np.array_equal(np.sort(moved), np.arange(n))
    rows = np.concatenate([g[2] for g in groups])
    cols = np.concatenate([g[3] for g in groups])
    taken = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n)).toarray()
    assert np.array_equal(taken, (B.toarray() != 0).astype(float))
    for m, near, r, _ in groups:
        assert np.unique(r).size == r.size           # one displaced node per row
        assert np.all(np.isin(m, near))
