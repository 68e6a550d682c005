"""Scenes: presets, TOML, physical and dimensionless forms, the terms they imply."""
import math

import pytest

from vesiclekit.scene import Scene, preset_names
from vesiclekit.exact import hadamard_rybczynski

REQUIRED = {"paper-charged", "paper-screened", "paper-uncharged", "stiff-drop", "authors-code"}


def test_required_presets_exist_and_load():
    assert REQUIRED <= set(preset_names())
    for name in preset_names():
        s = Scene.preset(name)
        assert s.name == name and s.description


def test_paper_presets_carry_the_paper_groups():
    c = Scene.preset("paper-charged")
    assert c.physical.radius == pytest.approx(10e-6)
    assert c.electrostatics.kappa_ie == pytest.approx(10e3 / 214, rel=1e-12)
    assert c.g0 == pytest.approx(20.85, rel=2e-3)
    s = Scene.preset("paper-screened")
    assert s.electrostatics.kappa_ie == pytest.approx(10e3 / 5.5, rel=1e-12)
    # psi_ie grows with kappa_ie: the glass potential falls, but kappa^2 wins
    assert s.electrostatics.psi_ie / c.electrostatics.psi_ie == pytest.approx(214 / 5.5)
    assert Scene.preset("paper-uncharged").electrostatics is None


def test_terms_say_what_is_present():
    t = Scene.preset("stiff-drop").terms()
    assert t.wall and t.electrostatics is None and not t.double_layer
    assert t.g0 == 0.05
    t = Scene.preset("paper-charged").terms()
    assert "electrostatics" in t.names
    free = Scene(name="free", g0=1.0, start_height=0.0, wall=False)
    assert not free.terms().wall
    lam = Scene(name="visc", g0=1.0, start_height=3.0, viscosity_ratio=5.0)
    assert lam.terms().double_layer


def test_authors_code_and_stiff_drop_settings():
    a = Scene.preset("authors-code")
    assert a.start_height == 2.5 and a.viscosity_ratio == 1.0 and a.electrostatics is None
    s = Scene.preset("stiff-drop")
    assert s.start_height == 6.0 and s.physical is None
    # the stiff drop's reference speed far away is Hadamard-Rybczynski's
    assert hadamard_rybczynski(s.viscosity_ratio) == pytest.approx(8 / 15)


def test_toml_file_matches_preset(tmp_path):
    text = """
name = "mine"
[vesicle]
radius_um = 10.0
[electrostatics]
salt_mM = 3.0
[start]
height = 7.0
"""
    p = tmp_path / "mine.toml"
    p.write_text(text)
    s = Scene.from_toml(p)
    assert s.name == "mine"
    assert s.physical.debye_length * 1e9 == pytest.approx(5.55, rel=0.01)
    assert Scene.load(str(p)).g0 == s.g0


def test_dimensionless_scene(tmp_path):
    s = Scene.from_dict({"vesicle": {"g0": 100.0}, "electrostatics": {"kappa_ie": 50.0,
                         "psi_ie": 1e4}, "start": {"height": 3.0}, "numerics": {"t_end": 5}})
    assert s.physical is None and s.electrostatics.psi_ie == 1e4 and s.numerics.t_end == 5


def test_reduced_volume_and_tilt_shape_the_start():
    s = Scene.from_dict({"vesicle": {"g0": 1.0, "reduced_volume": 0.95, "tilt_deg": 45},
                         "start": {"height": 3.0}})
    a, b = s.axes
    assert s.shape == "prolate" and a > 1 > b
    v = 6 * math.sqrt(math.pi) * (4 / 3 * math.pi * a * b * b) / (4 * math.pi) ** 1.5
    assert v == pytest.approx(0.95, rel=1e-10)
    assert b < s.half_extent < a


@pytest.mark.parametrize("data, match", [
    ({"vesicle": {"radius_um": -3}, "start": {"height": 7}}, "radius_um"),
    ({"vesicle": {"radius_um": 10}, "electrostatics": {"debye_nm": 0}, "start": {"height": 7}},
     "debye_nm"),
    ({"vesicle": {"g0": 1}, "start": {"height": 0.5}}, "start.height"),
    ({"vesicle": {"g0": 1}, "start": {"height": 1.0}}, "inside the wall"),
    ({"vesicle": {"g0": 1}}, "start.height"),
    ({"vesicle": {"g0": 1, "radius_um": 3}, "start": {"height": 3}}, "both"),
    ({"vesicle": {"g0": 1}, "start": {"height": 3}, "numerics": {"rtol": 2}}, "rtol"),
    ({"vesicle": {"g0": 1, "colour": 1}, "start": {"height": 3}}, "colour"),
    ({"vesicle": {"g0": 1}, "start": {"height": 3}, "wall": {"present": False},
      "electrostatics": {"kappa_ie": 1, "psi_ie": 1}}, "wall"),
])
def test_bad_scenes_raise_clear_errors(data, match):
    with pytest.raises(ValueError, match=match):
        Scene.from_dict(data)


def test_unknown_preset_and_malformed_toml(tmp_path):
    with pytest.raises(ValueError, match="not a preset"):
        Scene.preset("nope")
    bad = tmp_path / "bad.toml"
    bad.write_text("[vesicle\nradius_um = ")
    with pytest.raises(ValueError, match="not valid TOML"):
        Scene.from_toml(bad)


def test_to_dict_round_trips_every_preset():
    import json
    for name in preset_names():
        s = Scene.preset(name)
        d = json.loads(json.dumps(s.to_dict()))  # JSON-able, as runs store it
        back = Scene.from_dict(d)
        assert back.terms() == s.terms()
        assert back.start_height == s.start_height and back.numerics == s.numerics
        assert (back.reduced_volume, back.tilt_deg, back.shape) == (s.reduced_volume,
                                                                    s.tilt_deg, s.shape)
