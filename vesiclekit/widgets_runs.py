"""Runs behind the lessons' widgets: the scene the sliders describe, a run with a progress
tracker, a Stop button and a wall-clock safety net, and the Lesson 6 equilibrium panel
(re-exported by :mod:`vesiclekit.widgets`).
"""
from __future__ import annotations

import math

import numpy as np

from . import plot
from .errors import ParameterError
from .units import PhysicalParameters
from .dynamics.trackers import Tracker
from .physics.electrostatics import rigid_sphere_equilibrium_gap


#: The widgets' wall-clock safety net (s): long enough for every corner of their sliders
#: to reach its end (equilibrium, the end time, the step budget), so that what a widget
#: shows is the run's own and never the machine's speed; Stop ends a run earlier.
WIDGET_SAFETY_NET_S = 600.0


# ============================================================ Lesson 2: a vesicle falls
def speed_at_height(trajectory, height):
    """Settling speed (> 0 downward) of a run at a given centroid height, by linear
    interpolation of the trajectory's ``velocity`` against ``centroid_height``.

    Raises ValueError if the run never passed that height.
    """
    h = np.asarray(trajectory.centroid_height, dtype=float)
    u = -np.asarray(trajectory.velocity, dtype=float)
    if not (h.min() <= height <= h.max()):
        raise ParameterError(f"height = {height} was not crossed by this run: its centroid "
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


def capped_run(scene, solver="axi", resolution=None, max_wall_s=WIDGET_SAFETY_NET_S,
               t_end=None, trackers=(), model=None):
    """:func:`vesiclekit.simulate` for a widget: ``trackers`` (a progress bar, a Stop button,
    a live plot) plus a wall-clock safety net of ``max_wall_s`` seconds; returns
    ``(summary, trajectory)``.

    A run the safety net stops has ``summary["status"] == "capped"``, one the Stop button
    ends ``"stopped"``; both have ``capped = True`` (the result is *not* an equilibrium),
    the trajectory holds every step done and the last good state's gap, strain, ... are
    copied into the summary.
    """
    from .dynamics.simulate import simulate
    from .dynamics.trackers import WallClockCap
    cap = WallClockCap(max_wall_s, status="capped")
    summary, traj = simulate(scene, solver, model=model, resolution=resolution, t_end=t_end,
                             trackers=[cap, *trackers])
    summary["capped"] = summary["status"] in ("capped", "stopped")
    if summary["capped"]:
        last = summary.get("last_good_state") or {}
        summary.update({k: v for k, v in last.items() if k != "t"})
        summary["t_final"] = last.get("t")
    return summary, traj


#: Below this Debye length (nm) the Lesson 6 runs use :data:`THIN_LAYER_NODES` meridian nodes:
#: the thin film's drainage is cheaper to follow on the finer meridian (fewer, larger steps).
THIN_LAYER_NM = 20.0
THIN_LAYER_NODES = 65
#: The Lesson 6 runs' budget in accepted steps (counted, so the answer is a function of the
#: sliders alone): a run goes on to equilibrium, with no end time, or to this many steps.
EQUILIBRIUM_STEP_BUDGET = 4000
#: Relative error of the Lesson 6 gap from the meridian's resolution, by node count: the gap
#: at equilibrium against a 97-node run of the same scene (49 nodes: at the default
#: R0 = 10 um, 214 nm, 40 kT; 65 nodes: at the slowest corner, R0 = 20 um, 5.5 nm, 10 kT;
#: tests/test_widget_corners_solvers.py checks the latter).
RESOLUTION_ERROR = {49: 1.1e-9, 65: 1.1e-6}


class StepBudget(Tracker):
    """Ends a run after ``max_steps`` accepted steps with status ``"step_budget"``.

    The last state is a result (``ok``): a state on the way to rest, whose distance from
    the equilibrium :func:`gap_error_bound` bounds from its net force."""

    priority = 42

    def __init__(self, max_steps: int):
        self.max_steps = int(max_steps)

    def handle(self, step, run):
        if step.steps >= self.max_steps:
            from .dynamics.trackers import Finished
            fb = step.diag.get("force_balance")
            raise Finished("step_budget", ok=True, message=(
                f"step budget of {self.max_steps} steps reached at t = {step.t:.6g} t0 with "
                f"the net force at {fb:.3g} of the weight"))


def gap_error_bound(force_balance: float, kappa_ie: float) -> float:
    r"""How far (R0) a vesicle with net force ``force_balance`` (over the weight) is from
    the gap where the forces balance, for the double-layer pressure
    :math:`\psi_{ie}/\cosh(\kappa_{ie} h/2) \approx 2\psi_{ie} e^{-\kappa_{ie} h/2}`
    (:func:`vesiclekit.physics.electrostatics.derjaguin_pressure`) over the contact patch:

    .. math:: |h - h_\mathrm{eq}| \approx \frac{2\,|\ln(1 + F_z/(g_0 V))|}{\kappa_{ie}}.

    The lift at gap h is :math:`W e^{-\kappa_{ie} (h - h_\mathrm{eq})/2}` when the patch
    moves as a whole, so a lift :math:`(1 + F_z/W)\,W` lies
    :math:`2\ln(1 + F_z/W)/\kappa_{ie}` from :math:`h_\mathrm{eq}` (below it if positive,
    above it if negative).  ``inf`` when nothing holds the vesicle up
    (``force_balance <= -1``).
    """
    if force_balance is None or not math.isfinite(force_balance) or force_balance <= -1.0:
        return float("inf")
    return 2.0 * abs(math.log1p(force_balance)) / kappa_ie


def equilibrium_gap_run(radius_um=10.0, debye_nm=214.0, kappa_kT=40.0, resolution=None,
                        max_wall_s=WIDGET_SAFETY_NET_S, trackers=(),
                        max_steps=EQUILIBRIUM_STEP_BUDGET):
    """Run a charged vesicle of this radius, Debye length and bending rigidity toward the
    wall (axisymmetric solver) to rest; the numbers of :func:`equilibrium_gap_panel` and
    its trajectory.

    The run starts close to the wall (centre at 1 + max(0.3, 3 x the rigid-sphere gap));
    the equilibrium does not depend on where it starts.  ``resolution`` None takes 49
    meridian nodes, or :data:`THIN_LAYER_NODES` below :data:`THIN_LAYER_NM`.  It runs with
    no end time to equilibrium or to ``max_steps`` accepted steps (a counted budget, status
    ``"step_budget"``); either way ``gap_error_um`` is the distance from the force balance
    that the net force left implies (:func:`gap_error_bound`).  ``max_wall_s`` is a
    safety net only, and a
    run it stops says so (status ``"capped"``), as does one ended by a Stop button
    (``"stopped"``, a :class:`~vesiclekit.dynamics.trackers.StopTracker` in ``trackers``).
    """
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm, kappa_kT=kappa_kT)
    try:
        rigid = rigid_sphere_equilibrium_gap(p.g0, p.psi_ie, p.kappa_ie)
    except ValueError:
        rigid = float("nan")
    h0 = 1.0 + max(0.3, 3.0 * rigid) if math.isfinite(rigid) else 1.5
    import warnings as py_warnings
    from .physics.double_layer import LinearDoubleLayerWarning
    with py_warnings.catch_warnings(record=True) as caught:
        # the linear theory's limit is part of this run's answer: printed with it, below
        py_warnings.simplefilter("always", LinearDoubleLayerWarning)
        scene = charged_scene(radius_um, debye_nm, start_height=h0, kappa_kT=kappa_kT)
    for c in caught:
        if not issubclass(c.category, LinearDoubleLayerWarning):
            py_warnings.warn_explicit(c.message, c.category, c.filename, c.lineno)
    if resolution is None:
        resolution = THIN_LAYER_NODES if debye_nm < THIN_LAYER_NM else 49
    summary, traj = capped_run(scene, "axi", resolution=resolution, max_wall_s=max_wall_s,
                               t_end=float("inf"), trackers=[StepBudget(max_steps), *trackers])
    notes = [str(c.message) for c in caught if issubclass(c.category, LinearDoubleLayerWarning)]
    warnings = []
    if p.kappa_ie < 20:
        warnings.append(f"R0/Debye = {p.kappa_ie:.3g}: the Derjaguin pressure assumes a Debye "
                        "length much shorter than the radius (R0/Debye >> 1)")
    if summary.get("gap") is not None and summary["gap"] * p.kappa_ie < 1:
        warnings.append("the gap is thinner than one Debye length: the linear (weak-overlap) "
                        "double-layer pressure is outside its range")
    fb = float(traj["force_balance"][-1]) if len(traj) else float("nan")
    err = gap_error_bound(fb, p.kappa_ie)
    res_err = RESOLUTION_ERROR.get(int(resolution), float("nan"))
    out = {"status": summary["status"], "capped": summary.get("capped", False),
           "message": summary.get("message"),
           "gap": summary.get("gap"), "gap_um": summary.get("gap_um"),
           "force_balance": fb, "gap_error": err, "gap_error_um": p.gap_um(err),
           "resolution": int(resolution), "resolution_error": res_err,
           "rigid_gap_um": p.gap_um(rigid) if math.isfinite(rigid) else float("nan"),
           "area_strain": summary.get("area_strain"), "g0": p.g0, "kappa_R0": p.kappa_ie,
           "t0_s": p.t0, "t_final_s": p.time_s(summary["t_final"] or 0.0),
           "steps": summary["steps"], "warnings": warnings, "notes": notes, "runtime_s": summary["runtime_s"],
           "shape": np.asarray(traj.shapes[-1])}
    if out["gap"] is not None and out["gap_um"] is None:
        out["gap_um"] = p.gap_um(out["gap"])
    return out, traj, p


