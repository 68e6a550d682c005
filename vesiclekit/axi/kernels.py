r"""Ring Stokeslets over the azimuth (numba: one module, its loops share the ring helpers).

A ring of force of density :math:`f = f_x e_x + f_\sigma e_\sigma` per unit
length of meridian, at :math:`(x, \sigma)`, drives at :math:`(x_0, \sigma_0)`

.. math:: u_\alpha(x_0,\sigma_0) = \frac{1}{4\pi}\int M_{\alpha\beta}\, f_\beta\, dl,\qquad
          M_{\alpha\beta} = \sigma\int_0^{2\pi} e_\alpha\cdot G\cdot e_\beta(\phi)\,d\phi,

with :math:`G = I/r + rr/r^3` (vesiclekit's unit-g0 normalisation, book/reference.md,
"Conventions").  With :math:`\hat x = x_0 - x`, :math:`d^2 = \hat x^2 + (\sigma-\sigma_0)^2`,
:math:`D^2 = \hat x^2 + (\sigma+\sigma_0)^2`, :math:`m = k^2 = 4\sigma\sigma_0/D^2`,
:math:`m_1 = k'^2 = d^2/D^2` and :math:`I_{nm} = \int_0^{2\pi}\cos^m\phi\, r^{-n}d\phi`:

.. math::

    M_{xx} &= \sigma(I_{10} + \hat x^2 I_{30}),\qquad
    M_{x\sigma} = \sigma\hat x(\sigma_0 I_{31} - \sigma I_{30}),\qquad
    M_{\sigma x} = \sigma\hat x(\sigma_0 I_{30} - \sigma I_{31}),\\
    M_{\sigma\sigma} &= \sigma\Big[\tfrac32 I_{11}
        + \tfrac12\big((\sigma_0-\sigma)^2 - \hat x^2\big) I_{31} - \frac{2(K-E)}{D}\Big],

and, with :math:`K, E` the complete elliptic integrals of parameter :math:`m`,
:math:`S = (K-E)/K`, :math:`T = 2S/m - 1`, :math:`U = m(1+T)/2 - T`:

.. math::

    I_{10} = \frac{4K}{D},\quad I_{11} = \frac{4KT}{D},\quad
    I_{30} = \frac{4E}{D d^2},\quad I_{31} = \frac{4KU}{D d^2}.

These forms have no cancellation anywhere: :math:`T` is summed from the
arithmetic-geometric mean (AGM) without ever forming :math:`K - E` as a
difference (so the axis, :math:`m\to0`, keeps all digits), and :math:`m_1` is
formed as :math:`d^2/D^2` (so the self point, :math:`m_1 \to 0`, keeps all
digits; :math:`K \sim \ln(4/k')` there).  The :math:`\sigma\sigma_0(I_{31}-I_{30})`
part of :math:`M_{\sigma\sigma}` was reduced analytically to :math:`-2(K-E)/D`
for the same reason.

Every ring kernel is the azimuthal integral of a point kernel of
:mod:`vesiclekit.greens`, where each Green's function is written once: the free
ring Stokeslet above (:func:`ring_free`) and the image ring kernel in closed form
(:func:`ring_image_closed`) are those integrals done analytically, in elliptic
integrals; the others (:func:`ring_image`, :func:`ring_double`,
:func:`ring_double_image`) integrate the point kernels numerically.

Wall images (Blake 1971; book/reference.md, "Exact solutions"): the image part of
Blake's tensor (:func:`vesiclekit.greens.blake_image`) is smooth on the membrane (its
singularity lies below the wall), so its azimuthal integral can be done
numerically: a periodic trapezoid rule whose size follows from the distance
of the complex singularity, :math:`\cosh\phi^* = 1 + \xi^2/2` with
:math:`\xi^2 = d_*^2/(\sigma\sigma_0)`, and, when the ring nearly touches the
image (small gap, :math:`\xi < 2`), Gauss-Legendre panels graded geometrically
toward :math:`\phi = 0`, where the integrand peaks with width :math:`\xi`
(:func:`azimuth_rule`).  The solver uses the closed form, which costs one AGM
whatever the gap.

The double layer is the one of both solvers (book/reference.md, "Conventions"):
:math:`\mathcal D[u](x_0) = -\frac{1}{8\pi}\int u\cdot T(y, x_0)\cdot n\,dS`, with
:math:`T` the stress at :math:`y` of a point force at :math:`x_0`
(:func:`vesiclekit.greens.stresslet`, :func:`vesiclekit.greens.blake_image_stresslet`).
"""
from __future__ import annotations

