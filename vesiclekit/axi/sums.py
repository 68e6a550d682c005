r"""The sums of one single-layer solve (numba): a module apart from the ring kernels they sum.

:meth:`~vesiclekit.axi.solver.AxiStokes.single_layer` needs, at every target node
:math:`i`,

.. math:: u_i = \frac1{4\pi}\Big[\sum_{p\notin\text{near}(i)} w_p M(x_i; y_p) f_p
          + \sum_l w_{il} M(x_i; y_{il}) f_{il}
          + \sum_p w_p M^{img}(x_i; y_p) f_p\Big],

the free far field on the shared panel points :math:`y_p`, each target's own
singular rule on its points :math:`y_{il}`, and the wall images (on the same shared
points when no panel needs refining).  The kernels :math:`M, M^{img}` are
:func:`~vesiclekit.axi.kernels.ring_free` and
:func:`~vesiclekit.axi.kernels.ring_image_closed`.

* :func:`far_image_apply` sums the far field and the images in one pass over the
  shared points (one load of each point, one loop), each in its own accumulator, in
  the same order as the separate sums;
* :func:`sample_local` evaluates the geometry and the density at every target's
  local points from the spectral tables in one pass over them (the tables are the
  largest arrays of a solve: one read instead of four).

Targets are independent: the loops over targets (and over local points) are
``prange`` loops; each entry is summed in the same order on any number of threads.
"""
from __future__ import annotations

import numpy as np

from ..config import jit, prange
from .kernels import ring_free, ring_image_closed


@jit
def far_image_apply(tx, ts, px, ps, pw, panel_of_point, lo, hi, gx, gw, fx, fs):
    r"""The free far field and the wall images of the density ``(fx, fs)`` at the shared
    points, at every target.

    Parameters
    ----------
    tx, ts : (N,) targets (axial coordinate, distance from the axis).
    px, ps, pw : (Q,) shared points and their weights (:math:`s'` included).
    panel_of_point : (Q,) panel index of each point; the points of the panels
        ``lo[i] <= panel < hi[i]`` are left out of target ``i``'s far field (its own
        rule covers them) but not of its images (smooth there).
    gx, gw : Gauss-Legendre rule of :func:`~vesiclekit.axi.kernels.ring_image`.

    Returns
    -------
    far, img : (N, 2)
        :math:`\sum_p w_p M f_p` and :math:`\sum_p w_p M^{img} f_p` (without
        :math:`1/4\pi`).
    """
    N = tx.size
    Q = px.size
    far = np.zeros((N, 2))
    img = np.zeros((N, 2))
    for i in prange(N):
        x0 = tx[i]
        s0 = ts[i]
        lo_i = lo[i]
        hi_i = hi[i]
        ax = 0.0
        asg = 0.0
        bx = 0.0
        bsg = 0.0
        for p in range(Q):
            x = px[p]
            s = ps[p]
            w = pw[p]
            f1 = fx[p]
            f2 = fs[p]
            pan = panel_of_point[p]
            if pan < lo_i or pan >= hi_i:
                Mxx, Mxs, Msx, Mss = ring_free(x0, s0, x0 - x, s - s0, s)
                ax += w * (Mxx * f1 + Mxs * f2)
                asg += w * (Msx * f1 + Mss * f2)
            a, b, c, d = ring_image_closed(x0, s0, x, s, gx, gw)
            bx += w * (a * f1 + b * f2)
            bsg += w * (c * f1 + d * f2)
        far[i, 0] = ax
        far[i, 1] = asg
        img[i, 0] = bx
        img[i, 1] = bsg
    return far, img


@jit
def sample_local(Ec, Es, dEc, dEs, ce, so):
    r"""Cosine and sine series at the local points, and the differences from the target.

    ``Ec = cos(k t)``, ``Es = sin(k t)`` (M, n+1) at the M local points; ``dEc, dEs``
    the differences :math:`\cos(kt) - \cos(kt_i)`, :math:`\sin(kt) - \sin(kt_i)` from
    each point's target, formed without cancellation
    (:func:`~vesiclekit.axi.solver.quadrature_plan`).  ``ce`` (3, n+1): cosine
    coefficients of :math:`x, \sigma', f_x`; ``so`` (3, n+1): sine coefficients of
    :math:`\sigma, x', f_\sigma`.

    Returns
    -------
    ve, vo : (M, 3)
        ``Ec @ ce.T`` and ``Es @ so.T``.
    dx, dsg : (M,)
        :math:`x(t) - x_i` and :math:`\sigma(t) - \sigma_i`.
    """
    M, K = Ec.shape
    ve = np.zeros((M, 3))
    vo = np.zeros((M, 3))
    dx = np.zeros(M)
    dsg = np.zeros(M)
    for p in prange(M):
        e0 = 0.0
        e1 = 0.0
        e2 = 0.0
        o0 = 0.0
        o1 = 0.0
        o2 = 0.0
        d0 = 0.0
        d1 = 0.0
        for k in range(K):
            c = Ec[p, k]
            s = Es[p, k]
            e0 += c * ce[0, k]
            e1 += c * ce[1, k]
            e2 += c * ce[2, k]
            o0 += s * so[0, k]
            o1 += s * so[1, k]
            o2 += s * so[2, k]
            d0 += dEc[p, k] * ce[0, k]
            d1 += dEs[p, k] * so[0, k]
        ve[p, 0] = e0
        ve[p, 1] = e1
        ve[p, 2] = e2
        vo[p, 0] = o0
        vo[p, 1] = o1
        vo[p, 2] = o2
        dx[p] = d0
        dsg[p] = d1
    return ve, vo, dx, dsg
