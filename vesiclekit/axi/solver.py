r"""Axisymmetric Stokes solver: tractions on a meridian -> membrane velocities.

Formulation (unit-g0 normalisation, ``book/architecture.md``): for viscosity ratio 1

.. math:: u_\alpha(x_0) = \frac{1}{4\pi}\int_0^\pi M_{\alpha\beta}(x_0; t)\,
          f_\beta(t)\, s'(t)\,dt,

with the ring kernels of :mod:`vesiclekit.axi.kernels` (free space, plus the
Blake images when there is a wall).

Quadrature
----------
The density is known at the nodes through its spectral series (cosine series
for the even fields :math:`x, f_x`, sine series for :math:`\sigma, f_\sigma`),
so it can be evaluated anywhere.  The source interval :math:`[0,\pi]` is cut
into ``P`` equal panels of about ``panel_nodes`` node spacings, each with
``q_panel`` Gauss-Legendre points (shared by all targets).  For target
:math:`i` the panel containing :math:`t_i` and its two neighbours are replaced
by the target's own rule: two Gauss-Legendre rules on :math:`[\alpha, t_i]` and
:math:`[t_i, \beta]` graded toward :math:`t_i` by :math:`\tau = L s^p`
(``grading = p``).  The graded rule integrates functions of the form
:math:`A(\tau) + B(\tau)\ln\tau` (the ring Stokeslet's log singularity) with an
error of order :math:`q^{-2p}`, without needing the split; the coordinate
differences at these points are formed without cancellation
(:func:`~vesiclekit.axi.sampling.cos_sin_series`).  Targets near the axis are
covered by the same rule: the mirror singularity at :math:`-t_i` stays at a
distance of at least the sub-interval length.

Wall images are smooth on the membrane but nearly singular when the gap is
small; they use the shared panels, bisected wherever a panel is longer (in
arclength) than ``image_ratio`` times twice its smallest height, so that every
image point sits at least about a panel length away from every panel.

For viscosity ratio :math:`\lambda \ne 1` the paper's Eq. 3 adds
:math:`2\tilde\kappa\,\mathcal{D}[u]`, a second-kind equation solved densely
(:meth:`AxiStokes.double_layer_matrix`, with Blake's image stresslet for the wall).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import ParameterError, StepFailure, check_int, check_number
from . import kernels, ring_sums, sampling
from .meridian import Meridian, spectral_matrices

FOUR_PI = 4.0 * math.pi


def _gauss(q):
    x, w = np.polynomial.legendre.leggauss(q)
    return 0.5 * (x + 1.0), 0.5 * w


#: most panels the wall's image quadrature may bisect into (:meth:`AxiStokes.image_grid`)
MAX_IMAGE_PANELS = 20000


@lru_cache(maxsize=16)
def quadrature_plan(N: int, panel_nodes: float = 4.0, q_panel: int = 10, q_local: int = 24,
                    grading: int = 4):
    """The target-independent panels and every target's singular rule, for ``N`` nodes."""
    n = N - 1
    S = spectral_matrices(N)
    t = S["t"]
    P = max(3, int(math.ceil(n / panel_nodes)))
    dT = math.pi / P
    gx, gw = _gauss(q_panel)
    edges = dT * np.arange(P + 1)
    tf = (edges[:-1, None] + dT * gx[None, :]).ravel()
    wf = np.tile(dT * gw, P)
    pan = np.repeat(np.arange(P), q_panel)
    kk = np.arange(n + 1, dtype=float)
    Ecf = np.cos(np.outer(tf, kk))
    Esf = np.sin(np.outer(tf, kk))
    # each target's near interval and graded points
    pi_ = np.minimum((t / dT).astype(int), P - 1)
    lo = np.maximum(pi_ - 1, 0)
    hi = np.minimum(pi_ + 2, P)
    lx, lw = _gauss(q_local)
    g = float(grading)
    sg = lx**g
    wg = g * lx ** (g - 1.0) * lw
    L1 = t - edges[lo]
    L2 = edges[hi] - t
    # the poles lie on the ends of the interval: one side is empty there
    L1[np.abs(L1) < 1e-13] = 0.0
    L2[np.abs(L2) < 1e-13] = 0.0
    tl = np.concatenate([t[:, None] - L1[:, None] * sg[None, :],
                         t[:, None] + L2[:, None] * sg[None, :]], axis=1)
    wl = np.concatenate([L1[:, None] * wg[None, :], L2[:, None] * wg[None, :]], axis=1)
    tc = np.repeat(t[:, None], tl.shape[1], axis=1)
    # evaluation matrices at the local points: values, and differences from the
    # target node formed by product formulas (no cancellation as t -> t_i)
    ph = tl[..., None] * kk
    Ecl = np.cos(ph)
    Esl = np.sin(ph)
    al = 0.5 * (tl + tc)[..., None] * kk
    be = np.sin(0.5 * (tl - tc)[..., None] * kk)
    dEcl = -2.0 * np.sin(al) * be
    dEsl = 2.0 * np.cos(al) * be
    # the local tables once more, wavenumber first, for sampling.sample_local (its loop
    # runs along the points, which vectorises)
    local = tuple(np.ascontiguousarray(a.reshape(-1, n + 1).T) for a in (Ecl, Esl, dEcl, dEsl))
    # the offsets t_l - t_i repeat from target to target (a target's place in its panel
    # and its near interval set them): their tables once per class, for
    # sampling.sample_local_shifted, which reads those instead of a table per point
    _, first, cls = np.unique(np.round(np.column_stack([L1, L2]) / dT, 12), axis=0,
                                 return_index=True, return_inverse=True)
    d = np.concatenate([-L1[first, None] * sg[None, :], L2[first, None] * sg[None, :]],
                       axis=1)
    kd = d[:, None, :] * kk[None, :, None]
    shifted = (cls.ravel().astype(np.int64), np.cos(kd), np.sin(kd),
               -2.0 * np.sin(0.5 * kd) ** 2, np.cos(np.outer(t, kk)), np.sin(np.outer(t, kk)))
    return {"Ecl": Ecl, "Esl": Esl, "local_tables": local, "shifted_tables": shifted,
            "N": N, "P": P, "dT": dT, "edges": edges, "tf": tf, "wf": wf, "pan": pan,
            "Ecf": Ecf, "Esf": Esf, "EcfT": np.ascontiguousarray(Ecf.T),
            "EsfT": np.ascontiguousarray(Esf.T), "lo": lo, "hi": hi, "tl": tl, "wl": wl,
            "tc": tc, "gx": gx, "gw": gw, "S": S}


