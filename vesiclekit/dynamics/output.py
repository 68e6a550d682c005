"""The output folder of a run: its lock, checkpoint, digest and summary.

* ``out`` is created and probed for writing before anything is computed
  (:func:`prepare_folder`);
* ``run.lock`` (pid and host of the run, :class:`RunLock`) is held for the
  whole run, so a second run into the same folder is refused; a lock left by a
  process that no longer runs on this host is taken over;
* a finished run (``summary.json``) is never overwritten without ``force`` and
  never resumed;
* ``force`` replaces the old results only once the new run writes its first
  checkpoint, after the scene, the model and the resolution are validated: a
  refused run leaves them as they were;
* ``resume`` continues a started, unfinished run, and only one with the same
  *digest* (:func:`run_digest`): the sha256 of the canonical JSON of the scene
  (``scene.to_dict()`` without :data:`DIGEST_IGNORES`), solver, resolution,
  integrator and state size.  ``t_end`` and ``max_steps`` may differ: they say
  how far to run, not what is computed.

:class:`OutputFolder` holds these rules for one run; :func:`json_value` is the one
sanitiser of values written as JSON (the summary, the checkpoint record, the command
line's ``--json``).
"""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import socket
import tempfile
import time
from pathlib import Path

import numpy as np

from vesiclekit.errors import ParameterError
from vesiclekit.dynamics.trajectory import (Trajectory, atomic_savez, atomic_write_text,
                                            load_npz)

SUMMARY = "summary.json"
TRAJECTORY = "trajectory.npz"
CHECKPOINT = "checkpoint.npz"
LOCK = "run.lock"
#: Parts of ``scene.to_dict()`` left out of the run digest (how far to run, and words).
DIGEST_IGNORES = ("description", "numerics.t_end", "numerics.max_steps")
#: What a checkpoint must hold.
CHECKPOINT_ARRAYS = ("state_y", "state_t", "state_dt", "checkpoint_meta", "t")
_START_OVER = "; pass force=True (--force) to start over"


def json_value(v):
    """Plain JSON values: numpy scalars -> float/int, numpy arrays -> lists, NaN/inf -> None
    (JSON has neither)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        return v if math.isfinite(v) else None
    if isinstance(v, dict):
        return {k: json_value(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [json_value(x) for x in v]
    if isinstance(v, np.ndarray):
        return json_value(v.tolist())
    return v


def scene_name(scene) -> str:
    """The scene's name (a stand-in object's type name)."""
    return str(getattr(scene, "name", type(scene).__name__))


def _pid_alive(pid: int) -> bool:
    """True if a process ``pid`` runs on this host (or may: no permission to ask)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


class RunLock:
    """Exclusive use of an output folder for one run: the file ``run.lock``.

    The file is created with ``O_CREAT | O_EXCL`` (of two runs starting
    together exactly one gets it) and holds the pid, host and start time of its
    run; :meth:`release` removes it however the run ends.  A lock whose
    process no longer runs on this host is stale and taken over; a lock from
    another host cannot be checked and is respected.

    Raises
    ------
    ValueError
        from :meth:`acquire`, when another run holds the folder (the message
        names it and the lock file).
    """

    def __init__(self, folder):
        self.folder = Path(folder)
        self.path = self.folder / LOCK
        self.held = False
        self.owner = {"pid": os.getpid(), "host": socket.gethostname()}

    def holder(self) -> dict | None:
        """What the lock file says (None when it is unreadable or being written)."""
        try:
            info = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return None
        return info if isinstance(info, dict) else None

    def _stale(self, info) -> bool:
        if not info or info.get("host") != self.owner["host"]:
            return False
        pid = info.get("pid")
        return isinstance(pid, int) and pid > 0 and not _pid_alive(pid)

    def _busy(self, info) -> str:
        if info:
            who = (f"pid {info.get('pid')} on {info.get('host')}, started "
                   f"{info.get('started', '?')}")
        else:
            who = "its lock file cannot be read"
        return (f"out = {str(self.folder)!r} is in use by another run ({who}): wait for it to "
                f"end, or delete {self.path} if no run uses the folder")

    def acquire(self) -> "RunLock":
        """Take the lock, or raise ValueError naming the run that holds it."""
        me = {**self.owner, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666)
            except FileExistsError:
                info = self.holder()
                if self._stale(info):  # its run died without cleaning up
                    with contextlib.suppress(FileNotFoundError):
                        self.path.unlink()
                    continue
                raise ParameterError(self._busy(info)) from None
            except OSError as exc:
                raise ParameterError(f"out = {str(self.folder)!r}: cannot create {self.path}: "
                                 f"{exc.strerror or exc}") from None
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(me) + "\n")
            self.held = True
            return self
        raise ParameterError(self._busy(self.holder()))

    def release(self) -> None:
        """Remove the lock file if it is still this run's."""
        if not self.held:
            return
        self.held = False
        info = self.holder()
        if info is None or (info.get("pid"), info.get("host")) == (self.owner["pid"],
                                                                     self.owner["host"]):
            with contextlib.suppress(FileNotFoundError):
                self.path.unlink()

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()



