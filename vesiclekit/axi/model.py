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
Remeshing (``remesh``)
    between steps the nodes are redistributed
    (:meth:`~vesiclekit.axi.meridian.Meridian.redistribute`) when the wanted
    distribution has moved: equal arclength far from the wall, clustered at
    the point of smallest gap near it, with a cluster width set by the gap
    and the Debye length (:meth:`AxiModel.cluster_parameters`).
Volume (``correct``)
    the mean-free normal velocity conserves the volume to the quadrature
    error; ``correct`` then removes the remaining drift exactly by a uniform
    normal displacement :math:`\delta = (V_0 - V)/A` whenever
    :math:`|V - V_0|/V_0 > 10^{-12}`, so ``volume_error`` stays below 1e-10.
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
    differences of the rhs (6 rhs).  Measured on ``stiff-drop`` at h = 1.8
    (ros34, dt = 0.04): error estimate 0.051 with the frozen J, 0.0044 with the
    correction, 0.0044 with the full central-difference Jacobian.
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, check_finite_array, check_int
from ..physics.energy import membrane_energy
from ..physics.tractions import membrane_traction
from .meridian import Meridian, spectral_matrices
from .solver import AxiStokes

#: meridian nodes when neither the caller nor the scene gives a resolution
DEFAULT_RESOLUTION = 49


