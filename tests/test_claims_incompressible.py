"""The mobile-or-incompressible claim: its arithmetic on trajectories with known answers,
its verdicts both ways, its refusal to read failed runs as results, and the two membranes'
exact free sphere."""
import math
from types import SimpleNamespace

import numpy as np
import pytest

from vesiclekit.paper import claims_incompressible as C


def _traj(h, u, t=None):
    h, u = np.asarray(h, float), np.asarray(u, float)
    if t is None:
        t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(h)) / np.maximum(u[1:], 1e-12))])
    gap = h - 1.0
    return SimpleNamespace(t=np.asarray(t, float), centroid_height=h, gap=gap, velocity=-u)


def _runs(mobile_factor, status=("equilibrium", "end_time"), rest=1.3):
    """Both membranes: the incompressible speed U(h) = 0.4 (h - rest)/(h + 1), the mobile
    one ``mobile_factor`` times it; charged runs stop at centre height ``rest``."""
    runs = {}
    for charged, st in zip((True, False), status):
        h = np.linspace(7.0, rest if charged else 1.02, 400)
        base = 0.4 * (h - (rest if charged else 1.0)) / (h + 1.0) + (0 if charged else 1e-9)
        for model, f in (("mobile", mobile_factor), ("incompressible", 1.0)):
            runs[(model, charged)] = {"row": {"status": st, "gap": rest - 1.0, "message": None},
                                      "trajectory": _traj(h, f * base)}
    return runs


def test_speed_at_heights_interpolates_and_refuses_heights_not_passed():
    tr = _traj([7.0 - 1e-14, 5.0, 3.0], [0.4, 0.3, 0.2])
    u = C.speed_at_heights(tr, [7.0, 4.0, 2.0])
    assert u[0] == pytest.approx(0.4) and u[1] == pytest.approx(0.25) and math.isnan(u[2])


def test_the_claim_fails_for_a_drop_and_holds_when_the_membranes_agree():
    d = C.speed_difference(_runs(1.2))
    assert d[True]["min"] == pytest.approx(0.2) and d[True]["max"] == pytest.approx(0.2)
    # the charged vesicle never reached h = 1.2 or below: not a number there
    h = list(d[True]["heights"])
    assert math.isnan(d[True]["difference"][h.index(1.2)])
    c = C.mobile_incompressible(_runs(1.2))
    assert c.verdict == "fails" and c.value == pytest.approx(0.2)
    assert C.mobile_incompressible(_runs(1.0005)).verdict == "holds"
    assert C.mobile_incompressible(_runs(1.002)).verdict == "fails"


def test_a_failed_or_missing_run_is_not_a_result():
    runs = _runs(1.2, status=("failed", "timeout"))
    c = C.mobile_incompressible(runs)
    assert c.verdict == "not computed" and "failed" in c.condition
    assert C.rest_claim(runs).verdict == "not computed"
    assert C.drainage_claim(runs).verdict == "not computed"
    assert C.mobile_incompressible({}).verdict == "not computed"


def test_rest_time_is_when_the_gap_stays_within_its_tolerance():
    t = np.linspace(0.0, 10.0, 101)
    gap = 0.25 + np.exp(-t)                 # within 1% of 0.25 once exp(-t) < 0.0025
    tr = SimpleNamespace(t=t, gap=gap + 0 * t)
    tr.gap[-1] = 0.25
    assert C.rest_time(tr, 0.01) == pytest.approx(-math.log(0.0025), abs=0.11)
    runs = _runs(1.2)
    c = C.rest_claim(runs)
    assert c.verdict == "holds" and c.value == pytest.approx(0.0)
    runs[("incompressible", True)]["row"]["gap"] = 0.33
    assert C.rest_claim(runs).verdict == "fails"


def _film_runs(n_mobile, n_inc, ratio):
    """Uncharged films draining as v = k h^n (exact solutions of dh/dt = -k h^n)."""
    runs = {}
    t = np.linspace(0.0, 400.0, 400)
    for model, n, k in (("mobile", n_mobile, ratio * 0.05), ("incompressible", n_inc, 0.05)):
        if n == 1:
            h = 0.04 * np.exp(-k * t)
        else:
            h = (0.04 ** (1 - n) + (n - 1) * k * t) ** (1 / (1 - n))
        v = k * h ** n
        runs[(model, False)] = {"row": {"status": "end_time", "message": None},
                                "trajectory": SimpleNamespace(t=t, gap=h, velocity=-v,
                                                              centroid_height=h + 1)}
    return runs


