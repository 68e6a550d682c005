"""The point Green's functions (vesiclekit.greens) against the Stokes equations.

Every check is made on the functions the solvers call: symmetry and reciprocity,
zero divergence, the momentum balance (Laplacian of the velocity = gradient of the
pressure), the stress from the velocity and the pressure, no slip on the wall and the
decay far away.  Derivatives are fourth-order finite differences (Richardson on
central differences), accurate to about 1e-10 relative here.
"""
import numpy as np
import pytest

from vesiclekit import greens as G

E = np.eye(3)
RNG = np.random.default_rng(11)


def free_tensor(x, y):
    """G_ij(x, y): velocity component i at x of a unit force e_j at y."""
    return np.column_stack([G.stokeslet(*(x - y), *E[j]) for j in range(3)])


def image_tensor(x, y):
    return np.column_stack([G.blake_image(*x, *y, *E[j]) for j in range(3)])


def blake_tensor(x, y):
    return free_tensor(x, y) + image_tensor(x, y)


def free_pressure(x, y):
    return np.array([G.stokeslet_pressure(*(x - y), *E[j]) for j in range(3)])


def image_pressure(x, y):
    return np.array([G.blake_image_pressure(*x, *y, *E[j]) for j in range(3)])


def free_stress(x, y):
    """T_ijk(x, y) from the contracted kernel."""
    T = np.zeros((3, 3, 3))
    for i in range(3):
        for k in range(3):
            T[i, :, k] = G.stresslet(*(x - y), *E[i], *E[k])
    return T


def image_stress(x, y):
    T = np.zeros((3, 3, 3))
    for i in range(3):
        for k in range(3):
            T[i, :, k] = G.blake_image_stresslet(*x, *y, *E[i], *E[k])
    return T


def d(f, x, k, L):
    """d f / d x_k at x, fourth order, steps of 0.003 L (L the shortest length around)."""
    e = 3e-3 * L * E[k]
    eps = e[k]
    return (8.0 * (f(x + e) - f(x - e)) - (f(x + 2 * e) - f(x - 2 * e))) / (12.0 * eps)


def d2(f, x, k, L):
    """d^2 f / d x_k^2 at x, fourth order, steps of 0.01 L."""
    e = 1e-2 * L * E[k]
    eps = e[k]
    return (-f(x + 2 * e) + 16.0 * f(x + e) - 30.0 * f(x) + 16.0 * f(x - e)
            - f(x - 2 * e)) / (12.0 * eps * eps)


def length(x, y):
    """The shortest length of a pair: the distance to the pole or to its image."""
    return min(np.linalg.norm(x - y), x[2] + y[2])


def gradient(tensor, x, y):
    """grad[k, i, j] = d_k tensor_ij(x, y) in the field point."""
    return np.array([d(lambda z: tensor(z, y), x, k, length(x, y)) for k in range(3)])


def stress_from(tensor, pressure, x, y):
    """T_ijk = -delta_ik P_j + d_k G_ij + d_i G_kj."""
    g = gradient(tensor, x, y)
    T = np.einsum("kij->ijk", g) + np.einsum("ikj->ijk", g)
    T -= np.einsum("ik,j->ijk", E, pressure(x, y))
    return T


def pairs(n=4):
    """Field points and poles above the wall, a few radii apart and close to it."""
    out = []
    for _ in range(n):
        y = RNG.uniform([-1, -1, 0.1], [1, 1, 1.5])
        x = RNG.uniform([-1, -1, 0.1], [1, 1, 1.5])
        out.append((x, y))
    out.append((np.array([0.05, -0.02, 0.08]), np.array([0.0, 0.03, 0.12])))   # both near it
    return out


# ------------------------------------------------------------------ symmetry
def test_free_stokeslet_symmetric_and_even():
    for x, y in pairs():
        S = free_tensor(x, y)
        assert np.allclose(S, S.T, rtol=0, atol=1e-15 * np.abs(S).max())
        assert np.allclose(S, free_tensor(y, x).T, rtol=0, atol=1e-15 * np.abs(S).max())


def test_blake_tensor_reciprocity():
    # G_ij(x, y) = G_ji(y, x); the image part alone is not symmetric in (i, j)
    asym = 0.0
    for x, y in pairs():
        B = blake_tensor(x, y)
        assert np.allclose(B, blake_tensor(y, x).T, rtol=0, atol=1e-13 * np.abs(B).max())
        Im = image_tensor(x, y)
        asym = max(asym, np.abs(Im - Im.T).max() / np.abs(Im).max())
    assert asym > 1e-3          # the test would see a transposed image tensor


