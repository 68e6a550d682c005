"""Ring kernels against direct numerical azimuthal integration of the 3D kernels."""
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import ellipe, ellipk, ellipkm1

from vesiclekit import greens
from vesiclekit.axi import kernels


def stokeslet(X, Y):
    r = X - Y
    d = math.sqrt(r @ r)
    return np.eye(3) / d + np.outer(r, r) / d**3


def blake_image(X, Y):
    """Image part of Blake's tensor, written independently from the numba code (loops)."""
    h = Y[2]
    R = X - np.array([Y[0], Y[1], -h])
    Rn = math.sqrt(R @ R)
    G = -(np.eye(3) / Rn + np.outer(R, R) / Rn**3)
    m = np.array([1.0, 1.0, -1.0])
    for i in range(3):
        for j in range(3):
            dij, di3, d3j = float(i == j), float(i == 2), float(j == 2)
            B = (h * (dij / Rn**3 - 3 * R[i] * R[j] / Rn**5) + di3 * R[j] / Rn**3
                 - (dij * R[2] + R[i] * d3j) / Rn**3 + 3 * R[i] * R[2] * R[j] / Rn**5)
            G[i, j] += 2 * h * m[j] * B
    return G


def ring_by_quadrature(x0, s0, x, s, kern):
    """sigma * Int_0^2pi e_a . G . e_b(phi) dphi with scipy's adaptive quadrature."""
    X = np.array([s0, 0.0, x0])
    out = np.zeros(4)
    for a in range(4):
        al, bt = divmod(a, 2)

        def comp(phi):
            c, sn = math.cos(phi), math.sin(phi)
            G = kern(X, np.array([s * c, s * sn, x]))
            ea = (np.array([0, 0, 1.0]), np.array([1.0, 0, 0]))[al]
            eb = (np.array([0, 0, 1.0]), np.array([c, sn, 0.0]))[bt]
            return s * (ea @ G @ eb)
        out[a] = 2 * quad(comp, 0, math.pi, epsabs=1e-13, epsrel=1e-12, limit=500,
                          points=[1e-6, 1e-3, 1e-1])[0]
    return out


@pytest.mark.parametrize("m", [0.0, 1e-12, 1e-6, 0.3, 0.9, 1 - 1e-8])
def test_elliptic_integrals_match_scipy(m):
    K, E, T = kernels.ellip_ket(m, 1.0 - m)
    assert K == pytest.approx(ellipk(m), rel=2e-15)
    assert E == pytest.approx(ellipe(m), rel=2e-15)
    if m > 0:
        # reference in 40-digit arithmetic (the difference K - E cancels in double)
        assert T == pytest.approx(_t_reference(m), rel=1e-13)


def _t_reference(m):
    """2 (K - E)/(m K) - 1 by the arithmetic-geometric mean in 40-digit decimals:
    1 - E/K = sum_n 2^(n-1) c_n^2 with c_0^2 = m (no pi, no cancellation)."""
    from decimal import Decimal, getcontext
    getcontext().prec = 45
    md = Decimal(m)  # the exact binary value the kernel sees
    a, b = Decimal(1), (1 - md).sqrt()
    total, c2, w = Decimal(0), md, Decimal("0.5")
    while c2 > Decimal(10) ** -44:
        total += w * c2
        a, b, c2 = (a + b) / 2, (a * b).sqrt(), ((a - b) / 2) ** 2
        w *= 2
    return float(2 * total / md - 1)


def test_elliptic_K_near_the_self_point():
    # k'^2 = m1 given directly: K ~ ln(4/k') keeps every digit
    for m1 in (1e-10, 1e-20, 1e-30):
        K, E, _ = kernels.ellip_ket(1.0 - m1, m1)
        assert K == pytest.approx(ellipkm1(m1), rel=1e-14)
        assert E == pytest.approx(1.0, abs=1e-8)


