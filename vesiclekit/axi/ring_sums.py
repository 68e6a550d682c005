r"""The ring-kernel sums of a single-layer solve, arranged so that their loops vectorise
(numba).

:func:`image_sum`, :func:`free_far_sum` and :func:`free_local_sum` compute exactly
what :func:`vesiclekit.axi.kernels.image_apply`, :func:`~vesiclekit.axi.kernels.free_far_apply`
and :func:`~vesiclekit.axi.kernels.free_local_apply` compute, e.g. the image velocity

.. math:: u^{img}_\alpha(x_i) = \sum_p w_p\, M^{img}_{\alpha\beta}(x_i; y_p)\, f_\beta(y_p)

with the closed-form ring kernel of :func:`~vesiclekit.axi.kernels.ring_image_closed`
(and the free ring Stokeslet :func:`~vesiclekit.axi.kernels.ring_free` for the other
two), to the last bit: every kernel value is formed by the same operations in the
same order, and the sum over the points :math:`p` runs in the same order.  Only the
arrangement differs.  The scalar kernels run the arithmetic-geometric mean of one
pair to convergence before they start the next, a chain of dependent square roots
and divisions that keeps the processor waiting; here, for one target, the AGM steps
of all the points advance together (:func:`_agm`: a point whose AGM has converged is
held where the scalar loop would have stopped it), and the trapezoid rule of the
image rings near the axis (:math:`m < 0.1`) runs node by node over all of its
points, so that independent pairs fill the vector units.  The scalar kernels stay
(the matrices of the Jacobian use them, and the tests compare the two).
"""
from __future__ import annotations

import math

import numpy as np

from ..config import jit
from .kernels import COS8, COS10, PI, XI2_EIGHT, _ring_free_ket

#: below this parameter m the image ring's integrals are summed by the trapezoid rule
#: (:func:`vesiclekit.axi.kernels.ring_image_closed`)
M_TRAPEZOID = 0.1


@jit
def _doublet_terms(x0, s0, h, s, r3, I30, I31, I50, I51, I52):
    r"""The doublet part :math:`\sigma D_{\alpha\beta}` of the image ring kernel
    (:func:`~vesiclekit.axi.kernels.ring_image_closed`), ``h`` the source height."""
    dxx = 2.0 * h * x0 * (I30 - 3.0 * r3 * r3 * I50)
    dxs = 2.0 * h * ((s0 * I31 - s * I30) + 3.0 * r3 * x0 * (s0 * I51 - s * I50))
    dsx = 2.0 * h * ((s0 * I30 - s * I31) - 3.0 * r3 * x0 * (s0 * I50 - s * I51))
    dss = 2.0 * h * x0 * (3.0 * ((s0 * s0 + s * s) * I51 - s * s0 * (I50 + I52)) - I31)
    return s * dxx, s * dxs, s * dsx, s * dss


@jit
def _agm(m, m1, n, a, b, c, q, T, live):
    r"""The AGM of :func:`~vesiclekit.axi.kernels.ellip_ket` for ``n`` parameter pairs
    ``m[:n], m1[:n]`` at once: its steps advance for all of them together, and a pair
    that has converged is held where the scalar loop stops it.  Leaves :math:`a_n, b_n`
    (:math:`K = \pi/(a_n + b_n)`) and :math:`T` in ``a, b, T``."""
    for j in range(n):
        kp = math.sqrt(m1[j])
        a[j] = 1.0
        b[j] = kp
        c[j] = m[j] / (2.0 * (1.0 + kp))
        qq = m[j] / (4.0 * (1.0 + kp) * (1.0 + kp))
        q[j] = qq
        T[j] = 2.0 * qq
        live[j] = True
    p2 = 2.0
    for _ in range(40):
        p2 *= 2.0
        nlive = 0
        for j in range(n):
            ap = a[j]
            bp = b[j]
            an = 0.5 * (ap + bp)
            bn = math.sqrt(ap * bp)
            r = c[j] / (4.0 * (0.5 * (an + bn)))
            cn = c[j] * r
            qn = q[j] * r * r
            Tn = T[j] + p2 * qn
            lv = live[j]
            # a converged AGM keeps the values at which the scalar loop broke off
            a[j] = an if lv else ap
            b[j] = bn if lv else bp
            c[j] = cn if lv else c[j]
            q[j] = qn if lv else q[j]
            T[j] = Tn if lv else T[j]
            still = lv and not (cn < 1e-9 * an)
            live[j] = still
            nlive += 1 if still else 0
        if nlive == 0:
            break


