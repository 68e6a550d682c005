"""Worked solutions of exercises/08-paper.md."""
import numpy as np

import vesiclekit as vk
from vesiclekit.units import PhysicalParameters
from vesiclekit.widgets import charged_scene


def equilibrium(radius_um, kappa_kT, start_height=3.0):
    scene = charged_scene(radius_um, 214.0, start_height=start_height, kappa_kT=kappa_kT)
    return vk.simulate(scene, solver="axi")


def strain_ratio(radius_um=10.0):
    """8.1: strain at 40 kT over strain at 80 kT."""
    return equilibrium(radius_um, 40.0)[0]["area_strain"] / \
        equilibrium(radius_um, 80.0)[0]["area_strain"]


def spim_gap_um(radius_um=10.0):
    """8.2: centroid height of the membrane's outline in the image (the cross-section
    curve, weighted by arc length) minus half the largest width, in um."""
    _, traj = equilibrium(radius_um, 40.0)
    from vesiclekit.paper.measure import outline
    z, r = outline(np.asarray(traj.shapes[-1]), "axi").T
    ds = np.hypot(np.diff(z), np.diff(r))
    zm = 0.5 * (z[1:] + z[:-1])
    zc = np.sum(zm * ds) / np.sum(ds)
    return float((zc - r.max()) * radius_um)


def strain_log_slope(kappa_kT=40.0, radii=(5.0, 10.0, 20.0), plot=False):
    """8.3: fit strain = a + b ln g0 over three radii."""
    g0, strain = [], []
    for R in radii:
        s, _ = equilibrium(R, kappa_kT)
        g0.append(PhysicalParameters.from_user(radius_um=R, kappa_kT=kappa_kT).g0)
        strain.append(s["area_strain"])
    b, a = np.polyfit(np.log(g0), strain, 1)
    if plot:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots()
        ax.semilogx(g0, strain, "o", label="equilibrium runs")
        xs = np.geomspace(min(g0), max(g0), 20)
        ax.semilogx(xs, a + b * np.log(xs), "--", label=f"a + b ln g0, b = {b:.3g}")
        ax.set_xlabel("g0 (-)")
        ax.set_ylabel("area strain (-)")
        ax.legend()
        plt.show()
    return float(b)


if __name__ == "__main__":
    from vesiclekit import checks
    checks.check_strain_ratio(10.0, strain_ratio(10.0))
    checks.check_spim_gap(10.0, spim_gap_um(10.0))
    checks.check_strain_log_slope(40.0, strain_log_slope(40.0))
