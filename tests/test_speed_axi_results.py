"""The axisymmetric runs give the same results after the speed work as before it.

``tests/data/speed_axi_reference.json`` holds the status, the final gap, time, centroid
height and tension and the step count of a set of cheap axi runs, computed by the code
before the speed work (``PYTHONPATH=<old checkout> python tests/test_speed_axi_results.py
--write``).  The test runs the same cases with the current code and compares:

* ``paper-charged`` to equilibrium at the default resolution: gap within 1e-7 R0 (its
  equilibrium is a fixed point, so round-off does not move it); the time the shape came
  to rest (``settled_at``, from the recorded gap and centroid) within 2 % and the step
  count within 2 %.  The time the equilibrium test fires is only bounded (by one and a
  half times the reference): it waits for slow node speeds to stay below a threshold for
  a whole window, and a speed that touches the threshold restarts the window, so a
  rounding difference can move it by a window while the shape has long stopped
  (``settled_at`` of the reference: 20.43 t0; ``t_final`` 29.46 t0);
* the others to a short physical end time ``t_end``: the state at that time within
  ``2e-6`` R0 (gap, centroid height; the step controller's tolerance is 1e-6, and a
  different round-off may accept one step more or less) and the tension within 1e-4
  relative.
"""
import json
import math
import pathlib
import sys
import warnings

import pytest

HERE = pathlib.Path(__file__).parent
REFERENCE = HERE / "data" / "speed_axi_reference.json"

#: (preset, t_end or None for the run to equilibrium, resolution or None)
CASES = [
    ("paper-charged", None, None),
    ("paper-charged", 2.0, 33),
    ("authors-code", 2.0, None),
    ("charged-van-der-waals", 2.0, None),
    ("extreme-heavy-1e3", 2.0, None),
    ("extreme-light", 2.0, None),
    ("paper-spim", 2.0, None),
    ("stiff-drop", 2.0, None),
    ("extreme-deflated", 1.0, None),
    ("extreme-lambda-10", 0.5, None),
]

KEYS = ("status", "gap", "t_final", "centroid_height", "tension", "steps")


def case_id(case) -> str:
    name, t_end, res = case
    return f"{name}-t{t_end if t_end is not None else 'eq'}-n{res or 'default'}"


def run_case(case) -> dict:
    from vesiclekit.dynamics.simulate import simulate
    from vesiclekit.scene import Scene
    name, t_end, res = case
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = Scene.preset(name)
        kw = {"t_end": math.inf} if t_end is None else {"t_end": t_end}
        summary, _ = simulate(scene, "axi", resolution=res, **kw)
    return {k: summary.get(k) for k in KEYS + ("settled_at", "rest_time_resolved")}


def load_reference() -> dict:
    return json.loads(REFERENCE.read_text())


@pytest.mark.parametrize("case", CASES, ids=case_id)
def test_axi_results_match_the_reference(case):
    ref = load_reference()[case_id(case)]
    got = run_case(case)
    assert got["status"] == ref["status"]
    if case[1] is None:
        assert abs(got["gap"] - ref["gap"]) <= 1e-7
        assert got["rest_time_resolved"] is True
        assert got["settled_at"] == pytest.approx(ref["settled_at"], rel=0.02)
        assert got["settled_at"] <= got["t_final"] < 1.5 * ref["t_final"]
        assert abs(got["steps"] - ref["steps"]) <= max(2, 0.02 * ref["steps"])
        assert got["tension"] == pytest.approx(ref["tension"], rel=1e-5)
    else:
        assert got["t_final"] == pytest.approx(ref["t_final"], rel=1e-12)
        assert abs(got["gap"] - ref["gap"]) <= 2e-6
        assert abs(got["centroid_height"] - ref["centroid_height"]) <= 2e-6
        assert got["tension"] == pytest.approx(ref["tension"], rel=1e-4, abs=1e-9)
        assert abs(got["steps"] - ref["steps"]) <= max(2, 0.05 * ref["steps"])


if __name__ == "__main__" and "--write" in sys.argv:
    import vesiclekit
    out = {case_id(c): run_case(c) for c in CASES}
    out["_source"] = {"code": str(pathlib.Path(vesiclekit.__file__).parent)}
    REFERENCE.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