@jit
def _closed_form(x0, s0, pxf, psf, R3f, dsvf, d2f, D2f, mf, m1f, idx, nc, a, b, c, q, T,
                 live, k0, k1, k2, k3, g0, g1, g2, g3, cw):
    r"""Kernel values at the points ``idx[:nc]`` (:math:`m \ge 0.1`) of one target: the
    AGM of :func:`~vesiclekit.axi.kernels.ellip_ket` advanced for all of them at once,
    then the closed form; the results go to ``k0..k3`` at the points' own places.
    ``cw`` (8, Q) is scratch: the points' data gathered, so that the loops run over
    contiguous arrays."""
    px, ps, R3, dsv, d2, D2, m, m1 = cw[0], cw[1], cw[2], cw[3], cw[4], cw[5], cw[6], cw[7]
    for j in range(nc):
        p = idx[j]
        px[j] = pxf[p]
        ps[j] = psf[p]
        R3[j] = R3f[p]
        dsv[j] = dsvf[p]
        d2[j] = d2f[p]
        D2[j] = D2f[p]
        m[j] = mf[p]
        m1[j] = m1f[p]
    _agm(m, m1, nc, a, b, c, q, T, live)
    for j in range(nc):
        mm = m[j]
        mp = m1[j]
        s = ps[j]
        r3 = R3[j]
        e2 = d2[j]
        K = PI / (2.0 * (0.5 * (a[j] + b[j])))
        Tt = T[j]
        E = K * (1.0 - 0.5 * mm * (1.0 + Tt))
        D = math.sqrt(D2[j])
        U = 0.5 * mm * (1.0 + Tt) - Tt
        c3 = 4.0 / (D * e2)
        I30 = c3 * E
        I31 = c3 * K * U
        inv_m1 = 1.0 / mp
        J5 = (2.0 * (2.0 - mm) * E - mp * K) * (inv_m1 * inv_m1 / 3.0)
        B = 2.0 / mm
        A = B - 1.0
        c5 = c3 * mp / D2[j]
        Em1 = E * inv_m1
        I50 = c5 * J5
        I51 = c5 * (A * J5 - B * Em1)
        I52 = c5 * (A * A * J5 - 2.0 * A * B * Em1 + B * B * K)
        # the mirrored free ring (kernels._ring_free_ket with the same K, E, T)
        dd = dsv[j]
        c1 = 4.0 / D
        c3f = c1 / e2
        I30f = c3f * E
        I31f = c3f * K * U
        KmE = K * 0.5 * mm * (1.0 + Tt)
        fxx = s * (c1 * K + r3 * r3 * I30f)
        fxs = s * r3 * (s0 * I31f - s * I30f)
        fsx = s * r3 * (s0 * I30f - s * I31f)
        fss = s * (1.5 * (c1 * K * Tt) + 0.5 * (dd * dd - r3 * r3) * I31f - 0.5 * c1 * KmE)
        dxx, dxs, dsx, dss = _doublet_terms(x0, s0, px[j], s, r3, I30, I31, I50, I51, I52)
        g0[j] = -fxx + dxx
        g1[j] = -fxs + dxs
        g2[j] = -fsx + dsx
        g3[j] = -fss + dss
    for j in range(nc):
        p = idx[j]
        k0[p] = g0[j]
        k1[p] = g1[j]
        k2[p] = g2[j]
        k3[p] = g3[j]


