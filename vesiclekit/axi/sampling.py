r"""The density of a single-layer solve at its local quadrature points (numba), in one pass.

:meth:`~vesiclekit.axi.solver.AxiStokes.single_layer` needs the geometry and the
density (their cosine and sine series) at every target's own singular quadrature
points: values of :math:`x, \sigma', f_x` and :math:`\sigma, x', f_\sigma`, and the
differences :math:`x(t) - x_i`, :math:`\sigma(t) - \sigma_i` from the target.  Their
tables (``cos(k t)``, ``sin(k t)`` and the two difference tables of
:func:`~vesiclekit.axi.solver.quadrature_plan`) are the largest arrays of a solve:
:func:`sample_local` reads each once, for all eight sums.  The loop over the points is
a ``prange`` loop; each entry is summed in the same order on any number of threads.
"""
from __future__ import annotations

import numpy as np

from ..config import jit, prange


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
