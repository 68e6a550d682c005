r"""The paper's mobile-or-immobile statement, computed with both membrane models.

The paper's model gives the membrane one uniform tension, which leaves its surface free to
flow around the vesicle as a drop's interface does (*mobile*).  A bilayer is locally
area-incompressible (``[tension] model = "incompressible"``): the tension field that keeps
each element's area blocks that flow and the vesicle moves like a rigid particle
(*immobile*).  The paper states that the two settle at speeds that differ by less than
0.1 %; for spheres in free space the ratio is Hadamard-Rybczynski's 6/5 at
:math:`\lambda = 1`.

:func:`run_approaches` runs the paper's charged and uncharged scene (R0 = 10 um, from a
centre height of 7 R0) once with each membrane, through the sweep
(:func:`vesiclekit.sweep.run_sweep`, one sweep per membrane model):

* the charged approach to rest (its own end: equilibrium);
* the uncharged approach to a physical end time (:data:`UNCHARGED_T_END_S_QUICK` with
  ``quick``, the experiment's hour otherwise), or until its film drains below a molecule.

With the mobile membrane these are Fig. 5's R0 = 10 um runs (the same inputs and the same
counted budget, :data:`vesiclekit.paper.figures.MAIN_STEPS`): ``paper`` computes them once
(:mod:`vesiclekit.paper.schedule`).

From those runs:

* :func:`speed_difference` -- the speeds against the centre height and their relative
  difference at the heights the paper's figures span and over the whole approach;
* :func:`rest_time` -- when the charged vesicle comes to rest;
* :func:`drainage` -- the uncharged film's drainage law (exponent :math:`n` of
  :math:`v \propto h^n`) and the two membranes' speed ratio at the same gap;
* :func:`mobile_incompressible` and :func:`drainage_claim` -- the claims' rows;
* :func:`plot_approaches` -- the figure; :func:`incompressible_claims` -- everything, for
  :func:`vesiclekit.paper.claims.all_claims`.

Lubrication, for reference.  A rigid sphere at gap :math:`h \ll a` feels
:math:`F \simeq 6\pi\mu a^2U/h`, so under a constant weight :math:`v \propto h` and the gap
falls exponentially.  A drop's interface facing a no-slip wall turns the film's flow from a
Poiseuille profile with two no-slip sides into one with a stress-free side, which carries
four times the flux for the same pressure: :math:`F \to \tfrac14\,6\pi\mu a^2U/h`, the same
law four times faster (reached slowly: the drop's inside resists the interface's motion by
a relative :math:`\lambda\sqrt{h/a}`).  A vesicle flattened into a disc of radius
:math:`R_d` drains a Reynolds film, :math:`F = 3\pi\mu R_d^4U/(2h^3)` between no-slip
surfaces, :math:`v \propto h^3`, :math:`h \propto t^{-1/2}`; again a quarter of that with a
stress-free side.  The exponent is set by the shape, the prefactor by the surface
condition.
"""
from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np

from .claim import Claim, missing as _missing, verdict as _verdict
from .claims_experiment import FIGURE_HEIGHTS, slowing_law_fit
from .figures import MAIN_STEPS, MAIN_STEPS_QUICK

#: The two membranes: label -> ``[tension] model``.
MODELS = {"mobile": "evans-rawicz", "incompressible": "incompressible"}

#: The uncharged approach's end with ``quick`` (s): Fig. 5's uncharged minute, the same
#: run with the mobile membrane; a decade of draining film below 0.05 R0, where the
#: drainage law is fitted.
UNCHARGED_T_END_S_QUICK = 60.0
#: ... and otherwise: the experiment's hour (s), Fig. 5's uncharged hour.
UNCHARGED_T_END_S = 3600.0

#: Wall-clock safety net per run (s); the runs end by their physical ends well before it.
#: A run that hits it is a ``timeout`` row and is shown as not computed, never as a result.
SAFETY_WALL_S = 1800.0

