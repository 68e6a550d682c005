"""Names of a package imported on first use (PEP 562), for the package ``__init__`` files.

A package's ``__init__`` lists what it exports and where each name lives; the module is
imported when the name is first read, so that importing the package (and the command
line's ``--help``) does not pay for numba, scipy and the solvers it does not use::

    __getattr__, __dir__ = lazy_exports(__name__, {"simulate": "vesiclekit.dynamics.simulate"})

``from package import name``, ``package.name``, ``dir(package)`` and ``import *`` (with
an ``__all__``) work as they would with the imports written out.
"""
from __future__ import annotations

import importlib


def lazy_exports(package: str, where: dict):
    """``__getattr__`` and ``__dir__`` for ``package``: ``where`` maps an exported name to
    the module that defines it (``"module"``, or ``("module", "attribute")`` when the
    attribute has another name; attribute ``None`` exports the module itself)."""
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name):
        if name not in where:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module, attr = where[name] if isinstance(where[name], tuple) else (where[name], name)
        value = importlib.import_module(module)
        if attr is not None:
            value = getattr(value, attr)
        namespace[name] = value          # the next lookup is an ordinary global
        return value

    def __dir__():
        return sorted(set(namespace) | set(where))

    return __getattr__, __dir__


class _LazyModule:
    """Stands for a module until an attribute is read, then imports it (see :func:`lazy_module`)."""

    def __init__(self, name: str):
        object.__setattr__(self, "_name", name)

    def __getattr__(self, attr):
        return getattr(importlib.import_module(self._name), attr)

    def __setattr__(self, attr, value):        # a test's monkeypatch reaches the module
        setattr(importlib.import_module(self._name), attr, value)

    def __delattr__(self, attr):
        delattr(importlib.import_module(self._name), attr)

    def __repr__(self):
        return f"<module {self._name!r}, imported on first use>"


def lazy_module(name: str):
    """The module ``name`` if it is imported already, else a stand-in that imports it when
    one of its attributes is first read (``module.function(...)``).  Importing the real
    module also replaces the stand-in as the attribute of its package."""
    import sys
    return sys.modules.get(name) or _LazyModule(name)
