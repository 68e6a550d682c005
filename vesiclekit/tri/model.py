r"""The 3D vesicle model: a triangulated membrane driven by the wall-bounded Stokes solver.

State: the flattened vertex positions ``y = x.ravel()`` (N x 3).  Each evaluation

1. builds the geometry of the current mesh (:func:`vesiclekit.tri.geometry.surface_geometry`),
2. computes the membrane traction of the scene's terms
   (:func:`vesiclekit.physics.tractions.membrane_traction`, uniform Evans-Rawicz
   tension recomputed from the current area), divided by ``g0`` (unit-g0 form),
3. solves for the velocity with :class:`vesiclekit.tri.solver.TriStokes` (for an
   incompressible membrane together with its tension field,
   :mod:`vesiclekit.tri.incompressible`),
4. moves the nodes with :math:`\dot x_i = (u_i\cdot n_i - \bar u_n)\, n_i + V_i`,
   where :math:`\bar u_n = \sum_j (u_j\cdot n_j) w_j / A` removes the discrete
   volume flux (the continuum flux is zero) and :math:`V` is Zinchenko's passive
   tangential stabilisation (:mod:`vesiclekit.tri.stabilize`).

The evaluation, the mean-free normal velocity, ``correct`` (it restores the initial
volume by a uniform normal shift :math:`\delta = (V_0 - V)/A` when it drifts by more
than 1e-7), the contact test and the diagnostics are
:class:`vesiclekit.dynamics.base.MembraneModel`'s; this module adds the mesh, the
tangential stabilisation, the checks of a resolved mesh, the mesh quality (recorded as
the diagnostics ``min_angle_deg`` and ``edge_ratio``) and the step limits of the stiff
3D membrane.  The scene is
honoured exactly: no wall -> free-space kernels only (Blake's are never
compiled), no charge -> no electrostatics, :math:`\lambda = 1` -> no double
layer.
"""
from __future__ import annotations

import math
import warnings

import numpy as np

from vesiclekit.dynamics.base import MembraneModel
from vesiclekit.errors import ContactError, ResolutionLimit, StepFailure  # noqa: F401
from vesiclekit.errors import ParameterError, check_bool, check_choice, check_int, check_number
from vesiclekit.solvers import SOLVERS
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import TriMesh
from vesiclekit.tri.solver import TriStokes, centroid_velocity
from vesiclekit.tri.stabilize import PassiveStabilizer
from vesiclekit.tri.start import _bottom_curvature, initial_mesh, resolvable_gap
from vesiclekit.tri.state_checks import (  # noqa: F401  (the model's limits, named here too)
    LYSIS_STRAIN, MAX_AREA_JUMP, MAX_EDGE_RATIO_FACTOR, MAX_ENERGY_RISE, MAX_VOLUME_JUMP,
    MIN_ANGLE_FRACTION, StateChecks)
from vesiclekit.tri.traction_corrections import CORRECTIONS

#: icosphere level when neither the caller nor the scene gives a resolution (the registry's)
DEFAULT_RESOLUTION = SOLVERS["3d"].default_resolution
#: Coarsest icosphere level (the registry's): level 1 (42 nodes) has too few 2-ring
#: neighbours for the quartic jet fit of n, H, K to resolve anything but a sphere.
MIN_RESOLUTION = SOLVERS["3d"].min_resolution
#: Seed of the power iteration's first vector (:meth:`TriModel.stiffest_rate`): any
#: vector with a part along the stiffest mode converges; a fixed one makes the rate, and
#: the step limits taken from it, a function of the state alone.
POWER_SEED = 12345


#: What :meth:`TriModel.adopt_mesh` changes, and a retried step puts back.
_LAYOUT = ("mesh0", "_mesh_history", "area0", "volume0", "stabilizer", "_cache",
           "_stiff_vector", "_colour_cache", "_mobility_fix",
           "min_angle", "max_edge_ratio", "_accepted_area", "_lowest_energy", "layout_version")


def _tension_part(state: dict) -> dict:
    """The ``tension_`` entries of a resume state, without the prefix: the incompressible
    membrane's own (:meth:`TriModel.resume_state`)."""
    return {k[len("tension_"):]: v for k, v in state.items() if k.startswith("tension_")}


