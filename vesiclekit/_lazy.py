"""Modules imported on first use, so that importing a package (and the command line's
``--help``, which imports every command's parser) does not pay for numba, scipy and the
solvers the package's modules import::

    writer = lazy_module("vesiclekit.report.writer")   # imported at writer.figure(...)

The package ``vesiclekit`` itself exports its names the same way (PEP 562
``__getattr__`` in ``vesiclekit/__init__.py``).
"""
from __future__ import annotations

import importlib


class _LazyModule:
    # Stands for a module until an attribute is read, then imports it (lazy_module).  No
    # docstring and no instance __dict__: ``__doc__`` and ``__dict__`` are the module's.
    __slots__ = ("_name",)

    def __init__(self, name: str):
        object.__setattr__(self, "_name", name)

    @property
    def __doc__(self):
        return importlib.import_module(self._name).__doc__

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
