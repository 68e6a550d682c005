"""The paper layer: the measurement emulation, each claim's computation, figures, the inverse."""
import math

import numpy as np
import pytest

from vesiclekit.axi.meridian import Meridian
from vesiclekit.paper import claims as C
from vesiclekit.paper import figures as F
from vesiclekit.paper.measure import (contour_model, fit_contour, outline, spim_gap)
from vesiclekit.sweep import run_sweep


# --- the measurements ------------------------------------------------------------------

def test_spim_gap_is_exact_for_a_sphere_and_short_for_a_flattened_vesicle():
    sphere = outline(Meridian.sphere(33, 1.5).points)
    s = spim_gap(sphere)
    assert s["true_gap"] == pytest.approx(0.5, abs=1e-12)
    assert s["spim_gap"] == pytest.approx(0.5, abs=1e-9)
    # an oblate vesicle (flattened against the wall) resting at the same gap
    a, b = 0.9, 1.0 / math.sqrt(0.9)           # same volume as the unit sphere
    flat = outline(Meridian.spheroid(33, a, b, 0.5 + a).points)
    f = spim_gap(flat)
    assert f["true_gap"] == pytest.approx(0.5, abs=1e-9)
    # centroid 0.1 lower and apparent radius wider: the estimate falls short by a - b - ...
    assert f["spim_gap"] == pytest.approx(0.5 + a - b, abs=1e-6)
    assert f["spim_gap"] < f["spim_gap_R0"] < f["true_gap"]


def test_contour_fit_recovers_its_own_model_and_measures_a_spheroid():
    # alpha = beta: symmetric about the equator, so the plane of largest width is the
    # curve's own centre and the fit must return the curve
    s, alpha, beta = 0.8, 0.3, 0.3
    th = np.linspace(0, math.pi, 8001)
    rho = contour_model(th, s, alpha, beta)
    z = 2.0 - rho * np.cos(th)
    r = rho * np.sin(th)
    fit = fit_contour(np.column_stack([z, r]), planes=201)
    assert fit["rms"] < 1e-3
    assert fit["alpha"] + fit["beta"] == pytest.approx(0.6, abs=0.01)
    assert fit["fit_strain"] == pytest.approx(fit["outline_strain"], rel=0.02)
    assert fit["fit_strain"] > 1e-4          # a strain of the size the experiments see
    # an oblate spheroid: the outline's excess area is the exact one
    a, b = 0.85, 1.0 / math.sqrt(0.85)
    e = math.sqrt(1 - a * a / b / b)
    area = 2 * math.pi * b * b * (1 + (1 - e * e) / e * math.atanh(e))
    exact = area / (4 * math.pi) - 1.0
    m = outline(Meridian.spheroid(65, a, b, 1.5).points, n=4001)
    fs = fit_contour(m)
    assert fs["outline_strain"] == pytest.approx(exact, rel=1e-3)
    assert fs["fit_strain"] > 0 and fs["success"]


# --- claims on a quick case --------------------------------------------------------------

@pytest.fixture(scope="module")
def fig5(tmp_path_factory):
    """Fig. 5's runs, cut short: 8 t0 from 7 radii (down to a centre height ~3.5)."""
    out = tmp_path_factory.mktemp("fig5")
    spec = {"name": "fig5", "base": "paper-charged", "resolution": 25, "t_end": 8.0,
            "wall_time_s": 120.0,
            "grids": [{"series": ["fig5-charged"], "radius_um": [5.0, 10.0]},
                      {"series": ["fig5-uncharged"], "radius_um": [10.0], "charged": [False]}]}
    return run_sweep(spec, out=out, workers=1), out


def test_settling_far_from_the_wall_matches_bart_and_is_size_independent(fig5):
    rows, out = fig5
    assert [r["status"] for r in rows] == ["end_time"] * 3
    far = C.far_field_rate(rows, out)
    assert far.verdict == "holds" and abs(far.value) < 0.02
    size = C.size_independence(rows, out)
    assert size.verdict == "holds" and 0 < size.value < 0.02


