"""The errors vesiclekit raises on purpose, and the checks of user input.

The rule: **a user error is a** :class:`ParameterError` (or a subclass), raised by the
checks below or by hand, whose message names the parameter, the value it got and the
allowed range, for instance ``debye_nm = -3 is out of range: must be > 0 (nm)``.  The
command line turns these (:data:`USER_ERRORS`) into one line on stderr and exit status 2.
Everything else -- a plain ``ValueError``, ``TypeError``, ``IndexError`` from inside the
toolkit -- is a bug and surfaces as a traceback; the physics failures of a trial step
(:class:`StepFailure`, :class:`ContactError`, :class:`ResolutionLimit`) are results the
run loop turns into a status.
"""
from __future__ import annotations

import math

import numpy as np


class VesiclekitError(Exception):
    """The root of every error vesiclekit raises on purpose.

    Three kinds sit below it: a bad input (:class:`ParameterError`, also a
    ``ValueError``), the membrane reaching the wall (:class:`ContactError`), and
    the physics failures of a trial step (:class:`StepFailure`, which the
    stepper retries with a smaller step; :class:`ResolutionLimit`, which no
    smaller step can help).  Anything else is a programming error and surfaces
    as a traceback.
    """


class ParameterError(VesiclekitError, ValueError):
    """A user error: a parameter outside its allowed range, of the wrong type, a file that
    is not what it should be (a ``ValueError``, so that ``except ValueError`` in user
    code still catches it)."""


class DataFileError(ParameterError):
    """A measurement file that cannot be read: the message names the file, line and column."""


class ContactError(VesiclekitError):
    """The membrane touches or crosses the wall ``z = 0``.

    Parameters
    ----------
    t : float
        Time (t0) at which the contact was detected (``nan`` if unknown).
    gap : float
        The smallest height of the membrane above the wall (R0); ``<= 0``
        means touching or crossing.
    detail : str
        Optional extra words (which node, what the solver was doing).

    The message reads ``membrane touches the wall at t = 12.3 (gap 0 R0): ...``.
    """

    def __init__(self, t: float = math.nan, gap: float = 0.0, detail: str = ""):
        self.t = float(t)
        self.gap = float(gap)
        self.detail = str(detail)
        super().__init__(self._message())

    def _message(self) -> str:
        verb = "crosses" if self.gap < 0 else "touches"
        when = f"at t = {self.t:.6g}" if math.isfinite(self.t) else "at an unknown time"
        msg = f"membrane {verb} the wall {when} (gap {self.gap:.3g} R0)"
        if self.detail:
            msg += f": {self.detail}"
        return msg

    def at_time(self, t: float) -> "ContactError":
        """Return a copy that carries the time ``t`` (the model's ``check``
        does not know the time; the run loop fills it in)."""
        return ContactError(t, self.gap, self.detail)


class StepFailure(VesiclekitError):
    """A trial step produced a state the physics cannot accept.

    A non-finite state, a shape the model refuses (corrupted mesh, lysis, a
    remesh or volume correction that cannot be trusted), a solver that did not
    converge on it.  Raised by the models and the integrators; the stepper
    rejects the step and shrinks ``dt``.  It only becomes a ``"failed"`` status
    when ``dt`` reaches its floor.
    """


class ResolutionLimit(VesiclekitError):
    """The mesh no longer resolves the membrane: it came closer to the wall than the mesh
    resolves (:func:`resolvable_gap`), or its energy rose (the onset of a mesh instability).

    Not a step failure: a smaller step cannot help, so the run loop ends the run at once
    (status ``"failed"`` with this message), reporting the last state that was resolved.
    """



def interrupt_behind(exc: BaseException):
    """The ``KeyboardInterrupt`` (Ctrl-C, or SIGTERM turned into one) behind ``exc``, or None.

    A signal handler raises in whatever Python code runs when the signal lands.  When that is
    a callback of compiled code (numba's dispatcher unpickling a constant, a numpy ufunc's
    Python hook), the C caller reports a ``SystemError`` whose ``__cause__`` chain holds the
    interrupt.  Such an error is the interrupt, not a bug: this finds it so the caller can
    handle it as one.
    """
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    text = repr(value) if isinstance(value, str) else str(value)
    # a whole table, a long list or a long path would bury the message
    return text if len(text) <= 80 else text[:38] + "..." + text[-38:]


def _kind(value) -> str:
    """What the user gave, in words, for a message about a wrong type."""
    if value is None:
        return "empty (None)"
    if isinstance(value, (bool, np.bool_)):
        return "a boolean"
    if isinstance(value, (str, bytes)):
        return "a string"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, (list, tuple, set, np.ndarray)):
        return "a list"
    if isinstance(value, (int, float, np.number)):
        return "a number"
    return f"a {type(value).__name__}"


def _range_text(gt=None, ge=None, lt=None, le=None) -> str:
    bounds = []
    if gt is not None:
        bounds.append(f"> {_fmt(gt)}")
    if ge is not None:
        bounds.append(f">= {_fmt(ge)}")
    if lt is not None:
        bounds.append(f"< {_fmt(lt)}")
    if le is not None:
        bounds.append(f"<= {_fmt(le)}")
    return " and ".join(bounds)


