"""Which model a solver name means, imported only when asked for.

A *model* is what the run loop drives (the protocol is in ``notes/common.md``
and repeated here):

``initial_state() -> y0``
    1D float array (node positions, flattened).
``rhs(t, y) -> dy/dt``
    node velocities from the Stokes solver (the g0 scaling inside).
``diagnostics(t, y) -> dict``
    ``centroid_height``, ``velocity`` (vertical centroid velocity), ``gap``,
    ``area_strain``, ``tension``, ``reduced_volume``, ``volume_error``.
``remesh(y) -> y``, ``correct(y) -> y``
    node redistribution and volume correction between accepted steps.
``shape(y)``
    what the trajectory saves at saved times ((N, 2) meridian or (N, 3) vertices).
``check(y)``
    raises :class:`~vesiclekit.dynamics.events.ContactError` when the membrane
    touches or crosses the wall, ``ValueError`` on NaN.
``extra_saved() -> dict``
    arrays saved once (mesh faces ...).

Optional, used when present: ``jacobian(t, y)`` (for ``ros2``), ``stable_dt(y)``
(the fixed step of ``rk2`` when ``numerics.dt`` is not given),
``node_speed(f) -> (N,)`` (node speeds from a rhs vector; default: rows of
``f`` reshaped like ``shape(y)``), ``preferred_integrator`` (what ``"auto"``
picks), ``resolution`` (the resolution actually used).
"""
from __future__ import annotations

import importlib

#: solver name -> (module, class)
SOLVERS = {
    "axi": ("vesiclekit.axi.model", "AxiModel"),
    "3d": ("vesiclekit.tri.model", "TriModel"),
}

REQUIRED = ("initial_state", "rhs", "diagnostics", "shape", "check")


def model_class(solver: str):
    """The model class for ``solver`` ("axi" or "3d"), imported lazily."""
    if solver not in SOLVERS:
        raise ValueError(f"solver = {solver!r} is not one of: " + ", ".join(SOLVERS))
    module_name, class_name = SOLVERS[solver]
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ValueError(f"solver {solver!r} is not available: {module_name} could not be "
                         f"imported ({type(exc).__name__}: {exc})") from exc
    cls = getattr(module, class_name, None)
    if cls is None:
        raise ValueError(f"solver {solver!r} is not available: {module_name} has no "
                         f"class {class_name} yet")
    return cls


def make_model(solver: str, scene, resolution: int | None = None):
    """Build the model that ``solver`` uses for ``scene``.

    Parameters
    ----------
    solver : {"axi", "3d"}
        ``"axi"`` -> :class:`vesiclekit.axi.model.AxiModel` (meridian nodes),
        ``"3d"`` -> :class:`vesiclekit.tri.model.TriModel` (icosphere level).
    scene : Scene
    resolution : int or None
        None: ``scene.numerics.resolution``, and if that is None too the
        solver's default.

    Raises
    ------
    ValueError
        unknown solver (the message lists the choices), or a model that is not
        available (not built yet, or failing to import).
    """
    cls = model_class(solver)
    if resolution is None:
        numerics = getattr(scene, "numerics", None)
        resolution = getattr(numerics, "resolution", None)
    model = cls(scene, resolution=resolution)
    missing = [m for m in REQUIRED if not callable(getattr(model, m, None))]
    if missing:
        raise ValueError(f"solver {solver!r}: {cls.__name__} lacks the model method(s) "
                         + ", ".join(missing))
    return model
