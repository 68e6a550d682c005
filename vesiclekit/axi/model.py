r"""The axisymmetric vesicle as a model for the run loop (:mod:`vesiclekit.dynamics`).

State
    the meridian nodes :math:`(x_j, \sigma_j)`, :math:`j = 0..N-1`, flattened
    (row-major, shape ``(2N,)``), at the fixed parameter values
    :math:`t_j = j\pi/(N-1)` of :class:`~vesiclekit.axi.meridian.Meridian`.
Right-hand side
    tractions from the shared physics layer,
    :func:`~vesiclekit.physics.tractions.membrane_traction` (bending,
    Evans-Rawicz tension recomputed from the area strain at every call,
    gravity, electrostatics when the scene is charged), scaled by
    :math:`1/g_0`, then velocities from :class:`~vesiclekit.axi.solver.AxiStokes`.
    Nodes move with the normal velocity :math:`u_n` (minus its surface mean,
    so that :math:`dV/dt = 0` to quadrature accuracy) plus a tangential
    velocity that keeps the *relative* arclength distribution of the nodes
    fixed in time:

    .. math:: \partial_s v_t = -\kappa_s u_n + \Lambda,\qquad
              \Lambda = \frac1L\int_0^L \kappa_s u_n\,ds,\qquad v_t(0) = v_t(L) = 0,

    which follows from :math:`\partial_\tau s' = s'(\partial_s v_t + \kappa_s u_n)`
    and :math:`s'/L` = const.  It is integrated spectrally.
    A restoring field (:meth:`AxiModel._restoring_tangential`) damps grid-scale
    irregularity of the node spacing at a rate that follows the normal motion
    (:meth:`AxiModel.restoring_rate`, at least :math:`2|u_n|/\Delta s`): moving
    the nodes along their spectral normals feeds a node-to-node tangential
    sawtooth at about :math:`0.6|u_n|/\Delta s` on a shape of varying curvature.
Incompressible membrane (``tension.model = "incompressible"``)
    the tension is a field solved with the flow at each evaluation
    (:mod:`vesiclekit.axi.incompressible`: :meth:`AxiModel.fluid_velocity`); the
    nodes still move with the normal velocity plus the tangential fields above (the
    shape evolves by the normal velocity; the membrane's own tangential flow only
    slides material points past the nodes), and the Jacobian's frozen mobility is
    the constrained one.  A scene without it computes nothing of it.
Remeshing (``remesh``)
    between steps the nodes are redistributed
    (:meth:`~vesiclekit.axi.meridian.Meridian.redistribute`) when the wanted
    distribution has moved: equal arclength far from the wall, clustered at
    the point of smallest gap near it, resolving both the electrostatic layer
    and the lubrication film (:meth:`AxiModel.cluster_parameters`); a film
    thinner than those Gaussian zones resolve (below a gap of about 0.01 at 49
    nodes) gets a graded cluster on top (:meth:`AxiModel.film_cluster`), with
    the spacing growing geometrically away from a core a few times
    :math:`\sqrt{2g}/16` wide.  From a start at a gap of 1e-3 this resolves the
    transient in which the body lifts while lubrication holds the film, the
    film rim dimples slightly and the pole is then drawn down to a gap of
    1.8e-4 before the film opens (49, 65 and 97 nodes agree on that minimum to
    0.2%).  The new
    nodes come from a bracketed inversion of the cumulative node density,
    which converges for any density; a remesh that changes the area or the
    volume by more than ``remesh_tolerance`` (1e-4) is rejected, and one that
    resolves the curve much worse than the current nodes is not taken
    (:meth:`AxiModel.resolves_as_well`); a taken one has its area and volume put
    back to round-off by a small normal displacement
    (:func:`~vesiclekit.axi.redistribute.conserve_area_volume`).  The
    clustering is sized for the gap on a geometric ladder of ratio 1.1, with
    hysteresis (:meth:`AxiModel.clustering_gap`): a redistribution moves the
    curve minimum a little, and a clustering that followed the gap exactly
    would ask for another redistribution, and another.  Each redistribution
    counts in ``layout_version``, which tells the stepper to drop the Jacobian
    it reuses (the unknowns then stand for other points of the curve).
Volume (``correct``)
    the mean-free normal velocity conserves the volume to the quadrature
    error; ``correct`` then removes the remaining drift exactly by a uniform
    normal displacement :math:`\delta = (V_0 - V)/A` whenever
    :math:`|V - V_0|/V_0 > 10^{-12}`, so ``volume_error`` stays below 1e-10.
    A one-step drift above 1e-4 is rejected.
Checks (``check``)
    a state is trusted only if its interior nodes are off the axis and in
    order along the curve, the curve does not double back between nodes, its
    interpolation error (:attr:`~vesiclekit.axi.meridian.Meridian.resolution_error`)
    is below 1e-2 and below a quarter of the smallest node height near the
    wall, and the area strain is below 5% (lysis).  Otherwise
    :class:`~vesiclekit.errors.StepFailure`: the run loop retries
    with a smaller step and, if none helps, stops as failed with the reason.
    A contact is reported only where the nodes resolve it; a dip of the
    curve through the wall between nodes that stand clear of it is an
    unresolved film, not a contact.
Jacobian (``jacobian``)
    for the stiff integrator: the frozen-mobility approximation
    :math:`J \approx R\,\mathcal S\,\partial f/\partial y`, with the traction
    Jacobian by finite differences (cheap) and the single-layer matrix
    :math:`\mathcal S` and the normal/tangential map :math:`R` at the current
    shape.  It holds the stiff part (bending, tension, electrostatics) exactly;
    what it leaves out, the change of the kernels with the shape, is smooth but
    matters for the accuracy of a W-method along the rigid translation (the
    mobility depends on the distance to the wall): J is corrected exactly on the
    span of the translation and the two lowest normal modes by central
    differences of the rhs (6 rhs), which brings the error estimate of a W-step to
    that of the full central-difference Jacobian.  The restoring
    tangential field (:meth:`AxiModel._restoring_tangential`) goes through no Stokes
    solve and is differentiated on its own (its rate held at the state's): left
    out, its mode (rate ``tangential_rate`` at rest) is treated explicitly, and
    ROS34PW2's explicit limit, ``tangential_rate * dt = 2``, is where the step
    controller parks near equilibrium.
"""
from __future__ import annotations

