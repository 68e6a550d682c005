r"""Graded surface meshes for the 3D model: a target edge length and the operations that reach it.

Under a vesicle resting on a charged wall the membrane comes within a few Debye lengths
of the glass over a patch much smaller than the vesicle; the paper's uniform icosphere
puts one or two nodes there.  This module builds meshes whose edges shrink in that
film and stay coarse elsewhere, and keeps them so while the membrane moves.

**The target edge length** (:class:`FilmSizing`) follows the axisymmetric clustering
(:meth:`vesiclekit.axi.model.AxiModel.cluster_parameters`).  For a gap :math:`g` and a
Derjaguin decay :math:`1/\kappa_{ie}` the electrostatic layer is
:math:`w_e = \sqrt{2(g + 6/\kappa_{ie})}` wide and the lubrication film
:math:`w_l = \sqrt{2g}`; the film wants :math:`h_f = \min(w_e/12,\ w_l/8)`, clipped to
``[min_edge, max_edge]``.  A node at height :math:`\Delta = z - z_{min}` above the lowest
point of the membrane is at the lateral distance :math:`r = \sqrt{2\Delta}` on a unit
sphere (larger on a flattened bottom, where the whole flat part counts as film); the
target is

.. math:: h(\mathbf x) = \min\big(h_{max},\ h_f + \gamma\,\max(0,\ r - w)\big),
          \qquad w = \max(w_e, w_l),

a film of width :math:`w` at :math:`h_f`, then a linear growth of slope :math:`\gamma`
(``grading``): neighbouring edges differ by a factor of about :math:`1 + \gamma`.

**The operations** (:func:`adapt_mesh`, after Botsch and Kobbelt's isotropic remeshing,
with a sizing field): split edges longer than :math:`\tfrac43 h`, collapse edges shorter
than :math:`\tfrac45 h`, flip edges toward valence 6, and relax the nodes tangentially,
each followed by a projection on the smooth surface when one is given.  Every operation
is done only if its result keeps the mesh a closed, consistently oriented 2-manifold and
keeps the bounds (:class:`Bounds`): no angle below ``min_angle_deg`` that was not already
smaller, every valence in ``[min_valence, max_valence]``.

**During a run** the membrane is remeshed between steps toward the film of its current
shape (:func:`remesh_film`): the target :class:`ShapeSizing` treats each node as the
lowest point of a local paraboloid of gap :math:`z` and curvature :math:`C`, the smooth
surface is the one through the nodes (:class:`MeshSurface`), and the node count changes.
The model continues on the new mesh (:meth:`vesiclekit.tri.model.TriModel.adopt_mesh`).
With ``remesh = False`` the connectivity stays and :func:`relax_nodes` only moves the
nodes along the surface (:func:`follow_film`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vesiclekit.errors import ParameterError, check_int, check_number

__all__ = ["Bounds", "FilmSizing", "Spheroid", "adapt_mesh", "relax_nodes", "graded_mesh",
           "manifold_problems", "mesh_statistics", "angles_deg", "curved_area_volume",
           "edge_length_ratio"]


# ============================================================================ bounds, sizing
@dataclass(frozen=True)
class Bounds:
    """Quality bounds every remeshing operation keeps.

    Attributes
    ----------
    min_angle_deg : float
        No operation makes a triangle with a smaller angle (an angle that was already
        smaller is not made worse).
    min_valence, max_valence : int
        Number of edges at a node after every operation, except the new node of a split
        (valence 4), which the flips raise and a last pass collapses if they do not:
        the quartic jet fits need valence 5 (a valence-4 node has a 2-ring of 13 points
        for 14 coefficients).
    """
    min_angle_deg: float = 25.0
    min_valence: int = 5
    max_valence: int = 8

    def __post_init__(self):
        check_number("min_angle_deg", self.min_angle_deg, ge=0, le=50)
        check_int("min_valence", self.min_valence, ge=3, le=6)
        check_int("max_valence", self.max_valence, ge=6, le=12)


class FilmSizing:
    r"""Target edge length :math:`h(\mathbf x)` for a membrane near the wall (module text).

    Parameters
    ----------
    gap : float >= 0
        Gap :math:`g` the film is built for (R0).
    kappa_ie : float or None
        Derjaguin inverse decay length (units 1/R0); None: no electrostatic layer.
    max_edge : float > 0
        Edge length away from the film (R0).
    min_edge : float > 0
        Smallest target edge (R0).
    grading : float > 0
        Growth of the target per unit lateral distance outside the film.
    film_radius : float or None
        Lateral extent of the fine film at least this (R0): a vesicle flattened on the
        wall has a film far wider than the sphere's :math:`\sqrt{2g}`.
    """

    def __init__(self, gap: float, kappa_ie: float | None, max_edge: float,
                 min_edge: float = 2e-3, grading: float = 0.25,
                 film_radius: float | None = None):
        self.gap = check_number("gap", gap, ge=0, le=1e3)
        self.kappa_ie = None if kappa_ie is None else check_number("kappa_ie", kappa_ie,
                                                                     gt=0)
        self.max_edge = check_number("max_edge", max_edge, gt=0, le=2)
        self.min_edge = check_number("min_edge", min_edge, gt=0, le=self.max_edge)
        self.grading = check_number("grading", grading, gt=0, le=10)
        g = self.gap
        w_l = math.sqrt(2.0 * g)
        h = w_l / 8.0
        w = w_l
        if self.kappa_ie is not None:
            w_e = math.sqrt(2.0 * (g + 6.0 / self.kappa_ie))
            h = min(h, w_e / 12.0) if g > 0 else w_e / 12.0
            w = max(w, w_e)
        if film_radius is not None:
            w = max(w, check_number("film_radius", film_radius, gt=0, le=2))
        self.film_edge = float(np.clip(h, self.min_edge, self.max_edge))
        self.film_width = w

    def __call__(self, points) -> np.ndarray:
        """Target edge length at ``points`` (N, 3): uses their lowest height as the film."""
        z = np.asarray(points, dtype=float)[:, 2]
        r = np.sqrt(2.0 * np.maximum(z - z.min(), 0.0))
        h = self.film_edge + self.grading * np.maximum(r - self.film_width, 0.0)
        return np.minimum(h, self.max_edge)

    def nodes_estimate(self, area: float = 4.0 * math.pi) -> float:
        """Rough node count of a mesh that follows this target on a unit sphere."""
        r = np.linspace(0.0, 2.0, 4001)
        h = np.minimum(self.film_edge + self.grading * np.maximum(r - self.film_width, 0),
                       self.max_edge)
        # a node per equilateral pair of triangles: area sqrt(3)/2 h^2
        dr = r[1] - r[0]
        ring = 2 * math.pi * r * dr / (math.sqrt(3) / 2 * h * h)
        inside = 2 * math.pi * r * dr
        covered = np.cumsum(inside)
        keep = covered <= area
        return float(ring[keep].sum())


# ============================================================================ smooth surface
class Spheroid:
    r"""A spheroid, its closest-point projection and its outward normals.

    Semi-axis ``a`` along the body axis, ``b`` across it; the body axis is the z axis
    turned by ``rotation`` (3 x 3, body -> world), centre ``center``.
    """

    def __init__(self, a: float, b: float, center=(0.0, 0.0, 0.0), rotation=None):
        self.a = check_number("a", a, gt=0)
        self.b = check_number("b", b, gt=0)
        self.center = np.asarray(center, dtype=float).reshape(3)
        self.rotation = np.eye(3) if rotation is None else np.asarray(rotation, float)

    def _body(self, x):
        return (np.asarray(x, dtype=float) - self.center) @ self.rotation

    def parameter(self, x):
        """Polar angle ``t`` (from the body axis) of the closest points and the azimuth."""
        p = self._body(x)
        rho = np.hypot(p[:, 0], p[:, 1])
        z = p[:, 2]
        a, b = self.a, self.b
        t = np.arctan2(rho / b, z / a)
        # Newton on (P(t) - q) . P'(t) = 0 with P = (b sin t, a cos t)
        for _ in range(30):
            s, c = np.sin(t), np.cos(t)
            f = (b * s - rho) * b * c - (a * c - z) * a * s
            df = (b * b - a * a) * (c * c - s * s) + rho * b * s + z * a * c
            step = f / np.where(np.abs(df) > 1e-300, df, 1e-300)
            t = np.clip(t - step, 0.0, math.pi)
            if np.max(np.abs(step)) < 1e-15:
                break
        return t, np.arctan2(p[:, 1], p[:, 0])

    def project(self, x):
        """Closest points on the spheroid (N, 3)."""
        t, phi = self.parameter(x)
        rho = self.b * np.sin(t)
        body = np.stack([rho * np.cos(phi), rho * np.sin(phi), self.a * np.cos(t)], axis=1)
        return body @ self.rotation.T + self.center

    def normals(self, x):
        """Outward unit normals at (projected) points."""
        p = self._body(x)
        n = p / np.array([self.b ** 2, self.b ** 2, self.a ** 2])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        return n @ self.rotation.T

    def area_volume(self):
        """Exact area and volume."""
        a, b = self.a, self.b
        V = 4.0 / 3.0 * math.pi * b * b * a
        if abs(a - b) < 1e-12 * b:
            return 4.0 * math.pi * b * b, V
        if a > b:   # prolate
            e = math.sqrt(1 - b * b / (a * a))
            A = 2 * math.pi * b * b * (1 + a / (b * e) * math.asin(e))
        else:
            e = math.sqrt(1 - a * a / (b * b))
            A = 2 * math.pi * b * b * (1 + (1 - e * e) / e * math.atanh(e))
        return A, V


# ============================================================================ measures
def angles_deg(x, faces) -> np.ndarray:
    """The three corner angles (degrees) of each face, (M, 3)."""
    p = x[faces]
    out = np.empty(faces.shape)
    for k in range(3):
        u = p[:, (k + 1) % 3] - p[:, k]
        v = p[:, (k + 2) % 3] - p[:, k]
        c = np.einsum("ij,ij->i", u, v) / (np.linalg.norm(u, axis=1)
                                           * np.linalg.norm(v, axis=1))
        out[:, k] = np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))
    return out


def _edges(faces):
    e = np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), 1)
    return np.unique(e, axis=0)


def manifold_problems(x, faces) -> list:
    """What keeps ``(x, faces)`` from being a closed, consistently oriented 2-manifold
    of genus 0 with outward faces (empty list: none).

    Checked: every directed edge once and its reverse once (each edge in exactly two
    faces, with opposite orientations), every vertex used and its faces one fan (a
    disk), Euler characteristic V - E + F = 2, positive signed volume.
    """
    faces = np.asarray(faces)
    n = len(x)
    problems = []
    d = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    key = d[:, 0] * n + d[:, 1]
    if np.unique(key).size != key.size:
        problems.append("a directed edge appears twice (orientation or non-manifold)")
    rev = set((d[:, 1] * n + d[:, 0]).tolist())
    if not set(key.tolist()) == rev:
        problems.append("an edge has no opposite half-edge (open or inconsistent)")
    used = np.zeros(n, bool)
    used[faces.ravel()] = True
    if not used.all():
        problems.append(f"{int((~used).sum())} unused vertices")
    E = len(_edges(faces))
    chi = n - E + len(faces)
    if chi != 2:
        problems.append(f"Euler characteristic {chi} != 2")
    # each vertex's faces form one fan: walking the next-edge map returns after all
    nxt = {}
    for f in faces.tolist():
        for k in range(3):
            nxt.setdefault(f[k], {})[f[(k + 1) % 3]] = f[(k + 2) % 3]
    for v, m in nxt.items():
        start = next(iter(m))
        w, steps = start, 0
        while True:
            w = m.get(w)
            steps += 1
            if w is None or w == start or steps > len(m):
                break
        if w != start or steps != len(m):
            problems.append(f"vertex {v} is not a disk (its faces are not one fan)")
            break
    p = x[faces]
    vol = np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0
    if not vol > 0:
        problems.append("signed volume is not positive (faces oriented inward)")
    return problems


def mesh_statistics(x, faces) -> dict:
    """Node count, smallest angle (deg), smallest and largest edge, valence range."""
    e = _edges(np.asarray(faces))
    L = np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1)
    val = np.bincount(e.ravel(), minlength=len(x))
    return {"n_nodes": int(len(x)), "min_angle_deg": float(angles_deg(x, faces).min()),
            "min_edge": float(L.min()), "max_edge": float(L.max()),
            "min_valence": int(val.min()), "max_valence": int(val.max())}


def edge_length_ratio(x, faces, sizing) -> np.ndarray:
    """Length of each edge over the target at its midpoint."""
    e = _edges(np.asarray(faces))
    L = np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1)
    h = sizing(x)
    return L / (0.5 * (h[e[:, 0]] + h[e[:, 1]]))


def curved_area_volume(x, faces, project) -> tuple:
    r"""Area and volume of the piecewise-quadratic surface through the nodes and the
    edge midpoints projected on the smooth surface (6-node triangles, 7-point rule).

    Unlike the flat-facet values, these converge like :math:`h^4`, so two different
    meshes of one smooth surface agree to far below the flat-facet error
    (:math:`\sim h^2`): the measure by which a remeshing is seen not to change the shape.
    """
    faces = np.asarray(faces)
    p = x[faces]
    mids = project(0.5 * (np.concatenate([p[:, 0], p[:, 1], p[:, 2]])
                          + np.concatenate([p[:, 1], p[:, 2], p[:, 0]])))
    m = len(faces)
    m01, m12, m20 = mids[:m], mids[m:2 * m], mids[2 * m:]
    # 7-point Dunavant rule (degree 5) on the reference triangle
    r = np.array([[1 / 3, 1 / 3], [0.059715871789770, 0.470142064105115],
                  [0.470142064105115, 0.059715871789770], [0.470142064105115, 0.470142064105115],
                  [0.797426985353087, 0.101286507323456], [0.101286507323456, 0.797426985353087],
                  [0.101286507323456, 0.101286507323456]])
    w = np.array([0.225, 0.132394152788506, 0.132394152788506, 0.132394152788506,
                  0.125939180544827, 0.125939180544827, 0.125939180544827]) / 2.0
    A = V = 0.0
    P = [p[:, 0], p[:, 1], p[:, 2], m01, m12, m20]
    for (s, t), wk in zip(r, w):
        u = 1 - s - t
        N = [u * (2 * u - 1), s * (2 * s - 1), t * (2 * t - 1), 4 * u * s, 4 * s * t, 4 * t * u]
        Ns = [-(4 * u - 1), 4 * s - 1, 0.0, 4 * (u - s), 4 * t, -4 * t]
        Nt = [-(4 * u - 1), 0.0, 4 * t - 1, -4 * s, 4 * s, 4 * (u - t)]
        X = sum(Nk * Pk for Nk, Pk in zip(N, P))
        Xs = sum(Nk * Pk for Nk, Pk in zip(Ns, P))
        Xt = sum(Nk * Pk for Nk, Pk in zip(Nt, P))
        c = np.cross(Xs, Xt)
        A += wk * np.linalg.norm(c, axis=1).sum()
        V += wk * np.einsum("ij,ij->", X, c) / 3.0
    return float(A), float(V)


# ============================================================================ the remesher
def _cross(u, v):
    """Cross product of two 3-vectors (plain floats: numpy's is slow for one pair)."""
    return np.array([u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                     u[0] * v[1] - u[1] * v[0]])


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
        """Half-edge map (i, j) -> face, the one-ring of every vertex, the targets."""
        faces = [f for f, a in zip(self.faces, self.alive) if a]
        self.faces = faces
        self.alive = [True] * len(faces)
        self.he = {}
        self.nb = [set() for _ in self.x]
        for k, f in enumerate(faces):
            for i in range(3):
                a, b = f[i], f[(i + 1) % 3]
                self.he[(a, b)] = k
                self.nb[a].add(b)
                self.nb[b].add(a)
        X = np.array(self.x)
        self.h = self.sizing(X)
        self.X = X

    def opposite(self, k, a, b):
        f = self.faces[k]
        return next(v for v in f if v != a and v != b)

    def target(self, a, b):
        return 0.5 * (self.h[a] + self.h[b])

    def length(self, a, b):
        d = self.x[a] - self.x[b]
        return math.sqrt(float(d @ d))

    # -- checks ---------------------------------------------------------
    @staticmethod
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
        # the smallest angle is opposite the shortest side
        if a2 <= b2 and a2 <= c2:
            s2, u2, v2 = a2, b2, c2
        elif b2 <= c2:
            s2, u2, v2 = b2, a2, c2
        else:
            s2, u2, v2 = c2, a2, b2
        cosv = (u2 + v2 - s2) / (2.0 * math.sqrt(u2 * v2))
        return math.degrees(math.acos(max(-1.0, min(1.0, cosv))))

    def _ok(self, new_tris, old_tris, pos):
        """New triangles keep the angle bound (or the old worst angle) and do not fold
        against the old ones."""
        old_min = min(self._tri_min_angle(*[pos(v) for v in t]) for t in old_tris)
        bound = min(self.bounds.min_angle_deg, old_min)
        nsum = np.zeros(3)
        for t in old_tris:
            p = [pos(v) for v in t]
            nsum += _cross(p[1] - p[0], p[2] - p[0])
        for t in new_tris:
            p = [pos(v) for v in t]
            if self._tri_min_angle(*p) < bound - 1e-9:
                return False
            nrm = _cross(p[1] - p[0], p[2] - p[0])
            if nrm @ nsum <= 0.3 * math.sqrt(float((nrm @ nrm) * (nsum @ nsum))):
                return False
        return True

    # -- split ------------------------------------------------------------
    def split_pass(self) -> int:
        cand = []
        for (a, b), k in self.he.items():
            if a < b:
                L = self.length(a, b)
                if L > 4.0 / 3.0 * self.target(a, b):
                    cand.append((-L / self.target(a, b), a, b))
        cand.sort()
        locked = set()
        done = 0
        for _, a, b in cand:
            k1, k2 = self.he[(a, b)], self.he[(b, a)]
            if k1 in locked or k2 in locked:
                continue
            c, d = self.opposite(k1, a, b), self.opposite(k2, b, a)
            if len(self.nb[c]) + 1 > self.bounds.max_valence or \
                    len(self.nb[d]) + 1 > self.bounds.max_valence:
                continue
            m = self.project((0.5 * (self.x[a] + self.x[b]))[None])[0]
            pos = lambda v, m=m: m if v == -1 else self.x[v]
            new = [(a, -1, c), (-1, b, c), (b, -1, d), (-1, a, d)]
            if not self._ok(new, [(a, b, c), (b, a, d)], pos):
                continue
            mi = len(self.x)
            self.x.append(m)
            self.nb.append({a, b, c, d})
            self.nb[a].discard(b)
            self.nb[b].discard(a)
            for v in (a, b, c, d):
                self.nb[v].add(mi)
            self.faces[k1] = [a, mi, c]
            self.faces[k2] = [b, mi, d]
            self.faces.append([mi, b, c])
            self.faces.append([mi, a, d])
            self.alive += [True, True]
            locked.update((k1, k2, len(self.faces) - 1, len(self.faces) - 2))
            done += 1
        self.build()
        return done

    # -- collapse -----------------------------------------------------------
    def collapse_pass(self, repair: bool = False) -> int:
        """Collapse edges shorter than 4/5 of the target into their projected midpoint;
        ``repair``: collapse each node of valence below ``min_valence`` (a split's new
        node that no flip raised) into a neighbour, at that neighbour's position."""
        cand = []
        if repair:
            sparse = self.sparse_nodes() if repair == "two-ring" else set()
            for v in range(len(self.x)):
                if len(self.nb[v]) < self.bounds.min_valence or v in sparse:
                    cand += [(self.length(v, w), w, v) for w in self.nb[v]]
        else:
            for (a, b), k in self.he.items():
                if a < b:
                    L = self.length(a, b)
                    if L < 0.8 * self.target(a, b):
                        cand.append((L / self.target(a, b), a, b))
        cand.sort()
        vf = [[] for _ in self.x]
        for k, f in enumerate(self.faces):
            for v in f:
                vf[v].append(k)
        touched = set()
        removed = set()
        done = 0
        bnd = self.bounds
        for _, a, b in cand:
            if a in touched or b in touched or a in removed or b in removed:
                continue
            k1, k2 = self.he.get((a, b)), self.he.get((b, a))
            if k1 is None or k2 is None:
                continue
            c, d = self.opposite(k1, a, b), self.opposite(k2, b, a)
            common = self.nb[a] & self.nb[b]
            if common != {c, d} or len(self.x) - len(removed) <= 6:
                continue
            if len(self.nb[c]) - 1 < bnd.min_valence or len(self.nb[d]) - 1 < bnd.min_valence:
                continue
            if len(self.nb[a]) + len(self.nb[b]) - 4 > bnd.max_valence:
                continue
            ring = (self.nb[a] | self.nb[b]) - {a, b}
            if any(v in touched for v in ring):
                continue
            if repair:
                m = self.x[a]
            else:
                m = self.project((0.5 * (self.x[a] + self.x[b]))[None])[0]
            # no new edge longer than the split threshold (it would be split back)
            h_ab = self.target(a, b)
            if not repair and any(np.linalg.norm(m - self.x[v]) > 2.0 / 3.0 * (self.h[v] + h_ab)
                                  for v in ring):
                continue
            old = [tuple(self.faces[k]) for k in set(vf[a]) | set(vf[b])]
            new = [tuple(a if v == b else v for v in t) for t in old if not (a in t and b in t)]
            if not self._collapse_ok(new, old, m, a):
                continue
            for k in set(vf[b]):
                f = self.faces[k]
                if a in f:
                    self.alive[k] = False
                else:
                    self.faces[k] = [a if v == b else v for v in f]
            self.x[a] = m
            removed.add(b)
            touched.update(ring | {a})
            done += 1
        if done:
            self._compact(removed)
        self.build()
        return done

    def sparse_nodes(self) -> set:
        """Nodes whose two-ring has fewer than ``MIN_TWO_RING`` points (the quartic jet
        fit of the geometry needs 14): clusters of valence-5 nodes."""
        out = set()
        for v in range(len(self.x)):
            two = set(self.nb[v])
            for w in self.nb[v]:
                two |= self.nb[w]
            if len(two) < MIN_TWO_RING:
                out.add(v)
        return out

    def _collapse_ok(self, new, old, m, a):
        pos_old = lambda v: self.x[v]
        pos_new = lambda v: m if v == a else self.x[v]
        old_min = min(self._tri_min_angle(*[pos_old(v) for v in t]) for t in old)
        bound = min(self.bounds.min_angle_deg, old_min)
        # no fold: each new face's normal near the surface normal
        for t in new:
            p = [pos_new(v) for v in t]
            if self._tri_min_angle(*p) < bound - 1e-9:
                return False
            nrm = _cross(p[1] - p[0], p[2] - p[0])
            ref = self.project_normal(np.mean(p, axis=0))
            if nrm @ ref <= 0.5 * math.sqrt(float(nrm @ nrm)):
                return False
        return True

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

    def _compact(self, removed):
        keep = [i for i in range(len(self.x)) if i not in removed]
        new_index = {old: new for new, old in enumerate(keep)}
        self.x = [self.x[i] for i in keep]
        self.faces = [[new_index[v] for v in f] for f, al in zip(self.faces, self.alive) if al]
        self.alive = [True] * len(self.faces)

    # -- flip ---------------------------------------------------------------
    def flip_pass(self) -> int:
        done = 0
        bnd = self.bounds
        locked = set()
        for (a, b), k1 in list(self.he.items()):
            if a > b or k1 in locked:
                continue
            k2 = self.he[(b, a)]
            if k2 in locked:
                continue
            c, d = self.opposite(k1, a, b), self.opposite(k2, b, a)
            if c == d or d in self.nb[c]:
                continue
            va, vb, vc, vd = (len(self.nb[v]) for v in (a, b, c, d))
            if va - 1 < bnd.min_valence or vb - 1 < bnd.min_valence or \
                    vc + 1 > bnd.max_valence or vd + 1 > bnd.max_valence:
                continue
            before = (va - 6) ** 2 + (vb - 6) ** 2 + (vc - 6) ** 2 + (vd - 6) ** 2
            after = (va - 7) ** 2 + (vb - 7) ** 2 + (vc - 5) ** 2 + (vd - 5) ** 2
            if after > before:
                continue
            old = [(a, b, c), (b, a, d)]
            new = [(a, d, c), (d, b, c)]
            pos = lambda v: self.x[v]
            old_min = min(self._tri_min_angle(*[pos(v) for v in t]) for t in old)
            new_min = min(self._tri_min_angle(*[pos(v) for v in t]) for t in new)
            better = after < before and new_min >= min(bnd.min_angle_deg, old_min)
            better = better or (after == before and new_min > old_min + 1.0)
            if not better or not self._ok(new, old, pos):
                continue
            self.faces[k1] = [a, d, c]
            self.faces[k2] = [d, b, c]
            self.nb[a].discard(b)
            self.nb[b].discard(a)
            self.nb[c].add(d)
            self.nb[d].add(c)
            del self.he[(a, b)], self.he[(b, a)]
            self.he.update({(a, d): k1, (d, c): k1, (c, a): k1,
                            (d, b): k2, (b, c): k2, (c, d): k2})
            locked.update((k1, k2))
            done += 1
        self.build()
        return done

    # -- tangential relaxation --------------------------------------------
    def smooth_pass(self, step: float = 0.3) -> float:
        X = np.array(self.x)
        F = np.array(self.faces)
        new = relaxed_positions(X, F, self.h, step, self.bounds,
                                normals=getattr(self.project, "normals", None),
                                centroid=CENTROID_WEIGHT)
        if self.project is not None:
            new = self.project(new)
        moved = float(np.max(np.linalg.norm(new - X, axis=1)))
        self.x = [p for p in new]
        self.X = new
        self.h = self.sizing(new)      # the connectivity is unchanged
        return moved


def _vertex_normals(X, F):
    fn = np.cross(X[F[:, 1]] - X[F[:, 0]], X[F[:, 2]] - X[F[:, 0]])
    n = np.zeros_like(X)
    for k in range(3):
        np.add.at(n, F[:, k], fn)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


#: Share of the one-ring centroid in the remesher's tangential relaxation (the rest: the
#: springs).  It makes the layout smoother: on a graded spheroid (film edge 0.04) the rms
#: bending-force error in the film falls from 0.086 to 0.047.
CENTROID_WEIGHT = 0.3


def relaxed_positions(X, F, h, step, bounds: Bounds, normals=None, normal_of=None,
                      centroid: float = 0.0):
    r"""One sweep of tangential relaxation toward the target lengths ``h`` (per node).

    Each edge acts as a spring of rest length :math:`h_{ij} = (h_i + h_j)/2`: node
    :math:`i` moves by ``step`` times the tangential part of
    :math:`\frac{1}{n_i}\sum_j (1 - h_{ij}/\ell_{ij})\,(\mathbf x_j - \mathbf x_i)`
    (a longer edge pulls, a shorter one pushes).  A node whose move would make an angle
    of its triangles smaller than the bound (and smaller than it is) stays.
    """
    e = _edges(F)
    d = X[e[:, 1]] - X[e[:, 0]]
    L = np.linalg.norm(d, axis=1)
    he = 0.5 * (h[e[:, 0]] + h[e[:, 1]])
    f = (1.0 - he / L)[:, None] * d
    disp = np.zeros_like(X)
    np.add.at(disp, e[:, 0], f)
    np.add.at(disp, e[:, 1], -f)
    cnt = np.bincount(e.ravel(), minlength=len(X))[:, None]
    disp /= cnt
    if centroid:
        # plus a pull to the one-ring centroid: rounder triangles, a smoother layout
        c = np.zeros_like(X)
        np.add.at(c, e[:, 0], X[e[:, 1]])
        np.add.at(c, e[:, 1], X[e[:, 0]])
        disp = (1 - centroid) * disp + centroid * (c / cnt - X)
    n = normals(X) if normals is not None else (normal_of if normal_of is not None
                                                 else _vertex_normals(X, F))
    disp -= np.einsum("ij,ij->i", disp, n)[:, None] * n
    # never more than a fifth of the shortest edge at the node
    lmin = np.full(len(X), np.inf)
    np.minimum.at(lmin, e[:, 0], L)
    np.minimum.at(lmin, e[:, 1], L)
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


# ============================================================================ the current surface
class MeshSurface:
    r"""A smooth surface through the nodes of a mesh, for remeshing a membrane whose
    shape is known only by its nodes (during a run).

    At each node :math:`k` a quadric in the tangent frame of its normal
    :math:`\mathbf n_k` (the jet-fitted normal of the model's geometry),

    .. math:: \zeta_k(u, v) = d_1u + d_2v + \tfrac12(a u^2 + 2b uv + c v^2),

    is fitted by least squares to the node's one- and two-ring (it passes through the
    node itself).  A point :math:`\mathbf p` is put on the surface by each of the
    quadrics of its three nearest nodes, along their normals, and the three results are
    averaged with the weights :math:`1/d_k^2`, :math:`d_k` the distance to node
    :math:`k`: a node of the mesh maps to itself, and the surface is continuous between
    the quadrics.  The error of a quadric is of third order in the distance from its
    node, :math:`\sim\kappa' h^3` (below :math:`10^{-6}` for edges of 0.02 on the
    film).
    """

    def __init__(self, x, normals, neighbours):
        from scipy.spatial import cKDTree
        self.x = np.asarray(x, dtype=float)
        n = np.asarray(normals, dtype=float)
        self.n = n / np.linalg.norm(n, axis=1, keepdims=True)
        # a tangent frame at every node
        seed = np.where(np.abs(self.n[:, 0:1]) < 0.9, [[1.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]])
        t1 = seed - np.einsum("ij,ij->i", seed, self.n)[:, None] * self.n
        self.t1 = t1 / np.linalg.norm(t1, axis=1, keepdims=True)
        self.t2 = np.cross(self.n, self.t1)
        ptr, idx = neighbours
        self.coef = np.zeros((len(self.x), 5))
        for k in range(len(self.x)):
            ring = set(idx[ptr[k]:ptr[k + 1]].tolist())
            two = set(ring)
            for j in ring:
                two.update(idx[ptr[j]:ptr[j + 1]].tolist())
            two.discard(k)
            d = self.x[sorted(two)] - self.x[k]
            u, v, z = d @ self.t1[k], d @ self.t2[k], d @ self.n[k]
            A = np.column_stack([u, v, 0.5 * u * u, u * v, 0.5 * v * v])
            self.coef[k] = np.linalg.lstsq(A, z, rcond=None)[0]
        self.tree = cKDTree(self.x)

    def _each(self, p):
        """The point on each of the three nearest quadrics, their normals, the weights."""
        p = np.atleast_2d(np.asarray(p, dtype=float))
        dist, near = self.tree.query(p, k=3)
        d = p[:, None, :] - self.x[near]
        u = np.einsum("pkj,pkj->pk", d, self.t1[near])
        v = np.einsum("pkj,pkj->pk", d, self.t2[near])
        c = self.coef[near]
        z = c[..., 0] * u + c[..., 1] * v + 0.5 * c[..., 2] * u * u + c[..., 3] * u * v \
            + 0.5 * c[..., 4] * v * v
        q = self.x[near] + u[..., None] * self.t1[near] + v[..., None] * self.t2[near] \
            + z[..., None] * self.n[near]
        zu = c[..., 0] + c[..., 2] * u + c[..., 3] * v
        zv = c[..., 1] + c[..., 3] * u + c[..., 4] * v
        nq = self.n[near] - zu[..., None] * self.t1[near] - zv[..., None] * self.t2[near]
        nq /= np.linalg.norm(nq, axis=2, keepdims=True)
        w = 1.0 / np.maximum(dist * dist, 1e-300)
        exact = dist < 1e-14
        w = np.where(exact.any(axis=1, keepdims=True), exact.astype(float), w)
        return q, nq, w / w.sum(axis=1, keepdims=True)

    def project(self, p):
        """``p`` (M, 3) put on the surface."""
        q, _, w = self._each(p)
        return np.einsum("pk,pkj->pj", w, q)

    def normals(self, p):
        """Unit normals of the surface near ``p`` (M, 3)."""
        _, nq, w = self._each(p)
        n = np.einsum("pk,pkj->pj", w, nq)
        return n / np.linalg.norm(n, axis=1, keepdims=True)


class _SurfaceProjector:
    """``project`` and ``normals`` of a :class:`MeshSurface` for :func:`adapt_mesh`."""

    def __init__(self, surface):
        self.surface = surface
        self.normals = surface.normals

    def __call__(self, p):
        return self.surface.project(p)


# ============================================================================ the model's use
#: Film gap the starting mesh is built for when the scene has no electrostatics (R0):
#: lubrication alone never stops the vesicle, so no equilibrium gap can be predicted.
DEFAULT_FILM_GAP = 0.02


@dataclass(frozen=True)
class Refinement:
    """How the 3D model refines its mesh under the vesicle (the ``[solver]`` options).

    Attributes
    ----------
    film_gap : float or None
        Gap the starting mesh is built for (R0); None: the rigid-sphere equilibrium gap of
        the scene's electrostatics (:func:`vesiclekit.physics.electrostatics.
        rigid_sphere_equilibrium_gap`), or ``DEFAULT_FILM_GAP`` without them.
    min_edge : float
        Smallest target edge (R0).
    grading : float
        Growth of the target edge with the lateral distance outside the film.
    min_angle_deg, min_valence, max_valence :
        The :class:`Bounds` of the remeshing.
    max_nodes : int
        Largest node count allowed for the graded starting mesh.
    relax : bool
        Follow the film between steps (remeshed, or the nodes moved: ``remesh``).
    remesh : bool
        Between steps, remesh toward the current shape's film (:func:`remesh_film`),
        with a changing node count; False: only move the nodes (:func:`follow_film`).
    film_radius : float or None
        Smallest lateral extent of the fine film (:class:`FilmSizing`).
    """
    film_gap: float | None = None
    min_edge: float = 2e-3
    grading: float = 0.25
    min_angle_deg: float = 25.0
    min_valence: int = 5
    max_valence: int = 8
    max_nodes: int = 5000
    relax: bool = True
    film_radius: float | None = None
    remesh: bool = True

    def __post_init__(self):
        if self.film_gap is not None:
            check_number("solver.film_gap", self.film_gap, gt=0, le=1)
        check_number("solver.min_edge", self.min_edge, gt=0, le=0.5)
        check_number("solver.grading", self.grading, gt=0.02, le=10)
        check_int("solver.max_nodes", self.max_nodes, ge=100, le=50000)

    @property
    def bounds(self) -> Bounds:
        return Bounds(self.min_angle_deg, self.min_valence, self.max_valence)

    def design_gap(self, terms) -> float:
        """The gap the starting mesh is built for."""
        if self.film_gap is not None:
            return float(self.film_gap)
        es = terms.electrostatics
        if es is None:
            return DEFAULT_FILM_GAP
        from vesiclekit.physics.electrostatics import rigid_sphere_equilibrium_gap
        try:
            return float(rigid_sphere_equilibrium_gap(terms.g0, es.psi_ie, es.kappa_ie,
                                                      es.mode))
        except ValueError:      # too heavy or too light for a rigid sphere to balance
            return DEFAULT_FILM_GAP

    def sizing(self, terms, max_edge: float, gap: float | None = None) -> FilmSizing:
        """The target for a film at ``gap`` (default: the design gap)."""
        es = terms.electrostatics
        g = self.design_gap(terms) if gap is None else gap
        return FilmSizing(g, None if es is None else es.kappa_ie, max_edge,
                          min(self.min_edge, max_edge), self.grading, self.film_radius)


#: A 3D run with a wall and electrostatics refines by default when its film needs edges
#: this many times finer than the uniform mesh's (:func:`refines_by_default`).
DEFAULT_REFINE_RATIO = 5.0


def refines_by_default(terms, refinement: Refinement, level: int) -> bool:
    """Whether a 3D run with no explicit level starts from a graded mesh: with a wall and
    electrostatics, when the design film edge (:meth:`Refinement.sizing`) is more than
    ``DEFAULT_REFINE_RATIO`` times finer than the mean edge of the icosphere of ``level``.

    Measured at level 3 (mean edge 0.151): ``paper-screened`` needs 0.011 (ratio 13.7) and
    is refined, its equilibrium gap -0.013 % from the axisymmetric one (remeshed during
    the run) against +27 % on the uniform mesh; ``extreme-heavy-1e3`` needs 0.037 (ratio
    4.1) and ``paper-charged`` 0.068 (2.2), where the uniform mesh is within 0.013 % and
    0.044 % and the remeshed one within 0.17 % and 0.019 %.  Without electrostatics (the
    film drains without end) the graded mesh has not been measured, and the uniform one is
    kept; so is it when the graded mesh would need more than ``refinement.max_nodes``
    nodes.
    """
    from vesiclekit.tri.mesh import icosphere
    if not terms.wall or terms.electrostatics is None:
        return False
    coarse = float(icosphere(level).edge_lengths().mean())
    sizing = refinement.sizing(terms, coarse)
    # a film too thin for max_nodes keeps the uniform mesh (asked for, it is an error)
    return (coarse > DEFAULT_REFINE_RATIO * sizing.film_edge
            and sizing.nodes_estimate() <= refinement.max_nodes)


def scene_surface(scene) -> Spheroid:
    """The smooth starting surface of a scene: sphere, or its spheroid (tilted, raised)."""
    from vesiclekit.shapes import rotation_about_x
    if scene.reduced_volume < 1.0:
        a, b = scene.axes
        rot = rotation_about_x(scene.tilt_deg)
    else:
        a = b = 1.0
        rot = np.eye(3)
    return Spheroid(a, b, center=(0.0, 0.0, scene.start_height), rotation=rot)


def refined_initial_mesh(scene, level: int, refinement: Refinement, terms):
    """The graded starting mesh of a 3D run: the icosphere of ``level`` sets the coarse
    edge, the film target (:meth:`Refinement.sizing`) the fine one, under the vesicle.

    Raises
    ------
    ParameterError
        The graded mesh would have more than ``refinement.max_nodes`` nodes.
    """
    from vesiclekit.tri.mesh import icosphere
    coarse = float(icosphere(level).edge_lengths().mean())
    sizing = refinement.sizing(terms, coarse)
    surface = scene_surface(scene)
    # the film sits under the lowest point of the starting surface; its estimate first
    est = sizing.nodes_estimate()
    if est > 1.3 * refinement.max_nodes:
        raise ParameterError(
            f"solver.min_edge = {refinement.min_edge:g} R0 (film edge {sizing.film_edge:.3g} R0) "
            f"would need about {est:.0f} nodes, more than solver.max_nodes = "
            f"{refinement.max_nodes}: raise min_edge or max_nodes")
    mesh = graded_mesh(surface, sizing, level, refinement.bounds)
    if mesh.n_vertices > refinement.max_nodes:
        raise ParameterError(
            f"the graded mesh has {mesh.n_vertices} nodes, more than solver.max_nodes = "
            f"{refinement.max_nodes}: raise solver.min_edge ({refinement.min_edge:g}) or "
            "solver.max_nodes")
    return mesh, sizing


#: The nodes are moved toward the film's target when more than 2 % of the edges are off
#: it by more than this factor (the graded starting mesh has 98 % within 1.25).
FOLLOW_FACTOR = 1.4
#: ... and look at most once in this many steps.
FOLLOW_EVERY = 10


def follow_film(model, y):
    r"""Between steps of a refined 3D run: the state with its nodes moved along the
    membrane toward the target of the current film (:func:`relax_nodes`), or ``y``
    itself when the mesh still follows it.

    The film is the current gap, no wider than the one the starting mesh was built for
    (far from the wall the refined patch stays under the vesicle, where the film will
    form).  The node count and the connectivity stay; the volume the move changes is
    restored by the model's ``correct``, which the run loop calls next.
    """
    x = np.asarray(y, dtype=float).reshape(-1, 3)
    gap = float(x[:, 2].min())
    # at most once in FOLLOW_EVERY calls: a film that widens faster than a fixed node
    # count can follow would otherwise be chased at every step (measured on
    # paper-screened: every step from t = 9 on, each forcing a new evaluation)
    model._follow_calls = getattr(model, "_follow_calls", 0) + 1
    if model._follow_calls % FOLLOW_EVERY:
        return y
    faces = model.mesh0.faces
    sizing = model.refinement.sizing(model.terms, model.sizing.max_edge,
                                     gap=min(max(gap, 0.0), model.sizing.gap))
    r = edge_length_ratio(x, faces, sizing)
    r = r / math.exp(float(np.mean(np.log(r))))
    if np.quantile(np.abs(np.log(r)), 0.98) < math.log(FOLLOW_FACTOR):
        return y
    geom = model.geometry(y)
    new = relax_nodes(x, faces, sizing, geom.normals, geom.H, model.refinement.bounds,
                      sweeps=2).ravel()
    # the frozen Jacobian was formed on the old layout (RemeshAwareJacobian)
    model._remesh_count = getattr(model, "_remesh_count", 0) + 1
    model._remeshed_state = new
    return new


#: The film rule of :class:`ShapeSizing` acts where the membrane is within this many
#: times :math:`g + 6/\kappa_{ie}` of the wall; above it the edges grow with the grading.
FILM_REACH = 2.0
#: Edges across the local lubrication and electrostatic widths (:class:`ShapeSizing`).
FILM_EDGES_LUBRICATION = 8.0
FILM_EDGES_ELECTROSTATIC = 12.0


class ShapeSizing:
    r"""Target edge length of the current membrane shape near the wall, per node.

    A node at height :math:`z` above the wall, where the membrane's larger principal
    curvature is :math:`C`, sits in a film that is locally a paraboloid of gap :math:`z`:
    its lubrication width is :math:`\sqrt{2z/C}` and its electrostatic width
    :math:`\sqrt{2(z + 6/\kappa_{ie})/C}`.  As for the sphere's film (:class:`FilmSizing`,
    where :math:`C = 1` and :math:`z = g`) the target is an eighth of the first and a
    twelfth of the second,

    .. math:: h_i = \min\Big(\frac{1}{8}\sqrt{\frac{2z_i}{C_i}},\
              \frac{1}{12}\sqrt{\frac{2(z_i + 6/\kappa_{ie})}{C_i}}\Big),

    where :math:`z_i < ` ``FILM_REACH`` :math:`(g + 6/\kappa_{ie})`, :math:`g` the gap,
    and :math:`h_{max}` elsewhere; then :math:`h_i \le h_j + \gamma|\mathbf x_i -
    \mathbf x_j|` over all nodes (``grading``), clipped to ``[min_edge, max_edge]``.
    Under a sphere this is the film of :class:`FilmSizing`.  Under a vesicle flattened
    on the wall the flat middle of the film (small :math:`C`) is coarser and its rim,
    where the membrane bends up from the wall, fine: on the drained axisymmetric film of
    ``paper-screened`` (gap 0.0095, rim at :math:`r \approx 0.3`-0.45) the edges are
    0.05 on the axis and 0.014 at the rim.

    Parameters
    ----------
    points, curvature : arrays (N, 3), (N,)
        Nodes of the current mesh and their larger principal curvature
        :math:`|H| + \sqrt{\max(H^2 - K, 0)}`.
    kappa_ie : float or None
    max_edge, min_edge, grading : float
    tree : scipy.spatial.cKDTree or None
        Of ``points`` (made if None): the target at other points is that of the
        nearest node.
    """

    def __init__(self, points, curvature, kappa_ie, max_edge, min_edge=2e-3, grading=0.25,
                 tree=None):
        x = np.asarray(points, dtype=float)
        z = np.maximum(x[:, 2], 0.0)
        C = np.maximum(np.abs(np.asarray(curvature, dtype=float)), 1e-3)
        decay = 0.0 if kappa_ie is None else 6.0 / kappa_ie
        h = np.sqrt(2.0 * z / C) / FILM_EDGES_LUBRICATION
        if kappa_ie is not None:
            h = np.minimum(h, np.sqrt(2.0 * (z + decay) / C) / FILM_EDGES_ELECTROSTATIC)
        gap = float(z.min())
        h = np.where(z < FILM_REACH * (gap + decay), h, max_edge)
        h = np.clip(h, min_edge, max_edge)
        # grading: no edge grows faster than gamma per unit distance from a finer one
        fine = np.flatnonzero(h < max_edge)
        for start in range(0, len(fine), 256):
            f = fine[start:start + 256]
            d = np.linalg.norm(x[:, None, :] - x[None, f, :], axis=2)
            h = np.minimum(h, (h[f][None, :] + grading * d).min(axis=1))
        self.h = h
        self.gap = gap
        self.max_edge = float(max_edge)
        self.film_edge = float(h.min())
        if tree is None:
            from scipy.spatial import cKDTree
            tree = cKDTree(x)
        self.tree = tree
        self.points = x

    def __call__(self, points) -> np.ndarray:
        p = np.asarray(points, dtype=float)
        if p.shape == self.points.shape and np.array_equal(p, self.points):
            return self.h.copy()
        return self.h[self.tree.query(p)[1]]

    def nodes_estimate(self, weights) -> float:
        """Node count of a mesh that follows the target: a node per
        :math:`\\tfrac{\\sqrt3}{2}h^2` of area (``weights``: the nodes' areas)."""
        return float(np.sum(np.asarray(weights) / (math.sqrt(3) / 2 * self.h ** 2)))


def shape_sizing(model, y) -> ShapeSizing:
    """The :class:`ShapeSizing` of the model's state ``y``."""
    g = model.geometry(y)
    C = np.abs(g.H) + np.sqrt(np.maximum(g.H ** 2 - g.K, 0.0))
    es = model.terms.electrostatics
    ref = model.refinement
    return ShapeSizing(g.points, C, None if es is None else es.kappa_ie,
                       model.sizing.max_edge, min(ref.min_edge, model.sizing.max_edge),
                       ref.grading)


#: A refined run remeshes when more than 2 % of the edges are off their target
#: (:class:`ShapeSizing`) by more than this factor ...
REMESH_FACTOR = 1.5
REMESH_SHARE = 0.02


def remesh_film(model, y):
    r"""Remesh the current membrane toward its film (:class:`ShapeSizing`), changing the
    node count: :func:`adapt_mesh` on the smooth surface through the nodes
    (:class:`MeshSurface`).

    Returns ``(x, faces)``, or None when the mesh follows the target (fewer than
    ``REMESH_SHARE`` of the edges off it by more than ``REMESH_FACTOR``) or the new
    mesh would have more than ``max_nodes`` nodes.
    """
    x = np.asarray(y, dtype=float).reshape(-1, 3)
    mesh = model.mesh0
    sizing = shape_sizing(model, y)
    e = mesh.edges
    L = np.linalg.norm(x[e[:, 1]] - x[e[:, 0]], axis=1)
    ratio = L / (0.5 * (sizing.h[e[:, 0]] + sizing.h[e[:, 1]]))
    if np.mean(np.abs(np.log(ratio)) > math.log(REMESH_FACTOR)) <= REMESH_SHARE:
        return None
    g = model.geometry(y)
    if sizing.nodes_estimate(g.weights) > 1.2 * model.refinement.max_nodes:
        return None
    surface = MeshSurface(x, g.normals, (mesh.vv_ptr, mesh.vv_idx))
    X, F, _ = adapt_mesh(x, mesh.faces, sizing, surface, model.refinement.bounds,
                         iterations=8)
    # (an unchanged count would hide the new layout from a retried step: TriModel)
    if len(X) > model.refinement.max_nodes or len(X) == len(x) or manifold_problems(X, F):
        return None
    # the jet fits need valence 5 and two-rings of 14 neighbours (what the repair could not mend)
    if mesh_statistics(X, F)["min_valence"] < model.refinement.bounds.min_valence or \
            _Work(X, F, _Identity(), lambda p: np.ones(len(p)), Bounds()).sparse_nodes():
        return None
    return X, F


class RemeshAwareJacobian:
    r"""The frozen Jacobian of a refined model, formed again when :func:`follow_film` has
    moved the nodes.

    The stiff rates of the graded film depend on the node spacing (bending
    :math:`\sim h^{-3}`), so a Jacobian formed before the nodes moved is wrong exactly
    where the steps are stiffest: measured on ``paper-screened`` at a gap of 0.017, every
    move of the nodes (up to 0.006 R0) was followed by two rejected steps, node speeds of
    3 R0/t0 and steps of 0.01 instead of 0.3 t0 until the integrator formed a new one.
    The stiff integrator only forms it after failures or every ``jac_max_age`` steps and
    does not see the move; this wrapper forms it at the moved state on its next use
    (between steps: the nodes move only there) and factors the shifted systems again.
    A Rosenbrock-W method keeps its order for any matrix, so the switch costs nothing but
    one Jacobian.
    """

    def __init__(self, model, J):
        self.model = model
        self.J = J
        self.shape = J.shape
        self.count = getattr(model, "_remesh_count", 0)

    def current(self):
        """The Jacobian of the current layout (formed again after a move)."""
        count = getattr(self.model, "_remesh_count", 0)
        if count != self.count:
            new = self.model.jacobian(0.0, self.model._remeshed_state)
            self.J = new.J if isinstance(new, RemeshAwareJacobian) else new
            self.count = count
        return self.J

    def __matmul__(self, v):
        return self.current() @ v

    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.current(), dtype=dtype)

    def shifted_solver(self, c: float):
        """``r -> (I - cJ)^{-1} r`` with the current Jacobian."""
        held = {"J": None, "solve": None}

        def solve(r):
            J = self.current()
            if held["J"] is not J:
                held["J"], held["solve"] = J, J.shifted_solver(c)
            return held["solve"](r)
        return solve