def _density_maps(pl):
    """The matrices from node values of an even / odd field to its values at the shared
    panel points, ``Be, Bo`` (Qf, N), and at every target's local points, ``Bel, Bol``
    (N, L, N), and the odd analysis matrix padded to N rows (kept in the plan: they
    depend on the node count only)."""
    maps = pl.get("_density_maps")
    if maps is None:
        S = pl["S"]
        N = pl["N"]
        Aodd = np.zeros((N, N))
        Aodd[1:-1] = S["Aodd"]        # coefficients k = 1..n-1 at rows 1..n-1
        maps = (pl["Ecf"] @ S["Aeven"], pl["Esf"] @ Aodd, pl["Ecl"] @ S["Aeven"],
                pl["Esl"] @ Aodd, Aodd)
        pl["_density_maps"] = maps
    return maps


def _coefficients(geom: Meridian, f):
    """Cosine/sine coefficient arrays (length n+1) of the geometry and the density."""
    S = geom._S
    n = geom.degree
    k = S["kc"]
    a = geom.coef_x
    b = np.zeros(n + 1)
    b[1:n] = geom.coef_sigma
    fx = S["Aeven"] @ f[:, 0]
    fs = np.zeros(n + 1)
    fs[1:n] = S["Aodd"] @ f[:, 1]
    ce = np.vstack([a, k * b, fx])       # x, sigma', f_x   (even)
    so = np.vstack([b, -k * a, fs])      # sigma, x', f_sigma (odd)
    return ce, so


