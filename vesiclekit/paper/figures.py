"""The paper's simulated figures, regenerated over its parameter range.

The runs are two sweeps (:mod:`vesiclekit.sweep`) with a ``series`` tag per
figure; each runs on local processes or a Dask cluster and resumes.  The series:

* ``fig5-charged`` / ``fig5-uncharged``: settling from 7 radii (R0 = 5, 10,
  20 um, Debye length 214 nm; and an uncharged R0 = 10 um vesicle for one hour);
* ``fig7``: equilibrium over radii 1-50 um for Debye lengths 214 nm and 5.5 nm;
* ``fig9``: the same at 214 nm for stiffer membranes (2x and 4x 40 kT);
* ``spim-charged`` / ``spim-uncharged``: the paper's light-sheet condition (no
  calcein: Debye length 300 nm; g0 = 3, R0 = 6.16 um; from 7 radii), the charged
  vesicle to rest and its uncharged twin for :data:`SPIM_UNCHARGED_S`, seen through
  the SPIM's 15 s images and mirror-centroid gap (:mod:`vesiclekit.instruments`);
* ``fig8-salt`` / ``fig8-uncharged``: 3 mM salt against no charge, the gap
  after the experiment's one hour (a sweep of its own, :func:`fig8_sweep`): each run
  ends at the hour, at rest, or where its uncharged film drains below a molecule;
  ``--quick`` compares the two after Fig. 5's first minute instead.

Fig. 7's heaviest vesicles at 5.5 nm still drain their film at the scene's end time
(2000 t0): they end there, marked as not at rest.

Every budget is physical (an end time, the molecular film) or counted (accepted
steps): the figures and tables are functions of their inputs, the same on local
processes and on a Dask cluster.  Wall-clock time only stops a run as a safety
net (:data:`SAFETY_NET_S`), and a run it stops is marked as such.

The paper's figures carry no data in its text: what is compared is the
simulated content, and the numbers and claims the text states
(:mod:`vesiclekit.paper.claims`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import check_choice
from ..solvers import SOLVERS

#: Rows at these statuses are results; any other status is marked in the figures.
RESULT_STATUS = {"fig5-charged": ("equilibrium",), "fig5-uncharged": ("end_time",),
                 "spim-charged": ("equilibrium",), "spim-uncharged": ("end_time",),
                 "fig7": ("equilibrium",), "fig9": ("equilibrium",),
                 "fig8-salt": ("end_time", "equilibrium"),
                 "fig8-uncharged": ("end_time", "equilibrium")}

#: A physical end before the hour (not a failure): the film drained below a molecule
#: (:data:`vesiclekit.sweep.MOLECULAR_FILM_NM`), where the continuum model ends.
MOLECULAR = "molecular_film"

NO_DATA = ("The paper's figures carry no data in its text: these figures are the simulated "
           "content regenerated over the paper's parameter range, and the comparison is with "
           "the numbers and claims the text states (claims.md).")


def _radii(lo, hi, n):
    return [float(f"{r:.3g}") for r in np.geomspace(lo, hi, n)]


#: Counted budgets of the paper's runs, in accepted steps per run: what a figure or a CSV
#: shows is a function of its inputs, the same on any machine and scheduler.  A run that
#: spends its budget before its own end is marked (status ``step_budget``, its last state)
#: and a later run with a larger budget continues it from its checkpoint.
#: The main sweep (Figs. 5, 7, 9, the instruments): every point ends by its own status
#: (at most about 1200 steps, the uncharged hour of Fig. 5); the count is there so that
#: a change of the solver that slows a run shows as a marked point, not an endless run.
MAIN_STEPS = 1500
#: the same in ``--quick``: every point ends by its own status (the 214 nm points come to
#: rest in under 200 steps, the 5.5 nm films of R0 = 1-3 um in about 300, the SPIM's
#: uncharged minute in 360); a count of steps only if a change of the solver slows them
MAIN_STEPS_QUICK = 400
#: the uncharged Fig. 5 run of ``--quick`` (s of physical time): its first minute, down to
#: a gap of about 0.005 R0, instead of the hour (1200 steps)
QUICK_UNCHARGED_S = 60.0
#: the Fig. 8 budget within the full ``paper`` run: a count its runs do not reach (each
#: ends at the hour, at rest or at the molecular film; the longest, the uncharged hour at
#: R0 = 50 um, in about 1700 steps), so that a solver change that slows them shows as a
#: marked point that ``paper --only fig8`` continues, not as an endless run
FIG8_STEPS_FIRST = 4000
#: the Fig. 8 sweep run alone (``paper --only fig8``): no budget but the hour itself (an
#: uncharged film drains all hour with steps of about 1.5 t0: R0 = 50 um, 1700 steps)
FIG8_STEPS = None
#: ``--quick``: R0 = 10 um only, both runs to :data:`QUICK_UNCHARGED_S` (the uncharged one
#: is Fig. 5's, computed once), with the main sweep's budget; the figure says "after 1 min"
FIG8_STEPS_QUICK = MAIN_STEPS_QUICK

#: The wall-clock safety net of each run (s): far above what a run within its budget takes
#: (a step of the default meridian takes well under a second); a run it stops is marked as
#: such (status ``timeout``), never shown as a result
SAFETY_NET_S = 3600.0
#: ... of the Fig. 8 runs alone, which follow hours of physical time
FIG8_SAFETY_NET_S = 6 * 3600.0


#: length of the SPIM series (s): 12 images 15 s apart (the charged vesicle is at rest
#: from about 20 s on)
SPIM_DURATION_S = 180.0
#: the uncharged twin's run (s): 5 images; its film is below 0.01 R0 after 30 s and
#: drains ever more slowly (and expensively) from there
SPIM_UNCHARGED_S = 60.0
#: ... in ``--quick`` (s): 3 images, the film below 0.01 R0
SPIM_UNCHARGED_S_QUICK = 30.0


def spim_grids(quick: bool = False) -> list:
    """The SPIM series' grids (:func:`vesiclekit.instruments.spim.spim_scene_dict` on the
    sweep's base scene: its fluid, membrane and glass charge)."""
    from ..instruments.spim import SPIM_DEBYE_NM, spim_radius_um
    R = round(spim_radius_um(), 4)
    return [{"series": ["spim-charged"], "radius_um": [R], "debye_nm": [SPIM_DEBYE_NM],
             "start_height": [7.0]},
            {"series": ["spim-uncharged"], "radius_um": [R], "charged": [False],
             "start_height": [7.0],
             "t_end_s": [SPIM_UNCHARGED_S_QUICK if quick else SPIM_UNCHARGED_S]}]


