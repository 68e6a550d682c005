"""The shared physics layer on an exactly integrable sphere and spheroid geometry."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from vesiclekit.physics import tractions as tr
from vesiclekit.physics.tension import ConstantTension, EvansRawicz
from vesiclekit.scene import Electrostatics, Terms


def spheroid_geometry(a=1.0, b=1.0, h=3.0, n=64):
    """Nodes of a Gauss-Legendre rule in t for the spheroid x = h - a cos t, sigma = b sin t,
    with analytic curvatures; weights integrate over the whole surface of revolution."""
    u, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * math.pi * (u + 1)
    w = 0.5 * math.pi * w
    x, s = h - a * np.cos(t), b * np.sin(t)
    xt, st = a * np.sin(t), b * np.cos(t)
    speed = np.hypot(xt, st)
    n_vec = np.stack([-st, xt], axis=1) / speed[:, None]  # outward: (-dsigma, dx)/|.|
    k_s = a * b / speed**3
    k_phi = n_vec[:, 1] / s
    weights = 2 * math.pi * s * speed * w
    geom = SimpleNamespace(points=np.stack([x, s], 1), normals=n_vec, H=0.5 * (k_s + k_phi),
                           K=k_s * k_phi, lap_H=np.zeros_like(t), height=x,
                           normal_z=n_vec[:, 0], up=np.array([1.0, 0.0]), weights=weights)
    geom.area = weights.sum()
    geom.volume = math.pi * np.sum(s**2 * xt * w)
    geom.centroid = np.array([np.sum(x * s**2 * xt * w) * math.pi / geom.volume, 0.0])
    return geom


def terms(g0=1.0, es=None, tension=None):
    return Terms(g0=g0, wall=True, viscosity_ratio=1.0, electrostatics=es,
                 tension=tension or ConstantTension(0.0))


def net_force(geom, traction):
    f = traction.total(geom.normals)
    return np.sum(f[:, 0] * geom.weights)  # vertical component (radial cancels by symmetry)


def test_sphere_bending_vanishes_and_laplace_law():
    g = spheroid_geometry()
    q = tr.bending_traction(g.H, g.K, g.lap_H)
    np.testing.assert_allclose(q, 0, atol=1e-12)
    np.testing.assert_allclose(tr.tension_traction(g.H, 2.5), -5.0)


def test_gravity_net_force_is_the_weight():
    for a, b in ((1, 1), (1.4, 0.8), (0.7, 1.2)):
        g = spheroid_geometry(a, b, h=4.0)
        t = tr.membrane_traction(g, terms(g0=7.0), g.area)
        assert net_force(g, t) == pytest.approx(-7.0 * 4 / 3 * math.pi * a * b * b, rel=1e-12)


def egg_geometry(a=0.25, b=0.1, h=3.0, n=96):
    """The top-bottom asymmetric surface of revolution r = 1 + a cos t + b cos^2 t, with
    the exact H, K and lap_H of :func:`vesiclekit.tri.geometry.revolution_curvatures`."""
    from vesiclekit.tri.geometry import revolution_curvatures

    def meridian(t):
        r = 1 + a * np.cos(t) + b * np.cos(t) ** 2
        return r * np.sin(t), r * np.cos(t)
    u, w = np.polynomial.legendre.leggauss(n)
    t = 0.5 * math.pi * (u + 1)
    w = 0.5 * math.pi * w
    c, s = np.cos(t), np.sin(t)
    r = 1 + a * c + b * c * c
    r_t = -(a + 2 * b * c) * s
    rho, z = r * s, r * c
    rho_t, z_t = r_t * s + r * c, r_t * c - r * s
    speed = np.hypot(rho_t, z_t)
    n_vec = np.stack([rho_t, -z_t], axis=1) / speed[:, None]   # (n_z, n_rho), outward
    k = revolution_curvatures(meridian, t)
    weights = 2 * math.pi * rho * speed * w
    geom = SimpleNamespace(normals=n_vec, H=k["H"], K=k["K"], lap_H=k["lap_H"], height=h + z,
                           normal_z=n_vec[:, 0], up=np.array([1.0, 0.0]), weights=weights)
    geom.area = weights.sum()
    geom.volume = -math.pi * np.sum(rho**2 * z_t * w)
    geom.centroid = np.array([-math.pi * np.sum((h + z) * rho**2 * z_t * w) / geom.volume, 0.0])
    return geom


def test_bending_and_tension_exert_no_net_force_on_an_egg():
    """A closed membrane cannot push itself: the net force of the bending and of a
    uniform tension vanish on any shape.  On a top-bottom asymmetric egg this needs the
    right lap_H: with its sign flipped or dropped the bending force is 1.6 % and 38 % of
    Int |q_b| dA."""
    g = egg_geometry()
    for sign, lo, hi in ((1, 0, 1e-10), (-1, 1e-2, 1.0), (0, 0.1, 1.0)):
        q = tr.bending_traction(g.H, g.K, sign * g.lap_H)
        ratio = abs(np.dot(q * g.normal_z, g.weights)) / np.dot(np.abs(q), g.weights)
        assert lo <= ratio < hi, (sign, ratio)
    t = tr.membrane_traction(g, terms(g0=1e-300, tension=ConstantTension(4.0)), g.area)
    assert abs(net_force(g, t)) < 1e-10 * np.dot(np.abs(t.normal), g.weights)
    # and gravity's is the weight, whatever the shape
    t = tr.membrane_traction(g, terms(g0=7.0), g.area)
    assert net_force(g, t) == pytest.approx(-7.0 * g.volume, rel=1e-10)


def test_bending_exerts_no_net_force_or_torque_on_a_lopsided_mesh():
    """The same in 3D on a shape with no symmetry at all (level-3 mesh, discrete
    curvatures): force and torque vanish to the discretisation error, 10-20 times below
    what a flipped lap_H gives."""
    from vesiclekit.tri.geometry import surface_geometry
    from vesiclekit.tri.mesh import icosphere
    s = icosphere(3)
    x, y, z = s.vertices.T
    v = np.stack([1.2 * x + 0.15 * z * z + 0.1 * y * z, 0.9 * y + 0.1 * x * y + 0.12 * z * z,
                  0.8 * z + 0.2 * x * z + 0.15 * x * y], axis=1)
    v[:, 2] += 3.0
    g = surface_geometry(s.with_vertices(v), "jet-cotan")
    arm = g.points - g.centroid
    out = {}
    for sign in (1, -1):
        q = tr.bending_traction(g.H, g.K, sign * g.lap_H)
        f = q[:, None] * g.normals
        scale = np.dot(np.abs(q), g.weights)
        out[sign] = (np.linalg.norm(f.T @ g.weights) / scale,
                     np.linalg.norm(np.cross(arm, f).T @ g.weights) / scale)
    (F, T), (F_wrong, T_wrong) = out[1], out[-1]
    assert F < 5e-3 and T < 1.5e-3, out          # 7e-4 and 3e-4 measured
    assert F_wrong > 10 * F and T_wrong > 10 * T, out


def test_electrostatic_modes_agree_for_a_close_flat_bottom():
    # a strongly screened pressure only acts where the membrane faces the wall (n ~ -z):
    # the normal projection and the vertical pressure push with the same net force
    g = spheroid_geometry(0.6, 1.2, h=0.605, n=400)
    out = []
    for mode in ("normal", "vertical"):
        es = Electrostatics(psi_ie=100.0, kappa_ie=2000.0, mode=mode)
        t = tr.membrane_traction(g, terms(g0=1e-300, es=es), g.area)
        if mode == "vertical":
            f = t.vector
            out.append(np.sum(f[:, 0] * g.weights))
        else:
            out.append(net_force(g, t))
    assert out[0] > 0  # repulsive: pushes the fluid, and the vesicle, up
    assert out[0] == pytest.approx(out[1], rel=1e-3)


def test_derjaguin_pressure_is_overflow_free_and_exact():
    h = np.array([0.0, 0.01, 0.1, 1.0, 10.0])
    p = tr.electrostatic_pressure(h, 3.0, 40.0)
    np.testing.assert_allclose(p, 3.0 / np.cosh(20.0 * h), rtol=1e-14)
    with np.errstate(over="raise"):
        big = tr.electrostatic_pressure(np.array([5.0]), 1.0, 1e4)
    assert big[0] == 0.0


def test_no_charge_means_no_electrostatics(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("electrostatic pressure evaluated in an uncharged scene")
    monkeypatch.setattr(tr, "electrostatic_pressure", boom)
    g = spheroid_geometry()
    t = tr.membrane_traction(g, terms(), g.area, parts=True)
    assert "electrostatic" not in t.parts and t.vector is None


def test_evans_rawicz_tension_enters_with_the_right_sign():
    g = spheroid_geometry()
    t = tr.membrane_traction(g, terms(g0=1e-300, tension=EvansRawicz()), g.area / 1.003)
    assert t.sigma > 0
    # a stretched membrane pulls inward: q < 0 everywhere on a sphere
    assert np.all(t.normal < 0)
    np.testing.assert_allclose(t.normal, -2 * t.sigma * g.H, rtol=1e-12)


def test_parts_add_up_and_scaling():
    g = spheroid_geometry(1.2, 0.9, h=1.5)
    es = Electrostatics(psi_ie=50.0, kappa_ie=20.0)
    t = tr.membrane_traction(g, terms(g0=3.0, es=es, tension=ConstantTension(1.0)), g.area,
                             parts=True)
    np.testing.assert_allclose(sum(t.parts.values()), t.normal, rtol=1e-12, atol=1e-12)
    s = t.scaled(1 / 3.0)
    np.testing.assert_allclose(s.total(g.normals), t.total(g.normals) / 3.0)
