"""Widget callbacks for Lessons 5-8 (Stokes flow near a wall, the axisymmetric model, the 3D
solver, the paper): plain functions first, widgets second.

As in :mod:`vesiclekit.widgets`, every ``*_panel`` takes keyword arguments, computes with
the library, draws when ``show`` is true, and returns the numbers it showed; every
``explore_*`` wraps one panel in ipywidgets sliders (imported only when called).  Runs
started by a panel show their progress, can be stopped (:class:`vesiclekit.widgets_panel.RunPanel`)
and carry a wall-clock safety net (``max_wall_s``) that says so when it stops a run.
"""
from __future__ import annotations

import math
import statistics

import numpy as np

from . import plot
from .dynamics.trackers import Tracker


# ============================================================ Lesson 5: Stokes flow near a wall
def stokeslet_velocity(points, source, force):
    r"""Velocity of a point force in free space, in units of :math:`|F|/(8\pi\mu)`.

    .. math:: u(x) = S(r)\cdot g,\qquad S(r) = \frac{I}{r} + \frac{\mathbf r\mathbf r}{r^3},
              \quad \mathbf r = x - y,

    the same Stokeslet the solvers integrate (``book/architecture.md``).

    Parameters
    ----------
    points : (M, 3) array
        Where to evaluate.
    source, force : (3,) arrays
        The point force's position y and its direction g.
    """
    x = np.atleast_2d(np.asarray(points, dtype=float))
    g = np.asarray(force, dtype=float)
    r = x - np.asarray(source, dtype=float)
    d = np.linalg.norm(r, axis=1)[:, None]
    return g / d + r * (r @ g)[:, None] / d ** 3


def blake_velocity(points, source, force):
    r"""Velocity of a point force above a no-slip wall at z = 0 (Blake 1971), in units of
    :math:`|F|/(8\pi\mu)`: :math:`u(x) = G^B(x, y)\cdot g`, the Stokeslet plus its images.

    Calls the library's Blake tensor (:func:`vesiclekit.tri.reference_kernels.blake_tensor`) once per
    point: a readable loop for teaching, not a solver.
    """
    from .tri.reference_kernels import blake_tensor
    x = np.atleast_2d(np.asarray(points, dtype=float))
    y = np.asarray(source, dtype=float)
    g = np.asarray(force, dtype=float)
    return np.array([blake_tensor(p, y) @ g for p in x])


def point_force_field(height=1.0, angle_deg=0.0, wall=True, n=41, half_width=3.0):
    """Velocity in the vertical plane y = 0 of a point force at (0, 0, height).

    ``angle_deg`` is the force's angle from the downward vertical toward +x (0: pushing
    toward the wall, 90: parallel to it).  Returns ``x, z`` (1D grids), ``u, w`` (the
    in-plane components on the grid, shape (len(z), len(x))) and ``speed``.
    """
    a = math.radians(angle_deg)
    g = np.array([math.sin(a), 0.0, -math.cos(a)])
    x = np.linspace(-half_width, half_width, n)
    z = np.linspace(0.0, max(2.5 * height, 3.0), n)[1:] if wall else \
        np.linspace(height - half_width, height + half_width, n)
    X, Z = np.meshgrid(x, z)
    pts = np.column_stack([X.ravel(), np.zeros(X.size), Z.ravel()])
    # keep the grid off the singular point itself
    near = np.hypot(pts[:, 0], pts[:, 2] - height) < 1e-9
    pts[near, 0] += 1e-3
    vel = (blake_velocity if wall else stokeslet_velocity)(pts, (0.0, 0.0, height), g)
    u, w = vel[:, 0].reshape(X.shape), vel[:, 2].reshape(X.shape)
    return {"x": x, "z": z, "u": u, "w": w, "speed": np.hypot(u, w), "height": float(height),
            "force": g}


def wall_decay(height=1.0, distances=(5.0, 10.0, 20.0, 40.0)):
    """How fast the flow of a point force normal to the wall dies off along the wall.

    Returns the distances, the speed at height ``height`` there with and without the wall,
    and the fitted decay exponents (minus the slopes of log speed against log distance):
    1 in free space, close to 4 above the wall at a fixed height (the images cancel the
    Stokeslet's far field, and the no-slip wall damps what is left).
    """
    d = np.asarray(distances, dtype=float)
    pts = np.column_stack([d, np.zeros_like(d), np.full_like(d, height)])
    g, y = np.array([0.0, 0.0, -1.0]), (0.0, 0.0, height)
    free = np.linalg.norm(stokeslet_velocity(pts, y, g), axis=1)
    blake = np.linalg.norm(blake_velocity(pts, y, g), axis=1)
    slope = lambda s: float(-np.polyfit(np.log(d), np.log(s), 1)[0])   # noqa: E731
    return {"distances": d, "free": free, "wall": blake,
            "free_exponent": slope(free), "wall_exponent": slope(blake)}


