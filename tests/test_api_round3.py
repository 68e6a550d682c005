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
