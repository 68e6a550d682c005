"""Checks for the exercises: each compares a student's answer with the library.

A check prints one line (correct, or a hint) and returns True or False, so it
can sit at the end of a notebook cell.  The reference values come from the
library itself, never from a stored answer.
"""
from __future__ import annotations

import math

import numpy as np

from .units import PhysicalParameters
from .physics.electrostatics import debye_length
from .physics.tension import evans_rawicz_tension


def _report(ok: bool, good: str, hint: str) -> bool:
    print(("correct: " + good) if ok else ("not yet: " + hint))
    return bool(ok)


def _close(a, b, rel):
    try:
        return abs(float(a) - float(b)) <= rel * abs(float(b))
    except (TypeError, ValueError):
        return False


def check_g0(radius_um: float, value: float) -> bool:
    """Exercise 1.1: g0 for a vesicle of this radius with the paper's defaults."""
    ref = PhysicalParameters.from_user(radius_um=radius_um).g0
    ratio = float(value) / ref if ref else float("nan")
    hint = "g0 = drho g R0^4 / kappa_b with kappa_b = 40 kT and R0 in metres"
    if _close(ratio, 1e-24, 0.05) or _close(ratio, 1e24, 0.05):
        hint += " (your value is off by 1e24: R0 in um?)"
    return _report(_close(value, ref, 1e-3), f"g0 = {ref:.4g}", hint)


def check_debye_function(func) -> bool:
    """Exercise 1.2: a function salt_mM -> Debye length in nm (1:1 salt, 25 C)."""
    c = np.array([0.002e-3 * 1e3, 0.1, 3.0, 100.0])  # mM
    try:
        got = np.array([float(func(x)) for x in c])
    except Exception as exc:  # a student's function may fail in any way
        return _report(False, "", f"your function raised {type(exc).__name__}: {exc}")
    ref = np.array([debye_length(x * 1e-3) * 1e9 for x in c])
    ok = np.allclose(got, ref, rtol=5e-3)
    return _report(ok, "the Debye length falls as 1/sqrt(C): 5.55 nm at 3 mM",
                   "kappa^2 = 2 e^2 N_A C / (eps0 eps_r kT) with C in mol/m^3 (1 mM = 1 mol/m^3)")


def check_unit_bond_radius(value_um: float) -> bool:
    """Exercise 1.3: the radius (um) at which g0 = 1: gravity and bending balance."""
    p = PhysicalParameters()
    ref = (p.kappa_b / (p.delta_rho * p.gravity)) ** 0.25 * 1e6
    return _report(_close(value_um, ref, 2e-3), f"R0 = {ref:.4g} um: smaller vesicles stay round",
                   "solve drho g R0^4 = kappa_b for R0")


def check_tension_inverse(func) -> bool:
    """Exercise 1.4: a function strain -> Sigma inverting Evans-Rawicz (c = 0.1, A = 4 pi)."""
    strains = np.array([-1e-3, 1e-5, 1e-3, 5e-3, 1e-2, 2e-2])
    try:
        got = np.array([float(func(a)) for a in strains])
    except Exception as exc:
        return _report(False, "", f"your function raised {type(exc).__name__}: {exc}")
    ref = evans_rawicz_tension(strains)
    ok = np.allclose(got, ref, rtol=1e-6, atol=1e-12)
    return _report(ok, "your inverse matches to 1e-6 over negative, entropic and stretching strains",
                   "alpha(Sigma) is increasing: bisect in ln(1 + c Sigma A), not in Sigma")


def check_rigid_gap(func) -> bool:
    """Exercise 1.5: a function (g0, psi_ie, kappa_ie) -> equilibrium gap of an undeformed
    sphere for a strongly screened pressure."""
    from .physics.electrostatics import rigid_sphere_equilibrium_gap
    cases = [(20.85, 23209.5, 46.73), (20.85, 9.03e5, 1818.0), (300.0, 1e5, 100.0)]
    errs = []
    for g0, psi, kap in cases:
        try:
            got = float(func(g0, psi, kap))
        except Exception as exc:
            return _report(False, "", f"your function raised {type(exc).__name__}: {exc}")
        ref = rigid_sphere_equilibrium_gap(g0, psi, kap, mode="vertical")
        errs.append(abs(got - ref) / ref)
    ok = max(errs) < 0.02
    return _report(ok, f"within {max(errs):.1%} of the exact force balance",
                   "the push on a sphere is ~ 2 pi psi (2/kappa) * 2 exp(-kappa g / 2); "
                   "balance it with the weight 4 pi g0 / 3")


