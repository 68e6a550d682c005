"""The stiff 3D integrator (ros34s): its frozen-mobility Jacobian and what it must keep.

* the normal single-layer matrix is exactly the matrix the matrix-free kernel applies;
* the structured shifted solve is the inverse of I - cJ (Woodbury and the normal
  reduction included), and J holds the stiffest mode of the real rhs;
* the method is a W-method: third order for a wrong J, also with W reused at another dt;
* on the 3D model it agrees with the explicit rk21 over a short span (lambda = 1 and
  lambda != 1 with the wall), and the equilibrium event fires, in far fewer steps.
"""
from dataclasses import replace

import numpy as np
import pytest

from vesiclekit.dynamics.integrators import (choose_integrator, fixed_steps, make_integrator)
from vesiclekit.dynamics.rosenbrock_frozen import FrozenRosenbrock34
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Scene
from vesiclekit.tri import kernels as K
from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix
from vesiclekit.tri.model import TriModel


def _near_wall_state(model, lift=-5.6):
    y = model.initial_state().reshape(-1, 3).copy()
    y[:, 2] += lift              # paper-charged starts at h = 7: gap 0.4
    return y.ravel()


@pytest.fixture(scope="module")
def charged2():
    return TriModel(Scene.preset("paper-charged"), 2)


@pytest.mark.parametrize("wall", [True, False])
def test_normal_single_layer_matrix_is_the_kernel(charged2, wall):
    g = charged2.geometry(_near_wall_state(charged2))
    q = np.random.default_rng(3).standard_normal(g.points.shape[0])
    S = normal_single_layer_matrix(g.points, g.normals, g.weights, wall)
    u = (K.blake_single_layer_normal if wall else K.stokeslet_normal)(
        g.points, g.normals, g.weights, q)
    un = np.einsum("ij,ij->i", u, g.normals)
    assert np.max(np.abs(S @ q - un)) < 1e-12 * np.max(np.abs(un))


def test_shifted_solver_inverts_i_minus_cj():
    model = TriModel(Scene.preset("paper-charged"), 2)
    y = _near_wall_state(model)
    J = model.jacobian(0.0, y)
    Jd = np.asarray(J)
    v = np.random.default_rng(0).standard_normal(y.size)
    assert np.allclose(J @ v, Jd @ v, rtol=0, atol=1e-10 * np.max(np.abs(Jd @ v)))
    for c in (1e-3, 0.3):
        x = J.shifted_solver(c)(v)
        r = x - c * (Jd @ x)
        assert np.linalg.norm(r - v) < 1e-9 * np.linalg.norm(v)


def test_jacobian_holds_the_stiffest_mode(charged2):
    """Power iteration on J gives its stiffest direction; the normal part of the rhs's
    own directional derivative there agrees to 2% (the normal parts: J freezes the
    geometry of the tangential stabilisation), and the rate to 3% of the model's power
    iteration."""
    y = _near_wall_state(charged2)
    J = charged2.jacobian(0.0, y)
    v = np.random.default_rng(1).standard_normal(y.size)
    for _ in range(60):
        w = J @ v
        v = w / np.linalg.norm(w)
    eps = 1e-6
    jv = (charged2.rhs(0.0, y + eps * v) - charged2.rhs(0.0, y - eps * v)) / (2 * eps)
    assert np.linalg.norm(J.normal_part(J @ v - jv)) < 0.02 * np.linalg.norm(J.normal_part(jv))
    rate = charged2.stiffest_rate(y)
    assert abs(np.linalg.norm(J @ v) - rate) < 0.03 * rate
    # rigid translation: the model's J is exact there (the low-rank correction); the
    # stabiliser's CG solved tightly, or its tolerance dominates the differences
    ez = np.zeros_like(y)
    ez[2::3] = 1.0
    rtol, charged2.stabilizer.rtol = charged2.stabilizer.rtol, 1e-12
    try:
        jt = (charged2.rhs(0.0, y + eps * ez) - charged2.rhs(0.0, y - eps * ez)) / (2 * eps)
    finally:
        charged2.stabilizer.rtol = rtol
        charged2._cache = None
    assert np.linalg.norm(J @ ez - jt) < 1e-3 * np.linalg.norm(jt) + 1e-6


def _oscillator(t, y):
    return np.array([y[1], -y[0] - 0.1 * y[1] ** 3, -50.0 * (y[2] - np.sin(y[0]))])


@pytest.mark.parametrize("band", [(0.99999, 1.0), (0.3, 1.0)])
def test_third_order_with_a_wrong_jacobian(band):
    """W-method: order 3 for any J (here -2 I), also when W is reused at a larger dt."""
    y0 = np.array([1.0, 0.0, 0.5])
    ref = fixed_steps(make_integrator("rk54"), _oscillator, 0.0, y0, 1.0, 2000)
    errs = []
    for n in (20, 40, 80):
        integ = FrozenRosenbrock34(jac=lambda t, y: -2.0 * np.eye(3), refactor_band=band)
        if band[0] < 0.9:
            # factor W at twice the step first, then reuse it: J' = 2 J
            integ._prepare(_oscillator, 0.0, y0, 2.0 / n, _oscillator(0.0, y0))
        errs.append(np.linalg.norm(fixed_steps(integ, _oscillator, 0.0, y0, 1.0, n) - ref))
    order = np.log2(errs[0] / errs[1]), np.log2(errs[1] / errs[2])
    assert min(order) > 2.7, (errs, order)


