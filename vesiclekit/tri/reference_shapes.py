r"""Exact curvatures of surfaces of revolution, and an irregular test mesh.

The references the discrete geometry of :mod:`vesiclekit.tri.geometry` is measured
against: :func:`spheroid_curvatures` (closed form), :func:`revolution_curvatures`
(any meridian, spectral derivatives) and :func:`jittered_spheroid` (a spheroid mesh
with tangentially displaced nodes, and its exact curvatures).  Sign convention as
in :mod:`vesiclekit.tri.geometry`: outward normal, :math:`H > 0` on a sphere.
"""
from __future__ import annotations

import numpy as np

from vesiclekit.errors import check_int

__all__ = ["spheroid_curvatures", "jittered_spheroid", "revolution_curvatures"]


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