def equilibrium_gap_text(out, radius_um, debye_nm, kappa_kT, max_wall_s) -> str:
    """The panel's one-line report of :func:`equilibrium_gap_run`'s numbers."""
    if out["status"] == "capped":
        head = (f"STOPPED by the {max_wall_s:g} s wall-clock safety net after t = "
                f"{out['t_final_s']:.3g} s of settling: NOT an equilibrium, last")
    elif out["status"] == "stopped":
        head = (f"STOPPED by the Stop button after t = {out['t_final_s']:.3g} s of settling: "
                "NOT an equilibrium, last")
    elif not out["capped"] and out["gap"] is None:
        return f"the run {out['status']}: {out['message']}"
    elif out["status"] == "step_budget":
        head = (f"still settling after {out['t_final_s']:.3g} s ({out['steps']} steps, the "
                f"widget's budget), net force {out['force_balance']:.2g} of the weight:")
    else:
        head = f"{out['status']} after {out['t_final_s']:.3g} s of settling ({out['steps']} steps):"
    if out["gap_um"] is None:
        gap_txt = "n/a"
    elif math.isfinite(out["gap_error_um"]):
        gap_txt = (f"{_nm_or_um(out['gap_um'])} +- {_nm_or_um(out['gap_error_um'])} (net "
                   "force left)")
        if math.isfinite(out["resolution_error"]):
            gap_txt += (f" +- {_nm_or_um(out['resolution_error'] * out['gap_um'])} "
                        f"({out['resolution']} meridian nodes)")
    else:
        gap_txt = f"{_nm_or_um(out['gap_um'])} (error unknown: nothing holds it up)"
    strain_txt = "n/a" if out["area_strain"] is None else f"{out['area_strain']:.2e}"
    return (f"R0 = {radius_um:g} um, Debye {debye_nm:g} nm, kappa_b {kappa_kT:g} kT, "
            f"g0 = {out['g0']:.3g}, t0 = {out['t0_s']:.3g} s: {head} gap {gap_txt} (rigid "
            f"sphere {_nm_or_um(out['rigid_gap_um'])}), area strain {strain_txt}")