import math

import numpy as np

from ..config import jit
from ..greens import blake_image, blake_image_stresslet, stresslet

PI = math.pi
INV_8PI = 1.0 / (8.0 * math.pi)

# 12-point Gauss-Legendre on [0, 1] for the graded azimuthal panels
_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
GL12_X = 0.5 * (_GL_X + 1.0)
GL12_W = 0.5 * _GL_W
#: the folded trapezoid nodes cos(k h) of 8 and 10 azimuthal points, and the xi^2 from
#: which azimuth_rule takes 8 (30/acosh(1 + xi^2/2) <= 8)
COS8 = np.cos(2.0 * math.pi / 8 * np.arange(5))
COS10 = np.cos(2.0 * math.pi / 10 * np.arange(6))
XI2_EIGHT = 2.0 * (math.cosh(30.0 / 8.0) - 1.0)


@jit
def azimuth_rule(d2, ss0, ng):
    r"""The azimuthal quadrature shared by the numerical ring kernels.

    Their integrands, even in :math:`\phi`, peak at :math:`\phi = 0` with width
    :math:`\xi`, :math:`\xi^2 = d^2/(\sigma\sigma_0)` (``d2`` the squared distance
    of the two meridian points, or of the target and the image source, ``ss0``
    :math:`= \sigma\sigma_0`); their complex singularity lies at
    :math:`\cosh\phi^* = 1 + \xi^2/2`.  The integral over :math:`[0, 2\pi]` is
    folded onto :math:`[0, \pi]`:

    * :math:`\xi^2 > 4`: periodic trapezoid of :math:`n_\phi = \max(8,
      \lceil 30/\phi^*\rceil)` points (made even), :math:`h = 2\pi/n_\phi`,
      nodes :math:`\phi_k = kh`, :math:`k = 0..n_\phi/2`, weights :math:`2h`
      (:math:`h` at both ends): one "panel" of :math:`n_\phi/2 + 1` nodes;
    * :math:`\xi^2 \le 4`: ``ng``-point Gauss-Legendre panels
      :math:`[0, \xi/2], [\xi/2, \xi], [\xi, 2\xi], \dots` up to :math:`\pi`,
      weights doubled by the fold.

    A kernel loops ``for p in range(npan)``, takes ``lo, L = azimuth_panel(p, h, half_xi)``,
    then ``for k in range(nper)`` gets ``phi, w = azimuth_node(k, nper, lo, L, h, gx, gw)``.

    Returns
    -------
    npan, nper : int
        Number of panels and of nodes per panel.
    h : float
        The trapezoid step, or 0.0 for the graded panels.
    half_xi : float
        :math:`\xi/2`, the end of the first graded panel.
    """
    xi2 = d2 / ss0 if ss0 > 0.0 else 1e300
    if xi2 > 4.0:
        im = math.acosh(1.0 + 0.5 * xi2) if xi2 < 1e250 else 700.0
        nphi = int(math.ceil(30.0 / im))
        if nphi < 8:
            nphi = 8
        if nphi % 2 == 1:
            nphi += 1
        return 1, nphi // 2 + 1, 2.0 * PI / nphi, 0.0
    half_xi = 0.5 * math.sqrt(xi2)
    # the panels double in length until one reaches pi
    npan = 1
    hi = half_xi
    while hi < PI:
        hi = 2.0 * hi
        npan += 1
    return npan, ng, 0.0, half_xi


@jit
def azimuth_panel(p, h, half_xi):
    r"""Start and length ``lo, L`` of graded panel ``p`` of :func:`azimuth_rule`:
    :math:`[\xi 2^{p-2}, \xi 2^{p-1}]` (the first from 0), the last cut at :math:`\pi`
    (0, 0 for the trapezoid, which needs neither)."""
    if h > 0.0:
        return 0.0, 0.0
    lo = math.ldexp(half_xi, p - 1) if p > 0 else 0.0
    hi = math.ldexp(half_xi, p)
    if hi > PI:
        hi = PI
    return lo, hi - lo


