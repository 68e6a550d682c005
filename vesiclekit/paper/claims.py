"""Each number and claim the paper's text states, computed and judged.

Every function takes sweep rows (and, where a claim is about a trajectory,
the sweep's folder) and returns a :class:`Claim`: the statement, our number,
a verdict (``holds`` or ``fails``) and the condition under which that verdict
was reached.  :func:`all_claims` collects them; :func:`claims_markdown`
writes ``claims.md``.
"""
from __future__ import annotations

import math
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np

from .claim import Claim, missing as _missing, verdict as _verdict
from .figures import NO_DATA, log_fit, rigid_gap


def reference() -> dict:
    """The paper's stated numbers and the authors' code figures (``reference.toml``)."""
    text = resources.files("vesiclekit.paper").joinpath("reference.toml").read_text()
    return tomllib.loads(text)


def _eq(rows, series, **match):
    out = []
    for r in rows:
        if r.get("series") != series or r.get("status") != "equilibrium":
            continue
        if all(r.get(k) == v for k, v in match.items()):
            out.append(r)
    return sorted(out, key=lambda r: r["g0"])


# --- the claims -----------------------------------------------------------------------------

def strain_below(rows, limit: float = 0.01) -> Claim:
    st = f"Area strain at equilibrium is below {limit:g} in all cases (kappa_b = 40 kT)."
    pts = [r for s in ("fig7",) for r in _eq(rows, s, kappa_kT=40.0)]
    if not pts:
        return _missing("strain_below_0.01", st, "no equilibrium run at 40 kT")
    worst = max(pts, key=lambda r: r["area_strain"])
    over = [r for r in pts if r["area_strain"] >= limit]
    if over:
        first = min(over, key=lambda r: r["g0"])
        cond = (f"fails from g0 = {first['g0']:.3g} (R0 = {first['radius_um']:.3g} um, "
                f"{first['debye_nm']:g} nm) up; holds below")
    else:
        cond = (f"over the runs at equilibrium, g0 = {pts[0]['g0']:.3g}-{pts[-1]['g0']:.3g} "
                f"(R0 = {min(r['radius_um'] for r in pts):.3g}-"
                f"{max(r['radius_um'] for r in pts):.3g} um)")
    return Claim("strain_below_0.01", st,
                 f"largest strain {worst['area_strain']:.4g} at g0 = {worst['g0']:.3g} "
                 f"(R0 = {worst['radius_um']:.3g} um, {worst['debye_nm']:g} nm)",
                 _verdict(not over), cond, worst["area_strain"])


def electrostatics_negligible(rows, out, gap_claim: float = 0.2, tol: float = 0.01) -> Claim:
    """The gap beyond which the electrostatic push is below ``tol`` of the weight (rigid
    sphere, R0 = 10 um), and the gap where the charged and uncharged trajectories part."""
    st = f"Electrostatics is negligible beyond a gap of {gap_claim:g} R0."
    from .figures import _trajectory
    g214 = rigid_gap_fraction(10.0, 214.0, tol)
    g55 = rigid_gap_fraction(10.0, 5.5, tol)
    part = math.nan
    ch = [r for r in rows if r.get("series") == "fig5-charged" and r.get("radius_um") == 10.0]
    un = [r for r in rows if r.get("series") == "fig5-uncharged"]
    if ch and un:
        tc, tu = _trajectory(out, ch[0]), _trajectory(out, un[0])
        if tc is not None and tu is not None:
            part = parting_gap(tc.gap, -tc.velocity, tu.gap, -tu.velocity, tol)
    ours = (f"R0 = 10 um: the push on a rigid sphere exceeds {tol:.0%} of its weight below a "
            f"gap of {g214:.3g} R0 at 214 nm and {g55:.3g} R0 at 5.5 nm")
    if math.isfinite(part):
        ours += f"; simulated charged and uncharged speeds differ by {tol:.0%} from gap {part:.3g} R0"
    worst = max(g214, part) if math.isfinite(part) else g214
    return Claim("electrostatics_negligible_0.2", st, ours, _verdict(worst <= gap_claim),
                 f"fails at 214 nm for R0 = 10 um (range {worst:.3g} R0 > {gap_claim:g}); "
                 f"holds at 5.5 nm", worst)


def rigid_gap_fraction(radius_um, debye_nm, fraction) -> float:
    """Gap (R0) at which the electrostatic force on a rigid sphere is ``fraction`` of its weight."""
    from ..units import PhysicalParameters
    from ..physics.electrostatics import rigid_sphere_equilibrium_gap
    p = PhysicalParameters.from_user(radius_um=radius_um, debye_nm=debye_nm)
    return rigid_sphere_equilibrium_gap(fraction * p.g0, p.psi_ie, p.kappa_ie)


