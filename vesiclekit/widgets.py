"""Widget callbacks for the lessons: plain functions first, widgets second.

Each ``*_panel`` function takes ordinary keyword arguments, computes with the
library, draws, and returns the numbers it showed, so a notebook (and the test
run) can call it once at its defaults.  ``explore_*`` wraps a panel in
ipywidgets sliders; it imports ipywidgets only when called.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import ParameterError
from .units import PhysicalParameters
from .physics.electrostatics import rigid_sphere_equilibrium_gap
# the solvers' van der Waals pressure -A/(6 pi h^3): in SI with A in J and h in m
from .physics.forces.van_der_waals import hamaker_pressure  # noqa: F401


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


def explore_tension():
    """Sliders for :func:`tension_panel`: bending rigidity, stretching modulus, radius."""
    import ipywidgets as w
    return w.interactive(tension_panel,
                         **membrane_sliders(),
                         c=w.fixed(0.1), show=w.fixed(True))


# ------------------------------------------------------------ Lesson 4: DLVO screening
#: Ion valences (cation, anion) of the electrolytes the lesson uses.
ELECTROLYTES = {"1:1": (1, 1), "2:1": (2, 1), "1:2": (1, 2), "2:2": (2, 2)}


def ionic_strength(salt_molar, electrolyte="1:1"):
    r"""Ionic strength :math:`I = \tfrac12\sum_i c_i z_i^2` (mol/L) of a fully dissociated
    salt :math:`z_+{:}z_-` at ``salt_molar`` mol/L, whose neutral formula unit holds
    :math:`z_-/\gcd` cations and :math:`z_+/\gcd` anions (CaCl2, "2:1": I = 3c; MgSO4,
    "2:2": I = 4c)."""
    if electrolyte not in ELECTROLYTES:
        raise ParameterError(f"electrolyte = {electrolyte!r} is not one of {sorted(ELECTROLYTES)}")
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
    """The double-layer pressure of the solvers, linear superposition, and the van der Waals
    pressure against the gap; and how good Derjaguin's approximation is.  The van der Waals
    attraction is one of the solvers' forces (the ``van_der_waals`` force, preset
    ``charged-van-der-waals``); the paper's scenes leave it out.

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
             rf"van der Waals $A/(6\pi h^3)$, A = {A:.2g} J (not in the paper's scenes)":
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
    """Run :func:`vesiclekit.validation.validate` for every case on every (solver, resolution).

    Returns
    -------
    list of dict
        The JSON records of ``python -m vesiclekit validate`` (case, solver, height,
        resolution, value, reference, rel_error, runtime_s), in order.
    """
    from .validation import validate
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


# the other lessons' callbacks, under the import path the lessons use
from .widgets_membrane import *  # noqa: E402,F401,F403
from .widgets_runs import *  # noqa: E402,F401,F403