class TriModel(StateChecks, MembraneModel):
    """The model protocol of ``vesiclekit.dynamics`` for a triangulated vesicle.

    Parameters
    ----------
    scene : vesiclekit.scene.Scene
    resolution : int or None
        Icosphere level (3: 642 nodes, the paper's mesh); None -> 3.
    geometry_method : str
        Passed to :func:`surface_geometry`.  Default "jet-cotan": jet-fitted n, H, K
        with the cotangent Laplacian of H.  The converging "jet" Lap_s H stencil is
        indefinite (some of its eigenvalues are positive, also after symmetrising with
        the vertex areas), so the linearised jet bending flow has growing mesh modes;
        the cotangent Laplacian is symmetric negative semi-definite with respect to the
        mixed areas, and jet-cotan's linearised flow only decays.  It is also closer to
        the axisymmetric equilibrium gap than the paper's "meyer"
        (book/three-d-solver.md and the report's 3D sections give the figures).
    stabilize : bool
        Add Zinchenko's passive tangential velocities.
    near_wall, reach, alpha, m_max, tol
        Options of :class:`~vesiclekit.tri.solver.TriStokes` (its defaults): the
        upsampled image quadrature near the wall and the GMRES tolerance.

    corrections : sequence of {"gravity", "net_force", "film"}
        Quadrature corrections of the traction on the flat-triangle mesh
        (:mod:`vesiclekit.tri.traction_corrections`): gravity weighted by the curved cell
        areas, the spurious net force of the discrete bending and tension removed, the
        film pressures averaged over each node's curved patch.  Default: all three (the
        equilibrium gap then converges steadily with the level); empty reproduces the
        paper's vertex rule (the ``authors-code`` scene sets that).
    refine : bool or None
        Start from a mesh graded toward the film under the vesicle
        (:mod:`vesiclekit.tri.graded`); ``resolution`` then sets the coarse edge.  None:
        refined when no ``resolution`` is given and the film needs edges far finer than
        the uniform mesh's (:func:`vesiclekit.tri.graded.refines_by_default`); an
        explicit level keeps the paper's uniform icosphere (book/adaptive-3d.md).
    film_gap, min_edge, grading, max_nodes, relax_mesh, min_angle_deg, film_radius :
        The refinement's options (:class:`vesiclekit.tri.graded.Refinement`).
    remesh_nodes : bool
        Refined: remesh between steps toward the film of the current shape, with a
        changing node count (:meth:`vesiclekit.tri.graded.GradedMesh.remesh_film`); False keeps the
        starting mesh's connectivity and only moves its nodes.

    Every option can be set from a scene's ``[solver.3d]`` table.
    """

    label = "3D"
    dim = 3
    height_axis = 2
    preferred_integrator = "ros34s"   # stiff: vesiclekit.dynamics.rosenbrock_frozen
    #: the vertex rule conserves the volume less exactly than the spectral meridian
    volume_rtol = 1e-7
    max_volume_drift = MAX_VOLUME_JUMP
    #: solves the tension field of ``[tension] model = "incompressible"``
    #: (:mod:`vesiclekit.tri.incompressible`)
    local_tension = True

    def __init__(self, scene, resolution: int | None = None, *, geometry_method: str = "jet-cotan",
                 stabilize: bool = True, near_wall: bool = True, reach: float = 3.0,
                 alpha: float = 4.0, m_max: int = 24, tol: float = 1e-9,
                 corrections=CORRECTIONS, refine: bool | None = None, film_gap: float | None = None,
                 min_edge: float = 2e-3, grading: float = 0.25, max_nodes: int = 5000,
                 relax_mesh: bool = True, min_angle_deg: float = 25.0,
                 film_radius: float | None = None, remesh_nodes: bool = True):
        super().__init__(scene)
        from vesiclekit.tri.graded import Refinement, refines_by_default
        refinement = Refinement(film_gap=film_gap, min_edge=min_edge, grading=grading,
                                max_nodes=max_nodes, relax=relax_mesh,
                                min_angle_deg=min_angle_deg, film_radius=film_radius,
                                remesh=check_bool("remesh_nodes", remesh_nodes))
        # graded toward the film by default with a wall where the uniform mesh is too
        # coarse for it, unless a level is asked for (book/adaptive-3d.md)
        if refine is None:
            refine = resolution is None and refines_by_default(self.terms, refinement,
                                                               DEFAULT_RESOLUTION)
        refine = check_bool("refine", refine)
        if isinstance(corrections, str):
            corrections = (corrections,)
        if not isinstance(corrections, (list, tuple)):
            raise ParameterError(f"corrections = {corrections!r} is not a list: give some of "
                                 f"{list(CORRECTIONS)} (or none)")
        self.corrections = tuple(check_choice("corrections", c, CORRECTIONS)
                                 for c in corrections)
        # -- mesh refinement under the vesicle (vesiclekit.tri.graded)
        self.refinement = refinement if refine else None
        self.graded = None      # the graded-mesh policy, when refined
        self.resolution = DEFAULT_RESOLUTION if resolution is None else \
            check_int("resolution", resolution, le=5)
        if self.resolution < MIN_RESOLUTION:
            raise ParameterError(
                f"resolution = {self.resolution} is out of range for the 3D solver: must be "
                f">= {MIN_RESOLUTION} (icosphere levels 0-1, 12 and 42 nodes, are too coarse "
                "for the 2-ring jet fit of the curvatures; level 3, 642 nodes, is the paper's)")
        from vesiclekit.tri.geometry import METHODS
        self.geometry_method = check_choice("geometry_method", geometry_method, METHODS)
        self.solver = TriStokes(wall=self.terms.wall,
                                viscosity_ratio=self.terms.viscosity_ratio,
                                near_wall=check_bool("near_wall", near_wall),
                                reach=check_number("reach", reach, gt=0, le=100),
                                alpha=check_number("alpha", alpha, gt=0, le=100),
                                m_max=check_int("m_max", m_max, ge=1, le=256),
                                tol=check_number("tol", tol, gt=0, lt=1))
        self.mesh0 = initial_mesh(scene, self.resolution)
        if self.refinement is not None:   # graded under the vesicle (vesiclekit.tri.graded)
            from vesiclekit.tri.graded import GradedMesh, refined_initial_mesh
            self.mesh0, sizing = refined_initial_mesh(scene, self.resolution,
                                                      self.refinement, self.terms)
            self.graded = GradedMesh(self.refinement, sizing, self.terms)
        if self.terms.wall and self.mesh0.vertices[:, 2].min() <= 0:
            raise ParameterError(f"start.height = {scene.start_height:g}: the starting mesh "
                                 "crosses the wall")
        if self.terms.wall:
            gap, g_min = float(self.mesh0.vertices[:, 2].min()), resolvable_gap(self.mesh0)
            if gap < g_min:
                raise ParameterError(
                    f"start.height = {scene.start_height:g} is out of range for the 3D solver "
                    f"at resolution {self.resolution}: the starting gap {gap:.3g} R0 is below "
                    f"the {g_min:.2g} R0 this mesh resolves (the lubrication film under the "
                    "lowest node must span about 0.3 of an edge); start higher or use a "
                    "finer resolution (each level divides the smallest gap by 4)")
        if self.refinement is None:
            self._warn_unresolved_film(scene)
        self._mobility_fix = None
        self._image_width2 = None
        self._no_glide = False
        if self.refinement is not None:   # the self term of the graded mesh's mobility
            self._mobility_fix = self._graded_mobility_fix()
            if self.terms.wall:   # image part subtracted smoothly, in the kernels
                self._image_width2 = self.graded.sizing.film_edge ** 2
            from vesiclekit.tri.glide import symmetric_about_vertical
            self._no_glide = symmetric_about_vertical(scene)   # glide.glide_free
        self.set_reference(self.mesh0.vertices.ravel())
        self.stabilizer = PassiveStabilizer(self.mesh0.edges) if stabilize else None
        self._stiff_vector = None   # warm start of the power iteration (stiffest_rate)
        q0 = self.quality(self.mesh0.vertices.ravel())
        self.min_angle = MIN_ANGLE_FRACTION * q0["min_angle_deg"]
        self.max_edge_ratio = MAX_EDGE_RATIO_FACTOR * q0["edge_ratio"]
        self._accepted_area = None    # area of the last state that passed check()
        self._lowest_energy = None    # lowest energy of the states that passed check()
        # the start's own bottom curvature bounds that of later states in resolvable_gap:
        # a transient nipple under the lowest node is what that check must not react to
        self._bottom_curvature = max(1.0, _bottom_curvature(self.mesh0))
        self.layout_version = 0       # the layout-version counter: meshes adopted (adopt_mesh)
        self.tension_field = None     # an incompressible membrane's (tri.incompressible)
        if getattr(self.terms.tension, "local", False):
            from vesiclekit.tri.incompressible import TensionField
            self.tension_field = TensionField(self.mobile_velocity)

    def _warn_unresolved_film(self, scene) -> None:
        """A UserWarning when the uniform icosphere is coarser than the scene's film needs
        (:func:`vesiclekit.tri.sizing.minimum_resolution`), as the axisymmetric model
        warns below its node count: the equilibrium gap would be set by the mesh."""
        from vesiclekit.tri.sizing import contact_patch_radius, minimum_resolution
        need = minimum_resolution(scene)
        if self.resolution >= need:
            return
        a = contact_patch_radius(self.terms)
        what = (f"the patch of radius ~{a:.2g} R0 that the weight flattens on the wall"
                if a > 0 else "the film under the vesicle")
        hi = SOLVERS["3d"].resolution_range[1]
        fix = (f"use resolution >= {need}" if need <= hi else
               f"no uniform level up to {hi} does") + \
            " or give no resolution (a mesh graded toward the film)"
        warnings.warn(f"resolution = {self.resolution} (uniform icosphere) cannot resolve "
                      f"{what} with a film layer of {self.terms.film_layer:.2g} R0: {fix}; "
                      "the equilibrium gap and the dynamics near the wall may be wrong",
                      UserWarning, stacklevel=3)

    def _graded_mobility_fix(self):
        from vesiclekit.tri.mobility_fix import mobility_correction
        g = self.geometry(self.mesh0.vertices.ravel())
        return mobility_correction(g.points, g.normals, g.weights,
                                   (self.mesh0.vv_ptr, self.mesh0.vv_idx))

    def adopt_mesh(self, mesh, previous=None) -> None:
        """Continue the run on ``mesh`` (a remesh with a new node count and connectivity).

        ``previous``: the state ``y`` of the old mesh that ``mesh`` remeshes.  Both are
        meshes of one smooth surface, whose flat-facet area and volume differ by the
        discretisation (up to 1.5e-3 when a level-3 mesh is refined on half the vesicle):
        the references :math:`A_0` and :math:`V_0` are scaled by the ratios of the new
        mesh's measures to the old one's, so that the area strain, hence the tension, and
        the volume error go on as they were (the run loop's ``correct`` then restores the
        volume).  What depends on the layout is
        made again: the connectivity, the tangential stabilisation, the graded mobility's
        self-term fix, the caches.  The quality bounds of :meth:`check_state` widen to
        those of the new mesh if it is more graded than the starting one, and the energy
        and area-jump monitors restart on the new discretisation (its bending energy
        differs from the old one's by the discretisation error)."""
        self._before_remesh = {k: getattr(self, k, None) for k in _LAYOUT}
        if previous is not None:
            old = self.geometry(previous)
            new = surface_geometry(mesh, self.geometry_method)
            self.area0 *= float(new.area) / float(old.area)
            self.volume0 *= float(new.volume) / float(old.volume)
        history = getattr(self, "_mesh_history", None) or [self.mesh0.faces]
        self._mesh_history = history + [np.asarray(mesh.faces)]
        self.mesh0 = mesh
        if previous is not None:   # the new mesh's geometry, kept for the state it starts at
            self._last_geometry = (mesh, np.array(mesh.vertices, dtype=float).ravel(), new)
        if self.stabilizer is not None:
            self.stabilizer = PassiveStabilizer(mesh.edges)
        self._cache = None
        self._stiff_vector = None
        self._colour_cache = None
        if self._mobility_fix is not None:
            self._mobility_fix = self._graded_mobility_fix()
        q = mesh.quality()
        self.min_angle = min(self.min_angle, MIN_ANGLE_FRACTION * q["min_angle_deg"])
        self.max_edge_ratio = max(self.max_edge_ratio, MAX_EDGE_RATIO_FACTOR * q["edge_ratio"])
        self._accepted_area = None
        self._lowest_energy = None
        self.layout_version = (self.layout_version or 0) + 1
        if self.graded is not None:      # a frozen Jacobian is stale
            self.graded.moved(mesh.vertices.ravel().copy())

    def _sync_mesh(self, y) -> None:
        """Back to the mesh before the last remesh when the run loop retries a step from
        the state before it (the remeshed state failed its check)."""
        before = getattr(self, "_before_remesh", None)
        n = np.asarray(y).size // 3
        if before is not None and n != self.mesh0.n_vertices and \
                n == before["mesh0"].n_vertices:
            for k, v in before.items():
                setattr(self, k, v)
            self._before_remesh = None

    def restore_saved(self, saved: dict, y) -> None:
        """On resuming a run: continue on the mesh the checkpoint's state ``y`` belongs to
        (the ``faces`` of :meth:`extra_saved`, when they are not the starting mesh's)."""
        faces = saved.get("faces")
        if faces is None:
            return
        faces = np.asarray(faces, dtype=np.int64)
        y = np.asarray(y, dtype=float).reshape(-1, 3)
        if faces.shape == self.mesh0.faces.shape and np.array_equal(faces, self.mesh0.faces):
            return
        if faces.size == 0 or faces.max() >= len(y):
            raise ParameterError("the checkpoint's mesh faces do not fit its state: it was "
                                 "not written by this model")
        self.adopt_mesh(TriMesh(y, faces))
        self._before_remesh = None
        if "mesh_references" in saved:   # A0, V0 as the remeshes scaled them
            self.area0, self.volume0 = (float(v) for v in saved["mesh_references"])
        if "mesh_faces" in saved and "mesh_offsets" in saved:
            f, o = np.asarray(saved["mesh_faces"]), np.asarray(saved["mesh_offsets"])
            self._mesh_history = [f[o[k]:o[k + 1]] for k in range(len(o) - 1)]
            self.layout_version = len(self._mesh_history) - 1

    def resume_state(self) -> dict:
        """What the model carries from one evaluation to the next, for a checkpoint: the
        warm start of the tangential stabilisation's solve (its solution is only within
        its CG tolerance of the exact one, so it depends on where the solve started),
        the power iteration's vector (:meth:`stiffest_rate`), the monitors of
        :meth:`check_state` (the accepted area, the lowest energy), and an incompressible
        membrane's warm starts (``tension_``, :meth:`TensionField.resume_state`)."""
        tau = None if self.stabilizer is None else self.stabilizer._tau
        out = {"stabilizer_tau": tau, "stiff_vector": self._stiff_vector,
               "accepted_area": self._accepted_area, "lowest_energy": self._lowest_energy}
        if self.tension_field is not None:   # its warm starts (tri.incompressible)
            out.update({f"tension_{k}": v for k, v in self.tension_field.resume_state().items()})
        return out

    def restore_jacobian_start(self, state: dict) -> None:
        """Before the integrator forms its Jacobian again on resuming: the tension field's
        warm start it was formed from (:meth:`TensionField.restore_jacobian_start`)."""
        if self.tension_field is not None:
            self.tension_field.restore_jacobian_start(
                _tension_part(state))

    def restore_resume_state(self, state: dict) -> None:
        """Take back a :meth:`resume_state` (on resuming, after :meth:`restore_saved`);
        arrays that do not fit the current mesh are left out."""
        n = 3 * self.mesh0.n_vertices
        tau = state.get("stabilizer_tau")
        if self.stabilizer is not None and tau is not None and np.size(tau) == 2 * n // 3:
            self.stabilizer._tau = np.array(tau, dtype=float).ravel()
        v = state.get("stiff_vector")
        if v is not None and np.size(v) == n:
            self._stiff_vector = np.array(v, dtype=float).ravel()
        for key in ("accepted_area", "lowest_energy"):
            if state.get(key) is not None:
                setattr(self, f"_{key}", float(state[key]))
        if self.tension_field is not None:
            self.tension_field.restore_resume_state(
                _tension_part(state))

    # ------------------------------------------------------------------ pieces
    def film_floor(self, mesh) -> float:
        """The smallest gap (R0) the mesh resolves (:func:`resolvable_gap`, bounded by the
        start's bottom curvature), below which :meth:`check_state` stops the run."""
        return resolvable_gap(mesh, self._bottom_curvature)

    def geometry(self, y):
        """Surface geometry of the state ``y`` (the last one is kept: the volume
        correction, the checks and the next step's evaluation ask for the same state)."""
        return self._of_last_state("_last_geometry", y, lambda mesh: surface_geometry(
            mesh, self.geometry_method))

    def traction(self, g):
        """The forces' traction, with the quadrature corrections the model was asked for
        (:func:`vesiclekit.tri.traction_corrections.corrected_traction`)."""
        if not self.corrections:
            return super().traction(g)
        import vesiclekit.dynamics.base as model_base   # the base's own traction function
        from vesiclekit.tri.traction_corrections import corrected_traction
        return corrected_traction(model_base.membrane_traction(g, self.terms, self.area0,
                                                               parts=True),
                                  g, self.terms, self.corrections)

    def diagnostics(self, t, y) -> dict:
        r"""The base's diagnostics, with ``force_balance`` over the weight gravity exerts:
        with the ``gravity`` correction the weight is :math:`\sum_i w'_i (z_i - z_c)
        n_{z,i}` with the curved cell areas :math:`w'_i`
        (:func:`vesiclekit.tri.traction_corrections.weight_consistent_gravity`), so that
        a vesicle held up by nothing still reads -1 (with the flat weights it would read
        -1 less the area deficit, -0.5 % at level 3)."""
        out = super().diagnostics(t, y)
        if "gravity" in self.corrections and "force_balance" in out:
            from vesiclekit.tri.traction_corrections import weight_consistent_gravity
            g = self.evaluate(y).geometry
            dz = (g.height - float(np.dot(g.centroid, g.up))) * g.normal_z
            flat = g.integrate(dz)
            curved = g.integrate(weight_consistent_gravity(dz, g))
            out["force_balance"] = float(out["force_balance"] * flat / curved)
        return out

    def fluid_velocity(self, g, traction):
        """The membrane velocity: :meth:`mobile_velocity`, or for an incompressible membrane
        the velocity constrained by its tension field (:mod:`vesiclekit.tri.incompressible`)."""
        if self.tension_field is not None:
            return self.tension_field.velocity(g, traction)
        return self.mobile_velocity(g, traction)

    def mobile_velocity(self, g, traction):
        """The Stokes velocity, with the graded mesh's self-term correction
        (:func:`vesiclekit.tri.mobility_fix.corrected_normal_velocity`) when refined."""
        u = self.solver.velocity(g, traction)
        if self._mobility_fix is not None:
            from vesiclekit.tri.mobility_fix import corrected_normal_velocity
            u = u + corrected_normal_velocity(*self._mobility_fix,
                                              traction.normal)[:, None] * g.normals
        if self._no_glide:
            from vesiclekit.tri.glide import glide_free
            u = glide_free(g, u)
        return u

    @property
    def _image_width2(self):
        """Squared width of the smooth image subtraction, None for the nearest node: the
        solver's ``image_width2``, which the velocity and the Jacobian's matrix use."""
        return self.solver.image_width2

    @_image_width2.setter
    def _image_width2(self, value):
        self.solver.image_width2 = None if value is None else float(value)

    def node_velocity(self, g, un):
        """``un n`` plus Zinchenko's passive tangential velocities."""
        dx = un[:, None] * g.normals
        if self.stabilizer is not None:
            dx = dx + self.stabilizer.tangential_velocity(g.points, g.normals, un)
        return dx

    def centroid_velocity(self, ev) -> float:
        # from the node motion (volume flux removed), not the raw fluid velocity: the
        # discrete flux would show up as a spurious centroid drift of ~1e-4 at equilibrium
        return float(centroid_velocity(ev.geometry, ev.dydt.reshape(-1, 3))[2])

    def extra_diagnostics(self, y, ev) -> dict:
        r"""The mesh quality: ``min_angle_deg`` and ``edge_ratio`` (:meth:`quality`); for an
        incompressible membrane the range of its tension field, ``tension_min``,
        ``tension_max`` (:math:`\kappa_b/R_0^2`)."""
        out = self.quality(y)
        if self.tension_field is not None:
            out.update(self._tension_range(ev))
        return out

    def _tension_range(self, ev) -> dict:
        field = self.tension_field.tension(ev.geometry, ev.traction.sigma, self.g0)
        if field is None:   # the last solve was another state's: solve this one again
            self.tension_field.solve(ev.geometry, ev.traction)
            field = self.tension_field.tension(ev.geometry, ev.traction.sigma, self.g0)
        return {"tension_min": float(field.min()), "tension_max": float(field.max())}

    def min_spacing(self, y) -> float:
        """Shortest edge of the mesh."""
        self._sync_mesh(y)
        return float(self.mesh0.with_vertices(np.asarray(y).reshape(-1, 3)).edge_lengths().min())

    def node_speed(self, f) -> np.ndarray:
        """Physical node speeds ``|u.n|`` for the equilibrium test: the tangential
        stabilisation velocities only redistribute nodes and never stop exactly."""
        c = self._cache
        f = np.asarray(f, dtype=float).ravel()
        if c is not None and c.dydt.shape == f.shape and np.array_equal(c.dydt, f):
            return np.abs(c.un - c.un_mean)
        return np.linalg.norm(f.reshape(-1, 3), axis=1)

    def remesh(self, y):
        """With refinement, between steps: remeshed toward the film of the current shape
        (:meth:`vesiclekit.tri.graded.GradedMesh.remesh_film`, a new node count), or with
        ``remesh_nodes = False`` the nodes moved along the surface toward the film's
        target (:meth:`~vesiclekit.tri.graded.GradedMesh.follow_film`, connectivity
        kept); the policy looks once in ``FOLLOW_EVERY`` calls."""
        if self.graded is None or not self.refinement.relax:
            return y
        if not self.refinement.remesh:
            return self.graded.follow_film(y, self.mesh0.faces, self.geometry)
        if not self.graded.due():
            return y
        new = self.graded.remesh_film(y, self.mesh0, self.geometry)
        if new is None:
            return y
        self.adopt_mesh(TriMesh(*new), previous=y)
        return self.mesh0.vertices.ravel().copy()

    def extra_saved(self) -> dict:
        """The ``faces`` of the current mesh, the references :math:`A_0, V_0` on it
        (``mesh_references``, :meth:`adopt_mesh`), and the faces of every mesh of the run
        in order (``mesh_faces``, mesh ``v`` being rows ``mesh_offsets[v]:mesh_offsets[v+1]``):
        a remesh changes them during a run, and each saved shape belongs to the first
        mesh, from the one before, with its node count
        (:func:`vesiclekit.tri.export.shape_faces`)."""
        history = getattr(self, "_mesh_history", None) or [self.mesh0.faces]
        offsets = np.cumsum([0] + [len(f) for f in history])
        return {"faces": np.asarray(self.mesh0.faces),
                "mesh_faces": np.concatenate(history).astype(np.int64),
                "mesh_offsets": offsets.astype(np.int64),
                "mesh_references": np.array([self.area0, self.volume0])}

    def stiffest_rate(self, y, *, rtol: float = 1e-3, max_iter: int = 50) -> float:
        r"""Largest decay rate :math:`|\lambda_{max}|` (1/t0) of the linearised normal motion.

        Power iteration on the Jacobian-vector product of the normal node velocity,
        :math:`J v \approx (\mathbf F_n(\mathbf y + \epsilon v) - \mathbf F_n(\mathbf y))/\epsilon`
        with :math:`|v| = 1`, :math:`\epsilon = 10^{-6}`, until :math:`|Jv|` changes by
        less than ``rtol`` (50 rhs the first time, ~4 when warm started from the previous
        call's vector).
        :math:`\mathbf F_n` is the rhs without the tangential stabilisation, which only
        slides nodes along the surface (and whose CG tolerance would be noise at this
        :math:`\epsilon`).  The dominant eigenvalue of a settling vesicle is real and
        negative (the mesh-scale bending mode).
        """
        y = np.asarray(y, dtype=float).ravel()
        stab, self.stabilizer = self.stabilizer, None
        # the cache may hold this very state with the stabilisation velocities (the run
        # loop asks for the diagnostics first): F_n(y) must be recomputed without them
        self._cache = None
        try:
            f0 = self.evaluate(y).dydt
            v = self._stiff_vector
            if v is None or v.shape != y.shape:
                v = np.random.default_rng(POWER_SEED).standard_normal(y.size)
            v = v / np.linalg.norm(v)
            eps = 1e-6
            lam = 0.0
            for it in range(max_iter):
                w = (self.evaluate(y + eps * v).dydt - f0) / eps
                lam_new = float(np.linalg.norm(w))
                if not math.isfinite(lam_new) or lam_new == 0.0:
                    raise StepFailure("stiffest_rate: the linearised rhs is not finite/zero")
                v = w / lam_new
                if it >= 2 and abs(lam_new - lam) <= rtol * lam_new:
                    lam = lam_new
                    break
                lam = lam_new
            self._stiff_vector = v
        finally:
            self.stabilizer = stab
            self._cache = None      # the cache holds unstabilised velocities
        return lam

    def dt_limit(self, y, safety: float = 0.8) -> float:
        r"""Largest step an explicit adaptive integrator may take: :math:`0.8 \cdot 2/|\lambda_{max}|`.

        Heun's method (rk21) multiplies a mode of rate :math:`\lambda` by
        :math:`R(z) = 1 + z + z^2/2`, :math:`z = \lambda\Delta t`, and :math:`R(-2) = 1`:
        left to itself the error controller settles at :math:`\Delta t = 2/|\lambda_{max}|`,
        where the stiffest (mesh-scale bending) mode keeps a constant amplitude ~ the
        tolerance and a constant, nonzero rate while the Heun update
        :math:`(k_1 + k_2)/2` cancels -- a spurious fixed point of the integrator on
        which the node speeds never fall.  At :math:`z = -1.6`, :math:`R = 0.68`: the mode decays in a few steps.
        ``vesiclekit.dynamics.simulate`` uses this as ``dt_max`` of explicit adaptive
        integrators, refreshed every 100 steps; it is conservative for rk32 and rk54,
        whose real-axis stability limits are z = -2.51 and -3.31.
        """
        return safety * 2.0 / self.stiffest_rate(y)

    # ------------------------------------------------------------------ stiff integrator
    def jacobian(self, t, y):
        r"""Frozen-mobility Jacobian of the normal motion,
        :math:`J = \mathcal N\, P S L_q\, \mathcal N^T`
        (:class:`vesiclekit.tri.implicit.NormalLinearisation`): the linearised bending,
        tension, gravity and electrostatic tractions times the single layer frozen at
        ``y``.  One N x N kernel matrix per call (a finite-difference Jacobian would
        cost one right-hand side per unknown); dense only when asked (``np.asarray``),
        its shifted systems are N x N."""
        from vesiclekit.tri.implicit import normal_linearisation
        if self.tension_field is not None:   # what a resumed run forms it from again
            self.tension_field.begin_jacobian()
        J = normal_linearisation(self, np.asarray(y, dtype=float).ravel())
        if self._mobility_fix is not None:   # graded mesh: vesiclekit.tri.mobility_fix
            from vesiclekit.tri.graded import RemeshAwareJacobian
            from vesiclekit.tri.implicit import traction_linearisation
            from vesiclekit.tri.mobility_fix import correct_jacobian
            geom = self.geometry(y)
            # the traction's response normal_linearisation formed at the same state
            response = getattr(J, "traction_response", None) or \
                traction_linearisation(self, np.asarray(y, dtype=float).ravel(), geom)
            J = correct_jacobian(J, geom, self._mobility_fix, response, self._no_glide)
            if self.refinement.relax:   # formed again when the nodes follow the film
                J = RemeshAwareJacobian(J, self.graded, lambda s: self.jacobian(0.0, s))
        return J

    def _colouring(self):
        """Node colouring for the coloured finite differences of the traction (fixed mesh
        connectivity: computed once)."""
        c = getattr(self, "_colour_cache", None)
        if c is None or c[0].size != self.mesh0.n_vertices:
            from vesiclekit.tri.implicit import dependency_colouring
            c = self._colour_cache = dependency_colouring(self.mesh0)
        return c
