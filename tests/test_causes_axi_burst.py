"""The bursts of fast node motion of the 32.4 um vesicle at a 5.5 nm Debye length (Fig. 7).

Near its equilibrium gap (0.0028 R0) the membrane is under a tension of ~7000
kappa_b/R0^2 at an area strain of 0.9 %, where the Evans-Rawicz law is steep
(:math:`d\\Sigma/d\\alpha \\approx 8\\pi\\bar\\kappa\\,\\Sigma \\approx 7\\times10^6`).  From the
saved state at t = 1823.85 (``tests/data/axi_film_r32.4um_debye5.5nm_t1823.85.txt``) the
run settles quietly when its nodes stay where they are.  The wanted node distribution
of that dimpled film resolves it fifty times worse than the nodes the dynamics carried
(interpolation error 2e-4 against 4e-6 R0, inside the margin the redistribution test
allowed): the new curve carries a node-to-node sawtooth in the fourth derivative
(:math:`\\Delta_s H` of order 100 where it was 0.05), the bending force kicks the film's
nodes twenty-fold, the kicked film asks for the next redistribution at once, and
within four steps the step falls from 3.4 t0 to 1e-3 t0.  (The redistribution also
moved the area by 1e-7, the tension by 1-2 kappa_b/R0^2; restoring area and volume
alone does not quiet the film.)  Such a redistribution is now refused
(``vesiclekit.axi.clustering.NodeClustering.resolves_as_well``) and a taken one keeps
area and volume (``vesiclekit.axi.redistribute``).
"""
from __future__ import annotations

import pathlib

import numpy as np
import pytest

from vesiclekit.dynamics.integrators.registry import make_integrator
from vesiclekit.dynamics.integrators.stepper import Stepper

STATE = pathlib.Path(__file__).parent / "data" / "axi_film_r32.4um_debye5.5nm_t1823.85.txt"
T_START = 1823.8538


def window(redistribute: bool, steps: int):
    """``steps`` accepted steps of ros34 from the saved state, as the run loop takes them;
    returns (largest node speed, largest energy rise between accepted states, t)."""
    from vesiclekit.dynamics.models import make_model
    from vesiclekit.scene import Scene
    from vesiclekit.sweep import load_scene_dict, point_scene_dict
    scene = Scene.from_dict(point_scene_dict(load_scene_dict("paper-charged"), {
        "radius_um": 32.4, "debye_nm": 5.5, "start_height": 3.0}))
    model = make_model("axi", scene, resolution=61)
    remesh = model.remesh if redistribute else None
    st = Stepper(make_integrator("ros34", rtol=1e-5, atol=1e-8, model=model), model.rhs,
                 T_START, np.loadtxt(STATE).ravel(), remesh=remesh, correct=model.correct,
                 check=model.check, dt=3.39)
    speed, rise = 0.0, 0.0
    energy = model.diagnostics(st.t, st.y)["energy"]
    for _ in range(steps):
        st.advance(st.t + 100.0)
        speed = max(speed, float(np.max(np.abs(model.node_speed(st.current_f())))))
        e = model.diagnostics(st.t, st.y)["energy"]
        rise, energy = max(rise, e - energy), e
    return speed, rise, st.t


def test_the_film_state_settles_quietly_on_its_nodes():
    """No redistribution: 11 steps of 1.3-3.6 t0 cover 30 t0, the node speeds fall from
    2.9e-5 to 2.1e-5 and the energy falls at every step."""
    speed, rise, t = window(redistribute=False, steps=11)
    assert t > T_START + 25.0
    assert speed < 3e-5
    assert rise <= 0.0


def test_a_node_redistribution_does_not_kick_the_film_state():
    """With the run's redistribution the same window stays as quiet: a redistribution
    only moves nodes along the curve, and one that resolves the film far worse than its
    nodes do is not taken."""
    speed, rise, t = window(redistribute=True, steps=6)
    assert speed < 1e-4
    assert rise < 1e-3