def as_density(geom, f) -> np.ndarray:
    """Node tractions (N, 2) from an array or a :class:`~vesiclekit.physics.tractions.Traction`."""
    if hasattr(f, "total"):
        f = f.total(geom.normals)
    f = np.asarray(f, dtype=float)
    if f.shape != (geom.N, 2):
        raise ParameterError(f"traction has shape {f.shape}: must be ({geom.N}, 2)")
    return f


class AxiStokes:
    r"""Boundary-integral solver on a meridian.

    Parameters
    ----------
    wall : bool
        Include the no-slip plane :math:`x = 0` (Blake images).  Without it the
        image kernels are never evaluated.
    viscosity_ratio : float
        :math:`\lambda`; 1 gives the single layer only (no double layer is computed).
    panel_nodes, q_panel, q_local, grading : quadrature controls (module docstring).
    image_ratio : float
        Image panels are bisected while longer than ``image_ratio * 2 * height``.
    """

    def __init__(self, wall: bool, viscosity_ratio: float = 1.0, panel_nodes: float = 4.0,
                 q_panel: int = 10, q_local: int = 24, grading: int = 4,
                 image_ratio: float = 1.0):
        self.wall = bool(wall)
        self.viscosity_ratio = check_number("viscosity_ratio", viscosity_ratio, gt=0)
        self.panel_nodes = check_number("panel_nodes", panel_nodes, gt=0)
        self.q_panel = check_int("q_panel", q_panel, ge=2)
        self.q_local = check_int("q_local", q_local, ge=2)
        self.grading = check_int("grading", grading, ge=1)
        self.image_ratio = check_number("image_ratio", image_ratio, gt=0)
        self.kappa_tilde = (self.viscosity_ratio - 1.0) / (self.viscosity_ratio + 1.0)
        self.last_image_points = 0
        self.image_height_floor = 1e-6
        self.image_node_margin = math.inf  # the node rule aliases products; see image_on_nodes

    @property
    def double_layer(self) -> bool:
        return self.viscosity_ratio != 1.0

    def plan(self, N):
        return quadrature_plan(N, self.panel_nodes, self.q_panel, self.q_local, self.grading)

    # -- sampling the geometry at quadrature points ------------------------------------
    def _sample(self, geom, f):
        """Geometry and density at the shared panel points and at every target's local points."""
        pl = self.plan(geom.N)
        ce, so = _coefficients(geom, f)
        ct = sampling.contract
        vf_e = ct(pl["Ecf"], ce)     # (Qf, 3): x, sigma', f_x
        vf_o = ct(pl["Esf"], so)     # (Qf, 3): sigma, x', f_sigma
        N, L, k1 = pl["Ecl"].shape
        # one pass over the local tables: values, and x(t_l) - x_i, sigma(t_l) - sigma_i
        ve, vo, dx, dsg = sampling.sample_local(*pl["local_tables"], ce, so)
        return (pl, ce, so, vf_e, vf_o, ve.T.reshape(N, L, 3), vo.T.reshape(N, L, 3),
                dx.reshape(N, L), dsg.reshape(N, L))

    def _free_kernels(self, geom, pl, vf_e, vf_o, ve, vo, dx, dsg):
        tx = geom.points[:, 0].copy()
        ts = geom.points[:, 1].copy()
        spf = np.hypot(vf_e[:, 1], vf_o[:, 1])
        Kf = kernels.free_far_kernels(tx, ts, vf_e[:, 0].copy(), vf_o[:, 0].copy(),
                                      pl["wf"] * spf, pl["pan"], pl["lo"], pl["hi"])
        spl = np.hypot(ve[..., 1], vo[..., 1])
        Kl = kernels.free_local_kernels(tx, ts, dx, dsg, vo[..., 0].copy(), pl["wl"] * spl)
        return Kf, Kl

    def image_on_nodes(self, geom) -> bool:
        r"""True when the image integrand is smooth enough for the node rule.

        The image kernel's complex singularity lies about
        :math:`\delta_j = 2x_j/s'_j` from the real :math:`t` axis; the node rule
        converges like :math:`e^{-n\delta}`, so it is used when
        :math:`n\min_j\delta_j \ge` ``image_node_margin`` (30: about 1e-13).
        """
        delta = 2.0 * geom.points[:, 0] / geom.ds_dt
        return bool(geom.degree * delta.min() >= self.image_node_margin)

    def needs_image_refinement(self, geom, pl, xf, spf=None, wsf=None) -> bool:
        """Whether any shared panel is too long for the image integrand (see :meth:`image_grid`).

        Checked on the panel's Gauss points (a slightly optimistic minimum
        height, so the threshold is tightened by 20 %); ``xf`` their heights, and
        ``spf`` the arclength rate there or ``wsf`` the weights times it."""
        wsf = np.ascontiguousarray(pl["wf"] * spf if wsf is None else wsf, dtype=float)
        return bool(sampling.panels_too_long(wsf, np.ascontiguousarray(xf, dtype=float),
                                             pl["P"], geom.min_height,
                                             0.8 * self.image_ratio * 2.0))

    def image_grid(self, geom, pl):
        """Image quadrature points: the shared panels, bisected near the wall.

        A panel is bisected while its arclength exceeds ``image_ratio`` times
        twice its smallest height (the distance from any image point to it is
        at least about twice that height), so the nearly singular image
        integrand is always integrated on panels no longer than their distance
        to the singularity.
        """
        gap = geom.min_height
        if gap <= 0:
            raise ParameterError(f"the membrane touches or crosses the wall (smallest height "
                                 f"{gap:.3g}): the wall-bounded kernels need a height > 0")
        # below this height the refinement stops (it would need ~1/sqrt(height) panels)
        floor = max(self.image_height_floor, 0.0)
        a = pl["edges"][:-1].copy()
        b = pl["edges"][1:].copy()
        done_a, done_b = [], []
        frac = np.linspace(0.0, 1.0, 9)
        for _ in range(60):
            tt = a[:, None] + (b - a)[:, None] * frac[None, :]
            xy = geom.evaluate(tt.ravel()).reshape(tt.shape + (2,))
            ell = np.sum(np.hypot(np.diff(xy[..., 0], axis=1), np.diff(xy[..., 1], axis=1)),
                         axis=1)
            hmin = np.maximum(xy[..., 0].min(axis=1), floor)
            split = (ell > self.image_ratio * 2.0 * hmin) & ((b - a) > 1e-12)
            done_a.append(a[~split])
            done_b.append(b[~split])
            if not split.any():
                break
            if sum(map(len, done_a)) + 2 * int(split.sum()) > MAX_IMAGE_PANELS:
                # a resolved curve needs far fewer; a wiggly or wall-grazing state (an
                # unstable trial step) would need memory without bound: refuse the state
                raise StepFailure(
                    f"the image quadrature would need more than {MAX_IMAGE_PANELS} panels "
                    f"(smallest height {gap:.3g}): the meridian is too close to the wall or "
                    "too irregular for its resolution")
            m = 0.5 * (a[split] + b[split])
            a = np.concatenate([a[split], m])
            b = np.concatenate([m, b[split]])
        a = np.concatenate(done_a)
        b = np.concatenate(done_b)
        L = b - a
        ti = (a[:, None] + L[:, None] * pl["gx"][None, :]).ravel()
        wi = (L[:, None] * pl["gw"][None, :]).ravel()
        return ti, wi

    def _image_samples(self, geom, pl, ce, so):
        """The series ``ce, so`` at the image points of :meth:`image_grid`.

        Returns ``ti, wi`` (points, weights in t), the tables ``Ec = cos(k t_i)``,
        ``Es = sin(k t_i)`` (Q, n+1), the values ``ve = Ec ce^T``, ``vo = Es so^T``
        and the arclength rate ``s' = |(x', sigma')|`` there.
        """
        ti, wi = self.image_grid(geom, pl)
        kk = np.arange(geom.degree + 1, dtype=float)
        Ec = np.cos(np.outer(ti, kk))
        Es = np.sin(np.outer(ti, kk))
        ve = Ec @ ce.T
        vo = Es @ so.T
        sp = np.hypot(ve[:, 1], vo[:, 1])
        return ti, wi, Ec, Es, ve, vo, sp

    def _image_kernels(self, geom, pl, ce, so):
        ti, wi, Ec, Es, ve, vo, sp = self._image_samples(geom, pl, ce, so)
        tx = geom.points[:, 0].copy()
        ts = geom.points[:, 1].copy()
        self.last_image_points = ti.size
        Ki = image_kernels_call(tx, ts, ve[:, 0].copy(), vo[:, 0].copy(), wi * sp)
        return Ki, Ec, Es, ve, vo

    # -- the single-layer operator -----------------------------------------------
    def single_layer(self, geom: Meridian, f) -> np.ndarray:
        r""":math:`\frac1{4\pi}\int M f\,dl` at the nodes, (N, 2).

        The samples stay in rows (one contiguous array per field), as the sums read them."""
        f = as_density(geom, f)
        pl = self.plan(geom.N)
        S = geom._S
        # rows: fe = x, sigma', f_x and fo = sigma, x', f_sigma at the shared points
        ce, so, fe, fo, wsf, dx, dsg, sig, lfx, lfs, wsl = sampling.sample_density(
            geom.coef_x, geom.coef_sigma, np.ascontiguousarray(f[:, 0]),
            np.ascontiguousarray(f[:, 1]), S["Aeven"], S["Aodd"], S["kc"], pl["EcfT"],
            pl["EsfT"], *pl["shifted_tables"], pl["wf"], pl["wl"])
        tx = geom.points[:, 0].copy()
        ts = geom.points[:, 1].copy()
        far = (tx, ts, fe[0], fo[0], wsf, pl["pan"], pl["lo"], pl["hi"], fe[2], fo[2])
        if self.wall:
            u, u_img = image_apply_call(geom, self, pl, ce, so, (fe[0], wsf), far)
        else:
            u = ring_sums.free_far_sum(*far)
        u += ring_sums.free_local_sum(tx, ts, dx, dsg, sig, wsl, lfx, lfs)
        if self.wall:
            u += u_img
        u /= FOUR_PI
        u[0, 1] = u[-1, 1] = 0.0
        return u

    def single_layer_matrix(self, geom: Meridian) -> np.ndarray:
        r"""The matrix of :meth:`single_layer`, shape (N, 2, N, 2): ``u[i,a] = A[i,a,j,b] f[j,b]``."""
        N = geom.N
        S = geom._S
        zero = np.zeros((N, 2))
        pl, ce, so, vf_e, vf_o, ve, vo, dx, dsg = self._sample(geom, zero)
        Kf, Kl = self._free_kernels(geom, pl, vf_e, vf_o, ve, vo, dx, dsg)
        # node values -> density at the shared points (Be, Bo) and at each target's local
        # points (Bel, Bol): fixed for N nodes (_density_maps)
        Be, Bo, Bel, Bol, Aodd = _density_maps(pl)
        A = np.zeros((N, 2, N, 2))
        # each sum over the points as a (batched) matrix product: u_a = K_ab^T B f_b
        Kf4 = Kf.reshape(N, -1, 2, 2)
        A[:, :, :, 0] += np.swapaxes(Kf4[:, :, :, 0], 1, 2) @ Be
        A[:, :, :, 1] += np.swapaxes(Kf4[:, :, :, 1], 1, 2) @ Bo
        Kl4 = Kl.reshape(N, -1, 2, 2)
        A[:, :, :, 0] += np.swapaxes(Kl4[:, :, :, 0], 1, 2) @ Bel
        A[:, :, :, 1] += np.swapaxes(Kl4[:, :, :, 1], 1, 2) @ Bol
        if self.wall:
            Ki, Ec, Es, _, _ = self._image_kernels(geom, pl, ce, so)
            Ki4 = Ki.reshape(N, -1, 2, 2)
            A[:, :, :, 0] += np.swapaxes(Ki4[:, :, :, 0], 1, 2) @ (Ec @ S["Aeven"])
            A[:, :, :, 1] += np.swapaxes(Ki4[:, :, :, 1], 1, 2) @ (Es @ Aodd)
        A /= FOUR_PI
        return A

    # -- the velocity of the membrane --------------------------------------------------
    def velocity(self, geom: Meridian, f) -> np.ndarray:
        r"""Membrane velocity (N, 2) driven by the traction ``f`` (unit-g0 form).

        For :math:`\lambda = 1`: :meth:`single_layer`.  For :math:`\lambda\ne1`
        the second-kind equation :math:`u = \mathcal S[f] + 2\tilde\kappa\mathcal D[u]`
        (paper Eq. 3) is solved.
        """
        f = as_density(geom, f)
        u0 = self.single_layer(geom, f)
        if not self.double_layer:
            return u0
        return self._second_kind(geom, u0)

    def double_layer_matrix(self, geom: Meridian) -> np.ndarray:
        r"""The double layer of both solvers (book/reference.md, "Conventions"),
        :math:`\mathcal D[u]_j = -\frac{1}{8\pi}\int u_iT_{ijk}n_k\,dS`, shape (N, 2, N, 2),
        with :math:`\mathcal D[e] = e/2` on the surface for a constant field.

        :math:`T` is the stress at the source of a point force at the target: in free
        space :math:`T = -6rrr/r^5` (:math:`r = y - x_0`), i.e.
        :math:`\frac{3}{4\pi}\int (u\cdot r)(r\cdot n)\,r/r^5\,dS`; with the wall, plus the
        stress of Blake's image system (both point kernels from :mod:`vesiclekit.greens`).

        On a smooth surface the 3D kernel is :math:`O(1/r)`, so its ring version is
        log-singular like the single layer and the same quadrature (shared
        panels plus each target's graded rule) integrates it directly; the
        azimuthal integral is numerical (:func:`~vesiclekit.axi.kernels.ring_double`).
        """
        N = geom.N
        S = geom._S
        pl, ce, so, vf_e, vf_o, ve, vo, dx, dsg = self._sample(geom, np.zeros((N, 2)))
        tx = geom.points[:, 0].copy()
        ts = geom.points[:, 1].copy()
        spf = np.hypot(vf_e[:, 1], vf_o[:, 1])
        Qf = spf.size
        full = lambda a: np.ascontiguousarray(np.broadcast_to(a, (N, Qf)))
        Kf = kernels.double_kernels(
            tx, ts, vf_e[None, :, 0] - tx[:, None], vf_o[None, :, 0] - ts[:, None],
            full(vf_o[:, 0]), full(-vf_e[:, 1] / spf), full(vf_o[:, 1] / spf),
            full(pl["wf"] * spf), pl["lo"], pl["hi"], full(pl["pan"]),
            kernels.GL12_X, kernels.GL12_W)
        spl = np.hypot(ve[..., 1], vo[..., 1])
        L = spl.shape[1]
        zi = np.zeros(N, dtype=np.int64)
        Kl = kernels.double_kernels(tx, ts, dx, dsg, vo[..., 0].copy(), -ve[..., 1] / spl,
                                    vo[..., 1] / spl, pl["wl"] * spl, zi, zi,
                                    np.zeros((N, L), dtype=np.int64),
                                    kernels.GL12_X, kernels.GL12_W)
        Aodd = np.zeros((N, N))
        Aodd[1:-1] = S["Aodd"]
        Be = pl["Ecf"] @ S["Aeven"]
        Bo = pl["Esf"] @ Aodd
        Kf4 = Kf.reshape(N, -1, 2, 2)
        Kl4 = Kl.reshape(N, -1, 2, 2)
        D = np.zeros((N, 2, N, 2))
        D[:, :, :, 0] += np.einsum("ipa,pj->iaj", Kf4[:, :, :, 0], Be)
        D[:, :, :, 1] += np.einsum("ipa,pj->iaj", Kf4[:, :, :, 1], Bo)
        D[:, :, :, 0] += np.einsum("ila,ilj->iaj", Kl4[:, :, :, 0], pl["Ecl"] @ S["Aeven"])
        D[:, :, :, 1] += np.einsum("ila,ilj->iaj", Kl4[:, :, :, 1], pl["Esl"] @ Aodd)
        if self.wall:
            # Blake's image stresslet: smooth on the membrane, on the image panels
            ti, wi, Ec, Es, vie, vio, spi = self._image_samples(geom, pl, ce, so)
            Ki = kernels.double_image_kernels(tx, ts, vie[:, 0].copy(), vio[:, 0].copy(),
                                              -vie[:, 1] / spi, vio[:, 1] / spi, wi * spi,
                                              kernels.GL12_X, kernels.GL12_W)
            Ki4 = Ki.reshape(N, -1, 2, 2)
            D[:, :, :, 0] += np.einsum("ipa,pj->iaj", Ki4[:, :, :, 0], Ec @ S["Aeven"])
            D[:, :, :, 1] += np.einsum("ipa,pj->iaj", Ki4[:, :, :, 1], Es @ Aodd)
        D[0, 1] = 0.0
        D[-1, 1] = 0.0
        return D

    def _second_kind(self, geom, u0):
        D = self.double_layer_matrix(geom)
        N = geom.N
        idx = _unknown_index(N)
        Dm = D.reshape(2 * N, 2 * N)[np.ix_(idx, idx)]
        rhs = u0.reshape(-1)[idx]
        sol = np.linalg.solve(np.eye(idx.size) - 2.0 * self.kappa_tilde * Dm, rhs)
        u = np.zeros(2 * N)
        u[idx] = sol
        return u.reshape(N, 2)


