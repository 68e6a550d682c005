"""Widget callbacks for the lessons: plain functions first, widgets second.

Each ``*_panel`` function takes ordinary keyword arguments, computes with the
library, draws, and returns the numbers it showed, so a notebook (and the test
run) can call it once at its defaults.  ``explore_*`` wraps a panel in
ipywidgets sliders; it imports ipywidgets only when called.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import VesiclekitError
from .units import PhysicalParameters
from .physics.electrostatics import rigid_sphere_equilibrium_gap
from . import plot


#: Debye lengths a slider offers (nm): the paper's 5.5 nm (3 mM NaCl), 214 nm (calcein
#: counterions) and about 300 nm (no salt added) are among them.
DEBYE_CHOICES_NM = (1.0, 2.0, 5.5, 10.0, 20.0, 50.0, 100.0, 150.0, 214.0, 300.0, 500.0, 1000.0)

#: Below this kappa R0 the Derjaguin approximation (a sphere seen as a stack of flat
#: rings, each feeling the pressure between two planes) is no longer a good description.
DERJAGUIN_MIN_KAPPA_R0 = 20.0


def validity_warnings(params) -> list:
    """Plain-language warnings where the model leaves its validity for these parameters.

    * ``kappa R0`` not >> 1: the Debye layer is not thin next to the vesicle, the
      Derjaguin approximation the solvers use fails (lesson 4 measures by how much);
    * a rigid sphere's resting gap above half a radius: the electrostatics would hold the
      vesicle so far off that its shape near the glass is no longer a small perturbation.
    """
    out = []
    if params.debye_length is not None and params.kappa_ie < DERJAGUIN_MIN_KAPPA_R0:
        out.append(f"warning: kappa R0 = {params.kappa_ie:.3g} is not >> 1 (Debye length "
                   f"{params.debye_length * 1e9:.3g} nm against R0 = {params.radius * 1e6:.3g} um): "
                   "the Derjaguin approximation of the model is not valid here")
    return out


def groups_panel(radius_um=10.0, debye_nm=214.0, kappa_kT=40.0, delta_rho=35.0, show=True):
    """The dimensionless groups of one experiment, and the pressure they imply.

    Returns the groups (``PhysicalParameters.groups()``) plus the gap at which the
    electrostatics would hold an undeformed sphere (``rigid_gap``, in R0 and um) and
    ``warnings`` (:func:`validity_warnings`).  The left figure is the pressure against the
    gap, the right one the groups against the radius at this kappa_b, drho and Debye length.
    """
    from .physics.electrostatics import derjaguin_pressure
    from . import plot_physics
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm, kappa_kT=kappa_kT,
                                     delta_rho=delta_rho)
    out = p.groups()
    try:
        out["rigid_gap"] = rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie)
        out["rigid_gap_um"] = p.gap_um(out["rigid_gap"])
    except ValueError:
        out["rigid_gap"] = out["rigid_gap_um"] = float("nan")
    out["warnings"] = validity_warnings(p)
    if math.isfinite(out["rigid_gap"]) and out["rigid_gap"] > 0.5:
        out["warnings"].append(f"warning: a rigid sphere would rest {out['rigid_gap']:.2g} R0 "
                               "above the glass: the electrostatics outweighs gravity so far "
                               "that the vesicle hardly feels the wall")
    if show:
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
        g = out["rigid_gap"]
        gmax = max(0.05, min(1.0, 3 * g)) if math.isfinite(g) else 0.5
        h = np.linspace(0.0, gmax, 300)
        scale = p.kappa_b / p.radius ** 3            # Pa per unit of kappa_b/R0^3
        plot_physics.plot_pressure_vs_gap(
            a1, h * p.radius * 1e6,
            {f"electrostatic, Debye length {p.debye_length * 1e9:.3g} nm":
             derjaguin_pressure(h, p.psi_ie, p.kappa_ie) * scale},
            rest_gap_um=p.gap_um(g) if math.isfinite(g) else None)
        plot_physics.plot_groups_vs_radius(a2, debye_nm=debye_nm, kappa_kT=kappa_kT,
                                           delta_rho=delta_rho, mark_um=radius_um)
        plt.tight_layout()
        plt.show()
        print(f"g0 = {p.g0:.4g}, kappa R0 = {p.kappa_ie:.4g}, psi_ie = {p.psi_ie:.4g}, "
              f"K_ext = {p.K_ext:.3g}; an undeformed sphere would rest at a gap of "
              f"{out['rigid_gap_um']:.3g} um")
        for line in out["warnings"]:
            print(line)
    return out


def strain_tension_curves(kappa_kT=40.0, K_A=0.2, radius_um=10.0, c=0.1, spectrum=False,
                          Sigma=None):
    r"""The Evans-Rawicz law and its parts on a grid of reduced tensions.

    Returns ``Sigma``, ``evans_rawicz`` (the full law of
    :func:`vesiclekit.physics.tension.evans_rawicz_strain`), ``entropic``
    (:math:`\ln(1 + c\Sigma A)/(8\pi\bar\kappa)`), ``direct`` (:math:`\Sigma/K_{ext}`),
    ``K_ext`` (:math:`K_A R_0^2/\kappa_b`), ``crossover``
    (:math:`\Sigma^* = K_{ext}/(8\pi\bar\kappa)`, where the two slopes
    :math:`d\alpha/d\ln\Sigma` are equal) and ``crossover_N_per_m`` (:math:`\sigma^*`);
    with ``spectrum``, also the strain the undulation spectrum releases
    (:func:`released_strain`).
    """
    from .physics.tension import evans_rawicz_strain
    p = PhysicalParameters.from_user(radius_um=radius_um, kappa_kT=kappa_kT, K_A=K_A)
    s = np.logspace(-2, 10, 300) if Sigma is None else np.asarray(Sigma, dtype=float)
    area = 4.0 * math.pi
    out = {"Sigma": s, "K_ext": p.K_ext,
           "evans_rawicz": evans_rawicz_strain(s, area, kappa_kT, c, p.K_ext),
           "entropic": np.log1p(c * s * area) / (8 * math.pi * kappa_kT),
           "direct": s / p.K_ext,
           "crossover": p.K_ext / (8 * math.pi * kappa_kT)}
    out["crossover_N_per_m"] = out["crossover"] * p.kappa_b / p.radius ** 2
    if spectrum:
        out["spectrum"] = released_strain(s, kappa_kT)
    return out


def tension_panel(kappa_kT=40.0, K_A=0.2, radius_um=10.0, c=0.1, show=True):
    """The Evans-Rawicz law for one bending rigidity and stretching modulus, with
    K_ext = K_A R0^2 / kappa_b recomputed from them.

    Returns ``K_ext``, the crossover tension (reduced and in N/m) and the strain at
    Sigma = 1, 100, 1e4.
    """
    from .physics.tension import evans_rawicz_strain
    from . import plot_physics
    law = strain_tension_curves(kappa_kT, K_A, radius_um, c)
    out = {"K_ext": law["K_ext"], "crossover": law["crossover"],
           "crossover_N_per_m": law["crossover_N_per_m"]}
    out.update({f"strain_at_{s:g}": evans_rawicz_strain(s, kappa_kT=kappa_kT, c=c,
                                                         K_ext=law["K_ext"])
                for s in (1.0, 100.0, 1e4)})
    if show:
        import matplotlib.pyplot as plt
        plot_physics.plot_strain_vs_tension(None, law)
        plt.show()
        print(f"K_ext = {law['K_ext']:.3g}; undulations give way to stretching at "
              f"Sigma* = {law['crossover']:.3g} (sigma* = {law['crossover_N_per_m'] * 1e3:.3g} mN/m)")
    return out


def explore_groups():
    """Sliders for :func:`groups_panel` (the Debye slider offers :data:`DEBYE_CHOICES_NM`)."""
    import ipywidgets as w
    return w.interactive(groups_panel,
                         radius_um=w.SelectionSlider(options=[1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0,
                                                              20.0, 30.0, 50.0],
                                                     value=10.0, description="R0 (µm)"),
                         debye_nm=w.SelectionSlider(options=list(DEBYE_CHOICES_NM), value=214.0,
                                                    description="Debye (nm)"),
                         kappa_kT=w.FloatSlider(value=40, min=10, max=100, step=1,
                                                description="κ_b (kT)"),
                         delta_rho=w.FloatSlider(value=35, min=5, max=100, step=1,
                                                 description="Δρ (kg/m³)"),
                         show=w.fixed(True))


def _membrane_sliders():
    """The bending rigidity, stretching modulus and radius sliders of the tension and
    reservoir widgets."""
    import ipywidgets as w
    return {"kappa_kT": w.FloatSlider(value=40, min=10, max=100, step=1,
                                      description="κ_b (kT)"),
            "K_A": w.FloatSlider(value=0.2, min=0.05, max=1.0, step=0.05,
                                 description="K_A (N/m)"),
            "radius_um": w.SelectionSlider(options=[1.0, 2.0, 5.0, 10.0, 20.0, 50.0],
                                           value=10.0, description="R0 (µm)")}


def explore_tension():
    """Sliders for :func:`tension_panel`: bending rigidity, stretching modulus, radius."""
    import ipywidgets as w
    return w.interactive(tension_panel,
                         **_membrane_sliders(),
                         c=w.fixed(0.1), show=w.fixed(True))


# ============================================================ Lesson 3: curvature on a mesh
#: Quantities compared by the curvature helpers, in the order they are drawn.
CURVATURE_QUANTITIES = ("H", "K", "lap_H", "bending")


def _spheroid_case(aspect, level):
    """A spheroid mesh (equal volume, axis z), its nodes' parametric polar angle and the
    exact H, K, Lap_s H, bending traction there (:func:`vesiclekit.tri.geometry.spheroid_curvatures`)."""
    from .tri.mesh import spheroid, spheroid_axes, sphere_angles, icosphere
    from .tri.geometry import spheroid_curvatures
    a, c = spheroid_axes(aspect)
    mesh = spheroid(level, aspect)
    t, _ = sphere_angles(icosphere(level).vertices)   # the map keeps the parametric angle
    return mesh, t, spheroid_curvatures(a, c, t)


def relative_l2(value, exact, weights):
    r"""Relative L2 error on a surface, :math:`\sqrt{\sum_i (v_i - e_i)^2 w_i / \sum_i e_i^2 w_i}`,
    with the quadrature weights :math:`w_i` of the mesh (``geometry.weights``)."""
    value, exact, weights = (np.asarray(q, dtype=float) for q in (value, exact, weights))
    return float(np.sqrt(np.sum((value - exact) ** 2 * weights) / np.sum(exact ** 2 * weights)))


def convergence_order(h, err):
    r"""Observed order p of ``err ~ C h^p``: the slope of a least-squares line through
    :math:`(\ln h, \ln err)`.  Negative p means the error grows under refinement."""
    return float(np.polyfit(np.log(np.asarray(h, float)), np.log(np.asarray(err, float)), 1)[0])


def valence5_distance(mesh):
    """Graph distance (number of edges) from each vertex to the nearest valence-5 vertex.

    Breadth-first over the mesh adjacency, one ring per sweep (vectorised per ring).
    """
    adj = mesh.adjacency
    dist = np.full(mesh.n_vertices, -1, dtype=int)
    front = np.flatnonzero(mesh.valence == 5)
    dist[front] = 0
    k = 0
    while front.size and (dist < 0).any():
        k += 1
        nb = np.unique(adj[front].indices)
        front = nb[dist[nb] < 0]
        dist[front] = k
    return dist


def curvature_errors(aspect=1.5, levels=(1, 2, 3, 4), methods=("meyer", "jet")):
    """Relative L2 errors of H, K, Lap_s H and the bending traction on icosphere-mapped
    spheroids against the exact values, for each method of
    :func:`vesiclekit.tri.geometry.surface_geometry`.

    Parameters
    ----------
    aspect : float
        Polar over equatorial semi-axis c/a (> 1 prolate, < 1 oblate, 1 sphere: then
        Lap_s H = 0 exactly and its *absolute* RMS error is returned instead).
    levels : sequence of int
        Icosphere refinement levels.
    methods : sequence of str
        Estimator names (``"meyer"`` the paper's, ``"jet"`` the library's default).

    Returns
    -------
    dict
        ``levels``, ``n_vertices``, ``h`` (mean edge length), and for each method a dict
        quantity -> list of errors, plus ``orders``: method -> quantity -> fitted order.
    """
    from .tri.geometry import surface_geometry
    out = {"aspect": float(aspect), "levels": list(levels), "n_vertices": [], "h": []}
    for m in methods:
        out[m] = {q: [] for q in CURVATURE_QUANTITIES}
    for lv in levels:
        mesh, _, ex = _spheroid_case(aspect, lv)
        out["n_vertices"].append(mesh.n_vertices)
        out["h"].append(float(mesh.edge_lengths().mean()))
        for m in methods:
            g = surface_geometry(mesh, m)
            got = {"H": g.H, "K": g.K, "lap_H": g.lap_H, "bending": g.bending()}
            for q in CURVATURE_QUANTITIES:
                if np.allclose(ex[q], 0.0):
                    err = float(np.sqrt(np.sum(got[q] ** 2 * g.weights) / g.area))
                else:
                    err = relative_l2(got[q], ex[q], g.weights)
                out[m][q].append(err)
    out["orders"] = {m: {q: convergence_order(out["h"], out[m][q]) for q in CURVATURE_QUANTITIES}
                     for m in methods} if len(levels) > 1 else {}
    return out


def curvature_nodes(aspect=1.5, level=3, method="meyer", quantity="lap_H"):
    """Per-node absolute error of one quantity on a spheroid, with where each node sits.

    Returns
    -------
    dict
        ``mesh``, ``t`` (parametric polar angle, 0 at the top tip), ``error`` (N,),
        ``valence`` (N,), ``distance`` (edges to the nearest valence-5 node), ``worst``
        (index of the largest error) and ``mean_by_distance`` (mean error at distance
        0, 1, 2, ...).
    """
    from .tri.geometry import surface_geometry
    mesh, t, ex = _spheroid_case(aspect, level)
    g = surface_geometry(mesh, method)
    got = {"H": g.H, "K": g.K, "lap_H": g.lap_H, "bending": g.bending()}[quantity]
    err = np.abs(got - ex[quantity])
    dist = valence5_distance(mesh)
    return {"mesh": mesh, "t": t, "error": err, "valence": np.asarray(mesh.valence),
            "distance": dist, "worst": int(np.argmax(err)),
            "mean_by_distance": [float(err[dist == k].mean()) for k in range(dist.max() + 1)]}


def curvature_panel(aspect=1.5, level=3, show=True):
    """Bars of the relative L2 errors of H, K, Lap_s H and the bending traction at one
    aspect ratio and icosphere level, Meyer (the paper) against the default jet fit.

    Returns ``{"meyer": {quantity: error}, "jet": {...}, "n_vertices": N}``.
    """
    e = curvature_errors(aspect, (int(level),), ("meyer", "jet"))
    out = {m: {q: e[m][q][0] for q in CURVATURE_QUANTITIES} for m in ("meyer", "jet")}
    out["n_vertices"] = e["n_vertices"][0]
    if show:
        import matplotlib.pyplot as plt
        plot.plot_error_bars(None, out, title=f"spheroid c/a = {aspect:.2f}, level {int(level)} "
                                               f"({out['n_vertices']} nodes)")
        plt.show()
    return out


def explore_curvature():
    """Sliders for :func:`curvature_panel`: aspect ratio and icosphere level."""
    import ipywidgets as w
    return w.interactive(curvature_panel,
                         aspect=w.FloatSlider(value=1.5, min=0.5, max=2.0, step=0.05,
                                              description="c/a"),
                         level=w.IntSlider(value=3, min=1, max=5, description="level"),
                         show=w.fixed(True))


# ------------------------------------------------------------ Lesson 2: Helfrich bending
def _revolution_energy(meridian, dmeridian, n=400):
    r"""Exact Helfrich energy :math:`E/\kappa_b = 2\int H^2\,dS` of a surface of revolution
    (:func:`vesiclekit.tri.geometry.revolution_curvatures`), by Gauss-Legendre in the
    meridian parameter t in [0, pi]; ``dmeridian(t)`` gives (rho', z')."""
    from .tri.geometry import revolution_curvatures
    x, wq = np.polynomial.legendre.leggauss(n)
    t = 0.5 * math.pi * (x + 1.0)
    rho, _ = meridian(t)
    dr, dz = dmeridian(t)
    H = revolution_curvatures(meridian, t)["H"]
    dS = 2.0 * math.pi * rho * np.hypot(dr, dz)
    return float(0.5 * math.pi * np.sum(wq * 2.0 * H ** 2 * dS))


def exact_bending_energy(shape="spheroid", parameter=1.5):
    r"""Exact :math:`E/\kappa_b = 2\int H^2\,dS` of the unit-volume-equivalent spheroid of
    axis ratio ``parameter`` (c/a) or of the peanut of depth ``parameter``
    (:func:`vesiclekit.tri.mesh.peanut_meridian`); a sphere (``"sphere"``) gives 8 pi."""
    from .tri.mesh import spheroid_axes, peanut_meridian
    if shape == "sphere":
        return 8.0 * math.pi
    if shape == "spheroid":
        a, c = spheroid_axes(parameter)
        return _revolution_energy(lambda t: (a * np.sin(t), c * np.cos(t)),
                                  lambda t: (a * np.cos(t), -c * np.sin(t)))
    if shape == "peanut":
        d = parameter

        def dmer(t):
            r, dr = 1.0 - d * np.sin(t) ** 2, -2.0 * d * np.sin(t) * np.cos(t)
            return dr * np.sin(t) + r * np.cos(t), dr * np.cos(t) - r * np.sin(t)
        return _revolution_energy(peanut_meridian(d), dmer)
    raise ValueError(f"shape = {shape!r} is not one of 'sphere', 'spheroid', 'peanut'")


def _shape_mesh(shape, parameter, level):
    from .tri.mesh import icosphere, spheroid, peanut
    return {"sphere": lambda: icosphere(level), "spheroid": lambda: spheroid(level, parameter),
            "peanut": lambda: peanut(level, parameter)}[shape]()


def bending_energy_table(levels=(2, 3, 4), methods=("meyer", "jet"),
                         shapes=(("sphere", 1.0), ("spheroid", 1.5), ("peanut", 0.45))):
    """Discrete Helfrich energies (:func:`vesiclekit.tri.geometry.bending_energy`) of each
    shape at each level and method, with the exact value.

    Returns a list of dicts ``shape, parameter, level, n_vertices, method, energy, exact,
    rel_error``.
    """
    from .tri.geometry import bending_energy
    rows = []
    for shape, par in shapes:
        exact = exact_bending_energy(shape, par)
        for lv in levels:
            mesh = _shape_mesh(shape, par, lv)
            for m in methods:
                e = bending_energy(mesh, m)
                rows.append({"shape": shape, "parameter": par, "level": lv,
                             "n_vertices": mesh.n_vertices, "method": m, "energy": e,
                             "exact": exact, "rel_error": abs(e / exact - 1.0)})
    return rows


def first_variation(aspect=1.5, level=3, method="jet", step=1e-4):
    r"""The bending traction is minus the first variation of the Helfrich energy.

    Deform the equal-volume spheroid along its family, :math:`s \to s + ds` (s = c/a),
    with node velocity :math:`\partial\mathbf x/\partial s`.  Then

    .. math:: \frac{dE}{ds} = -\int q_b\, \frac{\partial\mathbf x}{\partial s}\cdot\mathbf n\, dS,

    with :math:`q_b = 2(\Delta_s H + 2H(H^2 - K))` (units :math:`\kappa_b`).

    Returns ``dE_ds`` (central difference of the exact energy), ``exact_work``
    (:math:`-\int q_b\,\delta x_n\,dS` with the exact traction, by quadrature) and
    ``mesh_work`` (the same sum on the mesh with ``method``'s traction and the trapezoidal
    weights).
    """
    from .tri.mesh import spheroid_axes, spheroid
    from .tri.geometry import spheroid_curvatures, surface_geometry
    dE = (exact_bending_energy("spheroid", aspect + step)
          - exact_bending_energy("spheroid", aspect - step)) / (2 * step)
    a, c = spheroid_axes(aspect)
    da, dc = -a / (3 * aspect), 2 * c / (3 * aspect)      # a = s^(-1/3), c = s^(2/3)
    x, wq = np.polynomial.legendre.leggauss(400)
    t = 0.5 * math.pi * (x + 1.0)
    D = np.sqrt(a ** 2 * np.cos(t) ** 2 + c ** 2 * np.sin(t) ** 2)
    dxn = (da * np.sin(t) * c * np.sin(t) + dc * np.cos(t) * a * np.cos(t)) / D
    qb = spheroid_curvatures(a, c, t)["bending"]
    exact_work = -0.5 * math.pi * float(np.sum(wq * qb * dxn * 2 * math.pi * a * np.sin(t) * D))
    h = 1e-4
    dx = (spheroid(level, aspect + h).vertices - spheroid(level, aspect - h).vertices) / (2 * h)
    g = surface_geometry(spheroid(level, aspect), method)
    mesh_work = -float(np.sum(g.bending() * np.einsum("ij,ij->i", dx, g.normals) * g.weights))
    return {"dE_ds": float(dE), "exact_work": exact_work, "mesh_work": mesh_work}


def laplacian_matrix(geometry):
    """The (N, N) matrix of a geometry's surface Laplacian (the operator that gives
    ``lap_H``), assembled column by column from ``geometry.laplace_beltrami``."""
    n = geometry.n
    L = np.empty((n, n))
    e = np.zeros(n)
    for j in range(n):
        e[j] = 1.0
        L[:, j] = geometry.laplace_beltrami(e)
        e[j] = 0.0
    return L


def laplacian_spectrum(level=3, method="jet", aspect=1.0):
    r"""Eigenvalues of the discrete surface Laplacian on an icosphere (or a spheroid of this
    aspect ratio) for one estimator.

    A surface Laplacian is negative semi-definite: every eigenvalue :math:`\le 0`, and on the
    unit sphere they are :math:`-l(l+1)`.  The bending flow contains :math:`-\Delta_s^2`-like
    terms, so a positive eigenvalue is a mesh mode that grows in a simulation.

    Returns ``n_vertices``, ``eigenvalues`` (complex, sorted by real part, largest first),
    ``n_positive`` (real part above 1e-8 of the spectral radius), ``largest`` (largest real
    part), ``mode`` (the real part of its eigenvector, None if nothing grows), ``mesh``, and ``low`` (the first
    nine eigenvalues after the zero one, -6 on the unit sphere).
    """
    from .tri.geometry import surface_geometry
    mesh = _shape_mesh("sphere" if aspect == 1.0 else "spheroid", aspect, int(level))
    g = surface_geometry(mesh, method)
    L = laplacian_matrix(g)
    ev = np.linalg.eigvals(L)
    ev = ev[np.argsort(-ev.real)]
    radius = float(np.abs(ev).max())
    pos = ev.real > 1e-8 * radius
    mode = None
    if pos.any():
        # the eigenvector of the fastest-growing mode by Arnoldi: cheaper than all of them
        from scipy.sparse.linalg import eigs
        mode = eigs(L, k=1, which="LR")[1][:, 0].real
    near_zero = np.argsort(np.abs(ev))[0]
    rest = np.delete(ev, near_zero)
    low = rest[np.argsort(np.abs(rest))][:9]
    return {"n_vertices": mesh.n_vertices, "eigenvalues": ev, "n_positive": int(pos.sum()),
            "largest": float(ev.real[0]), "mode": mode, "mesh": mesh,
            "low": low.real}


def spectrum_panel(method="jet", aspect=1.0, level=2, show=True):
    """Eigenvalues of one estimator's surface Laplacian on the icosphere (real against
    imaginary part); returns :func:`laplacian_spectrum`'s counts."""
    s = laplacian_spectrum(level, method, aspect)
    out = {"n_vertices": s["n_vertices"], "n_positive": s["n_positive"], "largest": s["largest"]}
    if show:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5.5, 3.5))
        ev = s["eigenvalues"]
        ax.plot(ev.real, ev.imag, ".", ms=4, label=f"{method}: {s['n_vertices']} eigenvalues")
        ax.plot(ev.real[ev.real > 0], ev.imag[ev.real > 0], "o", mfc="none", color="C3",
                label=f"{s['n_positive']} with positive real part (growing mesh modes)")
        ax.axvline(0, color="k", lw=0.6, label="stability limit (real part 0)")
        ax.set_xscale("symlog", linthresh=10)
        ax.set_xlabel(r"real part of the eigenvalue (units $1/R_0^2$)")
        ax.set_ylabel(r"imaginary part (units $1/R_0^2$)")
        ax.legend(frameon=False, fontsize=7)
        plt.tight_layout()
        plt.show()
        print(f"{method}, c/a = {aspect:g}, level {level} ({s['n_vertices']} nodes): {s['n_positive']} eigenvalues "
              f"with positive real part, largest {s['largest']:.3g}")
    return out