def point_force_panel(height=1.0, angle_deg=0.0, show=True):
    """Streamlines of a point force in free space and at ``height`` above a wall.

    Returns ``{"height", "angle_deg", "max_wall_speed"}`` where the last is the largest
    speed found on the wall itself (zero up to round-off: no slip).
    """
    from .tri.reference_kernels import blake_tensor
    fw = point_force_field(height, angle_deg, wall=True)
    on_wall = [np.linalg.norm(blake_tensor(np.array([x, 0.0, 0.0]), np.array([0.0, 0.0, height]))
                              @ fw["force"]) for x in np.linspace(-3, 3, 13)]
    out = {"height": float(height), "angle_deg": float(angle_deg),
           "max_wall_speed": float(max(on_wall))}
    if show:
        import matplotlib.pyplot as plt
        ff = point_force_field(height, angle_deg, wall=False)
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        plot.plot_point_force(axes[0], ff, title="free space (Stokeslet)")
        plot.plot_point_force(axes[1], fw, title="above a wall (Blake)", wall=True)
        plt.tight_layout()
        plt.show()
        print(f"force at height {height:g}, {angle_deg:g} deg from the downward vertical; "
              f"largest speed on the wall {out['max_wall_speed']:.1e} (no slip)")
    return out


def explore_point_force():
    """Sliders for :func:`point_force_panel`: the force's height and direction."""
    import ipywidgets as w
    return w.interactive(point_force_panel,
                         height=w.FloatSlider(value=1.0, min=0.25, max=3.0, step=0.25,
                                              description="height"),
                         angle_deg=w.FloatSlider(value=0.0, min=0.0, max=90.0, step=15.0,
                                                 description="angle (deg)"),
                         show=w.fixed(True))


def naive_single_layer_sphere(level=3):
    r"""The boundary integral on a sphere with the plain vertex rule, self term dropped.

    For a sphere with traction :math:`f = -z\,n` in free space (viscosity ratio 1) the
    single layer :math:`u(x_i) = \frac1{4\pi}\sum_{j\ne i} f_j\cdot S(x_i - y_j)\,w_j`
    should be a uniform translation at the Hadamard-Rybczynski speed 8/15.  Compares this
    naive sum with the library's (Zinchenko's singularity subtraction,
    :class:`vesiclekit.tri.solver.TriStokes`).

    Returns
    -------
    dict
        ``n_nodes``, ``naive`` and ``library``: each ``speed`` (the centroid's settling
        speed, > 0 down), ``spread`` (max - min over the nodes of the normal velocity's
        departure from a rigid translation, :math:`u\cdot n - U n_z`) and ``rel_error``
        of the speed against 8/15.
    """
    from .tri.validation import sphere_geometry
    from .tri.solver import TriStokes, centroid_velocity
    geom = sphere_geometry(int(level))
    x, n, w = geom.points, geom.normals, geom.weights
    f = -x[:, 2:3] * n                                   # traction -z n
    r = x[:, None, :] - x[None, :, :]
    d = np.linalg.norm(r, axis=2)
    np.fill_diagonal(d, np.inf)                          # drop the singular self term
    fr = np.einsum("ijk,jk->ij", r, f)
    u_naive = (np.einsum("ij,jk->ik", w / d, f) + np.einsum("ij,ijk->ik", fr * w / d ** 3, r))
    u_naive /= 4 * math.pi
    u_lib = TriStokes(wall=False).velocity(geom, -geom.height)
    hr = 8.0 / 15.0

    def summary(u):
        # the settling speed is the centroid's; the normal velocity of a translating
        # sphere is U n_z, so its deviation from that measures the error node by node
        U = float(-centroid_velocity(geom, u)[2])
        un = np.sum(u * n, axis=1)
        return {"speed": U, "spread": float(np.ptp(un + U * n[:, 2])),
                "rel_error": abs(U - hr) / hr}
    return {"n_nodes": int(len(x)), "naive": summary(u_naive), "library": summary(u_lib)}