def test_electrostatic_range_exceeds_the_papers_02_at_214nm(fig5):
    rows, out = fig5
    c = C.electrostatics_negligible(rows, out)
    assert c.verdict == "fails"
    # a 214 nm double layer still pushes with 1% of the weight at 0.4 R0 for R0 = 10 um,
    # a 5.5 nm one only within 0.011 R0 (about 20 Debye lengths)
    assert 0.3 < c.value < 0.5
    assert C.rigid_gap_fraction(10.0, 5.5, 0.01) < 0.02


def test_fig5_table_and_plot(fig5, tmp_path):
    rows, out = fig5
    t = F.fig5_table(rows, out)
    assert {"series", "radius_um", "gap", "speed", "speed_um_s", "status"} <= set(t[0])
    r10 = [r for r in t if r["radius_um"] == 10.0 and r["series"] == "fig5-charged"]
    # R0/t0 = drho g R0^2 / (2 mu) = 11.44 um/s for R0 = 10 um in 1 M glucose (1.5 mPa s)
    assert r10[-1]["speed_um_s"] == pytest.approx(r10[-1]["speed"] * 11.44, rel=2e-3)
    F.plot_fig5(t, tmp_path / "fig5.png")
    assert (tmp_path / "fig5.png").stat().st_size > 10000


def _row(series, R, D, k, status, gap, strain, g0=None):
    g0 = g0 if g0 is not None else 20.845 * (R / 10.0) ** 4 * 40.0 / k
    return {"series": series, "radius_um": R, "debye_nm": D, "kappa_kT": k, "status": status,
            "gap": gap, "gap_um": None if gap is None else gap * R, "area_strain": strain,
            "g0": g0, "tension": 1.0, "charged": D is not None, "run": "x", "message": None,
            "t_final_s": 10.0, "velocity": -1e-3}


def test_strain_claim_holds_below_001_and_names_where_it_fails():
    rows = [_row("fig7", R, 214.0, 40.0, "equilibrium", 0.1, s)
            for R, s in ((1.0, 1e-6), (10.0, 0.0045), (30.0, 0.0087))]
    assert C.strain_below(rows).verdict == "holds"
    rows.append(_row("fig7", 50.0, 214.0, 40.0, "equilibrium", 0.04, 0.0106))
    c = C.strain_below(rows)
    assert c.verdict == "fails" and "R0 = 50 um" in c.condition
    # a run that did not finish does not count
    rows[-1]["status"] = "contact"
    assert C.strain_below(rows).verdict == "holds"


def test_log_growth_fit_finds_the_slope_and_rejects_a_power_law():
    g0 = np.geomspace(1, 1e4, 6)
    rows = [_row("fig7", 10.0, 214.0, 40.0, "equilibrium", 0.1, 1e-3 + 1e-3 * math.log(g), g)
            for g in g0]
    c = C.strain_log_growth(rows)
    assert c.verdict == "holds" and c.value == pytest.approx(1e-3, rel=1e-9)
    rows = [_row("fig7", 10.0, 214.0, 40.0, "equilibrium", 0.1, 1e-6 * g, g) for g in g0]
    assert C.strain_log_growth(rows).verdict == "fails"


def test_debye_convergence_gap_ordering_stiffening_and_uncharged_claims():
    rows = []
    for R, g214, g55 in ((1.0, 3.8, 0.1), (10.0, 0.24, 0.005), (50.0, 0.036, 0.03)):
        rows += [_row("fig7", R, 214.0, 40.0, "equilibrium", g214, 1e-3),
                 _row("fig7", R, 5.5, 40.0, "equilibrium", g55, 1e-3)]
    c = C.debye_convergence(rows)
    assert c.verdict == "holds" and c.value == pytest.approx(1.2)
    rows[-1]["gap"] = 0.001
    assert C.debye_convergence(rows).verdict == "fails"
    assert C.gap_falls_with_g0(rows).verdict == "holds"
    rows[2]["gap"] = 5.0                          # 10 um above 1 um at 214 nm
    assert C.gap_falls_with_g0(rows).verdict == "fails"
    st = [_row("fig7", 10.0, 214.0, 40.0, "equilibrium", 0.24, 0.0045),
          _row("fig9", 10.0, 214.0, 80.0, "equilibrium", 0.23, 0.0021)]
    c = C.charge_stiffens(st)
    assert c.value == pytest.approx(0.0045 / 0.0021)
    un = [_row("fig8-uncharged", 10.0, None, 40.0, "end_time", 0.01, 1e-3)]
    assert C.uncharged_never_stops(un).verdict == "holds"
    un[0]["status"] = "equilibrium"
    assert C.uncharged_never_stops(un).verdict == "fails"


