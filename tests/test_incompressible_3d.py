"""The incompressible membrane in the 3D model: the area-gradient operator and its adjoint,
the rigid-sphere limit (Stokes, Brenner, the cos(theta) tension), local area conservation
and the energy over a sedimentation."""
import math

import numpy as np
import pytest
from recorders import interrupt_at

from vesiclekit import exact
from vesiclekit.scene import Scene
from vesiclekit.tri import incompressible as inc
from vesiclekit.tri.incompressible import AreaGradient, held_sphere_drag, material_velocity
from vesiclekit.tri.mesh import icosphere
from vesiclekit.tri.model import TriModel
from vesiclekit.tri.solver import rigid_sphere_drag

STOKES = 4.0 / 9.0   # rigid sphere, lambda = 1, units R0/t0


def _scene(model="incompressible", height=3.0, wall=True, g0=21.0):
    s = Scene.from_dict({"name": "t", "vesicle": {"g0": g0}, "start": {"height": height},
                         "tension": {"model": model}})
    return s if wall else s.replace(wall=False)


def _jittered(level=2, seed=3):
    m = icosphere(level)
    rng = np.random.default_rng(seed)
    return m.with_vertices(m.vertices * (1.0 + 0.05 * rng.standard_normal((m.n_vertices, 1))))


def _cells(mesh, x):
    a = mesh.with_vertices(x).face_areas()
    return np.bincount(mesh.faces.ravel(), weights=np.repeat(a, 3) / 3.0,
                       minlength=mesh.n_vertices)


def test_area_gradient_is_the_derivative_of_the_cell_areas_and_its_adjoint_the_force():
    mesh = _jittered()
    x = mesh.vertices
    rng = np.random.default_rng(0)
    u, gamma = rng.standard_normal(x.shape), rng.standard_normal(len(x))
    B = AreaGradient(x, mesh.faces)
    eps = 1e-6
    fd = (_cells(mesh, x + eps * u) - _cells(mesh, x - eps * u)) / (2 * eps)
    assert np.max(np.abs(B.rates(u) - fd)) < 1e-8 * np.max(np.abs(fd))
    # the force is the transpose of the rate operator (two code paths): power consistent
    F = B.forces(gamma)
    assert abs(gamma @ B.rates(u) - np.sum(F * u)) < 1e-12 * np.sum(np.abs(F * u))
    # cells are invariant under translations and rotations: no net force, no net torque
    assert np.max(np.abs(F.sum(axis=0))) < 1e-12 * np.abs(F).sum()
    assert np.max(np.abs(np.cross(x, F).sum(axis=0))) < 1e-12 * np.abs(F).sum()


def test_a_uniform_field_exerts_laplace_s_2_H_n_in_the_weak_sense():
    # continuum: a uniform tension's force is -2 sigma H n; on the unit sphere (H = 1),
    # int 2 n . phi dS = 8 pi / 5 for phi = (x^3, 0, 0).  Pointwise the area gradient over
    # the vertex-rule cell does not converge on an icosphere (its cells are not Voronoi
    # cells), its moments do.
    errs = []
    for level in (2, 3, 4):
        mesh = icosphere(level)
        x = mesh.vertices
        F = AreaGradient(x, mesh.faces).forces(np.ones(len(x)))
        errs.append(abs(np.sum(F[:, 0] * x[:, 0] ** 3) / (8 * np.pi / 5) - 1.0))
    assert errs[2] < 0.35 * errs[1] < 0.35 ** 2 * errs[0]


def test_free_space_sphere_settles_as_a_rigid_sphere_with_a_cos_theta_tension():
    m = TriModel(_scene(wall=False), resolution=2)
    mobile = TriModel(_scene("evans-rawicz", wall=False), resolution=2)
    y = m.initial_state()
    d, dm = m.diagnostics(0.0, y), mobile.diagnostics(0.0, y)
    U = -d["velocity"]
    # Stokes to the solver's rigid-body accuracy at level 2 (its drag is 0.55 % low)
    assert abs(U / STOKES - 1.0) < 0.01
    assert abs(-dm["velocity"] / exact.hadamard_rybczynski() - 1.0) < 0.01
    assert U < 0.87 * -dm["velocity"]      # HR is 6/5 of Stokes
    # no surface flow in the sphere's frame
    ev = m.evaluate(y)
    assert np.max(np.linalg.norm(ev.velocity - [0.0, 0.0, -U], axis=1)) < 0.03 * U
    mev = mobile.evaluate(y)
    assert np.max(np.linalg.norm(mev.velocity - mev.velocity.mean(axis=0), axis=1)) > 0.1 * U
    # force balance on a rigid sphere: gamma = Sigma - (g0/3) cos(theta)
    g = ev.geometry
    r = g.points - g.centroid
    cos_t = r[:, 2] / np.linalg.norm(r, axis=1)
    field = m.tension_field.tension(g, ev.traction.sigma, m.g0)
    slope, mean = np.polyfit(cos_t, field, 1)
    assert abs(slope / (-m.g0 / 3.0) - 1.0) < 0.05
    assert abs(mean - d["tension"]) < 1e-3 * m.g0
    assert np.std(field - (mean + slope * cos_t)) < 0.03 * m.g0 / 3.0
    assert abs((d["tension_max"] - d["tension_min"]) / (2 * m.g0 / 3.0) - 1.0) < 0.1
    # the constraint holds: every cell keeps its area (up to the uniform dilation)
    assert m.tension_field.last["residual"] < 1e-6


