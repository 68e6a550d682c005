r"""The density of a single-layer solve at its local quadrature points (numba), in one pass.

:meth:`~vesiclekit.axi.solver.AxiStokes.single_layer` needs the geometry and the
density (their cosine and sine series) at every target's own singular quadrature
points: values of :math:`x, \sigma', f_x` and :math:`\sigma, x', f_\sigma`, and the
differences :math:`x(t) - x_i`, :math:`\sigma(t) - \sigma_i` from the target.  Tables
of ``cos(k t)``, ``sin(k t)`` at every one of those points (and the two difference
tables of :func:`~vesiclekit.axi.solver.quadrature_plan`) are the largest arrays of a
solve, too large for the processor's cache: :func:`sample_local` reads each once, for
all eight sums, and the loop is bound by the memory.  The points are the targets
shifted by offsets that repeat from target to target, so
:func:`sample_local_shifted` (what a solve uses) forms the same values by the
angle-addition formulas from tables of the offsets alone, a few classes' worth that
stay in the cache, at the price of twice the multiplications.
:func:`contract_columns` samples the shared panel points, :func:`cos_sin_series`
forms the same values by the rotation recurrence instead of tables.
"""
from __future__ import annotations

import math

import numpy as np

from ..config import jit


@jit
def sample_local(Ec, Es, dEc, dEs, ce, so):
    r"""Cosine and sine series at the local points, and the differences from the target.

    The tables are stored wavenumber first: ``Ec[k, p] = cos(k t_p)``,
    ``Es[k, p] = sin(k t_p)`` (n+1, M) at the M local points; ``dEc, dEs`` the
    differences :math:`\cos(kt) - \cos(kt_i)`, :math:`\sin(kt) - \sin(kt_i)` from
    each point's target, formed without cancellation
    (:func:`~vesiclekit.axi.solver.quadrature_plan`).  ``ce`` (3, n+1): cosine
    coefficients of :math:`x, \sigma', f_x`; ``so`` (3, n+1): sine coefficients of
    :math:`\sigma, x', f_\sigma`.

    Returns
    -------
    ve, vo : (3, M)
        ``ce @ Ec`` and ``so @ Es``.
    dx, dsg : (M,)
        :math:`x(t) - x_i` and :math:`\sigma(t) - \sigma_i`.
    """
    K, M = Ec.shape
    ve = np.zeros((3, M))
    vo = np.zeros((3, M))
    dx = np.zeros(M)
    dsg = np.zeros(M)
    # the inner loop runs along the points: independent sums, one per point, which the
    # compiler vectorises (each is still summed over k in ascending order)
    for k in range(K):
        a0 = ce[0, k]
        a1 = ce[1, k]
        a2 = ce[2, k]
        b0 = so[0, k]
        b1 = so[1, k]
        b2 = so[2, k]
        for p in range(M):
            c = Ec[k, p]
            s = Es[k, p]
            ve[0, p] += c * a0
            ve[1, p] += c * a1
            ve[2, p] += c * a2
            vo[0, p] += s * b0
            vo[1, p] += s * b1
            vo[2, p] += s * b2
            dx[p] += dEc[k, p] * a0
            dsg[p] += dEs[k, p] * b0
    return ve, vo, dx, dsg


@jit
def cos_sin_series(t, ce, so, tc):
    r"""Evaluate cosine and sine series at points ``t`` by the rotation recurrence.

    ``ce`` (Fe, n+1): cosine coefficients (k = 0..n) of even fields; ``so``
    (Fo, n+1): sine coefficients (k = 0..n, entries 0 and n zero) of odd fields;
    ``tc`` the node parameter of each point's target, so that the differences
    :math:`g(t) - g(t_c)` are returned too, formed as
    :math:`-2\sum a_k\sin(k(t+t_c)/2)\sin(k(t-t_c)/2)` and
    :math:`2\sum b_k\cos(k(t+t_c)/2)\sin(k(t-t_c)/2)` (no cancellation when
    :math:`t \to t_c`).

    Returns
    -------
    ve (M, Fe), vo (M, Fo), de (M, Fe), do (M, Fo)
    """
    M = t.size
    Fe, n1 = ce.shape
    Fo = so.shape[0]
    ve = np.zeros((M, Fe))
    vo = np.zeros((M, Fo))
    de = np.zeros((M, Fe))
    do = np.zeros((M, Fo))
    for p in range(M):
        tt = t[p]
        c1 = math.cos(tt)
        s1 = math.sin(tt)
        ca = math.cos(0.5 * (tt + tc[p]))
        sa = math.sin(0.5 * (tt + tc[p]))
        cb = math.cos(0.5 * (tt - tc[p]))
        sb = math.sin(0.5 * (tt - tc[p]))
        ck, sk = 1.0, 0.0
        cak, sak = 1.0, 0.0
        cbk, sbk = 1.0, 0.0
        for f in range(Fe):
            ve[p, f] += ce[f, 0]
        for k in range(1, n1):
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
            cak, sak = cak * ca - sak * sa, sak * ca + cak * sa
            cbk, sbk = cbk * cb - sbk * sb, sbk * cb + cbk * sb
            for f in range(Fe):
                ve[p, f] += ce[f, k] * ck
                de[p, f] -= 2.0 * ce[f, k] * sak * sbk
            for f in range(Fo):
                vo[p, f] += so[f, k] * sk
                do[p, f] += 2.0 * so[f, k] * cak * sbk
    return ve, vo, de, do


