r"""The incompressible membrane's validation figures, for the book.

Two cases with exact answers, both through the public model API
(:func:`vesiclekit.dynamics.models.make_model`, :func:`vesiclekit.dynamics.simulate.simulate`):

* :func:`free_sphere` -- a sphere in free space carrying the hydrostatic traction
  :math:`-g_0(x - x_c)\mathbf n`: with the uniform tension it is Hadamard-Rybczynski's drop
  (:math:`U = 8/15`, surface velocity :math:`\tfrac{U}{2(1+\lambda)}\sin\theta` in its own
  frame), with the incompressible membrane a rigid sphere (:math:`U = 4/9`, no surface
  velocity, tension :math:`\gamma' = -\tfrac{g_0a^2}{3}\cos\theta`);
* :func:`held_sphere_errors` -- the incompressible sphere held spherical near the wall
  against Brenner's rigid sphere, at meridian resolutions from 17 to 97 nodes;
* :func:`wall_runs` -- the stiff vesicle of the ``stiff-drop`` scene settling from 4 R0,
  with each membrane, against Bart's drop and Brenner's rigid sphere.

:func:`write_book_figures` draws both into ``book/incompressible/`` (the PNGs the chapter
``book/incompressible-membrane.md`` shows)::

    python -c "from vesiclekit.paper.incompressible_figures import write_book_figures; write_book_figures()"
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .claims_incompressible import MODELS, speed_at_heights, with_membrane

BOOK_DIR = Path(__file__).resolve().parents[2] / "book" / "incompressible"

_NOTE = ("Synthetic: vesiclekit's axisymmetric solver on scenes with exact answers "
         "(Hadamard-Rybczynski, Stokes, Bart, Brenner).")


def _free_scene(height: float = 3.0):
    from ..scene import Scene
    d = Scene.preset("stiff-drop").to_dict()
    d["wall"] = {"present": False}
    d["start"]["height"] = float(height)
    return Scene.from_dict(d)


def free_sphere(resolutions=(17, 25, 33, 49), height: float = 3.0) -> dict:
    r"""The free sphere at t = 0 with each membrane, at each meridian resolution.

    Returns ``{model: {"N": [...], "speed": [...], "speed_error": [...],
    "surface_speed": [...]}}`` (the speed's relative error against 8/15 or 4/9, the
    largest tangential surface velocity in the sphere's frame), and for the finest
    resolution ``theta``, ``tangential`` (surface velocity along the meridian, positive
    from the bottom pole to the top) and for the incompressible membrane ``field``
    (:math:`\gamma - \langle\gamma\rangle`) beside ``analytic``
    (:math:`-\tfrac{g_0a^2}{3}\cos\theta`, :math:`\theta` from the upward axis).
    """
    from ..dynamics.models import make_model
    scene = _free_scene(height)
    exact = {"mobile": 8.0 / 15.0, "incompressible": 4.0 / 9.0}
    out = {}
    for model in MODELS:
        sc = with_membrane(scene, model)
        r = {"N": [], "speed": [], "speed_error": [], "surface_speed": []}
        for N in resolutions:
            m = make_model("axi", sc, int(N))
            y = m.initial_state()
            ev = m.evaluate(y)
            g = ev.geometry
            U = -float(m.diagnostics(0.0, y)["velocity"])
            u = np.array(ev.velocity, dtype=float)
            u[:, 0] += U                    # the sphere's own frame (it moves down in x)
            n = np.asarray(g.normals)
            tau = np.column_stack([n[:, 1], -n[:, 0]])   # bottom pole to top
            ut = np.einsum("ij,ij->i", u, tau)
            r["N"].append(int(N))
            r["speed"].append(U)
            r["speed_error"].append(abs(U / exact[model] - 1.0))
            r["surface_speed"].append(float(np.abs(ut).max()))
        x = np.asarray(g.points)[:, 0] - float(np.dot(g.centroid, g.up))
        r["theta"] = np.arccos(np.clip(x, -1.0, 1.0))
        r["tangential"] = ut
        field = getattr(ev.traction, "field", None)
        if field is not None:
            r["field"] = np.asarray(field) - float(np.sum(g.weights * field) / g.area)
            r["analytic"] = -sc.g0 / 3.0 * x
        out[model] = r
    return out


def wall_runs(start_height: float = 4.0, t_end: float = 9.0,
              heights=(3.5, 3.0, 2.5, 2.0, 1.75)) -> dict:
    """The ``stiff-drop`` vesicle from ``start_height`` to ``t_end`` (t0) with each membrane.

    Returns ``{model: {"trajectory", "heights", "speed", "exact", "deviation"}}`` with the
    exact sphere of each membrane (Bart's drop for the mobile one, Brenner's rigid sphere
    for the incompressible one) at ``heights``."""
    from ..dynamics.simulate import simulate
    from ..exact import bart_settling_velocity, brenner_drag
    from ..scene import Scene
    scene = Scene.preset("stiff-drop").replace(start_height=float(start_height))
    hs = np.asarray(heights, dtype=float)
    out = {}
    for model in MODELS:
        _, tr = simulate(with_membrane(scene, model), "axi", t_end=float(t_end))
        u = speed_at_heights(tr, hs)
        ref = np.array([bart_settling_velocity(h) if model == "mobile"
                        else (4.0 / 9.0) / brenner_drag(h) for h in hs])
        out[model] = {"trajectory": tr, "heights": hs, "speed": u, "exact": ref,
                      "deviation": u / ref - 1.0}
    return out


def held_sphere_errors(heights=(3.0, 2.0, 1.5, 1.2, 1.1),
                       resolutions=(17, 25, 33, 49, 65, 97)) -> dict:
    """The sphere held spherical with the incompressible membrane near the wall
    (:func:`vesiclekit.axi.incompressible.held_sphere_settling`): the relative error of its
    speed against Brenner's rigid sphere, ``{height: [error at each resolution]}``, and
    ``"N"``."""
    from ..axi.incompressible import held_sphere_settling
    from ..exact import brenner_drag
    out = {"N": list(resolutions)}
    for h in heights:
        ref = (4.0 / 9.0) / brenner_drag(h)
        out[float(h)] = [abs(-held_sphere_settling(float(h), int(N))[0] / ref - 1.0)
                         for N in resolutions]
    return out


def _finish(fig, path, note=_NOTE):
    """The figure's provenance note, its layout, and the file when ``path`` is given."""
    fig.text(0.01, 0.005, note, fontsize=6.5, color="0.35")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


def plot_held_sphere(res: dict, path=None):
    """Relative error against Brenner of the held sphere, against the meridian nodes."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(5.5, 3.8))
    ax = fig.subplots()
    for h, err in res.items():
        if h == "N":
            continue
        ax.semilogy(res["N"], np.maximum(err, 1e-16), "o-", ms=4, label=f"h/a = {h:g}")
    ax.set(xlabel="meridian nodes N", ylabel="|U / U_Brenner - 1|",
           title="held sphere, incompressible membrane")
    ax.legend(fontsize=7)
    return _finish(fig, path, "Synthetic: vesiclekit's axisymmetric solver against Brenner's "
                   "exact rigid sphere.")


def plot_free_sphere(res: dict, path=None):
    """Tension field against its analytic form, and the surface velocity in the sphere's
    frame, with each membrane."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9.5, 3.6))
    a0, a1 = fig.subplots(1, 2)
    inc, mob = res["incompressible"], res["mobile"]
    th = np.degrees(inc["theta"])
    order = np.argsort(th)
    a0.plot(th[order], inc["analytic"][order], "k-", lw=1.0,
            label=r"$-\frac{g_0a^2}{3}\cos\theta$")
    a0.plot(th, inc["field"], "C3o", ms=3.5, label=f"incompressible, N = {inc['N'][-1]}")
    a0.set(xlabel=r"polar angle $\theta$ from the top (deg)",
           ylabel=r"$\gamma - \langle\gamma\rangle$ ($\kappa_b/R_0^2$)",
           title="the tension field on a settling sphere")
    a0.legend(fontsize=7)
    lam = 1.0
    U = mob["speed"][-1]
    tm = np.degrees(mob["theta"])
    o = np.argsort(tm)
    a1.plot(tm[o], U / (2 * (1 + lam)) * np.sin(mob["theta"][o]), "k-", lw=1.0,
            label=r"drop: $\frac{U}{2(1+\lambda)}\sin\theta$")
    a1.plot(tm, mob["tangential"], "C0o", ms=3.5, label="uniform tension (mobile)")
    a1.plot(th, inc["tangential"], "C3s", ms=3.5, label="incompressible")
    a1.set(xlabel=r"polar angle $\theta$ from the top (deg)",
           ylabel=r"surface velocity, sphere frame ($R_0/t_0$)",
           title="the membrane's own flow")
    a1.legend(fontsize=7)
    return _finish(fig, path)


def plot_wall_runs(res: dict, path=None):
    """Settling speed against centre height with each membrane, beside the exact spheres,
    and the relative deviation."""
    from matplotlib.figure import Figure
    from ..exact import bart_settling_velocity, brenner_drag
    fig = Figure(figsize=(9.5, 3.6))
    a0, a1 = fig.subplots(1, 2)
    hs = np.linspace(1.2, 4.0, 80)
    a0.plot(hs, [bart_settling_velocity(h) for h in hs], "C0:", label="Bart: drop")
    a0.plot(hs, [(4 / 9) / brenner_drag(h) for h in hs], "C3:", label="Brenner: rigid sphere")
    for model, col in (("mobile", "C0"), ("incompressible", "C3")):
        tr = res[model]["trajectory"]
        a0.plot(tr.centroid_height, -np.asarray(tr.velocity), col, lw=1.3,
                label=f"run, {'uniform tension' if model == 'mobile' else model}")
        a1.semilogy(res[model]["heights"], np.abs(res[model]["deviation"]), col + "o-",
                    label=f"{model} against {'Bart' if model == 'mobile' else 'Brenner'}")
    a0.set(xlabel=r"centre height $z_c/R_0$", ylabel=r"settling speed ($R_0/t_0$)",
           title=r"stiff vesicle ($g_0 = 0.05$) near the wall")
    a0.legend(fontsize=7)
    a1.set(xlabel=r"centre height $z_c/R_0$", ylabel="|relative deviation|",
           title="run against the exact sphere")
    a1.legend(fontsize=7)
    return _finish(fig, path)


def write_book_figures(outdir=BOOK_DIR) -> list:
    """Draw ``free-sphere.png``, ``held-sphere.png`` and ``wall-runs.png`` into ``outdir``;
    return the paths."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = [outdir / "free-sphere.png", outdir / "held-sphere.png", outdir / "wall-runs.png"]
    plot_free_sphere(free_sphere(), paths[0])
    plot_held_sphere(held_sphere_errors(), paths[1])
    plot_wall_runs(wall_runs(), paths[2])
    return paths
