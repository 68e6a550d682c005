"""The energy of the membrane forces: each part's gradient is its traction, in both
geometries, and the energy of an uncharged run never grows."""
import math

import numpy as np
from recorders import record_energy
import pytest

from vesiclekit.axi.meridian import Meridian
from vesiclekit.physics.electrostatics import derjaguin_pressure
from vesiclekit.physics.energy import (derjaguin_energy_per_area, electrostatic_energy,
                                       membrane_energy)
from vesiclekit.physics.tension import EvansRawicz
from vesiclekit.physics.tractions import membrane_traction
from vesiclekit.scene import Electrostatics, Scene, Terms
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import icosphere

ES = Electrostatics(psi_ie=50.0, kappa_ie=10.0)


def terms(es=ES, g0=3.0):
    return Terms(g0=g0, wall=True, viscosity_ratio=1.0, electrostatics=es, tension=EvansRawicz())


def axi_case():
    m = Meridian.spheroid(65, 1.3, 0.85, 1.6)
    return (lambda p: Meridian(p)), m.points, m


def tri_case(level=3):
    s = icosphere(level)
    v = s.vertices * np.array([0.85, 0.85, 1.3])
    v[:, 2] += 1.6

    def make(p):
        return surface_geometry(s.with_vertices(np.asarray(p).reshape(-1, 3)), "jet-cotan")
    return make, v, make(v)


def bump(g):
    """A smooth, volume-preserving normal displacement field (mean-free over the area)."""
    z = g.height - float(np.dot(g.centroid, g.up))
    r2 = np.sum(g.points ** 2, axis=1) - g.height ** 2
    phi = z + 0.5 * r2 + 0.3 * z ** 2
    return phi - np.dot(phi, g.weights) / g.area


def test_derjaguin_energy_per_area():
    h = np.linspace(0.05, 2.0, 40)
    psi, kap = 7.0, 30.0
    # W(0) = pi psi / kappa, W(inf) = 0, -dW/dh = p
    assert derjaguin_energy_per_area(0.0, psi, kap) == pytest.approx(math.pi * psi / kap)
    assert derjaguin_energy_per_area(1e3, psi, kap) == 0.0
    d = 1e-6
    fd = -(derjaguin_energy_per_area(h + d, psi, kap) - derjaguin_energy_per_area(h - d, psi, kap))
    np.testing.assert_allclose(fd / (2 * d), derjaguin_pressure(h, psi, kap), rtol=1e-7, atol=1e-12)
    with np.errstate(over="raise"):
        assert derjaguin_energy_per_area(5.0, 1.0, 1e4) == 0.0


def test_sphere_bending_and_gravity_energies():
    m = Meridian.sphere(65, 3.0)
    e = membrane_energy(m, terms(es=None, g0=2.0), m.area)
    assert e["bending"] == pytest.approx(8 * math.pi, rel=1e-12)
    assert e["tension"] == 0.0
    # g0 V z_c: lower is lower in energy, and -dE/dz_c = -g0 V is the weight
    assert e["gravity"] == pytest.approx(2.0 * 4 / 3 * math.pi * 3.0, rel=1e-12)
    assert e["conservative"] and "electrostatic" not in e
    assert e["total"] == pytest.approx(e["bending"] + e["gravity"], rel=1e-15)
    g = tri_case()[2]
    ec = membrane_energy(g, terms(), g.area)
    assert not ec["conservative"] and ec["electrostatic"] > 0


def _gradient_errors(make, x0, g):
    """Relative mismatch of dE along phi n and -Int f . phi n dA, part by part, and the
    normal-mode electrostatic work over the exact one."""
    T = terms()
    area0 = g.area / 1.002               # stretched: Evans-Rawicz tension ~ 6
    tr = membrane_traction(g, T, area0, parts=True)
    phi = bump(g)
    eps = 1e-5
    dx = phi[:, None] * g.normals
    ep, em = (membrane_energy(make(x0 + s * eps * dx), T, area0) for s in (1, -1))
    # the exact gradient of the Derjaguin energy Int_V p dV is the traction -p n
    force = dict(tr.parts, electrostatic=-derjaguin_pressure(g.height, ES.psi_ie, ES.kappa_ie))
    err = {}
    for part in ("bending", "tension", "gravity", "electrostatic"):
        dE = (ep[part] - em[part]) / (2 * eps)
        work = -np.dot(force[part] * phi, g.weights)
        assert abs(work) > 1.0, part
        err[part] = abs(dE / work - 1)
    normal_mode = -np.dot(tr.parts["electrostatic"] * phi, g.weights)
    return err, normal_mode / (-np.dot(force["electrostatic"] * phi, g.weights))