def check_settling_speed(height: float, value: float) -> bool:
    """Exercise 2.1: the settling speed of a spherical lambda = 1 drop at this height (Bart)."""
    from .exact import bart_settling_velocity
    ref = bart_settling_velocity(height, 1.0)
    return _report(_close(value, ref, 5e-3), f"U* = {ref:.5f} (8/15 far away)",
                   "read it off a run of the stiff-drop scene, or use vesiclekit.exact")


# ------------------------------------------------------------------ exercise 2: settling
def _lubrication_height(tol=0.10):
    """Centre height h/a below which the lubrication drag a/(h - a) is within ``tol``
    (relative) of Brenner's exact drag on a rigid sphere."""
    from scipy.optimize import brentq
    from .exact import brenner_drag
    return float(brentq(lambda h: 1.0 - 1.0 / ((h - 1.0) * brenner_drag(h)) - tol,
                        1.0 + 1e-4, 3.0, xtol=1e-12))


def check_lubrication_height(value: float) -> bool:
    """Exercise 2.2: the centre height h/a below which lubrication, F/(6 pi mu a U) ~
    a/(h - a), is within 10% of Brenner's exact drag."""
    ref = _lubrication_height(0.10)
    try:
        ok = abs((float(value) - 1.0) / (ref - 1.0) - 1.0) < 0.02
    except (TypeError, ValueError):
        ok = False
    return _report(ok, f"h/a = {ref:.4f}: a gap of {ref - 1:.3f} a; lubrication needs very "
                       "thin gaps (its next term is (1/5) ln(a/gap))",
                   "solve 1 - (a/(h-a)) / brenner_drag(h) = 0.10 for h with a bracketing "
                   "root finder (scipy.optimize.brentq) between 1.0001 and 3")


def check_equilibrium_gap(radius_um: float, debye_nm: float, gap_um: float) -> bool:
    """Exercise 2.3: the equilibrium gap (um) of the paper's charged vesicle with this
    radius and Debye length, from a run of the axisymmetric model."""
    from .widgets import equilibrium_gap_panel
    ref = equilibrium_gap_panel(radius_um, debye_nm, resolution=24, max_wall_s=120.0, show=False)
    hint = ("run the scene to equilibrium (vk.simulate(scene, 'axi')) and read "
            "summary['gap_um']")
    try:
        if abs(float(gap_um) / ref["rigid_gap_um"] - 1.0) < 0.01:
            hint = "that is the rigid-sphere gap: the vesicle deforms; " + hint
    except (TypeError, ValueError, ZeroDivisionError):
        pass
    return _report(_close(gap_um, ref["gap_um"], 0.02),
                   f"gap {ref['gap_um']:.3g} um, {ref['gap_um'] / ref['rigid_gap_um']:.2f} x the "
                   f"rigid sphere's {ref['rigid_gap_um']:.3g} um", hint)


# ------------------------------------------------------------------ exercise 3: curvature
def _icosphere_reference_orders(levels=(1, 2, 3, 4, 5)):
    """Fitted orders of |A - 4 pi| and |V - 4 pi/3| of the flat icosphere against the mean
    edge length (library meshes, flat-triangle area and signed volume)."""
    from .tri.mesh import icosphere
    h, ea, ev = [], [], []
    for lv in levels:
        m = icosphere(lv)
        h.append(m.edge_lengths().mean())
        ea.append(abs(m.face_areas().sum() - 4 * math.pi))
        ev.append(abs(m.signed_volume() - 4 * math.pi / 3))
    fit = lambda e: float(np.polyfit(np.log(h), np.log(e), 1)[0])   # noqa: E731
    return fit(ea), fit(ev)