def parting_gap(gap_c, u_c, gap_u, u_u, tol=0.01) -> float:
    """Largest gap where two speed-against-gap curves differ by more than ``tol`` (relative)."""
    gc, uc = np.asarray(gap_c, float), np.asarray(u_c, float)
    gu, uu = np.asarray(gap_u, float), np.asarray(u_u, float)
    lo = max(gc.min(), gu.min())
    hi = min(gc.max(), gu.max())
    if not hi > lo:
        return math.nan
    g = np.geomspace(max(lo, 1e-6), hi, 400)
    a = np.interp(g, gc[::-1] if gc[0] > gc[-1] else gc, uc[::-1] if gc[0] > gc[-1] else uc)
    b = np.interp(g, gu[::-1] if gu[0] > gu[-1] else gu, uu[::-1] if gu[0] > gu[-1] else uu)
    bad = np.abs(a - b) > tol * np.abs(b)
    # the charged vesicle stops where its curve ends: the curves part there at the latest
    edge = gc.min()
    return float(max(g[bad].max() if np.any(bad) else 0.0, edge if edge > lo else 0.0))


def _speed_at(traj, height):
    h, u = np.asarray(traj.centroid_height), -np.asarray(traj.velocity)
    order = np.argsort(h)
    if not (h.min() <= height <= h.max()):
        return math.nan
    return float(np.interp(height, h[order], u[order]))


def size_independence(rows, out, height: float = 4.0, tol: float = 0.02) -> Claim:
    st = "Far from the wall the settling rate is independent of size in these units."
    from .figures import _trajectory
    speeds = {}
    for r in rows:
        if r.get("series") == "fig5-charged":
            tr = _trajectory(out, r)
            if tr is not None:
                speeds[r["radius_um"]] = _speed_at(tr, height)
    speeds = {k: v for k, v in speeds.items() if math.isfinite(v)}
    if len(speeds) < 2:
        return _missing("size_independence", st, "fewer than two Fig. 5 trajectories")
    v = np.array(list(speeds.values()))
    spread = float(v.max() / v.min() - 1.0)
    ours = ", ".join(f"R0 = {k:g} um: {s:.5f}" for k, s in sorted(speeds.items()))
    return Claim("size_independence", st, f"speed at centre height {height:g}: {ours} "
                 f"(spread {spread:.2%})", _verdict(spread < tol),
                 f"centre height {height:g} R0, spread below {tol:.0%} (what spread there is "
                 "comes from deformation: heavier vesicles, larger g0, deform more)", spread)


def far_field_rate(rows, out, height: float = 5.0, tol: float = 0.02) -> Claim:
    st = ("Far from the wall the simulated settling rate agrees with the measured one (the "
          "text gives no numbers: checked against Bart's spherical drop, lambda = 1).")
    from .figures import _trajectory
    from ..exact import bart_settling_velocity
    ch = [r for r in rows if r.get("series") == "fig5-charged" and r.get("radius_um") == 10.0]
    tr = _trajectory(out, ch[0]) if ch else None
    if tr is None:
        return _missing("far_field_rate", st, "no R0 = 10 um Fig. 5 trajectory")
    u = _speed_at(tr, height)
    b = bart_settling_velocity(height)
    d = u / b - 1.0
    return Claim("far_field_rate", st, f"speed {u:.5f} R0/t0 at centre height {height:g}; "
                 f"Bart {b:.5f} ({d:+.2%})", _verdict(abs(d) < tol),
                 f"R0 = 10 um, 214 nm, centre height {height:g} R0, within {tol:.0%}", d)


def debye_convergence(rows, ratio_limit: float = 1.5) -> Claim:
    st = "For large (heavy) vesicles the equilibrium gaps for 214 nm and 5.5 nm converge."
    a = {r["radius_um"]: r for r in _eq(rows, "fig7", debye_nm=214.0)}
    b = {r["radius_um"]: r for r in _eq(rows, "fig7", debye_nm=5.5)}
    both = sorted(set(a) & set(b))
    if not both:
        return _missing("debye_convergence", st, "no radius with both Debye lengths at equilibrium")
    ratios = {R: a[R]["gap"] / b[R]["gap"] for R in both}
    Rmax = both[-1]
    ours = ", ".join(f"R0 = {R:g} um: {ratios[R]:.3g}" for R in both)
    hour = {r["radius_um"]: r for r in rows if r.get("series") == "fig8-salt"
            and r.get("gap") is not None}
    extra = ""
    if Rmax in hour and hour[Rmax].get("gap_um") is not None:
        from .figures import _duration
        extra = (f"; after {_duration(hour[Rmax].get('t_end_s') or 3600.0)} the 3 mM gap at "
                 f"R0 = {Rmax:g} um is "
                 f"{hour[Rmax]['gap_um']:.3g} um ({hour[Rmax]['status']}) against "
                 f"{a[Rmax]['gap_um']:.3g} um at 214 nm")
    return Claim("debye_convergence", st, f"gap ratio 214 nm / 5.5 nm at equilibrium: {ours}{extra}",
                 _verdict(ratios[Rmax] < ratio_limit),
                 f"equilibrium, largest radius with both at equilibrium R0 = {Rmax:g} um, "
                 f"converged meaning a ratio below {ratio_limit:g}", ratios[Rmax])