@jit
def azimuth_node(k, nper, lo, L, h, gx, gw):
    r"""Angle and weight ``phi, w`` of node ``k`` (of ``nper``) of a panel of
    :func:`azimuth_rule`: the trapezoid (``h > 0``) or the graded panel ``lo, L``
    (``gx, gw`` Gauss-Legendre on [0, 1])."""
    if h > 0.0:
        w = h if (k == 0 or k == nper - 1) else 2.0 * h
        return k * h, w
    return lo + L * gx[k], 2.0 * L * gw[k]


@jit
def ellip_ket(m, m1):
    r"""Complete elliptic integrals from the AGM, accurate at both ends.

    Parameters
    ----------
    m, m1 : float
        The parameter :math:`m = k^2` and its complement :math:`m_1 = 1 - m`,
        both given (each computed without cancellation by the caller).

    Returns
    -------
    K, E, T : float
        :math:`K(m)`, :math:`E(m)` and :math:`T = 2(K-E)/(mK) - 1 =
        \sum_{n\ge1}2^n c_n^2/m` (finite as :math:`m\to0`, where it is
        :math:`m/8 + O(m^2)`).  AGM: :math:`a_0 = 1, b_0 = k'`,
        :math:`c_{n} = (a_{n-1}-b_{n-1})/2 = c_{n-1}^2/(4a_n)`,
        :math:`K = \pi/(2a_\infty)`, :math:`E = K(1 - \sum_{n\ge0}2^{n-1}c_n^2)`.
    """
    kp = math.sqrt(m1)
    a = 1.0
    b = kp
    # c_1 = (1 - k')/2 = m / (2 (1 + k'))
    c = m / (2.0 * (1.0 + kp))
    q = m / (4.0 * (1.0 + kp) * (1.0 + kp))  # c_1^2 / m
    T = 2.0 * q
    p2 = 2.0
    for _ in range(40):
        an = 0.5 * (a + b)
        b = math.sqrt(a * b)
        a = an
        # c_{n+1} = c_n^2 / (4 a_{n+1}): no difference of nearly equal a, b
        r = c / (4.0 * (0.5 * (a + b)))
        c = c * r
        q = q * r * r
        p2 *= 2.0
        T += p2 * q
        # the next c is below c^2/(4a) < 2.5e-19 a: a and T have all their digits
        if c < 1e-9 * a:
            break
    a = 0.5 * (a + b)
    K = PI / (2.0 * a)
    S = 0.5 * m * (1.0 + T)
    E = K * (1.0 - S)
    return K, E, T


@jit
def ring_free(x0, s0, xh, ds, s):
    r"""Free-space ring Stokeslet :math:`M_{\alpha\beta}` (module docstring).

    Parameters
    ----------
    x0, s0 : float
        Target (axial coordinate, distance from the axis).
    xh : float
        :math:`\hat x = x_0 - x` (given directly so that near-self pairs keep digits).
    ds : float
        :math:`\sigma - \sigma_0` (likewise).
    s : float
        Source distance from the axis :math:`\sigma`.

    Returns
    -------
    Mxx, Mxs, Msx, Mss : float
    """
    d2 = xh * xh + ds * ds
    D2 = xh * xh + (s + s0) * (s + s0)
    m = 4.0 * s * s0 / D2
    K, E, T = ellip_ket(m, d2 / D2)
    return _ring_free_ket(s0, xh, ds, s, d2, math.sqrt(D2), m, K, E, T)


@jit
def _ring_free_ket(s0, xh, ds, s, d2, D, m, K, E, T):
    """:func:`ring_free` from its elliptic integrals (shared with the image kernel, whose
    mirrored ring has the same parameter :math:`m`)."""
    U = 0.5 * m * (1.0 + T) - T
    c1 = 4.0 / D           # two divisions, the rest products: divisions are the slow part
    c3 = c1 / d2
    I10 = c1 * K
    I11 = c1 * K * T
    I30 = c3 * E
    I31 = c3 * K * U
    KmE = K * 0.5 * m * (1.0 + T)
    Mxx = s * (I10 + xh * xh * I30)
    Mxs = s * xh * (s0 * I31 - s * I30)
    Msx = s * xh * (s0 * I30 - s * I31)
    Mss = s * (1.5 * I11 + 0.5 * (ds * ds - xh * xh) * I31 - 0.5 * c1 * KmE)
    return Mxx, Mxs, Msx, Mss