def _fig8_radii(quick: bool) -> list:
    return [10.0] if quick else _radii(1, 50, 6)


def paper_sweep(solver: str = "axi", quick: bool = False) -> dict:
    """The sweep (sweep file layout) behind Figs. 5, 7 and 9; ``quick`` is a coarse grid.

    Fig. 8 is a sweep of its own (:func:`fig8_sweep`), with budgets of its own.  Each
    run ends by its own status or at :data:`MAIN_STEPS` (:data:`MAIN_STEPS_QUICK`)
    accepted steps; :data:`SAFETY_NET_S` of wall-clock time is a safety net only.
    """
    from ..sweep import load_scene_dict
    check_choice("solver", solver, tuple(SOLVERS))
    if quick:
        # the default meridian (49 nodes, more where a scene needs them): a coarser one
        # saves little per step and needs many more steps to settle a tiny-Debye film
        # the 5.5 nm films of Fig. 7 at the radii they settle within the budget
        r5, r7, r7_thin, r9 = [5.0, 10.0], [1.0, 5.0, 10.0, 30.0], [1.0, 2.0, 3.0], [10.0, 30.0]
        resolution, steps = SOLVERS[solver].quick_resolution, MAIN_STEPS_QUICK
        uncharged_s = QUICK_UNCHARGED_S
    else:
        r5, r7, r9 = [2.0, 5.0, 10.0, 20.0, 50.0], _radii(1, 50, 10), _radii(1, 50, 10)
        r7_thin = r7
        resolution, steps = None, MAIN_STEPS
        uncharged_s = 3600.0
    grids = [
        {"series": ["fig5-charged"], "radius_um": r5, "debye_nm": [214.0], "start_height": [7.0]},
        {"series": ["fig5-uncharged"], "radius_um": [10.0], "charged": [False],
         "start_height": [7.0], "t_end_s": [uncharged_s]},
    ] + ([{"series": ["fig7"], "radius_um": r7, "debye_nm": [214.0, 5.5], "start_height": [3.0]}]
         if r7_thin is r7 else
         [{"series": ["fig7"], "radius_um": r7, "debye_nm": [214.0], "start_height": [3.0]},
          {"series": ["fig7"], "radius_um": r7_thin, "debye_nm": [5.5], "start_height": [3.0]}]) + [
        {"series": ["fig9"], "radius_um": r9, "debye_nm": [214.0], "kappa_kT": [80.0, 160.0],
         "start_height": [3.0]},
    ] + spim_grids(quick)
    return {"name": "paper-quick" if quick else "paper", "scene": load_scene_dict("paper-charged"),
            "solver": solver, "resolution": resolution, "max_steps": steps,
            "wall_time_s": SAFETY_NET_S, "grids": grids}


