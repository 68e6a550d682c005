"""Worked solutions of exercises/07-three-d.md."""
import numpy as np

import vesiclekit as vk
from vesiclekit.tri.model import TriModel


def icosphere_counts(level=3):
    """7.1: F = 20 4^L (each split makes four of one), E = 3F/2 (two triangles per edge),
    V = 2 + E - F (Euler)."""
    F = 20 * 4 ** level
    E = 3 * F // 2
    return 2 + E - F, F, E


def smallest_angles(level=2, t_end=1.0):
    """7.2: the tilted prolate with and without stabilisation; the last mesh's smallest angle."""
    scene = vk.Scene.preset("tilted-prolate")
    out = []
    for stab in (True, False):
        model = TriModel(scene, level, stabilize=stab)
        _, traj = vk.simulate(scene, "3d", model=model, t_end=t_end)
        last = np.asarray(traj.shapes[-1]).reshape(-1, 3)
        out.append(model.quality(last.ravel())["min_angle_deg"])
    return tuple(out)


def tilt_deg(vertices):
    x = vertices - vertices.mean(axis=0)
    w, v = np.linalg.eigh(x.T @ x)
    return float(np.degrees(np.arccos(abs(v[2, -1]))))


def turning_rates(tilts=(15.0, 45.0, 75.0), start_height=1.8, t_end=0.5, plot=False):
    """7.3: mean turning rate of the long axis for each starting tilt."""
    from vesiclekit.widgets_solvers import tilted_scene
    rates = {}
    for tilt in tilts:
        scene = tilted_scene(tilt, start_height)
        _, traj = vk.simulate(scene, "3d", resolution=2, t_end=t_end)
        first = np.asarray(traj.shapes[0]).reshape(-1, 3)
        last = np.asarray(traj.shapes[-1]).reshape(-1, 3)
        rates[tilt] = (tilt_deg(last) - tilt_deg(first)) / (traj.shape_times[-1] - traj.shape_times[0])
    if plot:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots()
        ax.plot(list(rates), list(rates.values()), "o-", label="level 2, h = 1.8")
        ax.set_xlabel("starting tilt (deg)")
        ax.set_ylabel("turning rate (deg per t0)")
        ax.legend()
        plt.show()
    return rates


if __name__ == "__main__":
    from vesiclekit import checks
    checks.check_icosphere_counts(3, *icosphere_counts(3))
    checks.check_stabilisation_angles(*smallest_angles())
    checks.check_turning_rates(turning_rates())
