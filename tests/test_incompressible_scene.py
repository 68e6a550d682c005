"""The incompressible-membrane law as a scene chooses it: parsed, round-tripped, its mean
tension the Evans-Rawicz one."""
import numpy as np
import pytest

from vesiclekit.physics.tension import EvansRawicz, IncompressibleMembrane
from vesiclekit.scene import Scene


def _scene(model):
    return Scene.from_dict({"name": "t", "vesicle": {"g0": 21.0}, "start": {"height": 3.0},
                            "tension": {"model": model}})


def test_the_scene_table_chooses_the_incompressible_law_and_round_trips():
    s = _scene("incompressible")
    assert isinstance(s.tension, IncompressibleMembrane) and s.tension.local
    again = Scene.from_dict(s.to_dict())
    assert again.tension == s.tension
    assert not getattr(_scene("evans-rawicz").tension, "local", False)


@pytest.mark.parametrize("area", [4 * np.pi * (1 + 1e-5), 4 * np.pi * (1 - 1e-4)])
def test_its_mean_tension_is_the_evans_rawicz_one(area):
    law, er = IncompressibleMembrane(kappa_kT=30.0), EvansRawicz(kappa_kT=30.0)
    assert law.tension(area, 4 * np.pi) == er.tension(area, 4 * np.pi)
    assert law.energy(area, 4 * np.pi) == er.energy(area, 4 * np.pi)