@jit
def _trapezoid(x0, s0, px, ps, R3, dsv, d2, m, idx, cosk, eight, o, k0, k1, k2, k3):
    r"""Kernel values at the points of one target with :math:`m < 0.1` whose trapezoid rule
    has the nodes ``cosk`` (8 nodes if ``eight``, else 10:
    :func:`~vesiclekit.axi.kernels._image_integrals_trapezoid`), node by node over all
    of them; ``o`` (10, Q) is scratch for the eight integrals and the points' data."""
    n = 0
    for p in range(px.size):
        if m[p] < M_TRAPEZOID:
            ss0 = ps[p] * s0
            if (ss0 <= 0.0 or d2[p] >= XI2_EIGHT * ss0) == eight:
                idx[n] = p
                n += 1
    if n == 0:
        return
    nper = cosk.size
    h = 2.0 * PI / (2 * (nper - 1))
    o[:, :n] = 0.0
    dg = o[8]
    sg = o[9]
    for j in range(n):
        dg[j] = d2[idx[j]]
        sg[j] = ps[idx[j]] * s0
    for k in range(nper):
        c = cosk[k]
        w = h if (k == 0 or k == nper - 1) else 2.0 * h
        for j in range(n):
            r2 = dg[j] + 2.0 * sg[j] * (1.0 - c)
            ir = 1.0 / math.sqrt(r2)
            ir2 = ir * ir
            ir3 = ir * ir2
            ir5 = ir3 * ir2
            o[0, j] += w * ir
            o[1, j] += w * c * ir
            o[2, j] += w * ir3
            o[3, j] += w * c * ir3
            o[4, j] += w * (c - 1.0) * ir3
            o[5, j] += w * ir5
            o[6, j] += w * c * ir5
            o[7, j] += w * c * c * ir5
    for j in range(n):
        p = idx[j]
        s = ps[p]
        r3 = R3[p]
        dd = dsv[p]
        I10, I11, I30, I31 = o[0, j], o[1, j], o[2, j], o[3, j]
        I3d, I50, I51, I52 = o[4, j], o[5, j], o[6, j], o[7, j]
        fxx = s * (I10 + r3 * r3 * I30)
        fxs = s * r3 * (s0 * I31 - s * I30)
        fsx = s * r3 * (s0 * I30 - s * I31)
        fss = s * (1.5 * I11 + 0.5 * (dd * dd - r3 * r3) * I31 + s * s0 * I3d)
        dxx, dxs, dsx, dss = _doublet_terms(x0, s0, px[p], s, r3, I30, I31, I50, I51, I52)
        k0[p] = -fxx + dxx
        k1[p] = -fxs + dxs
        k2[p] = -fsx + dsx
        k3[p] = -fss + dss


@jit
def image_sum(tx, ts, px, ps, pw, fx, fs):
    r"""The image velocity (N, 2) at the targets ``(tx, ts)`` of the density ``(fx, fs)``
    at the points ``(px, ps)`` with weights ``pw`` (module docstring): the same numbers
    as :func:`vesiclekit.axi.kernels.image_apply`."""
    N = tx.size
    Q = px.size
    u = np.zeros((N, 2))
    R3 = np.empty(Q)
    dsv = np.empty(Q)
    d2 = np.empty(Q)
    D2 = np.empty(Q)
    m = np.empty(Q)
    m1 = np.empty(Q)
    idx = np.empty(Q, dtype=np.int64)
    a = np.empty(Q)
    b = np.empty(Q)
    c = np.empty(Q)
    q = np.empty(Q)
    T = np.empty(Q)
    live = np.empty(Q, dtype=np.bool_)
    k = np.empty((4, Q))
    g = np.empty((4, Q))
    o = np.empty((10, Q))
    cw = np.empty((8, Q))
    for i in range(N):
        x0 = tx[i]
        s0 = ts[i]
        nc = 0
        for p in range(Q):
            r3 = x0 + px[p]
            dd = ps[p] - s0
            e2 = r3 * r3 + dd * dd
            sp = ps[p] + s0
            E2 = r3 * r3 + sp * sp
            mm = 4.0 * ps[p] * s0 / E2
            R3[p] = r3
            dsv[p] = dd
            d2[p] = e2
            D2[p] = E2
            m[p] = mm
            m1[p] = e2 / E2
            if mm >= M_TRAPEZOID:
                idx[nc] = p
                nc += 1
        _closed_form(x0, s0, px, ps, R3, dsv, d2, D2, m, m1, idx, nc, a, b, c, q, T, live,
                     k[0], k[1], k[2], k[3], g[0], g[1], g[2], g[3], cw)
        _trapezoid(x0, s0, px, ps, R3, dsv, d2, m, idx, COS8, True, o,
                   k[0], k[1], k[2], k[3])
        _trapezoid(x0, s0, px, ps, R3, dsv, d2, m, idx, COS10, False, o,
                   k[0], k[1], k[2], k[3])
        ux = 0.0
        us = 0.0
        for p in range(Q):
            w = pw[p]
            ux += w * (k[0, p] * fx[p] + k[1, p] * fs[p])
            us += w * (k[2, p] * fx[p] + k[3, p] * fs[p])
        u[i, 0] = ux
        u[i, 1] = us
    return u