def image_apply_call(geom, solver, pl, ce, so, shared, far):
    """The free far field and the wall-image velocity, ``(u_far, u_img)`` (a separate
    function so tests can watch the images).

    ``shared`` = (heights at the shared panel points, weights times s' there), ``far``
    the arguments of
    :func:`~vesiclekit.axi.ring_sums.free_far_sum`.  When no panel needs refining (the
    common case away from contact) the images use the shared points too.  (The two
    sums stay two loops: one loop with both ring kernels in its body runs slower than
    the two apart.)  The sums are those of :mod:`vesiclekit.axi.ring_sums`, the numbers
    of :mod:`vesiclekit.axi.kernels`' ``*_apply`` loops in vectorising ones."""
    xf, wsf = shared
    u_far = ring_sums.free_far_sum(*far)
    if not solver.needs_image_refinement(geom, pl, xf, wsf=wsf):
        solver.last_image_points = wsf.size
        tx, ts, px, ps, pw, pan, lo, hi, fx, fs = far
        return u_far, ring_sums.image_sum(tx, ts, px, ps, pw, fx, fs)
    if solver.image_on_nodes(geom):
        # smooth enough for the spectral node rule (odd integrand, weights v_j)
        ti = geom.t
        wi = geom.v
        ve = np.column_stack([geom.points[:, 0], geom.dsigma_dt, geom._S["Ccos"] @ ce[2]])
        vo = np.column_stack([geom.points[:, 1], geom.dx_dt,
                              geom._S["Csin"] @ so[2, 1:-1]])
    else:
        ti, wi, _, _, ve, vo, _ = solver._image_samples(geom, pl, ce, so)
    sp = np.hypot(ve[:, 1], vo[:, 1])
    solver.last_image_points = ti.size
    return u_far, ring_sums.image_sum(geom.points[:, 0].copy(), geom.points[:, 1].copy(),
                                       ve[:, 0].copy(), vo[:, 0].copy(), wi * sp,
                                       ve[:, 2].copy(), vo[:, 2].copy())


