"""Physics tests of the discrete geometry on triangle meshes (vesiclekit.tri.geometry).

Exact values: sphere, spheroids (closed-form H, K, Lap_s H) and a peanut with a saddle
waist (spectral meridian derivatives).  Orders of convergence are log-log fits of the
relative L2 error against the mean edge length over icosphere levels 2-4 (level 5 in
the slow tests).
"""
import numpy as np
import pytest

from vesiclekit.physics.tractions import bending_traction as q_physics
from vesiclekit.tri.geometry import (jittered_spheroid, METHODS, bending_energy, bending_traction,
                                     revolution_curvatures, spheroid_curvatures,
                                     surface_geometry)
from vesiclekit.tri.mesh import (TriMesh, icosphere, peanut, peanut_meridian, sphere_angles,
                                 spheroid, spheroid_axes)


def rel_l2(value, exact, w):
    return float(np.sqrt(np.sum((value - exact) ** 2 * w) / np.sum(exact ** 2 * w)))


def case(name, level):
    t, _ = sphere_angles(icosphere(level).vertices)
    if name == "peanut":
        return peanut(level, 0.45), revolution_curvatures(peanut_meridian(0.45), t)
    aspect = float(name)
    a, c = spheroid_axes(aspect)
    return spheroid(level, aspect), spheroid_curvatures(a, c, t)


def errors(name, levels, method="jet", **opts):
    """Relative L2 errors of H, K, lap_H, bending and the mean edge lengths."""
    out = {k: [] for k in ("H", "K", "lap_H", "bending", "h")}
    for lv in levels:
        m, ex = case(name, lv)
        g = surface_geometry(m, method, **opts)
        out["H"].append(rel_l2(g.H, ex["H"], g.weights))
        out["K"].append(rel_l2(g.K, ex["K"], g.weights))
        out["lap_H"].append(rel_l2(g.lap_H, ex["lap_H"], g.weights))
        out["bending"].append(rel_l2(g.bending(), ex["bending"], g.weights))
        out["h"].append(m.edge_lengths().mean())
    return out


def order(h, e):
    return float(np.polyfit(np.log(h), np.log(e), 1)[0])


# ------------------------------------------------------------------ analytic references
def test_spheroid_formula_against_finite_differences_in_the_meridian_parameter():
    # Lap_s H = (1/(rho s')) d/dt (rho H_t / s'), by central differences of the exact H(t)
    a, c = 0.8, 1.45
    t = np.linspace(0.2, np.pi - 0.2, 9)
    dt = 2e-4
    ex = spheroid_curvatures(a, c, t)

    def Hof(tt):
        return spheroid_curvatures(a, c, tt)["H"]

    def flux(tt):   # rho H_t / s' at tt
        rho = a * np.sin(tt)
        sp = np.sqrt(a ** 2 * np.cos(tt) ** 2 + c ** 2 * np.sin(tt) ** 2)
        return rho * (Hof(tt + dt) - Hof(tt - dt)) / (2 * dt) / sp

    rho = a * np.sin(t)
    sp = np.sqrt(a ** 2 * np.cos(t) ** 2 + c ** 2 * np.sin(t) ** 2)
    lap_fd = (flux(t + dt) - flux(t - dt)) / (2 * dt) / (rho * sp)
    assert np.allclose(lap_fd, ex["lap_H"], rtol=2e-6, atol=1e-7)
    # principal curvatures at the pole and equator of a spheroid
    pole = spheroid_curvatures(a, c, np.array([0.0, np.pi / 2]))
    assert np.isclose(pole["H"][0], c / a ** 2) and np.isclose(pole["K"][0], c ** 2 / a ** 4)
    # equator: meridian curvature a / c^2, azimuthal 1 / a
    assert np.isclose(pole["H"][1], 0.5 * (a / c ** 2 + 1 / a))
    assert np.isclose(pole["K"][1], 1 / c ** 2)
    assert np.isclose(pole["lap_H"][0], -4 * c * (c * c - a * a) / a ** 6)


def test_spectral_meridian_curvatures_match_the_closed_form():
    a, c = spheroid_axes(0.6)
    t = np.linspace(0, np.pi, 13)
    ex = spheroid_curvatures(a, c, t)
    sp = revolution_curvatures(lambda tt: (a * np.sin(tt), c * np.cos(tt)), t)
    for key in ("H", "K", "lap_H"):
        assert np.allclose(sp[key], ex[key], rtol=1e-8, atol=1e-8)


