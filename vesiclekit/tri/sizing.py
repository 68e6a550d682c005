r"""Target edge lengths of a graded 3D mesh: the film under the vesicle fine, the rest coarse.

Under a vesicle resting on a charged wall the membrane comes within a few Debye lengths
of the glass over a patch much smaller than the vesicle; the paper's uniform icosphere
puts one or two nodes there.  A *sizing* is a callable ``points (N, 3) -> (N,)`` giving
the edge length wanted at each point; the remesher (:mod:`vesiclekit.tri.remesher`)
reaches it.

**The film of a sphere** (:class:`FilmSizing`) follows the axisymmetric clustering
(:meth:`vesiclekit.axi.model.AxiModel.cluster_parameters`).  For a gap :math:`g` and a
layer of depth :math:`\ell` at the wall in which the forces act (the largest
``film_layer`` of the scene's forces, :attr:`vesiclekit.scene.Terms.film_layer`;
:math:`6/\kappa_{ie}` for the electrostatics) the layer is
:math:`w_e = \sqrt{2(g + \ell)}` wide and the lubrication film
:math:`w_l = \sqrt{2g}`; the film wants :math:`h_f = \min(w_e/12,\ w_l/8)`, clipped to
``[min_edge, max_edge]``.  A node at height :math:`\Delta = z - z_{min}` above the lowest
point of the membrane is at the lateral distance :math:`r = \sqrt{2\Delta}` on a unit
sphere (larger on a flattened bottom, where the whole flat part counts as film); the
target is

.. math:: h(\mathbf x) = \min\big(h_{max},\ h_f + \gamma\,\max(0,\ r - w)\big),
          \qquad w = \max(w_e, w_l),

a film of width :math:`w` at :math:`h_f`, then a linear growth of slope :math:`\gamma`
(``grading``): neighbouring edges differ by a factor of about :math:`1 + \gamma`.

**The film of the current shape** (:class:`ShapeSizing`) treats each node as the lowest
point of a local paraboloid of gap :math:`z` and curvature :math:`C`.

:class:`Bounds` are the quality bounds every remeshing operation keeps.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from vesiclekit.errors import check_int, check_number


# ============================================================================ bounds, sizing
@dataclass(frozen=True)
class Bounds:
    """Quality bounds every remeshing operation keeps.

    Attributes
    ----------
    min_angle_deg : float
        No operation makes a triangle with a smaller angle (an angle that was already
        smaller is not made worse).
    min_valence, max_valence : int
        Number of edges at a node after every operation, except the new node of a split
        (valence 4), which the flips raise and a last pass collapses if they do not:
        the quartic jet fits need valence 5 (a valence-4 node has a 2-ring of 13 points
        for 14 coefficients).
    """
    min_angle_deg: float = 25.0
    min_valence: int = 5
    max_valence: int = 8

    def __post_init__(self):
        check_number("min_angle_deg", self.min_angle_deg, ge=0, le=50)
        check_int("min_valence", self.min_valence, ge=3, le=6)
        check_int("max_valence", self.max_valence, ge=6, le=12)


class FilmSizing:
    r"""Target edge length :math:`h(\mathbf x)` for a membrane near the wall (module text).

    Parameters
    ----------
    gap : float >= 0
        Gap :math:`g` the film is built for (R0).
    layer : float or None
        Depth :math:`\ell` (R0) of the forces' layer at the wall
        (:attr:`vesiclekit.scene.Terms.film_layer`); None: no such layer.
    max_edge : float > 0
        Edge length away from the film (R0).
    min_edge : float > 0
        Smallest target edge (R0).
    grading : float > 0
        Growth of the target per unit lateral distance outside the film.
    film_radius : float or None
        Lateral extent of the fine film at least this (R0): a vesicle flattened on the
        wall has a film far wider than the sphere's :math:`\sqrt{2g}`.
    """

    def __init__(self, gap: float, layer: float | None, max_edge: float,
                 min_edge: float = 2e-3, grading: float = 0.25,
                 film_radius: float | None = None):
        self.gap = check_number("gap", gap, ge=0, le=1e3)
        self.layer = None if layer is None else check_number("layer", layer, gt=0)
        self.max_edge = check_number("max_edge", max_edge, gt=0, le=2)
        self.min_edge = check_number("min_edge", min_edge, gt=0, le=self.max_edge)
        self.grading = check_number("grading", grading, gt=0, le=10)
        g = self.gap
        w_l = math.sqrt(2.0 * g)
        h = w_l / 8.0
        w = w_l
        if self.layer is not None:
            w_e = math.sqrt(2.0 * (g + self.layer))
            h = min(h, w_e / 12.0) if g > 0 else w_e / 12.0
            w = max(w, w_e)
        if film_radius is not None:
            w = max(w, check_number("film_radius", film_radius, gt=0, le=2))
        self.film_edge = float(np.clip(h, self.min_edge, self.max_edge))
        self.film_width = w

    def __call__(self, points) -> np.ndarray:
        """Target edge length at ``points`` (N, 3): uses their lowest height as the film."""
        z = np.asarray(points, dtype=float)[:, 2]
        r = np.sqrt(2.0 * np.maximum(z - z.min(), 0.0))
        h = self.film_edge + self.grading * np.maximum(r - self.film_width, 0.0)
        return np.minimum(h, self.max_edge)

    def nodes_estimate(self, area: float = 4.0 * math.pi) -> float:
        """Rough node count of a mesh that follows this target on a unit sphere."""
        r = np.linspace(0.0, 2.0, 4001)
        h = np.minimum(self.film_edge + self.grading * np.maximum(r - self.film_width, 0),
                       self.max_edge)
        # a node per equilateral pair of triangles: area sqrt(3)/2 h^2
        dr = r[1] - r[0]
        ring = 2 * math.pi * r * dr / (math.sqrt(3) / 2 * h * h)
        inside = 2 * math.pi * r * dr
        covered = np.cumsum(inside)
        keep = covered <= area
        return float(ring[keep].sum())


#: The film rule of :class:`ShapeSizing` acts where the membrane is within this many
#: times :math:`g + \ell` of the wall; above it the edges grow with the grading.
FILM_REACH = 2.0
#: Edges across the local lubrication and electrostatic widths (:class:`ShapeSizing`).
FILM_EDGES_LUBRICATION = 8.0
FILM_EDGES_ELECTROSTATIC = 12.0


class ShapeSizing:
    r"""Target edge length of the current membrane shape near the wall, per node.

    A node at height :math:`z` above the wall, where the membrane's larger principal
    curvature is :math:`C`, sits in a film that is locally a paraboloid of gap :math:`z`:
    its lubrication width is :math:`\sqrt{2z/C}` and the width of the forces' layer
    :math:`\sqrt{2(z + \ell)/C}` (:class:`FilmSizing`'s :math:`\ell`).  As for the sphere's film (:class:`FilmSizing`,
    where :math:`C = 1` and :math:`z = g`) the target is an eighth of the first and a
    twelfth of the second,

    .. math:: h_i = \min\Big(\frac{1}{8}\sqrt{\frac{2z_i}{C_i}},\
              \frac{1}{12}\sqrt{\frac{2(z_i + \ell)}{C_i}}\Big),

    where :math:`z_i < ` ``FILM_REACH`` :math:`(g + \ell)`, :math:`g` the gap,
    and :math:`h_{max}` elsewhere; then :math:`h_i \le h_j + \gamma|\mathbf x_i -
    \mathbf x_j|` over all nodes (``grading``), clipped to ``[min_edge, max_edge]``.
    Under a sphere this is the film of :class:`FilmSizing`.  Under a vesicle flattened
    on the wall the flat middle of the film (small :math:`C`) is coarser and its rim,
    where the membrane bends up from the wall, fine.

    Parameters
    ----------
    points, curvature : arrays (N, 3), (N,)
        Nodes of the current mesh and their larger principal curvature
        :math:`|H| + \sqrt{\max(H^2 - K, 0)}`.
    layer : float or None
        Depth :math:`\ell` of the forces' layer (None: none).
    max_edge, min_edge, grading : float
    tree : scipy.spatial.cKDTree or None
        Of ``points`` (made if None): the target at other points is that of the
        nearest node.
    """

    def __init__(self, points, curvature, layer, max_edge, min_edge=2e-3, grading=0.25,
                 tree=None):
        x = np.asarray(points, dtype=float)
        z = np.maximum(x[:, 2], 0.0)
        C = np.maximum(np.abs(np.asarray(curvature, dtype=float)), 1e-3)
        decay = 0.0 if layer is None else layer
        h = np.sqrt(2.0 * z / C) / FILM_EDGES_LUBRICATION
        if layer is not None:
            h = np.minimum(h, np.sqrt(2.0 * (z + decay) / C) / FILM_EDGES_ELECTROSTATIC)
        gap = float(z.min())
        h = np.where(z < FILM_REACH * (gap + decay), h, max_edge)
        h = np.clip(h, min_edge, max_edge)
        # grading: no edge grows faster than gamma per unit distance from a finer one
        from vesiclekit.tri.remesh_kernels import graded_sizing
        h = graded_sizing(x, h, grading, max_edge)
        self.h = h
        self.gap = gap
        self.max_edge = float(max_edge)
        self.film_edge = float(h.min())
        if tree is None:
            from scipy.spatial import cKDTree
            tree = cKDTree(x)
        self.tree = tree
        self.points = x

    def __call__(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        if p.shape == self.points.shape and np.array_equal(p, self.points):
            return self.h.copy()
        return self.h[self.tree.query(p)[1]]

    def nodes_estimate(self, weights) -> float:
        """Node count of a mesh that follows the target: a node per
        :math:`\\tfrac{\\sqrt3}{2}h^2` of area (``weights``: the nodes' areas)."""
        return float(np.sum(np.asarray(weights) / (math.sqrt(3) / 2 * self.h ** 2)))


# ============================================================================ uniform meshes
#: Fewest edges across the radius of the flattened contact patch (:func:`film_edge_needed`).
PATCH_EDGES = 2.0
#: Largest mean edge of a uniform mesh under an undeformed film, in film widths
#: :math:`\sqrt{2\ell}` (:func:`film_edge_needed`).
SPHERE_FILM_EDGES = 0.5


def contact_patch_radius(terms) -> float:
    r"""Radius :math:`a` (R0) of the patch a vesicle's weight flattens on the wall, estimated.

    Where the membrane lies flat on the film, the film pressure equals the Laplace
    pressure :math:`2\sigma` of the rest (R0 = 1), and bending resists a flattening of
    lateral size :math:`a` like a tension :math:`\kappa_b/a^2`, so the weight
    :math:`F = g_0 V` (:math:`V = 4\pi/3`, units :math:`\kappa_b/R_0`) is carried when

    .. math:: 2\pi\,(\sigma(\alpha)\,a^2 + 1) = F,\qquad \alpha = a^4/8,

    :math:`\alpha` the area strain of a sphere whose cap of radius :math:`a` is pressed
    flat at constant volume and :math:`\sigma(\alpha)` the scene's tension law.  A vesicle
    lighter than :math:`2\pi\kappa_b/R_0` stays round (:math:`a = 0`).  For a deflated
    vesicle (reduced volume below 1) the strain is smaller and the patch larger: the
    estimate errs on the small side.  Capped at 1.
    """
    F = float(terms.g0) * 4.0 * math.pi / 3.0
    A0 = 4.0 * math.pi

    def excess(a):
        sigma = float(terms.tension.tension(A0 * (1.0 + a ** 4 / 8.0), A0))
        return 2.0 * math.pi * (max(sigma, 0.0) * a * a + 1.0) - F

    if excess(1e-9) >= 0.0:
        return 0.0
    if excess(1.0) <= 0.0:
        return 1.0
    lo, hi = 1e-9, 1.0
    for _ in range(60):   # bisection: the excess grows with a
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if excess(mid) < 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def film_edge_needed(terms) -> float | None:
    r"""Largest mean edge (R0) of a uniform mesh that resolves the film of ``terms``
    (None: no wall or no force acting in a layer at it, :attr:`Terms.film_layer`).

    With :math:`w = \sqrt{2\ell}` the width of the layer of depth :math:`\ell` under a
    sphere and :math:`a` the flattened patch (:func:`contact_patch_radius`):

    .. math:: h_{need} = \begin{cases} w/s & a \le w,\\
              \max\big(a/n_a,\ w^2/(s\,a)\big) & a > w, \end{cases}

    :math:`s` = ``SPHERE_FILM_EDGES`` (1/2), :math:`n_a` = ``PATCH_EDGES`` (2).  A round
    film (:math:`a \le w`: the flattening is shallower than the layer) is integrated on
    the curved patches of the nodes (:mod:`vesiclekit.tri.film_quadrature`), whose
    sub-cells resolve it while an edge spans at most two film widths.  A flattened patch
    deeper than the layer sets the gap by the shape the mesh can take: it needs
    :math:`n_a` edges across its radius.  The second branch joins the first continuously
    at :math:`a = w` and is :math:`a/n_a` from :math:`a = 2w` on.
    """
    if not terms.wall or terms.film_layer is None:
        return None
    w = math.sqrt(2.0 * float(terms.film_layer))
    a = contact_patch_radius(terms)
    if a <= w:
        return w / SPHERE_FILM_EDGES
    return max(a / PATCH_EDGES, w * w / (SPHERE_FILM_EDGES * a))


@functools.lru_cache(maxsize=None)
def icosphere_mean_edge(level: int) -> float:
    """Mean edge length (R0) of the unit icosphere of ``level``."""
    from vesiclekit.tri.mesh import icosphere
    return float(icosphere(int(level)).edge_lengths().mean())


def minimum_resolution(scene) -> int:
    """Fewest icosphere level whose uniform mesh resolves ``scene``'s film
    (:func:`film_edge_needed` against the level's mean edge); the coarsest level the
    3D model accepts when the scene has no such film; one above the finest level when
    none does (:func:`vesiclekit.solvers.choose_resolution` caps it, the model warns)."""
    from vesiclekit.solvers import SOLVERS
    lo, hi = SOLVERS["3d"].resolution_range
    need = film_edge_needed(scene.terms()) if getattr(scene, "wall", True) else None
    if need is None:
        return lo
    for level in range(lo, hi + 1):
        if icosphere_mean_edge(level) <= need:
            return level
    return hi + 1
