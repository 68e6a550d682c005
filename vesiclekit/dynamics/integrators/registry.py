"""The one list of integrators: name -> class, and :func:`make_integrator`.

Adding an integrator is one file holding a subclass of
:class:`~vesiclekit.dynamics.integrators.base.Integrator` and one line in
:data:`REGISTERED`.  Everything else (the names a scene accepts, what ``"auto"``
may choose, whether the model's Jacobian is passed, whether a fixed step is
required) is read from the class attributes.
"""
from __future__ import annotations

import importlib

from vesiclekit.errors import ParameterError, check_choice

__all__ = ["REGISTERED", "REGISTRY", "INTEGRATORS", "MODEL_INTEGRATORS", "integrator_class",
           "make_integrator"]

#: One line per integrator: its name and ``"module:Class"``.
REGISTERED = {
    "rk2": "vesiclekit.dynamics.integrators.explicit:RK2",
    "rk21": "vesiclekit.dynamics.integrators.explicit:HeunEuler",
    "rk32": "vesiclekit.dynamics.integrators.explicit:BogackiShampine",
    "rk54": "vesiclekit.dynamics.integrators.explicit:DormandPrince",
    "ros2": "vesiclekit.dynamics.integrators.rosenbrock:Rosenbrock2",
    "ros34": "vesiclekit.dynamics.integrators.rosenbrock:Rosenbrock34",
    "ros34s": "vesiclekit.dynamics.rosenbrock_frozen:FrozenRosenbrock34",
}


def _load(registered: dict) -> dict:
    classes = {}
    for name, where in registered.items():
        module, cls_name = where.split(":")
        cls = getattr(importlib.import_module(module), cls_name)
        if cls.name != name:
            raise ImportError(f"integrator {where} calls itself {cls.name!r}, registered "
                              f"as {name!r}")
        classes[name] = cls
    return classes


#: name -> integrator class, in the order of :data:`REGISTERED`.
REGISTRY = _load(REGISTERED)

#: Integrators for any rhs, accepted by :func:`make_integrator` (plus ``"auto"``).
INTEGRATORS = tuple(n for n, c in REGISTRY.items() if not c.needs_jacobian)

#: Integrators that need the model's structured ``jacobian(t, y)`` (``ros34s``).
MODEL_INTEGRATORS = tuple(n for n, c in REGISTRY.items() if c.needs_jacobian)


def integrator_class(name: str):
    """The class registered under ``name`` (ParameterError for an unknown name)."""
    return REGISTRY[check_choice("integrator", name, tuple(REGISTRY))]


def make_integrator(name: str, *, rtol: float = 1e-6, atol: float = 1e-8,
                    dt: float | None = None, model=None, **kw):
    """Build an integrator by name (one of :data:`REGISTRY`; not ``"auto"``).

    A fixed-step method (``rk2``) needs ``dt``.  With ``model``, an integrator that
    uses a Jacobian gets the model's ``jacobian(t, y)`` when the model has one (and
    ``jac`` is not given).
    """
    cls = integrator_class(name)
    if not cls.adaptive and dt is None:
        adaptive = ", ".join(repr(n) for n in INTEGRATORS if REGISTRY[n].adaptive)
        raise ParameterError(f"integrator = {name!r} is a fixed-step method: it needs a time "
                             f"step dt > 0 (numerics.dt), or choose an adaptive integrator "
                             f"({adaptive} or 'auto')")
    if model is not None and cls.uses_jacobian and "jac" not in kw:
        jac = getattr(model, "jacobian", None)
        if callable(jac):
            kw["jac"] = jac
    return cls(rtol=rtol, atol=atol, dt=dt, **kw)
