"""Fuzzing the scene loader: any document gives a valid scene or one named ParameterError.

Documents are built from valid scenes (physical and dimensionless presets) by a
few mutations: a key set to a wrong type, NaN, inf, a huge or negative number,
a key removed, an unknown key added, a table replaced by a scalar or a scalar by
a table.  ``Scene.from_dict`` and ``Scene.from_toml`` must either return a
scene whose every group is finite and in range (and that survives its own
``to_dict``), or raise a single :class:`ParameterError` that names the
parameter it is about -- never another exception.
"""
import copy
import json
import math

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

from vesiclekit.errors import ParameterError  # noqa: E402
from vesiclekit.scene import RANGES, TABLES, Scene, preset_names  # noqa: E402
from vesiclekit.units import USER_RANGES  # noqa: E402

BASES = {name: Scene.preset(name) for name in
         ("paper-charged", "stiff-drop", "extreme-heavy-1e4", "tilted-prolate")}


def _toml_layout(name):
    # the preset files themselves (physical keys), and the dimensionless to_dict form
    import tomllib
    from importlib import resources
    text = resources.files("vesiclekit.presets").joinpath(f"{name}.toml").read_text("utf-8")
    return tomllib.loads(text)


DOCS = [_toml_layout(n) for n in BASES] + [s.to_dict() for s in BASES.values()]
for doc in DOCS:
    doc.pop("physical", None)

#: every name a message may use to point at what is wrong
NAMES = {"scene", "name", "description"} | set(TABLES) | {k for keys in TABLES.values()
                                                            for k in keys}

ASCII = st.text(alphabet=st.characters(min_codepoint=32, max_codepoint=126), max_size=6)
NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-10**30, max_value=10**30),
    st.sampled_from([0, -1, -1e-3, 1e-300, 1e300, 10**400, float("nan"), float("inf"),
                     -float("inf"), 0.5, 1.0, 3.0, 9, 49, 1e3, 1e8]),
)
JUNK = st.one_of(
    NUMBERS, st.booleans(), ASCII,
    st.sampled_from(["false", "true", "10", "inf", "nan", "", "constant", "prolate", "normal",
                     "rk21", "auto"]),
    st.lists(NUMBERS, max_size=3),
    st.dictionaries(ASCII, NUMBERS, max_size=2),
)

#: values that are valid on their own, so that many documents stay near valid
PLAUSIBLE = {
    "radius_um": [1.0, 10.0, 50.0], "g0": [0.05, 20.0, 1e4], "kappa_kT": [10.0, 40],
    "reduced_volume": [1.0, 0.9, 0.7], "shape": ["prolate", "oblate", "sphere"],
    "tilt_deg": [0.0, 30.0], "delta_rho": [35.0], "viscosity": [1e-3],
    "viscosity_ratio": [1.0, 0.1, 10], "present": [True, False],
    "debye_nm": [5.5, 214.0], "salt_mM": [3.0], "sigma_glass_mC": [0.2, 0],
    "kappa_ie": [46.7], "psi_ie": [1e4, 0.0], "mode": ["normal", "vertical"],
    "model": ["evans-rawicz", "constant"], "c": [0.1], "K_A": [0.2], "K_ext": [1.2e8],
    "Sigma": [0.0, 5.0, -1.0], "height": [3.0, 7.0, 1.001],
    "resolution": [9, 49, 3], "t_end": [float("inf"), 10.0], "integrator": ["auto", "rk21"],
    "rtol": [1e-5], "atol": [1e-8], "dt": [0.01], "equilibrium_velocity": [1e-5],
    "equilibrium_time": [5.0], "save_every": [0.5], "max_steps": [1000],
    "equilibrium_force": [1e-4, 0.5],
    "hamaker_J": [1e-20, 0.0], "hamaker": [0.06, 0.0],
}