def explore_spectrum():
    """Laplacian estimator and spheroid aspect ratio for :func:`spectrum_panel`, on the
    level-2 mesh (162 nodes: the eigenvalues of the 642-node mesh take several seconds)."""
    import ipywidgets as w
    return w.interactive(spectrum_panel,
                         method=w.Dropdown(options=["jet", "jet-cotan", "meyer"], value="jet",
                                           description="Laplacian"),
                         aspect=w.FloatSlider(value=1.0, min=0.6, max=2.0, step=0.1,
                                              description="c/a"),
                         level=w.fixed(2), show=w.fixed(True))


# ------------------------------------------------------------ Lesson 3: the area reservoir
def undulation_spectrum(l, kappa_kT=40.0, Sigma=0.0):
    r"""Equipartition spectrum of a quasi-spherical vesicle,

    .. math:: \langle|u_{lm}|^2\rangle = \frac{k_BT}{\kappa_b\,(l-1)(l+2)\,(l(l+1) + \Sigma)},

    with :math:`r = R_0(1 + \sum u_{lm}Y_{lm})`, :math:`l \ge 2` (l = 0 is fixed by the
    volume, l = 1 is a translation)."""
    l = np.asarray(l, dtype=float)
    if np.any(l < 2):
        raise ValueError(f"l = {l.min():g} is out of range: modes start at l = 2")
    return 1.0 / (kappa_kT * (l - 1) * (l + 2) * (l * (l + 1) + Sigma))


