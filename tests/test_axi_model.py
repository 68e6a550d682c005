"""AxiModel: the model protocol, conservation, the scene's terms honoured, events."""
import math
from pathlib import Path

import numpy as np
import pytest

from vesiclekit import exact
from vesiclekit.axi.model import AxiModel
from vesiclekit.errors import ContactError, StepFailure
from vesiclekit.scene import Scene
from vesiclekit.shapes import reduced_volume

KEYS = {"centroid_height", "velocity", "gap", "area_strain", "tension", "reduced_volume",
        "volume_error"}


@pytest.fixture(scope="module")
def stiff():
    return AxiModel(Scene.preset("stiff-drop"), resolution=33)


def test_initial_state_and_diagnostics(stiff):
    y = stiff.initial_state()
    assert y.shape == (66,)
    d = stiff.diagnostics(0.0, y)
    assert set(d) >= KEYS
    assert d["centroid_height"] == pytest.approx(6.0, abs=1e-12)
    assert d["gap"] == pytest.approx(5.0, abs=1e-12)
    assert abs(d["area_strain"]) < 1e-14 and abs(d["volume_error"]) < 1e-14
    assert stiff.area0 == pytest.approx(4 * math.pi, rel=1e-12)


def test_stiff_vesicle_settles_like_barts_drop(stiff):
    """Far from the wall the t = 0 centroid velocity is within 1e-3 of Bart's drop (near
    it a sphere that is free to deform moves differently from one held spherical)."""
    for h in (6.0, 10.0):
        sc = Scene.preset("stiff-drop").replace(start_height=h)
        m = AxiModel(sc, resolution=33)
        v = m.diagnostics(0.0, m.initial_state())["velocity"]
        assert -v == pytest.approx(exact.bart_settling_velocity(h, 1.0), rel=1e-3)


def test_prolate_start_for_reduced_volume():
    sc = Scene.preset("stiff-drop").replace(reduced_volume=0.9, shape="prolate")
    m = AxiModel(sc, resolution=49)
    g = m.geometry(m.initial_state())
    # equal-arclength nodes on the spheroid: spectral, not exact (4e-7 at N = 33)
    assert g.area == pytest.approx(4 * math.pi, rel=1e-7)
    assert reduced_volume(g.area, g.volume) == pytest.approx(0.9, rel=1e-7)
    height = g.points[:, 0].max() - g.points[:, 0].min()
    width = 2 * g.points[:, 1].max()
    assert height > width   # axis vertical


def test_rhs_conserves_volume_and_the_node_distribution(stiff):
    y = stiff.initial_state().copy()
    sc = Scene.preset("paper-uncharged").replace(start_height=1.6)
    m = AxiModel(sc, resolution=33)
    y = m.initial_state()
    f = m.rhs(0.0, y)
    g = m.geometry(y)
    dt = 1e-4
    g1 = m.geometry(y + dt * f)
    g2 = m.geometry(y + 2 * dt * f)
    # dV/dt = 0: the volume changes only at second order in dt
    assert abs(g1.volume - g.volume) < 1e-9 * g.volume
    # s'/L is kept by the tangential field: it changes only at second order in dt,
    # while moving the nodes along the normal alone changes it at first order
    r0, r1 = (gg.ds_dt / gg.length for gg in (g, g1))
    assert np.abs(r1 - r0).max() < 1e-9
    V = f.reshape(-1, 2)
    un = np.sum(V * g.normals, axis=1)
    gn = m.geometry(y + dt * (un[:, None] * g.normals).ravel())
    assert np.abs(gn.ds_dt / gn.length - r0).max() > 1e-7


def test_correct_restores_the_volume(stiff):
    y = stiff.initial_state()
    y = y + 1e-6 * (stiff.geometry(y).normals * np.cos(np.linspace(0, 3, 33))[:, None]).ravel()
    assert stiff.geometry(y).volume != pytest.approx(stiff.volume0, rel=1e-8)
    yc = stiff.correct(y)
    g = stiff.geometry(yc)
    assert abs(g.volume - stiff.volume0) < 1e-12 * stiff.volume0


def test_correct_refuses_a_volume_drift_no_step_makes(stiff):
    """One step's quadrature drift is ~1e-10; a 0.3% drift is a corrupted state."""

    y = stiff.initial_state()
    y[0::2] = 1.001 * (y[0::2] - 6.0) + 6.0
    with pytest.raises(StepFailure, match="volume drifted"):
        stiff.correct(y)