@pytest.mark.parametrize("target,source", [
    ((1.0, 0.5), (1.3, 0.7)),          # generic
    ((1.0, 0.5), (1.0001, 0.5002)),    # near the self point (d ~ 2e-4)
    ((2.0, 1e-3), (2.5, 0.3)),         # target next to the axis
    ((2.0, 0.3), (2.05, 1e-4)),        # source next to the axis
    ((1.0, 0.0), (1.5, 0.5)),          # target on the axis
])
def test_free_ring_kernel_against_quadrature(target, source):
    (x0, s0), (x, s) = target, source
    ours = np.array(kernels.ring_free(x0, s0, x0 - x, s - s0, s))
    ref = ring_by_quadrature(x0, s0, x, s, stokeslet)
    assert np.abs(ours - ref).max() <= 1e-11 * np.abs(ref).max()


@pytest.mark.parametrize("target,source", [
    ((1.0, 0.5), (1.3, 0.7)),
    ((0.05, 0.2), (0.06, 0.25)),       # both near the wall: nearly singular image
    ((0.01, 0.3), (0.012, 0.31)),      # closer still (xi < 2: graded azimuthal panels)
    ((0.5, 0.0), (0.7, 0.3)),          # target on the axis
    ((0.02, 0.01), (0.03, 0.5)),       # target near the axis and the wall
])
def test_image_ring_kernel_against_quadrature(target, source):
    (x0, s0), (x, s) = target, source
    ours = np.array(kernels.ring_image(x0, s0, x, s, kernels.GL12_X, kernels.GL12_W))
    ref = ring_by_quadrature(x0, s0, x, s, blake_image)
    assert np.abs(ours - ref).max() <= 1e-11 * np.abs(ref).max()


def test_closed_form_image_kernel_matches_the_numerical_one():
    """Two independent evaluations of the image ring kernel: elliptic closed form
    (used by the solver) and adaptive azimuthal quadrature of Blake's image terms."""
    rng = np.random.default_rng(0)
    worst = 0.0
    for trial in range(3000):
        x0, x = rng.uniform(1e-3, 3, 2)
        s0, s = rng.uniform(0, 2, 2)
        if trial % 3 == 0:   # both rings close to the wall
            x0 = rng.uniform(1e-4, 0.05)
            x = x0 * rng.uniform(0.5, 2)
        a = np.array(kernels.ring_image_closed(x0, s0, x, s, kernels.GL12_X, kernels.GL12_W))
        b = np.array(kernels.ring_image(x0, s0, x, s, kernels.GL12_X, kernels.GL12_W))
        worst = max(worst, np.abs(a - b).max() / np.abs(b).max())
    assert worst < 1e-10


@pytest.mark.parametrize("cfg", [(1.0, 0.5, 1.3, 0.7, 0.6, 0.8), (1.0, 0.5, 1.01, 0.51, 0.6, 0.8),
                                 (2.0, 0.01, 2.3, 0.3, -0.8, 0.6), (1.0, 0.0, 1.4, 0.4, 0.0, 1.0)])
def test_ring_double_layer_against_quadrature(cfg):
    x0, s0, x, s, nx, ns = cfg
    ref = []
    for a in range(4):
        al, bt = divmod(a, 2)

        def f(phi):
            c, sn = math.cos(phi), math.sin(phi)
            r = np.array([s * c - s0, s * sn, x - x0])
            n = np.array([ns * c, ns * sn, nx])
            ub = (np.array([0, 0, 1.0]), np.array([c, sn, 0.0]))[bt]
            ea = (np.array([0, 0, 1.0]), np.array([1.0, 0, 0]))[al]
            return (ub @ r) * (r @ n) * (ea @ r) / (r @ r) ** 2.5
        ref.append(3 / (4 * math.pi) * s * 2 * quad(f, 0, math.pi, epsabs=1e-13, epsrel=1e-12,
                                                     limit=500, points=[1e-4, 1e-2])[0])
    ref = np.array(ref)
    ours = np.array(kernels.ring_double(x0, s0, x - x0, s - s0, s, nx, ns,
                                        kernels.GL12_X, kernels.GL12_W))
    assert np.abs(ours - ref).max() <= 1e-10 * np.abs(ref).max()


