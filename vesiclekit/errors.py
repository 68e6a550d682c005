"""Checks of user input that raise one clear :class:`ValueError`.

Every message names the parameter, the value it got and the allowed range, for
instance ``debye_nm = -3 is out of range: must be > 0 (nm)``.  The command line
turns these into one line on stderr and exit status 2.
"""
from __future__ import annotations

import math

import numpy as np


class ParameterError(ValueError):
    """A parameter is outside its allowed range (a ``ValueError``)."""


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return repr(value) if isinstance(value, str) else str(value)


def check_number(name: str, value, *, gt=None, ge=None, lt=None, le=None,
                 unit: str = "", allow_inf: bool = False) -> float:
    """Return ``float(value)`` after checking it is a finite number in range.

    Parameters
    ----------
    name : str
        The parameter's name as the user wrote it (``radius_um``, ``debye_nm``).
    gt, ge, lt, le : float, optional
        Strict and non-strict bounds.
    unit : str
        Shown in the message after the range.
    allow_inf : bool
        Accept ``+inf`` (for instance an end time).
    """
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_fmt(value)} is not a number") from None
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        raise ParameterError(f"{name} = {_fmt(value)} is not allowed: must be a finite number")
    bounds = []
    if gt is not None:
        bounds.append(f"> {_fmt(gt)}")
    if ge is not None:
        bounds.append(f">= {_fmt(ge)}")
    if lt is not None:
        bounds.append(f"< {_fmt(lt)}")
    if le is not None:
        bounds.append(f"<= {_fmt(le)}")
    ok = ((gt is None or x > gt) and (ge is None or x >= ge)
          and (lt is None or x < lt) and (le is None or x <= le))
    if not ok:
        rng = " and ".join(bounds)
        suffix = f" ({unit})" if unit else ""
        raise ParameterError(f"{name} = {_fmt(value)} is out of range: must be {rng}{suffix}")
    return x


def check_int(name: str, value, *, ge=None, le=None) -> int:
    """Return ``int(value)`` after checking it is an integer in ``[ge, le]``."""
    if isinstance(value, bool) or not float(value).is_integer():
        raise ParameterError(f"{name} = {_fmt(value)} is not an integer")
    x = int(value)
    check_number(name, x, ge=ge, le=le)
    return x


def check_finite_array(name: str, array) -> np.ndarray:
    """Raise if an array (a state, a set of node positions) holds NaN or inf."""
    a = np.asarray(array, dtype=float)
    if not np.all(np.isfinite(a)):
        bad = int(np.count_nonzero(~np.isfinite(a)))
        raise ParameterError(f"{name} holds {bad} non-finite value(s) (NaN or inf): "
                             f"every entry must be finite")
    return a


def check_choice(name: str, value, choices) -> str:
    """Raise unless ``value`` is one of ``choices``."""
    if value not in choices:
        raise ParameterError(f"{name} = {_fmt(value)} is not one of: "
                             + ", ".join(str(c) for c in choices))
    return value
