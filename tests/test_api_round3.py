"""Files and the public API refuse what they cannot use, in one line that names it.

Checkpoints (every field the resume reads, every array), scene tables without the keys
that say what the physics is, the public entry points' argument types, the physics
functions' domains, scene-file errors that name the file and the dotted key, Ctrl-C at
any moment of the command line, and an infinite end time on a scene that has no rest.
"""
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from vesiclekit.dynamics.models import SettlingToy
from vesiclekit.dynamics.output import RECORD_FIELDS, CheckpointError
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.errors import ParameterError
from vesiclekit.scene import Numerics

ROOT = Path(__file__).resolve().parents[1]


def toy_scene(**numerics):
    base = dict(t_end=200.0, equilibrium_velocity=1e-5, equilibrium_time=2.0, save_every=1.0)
    base.update(numerics)
    return SimpleNamespace(name="toy", numerics=Numerics(**base), physical=None)


class CtrlC(SettlingToy):
    stop_at = 150

    def rhs(self, t, y):
        if self.n_evaluations == self.stop_at:
            raise KeyboardInterrupt
        return super().rhs(t, y)


TOY = dict(height=4.0, n=24, repulsion=50.0, kappa=20.0, stiffness=1e3, perturbation=0.05)


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """The arrays of a checkpoint written on Ctrl-C."""
    out = tmp_path_factory.mktemp("ck") / "run"
    with pytest.raises(KeyboardInterrupt):
        simulate(toy_scene(), model=CtrlC(**TOY), out=out)
    with np.load(out / "checkpoint.npz") as data:
        return {k: data[k] for k in data.files}


def _write(tmp_path, arrays):
    out = tmp_path / "run"
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / "checkpoint.npz", **arrays)
    return out, out / "checkpoint.npz"


def _with_record(arrays, change):
    arrays = dict(arrays)
    meta = json.loads(str(arrays["checkpoint_meta"]))
    change(meta)
    arrays["checkpoint_meta"] = np.array(json.dumps(meta))
    return arrays


WRONG = [None, "many", "x", [1], {"a": 1}, True, -3, 1.5, float("nan")]


def _record_cases():
    cases = []
    for key, (required, ok, _) in RECORD_FIELDS.items():
        cases += [(key, bad) for bad in WRONG if not ok(bad)]
        if required:
            cases.append((key, "<missing>"))
    return cases


@pytest.mark.parametrize("key, bad", _record_cases())
def test_every_field_of_a_checkpoint_record_is_checked(tmp_path, interrupted, key, bad):
    def change(meta):
        if bad == "<missing>":
            meta.pop(key)
        else:
            meta[key] = bad
    out, ck = _write(tmp_path, _with_record(interrupted, change))
    model = SettlingToy(**TOY)
    with pytest.raises(CheckpointError) as err:
        simulate(toy_scene(), model=model, out=out, resume=True)
    msg = str(err.value)
    assert isinstance(err.value, ParameterError)
    assert str(ck) in msg and key in msg and "--force" in msg and "\n" not in msg, msg
    assert model.n_evaluations == 0


def _arrays_cases(arrays):
    y = arrays["state_y"]
    return {
        "state_y short": ("state_y", {"state_y": y[:-2]}),
        "state_y long": ("state_y", {"state_y": np.concatenate([y, y[:2]])}),
        "state_y 2-D": ("state_y", {"state_y": y.reshape(2, -1)}),
        "state_y text": ("state_y", {"state_y": np.array(["a"] * y.size)}),
        "state_y nan": ("state_y", {"state_y": np.where(np.arange(y.size) == 3, np.nan, y)}),
        "state_y empty": ("state_y", {"state_y": np.zeros(0)}),
        "state_t pair": ("state_t", {"state_t": np.array([1.0, 2.0])}),
        "state_t inf": ("state_t", {"state_t": np.array(np.inf)}),
        "state_dt text": ("state_dt", {"state_dt": np.array("fast")}),
        "state_y off its mesh": ("faces", {"faces": np.array([[0, 1, 2], [0, 2, 3],
                                                              [0, 3, 1], [1, 3, 2]])}),
        "record not json": ("checkpoint_meta", {"checkpoint_meta": np.array("{steps: 3")}),
        "record a list": ("checkpoint_meta", {"checkpoint_meta": np.array("[1, 2]")}),
        "record numbers": ("checkpoint_meta", {"checkpoint_meta": np.arange(3.0)}),
    }