@st.composite
def mutation(draw, doc):
    """One change to ``doc``: (path it touches, new document)."""
    doc = copy.deepcopy(doc)
    kind = draw(st.sampled_from(["set", "set", "set", "delete", "unknown", "table-scalar",
                                 "scalar-table", "add-known"]))
    table = draw(st.sampled_from(sorted(TABLES)))
    if kind == "table-scalar":
        doc[table] = draw(JUNK.filter(lambda v: not isinstance(v, dict)))
        return (table,), doc
    if kind == "unknown":
        key = draw(ASCII)
        where = draw(st.sampled_from([None, table]))
        target = doc if where is None else doc.setdefault(table, {})
        if not isinstance(target, dict):
            return (table,), doc
        target[key] = draw(JUNK)
        return ((key,) if where is None else (table, key)), doc
    present = doc.get(table)
    if kind == "delete":
        if isinstance(present, dict) and present and draw(st.booleans()):
            key = draw(st.sampled_from(sorted(present)))
            del present[key]
            return (table, key), doc
        doc.pop(table, None)
        return (table,), doc
    key = draw(st.sampled_from(TABLES[table]))
    target = doc.setdefault(table, {})
    if not isinstance(target, dict):  # an earlier change made it a scalar
        return (table,), doc
    if kind == "scalar-table":
        target[key] = draw(st.dictionaries(ASCII, NUMBERS, max_size=2))
    else:  # set an existing or a new known key to a junk or plausible value
        target[key] = draw(st.one_of(st.sampled_from(PLAUSIBLE[key]), JUNK))
    return (table, key), doc


@st.composite
def documents(draw):
    doc = draw(st.sampled_from(DOCS))
    paths = []
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        path, doc = draw(mutation(doc))
        paths.append(path)
    return paths, doc


def in_range(name, value):
    r = RANGES[name]
    lo, hi = r.get("ge", r.get("gt", -math.inf)), r.get("le", math.inf)
    return math.isfinite(value) and lo <= value <= hi


def assert_valid(scene):
    assert isinstance(scene, Scene)
    for name, value in (("vesicle.g0", scene.g0), ("vesicle.kappa_kT", scene.kappa_kT),
                        ("fluid.viscosity_ratio", scene.viscosity_ratio),
                        ("vesicle.reduced_volume", scene.reduced_volume),
                        ("vesicle.tilt_deg", scene.tilt_deg),
                        ("start.height", scene.start_height)):
        assert type(value) is float and in_range(name, value), (name, value)
    if scene.wall:
        assert scene.start_gap > 0
    if scene.electrostatics is not None:
        assert in_range("electrostatics.kappa_ie", scene.electrostatics.kappa_ie)
        assert in_range("electrostatics.psi_ie", scene.electrostatics.psi_ie)
    tension = scene.tension
    if tension.name == "constant":
        assert in_range("tension.Sigma", tension.Sigma)
    else:
        assert in_range("tension.c", tension.c) and in_range("tension.K_ext", tension.K_ext)
    if scene.physical is not None:
        p = scene.physical
        for value in (p.g0, p.K_ext, p.t0, p.velocity_scale):
            assert math.isfinite(value) and value > 0
    n = scene.numerics
    assert n.t_end > 0 and not math.isnan(n.t_end)
    assert all(math.isfinite(x) and x > 0 for x in (n.rtol, n.atol, n.save_every))
    assert isinstance(n.max_steps, int) and n.max_steps >= 1
    assert n.resolution is None or (isinstance(n.resolution, int) and n.resolution >= 1)
    scene.summary()
    scene.terms()
    back = Scene.from_dict(json.loads(json.dumps(scene.to_dict())))
    assert back.terms() == scene.terms() and back.numerics == scene.numerics


def assert_named(exc, paths):
    msg = str(exc)
    assert type(exc) is ParameterError, f"{type(exc).__name__}: {msg}"
    assert "\n" not in msg
    assert any(name in msg for name in NAMES), msg
    if len(paths) == 1:
        # a single change: the message points at it, or at the check it broke
        words = set(paths[0])
        table = paths[0][0]
        if table == "vesicle" or paths[0][-1] in ("height", "start"):
            words |= {"start.height", "vesicle"}
        if table in ("wall", "electrostatics"):
            words |= {"wall", "electrostatics"}
        # a key is quoted as Python writes it (a backslash doubled)
        assert any(str(w) in msg or repr(str(w))[1:-1] in msg for w in words), (paths, msg)