def stored_excess_area(Sigma=0.0, kappa_kT=40.0, l_max=2000):
    r"""Excess area held in the undulations up to mode ``l_max`` (relative to
    :math:`4\pi R_0^2`), at fixed volume,

    .. math:: \alpha_{und} = \frac{1}{8\pi}\sum_{l,m}(l-1)(l+2)\langle|u_{lm}|^2\rangle
              = \frac{1}{8\pi\bar\kappa}\sum_{l=2}^{l_{max}}\frac{2l+1}{l(l+1)+\Sigma}.

    It grows like :math:`\ln l_{max}`: the cutoff is the membrane thickness."""
    l = np.arange(2, int(l_max) + 1, dtype=float)
    s = np.atleast_1d(np.asarray(Sigma, dtype=float))
    out = np.array([np.sum((2 * l + 1) / (l * (l + 1) + x)) for x in s]) / (8 * math.pi * kappa_kT)
    return float(out[0]) if np.ndim(Sigma) == 0 else out


def released_strain(Sigma, kappa_kT=40.0, l_cut=20000):
    r"""Strain pulled out of the undulations by a tension Sigma,
    :math:`\alpha_{und}(0) - \alpha_{und}(\Sigma)` with no mode cutoff,

    .. math:: \frac{1}{8\pi\bar\kappa}\sum_{l\ge2}\frac{(2l+1)\,\Sigma}{l(l+1)\,(l(l+1)+\Sigma)},

    summed to ``l_cut`` and the tail integrated, :math:`\ln(1 + \Sigma/l_{cut}^2)`.  For
    :math:`\Sigma \gg 6` it is :math:`\ln\Sigma/(8\pi\bar\kappa)` plus a constant: the
    Evans-Rawicz log."""
    l = np.arange(2, int(l_cut) + 1, dtype=float)
    q = l * (l + 1)
    s = np.atleast_1d(np.asarray(Sigma, dtype=float))
    out = np.array([np.sum((2 * l + 1) * x / (q * (q + x))) + math.log1p(x / l_cut ** 2)
                    for x in s]) / (8 * math.pi * kappa_kT)
    return float(out[0]) if np.ndim(Sigma) == 0 else out


