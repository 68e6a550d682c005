"""SIGTERM during a run: the exception the run loop turns into a checkpoint.

A batch system or ``timeout`` ends a job with SIGTERM; while a run is stepping, the signal
becomes :class:`Terminated` (a ``KeyboardInterrupt``), so the run loop writes its checkpoint
and the command line exits with 143, as Ctrl-C gives a checkpoint and 130.
"""
from __future__ import annotations

import contextlib
import signal
import threading


class Terminated(KeyboardInterrupt):
    """SIGTERM (a batch system or ``timeout`` ending the job) during a run.

    A ``KeyboardInterrupt``, so the run loop writes its checkpoint before it
    propagates; the command line exits with ``128 + signum`` (143).
    """

    signum = int(signal.SIGTERM)


#: SIGTERM received during the run (emptied when the run ends): the run loop checks it after
#: every step in case the handler's exception did not reach it
_SIGTERM_PENDING: set = set()


@contextlib.contextmanager
def sigterm_as_interrupt():
    """Turn SIGTERM into :class:`Terminated` while the run loop runs, so the
    checkpoint gets written."""
    old = None
    if threading.current_thread() is threading.main_thread():
        def handler(signum, frame):
            _SIGTERM_PENDING.add(signum)
            raise Terminated("SIGTERM")
        try:
            old = signal.signal(signal.SIGTERM, handler)
        except (ValueError, OSError):  # pragma: no cover - exotic platforms
            old = None
    try:
        yield
    finally:
        _SIGTERM_PENDING.clear()
        if old is not None:
            signal.signal(signal.SIGTERM, old)


def raise_if_terminated():
    """Raise :class:`Terminated` if SIGTERM came during the run but its exception did not
    arrive (raised inside a finaliser, which Python reports and ignores): the run loop calls
    this after every step, so the signal still ends the run there."""
    if _SIGTERM_PENDING:
        raise Terminated("SIGTERM")