@pytest.mark.parametrize("case", list(_arrays_cases({"state_y": np.zeros(48)})))
def test_every_array_of_a_checkpoint_is_checked(tmp_path, interrupted, case):
    part, change = _arrays_cases(interrupted)[case]
    out, ck = _write(tmp_path, {**interrupted, **change})
    model = SettlingToy(**TOY)
    with pytest.raises(CheckpointError) as err:
        simulate(toy_scene(), model=model, out=out, resume=True)
    msg = str(err.value)
    assert str(ck) in msg and part in msg and "--force" in msg and "\n" not in msg, msg
    assert model.n_evaluations == 0


def test_a_checkpoint_that_is_not_damaged_still_resumes(tmp_path, interrupted):
    out, _ = _write(tmp_path, interrupted)
    s, _ = simulate(toy_scene(), model=SettlingToy(**TOY), out=out, resume=True)
    assert s["status"] == "equilibrium" and s["resumed"]
    # equilibrium_since null (no quiet stretch yet) is a valid record
    out2, _ = _write(tmp_path / "b", _with_record(
        interrupted, lambda m: m.update(equilibrium_since=None)))
    s, _ = simulate(toy_scene(), model=SettlingToy(**TOY), out=out2, resume=True)
    assert s["status"] == "equilibrium"


