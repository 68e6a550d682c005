"""Integrators on toy problems with known solutions: orders, tolerances, stiffness."""
import math

import numpy as np
import pytest

from vesiclekit.errors import ContactError, StepFailure
from vesiclekit.dynamics.integrators import (INTEGRATORS, MODEL_INTEGRATORS, REGISTRY,
                                             Integrator, Rosenbrock2, Rosenbrock34, Stepper,
                                             Trial, choose_integrator, fixed_steps, integrate,
                                             make_integrator)


# y1' = y2, y2' = -y1 + cos(2t)/... : a forced oscillator with a closed-form solution
#   y'' + y = cos(2t), y(0) = 1, y'(0) = 0  ->  y = (4/3) cos t - (1/3) cos 2t
def forced(t, y):
    return np.array([y[1], -y[0] + math.cos(2 * t)])


def forced_exact(t):
    return np.array([(4 / 3) * math.cos(t) - (1 / 3) * math.cos(2 * t),
                     -(4 / 3) * math.sin(t) + (2 / 3) * math.sin(2 * t)])


# a nonlinear autonomous one: logistic growth, y = 1/(1 + 9 e^{-t})
def logistic(t, y):
    return y * (1 - y)


def logistic_exact(t):
    return np.array([1 / (1 + 9 * math.exp(-t))])


EXPECTED_ORDER = {"rk2": 2, "rk21": 2, "rk32": 3, "rk54": 5, "ros2": 2, "ros34": 3}


def observed_order(name, rhs, exact, y0, t1, ns):
    kw = {"autonomous": False} if name == "ros34" else {}  # the oscillator is forced
    integ = make_integrator(name, dt=0.1, **kw)
    errs = [np.linalg.norm(fixed_steps(integ, rhs, 0.0, y0, t1, n) - exact(t1)) for n in ns]
    slope = np.polyfit(np.log(t1 / np.array(ns)), np.log(errs), 1)[0]
    return slope, errs


@pytest.mark.parametrize("name", INTEGRATORS)
def test_observed_order_forced_oscillator(name):
    ns = [20, 40, 80, 160] if name != "rk54" else [10, 14, 20, 28]
    slope, errs = observed_order(name, forced, forced_exact, [1.0, 0.0], 3.0, ns)
    assert abs(slope - EXPECTED_ORDER[name]) < 0.15, (name, slope, errs)


@pytest.mark.parametrize("name", INTEGRATORS)
def test_observed_order_logistic(name):
    ns = [40, 80, 160, 320] if name != "rk54" else [20, 28, 40, 56]
    slope, errs = observed_order(name, logistic, logistic_exact, [0.1], 4.0, ns)
    if name == "rk54":
        # before round-off (1e-11 here) DP5's sixth-order terms still show: 5.45
        assert 4.85 < slope < 5.8, (name, slope, errs)
    else:
        assert abs(slope - EXPECTED_ORDER[name]) < 0.2, (name, slope, errs)


@pytest.mark.parametrize("name, order, ns", [("ros2", 2, [320, 640, 1280, 2560]),
                                             ("ros34", 3, [80, 160, 320, 640])])
def test_w_methods_keep_their_order_with_a_wrong_jacobian(name, order, ns):
    """ROS2 and ROS34PW2 are W-methods: their order holds for ANY matrix in
    W = I - gamma dt J (here J = -2 I, not dF/dy), which is why a finite-
    difference Jacobian may be reused over many steps."""
    cls = Rosenbrock2 if name == "ros2" else Rosenbrock34
    kw = {} if name == "ros2" else {"autonomous": False}
    integ = cls(jac=lambda t, y: -2.0 * np.eye(2), broyden=False, **kw)
    errs = [np.linalg.norm(fixed_steps(integ, forced, 0.0, [1.0, 0.0], 3.0, n)
                           - forced_exact(3.0)) for n in ns]
    slope = np.polyfit(np.log(3.0 / np.array(ns)), np.log(errs), 1)[0]
    assert abs(slope - order) < 0.15, slope


@pytest.mark.parametrize("name", ["rk21", "rk32", "rk54", "ros2", "ros34"])
def test_adaptive_meets_its_tolerance(name):
    """Global error at t = 10 within a small multiple of the tolerance, and
    shrinking as the tolerance shrinks."""
    errs = []
    for tol in (1e-4, 1e-6):
        kw = {"autonomous": False} if name == "ros34" else {}
        integ = make_integrator(name, rtol=tol, atol=tol, **kw)
        t, y = integrate(integ, forced, 0.0, [1.0, 0.0], 10.0)
        assert t[-1] == pytest.approx(10.0, abs=1e-12)
        err = np.max(np.abs(y[-1] - forced_exact(10.0)))
        errs.append(err)
        assert err < 30 * tol, (name, tol, err)
    assert errs[1] < errs[0] / 10


def stiff_linear(t, y):
    """y' = A y with eigenvalues -1e6 and -1 (not diagonal, so they couple)."""
    return STIFF_A @ y


_Q = np.array([[1.0, 1.0], [0.0, 1.0]])
STIFF_A = _Q @ np.diag([-1e6, -1.0]) @ np.linalg.inv(_Q)


