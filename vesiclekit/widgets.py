"""Widget callbacks for the lessons: plain functions first, widgets second.

Each ``*_panel`` function takes ordinary keyword arguments, computes with the
library, draws, and returns the numbers it showed, so a notebook (and the test
run) can call it once at its defaults.  ``explore_*`` wraps a panel in
ipywidgets sliders; it imports ipywidgets only when called.
"""
from __future__ import annotations

import math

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
