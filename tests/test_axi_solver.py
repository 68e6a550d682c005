"""The axisymmetric Stokes solver against exact solutions, with convergence rates, and
the scene's terms honoured (no wall: no image kernel; lambda = 1: no double layer)."""
import math

import numpy as np
import pytest

from vesiclekit import exact
from vesiclekit.axi import solver as axs
from vesiclekit.axi import validation
from vesiclekit.axi.meridian import Meridian
from vesiclekit.axi.solver import AxiStokes, drop_drag, rigid_sphere_drag, settling_velocity


def test_unit_g0_normalisation_hadamard_rybczynski():
    """f = -z n on a sphere in free space moves it rigidly at 8/15 (lambda = 1)."""
    g = Meridian.sphere(33, 0.0)
    s = AxiStokes(wall=False)
    u = s.velocity(g, -(g.height)[:, None] * g.normals)
    un = np.sum(u * g.normals, axis=1)
    assert np.allclose(un, -8.0 / 15.0 * g.normals[:, 0], atol=1e-10)
    assert -settling_velocity(g, s) == pytest.approx(8.0 / 15.0, rel=1e-10)


def test_free_space_drags():
    assert rigid_sphere_drag(0.0, 33, wall=False) == pytest.approx(1.0, rel=1e-10)
    assert drop_drag(0.0, 33, wall=False) == pytest.approx(
        exact.hadamard_rybczynski_drag(1.0), rel=1e-10)


@pytest.mark.parametrize("h", [1.5, 2.0, 10.0])
def test_brenner_and_bart_at_default_resolution(h):
    assert validation.compute("brenner", h) == pytest.approx(exact.brenner_drag(h), rel=1e-8)
    assert validation.compute("drop", h) == pytest.approx(exact.bart_drag(h, 1.0), rel=1e-8)


def test_near_contact_at_default_resolution():
    assert validation.compute("brenner", 1.1) == pytest.approx(exact.brenner_drag(1.1), rel=1e-6)
    assert validation.compute("drop", 1.1) == pytest.approx(exact.bart_drag(1.1, 1.0), rel=1e-6)


def test_convergence_rate_near_contact():
    """Brenner at h = 1.1: the error falls faster than any low algebraic order."""
    Ns = np.array([13, 17, 21, 25])
    ref = exact.brenner_drag(1.1)
    err = np.array([abs(rigid_sphere_drag(1.1, N) / ref - 1) for N in Ns])
    order = -np.polyfit(np.log(Ns), np.log(err), 1)[0]
    assert order > 8, (err, order)
    assert err[-1] < 1e-4


def test_matrix_and_operator_agree():
    g = Meridian.sphere(25, 1.4).redistribute(cluster=1.5, cluster_width=0.5)
    s = AxiStokes(wall=True)
    rng = np.random.default_rng(1)
    f = np.column_stack([np.cos(g.t) + rng.normal(0, 0.0, g.N), np.sin(2 * g.t)])
    f[0, 1] = f[-1, 1] = 0.0
    u = s.single_layer(g, f)
    A = s.single_layer_matrix(g)
    assert np.allclose(np.einsum("iajb,jb->ia", A, f), u, atol=1e-12)