#: The paper's bound on the relative speed difference.
CLAIMED = 1e-3

#: The speeds are compared where both exceed this fraction of the charged vesicle's speed
#: at the start: closer to rest both fall to zero and their ratio says nothing.
MOVING = 0.05

#: The late uncharged approach: gaps below this (R0) are the film whose drainage is fitted.
FILM_WINDOW = 0.05


# --- one scene, either membrane ----------------------------------------------------------------

def with_membrane(scene, model: str):
    """A copy of ``scene`` (a Scene or a preset name) with the membrane ``model`` (a key of
    :data:`MODELS`), every other input unchanged."""
    import warnings as _w
    from ..errors import check_choice
    from ..physics.double_layer import LinearDoubleLayerWarning
    from ..scene import Scene
    check_choice("model", model, tuple(MODELS))
    sc = Scene.preset(scene) if isinstance(scene, str) else scene
    d = sc.to_dict()
    d["tension"] = {**d.get("tension", {}), "model": MODELS[model]}
    with _w.catch_warnings():
        _w.simplefilter("ignore", LinearDoubleLayerWarning)
        return Scene.from_dict(d)


def initial_speeds(scene="stiff-drop", heights=(6.0, 3.0, 2.0, 1.5), solver: str = "axi",
                   resolution: int | None = None) -> dict:
    r"""The settling speed at t = 0 (one Stokes solve, no stepping) of ``scene`` started at
    each height, with each membrane; beside them Bart's drop and Brenner's rigid sphere.

    Returns ``{"heights", "mobile", "incompressible", "bart", "brenner"}`` (lists, R0/t0,
    > 0 downwards; the spheres' for the scene's viscosity ratio, the rigid sphere's
    :math:`\frac29(1+\lambda)/K` with Brenner's drag factor :math:`K`)."""
    from ..exact import bart_settling_velocity, brenner_drag
    from ..widgets import initial_settling_velocities
    out = {"heights": [float(h) for h in heights]}
    for model in MODELS:
        sc = with_membrane(scene, model)
        out[model] = initial_settling_velocities(sc, heights, ((solver, resolution),))[
            solver if resolution is None else f"{solver}-{resolution}"]
    lam = sc.viscosity_ratio
    out["bart"] = [bart_settling_velocity(h, lam) for h in heights]
    out["brenner"] = [2.0 / 9.0 * (1.0 + lam) / brenner_drag(h) for h in heights]
    return out


# --- the runs ---------------------------------------------------------------------------------

def approach_sweep(model: str, solver: str = "axi", quick: bool = False,
                   radius_um: float = 10.0, start_height: float = 7.0) -> dict:
    """The sweep (sweep file layout) of the paper's charged and uncharged approach with one
    membrane ``model`` (a key of :data:`MODELS`)."""
    from ..errors import check_choice
    from ..sweep import load_scene_dict
    check_choice("model", model, tuple(MODELS))
    scene = load_scene_dict("paper-charged")
    scene["tension"] = {**scene.get("tension", {}), "model": MODELS[model]}
    uncharged = {"series": [f"{model}-uncharged"], "radius_um": [float(radius_um)],
                 "charged": [False], "start_height": [float(start_height)]}
    uncharged["t_end_s"] = [UNCHARGED_T_END_S_QUICK if quick else UNCHARGED_T_END_S]
    grids = [{"series": [f"{model}-charged"], "radius_um": [float(radius_um)],
              "start_height": [float(start_height)]}, uncharged]
    return {"name": f"incompressible-{model}{'-quick' if quick else ''}", "scene": scene,
            "solver": solver, "wall_time_s": SAFETY_WALL_S, "grids": grids,
            "max_steps": MAIN_STEPS_QUICK if quick else MAIN_STEPS}


