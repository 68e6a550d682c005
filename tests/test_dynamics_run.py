"""The run loop on a toy model with known answers: events, outputs, resume, robustness.

The toy (:class:`vesiclekit.dynamics.models.SettlingToy`) is a ring settling
toward the wall with U(g) = (8/15) m(g) (-1 + A exp(-kappa g)): its
equilibrium gap is ln(A)/kappa, and without repulsion or lubrication it
reaches the wall at t = g0 / (8/15) exactly.
"""
import dataclasses
import json
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

from vesiclekit import solvers
from vesiclekit.dynamics.events import ContactError, EquilibriumDetector, StepFailure
from vesiclekit.dynamics.models import SettlingToy, make_model
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.dynamics.trajectory import SERIES, Trajectory
from vesiclekit.scene import Numerics, Scene

SUMMARY_KEYS = ("scene", "solver", "status", "steps", "runtime_s", "t_final", "centroid_height",
                "gap", "gap_um", "area_strain", "tension", "reduced_volume", "volume_error",
                "resolution", "integrator", "message", "ok", "last_good_state", "digest",
                "energy", "t_end", "nfev", "naccept", "nreject", "cpu_s")


def toy_scene(**numerics):
    base = dict(t_end=200.0, equilibrium_velocity=1e-5, equilibrium_time=2.0, save_every=1.0)
    base.update(numerics)
    return SimpleNamespace(name="toy", numerics=Numerics(**base), physical=None)


def charged_toy(**kw):
    args = dict(height=4.0, n=24, repulsion=50.0, kappa=20.0, stiffness=1e3, perturbation=0.05)
    args.update(kw)
    return SettlingToy(**args)


@pytest.mark.parametrize("integrator", ["auto", "ros2", "ros34"])
def test_equilibrium_gap_of_the_toy(integrator):
    model = charged_toy()
    summary, traj = simulate(toy_scene(), model=model, integrator=integrator)
    assert summary["status"] == "equilibrium", summary
    assert summary["gap"] == pytest.approx(model.equilibrium_gap, abs=1e-5)
    # the shape relaxed to the circle: area-strain stand-in -> 0
    assert abs(summary["area_strain"]) < 1e-5
    # equilibrium means the last equilibrium_time was quiet, not just the last step:
    # every speed below 1e-5 (instantaneous test) or the mean one (averaged test)
    window = traj.t >= summary["t_final"] - 2.0
    if summary["equilibrium_test"] == "instantaneous":
        assert np.all(np.abs(traj.velocity[window]) < 1e-5)
    else:
        assert summary["equilibrium_test"] == "averaged"
        t0 = traj.t[window][0]
        mean_u = (traj.centroid_height[-1] - traj.centroid_height[window][0]) / (traj.t[-1] - t0)
        assert abs(mean_u) < 1e-5 and np.all(np.abs(traj.velocity[window]) < 1e-3)
    for k in SUMMARY_KEYS:
        assert k in summary
    assert summary["message"] is None
    assert summary["ok"] is True and summary["last_good_state"] is None
    if integrator == "auto":
        assert summary["integrator"] == "ros34"


def test_contact_time_is_exact():
    """No repulsion, no lubrication: the ring reaches the wall at t = g0 * 15/8."""
    model = SettlingToy(height=3.0, n=8, lubrication=None)
    summary, traj = simulate(toy_scene(), model=model, integrator="rk32")
    assert summary["status"] == "contact"
    assert "the wall at t =" in summary["message"]
    assert summary["t_final"] == pytest.approx(2.0 * 15 / 8, rel=1e-8)
    assert 0 < summary["gap"] < 1e-8  # the last good state, just above the wall
    assert np.all(traj.gap > 0)
    # a contact is a physical outcome, not a failure: the state at contact is the result
    assert summary["ok"] is True and summary["last_good_state"] is None


def test_contact_at_start_is_reported():
    model = SettlingToy(height=0.5, n=8)  # the ring starts through the wall
    summary, _ = simulate(toy_scene(), model=model)
    assert summary["status"] == "contact" and "t = 0" in summary["message"]


def test_end_time():
    summary, traj = simulate(toy_scene(t_end=1.5), model=charged_toy())
    assert summary["status"] == "end_time"
    assert summary["t_final"] == pytest.approx(1.5, abs=1e-12)
    assert traj.t[-1] == pytest.approx(1.5, abs=1e-12)
    # settling far from the wall: U close to -(8/15) m(g), m = g / (1 + g)
    g = traj.gap[-1]
    assert traj.velocity[-1] == pytest.approx(-(8 / 15) * g / (1 + g), rel=1e-6)


