"""3D dynamics: the explicit step's stability cap, the equilibrium event, the bending operator.

* Heun's method (rk21) has R(z) = 1 + z + z^2/2 with R(-2) = 1: an error-controlled
  step that drifts to the stability boundary leaves the stiffest mode at a constant,
  nonzero amplitude and rate -- a spurious fixed point of the integrator, so node speeds
  never fall and the equilibrium event never fires.  ``model.dt_limit`` caps the step at
  0.8 * 2/|lambda_max| (power iteration) and the mode decays.
* The jet Laplace-Beltrami stencil is indefinite (positive eigenvalues, also in its
  area-symmetrised part), so the jet bending flow has growing mesh modes; the cotangent
  Laplacian is symmetric negative semi-definite and jet H + cotangent Lap_s H is stable.
"""
import math
from types import SimpleNamespace

import numpy as np
import pytest
import scipy.linalg

from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Numerics, Scene
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import icosphere
from vesiclekit.tri.model import TriModel


class StiffRelaxation:
    r"""Linear relaxation :math:`\dot y = -\Lambda (y - 1)`, one slow and one stiff mode."""

    def __init__(self, rates=(0.5, 1000.0), cap=True):
        self.rates = np.asarray(rates, dtype=float)
        if cap:
            self.dt_limit = lambda y: 0.8 * 2.0 / self.rates.max()

    def initial_state(self):
        return np.array([1.5, 1.001])

    def rhs(self, t, y):
        return -self.rates * (y - 1.0)

    def diagnostics(self, t, y):
        return {"centroid_height": float(y[0]), "velocity": float(self.rhs(t, y)[0]),
                "gap": float(y[0]), "area_strain": 0.0, "tension": 0.0,
                "reduced_volume": 1.0, "volume_error": 0.0}

    # remesh, correct and extra_saved are optional in the model protocol
    def shape(self, y):
        return np.asarray(y).copy()

    def check(self, y):
        pass


def _scene():
    num = Numerics(t_end=100.0, rtol=1e-5, atol=1e-8, equilibrium_velocity=1e-5,
                   equilibrium_time=2.0, save_every=10.0, integrator="rk21")
    return SimpleNamespace(name="stiff", numerics=num, physical=None)


def test_uncapped_heun_parks_a_stiff_mode_at_the_stability_boundary():
    summary, traj = simulate(_scene(), model=StiffRelaxation(cap=False), t_end=30.0)
    assert summary["status"] == "end_time"
    late = (traj["t"] > 20) & (traj["t"] < 29.9)
    # the step sits at 2/lambda and the stiff mode keeps a constant nonzero rate
    assert np.allclose(traj["dt"][late], 2.0 / 1000.0, rtol=0.02)
    assert np.all(traj["max_speed"][late] > 1e-3)


def test_capped_heun_reaches_equilibrium():
    summary, traj = simulate(_scene(), model=StiffRelaxation(cap=True))
    assert summary["status"] == "equilibrium"
    assert summary["max_speed"] < 1e-5
    assert np.max(traj["dt"]) <= 0.8 * 2.0 / 1000.0 * (1 + 1e-12)
    # slow mode decays as exp(-t/2): 0.5 e^(-t/2) < 1e-5/0.5 at t > 2 ln(2.5e4) = 20.3
    assert 20.0 < summary["t_final"] < 30.0


def _normal_jacobian(model, y):
    """J_ij = d(normal node velocity i)/d(normal displacement of node j), by differences."""
    n = model.geometry(y).normals
    f0 = model.rhs(0.0, y).reshape(-1, 3)
    eps = 1e-6
    J = np.empty((len(n), len(n)))
    for j in range(len(n)):
        yp = y.reshape(-1, 3).copy()
        yp[j] += eps * n[j]
        J[:, j] = np.einsum("ij,ij->i", model.rhs(0.0, yp.ravel()).reshape(-1, 3) - f0, n) / eps
    return J


def test_stiffest_rate_matches_the_jacobian_spectrum():
    m = TriModel(Scene.preset("paper-charged"), resolution=2, stabilize=False)
    y = m.initial_state()
    ev = np.linalg.eigvals(_normal_jacobian(m, y))
    lam = ev[np.argmax(np.abs(ev))]
    assert lam.real < 0 and abs(lam.imag) < 1e-6 * abs(lam)   # real, decaying
    # power iteration converges slowly here (the sphere's eigenvalues come in
    # near-degenerate multiplets): 0.4% low after 300 products
    rate = m.stiffest_rate(y, rtol=1e-5, max_iter=300)
    assert rate == pytest.approx(abs(lam), rel=1e-2)
    assert m.dt_limit(y) == pytest.approx(1.6 / rate, rel=1e-3)


def _laplacian_matrix(g):
    return np.column_stack([g.laplace_beltrami(e) for e in np.eye(len(g.H))])