def prepare_folder(out: Path) -> bool:
    """Create ``out`` and prove that files can be written in it, before any work.

    Returns True when the folder was created here (so that a refused run can
    remove it again)."""
    if out.exists() and not out.is_dir():
        raise ParameterError(f"out = {str(out)!r} exists and is not a folder")
    created = not out.exists()
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".probe-")
        try:
            os.write(fd, b"probe\n")
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        where = exc.filename if exc.filename is not None else ""
        where = f" ({os.fspath(where)})" if where and os.fspath(where) != str(out) else ""
        raise ParameterError(f"out = {str(out)!r} is not a writable folder: {why}{where}") from None
    return created


def finished_status(out: Path):
    try:
        return json.loads((out / SUMMARY).read_text()).get("status")
    except (OSError, ValueError, AttributeError):  # unreadable, not JSON, not a table:
        return None                                  # still a finished run's


class CheckpointError(ParameterError):
    """A ``checkpoint.npz`` that cannot be resumed: the message names the file, the part
    (an array or a field of its record) that is wrong, and that ``--force`` starts afresh."""


def _bad(path, part: str, why: str) -> CheckpointError:
    return CheckpointError(f"{path} is not a valid checkpoint file ({part} {why})"
                           f"{_START_OVER}")


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


#: The fields of a checkpoint's record that :func:`load_checkpoint` and the resume read:
#: ``name: (required, test, what it must be)``.  A finite float is ``null`` in JSON, so the
#: fields that may be NaN (no quiet stretch yet) may be null.
RECORD_FIELDS = {
    "steps": (True, lambda v: isinstance(v, int) and not isinstance(v, bool) and v >= 0,
              "an integer >= 0"),
    "runtime_s": (True, lambda v: _is_number(v) and math.isfinite(v) and v >= 0,
                  "a number >= 0 (s)"),
    "next_save": (True, lambda v: _is_number(v) and math.isfinite(v),
                  "a finite number (t0)"),
    "cpu_s": (False, lambda v: _is_number(v) and math.isfinite(v) and v >= 0,
              "a number >= 0 (s)"),
    "equilibrium_since": (False, lambda v: v is None or (_is_number(v) and math.isfinite(v)),
                          "null or a finite number (t0)"),
    "counters": (False, lambda v: isinstance(v, dict) and all(
        isinstance(k, str) and isinstance(n, int) and not isinstance(n, bool) and n >= 0
        for k, n in v.items()), "a table of integers >= 0"),
    "digest": (False, lambda v: isinstance(v, str), "a string"),
    "identity": (False, lambda v: v is None or isinstance(v, dict), "a table"),
    "n_unknowns": (False, lambda v: isinstance(v, int) and not isinstance(v, bool) and v > 0,
                   "an integer > 0"),
}


