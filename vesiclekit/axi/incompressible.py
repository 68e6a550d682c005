r"""A locally area-incompressible membrane on the meridian: the tension field.

The membrane of :class:`~vesiclekit.physics.tension.IncompressibleMembrane` carries a
tension field :math:`\gamma(t)`, one unknown per meridian node, the Lagrange
multiplier of local area conservation.  Every membrane element keeps its share of
the area; the only dilation allowed is the uniform one that the undulation reservoir
(Evans-Rawicz) takes up:

.. math:: \nabla_s\cdot\mathbf u = D \equiv \frac{1}{A}\frac{dA}{dt}
          \quad\text{on the membrane},\qquad
          \langle\gamma\rangle = \frac1A\int_S\gamma\,dS = \Sigma(\alpha),

:math:`\Sigma(\alpha)` the Evans-Rawicz tension of the current area strain.

Why the mean comes from the reservoir
    A uniform tension on a sphere is a uniform normal pressure
    :math:`-2\gamma H\,\mathbf n`, which drives no flow (the single layer of
    :math:`\mathbf n` vanishes on any closed surface): the uniform part of
    :math:`\gamma` is in the null space of the Stokes map on a quasi-sphere, and the
    constraint cannot fix it.  The reservoir does: its law gives the mean, and the
    constraint the variation about it.  With excess area (a deflated vesicle) the
    reservoir still stores or releases area uniformly over the membrane (the
    thermal undulations are spread over it), so the allowed dilation stays uniform;
    :math:`D` is then an unknown of the solve (the rate at which the flow asks the
    reservoir for area), not zero.  Requiring :math:`\nabla_s\cdot\mathbf u = 0`
    instead would freeze the area at :math:`A_0` and make the mean tension a free
    multiplier, discarding Eq. 6.

Traction of the field
    The membrane force of a tension field, in the sign convention of
    :mod:`vesiclekit.physics.tractions` (force per area on the fluid, outward
    normal, :math:`H > 0` on a sphere), is

    .. math:: \mathbf f_\gamma = \nabla_s\cdot(\gamma\mathbf P)
              = -2\gamma H\,\mathbf n + \partial_s\gamma\,\boldsymbol\tau,

    :math:`\boldsymbol\tau = (x', \sigma')/s'` the meridian tangent.  The mean
    :math:`\Sigma` is already in the scene's traction (the ``Tension`` force);
    the solve adds the mean-free part :math:`\gamma' = \gamma - \Sigma`.

The solve
    The velocity is linear in the field: :math:`\mathbf u = \mathbf u_0 +
    \mathcal M T\gamma'`, with :math:`\mathbf u_0` the velocity of the scene's
    traction, :math:`T` the field-to-traction map (:func:`tension_traction_matrix`)
    and :math:`\mathcal M` the mobility of the Stokes solver
    (:func:`mobility_matrix`: the single layer, and for :math:`\lambda\ne1` the
    second-kind operator :math:`(I - 2\tilde\kappa\mathcal D)^{-1}\mathcal S`).
    With :math:`\mathrm{Div}` the discrete surface divergence
    (:func:`surface_divergence_matrix`) and :math:`w` the surface weights, the
    bordered system

    .. math:: \begin{pmatrix} \mathrm{Div}\,\mathcal M T & -\mathbf 1 \\
                              w^T & 0\end{pmatrix}
              \begin{pmatrix}\gamma' \\ D\end{pmatrix} =
              \begin{pmatrix} -\mathrm{Div}\,\mathbf u_0 \\ 0\end{pmatrix}

    is solved densely at each evaluation (:class:`TensionField`, on the field's
    cosine modes below the highest one).

The rigid sphere (the validation case)
    A sphere of radius :math:`a` under the gravity jump
    :math:`-g_0(x - x_c)\mathbf n` (:math:`x - x_c = a\cos\theta`, :math:`\theta`
    from the upward axis) moves as a rigid body when its membrane cannot flow.
    Outside, a translating sphere feels the uniform Stokes traction
    :math:`\mathbf c`; inside, the fluid moves rigidly under a uniform pressure.
    The membrane balance :math:`-g_0 a\cos\theta\,\mathbf n - 2\gamma'\mathbf n/a +
    a^{-1}\partial_\theta\gamma'\,\mathbf e_\theta = \mathbf c` (plus a uniform
    pressure) is solved by :math:`\gamma' = \Gamma\cos\theta`: the tangential part
    gives :math:`\Gamma = c\,a`, the normal one :math:`c = -g_0 a/3`, so

    .. math:: \gamma'(\theta) = -\frac{g_0 a^2}{3}\cos\theta,

    larger at the bottom than at the top, and the drag :math:`4\pi a^2 c = -g_0V`
    balances the weight: the sphere settles at the Stokes speed
    :math:`U = \frac29(1+\lambda)` (units :math:`R_0/t_0`) whatever :math:`\lambda`,
    against Hadamard-Rybczynski's :math:`\frac23(1+\lambda)^2/(2+3\lambda)` for the
    mobile (uniform-tension) membrane.

Node motion
    The membrane's tangential velocity is physical now (it is what the constraint
    acts on), but the shape evolves by the normal velocity alone: the nodes keep
    moving with the normal velocity plus the model's own tangential field
    (arclength-keeping and restoring, :mod:`vesiclekit.axi.model`), so they stay
    well spaced whatever the membrane's flow; the material points slide along the
    meridian relative to the nodes at :func:`material_drift`.
"""
from __future__ import annotations

