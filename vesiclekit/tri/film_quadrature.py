r"""Cell-averaged nodal values of a pressure that varies on the scale of a node spacing.

The electrostatic pressure under a vesicle resting on the glass,
:math:`p(h) = \psi_{ie}/\cosh(\kappa_{ie}h/2)`, is confined to a patch of lateral
width :math:`\sqrt{R/\kappa_{ie}}` about its lowest point: about 0.15 R0 for
:math:`\kappa_{ie} = 47` (R0 = 10 um, Debye length 214 nm), one to two node
spacings on an icosphere of level 3 or 4.  The vertex rule
:math:`\int p\,n_z\,dS \approx \sum_i w_i\,p(h_i)\,n_{z,i}` then samples the
pressure at one or a few nodes, and its error depends on where the nodes happen to
sit relative to the lowest point.  Since the push grows like
:math:`e^{-\kappa_{ie}h/2}`, a relative force error :math:`\varepsilon` moves the
equilibrium gap by :math:`\delta h \approx 2\varepsilon/\kappa_{ie}`.

Cell averaging replaces the nodal value by its average over the node's share of
the surface, weighted by the node's linear hat function :math:`\phi_i`:

.. math:: \bar q_i = \frac{1}{w_i}\int_S \phi_i(y)\, q(y)\, dS(y),
          \qquad w_i = \tfrac13\sum_{T\ni i} A_T,

so that :math:`\sum_i w_i \bar q_i = \int_S q\,dS` whatever the mesh (the hats sum
to one), with the integral over the curved surface.  Each triangle is taken as the
6-node quadratic patch whose edge midpoints are lifted by the sagitta
:math:`(n_a - n_b)\cdot(x_a - x_b)/8` along the mean normal (exact to
:math:`O(L^4)` on a sphere; a flat triangle near the bottom of a sphere sits
:math:`L^2/8R` too high, which at :math:`\kappa_{ie} = 47` and level 3 changes
the local pressure by several percent), and integrated by a 3-point rule on
:math:`m^2` sub-triangles.  Only triangles whose lowest corner is within
:func:`pressure_reach` of the wall are sub-sampled; elsewhere the vertex value is
kept (the pressure there is below ``cutoff`` of its peak).

The patches are sampled in one numba pass over the triangles
(:mod:`vesiclekit.tri.correction_kernels`); the pressure itself is any numpy callable.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from vesiclekit.errors import check_int, check_number
from vesiclekit.tri.correction_kernels import hat_shares, near_wall_faces, patch_samples


def reference_rule(m: int):
    r"""Sample points and weights of the reference triangle :math:`u, v \ge 0, u + v \le 1`.

    The triangle is split into :math:`m^2` equal sub-triangles, each with the 3-point
    rule at :math:`(2/3, 1/6, 1/6)` (exact for quadratics); the weights sum to 1/2,
    the reference area.  Returns ``(u, v, weights)``, each of length :math:`3m^2`.
    """
    return _reference_rule(check_int("m", m, ge=1, le=256))


@lru_cache(maxsize=8)
def _reference_rule(m: int):
    """:func:`reference_rule` for a checked ``m``, made once per ``m`` (read-only arrays)."""
    us, vs = [], []
    a, b = 2.0 / 3.0, 1.0 / 6.0
    for iu in range(m):
        for iv in range(m - iu):
            # upright sub-triangle (iu, iv), (iu+1, iv), (iu, iv+1)
            for du, dv in ((a, b), (b, a), (b, b)):
                us.append(iu + du)
                vs.append(iv + dv)
            if iv < m - iu - 1:
                # inverted sub-triangle (iu+1, iv+1), (iu, iv+1), (iu+1, iv)
                for du, dv in ((1 - a, 1 - b), (1 - b, 1 - a), (1 - b, 1 - b)):
                    us.append(iu + du)
                    vs.append(iv + dv)
    u = np.array(us) / m
    v = np.array(vs) / m
    w = np.full(u.size, 1.0 / (2.0 * m * m) / 3.0)
    # cached and shared: read-only
    for a in (u, v, w):
        a.flags.writeable = False
    return u, v, w


def curved_patch_samples(points, normals, faces, m: int = 6):
    r"""Points, outward normals and area weights of the curved 6-node patches of ``faces``.

    Parameters
    ----------
    points, normals : (N, 3) arrays
        Node positions and outward unit normals.
    faces : (T, 3) int array
        The triangles to sample (outward orientation, as :class:`TriMesh` faces).
    m : int
        Sub-divisions per edge.

    Returns
    -------
    y : (T, S, 3) sample positions, S = 3 m^2
    n : (T, S, 3) unit normals of the patch at the samples
    w : (T, S) area weights (:math:`\sum_s w_{Ts} \approx` patch area)
    hats : (S, 3) the linear hat functions of the three corners at the samples
    """
    u, v, ws = reference_rule(m)
    # one numba pass over the faces (the shape functions at the samples, their
    # derivatives, the cross product): a few dozen faces near the wall per call
    y, n, jac = patch_samples(np.ascontiguousarray(points, dtype=float),
                              np.ascontiguousarray(normals, dtype=float),
                              np.ascontiguousarray(faces, dtype=np.int64), u, v)
    return y, n, jac * ws[None, :], _hats(m)


@lru_cache(maxsize=8)
def _hats(m: int) -> np.ndarray:
    """The linear hats (S, 3) of the corners at :func:`reference_rule`'s samples (read-only)."""
    u, v, _ = reference_rule(m)
    hats = np.ascontiguousarray(np.stack([1.0 - u - v, u, v], axis=1))
    hats.flags.writeable = False
    return hats