def test_each_energy_gradient_is_its_traction_axi():
    """dE along a normal displacement phi n equals -Int f . phi n dA (spectral meridian)."""
    err, ratio = _gradient_errors(*axi_case())
    assert max(err.values()) < 1e-6, err
    # the normal projection p n_z n that the "normal" mode applies is not that gradient
    assert abs(ratio - 1) > 0.1


def test_each_energy_gradient_is_its_traction_3d():
    """The same on the level-3 and level-4 spheroid meshes: the mismatch is the
    discretisation error (3.6 %, 1.4 %, 1.2 %, 0.6 % at level 3) and falls with the mesh."""
    coarse, ratio = _gradient_errors(*tri_case(3))
    fine, _ = _gradient_errors(*tri_case(4))
    for part, tol in (("bending", 0.05), ("tension", 0.02), ("gravity", 0.02),
                      ("electrostatic", 0.01)):
        assert coarse[part] < tol, (part, coarse[part])
        assert fine[part] < 0.5 * coarse[part], (part, fine[part], coarse[part])
    assert abs(ratio - 1) > 0.1


def _generalised_forces(x0, n0, modes, T, area0, amp, part):
    """F_k = Int f . phi_k n0 dA on the shape x0 + sum_k amp_k phi_k n0."""
    x = x0 + (modes.T @ amp)[:, None] * n0
    g = Meridian(x)
    q = membrane_traction(g, T, area0, parts=True).parts[part]
    cos = np.einsum("ij,ij->i", g.normals, n0)
    return np.array([np.dot(q * phi * cos, g.weights) for phi in modes])


def test_normal_mode_electrostatics_has_a_curl_in_shape_space():
    """A gradient field has a symmetric Jacobian, dF_1/da_2 = dF_2/da_1 for two shape
    modes.  Bending, tension and gravity pass to the discretisation error; the normal
    projection of the Derjaguin pressure does not: it is the gradient of no energy."""
    _, x0, _ = axi_case()
    x0 = x0.copy()
    x0[:, 0] -= 1.0                       # bottom at 0.3: the pressure matters
    g = Meridian(x0)
    T = terms(es=Electrostatics(psi_ie=50.0, kappa_ie=10.0, mode="normal"))
    area0 = g.area / 1.002
    z = g.height - g.centroid[0]
    modes = np.array([bump(g), z ** 3 - np.dot(z ** 3, g.weights) / g.area])
    h = 1e-4
    for part in ("bending", "tension", "gravity", "electrostatic"):
        J = np.empty((2, 2))
        for k in range(2):
            e = np.zeros(2)
            e[k] = h
            J[:, k] = (_generalised_forces(x0, g.normals, modes, T, area0, e, part)
                       - _generalised_forces(x0, g.normals, modes, T, area0, -e, part)) / (2 * h)
        curl = abs(J[0, 1] - J[1, 0]) / np.max(np.abs(J))
        if part == "electrostatic":
            assert curl > 0.05, curl
        else:
            assert curl < 1e-4, (part, curl)


def _energies_of_a_run(solver, resolution, t_end, start_height):
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.dynamics.simulate import simulate
    scene = Scene.preset("paper-uncharged").replace(start_height=start_height)
    model = make_model(solver, scene, resolution)
    seen = record_energy(model)
    summary, _ = simulate(scene, solver, model=model, t_end=t_end)
    assert summary["status"] == "end_time"
    return np.array(seen), scene.numerics.rtol


@pytest.mark.parametrize("solver, resolution, t_end", [("axi", 33, 4.0), ("3d", 2, 1.5)])
def test_energy_of_an_uncharged_run_never_grows(solver, resolution, t_end):
    """Stokes flow dissipates: E(t) decreases step by step, here through the approach
    and the first flattening against the wall (start at a gap of 0.3)."""
    E, rtol = _energies_of_a_run(solver, resolution, t_end, 1.3)
    drop = E[0] - E[-1]
    assert drop > 5.0                   # it did settle: mostly g0 V z_c
    assert np.max(np.diff(E)) <= rtol * drop