def _nm_or_um(x_um: float) -> str:
    """A length in um, written in nm below 1 um."""
    return f"{x_um * 1e3:.3g} nm" if abs(x_um) < 1.0 else f"{x_um:.3g} um"


def equilibrium_gap_panel(radius_um=10.0, debye_nm=214.0, kappa_kT=40.0, resolution=None,
                          max_wall_s=WIDGET_SAFETY_NET_S, show=True, trackers=(),
                          max_steps=EQUILIBRIUM_STEP_BUDGET):
    """:func:`equilibrium_gap_run`, drawn (shape, gap against time, speed against gap) and
    reported in one line.

    Returns
    -------
    dict
        ``status``, ``capped``, ``message``, ``gap`` (R0), ``gap_um``, ``force_balance``
        (the net force left, over the weight), ``gap_error``/``gap_error_um`` (the distance
        to the force balance it implies, :func:`gap_error_bound`), ``resolution`` and
        ``resolution_error`` (relative, :data:`RESOLUTION_ERROR`), ``rigid_gap_um``
        (undeformed sphere,
        :func:`vesiclekit.physics.electrostatics.rigid_sphere_equilibrium_gap`),
        ``area_strain``, ``g0``, ``kappa_R0`` (R0 over the Debye length), ``t0_s`` (the
        time unit in seconds), ``t_final_s``, ``steps``, ``warnings``, ``runtime_s`` and
        ``shape`` (the last meridian).
    """
    out, traj, p = equilibrium_gap_run(radius_um, debye_nm, kappa_kT, resolution, max_wall_s,
                                       trackers, max_steps)
    if show:
        import matplotlib.pyplot as plt
        from matplotlib.ticker import LogLocator
        fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(13, 3.4))
        plot.plot_shape(a1, out["shape"], label="equilibrium" if out["status"] == "equilibrium"
                        else "last shape")
        a1.legend(frameon=False, fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0),
                  ncol=2)   # above the axes, clear of the shape
        plot.plot_gap_history(a2, traj, p, rigid_gap_um=out["rigid_gap_um"])
        gaps = p.gap_um(np.asarray(traj.gap))
        if gaps.size and np.nanmax(gaps) > 10.0 * np.nanmin(gaps):
            # over more than a decade, labels at 2 and 5 only: all eight would overlap
            a2.yaxis.set_minor_locator(LogLocator(subs=(2.0, 5.0)))
        plot.plot_speed_vs_gap(a3, traj, p)
        plt.tight_layout()
        plt.show()
        print(equilibrium_gap_text(out, radius_um, debye_nm, kappa_kT, max_wall_s))
        for w in out["warnings"]:
            print("warning:", w)
        for n in out["notes"]:
            print("note:", n)
    return out