def test_peanut_has_a_saddle_waist():
    ex = revolution_curvatures(peanut_meridian(0.45), np.array([0.0, np.pi / 2]))
    # meridian curvature (1 - 3 d)/(1 - d)^2 at the waist, azimuthal 1/(1 - d)
    d = 0.45
    assert np.isclose(ex["K"][1], (1 - 3 * d) / (1 - d) ** 3)
    assert ex["K"][1] < 0


# ------------------------------------------------------------------ sphere and protocol
@pytest.mark.parametrize("method", METHODS)
def test_sphere_all_methods(method):
    g = surface_geometry(icosphere(3, radius=2.0), method)
    assert np.allclose(g.H, 0.5, rtol=2e-3)
    assert np.allclose(g.K, 0.25, rtol=2e-2)
    assert np.abs(g.lap_H).max() < 5e-3
    assert np.abs(g.bending()).max() < 2e-2
    # outward unit normals
    assert np.allclose(np.einsum("ij,ij->i", g.normals, g.points / 2.0), 1.0, atol=1e-3)


def test_geometry_protocol_attributes():
    m = icosphere(3)
    shift = np.array([0.3, -0.2, 2.5])
    g = surface_geometry(m.with_vertices(m.vertices + shift))
    assert g.points.shape == (642, 3) and g.normals.shape == (642, 3)
    assert np.allclose(g.height, g.points[:, 2]) and np.allclose(g.normal_z, g.normals[:, 2])
    assert np.array_equal(g.up, [0.0, 0.0, 1.0])
    assert np.isclose(g.min_height, 1.5)
    assert np.allclose(g.centroid, shift, atol=1e-12)
    assert np.isclose(g.area, g.weights.sum()) and np.isclose(g.area, g.vertex_areas.sum())
    assert np.isclose(g.volume, m.signed_volume())
    # the flat area and volume converge to the sphere's at second order
    hs, ea, ev = [], [], []
    for lv in (2, 3, 4):
        gg = surface_geometry(icosphere(lv), "meyer")
        hs.append(gg.mesh.edge_lengths().mean())
        ea.append(4 * np.pi - gg.area)
        ev.append(4 * np.pi / 3 - gg.volume)
    assert 1.9 < order(hs, ea) < 2.1 and 1.9 < order(hs, ev) < 2.1


def test_centroid_of_a_non_symmetric_shape_is_the_volume_centroid():
    # a half-sphere-like cap: tetrahedron decomposition against scipy-free analytic value
    m = icosphere(4)
    x = m.vertices.copy()
    x[:, 2] = np.where(x[:, 2] < 0, 0.3 * x[:, 2], x[:, 2])   # squash the lower half
    g = surface_geometry(m.with_vertices(x), "meyer")
    # exact for the smooth shape: upper hemisphere + squashed lower half-spheroid
    v_up, v_lo = 2 * np.pi / 3, 0.3 * 2 * np.pi / 3
    z_c = (v_up * 3 / 8 - v_lo * 0.3 * 3 / 8) / (v_up + v_lo)
    assert abs(g.volume / (v_up + v_lo) - 1) < 4e-3      # polyhedral volume, O(h^2)
    assert abs(g.centroid[2] - z_c) < 2e-3 and np.allclose(g.centroid[:2], 0, atol=1e-12)


def test_buoyancy_integral_with_the_quadrature_weights():
    # Int (z - z_c) n dS = V z_hat (divergence theorem), the discrete weight of gravity
    # tractions; second order with the trapezoidal weights and jet normals
    errs, hs = [], []
    for lv in (2, 3, 4):
        m = spheroid(lv, 0.7)
        g = surface_geometry(m)
        F = np.sum(((g.height - g.centroid[2]) * g.weights)[:, None] * g.normals, axis=0)
        errs.append(abs(F[2] / (4 * np.pi / 3) - 1))
        hs.append(m.edge_lengths().mean())
        assert np.allclose(F[:2], 0, atol=1e-12)
    assert 1.8 < order(hs, errs) < 2.2 and errs[-1] < 2e-3