@jit
def _blake_image_meridian(x0, s0, x, s, c, sn):
    r"""Image part of Blake's tensor (:func:`vesiclekit.greens.blake_image`) projected on
    the meridian directions at one azimuth: target :math:`(\sigma_0, 0, x_0)`, source
    :math:`(\sigma c, \sigma s, x)`; output axial and radial at the target, force axial
    and along :math:`e_\sigma(\phi) = (c, s, 0)`.  Returns (xx, x sigma, sigma x, sigma sigma).
    """
    ux_a, _, uz_a = blake_image(s0, 0.0, x0, s * c, s * sn, x, 0.0, 0.0, 1.0)
    ux_b, _, uz_b = blake_image(s0, 0.0, x0, s * c, s * sn, x, c, sn, 0.0)
    return uz_a, uz_b, ux_a, ux_b


@jit
def ring_image(x0, s0, x, s, gx, gw):
    r"""Wall-image part of the ring Blake kernel, :math:`M^{img}_{\alpha\beta}`, numerically.

    Azimuthal integral of :func:`vesiclekit.greens.blake_image`, done by
    :func:`azimuth_rule` (module docstring); the result includes the factor :math:`\sigma`.

    Parameters
    ----------
    x0, s0 : float
        Target.
    x, s : float
        Source (its height ``x`` is Blake's ``h``).
    gx, gw : arrays
        Gauss-Legendre nodes and weights on [0, 1] for the graded panels.
    """
    o0 = 0.0
    o1 = 0.0
    o2 = 0.0
    o3 = 0.0
    dst2 = (x0 + x) * (x0 + x) + (s0 - s) * (s0 - s)
    npan, nper, h, half_xi = azimuth_rule(dst2, s * s0, gx.size)
    # trapezoid nodes by rotating (c, sn) through h: one cos/sin per ring, not per node
    cr = math.cos(h)
    sr = math.sin(h)
    c = 1.0
    sn = 0.0
    for p in range(npan):
        lo, L = azimuth_panel(p, h, half_xi)
        for k in range(nper):
            phi, w = azimuth_node(k, nper, lo, L, h, gx, gw)
            if h == 0.0:
                c = math.cos(phi)
                sn = math.sin(phi)
            a, b, cc, d = _blake_image_meridian(x0, s0, x, s, c, sn)
            o0 += w * a
            o1 += w * b
            o2 += w * cc
            o3 += w * d
            c, sn = c * cr - sn * sr, sn * cr + c * sr
    return s * o0, s * o1, s * o2, s * o3


