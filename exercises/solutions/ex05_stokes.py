"""Worked solutions of exercises/05-stokes.md."""
import math

import numpy as np

from vesiclekit.tri.reference_kernels import blake_tensor
from vesiclekit.validation import validate


def stokeslet(x, y, g):
    """5.1: u = g/r + r (r.g)/r^3, r = x - y (units of |F|/(8 pi mu))."""
    r = np.asarray(x, float) - np.asarray(y, float)
    d = math.sqrt(r @ r)
    return np.asarray(g, float) / d + r * (r @ np.asarray(g, float)) / d ** 3


def wall_decay_exponent(height=1.0, distances=(20.0, 30.0, 40.0, 50.0), plot=False):
    """5.2: speed of a normal point force along z = height, fitted power law."""
    g, y = np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, height])
    d = np.geomspace(2.0, 50.0, 30)
    speed = np.array([np.linalg.norm(blake_tensor(np.array([x, 0.0, height]), y) @ g) for x in d])
    free = np.array([np.linalg.norm(stokeslet([x, 0.0, height], y, g)) for x in d])
    if plot:
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots()
        ax.loglog(d, speed, label="above the wall (Blake)")
        ax.loglog(d, free, label="free space (Stokeslet)")
        ax.set_xlabel("distance along the wall d/R0")
        ax.set_ylabel("speed u 8 pi mu R0 / F")
        ax.legend()
        plt.show()
    far = np.array([np.linalg.norm(blake_tensor(np.array([x, 0.0, height]), y) @ g)
                    for x in distances])
    return float(-np.polyfit(np.log(distances), np.log(far), 1)[0])


def validation_error(case="brenner", height=1.2, level=3):
    """5.3: the 3D solver's relative error on one case."""
    return validate(case, "3d", height, 1.0, level)["rel_error"]


def naive_error(level=2):
    """5.4: the plain vertex rule with the self term dropped, f = -z n on the unit sphere."""
    from vesiclekit.tri.validation import sphere_geometry
    geom = sphere_geometry(level)
    x, n, w = geom.points, geom.normals, geom.weights
    f = -x[:, 2:3] * n
    u = np.zeros_like(x)
    for i in range(len(x)):
        r = x[i] - x
        d = np.linalg.norm(r, axis=1)
        d[i] = np.inf
        u[i] = ((f * w[:, None]) / d[:, None]).sum(0) + \
            (r * ((r * f).sum(1) * w / d ** 3)[:, None]).sum(0)
    u /= 4 * math.pi
    # centroid velocity: dV/dt-weighted; U_z = (1/V) sum z (u.n) w
    volume = np.sum(x * n, axis=1) @ w / 3.0
    U = -np.sum(x[:, 2] * np.sum(u * n, axis=1) * w) / volume
    return abs(U - 8 / 15) / (8 / 15)


def speed_ratio(lam):
    """5.5a: U_drop / U_sphere = F_Stokes / F_HR = 3 (1 + lam) / (2 + 3 lam)."""
    return 3.0 * (1.0 + lam) / (2.0 + 3.0 * lam)


def membrane_speed_ratio(height=3.0, plot=False):
    """5.5b: the stiff-drop scene at t = 0 with the mobile and the incompressible membrane."""
    from vesiclekit.scene import Scene
    from vesiclekit.widgets import initial_settling_velocities
    speeds = {}
    for model in ("evans-rawicz", "incompressible"):
        d = Scene.preset("stiff-drop").to_dict()
        d["tension"]["model"] = model
        speeds[model] = initial_settling_velocities(Scene.from_dict(d), (height,),
                                                    (("axi", None),))["axi"][0]
    if plot:
        import matplotlib.pyplot as plt
        lam = np.geomspace(0.01, 100.0, 100)
        plt.semilogx(lam, speed_ratio(lam))
        plt.xlabel("viscosity ratio lambda")
        plt.ylabel("U_drop / U_sphere")
        plt.show()
    return speeds["evans-rawicz"] / speeds["incompressible"]


if __name__ == "__main__":
    from vesiclekit import checks
    checks.check_stokeslet_function(stokeslet)
    checks.check_wall_decay_exponent(wall_decay_exponent())
    checks.check_validation_error("brenner", 1.2, 3, validation_error("brenner", 1.2, 3))
    checks.check_naive_error(2, naive_error(2))
    checks.check_drop_sphere_ratio(speed_ratio)
    checks.check_membrane_speed_ratio(3.0, membrane_speed_ratio(3.0))