def pressure_reach(kappa_ie: float, cutoff: float = 1e-12) -> float:
    r"""Height below which :math:`p(h)/p(0) > ` ``cutoff``: :math:`(2/\kappa_{ie})\ln(2/\mathrm{cutoff})`."""
    kappa_ie = check_number("kappa_ie", kappa_ie, gt=0)
    cutoff = check_number("cutoff", cutoff, gt=0, lt=1)
    return 2.0 / kappa_ie * math.log(2.0 / cutoff)


def cell_averaged(points, normals, faces, weights, values, func, *, reach: float = math.inf,
                  m: int = 6, interpolate=None):
    r"""Hat-weighted cell averages :math:`\bar q_i = \frac1{w_i}\int\phi_i\,q\,dS` of
    ``q = func(y, n)`` on the curved surface, near the wall.

    Parameters
    ----------
    points, normals : (N, 3)
    faces : (T, 3)
    weights : (N,) vertex-rule weights :math:`w_i` (one third of the flat triangle areas)
    values : (N,) the nodal values :math:`q(x_i)`; kept at nodes none of whose
        triangles is sub-sampled
    func : callable ``(y, n) -> q`` on arrays of positions and normals (..., 3)
    reach : float
        Sub-sample only the triangles whose lowest corner is below this height.
    m : int
        Sub-divisions per triangle edge.

    Returns
    -------
    (N,) array: the nodal values with every node of a sub-sampled triangle replaced
    by its cell average.
    """
    points = np.asarray(points, dtype=float)
    normals = np.asarray(normals, dtype=float)
    faces = np.ascontiguousarray(faces, dtype=np.int64)
    out = np.array(values, dtype=float, copy=True)
    # the triangles whose lowest corner is below reach, and every triangle around a node
    # whose value is replaced (its cell average integrates them all)
    sel, touched = near_wall_faces(np.ascontiguousarray(points[:, 2]), faces, float(reach))
    if sel.size == 0:
        return out
    f = faces[sel]
    y, n, w, hats = curved_patch_samples(points, normals, f, m)
    if interpolate is None:
        q = func(y, n)
    else:
        # the linear interpolant of the nodal field, passed on to func
        vals = np.asarray(interpolate, dtype=float)[f]
        q = func(y, n, vals @ hats.T)
    acc = hat_shares(f, np.ascontiguousarray(q * w), hats, points.shape[0])
    out[touched] = acc[touched] / np.asarray(weights, dtype=float)[touched]
    return out


