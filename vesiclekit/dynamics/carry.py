"""What a run carries from one accepted step to the next, saved with its checkpoint so that a
resumed run continues as the uninterrupted one would.

The integrator's state (where the frozen Jacobian was formed, its age, the step its W was
factored at, the controller's last error, the step cap), the stepper's sway guard, the
model's own (a solver's warm start, a monitor) and the equilibrium test's averaging window
(added by :class:`~vesiclekit.dynamics.trackers.EquilibriumTracker` once it has seen the
state).  :func:`snapshot` takes it at each good state, :func:`to_store` names its arrays for
the checkpoint, :func:`stored` reads them back and :func:`restore` hands them over.
"""
from __future__ import annotations

import numpy as np

from vesiclekit.errors import RETRYABLE

#: Prefix of the checkpoint's arrays of a snapshot.
PREFIX = "resume__"


def snapshot(integrator, stepper, model) -> dict:
    """The carried state now: the integrator's, the sway guard's and the model's
    (``model_``-prefixed), without the entries that are None."""
    out = dict(integrator.resume_state())
    out.update(stepper.sway.resume_state())
    model_state = getattr(model, "resume_state", None)
    if model_state is not None:
        out.update({f"model_{k}": v for k, v in model_state().items()})
    return {k: (np.array(v) if isinstance(v, np.ndarray) else v)
            for k, v in out.items() if v is not None}


def to_store(state) -> dict:
    """The checkpoint's arrays of a snapshot (``None``: none)."""
    return {f"{PREFIX}{k}": v for k, v in (state or {}).items()}


def stored(data) -> dict:
    """The snapshot in a checkpoint's arrays ``data`` (empty for a checkpoint without one)."""
    return {k[len(PREFIX):]: np.asarray(v) for k, v in data.items() if k.startswith(PREFIX)}


def restore(state, integrator, stepper, model, detector) -> None:
    """Hand a :func:`stored` snapshot back (after the model took back its mesh): the
    integrator first (it may form its Jacobian again, which calls the model), then the
    sway guard, the equilibrium test and the model.  Arrays of another state size are
    left out, as is a Jacobian that cannot be formed again (the run then goes on with a
    fresh one, as a checkpoint without a snapshot would)."""
    if not state:
        return
    value = {k: (v.item() if v.ndim == 0 else v) for k, v in state.items()}
    n = stepper.y.size
    for key in ("jac_y", "sway_last"):
        if key in value and (np.ndim(value[key]) == 0 or np.size(value[key]) != n
                             or not np.all(np.isfinite(value[key]))):
            value.pop(key)
    restore_start = getattr(model, "restore_jacobian_start", None)
    if restore_start is not None:   # what the model formed the Jacobian from
        restore_start({k[6:]: v for k, v in value.items() if k.startswith("model_")})
    try:
        integrator.restore_state(value, model.rhs)
    except RETRYABLE:
        integrator.invalidate()
    stepper.sway.restore_state(value)
    detector.restore_state(value)
    restore_model = getattr(model, "restore_resume_state", None)
    if restore_model is not None:
        restore_model({k[6:]: v for k, v in value.items() if k.startswith("model_")})