def warm_validation(cases, solvers, repeat=3, viscosity_ratio=1.0):
    """Validation records (:func:`vesiclekit.validation.validate`) timed warm.

    Each (case, solver, resolution) is run once untimed (numba compiles or loads its
    kernels, caches fill), then ``repeat`` times; ``runtime_s`` is the median of those.
    """
    from .validation import validate
    rows = []
    for solver, res in solvers:
        for case, height in cases:
            validate(case, solver, height, viscosity_ratio, res)           # warm-up
            runs = [validate(case, solver, height, viscosity_ratio, res) for _ in range(repeat)]
            row = dict(runs[-1])
            row["runtime_s"] = statistics.median(r["runtime_s"] for r in runs)
            rows.append(row)
    return rows


def costliest(rows, key):
    """The record of ``rows`` (validation records) with the largest ``key``, per solver
    and resolution: ``{(solver, resolution): (case, height, value)}``."""
    out = {}
    for r in rows:
        k = (r["solver"], r["resolution"])
        if k not in out or r[key] > out[k][2]:
            out[k] = (r["case"], r["height"], r[key])
    return out


def validation_panel(case="brenner", height=1.5, repeat=1, show=True):
    """One validation case at one height: the axisymmetric solver and the 3D solver at
    levels 1-3, relative error and warm run time (one warm-up run, then the median of
    ``repeat``).

    Returns the records (:func:`warm_validation`).
    """
    if case == "hr":
        height = None
    rows = warm_validation(((case, height),), (("axi", None), ("3d", 1), ("3d", 2), ("3d", 3)),
                           repeat=repeat)
    if show:
        import matplotlib.pyplot as plt
        from .widgets import format_validation
        fig, ax = plt.subplots(figsize=(6, 4))
        plot.plot_validation(ax, rows)
        ax.set_title(f"{case}" + ("" if height is None else f" at h/a = {height:g}"))
        plt.show()
        print(format_validation(rows))
    return rows


def explore_validation():
    """Sliders for :func:`validation_panel`: the case and the height of the sphere."""
    import ipywidgets as w
    from .widgets_panel import RunPanel
    return RunPanel(validation_panel,
                    case=w.Dropdown(options=[("drop in free space (HR)", "hr"),
                                             ("rigid sphere (Brenner)", "brenner"),
                                             ("held drop (Bart)", "drop")],
                                    value="brenner", description="case"),
                    height=w.FloatSlider(value=1.5, min=1.1, max=4.0, step=0.1,
                                         description="h/a"),
                    repeat=w.fixed(1), show=w.fixed(True))


# ============================================================ Lesson 6: the axisymmetric model
# its helpers live in widgets_runs (the runs behind the widgets), under the names the lesson uses
from .widgets_runs import (RemeshLog, radius_comparison, run_logging_remeshes,  # noqa: E402,F401
                           velocity_jumps, WIDGET_SAFETY_NET_S)


# ============================================================ Lesson 7: the 3D solver
def long_axis_tilt(points):
    """Angle (degrees) between a shape's long axis and the vertical.

    The long axis is the eigenvector of the largest eigenvalue of the vertices' second
    moment :math:`\\sum_i (x_i - \\bar x)(x_i - \\bar x)^T`: 0 for a prolate standing on
    its tip, 90 for one lying flat.
    """
    x = np.asarray(points, dtype=float).reshape(-1, 3)
    x = x - x.mean(axis=0)
    w, v = np.linalg.eigh(x.T @ x)
    return float(np.degrees(np.arccos(min(1.0, abs(v[2, -1])))))


class ShapeLog(Tracker):
    """A tracker that records, at the start and at every accepted step of a 3D run, the
    time, the mesh quality (smallest angle, longest/shortest edge), the long axis's tilt
    and the centroid height."""

    sees_start = True

    def __init__(self):
        self.rows = []

    def handle(self, step, run):
        q = run.model.quality(step.y)
        self.rows.append((float(step.t), q["min_angle_deg"], q["edge_ratio"],
                          long_axis_tilt(step.y), float(step.diag["centroid_height"])))