def test_blake_image_pressure_satisfies_stokes():
    """Lap G_ij = d_i P_j and div G = 0 for the image system (finite differences): the
    pressure of vesiclekit.greens against the velocity written out above."""
    X0 = np.array([0.1, 0.4, 0.5])
    y = np.array([0.3, -0.2, 0.8])

    def P(yy):
        return np.array([greens.blake_image_pressure(*yy, *X0, *np.eye(3)[j]) for j in range(3)])
    e = 1e-3
    lap = np.zeros((3, 3))
    grad = np.zeros((3, 3))
    div = np.zeros(3)
    for k in range(3):
        d = np.zeros(3)
        d[k] = e
        lap += (blake_image(y + d, X0) - 2 * blake_image(y, X0) + blake_image(y - d, X0)) / e**2
        grad[k] = (P(y + d) - P(y - d)) / (2 * e)
        div += (blake_image(y + d, X0) - blake_image(y - d, X0))[k] / (2 * e)
    assert np.abs(lap - grad).max() < 1e-5 * np.abs(lap).max()
    assert np.abs(div).max() < 1e-5


def test_blake_tensor_vanishes_on_the_wall():
    X = np.array([0.3, 0.1, 0.0])
    Y = np.array([0.1, -0.2, 0.7])
    assert np.abs(stokeslet(X, Y) + blake_image(X, Y)).max() < 1e-14
    # and the ring version: a target ring on the wall does not move
    free = np.array(kernels.ring_free(0.0, 0.4, 0.0 - 0.6, 0.5 - 0.4, 0.5))
    img = np.array(kernels.ring_image(0.0, 0.4, 0.6, 0.5, kernels.GL12_X, kernels.GL12_W))
    assert np.abs(free + img).max() < 1e-12 * np.abs(free).max()


def test_log_singularity_strength():
    """M_xx, M_ss ~ -2 ln d near the ring (the 2D Stokeslet limit;
    book/reference.md, "The axisymmetric meridian")."""
    x0, s0 = 1.0, 0.7
    d1, d2 = 1e-6, 1e-7
    for comp in (0, 3):
        m1 = kernels.ring_free(x0, s0, d1, 0.0, s0)[comp]
        m2 = kernels.ring_free(x0, s0, d2, 0.0, s0)[comp]
        assert (m2 - m1) / math.log(d1 / d2) == pytest.approx(2.0, rel=1e-9)


@pytest.mark.parametrize("gap", [1.0, 0.05, 1e-3])
def test_vectorised_image_sum_is_the_scalar_one_to_the_last_bit(gap):
    """axi.ring_sums.image_sum rearranges kernels.image_apply's loops, not its arithmetic:
    the same numbers, bit for bit, on rings near the axis (trapezoid rule, 8 and 10
    nodes) and off it (closed form), from far to nearly touching the wall."""
    from vesiclekit.axi.ring_sums import image_sum
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, math.pi, 33)
    tx, ts = 1.0 + gap - np.cos(t), np.sin(t)
    ts[0] = ts[-1] = 0.0
    tp = np.sort(rng.uniform(0.0, math.pi, 150))
    px, ps = 1.0 + gap - np.cos(tp), np.sin(tp)
    pw, fx, fs = rng.uniform(0.01, 0.03, tp.size), rng.normal(size=tp.size), rng.normal(size=tp.size)
    ref = kernels.image_apply(tx, ts, px, ps, pw, kernels.GL12_X, kernels.GL12_W, fx, fs)
    m = 4 * ps[None, :] * ts[:, None] / ((tx[:, None] + px) ** 2 + (ts[:, None] + ps) ** 2)
    assert (m < 0.1).any() and (m >= 0.1).any()
    assert np.array_equal(image_sum(tx, ts, px, ps, pw, fx, fs), ref)