import numpy as np

from .meridian import Meridian
from .solver import AxiStokes


def _derivative_matrices(g: Meridian):
    r"""Matrices of :math:`\partial_t` at the nodes for an even (cosine) and an odd
    (sine) field given by its node values."""
    S = g.spectral
    De = -S["SinC"] @ (S["kc"][:, None] * S["Aeven"])
    Do = S["CosS"] @ (S["ks"][:, None] * S["Aodd"])
    return De, Do


def surface_divergence_matrix(g: Meridian) -> np.ndarray:
    r"""The surface divergence of an axisymmetric velocity at the nodes, (N, 2N).

    For :math:`\mathbf u = (u_x, u_\sigma)` (node rows flattened as the state is),

    .. math:: \nabla_s\cdot\mathbf u = \tau_x\,\partial_s u_x + \tau_\sigma\,\partial_s
              u_\sigma + \frac{u_\sigma}{\sigma},\qquad \partial_s = \frac{1}{s'}\partial_t,

    the meridional stretching plus the azimuthal one; :math:`u_x` is even in
    :math:`t` and differentiated through its cosine series, :math:`u_\sigma` odd
    through its sine series.  At a pole (:math:`\sigma = 0`, :math:`\tau_x = 0`)
    :math:`u_\sigma/\sigma \to \partial_s u_\sigma/\tau_\sigma`, so the divergence is
    :math:`2\tau_\sigma\partial_s u_\sigma`.
    """
    N = g.N
    De, Do = _derivative_matrices(g)
    sp = g.ds_dt
    tau = np.column_stack([g.normals[:, 1], -g.normals[:, 0]])
    Div = np.zeros((N, N, 2))
    Div[:, :, 0] = (tau[:, 0] / sp)[:, None] * De
    Div[:, :, 1] = (tau[:, 1] / sp)[:, None] * Do
    sig = g.points[:, 1]
    inner = np.arange(1, N - 1)
    Div[inner, inner, 1] += 1.0 / sig[inner]
    for j in (0, N - 1):
        Div[j, :, 1] = 2.0 * tau[j, 1] / sp[j] * Do[j]
    return Div.reshape(N, 2 * N)


def tension_traction_matrix(g: Meridian) -> np.ndarray:
    r"""The traction of a tension field at the nodes, (2N, N): ``f.ravel() = T @ gamma``.

    .. math:: \mathbf f_\gamma = -2\gamma H\,\mathbf n + \frac{\partial_t\gamma}{s'}
              \boldsymbol\tau

    (:func:`vesiclekit.physics.tractions.tension_traction` for the normal part; the
    gradient of the even field :math:`\gamma` through its cosine series, zero at the
    poles).
    """
    N = g.N
    De, _ = _derivative_matrices(g)
    n = g.normals
    tau = np.column_stack([n[:, 1], -n[:, 0]])
    grad = De / g.ds_dt[:, None]
    grad[0] = grad[-1] = 0.0
    T = np.zeros((N, 2, N))
    for a in range(2):
        T[:, a, :] = np.diag(-2.0 * g.H * n[:, a]) + tau[:, a][:, None] * grad
    T[0, 1] = T[-1, 1] = 0.0     # the poles stay on the axis
    return T.reshape(2 * N, N)


def mobility_matrix(solver: AxiStokes, g: Meridian) -> np.ndarray:
    r"""The matrix :math:`\mathcal M` (2N, 2N) of :meth:`AxiStokes.velocity`, ``u = M f``.

    :math:`\mathcal S` (:meth:`AxiStokes.single_layer_matrix`) for :math:`\lambda = 1`;
    otherwise :math:`(I - 2\tilde\kappa\mathcal D)^{-1}\mathcal S` on the unknowns (the
    :math:`\sigma` components at the poles are zero).  The rows of the poles'
    :math:`\sigma` components are zero, as in the solver's velocity.
    """
    N = g.N
    M = solver.single_layer_matrix(g).reshape(2 * N, 2 * N)
    pole = [1, 2 * N - 1]
    M[pole] = 0.0
    if solver.double_layer:
        D = solver.double_layer_matrix(g).reshape(2 * N, 2 * N)
        keep = np.setdiff1d(np.arange(2 * N), pole)
        Mi = np.zeros_like(M)
        Mi[np.ix_(keep, keep)] = np.linalg.solve(
            np.eye(keep.size) - 2.0 * solver.kappa_tilde * D[np.ix_(keep, keep)],
            M[np.ix_(keep, keep)])
        M = Mi
    return M