def test_t_end_override_and_max_steps():
    summary, _ = simulate(toy_scene(), model=charged_toy(), t_end=0.7)
    assert summary["status"] == "end_time" and summary["t_final"] == pytest.approx(0.7)
    summary, traj = simulate(toy_scene(max_steps=5), model=charged_toy())
    assert summary["status"] == "failed" and "max_steps" in summary["message"]
    assert summary["steps"] == 5
    # unfinished is not a result: the state after 5 steps is only the last good one
    assert summary["ok"] is False and summary["t_final"] is None and summary["gap"] is None
    assert summary["last_good_state"]["t"] == traj.t[-1] > 0
    assert summary["last_good_state"]["gap"] == pytest.approx(traj.gap[-1])
    assert "last good state, t = " in summary["message"]


def test_infinite_end_time_runs_to_equilibrium():
    """t_end = inf: no end time, the run goes on to equilibrium (the end test
    inf - t <= 1e-12 inf once said that every run had ended before its first step)."""
    model = charged_toy()
    summary, traj = simulate(toy_scene(t_end=math.inf), model=model)
    assert summary["status"] == "equilibrium" and summary["steps"] > 10
    assert summary["gap"] == pytest.approx(model.equilibrium_gap, abs=1e-5)
    assert summary["t_end"] == "inf" and "Infinity" not in json.dumps(summary)
    # the override too; and with no equilibrium in sight it ends at max_steps, as failed
    summary, _ = simulate(toy_scene(), model=charged_toy(), t_end=math.inf)
    assert summary["status"] == "equilibrium" and summary["t_end"] == "inf"
    summary, _ = simulate(toy_scene(t_end=math.inf, max_steps=40), model=charged_toy())
    assert summary["status"] == "failed" and summary["steps"] == 40
    assert "max_steps" in summary["message"] and summary["ok"] is False


def test_nan_forever_fails_cleanly_with_last_good_state():
    model = charged_toy(nan_after=1.0)
    summary, traj = simulate(toy_scene(), model=model, integrator="rk21")
    assert summary["status"] == "failed" and summary["ok"] is False
    assert "non-finite" in summary["message"]
    # nothing of a failed run reads as a result; the last good state is kept apart
    for k in ("t_final", "gap", "centroid_height", "area_strain", "tension", "velocity"):
        assert summary[k] is None
    good = summary["last_good_state"]
    assert good["t"] <= 1.0 + 1e-12 and good["t"] == traj.t[-1]
    for k in ("gap", "centroid_height", "area_strain"):
        assert math.isfinite(good[k])
    assert np.all(np.isfinite(traj.gap))


def test_nan_in_trial_steps_shrinks_the_step():
    """A solver that returns NaN below gap 0.15 while the equilibrium is at
    0.196: the adaptive explicit steps overshoot into the NaN zone, must shrink
    and still reach the right equilibrium."""
    model = SettlingToy(height=3.0, n=8, repulsion=50, kappa=20, nan_below=0.15,
                        lubrication=None)
    summary, traj = simulate(toy_scene(dt=1.0, equilibrium_time=1.0, rtol=1e-5), model=model,
                             integrator="rk32")
    assert summary["status"] == "equilibrium", summary
    assert summary["nfail"] > 0
    assert summary["gap"] == pytest.approx(model.equilibrium_gap, abs=1e-5)
    assert np.all(traj.gap > 0.15)


def test_tiny_debye_length_trials_through_the_wall_are_rejected():
    """kappa = 300 (a very short-range repulsion, equilibrium gap 0.023): the
    big implicit steps from gap 2 would cross the wall; they are rejected and
    shrunk, and the run ends at equilibrium, not 'contact'."""
    model = SettlingToy(height=3.0, n=8, repulsion=1e3, kappa=300.0, lubrication=None)
    summary, traj = simulate(toy_scene(dt=1.0, equilibrium_time=1.0), model=model,
                             integrator="ros34")
    assert summary["status"] == "equilibrium", summary
    assert summary["nfail"] > 0
    assert summary["gap"] == pytest.approx(math.log(1e3) / 300, rel=1e-6)
    assert np.all(traj.gap > 0)


