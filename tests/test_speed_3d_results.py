"""The faster 3D run gives the same results: cheap 3D runs against reference values.

The reference values were produced by the code before the speed work (the stiff
ros34s run and the explicit rk21 run of ``paper-charged`` at icosphere level 2 and 3,
the scene's own tolerances).  The explicit run's kernels compute the same quantities,
so it may differ only by rounding (gap to 1e-7 R0, end time to 1e-4, steps within
two).  The stiff run's step sequence is the method's own: its Jacobian's rigid-motion
columns come from the model's symmetries, it carries the tangential stabilisation's
block (:func:`vesiclekit.tri.implicit.normal_linearisation`) and ``W`` is refactored
only when dt/dt_W leaves [0.3, 2], all legitimate for a W-method, so it takes other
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

#: (level, integrator, t_end) -> status, gap (R0), t_final (t0), accepted steps, settled_at (t0)
#: (the code before the speed work; settled_at is None where the run ends at its end time)
REFERENCE = {
    (2, None, None): ("equilibrium", 0.2432722467521183, 29.513405246837053, 81,
                      20.70609120615635),
    (2, "rk21", 1.0): ("end_time", 5.545231766986345, 1.0, 24, None),
    (3, None, None): ("equilibrium", 0.24361957136980444, 27.04963506421658, 99,
                      20.849352341954326),
}


def _run(level, integrator, t_end):
    scene = Scene.preset("paper-charged")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary, tr = simulate(scene, "3d", model=make_model("3d", scene, level),
                               integrator=integrator, t_end=t_end)
    return summary, tr


def _check(key):
    status, gap, t_final, steps, settled = REFERENCE[key]
    summary, tr = _run(*key)
    assert summary["status"] == status
    if key[1] is None:   # the stiff run: the same equilibrium by other steps
        assert abs(float(tr.gap[-1]) - gap) < 5e-6
        assert summary["rest_time_resolved"] is True
        assert abs(summary["settled_at"] - settled) < 0.05 * settled
        assert summary["settled_at"] <= float(tr.t[-1]) < 1.5 * t_final
        assert int(summary["naccept"]) <= 1.1 * steps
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