def fig8_sweep(solver: str = "axi", quick: bool = False, alone: bool = True) -> dict:
    """The Fig. 8 sweep: 3 mM salt against no charge, each run to one hour of physical time.

    An uncharged film drains for the whole hour, and the hour is 412 t0 at R0 = 1 um but
    20 600 t0 at 50 um (t0 is inversely proportional to R0).  Run ``alone``
    (``paper --only fig8``) no count of steps (:data:`FIG8_STEPS`); within the full
    ``paper`` run (``alone=False``) :data:`FIG8_STEPS_FIRST`, a count its runs do not
    reach, which a later ``--only fig8`` would continue from the checkpoints.  ``quick`` keeps one radius, R0 = 10 um, and ends both runs at
    :data:`QUICK_UNCHARGED_S` (the uncharged one is then Fig. 5's): the gaps after the
    first minute, not after the hour.  A film that drains below a molecule (1 nm) stops its run there
    (status ``molecular_film``, :mod:`vesiclekit.sweep`).
    """
    from ..sweep import load_scene_dict
    check_choice("solver", solver, tuple(SOLVERS))
    hour = QUICK_UNCHARGED_S if quick else 3600.0
    # one grid per radius, smallest first: the short hours (618 t0 at 1 um) finish first,
    # and the charged and uncharged runs of one radius come out together
    grids = []
    for r in _fig8_radii(quick):
        grids += [{"series": ["fig8-uncharged"], "radius_um": [r], "charged": [False],
                   "start_height": [7.0], "t_end_s": [hour]},
                  {"series": ["fig8-salt"], "radius_um": [r], "salt_mM": [3.0],
                   "start_height": [7.0], "t_end_s": [hour]}]
    return {"name": "paper-fig8-quick" if quick else "paper-fig8",
            "scene": load_scene_dict("paper-charged"), "solver": solver,
            "resolution": SOLVERS[solver].quick_resolution if quick else None,
            "max_steps": (FIG8_STEPS_QUICK if quick else
                          FIG8_STEPS if alone else FIG8_STEPS_FIRST),
            "wall_time_s": FIG8_SAFETY_NET_S if alone and not quick else SAFETY_NET_S,
            "grids": grids}


def paper_sweeps(solver: str = "axi", quick: bool = False) -> dict:
    """The figures' sweeps of ``python -m vesiclekit paper``, by the folder each runs in
    (Fig. 8 with the budget :data:`FIG8_STEPS_FIRST`; the claims add the membranes'
    approaches, :mod:`vesiclekit.paper.claims_incompressible`)."""
    return {"sweep": paper_sweep(solver, quick),
            "sweep-fig8": fig8_sweep(solver, quick, alone=False)}


# --- tables ------------------------------------------------------------------------------

def _ok(row):
    return row.get("status") in RESULT_STATUS.get(row.get("series"), ("equilibrium",))