# ============================================================================ graded mobility
#: Smallest self term of the subtracted single layer, :math:`d_i/\sqrt{w_i}`, left alone:
#: on the uniform icosphere it is 0.305-0.328 (level 3) and on the gently graded mesh of
#: paper-charged at least 0.265, where nothing is corrected; at the strongly graded film
#: of paper-screened it falls below 0 at some nodes.
SELF_MOBILITY = 0.25


def mobility_correction(points, normals, weights, neighbours):
    r"""Local correction that keeps the discrete mobility positive on a graded mesh.

    The subtracted single layer (Zinchenko's) gives node i the self term
    :math:`d_i = -\frac1{4\pi}\sum_{j\ne i}\mathbf n_i\cdot\mathbf G_{ij}\mathbf n_j w_j`,
    which on a uniform mesh is the positive :math:`\approx 0.3\sqrt{w_i}` of the missing
    cell.  On a graded mesh the vertex rule of that near-singular sum is biased by the
    coarser side and :math:`d_i` can turn negative: a mesh-scale ripple of the normal
    traction then moves the membrane the wrong way, and with the stiff bending it grows
    at rates of :math:`10^6/t_0` (measured at 1700 nodes, film edge 0.011).  The
    correction adds :math:`\alpha_i(q_i - \bar q_i)\,\mathbf n_i` to the velocity, with
    :math:`\bar q_i` the mean over the one-ring and
    :math:`\alpha_i = \max(0,\ 0.25\sqrt{w_i} - d_i)` (``SELF_MOBILITY``): zero for a
    uniform traction (the
    single layer of a pressure stays zero), of order :math:`\alpha h^2\nabla_s^2 q` for
    a smooth one, and it restores the self term of the ripples.

    Returns
    -------
    alpha : (N,)
    mean : scipy.sparse matrix (N, N), the one-ring average.
    """
    import scipy.sparse as sp
    from vesiclekit.tri.mobility_kernels import normal_single_layer_matrix
    p = np.ascontiguousarray(points, dtype=float)
    S = normal_single_layer_matrix(p, np.ascontiguousarray(normals, dtype=float),
                                   np.ascontiguousarray(weights, dtype=float), False)
    d = np.diag(S).copy()
    alpha = np.maximum(0.0, SELF_MOBILITY * np.sqrt(weights) - d)
    ptr, idx = neighbours
    n = len(ptr) - 1
    cnt = np.diff(ptr)
    rows = np.repeat(np.arange(n), cnt)
    mean = sp.csr_matrix((1.0 / cnt[rows], (rows, idx)), shape=(n, n))
    return alpha, mean


