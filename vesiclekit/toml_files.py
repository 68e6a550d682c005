"""Reading a TOML file a user names (a scene, a sweep): every problem is one line naming it."""
from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import ParameterError, _fmt, _kind

#: Largest TOML file read (bytes): a scene or a sweep is a few kB, and /dev/zero is a name too.
MAX_TOML_BYTES = 1_000_000


def read_toml(path, what: str) -> dict:
    """The TOML table of the file ``path``; ``what`` names it in messages ("scene file").

    Every problem (missing, a folder, unreadable, too large, not UTF-8, not TOML, nested
    too deeply) is one :class:`~vesiclekit.errors.ParameterError` naming the file.
    """
    try:
        path = Path(path)
    except TypeError:
        raise ParameterError(f"{what} {_fmt(path)} is {_kind(path)}: must be a path") from None
    where = f"{what} {_fmt(str(path))}"
    try:
        with open(path, "rb") as fh:     # bounded read
            raw = fh.read(MAX_TOML_BYTES + 1)
    except FileNotFoundError:
        raise ParameterError(f"{where} does not exist") from None
    except IsADirectoryError:
        raise ParameterError(f"{where} is a folder, not a TOML file") from None
    except PermissionError:
        raise ParameterError(f"{where} cannot be read: permission denied") from None
    except (OSError, ValueError) as exc:     # ValueError: a NUL byte in the path
        reason = getattr(exc, "strerror", None) or str(exc) or type(exc).__name__
        raise ParameterError(f"{where} cannot be read: {reason}") from None
    if len(raw) > MAX_TOML_BYTES:
        raise ParameterError(f"{where} is larger than {MAX_TOML_BYTES // 10**6} MB: not a "
                             f"{what}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{where} is not UTF-8 text (byte 0x{raw[exc.start]:02x} at "
                             f"offset {exc.start}): TOML files are UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where} is not valid TOML: {exc}") from None
    except RecursionError:               # arrays or inline tables nested thousands deep
        raise ParameterError(f"{where} is not valid TOML: nested too deeply") from None
