r"""What every membrane model shares: :class:`MembraneModel`.

A membrane model turns a state ``y`` (the flattened node positions of a surface) into
node velocities for the run loop, and says which states it trusts.  The two solver
geometries (the axisymmetric meridian, :mod:`vesiclekit.axi.model`, and the
triangulated surface, :mod:`vesiclekit.tri.model`) differ in their geometry, their
Stokes solver, the tangential motion of the nodes and what makes a state unresolved;
the rest is here, once:

Evaluation (:meth:`MembraneModel.evaluate`, cached for the last state)
    geometry of ``y`` -> traction of the scene's terms, divided by :math:`g_0`
    (:func:`~vesiclekit.physics.tractions.membrane_traction`) -> fluid velocity
    :math:`\mathbf u` from the Stokes solver -> node velocities

    .. math:: \dot{\mathbf x}_i = (u_{n,i} - \bar u_n)\,\mathbf n_i + \mathbf v_{t,i},
              \qquad \bar u_n = \frac1A\int_S u_n\,dS,

    the mean-free normal velocity (the continuum volume flux is zero; the mean
    removes the discrete one) plus the geometry's tangential field
    :math:`\mathbf v_t` (:meth:`MembraneModel.node_velocity`).  A trial state that
    the evaluation cannot handle (non-finite nodes, a degenerate shape, a solver that
    does not converge) raises :class:`~vesiclekit.errors.StepFailure`.
Volume (:meth:`MembraneModel.correct`)
    a relative drift :math:`|V - V_0|/V_0` up to ``volume_rtol`` is left alone, one
    above ``max_volume_drift`` means the step is not trusted (StepFailure); in
    between a uniform normal displacement :math:`\delta = (V_0 - V)/A` restores
    :math:`V_0` (:meth:`MembraneModel.restore_volume`).
Checks (:meth:`MembraneModel.check`)
    non-finite nodes -> StepFailure; a node at or below the contact gap
    (``terms.contact_gap``, 0 unless a force such as the van der Waals attraction
    sets a gap at which the membrane counts as adhered) ->
    :class:`~vesiclekit.errors.ContactError`; then the geometry's own checks
    (:meth:`MembraneModel.check_state`: resolution, mesh quality, lysis).  The
    contact comes first: a membrane at the wall is a contact whatever else is wrong.
Diagnostics (:meth:`MembraneModel.diagnostics`)
    ``centroid_height, velocity, gap, area_strain, tension, reduced_volume,
    volume_error, energy, force_balance`` and what the geometry adds
    (:meth:`MembraneModel.extra_diagnostics`, e.g. the mesh quality in 3D), all
    recorded in the trajectory.
Step limits
    :meth:`MembraneModel.stable_dt` (the fixed explicit step, from the bending
    relaxation at the finest node spacing) and :meth:`MembraneModel.dt_limit` (a cap
    on explicit adaptive steps; none by default).

The protocol the run loop drives is :class:`vesiclekit.protocols.Model`.
"""
from __future__ import annotations

import contextlib
import math
from typing import NamedTuple

import numpy as np

from vesiclekit.errors import ContactError, ParameterError, StepFailure
from vesiclekit.physics.energy import membrane_energy
from vesiclekit.physics.tractions import membrane_traction


class Evaluation(NamedTuple):
    """One evaluation of the model at a state (what :meth:`MembraneModel.evaluate` caches)."""

    y: np.ndarray           #: the state
    geometry: object        #: its geometry (:class:`vesiclekit.protocols.Geometry`)
    traction: object        #: membrane traction over g0 (:class:`~vesiclekit.physics.tractions.Traction`)
    velocity: np.ndarray    #: fluid velocity at the nodes, (N, d)
    dydt: np.ndarray        #: node velocities, flattened (the rhs)
    un: np.ndarray          #: normal velocity u.n at the nodes (with its mean)
    un_mean: float          #: its surface mean (removed from the node motion)