def corrected_normal_velocity(alpha, mean, q):
    """The correction's normal velocities :math:`\\alpha_i(q_i - \\bar q_i)`."""
    q = np.asarray(q, dtype=float)
    return alpha * (q - mean @ q)


def correct_jacobian(model, J, y):
    r"""Add the mobility correction to the frozen-mobility Jacobian ``J`` of ``model``:
    :math:`A \mathrel{+}= P\,C L_q` (:math:`C = \mathrm{diag}(\alpha)(I - M)`), and the
    rigid-motion part :math:`E` adjusted so that :math:`JQ` stays the model's exact
    response (which already holds the correction)."""
    from vesiclekit.tri.implicit import traction_linearisation
    alpha, mean = model._mobility_fix
    geom = model.geometry(y)
    # the traction's response normal_linearisation formed at the same state, if it kept it
    L, u, v = getattr(J, "traction_response", None) or \
        traction_linearisation(model, np.asarray(y, dtype=float).ravel(), geom)
    w = np.asarray(geom.weights)
    import scipy.sparse as sp
    C = sp.diags(alpha) @ (sp.identity(len(alpha), format="csr") - mean)
    dA = (C @ L).toarray() + (C @ u) @ v.T
    # (the smooth image subtraction is in J.A already: normal_linearisation's matrix)
    dA -= np.outer(np.ones(len(alpha)), (w @ dA) / w.sum())
    if getattr(model, "_no_glide", False):   # glide_free: A <- A - P N_h R A
        Nh, R = glide_operator(geom)
        Nh = Nh - np.outer(np.ones(len(w)), (w @ Nh) / w.sum())
        A1 = J.A + dA
        dA -= Nh @ (R @ A1)
    if J.Q is not None:
        dJQ = np.column_stack([J.lift(dA @ J.normal_part(q)) for q in J.Q.T])
        J.E = J.E - dJQ
    J.A = np.ascontiguousarray(J.A + dA)
    return J