def run_3d(scene, level=2, t_end=1.0, stabilize=True, max_wall_s=WIDGET_SAFETY_NET_S,
           trackers=()):
    """A short 3D run (:class:`vesiclekit.tri.model.TriModel`) with a log of the mesh
    (:class:`ShapeLog`), a wall-clock safety net of ``max_wall_s`` seconds and the
    widget's ``trackers``.

    Returns
    -------
    dict
        ``summary``, ``trajectory``, ``mesh`` (the last mesh), ``capped`` (stopped by the
        safety net or a Stop button: not the run's own end), and arrays ``t``,
        ``min_angle_deg``, ``edge_ratio``, ``tilt_deg``, ``centroid_height`` over the run's
        accepted states.
    """
    from .tri.model import TriModel
    from .widgets_runs import capped_run
    base = TriModel(scene, int(level), stabilize=bool(stabilize))
    log = ShapeLog()
    summary, traj = capped_run(scene, "3d", model=base, t_end=t_end, max_wall_s=max_wall_s,
                               trackers=[log, *trackers])
    rows = np.array(log.rows) if log.rows else np.zeros((0, 5))
    shape = np.asarray(traj.shapes[-1]).reshape(-1, 3)
    return {"summary": summary, "trajectory": traj, "capped": summary["capped"],
            "mesh": base.mesh0.with_vertices(shape),
            "t": rows[:, 0], "min_angle_deg": rows[:, 1], "edge_ratio": rows[:, 2],
            "tilt_deg": rows[:, 3], "centroid_height": rows[:, 4]}


def tilted_scene(tilt_deg=45.0, start_height=1.8, reduced_volume=0.95):
    """The ``tilted-prolate`` preset with another tilt, start height and reduced volume."""
    import tomllib
    from importlib import resources
    from .scene import Scene, PRESET_PACKAGE
    data = tomllib.loads(resources.files(PRESET_PACKAGE).joinpath("tilted-prolate.toml")
                         .read_text())
    data["name"] = f"tilted-prolate-{tilt_deg:g}deg-h{start_height:g}"
    data["vesicle"]["tilt_deg"] = float(tilt_deg)
    data["vesicle"]["reduced_volume"] = float(reduced_volume)
    data["start"]["height"] = float(start_height)
    return Scene.from_dict(data)


def tilted_panel(tilt_deg=45.0, start_height=1.8, stabilize=True, level=2, t_end=1.0,
                 max_wall_s=WIDGET_SAFETY_NET_S, show=True, trackers=()):
    """A tilted prolate vesicle (reduced volume 0.95) settling for ``t_end`` near the wall
    in the 3D model: its long axis's tilt and the mesh quality over time, and the last
    shape in 3D.  ``max_wall_s`` seconds of wall-clock time are a safety net (said on screen
    when it stops the run), as is the widget's Stop button (``trackers``).

    Returns ``{"tilt_start", "tilt_end", "turn_rate_deg" (per t0), "min_angle_deg" (at the
    end), "t_final", "capped", "status"}``.
    """
    r = run_3d(tilted_scene(tilt_deg, start_height), level, t_end, stabilize, max_wall_s,
               trackers)
    t_fin = float(r["t"][-1]) if len(r["t"]) else 0.0
    out = {"tilt_start": float(r["tilt_deg"][0]), "tilt_end": float(r["tilt_deg"][-1]),
           "turn_rate_deg": float((r["tilt_deg"][-1] - r["tilt_deg"][0]) / t_fin)
           if t_fin > 0 else 0.0,
           "min_angle_deg": float(r["min_angle_deg"][-1]), "t_final": t_fin,
           "capped": r["capped"], "status": r["summary"]["status"]}
    if show:
        import matplotlib.pyplot as plt
        fig = plt.figure(figsize=(13, 3.8))
        a1, a2 = fig.add_subplot(1, 3, 1), fig.add_subplot(1, 3, 2)
        a3 = fig.add_subplot(1, 3, 3, projection="3d")
        label = "mesh stabilised" if stabilize else "nodes move normally only"
        plot.plot_mesh_history(a1, {label: r}, "tilt_deg")
        plot.plot_mesh_history(a2, {label: r}, "min_angle_deg")
        plot.plot_surface_3d(a3, r["mesh"], values=r["mesh"].vertices[:, 2],
                             label=r"height $z/R_0$")
        a3.set_title(f"t = {t_fin:.2f} t0", fontsize=9)
        plt.tight_layout()
        plt.show()
        by = ("the Stop button" if out["status"] == "stopped" else
              f"the {max_wall_s:g} s wall-clock safety net")
        cap = (f" STOPPED by {by} at t = {t_fin:.2f} t0 (asked for {t_end:g})."
               if r["capped"] else "")
        print(f"tilt {out['tilt_start']:.1f} -> {out['tilt_end']:.1f} deg in t = {t_fin:.2f} t0 "
              f"({out['turn_rate_deg']:.1f} deg per t0); smallest angle {out['min_angle_deg']:.1f} "
              f"deg.{cap}")
    return out