def test_cli_resume_of_a_bad_record_is_one_line_exit_2(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('[vesicle]\ng0 = 1.0\n[start]\nheight = 3.0\n[numerics]\nt_end = 0.05\n'
                     'resolution = 9\n')
    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    cmd = [sys.executable, "-m", "vesiclekit", "run", str(scene), "--out", str(out), "--quiet"]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
    (out / "summary.json").unlink()           # an unfinished run, as after a kill
    ck = out / "checkpoint.npz"
    with np.load(ck) as data:
        arrays = {k: data[k] for k in data.files}
    np.savez(ck, **_with_record(arrays, lambda m: m.update(next_save=None)))
    p = subprocess.run(cmd + ["--resume"], capture_output=True, text=True, env=env,
                       timeout=300)
    assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and str(ck) in lines[0] and "next_save" in lines[0] \
        and "--force" in lines[0], p.stderr


# --- force tables name the keys they cannot do without ---------------------------------

from vesiclekit.scene import Scene  # noqa: E402

PHYS = {"vesicle": {"radius_um": 10.0}, "start": {"height": 7.0}}
DIMLESS = {"vesicle": {"g0": 20.0}, "start": {"height": 7.0}}


@pytest.mark.parametrize("base, table, missing", [
    (PHYS, {"electrostatics": {}}, "electrostatics.debye_nm"),
    (PHYS, {"electrostatics": {"sigma_glass_mC": 0.2}}, "electrostatics.debye_nm"),
    (PHYS, {"electrostatics": {"sigma_glass_mC": 0.5, "mode": "vertical"}},
     "electrostatics.debye_nm"),
    (PHYS, {"electrostatics": {"model": "lsa"}}, "electrostatics.debye_nm"),
    (DIMLESS, {"electrostatics": {}}, "electrostatics.kappa_ie"),
    (DIMLESS, {"electrostatics": {"kappa_ie": 40.0}}, "electrostatics.psi_ie"),
    (PHYS, {"tension": {"model": "constant"}}, "tension.Sigma"),
    (DIMLESS, {"tension": {"model": "constant", "c": 0.1}}, "tension.Sigma"),
    (PHYS, {"van_der_waals": {}}, "van_der_waals.hamaker_J"),
    (DIMLESS, {"van_der_waals": {}}, "van_der_waals.hamaker"),
])
def test_a_present_force_table_names_its_required_keys(base, table, missing):
    with pytest.raises(ParameterError, match=missing.replace(".", r"\.") + " is missing"):
        Scene.from_dict({**base, **table})


@pytest.mark.parametrize("model", ["evans-rawicz", "incompressible", None])
def test_a_tension_the_law_computes_over_is_refused(model):
    table = {"Sigma": 3.0} | ({} if model is None else {"model": model})
    with pytest.raises(ParameterError, match="tension.Sigma = 3 is given but model"):
        Scene.from_dict({**DIMLESS, "tension": table})


def test_the_stated_defaults_are_the_papers():
    s = Scene.from_dict({**PHYS, "electrostatics": {"salt_mM": 3.0}})
    assert s.physical.sigma_glass == pytest.approx(0.2e-3)
    assert s.electrostatics.mode == "normal" and s.electrostatics.model == "linear"
    assert s.physical.debye_length == pytest.approx(5.55e-9, rel=2e-3)
    t = Scene.from_dict({**PHYS, "tension": {"model": "incompressible"}}).tension
    assert t.name == "incompressible" and t.c == 0.1
    assert t.K_ext == pytest.approx(Scene.preset("paper-charged").tension.K_ext)
    assert Scene.from_dict({**DIMLESS, "tension": {"model": "constant", "Sigma": 0.0}}
                           ).tension.Sigma == 0.0


# --- the public physics laws refuse what is outside their domain ----------------------

from vesiclekit.physics import double_layer as dl  # noqa: E402
from vesiclekit.physics.electrostatics import derjaguin_kernel, derjaguin_pressure  # noqa: E402
from vesiclekit.physics.forces import van_der_waals as vdw  # noqa: E402
from vesiclekit.physics.tension import (evans_rawicz_strain, evans_rawicz_tension,  # noqa: E402
                                        membrane_tension)

GAP_LAWS = {
    "derjaguin_pressure": lambda h: derjaguin_pressure(h, 1e3, 40.0),
    "lsa_pressure": lambda h: dl.lsa_pressure(h, 1e3, 40.0),
    "lsa_energy_per_area": lambda h: dl.lsa_energy_per_area(h, 1e3, 40.0),
    "lsa_pressure_si": lambda h: dl.lsa_pressure_si(h, 0.05, 0.1, 5e-9),
    "linear_weak_overlap_pressure": lambda h: dl.linear_weak_overlap_pressure(h, 0.05, 0.1,
                                                                             5e-9),
    "hamaker_pressure": lambda h: vdw.hamaker_pressure(h, 0.06),
    "hamaker_energy_per_area": lambda h: vdw.hamaker_energy_per_area(h, 0.06),
}


@pytest.mark.parametrize("law", list(GAP_LAWS))
@pytest.mark.parametrize("gap", [float("nan"), -1.0, -1e-12, float("inf"), "0.1", True,
                                 [0.1, float("nan")], np.array([0.2, -0.3, 0.1])])
def test_a_pressure_law_refuses_a_gap_that_is_no_height(law, gap):
    with pytest.raises(ParameterError, match="gap"):
        GAP_LAWS[law](gap)


def test_the_pressure_laws_still_give_the_papers_values():
    h = np.array([0.0, 0.01, 0.1])
    np.testing.assert_allclose(derjaguin_pressure(h, 2.0, 40.0), 2.0 / np.cosh(20.0 * h),
                               rtol=1e-14)
    assert derjaguin_pressure(0.0, 2.0, 40.0) == 2.0          # contact: h = 0 is allowed
    with pytest.raises(ParameterError, match="kappa_ie"):
        derjaguin_pressure(0.1, 2.0, 0.0)
    with pytest.raises(ParameterError, match="psi_ie"):
        derjaguin_pressure(0.1, -2.0, 40.0)
    # the solvers' kernel is the same law, and stays finite on a trial stage below the wall
    np.testing.assert_array_equal(derjaguin_kernel(h, 2.0, 40.0), derjaguin_pressure(h, 2.0, 40.0))
    assert np.isfinite(derjaguin_kernel(-0.01, 2.0, 40.0))
    with pytest.raises(ParameterError, match="gap"):
        vdw.hamaker_pressure(0.0, 0.06)                        # diverges at contact


@pytest.mark.parametrize("law", [evans_rawicz_tension, membrane_tension])
@pytest.mark.parametrize("strain", [-2.0, -1.0, -1.5, [0.01, -3.0], float("nan"), "0.01"])
def test_a_strain_at_or_below_minus_one_is_no_area(law, strain):
    with pytest.raises(ParameterError, match="strain") as err:
        law(strain)
    if not isinstance(strain, str) and np.all(np.isfinite(strain)):
        assert "> -1" in str(err.value)


def test_the_membrane_law_keeps_its_domain():
    assert evans_rawicz_tension(-0.5) < 0 and membrane_tension(0.01) > 0
    assert evans_rawicz_strain(evans_rawicz_tension(0.02)) == pytest.approx(0.02, rel=1e-10)
    for bad in ("x", -1.0, float("nan")):
        with pytest.raises(ParameterError, match="area"):
            evans_rawicz_tension(0.01, area=bad)
    with pytest.raises(ParameterError, match="Sigma"):
        evans_rawicz_strain("x")


# --- the public entry points: a preset name is a scene, a wrong type is named ----------

import vesiclekit as vk  # noqa: E402


def test_simulate_takes_a_preset_name_or_a_path(tmp_path):
    summary, traj = vk.simulate("stiff-drop", t_end=0.05, resolution=17)
    assert summary["scene"] == "stiff-drop" and summary["status"] == "end_time"
    path = tmp_path / "drop.toml"
    path.write_text('[vesicle]\ng0 = 0.05\n[start]\nheight = 6.0\n')
    assert vk.run_scene(str(path), t_end=0.05, resolution=17, progress=False)["scene"] == "drop"
    assert vk.run_scene(path, t_end=0.05, resolution=17, progress=False)["ok"]


@pytest.mark.parametrize("kw, name", [
    (dict(out=123), "out"), (dict(out=["a"]), "out"), (dict(solver=3), "solver"),
    (dict(solver="fem"), "solver"), (dict(resolution="9"), "resolution"),
    (dict(resolution=2.5), "resolution"), (dict(resume="yes"), "resume"),
    (dict(force=1), "force"), (dict(progress="no"), "progress"),
    (dict(t_end="10"), "t_end"), (dict(trackers=5), "trackers"),
    (dict(trackers=[object()]), "trackers"),
])
def test_run_scene_names_a_wrong_argument(tmp_path, kw, name):
    with pytest.raises(ParameterError, match=name):
        vk.run_scene("stiff-drop", **kw)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("scene", [42, None, ["stiff-drop"], {"vesicle": {}}, "no-such-preset"])
def test_simulate_names_a_scene_it_cannot_use(scene):
    with pytest.raises(ParameterError, match="scene|preset"):
        vk.simulate(scene)
    with pytest.raises(ParameterError, match="integrator"):
        vk.simulate("stiff-drop", integrator=5)
    with pytest.raises(ParameterError, match="checkpoint_every"):
        vk.simulate("stiff-drop", checkpoint_every=0)


# --- scene-file values refused after loading name the file and the dotted key ----------

@pytest.mark.parametrize("text, key, solver", [
    ("[numerics]\nresolution = 3\n", "numerics.resolution", "axi"),
    ("[numerics]\nresolution = 1001\n", "numerics.resolution", "axi"),
    ("[numerics]\nresolution = 9\n", "numerics.resolution", "3d"),
    ('[solver.axi]\ngrading = "x"\n', "solver.axi.grading", "axi"),
    ("[solver.axi]\nq_panel = -1\n", "solver.axi.q_panel", "axi"),
])
def test_a_value_the_solver_refuses_names_the_file_and_key(tmp_path, text, key, solver):
    path = tmp_path / "bad.toml"
    path.write_text("[vesicle]\ng0 = 1.0\n[start]\nheight = 3.0\n" + text)
    with pytest.raises(ParameterError) as err:
        vk.simulate(str(path), solver, t_end=0.01)
    msg = str(err.value)
    assert f"scene file '{path}'" in msg and key in msg and "\n" not in msg, msg
    # the same value given in code (no file) is named by its key alone
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        vk.simulate(vk.Scene.from_toml(path).replace(source=None), solver, t_end=0.01)


def test_cli_names_the_file_and_table_of_a_refused_resolution(tmp_path):
    path = tmp_path / "r3.toml"
    path.write_text("[vesicle]\ng0 = 1.0\n[start]\nheight = 3.0\n[numerics]\nresolution = 3\n")
    p = subprocess.run([sys.executable, "-m", "vesiclekit", "run", str(path), "--quiet"],
                       capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.returncode == 2 and p.stderr.count("\n") == 1, p.stderr
    assert str(path) in p.stderr and "numerics.resolution = 3" in p.stderr


# --- Ctrl-C anywhere in the command line: one line, status 130 --------------------------

def _startup_s(env) -> float:
    """How long the interpreter takes to start and stop here (Python's own site
    initialisation runs before any vesiclekit code, which cannot answer an interrupt
    there)."""
    times = []
    for _ in range(2):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "pass"], env=env, check=True)
        times.append(time.perf_counter() - t)
    return max(times)