@settings(max_examples=400, deadline=None, derandomize=True)
@given(documents())
def test_from_dict_gives_a_valid_scene_or_one_named_error(case):
    paths, doc = case
    try:
        scene = Scene.from_dict(doc)
    except ParameterError as exc:
        assert_named(exc, paths)
    except Exception as exc:  # noqa: BLE001 - this is what the test is for
        pytest.fail(f"{type(exc).__name__} for {paths}: {exc}")
    else:
        assert_valid(scene)


def toml_value(value):
    """A value in TOML syntax (the few types the generators make)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(v)}"
                               for k, v in value.items()) + "}"
    raise TypeError(type(value))


def to_toml(doc):
    lines = [f"{json.dumps(k)} = {toml_value(v)}" for k, v in doc.items()
             if not isinstance(v, dict)]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines.append(f"[{json.dumps(k)}]")
            lines += [f"{json.dumps(kk)} = {toml_value(vv)}" for kk, vv in v.items()]
    return "\n".join(lines) + "\n"


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(documents())
def test_from_toml_gives_a_valid_scene_or_one_named_error(tmp_path, case):
    paths, doc = case
    path = tmp_path / "fuzz.toml"
    path.write_text(to_toml(doc), encoding="utf-8")
    try:
        scene = Scene.from_toml(path)
    except ParameterError as exc:
        assert "fuzz.toml" in str(exc)
        assert_named(exc, paths)
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"{type(exc).__name__} for {paths}: {exc}")
    else:
        assert_valid(scene)


@settings(max_examples=150, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(name=st.sampled_from(preset_names()), cut=st.integers(min_value=0, max_value=2000),
       junk=st.binary(max_size=8))
def test_damaged_files_give_one_error_naming_the_file(tmp_path, name, cut, junk):
    # a preset file cut short or with stray bytes spliced in: truncated, non-UTF-8,
    # malformed or incomplete files all end in one ParameterError naming the file
    from importlib import resources
    raw = resources.files("vesiclekit.presets").joinpath(f"{name}.toml").read_bytes()
    cut = min(cut, len(raw))
    path = tmp_path / "damaged.toml"
    path.write_bytes(raw[:cut] + junk + raw[cut:] if junk else raw[:cut])
    try:
        scene = Scene.from_toml(path)
    except ParameterError as exc:
        assert "damaged.toml" in str(exc) and "\n" not in str(exc)
    except Exception as exc:  # noqa: BLE001
        pytest.fail(f"{type(exc).__name__}: {exc}")
    else:
        assert_valid(scene)


@settings(max_examples=12, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(documents())
def test_cli_prints_one_line_and_exits_2_for_bad_files(tmp_path, capsys, case):
    from vesiclekit import cli
    paths, doc = case
    path = tmp_path / "bad.toml"
    path.write_text(to_toml(doc), encoding="utf-8")
    try:
        Scene.from_toml(path)
    except ParameterError:
        pass
    else:
        hypothesis.assume(False)  # a valid scene would start a run
    capsys.readouterr()
    rc = cli.main(["run", str(path), "--quiet"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("vesiclekit: error: scene file "), err


def test_user_ranges_are_what_the_loader_enforces():
    # each physical key at its bound loads, and just outside it is refused by name
    base = copy.deepcopy(DOCS[0])  # paper-charged, physical keys
    where = {"radius_um": "vesicle", "kappa_kT": "vesicle", "delta_rho": "fluid",
             "viscosity": "fluid", "viscosity_ratio": "fluid", "K_A": "tension",
             "debye_nm": "electrostatics", "sigma_glass_mC": "electrostatics"}
    for key, table in where.items():
        lo, hi, _, _ = USER_RANGES[key]
        for value, ok in ((lo, True), (hi, True), (hi * 1.01, False),
                          (lo * 0.99 if lo > 0 else -1e-9, False)):
            doc = copy.deepcopy(base)
            doc[table][key] = value
            if table == "vesicle" and key == "radius_um":
                doc["start"]["height"] = 7.0
            if ok:
                assert_valid(Scene.from_dict(doc))
            else:
                with pytest.raises(ParameterError, match=f"{table}.{key}"):
                    Scene.from_dict(doc)
