"""Checks of sheet 5 (Stokes flow and the 3D solver's accuracy): exercises 5.1-5.5.

See :mod:`vesiclekit.checks` for what a check does and returns.
"""
from __future__ import annotations

from functools import lru_cache as _lru_cache

import numpy as np

from ._common import _report, _close, _call, _wrap_checks


# ------------------------------------------------------------------ exercise 5: Stokes flow
def check_stokeslet_function(func) -> bool:
    """Exercise 5.1: a function (x, y, g) -> velocity (3,) of a point force g at y, in units
    of |F|/(8 pi mu), for one target point x."""
    from ..widgets_solvers import stokeslet_velocity
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(6):
        x, y, g = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
        got, err = _call(func, x, y, g)
        if err:
            return _report(False, "", err)
        ref = stokeslet_velocity(x[None, :], y, g)[0]
        try:
            worst = max(worst, float(np.max(np.abs(np.asarray(got, float) - ref))
                                     / np.max(np.abs(ref))))
        except (TypeError, ValueError):
            return _report(False, "", "return the three components of the velocity")
    hint = ("the flow of a point force has two parts: one along the force, falling like 1/r, "
            "and one along the line from the force to the point")
    if worst > 0.1:
        hint += f" (largest relative deviation {worst:.2g})"
    return _report(worst < 1e-8, "your Stokeslet matches the library's to round-off", hint)


@_lru_cache(maxsize=8)
def _wall_exponent(height, distances):
    from ..widgets_solvers import wall_decay
    return wall_decay(height, distances)["wall_exponent"]


def check_wall_decay_exponent(value: float) -> bool:
    """Exercise 5.2: the exponent n of the speed ~ d^-n of a point force normal to the wall
    at height 1, along the line z = 1, fitted over distances 20 to 50."""
    ref = _wall_exponent(1.0, (20.0, 30.0, 40.0, 50.0))
    hint = ("fit log(speed) against log(distance) over the far points only: the slope is "
            "-n; in free space n = 1, so the images must cancel more than the 1/r part")
    try:
        if abs(float(value) - 1.0) < 0.1:
            hint = "n = 1 is the free-space Stokeslet: did you include the wall's images? " + hint
    except (TypeError, ValueError):
        pass
    return _report(_close(value, ref, 0.03), f"n = {ref:.2f}: above a wall a point force's "
                   "flow dies off far faster than in free space", hint)


@_lru_cache(maxsize=8)
def _validation_error(case, height, level):
    from ..validation import validate
    return validate(case, "3d", height, 1.0, level)["rel_error"]


def check_validation_error(case: str, height: float, level: int, value: float) -> bool:
    """Exercise 5.3: the relative error of the 3D solver at this icosphere level on one
    validation case (``python -m vesiclekit validate CASE --solver 3d ...``)."""
    ref = _validation_error(case, None if case == "hr" else float(height), int(level))
    return _report(_close(value, ref, 0.02), f"relative error {ref:.3g} at level {level}",
                   "run the validation case with the 3D solver at that level and read "
                   "rel_error (the --json output has it); a percentage is not a fraction")


def check_naive_error(level: int, value: float) -> bool:
    """Exercise 5.4: relative error against 8/15 of the settling speed from the naive vertex
    rule (self term dropped) on the icosphere of this level."""
    from ..widgets_solvers import naive_single_layer_sphere
    ref = naive_single_layer_sphere(int(level))["naive"]["rel_error"]
    return _report(_close(value, ref, 0.02), f"{ref:.2%}: the missing self term is the "
                   "nearest and largest contribution, and it falls only like the node spacing",
                   "drop the i = j term of the sum over nodes, take the centroid speed as the "
                   "volume flux through the surface weighted by height, and compare with 8/15")


def check_drop_sphere_ratio(func) -> bool:
    """Exercise 5.5a: a function of the viscosity ratio lambda returning the free-space
    settling speed of a spherical drop over that of a rigid sphere of the same radius and
    buoyant weight."""
    from ..exact import hadamard_rybczynski_drag
    lams = (0.0, 0.3, 1.0, 4.0, 1e3)
    got = []
    for lam in lams:
        v, err = _call(func, lam)
        if err:
            return _report(False, "", err)
        got.append(v)
    try:
        got = np.asarray(got, dtype=float)
    except (TypeError, ValueError):
        return _report(False, "", "return one number for each viscosity ratio")
    ref = np.array([1.0 / hadamard_rybczynski_drag(lam) for lam in lams])
    ok = got.shape == ref.shape and bool(np.all(np.abs(got - ref) <= 1e-6 * ref))
    hint = ("under the same weight the speed is inversely proportional to the drag; the "
            "drop's drag is Stokes' times a factor that depends on lambda")
    if got.shape == ref.shape and np.all(np.isfinite(got)):
        if np.allclose(got, 1.0 / ref, rtol=1e-6):
            hint = "that is the sphere over the drop: a drop settles faster. " + hint
        elif np.ptp(got) < 1e-9:
            hint = "your ratio does not depend on lambda. " + hint
        elif abs(got[-1] - 1.0) > 0.01:
            hint = ("a drop far more viscous than its surroundings should settle like a "
                    "solid sphere. " + hint)
    return _report(ok, "a bubble settles 3/2 times, a lambda = 1 drop 6/5 times as fast as "
                   "a solid sphere: its surface moves with the flow and the inside carries "
                   "part of the shear", hint)


@_lru_cache(maxsize=8)
def _membrane_ratio(height):
    from ..paper.claims_incompressible import initial_speeds
    s = initial_speeds("stiff-drop", (float(height),))
    return s["mobile"][0] / s["incompressible"][0]


def check_membrane_speed_ratio(height: float, value: float) -> bool:
    """Exercise 5.5b: the settling speed at t = 0 of the ``stiff-drop`` scene started at
    this centre height with the uniform-tension (mobile) membrane over that with the
    incompressible one (axisymmetric solver, default resolution)."""
    ref = _membrane_ratio(float(height))
    hint = ("start the scene with [tension] model = \"evans-rawicz\" and = \"incompressible\" "
            "at that height, read each settling speed at t = 0 and divide mobile by "
            "incompressible")
    try:
        v = float(value)
        if abs(v * ref - 1.0) < 0.02:
            hint = "that is the incompressible over the mobile speed. " + hint
        elif abs(v - 1.2) < 0.005:
            hint = "that is the free-space ratio: the wall changes it. " + hint
    except (TypeError, ValueError):
        pass
    return _report(_close(value, ref, 0.01), f"{ref:.3f} at h = {height:g}: the wall adds "
                   "to the difference the drop's mobile surface makes", hint)


_wrap_checks(globals())
__all__ = [n for n in dir() if n.startswith("check_")]