import math
import warnings
from functools import lru_cache

import numpy as np

from ..dynamics.base import MembraneModel
from ..errors import ContactError, ParameterError, StepFailure, check_int
from ..physics.tractions import membrane_traction
from ..solvers import SOLVERS
from .clustering import MAX_RESOLUTION_ERROR, NodeClustering, minimum_resolution
from .incompressible import TensionField, tension_traction_matrix
from . import node_motion
from .meridian import Meridian, spectral_matrices
from .redistribute import VOLUME_MOVE_SHARE
from .solver import AxiStokes

#: meridian nodes when neither the caller nor the scene gives a resolution (the registry's)
DEFAULT_RESOLUTION = SOLVERS["axi"].default_resolution
#: fewest meridian nodes the model accepts at all
MIN_RESOLUTION = SOLVERS["axi"].min_resolution
#: the volume correction: at most this many uniform normal shifts, stopped once the
#: volume is within ``VOLUME_STOP`` of V0; a state left further than ``VOLUME_FAIL`` off
#: is refused, and so is a correction that moves the membrane by ``VOLUME_MOVE_SHARE`` of
#: its gap or more (:mod:`vesiclekit.axi.redistribute`)
VOLUME_PASSES = 3
VOLUME_STOP = 1e-14
VOLUME_FAIL = 1e-12
#: a meridian whose chord between two nodes is shorter than this share of the arc doubles
#: back between them: not resolved by its nodes
MIN_CHORD_RATIO = 0.5


@lru_cache(maxsize=16)
def _high_pass(n: int) -> np.ndarray:
    """The filter :math:`1 - e^{-(2k/n)^8}`, k = 0..n, of
    :meth:`AxiModel._restoring_tangential` (the same for every state of n + 1 nodes)."""
    k = np.arange(n + 1, dtype=float)
    return 1.0 - np.exp(-(2.0 * k / n) ** 8)


@lru_cache(maxsize=16)
def _even_rows(N: int):
    """Rows k >= 1 and row 0 of the cosine analysis matrix of N nodes, contiguous (for
    :func:`vesiclekit.axi.node_motion.node_velocity`)."""
    Ae = spectral_matrices(N)["Aeven"]
    return np.ascontiguousarray(Ae[1:]), np.ascontiguousarray(Ae[0])