def _num(v):
    return math.nan if v is None else float(v)


def rigid_gap(radius_um: float, debye_nm: float, kappa_kT: float = 40.0) -> float:
    """Equilibrium gap (R0) of an undeformed sphere with the paper's parameters."""
    from ..units import PhysicalParameters
    from ..physics.electrostatics import rigid_sphere_equilibrium_gap
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm, kappa_kT=kappa_kT)
    try:
        return rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie)
    except ValueError:
        return math.nan


def _trajectory(out, row):
    from ..dynamics.trajectory import Trajectory
    p = Path(out) / "runs" / row["run"] / "trajectory.npz"
    return Trajectory.load(p) if p.exists() else None


def fig5_table(rows, out) -> list:
    """One row per saved step of each Fig. 5 run: settling speed against the gap."""
    from ..units import PhysicalParameters
    table = []
    for r in rows:
        if not str(r.get("series", "")).startswith("fig5"):
            continue
        tr = _trajectory(out, r)
        if tr is None:
            continue
        p = PhysicalParameters.from_user(radius_um=r["radius_um"])
        for gap, h, u, t in zip(tr.gap, tr.centroid_height, tr.velocity, tr.t):
            table.append({"series": r["series"], "radius_um": r["radius_um"],
                          "charged": r["charged"], "t": float(t), "t_s": p.time_s(float(t)),
                          "gap": float(gap), "centroid_height": float(h),
                          "speed": -float(u), "speed_um_s": -p.velocity_um_s(float(u)),
                          "status": r["status"]})
    return table


def reference_curves(gaps) -> list:
    """Bart's drop, Hadamard-Rybczynski and Brenner's rigid sphere at these gaps (R0/t0)."""
    from ..exact import (bart_settling_velocity, brenner_drag, hadamard_rybczynski)
    hr = hadamard_rybczynski(1.0)
    stokes_rigid = 4.0 / 9.0          # (2/9) drho g R^2/mu in units R0/t0 with lambda = 1
    return [{"gap": float(g), "bart": bart_settling_velocity(1.0 + g),
             "hadamard_rybczynski": hr, "brenner": stokes_rigid / brenner_drag(1.0 + g)}
            for g in gaps]


def fig7_table(rows) -> list:
    out = []
    for r in rows:
        if r.get("series") != "fig7":
            continue
        rg = rigid_gap(r["radius_um"], r["debye_nm"])
        out.append({"g0": r["g0"], "radius_um": r["radius_um"], "debye_nm": r["debye_nm"],
                    "gap": r["gap"], "gap_um": r["gap_um"], "area_strain": r["area_strain"],
                    "status": r["status"], "rigid_gap": rg, "rigid_gap_um": rg * r["radius_um"],
                    "t_equilibrium_s": r.get("t_equilibrium_s"),
                    "resolution": r.get("resolution"), "steps": r.get("steps"),
                    "message": r.get("message")})
    return sorted(out, key=lambda x: (x["debye_nm"] or 0, x["g0"] or 0))


def fig8_table(rows) -> list:
    out = []
    for r in rows:
        if not str(r.get("series", "")).startswith("fig8"):
            continue
        out.append({"series": r["series"], "g0": r["g0"], "radius_um": r["radius_um"],
                    "charged": r["charged"], "debye_nm": r["debye_nm"], "gap": r["gap"],
                    "gap_um": r["gap_um"], "t_end_s": r.get("t_end_s"),
                    "t_final_s": r.get("t_final_s"), "speed": None if r.get("velocity") is None else -r["velocity"],
                    "status": r["status"], "resolution": r.get("resolution"),
                    "steps": r.get("steps"), "message": r.get("message")})
    return sorted(out, key=lambda x: (x["series"], x["g0"] or 0))