def gap_falls_with_g0(rows) -> Claim:
    st = "The equilibrium gap falls as g0 grows."
    parts, ok = [], True
    for D in (214.0, 5.5):
        pts = _eq(rows, "fig7", debye_nm=D)
        if len(pts) >= 2:
            g = [r["gap"] for r in pts]
            mono = all(x > y for x, y in zip(g, g[1:]))
            ok &= mono
            parts.append(f"{D:g} nm: {g[0]:.3g} -> {g[-1]:.3g} R0 over g0 = "
                         f"{pts[0]['g0']:.3g}-{pts[-1]['g0']:.3g} "
                         f"({'monotone' if mono else 'not monotone'})")
    if not parts:
        return _missing("gap_falls", st, "fewer than two equilibrium runs per Debye length")
    return Claim("gap_falls", st, "; ".join(parts), _verdict(ok),
                 "equilibrium runs of Fig. 7")


def strain_log_growth(rows, min_g0: float = 1.0, r2_min: float = 0.98) -> Claim:
    st = ("Area strain grows like log(g0) (the logarithmic term of the Evans-Rawicz law "
          "dominates).")
    parts, ok, slope40 = [], True, math.nan
    for k in (40.0, 80.0, 160.0):
        pts = [r for r in rows if r.get("status") == "equilibrium" and r.get("kappa_kT") == k
               and r.get("debye_nm") == 214.0 and r.get("series") in ("fig7", "fig9")
               and r["g0"] * k / 40.0 >= min_g0]
        if len(pts) < 3:
            continue
        a, b, r2 = log_fit([r["g0"] for r in pts], [r["area_strain"] for r in pts])
        expect = 1.0 / (8.0 * math.pi * k)
        ok &= r2 >= r2_min
        if k == 40.0:
            slope40 = b
        parts.append(f"{k:g} kT: slope {b:.3g} per e-fold (Evans-Rawicz log term "
                     f"1/(8 pi kappa) = {expect:.3g}), R^2 = {r2:.4f}")
    if not parts:
        return _missing("strain_log_growth", st, f"fewer than 3 equilibrium runs with g0 >= {min_g0:g}")
    return Claim("strain_log_growth", st, "; ".join(parts), _verdict(ok),
                 f"fit a + b ln g0 over g0 >= {min_g0:g} at 214 nm, holding if R^2 >= {r2_min:g}",
                 slope40)


def charge_stiffens(rows) -> Claim:
    st = ("Charged vesicles show smaller strains, suggesting the charge stiffens the membrane "
          "(read against the 2x and 4x curves).")
    a = {r["radius_um"]: r for r in rows if r.get("status") == "equilibrium"
         and r.get("debye_nm") == 214.0 and r.get("series") in ("fig7", "fig9")}
    by = {}
    for r in rows:
        if r.get("status") == "equilibrium" and r.get("debye_nm") == 214.0 \
                and r.get("series") in ("fig7", "fig9"):
            by.setdefault(r["radius_um"], {})[r["kappa_kT"]] = r["area_strain"]
    ratios = [v[40.0] / v[80.0] for v in by.values() if 40.0 in v and 80.0 in v and v[80.0] > 0]
    if not ratios:
        return _missing("charge_stiffens", st, "no radius with 40 and 80 kT at equilibrium")
    m = float(np.median(ratios))
    return Claim("charge_stiffens", st, f"doubling kappa_b divides the strain by {m:.3g} "
                 f"(median over {len(ratios)} radii): a charged vesicle measured at half the "
                 "40 kT strain reads as about twice as stiff", "holds" if m > 1.5 else "fails",
                 "a model statement: the simulations cannot test the experiment, only show "
                 "that strain is a sensitive measure of kappa_b", m)


