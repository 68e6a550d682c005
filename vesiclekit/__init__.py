"""vesiclekit: slow sedimentation of charged lipid vesicles toward a charged wall.

A teaching toolkit and a research solver.  One physics layer
(:mod:`vesiclekit.physics`) written against geometric quantities; two
geometries and Stokes solvers (the axisymmetric meridian in
:mod:`vesiclekit.axi`, the triangulated surface in :mod:`vesiclekit.tri`); one
time-stepping layer (:mod:`vesiclekit.dynamics`).

    Scene -> geometry -> tractions -> Stokes solver -> velocities -> time stepper
"""
import sys as _sys


def _interrupt_at_startup(signum, frame):  # pragma: no cover - timing-dependent
    # an exception raised here could land inside a C extension's import, which turns it
    # into an ImportError; nothing is open or written yet, so the process just ends
    import os
    _sys.stderr.write("vesiclekit: interrupted\n")
    _sys.stderr.flush()
    os._exit(130)


# ``python -m vesiclekit``: Ctrl-C during the imports (before the command line's own
# handling, which restores Python's handler) ends the program with one line and status
# 130, not a traceback of whatever was being imported.
# (sys.argv[0] is "-m" while the package of ``-m`` is being imported)
if _sys.argv[:1] == ["-m"] and "-m" in getattr(_sys, "orig_argv", ())[:-1] and \
        _sys.orig_argv[_sys.orig_argv.index("-m") + 1] == __name__:
    import _signal            # the built-in module: no Python-level import before it
    _signal.signal(_signal.SIGINT, _interrupt_at_startup)

from ._version import __version__  # noqa: E402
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
    "validate": ("vesiclekit.validation", "validate"),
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