@jit
def ring_image_closed(x0, s0, x, s, gx, gw):
    r"""Wall-image ring kernel in closed form: the analytic azimuthal integral of
    :func:`vesiclekit.greens.blake_image` (complete elliptic integrals).

    The image part of Blake's tensor is :math:`-G(R)` (the free ring Stokeslet
    of the mirrored source ring, axial offset :math:`R_3 = x_0 + x`) plus the
    doublets :math:`2h\,m_j B_{ij}` (their formula in :mod:`vesiclekit.greens`), whose
    azimuthal integrals are, with :math:`I_{nm}` formed at the image distances and
    :math:`h = x`,

    .. math::

        D_{xx} &= 2hx_0\,(I_{30} - 3R_3^2 I_{50}),\\
        D_{x\sigma} &= 2h[(\sigma_0 I_{31} - \sigma I_{30}) + 3R_3x_0(\sigma_0I_{51} - \sigma I_{50})],\\
        D_{\sigma x} &= 2h[(\sigma_0 I_{30} - \sigma I_{31}) - 3R_3x_0(\sigma_0I_{50} - \sigma I_{51})],\\
        D_{\sigma\sigma} &= 2hx_0[3((\sigma_0^2+\sigma^2)I_{51} - \sigma\sigma_0(I_{50}+I_{52})) - I_{31}],

    :math:`I_{50} = \frac{4}{D^5}J_5`, :math:`I_{51} = \frac4{D^5}(AJ_5 - BE/m_1)`,
    :math:`I_{52} = \frac4{D^5}(A^2J_5 - 2ABE/m_1 + B^2K)`, :math:`A = 2/m - 1`,
    :math:`B = 2/m`, :math:`J_5 = (2(2-m)E - m_1K)/(3m_1^2)`.  The :math:`A, B`
    combinations cancel as :math:`m \to 0` (rings near the axis); there, for
    :math:`m < 0.1`, the integrals :math:`I_{nm}` themselves are summed by
    :func:`azimuth_rule`'s trapezoid rule (:func:`_image_integrals_trapezoid`; the
    integrand is so smooth that it needs ~5 points).  Both agree with
    :func:`ring_image` to 1e-10 (``tests/test_axi_kernels.py``).
    """
    R3 = x0 + x
    ds = s - s0
    d2 = R3 * R3 + ds * ds
    D2 = R3 * R3 + (s + s0) * (s + s0)
    m = 4.0 * s * s0 / D2
    if m < 0.1:
        I10, I11, I30, I31, I3d, I50, I51, I52 = _image_integrals_trapezoid(R3, s0, s, d2)
        fxx = s * (I10 + R3 * R3 * I30)
        fxs = s * R3 * (s0 * I31 - s * I30)
        fsx = s * R3 * (s0 * I30 - s * I31)
        fss = s * (1.5 * I11 + 0.5 * (ds * ds - R3 * R3) * I31 + s * s0 * I3d)
    else:
        m1 = d2 / D2
        K, E, T = ellip_ket(m, m1)
        D = math.sqrt(D2)
        U = 0.5 * m * (1.0 + T) - T
        c3 = 4.0 / (D * d2)
        I30 = c3 * E
        I31 = c3 * K * U
        inv_m1 = 1.0 / m1
        J5 = (2.0 * (2.0 - m) * E - m1 * K) * (inv_m1 * inv_m1 / 3.0)
        B = 2.0 / m
        A = B - 1.0
        c5 = c3 * m1 / D2     # 4/D^5, as d2 = m1 D^2
        Em1 = E * inv_m1
        I50 = c5 * J5
        I51 = c5 * (A * J5 - B * Em1)
        I52 = c5 * (A * A * J5 - 2.0 * A * B * Em1 + B * B * K)
        # the mirrored free ring: the same m, m1, hence the same K, E, T
        fxx, fxs, fsx, fss = _ring_free_ket(s0, R3, ds, s, d2, D, m, K, E, T)
    h = x
    dxx = 2.0 * h * x0 * (I30 - 3.0 * R3 * R3 * I50)
    dxs = 2.0 * h * ((s0 * I31 - s * I30) + 3.0 * R3 * x0 * (s0 * I51 - s * I50))
    dsx = 2.0 * h * ((s0 * I30 - s * I31) - 3.0 * R3 * x0 * (s0 * I50 - s * I51))
    dss = 2.0 * h * x0 * (3.0 * ((s0 * s0 + s * s) * I51 - s * s0 * (I50 + I52)) - I31)
    return -fxx + s * dxx, -fxs + s * dxs, -fsx + s * dsx, -fss + s * dss


@jit
def _image_integrals_trapezoid(R3, s0, s, d2):
    r""":math:`I_{10}, I_{11}, I_{30}, I_{31}, \int(\cos\phi - 1)r^{-3}, I_{50}, I_{51},
    I_{52}` of the mirrored ring (axial offset ``R3``, squared distance ``d2`` in the
    meridian plane) by :func:`azimuth_rule`'s periodic trapezoid (rings with
    :math:`m < 0.1`, where :math:`\xi^2 > 36`: one panel), with
    :math:`r^2 = d^2 + 2\sigma\sigma_0(1 - \cos\phi)`."""
    ss0 = s * s0
    # azimuth_rule's n_phi = max(8, ceil(30/phi*)) is 8 or 10 for xi^2 > 36: its nodes
    # from tables instead of an acosh and a rotation per ring
    if ss0 <= 0.0 or d2 >= XI2_EIGHT * ss0:
        cosk = COS8
    else:
        cosk = COS10
    nper = cosk.size
    h = 2.0 * PI / (2 * (nper - 1))
    o10 = o11 = o30 = o31 = o3d = o50 = o51 = o52 = 0.0
    for k in range(nper):
        c = cosk[k]
        w = h if (k == 0 or k == nper - 1) else 2.0 * h
        r2 = d2 + 2.0 * ss0 * (1.0 - c)
        ir = 1.0 / math.sqrt(r2)
        ir2 = ir * ir
        ir3 = ir * ir2
        ir5 = ir3 * ir2
        o10 += w * ir
        o11 += w * c * ir
        o30 += w * ir3
        o31 += w * c * ir3
        o3d += w * (c - 1.0) * ir3
        o50 += w * ir5
        o51 += w * c * ir5
        o52 += w * c * c * ir5
    return o10, o11, o30, o31, o3d, o50, o51, o52


