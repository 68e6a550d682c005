"""The energy rise of the 3D ``extreme-deflated`` scene: its cause and the run's word on it.

From the level-2 state at t = 4.59 (``tests/data/deflated_prolate_l2_t4.59.txt``) the run
loop reaches, within 21 steps, a state whose energy has risen, and stops there.  The
growing mode lives on the long, thin triangles at the waist of the deflated spheroid
(edge ratio 4, smallest angle 11 deg), where the jet-fitted curvature of the default
``jet-cotan`` geometry is not consistent with the mesh: along that mode the bending force
does not do the work by which the discrete bending energy changes.  A compressive tension
drives the mode (with the tension held at zero the window is quiet); the cotangent
operators (``meyer``), consistent there, follow the same window with a falling energy.
"""
from __future__ import annotations

import dataclasses
import pathlib
import warnings

import numpy as np

from vesiclekit.dynamics.integrators.registry import make_integrator
from vesiclekit.dynamics.integrators.stepper import Stepper
from vesiclekit.errors import ResolutionLimit
from vesiclekit.physics.tension import ConstantTension
from vesiclekit.scene import Scene

STATE = pathlib.Path(__file__).parent / "data" / "deflated_prolate_l2_t4.59.txt"
T_START, T_END = 4.592, 5.6


def window(geometry_method="jet-cotan", tension=None):
    """Run the level-2 model from the saved state to ``T_END`` with the run's hooks;
    return the model, the stepper and the ResolutionLimit raised (None: none was)."""
    from vesiclekit.tri.model import TriModel
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # the film warning of a coarse level
        m = TriModel(Scene.preset("extreme-deflated"), resolution=2,
                     geometry_method=geometry_method)
    if tension is not None:
        m.terms = dataclasses.replace(m.terms, tension=tension)
    y0 = np.loadtxt(STATE).ravel()
    st = Stepper(make_integrator("ros34s", rtol=1e-5, atol=1e-8, model=m), m.rhs, T_START, y0,
                 remesh=m.remesh, correct=m.correct, check=m.check, dt=0.02)
    error = None
    try:
        while st.t < T_END:
            st.advance(T_END)
    except ResolutionLimit as exc:
        error = exc
    return m, st, error


def test_compressed_deflated_shape_stops_at_the_rise_naming_its_cause():
    m, st, error = window()
    assert error is not None and st.t < 5.2, "the energy rise was not reached or not stopped"
    text = str(error)
    assert "energy rose" in text and "under compression" in text
    assert "jet-cotan curvature is not consistent with the mesh" in text
    assert 'geometry_method = "meyer"' in text
    assert "fed by the tension" not in text


def test_the_same_window_is_quiet_at_zero_tension():
    """The compression drives the mode: the same state, the tension held at 0."""
    m, st, error = window(tension=ConstantTension(0.0))
    assert error is None and st.t >= T_END


def test_cotangent_operators_follow_the_window_with_a_falling_energy():
    """The cure the message names: the same state with ``meyer`` passes the onset and its
    energy never rises above the running minimum by the check's margin."""
    m, st, error = window(geometry_method="meyer")
    assert error is None and st.t >= T_END