def run_approaches(out, solver: str = "axi", quick: bool = False, workers: int | None = None,
                   progress=False, resume: bool = True) -> dict:
    """Run :func:`approach_sweep` for both membranes into ``out/<model>/``.

    Returns ``{(model, charged): {"row": row, "trajectory": Trajectory or None}}`` for
    ``model`` in :data:`MODELS` and ``charged`` in (True, False).  A model the solver
    does not support gives ``error`` rows (the solver's refusal as the message).
    """
    from ..sweep import run_sweep
    from ..dynamics.trajectory import Trajectory
    from ..physics.double_layer import LinearDoubleLayerWarning
    runs = {}
    for model in MODELS:
        folder = Path(out) / model
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", LinearDoubleLayerWarning)
            rows = run_sweep(approach_sweep(model, solver, quick), out=folder, workers=workers,
                             progress=progress, resume=resume)
        for r in rows:
            charged = str(r["series"]).endswith("-charged")
            p = folder / "runs" / str(r.get("run")) / "trajectory.npz"
            tr = Trajectory.load(p) if r.get("run") and p.exists() else None
            runs[(model, charged)] = {"row": r, "trajectory": tr}
    return runs


#: Statuses whose trajectory is a result: the charged approach ends at rest, the uncharged
#: one at its end time or where its film reached molecular thickness.
RESULT_STATUS = {True: ("equilibrium",), False: ("end_time", "molecular_film")}


def _usable(runs, model, charged):
    run = runs.get((model, charged))
    if not run or run["trajectory"] is None:
        return None
    return run if run["row"].get("status") in RESULT_STATUS[charged] else None


def _why(runs, model, charged) -> str:
    run = runs.get((model, charged))
    if not run:
        return f"no {model} run"
    r = run["row"]
    what = "charged" if charged else "uncharged"
    return (f"the {model} {what} run ended as {r.get('status')}"
            + (f": {r['message']}" if r.get("message") else ""))


# --- speeds against height ------------------------------------------------------------------

def speed_at_heights(traj, heights) -> np.ndarray:
    """Settling speed :math:`-\\dot z_c` of ``traj`` at these centroid heights (NaN outside
    the heights the run passed through).  The approach is monotone in height."""
    h = np.asarray(traj.centroid_height, dtype=float)
    u = -np.asarray(traj.velocity, dtype=float)
    order = np.argsort(h)
    h, u = h[order], u[order]
    x = np.asarray(heights, dtype=float)
    out = np.interp(x, h, u)
    # the start's centroid is the requested height to round-off
    tol = 1e-6 * max(1.0, abs(h[-1]))
    out[(x < h[0] - tol) | (x > h[-1] + tol)] = np.nan
    return out


def speed_difference(runs, heights=FIGURE_HEIGHTS, n_grid: int = 200) -> dict:
    r"""Mobile against incompressible speeds at the same centroid height.

    For each of ``charged`` True and False, the relative difference
    :math:`d = U_{mobile}/U_{incompressible} - 1` at ``heights`` (NaN where a run did not
    pass) and over the whole approach: ``n_grid`` heights spanning both runs, where both
    speeds exceed :data:`MOVING` of the starting speed.  Returns
    ``{charged: {"heights", "mobile", "incompressible", "difference", "min", "max",
    "median", "span"}}``, or ``{charged: {"missing": why}}``.
    """
    out = {}
    for charged in (True, False):
        a, b = _usable(runs, "mobile", charged), _usable(runs, "incompressible", charged)
        if a is None or b is None:
            why = _why(runs, "mobile" if a is None else "incompressible", charged)
            out[charged] = {"missing": why}
            continue
        ta, tb = a["trajectory"], b["trajectory"]
        hs = np.asarray(heights, dtype=float)
        ua, ub = speed_at_heights(ta, hs), speed_at_heights(tb, hs)
        lo = max(np.min(ta.centroid_height), np.min(tb.centroid_height))
        hi = min(np.max(ta.centroid_height), np.max(tb.centroid_height))
        grid = np.linspace(lo, hi, n_grid)
        ga, gb = speed_at_heights(ta, grid), speed_at_heights(tb, grid)
        u0 = -float(np.asarray(tb.velocity)[0])
        moving = (ga > MOVING * u0) & (gb > MOVING * u0)
        d = ga[moving] / gb[moving] - 1.0
        gd = np.full(grid.shape, np.nan)
        gd[moving] = d
        ok = (ua > MOVING * u0) & (ub > MOVING * u0)      # False where NaN
        dh = np.full(hs.shape, np.nan)
        dh[ok] = ua[ok] / ub[ok] - 1.0
        out[charged] = {"heights": hs, "mobile": ua, "incompressible": ub, "difference": dh,
                        "min": float(d.min()) if d.size else math.nan,
                        "max": float(d.max()) if d.size else math.nan,
                        "median": float(np.median(d)) if d.size else math.nan,
                        "span": (float(grid[moving].min()), float(grid[moving].max()))
                        if d.size else (math.nan, math.nan),
                        "grid": grid, "grid_difference": gd}
    return out