@pytest.mark.parametrize("lam", [0.2, 5.0])
def test_with_a_viscosity_contrast_the_sphere_is_rigid_whatever_the_inner_viscosity(lam):
    # interior in rigid motion: Stokes' drag, U = (2/9)(1 + lambda) in units R0/t0
    speeds = {}
    for model in ("incompressible", "evans-rawicz"):
        m = TriModel(_scene(model, wall=False).replace(viscosity_ratio=lam), resolution=2)
        speeds[model] = -m.diagnostics(0.0, m.initial_state())["velocity"]
    assert abs(speeds["incompressible"] / (2.0 / 9.0 * (1.0 + lam)) - 1.0) < 0.01
    assert abs(speeds["evans-rawicz"] / exact.hadamard_rybczynski(lam) - 1.0) < 0.01


def _free_sphere(level):
    """Speed error against Stokes, surface speed in the sphere's frame over U, the field's
    cos(theta) slope over -g0/3 and its departure from the fit over g0/3."""
    m = TriModel(_scene(wall=False), resolution=level)
    y = m.initial_state()
    ev, U = m.evaluate(y), -m.diagnostics(0.0, y)["velocity"]
    g = ev.geometry
    r = g.points - g.centroid
    cos_t = r[:, 2] / np.linalg.norm(r, axis=1)
    field = m.tension_field.tension(g, ev.traction.sigma, m.g0)
    slope, mean = np.polyfit(cos_t, field, 1)
    return (abs(U / STOKES - 1.0),
            np.max(np.linalg.norm(ev.velocity - [0.0, 0.0, -U], axis=1)) / U,
            slope / (-m.g0 / 3.0), np.std(field - (mean + slope * cos_t)) / (m.g0 / 3.0))


@pytest.mark.parametrize("levels", [(2, 3), pytest.param((3, 4), marks=pytest.mark.slow)])
def test_the_free_sphere_converges_to_the_rigid_one_with_the_level(levels):
    coarse, fine = (_free_sphere(level) for level in levels)
    assert fine[0] < 0.65 * coarse[0]                  # first order in the edge
    assert fine[1] < 0.65 * coarse[1]
    assert abs(fine[2] - 1.0) < 0.01
    assert fine[3] < 0.5 * coarse[3]


@pytest.mark.parametrize("height", [2.0, 3.0])
def test_held_sphere_near_the_wall_is_the_rigid_sphere_of_brenner(height):
    m = TriModel(_scene(height=height), resolution=2)
    g = m.geometry(m.initial_state())
    drag = held_sphere_drag(g, m.mobile_velocity)
    # the same as the solver's rigid body (3N traction unknowns), and close to Brenner
    assert abs(drag / rigid_sphere_drag(g.mesh, g, m.solver) - 1.0) < 2e-4
    assert abs(drag / exact.brenner_drag(height) - 1.0) < 0.015


@pytest.mark.slow
def test_held_sphere_converges_to_brenner_with_the_level():
    errors = []
    for level in (2, 3):
        m = TriModel(_scene(height=2.0), resolution=level)
        g = m.geometry(m.initial_state())
        errors.append(abs(held_sphere_drag(g, m.mobile_velocity) / exact.brenner_drag(2.0) - 1))
    assert errors[1] < 0.6 * errors[0]
    assert errors[1] < 0.007


def _advect_material(model, t_end, steps):
    """Material nodes moved by the membrane velocity (classical RK4, fixed steps)."""
    y = model.initial_state()
    dt = t_end / steps
    for _ in range(steps):
        k1 = material_velocity(model, y)
        k2 = material_velocity(model, y + 0.5 * dt * k1)
        k3 = material_velocity(model, y + 0.5 * dt * k2)
        k4 = material_velocity(model, y + dt * k3)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def _cell_strain_spread(model, y):
    mesh = model.mesh0
    w0, w = _cells(mesh, mesh.vertices), _cells(mesh, y.reshape(-1, 3))
    ratio = (w / w.sum()) / (w0 / w0.sum())     # the uniform dilation divided out
    return float(np.max(np.abs(ratio - 1.0)))