def image_kernels_call(tx, ts, px, ps, pw):
    """Evaluate the wall-image kernels (a separate function so tests can watch it)."""
    return kernels.image_kernels(tx, ts, px, ps, pw, kernels.GL12_X, kernels.GL12_W)


def _unknown_index(N):
    """Flat indices of the unknowns (x components everywhere, sigma components off the poles)."""
    idx = np.arange(2 * N).reshape(N, 2)
    keep = np.ones((N, 2), dtype=bool)
    keep[0, 1] = keep[-1, 1] = False
    return idx[keep]


# ---------------------------------------------------------------------------------
# validation problems
# ---------------------------------------------------------------------------------
def rigid_sphere_drag(height: float, N: int, wall: bool = True, **kw) -> float:
    r"""Rigid unit sphere translating along the axis: :math:`F/(6\pi\mu a U)`.

    Solves the first-kind equation :math:`\mathcal S[f] = U e_x` on the sphere
    for the traction :math:`f` (both components), then
    :math:`F = \int f_x\,dS`; in the unit-g0 normalisation :math:`\mu = 1/2`, so
    the ratio is :math:`F/(3\pi U)` (1 in free space, Brenner's value with the wall).
    """
    geom = Meridian.sphere(N, height)
    solver = AxiStokes(wall=wall, **kw)
    A = solver.single_layer_matrix(geom).reshape(2 * N, 2 * N)
    idx = _unknown_index(N)
    rhs = np.zeros((N, 2))
    rhs[:, 0] = 1.0
    sol = np.linalg.solve(A[np.ix_(idx, idx)], rhs.reshape(-1)[idx])
    f = np.zeros(2 * N)
    f[idx] = sol
    f = f.reshape(N, 2)
    return geom.integrate(f[:, 0]) / (3.0 * math.pi)


