r"""The graded mesh of a refined 3D run: its options, its starting mesh, and the policy
that keeps it following the film between steps.

A refined :class:`vesiclekit.tri.model.TriModel` owns a :class:`GradedMesh`: the
:class:`Refinement` options, the starting film's sizing and the state of the
between-steps look (how many calls so far, the last moved layout).  Between steps the
membrane is remeshed toward the film of its current shape (:func:`remesh_film`): the
target :class:`~vesiclekit.tri.sizing.ShapeSizing`, the smooth surface the one through
the nodes (:class:`~vesiclekit.tri.surfaces.MeshSurface`), and the node count changes;
the model continues on the new mesh (:meth:`vesiclekit.tri.model.TriModel.adopt_mesh`).
With ``remesh = False`` the connectivity stays and
:func:`~vesiclekit.tri.remesher.relax_nodes` only moves the nodes along the surface
(:func:`follow_film`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vesiclekit.errors import ParameterError, check_int, check_number
from vesiclekit.tri.measures import edge_length_ratio, manifold_problems, mesh_statistics
from vesiclekit.tri.remesher import _Identity, _Work, adapt_mesh, graded_mesh, relax_nodes
from vesiclekit.tri.sizing import Bounds, FilmSizing, ShapeSizing
from vesiclekit.tri.surfaces import MeshSurface, scene_surface


#: Film gap the starting mesh is built for when the scene has no electrostatics (R0):
#: lubrication alone never stops the vesicle, so no equilibrium gap can be predicted.
DEFAULT_FILM_GAP = 0.02


@dataclass(frozen=True)
class Refinement:
    """How the 3D model refines its mesh under the vesicle (the ``[solver]`` options).

    Attributes
    ----------
    film_gap : float or None
        Gap the starting mesh is built for (R0); None: the rigid-sphere equilibrium gap of
        the scene's forces (:meth:`vesiclekit.scene.Terms.rest_gap`), or
        ``DEFAULT_FILM_GAP`` when they give none.
    min_edge : float
        Smallest target edge (R0).
    grading : float
        Growth of the target edge with the lateral distance outside the film.
    min_angle_deg, min_valence, max_valence :
        The :class:`Bounds` of the remeshing.
    max_nodes : int
        Largest node count allowed for the graded starting mesh.
    relax : bool
        Follow the film between steps (remeshed, or the nodes moved: ``remesh``).
    remesh : bool
        Between steps, remesh toward the current shape's film (:func:`remesh_film`),
        with a changing node count; False: only move the nodes (:func:`follow_film`).
    film_radius : float or None
        Smallest lateral extent of the fine film (:class:`FilmSizing`).
    """
    film_gap: float | None = None
    min_edge: float = 2e-3
    grading: float = 0.25
    min_angle_deg: float = 25.0
    min_valence: int = 5
    max_valence: int = 8
    max_nodes: int = 5000
    relax: bool = True
    film_radius: float | None = None
    remesh: bool = True

    def __post_init__(self):
        if self.film_gap is not None:
            check_number("solver.film_gap", self.film_gap, gt=0, le=1)
        check_number("solver.min_edge", self.min_edge, gt=0, le=0.5)
        check_number("solver.grading", self.grading, gt=0.02, le=10)
        check_int("solver.max_nodes", self.max_nodes, ge=100, le=50000)

    @property
    def bounds(self) -> Bounds:
        return Bounds(self.min_angle_deg, self.min_valence, self.max_valence)

    def design_gap(self, terms) -> float:
        """The gap the starting mesh is built for."""
        if self.film_gap is not None:
            return float(self.film_gap)
        gap = terms.rest_gap()
        return DEFAULT_FILM_GAP if gap is None else float(gap)

    def sizing(self, terms, max_edge: float, gap: float | None = None) -> FilmSizing:
        """The target for a film at ``gap`` (default: the design gap)."""
        g = self.design_gap(terms) if gap is None else gap
        return FilmSizing(g, terms.film_layer, max_edge,
                          min(self.min_edge, max_edge), self.grading, self.film_radius)


#: A 3D run with a wall and electrostatics refines by default when its film needs edges
#: this many times finer than the uniform mesh's (:func:`refines_by_default`).
DEFAULT_REFINE_RATIO = 5.0


def refines_scene(scene) -> bool:
    """Whether a 3D run of ``scene`` given no level starts from a graded mesh: the
    scene's ``[solver.3d] refine`` if it sets one, else :func:`refines_by_default` with
    the refinement options of that table (the registry's test of the 3D model's own
    default, :func:`vesiclekit.solvers.choose_resolution`)."""
    from vesiclekit.solvers import SOLVERS
    table = dict((getattr(scene, "solver", None) or {}).get("3d", {}))
    if table.get("refine") is not None:
        return bool(table["refine"])
    known = ("film_gap", "min_edge", "grading", "max_nodes", "film_radius")
    try:
        refinement = Refinement(**{k: table[k] for k in known if k in table})
    except (ParameterError, TypeError):
        return False   # the model itself names the bad option
    return refines_by_default(scene.terms(), refinement, SOLVERS["3d"].default_resolution)


def refines_by_default(terms, refinement: Refinement, level: int) -> bool:
    """Whether a 3D run with no explicit level starts from a graded mesh: with a wall and
    a force that acts in a layer at it (:attr:`vesiclekit.scene.Terms.film_layer`), when
    the design film edge (:meth:`Refinement.sizing`) is more than ``DEFAULT_REFINE_RATIO``
    times finer than the mean edge of the icosphere of ``level``: the uniform mesh then
    puts too few nodes in the film to place the equilibrium gap (the report's adaptive-3D
    section compares both meshes with the axisymmetric gap).  Without such a layer (the
    film drains without end and no gap is predicted) the uniform mesh is kept; so is it
    when the graded mesh would need more than ``refinement.max_nodes`` nodes.
    """
    from vesiclekit.tri.mesh import icosphere
    if not terms.wall or terms.film_layer is None:
        return False
    coarse = float(icosphere(level).edge_lengths().mean())
    sizing = refinement.sizing(terms, coarse)
    # a film too thin for max_nodes keeps the uniform mesh (asked for, it is an error)
    return (coarse > DEFAULT_REFINE_RATIO * sizing.film_edge
            and sizing.nodes_estimate() <= refinement.max_nodes)


def refined_initial_mesh(scene, level: int, refinement: Refinement, terms):
    """The graded starting mesh of a 3D run: the icosphere of ``level`` sets the coarse
    edge, the film target (:meth:`Refinement.sizing`) the fine one, under the vesicle.

    Raises
    ------
    ParameterError
        The graded mesh would have more than ``refinement.max_nodes`` nodes.
    """
    from vesiclekit.tri.mesh import icosphere
    coarse = float(icosphere(level).edge_lengths().mean())
    sizing = refinement.sizing(terms, coarse)
    surface = scene_surface(scene)
    # the film sits under the lowest point of the starting surface; its estimate first
    est = sizing.nodes_estimate()
    if est > START_MARGIN * refinement.max_nodes:
        raise ParameterError(
            f"solver.min_edge = {refinement.min_edge:g} R0 (film edge {sizing.film_edge:.3g} R0) "
            f"would need about {est:.0f} nodes, more than solver.max_nodes = "
            f"{refinement.max_nodes}: raise min_edge or max_nodes")
    mesh = graded_mesh(surface, sizing, level, refinement.bounds)
    if mesh.n_vertices > refinement.max_nodes:
        raise ParameterError(
            f"the graded mesh has {mesh.n_vertices} nodes, more than solver.max_nodes = "
            f"{refinement.max_nodes}: raise solver.min_edge ({refinement.min_edge:g}) or "
            "solver.max_nodes")
    return mesh, sizing


#: The nodes are moved toward the film's target when more than 2 % of the edges are off
#: it by more than this factor (the graded starting mesh has 98 % within 1.25).
FOLLOW_FACTOR = 1.4
#: ... and look at most once in this many steps.
FOLLOW_EVERY = 10
#: A refined run remeshes when more than 2 % of the edges are off their target
#: (:class:`ShapeSizing`) by more than this factor ...
REMESH_FACTOR = 1.5
REMESH_SHARE = 0.02
#: A remesh is not tried when the target's node estimate exceeds ``max_nodes`` by more
#: than this factor (the estimate is rough), nor a graded start by ``START_MARGIN``
REMESH_MARGIN = 1.2
START_MARGIN = 1.3
#: Rounds of split, collapse, flip and relaxation of a remesh during a run (it starts
#: from a mesh close to the target: fewer than the starting mesh's 12)
REMESH_ITERATIONS = 8


class GradedMesh:
    r"""The graded-mesh policy a refined 3D model owns: what the mesh is graded for and the
    state of the between-steps look.

    Parameters
    ----------
    refinement : Refinement
    sizing : FilmSizing
        The starting mesh's target (its ``max_edge`` and design ``gap`` bound the later
        ones).
    terms : vesiclekit.physics.terms.ForceTerms
        The scene's forces (their film layers set the targets).

    Attributes
    ----------
    calls : int
        Between-steps calls so far: the mesh is looked at once in ``FOLLOW_EVERY``.
    moves : int
        Layout changes so far (nodes moved by :meth:`follow_film`, a remesh adopted by
        the model: :meth:`moved`); a frozen Jacobian formed before one is stale
        (:class:`RemeshAwareJacobian`).
    moved_state : array or None
        The state of the last layout change.
    """

    def __init__(self, refinement: Refinement, sizing: FilmSizing, terms):
        self.refinement = refinement
        self.sizing = sizing
        self.terms = terms
        self.calls = 0
        self.moves = 0
        self.moved_state = None

    def due(self) -> bool:
        """Count a between-steps call; True once in ``FOLLOW_EVERY`` (the look costs a
        geometry, and a film that widens faster than a fixed node count can follow would
        otherwise be chased at every step, each chase forcing a new evaluation)."""
        self.calls += 1
        return self.calls % FOLLOW_EVERY == 0

    def moved(self, state) -> None:
        """Record a layout change to ``state`` (flattened node positions)."""
        self.moves += 1
        self.moved_state = state

    def follow_film(self, y, faces, geometry):
        r"""Between steps at fixed connectivity: the state with its nodes moved along the
        membrane toward the target of the current film
        (:func:`~vesiclekit.tri.remesher.relax_nodes`), or ``y`` itself when the mesh
        still follows it or the look is not due.

        The film is the current gap, no wider than the one the starting mesh was built
        for (far from the wall the refined patch stays under the vesicle, where the film
        will form).  The node count and the connectivity stay; the volume the move
        changes is restored by the model's ``correct``, which the run loop calls next.
        ``geometry``: ``y -> surface geometry`` on ``faces``.
        """
        x = np.asarray(y, dtype=float).reshape(-1, 3)
        gap = float(x[:, 2].min())
        if not self.due():
            return y
        sizing = self.refinement.sizing(self.terms, self.sizing.max_edge,
                                        gap=min(max(gap, 0.0), self.sizing.gap))
        r = edge_length_ratio(x, faces, sizing)
        r = r / math.exp(float(np.mean(np.log(r))))
        if np.quantile(np.abs(np.log(r)), 0.98) < math.log(FOLLOW_FACTOR):
            return y
        geom = geometry(y)
        new = relax_nodes(x, faces, sizing, geom.normals, geom.H, self.refinement.bounds,
                          sweeps=2).ravel()
        self.moved(new)       # the frozen Jacobian was formed on the old layout
        return new

    def shape_sizing(self, geom) -> ShapeSizing:
        """The :class:`ShapeSizing` of the membrane of geometry ``geom``."""
        C = np.abs(geom.H) + np.sqrt(np.maximum(geom.H ** 2 - geom.K, 0.0))
        ref = self.refinement
        return ShapeSizing(geom.points, C, self.terms.film_layer, self.sizing.max_edge,
                           min(ref.min_edge, self.sizing.max_edge), ref.grading)

    def remesh_film(self, y, mesh, geometry):
        r"""Remesh the current membrane toward its film (:class:`ShapeSizing`), changing
        the node count: :func:`~vesiclekit.tri.remesher.adapt_mesh` on the smooth surface
        through the nodes (:class:`~vesiclekit.tri.surfaces.MeshSurface`).

        ``mesh``: the current :class:`~vesiclekit.tri.mesh.TriMesh` (its connectivity);
        ``geometry``: ``y -> surface geometry`` on it.  Returns ``(x, faces)``, or None
        when the mesh follows the target (fewer than ``REMESH_SHARE`` of the edges off
        it by more than ``REMESH_FACTOR``) or the new mesh would have more than
        ``max_nodes`` nodes.
        """
        ref = self.refinement
        x = np.asarray(y, dtype=float).reshape(-1, 3)
        g = geometry(y)
        sizing = self.shape_sizing(g)
        e = mesh.edges
        L = np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1)
        ratio = L / (0.5 * (sizing.h[e[:, 0]] + sizing.h[e[:, 1]]))
        if np.mean(np.abs(np.log(ratio)) > math.log(REMESH_FACTOR)) <= REMESH_SHARE:
            return None
        if sizing.nodes_estimate(g.weights) > REMESH_MARGIN * ref.max_nodes:
            return None
        surface = MeshSurface(x, g.normals, (mesh.vv_ptr, mesh.vv_idx))
        X, F, _ = adapt_mesh(x, mesh.faces, sizing, surface, ref.bounds,
                             iterations=REMESH_ITERATIONS)
        # (an unchanged count would hide the new layout from a retried step: TriModel)
        if len(X) > ref.max_nodes or len(X) == len(x) or manifold_problems(X, F):
            return None
        # the jet fits need valence 5 and two-rings of 14 neighbours (what the repair
        # could not mend)
        if mesh_statistics(X, F)["min_valence"] < ref.bounds.min_valence or \
                _Work(X, F, _Identity(), lambda p: np.ones(len(p)), Bounds()).sparse_nodes():
            return None
        return X, F


class RemeshAwareJacobian:
    r"""The frozen Jacobian of a refined model, formed again when the layout has changed
    (:meth:`GradedMesh.moved`).

    The stiff rates of the graded film depend on the node spacing (bending
    :math:`\sim h^{-3}`), so a Jacobian formed before the nodes moved is wrong exactly
    where the steps are stiffest: each move would be followed by rejected steps until
    the integrator formed a new one.  The stiff integrator only forms it after failures
    or every ``jac_max_age`` steps and does not see the move; this wrapper forms it at
    the moved state on its next use (between steps: the nodes move only there) and
    factors the shifted systems again.  A Rosenbrock-W method keeps its order for any
    matrix, so the switch costs nothing but one Jacobian.

    Parameters
    ----------
    J : the Jacobian formed now.
    graded : GradedMesh
        Whose ``moves`` and ``moved_state`` say when and where to form it again.
    form : callable
        ``state -> Jacobian`` (the model's ``jacobian`` at t = 0).
    """

    def __init__(self, J, graded: GradedMesh, form):
        self.J = J
        self.graded = graded
        self.form = form
        self.shape = J.shape
        self.count = graded.moves

    def current(self):
        """The Jacobian of the current layout (formed again after a move)."""
        count = self.graded.moves
        if count != self.count:
            new = self.form(self.graded.moved_state)
            self.J = new.J if isinstance(new, RemeshAwareJacobian) else new
            self.count = count
        return self.J

    def __matmul__(self, v):
        return self.current() @ v

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.current(), dtype=dtype)

    def shifted_solver(self, c: float):
        """``r -> (I - cJ)^{-1} r`` with the current Jacobian."""
        held = {"J": None, "solve": None}

        def solve(r):
            J = self.current()
            if held["J"] is not J:
                held["J"], held["solve"] = J, J.shifted_solver(c)
            return held["solve"](r)
        return solve
