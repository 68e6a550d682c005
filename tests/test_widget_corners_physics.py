"""Every widget of lessons 1-4 at every corner of its sliders: each call of its callback
returns within 10 s, raises nothing and warns nothing.

The callbacks are called the way the widget calls them (``interactive.f`` with the widget's
keyword arguments), with every slider at its lowest or highest value and every dropdown at
each of its options; figures go to the non-interactive Agg backend.
"""
import itertools
import time
import warnings

import pytest

pytest.importorskip("ipywidgets")
import ipywidgets  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from vesiclekit import widgets  # noqa: E402

LIMIT_S = 10.0
BUILDERS = ("explore_groups", "explore_tension", "explore_curvature", "explore_spectrum",
            "explore_reservoir", "explore_dlvo")


def corners(control):
    """The values a corner sweep visits for one control."""
    if isinstance(control, (ipywidgets.Dropdown, ipywidgets.ToggleButtons)):
        return list(control.options) if not isinstance(control.options[0], tuple) else \
            [v for _, v in control.options]
    if isinstance(control, ipywidgets.SelectionSlider):
        return [control.options[0], control.options[-1]]
    if isinstance(control, ipywidgets.FloatLogSlider):
        return [control.base ** control.min, control.base ** control.max]
    return [control.min, control.max]


def build(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        w = getattr(widgets, name)()      # runs the callback once at its defaults
    plt.close("all")
    return w


@pytest.mark.parametrize("name", BUILDERS)
def test_every_slider_corner_answers_in_time_without_error(name, capsys):
    w = build(name)
    controls = {c._kwarg: c for c in w.kwargs_widgets if isinstance(c, ipywidgets.Widget)}
    assert controls, f"{name} has no sliders"
    names = sorted(controls)
    for values in itertools.product(*(corners(controls[n]) for n in names)):
        kwargs = dict(w.kwargs)
        kwargs.update(zip(names, values))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            t = time.perf_counter()
            out = w.f(**kwargs)
            elapsed = time.perf_counter() - t
        plt.close("all")
        assert elapsed < LIMIT_S, f"{name}{kwargs} took {elapsed:.1f} s"
        assert isinstance(out, dict) and out, f"{name}{kwargs} returned nothing"
    printed = capsys.readouterr().out
    assert "Traceback" not in printed


def test_corner_sweep_sees_the_papers_values_and_warns_where_the_model_fails():
    g = build("explore_groups")
    sliders = {c._kwarg: c for c in g.kwargs_widgets if isinstance(c, ipywidgets.Widget)}
    debye = sliders["debye_nm"]
    assert {5.5, 214.0, 300.0} <= set(debye.options)
    kappa = sliders["kappa_kT"]
    assert 40.0 in {kappa.min + k * kappa.step for k in range(int((kappa.max - kappa.min) / kappa.step) + 1)}
    # the thickest Debye layer on the smallest vesicle: kappa R0 = 1, far from Derjaguin
    out = g.f(radius_um=1.0, debye_nm=1000.0, kappa_kT=40.0, delta_rho=35.0, show=False)
    assert any("Derjaguin" in line for line in out["warnings"])
    assert not widgets.groups_panel(show=False)["warnings"]       # the paper's vesicle is fine
    plt.close("all")


def test_tension_widget_recomputes_k_ext_from_kappa_b():
    a = widgets.tension_panel(kappa_kT=40.0, show=False)
    b = widgets.tension_panel(kappa_kT=80.0, show=False)
    assert b["K_ext"] == pytest.approx(a["K_ext"] / 2, rel=1e-12)
    assert b["crossover"] == pytest.approx(a["crossover"] / 4, rel=1e-12)


def test_groups_panel_right_figure_follows_kappa_and_delta_rho():
    import numpy as np
    for kw in ({"kappa_kT": 80.0}, {"delta_rho": 70.0}):
        widgets.groups_panel(show=True)
        base = [l.get_ydata() for l in plt.gcf().axes[1].get_lines()][0]
        plt.close("all")
        widgets.groups_panel(show=True, **kw)
        changed = [l.get_ydata() for l in plt.gcf().axes[1].get_lines()][0]
        plt.close("all")
        assert np.allclose(changed, base * 0.5) or np.allclose(changed, base * 2.0), kw
