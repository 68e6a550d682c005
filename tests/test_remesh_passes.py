"""The remesher's numba passes (vesiclekit.tri.remesh_passes) against the plain Python
loops they replace, operation for operation: the same faces in the same order."""
import math

import numpy as np
import pytest

from vesiclekit.tri import remesh_passes, remesher, sizing, surfaces
from vesiclekit.tri.geometry import surface_geometry
from vesiclekit.tri.mesh import TriMesh, icosphere


def _face_normal(p):
    ax, ay, az = float(p[1][0] - p[0][0]), float(p[1][1] - p[0][1]), float(p[1][2] - p[0][2])
    bx, by, bz = float(p[2][0] - p[0][0]), float(p[2][1] - p[0][1]), float(p[2][2] - p[0][2])
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


def _tri_min_angle(p0, p1, p2):
    """Smallest angle (deg) of a triangle, by the law of cosines on plain floats."""
    ax, ay, az = float(p0[0]), float(p0[1]), float(p0[2])
    bx, by, bz = float(p1[0]), float(p1[1]), float(p1[2])
    cx, cy, cz = float(p2[0]), float(p2[1]), float(p2[2])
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


def _ok(w, new_tris, old_tris, pos):
    """New triangles keep the angle bound (or the old worst angle) and do not fold
    against the old ones."""
    old_p = [[pos(v) for v in t] for t in old_tris]
    bound = min(w.bounds.min_angle_deg, min(_tri_min_angle(*p) for p in old_p))
    sx = sy = sz = 0.0
    for p in old_p:
        nx, ny, nz = _face_normal(p)
        sx, sy, sz = sx + nx, sy + ny, sz + nz
    ss = sx * sx + sy * sy + sz * sz
    for t in new_tris:
        p = [pos(v) for v in t]
        if _tri_min_angle(*p) < bound - 1e-9:
            return False
        nx, ny, nz = _face_normal(p)
        if nx * sx + ny * sy + nz * sz <= 0.3 * math.sqrt((nx * nx + ny * ny + nz * nz) * ss):
            return False
    return True


def _opposite(w, k, a, b):
    f = w.faces[k]
    return f[0] + f[1] + f[2] - a - b


def _python_flip_pass(w):
    """The remesher's edge-flip pass as a Python loop over the half-edge dict (the
    reference of :func:`remesh_passes.flip_edges`)."""
    done = 0
    bnd = w.bounds
    locked = set()
    for (a, b), k1 in list(w.he.items()):
        if a > b or k1 in locked:
            continue
        k2 = w.he[(b, a)]
        if k2 in locked:
            continue
        c, d = _opposite(w, k1, a, b), _opposite(w, k2, b, a)
        if c == d or d in w.nb[c]:
            continue
        va, vb, vc, vd = (len(w.nb[v]) for v in (a, b, c, d))
        if va - 1 < bnd.min_valence or vb - 1 < bnd.min_valence or \
                vc + 1 > bnd.max_valence or vd + 1 > bnd.max_valence:
            continue
        before = (va - 6) ** 2 + (vb - 6) ** 2 + (vc - 6) ** 2 + (vd - 6) ** 2
        after = (va - 7) ** 2 + (vb - 7) ** 2 + (vc - 5) ** 2 + (vd - 5) ** 2
        if after > before:
            continue
        old = [(a, b, c), (b, a, d)]
        new = [(a, d, c), (d, b, c)]
        pos = lambda v: w.x[v]
        old_min = min(_tri_min_angle(*[pos(v) for v in t]) for t in old)
        new_min = min(_tri_min_angle(*[pos(v) for v in t]) for t in new)
        better = after < before and new_min >= min(bnd.min_angle_deg, old_min)
        better = better or (after == before and new_min > old_min + 1.0)
        if not better or not _ok(w, new, old, pos):
            continue
        w.faces[k1] = [a, d, c]
        w.faces[k2] = [d, b, c]
        w.nb[a].discard(b)
        w.nb[b].discard(a)
        w.nb[c].add(d)
        w.nb[d].add(c)
        del w.he[(a, b)], w.he[(b, a)]
        w.he.update({(a, d): k1, (d, c): k1, (c, a): k1,
                     (d, b): k2, (b, c): k2, (c, d): k2})
        locked.update((k1, k2))
        done += 1
    return done


def _cross(u, v):
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                     u[0] * v[1] - u[1] * v[0]])


def _python_collapse_ok(w, new, old, m, a):
    pos_old = lambda v: w.x[v]
    pos_new = lambda v: m if v == a else w.x[v]
    old_min = min(_tri_min_angle(*[pos_old(v) for v in t]) for t in old)
    bound = min(w.bounds.min_angle_deg, old_min)
    tris = [[pos_new(v) for v in t] for t in new]
    if any(_tri_min_angle(*p) < bound - 1e-9 for p in tris):
        return False
    refs = w.project_normals([(p[0] + p[1] + p[2]) / 3.0 for p in tris])
    for p, r in zip(tris, refs):
        nrm = _cross(p[1] - p[0], p[2] - p[0])
        if nrm @ r <= 0.5 * math.sqrt(float(nrm @ nrm)):
            return False
    return True