def test_auto_picks_the_stiff_integrator_for_3d_and_needs_a_jacobian(charged2):
    assert choose_integrator("auto", charged2, charged2.initial_state().size) == "ros34s"
    with pytest.raises(ValueError, match="jacobian"):
        make_integrator("ros34s")


@pytest.mark.parametrize("ratio", [1.0, 3.0])
def test_agrees_with_explicit_on_a_short_run(ratio):
    scene = Scene.preset("paper-charged")
    scene = replace(scene, start_height=1.6, viscosity_ratio=ratio)
    out = {}
    for integ in ("rk21", "ros34s"):
        # lambda != 1: a GMRES solve per rhs, so a shorter span
        s, tr = simulate(scene, "3d", resolution=2, integrator=integ,
                         t_end=0.4 if ratio == 1.0 else 0.15)
        out[integ] = (s, tr)
    e, n = out["rk21"][0], out["ros34s"][0]
    assert e["status"] == n["status"] == "end_time"
    assert abs(e["centroid_height"] - n["centroid_height"]) < 2e-5
    assert abs(e["gap"] - n["gap"]) < 2e-5
    assert n["steps"] * 2 < e["steps"]   # rk21 is held by its stability cap, ros34s is not
    assert abs(n["volume_error"]) < 2e-7


def test_equilibrium_event_fires_level_2():
    s, tr = simulate(Scene.preset("paper-charged"), "3d", resolution=2, integrator="ros34s")
    assert s["status"] == "equilibrium"
    assert s["steps"] < 200
    # level 2 against the axisymmetric 0.2437092: with the traction corrections the 3D
    # gap converges from below like l^2 (-1.8e-3, -3.7e-4, -9.4e-5 at levels 2, 3, 4)
    assert -2.5e-3 < s["gap"] / 0.2437092 - 1.0 < -1e-3
    assert abs(s["volume_error"]) < 2e-7


@pytest.mark.slow
def test_paper_charged_level_3_equilibrium_matches_explicit():
    s, _ = simulate(Scene.preset("paper-charged"), "3d", resolution=3)
    assert s["integrator"] == "ros34s"
    assert s["status"] == "equilibrium"
    assert s["steps"] <= 400
    # the explicit rk21's level-3 gap (benchmarks/tri_stiff.py: 2333 steps), and, with the
    # traction corrections, 3.6e-4 below the axisymmetric 0.2437092 (1.8e-3 at level 2)
    assert abs(s["gap"] - 0.2436213) < 1e-4 * 0.2436213
    assert -6e-4 < s["gap"] / 0.2437092 - 1.0 < -2e-4


@pytest.mark.slow
def test_resume_continues_a_stiff_run(tmp_path):
    """A stiff 3D run interrupted part-way (Ctrl-C after 60 rhs evaluations) and resumed
    ends where an uninterrupted run does (a finished run is never resumed)."""
    scene = Scene.preset("paper-charged")
    model = TriModel(scene, 2)
    rhs, calls = model.rhs, [0]

    def interrupted_rhs(t, y):
        calls[0] += 1
        if calls[0] > 60:
            raise KeyboardInterrupt
        return rhs(t, y)

    model.rhs = interrupted_rhs
    with pytest.raises(KeyboardInterrupt):
        simulate(scene, "3d", resolution=2, out=tmp_path, t_end=10.0, model=model)
    assert (tmp_path / "checkpoint.npz").exists() and not (tmp_path / "summary.json").exists()
    s2, _ = simulate(scene, "3d", resolution=2, out=tmp_path, t_end=10.0, resume=True)
    s3, _ = simulate(scene, "3d", resolution=2, t_end=10.0)
    assert s2["resumed"] and s2["status"] == "end_time"
    assert abs(s2["centroid_height"] - s3["centroid_height"]) < 1e-4


def test_rigid_response_from_the_symmetries_is_the_derivative():
    """J along the six rigid motions (tri.implicit.rigid_response): the horizontal
    translations (J t = 0) and the rotation about the vertical (J r = e_z x F) come from
    the model's symmetries, the others from differences; all of them must be the
    central differences of the rhs (without the tangential stabiliser, whose CG
    tolerance would be noise at this step)."""
    from vesiclekit.tri.implicit import rigid_motions, rigid_response
    model = TriModel(Scene.preset("paper-charged"), 2, stabilize=False)
    y = _near_wall_state(model)
    y = y + 1e-3 * np.sin(np.arange(y.size))          # no symmetry of the start left
    Q, JQ = rigid_response(model, y)
    assert np.allclose(Q, rigid_motions(y.reshape(-1, 3)))
    eps = 1e-6
    fd = np.column_stack([(model.rhs(0.0, y + eps * q) - model.rhs(0.0, y - eps * q))
                          / (2.0 * eps) for q in Q.T])
    scale = np.max(np.abs(fd))
    assert scale > 1e-3                                  # the tilts and z do respond
    assert np.max(np.abs(JQ - fd)) < 1e-5 * scale