def _scalar(path, data, key: str, allow_nan: bool = False) -> float:
    a = data[key]
    if a.shape not in ((), (1,)) or a.dtype.kind not in "fiu":
        raise _bad(path, key, f"has shape {a.shape} and type {a.dtype}: must be one number")
    x = float(a.reshape(-1)[0])
    if not (math.isfinite(x) or (allow_nan and math.isnan(x))):
        raise _bad(path, key, f"= {x} is not finite")
    return x


def load_checkpoint(path):
    """Read ``checkpoint.npz``: ``(arrays, meta, trajectory)``.

    Every part the resume reads is checked: the arrays ``state_y`` (a non-empty, finite
    1-D array of ``n_unknowns`` values), ``state_t`` (one finite number), ``state_dt`` (one
    number, NaN when unknown) and the record ``checkpoint_meta`` (JSON: a table whose
    fields :data:`RECORD_FIELDS` have their types), and the time series must end at the
    state.

    Raises
    ------
    CheckpointError
        (a :class:`~vesiclekit.errors.ParameterError`) naming the file and the part that
        is wrong, and saying that ``force`` (``--force``) starts afresh: an empty,
        truncated, garbage or non-``.npz`` file, a missing array or field, a field of the
        wrong type, a state of the wrong shape.
    """
    path = Path(path)
    data = load_npz(path, "checkpoint", require=CHECKPOINT_ARRAYS, hint=_START_OVER)
    raw = data["checkpoint_meta"]
    if raw.shape != () or raw.dtype.kind not in "U":
        raise _bad(path, "its record checkpoint_meta", "is not one text")
    try:
        meta = json.loads(str(raw))
    except ValueError as exc:
        raise _bad(path, "its record checkpoint_meta", f"is not JSON: {exc}") from None
    if not isinstance(meta, dict):
        raise _bad(path, "its record checkpoint_meta", "is not a table")
    for key, (required, ok, what) in RECORD_FIELDS.items():
        if key not in meta:
            if required:
                raise _bad(path, f"its record lacks the field {key!r}:", f"must be {what}")
            continue
        if not ok(meta[key]):
            raise _bad(path, f"the field {key} = {_fmt_value(meta[key])} of its record",
                       f"is not {what}")
    y = data["state_y"]
    if y.ndim != 1 or y.dtype.kind not in "fiu" or not y.size:
        raise _bad(path, "state_y", f"has shape {y.shape} and type {y.dtype}: must be a "
                   "non-empty 1-D array of numbers")
    size, why = _state_size(data, meta)
    if size is not None and y.size != size:
        raise _bad(path, "state_y", f"has {y.size} values: {why}")
    if not np.all(np.isfinite(y)):
        raise _bad(path, "state_y", "holds non-finite values")
    t = _scalar(path, data, "state_t")
    _scalar(path, data, "state_dt", allow_nan=True)
    try:
        traj = Trajectory.from_arrays(data)
    except Exception as exc:  # a damaged series can fail in any way: one message
        from vesiclekit.dynamics.trajectory import _reason
        raise _bad(path, "its time series", f"cannot be read: {_reason(exc)}") from None
    if not len(traj) or traj.last("t") != t:
        raise _bad(path, "its time series", "does not end at its state")
    return data, meta, traj


def _state_size(data, meta) -> tuple:
    """How many values ``state_y`` must have, and why: three per vertex of the saved
    ``faces`` (a triangulated model keeps its mesh with the trajectory's extra arrays, and
    may have remeshed to another node count; a closed mesh uses every vertex), else the
    record's ``n_unknowns``; ``(None, "")`` when neither is there."""
    faces = data.get("faces")
    if faces is not None and faces.size and faces.dtype.kind in "iu" and faces.min() >= 0:
        n = 3 * (int(faces.max()) + 1)
        return n, f"its mesh (faces) has {n // 3} vertices, {n} values"
    if "n_unknowns" in meta:
        return meta["n_unknowns"], f"its record says n_unknowns = {meta['n_unknowns']}"
    return None, ""