def test_vectorised_free_sums_are_the_scalar_ones_to_the_last_bit():
    """axi.ring_sums.free_far_sum and free_local_sum against kernels.free_far_apply and
    free_local_apply on a real solve's points (panels left to the local rule, zero
    weights at the poles, near-self points of the graded rule)."""
    from vesiclekit.axi import ring_sums
    from vesiclekit.axi.meridian import Meridian
    from vesiclekit.axi.solver import AxiStokes
    g = Meridian.sphere(33, 1.05).redistribute(cluster=1.5, cluster_width=0.3)
    solver = AxiStokes(wall=True)
    f = np.column_stack([np.cos(g.t), np.sin(2 * g.t)])
    pl, ce, so, vf_e, vf_o, ve, vo, dx, dsg = solver._sample(g, f)
    tx, ts = g.points[:, 0].copy(), g.points[:, 1].copy()
    spf = np.hypot(vf_e[:, 1], vf_o[:, 1])
    far = (tx, ts, vf_e[:, 0].copy(), vf_o[:, 0].copy(), pl["wf"] * spf, pl["pan"],
           pl["lo"], pl["hi"], vf_e[:, 2].copy(), vf_o[:, 2].copy())
    assert np.array_equal(ring_sums.free_far_sum(*far), kernels.free_far_apply(*far))
    spl = np.hypot(ve[..., 1], vo[..., 1])
    loc = (tx, ts, dx, dsg, vo[..., 0].copy(), pl["wl"] * spl, ve[..., 2].copy(),
           vo[..., 2].copy())
    assert (loc[5] == 0.0).any()
    assert np.array_equal(ring_sums.free_local_sum(*loc), kernels.free_local_apply(*loc))


def test_local_samples_from_the_offset_tables_match_the_point_tables():
    """sampling.sample_local_shifted (the local points as t_i + d with tables of the
    offsets d per class, angle addition) against the direct series at every point
    (sample_local): the values to round-off, and the differences x(t) - x_i,
    sigma(t) - sigma_i to round-off *of their own size* (no cancellation as d -> 0),
    on a clustered meridian near the wall; and it needs a few classes, not one per
    target."""
    from vesiclekit.axi import sampling
    from vesiclekit.axi.meridian import Meridian
    from vesiclekit.axi.solver import AxiStokes, _coefficients
    g = Meridian.sphere(49, 1.05).redistribute(cluster=1.5, cluster_width=0.3)
    solver = AxiStokes(wall=True)
    pl = solver.plan(g.N)
    f = np.column_stack([np.cos(g.t) + 0.3 * np.cos(3 * g.t), np.sin(2 * g.t)])
    ce, so = _coefficients(g, f)
    cls, Cd, Sd, Hd, cn, sn = pl["shifted_tables"]
    assert Cd.shape[0] <= 16 < g.N
    dx, dsg, sig, fx, fs, wsl = sampling.sample_local_shifted(cls, Cd, Sd, Hd, cn, sn, ce,
                                                             so, pl["wl"])
    ve, vo, dx0, dsg0 = sampling.sample_local(*pl["local_tables"], ce, so)
    N, L = pl["wl"].shape
    for got, want in ((sig, vo[0]), (fx, ve[2]), (fs, vo[2]),
                      (wsl, pl["wl"].ravel() * np.hypot(ve[1], vo[1]))):
        assert np.allclose(got.ravel(), want, rtol=0, atol=1e-13 * np.abs(want).max())
    for got, want in ((dx, dx0), (dsg, dsg0)):
        got = got.ravel()
        near = np.abs(want) < 1e-4
        assert near.sum() > N                       # the graded rule's near-self points
        assert np.all(np.abs(got - want) <= 1e-12 * np.abs(want) + 1e-15)
