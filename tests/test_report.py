"""The error-against-run-time report: its key figures stay within their stated bounds,
its files are what the book and the README show, and its command fails cleanly.

The default run measures the fast sections (Stokes solves and discrete geometry, about
half a minute); the whole quick report (about 3 minutes) runs under ``-m slow``.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from vesiclekit import report
from vesiclekit.report import blocks, bounds, stability, writer

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
BOOK_REPORT = BOOK / "_report"


#: the Stokes cases the bounds and the tests below read (a subset of the quick report's)
STOKES_CASES = tuple(b[1] for b in bounds.BOUNDS if b[0] == "stokes")


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    """The quick report's Stokes and geometry rows that carry a bound (about 20 s), written
    to files as the report writes them."""
    out = tmp_path_factory.mktemp("report")
    rows = {"stokes": _stamp(report.stokes.measure(
                resolutions={"axi": (17, bounds.AXI), "3d": (2, 3)}, quantities=STOKES_CASES,
                log=lambda m: None)),
            "geometry": _stamp(report.geometry.measure(
                shapes=("spheroid 1.5", "peanut 0.45", "jittered 1.5"), levels=(2, 3, 4),
                log=lambda m: None))}
    pngs = {n: report.write_section(n, rs, out, quick=True) for n, rs in rows.items()}
    (out / "report.md").write_text(report.markdown(rows, {"stokes": 1.0, "geometry": 1.0},
                                                   pngs, True, 2.0))
    return {"rows": rows, "out": out}


def _stamp(rows):
    where = report.machine()
    for r in rows:
        r.update(where)
    return rows


def test_fast_sections_stay_within_their_bounds(fast):
    rows = [r for rs in fast["rows"].values() for r in rs]
    assert bounds.check(rows, sections=("stokes", "geometry")) == []
    # every bound of these sections found its row: a renamed quantity would fail above
    assert len([b for b in bounds.BOUNDS if b[0] in ("stokes", "geometry")]) >= 15


def test_axisymmetric_converges_spectrally_and_3d_like_the_area_per_node(fast):
    rows = fast["rows"]["stokes"]

    def err(q, m, s):
        return next(r["error"] for r in rows if r["quantity"] == q and r["method"] == m
                    and r["setting"] == s)
    # near contact the meridian needs nodes: orders of magnitude from 17 to the default 49
    assert err("brenner h=1.1", "axisymmetric", 17) > 1e3 * err("brenner h=1.1", "axisymmetric",
                                                                 bounds.AXI)
    # 3D, level 2 -> 3 halves the spacing: the drops' error falls by about 4 (second
    # order), the rigid sphere's by about 2 (its lubrication traction is under-resolved)
    for q in ("hr", "drop lambda=3 h=2"):
        assert err(q, "3D", 2) / err(q, "3D", 3) > 2.5, q
    assert 1.6 < err("brenner h=2", "3D", 2) / err("brenner h=2", "3D", 3) < 2.5


def test_rows_record_the_machine_and_warm_timings(fast):
    for r in fast["rows"]["stokes"]:
        assert r["cores"] >= 1 and r["numba_threads"] >= 1 and r["numba"] and r["numpy"]
        assert r["wall_s"] > 0 and r["repeats"] in (1, 3, 7)
    # short calls are repeated (the median of three)
    assert any(r["repeats"] > 1 for r in fast["rows"]["stokes"])


def test_files_round_trip_and_the_diagrams_are_small(fast):
    out = fast["out"]
    rows = writer.read_csv(out / "stokes.csv")
    assert len(rows) == len(fast["rows"]["stokes"])
    a, b = rows[0], fast["rows"]["stokes"][0]
    assert a["quantity"] == b["quantity"] and math.isclose(a["error"], b["error"])
    for png in out.glob("*.png"):
        assert 5_000 < png.stat().st_size < 150_000, png.name
    md = (out / "report.md").read_text()
    assert "## The cheapest setting reaching each error" in md
    assert "![stokes](stokes-brenner.png)" in md


def test_cheapest_picks_the_fastest_row_within_each_target():
    rows = [writer_row("q", "a", 1, 5e-3, 2.0), writer_row("q", "b", 2, 5e-3, 1.0),
            writer_row("q", "a", 3, 5e-5, 3.0)]
    (e,) = writer.cheapest(rows)
    assert e[1e-2]["method"] == "b" and e[1e-3]["setting"] == 3 and e[1e-4]["setting"] == 3
    rows.append(writer_row("q", "c", 4, 2e-3, 0.5))
    (e,) = writer.cheapest(rows, targets=(1e-2, 1e-6))
    assert e[1e-2]["method"] == "c" and e[1e-6] is None
    assert "not reached" in writer.cheapest_table(rows, targets=(1e-6,))


def writer_row(q, m, s, e, t):
    return {"section": "x", "quantity": q, "method": m, "setting": s, "label": str(s),
            "error": e, "wall_s": t}


def test_bounds_catch_a_figure_that_drifts(fast):
    rows = [dict(r) for rs in fast["rows"].values() for r in rs]
    for r in rows:
        if (r["quantity"], r["method"], r["setting"]) == ("brenner h=1.5", "axisymmetric",
                                                           bounds.AXI):
            r["error"] = 3e-8
    msgs = bounds.check(rows, sections=("stokes",))
    assert len(msgs) == 1 and "brenner h=1.5" in msgs[0]


def test_stability_measures_the_h3_and_g0_scaling():
    # three points on the axi model: enough to see dt ~ ds^3 and dt ~ g0 (a few seconds)
    pts = [stability.largest_stable_step("axi", n, g0) for n, g0 in
           ((17, None), (33, None), (33, 200.0))]
    rows = [{"quantity": "rk2 stable step", "method": "axi rk2", "setting": n, **p}
            for n, p in zip((17, 33, 33), pts)]
    sc = stability.fitted_scaling(rows)
    assert 2.6 < sc["spacing_exponent"] < 3.4
    assert 0.9 < sc["g0_exponent"] < 1.1
    for p in pts:            # the bracket is tight, and the model's own rule is safe
        assert p["dt_hi"] / p["dt_lo"] < 1.15 and p["predicted"] < p["dt"]


def test_the_report_reads_its_default_resolutions_from_the_solver_registry(monkeypatch):
    from vesiclekit import solvers
    from vesiclekit.report import runs
    assert bounds.AXI == solvers.default_resolution("axi")
    assert solvers.default_resolution("axi") in report.stokes.settings(True)["axi"]
    assert solvers.default_resolution("3d") in report.stokes.settings(True)["3d"]
    # a new default is measured, not a hard-coded count
    monkeypatch.setitem(solvers.SOLVERS, "axi",
                        __import__("dataclasses").replace(solvers.SOLVERS["axi"],
                                                          default_resolution=41))
    assert 41 in report.stokes.settings(True)["axi"]
    assert 41 in runs.settings(True)["equilibrium"] and 41 in runs.settings(False)["bart"]
    assert ("axi", 41, None) in stability.settings(True)["measured"]


def test_runs_section_compares_the_stiff_drop_with_bart_and_times_a_fresh_evaluation():
    from vesiclekit.report import runs
    b = runs.bart_deviation(33)                # a few seconds
    assert b["status"] != "failed" and b["compared"] >= 10
    assert 0 < b["error"] < 2e-3
    wall, repeats, unknowns, nodes = runs.evaluation_time("axi", 33)
    # a model that remembered its last state would answer in microseconds
    assert nodes == 33 and unknowns == 66 and wall > 1e-4 and repeats >= 3


def test_generated_tables_are_what_the_book_csvs_give():
    assert (BOOK_REPORT / "stokes.csv").exists(), "run the generator (book/error-and-cost.md)"
    found = []
    for path in blocks.FILES:
        assert blocks.stale(path) == [], \
            f"{path.name}: generated tables not what book/_report gives: python -m vesiclekit " \
            "report --quick --out book/_report --readme README.md --book (or --from-csv)"
        found += list(blocks.find(path.read_text()))
    # every table is placed exactly once: removing one from its page fails too
    assert sorted(found) == sorted(blocks.BLOCKS)
    _, spans = blocks.check_readme(ROOT / "README.md")
    assert "readme-results" in spans
    rows = [r for p in BOOK_REPORT.glob("*.csv") for r in writer.read_csv(p)]
    assert bounds.check(rows) == [], "book/_report breaks a stated bound"
    # the cross-check runs each model as a user does: "auto", the model's own choice
    from vesiclekit.tri.model import TriModel
    eq = [r for r in rows if r["section"] == "cross-check" and r["quantity"] == "equilibrium gap"]
    assert eq and all(r["integrator"] == TriModel.preferred_integrator for r in eq)


def test_a_hand_edited_or_stale_table_is_caught_and_rewritten(tmp_path):
    page = tmp_path / "page.md"
    good = (BOOK / "three-d-solver.md").read_text()
    start, body, end = blocks.find(good)["tri-stokes"]
    digit = next(i for i in range(body, end) if good[i].isdigit() and good[i] != "0")
    edited = good[:digit] + str((int(good[digit]) + 1) % 10) + good[digit + 1:]
    page.write_text(edited)
    assert blocks.stale(page) == ["tri-stokes"]
    assert blocks.update([page]) == [page] and page.read_text() == good
    # CSVs that changed (a new report) leave the committed table stale
    other = tmp_path / "other"
    other.mkdir()
    rows = writer.read_csv(BOOK_REPORT / "full" / "stokes.csv")
    next(r for r in rows if r["method"] == "3D" and r["quantity"] == "hr")["error"] *= 2.0
    writer.write_csv(rows, other / "stokes.csv")
    assert "tri-stokes" in blocks.stale(page, sources={**blocks.SOURCES, "full": other})
    with pytest.raises(ValueError, match="no '<!-- report:readme-results end -->'"):
        blocks.find("<!-- report:readme-results begin -->\n| a |\n")


def test_cli_bad_options_exit_2_with_one_line(tmp_path):
    for argv in (["--section", "nope"], ["--bogus"], ["--readme", str(tmp_path / "none.md")]):
        p = subprocess.run([sys.executable, "-m", "vesiclekit", "report", "--out",
                            str(tmp_path / "r"), *argv], capture_output=True, text=True,
                           cwd=ROOT, timeout=120)
        assert p.returncode == 2, argv
        assert len(p.stderr.strip().splitlines()) == 1 and "Traceback" not in p.stderr
    assert not (tmp_path / "r").exists()          # refused before anything is measured


@pytest.mark.slow
def test_quick_report_stays_within_its_bounds_and_time(tmp_path):
    res = report.build(tmp_path, quick=True, log=lambda m: None)
    rows = [r for rs in res["rows"].values() for r in rs]
    assert bounds.check(rows) == []
    for name in report.SECTIONS:
        assert (tmp_path / f"{name}.csv").exists()
    # the target is 3 minutes on 2 idle cores; a shared machine gets twice that
    assert res["total_s"] < 360


def test_the_book_page_is_what_its_csvs_render(tmp_path):
    import shutil
    shutil.copytree(BOOK_REPORT, tmp_path / "r")
    report.render(tmp_path / "r", figures=False)
    for name in ("report.md", "cheapest.txt"):
        assert (tmp_path / "r" / name).read_text() == (BOOK_REPORT / name).read_text(), \
            f"book/_report/{name} is not what its CSVs give: python -m vesiclekit report " \
            "--from-csv --out book/_report"


def test_cost_section_fits_the_exponent_and_merges_into_a_kept_report(tmp_path, monkeypatch):
    """One evaluation, Jacobian, LU and step are timed at each node count; the fit of
    cost ~ N^p recovers a known exponent; a cost-only build into a folder holding a
    report of the same kind keeps the other sections on its page."""
    import shutil
    from vesiclekit.report import cost
    synthetic = [{"method": "axi", "quantity": f"one {p}", "nodes": n, "cpu_s": 1e-6 * n ** k,
                  "label": str(n), "graded": False}
                 for p, k in zip(cost.PARTS, (2, 3, 3, 2)) for n in (25, 49, 97)]
    fits = cost.fitted_exponents(synthetic)
    assert [round(fits[("axi", p)], 6) for p in cost.PARTS] == [2, 3, 3, 2]
    assert "p = 3.00" in cost.table(synthetic)
    monkeypatch.setattr(cost, "settings", lambda quick: {"axi": [25, 33], "3d": [],
                                                          "graded": False})
    shutil.copytree(BOOK_REPORT, tmp_path / "r")
    res = report.build(tmp_path / "r", quick=True, sections=["cost"], log=lambda m: None)
    rows = res["rows"]["cost"]
    assert {r["quantity"] for r in rows} == {f"one {p}" for p in cost.PARTS}
    assert all(r["cpu_s"] > 0 and r["nodes"] in (25, 33) for r in rows)
    page = (tmp_path / "r" / "report.md").read_text()
    assert "## Cost against the node count" in page and "## Stokes solves" in page
    assert (tmp_path / "r" / "cost.png").exists()