class MembraneModel:
    """Base of the membrane models: the cache, the node motion, volume, checks, diagnostics.

    A subclass sets, in its ``__init__`` after calling this one's, ``resolution``,
    ``solver`` (a :class:`vesiclekit.protocols.StokesSolver`) and the starting state
    (:meth:`set_reference`), and provides

    * :meth:`geometry` ``(y) -> Geometry``;
    * :meth:`node_velocity` ``(g, un) -> (N, d)`` (normal part plus its tangential field);
    * :meth:`centroid_velocity` ``(ev) -> float`` (vertical velocity of the centroid);
    * :meth:`check_state` ``(y)``, :meth:`min_spacing` ``(y)``, and optionally
      :meth:`restore_volume`, :meth:`remesh`, :meth:`extra_diagnostics`,
      :meth:`extra_saved`, ``jacobian(t, y)``, ``preferred_integrator``.

    Parameters
    ----------
    scene : vesiclekit.scene.Scene
    """

    #: what messages call this model ("axi", "3D")
    label = "membrane"
    #: columns of a node: 2 (meridian x, sigma) or 3 (x, y, z)
    dim = 3
    #: the column of a node that is its height above the wall
    height_axis = 2
    #: relative volume drift up to which :meth:`correct` leaves a state alone
    volume_rtol = 1e-12
    #: largest relative volume drift of one step that :meth:`correct` accepts
    max_volume_drift = 1e-4
    #: what ``"auto"`` picks for this model (None: the run loop decides)
    preferred_integrator = None
    #: whether the model solves a tension field (``[tension] model = "incompressible"``)
    local_tension = False

    def __init__(self, scene):
        if getattr(scene.tension, "local", False) and not self.local_tension:
            raise ParameterError(f"tension.model = {scene.tension.name!r} is not available in "
                                 f"the {self.label} model: use another solver or "
                                 "tension.model = 'evans-rawicz'")
        self.scene = scene
        self.terms = scene.terms()
        self.g0 = float(self.terms.g0)
        self.resolution = None
        self.n_evaluations = 0   # the evaluation counter: right-hand sides computed (the rest
                                 # hit the cache; the integrator's nfev counts the calls)
        self._cache = None       # the last Evaluation
        self._y0 = None
        self.area0 = math.nan
        self.volume0 = math.nan

    # -- what a subclass provides ---------------------------------------------------------
    def geometry(self, y):  # pragma: no cover - abstract
        """The geometry (:class:`vesiclekit.protocols.Geometry`) of the state ``y``."""
        raise NotImplementedError

    def node_velocity(self, g, un) -> np.ndarray:  # pragma: no cover - abstract
        """Node velocities (N, d) from the mean-free normal velocity ``un``."""
        raise NotImplementedError

    def centroid_velocity(self, ev: Evaluation) -> float:  # pragma: no cover - abstract
        """Vertical velocity of the centroid at an evaluation."""
        raise NotImplementedError

    def check_state(self, y: np.ndarray) -> None:
        """The geometry's own checks of a finite state clear of the wall (raise to refuse)."""

    def min_spacing(self, y) -> float:  # pragma: no cover - abstract
        """The smallest node spacing (R0): what limits an explicit step."""
        raise NotImplementedError

    def extra_diagnostics(self, y, ev: Evaluation) -> dict:
        """Diagnostics beyond the shared ones (recorded in the trajectory as well)."""
        return {}

    def extra_saved(self) -> dict:
        """Arrays the trajectory saves once."""
        return {}

    # -- set-up ------------------------------------------------------------------------------
    def set_reference(self, y0) -> None:
        """Take ``y0`` as the starting state; its area and volume become A0 and V0."""
        self._y0 = np.asarray(y0, dtype=float).ravel().copy()
        g = self.geometry(self._y0)
        self.area0 = float(g.area)
        self.volume0 = float(g.volume)

    @property
    def contact_gap(self) -> float:
        """Gap at or below which the membrane counts as touching the wall (R0)."""
        return float(getattr(self.terms, "contact_gap", 0.0))

    # -- evaluation ----------------------------------------------------------------------------
    def finite_state(self, y, what: str = "state") -> np.ndarray:
        """``y`` as a float array; StepFailure if it holds NaN or inf."""
        y = np.asarray(y, dtype=float)
        if not np.all(np.isfinite(y)):
            bad = int(np.count_nonzero(~np.isfinite(y)))
            raise StepFailure(f"{self.label} {what} holds {bad} non-finite value(s) "
                              "(NaN or inf): the node positions must be finite")
        return y

    def before_solve(self, g) -> None:
        """Refuse a trial geometry before the Stokes solve (e.g. through the wall)."""

    def evaluate(self, y) -> Evaluation:
        """The :class:`Evaluation` at ``y`` (cached: the last state is not recomputed).

        A failure that belongs to the state -- the geometry or the solver refusing
        it (:class:`~vesiclekit.errors.ParameterError`), an iterative solve that did
        not converge (``RuntimeError``), a wild shape asking for an absurd quadrature
        grid (``MemoryError``) -- is a :class:`~vesiclekit.errors.StepFailure` of the
        trial step.  Anything else (a ``TypeError``, an ``IndexError``) is a bug and
        propagates as it is.
        """
        y = np.asarray(y, dtype=float)
        c = self._cache
        if c is not None and c.y.shape == y.shape and np.array_equal(c.y, y):
            return c
        y = self.finite_state(y, "trial state")
        with self.trial("evaluation"):
            ev = self._compute(y)
        self._cache = ev
        return ev

    @contextlib.contextmanager
    def trial(self, what: str):
        """Turn the failures that belong to a (trial) state into a StepFailure.

        Inside, a :class:`~vesiclekit.errors.ParameterError` (the geometry or the solver
        refusing the shape: a degenerate curve, an inverted mesh), a ``RuntimeError``
        (an iterative solve that did not converge) or a ``MemoryError`` (a wild shape
        asking for an absurd quadrature grid) means that the state cannot be used: the
        stepper rejects it and retries with a smaller step.  ``NotImplementedError``
        and ``RecursionError`` (RuntimeErrors too) are bugs and pass, as does
        everything else.
        """
        try:
            yield
        except (NotImplementedError, RecursionError):
            raise
        except (ParameterError, RuntimeError, MemoryError) as exc:
            raise StepFailure(f"{self.label} {what} failed on a trial state "
                              f"({type(exc).__name__}: {exc})") from exc

    def _compute(self, y) -> Evaluation:
        g = self.geometry(y)
        self.before_solve(g)
        traction = self.traction(g).scaled(1.0 / self.g0)
        u = self.fluid_velocity(g, traction)
        if not np.all(np.isfinite(u)):
            raise StepFailure(f"{self.label} Stokes solve returned "
                              f"{int(np.count_nonzero(~np.isfinite(u)))} non-finite velocity "
                              "component(s)")
        un = np.einsum("ij,ij->i", u, g.normals)
        un_mean = g.integrate(un) / g.area                # no discrete volume flux
        dydt = np.asarray(self.node_velocity(g, un - un_mean), dtype=float).ravel()
        self.n_evaluations += 1
        return Evaluation(y.copy(), g, traction, u, dydt, un, un_mean)

    def traction(self, g):
        r"""The membrane traction :math:`\mathbf f` on ``g`` (before the :math:`1/g_0`), the sum
        of the scene's forces (:func:`vesiclekit.physics.tractions.membrane_traction`)."""
        return membrane_traction(g, self.terms, self.area0)

    def fluid_velocity(self, g, traction) -> np.ndarray:
        """The membrane velocity of the Stokes solve (a model may correct it)."""
        return self.solver.velocity(g, traction)

    # -- the protocol ----------------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """The starting state (flattened node positions)."""
        return self._y0.copy()

    def rhs(self, t, y) -> np.ndarray:
        """Node velocities (flattened): the mean-free normal velocity plus the tangential field."""
        return self.evaluate(y).dydt.copy()

    def node_speed(self, f) -> np.ndarray:
        """Node speeds ``|dx_i/dt|`` from a rhs vector (the equilibrium test)."""
        f = np.asarray(f, dtype=float)
        return np.linalg.norm(f.reshape(-1, self.dim), axis=1)

    def shape(self, y) -> np.ndarray:
        """The nodes (N, d), what the trajectory saves."""
        return np.asarray(y, dtype=float).reshape(-1, self.dim).copy()

    def diagnostics(self, t, y) -> dict:
        r"""``centroid_height, velocity, gap, area_strain, tension, reduced_volume,
        volume_error, energy, force_balance`` plus :meth:`extra_diagnostics`.

        ``force_balance`` is the net vertical membrane force over the weight,
        :math:`\int f\cdot\hat z\,dS / (g_0 V)`, from the traction the Stokes solve
        used (it is :math:`f/g_0` already).  Gravity integrates to :math:`-g_0 V`,
        bending and tension to zero on the closed surface, so it is
        ``lift/weight - 1``: zero at a true equilibrium, where a resting vesicle
        feels no drag.  The normal part enters less its mean: the same force (a
        uniform pressure exerts none), without the quadrature's defect
        :math:`\sum_i w_i \mathbf n_i \ne 0`, which times a large tension pressure
        would read as an imbalance.  The weight is :math:`V` by the same rule, so a
        vesicle held up by nothing reads exactly -1.
        """
        ev = self.evaluate(y)
        g, tr = ev.geometry, ev.traction
        zc = float(np.dot(g.centroid, g.up))
        w_total = float(np.sum(g.weights))
        q = tr.normal - g.integrate(tr.normal) / w_total
        fz = g.integrate(q * g.normal_z)
        if tr.vector is not None:
            fz += g.integrate(tr.vector @ g.up)
        weight = g.integrate((g.height - zc) * g.normal_z)
        A, V = float(g.area), float(g.volume)
        out = {"centroid_height": zc, "velocity": float(self.centroid_velocity(ev)),
               "gap": float(g.min_height), "area_strain": (A - self.area0) / self.area0,
               "tension": float(tr.sigma), "reduced_volume": float(g.reduced_volume),
               "volume_error": (V - self.volume0) / self.volume0,
               "energy": membrane_energy(g, self.terms, self.area0)["total"],
               "force_balance": float(fz / weight)}
        out.update(self.extra_diagnostics(y, ev))
        return out

    def remesh(self, y) -> np.ndarray:
        """Redistribute the nodes between steps (default: leave them)."""
        return y

    def correct(self, y) -> np.ndarray:
        r"""Restore the volume :math:`V_0` when it has drifted by more than ``volume_rtol``.

        A drift above ``max_volume_drift`` in one step (the mean-free normal velocity
        conserves the volume to the quadrature error) means the state is not
        trustworthy: :class:`~vesiclekit.errors.StepFailure`.
        """
        with self.trial("volume correction"):
            g = self.geometry(y)
            err = (float(g.volume) - self.volume0) / self.volume0
            if abs(err) <= self.volume_rtol:
                return y
            if not abs(err) <= self.max_volume_drift:
                raise StepFailure(f"{self.label} volume drifted by {err:.3g} (relative) in "
                                  f"one step, more than {self.max_volume_drift:g}: the state "
                                  "is not trusted")
            return np.asarray(self.restore_volume(g), dtype=float).ravel().copy()

    def restore_volume(self, g) -> np.ndarray:
        r"""Nodes displaced uniformly along the normals by :math:`(V_0 - V)/A`."""
        return g.points + ((self.volume0 - float(g.volume)) / g.area) * g.normals

    def check(self, y) -> None:
        """Refuse a state: StepFailure if it is not finite, ContactError when a node is
        at or below the contact gap, then :meth:`check_state`."""
        y = self.finite_state(y)
        if self.terms.wall:
            z = y.reshape(-1, self.dim)[:, self.height_axis]
            j = int(np.argmin(z))
            gap = float(z[j])
            limit = self.contact_gap
            if gap <= limit:
                raise ContactError(gap=gap,
                                   detail=f"{self.node_name(y, j)} {self.contact_words()}")
        with self.trial("check"):
            self.check_state(y)

    def contact_words(self) -> str:
        """How a contact reads: the wall itself, or the forces' adhesion gap."""
        limit = self.contact_gap
        if limit <= 0:
            return "reached the wall z = 0"
        return (f"came within the adhesion gap {limit:.3g} R0 of the wall "
                "(the contact gap of the forces)")

    def node_name(self, y, j: int) -> str:
        """Words for node ``j`` in a message."""
        return f"node {j} of {y.size // self.dim} ({self.label} model)"

    # -- step limits ---------------------------------------------------------------------------
    def stable_dt(self, y) -> float:
        r"""Fixed explicit step: the bending relaxation time of the finest node spacing,
        :math:`\Delta t = 0.5\, g_0\, (\ell_{min}/\pi)^3` (bending tractions scale like
        :math:`k^4`, the Stokes mobility like :math:`1/k`, and tractions are divided by
        :math:`g_0`)."""
        return 0.5 * self.g0 * (self.min_spacing(y) / math.pi) ** 3

    def dt_limit(self, y) -> float:
        """Largest step an explicit adaptive integrator may take (inf: no cap beyond the
        error controller)."""
        return math.inf