# -----------------------------------------------------------------------------
# assembly: kernel values times quadrature weights, target by target.  Each pair
# is evaluated by one helper, shared by the matrix (``*_kernels``) and the
# matrix-free (``*_apply``) form of the same sum.
# -----------------------------------------------------------------------------
@jit
def _far_ring(tx, ts, px, ps, i, p):
    """:func:`ring_free` between target ``i`` and shared point ``p``."""
    return ring_free(tx[i], ts[i], tx[i] - px[p], ps[p] - ts[i], ps[p])


@jit
def _local_ring(tx, ts, dx, dsg, ps, i, l):
    """:func:`ring_free` between target ``i`` and its own local point ``l``, from the
    accurate differences ``dx, dsg``."""
    return ring_free(tx[i], ts[i], -dx[i, l], dsg[i, l], ps[i, l])


@jit
def _image_ring(tx, ts, px, ps, gx, gw, i, p):
    """:func:`ring_image_closed` between target ``i`` and point ``p``."""
    return ring_image_closed(tx[i], ts[i], px[p], ps[p], gx, gw)


# (the pair helpers return the bare kernel values and the loops apply skip and weight:
# folding those into the helpers halved the speed of the far sums)
@jit
def free_far_kernels(tx, ts, px, ps, pw, panel_of_point, lo, hi):
    r"""Free-space kernels between targets and a shared set of quadrature points.

    ``Kw[i, p] = w_p M(target i, point p)`` (four components), zero for the
    points whose panel index is in ``[lo[i], hi[i])``: those panels are
    integrated by the target's own singular rule.
    """
    N = tx.size
    Q = px.size
    Kw = np.zeros((N, Q, 4))
    for i in range(N):
        for p in range(Q):
            pan = panel_of_point[p]
            if pan >= lo[i] and pan < hi[i]:
                continue
            Mxx, Mxs, Msx, Mss = _far_ring(tx, ts, px, ps, i, p)
            w = pw[p]
            Kw[i, p, 0] = w * Mxx
            Kw[i, p, 1] = w * Mxs
            Kw[i, p, 2] = w * Msx
            Kw[i, p, 3] = w * Mss
    return Kw


@jit
def free_local_kernels(tx, ts, dx, dsg, ps, pw):
    r"""Free-space kernels at each target's own (singular) quadrature points.

    ``dx[i, l] = x(t_l) - x_i`` and ``dsg[i, l] = sigma(t_l) - sigma_i`` are
    given as accurate differences; ``ps`` the source sigma, ``pw`` the weights
    (including ``s'``).
    """
    N, L = dx.shape
    Kw = np.zeros((N, L, 4))
    for i in range(N):
        for l in range(L):
            w = pw[i, l]
            if w == 0.0:
                continue
            Mxx, Mxs, Msx, Mss = _local_ring(tx, ts, dx, dsg, ps, i, l)
            Kw[i, l, 0] = w * Mxx
            Kw[i, l, 1] = w * Mxs
            Kw[i, l, 2] = w * Msx
            Kw[i, l, 3] = w * Mss
    return Kw


@jit
def image_kernels(tx, ts, px, ps, pw, gx, gw):
    r"""Wall-image kernels ``w_p M^img(target i, point p)`` (no singularity)."""
    N = tx.size
    Q = px.size
    Kw = np.zeros((N, Q, 4))
    for i in range(N):
        for p in range(Q):
            a, b, c, d = _image_ring(tx, ts, px, ps, gx, gw, i, p)
            w = pw[p]
            Kw[i, p, 0] = w * a
            Kw[i, p, 1] = w * b
            Kw[i, p, 2] = w * c
            Kw[i, p, 3] = w * d
    return Kw


@jit
def free_far_apply(tx, ts, px, ps, pw, panel_of_point, lo, hi, fx, fs):
    """:func:`free_far_kernels` applied at once to the density (fx, fs) at the points."""
    N = tx.size
    Q = px.size
    u = np.zeros((N, 2))
    for i in range(N):
        ux = 0.0
        us = 0.0
        for p in range(Q):
            pan = panel_of_point[p]
            if pan >= lo[i] and pan < hi[i]:
                continue
            Mxx, Mxs, Msx, Mss = _far_ring(tx, ts, px, ps, i, p)
            w = pw[p]
            ux += w * (Mxx * fx[p] + Mxs * fs[p])
            us += w * (Msx * fx[p] + Mss * fs[p])
        u[i, 0] = ux
        u[i, 1] = us
    return u