@jit
def contract(E, C):
    """``E @ C.T`` for a tall matrix ``E`` (M, K) and a few rows ``C`` (F, K), without BLAS
    threads (which fight numba and other processes for the cores)."""
    return contract_rows(E, C).T.copy()


@jit
def contract_rows(E, C):
    """``C @ E.T`` (F, M): :func:`contract`'s sums, one row per field (each sum over k in
    ascending order)."""
    M, K = E.shape
    F = C.shape[0]
    out = np.zeros((F, M))
    for p in range(M):
        for f in range(F):
            acc = 0.0
            for k in range(K):
                acc += E[p, k] * C[f, k]
            out[f, p] = acc
    return out


@jit
def contract_columns(ET, C):
    """``C @ ET`` (F, M) for a table stored wavenumber first, ``ET`` (K, M): the sums of
    :func:`contract_rows` (each over k in ascending order, so the same numbers), with
    the inner loop along the points, which vectorises."""
    K, M = ET.shape
    F = C.shape[0]
    out = np.zeros((F, M))
    for k in range(K):
        for f in range(F):
            c = C[f, k]
            row = out[f]
            for p in range(M):
                row[p] += ET[k, p] * c
    return out


@jit
def sample_density(coef_x, coef_sigma, fx_nodes, fs_nodes, Aeven, Aodd, kc, EcfT, EsfT, cls,
                   Cd, Sd, Hd, cos_node, sin_node, wf, wl):
    r"""Everything a single-layer solve samples, in one call: the coefficient rows of
    :func:`~vesiclekit.axi.solver._coefficients`, their values at the shared panel
    points (:func:`contract_columns`) and at the local points
    (:func:`sample_local_shifted`), and the weights times the arclength rate there.

    Parameters
    ----------
    coef_x, coef_sigma : arrays
        The meridian's cosine (n+1) and sine (n-1) coefficients.
    fx_nodes, fs_nodes : arrays (N,)
        The density at the nodes.
    Aeven, Aodd, kc : arrays
        :func:`~vesiclekit.axi.meridian.spectral_matrices`' analysis matrices and
        wavenumbers.
    EcfT, EsfT, (cls, Cd, Sd, Hd, cos_node, sin_node), wf, wl : arrays
        The quadrature plan's tables (``EcfT``, ``EsfT``: ``Ecf``, ``Esf`` wavenumber
        first) (:func:`~vesiclekit.axi.solver.quadrature_plan`).

    Returns
    -------
    ce, so : (3, n+1)
        Cosine coefficients of :math:`x, \sigma', f_x`, sine coefficients of
        :math:`\sigma, x', f_\sigma`.
    fe, fo : (3, Qf)
        Their values at the shared points.
    wsf : (Qf,)
        ``wf`` times :math:`s'` there.
    dx, dsg, sig, fx, fs, wsl : (N, L)
        :func:`sample_local_shifted`'s values at the local points.
    """
    n1 = kc.size
    n = n1 - 1
    b = np.zeros(n1)
    b[1:n] = coef_sigma
    fs = np.zeros(n1)
    fs[1:n] = np.dot(Aodd, fs_nodes)
    ce = np.empty((3, n1))
    so = np.empty((3, n1))
    ce[0] = coef_x
    ce[1] = kc * b
    ce[2] = np.dot(Aeven, fx_nodes)
    so[0] = b
    so[1] = -kc * coef_x
    so[2] = fs
    fe = contract_columns(EcfT, ce)
    fo = contract_columns(EsfT, so)
    Qf = wf.size
    wsf = np.empty(Qf)
    for p in range(Qf):
        wsf[p] = wf[p] * math.hypot(fe[1, p], fo[1, p])
    dx, dsg, sig, lfx, lfs, wsl = sample_local_shifted(cls, Cd, Sd, Hd, cos_node, sin_node,
                                                      ce, so, wl)
    return ce, so, fe, fo, wsf, dx, dsg, sig, lfx, lfs, wsl