def uncharged_never_stops(rows) -> Claim:
    st = "Without electrostatics the approach is lubrication-limited and never stops."
    un = [r for r in rows if str(r.get("series", "")).endswith("uncharged")]
    if not un:
        return _missing("uncharged_never_stops", st, "no uncharged run")
    eq = [r for r in un if r["status"] == "equilibrium"]
    parts = [f"R0 = {r['radius_um']:g} um: {r['status']}"
             + (f" at gap {r['gap_um']:.3g} um" if r.get("gap_um") is not None else
                " (no state)") for r in un]
    return Claim("uncharged_never_stops", st, "; ".join(parts), _verdict(not eq),
                 "no uncharged run reaches equilibrium within one hour (a run that ends "
                 "early as molecular_film has drained its film below 1 nm, into molecular "
                 "contact with the glass; step_budget, timeout, contact or failed are budget, "
                 "safety-net or solver limits; none is an equilibrium)")


def authors_code(solver: str = "axi", resolution: int | None = None) -> list:
    """Our first-step centroid velocity beside the authors' code at h = 2.5 and 1.5."""
    from ..scene import Scene
    from ..dynamics.models import make_model
    ref = reference()["authors_code"]
    out = []
    for h, theirs, bart in zip(ref["heights"], ref["velocity"], ref["bart_velocity"]):
        scene = Scene.preset("authors-code").replace(start_height=h)
        model = make_model(solver, scene, resolution)
        y = model.initial_state()
        ours = -float(model.diagnostics(0.0, y)["velocity"])
        d = ours / theirs - 1.0
        out.append(Claim(f"authors_code_h{h:g}",
                         f"The authors' code: centroid velocity {theirs:g} at h = {h:g} "
                         f"({ref['source']}).",
                         f"{ours:.5f} ({d:+.2%}; Bart's rigid-shape drop {bart:g})",
                         _verdict(abs(d) < 0.01),
                         f"{solver} solver, the authors-code scene, first step; within 1%", d))
    return out


def stated_numbers() -> list:
    """The paper's electrostatic numbers against vesiclekit's formulas."""
    from ..physics.electrostatics import debye_length, renormalised_vesicle_potential
    ref = reference()["paper"]
    out = []
    d = debye_length(ref["salt_mM"] * 1e-3) * 1e9
    out.append(Claim("debye_3mM", f"Debye length {ref['debye_salt_nm']:g} nm with 3 mM NaCl.",
                     f"{d:.3g} nm", _verdict(abs(d / ref["debye_salt_nm"] - 1) < 0.02),
                     "1:1 electrolyte at 25 C, within 2%", d))
    d2 = debye_length(ref["calcein_counterions_uM"] * 1e-6) * 1e9
    out.append(Claim("debye_calcein", f"Debye length {ref['debye_calcein_nm']:g} nm with "
                     f"{ref['calcein_counterions_uM']:g} uM calcein counterions.", f"{d2:.4g} nm",
                     _verdict(abs(d2 / ref["debye_calcein_nm"] - 1) < 0.02),
                     "counted as a 1:1 electrolyte at 25 C, within 2%", d2))
    v = renormalised_vesicle_potential() * 1e3
    out.append(Claim("vesicle_potential", "Renormalised vesicle potential 4kT/e, around 100 mV.",
                     f"{v:.4g} mV", _verdict(abs(v / ref["vesicle_potential_mV"] - 1) < 0.05),
                     "25 C, within 5% of 100 mV", v))
    return out


def all_claims(rows, out, solver: str = "axi", quick: bool = False) -> list:
    claims = [strain_below(rows), electrostatics_negligible(rows, out),
              size_independence(rows, out), debye_convergence(rows), far_field_rate(rows, out),
              gap_falls_with_g0(rows), strain_log_growth(rows), charge_stiffens(rows),
              uncharged_never_stops(rows)]
    from ..solvers import get
    claims += authors_code(solver, get(solver).paper_resolution)
    claims += stated_numbers()
    from .claims_experiment import experiment_claims   # lazy: it imports this module
    claims += experiment_claims(rows, out)
    # the mobile against the incompressible membrane: runs of their own, beside the sweep
    from .claims_incompressible import incompressible_claims
    claims += incompressible_claims(Path(out).parent, solver, quick)
    return claims


def claims_markdown(claims, header: str = "") -> str:
    lines = ["# The paper's claims, checked", "", NO_DATA, ""]
    if header:
        lines += [header, ""]
    n_hold = sum(c.verdict == "holds" for c in claims)
    n_fail = sum(c.verdict == "fails" for c in claims)
    lines += [f"{n_hold} hold, {n_fail} fail, "
              f"{len(claims) - n_hold - n_fail} not computed.", ""]
    for c in claims:
        lines += [f"## {c.name}: **{c.verdict}**", "", f"- The paper: {c.statement}",
                  f"- Ours: {c.ours}", f"- Condition: {c.condition}", ""]
    return "\n".join(lines)
