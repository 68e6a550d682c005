"""Meridian geometry: analytic spheroid curvatures with convergence rates, and the
sign of the bending force by finite differences of the Helfrich energy."""
import math

import numpy as np
import pytest

from vesiclekit.axi.meridian import Meridian
from vesiclekit.physics.tractions import bending_traction
from vesiclekit.shapes import spheroid_area

A, B, HC, EPS = 1.4, 0.75, 3.0, 0.15


def spheroid_exact(t, a=A, b=B):
    """H, K, Lap_s H of the spheroid x = -a cos t, sigma = b sin t (derived by hand)."""
    q = np.sqrt(a * a * np.sin(t) ** 2 + b * b * np.cos(t) ** 2)
    ks = a * b / q**3
    kp = a / (b * q)
    qp = (a * a - b * b) * np.sin(2 * t) / (2 * q)
    qpp = (a * a - b * b) * (np.cos(2 * t) / q - np.sin(2 * t) * qp / (2 * q * q))
    g = 3 * a * b / q**4 + a / (b * q * q)
    dg = -12 * a * b / q**5 - 2 * a / (b * q**3)
    Hp = -(qp / 2) * g
    Hpp = -(qpp / 2) * g - (qp / 2) * dg * qp
    with np.errstate(all="ignore"):
        lap = Hp * (np.cos(t) / np.sin(t)) / q**2 + Hpp / q**2 - Hp * qp / q**3
    pole = np.abs(np.sin(t)) < 1e-12
    lap[pole] = 2 * Hpp[pole] / q[pole] ** 2
    return 0.5 * (ks + kp), ks * kp, lap


def mapped_spheroid(N):
    """A spheroid sampled at t = tau + EPS sin(2 tau): no finite Fourier series."""
    tau = np.pi * np.arange(N) / (N - 1)
    t = tau + EPS * np.sin(2 * tau)
    return Meridian(np.column_stack([HC - A * np.cos(t), B * np.sin(t)])), t


def slope(Ns, errs):
    return np.polyfit(np.log(Ns), np.log(errs), 1)[0]


def test_sphere_is_exact():
    m = Meridian.sphere(33, 2.0)
    assert m.area == pytest.approx(4 * math.pi, rel=1e-13)
    assert m.volume == pytest.approx(4 * math.pi / 3, rel=1e-13)
    assert np.allclose(m.H, 1.0, atol=1e-10) and np.allclose(m.K, 1.0, atol=1e-10)
    assert np.abs(m.lap_H).max() < 1e-7
    assert m.min_height == pytest.approx(1.0, abs=1e-13)
    assert np.allclose(m.normals[0], [-1, 0]) and np.allclose(m.normals[-1], [1, 0])
    assert m.centroid[0] == pytest.approx(2.0, abs=1e-13)


def test_spheroid_curvatures_converge_spectrally():
    Ns = [13, 17, 21, 25, 33]
    eH, eL, eA, eV = [], [], [], []
    for N in Ns:
        m, t = mapped_spheroid(N)
        H, K, lap = spheroid_exact(t)
        eH.append(np.abs(m.H - H).max() + 1e-16)
        eL.append(np.abs(m.lap_H - lap).max())
        eA.append(abs(m.area - spheroid_area(A, B)))
        eV.append(abs(m.volume - 4 * math.pi * A * B * B / 3) + 1e-16)
        assert np.abs(m.K - K).max() < 1e-6
        # the axis limits: kappa_phi -> kappa_s and Lap H -> 2 H'' are built in
        assert m.kappa_phi[0] == m.kappa_s[0]
    # spectral: algebraic orders far above any fixed-order scheme
    assert slope(Ns, eL) < -6, eL
    assert slope(Ns, eA) < -8, eA
    assert eH[-1] < 1e-10 and eV[-1] < 1e-12
    assert eL[-1] < 2e-3


