r"""The seams between the layers, as :class:`typing.Protocol` classes.

The data path is scene -> geometry -> tractions -> Stokes solver -> model -> time
stepper.  Each arrow is one of the protocols below; both solver geometries (the
axisymmetric :class:`~vesiclekit.axi.meridian.Meridian` and the triangulated
:class:`~vesiclekit.tri.geometry.SurfaceGeometry`) implement :class:`Geometry`, both
Stokes solvers (:class:`~vesiclekit.axi.solver.AxiStokes`,
:class:`~vesiclekit.tri.solver.TriStokes`) :class:`StokesSolver`, both models
(:class:`~vesiclekit.axi.model.AxiModel`, :class:`~vesiclekit.tri.model.TriModel`,
subclasses of :class:`~vesiclekit.dynamics.base.MembraneModel`) :class:`Model`.  They
are ``runtime_checkable``: ``isinstance(x, Geometry)`` checks that the names are there
(not their types), which ``tests/test_protocol.py`` does for every registered solver.

Conventions every implementation keeps
--------------------------------------
* Nodes are the rows of ``points`` (N, d): d = 2 for a meridian ``(x, sigma)``
  (x the height above the wall, sigma the distance from the axis), d = 3 for a
  surface ``(x, y, z)``.  ``n`` is N, the number of nodes, in every geometry.
* ``up`` is the unit vector away from the wall in those coordinates; ``height`` =
  ``points @ up``, ``normal_z`` = ``normals @ up``.
* ``H`` is the mean curvature (1 on the unit sphere, outward normals), ``K`` the
  Gaussian curvature, ``lap_H`` the surface Laplacian of H.
* ``weights`` is the node quadrature: :math:`\int_S f\,dS \approx \sum_i w_i f_i`
  (``integrate(f)``), the rule the Stokes solver and the force balance use.
* A state ``y`` of a model is the flattened node positions, ``shape(y)`` the (N, d)
  array.
"""
from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Geometry(Protocol):
    r"""What the physics layer, the Stokes solver and the model read of a membrane shape.

    Attributes
    ----------
    points, normals : (N, d) arrays
        Node positions and outward unit normals.
    H, K, lap_H : (N,) arrays
        Mean curvature, Gaussian curvature, surface Laplacian of H.
    weights : (N,) array
        Node quadrature weights (they sum to about the area).
    area, volume : float
        Surface area and enclosed volume.
    centroid : (d,) array
        Centroid of the enclosed volume.
    up : (d,) array
        Unit vector normal to the wall, pointing into the fluid.
    height, normal_z : (N,) arrays
        Node heights above the wall and the vertical component of the normals.
    min_height : float
        The gap: the smallest height of the membrane above the wall (a meridian
        takes the minimum of its interpolating curve, a mesh its lowest vertex).
    n : int
        Number of nodes N.
    reduced_volume : float
        :math:`6\sqrt\pi V/A^{3/2}`.
    """

    points: np.ndarray
    normals: np.ndarray
    H: np.ndarray
    K: np.ndarray
    lap_H: np.ndarray
    weights: np.ndarray
    area: float
    volume: float
    centroid: np.ndarray
    up: np.ndarray

    @property
    def height(self) -> np.ndarray: ...

    @property
    def normal_z(self) -> np.ndarray: ...

    @property
    def min_height(self) -> float: ...

    @property
    def n(self) -> int: ...

    @property
    def reduced_volume(self) -> float: ...

    def integrate(self, f) -> float:
        r""":math:`\int_S f\,dS` of node values ``f`` by the node quadrature."""
        ...


@runtime_checkable
class StokesSolver(Protocol):
    r"""Velocity of the membrane from its traction (boundary-integral Stokes flow).

    ``velocity(geom, traction)`` returns the fluid velocity at the nodes (N, d) for a
    membrane traction (a :class:`~vesiclekit.physics.tractions.Traction`, or a normal
    traction array), the outer viscosity being 1.  ``wall`` says whether the no-slip plane
    is there (Blake's images), ``viscosity_ratio`` is :math:`\lambda` (1: single
    layer only), ``double_layer`` whether the double layer is evaluated
    (:math:`\lambda \ne 1`).
    """

    wall: bool
    viscosity_ratio: float

    @property
    def double_layer(self) -> bool: ...

    def velocity(self, geom, f) -> np.ndarray: ...