def velocity_jumps(trajectory, threshold=0.02):
    """Where a run's recorded settling speed starts to jump from one step to the next.

    Compares the recorded velocity (the Stokes solution at each accepted state) with the
    difference quotient of the centroid height between states, -(h_{k+1} - h_k)/dt_k,
    which is what the centroid actually did over the step.

    Returns
    -------
    dict
        ``onset_index``, ``onset_height``, ``onset_time`` (first step where the speed
        goes up and down again by more than ``threshold`` relative; None if it never does), ``dt_before`` (median step before it),
        ``dt_after`` (median step after), ``recorded_jump`` and ``quotient_jump`` (largest
        relative step-to-step change after the onset, of the recorded speed and of the
        difference quotient), and the arrays ``height``, ``recorded``, ``quotient`` (at the
        step midpoints, ``quotient_height``) and ``departure`` (the recorded speed over the
        difference quotient interpolated to the same height, less 1, at ``height[1:-1]``:
        small where the recorded speed is what the centroid did, alternating in sign in a
        sawtooth).
    """
    t = np.asarray(trajectory.t, dtype=float)
    h = np.asarray(trajectory.centroid_height, dtype=float)
    u = -np.asarray(trajectory.velocity, dtype=float)
    du = np.diff(u)
    jump = np.abs(du) / np.abs(u[1:])
    # a sawtooth: two consecutive changes of opposite sign, both above the threshold
    over = np.flatnonzero((du[:-1] * du[1:] < 0) & (jump[:-1] > threshold)
                          & (jump[1:] > threshold))
    dq = -np.diff(h) / np.diff(t)
    out = {"height": h, "recorded": u, "quotient": dq, "quotient_height": 0.5 * (h[1:] + h[:-1]),
           "departure": _departure(h, u, 0.5 * (h[1:] + h[:-1]), dq),
           "onset_index": None, "onset_height": None, "onset_time": None, "dt_before": None,
           "dt_after": None, "recorded_jump": float(jump.max()) if jump.size else 0.0,
           "quotient_jump": None}
    if over.size:
        i = int(over[0])
        dt = np.diff(t)
        qj = np.abs(np.diff(dq[i:])) / np.abs(dq[i + 1:])
        out.update(onset_index=i, onset_height=float(h[i]), onset_time=float(t[i]),
                   dt_before=float(np.median(dt[max(0, i - 10):i])) if i else None,
                   dt_after=float(np.median(dt[i:])), recorded_jump=float(jump[i:].max()),
                   quotient_jump=float(qj.max()) if qj.size else 0.0)
    return out


def _departure(h, u, hq, q):
    """``u(h)`` over the quotient ``q(hq)`` interpolated to ``h``, less 1 (interior points)."""
    if len(h) < 3:
        return np.zeros(0)
    order = np.argsort(hq)
    return u[1:-1] / np.interp(h[1:-1], hq[order], q[order]) - 1.0