def test_fixed_step_rk2_unstable_beyond_its_limit_is_not_called_equilibrium():
    """Explicit RK2 with dt = 1 on the kappa = 300 repulsion (stability limit
    ~0.0125) cannot settle: the run must not report an equilibrium (and the
    wall-crossing trials are still rejected, never accepted)."""
    model = SettlingToy(height=3.0, n=8, repulsion=1e3, kappa=300.0, lubrication=None)
    summary, traj = simulate(toy_scene(dt=1.0, equilibrium_time=1.0, t_end=50.0),
                             model=model, integrator="rk2")
    assert summary["status"] in ("end_time", "failed")
    assert np.all(traj.gap > 0)


def test_heavy_stiff_toy_with_auto():
    """Very stiff shape relaxation (rate 1e7, like bending at fine resolution)
    and a steep repulsion: the stiff integrator gets there in few steps."""
    model = charged_toy(stiffness=1e7, kappa=100.0, repulsion=1e4)
    summary, _ = simulate(toy_scene(), model=model)
    assert summary["status"] == "equilibrium"
    assert summary["steps"] < 2000
    assert summary["gap"] == pytest.approx(model.equilibrium_gap, abs=1e-5)


def test_outputs_written_and_loaded(tmp_path):
    out = tmp_path / "run"
    model = charged_toy()
    summary, traj = simulate(toy_scene(save_every=2.0), model=model, out=out)
    with open(out / "summary.json") as fh:
        text = fh.read()
    assert "NaN" not in text  # strict JSON
    assert json.loads(text) == summary
    assert (out / "checkpoint.npz").exists()
    back = Trajectory.load(out / "trajectory.npz")
    assert len(back) == len(traj) == summary["steps"] + 1
    for k in SERIES:
        np.testing.assert_array_equal(back[k], traj[k])
    assert back.shapes.shape == (len(back.shape_times), 24, 2)
    assert np.all(np.diff(back.shape_times)[:-1] >= 2.0 - 1e-12)
    assert back.shape_times[0] == 0 and back.shape_times[-1] == pytest.approx(back.t[-1])
    np.testing.assert_allclose(back.shapes[-1], model.shape(
        model.initial_state()) * 0 + back.shapes[-1])
    np.testing.assert_array_equal(back.theta, model.theta)  # extra_saved
    assert back.meta["integrator"] == summary["integrator"]
    assert back.meta["status"] == "equilibrium"
    # t strictly increasing, gap history consistent with the shapes
    assert np.all(np.diff(back.t) > 0)
    assert back.shapes[-1][:, 0].min() == pytest.approx(back.gap[-1])


def test_never_overwrites_silently(tmp_path):
    out = tmp_path / "run"
    simulate(toy_scene(t_end=1.0), model=charged_toy(), out=out)
    with pytest.raises(ValueError, match="already exists"):
        simulate(toy_scene(t_end=1.0), model=charged_toy(), out=out)
    s2, _ = simulate(toy_scene(t_end=2.0), model=charged_toy(), out=out, force=True)
    assert s2["t_final"] == pytest.approx(2.0)
    assert json.loads((out / "summary.json").read_text())["t_final"] == pytest.approx(2.0)
    # a finished run is finished: resume refuses it and leaves every file as it was
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(ValueError, match="finished run is not resumed"):
        simulate(toy_scene(t_end=3.0), model=charged_toy(), out=out, resume=True)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


class _Interrupted(SettlingToy):
    """Raises KeyboardInterrupt (Ctrl-C) at its ``stop_at``-th rhs call."""

    stop_at = 150

    def rhs(self, t, y):
        if self.n_evaluations == self.stop_at:
            raise KeyboardInterrupt
        return super().rhs(t, y)


def interrupted_toy(**kw):
    args = dict(height=4.0, n=24, repulsion=50.0, kappa=20.0, stiffness=1e3, perturbation=0.05)
    args.update(kw)
    return _Interrupted(**args)