class TensionField:
    r"""The bordered solve for the mean-free tension field at one shape (module docstring).

    The field is a cosine series without its highest mode,
    :math:`\gamma'(t) = \sum_{k=0}^{n-1} c_k\cos kt` (:math:`n = N - 1`), and the
    constraint is imposed on the same modes of :math:`\nabla_s\cdot\mathbf u - D`
    (its cosine coefficients :math:`k < n`).  The mode :math:`\cos nt` alternates
    from node to node and has no gradient at the nodes: its traction is a
    node-to-node normal pressure that the Stokes map nearly annihilates, so left
    in, it is a spurious (checkerboard) near-null mode of the system that the
    field picks up at random amplitude.

    Parameters
    ----------
    solver : AxiStokes
    g : Meridian
    M : ndarray (2N, 2N), optional
        The mobility (:func:`mobility_matrix`) if already known.

    Attributes
    ----------
    M, T, Div : the mobility, the field-to-traction map and the surface divergence.
    E : ndarray (N, n)
        Node values of the field's modes :math:`\cos kt`, :math:`k < n`.
    """

    def __init__(self, solver: AxiStokes, g: Meridian, M: np.ndarray | None = None):
        N = g.N
        n = N - 1
        self.N = N
        S = g.spectral
        self.M = mobility_matrix(solver, g) if M is None else M
        self.T = tension_traction_matrix(g)
        self.Div = surface_divergence_matrix(g)
        self.E = S["Ccos"][:, :n]
        self.MT = self.M @ self.T
        R = S["Aeven"][:n]                       # node values -> cosine coefficients k < n
        B = np.zeros((N, N))
        B[:n, :n] = R @ (self.Div @ (self.MT @ self.E))
        B[:n, n] = -R.sum(axis=1)                # the uniform dilation D
        B[n, :n] = (g.weights @ self.E) / g.area
        self._R = R
        self._inv = np.linalg.inv(B)

    def solve(self, u0: np.ndarray):
        r"""The field and the flow for the velocity ``u0`` (N, 2) of the other tractions.

        Returns
        -------
        gamma : ndarray (N,)
            The mean-free tension :math:`\gamma'` (in the units of the traction
            that gave ``u0``).
        dilation : float
            :math:`D = \dot A/A`, the uniform dilation rate.
        u : ndarray (N, 2)
            :math:`\mathbf u_0 + \mathcal M T\gamma'`, the membrane velocity.
        """
        N = self.N
        n = N - 1
        rhs = np.zeros(N)
        rhs[:n] = -self._R @ (self.Div @ np.asarray(u0, dtype=float).ravel())
        sol = self._inv @ rhs
        gamma = self.E @ sol[:n]
        u = np.asarray(u0, dtype=float) + (self.MT @ gamma).reshape(N, 2)
        return gamma, float(sol[n]), u

    def constrained_mobility(self) -> np.ndarray:
        r"""The mobility of the constrained membrane, :math:`(I - \mathcal M T E G R\,
        \mathrm{Div})\mathcal M`, with :math:`G` the field block of the bordered
        inverse and :math:`R` the projection on the field's modes: the linear map from
        the other tractions to the velocity (the frozen mobility of the stiff
        stepper's Jacobian)."""
        n = self.N - 1
        G = self.E @ self._inv[:n, :n] @ self._R
        return self.M - self.MT @ (G @ (self.Div @ self.M))


def material_drift(g: Meridian, u: np.ndarray, node_velocity: np.ndarray) -> np.ndarray:
    r"""The rate :math:`\dot t` (N,) at which the material points at the nodes slide
    along the meridian's parameter: :math:`(\mathbf u - \mathbf V)\cdot\boldsymbol\tau/s'`,
    with :math:`\mathbf u` the membrane velocity and :math:`\mathbf V` the node
    velocity (both (N, 2); they share the normal part, up to its mean).  Zero at the
    poles; an odd field of :math:`t`."""
    tau = np.column_stack([g.normals[:, 1], -g.normals[:, 0]])
    rate = np.einsum("ij,ij->i", np.asarray(u) - np.asarray(node_velocity), tau) / g.ds_dt
    rate[0] = rate[-1] = 0.0
    return rate