def _fmt_value(v) -> str:
    from vesiclekit.errors import _fmt
    return "null" if v is None else _fmt(v)


def run_identity(scene, solver: str, resolution, integrator: str, n_unknowns: int) -> dict:
    """What a run computes, as plain JSON values: the input of :func:`run_digest`.

    ``{"scene": scene.to_dict() without DIGEST_IGNORES, "solver", "resolution",
    "integrator", "n_unknowns"}``; a stand-in scene without ``to_dict`` (tests,
    notebooks) contributes its name and numerics.
    """
    to_dict = getattr(scene, "to_dict", None)
    if callable(to_dict):
        described = to_dict()
    else:
        numerics = getattr(scene, "numerics", None)
        described = {"name": scene_name(scene),
                     "numerics": (dataclasses.asdict(numerics)
                                  if dataclasses.is_dataclass(numerics) else {})}
    described = json.loads(json.dumps(json_value(described), default=str))
    for dotted in DIGEST_IGNORES:
        *parents, leaf = dotted.split(".")
        table = described
        for key in parents:
            table = table.get(key) if isinstance(table, dict) else None
        if isinstance(table, dict):
            table.pop(leaf, None)
    return {"scene": described, "solver": str(solver), "resolution": json_value(resolution),
            "integrator": str(integrator), "n_unknowns": int(n_unknowns)}


def run_digest(identity: dict) -> str:
    """sha256 of the canonical JSON (sorted keys, no spaces) of :func:`run_identity`."""
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False,
                      default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def _flatten(table, prefix=""):
    flat = {}
    for key, value in table.items():
        if isinstance(value, dict) and value:
            flat.update(_flatten(value, f"{prefix}{key}."))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


#: SI inputs of a physical scene, shown in the units of the scene file.
_USER_UNITS = {"scene.physical.radius": ("scene.physical.radius_um", 1e6),
               "scene.physical.debye_length": ("scene.physical.debye_nm", 1e9),
               "scene.physical.sigma_glass": ("scene.physical.sigma_glass_mC", 1e3)}


def identity_differences(then: dict, now: dict, limit: int = 8) -> list:
    """What differs between two :func:`run_identity` records, for a message.

    ``["scene.physical.radius_um = 10 in the checkpoint, 12 now",
    "scene.vesicle.g0 = 20.85 in the checkpoint, 43.23 now", ...]``: the
    physical inputs first (what a user edits), then the rest.
    """
    a, b = _flatten(then), _flatten(now)

    def show(key, table):
        if key not in table:
            return "(not set)"
        value = table[key]
        if key in _USER_UNITS and isinstance(value, (int, float)):
            return f"{value * _USER_UNITS[key][1]:.6g}"
        if isinstance(value, float):
            return f"{value:.10g}"
        return json.dumps(value, default=str)

    keys = [k for k in sorted(set(a) | set(b)) if a.get(k, ...) != b.get(k, ...)]
    keys.sort(key=lambda k: not k.startswith("scene.physical."))
    diffs = [f"{_USER_UNITS.get(k, (k,))[0]} = {show(k, a)} in the checkpoint, "
             f"{show(k, b)} now" for k in keys]
    if len(diffs) > limit:
        diffs = diffs[:limit] + [f"and {len(diffs) - limit} more"]
    return diffs



