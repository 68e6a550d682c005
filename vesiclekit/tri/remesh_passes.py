r"""Numba kernels of the remeshing passes of :class:`vesiclekit.tri.remesher._Work`: the
loops over candidate edges, each decision depending on the ones before it.

:func:`flip_edges` is the remesher's edge-flip pass
(:meth:`vesiclekit.tri.remesher._Work.flip_pass`): each edge, in half-edge order, is
flipped when that brings the valences of its four nodes closer to 6,
:math:`\sum (v - 6)^2`, without an angle below the bound or a fold.  :func:`collapse_edges`
is its collapse pass (:meth:`~vesiclekit.tri.remesher._Work.collapse_pass`): the candidate
edges, shortest first, each into a given point, without a change of topology, a valence
out of bounds, an angle below the bound or a face turned from the surface;
:func:`split_edges` its split pass (:meth:`~vesiclekit.tri.remesher._Work.split_pass`),
longest first.  :func:`two_ring_sizes` counts the points of each node's two-ring.

Each kernel makes the same decisions in the same order as a Python loop over the
remesher's half-edge map would (``tests/test_remesh_passes.py`` keeps those loops as
references), with the triangle measures on plain floats in the same operations.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.config import jit

__all__ = ["tri_min_angle", "flip_edges", "collapse_faces", "collapse_edges", "split_edges",
           "two_ring_sizes", "shortest_edges"]


@jit
def tri_min_angle(x, i, j, k):
    r"""Smallest angle (deg) of the triangle of nodes ``i, j, k`` of ``x`` (:func:`_min_angle`)."""
    return _min_angle(x[i, 0], x[i, 1], x[i, 2], x[j, 0], x[j, 1], x[j, 2],
                      x[k, 0], x[k, 1], x[k, 2])


@jit
def _min_angle(ax, ay, az, bx, by, bz, cx, cy, cz):
    r"""Smallest angle (deg) of a triangle, by the law of cosines,
    :math:`\cos\theta = (u^2 + v^2 - s^2)/(2uv)` opposite the shortest side
    :math:`s` (no angle is computed for a degenerate one: 0)."""
    a2 = (bx - cx) ** 2 + (by - cy) ** 2 + (bz - cz) ** 2
    b2 = (ax - cx) ** 2 + (ay - cy) ** 2 + (az - cz) ** 2
    c2 = (ax - bx) ** 2 + (ay - by) ** 2 + (az - bz) ** 2
    if a2 == 0.0 or b2 == 0.0 or c2 == 0.0:
        return 0.0
    if a2 <= b2 and a2 <= c2:
        s2, u2, v2 = a2, b2, c2
    elif b2 <= c2:
        s2, u2, v2 = b2, a2, c2
    else:
        s2, u2, v2 = c2, a2, b2
    cosv = (u2 + v2 - s2) / (2.0 * math.sqrt(u2 * v2))
    return math.degrees(math.acos(max(-1.0, min(1.0, cosv))))


@jit
def _face_normal(x, i, j, k):
    ax, ay, az = x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], x[j, 2] - x[i, 2]
    bx, by, bz = x[k, 0] - x[i, 0], x[k, 1] - x[i, 1], x[k, 2] - x[i, 2]
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@jit
def _has(nbr, cnt, v, w):
    for s in range(cnt[v]):
        if nbr[v, s] == w:
            return True
    return False


@jit
def _drop(nbr, cnt, v, w):
    for s in range(cnt[v]):
        if nbr[v, s] == w:
            nbr[v, s] = nbr[v, cnt[v] - 1]
            cnt[v] -= 1
            return


@jit
def _flip_edges(x, faces, min_angle, min_valence, max_valence):
    nf, n = faces.shape[0], x.shape[0]
    # one-rings (closed manifold: the heads of a node's outgoing half-edges)
    cnt = np.zeros(n, np.int64)
    for f in range(nf):
        for s in range(3):
            cnt[faces[f, s]] += 1
    width = max(int(cnt.max()), max_valence) + 1
    nbr = np.empty((n, width), np.int64)
    out_face = np.empty((n, width), np.int64)
    cnt[:] = 0
    for f in range(nf):
        for s in range(3):
            a, b = faces[f, s], faces[f, (s + 1) % 3]
            nbr[a, cnt[a]] = b
            out_face[a, cnt[a]] = f
            cnt[a] += 1
    # the twin face of each half-edge of the starting faces: faces that are not flipped
    # keep theirs, and a flipped one is locked
    twin = np.full((nf, 3), -1, np.int64)
    for f in range(nf):
        for s in range(3):
            a, b = faces[f, s], faces[f, (s + 1) % 3]
            for t in range(cnt[b]):
                if nbr[b, t] == a:
                    twin[f, s] = out_face[b, t]
    locked = np.zeros(nf, np.bool_)
    start = faces.copy()
    done = 0
    for k1 in range(nf):
        for s in range(3):
            a, b = start[k1, s], start[k1, (s + 1) % 3]
            if a > b or locked[k1]:
                continue
            k2 = twin[k1, s]
            if locked[k2]:
                continue
            c = faces[k1, 0] + faces[k1, 1] + faces[k1, 2] - a - b
            d = faces[k2, 0] + faces[k2, 1] + faces[k2, 2] - b - a
            if c == d or _has(nbr, cnt, c, d):
                continue
            va, vb, vc, vd = cnt[a], cnt[b], cnt[c], cnt[d]
            if va - 1 < min_valence or vb - 1 < min_valence or \
                    vc + 1 > max_valence or vd + 1 > max_valence:
                continue
            before = (va - 6) ** 2 + (vb - 6) ** 2 + (vc - 6) ** 2 + (vd - 6) ** 2
            after = (va - 7) ** 2 + (vb - 7) ** 2 + (vc - 5) ** 2 + (vd - 5) ** 2
            if after > before:
                continue
            old_min = min(tri_min_angle(x, a, b, c), tri_min_angle(x, b, a, d))
            new_min = min(tri_min_angle(x, a, d, c), tri_min_angle(x, d, b, c))
            better = after < before and new_min >= min(min_angle, old_min)
            better = better or (after == before and new_min > old_min + 1.0)
            if not better:
                continue
            # no new angle below the bound (or the old worst), no fold against the old faces
            bound = min(min_angle, old_min)
            n1 = _face_normal(x, a, b, c)
            n2 = _face_normal(x, b, a, d)
            sx, sy, sz = 0.0 + n1[0] + n2[0], 0.0 + n1[1] + n2[1], 0.0 + n1[2] + n2[2]
            ss = sx * sx + sy * sy + sz * sz
            ok = True
            for t in range(2):
                p, q, r = (a, d, c) if t == 0 else (d, b, c)
                if tri_min_angle(x, p, q, r) < bound - 1e-9:
                    ok = False
                    break
                nx, ny, nz = _face_normal(x, p, q, r)
                if nx * sx + ny * sy + nz * sz <= 0.3 * math.sqrt((nx * nx + ny * ny + nz * nz)
                                                                  * ss):
                    ok = False
                    break
            if not ok:
                continue
            faces[k1, 0], faces[k1, 1], faces[k1, 2] = a, d, c
            faces[k2, 0], faces[k2, 1], faces[k2, 2] = d, b, c
            _drop(nbr, cnt, a, b)
            _drop(nbr, cnt, b, a)
            nbr[c, cnt[c]] = d
            cnt[c] += 1
            nbr[d, cnt[d]] = c
            cnt[d] += 1
            locked[k1] = True
            locked[k2] = True
            done += 1
    return done


def flip_edges(x, faces, bounds):
    r"""The edge-flip pass of the remesher on ``faces`` (M, 3), in place; returns the
    number of flips.

    Each edge :math:`(a, b)`, :math:`a < b`, in the order of the half-edges of
    ``faces`` (face by face), with the faces :math:`(a, b, c)` and :math:`(b, a, d)`, is
    flipped to :math:`(a, d, c), (d, b, c)` when :math:`c, d` are not neighbours, the
    valences stay in ``[bounds.min_valence, bounds.max_valence]``, the sum of
    :math:`(v - 6)^2` over the four nodes falls (or stays, and the smallest angle grows
    by more than 1 deg), no new angle is below ``bounds.min_angle_deg`` (or the old
    faces' worst), and no new face's normal is within :math:`\cos^{-1} 0.3` of
    perpendicular to the old faces' summed normal.  A face takes part in one flip per
    pass.
    """
    x = np.ascontiguousarray(x, dtype=float)
    return int(_flip_edges(x, faces, float(bounds.min_angle_deg), int(bounds.min_valence),
                           int(bounds.max_valence)))


@jit
def _rings(faces, n):
    """Outgoing half-edges of every node: heads ``nbr`` and faces ``out``, ``cnt`` each."""
    cnt = np.zeros(n, np.int64)
    for f in range(faces.shape[0]):
        for s in range(3):
            cnt[faces[f, s]] += 1
    width = int(cnt.max()) + 1
    nbr = np.empty((n, width), np.int64)
    out = np.empty((n, width), np.int64)
    cnt[:] = 0
    for f in range(faces.shape[0]):
        for s in range(3):
            a = faces[f, s]
            nbr[a, cnt[a]] = faces[f, (s + 1) % 3]
            out[a, cnt[a]] = f
            cnt[a] += 1
    return nbr, out, cnt


@jit
def _half_edge_face(nbr, out, cnt, a, b):
    for s in range(cnt[a]):
        if nbr[a, s] == b:
            return out[a, s]
    return -1


@jit
def _collapse_new_faces(faces, nbr, out, cnt, a, b, buf):
    """The faces around edge ``(a, b)`` (those of ``a`` and of ``b``, each once) into
    ``buf`` rows: the old face, then flag 1 when it survives the collapse; returns their
    count."""
    m = 0
    for v in (a, b):
        for s in range(cnt[v]):
            f = out[v, s]
            seen = False
            for r in range(m):
                if buf[r, 0] == f:
                    seen = True
            if seen:
                continue
            has_a = faces[f, 0] == a or faces[f, 1] == a or faces[f, 2] == a
            has_b = faces[f, 0] == b or faces[f, 1] == b or faces[f, 2] == b
            buf[m, 0] = f
            buf[m, 1] = 0 if (has_a and has_b) else 1
            m += 1
    return m


@jit
def _collapse_centroids(faces, x, ca, cb, m):
    nbr, out, cnt = _rings(faces, x.shape[0])
    buf = np.empty((2 * nbr.shape[1] + 2, 2), np.int64)
    ptr = np.zeros(ca.shape[0] + 1, np.int64)
    total = 0
    for i in range(ca.shape[0]):
        total += _collapse_new_faces(faces, nbr, out, cnt, ca[i], cb[i], buf)
    cen = np.empty((total, 3))
    r = 0
    for i in range(ca.shape[0]):
        a, b = ca[i], cb[i]
        k = _collapse_new_faces(faces, nbr, out, cnt, a, b, buf)
        for q in range(k):
            if buf[q, 1] == 0:
                continue
            f = buf[q, 0]
            # the new face: b renamed a, a at m, corners summed in order
            sx = sy = sz = 0.0
            for s in range(3):
                v = faces[f, s]
                if v == b or v == a:
                    px, py, pz = m[i, 0], m[i, 1], m[i, 2]
                else:
                    px, py, pz = x[v, 0], x[v, 1], x[v, 2]
                if s == 0:
                    sx, sy, sz = px, py, pz
                else:
                    sx, sy, sz = sx + px, sy + py, sz + pz
            cen[r, 0], cen[r, 1], cen[r, 2] = sx / 3.0, sy / 3.0, sz / 3.0
            r += 1
        ptr[i + 1] = r
    return cen[:r], ptr


def collapse_faces(faces, x, ca, cb, m):
    """Centroids (K, 3) of the faces that collapsing each candidate edge ``(ca[i],
    cb[i])`` into ``m[i]`` would leave, candidate ``i``'s rows ``ptr[i]:ptr[i+1]``:
    the points :func:`collapse_edges` needs the surface normals at."""
    return _collapse_centroids(faces, np.ascontiguousarray(x, dtype=float),
                               np.ascontiguousarray(ca, dtype=np.int64),
                               np.ascontiguousarray(cb, dtype=np.int64),
                               np.ascontiguousarray(m, dtype=float))


@jit
def _collapsed_corners(face, a, b, mx, my, mz, x):
    """The corners of a face after the edge a-b collapses to the point (mx, my, mz): rows
    of a 3x3 array, a and b moved to the point, the other corners where they are."""
    p = np.empty((3, 3))
    for s in range(3):
        v = face[s]
        if v == b or v == a:
            p[s, 0], p[s, 1], p[s, 2] = mx, my, mz
        else:
            p[s, 0], p[s, 1], p[s, 2] = x[v, 0], x[v, 1], x[v, 2]
    return p


@jit
def _collapse_edges(faces, x, h, ca, cb, m, ref, ptr, far_test, min_angle, min_valence,
                    max_valence, alive, removed):
    n = x.shape[0]
    nbr, out, cnt = _rings(faces, n)
    buf = np.empty((2 * nbr.shape[1] + 2, 2), np.int64)
    touched = np.zeros(n, np.bool_)
    n_removed = 0
    done = 0
    for i in range(ca.shape[0]):
        a, b = ca[i], cb[i]
        if touched[a] or touched[b] or removed[a] or removed[b]:
            continue
        k1 = _half_edge_face(nbr, out, cnt, a, b)
        k2 = _half_edge_face(nbr, out, cnt, b, a)
        if k1 < 0 or k2 < 0:
            continue
        c = faces[k1, 0] + faces[k1, 1] + faces[k1, 2] - a - b
        d = faces[k2, 0] + faces[k2, 1] + faces[k2, 2] - b - a
        # the common neighbours of a and b are c and d, no more
        common_ok = _has(nbr, cnt, a, c) and _has(nbr, cnt, b, c) and \
            _has(nbr, cnt, a, d) and _has(nbr, cnt, b, d)
        for s in range(cnt[a]):
            w = nbr[a, s]
            if w != c and w != d and _has(nbr, cnt, b, w):
                common_ok = False
        if not common_ok or n - n_removed <= 6:
            continue
        if cnt[c] - 1 < min_valence or cnt[d] - 1 < min_valence:
            continue
        if cnt[a] + cnt[b] - 4 > max_valence:
            continue
        ring_touched = False
        for v in (a, b):
            for s in range(cnt[v]):
                w = nbr[v, s]
                if w != a and w != b and touched[w]:
                    ring_touched = True
        if ring_touched:
            continue
        mx, my, mz = m[i, 0], m[i, 1], m[i, 2]
        if far_test:
            # no new edge longer than the split threshold (it would be split back)
            h_ab = 0.5 * (h[a] + h[b])
            far = False
            for v in (a, b):
                for s in range(cnt[v]):
                    w = nbr[v, s]
                    if w == a or w == b:
                        continue
                    dx, dy, dz = mx - x[w, 0], my - x[w, 1], mz - x[w, 2]
                    if math.sqrt(dx * dx + dy * dy + dz * dz) > 2.0 / 3.0 * (h[w] + h_ab):
                        far = True
            if far:
                continue
        k = _collapse_new_faces(faces, nbr, out, cnt, a, b, buf)
        old_min = np.inf
        for q in range(k):
            f = buf[q, 0]
            old_min = min(old_min, tri_min_angle(x, faces[f, 0], faces[f, 1], faces[f, 2]))
        bound = min(min_angle, old_min)
        ok = True
        r = ptr[i]
        for q in range(k):
            if buf[q, 1] == 0:
                continue
            p = _collapsed_corners(faces[buf[q, 0]], a, b, mx, my, mz, x)
            if _min_angle(p[0, 0], p[0, 1], p[0, 2], p[1, 0], p[1, 1], p[1, 2],
                          p[2, 0], p[2, 1], p[2, 2]) < bound - 1e-9:
                ok = False
                break
        if ok:
            # no fold: each new face's normal near the surface normal at its centroid
            for q in range(k):
                if buf[q, 1] == 0:
                    continue
                p = _collapsed_corners(faces[buf[q, 0]], a, b, mx, my, mz, x)
                ux, uy, uz = p[1, 0] - p[0, 0], p[1, 1] - p[0, 1], p[1, 2] - p[0, 2]
                vx, vy, vz = p[2, 0] - p[0, 0], p[2, 1] - p[0, 1], p[2, 2] - p[0, 2]
                nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
                dot = nx * ref[r, 0] + ny * ref[r, 1] + nz * ref[r, 2]
                r += 1
                if dot <= 0.5 * math.sqrt(nx * nx + ny * ny + nz * nz):
                    ok = False
                    break
        if not ok:
            continue
        for s in range(cnt[b]):
            f = out[b, s]
            if faces[f, 0] == a or faces[f, 1] == a or faces[f, 2] == a:
                alive[f] = False
            else:
                for t in range(3):
                    if faces[f, t] == b:
                        faces[f, t] = a
        x[a, 0], x[a, 1], x[a, 2] = mx, my, mz
        removed[b] = True
        n_removed += 1
        touched[a] = True
        for v in (a, b):
            for s in range(cnt[v]):
                w = nbr[v, s]
                if w != b:
                    touched[w] = True
        done += 1
    return done


def collapse_edges(faces, x, h, ca, cb, m, ref, ptr, far_test, bounds):
    r"""The remesher's collapse pass over the candidate edges ``(ca[i], cb[i])`` in order,
    each into the point ``m[i]``; ``faces`` (M, 3) and ``x`` (N, 3) are changed in place.

    A candidate is skipped when a node of it or of its one-ring took part in a collapse
    already, when :math:`a` and :math:`b` have other common neighbours than the two
    opposite nodes :math:`c, d`, when :math:`c` or :math:`d` would fall below
    ``bounds.min_valence`` or the merged node rise above ``bounds.max_valence``, when
    (``far_test``) a new edge would be longer than :math:`\tfrac23(h_i + h_{ab})`, when a
    new angle is below ``bounds.min_angle_deg`` (or the old faces' worst), or when a new
    face's normal :math:`\mathbf n_f` has :math:`\mathbf n_f\cdot\mathbf r \le
    \tfrac12|\mathbf n_f|`, :math:`\mathbf r` the surface normal ``ref`` at its centroid
    (rows ``ptr[i]:ptr[i+1]``, from :func:`collapse_faces`).

    Returns ``(done, alive, removed)``: the number of collapses, the faces kept (M,) and
    the nodes removed (N,).
    """
    alive = np.ones(len(faces), dtype=np.bool_)
    removed = np.zeros(len(x), dtype=np.bool_)
    done = _collapse_edges(faces, x, np.ascontiguousarray(h, dtype=float),
                           np.ascontiguousarray(ca, dtype=np.int64),
                           np.ascontiguousarray(cb, dtype=np.int64),
                           np.ascontiguousarray(m, dtype=float),
                           np.ascontiguousarray(ref, dtype=float), ptr, bool(far_test),
                           float(bounds.min_angle_deg), int(bounds.min_valence),
                           int(bounds.max_valence), alive, removed)
    return int(done), alive, removed


@jit
def _normal9(ax, ay, az, bx, by, bz, cx, cy, cz):
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@jit
def _split_edges(x, faces, n, nf, ca, cb, m, min_angle, max_valence):
    nbr, out, cnt0 = _rings(faces[:nf], n)
    cnt = np.zeros(x.shape[0], np.int64)
    cnt[:n] = cnt0
    locked = np.zeros(faces.shape[0], np.bool_)
    pts = np.empty((3, 3))
    done = 0
    for i in range(ca.shape[0]):
        a, b = ca[i], cb[i]
        k1 = _half_edge_face(nbr, out, cnt0, a, b)
        k2 = _half_edge_face(nbr, out, cnt0, b, a)
        if locked[k1] or locked[k2]:
            continue
        c = faces[k1, 0] + faces[k1, 1] + faces[k1, 2] - a - b
        d = faces[k2, 0] + faces[k2, 1] + faces[k2, 2] - b - a
        if cnt[c] + 1 > max_valence or cnt[d] + 1 > max_valence:
            continue
        mx, my, mz = m[i, 0], m[i, 1], m[i, 2]
        # the old faces (a, b, c), (b, a, d): their worst angle and summed normal
        bound = min(min_angle, min(tri_min_angle(x, a, b, c), tri_min_angle(x, b, a, d)))
        n1 = _face_normal(x, a, b, c)
        n2 = _face_normal(x, b, a, d)
        sx, sy, sz = 0.0 + n1[0] + n2[0], 0.0 + n1[1] + n2[1], 0.0 + n1[2] + n2[2]
        ss = sx * sx + sy * sy + sz * sz
        ok = True
        # the new faces (a, m, c), (m, b, c), (b, m, d), (m, a, d)
        for t in range(4):
            if t == 0:
                u, v, w = a, -1, c
            elif t == 1:
                u, v, w = -1, b, c
            elif t == 2:
                u, v, w = b, -1, d
            else:
                u, v, w = -1, a, d
            for s, q in enumerate((u, v, w)):
                if q == -1:
                    pts[s, 0], pts[s, 1], pts[s, 2] = mx, my, mz
                else:
                    pts[s, 0], pts[s, 1], pts[s, 2] = x[q, 0], x[q, 1], x[q, 2]
            if _min_angle(pts[0, 0], pts[0, 1], pts[0, 2], pts[1, 0], pts[1, 1], pts[1, 2],
                          pts[2, 0], pts[2, 1], pts[2, 2]) < bound - 1e-9:
                ok = False
                break
            nx, ny, nz = _normal9(pts[0, 0], pts[0, 1], pts[0, 2], pts[1, 0], pts[1, 1],
                                  pts[1, 2], pts[2, 0], pts[2, 1], pts[2, 2])
            if nx * sx + ny * sy + nz * sz <= 0.3 * math.sqrt((nx * nx + ny * ny + nz * nz)
                                                              * ss):
                ok = False
                break
        if not ok:
            continue
        mi = n
        x[mi, 0], x[mi, 1], x[mi, 2] = mx, my, mz
        n += 1
        cnt[mi] = 4
        cnt[c] += 1
        cnt[d] += 1
        faces[k1, 0], faces[k1, 1], faces[k1, 2] = a, mi, c
        faces[k2, 0], faces[k2, 1], faces[k2, 2] = b, mi, d
        faces[nf, 0], faces[nf, 1], faces[nf, 2] = mi, b, c
        faces[nf + 1, 0], faces[nf + 1, 1], faces[nf + 1, 2] = mi, a, d
        locked[k1] = True
        locked[k2] = True
        locked[nf] = True
        locked[nf + 1] = True
        nf += 2
        done += 1
    return done


def split_edges(x, faces, ca, cb, m, bounds):
    r"""The remesher's split pass over the candidate edges ``(ca[i], cb[i])`` in order,
    each at the point ``m[i]``: edge :math:`(a, b)` with faces :math:`(a, b, c), (b, a, d)`
    becomes the four faces :math:`(a, m, c), (b, m, d), (m, b, c), (m, a, d)` unless a
    face of it took part in a split already, :math:`c` or :math:`d` would rise above
    ``bounds.max_valence``, a new angle would be below ``bounds.min_angle_deg`` (or the
    old faces' worst), or a new face's normal would be within :math:`\cos^{-1}0.3` of
    perpendicular to the old faces' summed normal.

    Returns ``(x, faces, done)``: the nodes with the new ones appended, the faces (the
    split ones changed in place, the new ones appended) and the number of splits.
    """
    n, nf, k = len(x), len(faces), len(ca)
    X = np.empty((n + k, 3))
    X[:n] = x
    F = np.empty((nf + 2 * k, 3), dtype=np.int64)
    F[:nf] = faces
    done = int(_split_edges(X, F, n, nf, np.ascontiguousarray(ca, dtype=np.int64),
                            np.ascontiguousarray(cb, dtype=np.int64),
                            np.ascontiguousarray(m, dtype=float),
                            float(bounds.min_angle_deg), int(bounds.max_valence)))
    return X[:n + done], F[:nf + 2 * done], done


@jit
def _two_ring_sizes(faces, n):
    nbr, out, cnt = _rings(faces, n)
    mark = np.full(n, -1, np.int64)
    size = np.zeros(n, np.int64)
    for v in range(n):
        k = 0
        for s in range(cnt[v]):
            w = nbr[v, s]
            if mark[w] != v:
                mark[w] = v
                k += 1
            for t in range(cnt[w]):
                u = nbr[w, t]
                if mark[u] != v:
                    mark[u] = v
                    k += 1
        size[v] = k
    return size


def two_ring_sizes(faces, n):
    """Points in each node's two-ring, the node included (N,), of the closed mesh
    ``faces`` (M, 3) on ``n`` nodes: the one-ring and the one-rings of its nodes."""
    return _two_ring_sizes(np.ascontiguousarray(faces, dtype=np.int64), int(n))


@jit
def _shortest_edges(e, L, out):
    for k in range(e.shape[0]):
        for s in range(2):
            i = e[k, s]
            if L[k] < out[i]:
                out[i] = L[k]


def shortest_edges(e, L, n):
    r"""The length of the shortest edge at each of ``n`` nodes (inf at a node of no edge):
    :math:`\min_{j} \ell_{ij}` over the edges ``e`` (E, 2) of lengths ``L`` (E,)."""
    out = np.full(int(n), np.inf)
    _shortest_edges(np.ascontiguousarray(e, dtype=np.int64),
                    np.ascontiguousarray(L, dtype=float), out)
    return out