def test_jacobian_matches_finite_differences():
    sc = Scene.preset("paper-charged").replace(start_height=1.4)
    m = AxiModel(sc, resolution=25)
    y = m.initial_state()
    J = m.jacobian(0.0, y)
    for j in (6, 20, 31):
        e = 1e-6
        yp, ym = y.copy(), y.copy()
        yp[j] += e
        ym[j] -= e
        col = (m.rhs(0, yp) - m.rhs(0, ym)) / (2 * e)
        # the frozen-mobility Jacobian holds the stiff part: agreement to ~1e-3 (it leaves
        # out how the kernels change with the shape)
        assert np.abs(col - J[:, j]).max() < 3e-2 * np.abs(col).max()
    # on a stiff (grid-scale) normal perturbation it is accurate to a few 1e-3
    g = m.geometry(y)
    psi = np.cos(16 * g.t)
    d = (psi[:, None] * g.normals).ravel()
    e = 1e-7
    col = (m.rhs(0, y + e * d) - m.rhs(0, y - e * d)) / (2 * e)
    assert np.abs(col - J @ d).max() < 3e-3 * np.abs(col).max()


def test_jacobian_holds_the_restoring_tangential_field():
    # a tangential shift of the nodes along the sphere at parameter frequency 14 hardly
    # changes the shape: the rhs answers with the restoring tangential field (rate
    # tangential_rate), which goes through no Stokes solve; a Jacobian without it treats
    # that mode explicitly (J d ~ 0 here, an error of 100%)
    sc = Scene.preset("paper-charged").replace(start_height=1.4)
    m = AxiModel(sc, resolution=25)
    y = m.initial_state()
    J = m.jacobian(0.0, y)
    g = m.geometry(y)
    tau = np.column_stack([g.normals[:, 1], -g.normals[:, 0]])
    d = (np.sin(14 * g.t)[:, None] * tau).ravel()
    e = 1e-7
    col = (m.rhs(0, y + e * d) - m.rhs(0, y - e * d)) / (2 * e)
    assert np.abs(col).max() > 0.5 * m.tangential_rate
    assert np.abs(col - J @ d).max() < 0.3 * np.abs(col).max()


def test_small_vesicle_in_salt_comes_to_rest():
    # 1 um, Debye length 5.5 nm, from 3 radii: it rests at a gap of 0.10501 R0 after
    # t ~ 10.  With the restoring tangential field missing from the Jacobian, ros34's
    # step controller parked at tangential_rate * dt = 2, where the explicit treatment
    # of that mode has the amplification -1: the nodes swayed with period two at speeds
    # 1e-3 - 1e-2 and the run reached its end time (t = 2000) at the same gap
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    sc = Scene.from_dict(point_scene_dict(load_scene_dict("paper-charged"), {
        "radius_um": 1.0, "debye_nm": 5.5, "start_height": 3.0}), name="salt-1um")
    summary, _ = simulate(sc, "axi", progress=False, t_end=200.0)
    assert summary["status"] == "equilibrium"
    assert summary["t_final"] < 100.0
    assert summary["gap"] == pytest.approx(0.10501, abs=1e-5)


def test_check_contact_and_nan(stiff):
    y = stiff.initial_state().copy()
    y[0::2] -= 5.5   # push the bottom through the wall
    with pytest.raises(ContactError, match="wall"):
        stiff.check(y)
    y = stiff.initial_state().copy()
    y[5] = np.nan
    with pytest.raises(StepFailure, match="non-finite"):  # a trial state: retried
        stiff.check(y)
    stiff.check(stiff.initial_state())


def test_uncharged_scene_never_evaluates_electrostatics(monkeypatch):
    import vesiclekit.physics.tractions as tr

    def boom(*a, **k):
        raise AssertionError("electrostatic pressure evaluated")
    monkeypatch.setattr(tr, "electrostatic_pressure", boom)
    m = AxiModel(Scene.preset("paper-uncharged").replace(start_height=1.5), resolution=25)
    y = m.initial_state()
    assert np.all(np.isfinite(m.rhs(0.0, y)))
    m.diagnostics(0.0, y)
    charged = AxiModel(Scene.preset("paper-charged").replace(start_height=1.5), resolution=25)
    with pytest.raises(AssertionError, match="electrostatic"):   # the watch works
        charged.rhs(0.0, charged.initial_state())


