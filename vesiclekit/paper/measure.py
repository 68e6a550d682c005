r"""The experiment's measurements, applied to simulated shapes.

Two estimates the paper's experiments make from images, done here on the
simulated membrane so that their bias against the true values can be seen:

* :func:`spim_gap` -- the light-sheet (SPIM) gap: half the distance between the
  centroid of the vesicle's image and that of its mirror image in the glass,
  minus the vesicle's radius.  The mirror image of a point at height z is at
  -z, so half the distance between the centroids is the height
  :math:`\bar z` of the image's centroid, and

  .. math:: h_{SPIM} = \bar z - R,

  with R the radius read off the image (half its largest width) or the
  undeformed :math:`R_0`.  A vesicle that flattens against the wall has its
  centroid lower and its width larger than a sphere resting at the same gap,
  so the estimate falls short of the true gap.

* :func:`fit_contour` -- the confocal contour fit (the paper's Eq. 1): in polar
  coordinates centred on the plane of largest width,

  .. math:: r(\theta) = s\,(1 + \sin^2\tfrac{\theta}{2})^{\alpha}
                        (1 + \cos^2\tfrac{\theta}{2})^{\beta},

  fitted by least squares with Nelder-Mead (``scipy.optimize.minimize``); the
  area strain follows from the fitted surface of revolution as its area over
  that of the sphere of the same volume, minus one.  (The paper's Eq. 1 has no
  scale; ``s`` is the radius unit of the image.)  :math:`\theta` runs from the
  bottom (wall side, :math:`\theta = 0`) to the top.

Shapes are meridians: ``(z, r)`` arrays from :meth:`outline`, built from either
solver's saved shape (axi: the meridian nodes (height, distance from axis),
spectrally resampled; 3D: the vertices, folded about the vertical axis through
their centroid).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError, check_int


def outline(shape, solver: str = "axi", n: int = 4001) -> np.ndarray:
    """The membrane's meridian as ``(n, 2)`` columns (height z, distance r from the axis),
    from the bottom pole to the top.

    Parameters
    ----------
    shape : array
        A saved shape: axi ``(N, 2)`` (height, sigma); 3D ``(N, 3)`` vertices.
    solver : {"axi", "3d"}
    n : int
        Points on the returned meridian (the excess area is a small difference of
        polygon quadratures, whose error falls like 1/n^2: keep n large).
    """
    check_int("n", n, ge=9)
    p = np.asarray(shape, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if solver == "axi":
        from ..axi.meridian import Meridian
        m = Meridian(p)
        pts = m.evaluate(np.linspace(0.0, math.pi, n))
        z, r = pts[:, 0], np.abs(pts[:, 1])
        if z[0] > z[-1]:
            z, r = z[::-1], r[::-1]
        return np.column_stack([z, r])
    if solver != "3d":
        raise ParameterError(f"solver = {solver!r}: must be 'axi' or '3d'")
    c = p.mean(axis=0)
    r = np.hypot(p[:, 0] - c[0], p[:, 1] - c[1])
    dz = p[:, 2] - c[2]
    # the outermost vertex in each polar-angle bin about the centroid
    ang = np.arctan2(r, -dz)                       # 0 at the bottom, pi at the top
    rho = np.hypot(r, dz)
    bins = np.linspace(0.0, math.pi, min(n, max(9, int(np.sqrt(len(p))) * 2)) + 1)
    k = np.clip(np.digitize(ang, bins) - 1, 0, len(bins) - 2)
    th, rr = [], []
    for b in range(len(bins) - 1):
        sel = k == b
        if np.any(sel):
            j = np.argmax(rho[sel])
            th.append(ang[sel][j])
            rr.append(rho[sel][j])
    th, rr = np.array(th), np.array(rr)
    t = np.linspace(0.0, math.pi, n)
    rho_t = np.interp(t, th, rr)
    return np.column_stack([c[2] - rho_t * np.cos(t), rho_t * np.sin(t)])


def _ring_centroid(z, r):
    """Centroid height of the cross-section's outline (the bright membrane in the image)."""
    ds = np.hypot(np.diff(z), np.diff(r))
    zm = 0.5 * (z[1:] + z[:-1])
    return float(np.sum(zm * ds) / np.sum(ds))


def _area_centroid(z, r):
    """Centroid height of the filled cross-section (both halves: the same height)."""
    # half-section polygon (axis segment closes it): shoelace over (r, z)
    x = np.concatenate([r, [0.0]])
    y = np.concatenate([z, [z[0]]])
    cross = x[:-1] * y[1:] - x[1:] * y[:-1]
    area = 0.5 * np.sum(cross)
    return float(np.sum((y[:-1] + y[1:]) * cross) / (6.0 * area))