def spectrum_log_constant(Sigma=1e6):
    r"""The constant C of :math:`8\pi\bar\kappa\,\alpha_{released} \to \ln\Sigma + C`
    (large Sigma), and the coefficient :math:`c = e^C/(4\pi)` it implies for
    :math:`\ln(1 + c\Sigma A)`, A = 4 pi."""
    C = 8 * math.pi * released_strain(Sigma, 1.0) - math.log(Sigma)
    return {"C": C, "c": math.exp(C) / (4 * math.pi)}


def reservoir_panel(kappa_kT=40.0, K_A=0.2, radius_um=10.0, run_point=None, show=True):
    """The undulation spectrum and the strain-tension law for one kappa_b and K_A.

    ``run_point`` = (Sigma, strain) of a run at rest is drawn on the law.  Returns
    ``K_ext``, ``crossover`` (reduced), ``crossover_N_per_m``, ``strain_at_run`` (the law's
    strain at the run's tension, if given) and ``crossover_mode`` (the mode number
    sqrt(Sigma*) below which the crossover tension flattens the spectrum).
    """
    from .physics.tension import evans_rawicz_strain
    from . import plot_physics
    law = strain_tension_curves(kappa_kT, K_A, radius_um, spectrum=True,
                                Sigma=np.logspace(-2, 10, 120))
    out = {"K_ext": law["K_ext"], "crossover": law["crossover"],
           "crossover_N_per_m": law["crossover_N_per_m"],
           "crossover_mode": math.sqrt(law["crossover"])}
    if run_point is not None:
        out["strain_at_run"] = evans_rawicz_strain(run_point[0], kappa_kT=kappa_kT,
                                                   K_ext=law["K_ext"])
    if show:
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
        l = np.arange(2, 3001)
        spectra = {rf"$\Sigma$ = {s:g}": (l, undulation_spectrum(l, kappa_kT, s))
                   for s in (0.0, 100.0, 1e4)}
        plot_physics.plot_undulation_spectrum(a1, spectra)
        plot_physics.plot_strain_vs_tension(a2, law, run_point)
        plt.tight_layout()
        plt.show()
        print(f"kappa_b = {kappa_kT:g} kT, K_A = {K_A:g} N/m, R0 = {radius_um:g} um: "
              f"K_ext = {law['K_ext']:.3g}, crossover Sigma* = {law['crossover']:.3g} "
              f"({law['crossover_N_per_m'] * 1e3:.3g} mN/m)")
    return out


