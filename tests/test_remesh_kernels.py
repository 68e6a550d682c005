"""The remesher's numba passes (vesiclekit.tri.remesh_kernels) against the plain Python
loops they replace, operation for operation: the same faces in the same order."""
import math

import numpy as np
import pytest

from vesiclekit.tri import remesh_kernels, remesher, sizing, surfaces
from vesiclekit.tri.mesh import icosphere


def _python_flip_pass(w):
    """The remesher's edge-flip pass as a Python loop over the half-edge dict (the
    reference of :func:`remesh_kernels.flip_edges`)."""
    done = 0
    bnd = w.bounds
    locked = set()
    for (a, b), k1 in list(w.he.items()):
        if a > b or k1 in locked:
            continue
        k2 = w.he[(b, a)]
        if k2 in locked:
            continue
        c, d = w.opposite(k1, a, b), w.opposite(k2, b, a)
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
        old_min = min(w._tri_min_angle(*[pos(v) for v in t]) for t in old)
        new_min = min(w._tri_min_angle(*[pos(v) for v in t]) for t in new)
        better = after < before and new_min >= min(bnd.min_angle_deg, old_min)
        better = better or (after == before and new_min > old_min + 1.0)
        if not better or not w._ok(new, old, pos):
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
    done = remesh_kernels.flip_edges(w.X, F, w.bounds)
    ref = _python_flip_pass(w)
    assert done == ref and done > 20
    assert np.array_equal(F, np.array(w.faces))


def test_triangle_angle_kernel_is_the_remesher_s():
    rng = np.random.default_rng(1)
    x = rng.standard_normal((60, 3))
    for i, j, k in rng.integers(0, 60, (200, 3)):
        ref = remesher._Work._tri_min_angle(x[i], x[j], x[k])
        assert remesh_kernels.tri_min_angle(x, i, j, k) == ref
    # the equilateral triangle: 60 degrees
    eq = np.array([[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0]])
    assert remesh_kernels.tri_min_angle(eq, 0, 1, 2) == pytest.approx(60.0, abs=1e-9)