def mobile_incompressible(runs, heights=FIGURE_HEIGHTS, claimed: float = CLAIMED) -> Claim:
    """The claim's row: the smallest relative speed difference the two membranes show over
    the approach, charged and uncharged, against the paper's ``claimed`` bound."""
    st = ("Particles with mobile and immobilised interfaces settle at velocities that differ "
          f"by less than {claimed:.1%} under the paper's conditions (computed: the uniform-"
          "tension membrane against the locally incompressible one).")
    name = "mobile_incompressible_runs"
    d = speed_difference(runs, heights)
    if all("missing" in v for v in d.values()):
        return _missing(name, st, "; ".join(v["missing"] for v in d.values()))
    parts = []
    for charged in (True, False):
        v = d[charged]
        what = "charged" if charged else "uncharged"
        if "missing" in v:
            parts.append(f"{what}: not computed ({v['missing']})")
            continue
        at = ", ".join(f"h = {h:g}: {x:+.1%}" for h, x in zip(v["heights"], v["difference"])
                       if math.isfinite(x))
        parts.append(f"{what}: mobile/incompressible - 1 = {at}; over the approach "
                     f"{v['min']:+.1%} to {v['max']:+.1%} (centre heights "
                     f"{v['span'][0]:.3g}-{v['span'][1]:.3g})")
    finite = [abs(x) for v in d.values() if "missing" not in v
              for x in np.asarray(v["grid_difference"]) if math.isfinite(x)]
    if not finite:
        return _missing(name, st, f"no height where both vesicles move faster than "
                        f"{MOVING:.0%} of the starting speed")
    smallest = min(finite)
    grows = [v["difference"][np.isfinite(v["difference"])] for v in d.values()
             if "missing" not in v]
    if grows and all(x.size > 1 and x[-1] > x[0] for x in grows):
        parts.append("the difference grows toward the wall (the paper expects it to be "
                     "larger far from the wall)")
    return Claim(name, st, "; ".join(parts), _verdict(smallest < claimed),
                 f"R0 = 10 um, 214 nm (charged) and no charge, from a centre height of 7 R0; "
                 f"speeds compared at the same centre height where both exceed {MOVING:.0%} "
                 "of the starting speed; the claim holds if the difference falls below "
                 f"{claimed:.1%} anywhere (smallest |difference| {smallest:.2%})", smallest)


# --- rest and drainage --------------------------------------------------------------------

def rest_time(traj, rel: float = 0.01) -> float:
    """First time (t0) after which the gap stays within ``rel`` of its final value."""
    t, g = np.asarray(traj.t, dtype=float), np.asarray(traj.gap, dtype=float)
    off = np.abs(g - g[-1]) > rel * abs(g[-1])
    if not off.any():
        return float(t[0])
    last = np.nonzero(off)[0][-1]
    return float(t[min(last + 1, t.size - 1)])


def _seconds(t0_units: float, radius_um: float = 10.0) -> float:
    from ..units import PhysicalParameters
    return PhysicalParameters.from_user(radius_um=radius_um).time_s(float(t0_units))