def explore_reservoir(run_point=None):
    """Sliders for :func:`reservoir_panel`: kappa_b (kT), K_A (N/m), R0 (um)."""
    import ipywidgets as w
    return w.interactive(reservoir_panel,
                         **_membrane_sliders(),
                         run_point=w.fixed(run_point), show=w.fixed(True))


def reservoir_runs(radii_um=(5.0, 7.0, 10.0, 15.0), debye_nm=214.0, resolution=24):
    """Run the paper's charged vesicle of each radius to rest (axisymmetric model) and
    collect what the area reservoir did: ``g0``, ``tension`` (reduced Sigma),
    ``tension_N_per_m``, ``area_strain``, ``gap_um`` and ``status`` per radius.

    Each run starts at a centre height of 1.3 R0 (the rest state does not depend on it)
    and takes a few seconds at this resolution."""
    from .dynamics.simulate import simulate
    out = {k: [] for k in ("radius_um", "g0", "tension", "tension_N_per_m", "area_strain",
                           "gap_um", "status")}
    for r in radii_um:
        p = PhysicalParameters.from_user(radius_um=r, debye_nm=debye_nm)
        summary, _ = simulate(charged_scene(r, debye_nm, start_height=1.3), "axi",
                              resolution=resolution)
        out["radius_um"].append(float(r))
        out["g0"].append(p.g0)
        out["tension"].append(summary["tension"])
        out["tension_N_per_m"].append(summary["tension"] * p.kappa_b / p.radius ** 2)
        out["area_strain"].append(summary["area_strain"])
        out["gap_um"].append(summary["gap_um"])
        out["status"].append(summary["status"])
    return out

# ------------------------------------------------------------ Lesson 4: DLVO screening
#: Ion valences (cation, anion) of the electrolytes the lesson uses.
ELECTROLYTES = {"1:1": (1, 1), "2:1": (2, 1), "1:2": (1, 2), "2:2": (2, 2)}


def ionic_strength(salt_molar, electrolyte="1:1"):
    r"""Ionic strength :math:`I = \tfrac12\sum_i c_i z_i^2` (mol/L) of a fully dissociated
    salt :math:`z_+{:}z_-` at ``salt_molar`` mol/L, whose neutral formula unit holds
    :math:`z_-/\gcd` cations and :math:`z_+/\gcd` anions (CaCl2, "2:1": I = 3c; MgSO4,
    "2:2": I = 4c)."""
    if electrolyte not in ELECTROLYTES:
        raise ValueError(f"electrolyte = {electrolyte!r} is not one of {sorted(ELECTROLYTES)}")
    zp, zm = ELECTROLYTES[electrolyte]
    n_plus, n_minus = zm // math.gcd(zp, zm), zp // math.gcd(zp, zm)   # neutral formula unit
    return 0.5 * salt_molar * (n_plus * zp ** 2 + n_minus * zm ** 2)


def debye_length_salt(salt_molar, electrolyte="1:1", temperature=298.15):
    r"""Debye length (m) of a salt solution: the 1:1 formula of
    :func:`vesiclekit.physics.electrostatics.debye_length` with C replaced by the ionic
    strength, :math:`\kappa^2 = 2e^2N_A I/(\varepsilon_0\varepsilon_r k_BT)`."""
    from .physics.electrostatics import debye_length
    return debye_length(ionic_strength(salt_molar, electrolyte), temperature)