def held_sphere_settling(height: float, N: int, viscosity_ratio: float = 1.0,
                         wall: bool = True, **kw):
    r"""A unit sphere with an incompressible membrane, held spherical, settling under
    the gravity jump (:math:`g_0 = 1`): its velocity and tension field.

    The validation problem of the tension field near the wall, the incompressible
    counterpart of :func:`~vesiclekit.axi.solver.drop_drag` (a drop held spherical,
    Bart's problem).  Unknowns: the mean-free field :math:`\gamma'`, a normal
    holding pressure :math:`p` (what keeps the shape; it exerts no net force), the
    speed :math:`U`.  Equations, with :math:`\mathbf u = \mathcal M(\mathbf f_g +
    T\gamma' + p\,\mathbf n)` and :math:`\mathbf f_g = -(x - x_c)\mathbf n`:

    .. math:: \mathbf u\cdot\mathbf n = U n_x,\qquad \nabla_s\cdot\mathbf u = 0,\qquad
              \int\gamma'\,dS = \int p\,dS = \int p\,n_x\,dS = 0,

    solved in the least-squares sense (the system is consistent: the fluid's
    incompressibility makes one equation of each of the first two sets
    redundant).  A held sphere whose membrane cannot dilate locally moves as a rigid
    body (the only axisymmetric tangential field of zero surface divergence on a
    sphere vanishes), so :math:`U` is Brenner's rigid-sphere speed
    :math:`\frac29(1+\lambda)/(F/6\pi\mu aU)` (units :math:`R_0/t_0`), whatever
    :math:`\lambda`.

    Returns
    -------
    U : float
        The vertical velocity (negative: toward the wall).
    gamma : ndarray (N,)
        :math:`\gamma'` at the nodes (units :math:`g_0`).
    geometry : Meridian
    """
    g = Meridian.sphere(N, height)
    solver = AxiStokes(wall=wall, viscosity_ratio=viscosity_ratio, **kw)
    field = TensionField(solver, g)
    n = g.normals
    P = np.zeros((2 * N, N))
    P[0::2] = np.diag(n[:, 0])
    P[1::2] = np.diag(n[:, 1])
    P[1, 0] = P[2 * N - 1, N - 1] = 0.0
    Nn = np.zeros((N, 2 * N))
    Nn[:, 0::2] = np.diag(n[:, 0])
    Nn[:, 1::2] = np.diag(n[:, 1])
    fg = (-(g.height - g.centroid[0])[:, None] * n).ravel()
    MP = field.M @ P
    MTE = field.MT @ field.E          # the field's modes, as in the model's solve
    k = MTE.shape[1]
    w = g.weights
    A = np.zeros((2 * N + 3, k + N + 1))
    b = np.zeros(2 * N + 3)
    A[:N, :k] = Nn @ MTE
    A[:N, k:k + N] = Nn @ MP
    A[:N, k + N] = -n[:, 0]
    b[:N] = -Nn @ (field.M @ fg)
    A[N:2 * N, :k] = field.Div @ MTE
    A[N:2 * N, k:k + N] = field.Div @ MP
    b[N:2 * N] = -field.Div @ (field.M @ fg)
    A[2 * N, :k] = w @ field.E
    A[2 * N + 1, k:k + N] = w
    A[2 * N + 2, k:k + N] = w * n[:, 0]
    sol = np.linalg.lstsq(A, b, rcond=None)[0]
    return float(sol[k + N]), field.E @ sol[:k], g


def element_areas(g: Meridian, t_edges, q: int = 16) -> np.ndarray:
    r"""Areas of the membrane bands between the parameter values ``t_edges`` (sorted,
    in :math:`[0, \pi]`): :math:`\int_{t_k}^{t_{k+1}} 2\pi\sigma s'\,dt` on the
    spectral curve, ``q`` Gauss-Legendre points per band.  With the material points'
    parameters (advected by :func:`material_drift`) these are the areas of material
    membrane elements."""
    from .meridian import eval_even, eval_odd
    t_edges = np.asarray(t_edges, dtype=float)
    x, w = np.polynomial.legendre.leggauss(q)
    a, b = t_edges[:-1, None], t_edges[1:, None]
    tt = 0.5 * (a + b) + 0.5 * (b - a) * x[None, :]
    sig = eval_odd(g.coef_sigma, tt)
    sp = np.hypot(eval_even(g.coef_x, tt, 1), eval_odd(g.coef_sigma, tt, 1))
    return np.sum(2.0 * np.pi * sig * sp * 0.5 * (b - a) * w[None, :], axis=1)
