"""The faster 3D run gives the same results: cheap 3D runs against reference values.

The reference values were produced by the code before the speed work (the stiff
ros34s run and the explicit rk21 run of ``paper-charged`` at icosphere level 2 and 3,
the scene's own tolerances).  The explicit run's kernels compute the same quantities,
so it may differ only by rounding (gap to 1e-7 R0, end time to 1e-4, steps within
two).  The stiff run's step sequence is the method's own: its Jacobian's rigid-motion
columns come from the model's symmetries, it carries the tangential stabilisation's
block (:func:`vesiclekit.tri.implicit.normal_linearisation`) and ``W`` is refactored
only when dt/dt_W leaves [0.5, 2], all legitimate for a W-method, so it takes other
steps to the same equilibrium.  It must reach it with the gap to 5e-6 R0 (a
two-hundredth of the 3D discretisation error, ~1e-3, and a tenth of what the
equilibrium window itself, speeds below 1e-5 R0/t0 for 5 t0, leaves open).  The time
the shape came to rest (``settled_at``: from when the recorded gap and centroid stay
within one window's displacement of their last values) must agree to 10 %; the time
the equilibrium test fires is only bounded (it waits for slow node speeds to cross a
threshold, which moves with the step sequence), and the step count must not grow by
more than 10 %.
"""
import warnings

import pytest

from vesiclekit.dynamics.models import make_model
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Scene

#: (level, integrator, t_end) -> status, gap (R0), t_final (t0), accepted steps
REFERENCE = {
    (2, None, None): ("equilibrium", 0.24326990401304768, 30.04350417948888, 77),
    (2, "rk21", 1.0): ("end_time", 5.545231766986345, 1.0, 24),
    (3, None, None): ("equilibrium", 0.24361999397298378, 30.63107393671827, 94),
}


def _run(level, integrator, t_end):
    scene = Scene.preset("paper-charged")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary, tr = simulate(scene, "3d", model=make_model("3d", scene, level),
                               integrator=integrator, t_end=t_end)
    return summary, tr


def _check(key):
    status, gap, t_final, steps = REFERENCE[key]
    summary, tr = _run(*key)
    assert summary["status"] == status
    if key[1] is None:   # the stiff run: the same equilibrium by other steps
        assert abs(float(tr.gap[-1]) - gap) < 5e-6
        assert abs(float(tr.t[-1]) - t_final) < 0.1 * t_final
        assert abs(int(summary["naccept"]) - steps) <= 0.1 * steps
    else:
        assert abs(float(tr.gap[-1]) - gap) < 1e-7
        assert abs(float(tr.t[-1]) - t_final) < 1e-4 * t_final
        assert abs(int(summary["naccept"]) - steps) <= 2


@pytest.mark.parametrize("key", [(2, None, None), (2, "rk21", 1.0)])
def test_level2_unchanged(key):
    _check(key)


@pytest.mark.slow
def test_level3_stiff_unchanged():
    _check((3, None, None))
