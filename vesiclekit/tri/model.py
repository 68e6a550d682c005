r"""The 3D vesicle model: a triangulated membrane driven by the wall-bounded Stokes solver.

State: the flattened vertex positions ``y = x.ravel()`` (N x 3).  Each evaluation

1. builds the geometry of the current mesh (:func:`vesiclekit.tri.geometry.surface_geometry`),
2. computes the membrane traction of the scene's terms
   (:func:`vesiclekit.physics.tractions.membrane_traction`, uniform Evans-Rawicz
   tension recomputed from the current area), divided by ``g0`` (unit-g0 form),
3. solves for the velocity with :class:`vesiclekit.tri.solver.TriStokes`,
4. moves the nodes with :math:`\dot x_i = (u_i\cdot n_i - \bar u_n)\, n_i + V_i`,
   where :math:`\bar u_n = \sum_j (u_j\cdot n_j) w_j / A` removes the discrete
   volume flux (the continuum flux is zero) and :math:`V` is Zinchenko's passive
   tangential stabilisation (:mod:`vesiclekit.tri.stabilize`).

``correct`` restores the initial volume (a uniform normal shift
:math:`\delta = (V_0 - V)/A`) when it drifts by more than 1e-7.  The scene is
honoured exactly: no wall -> free-space kernels only (Blake's are never
compiled), no charge -> no electrostatics, :math:`\lambda = 1` -> no double
layer.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.dynamics.events import ContactError
from vesiclekit.errors import ParameterError, check_int
from vesiclekit.physics.tractions import membrane_traction
from vesiclekit.shapes import rotation_about_x
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import TriMesh, icosphere
from vesiclekit.tri.solver import TriStokes, centroid_velocity
from vesiclekit.tri.stabilize import PassiveStabilizer

DEFAULT_RESOLUTION = 3


def initial_mesh(scene, level: int) -> TriMesh:
    r"""The starting membrane: icosphere of ``level`` mapped to the scene's shape.

    For ``reduced_volume < 1`` a spheroid of that reduced volume and area
    :math:`4\pi` (semi-axis ``a`` along its symmetry axis, ``b`` across,
    :attr:`Scene.axes`), its axis tilted by ``scene.tilt_deg`` from the vertical
    about the x axis; centre at ``scene.start_height``.
    """
    sphere = icosphere(level)
    v = sphere.vertices.copy()
    if scene.reduced_volume < 1.0:
        a, b = scene.axes
        v = v * np.array([b, b, a])
        v = v @ rotation_about_x(scene.tilt_deg).T
    v[:, 2] += scene.start_height
    return sphere.with_vertices(v)


class TriModel:
    """The model protocol of ``vesiclekit.dynamics`` for a triangulated vesicle.

    Parameters
    ----------
    scene : vesiclekit.scene.Scene
    resolution : int or None
        Icosphere level (3: 642 nodes, the paper's mesh); None -> 3.
    geometry_method : str
        Passed to :func:`surface_geometry`.  Default "jet-cotan": jet-fitted n, H, K
        with the cotangent Laplacian of H.  The converging "jet" Lap_s H stencil is
        indefinite (on the level-3 icosphere 91 of its 642 eigenvalues are positive, up
        to +186, also after symmetrising with the vertex areas), so the linearised jet
        bending flow has growing mesh modes (+27.6 per t0 at level 3, +3.4 at level 2);
        the cotangent Laplacian is symmetric negative semi-definite with respect to the
        mixed areas, and jet-cotan's linearised flow only decays (largest real part
        -0.08, the rigid modes).  It is also more accurate than the paper's "meyer"
        (paper-charged, level 3: equilibrium gap +0.04% from the axisymmetric model
        against +0.24%; book/three-d-solver.md).
    stabilize : bool
        Add Zinchenko's passive tangential velocities.
    """

    preferred_integrator = "ros34s"   # stiff: vesiclekit.dynamics.rosenbrock_frozen

    def __init__(self, scene, resolution: int | None = None, *, geometry_method: str = "jet-cotan",
                 stabilize: bool = True):
        self.scene = scene
        self.resolution = DEFAULT_RESOLUTION if resolution is None else \
            check_int("resolution", resolution, ge=1, le=5)
        self.terms = scene.terms()
        self.g0 = float(self.terms.g0)
        self.solver = TriStokes(wall=self.terms.wall,
                                viscosity_ratio=self.terms.viscosity_ratio)
        self.geometry_method = geometry_method
        self.mesh0 = initial_mesh(scene, self.resolution)
        if self.terms.wall and self.mesh0.vertices[:, 2].min() <= 0:
            raise ParameterError(f"start.height = {scene.start_height:g}: the starting mesh "
                                 "crosses the wall")
        g = self.geometry(self.mesh0.vertices.ravel())
        self.area0 = float(g.area)
        self.volume0 = float(g.volume)
        self.stabilizer = PassiveStabilizer(self.mesh0.edges) if stabilize else None
        self.n_rhs = 0
        self._cache = None          # (y, geometry, traction, velocity, dydt)
        self._stiff_vector = None   # warm start of the power iteration (stiffest_rate)
        self.worst_quality = self.quality(self.mesh0.vertices.ravel())

    # ------------------------------------------------------------------ pieces
    def geometry(self, y):
        """Surface geometry of the state ``y``."""
        return surface_geometry(self.mesh0.with_vertices(np.asarray(y).reshape(-1, 3)),
                                self.geometry_method)

    def quality(self, y) -> dict:
        """Mesh quality of the state: minimum angle (deg) and edge-length ratio max/min."""
        q = self.mesh0.with_vertices(np.asarray(y).reshape(-1, 3)).quality()
        return {"min_angle_deg": q["min_angle_deg"], "edge_ratio": q["edge_ratio"]}

    def _evaluate(self, y):
        y = np.asarray(y, dtype=float)
        c = self._cache
        if c is not None and c[0].shape == y.shape and np.array_equal(c[0], y):
            return c
        geom = self.geometry(y)
        traction = membrane_traction(geom, self.terms, self.area0).scaled(1.0 / self.g0)
        u = self.solver.velocity(geom, traction)
        un = np.einsum("ij,ij->i", u, geom.normals)
        un = un - np.dot(un, geom.weights) / geom.area        # no discrete volume flux
        dx = un[:, None] * geom.normals
        if self.stabilizer is not None:
            dx = dx + self.stabilizer.tangential_velocity(geom.points, geom.normals, un)
        self.n_rhs += 1
        self._cache = (y.copy(), geom, traction, u, dx.ravel(), np.abs(un))
        return self._cache

    # ------------------------------------------------------------------ protocol
    def initial_state(self) -> np.ndarray:
        return self.mesh0.vertices.ravel().copy()

    def rhs(self, t, y) -> np.ndarray:
        """Node velocities ``(u.n) n + V`` (flattened)."""
        return self._evaluate(y)[4].copy()

    def node_speed(self, f) -> np.ndarray:
        """Physical node speeds ``|u.n|`` for the equilibrium test: the tangential
        stabilisation velocities only redistribute nodes and never stop exactly."""
        c = self._cache
        f = np.asarray(f, dtype=float).ravel()
        if c is not None and c[4].shape == f.shape and np.array_equal(c[4], f):
            return c[5]
        return np.linalg.norm(f.reshape(-1, 3), axis=1)

    def diagnostics(self, t, y) -> dict:
        _, geom, traction, u, dx, _ = self._evaluate(y)
        # from the node motion (volume flux removed), not the raw fluid velocity: the
        # discrete flux would show up as a spurious centroid drift of ~1e-4 at equilibrium
        vc = centroid_velocity(geom, dx.reshape(-1, 3))
        q = self.quality(y)
        for k, worst in (("min_angle_deg", min), ("edge_ratio", max)):
            self.worst_quality[k] = worst(self.worst_quality[k], q[k])
        A, V = float(geom.area), float(geom.volume)
        return {"centroid_height": float(geom.centroid[2]), "velocity": float(vc[2]),
                "gap": float(geom.min_height), "area_strain": (A - self.area0) / self.area0,
                "tension": float(traction.sigma),
                "reduced_volume": 6.0 * math.sqrt(math.pi) * V / A ** 1.5,
                "volume_error": (V - self.volume0) / self.volume0, **q}

    def remesh(self, y):
        return y

    def correct(self, y):
        """Restore the initial volume by a uniform normal shift when it drifts > 1e-7."""
        geom = self.geometry(y)
        dv = self.volume0 - float(geom.volume)
        if abs(dv) <= 1e-7 * self.volume0:
            return y
        x = geom.points + (dv / geom.area) * geom.normals
        return x.ravel()

    def shape(self, y) -> np.ndarray:
        return np.asarray(y, dtype=float).reshape(-1, 3).copy()

    def check(self, y) -> None:
        """Raise ValueError on NaN, ContactError when a node reaches the wall."""
        y = np.asarray(y, dtype=float)
        if not np.all(np.isfinite(y)):
            raise ValueError(f"3D state holds {int(np.count_nonzero(~np.isfinite(y)))} "
                             "non-finite coordinate(s)")
        if self.terms.wall:
            z = y.reshape(-1, 3)[:, 2]
            if z.min() <= 0.0:
                raise ContactError(gap=float(z.min()),
                                   detail=f"node {int(np.argmin(z))} of {z.size} (3D model)")

    def extra_saved(self) -> dict:
        return {"faces": np.asarray(self.mesh0.faces)}

    def stiffest_rate(self, y, *, rtol: float = 1e-3, max_iter: int = 50) -> float:
        r"""Largest decay rate :math:`|\lambda_{max}|` (1/t0) of the linearised normal motion.

        Power iteration on the Jacobian-vector product of the normal node velocity,
        :math:`J v \approx (\mathbf F_n(\mathbf y + \epsilon v) - \mathbf F_n(\mathbf y))/\epsilon`
        with :math:`|v| = 1`, :math:`\epsilon = 10^{-6}`, until :math:`|Jv|` changes by
        less than ``rtol`` (50 rhs the first time, ~4 when warm started from the previous
        call's vector).
        :math:`\mathbf F_n` is the rhs without the tangential stabilisation, which only
        slides nodes along the surface (and whose CG tolerance would be noise at this
        :math:`\epsilon`).  On paper-charged (level 3) the dominant eigenvalue is real and
        negative: -121 on the starting sphere, ~-162 pressed against the wall.
        """
        y = np.asarray(y, dtype=float).ravel()
        stab, self.stabilizer = self.stabilizer, None
        try:
            f0 = self._evaluate(y)[4]
            v = self._stiff_vector
            if v is None or v.shape != y.shape:
                v = np.random.default_rng(12345).standard_normal(y.size)
            v = v / np.linalg.norm(v)
            eps = 1e-6
            lam = 0.0
            for it in range(max_iter):
                w = (self._evaluate(y + eps * v)[4] - f0) / eps
                lam_new = float(np.linalg.norm(w))
                if not math.isfinite(lam_new) or lam_new == 0.0:
                    raise ValueError("stiffest_rate: the linearised rhs is not finite/zero")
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
        which the node speeds never fall (measured: 2.6e-3 R0/t0 at dt = 0.01232 =
        2/162).  At :math:`z = -1.6`, :math:`R = 0.68`: the mode decays in a few steps.
        ``vesiclekit.dynamics.simulate`` uses this as ``dt_max`` of explicit adaptive
        integrators, refreshed every 100 steps; it is conservative for rk32 and rk54,
        whose real-axis stability limits are z = -2.51 and -3.31.
        """
        return safety * 2.0 / self.stiffest_rate(y)

    def stable_dt(self, y) -> float:
        r"""Fixed RK2 step: the bending relaxation time of the shortest edge,
        :math:`\Delta t = 0.5\, g_0\, (\ell_{min}/\pi)^3` (bending tractions scale
        like :math:`k^4`, the Stokes mobility like :math:`1/k`, and tractions are
        divided by :math:`g_0`)."""
        lmin = float(self.mesh0.with_vertices(np.asarray(y).reshape(-1, 3)).edge_lengths().min())
        return 0.5 * self.g0 * (lmin / math.pi) ** 3

    # ------------------------------------------------------------------ stiff integrator
    def jacobian(self, t, y):
        r"""Frozen-mobility Jacobian of the normal motion,
        :math:`J = \mathcal N\, P S L_q\, \mathcal N^T`
        (:class:`vesiclekit.tri.implicit.NormalLinearisation`): the linearised bending,
        tension, gravity and electrostatic tractions times the single layer frozen at
        ``y``.  One N x N kernel matrix (~0.05 s at 642 nodes); dense only when asked
        (``np.asarray``), its shifted systems are N x N."""
        from vesiclekit.tri.implicit import normal_linearisation
        return normal_linearisation(self, np.asarray(y, dtype=float).ravel())

    def _colouring(self):
        """Node colouring for the coloured finite differences of the traction (fixed mesh
        connectivity: computed once)."""
        c = getattr(self, "_colour_cache", None)
        if c is None or c[0].size != self.mesh0.n_vertices:
            from vesiclekit.tri.implicit import dependency_colouring
            c = self._colour_cache = dependency_colouring(self.mesh0)
        return c