# ============================================================================ no spurious glide
def symmetric_about_vertical(scene) -> bool:
    """The scene is symmetric about the vertical through the centre: a sphere, or a
    spheroid with its axis vertical (a horizontal one is symmetric too, but not about
    every vertical plane), under the paper's forces only (a force plug-in may push
    sideways)."""
    if tuple(getattr(scene, "extra_forces", ()) or ()):
        return False
    return scene.reduced_volume >= 1.0 or float(scene.tilt_deg) % 180.0 == 0.0


def glide_operator(geom):
    r"""The horizontal centroid velocity of a normal velocity field and its removal:
    ``(N_h, R)`` with :math:`T = R\,u_n` (2,) the horizontal translation whose normal
    velocities :math:`N_h T` (:math:`N_h = (n_x, n_y)`, N x 2) give the centroid the
    horizontal velocity of :math:`u_n` (:func:`vesiclekit.tri.solver.centroid_velocity`),
    so that :math:`u_n - N_h R u_n` moves it vertically only."""
    p = np.asarray(geom.points, dtype=float)
    nrm = np.asarray(geom.normals, dtype=float)
    w = np.asarray(geom.weights, dtype=float)
    d = p - (p.T @ w) / w.sum()
    den = np.einsum("ik,ik,i->k", d, nrm, w)
    # centroid velocity of u_n: V_k = sum_i d_ik u_n,i w_i / den_k; of N_h T: M T
    C = (d[:, :2] * w[:, None]).T / den[:2, None]        # (2, N)
    M = C @ nrm[:, :2]                                     # (2, 2)
    return nrm[:, :2], np.linalg.solve(M, C)


def glide_free(geom, u):
    r"""The velocities ``u`` (N x 3) minus the horizontal translation that carries the
    centroid sideways.

    A membrane symmetric about the vertical through its centre, pushed by vertical
    forces, does not glide: every vertical plane through the axis is a plane of mirror
    symmetry of the Stokes problem.  The graded mesh is not symmetric, and its
    discretisation error moves the vesicle sideways: on ``paper-charged`` at about
    :math:`5	imes10^{-5} R_0/t_0`, which after :math:`1000\,t_0` has carried the film
    off the refined patch and raised the gap by 0.05 %.  The refined model of a
    symmetric scene removes it.
    """
    nrm = np.asarray(geom.normals, dtype=float)
    Nh, R = glide_operator(geom)
    T = R @ np.einsum("ij,ij->i", u, nrm)
    return u - np.array([T[0], T[1], 0.0])
