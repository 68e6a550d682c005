r"""The node velocities of the axisymmetric model in one compiled call (numba).

:meth:`~vesiclekit.axi.model.AxiModel.node_velocity` moves each meridian node with
the normal velocity :math:`u_n` along its normal, plus the tangential field that keeps
the relative arclength of the nodes fixed,

.. math:: v_t = \sum_{k\ge1} \frac{c_k}{k}\sin kt,\qquad
          c = A_{even}\big[(\Lambda - \kappa_s u_n)\,s'\big],\qquad
          \Lambda = \frac{a_0[\kappa_s u_n s']}{a_0[s']},

plus the restoring field of :meth:`~vesiclekit.axi.model.AxiModel._restoring_tangential`,

.. math:: v_r = \sum_{k\ge1} \frac{g_k}{k}\sin kt,\qquad
          g = A_{even}\big[-\beta\,\mathcal H[\ln s']\,s'\big]\ (g_0 = 0),

both along the unit tangent :math:`\boldsymbol\tau = (n_\sigma, -n_x)`, the poles kept
on the axis.  A run asks for it at every evaluation and at every column of the
Jacobian; as a dozen small numpy operations on 49 nodes the calls cost more than the
arithmetic.  Every operation is the one numpy did, in the same order (the
matrix-vector and dot products go to the same BLAS), so the numbers are the same to
the last bit; the logarithm :math:`\ln s'` is left to the caller (numpy's and the
compiled one may round differently).
"""
from __future__ import annotations

import numpy as np

from ..config import jit


@jit
def restoring_field(log_sp, sp, beta, Aeven, Ccos, Sint, high_pass):
    r""":math:`v_r` at the nodes (module docstring): ``log_sp`` :math:`\ln s'`, ``sp``
    :math:`s'`, ``beta`` the node rates, ``high_pass`` the filter on the cosine
    coefficients of :math:`\ln s'`."""
    c = np.dot(Aeven, log_sp)
    hp = c * high_pass
    HP = np.dot(Ccos, hp)
    G = -beta * HP * sp
    a = np.dot(Aeven, G)
    a[0] = 0.0   # the constant C: v_t vanishes at both poles
    return np.dot(Sint, np.ascontiguousarray(a[1:]))


@jit
def node_velocity(un, normals, kappa_s, sp, log_sp, beta, Aeven, Aeven_rest, a0, Ccos,
                  Sint, high_pass):
    r"""Node velocities (N, 2): :math:`u_n\mathbf n + v_t\boldsymbol\tau`, poles on the
    axis, plus :math:`v_r\boldsymbol\tau`, poles on the axis (module docstring).

    ``Aeven_rest`` the rows k >= 1 of ``Aeven`` and ``a0`` its row 0, both contiguous."""
    N = un.size
    lam = np.dot(a0, kappa_s * sp * un) / np.dot(a0, sp)
    vt = np.dot(Sint, np.dot(Aeven_rest, (lam - kappa_s * un) * sp))
    vr = restoring_field(log_sp, sp, beta, Aeven, Ccos, Sint, high_pass)
    V = np.empty((N, 2))
    for j in range(N):
        nx = normals[j, 0]
        ns = normals[j, 1]
        tx = ns
        ts = -nx
        ux = un[j] * nx + vt[j] * tx
        us = un[j] * ns + vt[j] * ts
        rx = vr[j] * tx
        rs = vr[j] * ts
        if j == 0 or j == N - 1:
            us = 0.0
            rs = 0.0
        V[j, 0] = ux + rx
        V[j, 1] = us + rs
    return V
