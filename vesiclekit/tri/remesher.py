r"""Isotropic remeshing toward a sizing field, at fixed or changing node count.

:func:`adapt_mesh` follows Botsch and Kobbelt's isotropic remeshing with a sizing field
(:mod:`vesiclekit.tri.sizing`): split edges longer than :math:`\tfrac43 h`, collapse
edges shorter than :math:`\tfrac45 h`, flip edges toward valence 6, and relax the nodes
tangentially, each followed by a projection on the smooth surface when one is given
(:mod:`vesiclekit.tri.surfaces`).  Every operation is done only if its result keeps the
mesh a closed, consistently oriented 2-manifold and keeps the bounds
(:class:`~vesiclekit.tri.sizing.Bounds`): no angle below ``min_angle_deg`` that was not
already smaller, every valence in ``[min_valence, max_valence]``.  :func:`relax_nodes`
moves the nodes along the surface at fixed connectivity.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.errors import check_int
from vesiclekit.tri.measures import _edges, angles_deg, manifold_problems, mesh_statistics
from vesiclekit.tri.remesh_passes import (collapse_edges, collapse_faces, flip_edges,
                                           shortest_edges, split_edges, two_ring_sizes)
from vesiclekit.tri.sizing import Bounds
from vesiclekit.tri.surfaces import MeshSurface, Spheroid


#: Fewest points (the node included) of a node's two-ring: the quartic jet fit of the
#: geometry has 14 coefficients.
MIN_TWO_RING = 15


class _Work:
    """Mutable mesh for the remeshing passes: positions and faces as Python lists."""

    def __init__(self, x, faces, project, sizing, bounds):
        self.x = [np.array(p, dtype=float) for p in np.asarray(x)]
        self.faces = [list(map(int, f)) for f in np.asarray(faces)]
        self.project = project
        self.sizing = sizing
        self.bounds = bounds
        self.alive = [True] * len(self.faces)
        self.build()

    # -- connectivity ----------------------------------------------------
    def build(self):
        """The faces as an array, the targets; the half-edge map and the one-rings are
        made from these faces when first asked for (:attr:`he`, :attr:`nb`: the passes in
        numba need neither)."""
        faces = [f for f, a in zip(self.faces, self.alive) if a]
        self.faces = faces
        self.alive = [True] * len(faces)
        self._F = np.array(faces, dtype=np.int64).reshape(-1, 3)
        self._n = len(self.x)
        self._he = self._nb = None
        X = np.array(self.x)
        self.h = self.sizing(X)
        self.X = X
        self.F = self.E = None     # the face and edge arrays of the smoothing (smooth_pass)

    @property
    def he(self) -> dict:
        """Half-edge map (i, j) -> face of the faces of the last :meth:`build`, in face
        order (the passes visit them in this order)."""
        if self._he is None:
            F = self._F
            tail, head = F.ravel().tolist(), F[:, [1, 2, 0]].ravel().tolist()
            self._he = dict(zip(zip(tail, head), np.repeat(np.arange(len(F)), 3).tolist()))
        return self._he

    @property
    def nb(self) -> list:
        """The one-ring (a set) of every node of the last :meth:`build`: a closed mesh has
        every half-edge's twin, so the heads of the half-edges leaving a node are its
        neighbours."""
        if self._nb is None:
            F = self._F
            t, hd = F.ravel(), F[:, [1, 2, 0]].ravel()
            order = np.argsort(t, kind="stable")
            cut = np.searchsorted(t[order], np.arange(self._n + 1)).tolist()
            ring = hd[order].tolist()
            self._nb = [set(ring[cut[v]:cut[v + 1]]) for v in range(self._n)]
        return self._nb

    def _edge_table(self):
        """Each edge once (``a < b``, in half-edge order): its ends, length and target."""
        tail, head = self._F.ravel(), self._F[:, [1, 2, 0]].ravel()
        keep = tail < head
        a, b = tail[keep], head[keep]
        d = self.X[a] - self.X[b]
        L = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])
        return a, b, L, 0.5 * (self.h[a] + self.h[b])

    def length(self, a, b):
        d = self.x[a] - self.x[b]
        return math.sqrt(float(d @ d))

    # -- split ------------------------------------------------------------
    def split_pass(self) -> int:
        """Split edges longer than 4/3 of the target at their projected midpoint, longest
        (relative to the target) first (:func:`~vesiclekit.tri.remesh_passes.split_edges`)."""
        a, b, L, t = self._edge_table()
        sel = L > 4.0 / 3.0 * t
        cand = sorted(zip((-L[sel] / t[sel]).tolist(), a[sel].tolist(), b[sel].tolist()))
        if not cand:
            self.build()
            return 0
        ca = np.array([c[1] for c in cand], dtype=np.int64)
        cb = np.array([c[2] for c in cand], dtype=np.int64)
        X, F, done = split_edges(self.X, self._F, ca, cb, self._points(ca, cb), self.bounds)
        if done:
            self.x = list(X)
            self.faces = F.tolist()
            self.alive = [True] * len(self.faces)
        self.build()
        return done

    def _points(self, ca, cb):
        """The edge midpoints put on the surface: all at once on a surface whose
        projection of a point does not depend on the others projected with it, on the
        others one by one (as a Python loop over the edges asks)."""
        mid = 0.5 * (self.X[ca] + self.X[cb])
        if isinstance(self.project, _SurfaceProjector):
            return self.project(mid)
        return np.array([self.project(p[None])[0] for p in mid]).reshape(-1, 3)

    # -- collapse -----------------------------------------------------------
    def collapse_pass(self, repair: bool = False) -> int:
        """Collapse edges shorter than 4/5 of the target into their projected midpoint;
        ``repair``: collapse each node of valence below ``min_valence`` (a split's new
        node that no flip raised) into a neighbour, at that neighbour's position.

        The candidates are taken shortest first
        (:func:`~vesiclekit.tri.remesh_passes.collapse_edges`); the points they collapse
        into and the surface normals at the centroids of the faces each would leave are
        found for all of them at once (a collapse changes nothing around a later
        candidate it does not make it skip)."""
        cand = []
        if repair:
            sparse = self.sparse_nodes() if repair == "two-ring" else set()
            for v in range(len(self.x)):
                if len(self.nb[v]) < self.bounds.min_valence or v in sparse:
                    cand += [(self.length(v, w), w, v) for w in self.nb[v]]
        else:
            ea, eb, L, t = self._edge_table()
            sel = L < 0.8 * t
            cand = list(zip((L[sel] / t[sel]).tolist(), ea[sel].tolist(), eb[sel].tolist()))
        cand.sort()
        if not cand:
            self.build()
            return 0
        ca = np.array([c[1] for c in cand], dtype=np.int64)
        cb = np.array([c[2] for c in cand], dtype=np.int64)
        X = self.X
        at_once = isinstance(self.project, _SurfaceProjector)   # see _points
        m = X[ca].copy() if repair else self._points(ca, cb)
        F = self._F.copy()      # the faces of the last build
        centroids, ptr = collapse_faces(F, X, ca, cb, m)
        if at_once:
            ref = self.project_normals(centroids)
        else:
            ref = np.zeros((len(centroids), 3))
            for i in range(len(ca)):
                if ptr[i + 1] > ptr[i]:
                    ref[ptr[i]:ptr[i + 1]] = self.project_normals(centroids[ptr[i]:ptr[i + 1]])
        x = X.copy()
        done, alive, removed = collapse_edges(F, x, self.h, ca, cb, m, ref, ptr,
                                              not repair, self.bounds)
        if done:   # the removed nodes out, the others renumbered in order
            keep = ~removed
            index = np.cumsum(keep) - 1
            self.x = list(x[keep])
            self.faces = index[F[alive]].tolist()
            self.alive = [True] * len(self.faces)
        self.build()
        return done

    def sparse_nodes(self) -> set:
        """Nodes whose two-ring has fewer than ``MIN_TWO_RING`` points (the quartic jet
        fit of the geometry needs 14): clusters of valence-5 nodes
        (:func:`~vesiclekit.tri.remesh_passes.two_ring_sizes` of the last build)."""
        return set(np.flatnonzero(two_ring_sizes(self._F, self._n) < MIN_TWO_RING).tolist())

    def project_normals(self, points):
        """The surface normals near ``points`` (M, 3)."""
        fn = getattr(self.project, "normals", None)
        if fn is not None:
            return fn(np.asarray(points, dtype=float))
        return np.array([self.project_normal(p) for p in points])

    def project_normal(self, p):
        q = np.asarray(p, dtype=float)[None]
        fn = getattr(self.project, "normals", None)
        if fn is not None:
            return fn(q)[0]
        # no smooth surface: the mesh's own normal near p (nearest vertex)
        k = int(np.argmin(np.linalg.norm(self.X - q, axis=1)))
        return self._vertex_normal(k)

    def _vertex_normal(self, k):
        n = np.zeros(3)
        for v in self.nb[k]:
            f = self.he.get((k, v))
            if f is not None:
                p = [self.x[i] for i in self.faces[f]]
                n += np.cross(p[1] - p[0], p[2] - p[0])
        return n / np.linalg.norm(n)

    # -- flip ---------------------------------------------------------------
    def flip_pass(self) -> int:
        """Flip edges toward valence 6 (:func:`vesiclekit.tri.remesh_passes.flip_edges`)."""
        F = self._F.copy()      # the faces of the last build
        done = flip_edges(self.X, F, self.bounds)
        self.faces = F.tolist()
        self.alive = [True] * len(self.faces)
        self.build()
        return done

    # -- tangential relaxation --------------------------------------------
    def smooth_pass(self, step: float = 0.3) -> float:
        X = np.array(self.x)
        if self.F is None:      # the connectivity is that of the last build
            self.F = self._F
            self.E = _edge_list(self.F, len(X))
        new = relaxed_positions(X, self.F, self.h, step, self.bounds,
                                normals=getattr(self.project, "normals", None),
                                centroid=CENTROID_WEIGHT, edges=self.E)
        if self.project is not None:
            new = self.project(new)
        moved = float(np.max(np.linalg.norm(new - X, axis=1)))
        self.x = [p for p in new]
        self.X = new
        self.h = self.sizing(new)      # the connectivity is unchanged
        return moved


def _edge_list(F, n):
    """The edges of faces ``F`` of ``n`` nodes, each once as ``(a, b)``, ``a < b``, in
    lexicographic order (:func:`vesiclekit.tri.measures._edges`, by integer keys)."""
    e = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), 1)
    key = np.unique(e[:, 0] * n + e[:, 1])
    return np.stack([key // n, key % n], axis=1)


def _vertex_normals(X, F):
    fn = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    n = np.zeros_like(X)
    for k in range(3):
        np.add.at(n, F[:, k], fn)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


#: Share of the one-ring centroid in the remesher's tangential relaxation (the rest: the
#: springs).  It makes the layout smoother, and with it the bending force in the film
#: (``benchmarks/tri_adapt.py --only bending``).
CENTROID_WEIGHT = 0.3


def _node_sums(e, values, n):
    """Sum over each node's edges of ``values`` (E, 3), + at the first node, - at the
    second (in edge order, as ``np.add.at`` would)."""
    out = np.empty((n, 3))
    for k in range(3):
        out[:, k] = np.bincount(e[:, 0], values[:, k], n) - np.bincount(e[:, 1], values[:, k], n)
    return out


def relaxed_positions(X, F, h, step, bounds: Bounds, normals=None, normal_of=None,
                      centroid: float = 0.0, edges=None):
    r"""One sweep of tangential relaxation toward the target lengths ``h`` (per node).

    Each edge acts as a spring of rest length :math:`h_{ij} = (h_i + h_j)/2`: node
    :math:`i` moves by ``step`` times the tangential part of
    :math:`\frac{1}{n_i}\sum_j (1 - h_{ij}/\ell_{ij})\,(\mathbf x_j - \mathbf x_i)`
    (a longer edge pulls, a shorter one pushes).  A node whose move would make an angle
    of its triangles smaller than the bound (and smaller than it is) stays.
    """
    e = _edges(F) if edges is None else edges
    d = X[e[:, 1]] - X[e[:, 0]]
    L = np.linalg.norm(d, axis=1)
    he = 0.5 * (h[e[:, 0]] + h[e[:, 1]])
    f = (1.0 - he / L)[:, None] * d
    disp = _node_sums(e, f, len(X))
    cnt = np.bincount(e.ravel(), minlength=len(X))[:, None]
    disp /= cnt
    if centroid:
        # plus a pull to the one-ring centroid: rounder triangles, a smoother layout
        c = np.empty_like(X)
        for k in range(3):
            c[:, k] = np.bincount(e[:, 0], X[e[:, 1], k], len(X)) \
                + np.bincount(e[:, 1], X[e[:, 0], k], len(X))
        disp = (1 - centroid) * disp + centroid * (c / cnt - X)
    n = normals(X) if normals is not None else (normal_of if normal_of is not None
                                                 else _vertex_normals(X, F))
    disp -= np.einsum("ij,ij->i", disp, n)[:, None] * n
    # never more than a fifth of the shortest edge at the node
    lmin = shortest_edges(e, L, len(X))
    disp *= step
    size = np.linalg.norm(disp, axis=1)
    scale = np.minimum(1.0, 0.2 * lmin / np.maximum(size, 1e-300))
    disp *= scale[:, None]
    new = X + disp
    # keep the angle bound: undo the moves of nodes whose faces get worse than allowed
    a_old = angles_deg(X, F).min(axis=1)
    for _ in range(5):
        a_new = angles_deg(new, F).min(axis=1)
        bad = a_new < np.minimum(bounds.min_angle_deg, a_old) - 1e-9
        fnew = np.cross(new[F[:, 1]] - new[F[:, 0]], new[F[:, 2]] - new[F[:, 0]])
        fold = np.einsum("ij,ij->i", fnew, np.cross(X[F[:, 1]] - X[F[:, 0]],
                                                    X[F[:, 2]] - X[F[:, 0]])) <= 0
        bad |= fold
        if not bad.any():
            break
        nodes = np.unique(F[bad].ravel())
        new[nodes] = X[nodes]
    return new


def adapt_mesh(x, faces, sizing, project=None, bounds: Bounds | None = None,
               iterations: int = 12, smooth_sweeps: int = 3, check_every: bool = False):
    r"""Remesh ``(x, faces)`` toward the target edge length ``sizing(points)``.

    Parameters
    ----------
    x, faces : arrays (N, 3), (M, 3)
        A closed, outward-oriented mesh.
    sizing : callable ``points (N, 3) -> (N,)``
        Target edge length at the nodes (e.g. :class:`FilmSizing`).
    project : callable ``points -> points`` or None
        Closest points on the smooth surface (e.g. :meth:`Spheroid.project`; an object
        with ``project`` and ``normals`` methods also gives the normals).  None keeps new
        nodes at the edge midpoints.
    bounds : Bounds
    iterations : int
        Rounds of split, collapse, flip and relaxation.
    check_every : bool
        Check the manifold after every pass (for tests; raises ``AssertionError``).

    Returns
    -------
    x, faces : the new mesh; ``info`` dict with the operation counts.
    """
    bounds = bounds or Bounds()
    iterations = check_int("iterations", iterations, ge=0, le=100)
    proj = project
    if isinstance(project, MeshSurface):
        proj = _SurfaceProjector(project)
    elif project is not None and hasattr(project, "project"):
        proj = _Projector(project)
    elif project is None:
        proj = _Identity()
    w = _Work(x, faces, proj, sizing, bounds)
    info = {"split": 0, "collapse": 0, "flip": 0}

    def check(label):
        if check_every:
            X, F = np.array(w.x), np.array(w.faces)
            bad = manifold_problems(X, F)
            st = mesh_statistics(X, F)
            low = bounds.min_valence if label in ("repair", "smooth") else 4
            if label == "smooth" and min(len(n) for n in w.nb) < bounds.min_valence:
                low = 4
            if bad or st["min_valence"] < low or \
                    st["max_valence"] > bounds.max_valence:
                raise AssertionError(f"after {label}: {bad} {st}")
    for it in range(iterations):
        s = w.split_pass()
        check("split")
        c = w.collapse_pass()
        check("collapse")
        f = w.flip_pass()
        check("flip")
        for _ in range(smooth_sweeps):
            w.smooth_pass()
        check("smooth")
        info["split"] += s
        info["collapse"] += c
        info["flip"] += f
        if s == 0 and c == 0 and f == 0 and it > 2:
            break
    # nodes of too low a valence left by splits (a split's new node has valence 4)
    for _ in range(5):
        if min(len(n) for n in w.nb) >= bounds.min_valence:
            break
        w.collapse_pass(repair=True)
        w.flip_pass()
    # and nodes of too small a two-ring (adjacent valence-5 nodes)
    for _ in range(5):
        if not w.sparse_nodes():
            break
        w.collapse_pass(repair="two-ring")
        w.flip_pass()
    check("repair")
    # a last relaxation at fixed connectivity
    for _ in range(2 * smooth_sweeps):
        w.smooth_pass()
    check("smooth")
    return np.array(w.x), np.array(w.faces, dtype=np.int64), info


class _Projector:
    def __init__(self, surface):
        self.surface = surface
        self.normals = lambda p: surface.normals(surface.project(p))

    def __call__(self, p):
        return self.surface.project(p)


class _Identity:
    def __call__(self, p):
        return np.asarray(p, dtype=float)


def graded_mesh(surface: Spheroid, sizing, level: int, bounds: Bounds | None = None,
                iterations: int = 12):
    """A mesh of ``surface`` graded by ``sizing``, from the icosphere of ``level``.

    Returns ``TriMesh``.
    """
    from vesiclekit.tri.mesh import TriMesh, icosphere
    s = icosphere(level)
    x0 = surface.project(s.vertices * np.array([surface.b, surface.b, surface.a])
                         @ surface.rotation.T + surface.center)
    x, f, _ = adapt_mesh(x0, s.faces, sizing, surface, bounds, iterations)
    return TriMesh(x, f)


def relax_nodes(x, faces, sizing, geom_normals, H, bounds: Bounds | None = None,
                sweeps: int = 3, step: float = 0.3):
    r"""Move the nodes of a mesh at fixed connectivity toward ``sizing``, along the surface.

    The tangential move :math:`\mathbf d` of a node leaves the tangent plane's distance
    to the surface, :math:`\tfrac12\kappa_d|\mathbf d|^2`; it is put back by the mean
    curvature :math:`H` (exact on a sphere; the error is
    :math:`\tfrac12|\kappa_d - H||\mathbf d|^2`, second order in a move that is a
    fraction of an edge).
    """
    bounds = bounds or Bounds()
    X = np.asarray(x, dtype=float).copy()
    F = np.asarray(faces)
    h = sizing(X)
    # the target only sets the wanted ratios: scale it to the mesh's own node count
    e = _edges(F)
    L = np.linalg.norm(X[e[:, 1]] - X[e[:, 0]], axis=1)
    he = 0.5 * (h[e[:, 0]] + h[e[:, 1]])
    h = h * float(np.exp(np.mean(np.log(L / he))))
    new = X
    for _ in range(sweeps):
        new = relaxed_positions(new, F, h, step, bounds, normal_of=geom_normals)
    d = new - X
    d -= np.einsum("ij,ij->i", d, geom_normals)[:, None] * geom_normals
    new = X + d - 0.5 * (H * np.einsum("ij,ij->i", d, d))[:, None] * geom_normals
    return new


class _SurfaceProjector:
    """``project`` and ``normals`` of a :class:`MeshSurface` for :func:`adapt_mesh`."""

    def __init__(self, surface):
        self.surface = surface
        self.normals = surface.normals

    def __call__(self, p):
        return self.surface.project(p)