def stiff_exact(t, y0):
    c = np.linalg.solve(_Q, y0)
    return _Q @ (c * np.exp(np.array([-1e6, -1.0]) * t))


@pytest.mark.parametrize("name", ["ros2", "ros34"])
def test_stiff_linear_rosenbrock_stable_where_explicit_blows_up(name):
    y0 = np.array([2.0, 1.0])
    dt = 0.01  # 5000 times the explicit stability limit 2e-6
    y_ros = fixed_steps(make_integrator(name), stiff_linear, 0.0, y0, 1.0, 100)
    assert np.max(np.abs(y_ros - stiff_exact(1.0, y0))) < 1e-4
    with np.errstate(all="ignore"):
        try:
            y_rk = fixed_steps(make_integrator("rk2", dt=dt), stiff_linear, 0.0, y0, 1.0, 100)
            blew_up = not np.all(np.abs(y_rk) < 1e3)
        except StepFailure:  # overflowed to inf: the integrator refuses to go on
            blew_up = True
    assert blew_up


def test_stiff_adaptive_step_counts():
    """On the stiff system (eigenvalues -1e6, -1) the Rosenbrock methods resolve
    the initial transient and then step at the accuracy of the slow mode;
    ROS34PW2's second-order error estimate allows far bigger steps than
    ROS2's first-order one.  The explicit pair is held at the stability
    limit, ~2.5e-6: about 4e5 steps to t = 1."""
    y0 = np.array([2.0, 1.0])
    counts = {}
    for name in ("ros2", "ros34"):
        integ = make_integrator(name, rtol=1e-5, atol=1e-8)
        t, y = integrate(integ, stiff_linear, 0.0, y0, 1.0)
        assert np.max(np.abs(y[-1] - stiff_exact(1.0, y0))) < 1e-4
        counts[name] = len(t)
    assert counts["ros2"] < 2000 and counts["ros34"] < counts["ros2"] / 3
    rk = make_integrator("rk32", rtol=1e-5, atol=1e-8)
    t2, _ = integrate(rk, stiff_linear, 0.0, y0, 0.01)  # only to t = 0.01: it is slow
    assert len(t2) > 3000


@pytest.mark.parametrize("name", ["ros2", "ros34"])
def test_rosenbrock_l_stable_damps_stiff_mode_in_one_step(name):
    """L-stability: R(z) -> 0 as z -> -inf, the stiff mode is gone after one big step."""
    y1 = fixed_steps(make_integrator(name), lambda t, y: -1e9 * y, 0.0, [1.0], 1.0, 1)
    assert abs(y1[0]) < 1e-8


def test_pi_controller_rejects_and_recovers():
    integ = make_integrator("rk32", rtol=1e-8, atol=1e-8)
    st = Stepper(integ, forced, 0.0, [1.0, 0.0], dt=1.0)  # far too big a first step
    info = st.advance(10.0)
    assert info.rejected >= 1 and info.error <= 1.0
    assert integ.nreject >= 1


def test_stepper_shrinks_on_nan_and_wall_crossing():
    """A trial step that produces NaN or crosses the wall is rejected, not fatal."""
    def rhs(t, y):  # falls at speed 1 toward z = 0, NaN when z < 0.5 (a bad solver)
        return np.array([np.nan if y[0] < 0.5 else -1.0])

    def check(y):
        if y[0] <= 0:
            raise ContactError(gap=y[0])

    st = Stepper(make_integrator("rk2", dt=2.0), rhs, 0.0, [3.0], check=check)
    st.advance()  # dt = 2 -> stage at z = 1 fine -> z = 1
    assert st.y[0] == pytest.approx(1.0)
    st.advance()  # dt = 2 would cross and give NaN: shrunk to 0.5 or less
    assert 0.5 <= st.y[0] < 1.0
    # further on it can never pass z = 0.5: StepFailure when dt reaches its floor
    with pytest.raises(StepFailure, match="step size fell"):
        for _ in range(50):
            st.advance()


def test_stepper_real_contact_raises_contact_error():
    def check(y):
        if y[0] <= 0:
            raise ContactError(gap=y[0])

    st = Stepper(make_integrator("rk32", rtol=1e-6, atol=1e-9), lambda t, y: -np.ones(1),
                 0.0, [1.0], check=check)
    with pytest.raises(ContactError, match="touches|crosses") as info:
        for _ in range(10000):
            st.advance()
    assert info.value.t == pytest.approx(1.0, abs=1e-6)


def test_hooks_are_applied_between_accepted_steps():
    calls = []

    def correct(y):  # project back onto the unit circle, like a volume correction
        calls.append(1)
        return y / np.linalg.norm(y)

    rot = lambda t, y: np.array([-y[1], y[0]])
    t, y = integrate(make_integrator("rk2", dt=0.05), rot, 0.0, [1.0, 0.0], 2.0,
                     correct=correct)
    assert len(calls) == len(t) - 1
    np.testing.assert_allclose(np.linalg.norm(y, axis=1), 1.0, atol=1e-14)
    np.testing.assert_allclose(y[-1], [math.cos(2.0), math.sin(2.0)], atol=1e-3)