def explore_tilted():
    """Sliders for :func:`tilted_panel` (press the button to run): the starting tilt, the
    starting height and the mesh stabilisation."""
    import ipywidgets as w
    from .widgets_panel import RunPanel
    return RunPanel(tilted_panel,
                    tilt_deg=w.FloatSlider(value=45, min=0, max=90, step=15,
                                           description="tilt (deg)"),
                    start_height=w.FloatSlider(value=1.8, min=1.6, max=3.0, step=0.2,
                                               description="start h/R0"),
                    stabilize=w.Checkbox(value=True, description="stabilise mesh"),
                    level=w.fixed(2), t_end=w.fixed(1.0), max_wall_s=w.fixed(WIDGET_SAFETY_NET_S),
                    show=w.fixed(True))


# ============================================================ Lesson 8: the paper
def lesson_sweep(radii_um=(5.0, 10.0, 20.0), stiff_radii_um=(10.0, 20.0), stiff_kappa_kT=80.0,
                 fig5_radius_um=10.0, wall_time_s=WIDGET_SAFETY_NET_S) -> dict:
    """A very small version of the paper's sweep (:func:`vesiclekit.paper.figures.paper_sweep`,
    same series names, so the paper package's tables and claims read it).

    Fig. 5: one charged vesicle from 7 radii; Fig. 7: ``radii_um`` at 214 nm from 3 radii;
    Fig. 9: ``stiff_radii_um`` at ``stiff_kappa_kT``.  Each run goes to equilibrium (a few
    hundred steps at 214 nm); ``wall_time_s`` is a safety net only (a run it stops says
    ``timeout``).  The 5.5 nm Debye length, the uncharged hour and the fine grids are left
    to ``python -m vesiclekit paper --quick`` (minutes) and the full command.
    """
    from .sweep import load_scene_dict
    grids = [
        {"series": ["fig5-charged"], "radius_um": [float(fig5_radius_um)], "debye_nm": [214.0],
         "start_height": [7.0]},
        {"series": ["fig7"], "radius_um": [float(r) for r in radii_um], "debye_nm": [214.0],
         "start_height": [3.0]},
        {"series": ["fig9"], "radius_um": [float(r) for r in stiff_radii_um],
         "debye_nm": [214.0], "kappa_kT": [float(stiff_kappa_kT)], "start_height": [3.0]},
    ]
    return {"name": "lesson-8", "scene": load_scene_dict("paper-charged"), "solver": "axi",
            "resolution": None, "wall_time_s": float(wall_time_s), "grids": grids}


def run_lesson_sweep(out, **kw):
    """Run :func:`lesson_sweep` into the folder ``out`` (in this process, resuming what is
    there) and return its rows."""
    from .sweep import run_sweep
    return run_sweep(lesson_sweep(**kw), out=out, workers=1, progress=False, resume=True)


def solver_cost_curves(case="brenner", height=1.5, axi_nodes=(12, 16, 24, 32, 48),
                       levels=(1, 2, 3), repeat=3):
    """Error against warm run time for both solvers over their resolutions
    (:func:`warm_validation` records: axisymmetric meridian nodes, 3D icosphere levels)."""
    cases = ((case, None if case == "hr" else height),)
    return (warm_validation(cases, [("axi", n) for n in axi_nodes], repeat=repeat)
            + warm_validation(cases, [("3d", lv) for lv in levels], repeat=repeat))


def plot_cost_curves(ax, rows):
    """Relative error against warm run time, one line per solver through its resolutions,
    each point annotated with its resolution."""
    ax = plot._ax(ax)
    from .solvers import SOLVERS
    for k, (solver, entry) in enumerate(SOLVERS.items()):
        rs = [r for r in rows if r["solver"] == solver]
        if not rs:
            continue
        x = [max(r["runtime_s"], 1e-5) for r in rs]
        y = [max(r["rel_error"], 1e-16) for r in rs]
        name = f"{entry.label} ({entry.resolution_what})"
        ax.loglog(x, y, "o-", color=f"C{k}", label=name)
        for xi, yi, r in zip(x, y, rs):
            ax.annotate(str(r["resolution"]), (xi, yi), textcoords="offset points",
                        xytext=(4, 4), fontsize=7, color=f"C{k}")
    from matplotlib.ticker import NullFormatter
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("run time, warm (s)")
    ax.set_ylabel("relative error (-)")
    ax.legend(frameon=False, fontsize=8)
    return ax