def fig9_table(rows) -> list:
    out = []
    for r in rows:
        if r.get("series") == "fig9" or (r.get("series") == "fig7" and r.get("debye_nm") == 214.0):
            out.append({"g0": r["g0"], "g0_40kT": None if r["g0"] is None
                        else r["g0"] * r["kappa_kT"] / 40.0,
                        "radius_um": r["radius_um"], "kappa_kT": r["kappa_kT"],
                        "debye_nm": r["debye_nm"], "area_strain": r["area_strain"],
                        "tension": r["tension"], "status": r["status"],
                        "message": r.get("message")})
    return sorted(out, key=lambda x: (x["kappa_kT"] or 0, x["g0"] or 0))


def log_fit(g0, strain):
    r"""Least-squares :math:`\alpha = a + b\ln g_0`; returns ``(a, b, R^2)``."""
    x, y = np.log(np.asarray(g0, float)), np.asarray(strain, float)
    if len(x) < 3:
        return math.nan, math.nan, math.nan
    b, a = np.polyfit(x, y, 1)
    res = y - (a + b * x)
    tot = np.sum((y - y.mean()) ** 2)
    return float(a), float(b), float(1.0 - np.sum(res**2) / tot) if tot > 0 else math.nan


def measurement_table(rows, out, solver="axi") -> list:
    """SPIM gap and Eq. 1 fit of every equilibrium shape (Fig. 7 and 9 runs)."""
    from .measure import measure_run
    table = []
    for r in rows:
        if r.get("series") not in ("fig7", "fig9") or r.get("status") != "equilibrium":
            continue
        try:
            m = measure_run(Path(out) / "runs" / r["run"], r.get("solver", solver))
        except (ValueError, OSError) as exc:
            table.append({"run": r["run"], "status": "error", "message": str(exc)})
            continue
        table.append({"series": r["series"], "g0": r["g0"], "radius_um": r["radius_um"],
                      "debye_nm": r["debye_nm"], "kappa_kT": r["kappa_kT"],
                      "gap": r["gap"], "spim_gap": m["spim_gap"],
                      "spim_gap_R0": m["spim_gap_R0"], "gap_um": r["gap_um"],
                      "spim_gap_um": m["spim_gap"] * r["radius_um"],
                      "area_strain": r["area_strain"], "fit_strain": m["fit_strain"],
                      "outline_strain": m["outline_strain"], "fit_alpha": m["alpha"],
                      "fit_beta": m["beta"], "fit_rms": m["rms"], "status": r["status"]})
    return table


# --- plots -------------------------------------------------------------------------------

def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _note(fig, text):
    fig.text(0.01, 0.005, text, fontsize=6.5, color="0.35", ha="left", va="bottom", wrap=True)


def _finish(plt, fig, path, note, bottom=0.04):
    """Every figure's end: the note at the foot, the layout above it, the PNG, closed."""
    _note(fig, note)
    fig.tight_layout(rect=(0, bottom, 1, 1))
    fig.savefig(path, dpi=130)
    plt.close(fig)