#: the methods every model has (what :func:`vesiclekit.dynamics.models.make_model` checks)
MODEL_METHODS = ("initial_state", "rhs", "diagnostics", "remesh", "correct", "shape",
                 "check", "extra_saved")


@runtime_checkable
class Model(Protocol):
    """What the run loop (:func:`vesiclekit.dynamics.simulate`) drives.

    ``initial_state() -> y0``
        1D float array (node positions, flattened).
    ``rhs(t, y) -> dy/dt``
        node velocities from the Stokes solver (the g0 scaling inside).
    ``diagnostics(t, y) -> dict``
        ``centroid_height``, ``velocity`` (vertical centroid velocity), ``gap``,
        ``area_strain``, ``tension``, ``reduced_volume``, ``volume_error`` and,
        optionally, ``energy`` (the total energy, kappa_b) and ``force_balance``
        (the net vertical membrane force over the weight, ``F_z/(g0 V)``, which the
        equilibrium test needs to be zero); both are recorded as NaN when a model
        leaves them out.  A non-finite value of any other of these ends the run as
        failed.  Further numeric keys (the 3D mesh quality ``min_angle_deg``,
        ``edge_ratio``) are recorded as series of their own.
    ``remesh(y) -> y``, ``correct(y) -> y``
        node redistribution and volume correction between accepted steps.
    ``shape(y)``
        what the trajectory saves at saved times ((N, 2) meridian or (N, 3) vertices).
    ``check(y)``
        raises :class:`~vesiclekit.errors.ContactError` when the membrane touches or
        crosses the wall (or comes within the terms' ``contact_gap``),
        :class:`~vesiclekit.errors.StepFailure` on a state it does not trust (NaN, a
        corrupted shape), :class:`~vesiclekit.errors.ResolutionLimit` when no smaller
        step can help.
    ``extra_saved() -> dict``
        arrays saved once (mesh faces ...).

    Every failure of a trial state that a smaller step may avoid must be a
    :class:`~vesiclekit.errors.StepFailure` (or a ContactError): the stepper retries
    only those (:data:`vesiclekit.errors.RETRYABLE`); anything else is a bug and
    surfaces as a traceback.  The optional hooks are :class:`ModelHooks`.
    """

    def initial_state(self) -> np.ndarray: ...

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray: ...

    def diagnostics(self, t: float, y: np.ndarray) -> dict: ...

    def remesh(self, y: np.ndarray) -> np.ndarray: ...

    def correct(self, y: np.ndarray) -> np.ndarray: ...

    def shape(self, y: np.ndarray) -> np.ndarray: ...

    def check(self, y: np.ndarray) -> None: ...

    def extra_saved(self) -> dict: ...


@runtime_checkable
class ModelHooks(Protocol):
    """The optional parts of a model, used by the run loop when they are there.

    ``jacobian(t, y)``
        for the Rosenbrock integrators (``ros2``, ``ros34``, ``ros34s``);
    ``stable_dt(y)``
        the fixed step of ``rk2`` when ``numerics.dt`` is not given;
    ``dt_limit(y)``
        a cap on the steps of explicit adaptive integrators (inf: none), refreshed
        every ``DT_LIMIT_EVERY`` steps;
    ``node_speed(f) -> (N,)``
        node speeds from a rhs vector for the equilibrium test (default: rows of
        ``f`` reshaped like ``shape(y)``);
    ``preferred_integrator``
        what ``"auto"`` picks (None: the run loop decides);
    ``resolution``
        the resolution actually used.

    :class:`~vesiclekit.dynamics.base.MembraneModel` has all of them but ``jacobian``.
    """

    resolution: int | None
    preferred_integrator: str | None

    def stable_dt(self, y: np.ndarray) -> float: ...

    def dt_limit(self, y: np.ndarray) -> float: ...

    def node_speed(self, f: np.ndarray) -> np.ndarray: ...
