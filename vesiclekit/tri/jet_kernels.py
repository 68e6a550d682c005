r"""Numba kernels of the jet fits: local least-squares polynomials at every vertex.

At each vertex the 2-ring neighbours' heights over the tangent plane are fitted
by a polynomial (:func:`jet_surface`), which gives the normal, :math:`H` and
:math:`K`, and a precomputed stencil for the Laplace-Beltrami operator of the
graph parametrisation, applied by :func:`apply_stencil`;
:func:`jet_laplacian` fits a field over a different neighbourhood or degree.
The least squares are small dense normal equations solved by a Jacobi-scaled
Cholesky factorisation (``_chol_*``), with the Gram matrix read off power
moments of the points (``_power_moments``, ``_gram_index``).  The formulas are
in :mod:`vesiclekit.tri.geometry`; its :func:`~vesiclekit.tri.geometry.surface_geometry`
is the public entry point.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit, prange

__all__ = ["jet_surface", "apply_stencil", "jet_laplacian"]


@jit
def _frame(nx, ny, nz):
    """Two unit tangents completing the unit normal (nx, ny, nz) to a right-handed frame."""
    ax = abs(nx)
    ay = abs(ny)
    az = abs(nz)
    # cross the normal with the coordinate axis it is least aligned with
    if ax <= ay and ax <= az:
        t1x, t1y, t1z = 0.0, -nz, ny
    elif ay <= az:
        t1x, t1y, t1z = nz, 0.0, -nx
    else:
        t1x, t1y, t1z = -ny, nx, 0.0
    s = math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x /= s
    t1y /= s
    t1z /= s
    t2x = ny * t1z - nz * t1y
    t2y = nz * t1x - nx * t1z
    t2z = nx * t1y - ny * t1x
    return t1x, t1y, t1z, t2x, t2y, t2z


@jit
def _basis(u, v, degree, row, first):
    """Monomials u^p v^q, 1 <= p + q <= degree, in graded order u, v, u^2, uv, v^2, u^3...,
    written to row[first:].  Each degree's monomials are the previous ones times u,
    and the last one times v (no powers)."""
    row[first] = u
    row[first + 1] = v
    prev = first
    k = first + 2
    for deg in range(2, degree + 1):
        for q in range(deg):
            row[k] = row[prev + q] * u
            k += 1
        row[k] = row[prev + deg - 1] * v
        k += 1
        prev += deg
    return k


@jit
def _chol_factor(g, ncol, scale):
    """Cholesky factor, in place, of the symmetric positive matrix in the lower triangle of g
    (strictly lower part: L; diagonal: 1 / diag(L)).

    Jacobi scaling first (``scale`` receives 1/sqrt(g_jj), the scaled matrix has unit
    diagonal) and a relative ridge of 1e-12 against exact rank loss on degenerate
    neighbourhoods.
    """
    for j in range(ncol):
        scale[j] = 1.0 / math.sqrt(g[j, j]) if g[j, j] > 0.0 else 1.0
    for j in range(ncol):
        for k in range(j + 1):
            g[j, k] *= scale[j] * scale[k]
        g[j, j] += 1e-12
    for j in range(ncol):
        s = g[j, j]
        for k in range(j):
            s -= g[j, k] * g[j, k]
        inv = 1.0 / math.sqrt(s) if s > 0.0 else 1e150
        g[j, j] = inv          # the diagonal keeps 1 / L_jj: multiplications, not divisions
        for i in range(j + 1, ncol):
            s = g[i, j]
            for k in range(j):
                s -= g[i, k] * g[j, k]
            g[i, j] = s * inv


@jit
def _chol_apply(g, scale, r, ncol, coef):
    """Solve (the matrix factored by :func:`_chol_factor`) coef = r; ``r`` is overwritten."""
    for i in range(ncol):
        s = r[i] * scale[i]
        for k in range(i):
            s -= g[i, k] * r[k]
        r[i] = s * g[i, i]
    for i in range(ncol - 1, -1, -1):
        s = r[i]
        for k in range(i + 1, ncol):
            s -= g[k, i] * coef[k]
        coef[i] = s * g[i, i]
    for i in range(ncol):
        coef[i] *= scale[i]


@jit
def _chol_apply2(g, scale, r1, r2, ncol, c1, c2):
    """:func:`_chol_apply` for two right-hand sides at once (two independent chains)."""
    for i in range(ncol):
        s1 = r1[i] * scale[i]
        s2 = r2[i] * scale[i]
        for k in range(i):
            s1 -= g[i, k] * r1[k]
            s2 -= g[i, k] * r2[k]
        r1[i] = s1 * g[i, i]
        r2[i] = s2 * g[i, i]
    for i in range(ncol - 1, -1, -1):
        s1 = r1[i]
        s2 = r2[i]
        for k in range(i + 1, ncol):
            s1 -= g[k, i] * c1[k]
            s2 -= g[k, i] * c2[k]
        c1[i] = s1 * g[i, i]
        c2[i] = s2 * g[i, i]
    for i in range(ncol):
        c1[i] *= scale[i]
        c2[i] *= scale[i]


@jit
def _chol_solve(g, r, ncol, coef, y):
    """Least-squares normal equations g coef = r (g in the lower triangle, destroyed)."""
    _chol_factor(g, ncol, y)
    _chol_apply(g, y, r, ncol, coef)


@jit
def _accumulate(row, b, ncol, g, r):
    """Add one data point to the normal equations: g += row row^T (lower half), r += row b."""
    for c1 in range(ncol):
        rc = row[c1]
        r[c1] += rc * b
        for c2 in range(c1 + 1):
            g[c1, c2] += rc * row[c2]


@jit(fastmath={"reassoc", "contract"})
def _power_moments(pu, pv, w, m, degree, mom, r):
    """Moments mom[d (d + 1) / 2 + q] = sum_k u_k^(d - q) v_k^q (d <= 2 degree) and the
    right-hand side r[a] = sum_k basis_a(u_k, v_k) w_k of a height fit.

    ``pu[1, :m]``, ``pv[1, :m]`` hold the points' u, v (rows 0 are ones); the other
    powers are filled here.  Each moment is a dot product over the points, which the
    compiler vectorises (reassociation allowed for these short sums only).
    """
    maxdeg = 2 * degree
    for p in range(2, maxdeg + 1):
        for k in range(m):
            pu[p, k] = pu[p - 1, k] * pu[1, k]
            pv[p, k] = pv[p - 1, k] * pv[1, k]
    c = 0
    for d in range(maxdeg + 1):
        for q in range(d + 1):
            a = pu[d - q]
            b = pv[q]
            s = 0.0
            for k in range(m):
                s += a[k] * b[k]
            mom[c] = s
            if d >= 1 and d <= degree:
                s = 0.0
                for k in range(m):
                    s += a[k] * b[k] * w[k]
                r[c - 1] = s
            c += 1


@jit
def _gram_index(degree):
    """Table t[a, b] such that basis_a * basis_b is moment t[a, b] of :func:`_power_moments`.

    The basis is the monomials of degree 1..degree (u, v, u^2, ...), so the Gram
    matrix sum_k basis_a basis_b of a fit is read off the moments sum_k u^p v^q,
    45 of them for degree 4, instead of accumulating 105 products per point.
    """
    nb = (degree + 1) * (degree + 2) // 2 - 1
    pw = np.empty((nb, 2), dtype=np.int64)
    k = 0
    for d in range(1, degree + 1):
        for q in range(d + 1):
            pw[k, 0] = d - q
            pw[k, 1] = q
            k += 1
    t = np.empty((nb, nb), dtype=np.int64)
    for a in range(nb):
        for b in range(nb):
            q = pw[a, 1] + pw[b, 1]
            d = pw[a, 0] + pw[b, 0] + q
            t[a, b] = d * (d + 1) // 2 + q
    return t


@jit
def _inverse_metric(wu, wv, wuu, wuv, wvv):
    r"""Inverse metric of the graph :math:`w(u, v)` at its origin, and :math:`g^{ab}w_{ab}`.

    :math:`g_{ab} = \delta_{ab} + w_aw_b` (:math:`E = 1 + w_u^2`, :math:`F = w_uw_v`,
    :math:`G = 1 + w_v^2`), so :math:`g^{11} = G/\det`, :math:`g^{12} = -F/\det`,
    :math:`g^{22} = E/\det` with :math:`\det = EG - F^2`.  Returns g11, g12, g22 and
    ``trw`` :math:`= g^{ab}w_{ab}`, the factor in the Christoffel term
    :math:`g^{ab}\Gamma^c_{ab}f_c = (g^{ab}w_{ab})\,g^{cd}w_df_c`.
    """
    E = 1.0 + wu * wu
    F = wu * wv
    G = 1.0 + wv * wv
    det = E * G - F * F
    g11 = G / det
    g12 = -F / det
    g22 = E / det
    trw = g11 * wuu + 2.0 * g12 * wuv + g22 * wvv
    return g11, g12, g22, trw


#: Fewest fitted vertices for which :func:`jet_surface` spreads the fits over threads.
#: Below it a parallel region costs more CPU than it saves (the threads' wake-up and
#: wait, and on a busy machine a core the other thread does not get): a level-3 mesh
#: (642 nodes) takes about half the CPU on one thread, and the Jacobian's coloured
#: differences refit a few nodes at a time.
PARALLEL_MIN_NODES = 2000


def jet_surface(x, ptr, idx, n0, degree, passes, with_stencil, nodes):
    """Jet fit of the surface height at every vertex (on threads from
    ``PARALLEL_MIN_NODES`` fitted vertices).

    In the frame (t1, t2, n) at x_i the neighbours satisfy w = sum_{p+q>=1} c_pq u^p v^q
    (least squares, no constant: the surface passes through x_i).  From
    w_u, w_v, w_uu, w_uv, w_vv: normal (-w_u t1 - w_v t2 + n)/W, W^2 = 1 + w_u^2 + w_v^2,
    E = 1 + w_u^2, F = w_u w_v, G = 1 + w_v^2, (L, M, N) = (w_uu, w_uv, w_vv)/W,
    H = -(E N - 2 F M + G L) / (2 (EG - F^2))  (minus: H > 0 with the outward normal
    on a sphere, which lies below its tangent plane), K = (LN - M^2)/(EG - F^2).
    ``passes`` > 1 refits in the frame of the previous normal.

    The fitted Laplacian.  Fitting a field f over the same points (the vertex and its
    ring) by a polynomial of the same degree with a constant term gives coefficients
    c = B^-1 [sum f; A^T f], B = [[m + 1, s^T], [s, G]] the height fit's Gram matrix G
    bordered by the row sums s, and Lap_s f = l . c is linear in c (see
    :func:`_laplacian_from_fit`).  So Lap_s f = gamma . [sum f; A^T f] with
    gamma = B^-1 l, solved here by block elimination with G's Cholesky factor:
    gamma_0 = (l_0 - s . G^-1 l_r) / (m + 1 - s . G^-1 s), gamma_r = G^-1 (l_r - s gamma_0).
    That makes Lap_s a stencil: ``stencil[i, 0]`` (the vertex) = gamma_0 and
    ``stencil[i, 1 + k]`` = gamma_0 + gamma_r . basis(u_k, v_k) for ring point k,
    applied to H (or any field) by :func:`apply_stencil`.

    Returns normals (N, 3), H, K, frames (N, 9) = (t1, t2, n) of the last fit,
    jet (N, 5) = (w_u, w_v, w_uu, w_uv, w_vv) of the last fit in that frame, and the
    Laplacian stencil (N, 1 + largest ring; zeros unless ``with_stencil``: the
    "jet-cotan" geometry takes its Laplacian from the cotangent pass).  Only the
    vertices ``nodes`` are fitted (all of them: ``np.arange(N)``); the rows of the
    others are left unset.
    """
    n = x.shape[0]
    mmax = int(np.max(ptr[1:] - ptr[:-1]))
    normals = np.empty((n, 3))
    H = np.empty(n)
    K = np.empty(n)
    frames = np.empty((n, 9))
    jet = np.empty((n, 5))
    stencil = np.zeros((n, mmax + 1))
    out = (normals, H, K, frames, jet, stencil)
    gidx = _gram_index(degree)
    nodes = np.ascontiguousarray(nodes, dtype=np.int64)
    nn = nodes.shape[0]
    if nn >= PARALLEL_MIN_NODES:
        _fit_threads(x, ptr, idx, n0, degree, passes, with_stencil, nodes, gidx, mmax, *out)
    else:
        _fit_nodes(x, ptr, idx, n0, degree, passes, with_stencil, nodes, 0, nn, gidx, mmax,
                   *out)
    return out


@jit
def _fit_threads(x, ptr, idx, n0, degree, passes, with_stencil, nodes, gidx, mmax,
                 normals, H, K, frames, jet, stencil):
    """:func:`_fit_nodes` over 64 chunks of ``nodes`` in parallel."""
    nn = nodes.shape[0]
    nchunk = min(nn, 64)
    for ch in prange(nchunk):
        _fit_nodes(x, ptr, idx, n0, degree, passes, with_stencil, nodes,
                   ch * nn // nchunk, (ch + 1) * nn // nchunk, gidx, mmax,
                   normals, H, K, frames, jet, stencil)


# one numba loop per node (ring, frame, fit, passes): split, each stage would allocate
# its per-node arrays again inside the loop
@jit
def _fit_nodes(x, ptr, idx, n0, degree, passes, with_stencil, nodes, lo, hi, gidx, mmax,
               normals, H, K, frames, jet, stencil):
    """The fits of :func:`jet_surface` at ``nodes[lo:hi]``, written to its outputs (one
    workspace for all of them, not one per vertex)."""
    nb = (degree + 1) * (degree + 2) // 2 - 1
    nmom = (2 * degree + 1) * (2 * degree + 2) // 2
    maxdeg = 2 * degree
    zz = np.empty(nb)
    lr = np.empty(nb)
    pu = np.ones((maxdeg + 1, mmax))
    pv = np.ones((maxdeg + 1, mmax))
    ww = np.empty(mmax)
    dd = np.empty((3, mmax))
    mom = np.empty(nmom)
    coef = np.empty(nb)
    g = np.empty((nb, nb))
    r = np.empty(nb)
    y = np.empty(nb)
    srow = np.empty(nb)
    for t in range(lo, hi):
        i = nodes[t]
        p0 = ptr[i]
        m = ptr[i + 1] - p0
        nx, ny, nz = n0[i, 0], n0[i, 1], n0[i, 2]
        wu = wv = wuu = wuv = wvv = 0.0
        t1x = t1y = t1z = t2x = t2y = t2z = 0.0
        h2 = 0.0
        for k in range(m):
            j = idx[p0 + k]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2]
            dd[0, k] = dx
            dd[1, k] = dy
            dd[2, k] = dz
            h2 += dx * dx + dy * dy + dz * dz
        # length scale for conditioning: root-mean-square neighbour distance
        h = math.sqrt(h2 / m)
        hinv = 1.0 / h
        for it in range(passes):
            t1x, t1y, t1z, t2x, t2y, t2z = _frame(nx, ny, nz)
            for k in range(m):
                dx = dd[0, k]
                dy = dd[1, k]
                dz = dd[2, k]
                pu[1, k] = (dx * t1x + dy * t1y + dz * t1z) * hinv
                pv[1, k] = (dx * t2x + dy * t2y + dz * t2z) * hinv
                ww[k] = (dx * nx + dy * ny + dz * nz) * hinv
            _power_moments(pu, pv, ww, m, degree, mom, r)
            for c1 in range(nb):
                srow[c1] = mom[c1 + 1]
                for c2 in range(c1 + 1):
                    g[c1, c2] = mom[gidx[c1, c2]]
            _chol_factor(g, nb, y)
            if with_stencil:
                # the height coefficients, and z = G^-1 s for the Laplacian stencil
                for c in range(nb):
                    lr[c] = srow[c]
                _chol_apply2(g, y, r, lr, nb, coef, zz)
            else:
                _chol_apply(g, y, r, nb, coef)
            # derivatives in physical units (w and u, v were scaled by h)
            wu = coef[0]
            wv = coef[1]
            wuu = 2.0 * coef[2] / h
            wuv = coef[3] / h
            wvv = 2.0 * coef[4] / h
            if it < passes - 1:
                W = math.sqrt(1.0 + wu * wu + wv * wv)
                gx = (-wu * t1x - wv * t2x + nx) / W
                gy = (-wu * t1y - wv * t2y + ny) / W
                gz = (-wu * t1z - wv * t2z + nz) / W
                nx, ny, nz = gx, gy, gz
        # the Laplacian stencil (see the docstring): l over the scaled coefficients
        if with_stencil:
            g11, g12, g22, trw = _inverse_metric(wu, wv, wuu, wuv, wvv)
            lr[:] = 0.0
            lr[0] = -(g11 * wu + g12 * wv) * trw * hinv
            lr[1] = -(g12 * wu + g22 * wv) * trw * hinv
            lr[2] = 2.0 * g11 * hinv * hinv
            lr[3] = 2.0 * g12 * hinv * hinv
            lr[4] = 2.0 * g22 * hinv * hinv
            for c in range(nb):
                r[c] = lr[c]
            _chol_apply(g, y, r, nb, coef)        # G^-1 l_r
            sz = 0.0
            sq = 0.0
            for c in range(nb):
                sz += srow[c] * zz[c]
                sq += srow[c] * coef[c]
            gamma0 = -sq / (m + 1.0 - sz)         # l_0 = 0: the constant has no Laplacian
            for c in range(nb):
                coef[c] -= zz[c] * gamma0         # gamma_r
            stencil[i, 0] = gamma0
            row = stencil[i, 1:]
            for k in range(m):
                row[k] = gamma0
            c = 0
            for d in range(1, degree + 1):
                for q in range(d + 1):
                    # basis term c over all ring points at once (contiguous, vectorised)
                    cc = coef[c]
                    a = pu[d - q]
                    b = pv[q]
                    for k in range(m):
                        row[k] += cc * a[k] * b[k]
                    c += 1
        W = math.sqrt(1.0 + wu * wu + wv * wv)
        L = wuu / W
        M = wuv / W
        N = wvv / W
        E = 1.0 + wu * wu
        F = wu * wv
        G = 1.0 + wv * wv
        det = E * G - F * F
        H[i] = -(E * N - 2.0 * F * M + G * L) / (2.0 * det)
        K[i] = (L * N - M * M) / det
        normals[i, 0] = (-wu * t1x - wv * t2x + nx) / W
        normals[i, 1] = (-wu * t1y - wv * t2y + ny) / W
        normals[i, 2] = (-wu * t1z - wv * t2z + nz) / W
        frames[i, 0] = t1x
        frames[i, 1] = t1y
        frames[i, 2] = t1z
        frames[i, 3] = t2x
        frames[i, 4] = t2y
        frames[i, 5] = t2z
        frames[i, 6] = nx
        frames[i, 7] = ny
        frames[i, 8] = nz
        jet[i, 0] = wu
        jet[i, 1] = wv
        jet[i, 2] = wuu
        jet[i, 3] = wuv
        jet[i, 4] = wvv


@jit
def apply_stencil(ptr, idx, stencil, f):
    """(Lap_s f)_i = stencil[i, 0] f_i + sum_k stencil[i, 1 + k] f_{ring_i[k]}."""
    n = f.shape[0]
    out = np.empty(n)
    for i in prange(n):
        p0 = ptr[i]
        s = stencil[i, 0] * f[i]
        for k in range(ptr[i + 1] - p0):
            s += stencil[i, 1 + k] * f[idx[p0 + k]]
        out[i] = s
    return out


@jit
def _laplacian_from_fit(coef, h, jet, i):
    """Lap_s f = g^{ab} (f_ab - Gamma^c_ab f_c) at vertex i from the scaled fit coefficients
    (f0, f_u h, f_v h, f_uu h^2/2, f_uv h^2, f_vv h^2/2, ...) and the height jet."""
    fu = coef[1] / h
    fv = coef[2] / h
    fuu = 2.0 * coef[3] / (h * h)
    fuv = coef[4] / (h * h)
    fvv = 2.0 * coef[5] / (h * h)
    wu, wv, wuu, wuv, wvv = jet[i, 0], jet[i, 1], jet[i, 2], jet[i, 3], jet[i, 4]
    # g^{ab} Gamma^c_ab f_c = (g^{ab} w_ab) (g^{cd} w_d f_c)
    g11, g12, g22, trw = _inverse_metric(wu, wv, wuu, wuv, wvv)
    s = (g11 * wu + g12 * wv) * fu + (g12 * wu + g22 * wv) * fv
    return g11 * fuu + 2.0 * g12 * fuv + g22 * fvv - s * trw


@jit
def jet_laplacian(x, ptr, idx, frames, jet, f, degree):
    """Surface Laplacian of a vertex field ``f`` by a local polynomial fit.

    f(u, v) ~ f0 + sum_{1<=p+q<=degree} d_pq u^p v^q over the vertex and its ring, in
    the frame and graph w(u, v) of :func:`jet_surface`; then
    Lap_s f = g^{ab} (f_ab - Gamma^c_ab f_c), g_ab = delta_ab + w_a w_b,
    Gamma^c_ab = g^{cd} w_d w_ab.
    """
    n = x.shape[0]
    nb = (degree + 1) * (degree + 2) // 2   # with the constant
    out = np.empty(n)
    nn = n
    nchunk = min(nn, 64)
    for ch in prange(nchunk):
        row = np.empty(nb)
        coef = np.empty(nb)
        g = np.empty((nb, nb))
        r = np.empty(nb)
        y = np.empty(nb)
        for t in range(ch * nn // nchunk, (ch + 1) * nn // nchunk):
            i = t
            p0 = ptr[i]
            m = ptr[i + 1] - p0
            t1x, t1y, t1z = frames[i, 0], frames[i, 1], frames[i, 2]
            t2x, t2y, t2z = frames[i, 3], frames[i, 4], frames[i, 5]
            h = 0.0
            for k in range(m):
                j = idx[p0 + k]
                dx = x[j, 0] - x[i, 0]
                dy = x[j, 1] - x[i, 1]
                dz = x[j, 2] - x[i, 2]
                h += math.sqrt(dx * dx + dy * dy + dz * dz)
            h /= m
            g[:, :] = 0.0
            r[:] = 0.0
            # the vertex itself: u = v = 0
            row[:] = 0.0
            row[0] = 1.0
            _accumulate(row, f[i], nb, g, r)
            for k in range(m):
                j = idx[p0 + k]
                dx = x[j, 0] - x[i, 0]
                dy = x[j, 1] - x[i, 1]
                dz = x[j, 2] - x[i, 2]
                u = (dx * t1x + dy * t1y + dz * t1z) / h
                v = (dx * t2x + dy * t2y + dz * t2z) / h
                _basis(u, v, degree, row, 1)
                _accumulate(row, f[j], nb, g, r)
            _chol_solve(g, r, nb, coef, y)
            out[i] = _laplacian_from_fit(coef, h, jet, i)
    return out
