"""The stiff 3D step and the tangential node motion (the ``tilted-prolate`` step count).

The nodes move with :math:`(u\\cdot n)\\,n + V`, the passive tangential field :math:`V`
being linear in the normal velocities (:mod:`vesiclekit.tri.stabilize`).  The stiff
normal modes drive :math:`V` as much as the normal motion; a Jacobian without its
tangential block integrates that part explicitly, and its error holds the step (481
steps for the level-2 tilted prolate over 60 t0) and, at the end, parks it where the
centroid velocity flips sign every step.  With the block the Jacobian is the rhs's
derivative of the whole node motion, and the run takes 297 steps to the same gap.
"""
from __future__ import annotations

import warnings

import numpy as np

from vesiclekit.scene import Scene


def _model(name="tilted-prolate", level=2):
    from vesiclekit.tri.model import TriModel
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return TriModel(Scene.preset(name), level)


def test_tilted_prolate_steps_and_no_sway_at_the_end():
    """Level 2 over the scene's 60 t0: fewer than 350 steps (481 without the block), the
    gap where the explicit-tangential run puts it, and no step-to-step flip of the
    centroid velocity over the last 10 t0 (it alternated by +-3.5e-5 without the block)."""
    from vesiclekit.dynamics.simulate import simulate
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary, tr = simulate(Scene.preset("tilted-prolate"), "3d", resolution=2)
    assert summary["status"] == "end_time"
    assert summary["naccept"] < 350
    assert abs(summary["gap"] - 0.2859279) < 2e-6
    t, v = np.asarray(tr.t), np.asarray(tr["velocity"])
    assert np.max(np.abs(v[t > 50.0])) < 5e-6


def test_the_frozen_tangential_map_is_the_stabiliser_solved_exactly():
    """The Jacobian's tangential block (a sparse direct solve of the stabiliser's normal
    equations) equals the stabiliser's own CG solved tightly, and is linear."""
    import numpy as np
    from vesiclekit.tri.mesh import icosphere
    from vesiclekit.tri.stabilize import PassiveStabilizer
    mesh = icosphere(2)
    rng = np.random.default_rng(3)
    x = mesh.vertices * np.array([1.3, 1.0, 0.8])
    n = x / np.linalg.norm(x, axis=1)[:, None]
    V = PassiveStabilizer(mesh.edges).response(x, n)
    a, b = rng.normal(size=len(x)), rng.normal(size=len(x))
    ref = PassiveStabilizer(mesh.edges, rtol=1e-14).tangential_velocity(x, n, a)
    assert np.abs(V(a) - ref).max() < 1e-9 * np.abs(ref).max()
    assert np.abs(V(2.0 * a - b) - (2.0 * V(a) - V(b))).max() < 1e-10 * np.abs(ref).max()
    assert np.abs(np.einsum("ij,ij->i", V(a), n)).max() < 1e-12 * np.abs(ref).max()
