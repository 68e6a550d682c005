"""The registries are complete: a solver and a force defined here, in the test file alone,
run through ``run``, ``validate``, ``sweep`` and ``report --quick --section``.

The toy solver is a thin subclass of the axisymmetric model with its own registry entry
(name, label, resolution bounds, reference integrator, validation cases); the toy force
is an exponential wall repulsion that declares the layer it acts in (``film_layer``) and
its pressure law (``film_pressure``), so that the meshes resolve it without naming it.
"""
import dataclasses
import json
import math
from dataclasses import dataclass

import numpy as np
import pytest

from vesiclekit import solvers
from vesiclekit.axi import validation as axi_validation
from vesiclekit.axi.model import AxiModel, minimum_resolution
from vesiclekit.cli import main
from vesiclekit.errors import ParameterError
from vesiclekit.physics.forces import FORCES, ForceBase
from vesiclekit.physics.forces.base import ranged, value
from vesiclekit.scene import Scene

RANGES = {"toy_repulsion.strength": dict(ge=0.0, le=1e6),
          "toy_repulsion.decay": dict(gt=0.0, le=1.0, unit="R0")}


@dataclass(frozen=True)
class ToyRepulsion(ForceBase):
    r"""A wall repulsion :math:`p(h) = a\,e^{-h/\ell}` applied as :math:`p\,n_z\,\mathbf n`."""
    strength: float
    decay: float

    name = "toy_repulsion"
    part = "toy_repulsion"
    label = "toy repulsion"
    table = True
    conservative = False
    needs_wall = True
    ranges = RANGES

    @property
    def film_layer(self) -> float:
        return 6.0 * self.decay             # e^-6 of the contact pressure

    def pressure(self, h):
        return self.strength * np.exp(-np.asarray(h, dtype=float) / self.decay)

    def film_pressure(self):
        return self.pressure, lambda cutoff: self.decay * math.log(1.0 / cutoff)

    def traction(self, geom, area0):
        return self.pressure(geom.height) * geom.normal_z, None

    def stiffness(self, geom, k):
        return self.strength / self.decay

    @classmethod
    def keys(cls, physical: bool) -> tuple:
        return ("strength", "decay")

    @classmethod
    def from_table(cls, table, context):
        check = ranged(RANGES)
        return cls(value(table, "toy_repulsion.strength", 50.0, check),
                   value(table, "toy_repulsion.decay", 0.02, check))

    @classmethod
    def to_table(cls, force) -> dict:
        return {"strength": force.strength, "decay": force.decay}


class ToyAxi(AxiModel):
    """The axisymmetric model under another name, at its entry's default resolution (the
    run loop hands a model None for "your default")."""
    label = "toy"

    def __init__(self, scene, resolution=None):
        super().__init__(scene, solvers.get("toy").default_resolution
                         if resolution is None else resolution)


class ToyValidation:
    """The toy solver's validation cases: the rigid sphere only."""
    CASES = ("brenner",)
    DEFAULT_RESOLUTION = 17

    @staticmethod
    def compute(case, height, viscosity_ratio, resolution):
        return axi_validation.compute(case, height, viscosity_ratio, resolution or 17)


TOY = solvers.Solver(name="toy", label="toy axisymmetric", model=ToyAxi,
                     validation=ToyValidation, cases=("brenner",), default_resolution=17,
                     resolution_range=(13, 33), resolution_what="meridian nodes",
                     reference_integrator="ros34", resolution_tag="T",
                     study_resolutions=(13,))

#: a dimensionless scene with the toy force, close enough to the wall that it acts
SCENE = {"name": "toy", "vesicle": {"g0": 2.0, "kappa_kT": 40.0},
         "fluid": {"viscosity_ratio": 1.0}, "wall": {"present": True},
         "tension": {"model": "evans-rawicz", "c": 0.1, "K_ext": 1.2e8},
         "toy_repulsion": {"strength": 50.0, "decay": 0.02},
         "start": {"height": 1.3}, "numerics": {"t_end": 0.2}}


