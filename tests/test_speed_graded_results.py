"""The faster remeshing gives the same graded 3D run: ``paper-screened`` on its graded mesh.

The reference is the run of the code before the remeshing kernels
(``vesiclekit.tri.remesh_kernels``): status, equilibrium gap (R0) and the time the
equilibrium test fired (t0).  The kernels compute the same projections and targets to
rounding (a captured remesh gives the same faces, positions within 1e-13), but the run
amplifies rounding: the stabiliser's conjugate gradients stop at a relative 1e-5 and
every remesh chooses its splits and collapses by thresholds, so the step sequence
differs after a few dozen steps.  The gap is held to 2e-6 R0 (the axisymmetric gap of
the scene is 0.009478456, 7e-7 from the 3D one; the 3D discretisation error is far
larger).  The time the equilibrium test fires is not a result to a tolerance: the test
averages the node speeds over windows while the stiff modes jitter at the step
tolerance, and rounding alone moves it between about 48 and 120 t0; the test only asks
that the run ends at rest in that range's neighbourhood (40 to 200 t0).
"""
import warnings

import pytest

from vesiclekit.dynamics.models import make_model
from vesiclekit.dynamics.simulate import simulate
from vesiclekit.scene import Scene

#: status, gap (R0) (the equilibrium test fired at 64.94 t0)
REFERENCE = ("equilibrium", 0.009477720)


@pytest.mark.slow
def test_graded_paper_screened_unchanged():
    scene = Scene.preset("paper-screened")
    model = make_model("3d", scene, None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary, tr = simulate(scene, "3d", model=model)
    status, gap = REFERENCE
    assert model.refinement is not None           # the graded mesh, remeshed during the run
    assert model.layout_version > 0
    assert summary["status"] == status
    assert abs(float(tr.gap[-1]) - gap) < 2e-6
    assert 40.0 < float(tr.t[-1]) < 200.0
