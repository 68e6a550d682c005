"""The membrane physics, written once for both geometries.

Every function here takes the geometric quantities that the axisymmetric
meridian and the triangulated surface both provide (``H``, ``K``, ``lap_H``,
``normals``, ``height``, ``normal_z``, ``area``) and never asks which geometry
it has.  Sign convention (book/reference.md, "Conventions"): outward normal,
``H > 0`` on a sphere, ``f`` is the force per area the membrane exerts on the fluid.
Each force is a plug-in of :mod:`vesiclekit.physics.forces` (registry ``FORCES``).
"""
from .tension import (EvansRawicz, ConstantTension, IncompressibleMembrane, area_strain, tension_from_strain,
                      evans_rawicz_strain, evans_rawicz_tension)
from .electrostatics import (debye_length, glass_potential, renormalised_vesicle_potential,
                             derjaguin_pressure)
from .tractions import (Traction, bending_traction, tension_traction, gravity_traction,
                        electrostatic_pressure, membrane_traction)
from .forces import FORCES

__all__ = [
    "EvansRawicz", "ConstantTension", "IncompressibleMembrane", "area_strain", "tension_from_strain",
    "evans_rawicz_strain", "evans_rawicz_tension",
    "debye_length", "glass_potential", "renormalised_vesicle_potential", "derjaguin_pressure",
    "Traction", "bending_traction", "tension_traction", "gravity_traction",
    "electrostatic_pressure", "membrane_traction", "FORCES",
]