def test_ctrl_c_at_any_moment_prints_one_line_and_exits_130(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    t0 = _startup_s(env)
    seen = []
    for delay in (0.05, 0.15, 0.3, 0.5, 0.8, 1.1, 1.5):
        out = tmp_path / f"run-{delay}"
        p = subprocess.Popen([sys.executable, "-m", "vesiclekit", "run", "paper-charged",
                              "--t-end", "0.3", "--resolution", "17", "--quiet",
                              "--out", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             env=env)
        time.sleep(t0 + delay)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=300)
        if p.returncode == 0:          # finished before the interrupt: nothing to test
            continue
        lines = err.strip().splitlines()
        # 130, or the end by the signal itself (-2 here, which a shell reports as 130 too)
        assert p.returncode in (130, -signal.SIGINT) and len(lines) == 1, \
            (delay, p.returncode, err)
        assert "interrupted" in lines[0] and "Traceback" not in err
        seen.append(delay)
    assert len(seen) >= 4, seen


# --- an infinite end time on a scene that never comes to rest ---------------------------

from vesiclekit.dynamics.trackers import MolecularFilmLimit, no_rest, open_end  # noqa: E402

UNCHARGED = {"vesicle": {"radius_um": 1.0}, "start": {"height": 1.5}}


def test_t_end_inf_on_a_draining_film_stops_at_the_molecular_film():
    scene = Scene.from_dict(UNCHARGED).replace(numerics={"max_steps": 5000})
    assert no_rest(scene)[0] == "drains"
    with pytest.warns(UserWarning, match="1 nm thin"):
        s, traj = simulate(scene, model=SettlingToy(height=1.5, n=8), t_end=math.inf)
    assert s["status"] == "molecular_film" and "t_end = inf" in s["message"]
    assert s["steps"] < 5000 and traj.last("gap") >= 1e-3 * (1 - 1e-12)  # 1 nm at 1 um
    # a finite end time is left alone, and a limit the caller set is not doubled
    assert open_end(scene, 10.0) == []
    assert open_end(scene, math.inf, [MolecularFilmLimit(2.0, 1e-6)]) == []
    # an uncharged glass is no repulsion either
    glass0 = Scene.from_dict({**UNCHARGED, "electrostatics": {"debye_nm": 50.0,
                                                              "sigma_glass_mC": 0.0}})
    assert no_rest(glass0)[0] == "drains"


@pytest.mark.parametrize("data, words", [
    ({"vesicle": {"g0": 1.0}, "start": {"height": 3.0}}, "physical units"),
    ({**UNCHARGED, "wall": {"present": False}}, "without a wall"),
    ({"vesicle": {"g0": 1.0}, "wall": {"present": False}, "start": {"height": 3.0}},
     "without a wall"),
    ({**UNCHARGED, "electrostatics": {"debye_nm": 50.0, "mode": "vertical"}}, "stationary"),
])
def test_t_end_inf_is_refused_where_nothing_would_end_the_run(data, words):
    scene = Scene.from_dict(data)
    with pytest.raises(ParameterError, match=f"t_end = inf.*{words}"):
        simulate(scene, model=SettlingToy(height=scene.start_height, n=8), t_end=math.inf)


@pytest.mark.parametrize("data", [
    {**UNCHARGED, "electrostatics": {"debye_nm": 50.0}},
    {**UNCHARGED, "electrostatics": {"debye_nm": 50.0, "model": "lsa"}},
    {**UNCHARGED, "van_der_waals": {"hamaker_J": 1e-20}},
])
def test_t_end_inf_runs_on_where_the_scene_can_end(data):
    assert no_rest(Scene.from_dict(data)) is None


def test_a_charged_scene_with_t_end_inf_still_comes_to_rest():
    scene = Scene.from_dict({**UNCHARGED, "electrostatics": {"debye_nm": 50.0}})
    s, _ = simulate(scene.replace(numerics={"equilibrium_time": 2.0}),
                    model=SettlingToy(height=4.0, n=24, repulsion=50.0, kappa=20.0,
                                      stiffness=1e3, perturbation=0.05), t_end=math.inf)
    assert s["status"] == "equilibrium" and s["t_end"] == "inf"


def test_cli_t_end_inf_on_a_dimensionless_uncharged_scene_is_one_line(tmp_path):
    path = tmp_path / "u.toml"
    path.write_text("[vesicle]\ng0 = 1.0\n[start]\nheight = 3.0\n")
    p = subprocess.run([sys.executable, "-m", "vesiclekit", "run", str(path), "--t-end", "inf",
                        "--quiet"], capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "t_end = inf" in p.stderr


# --- every public entry point names a wrong type ----------------------------------------

ENTRY_POINTS = {
    "Meridian('x')": lambda: vk.Meridian("x"),
    "Meridian([[1, 'a']])": lambda: vk.Meridian([[1.0, "a"], [0.0, 1.0]]),
    "TriMesh('x', 'y')": lambda: vk.TriMesh("x", "y"),
    "icosphere('2')": lambda: vk.icosphere("2"),
    "surface_geometry(5)": lambda: vk.surface_geometry(5),
    "bending_traction('m')": lambda: vk.bending_traction("m"),
    "PhysicalParameters(radius='1')": lambda: vk.PhysicalParameters(radius="1"),
    "Numerics(t_end='10')": lambda: vk.Numerics(t_end="10"),
    "Electrostatics('1', 2)": lambda: vk.Electrostatics("1", 2.0),
    "EvansRawicz(c='0.1')": lambda: vk.EvansRawicz(c="0.1"),
    "ConstantTension('1')": lambda: vk.ConstantTension("1"),
    "IncompressibleMembrane(K_ext=None)": lambda: vk.IncompressibleMembrane(K_ext=None),
    "debye_length('3')": lambda: vk.debye_length("3"),
    "derjaguin_pressure(0.1, '1', 2)": lambda: vk.derjaguin_pressure(0.1, "1", 2.0),
    "evans_rawicz_tension('0.01')": lambda: vk.evans_rawicz_tension("0.01"),
    "evans_rawicz_strain([1, 'a'])": lambda: vk.evans_rawicz_strain([1.0, "a"]),
    "validate('brenner', height='2')": lambda: vk.validate("brenner", height="2"),
    "membrane_traction('x', terms, 12.5)": lambda: vk.membrane_traction(
        "x", vk.Scene.preset("stiff-drop").terms(), 12.5),
    "membrane_traction(geom, 'x', 12.5)": lambda: vk.membrane_traction(
        vk.Meridian(np.c_[np.sin(np.linspace(0, np.pi, 17)), 2 - np.cos(np.linspace(0, np.pi, 17))]),
        "x", 12.5),
    "membrane_traction(geom, terms, -1)": lambda: vk.membrane_traction(
        vk.Meridian(np.c_[np.sin(np.linspace(0, np.pi, 17)), 2 - np.cos(np.linspace(0, np.pi, 17))]),
        vk.Scene.preset("stiff-drop").terms(), -1.0),
    "Scene.load(3)": lambda: vk.Scene.load(3),
    "Scene.preset(None)": lambda: vk.Scene.preset(None),
    "simulate(3)": lambda: vk.simulate(3),
    "run_scene('stiff-drop', out=123)": lambda: vk.run_scene("stiff-drop", out=123),
}


@pytest.mark.parametrize("call", list(ENTRY_POINTS))
def test_a_public_entry_point_names_a_wrong_type(call):
    with pytest.raises(ParameterError) as err:
        ENTRY_POINTS[call]()
    assert "\n" not in str(err.value)


def test_vesiclekit_validate_is_the_function_also_after_its_module_was_imported():
    # the module of the cases (which the CLI imports) does not shadow the exported function
    import importlib
    importlib.import_module("vesiclekit.validation")
    r = vk.validate("brenner", "axi", height=2.0)
    assert r["case"] == "brenner" and r["rel_error"] < 1e-6
    with pytest.raises(ParameterError, match="height"):
        vk.validate("brenner", height="2")