def test_mixed_areas_with_obtuse_triangles():
    rng = np.random.default_rng(3)
    m = icosphere(3)
    x = m.vertices + 0.35 * m.edge_lengths().mean() * rng.standard_normal(m.vertices.shape)
    mm = m.with_vertices(x)
    q = mm.quality()
    assert q["max_angle_deg"] > 90          # the test really has obtuse triangles
    g = surface_geometry(mm, "meyer")
    assert np.all(g.vertex_areas > 0)       # plain Voronoi areas would go negative
    assert np.isclose(g.vertex_areas.sum(), g.area, rtol=1e-12)


def test_gauss_bonnet_angle_deficit():
    # sum of K_i A_i = 2 pi chi = 4 pi exactly for the angle deficit, any closed genus-0 mesh
    for m in (spheroid(3, 0.6), peanut(3), icosphere(2)):
        g = surface_geometry(m, "meyer")
        assert np.isclose(np.sum(g.K * g.vertex_areas), 4 * np.pi, rtol=1e-12)
    # jet K with the trapezoidal weights: second-order consistent with Gauss-Bonnet
    err = [abs(np.sum(g.K * g.weights) - 4 * np.pi)
           for g in (surface_geometry(peanut(lv)) for lv in (3, 4))]
    assert err[1] < 0.3 * err[0] and err[1] < 0.01 * 4 * np.pi


def test_bending_traction_goes_through_the_physics_layer():
    m = spheroid(3, 1.5)
    for method in METHODS:
        g = surface_geometry(m, method)
        q = bending_traction(m, method)
        assert np.array_equal(q, q_physics(g.H, g.K, g.lap_H))
        assert np.allclose(q, 2 * (g.lap_H + 2 * g.H * (g.H ** 2 - g.K)))


def test_sign_at_prolate_tips_and_oblate_rim():
    # tips of a prolate spheroid are pulled in (q < 0), the sign of bending:
    # book/reference.md, "Where the paper slips"
    m = spheroid(4, 1.5)
    q = bending_traction(m)
    z = m.vertices[:, 2]
    tips = np.abs(np.abs(z) - z.max()) < 1e-12
    assert tips.sum() == 2 and np.all(q[tips] < 0)
    a, c = spheroid_axes(1.5)
    assert np.allclose(q[tips], spheroid_curvatures(a, c, 0.0)["bending"], rtol=0.02)


def test_laplace_beltrami_of_spherical_harmonics():
    # Lap_s Y_l = -l (l + 1) Y_l on the unit sphere: l = 1 (z) and l = 2 (x y, z^2 - 1/3)
    errs = {m: [] for m in METHODS}
    for lv in (3, 4):
        m = icosphere(lv)
        x = m.vertices
        for method in METHODS:
            g = surface_geometry(m, method)
            e = 0.0
            for f, lam in ((x[:, 2], 2.0), (x[:, 0] * x[:, 1], 6.0),
                           (x[:, 2] ** 2 - 1 / 3, 6.0)):
                e = max(e, rel_l2(g.laplace_beltrami(f), -lam * f, g.weights))
            errs[method].append(e)
    assert errs["jet"][1] < 1e-3 and errs["jet"][1] < 0.3 * errs["jet"][0]
    assert errs["meyer"][1] < 1e-2      # the cotangent operator is fine on the icosphere
    assert np.allclose(surface_geometry(icosphere(3)).laplace_beltrami(
        surface_geometry(icosphere(3)).H), surface_geometry(icosphere(3)).lap_H)
    with pytest.raises(ValueError, match="one value per vertex"):
        surface_geometry(icosphere(2)).laplace_beltrami(np.ones(3))


def test_second_pass_changes_little():
    m, ex = case("1.5", 4)
    g1, g2 = surface_geometry(m), surface_geometry(m, passes=2)
    e1 = rel_l2(g1.bending(), ex["bending"], g1.weights)
    e2 = rel_l2(g2.bending(), ex["bending"], g2.weights)
    assert abs(e1 - e2) < 0.2 * e1 and e2 < 0.02