class OutputFolder:
    """The output folder of one run, once it is prepared and locked.

    On construction it applies the rules of the module docstring (a finished run
    is neither overwritten without ``force`` nor resumed; an unfinished one needs
    ``resume`` or ``force``) and reads the checkpoint a resume continues from
    (:attr:`checkpoint`: ``(arrays, meta, trajectory)`` or None).
    """

    def __init__(self, path, resume: bool, force: bool):
        out = self.path = Path(path)
        finished = (out / SUMMARY).exists()
        started = (out / CHECKPOINT).exists()
        if finished and not force:
            if resume:
                raise ParameterError(
                    f"cannot resume in {out}: the run there is finished (status "
                    f"{finished_status(out)!r} in {SUMMARY}) and a finished run is not "
                    f"resumed; to run it again from the start pass force=True (--force) "
                    f"instead of resume")
            raise ParameterError(f"{out / SUMMARY} already exists: a finished run is not "
                                 f"overwritten; pass force=True (--force) to replace it")
        if started and not finished and not (resume or force):
            raise ParameterError(f"{out / CHECKPOINT} holds an unfinished run: pass "
                                 f"resume=True (--resume) to continue it or force=True "
                                 f"(--force) to start over")
        self.checkpoint = load_checkpoint(out / CHECKPOINT) if (resume and started) else None
        # old results in out, to go when the new run first writes
        self.replace_old = force and any((out / n).exists()
                                         for n in (SUMMARY, TRAJECTORY, CHECKPOINT))

    def check_resume(self, digest: str, identity: dict, t_end: float) -> None:
        """Refuse a checkpoint of another run (digest) or one already at ``t_end``."""
        data, cm, _ = self.checkpoint
        path = self.path / CHECKPOINT
        if cm.get("digest") is None:
            raise ParameterError(f"cannot resume from {path}: it records no run digest, so "
                                 f"it cannot be shown to belong to this scene{_START_OVER}")
        if cm["digest"] != digest:
            diffs = identity_differences(cm.get("identity") or {}, identity)
            raise ParameterError(f"cannot resume from {path}: it belongs to another run ("
                                 + ("; ".join(diffs) or "digest differs") + ")" + _START_OVER)
        n = int(identity.get("n_unknowns", data["state_y"].size))
        if data["state_y"].size != n and "faces" not in data:   # (a mesh: load_checkpoint)
            raise _bad(path, "state_y", f"has {data['state_y'].size} values: this run's "
                       f"state has {n}")
        t = float(np.asarray(data["state_t"]).reshape(-1)[0])
        if t_end - t <= 1e-12 * max(1.0, abs(t_end)):
            raise ParameterError(f"t_end = {t_end:g} is not after the time t = {t:.6g} of the "
                                 f"checkpoint {path}: pass a later t_end (--t-end) to "
                                 f"continue the run")

    def retire_old(self, keep=()) -> None:
        """Remove the results a forced run replaces (after its first write)."""
        if self.replace_old:
            for fname in (SUMMARY, TRAJECTORY, CHECKPOINT):
                if fname not in keep:
                    with contextlib.suppress(FileNotFoundError):
                        (self.path / fname).unlink()
            self.replace_old = False

    def save_checkpoint(self, y, t: float, dt, record: dict, trajectory: Trajectory,
                        resume: dict | None = None) -> None:
        """Write ``checkpoint.npz``: the state ``y`` at ``t``, the step ``dt`` (None:
        unknown), the ``record`` (steps, counters, ...), the trajectory so far and the
        ``resume`` arrays (what the integrator and the model carry between steps)."""
        atomic_savez(self.path / CHECKPOINT, state_y=y, state_t=np.array(t),
                     state_dt=np.array(np.nan if dt is None else dt),
                     checkpoint_meta=np.array(json.dumps(json_value(record))),
                     **trajectory.to_arrays(),
                     **{k: np.asarray(v) for k, v in (resume or {}).items()})
        self.retire_old(keep=(CHECKPOINT,))

    def write_results(self, summary: dict, trajectory: Trajectory) -> None:
        """Write ``trajectory.npz`` and ``summary.json`` (the run's end)."""
        trajectory.save(self.path / TRAJECTORY)
        atomic_write_text(self.path / SUMMARY, json.dumps(summary, indent=2) + "\n")