def drainage(runs, window: float = FILM_WINDOW) -> dict:
    r"""The uncharged film of each membrane: the fit of
    :func:`~vesiclekit.paper.claims_experiment.slowing_law_fit` below ``window`` R0 (exponent
    :math:`n` of :math:`v \propto h^n`, exponential against thin-film law), the gap at the
    end and when it passed 0.01 R0; and ``ratio``, the mobile over the incompressible speed
    at the same gaps of the film (median, and the gaps it spans).  Returns
    ``{model: {...} or {"missing": why}, "ratio": ...}``."""
    out = {}
    for model in MODELS:
        run = _usable(runs, model, False)
        if run is None:
            out[model] = {"missing": _why(runs, model, False)}
            continue
        tr = run["trajectory"]
        fit = slowing_law_fit(tr.t, tr.gap, window)
        t, g = np.asarray(tr.t, float), np.asarray(tr.gap, float)
        below = np.nonzero(g < 0.01)[0]
        out[model] = {**fit, "t_end": float(t[-1]), "gap_end": float(g[-1]),
                      "status": run["row"]["status"],
                      "t_gap_0.01": float(t[below[0]]) if below.size else math.nan}
    out["ratio"] = math.nan
    if all("missing" not in out[m] for m in MODELS):
        ta = runs[("mobile", False)]["trajectory"]
        tb = runs[("incompressible", False)]["trajectory"]
        lo = max(np.min(ta.gap), np.min(tb.gap))
        gaps = np.geomspace(lo, window, 30) if lo < window else np.array([])
        if gaps.size:
            ua = _speed_at_gap(ta, gaps)
            ub = _speed_at_gap(tb, gaps)
            ok = (ua > 0) & (ub > 0)
            if ok.any():
                out["ratio"] = float(np.median(ua[ok] / ub[ok]))
                out["ratio_gaps"] = (float(gaps[ok].min()), float(gaps[ok].max()))
    return out


def _speed_at_gap(traj, gaps):
    g, u = np.asarray(traj.gap, float), -np.asarray(traj.velocity, float)
    order = np.argsort(g)
    return np.interp(gaps, g[order], u[order])


def drainage_claim(runs, window: float = FILM_WINDOW) -> Claim:
    """The row: the uncharged film drains by the same law with both membranes (the exponent
    is set by the shape) and faster with the mobile one (up to four times, the stress-free
    side of the film)."""
    st = ("Lubrication: an immobile membrane drains the uncharged film by the same law as a "
          "mobile one (v ~ gap^n with n = 1 for a sphere, 3 for a flattened disc), up to four "
          "times slower (a film with a stress-free side carries four times the flux).")
    name = "drainage_mobile_incompressible"
    d = drainage(runs, window)
    if any("missing" in d[m] for m in MODELS):
        return _missing(name, st, "; ".join(d[m]["missing"] for m in MODELS if "missing" in d[m]))
    if any(d[m].get("n", 0) < 5 for m in MODELS):
        return _missing(name, st, f"fewer than 5 saved states below a gap of {window:g} R0 "
                        "in one of the runs")
    parts = []
    for m in MODELS:
        v = d[m]
        parts.append(f"{m}: v ~ gap^{v['exponent']:.2f} below {window:g} R0 ({v['better']} law "
                     f"fits better), gap {v['gap_end']:.3g} R0 at t = {v['t_end']:.4g} t0 "
                     f"({_seconds(v['t_end']):.0f} s, {v['status']})")
    n_m, n_i = d["mobile"]["exponent"], d["incompressible"]["exponent"]
    r = d["ratio"]
    parts.append(f"mobile/incompressible speed at the same film gap {r:.3g} (median)")
    ok = abs(n_m - n_i) < 0.5 and 1.0 < r <= 4.5
    return Claim(name, st, "; ".join(parts), _verdict(ok),
                 f"the uncharged R0 = 10 um approach from 7 R0; the same law meaning exponents "
                 f"within 0.5 of each other, and the mobile film faster by a factor between 1 "
                 "and 4.5", n_i - n_m)