def spim_gap(meridian, R0: float = 1.0, image: str = "membrane") -> dict:
    r"""The SPIM gap estimate of one shape, against its true gap.

    Parameters
    ----------
    meridian : array (n, 2)
        From :func:`outline` (height z, distance r), in R0.
    R0 : float
        The undeformed radius (1 in the dimensionless units).
    image : {"membrane", "filled"}
        What the image shows: the labelled membrane (its outline; the default)
        or a filled section.

    Returns
    -------
    dict
        ``true_gap`` (lowest membrane height), ``centroid`` (:math:`\bar z`),
        ``apparent_radius`` (half the largest width), ``spim_gap``
        (:math:`\bar z` minus the apparent radius) and ``spim_gap_R0``
        (:math:`\bar z - R_0`).
    """
    z, r = np.asarray(meridian, dtype=float).T
    zc = _ring_centroid(z, r) if image == "membrane" else _area_centroid(z, r)
    ra = float(np.max(r))
    return {"true_gap": float(np.min(z)), "centroid": zc, "apparent_radius": ra,
            "spim_gap": zc - ra, "spim_gap_R0": zc - R0}


def contour_model(theta, s, alpha, beta):
    r"""The paper's Eq. 1 contour, :math:`s(1+\sin^2\frac\theta2)^\alpha(1+\cos^2\frac\theta2)^\beta`."""
    theta = np.asarray(theta, dtype=float)
    return (s * (1.0 + np.sin(0.5 * theta) ** 2) ** alpha
            * (1.0 + np.cos(0.5 * theta) ** 2) ** beta)


def revolution_area_volume(theta, rho):
    r"""Area and volume of the surface of revolution of the polar curve :math:`\rho(\theta)`,
    :math:`\theta \in [0, \pi]` from the axis: :math:`V = \frac{2\pi}{3}\int\rho^3\sin\theta\,d\theta`,
    :math:`A = 2\pi\int \rho\sin\theta\,\sqrt{\rho^2 + \rho'^2}\,d\theta`."""
    x = rho * np.sin(theta)
    z = rho * np.cos(theta)
    ds = np.hypot(np.diff(x), np.diff(z))
    area = 2.0 * math.pi * np.sum(0.5 * (x[1:] + x[:-1]) * ds)
    f = rho**3 * np.sin(theta)
    volume = 2.0 * math.pi / 3.0 * np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(theta))
    return float(area), float(volume)


def excess_area(area: float, volume: float) -> float:
    """Area over that of the sphere of the same volume, minus one (the strain from a
    sphere of unchanged volume)."""
    return float(area) / (4.0 * math.pi * (3.0 * volume / (4.0 * math.pi)) ** (2.0 / 3.0)) - 1.0


def fit_contour(meridian, planes: int = 41) -> dict:
    r"""Fit the paper's Eq. 1 to a meridian sampled at ``planes`` equally spaced heights
    (the confocal stack) and return the fitted strain.

    Returns
    -------
    dict
        ``s, alpha, beta`` (the fit), ``rms`` (RMS radial residual, R0),
        ``fit_strain`` (excess area of the fitted surface), ``outline_strain``
        (the same measure on the true meridian), ``centre_height`` (the plane
        of largest width), ``success``.
    """
    from scipy.optimize import minimize
    check_int("planes", planes, ge=7)
    z, r = np.asarray(meridian, dtype=float).T
    # equally spaced planes through the vesicle (the meridian is single-valued in z)
    order = np.argsort(z)
    zs, rs = z[order], r[order]
    zp = np.linspace(zs[0], zs[-1], planes)
    rp = np.interp(zp, zs, rs)
    zm = float(zp[np.argmax(rp)])
    theta = np.arctan2(rp, zm - zp)            # 0 at the bottom pole
    rho = np.hypot(rp, zp - zm)

    def cost(q):
        return float(np.sum((rho - contour_model(theta, *q)) ** 2))
    q0 = np.array([float(np.mean(rho)), 0.0, 0.0])
    res = minimize(cost, q0, method="Nelder-Mead",
                   options={"xatol": 1e-10, "fatol": 1e-16, "maxiter": 20000, "maxfev": 40000})
    s, alpha, beta = (float(v) for v in res.x)
    th = np.linspace(0.0, math.pi, 8001)
    A, V = revolution_area_volume(th, contour_model(th, s, alpha, beta))
    # the true meridian's own excess area, by the same quadrature
    ds = np.hypot(np.diff(z), np.diff(r))
    A_true = 2.0 * math.pi * np.sum(0.5 * (r[1:] + r[:-1]) * ds)
    V_true = abs(math.pi * np.sum(0.25 * (r[1:] + r[:-1]) ** 2 * np.diff(z)))
    return {"s": s, "alpha": alpha, "beta": beta,
            "rms": math.sqrt(res.fun / len(rho)), "fit_strain": excess_area(A, V),
            "outline_strain": float(excess_area(A_true, V_true)), "centre_height": zm,
            "success": bool(res.success)}


def measure_run(run_dir, solver: str = "axi") -> dict:
    """SPIM gap and Eq. 1 fit of the last saved shape of a run folder."""
    from pathlib import Path
    from ..dynamics.trajectory import Trajectory
    traj = Trajectory.load(Path(run_dir) / "trajectory.npz")
    shapes = traj.shapes
    if len(shapes) == 0:
        raise ParameterError(f"{run_dir} has no saved shape")
    last = shapes[-1]
    sizes = traj.shape_sizes
    if len(sizes):
        last = last[: int(sizes[-1])]
    m = outline(last, solver)
    out = spim_gap(m)
    out.update(fit_contour(m))
    return out