def salt_for_debye(debye_nm, electrolyte="1:1"):
    """Salt concentration (mol/L) of this electrolyte that gives this Debye length."""
    from .physics.electrostatics import debye_length
    ref = debye_length(1.0) * 1e9                       # nm at I = 1 mol/L
    return (ref / debye_nm) ** 2 / ionic_strength(1.0, electrolyte)


def hamaker_pressure(gap_m, hamaker_J=1e-20):
    r"""Non-retarded van der Waals pressure between two half-spaces,
    :math:`p = -A/(6\pi h^3)` (Pa, attractive).  For comparison only: the solvers have no
    van der Waals force."""
    h = np.asarray(gap_m, dtype=float)
    return -hamaker_J / (6.0 * math.pi * h ** 3)


def double_layer_pressure(gap_m, params):
    """The solvers' electrostatic pressure (the paper's, psi_ie / cosh(kappa h / 2)) in Pa
    at a gap in metres, for :class:`vesiclekit.units.PhysicalParameters`."""
    from .physics.electrostatics import derjaguin_pressure
    return (derjaguin_pressure(np.asarray(gap_m) / params.radius, params.psi_ie, params.kappa_ie)
            * params.kappa_b / params.radius ** 3)


def superposition_pressure(gap_m, params):
    r"""Pressure between two weakly overlapping flat double layers by linear superposition,
    :math:`p = 2\varepsilon_0\varepsilon_r\kappa^2\Psi_{ves}\Psi_{glass}e^{-\kappa h}` (Pa),
    with the paper's potentials (glass :math:`\sigma/(\varepsilon\kappa)`, vesicle 4kT/e)."""
    from .physics.constants import VACUUM_PERMITTIVITY
    eps = VACUUM_PERMITTIVITY * params.relative_permittivity
    k = 1.0 / params.debye_length
    return (2 * eps * k ** 2 * params.vesicle_potential * params.glass_potential
            * np.exp(-k * np.asarray(gap_m, dtype=float)))


def derjaguin_sphere_force(gap, psi_ie, kappa_ie):
    r"""Derjaguin's force on a unit sphere from the flat-plate pressure
    :math:`p = \psi/\cosh(\kappa h/2)`: :math:`F = 2\pi R\,W(g)` with
    :math:`W(g) = \int_g^\infty p\,dh = \frac{2\psi}{\kappa}\left(\frac{\pi}{2}
    - 2\arctan\tanh\frac{\kappa g}{4}\right)` (units of :math:`\kappa_b/R_0`)."""
    W = 2 * psi_ie / kappa_ie * (0.5 * math.pi - 2 * np.arctan(np.tanh(kappa_ie * gap / 4)))
    return 2 * math.pi * W


def derjaguin_ratio(kappa_r0, gap_debye=2.0):
    r"""The surface-integrated force on a sphere
    (:func:`vesiclekit.physics.electrostatics.sphere_electrostatic_force`, each surface
    element feels the flat-plate pressure at its own height) over Derjaguin's
    :math:`2\pi R\,W`, at a gap of ``gap_debye`` Debye lengths: 1 when
    :math:`\kappa R_0 \gg 1`."""
    from .physics.electrostatics import sphere_electrostatic_force
    k = np.atleast_1d(np.asarray(kappa_r0, dtype=float))
    out = np.array([sphere_electrostatic_force(gap_debye / x, 1.0, x)
                    / derjaguin_sphere_force(gap_debye / x, 1.0, x) for x in k])
    return float(out[0]) if np.ndim(kappa_r0) == 0 else out


def gap_vs_debye(radius_um=10.0, debye_nm=(5.5, 10, 20, 50, 100, 214, 300)):
    r"""Rigid-sphere resting gap (um) against the Debye length: the exact force balance
    (:func:`vesiclekit.physics.electrostatics.rigid_sphere_equilibrium_gap`) and the
    strong-screening estimate :math:`(2/\kappa)\ln(6\psi_{ie}/(g_0\kappa))`."""
    out = {"debye_nm": list(map(float, debye_nm)), "gap_um": [], "estimate_um": []}
    for d in debye_nm:
        p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=d)
        g = rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie)
        est = 2 / p.kappa_ie * math.log(6 * p.psi_ie / (p.g0 * p.kappa_ie))
        out["gap_um"].append(p.gap_um(g))
        out["estimate_um"].append(p.gap_um(est))
    return out


def dlvo_panel(debye_nm=214.0, radius_um=10.0, hamaker_zJ=10.0, show=True):
    """The double-layer pressure of the solvers, linear superposition, and a van der Waals
    pressure (not in the solvers) against the gap; and how good Derjaguin's approximation is.

    Returns the salt (mM) giving this Debye length for 1:1 and 2:1 salts, ``kappa_r0``, the
    rigid-sphere gap (um), the three pressures there (Pa), the Derjaguin ratio at that
    kappa R0 and ``warnings``.
    """
    from . import plot_physics
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm)
    A = hamaker_zJ * 1e-21
    try:
        g_um = p.gap_um(rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie))
    except ValueError:
        g_um = float("nan")
    out = {"salt_mM_1:1": salt_for_debye(debye_nm, "1:1") * 1e3,
           "salt_mM_2:1": salt_for_debye(debye_nm, "2:1") * 1e3,
           "kappa_r0": p.kappa_ie, "rigid_gap_um": g_um,
           "derjaguin_ratio": derjaguin_ratio(p.kappa_ie), "warnings": validity_warnings(p)}
    if math.isfinite(g_um):
        h = g_um * 1e-6
        out.update(double_layer_pa=float(double_layer_pressure(h, p)),
                   superposition_pa=float(superposition_pressure(h, p)),
                   van_der_waals_pa=float(hamaker_pressure(h, A)))
    if show:
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.8))
        h = np.logspace(-9, math.log10(min(30 * p.debye_length, 0.5 * p.radius)), 300)
        plot_physics.plot_pressure_vs_gap(
            a1, h * 1e6,
            {r"double layer, the solvers' $\psi/\cosh(\kappa h/2)$": double_layer_pressure(h, p),
             r"double layer, linear superposition $\propto e^{-\kappa h}$":
                 superposition_pressure(h, p),
             rf"van der Waals $A/(6\pi h^3)$, A = {A:.2g} J (not in the solvers)":
                 hamaker_pressure(h, A)},
            rest_gap_um=g_um, logx=True)
        a1.set_ylim(1e-6, 1e6)
        k = np.logspace(0, 4, 40)
        a2.semilogx(k, derjaguin_ratio(k), label="surface-integrated / Derjaguin, gap 2 Debye lengths")
        a2.axhline(1, color="0.5", lw=0.8, ls=":", label=r"Derjaguin exact ($\kappa R_0 \to \infty$)")
        a2.axvline(p.kappa_ie, color="k", lw=0.8, label=rf"this vesicle, $\kappa R_0$ = {p.kappa_ie:.3g}")
        a2.set_xlabel(r"vesicle radius in Debye lengths $\kappa R_0$")
        a2.set_ylabel("force ratio (dimensionless)")
        a2.legend(frameon=False, fontsize=7)
        plt.tight_layout()
        plt.show()
        print(f"Debye {debye_nm:g} nm = {out['salt_mM_1:1']:.3g} mM of a 1:1 salt or "
              f"{out['salt_mM_2:1']:.3g} mM of a 2:1 salt; kappa R0 = {p.kappa_ie:.4g}; "
              f"rigid sphere at rest {g_um:.3g} um above the glass")
        for line in out["warnings"]:
            print(line)
    return out