def plot_fig5(table, path):
    from ..units import PhysicalParameters
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.2, 4.8))
    series = {}
    for r in table:
        series.setdefault((r["series"], r["radius_um"]), []).append(r)
    for i, ((name, R), pts) in enumerate(sorted(series.items())):
        g = np.array([p["gap"] for p in pts])
        u = np.array([p["speed"] for p in pts])
        keep = g > 0
        charged = name.endswith("charged") and not name.endswith("uncharged")
        label = (f"charged, R0 = {R:g} um (214 nm)" if charged
                 else f"uncharged, R0 = {R:g} um")
        line, = ax.plot(g[keep], np.clip(u[keep], 1e-9, None), lw=1.6 if R == 10 else 1.0,
                        ls="-" if charged else "--", label=label)
        st = pts[-1]["status"]
        if st not in RESULT_STATUS[name]:
            net = st == SAFETY_NET
            ax.plot(g[keep][-1:], np.clip(u[keep][-1:], 1e-9, None), "*" if net else "x",
                    ms=9, mfc="none" if net else None, color=line.get_color(),
                    label=f"run ends: {SAFETY_NET_LABEL if net else st} (R0 = {R:g} um)")
    gaps = np.geomspace(1e-3, 7.0, 200)
    ref = reference_curves(gaps)
    ax.plot(gaps, [r["bart"] for r in ref], "k:", lw=1.2, label=r"Bart: spherical drop, $\lambda = 1$")
    ax.plot(gaps, [r["brenner"] for r in ref], "k-.", lw=1.0, label="Brenner: rigid sphere")
    ax.axhline(ref[0]["hadamard_rybczynski"], color="0.5", lw=0.8,
               label="Hadamard-Rybczynski (no wall)")
    ax.axvline(0.2, color="C3", lw=0.6, ls=":", label="gap 0.2 R0 (paper: electrostatics negligible beyond)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_ylim(1e-4, 1.0)
    ax.set_xlabel(r"gap to the wall $h/R_0$")
    ax.set_ylabel(r"settling speed $U/(R_0/t_0)$")
    p = PhysicalParameters.from_user(radius_um=10.0)
    k = p.velocity_scale * 1e6
    sec = ax.secondary_yaxis("right", functions=(lambda u: u * k, lambda v: v / k))
    sec.set_ylabel(r"settling speed for $R_0$ = 10 $\mu$m ($\mu$m/s)")
    ax.set_title("Fig. 5: settling speed against the gap")
    ax.legend(fontsize=6.5, loc="lower right")
    _finish(plt, fig, path, NO_DATA)


#: The status of a run the wall-clock safety net stopped: marked apart (a star), since
#: how far it got depends on the machine
SAFETY_NET = "timeout"
SAFETY_NET_LABEL = "stopped by the wall-clock safety net"


def _mark(ax, xs, ys, ok, color, label, statuses=None):
    """Mark the points that are not results at their last state: x for a run stopped by
    its budget of steps or a failure, a star for one the wall-clock safety net stopped."""
    xs, ys, ok = np.asarray(xs, float), np.asarray(ys, float), np.asarray(ok, bool)
    net = np.array([st == SAFETY_NET for st in statuses] if statuses is not None
                   else [False] * len(xs), bool)
    bad = ~ok & np.isfinite(ys) & (ys > 0)
    if np.any(bad & ~net):
        ax.plot(xs[bad & ~net], ys[bad & ~net], "x", ms=8, color=color, label=label)
    if np.any(bad & net):
        ax.plot(xs[bad & net], ys[bad & net], "*", ms=10, mfc="none", color=color,
                label=f"{label}: {SAFETY_NET_LABEL}")


def plot_fig7(table, path):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.2, 4.8))
    for i, D in enumerate(sorted({r["debye_nm"] for r in table}, reverse=True)):
        pts = [r for r in table if r["debye_nm"] == D]
        g0 = [r["g0"] for r in pts]
        gap = [_num(r["gap"]) for r in pts]
        ok = [r["status"] == "equilibrium" for r in pts]
        c = f"C{i}"
        good = [(x, y) for x, y, o in zip(g0, gap, ok) if o]
        if good:
            ax.plot(*zip(*good), "o--", color=c, label=f"simulation, Debye length {D:g} nm")
        _mark(ax, g0, gap, ok, c, f"not at equilibrium, {D:g} nm (last state)",
              [r["status"] for r in pts])
        gs = np.geomspace(min(g0), max(g0), 24)
        from ..sweep import radius_for_g0
        ax.plot(gs, [rigid_gap(radius_for_g0(x), D) for x in gs], ":", color=c, lw=1,
                label=f"rigid sphere, {D:g} nm")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$g_0 = \Delta\rho\, g R_0^4/\kappa_b$ ($\kappa_b$ = 40 kT)")
    ax.set_ylabel(r"equilibrium gap $h/R_0$")
    radii = [r["radius_um"] for r in table]
    span = (f"{min(radii):g}-{max(radii):g}" if radii and min(radii) != max(radii)
            else f"{radii[0]:g}" if radii else "")
    ax.set_title(r"Fig. 7: equilibrium gap against $g_0$ ($R_0$ = " + span + r" $\mu$m)")
    ax.legend(fontsize=7)
    _finish(plt, fig, path, NO_DATA)