# -----------------------------------------------------------------------------
# the free-space sums: the far field on the shared panels and each target's local rule
# -----------------------------------------------------------------------------
@jit
def _free_block(s0, xh, ds, s, w, fx, fs, n, sc):
    r""":math:`\sum_j w_j M(x_0; y_j) f_j` of the free ring Stokeslet
    (:func:`~vesiclekit.axi.kernels.ring_free`) over ``n`` gathered points, ``xh`` =
    :math:`\hat x = x_0 - x`, ``ds`` = :math:`\sigma - \sigma_0`, ``s`` = :math:`\sigma`;
    ``sc`` (13, Q) is scratch.  Returns ``(u_x, u_sigma)``, summed in the points' order."""
    d2, D2, m, m1 = sc[0], sc[1], sc[2], sc[3]
    a, b, c, q, T = sc[4], sc[5], sc[6], sc[7], sc[8]
    M0, M1, M2, M3 = sc[9], sc[10], sc[11], sc[12]
    live = np.empty(n, dtype=np.bool_)
    for j in range(n):
        e2 = xh[j] * xh[j] + ds[j] * ds[j]
        sp = s[j] + s0
        E2 = xh[j] * xh[j] + sp * sp
        d2[j] = e2
        D2[j] = E2
        m[j] = 4.0 * s[j] * s0 / E2
        m1[j] = e2 / E2
    _agm(m, m1, n, a, b, c, q, T, live)
    for j in range(n):
        K = PI / (2.0 * (0.5 * (a[j] + b[j])))
        E = K * (1.0 - 0.5 * m[j] * (1.0 + T[j]))
        M0[j], M1[j], M2[j], M3[j] = _ring_free_ket(s0, xh[j], ds[j], s[j], d2[j],
                                                    math.sqrt(D2[j]), m[j], K, E, T[j])
    ux = 0.0
    us = 0.0
    for j in range(n):
        ux += w[j] * (M0[j] * fx[j] + M1[j] * fs[j])
        us += w[j] * (M2[j] * fx[j] + M3[j] * fs[j])
    return ux, us


@jit
def free_far_sum(tx, ts, px, ps, pw, panel_of_point, lo, hi, fx, fs):
    """The numbers of :func:`vesiclekit.axi.kernels.free_far_apply` (the points of the
    panels ``[lo[i], hi[i])`` left to target ``i``'s own rule), in vectorising loops."""
    N = tx.size
    Q = px.size
    u = np.zeros((N, 2))
    g = np.empty((6, Q))
    sc = np.empty((13, Q))
    for i in range(N):
        n = 0
        for p in range(Q):
            pan = panel_of_point[p]
            if pan >= lo[i] and pan < hi[i]:
                continue
            g[0, n] = tx[i] - px[p]
            g[1, n] = ps[p] - ts[i]
            g[2, n] = ps[p]
            g[3, n] = pw[p]
            g[4, n] = fx[p]
            g[5, n] = fs[p]
            n += 1
        u[i, 0], u[i, 1] = _free_block(ts[i], g[0], g[1], g[2], g[3], g[4], g[5], n, sc)
    return u


@jit
def free_local_sum(tx, ts, dx, dsg, ps, pw, fx, fs):
    """The numbers of :func:`vesiclekit.axi.kernels.free_local_apply` (each target's own
    singular rule, ``dx, dsg`` the accurate differences from it), in vectorising loops."""
    N, L = dx.shape
    u = np.zeros((N, 2))
    g = np.empty((6, L))
    sc = np.empty((13, L))
    for i in range(N):
        n = 0
        for l in range(L):
            if pw[i, l] == 0.0:
                continue
            g[0, n] = -dx[i, l]
            g[1, n] = dsg[i, l]
            g[2, n] = ps[i, l]
            g[3, n] = pw[i, l]
            g[4, n] = fx[i, l]
            g[5, n] = fs[i, l]
            n += 1
        u[i, 0], u[i, 1] = _free_block(ts[i], g[0], g[1], g[2], g[3], g[4], g[5], n, sc)
    return u