def test_material_elements_keep_their_area_over_a_sedimentation_near_the_wall():
    inc_model = TriModel(_scene(height=2.0), resolution=2)
    mobile = TriModel(_scene("evans-rawicz", height=2.0), resolution=2)
    t_end, steps = 0.1, 10
    y_inc = _advect_material(inc_model, t_end, steps)
    y_mob = _advect_material(mobile, t_end, steps)
    drop = (inc_model.initial_state() - y_inc).reshape(-1, 3)[:, 2].mean()
    assert drop > 0.02                                    # it did settle
    assert _cell_strain_spread(inc_model, y_inc) < 1e-7
    assert _cell_strain_spread(mobile, y_mob) > 1e-3      # a drop's surface flows


def test_a_short_sedimentation_records_the_field_and_its_energy_never_rises():
    from vesiclekit.dynamics.simulate import simulate
    summary, traj = simulate(_scene(height=3.0), "3d", resolution=2, t_end=0.5)
    assert summary["ok"] and summary["steps"] > 3
    e = np.asarray(traj["energy"])
    assert np.all(np.diff(e) <= 1e-9 * np.abs(e).max())
    lo, hi, sigma = (np.asarray(traj[k]) for k in ("tension_min", "tension_max", "tension"))
    g0 = _scene().terms().g0
    assert np.all(lo <= sigma) and np.all(sigma <= hi)
    # the field spans about the rigid sphere's 2 g0/3 around the mean tension
    assert np.all(np.abs((hi - lo) / (2 * g0 / 3) - 1.0) < 0.25)


