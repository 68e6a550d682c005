"""The README's results table, generated from the report's CSVs.

``python -m vesiclekit report --quick --out book/_report --readme README.md`` measures,
writes the CSVs and PNGs the book shows, and rewrites the part of README.md between the
two ``report-table`` markers with :func:`results_table`.  Nothing in that part is typed
by hand.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

from .writer import fmt_time, read_csv

BEGIN = "<!-- report-table: begin"
END = "<!-- report-table: end -->"


def _load(folder) -> dict:
    folder = Path(folder)
    return {p.stem: read_csv(p) for p in sorted(folder.glob("*.csv"))}


def _pick(rows, **match):
    for r in rows:
        if all(str(r.get(k)) == str(v) for k, v in match.items()):
            return r
    return None


def _e(r) -> str:
    return "-" if r is None or not math.isfinite(r["error"]) else f"{r['error']:.1e}"


def _t(r) -> str:
    return "-" if r is None else fmt_time(r["wall_s"])


def results_table(folder) -> str:
    """Markdown rows of the key figures of the report in ``folder`` (missing sections are
    left out)."""
    d = _load(folder)
    cmd = "`python -m vesiclekit report --quick --section {}`"
    lines = ["| what | result | command |", "|---|---|---|"]
    s = d.get("stokes")
    if s:
        ax = [r for r in s if r["method"] == "axisymmetric"]
        b15, b11 = _pick(ax, quantity="brenner h=1.5", setting=48), \
            _pick(ax, quantity="brenner h=1.1", setting=48)
        lines.append(f"| axi, Brenner (rigid sphere) at h/a = 1.5 / 1.1, 48 nodes | rel. error "
                     f"{_e(b15)} / {_e(b11)}, {_t(b15)} / {_t(b11)} per solve | "
                     + cmd.format("stokes") + " |")
        d11, d3 = _pick(ax, quantity="drop lambda=1 h=1.1", setting=48), \
            _pick(ax, quantity="drop lambda=3 h=2", setting=48)
        hr = _pick(ax, quantity="hr", setting=48)
        lines.append(f"| axi, Bart drop lambda = 1 at h = 1.1; lambda = 3 at h = 2; "
                     f"Hadamard-Rybczynski | {_e(d11)}; {_e(d3)}; {_e(hr)} | "
                     + cmd.format("stokes") + " |")
        tri = [r for r in s if r["method"] == "3D"]
        cells = []
        for lv in sorted({r["setting"] for r in tri}):
            q = [_pick(tri, quantity=n, setting=lv) for n in ("hr", "brenner h=2", "brenner h=1.5")]
            cells.append(f"level {lv}: " + " / ".join(_e(r) for r in q)
                         + f" ({_t(q[2])} for Brenner 1.5)")
        lines.append("| 3D: HR / Brenner h = 2 / 1.5 | " + "; ".join(cells) + " | "
                     + cmd.format("stokes") + " |")
    c = d.get("cross-check")
    if c:
        vel = [r for r in c if str(r["quantity"]).startswith("velocity")]
        cells = []
        for lv in sorted({r["setting"] for r in vel}):
            worst = max(r["error"] for r in vel if r["setting"] == lv)
            cells.append(f"within {worst:.2%} at level {lv}")
        lines.append("| 3D vs axi settling velocity, h = 3, 2, 1.5 | " + ", ".join(cells)
                     + " | " + cmd.format("cross-check") + " |")
        for r in c:
            if r["quantity"] == "equilibrium gap":
                lines.append(f"| 3D (`ros34s`) vs axi equilibrium gap of `paper-charged`, "
                             f"level {r['setting']} | {r['value']:.7f} against "
                             f"{r['reference']:.7f} ({r['error']:.1e}), run {_t(r)} | "
                             + cmd.format("cross-check") + " |")
    i = d.get("integration")
    if i:
        gap = [r for r in i if r["quantity"] == "equilibrium gap"]
        a = _pick(gap, method="axi ros34", setting=1e-5)
        if a:
            lines.append(f"| axi `paper-charged`, h = 7 to equilibrium, `ros34` at rtol 1e-5 | "
                         f"{a['steps']} steps, {_t(a)}; gap {a['value']:.7f} R0 (its "
                         f"time-stepping error {_e(a)}), area strain {a['strain']:.2e} | " + cmd.format("integration") + " |")
        cells = []
        for m in ("3D L2 ros34s", "3D L2 rk21"):
            r = min((x for x in gap if x["method"] == m), key=lambda x: x["wall_s"], default=None)
            if r:
                cells.append(f"`{m.split()[-1]}` rtol {r['label']}: {r['steps']} steps, "
                             f"{_t(r)}, gap error {_e(r)}")
        if cells:
            lines.append("| 3D `paper-charged` at level 2 to equilibrium, stiff against "
                         "explicit | " + "; ".join(cells) + " | " + cmd.format("integration")
                         + " |")
    g = d.get("geometry")
    if g:
        q = [r for r in g if r["quantity"] == "bending spheroid 1.5"]
        cells = []
        for m in ("meyer", "jet", "jet-cotan"):
            e = [f"{r['error']:.2g}" for r in sorted(q, key=lambda r: r["setting"])
                 if r["method"] == m]
            cells.append(f"{m} " + "/".join(e))
        levels = "/".join(str(lv) for lv in sorted({r["setting"] for r in q}))
        lines.append(f"| bending traction on a 1.5 prolate spheroid, rel. L2 error at level "
                     f"{levels} | " + "; ".join(cells) + " | " + cmd.format("geometry") + " |")
    st = d.get("stability")
    if st:
        from .stability import fitted_scaling
        sc = fitted_scaling(st)
        if sc:
            lines.append(f"| largest stable explicit (rk2) step, axi | dt ~ "
                         f"ds^{sc.get('spacing_exponent', math.nan):.2f} g0^"
                         f"{sc.get('g0_exponent', math.nan):.2f} (predicted ds^3 g0) | "
                         + cmd.format("stability") + " |")
    return "\n".join(lines)


def check_readme(readme):
    """``(text, match)`` of the generated part of ``readme``; ValueError without markers."""
    path = Path(readme)
    text = path.read_text()
    m = re.search(re.escape(BEGIN) + r"[^\n]*\n(.*?)" + re.escape(END), text, re.S)
    if m is None:
        raise ValueError(f"--readme {path}: no '{BEGIN} ... -->' and '{END}' markers to "
                         "write the results table between")
    return text, m


def update_readme(readme, folder) -> None:
    """Replace the text between the ``report-table`` markers of ``readme``."""
    path = Path(readme)
    text, m = check_readme(path)
    path.write_text(text[:m.start(1)] + results_table(folder) + "\n" + text[m.end(1):])