def radius_comparison(radii_um=(5.0, 10.0, 20.0), debye_nm=214.0, start_height=3.0,
                      max_wall_s=WIDGET_SAFETY_NET_S):
    """The paper's charged vesicle at several radii, each run from ``start_height`` (radii)
    to equilibrium, with a wall-clock safety net (``summary["status"] == "capped"`` when it
    stops a run).
    Returns ``{radius: (summary, trajectory, params)}``."""
    from .units import PhysicalParameters
    out = {}
    for r in radii_um:
        s, tr = capped_run(charged_scene(r, debye_nm, start_height=start_height), "axi",
                           max_wall_s=max_wall_s)
        out[float(r)] = (s, tr, PhysicalParameters.from_user(radius_um=r, debye_nm=debye_nm))
    return out


class RemeshLog(Tracker):
    """A tracker that records the centroid height at every accepted step across which the
    model redistributed its nodes (its ``layout_version`` moved)."""

    def __init__(self):
        self.heights = []
        self.count = None

    def initialize(self, run):
        self.count = getattr(run.model, "layout_version", None)

    def handle(self, step, run):
        count = getattr(run.model, "layout_version", None)
        if count != self.count:
            self.heights.append(float(step.diag["centroid_height"]))
            self.count = count


def run_logging_remeshes(scene, solver="axi", t_end=None, resolution=None):
    """:func:`vesiclekit.simulate` that also returns the centroid heights at which the
    model redistributed its nodes: ``(summary, trajectory, remesh_heights)``."""
    from .dynamics.simulate import simulate
    log = RemeshLog()
    summary, traj = simulate(scene, solver, resolution=resolution, t_end=t_end, trackers=[log])
    return summary, traj, log.heights


#: Debye lengths the Lesson 6 slider offers (nm): the paper's 5.5 nm (3 mM) and 214 nm
#: (2 uM) exactly, and a log-spaced ladder around them (a subset of
#: :data:`vesiclekit.widgets.DEBYE_CHOICES_NM`: below 5.5 nm the films take long runs).
EQUILIBRIUM_DEBYE_NM = (5.5, 10.0, 20.0, 50.0, 100.0, 150.0, 214.0, 300.0)
#: Radii of the Lesson 6 slider (um).
RADIUS_CHOICES_UM = (3.0, 5.0, 7.0, 10.0, 15.0, 20.0)


def explore_equilibrium_gap():
    """Sliders for :func:`equilibrium_gap_panel` with Run, Stop, a progress bar and a status
    line (:class:`vesiclekit.widgets_panel.RunPanel`).

    Radius 3-20 um and Debye length 5.5-300 nm land exactly on the paper's values
    (10 um; 214 nm and 5.5 nm), bending rigidity 10-100 kT on 40 kT.  A run goes on in the
    background to equilibrium (or :data:`EQUILIBRIUM_STEP_BUDGET` steps) and states its
    gap's error; Stop ends it early, labelled as not an equilibrium."""
    import ipywidgets as w
    from .widgets_panel import RunPanel
    return RunPanel(equilibrium_gap_panel,
                    radius_um=w.SelectionSlider(options=RADIUS_CHOICES_UM, value=10.0,
                                                description="R0 (um)", continuous_update=False),
                    debye_nm=w.SelectionSlider(options=EQUILIBRIUM_DEBYE_NM, value=214.0,
                                               description="Debye (nm)",
                                               continuous_update=False),
                    kappa_kT=w.FloatSlider(value=40, min=10, max=100, step=5,
                                           description="kappa_b (kT)", continuous_update=False),
                    resolution=w.fixed(None), max_wall_s=w.fixed(WIDGET_SAFETY_NET_S),
                    max_steps=w.fixed(EQUILIBRIUM_STEP_BUDGET), show=w.fixed(True))


__all__ = ["velocity_jumps", "radius_comparison", "RemeshLog", "run_logging_remeshes",
           "speed_at_height", "charged_scene", "capped_run", "equilibrium_gap_run",
           "equilibrium_gap_text", "equilibrium_gap_panel", "EQUILIBRIUM_DEBYE_NM",
           "RADIUS_CHOICES_UM", "WIDGET_SAFETY_NET_S", "EQUILIBRIUM_STEP_BUDGET", "StepBudget", "RESOLUTION_ERROR",
           "gap_error_bound", "THIN_LAYER_NM", "THIN_LAYER_NODES", "explore_equilibrium_gap"]