def test_a_mobile_scene_computes_no_field(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("the tension field must not be solved for this scene")
    monkeypatch.setattr(inc.TensionField, "solve", boom)
    m = TriModel(_scene("evans-rawicz"), resolution=2)
    assert m.tension_field is None
    d = m.diagnostics(0.0, m.initial_state())
    assert "tension_min" not in d and math.isfinite(d["velocity"])


def _both_solvers(level, t_end=1.0):
    from vesiclekit.dynamics.simulate import simulate
    s = _paper_scene("incompressible")
    axi, _ = simulate(s, "axi", t_end=t_end)
    tri, _ = simulate(s, "3d", resolution=level, t_end=t_end)
    return axi, tri


def _paper_scene(model):
    d = Scene.preset("paper-uncharged").to_dict()
    d["tension"]["model"] = model
    d["start"]["height"] = 3.0
    return Scene.from_dict(d)


def test_the_3d_incompressible_run_agrees_with_the_axisymmetric_one():
    axi, tri = _both_solvers(2)
    assert axi["ok"] and tri["ok"]
    assert abs(tri["velocity"] / axi["velocity"] - 1.0) < 0.015
    assert abs(tri["centroid_height"] - axi["centroid_height"]) < 4e-3
    assert abs(tri["tension"] / axi["tension"] - 1.0) < 0.03
    assert abs(tri["tension_max"] / axi["tension_max"] - 1.0) < 0.03
    # and both are far from the mobile membrane (a drop settles faster)
    from vesiclekit.dynamics.simulate import simulate
    mobile, _ = simulate(_paper_scene("evans-rawicz"), "3d", resolution=2, t_end=1.0)
    assert abs(mobile["velocity"]) > 1.15 * abs(tri["velocity"])


@pytest.mark.slow
def test_the_3d_and_axisymmetric_incompressible_runs_converge_together():
    axi, coarse = _both_solvers(2)
    _, fine = _both_solvers(3)
    for key in ("velocity", "centroid_height", "tension_min", "tension_max"):
        assert abs(fine[key] - axi[key]) < 0.7 * abs(coarse[key] - axi[key]), key


@pytest.mark.slow
def test_the_equilibrium_gap_is_the_mobile_one():
    # at rest no flow is left for the field to stop: the gap is a force balance
    from vesiclekit.dynamics.simulate import simulate
    gaps = {}
    for model in ("evans-rawicz", "incompressible"):
        d = Scene.preset("paper-charged").to_dict()
        d["tension"]["model"] = model
        summary, _ = simulate(Scene.from_dict(d), "3d", resolution=2, t_end=60.0)
        assert summary["status"] == "equilibrium", summary["message"]
        gaps[model] = summary["gap"]
    assert abs(gaps["incompressible"] / gaps["evans-rawicz"] - 1.0) < 1e-4


@pytest.mark.slow
@pytest.mark.parametrize("warm_start", [True, False])
def test_an_interrupted_incompressible_run_resumes_as_the_uninterrupted_one(warm_start,
                                                                            monkeypatch):
    # warm started, the field depends on the solves before it (within the GMRES
    # tolerance), and the stiff integrator's Jacobian differentiates it with a step of
    # 1e-6: the checkpoint carries the warm start the Jacobian was formed from, and the
    # resumed run forms the same Jacobian again.  From zero the field is a function of
    # the state alone.  Either way the resumed run takes the same steps to round-off.
    import tempfile
    init = inc.TensionField.__init__
    monkeypatch.setattr(inc.TensionField, "__init__",
                        lambda self, mobility, **kw: init(self, mobility, warm_start=warm_start))

    from vesiclekit.dynamics.simulate import simulate
    d = Scene.preset("paper-charged").to_dict()
    d["tension"]["model"] = "incompressible"
    d["start"]["height"] = 2.0
    sc = Scene.from_dict(d)
    interrupt = interrupt_at(0.5)
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        s1, tr1 = simulate(sc, "3d", out=a, resolution=2, t_end=1.0)
        with pytest.raises(KeyboardInterrupt):
            simulate(sc, "3d", out=b, resolution=2, t_end=1.0, trackers=[interrupt])
        s2, tr2 = simulate(sc, "3d", out=b, resolution=2, t_end=1.0, resume=True)
    assert s2["resumed"] and s1["status"] == s2["status"] == "end_time"
    assert s1["steps"] == s2["steps"]
    assert np.abs(np.asarray(tr1.shapes[-1]) - np.asarray(tr2.shapes[-1])).max() < 1e-11
    assert abs(s1["tension_max"] - s2["tension_max"]) < 1e-9


def test_the_local_schur_preconditioner_cuts_the_iterations_to_the_same_field():
    # the same constrained velocity from both preconditioners; the local Schur complement
    # needs a fraction of the cell-size scaling's iterations, more so on the finer mesh
    iterations = {}
    for level in (2, 3):
        m = TriModel(_scene(height=2.0), resolution=level)
        g = m.geometry(m.initial_state())
        tr = m.traction(g)
        field = m.tension_field
        field.warm_start = False     # each solve from zero
        u = {}
        for pc in ("cells", "local"):
            field.preconditioner = pc
            u[pc] = field.velocity(g, tr)
            iterations[level, pc] = field.last["iterations"]
            assert field.last["residual"] < 1e-7
        assert np.abs(u["cells"] - u["local"]).max() < 1e-6 * np.abs(u["cells"]).max()
    assert iterations[2, "local"] < 0.6 * iterations[2, "cells"]
    assert iterations[3, "local"] < 0.35 * iterations[3, "cells"]
    assert iterations[3, "local"] < 2 * iterations[2, "local"]


def test_the_local_schur_complement_is_symmetric_positive_definite():
    from vesiclekit.tri.incompressible_precond import LocalSchur, area_gradient_matrix
    mesh = _jittered()
    x = mesh.vertices
    B = AreaGradient(x, mesh.faces)
    w = _cells(mesh, x)
    nrm = x / np.linalg.norm(x, axis=1, keepdims=True)
    # the sparse B is the operator's own: the rates of a random velocity
    u = np.random.default_rng(1).standard_normal(x.shape)
    assert np.allclose(area_gradient_matrix(B) @ u.ravel(), B.rates(u), rtol=0, atol=1e-13)
    P = LocalSchur(B, nrm, w)
    A = P.matrix.toarray()
    assert np.abs(A - A.T).max() < 1e-14 * np.abs(A).max()
    assert np.linalg.eigvalsh(A).min() > 0
    r = np.random.default_rng(2).standard_normal(len(x))
    assert np.allclose(A @ P.solve(r), r, atol=1e-10)


@pytest.mark.parametrize("restart", [5, 80])
def test_the_field_gmres_returns_the_solution_and_its_image(restart):
    # A z = b with the image T z of the solution from the Krylov vectors' images, against a
    # dense solve; restarted or not, from zero or from a start
    from vesiclekit.tri.incompressible_precond import gmres_with_images
    rng = np.random.default_rng(4)
    n = 40
    A = np.eye(n) * 3.0 + rng.standard_normal((n, n)) / np.sqrt(n)
    T = rng.standard_normal((7, n))
    b = rng.standard_normal(n)
    exact_z = np.linalg.solve(A, b)
    for x0 in (None, rng.standard_normal(n)):
        z, image, iterations, converged = gmres_with_images(
            lambda v: (A @ v, T @ v), b, tol=1e-11, restart=restart, maxiter=500, x0=x0)
        assert converged and 5 <= iterations < 500
        assert np.abs(z - exact_z).max() < 1e-9 * np.abs(exact_z).max()
        assert np.abs(image - T @ exact_z).max() < 1e-9 * np.abs(T @ exact_z).max()
    *_, converged = gmres_with_images(lambda v: (A @ v, T @ v), b, tol=1e-11, maxiter=3)
    assert not converged