def explore_dlvo():
    """Sliders for :func:`dlvo_panel`: Debye length (:data:`DEBYE_CHOICES_NM`), radius,
    Hamaker constant."""
    import ipywidgets as w
    return w.interactive(dlvo_panel,
                         debye_nm=w.SelectionSlider(options=list(DEBYE_CHOICES_NM), value=214.0,
                                                    description="Debye (nm)"),
                         radius_um=w.SelectionSlider(options=[1.0, 2.0, 5.0, 10.0, 20.0, 50.0],
                                                     value=10.0, description="R0 (µm)"),
                         hamaker_zJ=w.FloatSlider(value=10, min=1, max=100, step=1,
                                                  description="A (zJ)"),
                         show=w.fixed(True))


# ============================================================ Lesson 4: two solvers, one physics
#: (case, height) pairs of the validation table: free-space drop, rigid sphere and held
#: spherical drop near the wall (book/reference.md, "Exact solutions").
VALIDATION_CASES = (("hr", None), ("brenner", 2.0), ("brenner", 1.5), ("drop", 2.0))


def validation_table(cases=VALIDATION_CASES, solvers=(("axi", None), ("3d", 2), ("3d", 3)),
                     viscosity_ratio=1.0):
    """Run :func:`vesiclekit.validate.validate` for every case on every (solver, resolution).

    Returns
    -------
    list of dict
        The JSON records of ``python -m vesiclekit validate`` (case, solver, height,
        resolution, value, reference, rel_error, runtime_s), in order.
    """
    from .validate import validate
    return [validate(case, solver, height, viscosity_ratio, res)
            for solver, res in solvers for case, height in cases]


def format_validation(rows) -> str:
    """A fixed-width text table of :func:`validation_table` records."""
    lines = [f"{'solver':6s} {'res':>4s} {'case':8s} {'h/a':>5s} {'value':>11s} "
             f"{'exact':>11s} {'rel. error':>10s} {'time (s)':>9s}"]
    for r in rows:
        h = "-" if r["height"] is None else f"{r['height']:g}"
        lines.append(f"{r['solver']:6s} {str(r['resolution']):>4s} {r['case']:8s} {h:>5s} "
                     f"{r['value']:11.7f} {r['reference']:11.7f} {r['rel_error']:10.2e} "
                     f"{r['runtime_s']:9.3f}")
    return "\n".join(lines)


def initial_settling_velocities(scene="stiff-drop", heights=(3.0, 2.0, 1.5),
                                solvers=(("axi", None), ("3d", 2), ("3d", 3))):
    """Vertical centroid velocity at t = 0 of the same scene started at each height,
    from each solver's model (:func:`vesiclekit.dynamics.models.make_model`; one
    evaluation of the Stokes solver, no time stepping).

    The starting shape is the scene's (a sphere for ``stiff-drop``): with only gravity
    on a sphere (no bending stress yet) this is a *free* interface, not Bart's drop held
    spherical, so the two differ close to the wall.

    Returns
    -------
    dict
        ``heights``, and ``"axi"``, ``"3d-2"``, ... -> list of settling speeds (> 0 down),
        plus ``bart``: Bart's lambda = 1 settling speed at each height.
    """
    from .scene import Scene
    from .dynamics.models import make_model
    from .exact import bart_settling_velocity
    sc = Scene.preset(scene) if isinstance(scene, str) else scene
    out = {"heights": [float(h) for h in heights]}
    for solver, res in solvers:
        key = solver if res is None else f"{solver}-{res}"
        speeds = []
        for h in heights:
            model = make_model(solver, sc.replace(start_height=float(h)), res)
            speeds.append(-float(model.diagnostics(0.0, model.initial_state())["velocity"]))
        out[key] = speeds
    out["bart"] = [bart_settling_velocity(h, sc.viscosity_ratio) for h in heights]
    return out


# ============================================================ Lesson 2: a vesicle falls
def speed_at_height(trajectory, height):
    """Settling speed (> 0 downward) of a run at a given centroid height, by linear
    interpolation of the trajectory's ``velocity`` against ``centroid_height``.

    Raises ValueError if the run never passed that height.
    """
    h = np.asarray(trajectory.centroid_height, dtype=float)
    u = -np.asarray(trajectory.velocity, dtype=float)
    if not (h.min() <= height <= h.max()):
        raise ValueError(f"height = {height} was not crossed by this run: its centroid "
                         f"heights span [{h.min():.4g}, {h.max():.4g}]")
    order = np.argsort(h)
    return float(np.interp(height, h[order], u[order]))


def charged_scene(radius_um=10.0, debye_nm=214.0, start_height=None, base="paper-charged",
                  kappa_kT=None, **numerics):
    """The ``base`` preset (physical units) with another radius, Debye length, bending
    rigidity (kT), start height and numerics: the scene the Lesson 6 widget runs.

    Reads the preset's TOML table and rebuilds it with :meth:`vesiclekit.Scene.from_dict`,
    so every other parameter (glass charge, drho, tension law) stays the paper's.
    """
    import tomllib
    from importlib import resources
    from .scene import Scene, PRESET_PACKAGE
    data = tomllib.loads(resources.files(PRESET_PACKAGE).joinpath(f"{base}.toml").read_text())
    data["name"] = f"{base}-R{radius_um:g}um-D{debye_nm:g}nm"
    data["vesicle"]["radius_um"] = float(radius_um)
    if kappa_kT is not None:
        data["vesicle"]["kappa_kT"] = float(kappa_kT)
        data["name"] += f"-k{kappa_kT:g}kT"
    data.setdefault("electrostatics", {})["debye_nm"] = float(debye_nm)
    if start_height is not None:
        data["start"]["height"] = float(start_height)
    data.setdefault("numerics", {}).update(numerics)
    return Scene.from_dict(data)


class WallClockExceeded(VesiclekitError):
    """A widget's run reached its wall-clock cap (the run loop keeps what it had: a
    VesiclekitError ends the run at once, with the last good state)."""


class WallClockModel:
    """A model whose right-hand side stops the run once ``max_wall_s`` seconds have passed.

    Everything else is the wrapped model's.  The run loop turns the
    :class:`WallClockExceeded` into a ``"failed"`` summary with the last good state and
    keeps the trajectory up to it; :func:`capped_run` reports that as ``"capped"``.
    """

    def __init__(self, model, max_wall_s: float):
        import time
        self._model = model
        self.max_wall_s = float(max_wall_s)
        self._deadline = time.monotonic() + self.max_wall_s

    def __getattr__(self, name):
        return getattr(self._model, name)

    def rhs(self, t, y):
        import time
        if time.monotonic() > self._deadline:
            raise WallClockExceeded(f"wall-clock cap of {self.max_wall_s:g} s reached")
        return self._model.rhs(t, y)