class AxiModel(NodeClustering, MembraneModel):
    r"""A vesicle on the axis normal to the wall, for :mod:`vesiclekit.dynamics`.

    What both geometries share (the evaluation, the mean-free normal velocity, the
    volume correction, the contact test, the diagnostics) is
    :class:`~vesiclekit.dynamics.base.MembraneModel`'s; this class adds the meridian,
    its tangential node motion, the redistribution of the nodes and the checks of a
    resolved curve.

    Parameters
    ----------
    scene : vesiclekit.scene.Scene
        Must have ``tilt_deg = 0`` (the axisymmetric model keeps the axis vertical).
    resolution : int or None
        Number of meridian nodes (None: ``DEFAULT_RESOLUTION``).
    solver : AxiStokes, optional
        A ready Stokes solver (its quadrature options then win over the ones below).
    panel_nodes, q_panel, q_local, grading, image_ratio
        Quadrature controls of :class:`~vesiclekit.axi.solver.AxiStokes` (its
        defaults); a scene sets them in ``[solver.axi]``.
    """

    label = "axi"
    dim = 2
    height_axis = 0
    #: a drift this small is the round-off of the quadrature: left alone
    volume_rtol = 1e-12
    #: largest relative volume drift of one step that ``correct`` accepts
    max_volume_drift = 1e-4
    #: the model solves the tension field of an incompressible membrane
    #: (:mod:`vesiclekit.axi.incompressible`)
    local_tension = True
    #: BLAS threads of a run (:func:`vesiclekit.config.blas_threads`): its matrices are small
    blas_threads = 1

    def __init__(self, scene, resolution: int | None = None, solver: AxiStokes | None = None,
                 *, panel_nodes: float = 4.0, q_panel: int = 10, q_local: int = 24,
                 grading: int = 4, image_ratio: float = 1.0):
        if getattr(scene, "tilt_deg", 0.0):
            raise ParameterError(f"tilt_deg = {scene.tilt_deg:g} is not allowed with the axi "
                                 "solver: must be 0 (use --solver 3d for tilted vesicles)")
        super().__init__(scene)
        #: whether the membrane is locally incompressible (a tension field is solved
        #: with the flow at each evaluation); otherwise nothing of it is computed
        self.incompressible = bool(getattr(scene.tension, "local", False))
        # None means the default; 0 is a bad value, not a request for the default
        N = DEFAULT_RESOLUTION if resolution is None else \
            check_int("resolution", resolution, ge=MIN_RESOLUTION)
        self.N = N
        self.resolution = N
        self.solver = solver if solver is not None else AxiStokes(
            wall=self.terms.wall, viscosity_ratio=self.terms.viscosity_ratio,
            panel_nodes=panel_nodes, q_panel=q_panel, q_local=q_local, grading=grading,
            image_ratio=image_ratio)
        #: largest extra node density at the wall: clustering takes nodes from the top
        #: of the vesicle, and beyond about 3 the rest of the shape is under-resolved
        self.max_cluster = 3.0
        #: largest relative change of area or volume a remesh may make (it only moves
        #: nodes along the curve, so anything larger is a corrupted redistribution)
        self.remesh_tolerance = 1e-4
        #: largest |area strain| of a trusted state (lipid membranes rupture at 3-5%)
        self.max_area_strain = 0.05
        #: node spacings across the lateral scale sqrt(2 gap) of a thin film, and the
        #: core width of its graded cluster in those spacings (:meth:`film_cluster`)
        self.film_nodes = 16.0
        self.film_grading = 4.0
        #: node redistributions made by :meth:`remesh` (the stepper drops its Jacobian
        #: when this moves: the unknowns then stand for other points of the curve)
        self.layout_version = 0      # the layout-version counter: node redistributions
        #: ratio of the geometric ladder the clustering gap is rounded to
        #: (:meth:`clustering_gap`); 1 follows the gap exactly
        self.gap_ladder = 1.1
        #: half-width, in rungs, of the band about the midpoint between two rungs in
        #: which nodes made for either rung are kept (the ladder's hysteresis)
        self.ladder_hysteresis = 0.25
        #: a gap is resolved when the curve's interpolation error is below this
        #: fraction of the smallest node height
        self.resolution_margin = 0.25
        #: a redistribution that is not comfortably resolved may be at most this many
        #: times worse resolved than the current nodes (:meth:`resolves_as_well`)
        self.remesh_resolution_ratio = 2.0
        #: depth of the forces' layer at the wall (None: none; Terms.film_layer)
        self.film_layer = self.terms.film_layer
        need = minimum_resolution(scene)
        if N < need:
            warnings.warn(f"resolution = {N} meridian nodes cannot resolve this scene: the node "
                          f"spacing is too coarse for the shape and the layer at the wall "
                          f"(use resolution >= {need}); the gap and the dynamics may be wrong",
                          UserWarning, stacklevel=2)
        a, b = scene.axes
        geom = Meridian.spheroid(N, a, b, scene.start_height)
        geom = self._redistributed(geom)
        # the starting shape (sphere, or the spheroid of the scene's reduced volume and
        # area 4 pi, axis vertical); A0 and V0 are those of the redistributed curve
        self._y0 = geom.points.ravel().copy()
        self.area0 = geom.area
        self.volume0 = geom.volume
        self.tangential_rate = 1.0
        #: the restoring rate follows the normal motion, at least this many times
        #: |u_n| over the local node spacing (:meth:`restoring_rate`; 0: fixed rate)
        self.tangential_feed = 2.0

    # -- the geometry ----------------------------------------------------------------
    def geometry(self, y) -> Meridian:
        """The :class:`Meridian` of a state (the last one is kept: the checks, the remesh,
        the volume correction and the diagnostics of a step look at the same state)."""
        y = np.asarray(y, dtype=float)
        last = getattr(self, "_last_geometry", None)
        if last is not None and last[0].shape == y.shape and np.array_equal(last[0], y):
            return last[1]
        g = Meridian(y.reshape(self.N, 2))
        self._last_geometry = (y.copy(), g)
        return g

    def before_solve(self, g: Meridian) -> None:
        if self.terms.wall and g.min_height <= 0:
            # a trial stage that dips into the wall: the run loop rejects it and shrinks dt
            self._wall_contact(g, "a trial state of the axi model crossed the wall")

    def min_spacing(self, y) -> float:
        """Smallest arclength between neighbouring nodes."""
        return float(np.min(np.diff(self.geometry(y).arclength)))

    def _tangential_matrix(self, g):
        r"""Matrix ``B`` with ``v_t = B u_n`` (the arclength-preserving tangential field)."""
        S = g.spectral
        k = S["kc"][1:]
        # v_t(t_j) = sum_{k>=1} c_k sin(k t_j)/k, c = Aeven @ ((Lambda - kappa_s u_n) s')
        Sint = np.sin(np.outer(g.t, k)) / k          # (N, n)
        Ae = S["Aeven"]
        sp = g.ds_dt
        ks = g.kappa_s
        # Lambda = a0[kappa_s u_n s'] / a0[s']
        a0 = Ae[0]
        lam_row = (a0 * ks * sp) / float(a0 @ sp)    # Lambda = lam_row @ u_n
        G = -np.diag(ks * sp) + np.outer(sp, lam_row)
        return Sint @ (Ae[1:] @ G)

    def _tangential_velocity(self, g, un) -> np.ndarray:
        """``_tangential_matrix(g) @ un`` without forming the matrix."""
        S = g.spectral
        Ae = S["Aeven"]
        sp = g.ds_dt
        lam = float(Ae[0] @ (g.kappa_s * sp * un)) / float(Ae[0] @ sp)
        return S["Sint"] @ (Ae[1:] @ ((lam - g.kappa_s * un) * sp))

    def restoring_rate(self, g, un) -> np.ndarray:
        r"""The local rate :math:`\beta_j` (per t0) of :meth:`_restoring_tangential`.

        .. math:: \beta_j = \max\bigl(\beta_0,\ c_f\,|u_{n,j}|/\Delta s_j\bigr),
                  \qquad \Delta s_j = \pi s'_j/n,

        :math:`\beta_0` = ``tangential_rate`` (1), :math:`c_f` = ``tangential_feed``
        (2), :math:`u_n` the (mean-free) normal velocity, :math:`\Delta s_j` the local
        node spacing.  Nodes move along their spectral normals, and a node-to-node
        tangential sawtooth of amplitude :math:`\xi` tilts the normals at the nodes by
        about :math:`\xi/\Delta s` (the interpolant through the shifted nodes wiggles
        between them): moving along the tilted normals slides the nodes along the
        curve by :math:`u_n\xi/\Delta s` and feeds the sawtooth at a rate of about
        :math:`0.6\,|u_n|/\Delta s` (on a falling, rear-flattened vesicle), which grows
        with the node
        count and with the speed, and is absent from the continuum (a tangential
        shift of the nodes does not change the shape).  A fixed :math:`\beta_0` of
        1 beats it only while :math:`|u_n|/\Delta s` is small: a 50 um vesicle falls
        at 0.3 R0/t0 and at 75 nodes the sawtooth grew at 2.7 per t0.  The rate is
        local so that a slow film keeps its clustered nodes (there :math:`u_n` is small
        where :math:`\Delta s` is).
        """
        beta0 = float(self.tangential_rate)
        if not self.tangential_feed > 0 or un is None:
            return np.full(g.N, beta0)
        ds = np.pi * g.ds_dt / g.degree
        return np.maximum(beta0, self.tangential_feed * np.abs(un) / ds)

    def _restoring_tangential(self, g, rate=None):
        r"""Tangential velocity that damps grid-scale irregularity of the node spacing.

        :math:`\partial_s v_t = -\beta\,\mathcal{H}[\ln s'] + C`, with
        :math:`\mathcal H` the high-pass filter :math:`1 - e^{-(2k/n)^8}` on the
        cosine coefficients of :math:`\ln s'` and :math:`C` such that
        :math:`v_t(L) = 0`.  Without it the parametrisation is neutral (a
        tangential shift of the nodes does not change the shape), so step
        errors pile up into a node-to-node sawtooth; with it they decay at the
        rate :math:`\beta` (per t0): ``rate``, node values from :meth:`restoring_rate`,
        by default ``tangential_rate`` everywhere.  The smooth part of the
        distribution (set by :meth:`remesh`) is left alone.
        """
        S = g.spectral
        beta = np.asarray(self.tangential_rate if rate is None else rate, dtype=float)
        if beta.shape != (g.N,):
            beta = np.full(g.N, float(beta))     # one rate for every node
        # v_r = Sint @ (Aeven @ G)[1:], G = -beta HP[ln s'] s' (node_motion.restoring_field)
        return node_motion.restoring_field(np.log(g.ds_dt), g.ds_dt, beta, S["Aeven"],
                                           S["Ccos"], S["Sint"], _high_pass(g.degree))

    def node_velocity(self, g, un):
        """Normal velocity ``un`` along the normals plus the arclength-keeping tangential
        field (module docstring) and the restoring field; the poles stay on the axis
        (:func:`vesiclekit.axi.node_motion.node_velocity`, the numbers of
        :meth:`_tangential_velocity` and :meth:`_restoring_velocity`)."""
        S = g.spectral
        Ae = S["Aeven"]
        rest, a0 = _even_rows(g.N)
        return node_motion.node_velocity(
            np.ascontiguousarray(un, dtype=float), g.normals, g.kappa_s, g.ds_dt,
            np.log(g.ds_dt), self.restoring_rate(g, un), Ae, rest, a0, S["Ccos"],
            S["Sint"], _high_pass(g.degree))

    def _restoring_velocity(self, g, rate=None) -> np.ndarray:
        """The node velocities (N, 2) of :meth:`_restoring_tangential` alone (along the
        tangents, the poles on the axis): the part of the rhs that does not go through
        the Stokes solve."""
        tau = np.column_stack([g.normals[:, 1], -g.normals[:, 0]])
        V = self._restoring_tangential(g, rate)[:, None] * tau
        V[0, 1] = V[-1, 1] = 0.0
        return V

    # -- the incompressible membrane (vesiclekit.axi.incompressible) --------------------
    def fluid_velocity(self, g, traction) -> np.ndarray:
        r"""The membrane velocity; for an incompressible membrane with its tension field.

        The field's mean-free part :math:`\gamma'` is solved with the flow
        (:class:`~vesiclekit.axi.incompressible.TensionField`) and its traction
        :math:`-2\gamma' H\mathbf n + \partial_s\gamma'\boldsymbol\tau` is added to
        ``traction`` in place, so that the evaluation carries the traction the flow
        was solved with; ``traction.field`` is the whole tension :math:`\Sigma +
        \gamma'` at the nodes (units of :math:`\kappa_b/R_0^2`) and
        ``traction.dilation`` the uniform dilation rate :math:`\dot A/A`.
        """
        if not self.incompressible:
            return super().fluid_velocity(g, traction)
        field = TensionField(self.solver, g)
        u0 = (field.M @ traction.total(g.normals).ravel()).reshape(g.N, 2)
        gamma, dilation, u = field.solve(u0)
        f = (field.T @ gamma).reshape(g.N, 2)
        fn = np.einsum("ij,ij->i", f, g.normals)
        traction.normal = traction.normal + fn
        ft = f - fn[:, None] * g.normals
        traction.vector = ft if traction.vector is None else traction.vector + ft
        traction.field = traction.sigma + self.g0 * gamma
        traction.dilation = dilation
        return u

    def extra_diagnostics(self, y, ev) -> dict:
        """``tension_min``, ``tension_max``: the range of the tension field (only for an
        incompressible membrane)."""
        if not self.incompressible:
            return {}
        field = ev.traction.field
        return {"tension_min": float(np.min(field)), "tension_max": float(np.max(field))}

    def _held_field_traction(self, g, ev):
        r"""The traction (over :math:`g_0`) on ``g`` of the tension field solved at the
        evaluation ``ev``, held fixed (0 for a mobile membrane): the Jacobian
        differentiates it with the other tractions, since :math:`-2\gamma'\delta H`
        is as stiff as the mean tension's :math:`-2\Sigma\,\delta H`; how the field
        itself answers is in the constrained mobility."""
        if not self.incompressible:
            return 0.0
        gamma = (ev.traction.field - ev.traction.sigma) / self.g0
        return (tension_traction_matrix(g) @ gamma).reshape(g.N, 2)

    def _frozen_mobility(self, g) -> np.ndarray:
        """The mobility (2N, 2N) of the stiff stepper's Jacobian at ``g``: the solver's,
        or for an incompressible membrane the constrained one
        (:meth:`~vesiclekit.axi.incompressible.TensionField.constrained_mobility`)."""
        if self.incompressible:
            return TensionField(self.solver, g).constrained_mobility()
        N = self.N
        M = self.solver.single_layer_matrix(g).reshape(2 * N, 2 * N)
        if self.solver.double_layer:
            D = self.solver.double_layer_matrix(g).reshape(2 * N, 2 * N)
            from .solver import _unknown_index
            idx = _unknown_index(N)
            Mi = np.zeros_like(M)
            Mi[np.ix_(idx, idx)] = np.linalg.solve(
                np.eye(idx.size) - 2.0 * self.solver.kappa_tilde * D[np.ix_(idx, idx)],
                M[np.ix_(idx, idx)])
            M = Mi
        return M

    def centroid_velocity(self, ev) -> float:
        r"""Vertical centroid velocity :math:`\int (x - x_c)\, u_n\,dS / V`."""
        g = ev.geometry
        return g.integrate((g.height - g.centroid[0]) * ev.un) / g.volume

    def node_name(self, y, j: int) -> str:
        p = np.asarray(y, dtype=float).reshape(self.N, 2)
        return f"meridian node {j} of {self.N} at sigma = {p[j, 1]:.3g} R0"

    def check_state(self, y) -> None:
        """A corrupted shape (:meth:`shape_problem`) or an unresolved film raises
        StepFailure; a resolved curve through the wall ContactError
        (:meth:`_wall_contact`).  The nodes are finite and clear of the wall here
        (:meth:`MembraneModel.check`)."""
        g = self.geometry(y)
        problem = self.shape_problem(g)
        if problem:
            raise StepFailure(f"axi state rejected: {problem}")
        if self.terms.wall:
            self._wall_contact(g)

    def _wall_contact(self, g: Meridian, detail: str = "") -> None:
        r"""Raise when the membrane touches or crosses the wall -- as far as the nodes resolve it.

        The gap is the minimum of the spectral curve, which between the nodes is
        known to about :attr:`Meridian.resolution_error`.  A node at or below
        :math:`z = 0`, or a curve that dips through the wall while it is
        resolved (error below a quarter of the smallest node height), is a
        contact (:class:`~vesiclekit.errors.ContactError`).  A dip
        between nodes that all stand clear of the wall by more than four times
        that error is an artefact of the interpolant, not a contact: it raises
        :class:`~vesiclekit.errors.StepFailure` (the step is retried,
        and if no step avoids it the run stops as failed, asking for more nodes).
        """
        x = g.points[:, 0]
        j = int(np.argmin(x))
        node_gap = float(x[j])
        where = f"meridian node {j} of {self.N} at sigma = {g.points[j, 1]:.3g} R0"
        limit = self.contact_gap
        reached = self.contact_words()
        if node_gap <= limit:
            raise ContactError(gap=node_gap, detail=detail or f"{where} {reached}")
        gap = g.min_height
        if gap > limit and self.resolved(g):
            return
        if gap <= limit and self.resolved(g):
            raise ContactError(gap=gap, detail=detail or f"the membrane near {where} {reached}")
        raise StepFailure(
            f"the film at the wall is not resolved by {self.N} meridian nodes: the nodes stand "
            f"{node_gap:.3g} R0 above the wall but the curve between them is only known to "
            f"{g.resolution_error:.2g} R0 (curve minimum {gap:.3g}); increase the resolution")


    def extra_saved(self) -> dict:
        """The parameter values of the nodes (saved once)."""
        return {"meridian_t": spectral_matrices(self.N)["t"].copy(),
                "area0": np.array(self.area0), "volume0": np.array(self.volume0)}

    # -- remeshing and volume ------------------------------------------------------------


    def restore_volume(self, g: Meridian) -> np.ndarray:
        r"""Restore the volume by a uniform normal displacement :math:`(V_0 - V)/A`,
        repeated (up to 3 passes) until it is exact to round-off, the poles kept on
        the axis.

        A correction that does not converge, or a displacement comparable to the gap,
        means the state is not trustworthy: :class:`~vesiclekit.errors.StepFailure`.
        """
        gap0 = g.min_height
        p = g.points.copy()
        moved = 0.0
        for _ in range(VOLUME_PASSES):
            delta = (self.volume0 - g.volume) / g.area
            moved += delta
            p = g.points + delta * g.normals
            p[0, 1] = p[-1, 1] = 0.0
            g = Meridian(p)
            if abs(g.volume - self.volume0) <= VOLUME_STOP * self.volume0:
                break
        left = abs(g.volume - self.volume0) / self.volume0
        if not left <= VOLUME_FAIL:
            raise StepFailure(f"axi volume correction did not converge (volume error "
                              f"{left:.3g} after {VOLUME_PASSES} passes)")
        if self.terms.wall and not abs(moved) < VOLUME_MOVE_SHARE * max(gap0, 0.0):
            raise StepFailure(f"axi volume correction moves the membrane by {moved:.3g} R0, "
                              f"not small against the gap {gap0:.3g} R0")
        # g is the geometry of the returned state: the checks and the next step's first
        # stage look at it (geometry() would build the same Meridian again)
        self._last_geometry = (p.ravel().copy(), g)
        return p

    def shape_problem(self, g: Meridian) -> str:
        """What makes a meridian unphysical or corrupted ('' if nothing).

        Checked: the interior nodes off the axis (sigma > 0), the cumulative
        arclength increasing from node to node, every chord at least half its
        arc (a curve that loops or doubles back between two nodes is not
        resolved by them), and the area strain within ``max_area_strain`` (a
        lipid membrane ruptures at a few percent).
        """
        sig = g.points[1:-1, 1]
        if not np.all(sig > 0):
            j = 1 + int(np.argmin(sig))
            return f"meridian node {j} of {self.N} is on or across the axis (sigma = {sig[j - 1]:.3g})"
        arc = np.diff(g.arclength)
        chord = np.hypot(*np.diff(g.points, axis=0).T)
        if not np.all(arc > 0):
            j = int(np.argmin(arc))
            return f"meridian nodes {j} and {j + 1} are out of order along the curve"
        ratio = chord / arc
        if not np.all(ratio >= MIN_CHORD_RATIO):
            j = int(np.argmin(ratio))
            return (f"the meridian doubles back between nodes {j} and {j + 1} (chord/arc "
                    f"{ratio[j]:.3g}): not resolved by {self.N} nodes")
        if g.resolution_error > MAX_RESOLUTION_ERROR:
            return (f"the meridian is not resolved by {self.N} nodes (interpolation error "
                    f"{g.resolution_error:.2g} R0): increase the resolution")
        strain = (g.area - self.area0) / self.area0
        if not abs(strain) <= self.max_area_strain:
            return (f"area strain {strain:.3g} is beyond {self.max_area_strain:g}, past the "
                    "rupture strain of a lipid membrane: the state is corrupted")
        return ""

    # -- helpers for the integrators -------------------------------------------------------
    def stable_dt(self, y) -> float:
        r"""An explicit step that the stiffest mode at the finest spacing tolerates.

        A normal traction of stiffness :math:`S(k)` (``terms.stiffness``: bending
        :math:`k^4`, plus the wall forces) with the flat-membrane Stokes mobility
        :math:`1/(2k)` relaxes at the rate :math:`r = S/(2k g_0)`;
        :math:`k = \pi/\Delta s_{min}` and :math:`\Delta t = 1/(4r)`, an eighth of
        RK2's real-axis limit.
        """
        g = self.geometry(y)
        ds = float(np.min(np.diff(g.arclength)))
        k = math.pi / ds
        rate = self.terms.stiffness(g, k) / (2.0 * k * self.g0)
        return 0.25 / rate

    def jacobian(self, t, y) -> np.ndarray:
        r"""Frozen-mobility Jacobian :math:`R\,\mathcal S\,\partial f/\partial y` (module docstring)."""
        y = np.asarray(y, dtype=float)
        g = self.geometry(y)
        N = self.N
        # the restoring rate is held at its value at y (it follows the normal speed)
        ev = self.evaluate(y)
        base = membrane_traction(g, self.terms, self.area0).scaled(1.0 / self.g0).total(g.normals)
        base = base + self._held_field_traction(g, ev)
        beta = self.restoring_rate(g, ev.un - ev.un_mean)
        base_t = self._restoring_velocity(g, beta).ravel()
        dF = np.empty((2 * N, y.size))
        dT = np.zeros((2 * N, y.size))
        scale = 1e-7 * max(1.0, float(np.max(np.abs(y))))
        for j in range(y.size):
            if j in (1, 2 * N - 1):  # sigma at the poles is pinned to the axis
                dF[:, j] = 0.0
                continue
            yp = y.copy()
            yp[j] += scale
            gp = self.geometry(yp)
            Fp = membrane_traction(gp, self.terms, self.area0).scaled(1.0 / self.g0).total(gp.normals)
            Fp = Fp + self._held_field_traction(gp, ev)
            dF[:, j] = (Fp - base).ravel() / scale
            dT[:, j] = (self._restoring_velocity(gp, beta).ravel() - base_t) / scale
        M = self._frozen_mobility(g)
        # R: u (2N) -> node velocity (2N) at this shape
        nrm = g.normals
        P = np.zeros((N, 2 * N))
        P[np.arange(N), 2 * np.arange(N)] = nrm[:, 0]
        P[np.arange(N), 2 * np.arange(N) + 1] = nrm[:, 1]
        P = P - np.outer(np.ones(N), g.weights @ P) / g.area
        B = self._tangential_matrix(g)
        tau = np.column_stack([nrm[:, 1], -nrm[:, 0]])
        R = np.zeros((2 * N, 2 * N))
        R[0::2] = nrm[:, :1] * P + tau[:, :1] * (B @ P)
        R[1::2] = nrm[:, 1:] * P + tau[:, 1:] * (B @ P)
        R[1] = 0.0
        R[2 * N - 1] = 0.0
        # the restoring tangential field goes through no Stokes solve: its own Jacobian
        # (without it a W-method treats that mode, of rate tangential_rate, explicitly,
        # and ROS34PW2's explicit stability ends at tangential_rate * dt = 2: the step
        # controller parks there, the nodes sway with period two and never come to rest)
        J = R @ M @ dF + dT
        # What the frozen mobility leaves out matters most along the rigid translation
        # (the mobility changes with the distance to the wall) and the lowest shape
        # modes; correct J exactly on that small subspace by central differences of
        # the full rhs (6 rhs): J <- J + (J_true Q - J Q) Q^T.
        dirs = [np.column_stack([np.ones(N), np.zeros(N)]).ravel()]
        for k in range(2):
            dirs.append((np.cos(k * g.t)[:, None] * nrm).ravel())
        Q, _ = np.linalg.qr(np.array(dirs).T)
        e = 1e-6
        JQ = np.empty_like(Q)
        for i in range(Q.shape[1]):
            JQ[:, i] = (self.evaluate(y + e * Q[:, i]).dydt.ravel()
                        - self.evaluate(y - e * Q[:, i]).dydt.ravel()) / (2.0 * e)
        return J + (JQ - J @ Q) @ Q.T
