"""Checks for the exercises: each compares a student's answer with the library.

A check prints one line (correct, or a hint) and returns True or False, so it
can sit at the end of a notebook cell.  The reference values come from the
library itself, never from a stored answer.  An answer of the wrong type (None, a
string, a list where a number is asked) gets a hint too, never an exception: every
public check is wrapped by :func:`_answers_wrong_types`, which reads the check's
annotations.  A hint says what is wrong and where to look, not the method or the
value.
"""
from __future__ import annotations

# One module per exercise sheet; every public check is re-exported here, so that
# ``from vesiclekit.checks import check_g0`` and ``checks.check_g0`` work as before.
# Reference runs are cached (lru_cache): a check called twice (a right and a wrong
# answer) pays once.
from .units import (
    check_debye_function, check_g0, check_g0_curve, check_rest_time_seconds,
    check_rigid_gap, check_tension_inverse, check_unit_bond_radius,
)
from .bending import (
    check_angle_deficits, check_icosphere_orders, check_lap_h_orders,
    check_positive_eigenvalues, check_prolate_tip_traction, check_rest_aspect,
)
from .reservoir import (
    check_crossover_tension, check_released_strain, check_rest_tension,
    check_undulation_spectrum,
)
from .dlvo import (
    check_debye_electrolyte, check_derjaguin_force, check_derjaguin_validity,
    check_vdw_ratio,
)
from .stokes import (
    check_drop_sphere_ratio, check_membrane_speed_ratio, check_naive_error,
    check_stokeslet_function, check_validation_error, check_wall_decay_exponent,
)
from .axisymmetric import (
    check_equilibrium_gap, check_lubrication_height, check_settling_speed,
    check_settling_time, check_traction_work,
)
from .three_d import (
    check_icosphere_counts, check_stabilisation_angles, check_turning_rates,
)
from .paper import (
    check_spim_gap, check_strain_log_slope, check_strain_ratio,
)
from .error_and_cost import (
    check_cheapest_resolution, check_stability_exponent, check_stable_step,
)
from . import _common, axisymmetric, reservoir

# private helpers that tests/test_exercises*.py call as ``checks._name``
_report, _close, _call = _common._report, _common._close, _common._call
_answers_wrong_types = _common._answers_wrong_types
_force_balance_gap = axisymmetric._force_balance_gap
_lubrication_height = axisymmetric._lubrication_height
_shape_tension = reservoir._shape_tension

__all__ = [
    "check_angle_deficits", "check_cheapest_resolution", "check_crossover_tension",
    "check_debye_electrolyte", "check_debye_function", "check_derjaguin_force",
    "check_derjaguin_validity", "check_drop_sphere_ratio", "check_equilibrium_gap", "check_g0", "check_g0_curve",
    "check_icosphere_counts", "check_icosphere_orders", "check_lap_h_orders",
    "check_lubrication_height", "check_membrane_speed_ratio", "check_naive_error", "check_positive_eigenvalues",
    "check_prolate_tip_traction", "check_released_strain", "check_rest_aspect",
    "check_rest_tension", "check_rest_time_seconds", "check_rigid_gap",
    "check_settling_speed", "check_settling_time", "check_spim_gap",
    "check_stabilisation_angles", "check_stability_exponent", "check_stable_step",
    "check_stokeslet_function", "check_strain_log_slope", "check_strain_ratio",
    "check_tension_inverse", "check_traction_work", "check_turning_rates",
    "check_undulation_spectrum", "check_unit_bond_radius", "check_validation_error",
    "check_vdw_ratio", "check_wall_decay_exponent",
]
