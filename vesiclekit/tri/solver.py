r"""The 3D boundary integral solver: tractions on a triangle mesh -> node velocities.

Unit-g0 normalisation (book/reference.md, "Conventions").  For viscosity ratio
:math:`\lambda = 1` the velocity is the single layer

.. math:: u(x) = \frac{1}{4\pi}\int_S G(x, y)\cdot f(y)\, dS(y),

with ``G`` the free-space Stokeslet, plus Blake's images when there is a wall.
For :math:`\lambda \ne 1` (with or without the wall) the second-kind equation of
both solvers

.. math::

    u(x) = \frac{1}{4\pi}\int_S G\cdot f\, dS + 2\tilde\kappa\, \mathcal D[u](x),\qquad
    \mathcal D[u] = -\frac{1}{8\pi}\mathrm{PV}\!\int_S u\cdot T\cdot n\, dS,\qquad
    \tilde\kappa = \frac{\lambda-1}{\lambda+1},

(Pozrikidis 1992, ch. 5; :math:`\mathcal D[c] = c/2` on the surface; in the time unit
:math:`t_0 = \mu(1+\lambda)/(\Delta\rho g R_0)`) is solved by GMRES; the eigenvalues of
:math:`2\mathcal D` lie in :math:`[-1, 1)`, so those of the operator
:math:`2\tilde\kappa\mathcal D` in :math:`|\tilde\kappa|` times that and a handful of
iterations suffice for moderate :math:`\lambda` (no Wielandt deflation needed; the spectrum
only approaches 1 for :math:`\lambda \to 0` or :math:`\infty`).  With the wall the double
layer is that of Blake's Green's function: the free stresslet plus the stress of the image
system (:func:`kernels.blake_double_layer`), regular on a surface above the wall.

Validation problems: a rigid sphere translating normal to the wall (first-kind
equation for the traction vector, GMRES), a spherical drop held spherical
(first-kind equation for its normal traction), Hadamard-Rybczynski settling.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import LinearOperator, gmres

from vesiclekit.errors import ParameterError, StepFailure, check_number
from vesiclekit.tri import kernels as K


@dataclass
class SurfaceData:
    """What the kernels need from a geometry and its mesh (plain arrays);
    ``face_size``, the longest edge of each triangle, and ``nearest_image``, the node
    nearest each node's mirror image, are formed when first asked for (the near-wall
    upsampling of a tangential traction uses the first, the image subtractions of the
    single and the double layer the second, the same for every solve on this geometry)."""
    points: np.ndarray
    normals: np.ndarray
    weights: np.ndarray
    faces: np.ndarray
    vf_ptr: np.ndarray
    vf_idx: np.ndarray
    _face_size: np.ndarray | None = None
    _nearest_image: np.ndarray | None = None

    @property
    def face_size(self) -> np.ndarray:
        if self._face_size is None:
            x = self.points[self.faces]
            self._face_size = np.max(np.linalg.norm(x - np.roll(x, 1, axis=1), axis=2),
                                     axis=1)
        return self._face_size

    @property
    def nearest_image(self) -> np.ndarray:
        if self._nearest_image is None:
            self._nearest_image = K.nearest_to_image(self.points)
        return self._nearest_image


def surface_data(geom, mesh=None) -> SurfaceData:
    """Collect the arrays of a 3D geometry (``points, normals, weights``) and its mesh.

    The mesh is ``mesh`` if given, else ``geom.mesh``.
    """
    mesh = mesh if mesh is not None else getattr(geom, "mesh", None)
    if mesh is None:
        raise ParameterError("the 3D solver needs the triangle mesh: pass mesh=... or use "
                             "a geometry with a .mesh attribute")
    p = np.ascontiguousarray(geom.points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise ParameterError(f"geometry points have shape {p.shape}: the 3D solver needs (N, 3)")
    return SurfaceData(p, np.ascontiguousarray(geom.normals, dtype=float),
                       np.ascontiguousarray(geom.weights, dtype=float),
                       np.ascontiguousarray(mesh.faces, dtype=np.int64),
                       np.ascontiguousarray(mesh.vf_ptr, dtype=np.int64),
                       np.ascontiguousarray(mesh.vf_idx, dtype=np.int64))


def split_traction(f, normals):
    """Return ``(q, t)`` with ``f = q n + t``, ``t`` tangential (or None).

    ``f`` may be a :class:`vesiclekit.physics.tractions.Traction`, an (N,) array
    (a normal traction) or an (N, 3) array.  Moving the normal component of a
    vector traction into ``q`` lets Zinchenko's subtraction handle it; only the
    tangential remainder needs the local singular quadrature.
    """
    normals = np.asarray(normals)
    if hasattr(f, "normal"):
        q = np.asarray(f.normal, dtype=float)
        vec = None if f.vector is None else np.asarray(f.vector, dtype=float)
    else:
        a = np.asarray(f, dtype=float)
        if a.ndim == 1:
            q, vec = a, None
        elif a.ndim == 2 and a.shape[1] == 3:
            q, vec = np.zeros(a.shape[0]), a
        else:
            raise ParameterError(f"traction has shape {a.shape}: must be (N,) or (N, 3)")
    if q.shape[0] != normals.shape[0]:
        raise ParameterError(f"traction has {q.shape[0]} nodes, the geometry {normals.shape[0]}")
    if vec is None:
        return np.ascontiguousarray(q), None
    qn = np.einsum("ij,ij->i", vec, normals)
    t = vec - qn[:, None] * normals
    return np.ascontiguousarray(q + qn), np.ascontiguousarray(t)


class TriStokes:
    r"""Stokes flow of a closed membrane, optionally above the no-slip wall z = 0.

    Parameters
    ----------
    wall : bool
        Add Blake's image system for the plane z = 0 (all nodes must have z > 0).
    viscosity_ratio : float > 0
        :math:`\lambda`; 1 means single layer only (the double layer is never
        evaluated).
    near_wall : bool
        Upsample the image quadrature of the non-normal traction near the image
        point when the gap is smaller than a few triangle sizes
        (:func:`kernels.blake_image_near_correction`).  The subtracted normal part
        does not need it: the value subtracted at the node nearest the image point
        takes out the part of its integrand that varies on the scale of the gap
        (book/three-d-solver.md).
    reach, alpha, m_max : float, float, int
        Which triangles are upsampled (centroid within ``reach`` sizes of the
        image point), how finely (``m = alpha L/d`` sub-divisions), and the cap.
    tol : float
        GMRES relative tolerance for the second-kind equation.
    image_width2 : float or None
        The constant the image part of a normal traction subtracts at each node
        (:func:`kernels.blake_single_layer_normal`): None, ``q`` at the node nearest the
        mirror point; a width :math:`h^2` (R0^2), the Gaussian average
        :func:`kernels.smooth_image_average` of that width, smooth in the node
        positions (the refined model's, book/adaptive-3d.md).
    """

    def __init__(self, wall: bool = True, viscosity_ratio: float = 1.0, *,
                 near_wall: bool = True, reach: float = 3.0, alpha: float = 4.0,
                 m_max: int = 24, tol: float = 1e-9, image_width2: float | None = None):
        self.wall = bool(wall)
        self.viscosity_ratio = check_number("viscosity_ratio", viscosity_ratio, gt=0)
        self.double_layer = self.viscosity_ratio != 1.0
        self.kappa_tilde = (self.viscosity_ratio - 1.0) / (self.viscosity_ratio + 1.0)
        self.near_wall = bool(near_wall)
        self.reach = float(reach)
        self.alpha = float(alpha)
        self.m_max = int(m_max)
        self.tol = float(tol)
        self.image_width2 = None if image_width2 is None else \
            check_number("image_width2", image_width2, ge=0)
        self.last_iterations = 0
        self._last_surface = None

    def _surface(self, geom, mesh) -> SurfaceData:
        """:func:`surface_data` of the last geometry asked for, kept: a geometry is
        immutable, and several solves on one (a tension field's iterations, a Jacobian's
        columns at one state) share its arrays and its nearest image nodes."""
        last = self._last_surface
        if last is None or last[0] is not geom or last[1] is not mesh:
            last = self._last_surface = (geom, mesh, surface_data(geom, mesh))
        return last[2]

    # ------------------------------------------------------------------ single layer
    def single_layer(self, s: SurfaceData, q, t=None) -> np.ndarray:
        r"""Single layer of ``q n + t`` (``t`` tangential or None) at the nodes, (N, 3).

        Free part: Zinchenko's subtraction for ``q n``; vertex rule plus the Duffy
        self-correction for ``t``.  Image part (wall only): ``q`` subtracted at the
        node nearest the image point, or its Gaussian average there
        (``image_width2``); the near-wall upsampling for ``t``.
        """
        if self.wall:
            if np.min(s.points[:, 2]) <= 0.0:
                raise ParameterError(f"a node is at height {np.min(s.points[:, 2]):.3g}: with "
                                     "a wall every node must be above z = 0")
            q_ref = q[s.nearest_image] if self.image_width2 is None else \
                K.smooth_image_average(s.points, s.weights, q, self.image_width2)
            u = K.blake_single_layer_normal(s.points, s.normals, s.weights, q, q_ref)
        else:
            u = K.stokeslet_normal(s.points, s.normals, s.weights, q)
        if t is not None:
            u += K.stokeslet_vector(s.points, s.weights, t)
            u += K.stokeslet_self_correction(s.points, s.faces, s.vf_ptr, s.vf_idx, t,
                                             K.DUFFY_T, K.DUFFY_W)
        if self.wall:
            if t is not None:
                u += K.blake_image_vector(s.points, s.weights, t)
                if self.near_wall:
                    # only the unsubtracted part needs it: the subtracted normal part is
                    # accurate to 0.5% (642 nodes) down to gap 0.01 (book/three-d-solver.md)
                    zero = np.zeros(s.points.shape[0])
                    u += K.blake_image_near_correction(s.points, s.faces, s.face_size,
                                                       s.normals, zero, zero, t, self.reach,
                                                       self.alpha, self.m_max)
        return u

    # ------------------------------------------------------------------ double layer
    def double_layer_operator(self, s: SurfaceData):
        r"""The double layer ``D`` as a function ``u (N, 3) -> D[u] (N, 3)``.

        Free space: :func:`kernels.stresslet_double_layer` (constant-density
        subtraction, :math:`D[c] = c/2`).  With the wall, plus Blake's image stresslet,
        regular on a surface above the wall, with ``u`` at the node nearest each image
        point subtracted (the image double layer of any rigid-body motion vanishes);
        both in one pass, :func:`kernels.blake_double_layer`.
        """
        if not self.wall:
            return lambda u: K.stresslet_double_layer(s.points, s.normals, s.weights, u)
        if np.min(s.points[:, 2]) <= 0.0:
            raise ParameterError(f"a node is at height {np.min(s.points[:, 2]):.3g}: with "
                                 "a wall every node must be above z = 0")

        def dl(u):
            # one fused pass (== stresslet_double_layer + reference blake_image_double_layer)
            return K.blake_double_layer(s.points, s.normals, s.weights, u,
                                        s.nearest_image)
        return dl

    def solve_second_kind(self, s: SurfaceData, rhs: np.ndarray) -> np.ndarray:
        r"""Solve :math:`u - 2\tilde\kappa\,\mathcal D[u] = \mathrm{rhs}` by GMRES
        (``D`` with Blake's image stresslet when there is a wall).

        Raises :class:`~vesiclekit.errors.StepFailure` when GMRES does not converge (a
        shape the stepper should retry with a smaller step)."""
        n = s.points.shape[0]
        two_kt = 2.0 * self.kappa_tilde
        dl = self.double_layer_operator(s)

        def mv(x):
            u = np.ascontiguousarray(x.reshape(n, 3))
            return (u - two_kt * dl(u)).ravel()
        op = LinearOperator((3 * n, 3 * n), matvec=mv, dtype=float)
        count = [0]

        def cb(_):
            count[0] += 1
        b = rhs.ravel()
        x, info = gmres(op, b, x0=b.copy(), rtol=self.tol, atol=0.0, restart=60,
                        maxiter=20, callback=cb, callback_type="pr_norm")
        if info != 0:
            raise StepFailure(f"double-layer GMRES did not converge (info {info}) for "
                              f"viscosity_ratio = {self.viscosity_ratio:g}")
        self.last_iterations = count[0]
        return x.reshape(n, 3)

    # ------------------------------------------------------------------ public
    def velocity(self, geom, f, mesh=None) -> np.ndarray:
        r"""Node velocities (N, 3) for the traction ``f`` on ``geom``.

        Parameters
        ----------
        geom : 3D geometry
            ``points, normals, weights`` (1/3-area vertex rule) and ``mesh``.
        f : Traction, (N,) or (N, 3) array
            Force per area on the fluid, in the unit-g0 form (the dynamics passes
            ``f / g0``).
        mesh : TriMesh, optional
            When ``geom`` has no ``.mesh``.
        """
        s = self._surface(geom, mesh)
        q, t = split_traction(f, s.normals)
        u = self.single_layer(s, q, t)
        if self.double_layer:
            u = self.solve_second_kind(s, u)
        return u


# ============================================================================ validation problems
def _gmres(op_fun, b, tol, maxiter=200):
    nn = b.size
    op = LinearOperator((nn, nn), matvec=op_fun, dtype=float)
    x, info = gmres(op, b, rtol=tol, atol=0.0, restart=120, maxiter=maxiter)
    if info != 0:
        raise StepFailure(f"GMRES did not converge (info {info})")
    return x


def rigid_sphere_drag(mesh, geom, solver: TriStokes, velocity=(0.0, 0.0, -1.0),
                      tol: float = 1e-8) -> float:
    r"""Drag ratio :math:`F/(6\pi\mu a U)` of a rigid body translating with ``velocity``.

    Solves the first-kind equation :math:`\mathrm{SL}[f] = V` for the traction
    vector ``f`` (3N unknowns) by GMRES.  Its null space ``f = c n`` (a uniform
    pressure moves nothing) is removed by adding :math:`n\,\langle f\cdot n\rangle`
    to the operator.  In the unit normalisation (viscosity 1/2) the Stokes drag
    is :math:`3\pi a U`, so the ratio is :math:`F\cdot\hat V/(3\pi |V|)` for ``a = 1``
    (``F`` the force the body exerts on the fluid, along its motion).
    Requires ``viscosity_ratio = 1`` in ``solver`` (single layer only).
    """
    if solver.double_layer:
        raise ParameterError("rigid_sphere_drag uses the single layer: pass a solver with "
                             "viscosity_ratio = 1")
    s = surface_data(geom, mesh)
    n = s.points.shape[0]
    V = np.asarray(velocity, dtype=float)
    area = s.weights.sum()

    def op(x):
        f = x.reshape(n, 3)
        q = np.einsum("ij,ij->i", f, s.normals)
        t = np.ascontiguousarray(f - q[:, None] * s.normals)
        u = solver.single_layer(s, np.ascontiguousarray(q), t)
        u += s.normals * (np.dot(q, s.weights) / area)
        return u.ravel()
    b = np.tile(V, n)
    f = _gmres(op, b, tol).reshape(n, 3)
    F = f.T @ s.weights
    Vn = np.linalg.norm(V)
    return float(np.dot(F, V) / Vn / (3.0 * math.pi * Vn))


def drop_drag(mesh, geom, solver: TriStokes, tol: float = 1e-8) -> float:
    r"""Drag ratio :math:`F/(6\pi\mu a U)` of a drop held spherical, moving down at U = 1.

    The membrane force is normal, ``f = q n``; ``q`` is found from
    :math:`u[q]\cdot n = V\cdot n` (the shape is kept), with ``u[q]`` the single
    layer (``lambda = 1``) or the solution of the second-kind equation.  The
    null space ``q = const`` is removed by adding :math:`\langle q\rangle`.
    In the unit normalisation :math:`F_{dim}/(\mu(1+\lambda)) = \int q n\, dS`, so
    the ratio is :math:`-(1+\lambda) F_z / (6\pi)`; it is
    :math:`(2+3\lambda)/(3(1+\lambda))` for a free drop (Hadamard-Rybczynski).
    """
    s = surface_data(geom, mesh)
    area = s.weights.sum()
    V = np.array([0.0, 0.0, -1.0])

    def op(q):
        q = np.ascontiguousarray(q)
        u = solver.single_layer(s, q)
        if solver.double_layer:
            u = solver.solve_second_kind(s, u)
        return np.einsum("ij,ij->i", u, s.normals) + np.dot(q, s.weights) / area
    b = s.normals @ V
    q = _gmres(op, b, tol)
    Fz = float(np.dot(q * s.normals[:, 2], s.weights))
    return -(1.0 + solver.viscosity_ratio) * Fz / (6.0 * math.pi)


def centroid_velocity(geom, u) -> np.ndarray:
    r"""Velocity of the volume centroid, :math:`\dot x_c = \frac{1}{V}\int_S x\,(u\cdot n)\, dS`
    minus :math:`x_c \dot V / V`, evaluated with the vertex rule and normalised by the
    same rule's :math:`\int x_k n_k dS` so that a rigid translation is recovered exactly."""
    p = np.asarray(geom.points)
    n = np.asarray(geom.normals)
    w = np.asarray(geom.weights)
    un = np.einsum("ij,ij->i", u, n)
    xc = p.T @ w / w.sum()
    d = p - xc
    num = d.T @ (un * w)
    den = np.einsum("ij,ij,j->i", d.T, n.T, w)
    return num / den