def electrostatic_normal_traction(geom, psi_ie: float, kappa_ie: float, *, m: int = 4,
                                  cutoff: float = 1e-6, vertical: bool = True) -> np.ndarray:
    r"""Cell-averaged normal electrostatic traction :math:`\overline{p(h)\,n_z}` at the nodes.

    The ``mode = "normal"`` traction is :math:`p(h)\,n_z\,\mathbf n`; this returns the
    scalar :math:`q_{el,i} = \frac1{w_i}\int\phi_i\,p(h)\,n_z\,dS` in place of the
    vertex value :math:`p(h_i)\,n_{z,i}` (:func:`vesiclekit.physics.tractions.membrane_traction`),
    so that the net vertical push :math:`\sum_i w_i q_{el,i} n_{z,i}` is the surface
    integral :math:`\int p\,n_z^2\,dS` up to the variation of :math:`n_z` across a cell.

    Parameters
    ----------
    geom : vesiclekit.tri.geometry.SurfaceGeometry
        ``points``, ``normals``, ``weights`` and ``mesh.faces``.
    psi_ie, kappa_ie : float
        The pressure's strength and inverse range (:class:`vesiclekit.scene.Electrostatics`).
    m : int
        Sub-divisions per triangle edge (4: 48 samples per triangle; 8 changes the push on a sphere by 1e-7).
    cutoff : float
        Triangles whose lowest corner feels less than this fraction of the contact
        pressure keep the vertex value.
    """
    from vesiclekit.physics.electrostatics import derjaguin_kernel
    return film_normal_traction(geom, lambda h: derjaguin_kernel(h, psi_ie, kappa_ie),
                                pressure_reach(kappa_ie, cutoff), m=m, vertical=vertical)


def film_normal_traction(geom, pressure, reach: float, *, m: int = 4,
                         vertical: bool = True) -> np.ndarray:
    r"""Cell-averaged normal traction :math:`\overline{p(h)\,n_z}` of a force whose
    traction is :math:`p(h)\,n_z\,\mathbf n` (:func:`electrostatic_normal_traction`'s
    rule for any such pressure).

    Parameters
    ----------
    geom : vesiclekit.tri.geometry.SurfaceGeometry
    pressure : callable
        :math:`p(h)`, elementwise on an array of heights.
    reach : float
        Triangles whose lowest corner is above this height keep the vertex value.
    m, vertical :
        As :func:`electrostatic_normal_traction`.
    """
    pts, nrm = geom.points, geom.normals
    vertex = pressure(pts[:, 2]) * nrm[:, 2]

    def q(y, n, nz_h=None):
        qy = pressure(y[..., 2]) * n[..., 2]
        if nz_h is None:
            return qy
        # p n_z^2 / n_z,h: the nodes' n_z,i times their hats sum to n_z,h, so the discrete
        # vertical push sum_i w_i q_i n_z,i is the integral of p n_z^2.  Where the
        # membrane is steep (|n_z| < 0.3, p below 1e-6 of its peak on a sphere) the ratio
        # would be ill-conditioned and is not used
        ratio = np.where(np.abs(n[..., 2]) > 0.3, n[..., 2] / np.where(
            np.abs(nz_h) > 0.1, nz_h, 1.0), 1.0)
        return qy * np.clip(ratio, 0.5, 2.0)
    return cell_averaged(pts, nrm, geom.mesh.faces, geom.weights, vertex, q,
                         reach=reach, m=m,
                         interpolate=nrm[:, 2] if vertical else None)


def curved_cell_areas(points, normals, faces, m: int = 2) -> np.ndarray:
    r"""Areas :math:`w'_i = \int_S \phi_i\,dS` of the nodes' shares of the curved surface.

    The same curved 6-node patches as :func:`curved_patch_samples`.  The vertex rule's
    flat weights :math:`w_i = \frac13\sum_T A_T` fall short of these by the flat
    triangles' area deficit, :math:`O(\ell^2)` (0.48% on the level-3 icosphere);
    :math:`\sum_i w'_i` is the area of the smooth surface to :math:`O(\ell^4)`
    (1.5e-5 relative at level 3).  ``m = 2`` (12 points per triangle) integrates the
    quadratic patch's area element to well below that.
    """
    points = np.asarray(points, dtype=float)
    faces = np.asarray(faces)
    _, _, w, hats = curved_patch_samples(points, np.asarray(normals, dtype=float), faces, m)
    out = np.zeros(points.shape[0])
    share = w @ hats                             # (T, 3): each corner's share
    for k in range(3):
        out += np.bincount(faces[:, k], weights=share[:, k], minlength=out.size)
    return out
