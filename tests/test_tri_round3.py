"""The 3D film resolution, resume exactness, bursts of the tangential modes, and a resolved
time to rest (the 3D model's resolution floor, the checkpoint's integrator and model state,
the equilibrium test's physical speeds)."""
import tempfile

import numpy as np
import pytest

from vesiclekit.dynamics.simulate import simulate
from vesiclekit.dynamics.trackers import Tracker
from vesiclekit.scene import Scene


class _Interrupt(Tracker):
    """Ctrl-C, in process: a KeyboardInterrupt once the run has passed ``t_stop``."""

    priority = 90

    def __init__(self, t_stop):
        self.t_stop, self.done = t_stop, False

    def handle(self, step, run):
        if step.t >= self.t_stop and not self.done:
            self.done = True
            raise KeyboardInterrupt


def _deflated(v=0.95):
    d = Scene.preset("paper-charged").to_dict()
    d["vesicle"]["reduced_volume"] = v
    return Scene.from_dict(d)


@pytest.mark.parametrize("solver, resolution", [("3d", 2), ("axi", 33)])
def test_an_interrupted_run_resumes_as_the_uninterrupted_one(solver, resolution):
    # the frozen Jacobian (where it was formed, its age, the step of its W), the step
    # controller's last error and the stabiliser's warm start are in the checkpoint: the
    # resumed run takes the same steps to round-off
    sc = _deflated()
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        s1, tr1 = simulate(sc, solver, out=a, resolution=resolution, t_end=3.0)
        with pytest.raises(KeyboardInterrupt):
            simulate(sc, solver, out=b, resolution=resolution, t_end=3.0,
                     trackers=[_Interrupt(1.5)])
        s2, tr2 = simulate(sc, solver, out=b, resolution=resolution, t_end=3.0, resume=True)
    assert s2["resumed"] and s1["status"] == s2["status"] == "end_time"
    assert s1["steps"] == s2["steps"]
    diff = np.abs(np.asarray(tr1.shapes[-1]) - np.asarray(tr2.shapes[-1])).max()
    assert diff < 1e-10
    assert abs(s1["gap"] - s2["gap"]) < 1e-10