# ------------------------------------------------------------------ no slip
def test_no_slip_on_the_wall_for_every_component():
    for _ in range(6):
        y = RNG.uniform([-1, -1, 0.05], [1, 1, 2])
        xw = np.array([*RNG.uniform(-3, 3, 2), 0.0])
        free = free_tensor(xw, y)
        total = blake_tensor(xw, y)
        assert np.abs(total).max() < 1e-14 * np.abs(free).max()
    # just above the wall the tangential velocity grows linearly with the height (a shear
    # flow) and the normal one quadratically (continuity with u_x, u_y = 0 on the wall)
    y = np.array([0.2, -0.1, 0.5])
    u1 = blake_tensor(np.array([0.4, 0.3, 1e-4]), y)
    u2 = blake_tensor(np.array([0.4, 0.3, 2e-4]), y)
    assert np.allclose(u2[:2], 2.0 * u1[:2], rtol=1e-3, atol=0)
    assert np.allclose(u2[2], 4.0 * u1[2], rtol=1e-3, atol=0)


# ------------------------------------------------------------------ Stokes equations
@pytest.mark.parametrize("which", ["free", "image"])
def test_zero_divergence(which):
    tensor = free_tensor if which == "free" else image_tensor
    for x, y in pairs():
        g = gradient(tensor, x, y)                   # g[k, i, j]
        div = np.einsum("iij->j", g)
        assert np.abs(div).max() < 1e-9 * np.abs(g).max(), (x, y, div)


@pytest.mark.parametrize("which", ["free", "image"])
def test_momentum_balance_laplacian_is_pressure_gradient(which):
    # in the kernel units: lap G_ij = d_i P_j
    tensor, pressure = ((free_tensor, free_pressure) if which == "free"
                        else (image_tensor, image_pressure))
    for x, y in pairs():
        lap = sum(d2(lambda z: tensor(z, y), x, k, length(x, y)) for k in range(3))
        grad_p = np.array([d(lambda z: pressure(z, y), x, i, length(x, y)) for i in range(3)])
        assert np.abs(lap - grad_p).max() < 1e-6 * np.abs(grad_p).max(), (x, y)


@pytest.mark.parametrize("which", ["free", "image"])
def test_stress_is_pressure_plus_velocity_gradients(which):
    tensor, pressure, stress = ((free_tensor, free_pressure, free_stress) if which == "free"
                                else (image_tensor, image_pressure, image_stress))
    for x, y in pairs():
        T = stress(x, y)
        ref = stress_from(tensor, pressure, x, y)
        assert np.abs(T - ref).max() < 1e-9 * np.abs(ref).max(), (x, y)
        assert np.allclose(T, np.transpose(T, (2, 1, 0)), rtol=0, atol=1e-14 * np.abs(T).max())
    # the comparison sees the pressure term: leaving it out is a large error
    x, y = pairs(1)[0]
    no_p = stress_from(tensor, lambda a, b: 0.0 * pressure(a, b), x, y)
    assert np.abs(stress(x, y) - no_p).max() > 1e-2 * np.abs(no_p).max()


def test_image_stress_is_divergence_free():
    # the image stress is regular above the wall and divergence-free in x: d_k T_ijk = 0
    for x, y in pairs(3):
        div = sum(d(lambda z: image_stress(z, y)[:, :, k], x, k, length(x, y)) for k in range(3))
        assert np.abs(div).max() < 1e-8 * np.abs(image_stress(x, y)).max() / length(x, y)


# ------------------------------------------------------------------ far field
def test_free_kernels_scale_with_distance():
    # G ~ 1/r, P and T ~ 1/r^2: exactly homogeneous
    x, y = np.array([0.3, -0.4, 0.9]), np.array([0.1, 0.2, 0.4])
    for lam in (10.0, 1e3):
        assert np.allclose(free_tensor(lam * x, lam * y), free_tensor(x, y) / lam, rtol=1e-13)
        assert np.allclose(free_pressure(lam * x, lam * y), free_pressure(x, y) / lam**2,
                           rtol=1e-13)
        assert np.allclose(free_stress(lam * x, lam * y), free_stress(x, y) / lam**2,
                           rtol=1e-13, atol=1e-15 * np.abs(free_stress(x, y)).max() / lam**2)


def test_images_fade_far_from_the_wall():
    # a pole and a field point a unit apart at height H: the image velocity is O(1/H)
    # (the image pole is 2H away), its pressure and stress O(1/H^2)
    def at(H):
        x, y = np.array([0.3, 0.2, H + 0.4]), np.array([-0.2, 0.1, H])
        return (np.abs(image_tensor(x, y)).max(), np.abs(image_pressure(x, y)).max(),
                np.abs(image_stress(x, y)).max(), np.abs(free_tensor(x, y)).max())
    a, b = at(200.0), at(400.0)
    assert np.log2(a[0] / b[0]) == pytest.approx(1.0, abs=0.02)
    assert np.log2(a[1] / b[1]) == pytest.approx(2.0, abs=0.02)
    assert np.log2(a[2] / b[2]) == pytest.approx(2.0, abs=0.02)
    assert a[0] < 1e-2 * a[3]                   # and the free Stokeslet is left