@jit
def free_local_apply(tx, ts, dx, dsg, ps, pw, fx, fs):
    """:func:`free_local_kernels` applied at once to the density at the local points."""
    N, L = dx.shape
    u = np.zeros((N, 2))
    for i in range(N):
        ux = 0.0
        us = 0.0
        for l in range(L):
            w = pw[i, l]
            if w == 0.0:
                continue
            Mxx, Mxs, Msx, Mss = _local_ring(tx, ts, dx, dsg, ps, i, l)
            ux += w * (Mxx * fx[i, l] + Mxs * fs[i, l])
            us += w * (Msx * fx[i, l] + Mss * fs[i, l])
        u[i, 0] = ux
        u[i, 1] = us
    return u


@jit
def image_apply(tx, ts, px, ps, pw, gx, gw, fx, fs):
    """:func:`image_kernels` applied at once to the density at the points."""
    N = tx.size
    Q = px.size
    u = np.zeros((N, 2))
    for i in range(N):
        ux = 0.0
        us = 0.0
        for p in range(Q):
            a, b, c, d = _image_ring(tx, ts, px, ps, gx, gw, i, p)
            w = pw[p]
            ux += w * (a * fx[p] + b * fs[p])
            us += w * (c * fx[p] + d * fs[p])
        u[i, 0] = ux
        u[i, 1] = us
    return u


# -----------------------------------------------------------------------------
# the double layer: the stresslets of vesiclekit.greens over the azimuth
# -----------------------------------------------------------------------------
@jit
def _stresslet_meridian(s0, dx, dsg, s, nx, ns, phi):
    r"""Free stresslet :func:`vesiclekit.greens.stresslet` at one azimuth, projected on the
    meridian directions: :math:`u\cdot T(y - x_0)\cdot n` for the density along
    :math:`e_x` and :math:`e_\sigma(\phi)` (``b``), output axial and radial at the target.

    ``r = y - x_0`` is taken in the source's frame :math:`(e_\sigma(\phi), e_\phi(\phi), e_x)`,
    :math:`r = (\sigma - \sigma_0\cos\phi,\ \sigma_0\sin\phi,\ \hat x)` with
    :math:`\sigma - \sigma_0\cos\phi = (\sigma - \sigma_0) + 2\sigma_0\sin^2(\phi/2)`, so that
    no component loses digits near the self point.  Returns (xx, x sigma, sigma x, sigma sigma).
    """
    c = math.cos(phi)
    sn = math.sin(phi)
    sh = math.sin(0.5 * phi)
    W = dsg + 2.0 * s0 * sh * sh
    R1 = s0 * sn
    a0, a1, a2 = stresslet(W, R1, dx, 0.0, 0.0, 1.0, ns, 0.0, nx)
    b0, b1, b2 = stresslet(W, R1, dx, 1.0, 0.0, 0.0, ns, 0.0, nx)
    # the radial direction at the target is e_x = cos(phi) e_sigma - sin(phi) e_phi
    return a2, b2, c * a0 - sn * a1, c * b0 - sn * b1


@jit
def ring_double(x0, s0, dx, dsg, s, nx, ns, gx, gw):
    r"""Ring double-layer kernel (free space),
    :math:`-\frac{1}{8\pi}\sigma\int_0^{2\pi} u_\beta\cdot T(y - x_0)\cdot n\,d\phi
    = \frac{3}{4\pi}\sigma\int_0^{2\pi}(u_\beta\cdot r)(r\cdot n)\,r_\alpha/r^5\,d\phi`,
    :math:`r = y - x_0`, by numerical azimuthal integration (:func:`azimuth_rule`; the
    integrand peaks at :math:`\phi = 0` with width :math:`d/\sqrt{\sigma\sigma_0}`).

    ``dx = x - x0`` and ``dsg = sigma - sigma0`` at the source, ``(nx, ns)`` its normal.
    """
    o0 = 0.0
    o1 = 0.0
    o2 = 0.0
    o3 = 0.0
    d2 = dx * dx + dsg * dsg
    npan, nper, h, half_xi = azimuth_rule(d2, s * s0, gx.size)
    for p in range(npan):
        lo, L = azimuth_panel(p, h, half_xi)
        for k in range(nper):
            phi, w = azimuth_node(k, nper, lo, L, h, gx, gw)
            a, b, cc, d = _stresslet_meridian(s0, dx, dsg, s, nx, ns, phi)
            o0 += w * a
            o1 += w * b
            o2 += w * cc
            o3 += w * d
    f = -INV_8PI * s
    return f * o0, f * o1, f * o2, f * o3