def test_the_drainage_law_is_read_from_the_film():
    d = C.drainage(_film_runs(3, 3, 4.0))
    assert d["mobile"]["exponent"] == pytest.approx(3.0, abs=0.05)
    assert d["incompressible"]["exponent"] == pytest.approx(3.0, abs=0.05)
    assert d["ratio"] == pytest.approx(4.0, rel=1e-3)
    assert C.drainage_claim(_film_runs(3, 3, 4.0)).verdict == "holds"
    assert C.drainage_claim(_film_runs(1, 1, 3.0)).verdict == "holds"
    # a law that changes with the surface condition, or a mobile film that is slower
    assert C.drainage_claim(_film_runs(1, 3, 3.0)).verdict == "fails"
    assert C.drainage_claim(_film_runs(3, 3, 0.5)).verdict == "fails"


def test_the_sweeps_differ_only_in_the_membrane():
    a, b = (C.approach_sweep(m, quick=True) for m in C.MODELS)
    assert a["scene"]["tension"]["model"] == "evans-rawicz"
    assert b["scene"]["tension"]["model"] == "incompressible"
    assert {**a["scene"], "tension": None} == {**b["scene"], "tension": None}
    assert a["grids"][1]["t_end_s"] == [C.UNCHARGED_T_END_S_QUICK]
    assert C.approach_sweep("mobile")["grids"][1]["t_end_s"] == [C.UNCHARGED_T_END_S]
    with pytest.raises(ValueError, match="model"):
        C.approach_sweep("rigid")


def test_the_mobile_approaches_are_fig5s_runs_and_computed_once():
    """The mobile membrane's approaches have the inputs of Fig. 5's R0 = 10 um runs (the
    same fingerprint and budget), so that the paper's queue runs each once."""
    from vesiclekit.paper import figures as F
    from vesiclekit.sweep import Sweep, make_tasks
    for quick in (True, False):
        fig5 = {t["point"]["series"]: t for t in make_tasks(Sweep.from_dict(
            F.paper_sweep("axi", quick))) if t["point"].get("radius_um") == 10.0
            and str(t["point"]["series"]).startswith("fig5")}
        mobile = Sweep.from_dict(C.approach_sweep("mobile", "axi", quick))
        for t in make_tasks(mobile):
            twin = fig5[t["point"]["series"].replace("mobile", "fig5")]
            assert (t["key"], mobile.max_steps) == (twin["key"], twin["max_steps"])


def test_the_free_sphere_is_a_drop_with_one_membrane_and_a_rigid_sphere_with_the_other():
    from vesiclekit.paper.incompressible_figures import free_sphere
    r = free_sphere(resolutions=(25,))
    mob, inc = r["mobile"], r["incompressible"]
    assert mob["speed"][0] == pytest.approx(8 / 15, rel=1e-8)       # Hadamard-Rybczynski
    assert inc["speed"][0] == pytest.approx(4 / 9, rel=1e-8)        # Stokes
    # the drop's surface flows at U/(2(1 + lambda)) sin(theta); the membrane's does not
    assert mob["surface_speed"][0] == pytest.approx(8 / 15 / 4, rel=1e-8)
    assert inc["surface_speed"][0] < 1e-8
    # the tension field is -(g0 a^2 / 3) cos(theta), to the solver's accuracy
    scale = np.max(np.abs(inc["analytic"]))
    assert np.max(np.abs(inc["field"] - inc["analytic"])) < 1e-6 * scale
    assert "field" not in mob


@pytest.mark.slow
def test_the_quick_claims_run_and_fail_the_papers_bound(tmp_path):
    claims = C.incompressible_claims(tmp_path, quick=True)
    by = {c.name: c for c in claims}
    c = by["mobile_incompressible_runs"]
    assert c.verdict == "fails" and 0.15 < c.value < 0.3
    assert by["rest_mobile_incompressible"].verdict == "holds"
    assert (tmp_path / "incompressible.png").exists()
