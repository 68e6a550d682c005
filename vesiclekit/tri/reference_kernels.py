r"""Reference kernels of the 3D solver: what the tests, the exercises and the widgets
compare the hot kernels with (numba).

* :func:`blake_tensor`: the dense 3 x 3 Blake tensor of one pair (teaching, tests);
* :func:`blake_image_normal`, :func:`blake_image_double_layer`: the image parts of the
  single and double layer as separate sums, which the fused kernels of
  :mod:`vesiclekit.tri.kernels` must reproduce;
* :func:`nearest_image_single_layer`, :func:`layered_smooth_single_layer` and
  :func:`layered_smooth_single_layer_matrix`: the single layer of a normal traction with
  the image part subtracted at the node nearest each mirror point, and the smooth
  (Gaussian) subtraction written as a correction on top of it, the form the hot kernels
  replaced by one pass with the subtraction constant as an argument;
  :func:`ordered_pair_single_layer`: that pass over ordered pairs, the form the pair
  kernel of :mod:`vesiclekit.tri.pair_kernels` replaced; :func:`plain_wall_double_layer`:
  the wall-bounded double layer as a plain double loop, which the vectorised loop of
  :mod:`vesiclekit.tri.double_layer_kernels` must equal bit for bit;
* :func:`blake_image_stresslet`: the image stresslet of one pair, and
  :func:`blake_image_stresslet_generic`, the same assembled term by term from its
  definition :math:`T_{ijk} = -\delta_{ik}P_j + \partial_kG_{ij} + \partial_iG_{kj}`
  (the pressure from :mod:`vesiclekit.greens`, the velocity gradient written out), a
  check of the simplified form the solver uses.

None of these is on a solver's path; the solvers import :mod:`vesiclekit.tri.kernels`.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.greens import blake_image, blake_image_pressure
from vesiclekit.greens import blake_image_stresslet as _image_stresslet
from vesiclekit.greens import stokeslet, stresslet
from vesiclekit.tri.kernel_arrays import columns

INV_4PI = 1.0 / (4.0 * math.pi)
INV_8PI = 1.0 / (8.0 * math.pi)


@jit
def blake_tensor(x, y):
    """Full Blake tensor ``G^B(x, y)`` (3 x 3, unit normalisation) for tests and teaching.

    ``u_i = G[i, j] g_j`` is the velocity (times 4 pi) at ``x`` of a point force ``g`` at
    ``y``: :func:`vesiclekit.greens.stokeslet` plus :func:`vesiclekit.greens.blake_image`.
    """
    G = np.zeros((3, 3))
    for j in range(3):
        g0 = 1.0 if j == 0 else 0.0
        g1 = 1.0 if j == 1 else 0.0
        g2 = 1.0 if j == 2 else 0.0
        u0, u1, u2 = stokeslet(x[0] - y[0], x[1] - y[1], x[2] - y[2], g0, g1, g2)
        v0, v1, v2 = blake_image(x[0], x[1], x[2], y[0], y[1], y[2], g0, g1, g2)
        G[0, j] = u0 + v0
        G[1, j] = u1 + v1
        G[2, j] = u2 + v2
    return G


@jit
def blake_image_normal(points, normals, weights, q, q_ref):
    r"""Image part of the Blake single layer of a normal traction, subtracted.

    .. math::

        u_i = \frac{1}{4\pi}\sum_j (q_j - c_i)\, G^{img}(x_i, y_j)\cdot n_j\, w_j ,

    with ``c_i = q_ref[i]`` (``q`` at the node nearest the image point of ``x_i``);
    exact in the continuum because the image part alone also integrates ``n`` to zero.
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        ci = q_ref[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            c = (q[j] - ci) * weights[j]
            if c == 0.0:
                continue
            u0, u1, u2 = blake_image(points[i, 0], points[i, 1], points[i, 2],
                                     points[j, 0], points[j, 1], points[j, 2],
                                     c * normals[j, 0], c * normals[j, 1], c * normals[j, 2])
            s0 += u0
            s1 += u1
            s2 += u2
        out[i, 0] = s0 * INV_4PI
        out[i, 1] = s1 * INV_4PI
        out[i, 2] = s2 * INV_4PI
    return out


@jit
def blake_image_double_layer(points, normals, weights, u, u_ref):
    r"""Image part of the wall-bounded double layer, with a constant subtracted.

    .. math::

        \mathcal D^{img}[u]_i = -\frac{1}{8\pi}\sum_j (u_j - c_i)\cdot
            T^{img}(y_j, x_i)\cdot n_j\, w_j ,

    ``c_i = u_ref[i]`` (see :func:`vesiclekit.tri.kernels.blake_double_layer`, which
    adds this to the free part in one pass).
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        c0 = u_ref[i, 0]
        c1 = u_ref[i, 1]
        c2 = u_ref[i, 2]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            w = weights[j]
            t0, t1, t2 = _image_stresslet(points[j, 0], points[j, 1], points[j, 2],
                                          points[i, 0], points[i, 1], points[i, 2],
                                          w * (u[j, 0] - c0), w * (u[j, 1] - c1),
                                          w * (u[j, 2] - c2),
                                          normals[j, 0], normals[j, 1], normals[j, 2])
            s0 += t0
            s1 += t1
            s2 += t2
        out[i, 0] = -s0 * INV_8PI
        out[i, 1] = -s1 * INV_8PI
        out[i, 2] = -s2 * INV_8PI
    return out


@jit
def blake_image_stresslet(x, y, u, nrm):
    r"""``u . T^img(y, x) . n`` (3,) for one pair: the stress at the field point ``y`` of a
    unit point force at ``x`` (the double layer's target), contracted with ``u`` and ``n``
    (:func:`vesiclekit.greens.blake_image_stresslet`)."""
    out = np.zeros(3)
    t0, t1, t2 = _image_stresslet(y[0], y[1], y[2], x[0], x[1], x[2], u[0], u[1], u[2],
                                  nrm[0], nrm[1], nrm[2])
    out[0] = t0
    out[1] = t1
    out[2] = t2
    return out


@jit
def _image_grad_contract(a0, a1, a2, b0, b1, b2, R0, R1, R2, h, iR2, iR3, iR5, iR7, out):
    r"""Add :math:`C_j(a, b) = \sum_{ik} a_i b_k\, \partial_{k} G^{img}_{ij}` to ``out``:
    the field-point gradient of the image velocity (formula in :mod:`vesiclekit.greens`),
    written out term by term, ``R`` from the image pole, ``h`` the pole's height."""
    aR = a0 * R0 + a1 * R1 + a2 * R2
    bR = b0 * R0 + b1 * R1 + b2 * R2
    ab = a0 * b0 + a1 * b1 + a2 * b2
    Rv = (R0, R1, R2)
    av = (a0, a1, a2)
    bv = (b0, b1, b2)
    for j in range(3):
        Rj = Rv[j]
        aj = av[j]
        bj = bv[j]
        d3j = 1.0 if j == 2 else 0.0
        mj = -1.0 if j == 2 else 1.0
        # -S(R): derivative of -(delta_ij/R + R_i R_j/R^3)
        g = aj * bR * iR3 - (ab * Rj + aR * bj) * iR3 + 3.0 * aR * bR * Rj * iR5
        # h PD(R)
        B = h * (-3.0 * aj * bR * iR5 - 3.0 * (ab * Rj + aR * bj) * iR5
                 + 15.0 * aR * bR * Rj * iR7)
        # delta_i3 R_j / R^3
        B += a2 * (bj * iR3 - 3.0 * Rj * bR * iR5)
        # -(delta_ij R_3 + R_i delta_3j) / R^3
        B -= (aj * b2 + ab * d3j) * iR3 - 3.0 * (aj * R2 + aR * d3j) * bR * iR5
        # 3 R_i R_3 R_j / R^5
        B += 3.0 * ((ab * R2 * Rj + aR * b2 * Rj + aR * R2 * bj) * iR5
                    - 5.0 * aR * R2 * bR * Rj * iR7)
        out[j] += g + 2.0 * h * mj * B


@jit
def blake_image_stresslet_generic(x, y, u, nrm):
    r"""The same as :func:`blake_image_stresslet`, term by term from the definition:
    :math:`u\cdot T\cdot n = -(u\cdot n)P + C(u, n) + C(n, u)`, with the image pressure
    :func:`vesiclekit.greens.blake_image_pressure` and :func:`_image_grad_contract`."""
    out = np.zeros(3)
    h = x[2]
    R0 = y[0] - x[0]
    R1 = y[1] - x[1]
    R2 = y[2] + x[2]
    iR2 = 1.0 / (R0 * R0 + R1 * R1 + R2 * R2)
    iR = math.sqrt(iR2)
    iR3 = iR * iR2
    iR5 = iR3 * iR2
    iR7 = iR5 * iR2
    un = u[0] * nrm[0] + u[1] * nrm[1] + u[2] * nrm[2]
    for j in range(3):
        out[j] -= un * blake_image_pressure(y[0], y[1], y[2], x[0], x[1], x[2],
                                            1.0 if j == 0 else 0.0, 1.0 if j == 1 else 0.0,
                                            1.0 if j == 2 else 0.0)
    _image_grad_contract(u[0], u[1], u[2], nrm[0], nrm[1], nrm[2], R0, R1, R2, h,
                         iR2, iR3, iR5, iR7, out)
    _image_grad_contract(nrm[0], nrm[1], nrm[2], u[0], u[1], u[2], R0, R1, R2, h,
                         iR2, iR3, iR5, iR7, out)
    return out


# ---------------------------------------------------------------- image subtraction oracles
@jit
def nearest_image_single_layer(points, normals, weights, q):
    r"""Free + image single layer of a normal traction, the image part subtracted at the
    node nearest each mirror point:

    .. math::

        u_i = \frac{1}{4\pi}\sum_{j \ne i} (q_j - q_i)\, G(x_i - y_j)\cdot n_j w_j
            + \frac{1}{4\pi}\sum_j (q_j - q_{k(i)})\, G^{img}(x_i, y_j)\cdot n_j w_j ,

    ``k(i)`` the node nearest :math:`(x_i, y_i, -z_i)`, searched inside the loop over
    the targets.  What :func:`vesiclekit.tri.kernels.blake_single_layer_normal` must
    give, to rounding, when it is handed ``q_ref = q[k]`` (and
    :func:`ordered_pair_single_layer`, bit for bit)."""
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        best = 1e300
        kbest = 0
        for j in range(n):
            d0 = points[j, 0] - xi0
            d1 = points[j, 1] - xi1
            d2 = points[j, 2] + xi2
            dd = d0 * d0 + d1 * d1 + d2 * d2
            if dd < best:
                best = dd
                kbest = j
        qi = q[i]
        ci = q[kbest]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            n2 = normals[j, 2]
            if j != i:
                c = (q[j] - qi) * weights[j]
                u0, u1, u2 = stokeslet(xi0 - points[j, 0], xi1 - points[j, 1],
                                       xi2 - points[j, 2], n0, n1, n2)
                s0 += c * u0
                s1 += c * u1
                s2 += c * u2
            c2 = (q[j] - ci) * weights[j]
            u0, u1, u2 = blake_image(xi0, xi1, xi2, points[j, 0], points[j, 1], points[j, 2],
                                     c2 * n0, c2 * n1, c2 * n2)
            s0 += u0
            s1 += u1
            s2 += u2
        out[i, 0] = s0 * INV_4PI
        out[i, 1] = s1 * INV_4PI
        out[i, 2] = s2 * INV_4PI
    return out


@jit
def image_normal_sums(points, normals, weights):
    r"""The image single layer of a unit normal traction at each node,
    :math:`\mathbf I_i = \frac1{4\pi}\sum_j G^{img}(\mathbf x_i, \mathbf x_j)\cdot
    \mathbf n_j w_j` (N x 3): the vector the subtraction constant multiplies."""
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        a0 = 0.0
        a1 = 0.0
        a2 = 0.0
        for j in range(n):
            w = weights[j]
            u0, u1, u2 = blake_image(points[i, 0], points[i, 1], points[i, 2],
                                     points[j, 0], points[j, 1], points[j, 2],
                                     w * normals[j, 0], w * normals[j, 1], w * normals[j, 2])
            a0 += u0
            a1 += u1
            a2 += u2
        out[i, 0] = a0 * INV_4PI
        out[i, 1] = a1 * INV_4PI
        out[i, 2] = a2 * INV_4PI
    return out


def nearest_image_nodes(points):
    """Index of the node nearest each node's mirror point ``(x, y, -z)`` (plain numpy)."""
    p = np.asarray(points, dtype=float)
    mirror = p * np.array([1.0, 1.0, -1.0])
    d2 = ((p[None, :, :] - mirror[:, None, :]) ** 2).sum(axis=2)
    return np.argmin(d2, axis=1)


def smooth_image_weight_matrix(points, weights, width2, cutoff=30.0):
    r"""The Gaussian weights :math:`\Phi` (N x N, rows summing to 1) of the smooth image
    subtraction, in plain numpy:
    :math:`\Phi_{ij} \propto w_j\exp(-(d_{ij}^2 - d_{i,min}^2)/\epsilon_i^2)`,
    :math:`d_{ij}` the distance of node ``j`` from node ``i``'s mirror point,
    :math:`\epsilon_i^2 = d_{i,min}^2/4 + ` ``width2``, weights with an exponent beyond
    ``cutoff`` left out."""
    p = np.asarray(points, dtype=float)
    mirror = p * np.array([1.0, 1.0, -1.0])
    d2 = ((p[None, :, :] - mirror[:, None, :]) ** 2).sum(axis=2)
    dmin = d2.min(axis=1, keepdims=True)
    s = (d2 - dmin) / (0.25 * dmin + width2)
    phi = np.where(s < cutoff, np.asarray(weights)[None, :] * np.exp(-np.minimum(s, cutoff)),
                   0.0)
    return phi / phi.sum(axis=1, keepdims=True)


def layered_smooth_single_layer(points, normals, weights, q, width2):
    r"""The single layer with the smooth image subtraction, as a correction on the
    nearest-node one: :math:`u + \mathbf I_i\,(q_{k(i)} - c_i)`,
    :math:`c = \Phi q` (:func:`smooth_image_weight_matrix`)."""
    p = np.ascontiguousarray(points, dtype=float)
    nrm = np.ascontiguousarray(normals, dtype=float)
    w = np.ascontiguousarray(weights, dtype=float)
    q = np.ascontiguousarray(q, dtype=float)
    k = nearest_image_nodes(p)
    c = smooth_image_weight_matrix(p, w, width2) @ q
    return nearest_image_single_layer(p, nrm, w, q) + image_normal_sums(p, nrm, w) * \
        (q[k] - c)[:, None]


def layered_smooth_single_layer_matrix(S_nearest, points, normals, weights, width2):
    r"""The normal single-layer matrix with the smooth image subtraction, from the
    nearest-node one: :math:`S + \mathrm{diag}(\mathbf I\cdot\mathbf n)(E_k - \Phi)`
    (:math:`E_k` picks :math:`q_{k(i)}`)."""
    p = np.ascontiguousarray(points, dtype=float)
    nrm = np.ascontiguousarray(normals, dtype=float)
    w = np.ascontiguousarray(weights, dtype=float)
    M = -smooth_image_weight_matrix(p, w, width2)
    n = p.shape[0]
    M[np.arange(n), nearest_image_nodes(p)] += 1.0
    return S_nearest + np.einsum("ij,ij->i", image_normal_sums(p, nrm, w), nrm)[:, None] * M


def image_subtraction_velocity(geom, q, width2):
    r"""Velocity change when the image part of the single layer subtracts a smooth average
    of the normal traction in place of its value at one node (for comparisons: the model
    passes the smooth constant to the kernel itself, ``TriStokes(image_width2=...)``).

    The image part of :func:`vesiclekit.tri.kernels.blake_single_layer_normal` is
    :math:`\sum_j G^{img}_{ij}\cdot\mathbf n_j (q_j - c_i) w_j/4\pi`.  With
    :math:`c_i = q_{k(i)}`, ``k(i)`` the node nearest node ``i``'s mirror image, the
    constant is not smooth in the state: as the membrane moves, :math:`k(i)` jumps from
    node to node, and the velocity by :math:`\mathbf I_i\,(q_{k_{old}} - q_{k_{new}})`
    (:math:`\mathbf I_i` the image single layer of :math:`q = 1`).  The smooth constant
    is the Gaussian average :func:`vesiclekit.tri.kernels.smooth_image_average`; this
    returns :math:`\mathbf I_i (q_{k(i)} - c_i)`, which turns one into the other.
    """
    from vesiclekit.tri.kernels import smooth_image_average
    p = np.ascontiguousarray(geom.points, dtype=float)
    w = np.ascontiguousarray(geom.weights, dtype=float)
    q = np.ascontiguousarray(q, dtype=float)
    sums = image_normal_sums(p, np.ascontiguousarray(geom.normals, dtype=float), w)
    c = smooth_image_average(p, w, q, float(width2))
    return sums * (q[nearest_image_nodes(p)] - c)[:, None]


def image_subtraction_matrix(geom, width2):
    r"""The normal-velocity response of :func:`image_subtraction_velocity` to the normal
    traction: :math:`\mathrm{diag}(\mathbf I\cdot\mathbf n)(E_k - \Phi)` (N x N)."""
    from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix
    p, nrm, w = geom.points, geom.normals, geom.weights
    return (normal_single_layer_matrix(p, nrm, w, True, width2)
            - normal_single_layer_matrix(p, nrm, w, True))


@jit
def ordered_pair_single_layer(points, normals, weights, q, q_ref):
    """The single layer of :func:`vesiclekit.tri.kernels.blake_single_layer_normal`,
    ``q_ref`` given, over ordered pairs (each pair twice): the form the pair kernel
    (:mod:`vesiclekit.tri.pair_kernels`, each pair once) must equal to rounding.

    For each target the source terms are formed in one loop without a branch or a
    running sum, which the compiler vectorises (the node's own free term is evaluated
    at a shifted point and multiplied by ``q_i - q_i = 0``), and summed in a second
    loop in the order of the plain double loop, so that the result is the same to the
    last bit (:func:`vesiclekit.tri.reference_kernels.nearest_image_single_layer`).
    """
    n = points.shape[0]
    out = np.zeros((n, 3))
    px, py, pz = columns(points)
    nx, ny, nz = columns(normals)
    for i in prange(n):
        xi0 = px[i]
        xi1 = py[i]
        xi2 = pz[i]
        qi = q[i]
        ci = q_ref[i]
        terms = np.empty((6, n))
        for j in range(n):
            n0 = nx[j]
            n1 = ny[j]
            n2 = nz[j]
            own = 1.0 if j == i else 0.0
            c = (q[j] - qi) * weights[j]
            u0, u1, u2 = stokeslet(xi0 - px[j], xi1 - py[j], xi2 - pz[j] + own, n0, n1, n2)
            terms[0, j] = c * u0
            terms[1, j] = c * u1
            terms[2, j] = c * u2
            c2 = (q[j] - ci) * weights[j]
            u0, u1, u2 = blake_image(xi0, xi1, xi2, px[j], py[j], pz[j],
                                     c2 * n0, c2 * n1, c2 * n2)
            terms[3, j] = u0
            terms[4, j] = u1
            terms[5, j] = u2
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            s0 += terms[0, j]
            s1 += terms[1, j]
            s2 += terms[2, j]
            s0 += terms[3, j]
            s1 += terms[4, j]
            s2 += terms[5, j]
        out[i, 0] = s0 * INV_4PI
        out[i, 1] = s1 * INV_4PI
        out[i, 2] = s2 * INV_4PI
    return out


@jit
def plain_wall_double_layer(points, normals, weights, u, nearest):
    """The double layer of :func:`vesiclekit.tri.kernels.blake_double_layer` as a plain
    double loop, the own free term skipped by a branch, ``u`` subtracted at the nearest
    image node ``nearest[i]``."""
    n = points.shape[0]
    out = np.zeros((n, 3))
    for i in prange(n):
        xi0 = points[i, 0]
        xi1 = points[i, 1]
        xi2 = points[i, 2]
        k = nearest[i]
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for j in range(n):
            w = weights[j]
            n0 = normals[j, 0]
            n1 = normals[j, 1]
            n2 = normals[j, 2]
            if j != i:
                t0, t1, t2 = stresslet(points[j, 0] - xi0, points[j, 1] - xi1,
                                       points[j, 2] - xi2, u[j, 0] - u[i, 0],
                                       u[j, 1] - u[i, 1], u[j, 2] - u[i, 2], n0, n1, n2)
                s0 += w * t0
                s1 += w * t1
                s2 += w * t2
            t0, t1, t2 = _image_stresslet(points[j, 0], points[j, 1], points[j, 2],
                                          xi0, xi1, xi2, w * (u[j, 0] - u[k, 0]),
                                          w * (u[j, 1] - u[k, 1]), w * (u[j, 2] - u[k, 2]),
                                          n0, n1, n2)
            s0 += t0
            s1 += t1
            s2 += t2
        out[i, 0] = 0.5 * u[i, 0] - s0 * INV_8PI
        out[i, 1] = 0.5 * u[i, 1] - s1 * INV_8PI
        out[i, 2] = 0.5 * u[i, 2] - s2 * INV_8PI
    return out