def drop_drag(height: float, N: int, viscosity_ratio: float = 1.0, wall: bool = True,
              **kw) -> float:
    r"""Spherical drop (held spherical) translating along the axis: :math:`F/(6\pi\mu a U)`.

    The interface is clean, so the traction jump is normal, :math:`f = q n`;
    the drop keeps its shape, so :math:`u\cdot n = U n_x`.  For
    :math:`\lambda = 1`: :math:`n\cdot\mathcal S[qn] = U n_x`.  For
    :math:`\lambda \ne 1` the tangential velocity :math:`u_t` is unknown too,
    with :math:`u = U n_x n + u_t \tau = \mathcal S[qn] + 2\tilde\kappa\mathcal D[u]`.
    The force is :math:`\int q n_x dS`; in the unit-g0 form
    :math:`\mu(1+\lambda) = 1`, so the ratio is :math:`F(1+\lambda)/(6\pi U)`
    (free space: :math:`(2+3\lambda)/(3(1+\lambda))`).
    """
    geom = Meridian.sphere(N, height)
    lam = check_number("viscosity_ratio", viscosity_ratio, gt=0)
    solver = AxiStokes(wall=wall, viscosity_ratio=lam, **kw)
    A = solver.single_layer_matrix(geom)
    n = geom.normals
    if not solver.double_layer:
        # n_i . A_ij . n_j
        Aq = np.einsum("ia,iajb,jb->ij", n, A, n)
        q = np.linalg.solve(Aq, n[:, 0])
        F = geom.integrate(q * n[:, 0])
        return F / (3.0 * math.pi)
    D = solver.double_layer_matrix(geom)
    tau = np.column_stack([n[:, 1], -n[:, 0]])  # unit tangent (x', sigma')/s'
    # unknowns q (N) and u_t (N, zero at the poles); equations: all velocity components
    # u = U n_x n + u_t tau ;  u - 2 kt D u - S[q n] = 0
    N = geom.N
    kt = solver.kappa_tilde
    I = np.zeros((N, 2, N, 2))
    for a in range(2):
        I[np.arange(N), a, np.arange(N), a] = 1.0
    Mop = I - 2.0 * kt * D                            # acting on u
    Cq = np.einsum("iajb,jb->iaj", A, n)              # S[q n]
    Ct = np.einsum("iajb,jb->iaj", Mop, tau)          # (I - 2kD)[u_t tau]
    rhs = -np.einsum("iajb,jb->ia", Mop, n * n[:, :1])  # -(I - 2kD)[U n_x n], U = 1
    idx = _unknown_index(N)
    M = np.concatenate([-Cq, Ct[:, :, 1:-1]], axis=2).reshape(2 * N, -1)
    sol = np.linalg.solve(M[idx], rhs.reshape(-1)[idx])
    q = sol[:N]
    F = geom.integrate(q * n[:, 0])
    return F * (1.0 + lam) / (6.0 * math.pi)


def settling_velocity(geom: Meridian, solver: AxiStokes) -> float:
    r"""Centroid velocity of a vesicle under gravity alone, :math:`f = -(x - x_c) n` (g0 = 1).

    :math:`\dot x_c = \frac1V\int x\,(u\cdot n)\,dS` (Reynolds transport).
    """
    q = -(geom.height - geom.centroid[0])
    u = solver.velocity(geom, q[:, None] * geom.normals)
    un = np.sum(u * geom.normals, axis=1)
    return geom.integrate(geom.height * un) / geom.volume