def _as_float(name: str, value, what: str = "a number") -> float:
    # A boolean is not a number (``true`` would read as 1), nor is a string
    # ("10" in a TOML file is a typo for 10, not a number to convert).
    if isinstance(value, (bool, np.bool_, str, bytes)) or \
            (isinstance(value, np.ndarray) and value.ndim != 0):
        raise ParameterError(f"{name} = {_fmt(value)} is {_kind(value)}: must be {what}")
    try:
        return float(value)
    except OverflowError:  # an integer too large for a float
        raise ParameterError(f"{name} = {_fmt(value)} is too large: must be {what}") from None
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_fmt(value)} is {_kind(value)}: must be {what}") \
            from None


def check_number(name: str, value, *, gt=None, ge=None, lt=None, le=None,
                 unit: str = "", allow_inf: bool = False) -> float:
    """Return ``float(value)`` after checking it is a finite number in range.

    Booleans and strings are refused (they are not numbers, even where Python
    would convert them).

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
    rng = _range_text(gt, ge, lt, le)
    suffix = f" ({unit})" if unit else ""
    x = _as_float(name, value, "a number" + (f" {rng}{suffix}" if rng else ""))
    if math.isnan(x) or (math.isinf(x) and not (allow_inf and x > 0)):
        must = "a finite number" + (f" {rng}{suffix}" if rng else "")
        raise ParameterError(f"{name} = {_fmt(value)} is not allowed: must be {must}"
                             + (", or +inf" if allow_inf else ""))
    ok = ((gt is None or x > gt) and (ge is None or x >= ge)
          and (lt is None or x < lt) and (le is None or x <= le))
    if not ok:
        raise ParameterError(f"{name} = {_fmt(value)} is out of range: must be {rng}{suffix}")
    return x


def check_int(name: str, value, *, ge=None, le=None) -> int:
    """Return ``int(value)`` after checking it is an integer in ``[ge, le]``.

    An integral float (``9.0``) is accepted; booleans and strings are not.
    """
    rng = _range_text(ge=ge, le=le)
    what = "an integer" + (f" {rng}" if rng else "")
    if isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_)):
        x = int(value)
    else:
        f = _as_float(name, value, what)
        if not f.is_integer():
            raise ParameterError(f"{name} = {_fmt(value)} is not an integer: must be {what}")
        x = int(f)
    if (ge is not None and x < ge) or (le is not None and x > le):
        raise ParameterError(f"{name} = {_fmt(value)} is out of range: must be {rng}")
    return x


def check_bool(name: str, value) -> bool:
    """Return ``value`` if it is a real boolean (``true``/``false`` in TOML).

    The string ``"false"`` is refused rather than read as true.
    """
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} = {_fmt(value)} is {_kind(value)}: must be true or false")
    return bool(value)


def check_string(name: str, value) -> str:
    """Return ``value`` if it is a string."""
    if not isinstance(value, str):
        raise ParameterError(f"{name} = {_fmt(value)} is {_kind(value)}: must be a string")
    return value


def check_finite_array(name: str, array) -> np.ndarray:
    """Raise if an array (a state, a set of node positions) is not numbers or holds NaN
    or inf."""
    if isinstance(array, (str, bytes)):
        raise ParameterError(f"{name} = {_fmt(array)} is a string: must be an array of numbers")
    try:
        a = np.asarray(array, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} = {_fmt(array)} is {_kind(array)} that is not all "
                             "numbers: must be an array of numbers") from None
    if not np.all(np.isfinite(a)):
        bad = int(np.count_nonzero(~np.isfinite(a)))
        raise ParameterError(f"{name} holds {bad} non-finite value(s) (NaN or inf): "
                             f"every entry must be finite")
    return a


def check_choice(name: str, value, choices) -> str:
    """Raise unless ``value`` is one of ``choices``."""
    # the type test first: True == 1, and an array compared with a string is no answer
    if isinstance(value, (bool, np.bool_)) or not any(
            isinstance(value, type(c)) and value == c for c in choices):
        raise ParameterError(f"{name} = {_fmt(value)} is not one of: "
                             + ", ".join(str(c) for c in choices))
    return value


#: What a trial step may raise and still be retried with a smaller step: the physics
#: failures the stepper knows.  :class:`StepFailure` (a model refusing a trial state, a
#: solver that did not converge on it), :class:`ContactError` (a trial stage through the
#: wall: a smaller step may stay clear of it), and the floating-point failures of a wild
#: trial shape (``FloatingPointError`` and, where numpy warnings are errors,
#: ``RuntimeWarning``; a singular matrix, ``LinAlgError``).  Nothing else: a
#: ``TypeError``, an ``IndexError`` or a plain ``ValueError`` is a programming error and
#: surfaces as a traceback instead of being retried into a "failed" run.
RETRYABLE = (StepFailure, ContactError, FloatingPointError, RuntimeWarning,
             np.linalg.LinAlgError)

#: What the command line reports as a user error (one line, exit status 2): a
#: ParameterError, and a file the system cannot read or write.  Not a plain ValueError.
USER_ERRORS = (ParameterError, OSError)