@jit
def double_kernels(tx, ts, dx, dsg, ps, pnx, pns, pw, skip_lo, skip_hi, pan, gx, gw):
    r"""``w_p K^{DL}(target i, point p)`` for points given per target (``dx`` etc. (N, Q));
    points whose panel index ``pan[i, p]`` is in ``[skip_lo[i], skip_hi[i])`` are skipped."""
    N, Q = dx.shape
    Kw = np.zeros((N, Q, 4))
    for i in range(N):
        for p in range(Q):
            if pan[i, p] >= skip_lo[i] and pan[i, p] < skip_hi[i]:
                continue
            w = pw[i, p]
            if w == 0.0:
                continue
            a, b, c, d = ring_double(tx[i], ts[i], dx[i, p], dsg[i, p], ps[i, p], pnx[i, p],
                                     pns[i, p], gx, gw)
            Kw[i, p, 0] = w * a
            Kw[i, p, 1] = w * b
            Kw[i, p, 2] = w * c
            Kw[i, p, 3] = w * d
    return Kw


@jit
def _image_stresslet_meridian(x0, s0, x, s, nx, ns, c, sn):
    r"""Image stresslet :func:`vesiclekit.greens.blake_image_stresslet` at one azimuth:
    field point on the source ring :math:`(\sigma c, \sigma s, x)`, point force at the
    target :math:`(\sigma_0, 0, x_0)`, contracted with the density along :math:`e_x` and
    :math:`e_\sigma(\phi)` and the normal; output axial and radial at the target.
    Returns (xx, x sigma, sigma x, sigma sigma)."""
    y0 = s * c
    y1 = s * sn
    n0 = ns * c
    n1 = ns * sn
    a0, _, a2 = blake_image_stresslet(y0, y1, x, s0, 0.0, x0, 0.0, 0.0, 1.0, n0, n1, nx)
    b0, _, b2 = blake_image_stresslet(y0, y1, x, s0, 0.0, x0, c, sn, 0.0, n0, n1, nx)
    return a2, b2, a0, b0


@jit
def ring_double_image(x0, s0, x, s, nx, ns, gx, gw):
    r"""Wall-image part of the ring double-layer kernel,
    :math:`-\frac{1}{8\pi}\sigma\int_0^{2\pi} u_\beta\cdot T^{img}\cdot n\,d\phi`, numerical in
    the azimuth by :func:`azimuth_rule`."""
    o0 = 0.0
    o1 = 0.0
    o2 = 0.0
    o3 = 0.0
    dst2 = (x0 + x) * (x0 + x) + (s0 - s) * (s0 - s)
    npan, nper, h, half_xi = azimuth_rule(dst2, s * s0, gx.size)
    for p in range(npan):
        lo, L = azimuth_panel(p, h, half_xi)
        for k in range(nper):
            phi, w = azimuth_node(k, nper, lo, L, h, gx, gw)
            a, b, cc, d = _image_stresslet_meridian(x0, s0, x, s, nx, ns, math.cos(phi),
                                                    math.sin(phi))
            o0 += w * a
            o1 += w * b
            o2 += w * cc
            o3 += w * d
    f = -INV_8PI * s
    return f * o0, f * o1, f * o2, f * o3


@jit
def double_image_kernels(tx, ts, px, ps, pnx, pns, pw, gx, gw):
    """``w_p K^{DL,img}(target i, point p)`` on a shared set of points."""
    N = tx.size
    Q = px.size
    Kw = np.zeros((N, Q, 4))
    for i in range(N):
        for p in range(Q):
            a, b, c, d = ring_double_image(tx[i], ts[i], px[p], ps[p], pnx[p], pns[p], gx, gw)
            w = pw[p]
            Kw[i, p, 0] = w * a
            Kw[i, p, 1] = w * b
            Kw[i, p, 2] = w * c
            Kw[i, p, 3] = w * d
    return Kw