def _toml(d: dict) -> str:
    """A scene dict of scalar tables as TOML."""
    lit = lambda v: json.dumps(v) if not isinstance(v, bool) else str(v).lower()  # noqa: E731
    lines = [f"{k} = {lit(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {lit(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


@pytest.fixture
def toy(monkeypatch):
    """The toy solver and the toy force registered for one test."""
    monkeypatch.setitem(FORCES, "toy_repulsion", ToyRepulsion)
    monkeypatch.setitem(solvers.SOLVERS, "toy", TOY)
    return Scene.from_dict(SCENE)


def test_the_toy_force_is_read_written_and_resolved_without_being_named(toy):
    force = toy.terms().force("toy_repulsion")
    assert isinstance(force, ToyRepulsion) and force.decay == 0.02
    assert Scene.from_dict(toy.to_dict()) == toy                  # its table round-trips
    with pytest.raises(ParameterError, match="toy_repulsion.decay"):
        Scene.from_dict({**SCENE, "toy_repulsion": {"decay": -1.0}})
    # the layer it declares sizes the axisymmetric clustering and resolution floor ...
    assert toy.terms().film_layer == pytest.approx(0.12)
    w = math.sqrt(2 * 0.12)
    assert minimum_resolution(toy) == max(17, 1 + math.ceil(6 * math.pi / (7 * w)))
    thin = Scene.from_dict({**SCENE, "toy_repulsion": {"decay": 1e-4}})
    assert minimum_resolution(thin) > minimum_resolution(toy)     # a thinner layer: more
    model = ToyAxi(toy, 17)
    clusters, widths = model.cluster_parameters(model.geometry(model.initial_state()))
    assert len(clusters) == 2                                     # the layer's zone, the film's
    # ... and the 3D graded mesh: a film of the layer's width, default refinement
    from vesiclekit.tri.graded import Refinement
    siz = Refinement(film_gap=0.05).sizing(toy.terms(), 0.15)
    assert siz.film_width == pytest.approx(math.sqrt(2 * (0.05 + 0.12)))


def test_the_3d_film_correction_averages_any_declared_film_pressure(toy):
    from vesiclekit.physics.tractions import membrane_traction
    from vesiclekit.tri.geometry import surface_geometry
    from vesiclekit.tri.mesh import icosphere
    from vesiclekit.tri.traction_corrections import corrected_traction
    terms = toy.terms()
    mesh = icosphere(3)
    g = surface_geometry(mesh.with_vertices(mesh.vertices + [0, 0, 1.03]), "jet-cotan")
    tr = membrane_traction(g, terms, 4 * math.pi, parts=True)
    out = corrected_traction(tr, g, terms, ("film",))
    vertex, averaged = tr.parts["toy_repulsion"], out.parts["toy_repulsion"]
    assert not np.array_equal(vertex, averaged)                   # it was averaged
    # the net push is the surface integral of p n_z^2 (the vertex rule misses the curvature
    # of the thin layer): the averaged push is the closer one to a finer mesh's
    fine = icosphere(5)
    gf = surface_geometry(fine.with_vertices(fine.vertices + [0, 0, 1.03]), "jet-cotan")
    exact = float(np.sum(gf.weights * ToyRepulsion(50.0, 0.02).pressure(gf.height)
                         * gf.normal_z ** 2))
    push = lambda q: float(np.sum(g.weights * q * g.normal_z))   # noqa: E731
    assert abs(push(averaged) / exact - 1) < abs(push(vertex) / exact - 1)
    assert abs(push(averaged) / exact - 1) < 0.02


def test_run_and_validate_the_toy_solver(toy, tmp_path, capsys):
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.validation import validate
    summary, traj = simulate(toy, "toy", progress=False)
    assert summary["ok"] and summary["status"] == "end_time"
    assert summary["resolution"] == 17                            # the entry's default
    assert np.all(np.diff(traj["gap"]) < 0)                       # settling toward the wall
    # the entry's bounds, once: below its minimum the model refuses
    with pytest.raises(ParameterError, match="13"):
        simulate(toy, "toy", resolution=9, progress=False)
    r = validate("brenner", "toy", height=1.5, resolution=17)
    assert r["rel_error"] < 1e-3 and r["solver"] == "toy"
    with pytest.raises(ParameterError, match="brenner"):
        validate("hr", "toy")                                     # not one of its cases
    # the command line knows it as it knows the built-in solvers
    (tmp_path / "toy.toml").write_text(_toml(SCENE))
    assert main(["run", str(tmp_path / "toy.toml"), "--solver", "toy", "--quiet", "--json",
                 "--out", str(tmp_path / "run")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["solver"] == "toy" and out["status"] == "end_time"


def test_sweep_and_report_section_on_the_toy_solver(toy, tmp_path, monkeypatch):
    from vesiclekit.sweep import run_sweep
    (tmp_path / "toy.toml").write_text(_toml(SCENE))
    rows = run_sweep({"name": "toy", "base": str(tmp_path / "toy.toml"), "solver": "toy",
                      "t_end": 0.1,
                      "wall_time_s": 120.0, "grids": [{"start_height": [1.3, 1.5]}]},
                     out=tmp_path / "sweep", workers=1)
    assert [r["status"] for r in rows] == ["end_time", "end_time"]
    assert rows[0]["gap"] < rows[1]["gap"]
    # the report's Stokes section measures every registered solver: here the toy alone
    saved = dict(solvers.SOLVERS)         # restored in its order: messages list it
    try:
        for name in ("axi", "3d"):
            del solvers.SOLVERS[name]
        assert main(["report", "--quick", "--section", "stokes", "--quiet",
                     "--out", str(tmp_path / "report")]) == 0
    finally:
        solvers.SOLVERS.clear()
        solvers.SOLVERS.update(saved)
    from vesiclekit.report import writer
    got = writer.read_csv(tmp_path / "report" / "stokes.csv")
    assert {r["method"] for r in got} == {"toy axisymmetric"}
    assert {r["label"] for r in got} == {"T13", "T17"}
    assert {r["quantity"] for r in got} == {f"brenner h={h:g}" for h in (1.1, 1.5, 2, 5)}
    # the rigid sphere converges with the meridian
    err = {r["setting"]: r["error"] for r in got if r["quantity"] == "brenner h=1.5"}
    assert err[17] < err[13] < 1e-2