class AxiModel:
    r"""A vesicle on the axis normal to the wall, for :mod:`vesiclekit.dynamics`.

    Parameters
    ----------
    scene : vesiclekit.scene.Scene
        Must have ``tilt_deg = 0`` (the axisymmetric model keeps the axis vertical).
    resolution : int or None
        Number of meridian nodes (None: ``DEFAULT_RESOLUTION``).
    """


    def __init__(self, scene, resolution: int | None = None, solver: AxiStokes | None = None):
        if getattr(scene, "tilt_deg", 0.0):
            raise ParameterError(f"tilt_deg = {scene.tilt_deg:g} is not allowed with the axi "
                                 "solver: must be 0 (use --solver 3d for tilted vesicles)")
        self.scene = scene
        self.terms = scene.terms()
        N = DEFAULT_RESOLUTION if resolution in (None, 0) else \
            check_int("resolution", resolution, ge=9)
        self.N = N
        self.resolution = N
        self.g0 = float(self.terms.g0)
        self.solver = solver if solver is not None else AxiStokes(
            wall=self.terms.wall, viscosity_ratio=self.terms.viscosity_ratio)
        #: largest extra node density at the wall: clustering takes nodes from the top
        #: of the vesicle, and beyond about 3 the rest of the shape is under-resolved
        self.max_cluster = 3.0
        es = self.terms.electrostatics
        self.kappa_ie = None if es is None else float(es.kappa_ie)
        a, b = scene.axes
        geom = Meridian.spheroid(N, a, b, scene.start_height)
        c, w = self.cluster_parameters(geom)
        geom = geom.redistribute(cluster=c, cluster_width=w)
        self._y0 = geom.points.ravel().copy()
        self.area0 = geom.area
        self.volume0 = geom.volume
        self._cache_key = None
        self._cache = None
        self.nrhs = 0
        self.tangential_rate = 1.0

    # -- protocol ----------------------------------------------------------------------
    def initial_state(self) -> np.ndarray:
        """Meridian nodes of the starting shape (sphere, or the spheroid of the
        scene's reduced volume and area 4 pi, axis vertical), flattened."""
        return self._y0.copy()

    def geometry(self, y) -> Meridian:
        """The :class:`Meridian` of a state."""
        return Meridian(np.asarray(y, dtype=float).reshape(self.N, 2))

    def _evaluate(self, y):
        key = np.asarray(y, dtype=float).tobytes()
        if key == self._cache_key:
            return self._cache
        g = self.geometry(y)
        if self.terms.wall and g.min_height <= 0:
            # a trial stage that dips into the wall: the run loop rejects it and shrinks dt
            from vesiclekit.dynamics.events import ContactError
            raise ContactError(gap=g.min_height, detail="a trial state of the axi model "
                               "crossed the wall")
        tr = membrane_traction(g, self.terms, self.area0).scaled(1.0 / self.g0)
        u = self.solver.velocity(g, tr)
        un = np.sum(u * g.normals, axis=1)
        un_mean = g.integrate(un) / g.area
        V = self._node_velocity(g, un - un_mean)
        out = (g, tr, u, un, V)
        self._cache_key, self._cache = key, out
        return out

    def _tangential_matrix(self, g):
        r"""Matrix ``B`` with ``v_t = B u_n`` (the arclength-preserving tangential field)."""
        S = g._S
        n = g.n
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

    def _restoring_tangential(self, g):
        r"""Tangential velocity that damps grid-scale irregularity of the node spacing.

        :math:`\partial_s v_t = -\beta\,\mathcal{H}[\ln s'] + C`, with
        :math:`\mathcal H` the high-pass filter :math:`1 - e^{-(2k/n)^8}` on the
        cosine coefficients of :math:`\ln s'` and :math:`C` such that
        :math:`v_t(L) = 0`.  Without it the parametrisation is neutral (a
        tangential shift of the nodes does not change the shape), so step
        errors pile up into a node-to-node sawtooth; with it they decay at the
        rate ``tangential_rate`` (:math:`\beta`, per t0).  The smooth part of the
        distribution (set by :meth:`remesh`) is left alone.
        """
        S = g._S
        n = g.n
        k = S["kc"]
        c = S["Aeven"] @ np.log(g.ds_dt)
        hp = c * (1.0 - np.exp(-(2.0 * k / n) ** 8))
        HP = S["Ccos"] @ hp
        sp = g.ds_dt
        G = -self.tangential_rate * HP * sp
        a = S["Aeven"] @ G
        a[0] = 0.0  # the constant C: v_t vanishes at both poles
        return S["Sint"] @ a[1:]

    def _node_velocity(self, g, un):
        vt = self._tangential_matrix(g) @ un + self._restoring_tangential(g)
        tau = np.column_stack([g.normals[:, 1], -g.normals[:, 0]])
        V = un[:, None] * g.normals + vt[:, None] * tau
        V[0, 1] = V[-1, 1] = 0.0
        return V

    def rhs(self, t, y) -> np.ndarray:
        """Node velocities: normal velocity (mean-free) plus the tangential field."""
        self.nrhs += 1
        return self._evaluate(y)[4].ravel().copy()

    def diagnostics(self, t, y) -> dict:
        """centroid_height, velocity, gap, area_strain, tension, reduced_volume, volume_error."""
        g, tr, u, un, V = self._evaluate(y)
        xc = g.centroid[0]
        vel = g.integrate((g.height - xc) * un) / g.volume
        return {"centroid_height": float(xc), "velocity": float(vel),
                "gap": float(g.min_height), "area_strain": float((g.area - self.area0) / self.area0),
                "tension": float(tr.sigma), "reduced_volume": float(g.reduced_volume),
                "volume_error": float((g.volume - self.volume0) / self.volume0),
                "energy": membrane_energy(g, self.terms, self.area0)["total"]}

    def shape(self, y) -> np.ndarray:
        """The meridian (N, 2): columns x (height), sigma (distance from the axis)."""
        return np.asarray(y, dtype=float).reshape(self.N, 2).copy()

    def check(self, y) -> None:
        """Raise on NaN (ValueError) or when the membrane touches/crosses the wall (ContactError)."""
        from vesiclekit.dynamics.events import ContactError
        y = np.asarray(y, dtype=float)
        if not np.all(np.isfinite(y)):
            bad = int(np.count_nonzero(~np.isfinite(y)))
            raise ValueError(f"AxiModel state holds {bad} non-finite value(s) (NaN or inf): "
                             "the meridian nodes must be finite")
        if not self.terms.wall:
            return
        p = y.reshape(self.N, 2)
        gap = float(p[:, 0].min())
        if gap > 0:
            gap = self.geometry(y).min_height
        if gap <= 0:
            j = int(np.argmin(p[:, 0]))
            raise ContactError(gap=gap, detail=f"meridian node {j} of {self.N} at "
                               f"sigma = {p[j, 1]:.3g} R0 reached the wall z = 0")

    def extra_saved(self) -> dict:
        """The parameter values of the nodes (saved once)."""
        return {"meridian_t": spectral_matrices(self.N)["t"].copy(),
                "area0": np.array(self.area0), "volume0": np.array(self.volume0)}

    # -- remeshing and volume ------------------------------------------------------------
    def cluster_parameters(self, g: Meridian):
        r"""Wanted node clustering ``(cluster, width)`` for the current shape.

        The width is the lateral size of the near-wall zone of a sphere at this
        gap, :math:`w = \sqrt{2(g + 6/\kappa_{ie})}` (lubrication and the
        electrostatic layer), clipped to [0.04, 1]; the extra density puts
        about 12 node spacings across it, up to ``max_cluster`` (3).  No wall or a gap above 1: equal
        arclength.
        """
        if not self.terms.wall:
            return 0.0, 1.0
        gap = g.min_height
        if gap > 1.0:
            return 0.0, 1.0
        extra = 0.0 if self.kappa_ie is None else 6.0 / self.kappa_ie
        w = float(np.clip(math.sqrt(2.0 * (max(gap, 0.0) + extra)), 0.04, 1.0))
        spacing = g.length / g.n
        c = float(np.clip(spacing / (w / 12.0) - 1.0, 0.0, self.max_cluster))
        return c, w

    def remesh(self, y) -> np.ndarray:
        """Redistribute the nodes when they have drifted from the wanted distribution."""
        g = self.geometry(y)
        c, w = self.cluster_parameters(g)
        new = g.redistribute(cluster=c, cluster_width=w)
        s_old = g.arclength
        s_new = new.arclength
        spacing = np.diff(s_new)
        local = np.minimum(np.concatenate([spacing, spacing[-1:]]),
                           np.concatenate([spacing[:1], spacing]))
        if np.max(np.abs(s_old - s_new) / local) < 0.3:
            return y
        return new.points.ravel().copy()

    def correct(self, y) -> np.ndarray:
        r"""Restore the volume by a uniform normal displacement :math:`(V_0 - V)/A`."""
        g = self.geometry(y)
        err = (g.volume - self.volume0) / self.volume0
        if abs(err) <= 1e-12:
            return y
        p = g.points.copy()
        for _ in range(3):
            delta = (self.volume0 - g.volume) / g.area
            p = g.points + delta * g.normals
            p[0, 1] = p[-1, 1] = 0.0
            g = Meridian(p)
            if abs(g.volume - self.volume0) <= 1e-14 * self.volume0:
                break
        return p.ravel().copy()

    # -- helpers for the integrators -------------------------------------------------------
    def stable_dt(self, y) -> float:
        r"""An explicit step that the bending mode at the finest spacing tolerates.

        A normal traction :math:`2k^4\delta/g_0` with the plane-Stokeslet
        mobility :math:`1/(2k)` relaxes at the rate :math:`k^3/g_0`;
        :math:`k = \pi/\Delta s_{min}`.
        """
        g = self.geometry(y)
        ds = float(np.min(np.diff(g.arclength)))
        k = math.pi / ds
        rate = k**3 / self.g0
        es = self.terms.electrostatics
        if es is not None:
            rate += 0.25 * es.psi_ie * es.kappa_ie / (self.g0 * k)
        return 0.5 / rate

    def jacobian(self, t, y) -> np.ndarray:
        r"""Frozen-mobility Jacobian :math:`R\,\mathcal S\,\partial f/\partial y` (module docstring)."""
        y = np.asarray(y, dtype=float)
        g = self.geometry(y)
        N = self.N
        base = membrane_traction(g, self.terms, self.area0).scaled(1.0 / self.g0).total(g.normals)
        dF = np.empty((2 * N, y.size))
        scale = 1e-7 * max(1.0, float(np.max(np.abs(y))))
        for j in range(y.size):
            if j in (1, 2 * N - 1):  # sigma at the poles is pinned to the axis
                dF[:, j] = 0.0
                continue
            yp = y.copy()
            yp[j] += scale
            gp = self.geometry(yp)
            Fp = membrane_traction(gp, self.terms, self.area0).scaled(1.0 / self.g0).total(gp.normals)
            dF[:, j] = (Fp - base).ravel() / scale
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
        J = R @ M @ dF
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
            JQ[:, i] = (self._evaluate(y + e * Q[:, i])[4].ravel()
                        - self._evaluate(y - e * Q[:, i])[4].ravel()) / (2.0 * e)
        return J + (JQ - J @ Q) @ Q.T