def test_jet_laplacian_is_indefinite_cotangent_is_not():
    g_jet = surface_geometry(icosphere(2), "jet")
    g_cot = surface_geometry(icosphere(2), "meyer")
    A = g_cot.vertex_areas
    Lc = _laplacian_matrix(g_cot)
    S = A[:, None] * Lc
    assert np.linalg.norm(S - S.T) < 1e-12 * np.linalg.norm(S)     # symmetric in A
    ev = scipy.linalg.eigh(S, np.diag(A), eigvals_only=True)
    assert ev.max() < 1e-10 * abs(ev.min())                        # negative semi-definite
    Lj = _laplacian_matrix(g_jet)
    Aj = g_jet.vertex_areas
    Sj = Aj[:, None] * Lj
    assert np.linalg.norm(Sj - Sj.T) > 0.05 * np.linalg.norm(Sj)   # not symmetric
    evj = scipy.linalg.eigh(0.5 * (Sj + Sj.T), np.diag(Aj), eigvals_only=True)
    # the symmetrised jet stencil still has growing (anti-diffusive) modes: 17 at level 2
    assert np.sum(evj > 0) >= 10 and evj.max() > 0.2 * abs(evj.min())


@pytest.mark.parametrize("method, grows", [("jet", True), ("meyer", False),
                                            ("jet-cotan", False)])
def test_linearised_bending_flow_growth(method, grows):
    m = TriModel(Scene.preset("paper-charged"), resolution=2, geometry_method=method,
                 stabilize=False)
    ev = np.linalg.eigvals(_normal_jacobian(m, m.initial_state()))
    if grows:
        assert ev.real.max() > 1.0          # level 2: +3.4 per t0
    else:
        assert ev.real.max() < 0.0          # only decaying modes (rigid ones ~ -0.06)


def test_default_geometry_is_jet_cotan():
    assert TriModel(Scene.preset("paper-uncharged"), resolution=2).geometry_method == "jet-cotan"


@pytest.mark.slow
def test_paper_charged_3d_reaches_equilibrium_at_the_axisymmetric_gap():
    scene = Scene.preset("paper-charged")
    axi, _ = simulate(scene, "axi")
    tri, _ = simulate(scene, "3d", resolution=3, t_end=60.0)
    assert axi["status"] == "equilibrium" and tri["status"] == "equilibrium"
    assert tri["gap"] == pytest.approx(axi["gap"], rel=3e-3)
    assert tri["area_strain"] == pytest.approx(axi["area_strain"], rel=1e-2)
    assert abs(tri["volume_error"]) < 1e-6 and math.isfinite(tri["tension"])
    # at rest the net vertical membrane force vanishes in 3D too (it jitters with the
    # stiff modes' drag at a few 1e-5 under ros34s; a draining film has 1e-2 to 1)
    assert abs(tri["force_balance"]) < 1e-4 and abs(axi["force_balance"]) < 1e-5


def test_3d_force_balance_ignores_a_uniform_pressure(monkeypatch):
    """The 3D diagnostic F_z/(g0 V) is the whole weight (-1) where nothing holds the
    vesicle up, and a uniform pressure -- which exerts no net force on a closed surface
    but which the vertex quadrature does not integrate to zero on a deformed mesh
    (sum_i w_i n_i != 0) -- does not change it.  (On the level-2 equilibrium the raw
    quadrature reads -0.023 for this reason; the diagnostic reads ~0.)"""
    import vesiclekit.dynamics.base as model_base   # where both models take the traction
    from vesiclekit.physics.tractions import Traction
    m = TriModel(Scene.preset("paper-charged"), resolution=2)
    assert m.diagnostics(0.0, m.initial_state())["force_balance"] == pytest.approx(-1.0,
                                                                                   abs=1e-9)
    x = m.initial_state().reshape(-1, 3)
    x[:, 2] = 7.0 + 0.8 * (x[:, 2] - 7.0) + 0.1 * x[:, 0] ** 2   # an egg, far from the wall
    y = x.ravel()
    g = m.geometry(y)
    assert abs(np.dot(g.normals[:, 2], g.weights)) > 1e-4 * g.area  # the defect is there
    before = m.diagnostics(0.0, y)["force_balance"]
    plain = model_base.membrane_traction

    def with_pressure(*args, **kw):
        t = plain(*args, **kw)
        return Traction(t.normal + 50.0 * m.g0, t.vector, t.sigma, t.parts)
    monkeypatch.setattr(model_base, "membrane_traction", with_pressure)
    m._cache = None
    assert m.diagnostics(0.0, y)["force_balance"] == pytest.approx(before, abs=1e-10)


@pytest.mark.slow
def test_paper_charged_3d_level_2_rests_with_balanced_forces():
    s, tr = simulate(Scene.preset("paper-charged"), "3d", resolution=2, t_end=60.0)
    assert s["status"] == "equilibrium", s
    assert abs(s["force_balance"]) < 1e-4
    assert tr.force_balance[0] == pytest.approx(-1.0, abs=1e-9)
    assert np.any((tr.force_balance < -0.1) & (tr.gap < 0.3))  # the film drains first