# --- the figure ----------------------------------------------------------------------------

_STYLE = {("mobile", True): ("C0", "-"), ("incompressible", True): ("C3", "-"),
          ("mobile", False): ("C0", "--"), ("incompressible", False): ("C3", "--")}


def plot_approaches(runs, axes=None, path=None):
    """Four panels: speed against gap (with Bart's drop and Brenner's sphere), the relative
    difference against centre height, the uncharged gap against time, and the film's speed
    against its gap (log-log, with slopes 1 and 3).  Draws on ``axes`` (four matplotlib
    axes) or a new figure; writes a PNG to ``path`` if given.  Returns the figure."""
    from ..exact import bart_settling_velocity, brenner_drag
    if axes is None:
        from matplotlib.figure import Figure
        fig = Figure(figsize=(10.5, 7.6))
        axes = fig.subplots(2, 2).ravel()
    else:
        axes = np.asarray(axes).ravel()
        fig = axes[0].figure
    a0, a1, a2, a3 = axes
    for (model, charged), run in sorted(runs.items(), key=lambda kv: (not kv[0][1], kv[0][0])):
        tr = run["trajectory"]
        if tr is None:
            continue
        col, ls = _STYLE[(model, charged)]
        label = f"{model}, {'charged (214 nm)' if charged else 'uncharged'}"
        ok = run["row"].get("status") in RESULT_STATUS[charged]
        if not ok:
            label += f" [{run['row'].get('status')}]"
        g, u = np.asarray(tr.gap), -np.asarray(tr.velocity)
        keep = (g > 0) & (u > 0)
        a0.plot(g[keep], u[keep], color=col, ls=ls, lw=1.3, label=label)
        if not charged:
            t = np.asarray(tr.t)
            a2.plot(t, g, color=col, ls=ls, lw=1.3, label=label)
            # the film's speed from the saved gaps (smooth where the saved velocity is not)
            v = -np.gradient(g, t)
            film = (g > 0) & (v > 0) & (g < 0.2)
            a3.loglog(g[film], v[film], color=col, ls=ls, lw=1.3, label=label)
    gaps = np.geomspace(1e-3, 6.0, 150)
    a0.plot(gaps, [bart_settling_velocity(1 + x) for x in gaps], "k:", lw=1.0,
            label=r"Bart: spherical drop, $\lambda = 1$")
    a0.plot(gaps, [(4 / 9) / brenner_drag(1 + x) for x in gaps], "k-.", lw=1.0,
            label="Brenner: rigid sphere")
    a0.set(xscale="log", yscale="log", ylim=(1e-4, 1.0), xlabel=r"gap $h/R_0$",
           ylabel=r"settling speed $U/(R_0/t_0)$", title="speed against the gap")
    a0.legend(fontsize=6.5, loc="lower right")

    d = speed_difference(runs)
    hs = np.asarray(FIGURE_HEIGHTS)
    exact = [(4 / 9) / brenner_drag(h) for h in hs]
    a1.plot(hs, [bart_settling_velocity(h) / e - 1 for h, e in zip(hs, exact)], "k:",
            marker=".", label="exact spheres: Bart / Brenner - 1")
    for charged, ls in ((True, "-"), (False, "--")):
        v = d[charged]
        if "missing" in v:
            continue
        a1.plot(v["grid"], v["grid_difference"], "C2", ls=ls, lw=1.3,
                label=f"runs, {'charged' if charged else 'uncharged'}")
        a1.plot(v["heights"], v["difference"], "C2o", ms=3)
    a1.axhline(CLAIMED, color="C3", lw=0.8, label="the paper's bound, 0.1%")
    a1.axhline(0.2, color="0.6", lw=0.8, ls=":", label="free space, 20%")
    a1.set(xlabel=r"centre height $z_c/R_0$", ylabel=r"$U_{mobile}/U_{incompressible} - 1$",
           title="relative speed difference", ylim=(-0.05, None))
    a1.legend(fontsize=6.5)

    a2.set(yscale="log", xlabel=r"time $t/t_0$", ylabel=r"gap $h/R_0$",
           title="uncharged approach: film drainage")
    a2.legend(fontsize=6.5)
    g = np.geomspace(3e-4, 0.05, 10)
    for n, style in ((1, "0.5"), (3, "0.75")):
        a3.loglog(g, 1e-4 * (g / 0.01) ** n, color=style, lw=0.8,
                  label=rf"slope {n} ($v\propto h^{n}$)")
    a3.set(xlabel=r"gap $h/R_0$", ylabel=r"$-dh/dt\;/(R_0/t_0)$",
           title="the film's drainage law")
    a3.legend(fontsize=6.5)
    fig.text(0.01, 0.005, "Synthetic: vesiclekit runs of the paper's R0 = 10 um scene with the "
             "uniform-tension (mobile) and the locally incompressible membrane; exact curves "
             "for spheres.", fontsize=6.5, color="0.35")
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    if path is not None:
        fig.savefig(path, dpi=130)
    return fig