def test_auto_choice_and_bad_names():
    assert choose_integrator("auto", None, 400) == "ros34"
    assert choose_integrator("auto", None, 1926) == "rk21"

    class M:
        preferred_integrator = "rk32"
    assert choose_integrator("auto", M(), 400) == "rk32"
    assert choose_integrator("rk54", None, 10) == "rk54"
    with pytest.raises(ValueError, match="integrator"):
        choose_integrator("euler", None, 10)
    with pytest.raises(ValueError, match="fixed-step"):
        make_integrator("rk2")
    with pytest.raises(ValueError, match="rtol"):
        make_integrator("rk32", rtol=-1)


# ------------------------------------------------------------------ the registry
class ForwardEuler(Integrator):
    """A test integrator: explicit Euler with an embedded nothing (fixed step)."""

    name, order, error_order, adaptive = "euler", 1, 0, False

    def attempt(self, rhs, t, y, dt, f0=None):
        f = self._f(rhs, t, y) if f0 is None else f0
        return Trial(y + dt * f, 0.0, None)


def test_registry_reads_what_each_integrator_needs_from_its_class():
    assert set(REGISTRY) == set(INTEGRATORS) | set(MODEL_INTEGRATORS)
    for name, cls in REGISTRY.items():
        assert cls.name == name and issubclass(cls, Integrator)
        assert cls.uses_jacobian or not cls.needs_jacobian   # needing one means using one
    assert MODEL_INTEGRATORS == ("ros34s",)
    assert {n for n, c in REGISTRY.items() if c.uses_jacobian} == {"ros2", "ros34", "ros34s"}

    class Model:
        def jacobian(self, t, y):
            return -np.eye(y.size)
    m = Model()
    assert make_integrator("ros34", model=m).jac == m.jacobian       # the model's, not FD
    assert make_integrator("ros34", model=object()).jac is None      # none: finite differences
    assert make_integrator("ros34s", model=m).jac == m.jacobian
    with pytest.raises(ValueError, match="jacobian"):
        make_integrator("ros34s", model=object())
    assert not hasattr(make_integrator("rk32", model=m), "jac")      # explicit: no Jacobian


def test_one_registry_line_adds_an_integrator(monkeypatch):
    from vesiclekit.dynamics.integrators import registry
    line = {"euler": f"{__name__}:ForwardEuler"}
    monkeypatch.setattr(registry, "REGISTRY", {**REGISTRY, **registry._load(line)})
    integ = registry.make_integrator("euler", dt=0.01)
    y = fixed_steps(integ, lambda t, y: -y, 0.0, [1.0], 1.0, 100)
    assert y[0] == pytest.approx(0.99 ** 100, rel=1e-12)             # (1 - dt)^n, by hand
    with pytest.raises(ValueError, match="fixed-step"):
        registry.make_integrator("euler")
    with pytest.raises(ImportError, match="calls itself"):
        registry._load({"heun": f"{__name__}:ForwardEuler"})


def _parked_toy(sway_steps):
    # a mode of rate 10 that the Jacobian leaves out: ros34 treats it explicitly, its
    # amplification is -1 at 10 dt = 1.99, and the error controller parks the step there
    from vesiclekit.dynamics.events import EquilibriumDetector
    lam = np.array([10.0, 1000.0, 0.5])
    ystar = np.array([1.0, 2.0, 1.5])
    rhs = lambda t, y: -lam * (y - ystar)
    jac = lambda t, y: -np.diag([0.0, 1000.0, 0.5])
    integ = make_integrator("ros34", rtol=1e-5, atol=1e-8, jac=jac)
    st = Stepper(integ, rhs, 0.0, np.array([1.1, 2.1, 1.0]), sway_steps=sway_steps)
    det = EquilibriumDetector(1e-5, 5.0)
    for _ in range(400):
        st.advance()
        speed = float(np.abs(rhs(st.t, st.y)).max())
        if det.update(st.t, speed, speed):
            return True, st, integ
    return False, st, integ


def test_a_step_parked_on_the_stability_limit_is_caught():
    rested, st, integ = _parked_toy(sway_steps=8)
    assert rested and st.t < 40.0
    assert integ.nsway >= 1
    # without the guard: period two at dt = 0.199, speeds 7.7e-5 for ever
    rested, st, integ = _parked_toy(sway_steps=0)
    assert not rested
    assert st.dt == pytest.approx(0.199, abs=2e-3)
    assert integ.nsway == 0


def test_sway_guard_ignores_a_steady_drift_and_dirty_steps():
    from vesiclekit.dynamics.integrators import SwayGuard
    g = SwayGuard(4)
    d = np.array([1.0, -0.5])
    assert not any(g.parked(d * (1 + 0.1 * i), 1.0) for i in range(20))
    assert g.cap == math.inf
    # reversals broken by a rejected step start the count again
    flips = [g.parked(d * (-1) ** i, 1.0, clean=(i != 3)) for i in range(8)]
    assert flips == [False] * 7 + [True] and g.cap == 0.5
