"""Figures of the physics lessons (units and forces, bending, the area reservoir, DLVO).

Each function draws on an optional matplotlib ``ax`` and only draws: the numbers come
from the library or from :mod:`vesiclekit.widgets`.  Every axis names its quantity and
unit, every line is in a legend.
"""
from __future__ import annotations

import math

import numpy as np

from .units import PhysicalParameters


def _ax(ax):
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(figsize=(5, 3.5))
    return ax


#: How the lessons write the dimensionless groups (symbols, never code names).
GROUP_LABELS = {
    "g0": r"$g_0 = \Delta\rho\, g R_0^4/\kappa_b$",
    "kappa_ie": r"$\kappa R_0 = R_0/\lambda_D$",
    "psi_ie": r"$\psi_{ie}$ (contact pressure in $\kappa_b/R_0^3$)",
    "K_ext": r"$K_{ext} = K_A R_0^2/\kappa_b$",
}


def plot_groups_vs_radius(ax=None, debye_nm=214.0, kappa_kT=40.0, delta_rho=35.0,
                          radius_um=(1.0, 50.0), mark_um=None):
    """The four dimensionless groups against the radius, for this Debye length, bending
    rigidity and density excess; ``mark_um`` draws the chosen vesicle."""
    ax = _ax(ax)
    r = np.logspace(math.log10(radius_um[0]), math.log10(radius_um[1]), 60)
    ps = [PhysicalParameters.from_user(radius_um=x, debye_nm=debye_nm, kappa_kT=kappa_kT,
                                       delta_rho=delta_rho) for x in r]
    for name, label in GROUP_LABELS.items():
        ax.loglog(r, [getattr(p, name) for p in ps], label=label)
    if mark_um is not None:
        ax.axvline(mark_um, color="k", lw=0.8, label=f"this vesicle, $R_0$ = {mark_um:.3g} µm")
    ax.set_xlabel(r"vesicle radius $R_0$ (µm)")
    ax.set_ylabel("value of the group (dimensionless)")
    ax.legend(frameon=False, fontsize=7)
    return ax


def plot_pressure_vs_gap(ax, gap_um, curves, rest_gap_um=None, weight_pa=None, logx=False):
    """Pressures (Pa) against the gap (µm): ``curves`` is ``{label: values}`` (magnitudes
    are drawn, on a log axis); ``rest_gap_um`` marks where a rigid sphere rests and
    ``weight_pa`` the weight of the vesicle per unit of its cross-section."""
    ax = _ax(ax)
    gap_um = np.asarray(gap_um, dtype=float)
    for k, (label, values) in enumerate(curves.items()):
        v = np.abs(np.asarray(values, dtype=float))
        v = np.where(v > 0, v, np.nan)
        (ax.loglog if logx else ax.semilogy)(gap_um, v, ["-", "--", ":", "-."][k % 4],
                                              label=label)
    if weight_pa is not None:
        ax.axhline(weight_pa, color="0.4", lw=0.8, ls=":",
                   label=r"weight / cross-section, $\frac{4}{3}\Delta\rho\, g R_0$")
    if rest_gap_um is not None and math.isfinite(rest_gap_um):
        ax.axvline(rest_gap_um, color="C3", lw=0.8, label="rigid sphere at rest")
    ax.set_xlabel(r"gap $h$ between membrane and glass (µm)")
    ax.set_ylabel("pressure magnitude (Pa)")
    ax.legend(frameon=False, fontsize=7)
    return ax


def plot_strain_vs_tension(ax, law, run_point=None):
    """Area strain against reduced tension on a log axis, from
    :func:`vesiclekit.widgets.strain_tension_curves` (``law``): the full Evans-Rawicz law,
    its two halves, the strain released by the undulation spectrum, the crossover."""
    ax = _ax(ax)
    s = law["Sigma"]
    ax.semilogx(s, law["evans_rawicz"], lw=2, label="Evans-Rawicz (what the solvers use)")
    ax.semilogx(s, law["entropic"], "--", label=r"undulations only, $\ln(1+c\Sigma A)/(8\pi\bar\kappa)$")
    ax.semilogx(s, law["direct"], ":", label=r"direct stretching only, $\Sigma/K_{ext}$")
    if "spectrum" in law:
        ax.semilogx(s, law["spectrum"], "-.", label="released by the undulation spectrum")
    ax.axvline(law["crossover"], color="0.5", lw=0.8,
               label=rf"crossover $\Sigma^* = K_{{ext}}/(8\pi\bar\kappa)$ = {law['crossover']:.3g}")
    if run_point is not None:
        ax.plot(*run_point, "o", color="C3", label="the paper's vesicle at rest (a run)")
    ax.set_xlabel(r"reduced tension $\Sigma = \sigma R_0^2/\kappa_b$")
    ax.set_ylabel(r"area strain $\alpha = (A - A_0)/A_0$")
    ax.set_ylim(0, max(0.03, 1.2 * float(np.nanmax(law["entropic"][s <= 10 * law["crossover"]]))))
    ax.legend(frameon=False, fontsize=7)
    return ax


def plot_undulation_spectrum(ax, spectra):
    """Mean square undulation amplitude per mode against the mode number l (log-log):
    ``spectra`` is ``{label: (l, amplitude)}``."""
    ax = _ax(ax)
    for label, (l, a) in spectra.items():
        ax.loglog(l, a, label=label)
    ax.set_xlabel(r"mode number $l$ (wavelength $\approx 2\pi R_0/l$)")
    ax.set_ylabel(r"$\langle|u_{lm}|^2\rangle$ (dimensionless, $u = \delta r/R_0$)")
    ax.legend(frameon=False, fontsize=7)
    return ax
