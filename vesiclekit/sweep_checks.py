"""What a sweep file may hold, checked before any run starts (:mod:`vesiclekit.sweep`).

A sweep value is checked as the scene would check it: numbers must be numbers (not
booleans, not strings) in the scene's ranges (:data:`vesiclekit.scene.RANGES`,
:data:`vesiclekit.units.USER_RANGES`), booleans real ``true``/``false``.  A grid value
is named by its table and index (``grid.charged[1] = 0 is a number: must be true or
false``).  Grid keys that set the same input of the scene are refused together, as a
scene file refuses its pairs (:data:`EXCLUSIVE`): otherwise one of them would be run
and the other written into the row.  The sweep file itself is read as a scene file is
(:func:`vesiclekit.toml_files.read_toml`): a folder, a binary file or text that is not
UTF-8 gives one line naming the file.
"""
from __future__ import annotations

from .errors import (ParameterError, check_bool, check_choice, check_int, check_number,
                     check_string, _fmt, _kind)

#: Grid keys that give the same scene input, which a scene file refuses together
#: (``vesicle.radius_um`` and ``vesicle.g0``, ``electrostatics.debye_nm`` and
#: ``electrostatics.salt_mM``), and the two ways of giving the end time.
EXCLUSIVE = (("radius_um", "g0", "the size (g0 is converted to a radius for a physical "
              "base)"),
             ("debye_nm", "salt_mM", "the Debye length (salt_mM sets it)"),
             ("t_end", "t_end_s", "the end time (t0 or seconds)"))

#: Grid keys that only act on a charged point (``charged = false`` drops them).
CHARGE_KEYS = ("debye_nm", "salt_mM")


def _user(key):
    """A physical input in the units of the scene file, range from USER_RANGES."""
    def check(name, value):
        from .units import USER_RANGES
        lo, hi, unit, _ = USER_RANGES[key]
        return check_number(name, value, ge=lo, le=hi, unit=unit)
    return check


def _scene_range(dotted):
    def check(name, value):
        from .scene import RANGES
        return check_number(name, value, **RANGES[dotted])
    return check


def _solver(name, value):
    from .solvers import NAMES
    return check_choice(name, value, tuple(NAMES))


#: grid key -> check(name, value): the check the scene applies to the input it sets
GRID_CHECKS = {
    "series": check_string,
    "radius_um": _user("radius_um"),
    "g0": _scene_range("vesicle.g0"),
    "debye_nm": _user("debye_nm"),
    "salt_mM": _user("salt_mM"),
    "charged": check_bool,
    "kappa_kT": _scene_range("vesicle.kappa_kT"),
    "viscosity_ratio": _scene_range("fluid.viscosity_ratio"),
    "start_height": _scene_range("start.height"),
    "solver": _solver,
    "resolution": lambda name, v: check_int(name, v, ge=0),
    "t_end_s": lambda name, v: check_number(name, v, gt=0, unit="s"),
    "t_end": lambda name, v: check_number(name, v, gt=0, allow_inf=True, unit="t0"),
}


def check_grid(grid, where: str) -> dict:
    """Check one grid table (``where``: ``grid`` or ``grids[2]``) and return it.

    Every value is checked by :data:`GRID_CHECKS` (named ``where.key[i]``); a pair of
    :data:`EXCLUSIVE` keys, or ``charged = false`` beside a key of
    :data:`CHARGE_KEYS`, is refused in one line naming both keys.
    """
    if not isinstance(grid, dict):
        raise ParameterError(f"{where} = {_fmt(grid)} is {_kind(grid)}: a sweep grid must be "
                             "a table of lists")
    unknown = [k for k in grid if k not in GRID_CHECKS]
    if unknown:
        raise ParameterError(f"unknown grid key(s) {', '.join(map(_fmt, unknown))} in "
                             f"[{where}]: allowed are {', '.join(GRID_CHECKS)}")
    for key, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ParameterError(f"{where}.{key} = {_fmt(values)} is {_kind(values)}: must "
                                 "be a non-empty list")
        for i, v in enumerate(values):
            GRID_CHECKS[key](f"{where}.{key}[{i}]", v)
    for a, b, what in EXCLUSIVE:
        if a in grid and b in grid:
            raise ParameterError(f"{where}.{a} and {where}.{b} are both given: both set "
                                 f"{what}, give one of them")
    if False in grid.get("charged", ()):
        both = [k for k in CHARGE_KEYS if k in grid]
        if both:
            raise ParameterError(
                f"{where}.charged holds false and {where}.{both[0]} is given: an uncharged "
                f"point has no {both[0]}; put the uncharged points in a [[grids]] table of "
                "their own")
    return grid


def check_time_keys(data: dict, where: str = "sweep") -> None:
    """Refuse ``t_end`` beside ``t_end_s`` at the top of a sweep (one end time)."""
    if data.get("t_end") is not None and data.get("t_end_s") is not None:
        raise ParameterError(f"{where} t_end and t_end_s are both given: both set the end "
                             "time (t0 or seconds), give one of them")


