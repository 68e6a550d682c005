r"""Discrete differential geometry of closed triangle meshes: curvatures and Helfrich forces.

Two families of estimators, chosen with ``method``:

``"meyer"``
    The operators of Meyer, Desbrun, Schroeder and Barr (2002), as the paper uses
    them.  Mixed Voronoi area :math:`A_i` (obtuse triangles give half their area to
    the obtuse corner and a quarter to the others); cotangent Laplace-Beltrami

    .. math:: (\Delta_s f)_i = \frac{1}{2A_i}\sum_{j\in N(i)} (\cot\alpha_{ij}
              + \cot\beta_{ij})(f_j - f_i);

    mean-curvature normal :math:`\Delta_s \mathbf x = -2H\mathbf n`, so
    :math:`|H_i| = |\Delta_s \mathbf x|_i / 2` with the sign of
    :math:`-\Delta_s\mathbf x\cdot\mathbf n_i`; Gaussian curvature by angle deficit
    :math:`K_i = (2\pi - \sum_f \theta_f)/A_i`; and :math:`\Delta_s H` by the same
    cotangent formula applied to :math:`H`.  H converges on smooth meshes but the
    cotangent :math:`\Delta_s H` does not (its error grows under refinement).

``"jet"`` (the default)
    Local polynomial fits.  At each vertex, in a frame whose third axis is the
    area-weighted normal, the 2-ring neighbours' heights :math:`w(u, v)` are fitted by
    a quartic in the tangent coordinates (least squares through the vertex, 14
    coefficients from 15-18 points; ``passes=2`` refits in the fitted normal's frame).
    The first and second fundamental forms of the graph at the vertex give
    :math:`\mathbf n`, :math:`H` and :math:`K`.  Then :math:`H` itself is fitted over
    the same points by a quartic :math:`h(u, v)` with a constant term (its normal
    equations are the height fit's, bordered by the constant column, so the stored
    Cholesky factor serves both) and

    .. math:: \Delta_s H = g^{\alpha\beta}\left(h_{,\alpha\beta}
              - \Gamma^\gamma_{\alpha\beta} h_{,\gamma}\right),\qquad
              g_{\alpha\beta} = \delta_{\alpha\beta} + w_{,\alpha}w_{,\beta},\quad
              \Gamma^\gamma_{\alpha\beta} = g^{\gamma\delta} w_{,\delta} w_{,\alpha\beta},

    the Laplace-Beltrami operator of the graph parametrisation.

``"jet-cotan"``
    Jet :math:`H, K`, normals, with the cotangent Laplacian of the jet :math:`H`
    (shows that the cotangent operator, not H, is what fails to converge).

All methods return the same :class:`SurfaceGeometry`, whose quadrature ``weights``
are the paper's trapezoidal vertex rule (one third of the areas of the flat
triangles around each vertex), identical for every method.

Sign convention (book/reference.md, "Conventions"): outward normal,
:math:`H > 0` on a sphere, normal bending traction :math:`q_b = 2(\Delta_s H + 2H(H^2 - K))`.

Analytic references for surfaces of revolution are at the end of this module
(:func:`spheroid_curvatures`, :func:`revolution_curvatures`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vesiclekit.config import jit, prange
from vesiclekit.errors import ParameterError, check_choice, check_int

__all__ = ["SurfaceGeometry", "surface_geometry", "bending_traction", "METHODS",
           "bending_energy", "spheroid_curvatures", "revolution_curvatures"]

#: Names accepted by ``method``.
METHODS = ("jet", "meyer", "jet-cotan")


# ============================================================================ kernels
@jit
def _face_pass(x, faces, n_vertices):
    """One loop over faces: cotangents, flat areas, and the per-vertex sums.

    Returns
    -------
    cot : (M, 3) cotangent of the angle at each corner.
    face_area : (M,) flat triangle areas.
    mixed : (N,) Meyer's mixed Voronoi areas.
    third : (N,) one third of the adjacent triangle areas (trapezoidal weights).
    angle_sum : (N,) sum of the corner angles at each vertex.
    nsum : (N, 3) sum of the area-weighted face normals (cross products / 2).
    lapx : (N, 3) sum_j (cot a + cot b)(x_j - x_i), i.e. 2 A_i (Lap_s x)_i.
    vol6 : six times the enclosed volume, sum_f x0 . (x1 x x2).
    mom24 : (3,) 24 times the first moment of the enclosed volume.
    """
    m = faces.shape[0]
    cot = np.empty((m, 3))
    face_area = np.empty(m)
    mixed = np.zeros(n_vertices)
    third = np.zeros(n_vertices)
    angle_sum = np.zeros(n_vertices)
    nsum = np.zeros((n_vertices, 3))
    lapx = np.zeros((n_vertices, 3))
    vol6 = 0.0
    mom24 = np.zeros(3)
    e = np.empty((3, 3))
    l2 = np.empty(3)
    dots = np.empty(3)
    idx = np.empty(3, dtype=np.int64)
    for f in range(m):
        for k in range(3):
            idx[k] = faces[f, k]
        i0, i1, i2 = idx[0], idx[1], idx[2]
        # edge vectors opposite each corner: e0 = x2 - x1, e1 = x0 - x2, e2 = x1 - x0
        for d in range(3):
            e[0, d] = x[i2, d] - x[i1, d]
            e[1, d] = x[i0, d] - x[i2, d]
            e[2, d] = x[i1, d] - x[i0, d]
        # (x1 - x0) x (x2 - x0) = e2 x (-e1)
        cx = e[2, 1] * (-e[1, 2]) - e[2, 2] * (-e[1, 1])
        cy = e[2, 2] * (-e[1, 0]) - e[2, 0] * (-e[1, 2])
        cz = e[2, 0] * (-e[1, 1]) - e[2, 1] * (-e[1, 0])
        dbl = math.sqrt(cx * cx + cy * cy + cz * cz)   # twice the area
        area = 0.5 * dbl
        face_area[f] = area
        obtuse = -1
        for k in range(3):
            l2[k] = e[k, 0] * e[k, 0] + e[k, 1] * e[k, 1] + e[k, 2] * e[k, 2]
            # angle at corner k between the edges to corners k+1 (-e[k+2]) and k+2 (e[k+1])
            a = (k + 2) % 3
            b = (k + 1) % 3
            dot = -(e[a, 0] * e[b, 0] + e[a, 1] * e[b, 1] + e[a, 2] * e[b, 2])
            dots[k] = dot
            cot[f, k] = dot / dbl
            if dot < 0.0:
                obtuse = k
        for k in range(3):
            vi = idx[k]
            angle_sum[vi] += math.atan2(dbl, dots[k])
            third[vi] += area / 3.0
            nsum[vi, 0] += 0.5 * cx
            nsum[vi, 1] += 0.5 * cy
            nsum[vi, 2] += 0.5 * cz
            if obtuse < 0:
                # Voronoi part: (|x_k - x_{k+1}|^2 cot(k+2) + |x_k - x_{k+2}|^2 cot(k+1)) / 8
                mixed[vi] += (l2[(k + 2) % 3] * cot[f, (k + 2) % 3]
                              + l2[(k + 1) % 3] * cot[f, (k + 1) % 3]) / 8.0
            elif obtuse == k:
                mixed[vi] += area / 2.0
            else:
                mixed[vi] += area / 4.0
            # the edge opposite corner k joins corners k+1 and k+2, weight cot(k)
            va = idx[(k + 1) % 3]
            vb = idx[(k + 2) % 3]
            w = cot[f, k]
            for d in range(3):
                dx = x[vb, d] - x[va, d]
                lapx[va, d] += w * dx
                lapx[vb, d] -= w * dx
        det = (x[i0, 0] * (x[i1, 1] * x[i2, 2] - x[i1, 2] * x[i2, 1])
               - x[i0, 1] * (x[i1, 0] * x[i2, 2] - x[i1, 2] * x[i2, 0])
               + x[i0, 2] * (x[i1, 0] * x[i2, 1] - x[i1, 1] * x[i2, 0]))
        vol6 += det
        for d in range(3):
            mom24[d] += det * (x[i0, d] + x[i1, d] + x[i2, d])
    return cot, face_area, mixed, third, angle_sum, nsum, lapx, vol6, mom24


@jit
def _cotan_laplacian(faces, cot, mixed, f):
    """Cotangent Laplace-Beltrami of a vertex field ``f``:
    (1 / 2A_i) sum_j (cot a_ij + cot b_ij)(f_j - f_i)."""
    n = f.shape[0]
    out = np.zeros(n)
    for t in range(faces.shape[0]):
        for k in range(3):
            va = faces[t, (k + 1) % 3]
            vb = faces[t, (k + 2) % 3]
            w = cot[t, k] * (f[vb] - f[va])
            out[va] += w
            out[vb] -= w
    for i in range(n):
        out[i] /= 2.0 * mixed[i]
    return out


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


@jit
def _jet_surface(x, ptr, idx, n0, degree, passes):
    """Jet fit of the surface height at every vertex (parallel over vertices).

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
    applied to H (or any field) by :func:`_apply_stencil`.

    Returns normals (N, 3), H, K, frames (N, 9) = (t1, t2, n) of the last fit,
    jet (N, 5) = (w_u, w_v, w_uu, w_uv, w_vv) of the last fit in that frame, and the
    Laplacian stencil (N, 1 + largest ring).
    """
    n = x.shape[0]
    nb = (degree + 1) * (degree + 2) // 2 - 1
    normals = np.empty((n, 3))
    H = np.empty(n)
    K = np.empty(n)
    frames = np.empty((n, 9))
    jet = np.empty((n, 5))
    gidx = _gram_index(degree)
    nmom = (2 * degree + 1) * (2 * degree + 2) // 2
    maxdeg = 2 * degree
    mmax = 0
    for i in range(n):
        mmax = max(mmax, ptr[i + 1] - ptr[i])
    stencil = np.zeros((n, mmax + 1))
    nchunk = min(n, 64)
    for ch in prange(nchunk):
        # one workspace per chunk of vertices, not per vertex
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
        for i in range(ch * n // nchunk, (ch + 1) * n // nchunk):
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
                # the height coefficients, and z = G^-1 s for the Laplacian stencil
                for c in range(nb):
                    lr[c] = srow[c]
                _chol_apply2(g, y, r, lr, nb, coef, zz)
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
    return normals, H, K, frames, jet, stencil


@jit
def _apply_stencil(ptr, idx, stencil, f):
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
def _jet_laplacian(x, ptr, idx, frames, jet, f, degree):
    """Surface Laplacian of a vertex field ``f`` by a local polynomial fit.

    f(u, v) ~ f0 + sum_{1<=p+q<=degree} d_pq u^p v^q over the vertex and its ring, in
    the frame and graph w(u, v) of :func:`_jet_surface`; then
    Lap_s f = g^{ab} (f_ab - Gamma^c_ab f_c), g_ab = delta_ab + w_a w_b,
    Gamma^c_ab = g^{cd} w_d w_ab.
    """
    n = x.shape[0]
    nb = (degree + 1) * (degree + 2) // 2   # with the constant
    out = np.empty(n)
    nchunk = min(n, 64)
    for ch in prange(nchunk):
        row = np.empty(nb)
        coef = np.empty(nb)
        g = np.empty((nb, nb))
        r = np.empty(nb)
        y = np.empty(nb)
        for i in range(ch * n // nchunk, (ch + 1) * n // nchunk):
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


# ============================================================================ API
@dataclass(frozen=True, eq=False)
class SurfaceGeometry:
    """Geometry of a closed triangle mesh at its vertices (the shared geometry protocol).

    Attributes
    ----------
    mesh : TriMesh
    method : str
        Estimator used for ``normals``, ``H``, ``K``, ``lap_H``.
    points : (N, 3) vertex positions (z = height above the wall).
    normals : (N, 3) outward unit normals.
    H, K, lap_H : (N,) mean curvature (> 0 on a sphere), Gaussian curvature, Lap_s H.
    weights : (N,) trapezoidal vertex rule, one third of the adjacent flat triangle
        areas: Int g dS ~ sum_i g_i weights_i (the Stokes solver's quadrature).
    vertex_areas : (N,) Meyer's mixed Voronoi areas (they also sum to the area).
    area : float, flat triangle area sum.
    volume : float, enclosed volume (1/6) sum_f x0 . (x1 x x2).
    centroid : (3,) centroid of the enclosed volume.
    """

    mesh: object
    method: str
    points: np.ndarray
    normals: np.ndarray
    H: np.ndarray
    K: np.ndarray
    lap_H: np.ndarray
    weights: np.ndarray
    vertex_areas: np.ndarray
    area: float
    volume: float
    centroid: np.ndarray
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    _laplacian: object = field(default=None, repr=False)

    @property
    def height(self) -> np.ndarray:
        """Height of each vertex above the wall z = 0."""
        return self.points[:, 2]

    @property
    def normal_z(self) -> np.ndarray:
        """Vertical component of the outward normal."""
        return self.normals[:, 2]

    @property
    def min_height(self) -> float:
        """Smallest vertex height: the gap between the membrane and the wall."""
        return float(self.points[:, 2].min())

    @property
    def n(self) -> int:
        """Number of nodes (vertices), the rows of ``points``."""
        return self.points.shape[0]

    # -- the rest of vesiclekit.protocols.Geometry (what the meridian also has) --------
    def integrate(self, f) -> float:
        """Surface integral of a vertex field by the vertex rule, ``sum_i f_i weights_i``."""
        return float(np.dot(self.weights, f))

    @property
    def reduced_volume(self) -> float:
        """Reduced volume 6 sqrt(pi) V / A^(3/2) (1 for a sphere)."""
        return 6.0 * math.sqrt(math.pi) * float(self.volume) / float(self.area) ** 1.5

    def laplace_beltrami(self, f) -> np.ndarray:
        """Surface Laplacian of a vertex field ``f`` (N,) by the operator used for ``lap_H``.

        ``"jet"``: the fitted stencil of :func:`_jet_surface` (or, with a different fit
        degree or ring for H, that fit); ``"meyer"`` and ``"jet-cotan"``: the cotangent
        Laplace-Beltrami.
        """
        f = np.ascontiguousarray(f, dtype=float)
        if f.shape != (self.n,):
            raise ParameterError(f"f has shape {f.shape}: must be ({self.n},), one value "
                                 f"per vertex")
        return self._laplacian(f)

    def bending(self) -> np.ndarray:
        """Normal bending traction 2 (Lap_s H + 2 H (H^2 - K)) from this geometry."""
        from vesiclekit.physics.tractions import bending_traction as q_bend
        return q_bend(self.H, self.K, self.lap_H)


def _check_mesh(mesh):
    from vesiclekit.tri.mesh import TriMesh
    if not isinstance(mesh, TriMesh):
        raise ParameterError(f"mesh = {type(mesh).__name__} is not a TriMesh")
    if not mesh.is_closed:
        raise ParameterError("mesh is not closed: every edge must be shared by exactly "
                             "two faces for the surface geometry")


def surface_geometry(mesh, method: str = "jet", *, degree: int = 4,
                     laplacian_degree: int = 4, rings: int = 2,
                     laplacian_rings: int | None = None, passes: int = 1) -> SurfaceGeometry:
    r"""Normals, curvatures and quadrature weights of a closed mesh at its vertices.

    Parameters
    ----------
    mesh : TriMesh
        Closed, outward-oriented.
    method : {"jet", "meyer", "jet-cotan"}
        ``"jet"``: quartic height fits over the 2-ring for n, H, K and a quartic
        fit of H with the graph metric for Lap_s H (converges, the default; use
        meshes of level >= 2, where a 2-ring is a small patch of the surface).
        ``"meyer"``: Meyer et al. 2002 cotangent operators (the paper's method).
        ``"jet-cotan"``: jet n, H, K with the cotangent Laplacian of H.
    degree : int in [2, 4]
        Degree of the jet fit of the surface height.
    laplacian_degree : int in [2, 4]
        Degree of the fit of H used for Lap_s H (``"jet"`` only).
    rings : int in [1, 3]
        Neighbourhood of the surface fit (k-ring; 1-ring only supports ``degree = 2``).
    laplacian_rings : int in [1, 3], optional
        Neighbourhood of the fit of H (default: ``rings``).
    passes : int in [1, 4]
        Height fits per vertex; each pass after the first works in the frame of the
        previous fit's normal (no measurable gain on smooth meshes).

    Returns
    -------
    SurfaceGeometry
    """
    check_choice("method", method, METHODS)
    _check_mesh(mesh)
    degree = check_int("degree", degree, ge=2, le=4)
    laplacian_degree = check_int("laplacian_degree", laplacian_degree, ge=2, le=4)
    rings = check_int("rings", rings, ge=1, le=3)
    passes = check_int("passes", passes, ge=1, le=4)
    laplacian_rings = rings if laplacian_rings is None else check_int(
        "laplacian_rings", laplacian_rings, ge=1, le=3)
    if method != "meyer":
        # each fit needs at least as many points as unknowns, in every neighbourhood
        for name, k, deg, extra in (("rings", rings, degree, 0),
                                    ("laplacian_rings", laplacian_rings, laplacian_degree, 1)):
            if method == "jet-cotan" and name == "laplacian_rings":
                continue
            fewest = int(np.diff(mesh.ring(k)[0]).min()) + extra
            unknowns = (deg + 1) * (deg + 2) // 2 - 1 + extra
            if fewest < unknowns:
                raise ParameterError(
                    f"{name} = {k} is too small for a degree-{deg} fit: the smallest "
                    f"{k}-ring has {fewest} points for {unknowns} coefficients; use more "
                    f"rings or a lower degree")
    x = mesh.vertices
    cot, _, mixed, third, angle_sum, nsum, lapx, vol6, mom24 = _face_pass(
        x, mesh.faces, mesh.n_vertices)
    area = float(third.sum())
    volume = vol6 / 6.0
    centroid = mom24 / (4.0 * vol6)
    n_area = nsum / np.linalg.norm(nsum, axis=1, keepdims=True)
    def cotan(f):
        return _cotan_laplacian(mesh.faces, cot, mixed, f)

    if method == "meyer":
        lap_x = lapx / (2.0 * mixed[:, None])
        # Lap_s x = -2 H n: magnitude from |Lap_s x|, sign from the area-weighted normal
        sgn = np.sign(-np.einsum("ij,ij->i", lap_x, n_area))
        H = 0.5 * np.linalg.norm(lap_x, axis=1) * np.where(sgn == 0, 1.0, sgn)
        K = (2.0 * np.pi - angle_sum) / mixed
        laplacian = cotan
        normals = n_area
    else:
        ptr, idx = mesh.ring(rings)
        normals, H, K, frames, jet, stencil = _jet_surface(x, ptr, idx, n_area, degree,
                                                           passes)
        if method == "jet" and laplacian_degree == degree and laplacian_rings == rings:
            # the fit of H over the height fit's own points is a precomputed stencil
            def laplacian(f):
                return _apply_stencil(ptr, idx, stencil, f)
        elif method == "jet":
            lptr, lidx = mesh.ring(laplacian_rings)

            def laplacian(f):
                return _jet_laplacian(x, lptr, lidx, frames, jet, f, laplacian_degree)
        else:
            laplacian = cotan
    lap_H = laplacian(H)
    return SurfaceGeometry(mesh=mesh, method=method, points=x, normals=normals, H=H, K=K,
                           lap_H=lap_H, weights=third, vertex_areas=mixed, area=area,
                           volume=volume, centroid=centroid, _laplacian=laplacian)


def bending_traction(mesh, method: str = "jet", **options) -> np.ndarray:
    r"""Per-vertex normal bending traction :math:`q_b = 2(\Delta_s H + 2H(H^2 - K))`.

    The membrane exerts :math:`q_b\,\mathbf n` per unit area on the fluid (units
    :math:`\kappa_b/R_0^3`); computed by
    :func:`vesiclekit.physics.tractions.bending_traction` from
    :func:`surface_geometry` ``(mesh, method, **options)``.
    """
    return surface_geometry(mesh, method, **options).bending()


def bending_energy(mesh, method: str = "jet", **options) -> float:
    r"""Discrete bending energy :math:`E = 2\int H^2\,dS \approx 2\sum_i H_i^2 w_i`
    (units of :math:`\kappa_b`; :math:`8\pi` for a sphere)."""
    g = surface_geometry(mesh, method, **options)
    return float(2.0 * np.sum(g.H ** 2 * g.weights))


# ============================================================================ analytic
def spheroid_curvatures(a: float, c: float, t) -> dict:
    r"""Exact H, K, Lap_s H of the spheroid :math:`\rho = a\sin t`, :math:`z = c\cos t`.

    With :math:`D = \sqrt{a^2\cos^2 t + c^2 \sin^2 t}` (the speed :math:`ds/dt`),
    meridional curvature :math:`k_1 = ac/D^3`, azimuthal :math:`k_2 = c/(aD)`,
    :math:`H = (k_1 + k_2)/2`, :math:`K = c^2/D^4`, and from
    :math:`\Delta_s H = \frac{1}{\rho D}\frac{d}{dt}\left(\frac{\rho}{D}\frac{dH}{dt}\right)`
    with :math:`dD/dt = (c^2 - a^2)\sin t\cos t / D`:

    .. math:: \Delta_s H = -\frac{c(c^2-a^2)}{2D}\left[g'(D)\frac{(c^2-a^2)\sin^2 t
              \cos^2 t}{D} + g(D)(2\cos^2 t - \sin^2 t)\right],\quad
              g = \frac{3a}{D^6} + \frac{1}{aD^4},\ g' = -\frac{18a}{D^7} - \frac{4}{aD^5}.

    At the poles :math:`\Delta_s H = -4c(c^2 - a^2)/a^6` (< 0 at prolate tips).
    """
    t = np.asarray(t, dtype=float)
    s, co = np.sin(t), np.cos(t)
    D = np.sqrt(a * a * co * co + c * c * s * s)
    k1 = a * c / D ** 3
    k2 = c / (a * D)
    g = 3.0 * a / D ** 6 + 1.0 / (a * D ** 4)
    gp = -18.0 * a / D ** 7 - 4.0 / (a * D ** 5)
    lap = -(c * (c * c - a * a) / (2.0 * D)) * (
        gp * (c * c - a * a) * s * s * co * co / D + g * (2.0 * co * co - s * s))
    H = 0.5 * (k1 + k2)
    K = k1 * k2
    return {"H": H, "K": K, "lap_H": lap, "bending": 2.0 * (lap + 2.0 * H * (H * H - K))}


def jittered_spheroid(level: int, aspect: float, amplitude: float, seed: int = 1):
    """An irregular spheroid mesh and the exact curvatures at its nodes.

    The icosphere's nodes are moved tangentially by ``amplitude`` times the mean
    edge length (Gaussian, seeded), put back on the sphere, then mapped to the
    equal-volume spheroid of this ``aspect`` (:func:`~vesiclekit.tri.mesh.spheroid`).
    Returns ``(mesh, spheroid_curvatures(...))``: the test case for estimators that
    must survive a moving, irregular mesh.
    """
    from .mesh import icosphere, sphere_angles, spheroid_axes
    s = icosphere(level)
    x = s.vertices
    d = np.random.default_rng(seed).standard_normal(x.shape)
    d -= np.einsum("ij,ij->i", d, x)[:, None] * x
    y = x + amplitude * s.edge_lengths().mean() * d
    y /= np.linalg.norm(y, axis=1, keepdims=True)
    a, c = spheroid_axes(aspect)
    t, _ = sphere_angles(y)
    return s.with_vertices(y * np.array([a, a, c])), spheroid_curvatures(a, c, t)


def revolution_curvatures(meridian, t, n_modes: int = 256) -> dict:
    r"""H, K, Lap_s H of the surface of revolution with meridian ``(rho(t), z(t))``.

    ``meridian(t) -> (rho, z)`` is the map of
    :func:`vesiclekit.tri.mesh.surface_of_revolution`, smooth on the closed curve
    :math:`t \in [0, 2\pi)` (rho odd about the poles, z even, as for
    :math:`\rho = r(\cos t)\sin t`).  Derivatives in t are spectral (FFT on
    ``n_modes`` points offset from the poles, modes at rounding level dropped before
    each derivative), accurate to about 1e-10 for such analytic curves.  With :math:`s' = \sqrt{\rho'^2 + z'^2}`:
    :math:`k_1 = (z'\rho'' - \rho' z'')/s'^3`, :math:`k_2 = -z'/(s'\rho)`,
    :math:`\Delta_s H = \frac{1}{\rho s'}\frac{d}{dt}\left(\frac{\rho H'}{s'}\right)`;
    values at ``t`` by trigonometric interpolation.
    """
    n_modes = check_int("n_modes", n_modes, ge=16)
    tg = (np.arange(n_modes) + 0.5) * (2.0 * np.pi / n_modes)
    rho, z = (np.asarray(q, dtype=float) for q in meridian(tg))
    k = np.fft.fftfreq(n_modes, d=1.0 / n_modes)
    k[n_modes // 2] = 0.0   # drop the Nyquist mode in odd derivatives

    def d(f):
        fk = np.fft.fft(f)
        # drop modes at rounding level: otherwise each derivative amplifies them by ~k
        fk[np.abs(fk) < 1e-15 * n_modes * np.abs(fk).max()] = 0.0
        return np.real(np.fft.ifft(1j * k * fk))

    r1, z1 = d(rho), d(z)
    r2, z2 = d(r1), d(z1)
    sp_ = np.sqrt(r1 * r1 + z1 * z1)
    k1 = (z1 * r2 - r1 * z2) / sp_ ** 3
    k2 = -z1 / (sp_ * rho)
    H = 0.5 * (k1 + k2)
    K = k1 * k2
    lap = d(rho * d(H) / sp_) / (rho * sp_)
    tq = np.asarray(t, dtype=float)

    def interp(f):
        # trigonometric interpolation on the shifted grid
        fk = np.fft.fft(f) / n_modes
        kk = np.fft.fftfreq(n_modes, d=1.0 / n_modes)
        ph = np.exp(1j * np.outer(tq.ravel() - tg[0], kk))
        return np.real(ph @ fk).reshape(tq.shape)

    Hq, Kq, Lq = interp(H), interp(K), interp(lap)
    return {"H": Hq, "K": Kq, "lap_H": Lq, "bending": 2.0 * (Lq + 2.0 * Hq * (Hq ** 2 - Kq))}
