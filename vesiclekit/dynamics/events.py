"""Events that end a run: contact with the wall, equilibrium, end time, failure.

A run ends with exactly one *status*:

``"equilibrium"``
    the centroid velocity ``|dz_c/dt|`` **and** the largest node speed
    ``max_i |dx_i/dt|`` both stayed below ``numerics.equilibrium_velocity``
    (in R0/t0) for a sustained time ``numerics.equilibrium_time`` (in t0),
    **and** the forces balance: the net vertical membrane force is at most
    ``numerics.equilibrium_force`` of the weight, see :class:`EquilibriumDetector`;
``"end_time"``
    the time reached ``numerics.t_end`` first (``message`` says why it is not
    an equilibrium when the detector knows, e.g. a film still draining);
``"contact"``
    the membrane touches or crosses the wall (gap ``<= 0``) and no smaller
    step avoids it: the model's ``check`` raised :class:`ContactError`.  A
    physical outcome: the result is the last good state, just above the wall;
``"failed"``
    a physics failure no smaller step avoids (NaN in the state, a step size
    that shrank to nothing, a state the model refuses: a
    :class:`~vesiclekit.errors.StepFailure`; a mesh that no longer resolves the
    membrane: :class:`~vesiclekit.errors.ResolutionLimit`), or ``max_steps``
    reached.  No result: the summary has ``ok = false``, null result fields,
    the reason in ``message`` and the last *good* state apart, under
    ``last_good_state``.

Any other exception (a ``TypeError``, an ``IndexError``: a bug) ends no run with a
status: it propagates from :func:`~vesiclekit.dynamics.simulate.simulate` as a
traceback, after the checkpoint has kept the good states.  The exceptions
themselves live in :mod:`vesiclekit.errors` (re-exported here).
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit.errors import ContactError, StepFailure  # noqa: F401  (re-exported)

def check_state_finite(y: np.ndarray, what: str = "state") -> None:
    """Raise :class:`StepFailure` if ``y`` holds NaN or inf."""
    if not np.all(np.isfinite(y)):
        bad = int(np.count_nonzero(~np.isfinite(y)))
        raise StepFailure(f"{what} holds {bad} non-finite value(s)")


class EquilibriumDetector:
    r"""Decide when a settling vesicle has come to rest.

    The vesicle is at equilibrium at time :math:`t` when

    .. math::  |U_c(s)| < u_\mathrm{eq} \quad\text{and}\quad
               \max_i |\dot{\mathbf x}_i(s)| < u_\mathrm{eq}
               \qquad \text{for all accepted } s \in [t - T_\mathrm{eq}, t],

    with :math:`U_c` the vertical velocity of the centroid,
    :math:`u_\mathrm{eq}` = ``equilibrium_velocity`` and
    :math:`T_\mathrm{eq}` = ``equilibrium_time``.  Both criteria are needed:
    a vesicle can hover (``U_c = 0``) while it still changes shape.

    An explicit integrator held at its stability limit by a stiff membrane
    keeps the stiff modes jittering at the tolerance level, so instantaneous
    node speeds ``~ lambda_max * atol`` may never fall below a small
    :math:`u_\mathrm{eq}` although nothing moves.  Therefore the detector
    also accepts the *time-averaged* form over windows of length
    :math:`T_\mathrm{eq}` (what the paper calls displacements below the
    resolution):

    .. math::  \frac{|z_c(t) - z_c(t_a)|}{t - t_a} < u_\mathrm{eq},\quad
               \max_i\frac{|\mathbf x_i(t) - \mathbf x_i(t_a)|}{t - t_a} < u_\mathrm{eq},
               \quad t - t_a \ge T_\mathrm{eq},

    provided the instantaneous speeds stayed below ``jitter * u_eq`` over the
    window (default 100): a noisy but stationary state, not a fast passage.

    Slow is not at rest: a lubrication film drains at speeds that fall with
    its thickness, below any fixed :math:`u_\mathrm{eq}` long before it has
    drained.  A vesicle at rest feels no drag, so the non-hydrodynamic forces
    on it must cancel.  Both tests therefore also require the *force balance*

    .. math::  \Big|\frac{F_z}{g_0 V}\Big| = \Big|\frac{1}{g_0 V}
               \oint \mathbf f\cdot\hat{\mathbf z}\,dS\Big| \le f_\mathrm{eq},

    with :math:`\mathbf f` the membrane traction (gravity integrates to
    :math:`-g_0 V`, bending and tension to zero on a closed surface, so the
    ratio is lift/weight - 1) and :math:`f_\mathrm{eq}` =
    ``equilibrium_force``.  It is the model's ``force_balance`` diagnostic:
    instantaneous in the instantaneous test, time-averaged over the window in
    the averaged one (a jittering state's drag averages out with its motion).
    In a draining film the missing lift is carried by the lubrication
    pressure and the ratio stays far from zero; without a wall, or with a
    wall and no electrostatics, nothing but the fluid holds the weight up
    (ratio -1) and a run never ends as an equilibrium.  A model that does
    not give the diagnostic (``None``) is judged by the speeds alone.

    Parameters
    ----------
    equilibrium_velocity : float
        Threshold on both speeds, in R0/t0 (> 0).
    equilibrium_time : float
        How long both must stay below it, in t0 (>= 0).
    jitter : float
        Bound on the instantaneous speeds, in units of the threshold, for the
        averaged criterion.
    equilibrium_force : float
        Bound on ``|force_balance|`` (dimensionless, > 0).
    """

    def __init__(self, equilibrium_velocity: float, equilibrium_time: float,
                 jitter: float = 100.0, equilibrium_force: float = 1e-4):
        from vesiclekit.errors import check_number
        self.velocity = check_number("equilibrium_velocity", equilibrium_velocity, gt=0)
        self.duration = check_number("equilibrium_time", equilibrium_time, ge=0)
        self.jitter = check_number("jitter", jitter, ge=1)
        self.force = check_number("equilibrium_force", equilibrium_force, gt=0)
        self.since = None  # first time of the current quiet stretch
        self.how = None    # "instantaneous" or "averaged" once reached
        self._anchor = None  # (t, z_c, nodes, largest speed since)
        self._impulse = (0.0, math.nan, None)  # (integral of force_balance dt, t, f) since
        self.last_force = None  # force_balance of the last state (None: not given)
        self.slow = False       # the last state passed the speed test
        self.last_speed = math.inf

    def balanced(self, force_balance) -> bool:
        """Whether ``|force_balance| <= equilibrium_force`` (True when it is None,
        False when it is not finite)."""
        if force_balance is None:
            return True
        f = float(force_balance)
        return math.isfinite(f) and abs(f) <= self.force

    def update(self, t: float, centroid_velocity: float, max_node_speed: float,
               centroid_height: float | None = None, nodes=None,
               force_balance: float | None = None) -> bool:
        """Record one accepted state; return True once equilibrium is reached.

        ``centroid_height`` and ``nodes`` ((N, d) positions) enable the
        averaged criterion; ``force_balance`` (the model's ``F_z/(g0 V)``)
        the force test.
        """
        speed = max(abs(centroid_velocity), max_node_speed)
        if not math.isfinite(speed):
            speed = math.inf
        self.last_force = None if force_balance is None else float(force_balance)
        balanced = self.balanced(force_balance)
        self.slow = speed < self.velocity
        self.last_speed = speed
        quiet = self.slow and balanced
        if not quiet:
            self.since = None
        else:
            if self.since is None:
                self.since = float(t)
            if (t - self.since) >= self.duration:
                self.how = "instantaneous"
                return True
        if centroid_height is None or nodes is None:
            return False
        nodes = np.asarray(nodes, dtype=float)
        # the force as the speeds: time-averaged over the window (trapezoidal rule)
        f_now = None if force_balance is None else float(force_balance)
        a = self._anchor
        if a is None or a[2].shape != nodes.shape or speed >= self.jitter * self.velocity:
            self._anchor = (float(t), float(centroid_height), nodes.copy(), speed)
            self._impulse = (0.0, float(t), f_now)
            return False
        ta, za, xa, smax = a
        smax = max(smax, speed)
        impulse, t_prev, f_prev = self._impulse
        if f_now is not None and f_prev is not None:
            impulse += 0.5 * (f_now + f_prev) * (t - t_prev)
        self._impulse = (impulse, float(t), f_now)
        if t - ta < max(self.duration, 1e-300):
            self._anchor = (ta, za, xa, smax)
            return False
        span = t - ta
        moved = max(abs(centroid_height - za) / span,
                    float(np.max(np.linalg.norm((nodes - xa).reshape(len(nodes), -1),
                                                axis=1))) / span)
        self._anchor = (float(t), float(centroid_height), nodes.copy(), speed)
        self._impulse = (0.0, float(t), f_now)
        mean_force = None if f_now is None else impulse / span
        if moved < self.velocity and smax < self.jitter * self.velocity \
                and self.balanced(mean_force):
            self.how = "averaged"
            return True
        return False

    def why_not(self) -> str | None:
        """Why the last state is not an equilibrium, in words (None: no reason known).

        For a run that reaches its end time: the force imbalance when it is
        above ``equilibrium_force``, and whether the speeds alone would have
        passed (a film still draining, or still lifted by the repulsion) or
        not (still moving).
        """
        f = self.last_force
        if f is None or self.balanced(f):
            return None
        if not math.isfinite(f):
            return "no equilibrium: the net force on the vesicle is not finite"
        what = (f"no equilibrium: net vertical force {f:.3g} of the weight "
                f"(|force_balance| > equilibrium_force = {self.force:g})")
        if not self.slow:
            return what + f": it still moves at {self.last_speed:.3g} R0/t0"
        what += f": it moves slower than equilibrium_velocity = {self.velocity:g}, but "
        if f > 0:
            return what + "the repulsion still lifts it away from the wall"
        if f < -0.99:
            what += "nothing but the fluid holds the weight up (no repulsion at this gap): "
        return what + "the film is still draining"

    def state(self) -> float:
        """What a checkpoint stores (``nan`` when not in a quiet stretch)."""
        return math.nan if self.since is None else self.since

    def resume_state(self) -> dict:
        """The averaged test's window (its anchor state and the force impulse so far),
        for a checkpoint: with it a resumed run passes the test when the uninterrupted
        one would (:meth:`restore_state`)."""
        a, (impulse, t_imp, f_imp) = self._anchor, self._impulse
        out = {"eq_impulse": impulse, "eq_impulse_t": t_imp,
               "eq_impulse_f": math.nan if f_imp is None else f_imp}
        if a is not None:
            out.update(eq_anchor_t=a[0], eq_anchor_z=a[1], eq_anchor_nodes=a[2],
                       eq_anchor_speed=a[3])
        return out

    def restore_state(self, state: dict) -> None:
        """Take back a :meth:`resume_state` (after :meth:`restore`)."""
        if "eq_anchor_nodes" in state:
            self._anchor = (float(state["eq_anchor_t"]), float(state["eq_anchor_z"]),
                            np.array(state["eq_anchor_nodes"], dtype=float),
                            float(state["eq_anchor_speed"]))
        if "eq_impulse" in state:
            f = float(state["eq_impulse_f"])
            self._impulse = (float(state["eq_impulse"]), float(state["eq_impulse_t"]),
                             f if math.isfinite(f) else None)

    def restore(self, since: float) -> None:
        """Undo :meth:`state` after a resume (the averaging window restarts)."""
        self.since = None if not math.isfinite(since) else float(since)
        self._anchor = None


def settled_at(t, centroid_height, gap, tolerance: float) -> float:
    r"""The earliest recorded time from which the centroid height and the gap stay
    within ``tolerance`` of their last values (nan for an empty series).

    .. math:: t_s = \min\{t_k : |z_j - z_N| \le \delta,\ |g_j - g_N| \le \delta
              \ \forall j \ge k\},

    what the shape itself says about when it came to rest, whatever the node speeds
    say.  Entries that are not finite (a gap without a wall) are left out of the test.
    """
    t = np.asarray(t, dtype=float)
    if not t.size:
        return math.nan
    ok = np.ones(t.size, dtype=bool)
    for series in (centroid_height, gap):
        if series is None:
            continue
        x = np.asarray(series, dtype=float)
        if x.size != t.size or not math.isfinite(x[-1]):
            continue
        ok &= ~(np.abs(x - x[-1]) > tolerance)
    # the last index from which every later entry is within the tolerance
    bad = np.flatnonzero(~ok)
    k = 0 if not bad.size else int(bad[-1]) + 1
    return float(t[min(k, t.size - 1)])


def rest_time(t, centroid_height, gap, dt, equilibrium_velocity: float,
              equilibrium_time: float) -> dict:
    r"""Whether the time at which a run's equilibrium test passed is its time to rest.

    The test passes at :math:`t_N` (the last entry) once the speeds stayed below
    :math:`u_{eq}` for :math:`T_{eq}`.  The shape has come to rest at
    :math:`t_s` = :func:`settled_at` with :math:`\delta = u_{eq}T_{eq}` (the displacement
    the test allows over one window).  The time is *resolved* when

    .. math:: t_N - t_s \le \max\big(2T_{eq} + 2\Delta t_{max},\ t_s/4\big),

    :math:`\Delta t_{max}` the largest of the last steps: the test passed within about a
    window of the shape's own rest.  Otherwise the speeds stayed above :math:`u_{eq}`
    long after the shape stopped changing -- motion at the level of the discretisation
    (nodes sliding along a stationary coarse curve), not physics -- and :math:`t_N`
    only bounds the time to rest from above.

    Returns ``{"settled_at": t_s, "rest_time_resolved": bool}``.
    """
    t = np.asarray(t, dtype=float)
    if not t.size:
        return {"settled_at": None, "rest_time_resolved": None}
    ts = settled_at(t, centroid_height, gap, equilibrium_velocity * equilibrium_time)
    steps = np.asarray(dt, dtype=float)[-5:] if dt is not None else np.zeros(1)
    steps = steps[np.isfinite(steps)]
    dt_max = float(steps.max()) if steps.size else 0.0
    late = float(t[-1]) - ts
    resolved = late <= max(2.0 * equilibrium_time + 2.0 * dt_max, 0.25 * ts)
    return {"settled_at": ts, "rest_time_resolved": bool(resolved)}
