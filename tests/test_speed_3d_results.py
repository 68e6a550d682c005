"""The faster 3D run gives the same results: cheap 3D runs against reference values.

The reference values were produced by the code before the speed work (the stiff
ros34s run and the explicit rk21 run of ``paper-charged`` at icosphere level 2 and 3,
the scene's own tolerances).  The kernels that changed (the stabiliser's CG loop, the
nearest-image scan, the curved cell areas, one BLAS thread in the stiff step) compute
the same quantities, so the runs may differ only by rounding and the step sequence
not at all: the gap to 1e-7 R0 (the axisymmetric benchmark's tolerance, far below
the 3D discretisation error of ~1e-3), the end time to 1e-4, the step counts within
one or two.  The stiff runs' values are those of the Jacobian with the tangential
stabilisation's block (:func:`vesiclekit.tri.implicit.normal_linearisation`), which changes
the step sequence: without it the level-2 gap was 0.2432722 after 81 steps (t = 29.51), the
level-3 gap 0.2436196 after 99 (t = 27.05).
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
    assert abs(float(tr.gap[-1]) - gap) < 1e-7
    assert abs(float(tr.t[-1]) - t_final) < 1e-4 * t_final
    assert abs(int(summary["naccept"]) - steps) <= 2


@pytest.mark.parametrize("key", [(2, None, None), (2, "rk21", 1.0)])
def test_level2_unchanged(key):
    _check(key)


@pytest.mark.slow
def test_level3_stiff_unchanged():
    _check((3, None, None))