def test_centroid_and_min_height_of_spheroid():
    m = Meridian.spheroid(41, 1.3, 0.8, 2.5)
    assert m.centroid[0] == pytest.approx(2.5, abs=1e-13)
    assert m.min_height == pytest.approx(2.5 - 1.3, abs=1e-13)
    assert m.length == pytest.approx(
        4 * 1.3 * __import__("scipy").special.ellipe(1 - (0.8 / 1.3) ** 2) / 2, rel=1e-10)


def test_bending_traction_is_minus_variation_of_helfrich_energy():
    """dE/de = -Int q_b psi dS for the normal displacement e psi n (E = 2 Int H^2 dS)."""
    N = 41
    base = Meridian.spheroid(N, 1.25, 0.85, 3.0)
    psi = np.cos(2 * base.t) + 0.3 * np.cos(base.t)
    q_b = bending_traction(base.H, base.K, base.lap_H)
    predicted = -base.integrate(q_b * psi)

    def energy(e):
        p = base.points + e * psi[:, None] * base.normals
        return Meridian(p).bending_energy()

    h = 1e-5
    fd = (energy(h) - energy(-h)) / (2 * h)
    assert abs(predicted) > 0.1
    assert fd == pytest.approx(predicted, rel=1e-6)


def test_redistribute_keeps_the_curve_and_clusters():
    m = Meridian.spheroid(49, 1.3, 0.8, 2.0)
    eq = m.redistribute()
    ds = np.diff(eq.arclength)
    assert ds.max() / ds.min() < 1 + 1e-8          # equal arclength
    assert eq.area == pytest.approx(m.area, rel=1e-10)
    assert eq.volume == pytest.approx(m.volume, rel=1e-10)
    cl = m.redistribute(cluster=2.0, cluster_width=0.5)
    d = np.diff(cl.arclength)
    assert d[0] < d[len(d) // 2] / 2.5              # nodes crowd the bottom pole
    assert cl.volume == pytest.approx(m.volume, rel=1e-8)
    # the new nodes lie on the old curve: x^2/a^2 + sigma^2/b^2 = 1
    r = ((cl.points[:, 0] - 2.0) / 1.3) ** 2 + (cl.points[:, 1] / 0.8) ** 2
    assert np.abs(r - 1).max() < 1e-8


def test_bad_input_raises():
    with pytest.raises(ValueError, match="shape"):
        Meridian(np.zeros((10, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        Meridian(np.full((10, 2), np.nan))


def test_min_location_of_a_dimpled_bottom_is_continuous():
    """A bottom with a dimple has its lowest point off the axis: it is found on the
    spectral curve (not at a node) and moves continuously with the shape."""
    def dimpled(a):
        return Meridian.from_parametric(
            65, lambda t: 1.05 - np.cos(t) + a * np.exp(-(t / 0.25) ** 2), np.sin)
    t1, x1 = dimpled(0.05).min_location()
    t2, x2 = dimpled(0.0501).min_location()
    assert t1 > 0.1                                  # off the axis
    g = dimpled(0.05)
    fine = g.evaluate(np.linspace(0, 1.0, 20001))[:, 0].min()
    assert x1 == pytest.approx(fine, abs=1e-9)       # the minimum of the curve itself
    assert x1 < g.points[:, 0].min()                 # below every node
    assert 0 < abs(t2 - t1) < 1e-2                   # continuous in the shape
    assert Meridian.sphere(33, 2.0).min_location() == (0.0, pytest.approx(1.0, abs=1e-13))


def test_redistribute_of_a_dimpled_bottom_keeps_the_curve():
    """Strong clustering at the rim of a dimple: the density's steep flanks used to make
    the Newton inversion bounce unconverged, with nodes out of order and the area off by
    23%.  The bracketed inversion keeps the curve: area and volume to the interpolation
    error, ordered nodes that equidistribute the density."""
    from scipy.special import erf
    m = Meridian.from_parametric(
        49, lambda t: 1.012 - np.cos(t) + 0.1 * np.exp(-(t / 0.25) ** 2), np.sin)
    tmin, _ = m.min_location()
    assert tmin > 0.2                                 # the lowest point is a ring
    c, w = 3.0, 0.154
    r = m.redistribute(cluster=c, cluster_width=w)
    assert r.area == pytest.approx(m.area, rel=1e-5)
    assert r.volume == pytest.approx(m.volume, rel=1e-5)
    s = r.arclength
    assert np.all(np.diff(s) > 0)
    s_star = float(m.arclength_at(tmin))
    k = 0.5 * np.sqrt(np.pi) * c * w
    Phi = s + k * (erf((s - s_star) / w) + erf((s + s_star) / w))
    d = np.diff(Phi)
    assert d.max() / d.min() < 1.0 + 1e-2            # equal steps of the cumulative density
    assert np.diff(s).min() < np.diff(s).max() / 3    # and really clustered


def test_invert_increasing_converges_where_newton_bounces():
    """A steep step in an increasing function: Newton alone cycles between the flanks;
    the safeguarded iteration reaches every root to round-off."""
    from scipy.special import erf
    from vesiclekit.axi.meridian import RedistributionError, invert_increasing
    def F(x):
        return x + 40.0 * erf((x - 0.3) / 0.01)
    def dF(x):
        return 1.0 + 40.0 * 2.0 / np.sqrt(np.pi) / 0.01 * np.exp(-((x - 0.3) / 0.01) ** 2)
    target = np.linspace(F(0.0), F(1.0), 200)
    x = invert_increasing(F, dF, target, 0.0, 1.0, np.linspace(0.0, 1.0, 200), tol=1e-14)
    assert np.abs(F(x) - target).max() < 1e-12
    assert np.all(np.diff(x) > 0)
    with pytest.raises(RedistributionError, match="did not converge"):
        invert_increasing(F, dF, target, 0.0, 1.0, np.linspace(0.0, 1.0, 200), tol=1e-14,
                          maxiter=3)


def test_algebraic_cluster_grades_a_narrow_core_smoothly():
    """A cluster 20 times the density in a core 0.012 wide at the pole of a sphere 1e-3
    above the wall (the film cluster of a start at that gap): with the algebraic profile
    the spacing grows geometrically away from the core (neighbour ratio below 1.3), the
    curve stays resolved (interpolation error 2e-5, far below the gap) and keeps its
    area and volume; a Gaussian of the same width jumps from dense to sparse within a
    few nodes (ratio 3.8) and leaves the curve unresolved (error 6e-3)."""
    m = Meridian.sphere(49, 1.001)
    r = m.redistribute(cluster=20.0, cluster_width=0.012, profile="algebraic")
    d = np.diff(r.arclength)
    assert d[0] < 0.004                              # measured 0.0032 (mean 0.065)
    assert np.all(d[1:] / d[:-1] < 1.3)              # measured 1.24
    assert r.resolution_error < 5e-5                 # measured 1.9e-5
    assert r.area == pytest.approx(m.area, rel=1e-7)
    assert r.volume == pytest.approx(m.volume, rel=1e-6)
    assert np.abs(np.hypot(r.points[:, 0] - 1.001, r.points[:, 1]) - 1).max() < 1e-10
    gs = m.redistribute(cluster=20.0, cluster_width=0.012, profile="gauss")
    dg = np.diff(gs.arclength)
    assert np.max(dg[1:] / dg[:-1]) > 2.5
    assert gs.resolution_error > 1e-3
    with pytest.raises(ValueError, match="profile = 'cubic'"):
        m.redistribute(cluster=1.0, profile="cubic")
    with pytest.raises(ValueError, match="profile"):
        m.redistribute(cluster=[1.0, 2.0], cluster_width=[0.1, 0.2], profile=["gauss"])