def _python_collapse_pass(w, repair=False):
    """The remesher's collapse pass as a Python loop (the reference of
    :func:`remesh_passes.collapse_edges`); returns the collapses and leaves ``w``
    compacted and built again."""
    cand = []
    if repair:
        sparse = w.sparse_nodes() if repair == "two-ring" else set()
        for v in range(len(w.x)):
            if len(w.nb[v]) < w.bounds.min_valence or v in sparse:
                cand += [(w.length(v, u), u, v) for u in w.nb[v]]
    else:
        ea, eb, L, t = w._edge_table()
        sel = L < 0.8 * t
        cand = list(zip((L[sel] / t[sel]).tolist(), ea[sel].tolist(), eb[sel].tolist()))
    cand.sort()
    vf = [[] for _ in w.x]
    for k, f in enumerate(w.faces):
        for v in f:
            vf[v].append(k)
    touched, removed, done, bnd = set(), set(), 0, w.bounds
    for _, a, b in cand:
        if a in touched or b in touched or a in removed or b in removed:
            continue
        k1, k2 = w.he.get((a, b)), w.he.get((b, a))
        if k1 is None or k2 is None:
            continue
        c, d = _opposite(w, k1, a, b), _opposite(w, k2, b, a)
        if w.nb[a] & w.nb[b] != {c, d} or len(w.x) - len(removed) <= 6:
            continue
        if len(w.nb[c]) - 1 < bnd.min_valence or len(w.nb[d]) - 1 < bnd.min_valence:
            continue
        if len(w.nb[a]) + len(w.nb[b]) - 4 > bnd.max_valence:
            continue
        ring = (w.nb[a] | w.nb[b]) - {a, b}
        if any(v in touched for v in ring):
            continue
        m = w.x[a] if repair else w.project((0.5 * (w.x[a] + w.x[b]))[None])[0]
        h_ab = 0.5 * (w.h[a] + w.h[b])
        if not repair:
            rv = list(ring)
            if (np.linalg.norm(m - w.X[rv], axis=1) > 2.0 / 3.0 * (w.h[rv] + h_ab)).any():
                continue
        old = [tuple(w.faces[k]) for k in set(vf[a]) | set(vf[b])]
        new = [tuple(a if v == b else v for v in t) for t in old if not (a in t and b in t)]
        if not _python_collapse_ok(w, new, old, m, a):
            continue
        for k in set(vf[b]):
            f = w.faces[k]
            if a in f:
                w.alive[k] = False
            else:
                w.faces[k] = [a if v == b else v for v in f]
        w.x[a] = m
        removed.add(b)
        touched.update(ring | {a})
        done += 1
    if done:
        keep = [i for i in range(len(w.x)) if i not in removed]
        new_index = {old: new for new, old in enumerate(keep)}
        w.x = [w.x[i] for i in keep]
        w.faces = [[new_index[v] for v in f] for f, al in zip(w.faces, w.alive) if al]
        w.alive = [True] * len(w.faces)
    w.build()
    return done


def _copy(w):
    return remesher._Work(np.array(w.x), np.array(w.faces), w.project, w.sizing, w.bounds)


def _works(surface):
    """Work meshes of a sphere refined toward a film at its bottom, after a split pass:
    many edges to collapse.  ``surface``: "spheroid" or "mesh" (the smooth surface
    through the nodes that a run remeshes on)."""
    sph = surfaces.Spheroid(1.0, 1.0)
    fine = sizing.FilmSizing(0.02, None, max_edge=0.3, grading=0.25)
    s = icosphere(2)
    x, f, _ = remesher.adapt_mesh(s.vertices, s.faces, fine, sph, iterations=3)
    coarse = lambda p: np.full(len(p), 0.3)   # noqa: E731 (coarser: edges to collapse)
    if surface == "spheroid":
        proj = remesher._Projector(sph)
    else:
        mesh = TriMesh(x, f)
        proj = remesher._SurfaceProjector(surfaces.MeshSurface(
            x, surface_geometry(mesh, "jet-cotan").normals, (mesh.vv_ptr, mesh.vv_idx)))
    return remesher._Work(x, f, proj, coarse, sizing.Bounds())


@pytest.mark.parametrize("surface", ["spheroid", "mesh"])
def test_collapse_kernel_is_the_python_collapse_pass(surface):
    w = _works(surface)
    w2 = _copy(w)
    done = w.collapse_pass()
    ref = _python_collapse_pass(w2)
    assert done == ref and done > 10
    assert np.array_equal(np.array(w.faces), np.array(w2.faces))
    assert np.array_equal(np.array(w.x), np.array(w2.x))
    # and the repair of low valences, after splits that leave valence-4 nodes
    w.split_pass()
    w2 = _copy(w)
    assert w.collapse_pass(repair=True) == _python_collapse_pass(w2, repair=True)
    assert np.array_equal(np.array(w.faces), np.array(w2.faces))