def test_authors_code_velocities_and_stated_numbers():
    ours = C.authors_code("axi")
    assert [c.verdict for c in ours] == ["holds", "holds"]
    ref = C.reference()["authors_code"]
    # a deformable vesicle outruns Bart's drop held spherical, more so near the wall
    assert all(abs(c.value) < 0.01 for c in ours)
    assert ref["velocity"][1] > ref["bart_velocity"][1]
    assert [c.verdict for c in C.stated_numbers()] == ["holds"] * 3


def test_fig7_and_fig9_tables_have_named_columns_and_mark_failures(tmp_path):
    rows = [_row("fig7", 10.0, 214.0, 40.0, "equilibrium", 0.24, 0.0045),
            _row("fig7", 30.0, 214.0, 40.0, "equilibrium", 0.067, 0.0087),
            _row("fig7", 10.0, 5.5, 40.0, "timeout", 0.03, 0.0045),
            _row("fig9", 10.0, 214.0, 80.0, "equilibrium", 0.23, 0.0021)]
    t7 = F.fig7_table(rows)
    assert {"g0", "radius_um", "debye_nm", "gap", "gap_um", "area_strain", "status",
            "rigid_gap"} <= set(t7[0])
    # a stiff sphere rests higher than the deforming vesicle at 214 nm... within a factor 2
    r = [x for x in t7 if x["debye_nm"] == 214.0 and x["radius_um"] == 10.0][0]
    assert 0.5 < r["rigid_gap"] / r["gap"] < 2
    F.plot_fig7(t7, tmp_path / "fig7.png")
    t9 = F.fig9_table(rows)
    assert [x["kappa_kT"] for x in t9] == [40.0, 40.0, 80.0]
    assert t9[-1]["g0_40kT"] == pytest.approx(t9[0]["g0"])
    F.plot_fig9(t9, tmp_path / "fig9.png")
    assert (tmp_path / "fig7.png").exists() and (tmp_path / "fig9.png").exists()


# --- the inverse ---------------------------------------------------------------------------

def test_inverse_recovers_kappa_from_a_synthetic_measurement():
    from vesiclekit.paper.inverse import estimate_kappa, forward_sweep
    truth = run_sweep(forward_sweep(10.0, 214.0, [60.0]), workers=1)[0]
    assert truth["status"] == "equilibrium"
    est = estimate_kappa(truth["gap_um"], truth["area_strain"], radius_um=10.0, debye_nm=214.0,
                         strain_err=0.05 * truth["area_strain"],
                         kappa_grid_kT=[25.0, 50.0, 100.0, 200.0], workers=1)
    assert est["kappa_kT"] == pytest.approx(60.0, rel=0.03)
    assert est["kappa_lo"] < 60.0 < est["kappa_hi"]
    assert not est["at_edge"]
    # a 5% strain error gives about a 5% error on kappa_b (strain ~ 1/kappa_b)
    assert 0.02 < (est["kappa_hi"] - est["kappa_lo"]) / 2 / 60.0 < 0.1


def test_fit_cli_rejects_bad_input():
    from vesiclekit.cli import main
    assert main(["fit", "--radius-um", "10", "--gap-um", "2", "--strain", "-1"]) == 2
    assert main(["fit", "--radius-um", "10", "--gap-um", "2", "--strain", "0.004",
                 "--kappa-grid", "10,x"]) == 2