def check_icosphere_orders(area_order: float, volume_order: float) -> bool:
    """Exercise 3.1: observed convergence orders of the area and the volume of the flat
    icosphere (levels 1-5) against the mean edge length."""
    ref_a, ref_v = _icosphere_reference_orders()
    try:
        ok = abs(float(area_order) - ref_a) < 0.1 and abs(float(volume_order) - ref_v) < 0.1
    except (TypeError, ValueError):
        ok = False
    return _report(ok, f"area order {ref_a:.2f}, volume order {ref_v:.2f}: flat triangles "
                       "cut the sphere's chords, an O(h^2) sagitta",
                   "fit log|error| against log(mean edge length) with np.polyfit over levels 1-5; "
                   "the order is the slope (positive when the error falls)")


def check_angle_deficits(func) -> bool:
    """Exercise 3.2: a function (vertices, faces) -> per-vertex angle deficit
    2 pi - sum of the triangle angles at the vertex; the sum is 4 pi (Gauss-Bonnet)."""
    from .tri.mesh import icosphere, spheroid, peanut
    from .tri.geometry import surface_geometry
    worst, sums = 0.0, []
    for mesh in (icosphere(2), spheroid(2, 1.5), peanut(2, 0.45)):
        try:
            got = np.asarray(func(np.array(mesh.vertices), np.array(mesh.faces)), dtype=float)
        except Exception as exc:
            return _report(False, "", f"your function raised {type(exc).__name__}: {exc}")
        g = surface_geometry(mesh, "meyer")
        ref = g.K * g.vertex_areas          # Meyer: K_i A_i = 2 pi - sum of angles
        if got.shape != ref.shape:
            return _report(False, "", f"return one deficit per vertex: shape {ref.shape}, "
                                      f"not {got.shape}")
        worst = max(worst, float(np.max(np.abs(got - ref))))
        sums.append(float(got.sum()))
    ok = worst < 1e-9
    return _report(ok, "sums of the deficits: " + ", ".join(f"{x / math.pi:.12f} pi" for x in sums)
                   + " (Gauss-Bonnet: 4 pi for every closed surface of genus 0)",
                   f"largest deviation {worst:.3g} rad: the angle at corner i of a triangle is "
                   "arccos of the normalised dot product of its two edges from i; "
                   "accumulate with np.add.at")


def check_prolate_tip_traction(aspect: float, value: float) -> bool:
    """Exercise 3.3: the exact bending traction q_b = 2(Lap_s H + 2H(H^2 - K)) at the tip of
    an equal-volume spheroid of axis ratio c/a = aspect."""
    from .tri.mesh import spheroid_axes
    from .tri.geometry import spheroid_curvatures
    a, c = spheroid_axes(aspect)
    ref = float(spheroid_curvatures(a, c, np.array([0.0]))["bending"][0])
    hint = ("at a tip both principal curvatures are c/a^2, so H^2 = K and only "
            "2 Lap_s H = -8 c (c^2 - a^2)/a^6 remains, with a = aspect^(-1/3), c = aspect^(2/3)")
    try:
        if ref != 0 and np.sign(float(value)) == -np.sign(ref):
            hint = "wrong sign: at a prolate tip the membrane pulls the tip in (q_b < 0); " + hint
    except (TypeError, ValueError):
        pass
    return _report(_close(value, ref, 1e-3), f"q_b = {ref:.5g} at the tip: "
                   + ("pulled in" if ref < 0 else "pushed out"), hint)


def check_lap_h_orders(meyer_order: float, jet_order: float) -> bool:
    """Exercise 3.4: fitted orders of the relative L2 error of Lap_s H on the prolate 1.5
    spheroid, levels 2-5, for Meyer's cotangent operator and the default jet fit."""
    from .widgets import curvature_errors
    ref = curvature_errors(1.5, (2, 3, 4, 5), ("meyer", "jet"))["orders"]
    rm, rj = ref["meyer"]["lap_H"], ref["jet"]["lap_H"]
    try:
        ok = abs(float(meyer_order) - rm) < 0.2 and abs(float(jet_order) - rj) < 0.2
    except (TypeError, ValueError):
        ok = False
    return _report(ok, f"Meyer {rm:.2f} (it diverges), jet {rj:.2f}",
                   "fit log(error) against log(mean edge length); a diverging method has a "
                   "negative order")


__all__ = [n for n in dir() if n.startswith("check_")]