def capped_run(scene, solver="axi", resolution=None, max_wall_s=8.0, t_end=None):
    """:func:`vesiclekit.simulate` with a wall-clock cap; returns ``(summary, trajectory)``.

    A run stopped by the cap has ``summary["status"] == "capped"`` and ``capped = True``;
    its trajectory holds every step done, and the last good state's gap, strain, ... are
    copied into the summary (they are *not* an equilibrium).
    """
    from .dynamics.models import make_model
    from .dynamics.simulate import simulate
    model = WallClockModel(make_model(solver, scene, resolution), max_wall_s)
    summary, traj = simulate(scene, solver, model=model, t_end=t_end)
    summary["capped"] = bool(summary["status"] == "failed" and summary.get("message")
                             and "WallClockExceeded" in summary["message"])
    if summary["capped"]:
        summary["status"] = "capped"
        summary.update({k: v for k, v in (summary.get("last_good_state") or {}).items()
                        if k != "t"})
        summary["t_final"] = (summary.get("last_good_state") or {}).get("t")
    return summary, traj


def equilibrium_gap_panel(radius_um=10.0, debye_nm=214.0, kappa_kT=40.0, resolution=49,
                          max_wall_s=60.0, show=True):
    """Run a charged vesicle of this radius, Debye length and bending rigidity toward the
    wall (axisymmetric solver) and report where it stops.

    The run starts close to the wall (centre at 1 + max(0.3, 3 x the rigid-sphere gap)) to
    keep the callback to a few seconds; the equilibrium does not depend on where it starts.
    It is stopped after ``max_wall_s`` seconds of wall-clock time (status ``"capped"``, said
    on screen; the widget uses 6 s).

    Returns
    -------
    dict
        ``status``, ``capped``, ``gap`` (R0), ``gap_um``, ``rigid_gap_um`` (undeformed
        sphere, :func:`vesiclekit.physics.electrostatics.rigid_sphere_equilibrium_gap`),
        ``area_strain``, ``g0``, ``kappa_R0`` (R0 over the Debye length), ``t0_s`` (the
        time unit in seconds), ``t_final_s``, ``warnings``, ``runtime_s`` and ``shape``
        (the last meridian).
    """
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm, kappa_kT=kappa_kT)
    try:
        rigid = rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie)
    except ValueError:
        rigid = float("nan")
    h0 = 1.0 + max(0.3, 3.0 * rigid) if math.isfinite(rigid) else 1.5
    scene = charged_scene(radius_um, debye_nm, start_height=h0, kappa_kT=kappa_kT)
    summary, traj = capped_run(scene, "axi", resolution=resolution, max_wall_s=max_wall_s)
    warnings = []
    if p.kappa_ie < 20:
        warnings.append(f"R0/Debye = {p.kappa_ie:.3g}: the Derjaguin pressure assumes a Debye "
                        "length much shorter than the radius (R0/Debye >> 1)")
    if summary.get("gap") is not None and summary["gap"] * p.kappa_ie < 1:
        warnings.append("the gap is thinner than one Debye length: the linear (weak-overlap) "
                        "double-layer pressure is outside its range")
    out = {"status": summary["status"], "capped": summary.get("capped", False),
           "gap": summary.get("gap"), "gap_um": summary.get("gap_um"),
           "rigid_gap_um": p.gap_um(rigid) if math.isfinite(rigid) else float("nan"),
           "area_strain": summary.get("area_strain"), "g0": p.g0, "kappa_R0": p.kappa_ie,
           "t0_s": p.t0, "t_final_s": p.time_s(summary["t_final"] or 0.0),
           "warnings": warnings, "runtime_s": summary["runtime_s"],
           "shape": np.asarray(traj.shapes[-1])}
    if out["gap"] is not None and out["gap_um"] is None:
        out["gap_um"] = p.gap_um(out["gap"])
    if show:
        import matplotlib.pyplot as plt
        fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 3.4))
        plot.plot_shape(a1, out["shape"], label="last shape" if out["capped"] else "equilibrium")
        a1.legend(frameon=False, fontsize=8, loc="upper right")
        plot.plot_gap_history(a2, traj, p, rigid_gap_um=out["rigid_gap_um"])
        plot.plot_speed_vs_gap(a3, traj, p)
        plt.tight_layout()
        plt.show()
        head = (f"STOPPED by the {max_wall_s:g} s wall-clock cap after t = "
                f"{out['t_final_s']:.3g} s of settling: NOT an equilibrium, last" if out["capped"]
                else f"{out['status']} after {out['t_final_s']:.3g} s of settling:")
        gap_txt = "n/a" if out["gap_um"] is None else f"{out['gap_um']:.3g} um"
        strain_txt = "n/a" if out["area_strain"] is None else f"{out['area_strain']:.2e}"
        print(f"R0 = {radius_um:g} um, Debye {debye_nm:g} nm, kappa_b {kappa_kT:g} kT, "
              f"g0 = {p.g0:.3g}, t0 = {p.t0:.3g} s: {head} gap {gap_txt} (rigid sphere "
              f"{out['rigid_gap_um']:.3g} um), area strain {strain_txt}")
        for w in warnings:
            print("warning:", w)
    return out


#: Debye lengths the Lesson 6 slider offers (nm): the paper's 5.5 nm (3 mM) and 214 nm
#: (2 uM) exactly, and a log-spaced ladder around them.
DEBYE_CHOICES_NM = (5.5, 10.0, 20.0, 50.0, 100.0, 150.0, 214.0, 300.0)
#: Radii of the Lesson 6 slider (um).
RADIUS_CHOICES_UM = (3.0, 5.0, 7.0, 10.0, 15.0, 20.0)


def explore_equilibrium_gap():
    """Sliders for :func:`equilibrium_gap_panel` (press the button to run).

    Radius 3-20 um and Debye length 5.5-300 nm land exactly on the paper's values
    (10 um; 214 nm and 5.5 nm), bending rigidity 10-100 kT on 40 kT.  Every run is capped at
    6 s of wall-clock time and says so when the cap stops it."""
    import ipywidgets as w
    return w.interactive(equilibrium_gap_panel, {"manual": True},
                         radius_um=w.SelectionSlider(options=RADIUS_CHOICES_UM, value=10.0,
                                                     description="R0 (um)",
                                                     continuous_update=False),
                         debye_nm=w.SelectionSlider(options=DEBYE_CHOICES_NM, value=214.0,
                                                    description="Debye (nm)",
                                                    continuous_update=False),
                         kappa_kT=w.FloatSlider(value=40, min=10, max=100, step=5,
                                                description="kappa_b (kT)",
                                                continuous_update=False),
                         resolution=w.fixed(49), max_wall_s=w.fixed(6.0), show=w.fixed(True))