def test_resume_continues_and_appends(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        simulate(toy_scene(t_end=200.0), model=interrupted_toy(), out=out)
    t1 = Trajectory.load(out / "checkpoint.npz")
    assert 0 < t1.t[-1] < 200 and not (out / "summary.json").exists()
    s2, t2 = simulate(toy_scene(t_end=200.0), model=charged_toy(), out=out, resume=True)
    assert s2["resumed"] and s2["status"] == "equilibrium"
    # the trajectory is appended: it starts at 0 and holds the first part unchanged
    assert t2.t[0] == 0 and np.all(np.diff(t2.t) > 0)
    np.testing.assert_array_equal(t2.t[:len(t1)], t1.t)
    assert s2["steps"] == len(t2) - 1 > len(t1) - 1
    # and agrees with an uninterrupted run (not bit for bit: the resumed run starts
    # with a fresh Jacobian and controller history) and with the exact equilibrium
    s3, _ = simulate(toy_scene(t_end=200.0), model=charged_toy())
    assert s2["gap"] == pytest.approx(s3["gap"], abs=5e-7)
    assert s2["gap"] == pytest.approx(charged_toy().equilibrium_gap, abs=5e-7)
    assert Trajectory.load(out / "trajectory.npz").t[-1] == pytest.approx(s2["t_final"])


def test_counters_of_a_resumed_run_cover_the_whole_run(tmp_path):
    """steps, rhs evaluations, accepted and rejected steps, runtime: the first part
    (up to Ctrl-C) plus the resumed part, not just the last."""
    out = tmp_path / "run"
    first = interrupted_toy()
    with pytest.raises(KeyboardInterrupt):
        simulate(toy_scene(), model=first, out=out)
    with np.load(out / "checkpoint.npz") as data:
        ck = json.loads(str(data["checkpoint_meta"]))
    # every evaluation is counted, the one Ctrl-C interrupted included
    assert ck["counters"]["nfev"] in (first.n_evaluations, first.n_evaluations + 1) and first.n_evaluations == 150
    assert ck["steps"] > 0
    second = charged_toy()
    s, traj = simulate(toy_scene(), model=second, out=out, resume=True)
    assert s["status"] == "equilibrium" and s["resumed"]
    assert s["nfev"] == ck["counters"]["nfev"] + second.n_evaluations
    assert s["steps"] == s["naccept"] == len(traj) - 1
    assert s["nreject"] >= ck["counters"]["nreject"]
    assert s["runtime_s"] >= ck["runtime_s"] and s["cpu_s"] >= ck["cpu_s"]
    # an uninterrupted run does the same work, give or take the restart of the controller
    whole = charged_toy()
    simulate(toy_scene(), model=whole)
    assert s["nfev"] == pytest.approx(whole.n_evaluations, rel=0.25)


def test_resume_refuses_an_end_time_before_the_checkpoint(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        simulate(toy_scene(), model=interrupted_toy(), out=out)
    t_ck = Trajectory.load(out / "checkpoint.npz").t[-1]
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with pytest.raises(ValueError, match=r"t_end = .* is not after the time t = "):
        simulate(toy_scene(), model=charged_toy(), out=out, resume=True, t_end=0.5 * t_ck)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


class _WithEnergy(SettlingToy):
    r"""The toy with its energy: the rigid ring settles down the potential
    :math:`E(g) = U_\infty (g + (A/\kappa) e^{-\kappa g})`, since
    :math:`U = -m(g)\, dE/dg` with a mobility ``m >= 0``."""

    def diagnostics(self, t, y):
        d = super().diagnostics(t, y)
        g = d["gap"]
        d["energy"] = self.u_inf * (g + self.repulsion / self.kappa * math.exp(-self.kappa * g))
        return d


def test_energy_is_recorded_and_nan_when_a_model_does_not_give_it(tmp_path):
    assert "energy" in SERIES
    model = _WithEnergy(height=3.0, n=8, repulsion=50.0, kappa=20.0)
    summary, traj = simulate(toy_scene(), model=model, out=tmp_path / "e")
    assert summary["status"] == "equilibrium"
    g = traj.gap
    np.testing.assert_allclose(traj.energy, (8 / 15) * (g + 2.5 * np.exp(-20 * g)), rtol=1e-12)
    assert summary["energy"] == pytest.approx(traj.energy[-1])
    # settling in Stokes flow: the energy never grows (beyond round-off)
    assert np.all(np.diff(traj.energy) <= 1e-12 * np.abs(traj.energy[1:]))
    assert traj.energy[-1] < traj.energy[0]
    np.testing.assert_array_equal(Trajectory.load(tmp_path / "e" / "trajectory.npz").energy,
                                  traj.energy)
    # the plain toy gives no energy: NaN in the series, null in the summary, not a failure
    summary, traj = simulate(toy_scene(t_end=1.0), model=charged_toy())
    assert summary["status"] == "end_time" and summary["energy"] is None
    assert len(traj) > 1 and np.isnan(traj.energy).all()


def test_resume_refuses_a_foreign_checkpoint(tmp_path):
    out = tmp_path / "run"
    simulate(toy_scene(t_end=1.0), model=charged_toy(n=24), out=out)
    with pytest.raises(ValueError, match="cannot resume"):
        simulate(toy_scene(t_end=5.0), model=charged_toy(n=30), out=out, resume=True)


def test_progress_on_stderr_only_when_asked(capsys):
    simulate(toy_scene(t_end=1.0), model=charged_toy(), progress=False)
    assert capsys.readouterr().err == ""
    simulate(toy_scene(t_end=1.0), model=charged_toy(), progress=True)
    err = capsys.readouterr().err
    assert "t = " in err and "gap = " in err and "dt = " in err


def test_gap_um_from_a_physical_scene():
    scene = Scene.preset("paper-charged")
    scene = replace(scene, numerics=replace(scene.numerics, t_end=0.5))
    summary, _ = simulate(scene, model=charged_toy())
    assert summary["scene"] == "paper-charged"
    assert summary["gap_um"] == pytest.approx(scene.physical.gap_um(summary["gap"]))
    assert summary["gap_um"] == pytest.approx(summary["gap"] * 10.0, rel=1e-6)  # R0 = 10 um


def test_make_model_errors(monkeypatch):
    scene = toy_scene()
    with pytest.raises(ValueError, match="axi, 3d"):
        make_model("bem", scene, None)
    monkeypatch.setitem(solvers.SOLVERS, "axi", dataclasses.replace(
        solvers.SOLVERS["axi"], model="vesiclekit.axi.not_there:AxiModel"))
    with pytest.raises(ValueError, match="not available"):
        make_model("axi", scene, None)
    monkeypatch.setitem(solvers.SOLVERS, "axi", dataclasses.replace(
        solvers.SOLVERS["axi"], model="vesiclekit.axi.model:NoSuchModel"))
    with pytest.raises(ValueError, match="no class NoSuchModel"):
        make_model("axi", scene, None)


def test_equilibrium_detector_needs_a_sustained_quiet_time():
    det = EquilibriumDetector(1e-3, 2.0)
    assert not det.update(0.0, 1e-4, 1e-4)
    assert not det.update(1.0, 1e-4, 1e-4)
    assert not det.update(1.5, 1e-4, 5e-3)   # a node still moves: reset
    assert not det.update(2.0, 1e-4, 1e-4)
    assert not det.update(3.9, 1e-4, 1e-4)
    assert det.update(4.0, -1e-4, 1e-4)
    with pytest.raises(ValueError, match="equilibrium_velocity"):
        EquilibriumDetector(0.0, 1.0)


def test_contact_error_message():
    from vesiclekit.errors import VesiclekitError
    err = ContactError(12.3, 0.0, "node 7 at z = 0")
    assert isinstance(err, VesiclekitError) and not isinstance(err, RuntimeError)
    assert str(err) == "membrane touches the wall at t = 12.3 (gap 0 R0): node 7 at z = 0"
    assert "crosses" in str(ContactError(1.0, -0.01))
    assert ContactError(gap=-1e-3).at_time(4.0).t == 4.0


class ToyAxi(SettlingToy):
    """The toy behind the model protocol's constructor ``(scene, resolution)``."""

    def __init__(self, scene, resolution=None):
        super().__init__(height=scene.start_height, n=resolution or 16, repulsion=50.0,
                         kappa=20.0, stiffness=1e3, perturbation=0.02)


def test_command_line_run_writes_and_refuses_to_overwrite(tmp_path, monkeypatch, capsys):
    """`python -m vesiclekit run SCENE --solver axi --out DIR --json` end to end, with
    the toy standing in for the axisymmetric model."""
    from vesiclekit.cli import main
    monkeypatch.setitem(solvers.SOLVERS, "axi", dataclasses.replace(solvers.SOLVERS["axi"], model=f"{__name__}:ToyAxi"))
    out = tmp_path / "cli"
    rc = main(["run", "stiff-drop", "--solver", "axi", "--out", str(out), "--json",
               "--resolution", "12"])
    captured = capsys.readouterr()
    assert rc == 0
    summary = json.loads(captured.out)
    assert summary["scene"] == "stiff-drop" and summary["resolution"] == 12
    assert summary["status"] in ("equilibrium", "end_time")
    assert (out / "summary.json").exists() and (out / "trajectory.npz").exists()
    assert Trajectory.load(out / "trajectory.npz").shapes.shape[1:] == (12, 2)
    rc = main(["run", "stiff-drop", "--solver", "axi", "--out", str(out), "--json"])
    assert rc == 2 and "already exists" in capsys.readouterr().err


def test_trajectory_round_trip_with_a_changing_node_count(tmp_path):
    traj = Trajectory({"scene": "x"})
    for i, n in enumerate((5, 7, 6)):
        traj.record(float(i), {"gap": 1.0 / (i + 1), "centroid_height": 2.0})
        traj.add_shape(float(i), np.full((n, 3), float(i)))
    traj.set_extra({"faces": np.arange(12).reshape(4, 3), "t": np.zeros(2)})
    traj.save(tmp_path / "t.npz")
    back = Trajectory.load(tmp_path / "t.npz")
    assert back.shapes.shape == (3, 7, 3)
    assert np.isnan(back.shapes[0, 5:]).all() and (back.shapes[1] == 1.0).all()
    np.testing.assert_array_equal(back.shape_sizes, [5, 7, 6])
    np.testing.assert_array_equal(back.faces, np.arange(12).reshape(4, 3))
    np.testing.assert_array_equal(back.extra["t"], np.zeros(2))  # no clash with series t
    np.testing.assert_array_equal(back.t, [0.0, 1.0, 2.0])
    assert np.isnan(back.tension).all() and back.meta == {"scene": "x"}


class _Terminated(SettlingToy):
    """Sends itself SIGTERM at the 200th rhs call (a batch system ending the job)."""

    def rhs(self, t, y):
        import os
        import signal
        if self.n_evaluations == 200:
            os.kill(os.getpid(), signal.SIGTERM)
        return super().rhs(t, y)


def test_sigterm_writes_a_checkpoint_and_the_run_resumes(tmp_path):
    out = tmp_path / "run"
    model = _Terminated(height=4.0, n=24, repulsion=50.0, kappa=20.0, stiffness=1e3,
                        perturbation=0.05)
    with pytest.raises(KeyboardInterrupt):
        simulate(toy_scene(), model=model, out=out, integrator="ros34")
    assert (out / "checkpoint.npz").exists() and not (out / "summary.json").exists()
    part = Trajectory.from_arrays(np.load(out / "checkpoint.npz"))
    assert 0 < part.t[-1]
    with pytest.raises(ValueError, match="unfinished run"):
        simulate(toy_scene(), model=charged_toy(), out=out)
    s, traj = simulate(toy_scene(), model=charged_toy(), out=out, resume=True,
                       integrator="ros34")
    assert s["status"] == "equilibrium" and s["resumed"]
    np.testing.assert_array_equal(traj.t[:len(part)], part.t)


class _TerminatedInCompiledCode(SettlingToy):
    """SIGTERM landing inside a callback of compiled code: numba's dispatcher reports the
    handler's exception as a SystemError with the interrupt as its cause."""

    def rhs(self, t, y):
        from vesiclekit.dynamics.simulate import Terminated
        if self.n_evaluations == 200:
            try:
                raise Terminated("SIGTERM")
            except Terminated as exc:
                raise SystemError("CPUDispatcher returned a result with an exception set") \
                    from exc
        return super().rhs(t, y)


def test_an_interrupt_reported_by_compiled_code_is_still_the_interrupt(tmp_path):
    out = tmp_path / "run"
    model = _TerminatedInCompiledCode(height=4.0, n=24, repulsion=50.0, kappa=20.0,
                                      stiffness=1e3, perturbation=0.05)
    with pytest.raises(KeyboardInterrupt) as info:
        simulate(toy_scene(), model=model, out=out, integrator="ros34")
    assert info.value.signum == 15
    assert (out / "checkpoint.npz").exists() and not (out / "summary.json").exists()
    s, _ = simulate(toy_scene(), model=charged_toy(), out=out, resume=True,
                    integrator="ros34")
    assert s["status"] == "equilibrium" and s["resumed"]


class _SigtermInFinaliser(SettlingToy):
    """SIGTERM landing inside a finaliser: Python reports the handler's exception as
    ignored and goes on, so only the record of the signal can end the run."""

    def rhs(self, t, y):
        import gc
        import os
        import signal

        class Dropped:
            def __del__(self):
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(100):   # the handler runs here, its exception is ignored
                    pass
        if self.n_evaluations == 200:
            Dropped()
            gc.collect()
        return super().rhs(t, y)


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_sigterm_whose_exception_is_lost_still_ends_the_run(tmp_path):
    out = tmp_path / "run"
    model = _SigtermInFinaliser(height=4.0, n=24, repulsion=50.0, kappa=20.0,
                                stiffness=1e3, perturbation=0.05)
    with pytest.raises(KeyboardInterrupt) as info:
        simulate(toy_scene(), model=model, out=out, integrator="ros34")
    assert info.value.signum == 15 and model.n_evaluations < 260
    assert (out / "checkpoint.npz").exists() and not (out / "summary.json").exists()


def test_a_plain_system_error_is_still_a_bug(tmp_path):
    class Broken(SettlingToy):
        def rhs(self, t, y):
            if self.n_evaluations == 50:
                raise SystemError("a real fault")
            return super().rhs(t, y)
    with pytest.raises(SystemError, match="a real fault"):
        simulate(toy_scene(), model=Broken(height=4.0, n=24, repulsion=50.0, kappa=20.0),
                 out=tmp_path / "run", integrator="ros34")


# --- equilibrium is a force balance, not just slow motion --------------------------

def draining_toy(**kw):
    """The charged toy with a very long lubrication length: it settles from a gap of
    0.3 toward ln(50)/20 = 0.196 at ~1e-6 R0/t0, far below the speed threshold,
    while the repulsion holds only 12 % of its weight."""
    args = dict(height=1.3, n=8, repulsion=50.0, kappa=20.0, lubrication=1e5)
    args.update(kw)
    return SettlingToy(**args)


def test_slow_but_unbalanced_is_not_equilibrium():
    model = draining_toy()
    summary, traj = simulate(toy_scene(t_end=20.0), model=model)
    assert np.all(np.abs(traj.velocity) < 2e-6)  # the speed test alone would pass
    assert summary["status"] == "end_time" and summary["ok"] is True
    assert "no equilibrium" in summary["message"]
    assert "film is still draining" in summary["message"]
    # the recorded diagnostic is the toy's net force over the weight, -1 + A exp(-kappa g)
    np.testing.assert_allclose(traj.force_balance, -1 + 50 * np.exp(-20 * traj.gap),
                               rtol=1e-12)
    assert summary["force_balance"] == pytest.approx(-0.876, abs=2e-3)
    # it is the force test that refuses it: allow any imbalance below 1 and the same run
    # is called an equilibrium after equilibrium_time
    loose, _ = simulate(toy_scene(t_end=20.0, equilibrium_force=0.99), model=draining_toy())
    assert loose["status"] == "equilibrium" and loose["t_final"] < 10.0


def test_slow_start_below_the_equilibrium_gap_is_lifted_not_resting():
    summary, _ = simulate(toy_scene(t_end=5.0), model=draining_toy(height=1.1))
    assert summary["status"] == "end_time"
    assert "repulsion still lifts it" in summary["message"]
    assert summary["force_balance"] > 0.5


def test_nothing_holds_it_up_without_repulsion():
    """No repulsion (an uncharged vesicle, or no wall): the net force is the whole
    weight, and however slowly it moves it never rests."""
    summary, traj = simulate(toy_scene(t_end=5.0), model=draining_toy(repulsion=0.0))
    assert summary["status"] == "end_time"
    assert np.all(traj.force_balance == -1.0)
    assert "nothing but the fluid holds the weight up" in summary["message"]


def test_detector_force_test():
    det = EquilibriumDetector(1e-5, 1.0, equilibrium_force=1e-4)
    # slow but unbalanced: never
    assert not any(det.update(t, 0.0, 0.0, force_balance=-0.5) for t in np.arange(0, 5, 0.5))
    assert "-0.5 of the weight" in det.why_not()
    # a non-finite force is not a balance
    det = EquilibriumDetector(1e-5, 1.0)
    assert not any(det.update(t, 0.0, 0.0, force_balance=math.nan) for t in range(5))
    # balanced within the bound: reached after equilibrium_time, and nothing to explain
    det = EquilibriumDetector(1e-5, 1.0)
    hits = [det.update(t, 0.0, 0.0, force_balance=5e-5) for t in np.arange(0, 2, 0.5)]
    assert hits == [False, False, True, True][:len(hits)] and det.why_not() is None
    # a model without the diagnostic is judged by the speeds alone
    det = EquilibriumDetector(1e-5, 1.0)
    assert [det.update(t, 0.0, 0.0) for t in (0.0, 0.5, 1.0)] == [False, False, True]
    with pytest.raises(ValueError, match="equilibrium_force"):
        EquilibriumDetector(1e-5, 1.0, equilibrium_force=0.0)


def test_end_time_while_still_settling_says_so():
    summary, traj = simulate(toy_scene(t_end=1.5), model=charged_toy())
    assert summary["status"] == "end_time"
    assert f"still moves at {abs(traj.velocity[-1]):.3g} R0/t0" in summary["message"]


def test_averaged_test_averages_the_force_too():
    """A state that jitters in place: instantaneous speeds and force above the bounds
    (but within the jitter allowance), zero on average -- the averaged test accepts it;
    the same jitter about a net force of -0.5 of the weight is refused."""
    nodes = np.zeros((4, 2))
    for offset, expected in ((0.0, True), (-0.5, False)):
        det = EquilibriumDetector(1e-5, 1.0, equilibrium_force=1e-4)
        hits = []
        for k, t in enumerate(np.arange(0.0, 3.01, 0.125)):
            sign = 1.0 if k % 2 else -1.0
            hits.append(det.update(t, sign * 5e-5, 5e-5, centroid_height=2.0, nodes=nodes,
                                   force_balance=offset + sign * 5e-4))
        assert any(hits) is expected
        if expected:
            assert det.how == "averaged"


class _Buggy(SettlingToy):
    """A toy whose rhs has a bug from its ``bug_at``-th call on: it raises ``error``."""

    bug_at = 150
    error = TypeError

    def __init__(self, **kw):
        super().__init__(**{**dict(height=4.0, n=24, repulsion=50.0, kappa=20.0,
                                   stiffness=1e3, perturbation=0.05), **kw})
        self.calls = 0

    def rhs(self, t, y):
        self.calls += 1
        if self.calls >= self.bug_at:
            raise self.error("unsupported operand type(s) for +: 'float' and 'str' (a bug)")
        return super().rhs(t, y)


@pytest.mark.parametrize("error", [TypeError, IndexError, ValueError])
def test_a_bug_in_the_model_surfaces_and_the_good_states_are_kept(tmp_path, error):
    """A programming error is not a step failure: simulate raises it at once (no retry,
    no 'failed' summary), after the checkpoint has saved the good states."""
    out = tmp_path / "bug"
    model = _Buggy()
    model.error = error
    with pytest.raises(error, match="a bug"):
        simulate(toy_scene(), model=model, out=out)
    assert model.calls == model.bug_at          # raised once, never retried
    assert not (out / "summary.json").exists()  # no summary: the run has no result
    assert not (out / "run.lock").exists()
    kept = Trajectory.load(out / "checkpoint.npz")
    assert len(kept) > 1 and kept.t[-1] > 0 and np.all(np.isfinite(kept.gap))
    # once fixed, the run continues from the kept states
    s, traj = simulate(toy_scene(), model=charged_toy(), out=out, resume=True)
    assert s["resumed"] and s["status"] == "equilibrium"
    np.testing.assert_array_equal(traj.t[:len(kept)], kept.t)


def test_a_bug_surfaces_without_an_output_folder_too():
    with pytest.raises(TypeError, match="a bug"):
        simulate(toy_scene(), model=_Buggy())


class _Flaky(SettlingToy):
    """A toy whose trial states below ``fail_below`` are refused with a StepFailure (a
    physics failure of a trial step, as a solver that does not converge there)."""

    def __init__(self, fail_below, **kw):
        super().__init__(**kw)
        self.fail_below = fail_below
        self.failures = 0

    def rhs(self, t, y):
        if float(y.reshape(-1, 2)[:, 0].min()) < self.fail_below:
            self.failures += 1
            raise StepFailure("the solver did not converge on this trial state")
        return super().rhs(t, y)


def test_a_step_failure_is_retried_with_a_smaller_step():
    """The same story as NaN trial states: the StepFailure of an overshooting trial is
    retried, and the run reaches the right equilibrium."""
    model = _Flaky(0.15, height=3.0, n=8, repulsion=50, kappa=20, lubrication=None)
    summary, traj = simulate(toy_scene(dt=1.0, equilibrium_time=1.0), model=model,
                             integrator="rk32")
    assert summary["status"] == "equilibrium", summary
    assert model.failures > 0 and summary["nfail"] > 0
    assert summary["gap"] == pytest.approx(model.equilibrium_gap, abs=1e-5)


def test_retryable_is_the_physics_failures_only():
    from vesiclekit.errors import RETRYABLE, ResolutionLimit
    for exc in (StepFailure("x"), ContactError(), FloatingPointError(),
                np.linalg.LinAlgError()):
        assert isinstance(exc, RETRYABLE)
    for exc in (TypeError(), IndexError(), ValueError(), KeyError(), AttributeError(),
                RuntimeError(), MemoryError(), ResolutionLimit("x")):
        assert not isinstance(exc, RETRYABLE)
