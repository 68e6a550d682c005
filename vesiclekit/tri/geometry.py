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

The compiled loops are in :mod:`vesiclekit.tri.geometry_kernels` (the face pass
and the cotangent Laplacian) and :mod:`vesiclekit.tri.jet_kernels` (the jet fits);
the exact references for surfaces of revolution (:func:`spheroid_curvatures`,
:func:`revolution_curvatures`) and the irregular test mesh
(:func:`jittered_spheroid`) are in :mod:`vesiclekit.tri.reference_shapes` and
importable from here.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from vesiclekit.errors import ParameterError, check_choice, check_int
from vesiclekit.tri.geometry_kernels import cotan_laplacian, face_pass, unit_rows
from vesiclekit.tri.jet_kernels import apply_stencil, jet_laplacian, jet_surface
from vesiclekit.tri.reference_shapes import (jittered_spheroid, revolution_curvatures,
                                             spheroid_curvatures)

__all__ = ["SurfaceGeometry", "surface_geometry", "bending_traction", "METHODS",
           "bending_energy", "spheroid_curvatures", "revolution_curvatures",
           "jittered_spheroid"]

#: Names accepted by ``method``.
METHODS = ("jet", "meyer", "jet-cotan")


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

        ``"jet"``: the fitted stencil of :func:`~vesiclekit.tri.jet_kernels.jet_surface` (or, with a different fit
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
                     laplacian_rings: int | None = None, passes: int = 1,
                     partial=None) -> SurfaceGeometry:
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
    partial : (SurfaceGeometry, int array) or None
        ``(base, nodes)``, "jet-cotan" only: fit the jet at ``nodes`` alone and take the
        normals, H and K of every other vertex from ``base``, a geometry of the same
        mesh whose ``rings``-neighbourhoods of those vertices are unchanged (the
        Jacobian's coloured differences displace a few nodes at a time,
        :func:`vesiclekit.tri.implicit.traction_linearisation`).  The result is the full
        computation's to the last bit.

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
    cot, _, mixed, third, angle_sum, nsum, lapx, vol6, mom24 = face_pass(
        x, mesh.faces, mesh.n_vertices)
    area = float(third.sum())
    volume = vol6 / 6.0
    centroid = mom24 / (4.0 * vol6)
    n_area = unit_rows(nsum)
    def cotan(f):
        return cotan_laplacian(mesh.faces, cot, mixed, f)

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
        if partial is not None and method == "jet-cotan":
            base, nodes = partial
            normals, H, K, frames, jet, stencil = jet_surface(
                x, ptr, idx, n_area, degree, passes, False, np.asarray(nodes, dtype=np.int64))
            keep = np.ones(x.shape[0], dtype=bool)
            keep[nodes] = False
            normals[keep], H[keep], K[keep] = base.normals[keep], base.H[keep], base.K[keep]
        else:
            normals, H, K, frames, jet, stencil = jet_surface(
                x, ptr, idx, n_area, degree, passes, method == "jet",
                np.arange(x.shape[0], dtype=np.int64))
        if method == "jet" and laplacian_degree == degree and laplacian_rings == rings:
            # the fit of H over the height fit's own points is a precomputed stencil
            def laplacian(f):
                return apply_stencil(ptr, idx, stencil, f)
        elif method == "jet":
            lptr, lidx = mesh.ring(laplacian_rings)

            def laplacian(f):
                return jet_laplacian(x, lptr, lidx, frames, jet, f, laplacian_degree)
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