def _duration(seconds) -> str:
    """A physical end time as a reader says it: "1 h", "1 min", "90 s"."""
    s = float(seconds)
    for unit, n in (("h", 3600.0), ("min", 60.0)):
        if s >= n and math.isclose(s / n, round(s / n)):
            return f"{round(s / n):d} {unit}"
    return f"{s:g} s"


def plot_fig8(table, path):
    plt = _plt()
    ends = {r["t_end_s"] for r in table if r.get("t_end_s")}
    after = _duration(ends.pop()) if len(ends) == 1 else "the end time"
    fig, ax = plt.subplots(figsize=(7.2, 4.8))
    for i, (name, label) in enumerate((("fig8-salt", "charged, 3 mM NaCl (5.55 nm)"),
                                       ("fig8-uncharged", "uncharged"))):
        pts = [r for r in table if r["series"] == name]
        if not pts:
            continue
        R = [r["radius_um"] for r in pts]
        gap = [_num(r["gap_um"]) for r in pts]
        ok = [r["status"] in RESULT_STATUS[name] for r in pts]
        mol = [r["status"] == MOLECULAR for r in pts]
        c = f"C{i + 2}"
        good = [(x, y) for x, y, o in zip(R, gap, ok) if o]
        if good:
            ax.plot(*zip(*good), "o-" if i == 0 else "s--", color=c,
                    label=f"{label}: gap after {after}")
        film = [(x, y) for x, y, m in zip(R, gap, mol) if m and math.isfinite(y)]
        if film:
            ax.plot(*zip(*film), "v", ms=8, color=c, mfc="none",
                    label=f"{label}: film below 1 nm before {after} (molecular contact)")
        _mark(ax, R, gap, [o or m for o, m in zip(ok, mol)], c,
              f"{label}: run stopped before {after} (its last state)",
              [r["status"] for r in pts])
        for x, y, r in zip(R, gap, pts):
            if not math.isfinite(y):
                # a failed run holds no state: named at its radius, never drawn as a point
                ax.annotate(f"{r['status']}: no result", (x, 0.97), xycoords=("data", "axes fraction"),
                            fontsize=6, color=c, rotation=90, ha="center", va="top")
        for r, x, y, o in zip(pts, R, gap, ok):
            if not o and math.isfinite(y) and r.get("t_final_s") is not None:
                what = ("1 nm" if r["status"] == MOLECULAR else r["status"])
                ax.annotate(f"{what} at {r['t_final_s'] / 60:.3g} min", (x, y),
                            fontsize=6, color=c, xytext=(4, 4), textcoords="offset points")
    ax.axhline(0.29, color="0.5", lw=0.8, ls=":", label="microscope resolution 0.29 um")
    ax.axhline(1e-3, color="0.3", lw=0.8, ls="-.",
               label="1 nm: a molecular film, the end of the continuum model")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"vesicle radius $R_0$ ($\mu$m)")
    ax.set_ylabel(r"gap to the glass after " + after + r" ($\mu$m)")
    ax.set_title("Fig. 8: 3 mM salt against no charge, after the experiment's hour"
                 if after == "1 h" else f"Fig. 8: 3 mM salt against no charge, after {after} "
                 "(the experiment's hour in the full run)")
    ax.legend(fontsize=7, loc="center left")
    _finish(plt, fig, path, NO_DATA + " Uncharged approaches are drainage-limited and have "
            "no equilibrium. A film that drains below 1 nm (a hydration layer, a lipid "
            "headgroup) is in molecular contact with the glass: the continuum model ends "
            "there, so the run stops (triangle, with the time it got there); x: a run "
            "stopped by its budget of steps, at its last state (star: by the wall-clock "
            "safety net); a failed run has no point, only its status at its radius.",
            bottom=0.06)


