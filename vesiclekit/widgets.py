"""Widget callbacks for the lessons: plain functions first, widgets second.

Each ``*_panel`` function takes ordinary keyword arguments, computes with the
library, draws, and returns the numbers it showed, so a notebook (and the test
run) can call it once at its defaults.  ``explore_*`` wraps a panel in
ipywidgets sliders; it imports ipywidgets only when called.
"""
from __future__ import annotations

import math

import numpy as np

from .units import PhysicalParameters
from .physics.electrostatics import rigid_sphere_equilibrium_gap
from . import plot


def groups_panel(radius_um=10.0, debye_nm=214.0, kappa_kT=40.0, delta_rho=35.0, show=True):
    """The dimensionless groups of one experiment, and the pressure they imply.

    Returns the groups (``PhysicalParameters.groups()``) plus the gap at which the
    electrostatics would hold an undeformed sphere (``rigid_gap``, in R0 and um).
    """
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm, kappa_kT=kappa_kT,
                                     delta_rho=delta_rho)
    out = p.groups()
    try:
        out["rigid_gap"] = rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie)
        out["rigid_gap_um"] = p.gap_um(out["rigid_gap"])
    except ValueError:
        out["rigid_gap"] = out["rigid_gap_um"] = float("nan")
    if show:
        import matplotlib.pyplot as plt
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.2))
        plot.plot_derjaguin(a1, p, gap_max=max(0.05, min(1.0, 3 * out["rigid_gap"]))
                            if math.isfinite(out["rigid_gap"]) else 0.5)
        a1.axvline(out["rigid_gap"], color="C3", lw=0.8)
        plot.plot_groups_vs_radius(a2, debye_nm=debye_nm)
        a2.axvline(radius_um, color="k", lw=0.8)
        plt.tight_layout()
        plt.show()
        print(f"g0 = {p.g0:.4g}, kappa_ie = {p.kappa_ie:.4g}, psi_ie = {p.psi_ie:.4g}, "
              f"K_ext = {p.K_ext:.3g}; an undeformed sphere would rest at a gap of "
              f"{out['rigid_gap_um']:.3g} um")
    return out


def tension_panel(kappa_kT=40.0, c=0.1, show=True):
    """The Evans-Rawicz law for one bending rigidity; returns the strain at Sigma = 1, 100, 1e4."""
    from .physics.tension import evans_rawicz_strain
    out = {f"strain_at_{s:g}": evans_rawicz_strain(s, kappa_kT=kappa_kT, c=c)
           for s in (1.0, 100.0, 1e4)}
    if show:
        import matplotlib.pyplot as plt
        plot.plot_tension_law(None, kappa_kT=kappa_kT, c=c)
        plt.show()
    return out


def explore_groups():
    """Sliders for :func:`groups_panel`."""
    import ipywidgets as w
    return w.interactive(groups_panel,
                         radius_um=w.FloatLogSlider(value=10, base=10, min=0, max=math.log10(50),
                                                    description="R0 (um)"),
                         debye_nm=w.FloatLogSlider(value=214, base=10, min=0, max=3,
                                                   description="Debye (nm)"),
                         kappa_kT=w.FloatSlider(value=40, min=10, max=100, description="kappa (kT)"),
                         delta_rho=w.FloatSlider(value=35, min=5, max=100,
                                                 description="drho (kg/m3)"),
                         show=w.fixed(True))


def explore_tension():
    """Sliders for :func:`tension_panel`."""
    import ipywidgets as w
    return w.interactive(tension_panel,
                         kappa_kT=w.FloatSlider(value=40, min=10, max=100, description="kappa (kT)"),
                         c=w.FloatLogSlider(value=0.1, base=10, min=-3, max=1, description="c"),
                         show=w.fixed(True))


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
        plot.plot_error_bars(None, out, title=f"aspect {aspect:.2f}, level {int(level)} "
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


class WallClockExceeded(RuntimeError):
    """A widget's run reached its wall-clock cap (the run loop keeps what it had)."""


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
