"""vesiclekit: slow sedimentation of charged lipid vesicles toward a charged wall.

A teaching toolkit and a research solver.  One physics layer
(:mod:`vesiclekit.physics`) written against geometric quantities; two
geometries and Stokes solvers (the axisymmetric meridian in
:mod:`vesiclekit.axi`, the triangulated surface in :mod:`vesiclekit.tri`); one
time-stepping layer (:mod:`vesiclekit.dynamics`).

    Scene -> geometry -> tractions -> Stokes solver -> velocities -> time stepper
"""
from ._version import __version__
from .units import PhysicalParameters
from .scene import Scene, Terms, Numerics, Electrostatics, preset_names
from .physics import (EvansRawicz, ConstantTension, IncompressibleMembrane, evans_rawicz_strain, evans_rawicz_tension,
                      debye_length, derjaguin_pressure, membrane_traction)
from . import exact

_LAZY = {
    # 3D meshes and discrete geometry (imported on first use: numba compiles lazily)
    "TriMesh": ("vesiclekit.tri.mesh", "TriMesh"),
    "icosphere": ("vesiclekit.tri.mesh", "icosphere"),
    "surface_geometry": ("vesiclekit.tri.geometry", "surface_geometry"),
    "bending_traction": ("vesiclekit.tri.geometry", "bending_traction"),
    "Meridian": ("vesiclekit.axi.meridian", "Meridian"),
    "validate": ("vesiclekit.validate", "validate"),
    "run_scene": ("vesiclekit.dynamics.simulate", "run_scene"),
    "simulate": ("vesiclekit.dynamics.simulate", "simulate"),
}


def __getattr__(name):
    if name in _LAZY:
        import importlib
        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'vesiclekit' has no attribute {name!r}")


__all__ = ["__version__", "PhysicalParameters", "Scene", "Terms", "Numerics", "Electrostatics",
           "preset_names", "EvansRawicz", "ConstantTension", "IncompressibleMembrane", "evans_rawicz_strain",
           "evans_rawicz_tension", "debye_length", "derjaguin_pressure", "membrane_traction",
           "exact", *_LAZY]