def _python_split_pass(w):
    """The remesher's split pass as a Python loop (the reference of
    :func:`remesh_passes.split_edges`)."""
    a, b, L, t = w._edge_table()
    sel = L > 4.0 / 3.0 * t
    cand = sorted(zip((-L[sel] / t[sel]).tolist(), a[sel].tolist(), b[sel].tolist()))
    locked, done = set(), 0
    for _, a, b in cand:
        k1, k2 = w.he[(a, b)], w.he[(b, a)]
        if k1 in locked or k2 in locked:
            continue
        c, d = _opposite(w, k1, a, b), _opposite(w, k2, b, a)
        if len(w.nb[c]) + 1 > w.bounds.max_valence or len(w.nb[d]) + 1 > w.bounds.max_valence:
            continue
        m = w.project((0.5 * (w.x[a] + w.x[b]))[None])[0]
        pos = lambda v, m=m: m if v == -1 else w.x[v]
        new = [(a, -1, c), (-1, b, c), (b, -1, d), (-1, a, d)]
        if not _ok(w, new, [(a, b, c), (b, a, d)], pos):
            continue
        mi = len(w.x)
        w.x.append(m)
        w.nb.append({a, b, c, d})
        w.nb[a].discard(b)
        w.nb[b].discard(a)
        for v in (a, b, c, d):
            w.nb[v].add(mi)
        w.faces[k1] = [a, mi, c]
        w.faces[k2] = [b, mi, d]
        w.faces += [[mi, b, c], [mi, a, d]]
        w.alive += [True, True]
        locked.update((k1, k2, len(w.faces) - 1, len(w.faces) - 2))
        done += 1
    w.build()
    return done


@pytest.mark.parametrize("surface", ["spheroid", "mesh"])
def test_split_kernel_is_the_python_split_pass(surface):
    w = _works(surface)
    w.sizing = lambda p: np.full(len(p), 0.03)   # finer: edges to split
    w.build()
    w2 = _copy(w)
    done = w.split_pass()
    assert done == _python_split_pass(w2) and done > 50
    assert np.array_equal(np.array(w.faces), np.array(w2.faces))
    assert np.array_equal(np.array(w.x), np.array(w2.x))


def _meshes_to_flip():
    """Work meshes with valences off 6: a sphere after one split and collapse pass toward
    a film at its bottom, and a jittered one."""
    sph = surfaces.Spheroid(1.0, 1.0)
    siz = sizing.FilmSizing(0.02, None, max_edge=0.3, grading=0.25)
    s = icosphere(2)
    out = []
    for jitter in (0.0, 0.02):
        x = s.vertices + jitter * np.random.default_rng(3).standard_normal(s.vertices.shape)
        w = remesher._Work(sph.project(x), s.faces, remesher._Projector(sph), siz,
                           sizing.Bounds())
        w.split_pass()
        w.split_pass()
        w.collapse_pass()
        out.append(w)
    return out


@pytest.mark.parametrize("case", [0, 1])
def test_flip_kernel_is_the_python_flip_pass(case):
    w = _meshes_to_flip()[case]
    F = np.array(w.faces, dtype=np.int64)
    done = remesh_passes.flip_edges(w.X, F, w.bounds)
    ref = _python_flip_pass(w)
    assert done == ref and done > 20
    assert np.array_equal(F, np.array(w.faces))


def test_triangle_angle_kernel_is_the_remesher_s():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((60, 3))
    for i, j, k in rng.integers(0, 60, (200, 3)):
        ref = _tri_min_angle(x[i], x[j], x[k])
        assert remesh_passes.tri_min_angle(x, i, j, k) == ref
    # the equilateral triangle: 60 degrees
    eq = np.array([[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0]])
    assert remesh_passes.tri_min_angle(eq, 0, 1, 2) == pytest.approx(60.0, abs=1e-9)


def test_two_ring_sizes_and_edge_list_are_the_python_ones():
    from vesiclekit.tri.measures import _edges
    w = _meshes_to_flip()[1]
    ref = []
    for v in range(len(w.x)):
        two = set(w.nb[v])
        for u in w.nb[v]:
            two |= w.nb[u]
        ref.append(len(two))
    sizes = remesh_passes.two_ring_sizes(w._F, len(w.x))
    assert sizes.tolist() == ref
    assert len(set(ref)) > 3
    F = np.array(w.faces)
    assert np.array_equal(remesher._edge_list(F, len(w.x)), _edges(F))


def test_shortest_edges_is_the_minimum_over_each_node_s_edges():
    rng = np.random.default_rng(5)
    e = rng.integers(0, 40, (300, 2))
    L = rng.random(300)
    ref = np.full(45, np.inf)
    np.minimum.at(ref, e[:, 0], L)
    np.minimum.at(ref, e[:, 1], L)
    out = remesh_passes.shortest_edges(e, L, 45)
    assert np.array_equal(out, ref) and np.isinf(out[40:]).all()