@pytest.mark.slow
def test_paper_quick_writes_every_output(tmp_path):
    from vesiclekit.cli import main
    assert main(["paper", "--quick", "--out", str(tmp_path), "--quiet"]) == 0
    for name in ("fig5.png", "fig7.png", "fig8.png", "fig9.png", "measurement.png", "fig5.csv",
                 "fig7.csv", "fig8.csv", "fig9.csv", "measurement.csv", "claims.md"):
        assert (tmp_path / name).exists(), name
    head = (tmp_path / "fig7.csv").read_text().splitlines()[0].split(",")
    assert head[:7] == ["g0", "radius_um", "debye_nm", "gap", "gap_um", "area_strain", "status"]
    text = (tmp_path / "claims.md").read_text()
    assert "carry no data" in text and "authors_code_h2.5" in text


def test_fig8_is_a_sweep_of_its_own_with_the_hour_for_every_radius():
    from vesiclekit.sweep import Sweep
    main, fig8 = F.paper_sweeps("axi").values()
    assert not any(str(g["series"][0]).startswith("fig8") for g in main["grids"])
    sw = Sweep.from_dict(fig8)
    pts = sw.points()
    series = {p["series"] for p in pts}
    assert series == {"fig8-salt", "fig8-uncharged"}
    assert all(p["t_end_s"] == 3600.0 for p in pts)
    radii = sorted({p["radius_um"] for p in pts})
    assert radii[0] == 1.0 and radii[-1] == 50.0 and len(radii) == 6
    # within the full run a first pass of counted steps; run alone (--only fig8) no count
    # but the hour: every budget is counted or physical, wall-clock time a safety net only
    assert sw.max_steps == F.FIG8_STEPS_FIRST and sw.wall_time_s == F.SAFETY_NET_S
    alone = Sweep.from_dict(F.fig8_sweep("axi"))
    assert alone.points() == pts
    assert alone.max_steps is None and alone.wall_time_s >= 6 * sw.wall_time_s
    quick = Sweep.from_dict(F.fig8_sweep("axi", quick=True))
    assert {p["radius_um"] for p in quick.points()} == {10.0}
    assert quick.max_steps == F.FIG8_STEPS_QUICK
    for sweep in (main, F.paper_sweep("axi", quick=True)):
        assert sweep["max_steps"] in (F.MAIN_STEPS, F.MAIN_STEPS_QUICK)
        assert sweep["wall_time_s"] == F.SAFETY_NET_S
    with pytest.raises(ValueError, match="solver"):
        F.fig8_sweep("2d")


def test_paper_sweeps_run_each_point_at_the_resolution_its_scene_needs():
    from vesiclekit.sweep import Sweep, make_tasks
    from vesiclekit.scene import Scene
    from vesiclekit.axi.model import minimum_resolution
    for sweep in F.paper_sweeps("axi").values():
        for t in make_tasks(Sweep.from_dict(sweep)):
            need = minimum_resolution(Scene.from_dict(t["scene"]))
            assert t["resolution"] is None
            assert t["resolution_used"] == max(49, need), t["run"]
    tasks = make_tasks(Sweep.from_dict(F.paper_sweep("axi")))
    more = {(t["point"]["radius_um"], t["point"].get("debye_nm")): t["resolution_used"]
            for t in tasks if t["resolution_used"] > 49}
    # only the heaviest vesicles at 5.5 nm need more than the default
    assert set(more) == {(21.0, 5.5), (32.4, 5.5), (50.0, 5.5)}
    assert more[(21.0, 5.5)] < more[(32.4, 5.5)] < more[(50.0, 5.5)]
    rows = [dict(_row("fig7", 50.0, 5.5, 40.0, "equilibrium", 0.002, 0.01), resolution=76,
                 steps=900)]
    assert F.fig7_table(rows)[0]["resolution"] == 76


def test_only_names_one_figure():
    from vesiclekit.paper.run import ONLY, run_paper
    assert ONLY == ("fig7", "fig8")
    with pytest.raises(ValueError, match="only"):
        run_paper("unused", only="fig6")