def plot_fig9(table, path, fit_min_g0: float = 1.0):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.2, 4.8))
    for i, k in enumerate(sorted({r["kappa_kT"] for r in table})):
        pts = [r for r in table if r["kappa_kT"] == k]
        x = [_num(r["g0_40kT"]) for r in pts]
        y = [_num(r["area_strain"]) for r in pts]
        ok = [r["status"] == "equilibrium" for r in pts]
        c = f"C{i}"
        good = [(a, b) for a, b, o in zip(x, y, ok) if o]
        if good:
            ax.plot(*zip(*good), "s", color=c, label=fr"simulation, $\kappa_b$ = {k:g} kT")
            fx = [a for a, b in good if a >= fit_min_g0]
            fy = [b for a, b in good if a >= fit_min_g0]
            a0, b0, r2 = log_fit(fx, fy)
            if math.isfinite(b0):
                xs = np.geomspace(min(fx), max(fx), 20)
                ax.plot(xs, a0 + b0 * np.log(xs), "--", color=c,
                        label=fr"fit $a + b\ln g_0$ ($\kappa_b$ = {k:g} kT): b = {b0:.3g}, $R^2$ = {r2:.3f}")
        _mark(ax, x, y, ok, c, f"not at equilibrium, {k:g} kT (last state)",
              [r["status"] for r in pts])
    ax.axhline(0.01, color="C3", lw=0.7, ls=":", label="strain 0.01 (paper: below in all cases)")
    ax.set_xscale("log")
    ax.set_xlabel(r"$g_0 = \Delta\rho\, g R_0^4/(40\,k_BT)$   (the paper's scaling for every $\kappa_b$)")
    ax.set_ylabel(r"equilibrium area strain $(A - A_0)/A_0$")
    ax.set_title(r"Fig. 9: area strain against $g_0$ (Debye length 214 nm)")
    ax.legend(fontsize=6.5, loc="upper left")
    _finish(plt, fig, path, NO_DATA)


def plot_measurement(table, path):
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9.5, 4.4))
    rows = [r for r in table if r.get("status") == "equilibrium"]
    lim_lo = 0.5 * min([r["gap_um"] for r in rows] + [1.0])
    for i, D in enumerate(sorted({r["debye_nm"] for r in rows}, reverse=True)):
        pts = [r for r in rows if r["debye_nm"] == D and r["kappa_kT"] == 40.0]
        if pts:
            x = np.array([r["gap_um"] for r in pts])
            y = np.array([r["spim_gap_um"] for r in pts])
            a1.plot(x[y > 0], y[y > 0], "o", color=f"C{i}", label=f"SPIM estimate, {D:g} nm")
            if np.any(y <= 0):
                a1.plot(x[y <= 0], np.full(np.sum(y <= 0), lim_lo), "v", color=f"C{i}",
                        label=f"SPIM estimate <= 0 (inside the glass), {D:g} nm")
    lim = [lim_lo, max([r["gap_um"] for r in rows] + [1])]
    a1.plot(lim, lim, "k:", lw=0.8, label="estimate = true gap")
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("true gap (um)")
    a1.set_ylabel("SPIM gap estimate (um)")
    a1.set_title("centroid/mirror gap against the true gap")
    a1.legend(fontsize=7)
    for i, k in enumerate(sorted({r["kappa_kT"] for r in rows})):
        pts = [r for r in rows if r["kappa_kT"] == k and r["area_strain"] > 1e-6
               and r["fit_strain"] > 0]
        if pts:
            a2.plot([r["area_strain"] for r in pts], [r["fit_strain"] for r in pts], "s",
                    color=f"C{i}", label=f"Eq. 1 fit, kappa_b = {k:g} kT")
    s = [r["area_strain"] for r in rows if r["area_strain"] > 1e-6]
    if s:
        a2.plot([min(s), max(s)], [min(s), max(s)], "k:", lw=0.8, label="fitted = true strain")
    a2.set_xscale("log")
    a2.set_yscale("log")
    a2.set_xlabel("true area strain")
    a2.set_ylabel("area strain from the Eq. 1 contour fit")
    a2.set_title("contour fit against the true strain")
    a2.legend(fontsize=7)
    from matplotlib.ticker import NullFormatter
    for a in (a1, a2):
        a.xaxis.set_minor_formatter(NullFormatter())
        a.yaxis.set_minor_formatter(NullFormatter())
    _finish(plt, fig, path, "The measurements applied to simulated equilibrium shapes. " + NO_DATA,
            bottom=0.05)
