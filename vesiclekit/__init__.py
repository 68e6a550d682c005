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

import os as _os  # noqa: E402  (loaded by the interpreter's own start already)

from ._version import __version__  # noqa: E402

# Every public name is imported when first asked for (PEP 562), so that a plain
# ``import vesiclekit`` (and ``python -m vesiclekit --help``) does not pay for numba,
# scipy and the solvers.  ``vesiclekit.Scene``, ``from vesiclekit import simulate``,
# ``dir(vesiclekit)`` and ``from vesiclekit import *`` work as for eager imports.
_LAZY = {
    "PhysicalParameters": ("vesiclekit.units", "PhysicalParameters"),
    "Scene": ("vesiclekit.scene", "Scene"),
    "Terms": ("vesiclekit.scene", "Terms"),
    "Numerics": ("vesiclekit.scene", "Numerics"),
    "Electrostatics": ("vesiclekit.scene", "Electrostatics"),
    "preset_names": ("vesiclekit.scene", "preset_names"),
    "EvansRawicz": ("vesiclekit.physics.tension", "EvansRawicz"),
    "ConstantTension": ("vesiclekit.physics.tension", "ConstantTension"),
    "IncompressibleMembrane": ("vesiclekit.physics.tension", "IncompressibleMembrane"),
    "evans_rawicz_strain": ("vesiclekit.physics.tension", "evans_rawicz_strain"),
    "evans_rawicz_tension": ("vesiclekit.physics.tension", "evans_rawicz_tension"),
    "debye_length": ("vesiclekit.physics.electrostatics", "debye_length"),
    "derjaguin_pressure": ("vesiclekit.physics.electrostatics", "derjaguin_pressure"),
    "membrane_traction": ("vesiclekit.physics.tractions", "membrane_traction"),
    "exact": ("vesiclekit.exact", None),
    "ParameterError": ("vesiclekit.errors", "ParameterError"),
    # 3D meshes and discrete geometry
    "TriMesh": ("vesiclekit.tri.mesh", "TriMesh"),
    "icosphere": ("vesiclekit.tri.mesh", "icosphere"),
    "surface_geometry": ("vesiclekit.tri.geometry", "surface_geometry"),
    "bending_traction": ("vesiclekit.tri.geometry", "bending_traction"),
    "Meridian": ("vesiclekit.axi.meridian", "Meridian"),
    "validate": ("vesiclekit.validation", "validate"),
    "run_scene": ("vesiclekit.dynamics.simulate", "run_scene"),
    "simulate": ("vesiclekit.dynamics.simulate", "simulate"),
}

# In a Jupyter kernel (or with VESICLEKIT_BLAS_THREADS set) the BLAS thread limit of
# vesiclekit.config applies from the import on, before any of the user's own algebra.
if "ipykernel" in _sys.modules or _os.environ.get("VESICLEKIT_BLAS_THREADS"):
    from . import config as _config  # noqa: F401,E402  (applies the limit when imported)


def __getattr__(name):
    import importlib
    import importlib.util
    if name in _LAZY:
        module, attr = _LAZY[name]
        value = importlib.import_module(module)
        if attr is not None:
            value = getattr(value, attr)
        globals()[name] = value
        return value
    if not name.startswith("_"):
        # a subpackage or module (``vesiclekit.errors``), as an eager import had left them
        if importlib.util.find_spec(f"{__name__}.{name}") is not None:
            return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'vesiclekit' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))


__all__ = ["__version__", *_LAZY]