def spim_panel(radius_um=10.0, kappa_kT=40.0, debye_nm=214.0, max_wall_s=WIDGET_SAFETY_NET_S,
               show=True,
               trackers=()):
    """The experiment's two image measurements on one simulated equilibrium shape.

    Runs the charged vesicle to equilibrium (:func:`vesiclekit.widgets.equilibrium_gap_panel`,
    with a wall-clock safety net of ``max_wall_s`` seconds and the widget's ``trackers``), then
    applies the light-sheet gap estimate
    (:func:`vesiclekit.paper.measure.spim_gap`: image centroid minus the apparent radius) and
    the confocal contour fit (:func:`vesiclekit.paper.measure.fit_contour`, the paper's Eq. 1)
    to the shape.

    Returns ``{"status", "capped", "true_gap_um", "spim_gap_um", "spim_bias" (relative),
    "area_strain", "fit_strain", "g0"}``.
    """
    from .widgets import equilibrium_gap_panel
    from .paper.measure import outline, spim_gap, fit_contour
    eq = equilibrium_gap_panel(radius_um, debye_nm, kappa_kT, max_wall_s=max_wall_s, show=False,
                               trackers=trackers)
    mer = outline(eq["shape"], "axi")
    sp = spim_gap(mer)
    fit = fit_contour(mer)
    true_um, spim_um = sp["true_gap"] * radius_um, sp["spim_gap"] * radius_um
    out = {"status": eq["status"], "capped": eq["capped"], "true_gap_um": true_um,
           "spim_gap_um": spim_um, "spim_bias": spim_um / true_um - 1.0,
           "area_strain": eq["area_strain"], "fit_strain": fit["fit_strain"], "g0": eq["g0"]}
    if show:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(5, 4.2))
        z, r = mer.T
        ax.plot(r, z, color="C0", label="membrane (simulated)")
        ax.plot(-r, z, color="C0")
        ax.axhline(0, color="k", lw=1.5, label="glass wall")
        ax.axhline(sp["centroid"], color="C2", ls=":", label="image centroid")
        ax.axhline(sp["true_gap"], color="C1", ls="--", label="true gap")
        ax.axhline(sp["spim_gap"], color="C3", ls="-.", label="light-sheet estimate of the gap")
        ax.set_aspect("equal")
        ax.set_xlabel(r"$r/R_0$")
        ax.set_ylabel(r"height $z/R_0$")
        ax.legend(frameon=False, fontsize=7, loc="upper right")
        plt.show()
        by = ("the Stop button" if eq["status"] == "stopped" else
              f"the {max_wall_s:g} s wall-clock safety net")
        head = f"STOPPED by {by}: not an equilibrium. " if eq["capped"] else ""
        print(f"{head}R0 = {radius_um:g} um, kappa_b = {kappa_kT:g} kT, g0 = {eq['g0']:.3g}: "
              f"true gap {true_um:.3g} um, light-sheet estimate {spim_um:.3g} um "
              f"({out['spim_bias']:+.0%}); area strain {eq['area_strain']:.2e}, "
              f"from the Eq. 1 contour fit {fit['fit_strain']:.2e}")
    return out


def explore_spim():
    """Sliders for :func:`spim_panel` (press the button to run): radius and bending rigidity
    at the paper's 214 nm."""
    import ipywidgets as w
    from .widgets_panel import RunPanel
    from .widgets_runs import RADIUS_CHOICES_UM
    return RunPanel(spim_panel,
                    radius_um=w.SelectionSlider(options=RADIUS_CHOICES_UM, value=10.0,
                                                description="R0 (um)", continuous_update=False),
                    kappa_kT=w.SelectionSlider(options=(10.0, 20.0, 40.0, 80.0, 160.0),
                                               value=40.0, description="kappa_b (kT)",
                                               continuous_update=False),
                    debye_nm=w.fixed(214.0), max_wall_s=w.fixed(WIDGET_SAFETY_NET_S),
                    show=w.fixed(True))


def paper_figure(plot_function, table, path):
    """Draw one of the paper package's figures (``vesiclekit.paper.figures.plot_fig*``,
    which write PNG files through a file-only backend) into ``path`` and give the notebook
    its matplotlib backend back; returns ``path``."""
    import matplotlib
    import matplotlib.pyplot as plt
    backend = matplotlib.get_backend()
    try:
        plot_function(table, path)
    finally:
        plt.switch_backend(backend)
    return path