def test_remesh_clusters_near_the_wall():
    sc = Scene.preset("paper-uncharged").replace(start_height=1.05)
    m = AxiModel(sc, resolution=33)
    y = m.initial_state()
    g = m.geometry(y)
    ds = np.diff(g.arclength)
    assert ds[0] < 0.5 * ds[len(ds) // 2]           # clustered from the start
    # a state with equal arclength gets redistributed; the shape is kept
    eq = g.redistribute().points.ravel()
    y2 = m.remesh(eq)
    assert not np.allclose(y2, eq)
    # (the clustered 33-node curve is resolved to ~1e-7; correct() restores the volume)
    assert m.geometry(y2).volume == pytest.approx(g.volume, rel=1e-6)


def test_tilted_scene_is_refused():
    sc = Scene.preset("stiff-drop").replace(tilt_deg=10.0, reduced_volume=0.9)
    with pytest.raises(ValueError, match="tilt_deg"):
        AxiModel(sc)


def test_rhs_on_a_trial_state_through_the_wall_raises_contact(stiff):
    y = stiff.initial_state().copy()
    y[0::2] -= 5.2
    with pytest.raises(ContactError):
        stiff.rhs(0.0, y)


def test_stiff_charged_vesicle_rests_near_the_rigid_sphere_gap():
    """The equilibrium gap tends to the undeformed sphere's as g0 -> 0 (a physics check
    across the whole chain: tractions, solver, model, run loop)."""
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.physics.electrostatics import rigid_sphere_equilibrium_gap
    base = Scene.preset("paper-charged")
    es = base.electrostatics
    excess = []
    for g0 in (0.5, 2.0):
        sc = base.replace(g0=g0, physical=None, start_height=2.0)
        s, _ = simulate(sc, "axi", resolution=33)
        assert s["status"] == "equilibrium"
        rigid = rigid_sphere_equilibrium_gap(g0, es.psi_ie, es.kappa_ie)
        excess.append(s["gap"] / rigid - 1)
    assert 0 < excess[0] < 0.03          # g0 = 0.5: within 3 % (measured 1.7 %)
    assert excess[0] < excess[1] / 2     # and closer than the softer vesicle


def test_a_dip_of_the_interpolant_between_clear_nodes_is_not_a_contact():
    """Every node stands 1.7e-3 above the wall; a kink at one node makes the spectral
    curve dip through the wall between two others.  The nodes do not resolve that dip:
    it is refused as unresolved (StepFailure, retried with a smaller step), never
    reported as a contact.  A node through the wall is a contact."""

    m = AxiModel(Scene.preset("paper-charged").replace(start_height=1.0017), resolution=33)
    y = m.initial_state().reshape(-1, 2).copy()
    y[2, 0] += 0.02
    g = m.geometry(y.ravel())
    assert g.points[:, 0].min() > 1.6e-3 and g.min_height < 0
    with pytest.raises(StepFailure, match="not resolved by 33"):
        m.check(y.ravel())
    with pytest.raises(StepFailure, match="not resolved"):
        m.rhs(0.0, y.ravel())
    y = m.initial_state().reshape(-1, 2).copy()
    y[:, 0] -= 0.002
    with pytest.raises(ContactError, match="node 0 of 33"):
        m.check(y.ravel())


def test_start_at_gap_1e_3_is_resolved():
    """The clustering at a start 1e-3 above the wall resolves the film: the curve's
    interpolation error is far below the gap, nodes crowd the bottom."""
    m = AxiModel(Scene.preset("extreme-near-start"))
    g = m.geometry(m.initial_state())
    assert g.min_height == pytest.approx(1e-3, rel=1e-9)
    assert g.resolution_error < 0.05 * 1e-3
    d = np.diff(g.arclength)
    assert d[0] < d[len(d) // 2] / 3
    m.check(m.initial_state())


def test_resolution_zero_is_refused_and_a_coarse_one_warns():
    import warnings
    from vesiclekit.axi.model import minimum_resolution
    sc = Scene.preset("paper-charged")
    for bad in (0, 8, -3):
        with pytest.raises(ValueError, match="resolution"):
            AxiModel(sc, resolution=bad)
    need = minimum_resolution(sc)
    assert 10 < need <= 49
    with pytest.warns(UserWarning, match=rf"resolution = 9 .*resolution >= {need}"):
        AxiModel(sc, resolution=9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        AxiModel(sc, resolution=need)
        AxiModel(sc)
    # a 1 nm Debye layer on a 50 um vesicle: the default cannot resolve it
    big = Scene.preset("extreme-screened-large")
    assert minimum_resolution(big) > 49
    with pytest.warns(UserWarning, match="resolution = 49"):
        AxiModel(big)


def test_film_cluster_only_for_films_thinner_than_the_gaussian_zones_resolve():
    """The graded film cluster aims at sqrt(2 gap)/16 at the smallest gap: it is off at
    paper-charged's equilibrium gap (the Gaussian zones resolve it; the equilibrium is
    unchanged) and without a wall, and strong at a gap of 1e-3."""
    import math
    from vesiclekit.axi.meridian import Meridian
    m = AxiModel(Scene.preset("paper-charged"))
    assert m.film_cluster(Meridian.sphere(49, 1.2437)) is None
    assert m.film_cluster(Meridian.sphere(49, 1.02)) is None
    g = Meridian.sphere(49, 1.001)
    c, w = m.film_cluster(g)
    # sized for the gap on the clustering ladder (within 5% of 1e-3)
    assert m.clustering_gap(g) == pytest.approx(1e-3, rel=0.05)
    h = math.sqrt(2 * m.clustering_gap(g)) / 16
    assert w == pytest.approx(4 * h, rel=1e-9)
    assert 1 + c + 2 * m.max_cluster == pytest.approx(np.pi / 48 / h, rel=1e-6)
    free = AxiModel(Scene.preset("paper-uncharged").replace(wall=False))
    assert free.film_cluster(Meridian.sphere(49, 1.001)) is None


FILM_STATE = Path(__file__).parent / "data" / "axi_film_r10.5um_t3546.txt"


def _film_model():
    # the uncharged 10.5 um vesicle of Fig. 8 after 33 minutes: a dimpled film, its rim
    # 3.0e-4 R0 (3.1 nm) above the wall, at the default 49 nodes
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    sc = Scene.from_dict(point_scene_dict(load_scene_dict("paper-charged"), {
        "radius_um": 10.5, "charged": False, "start_height": 7.0}), name="film-10.5um")
    m = AxiModel(sc)
    y = np.loadtxt(FILM_STATE).ravel()
    return sc, m, y


def test_a_redistribution_that_resolves_the_film_worse_is_refused():
    sc, m, y = _film_model()
    g = m.geometry(y)
    new = m._redistributed(g)
    # the wanted clustering puts a core narrower than the spacing 49 nodes reach: the
    # curve in the new parameter is known to 7e-5 R0, against 4e-6 for the nodes the
    # dynamics carried, just inside the resolution test (a quarter of the film)
    assert m.resolved(g) and m.resolved(new)
    assert new.resolution_error > 10 * g.resolution_error
    assert not m.resolves_as_well(new, g)
    assert m.resolves_as_well(g, g)


def test_the_film_drains_on_without_a_burst():
    # from that state the run went on with steps of about 2 t0 until a redistribution
    # took the worse-resolved nodes; then the step fell to 1e-4 t0 for 3400 steps, below
    # 1e-9 t0, and the run failed with the film unresolved.  Kept nodes: 40 t0 in ~25 steps.
    from vesiclekit.dynamics.simulate import simulate
    sc, m, y = _film_model()
    m._y0 = y.copy()
    sc = sc.replace(numerics={"max_steps": 150})
    summary, traj = simulate(sc, "axi", model=m, progress=False, t_end=40.0)
    assert summary["status"] == "end_time", summary["message"]
    assert summary["steps"] < 60
    assert 2.9e-4 < summary["gap"] < 3.0e-4   # still draining, slowly


def _flattened_rear(N):
    """A unit sphere at h = 3 with its rear (top pole) pushed in: the shape of a heavy
    vesicle falling (curvature from 1 at the front to -0.94 at the rear)."""
    from vesiclekit.axi.meridian import Meridian
    t = np.pi * np.arange(N) / (N - 1)
    return Meridian(np.column_stack([3.0 - np.cos(t) - 0.35 * np.exp(-((np.pi - t) / 0.6) ** 2),
                                     np.sin(t)]))


def _kinematic_growth(m, g, U):
    """Largest growth rate of the node motion of a rigid translation ``U`` (the fluid
    velocity held fixed, the nodes moved as the model moves them), by finite differences."""
    U = np.asarray(U, dtype=float)
    y = g.points.ravel()
    N = g.N

    def nodes(yv):
        h = m.geometry(yv)
        un = h.normals @ U
        return np.asarray(m.node_velocity(h, un - h.integrate(un) / h.area)).ravel()

    J = np.zeros((2 * N, 2 * N))
    e = 1e-7
    for j in range(2 * N):
        if j in (1, 2 * N - 1):   # sigma at the poles stays on the axis
            continue
        yp, ym = y.copy(), y.copy()
        yp[j] += e
        ym[j] -= e
        J[:, j] = (nodes(yp) - nodes(ym)) / (2 * e)
    return float(np.linalg.eigvals(J).real.max())


def test_restoring_rate_beats_the_sawtooth_fed_by_the_normal_motion():
    # A rigid translation only moves the shape: every node motion of it is neutral in the
    # continuum.  On a shape of varying curvature the nodes, moved along their spectral
    # normals, feed a node-to-node tangential sawtooth at about 0.6 |u_n| / ds (the
    # sawtooth tilts the normals at the nodes); at 75 nodes and the fall speed of a
    # 50 um vesicle (0.3 R0/t0) it grows at 7 per t0 with the fixed restoring rate 1
    # (tangential_feed = 0), which the 50 um / 5.5 nm point failed on during its fall.
    # With the rate following |u_n| / ds it is damped at every node count.
    sc = Scene.preset("paper-charged").replace(start_height=3.0)
    for N in (49, 81):
        m = AxiModel(sc, resolution=N)
        g = _flattened_rear(N)
        m.tangential_feed = 0.0
        fixed = _kinematic_growth(m, g, (-0.3, 0.0))
        m.tangential_feed = 2.0
        following = _kinematic_growth(m, g, (-0.3, 0.0))
        assert fixed > 0.05 * (N - 1) * 0.3 + 1.0
        assert following < 0.02
    # a sphere translating has no such mode, and the rate is the fixed one at rest
    m = AxiModel(sc, resolution=75)
    assert _kinematic_growth(m, m.geometry(m.initial_state()), (-0.3, 0.0)) < 1e-3
    g = m.geometry(m.initial_state())
    assert np.all(m.restoring_rate(g, np.zeros(g.N)) == m.tangential_rate)
    beta = m.restoring_rate(g, np.full(g.N, 0.3))
    assert beta == pytest.approx(2.0 * 0.3 * 74 / g.length, rel=1e-6)


@pytest.mark.parametrize("height", [1.3, 1.05, 1.01])
def test_the_cheap_fit_test_only_keeps_nodes_the_full_one_keeps(height):
    """fits_plainly (no redistributed meridian built) is a sufficient test: where it
    says the nodes fit, the full test on the redistributed meridian says so too; nodes
    moved off the wanted distribution are not kept by it."""
    scene = Scene.preset("paper-charged").replace(start_height=height)
    m = AxiModel(scene)
    g = m.geometry(m.initial_state())
    assert m.fits_plainly(g)                     # the start is the wanted distribution
    assert m._fits(g, m._redistributed(g))
    # the same curve with equal-arclength nodes: at 1.3 R0 the clustering is mild and
    # both tests keep them; nearer the wall neither does
    flat = g.redistribute()
    assert m._fits(flat, m._redistributed(flat)) == (height > 1.1)
    assert m.fits_plainly(flat) == (height > 1.1)


def test_compiled_node_velocity_is_the_numpy_formula_to_the_last_bit():
    """AxiModel.node_velocity (one compiled call, vesiclekit.axi.node_motion) against the
    same formulas written in numpy: u_n n + v_t tau with the arclength-keeping v_t, plus
    the restoring field v_r tau, the poles on the axis; on a perturbed, clustered shape
    near the wall with a node-dependent restoring rate."""
    from vesiclekit.axi.model import _high_pass
    m = AxiModel(Scene.preset("paper-charged").replace(start_height=1.1))
    y = m.initial_state() + 1e-3 * np.sin(np.arange(2 * m.N))
    g = m.geometry(y)
    ev = m.evaluate(y)
    un = ev.un - ev.un_mean
    S = g.spectral
    Ae = S["Aeven"]
    lam = float(Ae[0] @ (g.kappa_s * g.ds_dt * un)) / float(Ae[0] @ g.ds_dt)
    vt = S["Sint"] @ (Ae[1:] @ ((lam - g.kappa_s * un) * g.ds_dt))
    beta = m.restoring_rate(g, un)
    assert np.ptp(beta) > 0
    HP = S["Ccos"] @ ((Ae @ np.log(g.ds_dt)) * _high_pass(g.degree))
    a = Ae @ (-beta * HP * g.ds_dt)
    a[0] = 0.0
    vr = S["Sint"] @ a[1:]
    tau = np.column_stack([g.normals[:, 1], -g.normals[:, 0]])
    V = un[:, None] * g.normals + vt[:, None] * tau
    R = vr[:, None] * tau
    V[0, 1] = V[-1, 1] = R[0, 1] = R[-1, 1] = 0.0
    assert np.array_equal(m.node_velocity(g, un), V + R)
    assert np.array_equal(m._restoring_velocity(g, beta), R)
    assert np.array_equal(m._tangential_velocity(g, un), vt)