def test_no_wall_never_evaluates_images(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("image kernel evaluated without a wall")
    monkeypatch.setattr(axs, "image_apply_call", boom)
    monkeypatch.setattr(axs, "image_kernels_call", boom)
    monkeypatch.setattr(axs.kernels, "image_apply", boom)
    monkeypatch.setattr(axs.ring_sums, "image_sum", boom)
    monkeypatch.setattr(axs.kernels, "image_kernels", boom)
    assert validation.compute("hr") == pytest.approx(8 / 15, rel=1e-9)
    assert rigid_sphere_drag(0.0, 17, wall=False) == pytest.approx(1.0, rel=1e-8)
    with pytest.raises(AssertionError, match="without a wall"):   # the watch works
        AxiStokes(wall=True).single_layer(Meridian.sphere(17, 2.0), np.ones((17, 2)))


def test_lambda_one_never_computes_the_double_layer(monkeypatch):
    def boom(*a, **k):
        raise AssertionError("double layer computed for lambda = 1")
    monkeypatch.setattr(AxiStokes, "double_layer_matrix", boom)
    g = Meridian.sphere(17, 2.0)
    AxiStokes(wall=True, viscosity_ratio=1.0).velocity(g, -g.height[:, None] * g.normals)
    assert drop_drag(2.0, 17) == pytest.approx(exact.bart_drag(2.0, 1.0), rel=1e-6)
    with pytest.raises(AssertionError, match="double layer"):
        AxiStokes(wall=True, viscosity_ratio=2.0).velocity(g, -g.height[:, None] * g.normals)


@pytest.mark.parametrize("lam,h", [(0.5, 1.5), (3.0, 2.0), (3.0, 1.1)])
def test_drop_with_viscosity_contrast_near_the_wall_matches_bart(lam, h):
    """Second-kind equation with Blake's image stresslet against Bart's closed form."""
    tol = 1e-6 if h < 1.2 else 1e-8
    assert validation.compute("drop", h, viscosity_ratio=lam) == pytest.approx(
        exact.bart_drag(h, lam), rel=tol)


def test_double_layer_of_a_constant_field_is_half_of_it():
    g = Meridian.spheroid(33, 1.2, 0.9, 0.0)
    D = AxiStokes(wall=False, viscosity_ratio=2.0).double_layer_matrix(g)
    e = np.zeros((33, 2))
    e[:, 0] = 1.0
    assert np.allclose(np.einsum("iajb,jb->ia", D, e), 0.5 * e, atol=1e-10)


@pytest.mark.parametrize("lam", [0.5, 3.0, 10.0])
def test_second_kind_equation_gives_hadamard_rybczynski(lam):
    """Paper Eq. 3 with the double layer: U* = (2/3)(1+l)^2/(2+3l), F = (2+3l)/(3(1+l))."""
    assert validation.compute("hr", viscosity_ratio=lam) == pytest.approx(
        exact.hadamard_rybczynski(lam), rel=1e-9)
    assert drop_drag(0.0, 33, viscosity_ratio=lam, wall=False) == pytest.approx(
        exact.hadamard_rybczynski_drag(lam), rel=1e-9)


def test_image_grid_refines_near_the_wall():
    s = AxiStokes(wall=True)
    far = Meridian.sphere(33, 3.0)
    near = Meridian.sphere(33, 1.001)
    pl = s.plan(33)
    n_far = s.image_grid(far, pl)[0].size
    ti, wi = s.image_grid(near, pl)
    assert ti.size > n_far
    assert wi.sum() == pytest.approx(math.pi, rel=1e-12)  # the panels still tile [0, pi]
    # and the near-contact velocity is converged: a finer plan agrees
    f = -(near.height - 1.001)[:, None] * near.normals
    u1 = s.velocity(near, f)
    u2 = AxiStokes(wall=True, image_ratio=0.25).velocity(near, f)
    assert np.abs(u1 - u2).max() < 1e-8 * np.abs(u2).max()


def test_a_state_needing_too_many_image_panels_is_refused_not_allocated(monkeypatch):
    # an unstable trial state (wiggly and grazing the glass) can ask the bisection for
    # millions of panels and the image tables for gigabytes; past MAX_IMAGE_PANELS the
    # state is refused as a failed step (the run loop retries smaller)
    from vesiclekit.errors import StepFailure
    s = AxiStokes(wall=True)
    near = Meridian.sphere(33, 1.001)
    pl = s.plan(33)
    n_panels = s.image_grid(near, pl)[0].size // pl["gx"].size
    assert n_panels < 0.01 * axs.MAX_IMAGE_PANELS     # a resolved state: far below the cap
    monkeypatch.setattr(axs, "MAX_IMAGE_PANELS", n_panels - 1)
    with pytest.raises(StepFailure, match="panels"):
        s.image_grid(near, pl)
    monkeypatch.setattr(axs, "MAX_IMAGE_PANELS", n_panels + 1)
    assert s.image_grid(near, pl)[0].size == n_panels * pl["gx"].size


def test_crossing_the_wall_is_refused_not_refined_forever():
    g = Meridian.sphere(17, 0.999)   # dips below z = 0
    with pytest.raises(ValueError, match="crosses the wall"):
        AxiStokes(wall=True).velocity(g, -g.height[:, None] * g.normals)