# --- the table and the registration --------------------------------------------------------

def approach_table(runs, heights=FIGURE_HEIGHTS) -> list:
    """One row per height and charge state: both speeds and their relative difference."""
    rows = []
    d = speed_difference(runs, heights)
    for charged, v in d.items():
        if "missing" in v:
            continue
        for h, a, b, x in zip(v["heights"], v["mobile"], v["incompressible"], v["difference"]):
            rows.append({"charged": charged, "centroid_height": float(h),
                         "speed_mobile": float(a), "speed_incompressible": float(b),
                         "difference": float(x)})
    return rows


def incompressible_claims(out, solver: str = "axi", quick: bool = False,
                          workers: int | None = None, progress=False) -> list:
    """Run both membranes' approaches into ``out/incompressible/`` and write
    ``out/incompressible.png`` and ``out/incompressible.csv``; return the two claims."""
    from ..sweep import write_csv
    out = Path(out)
    runs = run_approaches(out / "incompressible", solver, quick, workers, progress)
    if any(r["trajectory"] is not None for r in runs.values()):
        plot_approaches(runs, path=out / "incompressible.png")
    write_csv(out / "incompressible.csv", approach_table(runs) or
              [{"charged": None, "centroid_height": None, "speed_mobile": None,
                "speed_incompressible": None, "difference": None}])
    return [mobile_incompressible(runs), drainage_claim(runs), rest_claim(runs)]


def rest_claim(runs, rel: float = 0.01) -> Claim:
    """The time the charged vesicle takes to come to rest, with each membrane, and its rest
    gap (a force balance: the same for both)."""
    st = ("The equilibrium gap is a force balance, the same for a mobile and an immobile "
          "membrane; only the time to reach it depends on the surface condition.")
    name = "rest_mobile_incompressible"
    a, b = _usable(runs, "mobile", True), _usable(runs, "incompressible", True)
    if a is None or b is None:
        return _missing(name, st, _why(runs, "mobile" if a is None else "incompressible", True))
    ta, tb = rest_time(a["trajectory"], rel), rest_time(b["trajectory"], rel)
    ga, gb = float(a["row"]["gap"]), float(b["row"]["gap"])
    dg = gb / ga - 1.0
    ours = (f"rest gap {ga:.4g} R0 mobile, {gb:.4g} R0 incompressible ({dg:+.2%}); within "
            f"{rel:.0%} of it after {ta:.4g} t0 ({_seconds(ta):.0f} s) mobile, {tb:.4g} t0 "
            f"({_seconds(tb):.0f} s) incompressible (ratio {tb / ta:.3g})")
    return Claim(name, st, ours, _verdict(abs(dg) < 0.01),
                 "R0 = 10 um, 214 nm, from 7 R0 to equilibrium; the same gap meaning within 1%",
                 dg)
