r"""The generating curve of an axisymmetric membrane, with spectral geometry.

The meridian is parametrised by :math:`t\in[0,\pi]` from the bottom pole
(:math:`t = 0`, the point nearest the wall) to the top pole (:math:`t = \pi`).
Columns of ``points`` are :math:`(x, \sigma)`: :math:`x` the axial coordinate
(height above the wall :math:`z = 0`), :math:`\sigma \ge 0` the distance from
the axis.  Nodes sit at :math:`t_j = j\pi/n`, :math:`j = 0..n` (``N = n + 1``
nodes, both poles included).

Representation
--------------
Extended to :math:`t\in[-\pi,\pi]` as the mirror image :math:`(x, -\sigma)`,
the curve is a smooth closed curve with :math:`x` even and :math:`\sigma` odd in
:math:`t`, so

.. math:: x(t) = \sum_{k=0}^{n} a_k\cos kt,\qquad
          \sigma(t) = \sum_{k=1}^{n-1} b_k\sin kt

interpolate the nodes exactly (DCT-I and DST-I).  Derivatives of every order
are exact derivatives of these series: spectral accuracy for smooth shapes,
and the right parity (hence the right limits) at the poles for free.

Quadrature
----------
Surface integrals :math:`\int g\,dS = 2\pi\int_0^\pi g\,\sigma\,s'\,dt` have an
integrand that is *odd* in :math:`t`; the trapezoid rule on :math:`[0,\pi]` is
only second order for it.  We use the rule that is exact for every sine
polynomial of degree :math:`< n` (Fejér's second rule in disguise):

.. math:: \int_0^\pi G\,dt \approx \sum_{j=1}^{n-1} v_j G(t_j),\qquad
          v_j = \frac{2}{n}\sum_{k=1}^{n-1}\sin(kt_j)\frac{1-(-1)^k}{k},

which converges spectrally and gives zero weight to the poles.

Geometry (book/reference.md, "The axisymmetric meridian")
---------------------------------------------------------
:math:`s' = |r'|`, outward normal :math:`n = (-\sigma', x')/s'`,
:math:`\kappa_s = (\sigma' x'' - x'\sigma'')/s'^3`,
:math:`\kappa_\phi = n_\sigma/\sigma` (:math:`\to\kappa_s` on the axis),
:math:`H = (\kappa_s+\kappa_\phi)/2` (1 on the unit sphere),
:math:`K = \kappa_s\kappa_\phi`,
:math:`\nabla_s^2 H = \sigma^{-1}\partial_s(\sigma\partial_s H)` (:math:`\to 2H_{ss}`
on the axis).  :math:`H` is re-expanded in its own cosine series to
differentiate it.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..errors import (ParameterError, StepFailure, check_choice, check_finite_array, check_int,
                      check_number)
from .meridian_kernel import meridian_derivatives, meridian_geometry


# ----------------------------------------------------------------------------
# spectral machinery for a grid of N = n + 1 nodes on [0, pi]
# ----------------------------------------------------------------------------
@lru_cache(maxsize=16)
def spectral_matrices(N: int):
    """Analysis matrices and the surface rule for ``N`` nodes.

    Returns a dict with ``t`` (N,), ``Aeven`` ((n+1) x N: node values of an even
    field -> cosine coefficients k = 0..n), ``Aodd`` ((n-1) x N: node values of
    an odd field -> sine coefficients k = 1..n-1; pole values ignored), ``kc``
    (0..n), ``ks`` (1..n-1), ``Ccos`` (N x (n+1)) = cos(k t_j), ``Csin``
    (N x (n-1)) = sin(k t_j), and ``v`` (N,) the weights of the odd-integrand rule.
    """
    n = N - 1
    t = np.pi * np.arange(N) / n
    kc = np.arange(n + 1, dtype=float)
    ks = np.arange(1, n, dtype=float)
    Ccos = np.cos(np.outer(t, kc))
    Csin = np.sin(np.outer(t, ks))
    # DCT-I: a_k = (2/n) sum'' g_j cos(k t_j), with a_0 and a_n halved
    wj = np.full(N, 2.0 / n)
    wj[0] = wj[-1] = 1.0 / n
    Aeven = (Ccos * wj[:, None]).T.copy()
    Aeven[0] *= 0.5
    Aeven[-1] *= 0.5
    # DST-I on the interior nodes
    Aodd = (2.0 / n) * Csin.T.copy()
    Aodd[:, 0] = 0.0
    Aodd[:, -1] = 0.0
    odd_k = (1.0 - (-1.0) ** ks) / ks
    v = Csin @ odd_k * (2.0 / n)
    v[0] = v[-1] = 0.0
    SinC = np.sin(np.outer(t, kc))   # for odd derivatives of even fields
    CosS = np.cos(np.outer(t, ks))   # for odd derivatives of odd fields
    Sint = np.sin(np.outer(t, kc[1:])) / kc[1:]  # integration of cosine series
    kc2, ks2 = kc**2, ks**2
    ones_c, ones_s = np.ones(n + 1), np.ones(n - 1)
    for a in (t, kc, ks, Ccos, Csin, Aeven, Aodd, v, SinC, CosS, Sint, kc2, ks2, ones_c,
              ones_s):
        a.setflags(write=False)
    return {"t": t, "kc": kc, "ks": ks, "Ccos": Ccos, "Csin": Csin,
            "Aeven": Aeven, "Aodd": Aodd, "v": v, "SinC": SinC, "CosS": CosS, "Sint": Sint,
            "kc2": kc2, "ks2": ks2, "ones_c": ones_c, "ones_s": ones_s}


@lru_cache(maxsize=16)
def _pole_curvature_row(N: int) -> np.ndarray:
    r"""The row :math:`r_k = -k^2\cos(k t_\epsilon)` with ``r @ coef_x`` =
    :math:`x''(t_\epsilon)`, :math:`t_\epsilon = 10^{-3} t_1` just off the bottom pole
    (:meth:`Meridian.min_location`)."""
    k = np.arange(N, dtype=float)
    row = -(k * k) * np.cos(k * (np.pi / (N - 1) * 1e-3))
    row.flags.writeable = False
    return row


def _derivative_phase(p: int, odd: bool):
    r"""The p-th t-derivative of :math:`\cos kt` is :math:`k^p\cos(kt + p\pi/2)`, of
    :math:`\sin kt = \cos(kt - \pi/2)` likewise: returns ``(sign, sine)`` with that
    derivative :math:`= \mathrm{sign}\,k^p` (:math:`\sin kt` if ``sine`` else :math:`\cos kt`)."""
    q = (p + (3 if odd else 0)) % 4
    return (1.0, -1.0, -1.0, 1.0)[q], q % 2 == 1


def _eval_series(coef, t, k, deriv, odd):
    t = np.asarray(t, dtype=float)
    ph = np.outer(t.ravel(), k)
    sign, sine = _derivative_phase(deriv, odd)
    out = sign * ((np.sin(ph) if sine else np.cos(ph)) @ (coef * k**deriv))
    return out.reshape(t.shape)


def eval_even(coef, t, deriv: int = 0):
    r"""Evaluate :math:`\partial_t^p \sum_k a_k \cos kt` at ``t``."""
    return _eval_series(coef, t, np.arange(coef.shape[-1], dtype=float), deriv, odd=False)


def eval_odd(coef, t, deriv: int = 0):
    r"""Evaluate :math:`\partial_t^p \sum_{k\ge1} b_k \sin kt` at ``t``."""
    return _eval_series(coef, t, np.arange(1, coef.shape[-1] + 1, dtype=float), deriv,
                        odd=True)


def _node_derivs_even(coef, S, p):
    sign, sine = _derivative_phase(p, odd=False)
    return sign * ((S["SinC"] if sine else S["Ccos"]) @ (coef * S["kc"]**p))


def _node_derivs_odd(coef, S, p):
    sign, sine = _derivative_phase(p, odd=True)
    return sign * ((S["Csin"] if sine else S["CosS"]) @ (coef * S["ks"]**p))


class RedistributionError(StepFailure):
    """A node redistribution that cannot be trusted (not converged, nodes out of order).

    A :class:`~vesiclekit.errors.StepFailure`: between steps it rejects the trial
    step, and the stepper retries with a smaller one."""


def invert_increasing(F, dF, target, lo, hi, guess, tol, what="F", maxiter=200):
    r"""Solve :math:`F(x_i) = f_i` on :math:`[lo, hi]` for an increasing :math:`F`.

    Safeguarded Newton: each unknown keeps a bracket :math:`[a_i, b_i]` with
    :math:`F(a_i) \le f_i \le F(b_i)`; a Newton step that leaves it (or a
    derivative that is not positive) is replaced by bisection.  The bracket
    never grows, and a Newton step that does not at least halve the previous
    step is replaced by bisection too, so the steps shrink geometrically and
    the iteration converges for any increasing :math:`F` (quadratically near
    the root, at worst one bit per iteration).

    Parameters
    ----------
    F, dF : callable
        The function and its derivative, vectorised.
    target : array
        The values :math:`f_i`, within :math:`[F(lo), F(hi)]`.
    lo, hi : float
        The interval.
    guess : array
        Starting points (clipped into the interval).
    tol : float
        Stop when every unknown has made a step below ``tol`` or has a residual
        at the round-off level of ``F``.
    what : str
        Name of :math:`F` for the error message.

    Raises
    ------
    RedistributionError
        not converged after ``maxiter`` iterations (only possible if ``F`` is
        not increasing or not finite).
    """
    f = np.asarray(target, dtype=float)
    a = np.full(f.shape, float(lo))
    b = np.full(f.shape, float(hi))
    x = np.clip(np.asarray(guess, dtype=float), lo, hi)
    step = np.full(f.shape, float(hi - lo))
    # a residual at round-off level of F is as converged as it gets
    floor = 16.0 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(f))))
    for _ in range(maxiter):
        r = F(x) - f
        if np.all((step <= tol) | (np.abs(r) <= floor)):
            return x
        a = np.where(r <= 0, x, a)
        b = np.where(r >= 0, x, b)
        d = dF(x)
        with np.errstate(divide="ignore", invalid="ignore"):
            xn = x - r / d
        # bisect when Newton leaves the bracket or does not at least halve the last
        # step (Newton can bounce between the two ends of a bracket without shrinking it)
        bisect = ~((d > 0) & (xn >= a) & (xn <= b) & (np.abs(xn - x) <= 0.5 * step))
        xn = np.where(bisect, 0.5 * (a + b), xn)
        step = np.abs(xn - x)
        x = xn
    raise RedistributionError(f"inverting {what} did not converge in {maxiter} iterations "
                              f"(largest step {float(np.max(step)):.3g})")


def _cluster_terms(cluster, cluster_width, profile):
    """The clusters of :meth:`Meridian.redistribute` as checked ``(c_i, w_i, gauss)``
    triples (``gauss`` False for the algebraic profile)."""
    cs_ = np.atleast_1d(np.asarray(cluster, dtype=float))
    ws_ = np.atleast_1d(np.asarray(cluster_width, dtype=float))
    if cs_.shape != ws_.shape or cs_.ndim != 1:
        raise ParameterError(f"cluster ({cs_.size} values) and cluster_width "
                             f"({ws_.size} values) must have the same length")
    terms = [(check_number("cluster", c, ge=0), check_number("cluster_width", w, gt=0))
             for c, w in zip(cs_, ws_)]
    profiles = [profile] * len(terms) if isinstance(profile, str) else list(profile)
    if len(profiles) != len(terms):
        raise ParameterError(f"profile ({len(profiles)} values) must have one value per "
                             f"cluster ({len(terms)} values)")
    return [(c, w, check_choice("profile", pr, ("gauss", "algebraic")) == "gauss")
            for (c, w), pr in zip(terms, profiles)]


def _node_density(s, terms, s_star):
    r"""The node density :math:`\rho(s) = 1 + \sum_i c_i\,[f((s-s^*)/w_i) + f((s+s^*)/w_i)]`,
    :math:`f(u) = e^{-u^2}` (Gaussian) or :math:`(1 + u^2)^{-1/2}` (algebraic)."""
    out = np.ones_like(np.asarray(s, dtype=float))
    for c, w, gauss in terms:
        if c == 0.0:    # adds exactly nothing
            continue
        if gauss:
            out = out + c * (np.exp(-((s - s_star) / w) ** 2)
                             + np.exp(-((s + s_star) / w) ** 2))
        else:
            out = out + c * (1.0 / np.sqrt(1.0 + ((s - s_star) / w) ** 2)
                             + 1.0 / np.sqrt(1.0 + ((s + s_star) / w) ** 2))
    return out


def _cumulative_node_density(s, terms, s_star):
    r"""The cumulative node density :math:`\Phi(s) = \int_0^s \rho` of
    :func:`_node_density` in closed form: a Gaussian term adds
    :math:`\tfrac{\sqrt\pi}{2} c_i w_i\,[\mathrm{erf}(u_-) + \mathrm{erf}(u_+)]`, an
    algebraic one :math:`c_i w_i\,[\operatorname{arsinh} u_- + \operatorname{arsinh} u_+]`,
    :math:`u_\mp = (s \mp s^*)/w_i`."""
    from scipy.special import erf
    out = np.array(s, dtype=float)
    for c, w, gauss in terms:
        if c == 0.0:    # adds exactly nothing
            continue
        if gauss:
            k = 0.5 * math.sqrt(math.pi) * c * w
            out = out + k * (erf((s - s_star) / w) + erf((s + s_star) / w))
        else:
            out = out + c * w * (np.arcsinh((s - s_star) / w)
                                 + np.arcsinh((s + s_star) / w))
    return out


class Meridian:
    r"""An axisymmetric closed membrane given by its meridian nodes.

    Parameters
    ----------
    points : array (N, 2)
        Node positions :math:`(x, \sigma)` at the parameter values
        :math:`t_j = j\pi/(N-1)`, from the bottom pole to the top pole (a curve
        given top-first is reversed).  The pole nodes are put on the axis.
    filter_order : int or None
        Optional exponential filter :math:`e^{-36 (k/n)^p}` applied to the
        coefficients (used by the dynamics to damp round-off in the
        fourth-derivative bending force); None = no filter.

    Attributes
    ----------
    points, normals, H, K, lap_H, kappa_s, kappa_phi, height, normal_z, up,
    weights, area, volume, centroid, min_height, n (= N, the number of nodes),
    degree (= N - 1, of the series), t, ds_dt (= s'), arclength (cumulative
    s(t_j)), length, resolution_error (:class:`vesiclekit.protocols.Geometry`).
    """

    def __init__(self, points, filter_order: int | None = None):
        p = check_finite_array("meridian points", points)
        if p.ndim != 2 or p.shape[1] != 2:
            raise ParameterError(f"meridian points have shape {p.shape}: must be (N, 2)")
        N = p.shape[0]
        check_int("number of meridian nodes", N, ge=7)
        p = p.copy()
        if p[0, 0] > p[-1, 0]:
            p = p[::-1].copy()
        p[0, 1] = 0.0
        p[-1, 1] = 0.0
        self.N = N
        #: number of nodes (the rows of ``points``), as for every geometry
        self.n = N
        #: degree of the cosine series of x, ``N - 1`` (the highest wavenumber)
        self.degree = N - 1
        S = spectral_matrices(N)
        #: the spectral matrices of N nodes (:func:`spectral_matrices`), shared
        self.spectral = S
        self._S = S
        self.t = S["t"]
        if filter_order is None:
            fa, fb = S["ones_c"], S["ones_s"]
        else:
            fa = np.exp(-36.0 * (S["kc"] / self.degree) ** filter_order)
            fb = np.exp(-36.0 * (S["ks"] / self.degree) ** filter_order)
        a, b, rows = meridian_derivatives(
            np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1]), S["Aeven"],
            S["Aodd"], S["Ccos"], S["Csin"], S["SinC"], S["CosS"], S["kc"], S["ks"],
            S["kc2"], S["ks2"], fa, fb)
        out, scal = meridian_geometry(a, b, rows, rows[6] ** 3, S["Aeven"], S["SinC"],
                                      S["Ccos"], S["Sint"], S["kc"], S["kc2"], S["v"],
                                      S["t"])
        self._set_geometry(out, a, b, scal)

    # -- construction ----------------------------------------------------------
    @classmethod
    def from_parametric(cls, N: int, x_of_t, sigma_of_t, **kw) -> "Meridian":
        """Sample ``x(t), sigma(t)`` at the nodes ``t_j = j pi/(N-1)``."""
        N = check_int("N", N, ge=7)
        t = np.pi * np.arange(N) / (N - 1)
        return cls(np.column_stack([x_of_t(t), sigma_of_t(t)]), **kw)

    @classmethod
    def sphere(cls, N: int, height: float, radius: float = 1.0, **kw) -> "Meridian":
        """A sphere of ``radius`` centred at ``height`` on the axis."""
        check_number("radius", radius, gt=0)
        check_number("height", height)
        return cls.from_parametric(N, lambda t: height - radius * np.cos(t),
                                   lambda t: radius * np.sin(t), **kw)

    @classmethod
    def spheroid(cls, N: int, a: float, b: float, height: float, **kw) -> "Meridian":
        """Spheroid with semi-axis ``a`` along the axis and ``b`` across, centred at ``height``."""
        check_number("a", a, gt=0)
        check_number("b", b, gt=0)
        return cls.from_parametric(N, lambda t: height - a * np.cos(t),
                                   lambda t: b * np.sin(t), **kw)

    # -- geometry ----------------------------------------------------------------
    def _set_geometry(self, rows, a, b, scal):
        """The attributes from :func:`~vesiclekit.axi.meridian_kernel.meridian_geometry`'s
        rows (the formulas of the module docstring)."""
        if not np.isfinite(scal[2]):
            raise ParameterError("meridian has a node where dr/dt = 0: the curve is degenerate")
        x, s, x1, s1, sp, nx, ns, ks, kp, H, K, lap, w, arc, a, cH, cs = rows
        self.coef_x = a
        self.coef_sigma = b
        self.points = np.column_stack([x, s])
        self.ds_dt = sp
        self.dx_dt, self.dsigma_dt = x1, s1
        self.normals = np.column_stack([nx, ns])
        self.kappa_s, self.kappa_phi = ks, kp
        self.H = H
        self.K = K
        self.lap_H = lap
        self.coef_H = cH
        self.v = self._S["v"]
        self.weights = w
        self.area = float(self.weights.sum())
        self.volume = float(scal[0])
        self.centroid = np.array([float(scal[1]), 0.0])
        self.height = self.points[:, 0]
        self.normal_z = nx
        self.up = np.array([1.0, 0.0])
        # arclength s(t) = a0 t + sum a_k sin(kt)/k of the cosine series of s'
        self.coef_ds = cs
        self.length = float(scal[2])
        self.arclength = arc

    @property
    def min_height(self) -> float:
        """Smallest height of the membrane (the gap to the wall), from the spectral curve."""
        return self.min_location()[1]

    def min_location(self):
        """``(t, height)`` of the lowest point of the spectral curve (t = 0: the bottom pole).

        Found once per meridian (the gap, the contact test, the clustering and the image
        quadrature all ask for it)."""
        found = self.__dict__.get("_min_location")
        if found is None:
            i = int(np.argmin(self.points[:, 0]))
            # the bottom pole is the minimum when x'' >= 0 just off it
            if i == 0 and float(_pole_curvature_row(self.N) @ self.coef_x) >= 0:
                found = (0.0, float(self.points[0, 0]))
            else:
                found = self._refine_min(i, with_t=True)
            self._min_location = found
        return found

    def _refine_min(self, i, with_t=False):
        lo = self.t[max(i - 1, 0)]
        hi = self.t[min(i + 1, self.degree)]
        tt = np.linspace(lo, hi, 41)
        xx = eval_even(self.coef_x, tt)
        j = int(np.argmin(xx))
        tm = tt[j]
        for _ in range(8):  # Newton on x'(t) = 0
            d1 = eval_even(self.coef_x, tm, 1)
            d2 = eval_even(self.coef_x, tm, 2)
            if d2 <= 0:
                break
            tm = float(np.clip(tm - d1 / d2, lo, hi))
        xm = float(eval_even(self.coef_x, tm))
        if xm > xx.min():
            tm, xm = float(tt[j]), float(xx.min())
        return (tm, xm) if with_t else xm

    @property
    def resolution_error(self) -> float:
        r"""Estimated interpolation error of the curve (R0): the sum of
        :math:`|a_k| + |b_k|` over the top third of the spectrum, :math:`k > 2n/3`.

        For a resolved shape the coefficients decay fast and this is tiny; a
        feature the nodes cannot follow (a kink, a sawtooth from node to node)
        leaves its amplitude there.  The curve between the nodes is only known
        to about this accuracy, so heights, and a gap, smaller than it are not
        resolved.
        """
        err = self.__dict__.get("_resolution_error")
        if err is None:
            k0 = (2 * self.degree) // 3
            err = float(np.abs(self.coef_x[k0:]).sum() + np.abs(self.coef_sigma[k0 - 1:]).sum())
            self._resolution_error = err
        return err

    @property
    def reduced_volume(self) -> float:
        r"""Reduced volume :math:`6\sqrt\pi V/A^{3/2}`."""
        return 6.0 * math.sqrt(math.pi) * self.volume / self.area**1.5

    def integrate(self, g) -> float:
        r""":math:`\int_S g\,dS` for node values ``g`` of an even (axisymmetric) field."""
        return float(np.dot(self.weights, g))

    def bending_energy(self) -> float:
        r"""Helfrich energy :math:`E = 2\int H^2\,dS` (units of :math:`\kappa_b`)."""
        return 2.0 * self.integrate(self.H**2)

    def evaluate(self, t):
        """Curve points (M, 2) at arbitrary parameter values ``t``."""
        return np.column_stack([eval_even(self.coef_x, t), eval_odd(self.coef_sigma, t)])

    def arclength_at(self, t):
        """Cumulative arclength s(t) from the bottom pole."""
        t = np.asarray(t, dtype=float)
        cs = self.coef_ds
        k = self._S["kc"][1:]
        return cs[0] * t + (np.sin(np.outer(t.ravel(), k)) @ (cs[1:] / k)).reshape(t.shape)

    # -- redistribution ------------------------------------------------------------
    def redistribute(self, N: int | None = None, cluster: float = 0.0,
                     cluster_width: float = 0.2, profile: str = "gauss",
                     **kw) -> "Meridian":
        r"""The same curve with new nodes placed by a smooth arclength monitor.

        Nodes are put at :math:`\Phi(s_j) = j/n\,\Phi(L)` with node density
        :math:`\rho(s) = 1 + \sum_i c_i\,[e^{-((s-s^*)/w_i)^2} + e^{-((s+s^*)/w_i)^2}]`,
        :math:`s^*` the arclength of the point of smallest height (the bottom
        pole unless the membrane is dimpled), :math:`c_i` = ``cluster`` and
        :math:`w_i` = ``cluster_width``; ``cluster = 0`` gives equal arclength.  The
        density is even about the pole so the new parametrisation keeps the
        parity of the representation.

        With ``profile = "algebraic"`` each Gaussian is replaced by
        :math:`(1 + u^2)^{-1/2}`, :math:`u = (s \mp s^*)/w_i`: the extra density
        falls off as :math:`c_i w_i/|s - s^*|`, a geometric grading of the node
        spacing (neighbouring spacings differ by about :math:`\Delta/(c_i w_i)`,
        :math:`\Delta` the spacing far away) instead of the Gaussian's abrupt
        edge.  A core far narrower than the far spacing is then still a smooth
        parametrisation, as long as :math:`c_i w_i` is several :math:`\Delta`.

        Parameters
        ----------
        N : int, optional
            New number of nodes (default: the same).
        cluster : float or sequence of float
            Extra node density at the point of smallest gap (>= 0); several
            values superpose several clusters (e.g. a narrow one for a thin
            film inside a wide one for the electrostatic layer).
        cluster_width : float or sequence of float
            Arclength over which each extra density decays (> 0), one per
            ``cluster`` value.
        profile : {"gauss", "algebraic"} or sequence of them
            Shape of each extra density (see above), one for all or one per
            ``cluster`` value.

        Raises
        ------
        RedistributionError
            the inversion did not converge or the new nodes are out of order
            (possible only when the curve's arclength rate is not positive
            between the nodes).
        """
        s_new = self.wanted_arclengths(N, cluster, cluster_width, profile)
        return Meridian(self.evaluate(self._parameters_at_arclengths(s_new)), **kw)

    def wanted_arclengths(self, N: int | None = None, cluster: float = 0.0,
                          cluster_width: float = 0.2, profile: str = "gauss") -> np.ndarray:
        r"""The arclengths :math:`s_j` at which :meth:`redistribute` (same arguments) puts
        its nodes: :math:`\Phi(s_j) = j/n\,\Phi(L)`."""
        N = self.N if N is None else check_int("N", N, ge=7)
        terms = _cluster_terms(cluster, cluster_width, profile)
        L = self.length
        if not any(c for c, _, _ in terms):
            # a uniform density: Phi(s) = s, the nodes at equal arclength (the numbers
            # the inversion below returns at its first test)
            s_new = np.linspace(0.0, L, N)
            s_new[0], s_new[-1] = 0.0, L
            return s_new
        # where the gap is smallest, in arclength: from the continuous minimum of the
        # spectral curve (a node index would jump from node to node on a dimpled
        # bottom, and every jump would trigger a remesh)
        tmin = self.min_location()[0]
        s_star = float(self.arclength_at(tmin)) if tmin > 0 else 0.0

        # Phi' = rho >= 1, so Phi is strictly increasing and its bracketed inversion
        # cannot fail (plain Newton overshoots where rho has its steep flanks and can
        # leave the nodes out of order)
        def Phi(s):
            return _cumulative_node_density(s, terms, s_star)

        def rho(s):
            return _node_density(s, terms, s_star)

        target = np.linspace(Phi(0.0), Phi(L), N)
        s_new = invert_increasing(Phi, rho, target, 0.0, L, np.linspace(0.0, L, N),
                                  tol=1e-14 * L, what="the cumulative node density")
        s_new[0], s_new[-1] = 0.0, L
        return s_new

    def _parameters_at_arclengths(self, s_new):
        """The parameters t_j in [0, pi] with s(t_j) = ``s_new[j]``: the inversion of
        the arclength s(t), whose derivative s' is the cosine series of |r'(t)|.

        Raises RedistributionError if the t_j come out of order."""
        L = self.length
        cs = self.coef_ds
        tn = invert_increasing(self.arclength_at, lambda t: eval_even(cs, t), s_new, 0.0,
                               np.pi, np.pi * s_new / L, tol=1e-15,
                               what="the arclength s(t)")
        tn[0], tn[-1] = 0.0, np.pi
        if not np.all(np.diff(tn) > 0):
            j = int(np.argmin(np.diff(tn)))
            raise RedistributionError(
                f"redistribution puts nodes out of order (t[{j + 1}] - t[{j}] = "
                f"{tn[j + 1] - tn[j]:.3g}): the arclength of the curve is not increasing "
                "between its nodes")
        return tn

    def __repr__(self):
        return (f"Meridian(N={self.N}, area={self.area:.6g}, volume={self.volume:.6g}, "
                f"gap={self.min_height:.4g})")