@jit
def sample_local_shifted(cls, Cd, Sd, Hd, cos_node, sin_node, ce, so, wl):
    r"""The density at every target's local points from tables of the *offsets* only.

    Target :math:`i`'s local points are :math:`t_i + d_l` with offsets :math:`d_l` that
    repeat from target to target (targets in the same place of their panels share
    them: class ``cls[i]``), so by the angle-addition formulas

    .. math:: \sum_k a_k\cos k(t_i + d) = \sum_k (a_k\cos kt_i)\cos kd
              - (a_k\sin kt_i)\sin kd,\qquad
              \sum_k b_k\sin k(t_i + d) = \sum_k (b_k\sin kt_i)\cos kd
              + (b_k\cos kt_i)\sin kd,

    and the differences from the target come with :math:`\cos kd - 1 = -2\sin^2(kd/2)`
    in place of :math:`\cos kd` (no cancellation as :math:`d \to 0`).  The tables
    ``Cd, Sd, Hd`` (classes, n+1, L) of :math:`\cos kd, \sin kd, \cos kd - 1` are a
    few classes' worth, small enough to stay in the cache, where the tables of every
    point (:func:`sample_local`) have to come from memory at each solve.

    Parameters
    ----------
    cls : int array (N,)
        The offset class of each target.
    Cd, Sd, Hd : arrays (classes, n+1, L)
        The offset tables.
    cos_node, sin_node : arrays (N, n+1)
        :math:`\cos kt_i`, :math:`\sin kt_i` at the targets.
    ce, so : arrays (3, n+1)
        Cosine coefficients of :math:`x, \sigma', f_x`, sine coefficients of
        :math:`\sigma, x', f_\sigma`.
    wl : array (N, L)
        The local weights (in t).

    Returns
    -------
    dx, dsg, sig, fx, fs, wsl : arrays (N, L)
        :math:`x(t) - x_i`, :math:`\sigma(t) - \sigma_i`, :math:`\sigma` (as
        :math:`\sigma_i` plus the difference), :math:`f_x`, :math:`f_\sigma` at the
        local points and ``wl`` times :math:`s'` there (each a sum over k in ascending
        order).
    """
    N, L = wl.shape
    K = ce.shape[1]
    dx = np.zeros((N, L))
    dsg = np.zeros((N, L))
    sig = np.zeros((N, L))
    fx = np.zeros((N, L))
    fs = np.zeros((N, L))
    wsl = np.empty((N, L))
    acc = np.zeros((6, L))
    for i in range(N):
        c = cls[i]
        acc[:, :] = 0.0
        sig_i = 0.0     # sigma at the target, the same series at d = 0
        for k in range(K):
            ci = cos_node[i, k]
            si = sin_node[i, k]
            # even fields: a (cos k t_i), -a (sin k t_i); odd fields: b sin, b cos
            p0 = ce[0, k] * ci
            q0 = -ce[0, k] * si
            p1 = ce[1, k] * ci
            q1 = -ce[1, k] * si
            p2 = ce[2, k] * ci
            q2 = -ce[2, k] * si
            r0 = so[0, k] * si
            w0 = so[0, k] * ci
            r1 = so[1, k] * si
            w1 = so[1, k] * ci
            r2 = so[2, k] * si
            w2 = so[2, k] * ci
            sig_i += r0
            C = Cd[c, k]
            S = Sd[c, k]
            H = Hd[c, k]
            a_dx = acc[0]
            a_ds = acc[1]
            a_fx = acc[2]
            a_fs = acc[3]
            a_xp = acc[4]
            a_sp = acc[5]
            for l in range(L):
                cc = C[l]
                ss = S[l]
                hh = H[l]
                a_dx[l] += p0 * hh + q0 * ss
                a_ds[l] += r0 * hh + w0 * ss
                a_sp[l] += p1 * cc + q1 * ss
                a_fx[l] += p2 * cc + q2 * ss
                a_xp[l] += r1 * cc + w1 * ss
                a_fs[l] += r2 * cc + w2 * ss
        for l in range(L):
            dx[i, l] = acc[0, l]
            dsg[i, l] = acc[1, l]
            sig[i, l] = sig_i + acc[1, l]
            fx[i, l] = acc[2, l]
            fs[i, l] = acc[3, l]
            wsl[i, l] = wl[i, l] * math.hypot(acc[5, l], acc[4, l])
    return dx, dsg, sig, fx, fs, wsl


@jit
def panels_too_long(wsf, xf, P, gap, ratio):
    r"""Whether a shared panel is longer than ``ratio`` times its smallest height.

    ``wsf`` the weights times :math:`s'` at the panels' points (P panels of equal point
    counts, in order), ``xf`` the heights there, ``gap`` the curve's smallest height
    (a panel's height is at most it): panel :math:`p` is too long when
    :math:`\sum_{q\in p} w_q s'_q > \text{ratio}\,\max(\min(\min_{q\in p} x_q,
    \text{gap}), 0)`.
    """
    Q = wsf.size // P
    for i in range(P):
        ell = 0.0
        hmin = xf[i * Q]
        for j in range(Q):
            ell += wsf[i * Q + j]
            hmin = min(hmin, xf[i * Q + j])
        hmin = min(hmin, gap)
        if ell > ratio * max(hmin, 0.0):
            return True
    return False