def test_with_vertices_reuses_connectivity_and_matches_a_fresh_mesh():
    m = spheroid(3, 0.7)
    m.ring(2)
    moved = m.vertices * np.array([1.0, 1.1, 0.9]) + 0.5
    g1 = surface_geometry(m.with_vertices(moved))
    g2 = surface_geometry(TriMesh(moved, m.faces))
    for key in ("H", "K", "lap_H", "weights", "vertex_areas"):
        assert np.allclose(getattr(g1, key), getattr(g2, key), rtol=1e-12, atol=1e-12)


def test_input_errors():
    m = icosphere(2)
    with pytest.raises(ValueError, match="method"):
        surface_geometry(m, "cotangent")
    with pytest.raises(ValueError, match="degree"):
        surface_geometry(m, degree=7)
    with pytest.raises(ValueError, match="rings = 1 is too small"):
        surface_geometry(m, rings=1)              # 5 points for 14 quartic coefficients
    # an open mesh: remove the faces around one vertex and drop it
    keep = ~np.any(m.faces == 0, axis=1)
    f = m.faces[keep] - 1
    open_mesh = TriMesh(m.vertices[1:], f)
    assert not open_mesh.is_closed
    with pytest.raises(ValueError, match="not closed"):
        surface_geometry(open_mesh)
    with pytest.raises(ValueError, match="TriMesh"):
        surface_geometry(m.vertices)


# ------------------------------------------------------------------ convergence
@pytest.mark.parametrize("name", ["1.5", "0.6", "peanut"])
def test_default_jet_converges(name):
    e = errors(name, [2, 3, 4])
    # measured (benchmarks/tri_geometry.py): H, K about order 3.5; Lap_s H, q_b about 1.6-2
    assert order(e["h"], e["H"]) > 3.0
    assert order(e["h"], e["K"]) > 3.0
    assert order(e["h"], e["bending"]) > 1.3
    assert np.all(np.diff(e["bending"]) < 0)        # falls with every refinement
    assert e["bending"][-1] < (0.02 if name != "peanut" else 0.05)


@pytest.mark.parametrize("aspect", ["1.5", "0.6"])
def test_issue_target_below_ten_percent_at_level_four(aspect):
    e = errors(aspect, [4])
    assert e["bending"][0] < 0.10


def test_meyer_h_converges_but_its_laplacian_does_not():
    e = errors("1.5", [2, 3, 4], method="meyer")
    assert order(e["h"], e["H"]) > 1.0              # H converges (about order 1.3)
    assert np.all(np.diff(e["bending"]) > 0)        # the cotangent Lap_s H error grows
    assert e["bending"][-1] > 0.5
    # the cotangent Laplacian is the culprit: jet H with it is far better, but converges
    # at a lower rate than the fitted Laplacian
    ec = errors("1.5", [2, 3, 4], method="jet-cotan")
    ej = errors("1.5", [2, 3, 4])
    assert ec["bending"][-1] < 0.1 and ej["bending"][-1] < ec["bending"][-1]


def test_worst_nodes_are_not_the_valence_five_nodes_for_the_jet():
    m, ex = case("1.5", 4)
    g = surface_geometry(m, "meyer")
    err_m = np.abs(g.bending() - ex["bending"])
    # Meyer: the twelve valence-5 nodes carry the largest errors of the cotangent Lap_s H
    assert m.valence[np.argmax(err_m)] == 5
    gj = surface_geometry(m)
    err_j = np.abs(gj.bending() - ex["bending"])
    assert err_j.max() < 0.2 * err_m.max()


def test_irregular_meshes_jet_converges_meyer_does_not():
    # measured (benchmarks/tri_geometry.py, "Irregular meshes"), jitter 0.1 edge:
    # jet q_b 6.2 % -> 2.8 %, Meyer q_b 290 % -> 1100 %, Meyer H stalls at 1.6e-2
    eq, em, ehj, ehm = [], [], [], []
    for lv in (3, 4):
        m, ex = jittered_spheroid(lv, 1.5, 0.1)
        gj, gm = surface_geometry(m), surface_geometry(m, "meyer")
        w = gj.weights
        eq.append(rel_l2(gj.bending(), ex["bending"], w))
        em.append(rel_l2(gm.bending(), ex["bending"], w))
        ehj.append(rel_l2(gj.H, ex["H"], w))
        ehm.append(rel_l2(gm.H, ex["H"], w))
    assert eq[1] < 0.6 * eq[0] and eq[1] < 0.05
    assert ehj[1] < 0.2 * ehj[0]                  # jet H keeps its order ~3
    assert em[1] > 2 * em[0] and em[1] > 1.0      # Meyer's q_b blows up
    assert ehm[1] > 0.7 * ehm[0]                  # Meyer's H stops converging


