r"""Three quadrature corrections to the 3D membrane traction, each converging to zero.

The 3D model integrates every traction with the vertex rule on the flat triangles,
:math:`\int_S f\,dS \approx \sum_i w_i f_i` (:mod:`vesiclekit.tri.geometry`).  Three
errors of that rule set the model's accuracy where it matters most:

Gravity (the settling speed far from the wall)
    :math:`q_g = -g_0 (z - z_c)` integrates to the weight :math:`-g_0 V\hat z` on the
    smooth surface, but the flat weights fall short by the triangles' area deficit:
    the discrete weight of the level-3 icosphere is 0.48% light (1.9% at level 2,
    0.12% at level 4), and a drop settles that much too slowly.  Weighting each node
    by its share of the *curved* surface (:func:`vesiclekit.tri.film_quadrature.curved_cell_areas`),
    :math:`q_{g,i} \to q_{g,i}\, w'_i/w_i`, makes it :math:`O(\ell^4)` (1.4e-5 at
    level 3).
Net force of the elastic tractions (the speed of a stiff vesicle)
    bending and tension exert no net force on a closed surface, but the discrete
    bending traction does: on ``stiff-drop`` at level 3 it grows along the run to
    2% of the weight (the vesicle's own weight is only :math:`g_0 = 0.05` of the
    bending scale, so a small defect of the bending operator is a large force).
    The correction removes the net force with the least change of the nodal
    normal traction: :math:`q_i \to q_i - \mathbf n_i\cdot\boldsymbol\lambda`,
    :math:`\left(\sum_i w_i\mathbf n_i\mathbf n_i^T\right)\boldsymbol\lambda =
    \sum_i w_i (q_i - \bar q)\mathbf n_i`, with :math:`\bar q` the mean of ``q``
    (a uniform pressure moves nothing, and :math:`\sum_i w_i\mathbf n_i \ne 0` is the
    vertex rule's defect, not a force).
The film pressure (the equilibrium gap)
    a force whose traction is :math:`p(h)\,n_z\,\mathbf n` (its ``film_pressure``, the
    electrostatics in "normal" mode) is averaged over each node's curved patch
    (:func:`vesiclekit.tri.film_quadrature.film_normal_traction`).

:func:`corrected_traction` applies all three to a
:class:`vesiclekit.physics.tractions.Traction` computed with ``parts=True``.

The 3D model applies all three by default (``TriModel(corrections=...)``, the scene's
``[solver.3d] corrections``; ``[]`` is the paper's vertex rule).  How much each
changes the equilibrium gap and the settling speed, and how the gap converges with the
level, is in the report's 3D sections (``benchmarks/tri_traction_corrections.py`` and
``benchmarks/tri_stiff.py`` compare them with the vertex rule).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from vesiclekit.errors import ParameterError
from vesiclekit.tri.correction_kernels import curved_cell_areas, net_force_removed
from vesiclekit.tri.film_quadrature import film_normal_traction, reference_rule

#: the corrections :func:`corrected_traction` knows
CORRECTIONS = ("gravity", "net_force", "film")
#: the film correction averages a pressure on the cells whose lowest corner feels more
#: than this fraction of its contact value (the others keep the vertex value)
FILM_CUTOFF = 1e-6


def remove_net_force(q, normals, weights) -> np.ndarray:
    r"""``q`` less the normal field :math:`\mathbf n_i\cdot\boldsymbol\lambda` that
    carries its net force, so that :math:`\sum_i w_i (q_i - \bar q)\mathbf n_i = 0`,
    :math:`\bar q` the mean of ``q``."""
    # less its mean: a uniform pressure moves nothing (the solver's subtraction), and
    # sum_i w_i n_i != 0 is the vertex rule's defect, not a force to remove (the tension
    # 2 sigma H is nearly uniform and large); the correction n.lambda enters less its
    # own mean too.  One numba pass with the 3x3 solve (numpy's calls cost more here)
    return net_force_removed(np.ascontiguousarray(q, dtype=float),
                             np.ascontiguousarray(normals, dtype=float),
                             np.ascontiguousarray(weights, dtype=float))


@lru_cache(maxsize=1)
def _area_rule():
    """The m = 2 rule of the curved cell areas (12 points per triangle), made once."""
    return reference_rule(2)


#: the last shape's curved cell areas: the run's diagnostics evaluate the traction again on
#: the accepted state, the shape of the step's last evaluation
_LAST_AREAS = {}


def _curved_areas(points, normals, faces):
    """The curved cell areas (m = 2) in one numba pass over the faces, reused when the
    points, normals and faces are those of the previous call (an exact comparison)."""
    # key and areas read and written as one entry: runs in threads never mix two shapes
    last = _LAST_AREAS.get("entry")
    if last is not None and all(a.shape == b.shape and np.array_equal(a, b)
                                for a, b in zip(last[0], (points, normals, faces))):
        return last[1]
    areas = curved_cell_areas(points, normals, faces, *_area_rule())
    areas.flags.writeable = False
    _LAST_AREAS["entry"] = ((points.copy(), normals.copy(), faces.copy()), areas)
    return areas


def weight_consistent_gravity(q_gravity, geom) -> np.ndarray:
    r"""The gravity traction weighted by the curved cell areas, :math:`q_{g,i} w'_i/w_i`."""
    w_curved = _curved_areas(np.ascontiguousarray(geom.points, dtype=float),
                             np.ascontiguousarray(geom.normals, dtype=float),
                             np.ascontiguousarray(geom.mesh.faces, dtype=np.int64))
    return np.asarray(q_gravity, dtype=float) * (w_curved / geom.weights)


def corrected_traction(traction, geom, terms, corrections=CORRECTIONS):
    r"""A :class:`~vesiclekit.physics.tractions.Traction` with the module's corrections.

    Parameters
    ----------
    traction : Traction
        From :func:`vesiclekit.physics.tractions.membrane_traction` with
        ``parts=True`` and *unscaled* (before the division by :math:`g_0`).
    geom : vesiclekit.tri.geometry.SurfaceGeometry
    terms : vesiclekit.scene.Terms
        Its ``forces``: the film correction averages the traction of every force that
        gives a ``film_pressure`` (:mod:`vesiclekit.physics.forces.base`).
    corrections : iterable of str
        Any of :data:`CORRECTIONS`.

    Returns
    -------
    Traction with ``normal`` the corrected sum and ``parts`` the corrected terms.
    """
    from vesiclekit.physics.tractions import Traction
    corrections = tuple(corrections)
    unknown = set(corrections) - set(CORRECTIONS)
    if unknown:
        raise ParameterError(f"corrections = {sorted(unknown)}: allowed are {list(CORRECTIONS)}")
    old = traction.parts
    parts = dict(old)
    if not parts:
        raise ParameterError("corrected_traction needs the traction's parts "
                             "(membrane_traction(..., parts=True))")
    if "gravity" in corrections and "gravity" in parts:
        parts["gravity"] = weight_consistent_gravity(parts["gravity"], geom)
    if "net_force" in corrections:
        elastic = [k for k in ("bending", "tension") if k in parts]
        total = sum(parts[k] for k in elastic)
        fixed = remove_net_force(total, geom.normals, geom.weights)
        # the correction is carried by the bending part (tension is uniform but for H)
        parts["bending"] = parts.get("bending", 0.0) + (fixed - total)
    if "film" in corrections:
        # every force whose traction is p(h) n_z n (its film_pressure), averaged on the cells
        for force in getattr(terms, "forces", ()):
            film = getattr(force, "film_pressure", lambda: None)()
            if film is not None and force.part in parts:
                pressure, reach = film
                parts[force.part] = film_normal_traction(geom, pressure, reach(FILM_CUTOFF))
    # traction.normal is the sum of the parts (but a vertical electrostatic pressure,
    # which is in traction.vector): add each part's change
    q = np.array(traction.normal, dtype=float, copy=True)
    for k, v in parts.items():
        if v is not old[k]:
            q += v - old[k]
    return Traction(np.asarray(q, dtype=float), traction.vector, traction.sigma, parts)