# ------------------------------------------------------------------ variational sign check
def deformed_sphere(level=3):
    m = icosphere(level)
    x = m.vertices
    r = 1 + 0.12 * (x[:, 2] ** 2 - 1 / 3) + 0.08 * x[:, 0] * x[:, 1] + 0.05 * x[:, 0] ** 3
    return m.with_vertices(x * r[:, None])


def energy_variations(level, method):
    """(dE/de by central differences, -sum q (n . psi) w) for four smooth fields psi."""
    m = deformed_sphere(level)
    g = surface_geometry(m, method)
    q = g.bending()
    x = m.vertices
    nrm = surface_geometry(m).normals
    fields = [np.stack([0 * x[:, 0], 0 * x[:, 0], x[:, 2] ** 3], 1),   # not normal
              nrm * (x[:, 0] ** 2 - x[:, 1] ** 2)[:, None],
              nrm * (x[:, 2] * x[:, 0] + 0.5 * x[:, 1] ** 2)[:, None],
              nrm * (x[:, 2] ** 2)[:, None]]
    eps = 1e-4
    out = []
    for psi in fields:
        e_plus = bending_energy(m.with_vertices(x + eps * psi), method)
        e_minus = bending_energy(m.with_vertices(x - eps * psi), method)
        predicted = -np.sum(q * np.einsum("ij,ij->i", g.normals, psi) * g.weights)
        out.append(((e_plus - e_minus) / (2 * eps), predicted))
    return np.array(out)


@pytest.mark.parametrize("method", ["jet", "meyer"])
def test_force_is_minus_the_energy_gradient(method):
    """dE/de along smooth displacement fields psi equals -sum q (n . psi) w.

    E = 2 sum H_i^2 w_i is the discrete bending energy; the traction q n is the force
    per area on the fluid, f = -dE/dx, so the first variation is -Int q n . psi dS.
    Measured at level 4: agreement within 2.5 % (jet and Meyer); at level 3 within 7 %:
    the difference is the discretisation error of E itself and shrinks with h.
    """
    v4 = energy_variations(4, method)
    assert np.all(np.sign(v4[:, 0]) == np.sign(v4[:, 1]))
    rel4 = np.abs(v4[:, 0] - v4[:, 1]) / np.abs(v4[:, 1])
    assert np.all(rel4 < 0.03)
    if method == "jet":
        v3 = energy_variations(3, method)
        rel3 = np.abs(v3[:, 0] - v3[:, 1]) / np.abs(v3[:, 1])
        assert np.all(rel4 < 0.6 * rel3)


def test_sphere_energy_is_eight_pi():
    assert abs(bending_energy(icosphere(4)) - 8 * np.pi) < 2e-3 * 8 * np.pi


# ------------------------------------------------------------------ slow: level 5
@pytest.mark.slow
@pytest.mark.parametrize("name", ["1.5", "0.6", "1.6", "0.8", "peanut"])
def test_default_jet_orders_to_level_five(name):
    e = errors(name, [3, 4, 5])
    assert order(e["h"], e["H"]) > 3.0
    assert order(e["h"], e["bending"]) > 1.4
    assert np.all(np.diff(e["bending"]) < 0)
    assert e["bending"][-1] < 0.01


@pytest.mark.slow
def test_meyer_laplacian_diverges_to_level_five():
    e = errors("1.5", [3, 4, 5], method="meyer")
    assert order(e["h"], e["bending"]) < -0.7     # the error roughly doubles per level
    assert order(e["h"], e["H"]) > 1.0


def test_moved_names_stay_importable_from_tri_geometry():
    # the references and kernels live in their own modules; tri.geometry re-exports them
    from vesiclekit.tri import geometry, geometry_kernels, jet_kernels, reference_shapes
    for name in ("spheroid_curvatures", "jittered_spheroid", "revolution_curvatures"):
        assert getattr(geometry, name) is getattr(reference_shapes, name)
    assert geometry.face_pass is geometry_kernels.face_pass
    assert geometry.jet_surface is jet_kernels.jet_surface
