"""Which model a solver name means, imported only when asked for.

A *model* is what the run loop drives: :class:`vesiclekit.protocols.Model` says what
it must provide (``initial_state``, ``rhs``, ``diagnostics``, ``remesh``,
``correct``, ``shape``, ``check``, ``extra_saved``) and
:class:`vesiclekit.protocols.ModelHooks` what the run loop uses when it is there
(``jacobian``, ``stable_dt``, ``dt_limit``, ``node_speed``, ``preferred_integrator``,
``resolution``).  Both solvers' models are subclasses of
:class:`vesiclekit.dynamics.base.MembraneModel`; which class a solver name means is
the registry's (:data:`vesiclekit.solvers.SOLVERS`).  :class:`SettlingToy` below is a
model written from the protocol alone, for tests and teaching.
"""
from __future__ import annotations

import math

import numpy as np

from vesiclekit import solvers as _registry
from vesiclekit.errors import ContactError, ParameterError, StepFailure
from vesiclekit.protocols import MODEL_METHODS, Model

#: solver name -> the registry's entry (:class:`vesiclekit.solvers.Solver`)
SOLVERS = _registry.SOLVERS


def model_class(solver: str):
    """The model class for ``solver`` (a name of :data:`vesiclekit.solvers.SOLVERS`),
    imported lazily."""
    return _registry.model_class(solver)


def make_model(solver: str, scene, resolution: int | None = None, **options):
    """Build the model that ``solver`` uses for ``scene``.

    Parameters
    ----------
    solver : {"axi", "3d"}
        ``"axi"`` -> :class:`vesiclekit.axi.model.AxiModel` (meridian nodes),
        ``"3d"`` -> :class:`vesiclekit.tri.model.TriModel` (icosphere level); the
        registry :data:`vesiclekit.solvers.SOLVERS` says which class.
    scene : Scene
    resolution : int or None
        None: ``scene.numerics.resolution``, and if that is None too the
        larger of the solver's default and what the scene needs
        (:func:`vesiclekit.solvers.choose_resolution`).
    **options
        Keyword options of the model constructor (:func:`vesiclekit.solvers.options`),
        over the ones of the scene's ``[solver.<name>]`` table.

    Raises
    ------
    ParameterError
        unknown solver (the message lists the choices), a model that is not
        available (failing to import), an option the model does not have (named).
    """
    entry = _registry.get(solver)
    cls = entry.model_class()
    asked = resolution if resolution is not None else \
        getattr(getattr(scene, "numerics", None), "resolution", None)
    resolution = _registry.choose_resolution(solver, scene, resolution)
    if asked is None and resolution == entry.default_resolution:
        # nothing asked and the default suffices: the model applies its own default,
        # which for the 3D model may be a graded mesh (tri.graded.refines_by_default)
        resolution = None
    table = getattr(scene, "solver", None) or {}
    given = {**_registry.check_options(solver, table.get(solver, {})),
             **_registry.check_options(solver, options, where="")}
    try:
        model = cls(scene, resolution=resolution, **given)
    except ParameterError as exc:   # a value of [solver.<name>] is named by its dotted key
        key = next((k for k in table.get(solver, {}) if k not in options
                    and str(exc).startswith(f"{k} ")), None)
        if key is None:
            raise
        raise ParameterError(f"solver.{solver}.{exc}") from None
    if not isinstance(model, Model):
        missing = [m for m in MODEL_METHODS if not callable(getattr(model, m, None))]
        raise ParameterError(f"solver {solver!r}: {cls.__name__} lacks the model method(s) "
                             + ", ".join(missing))
    return model


class SettlingToy:
    r"""A toy model with the model protocol, for testing and teaching the run loop.

    A ring of ``n`` nodes (a meridian ``(x, sigma)``, x = height above the
    wall) of unit radius, centred at height ``h``, settles rigidly with

    .. math:: U(g) = U_\infty\, m(g)\,\big(-1 + A e^{-\kappa g}\big),\qquad
              m(g) = \frac{g}{g + \ell}\ (\text{lubrication}) \text{ or } 1,

    ``g`` the gap (smallest node height), ``U_inf = 8/15`` (Hadamard-
    Rybczynski), a repulsion of strength ``A`` and range ``1/kappa`` (the
    electrostatic stand-in; the equilibrium gap is ``ln(A)/kappa``), while
    the shape relaxes to the circle with rate ``stiffness`` (the bending
    stand-in that makes explicit steps small):
    :math:`\dot{\mathbf x}_i = U\,\hat{\mathbf x} - s\,(r_i - 1)\,\hat{\mathbf r}_i`.

    The bracket is the net force over the weight (the ``force_balance``
    diagnostic, ``-1 + A e^{-kappa g}``): a long lubrication length ``ell``
    makes the ring slow while that force is still far from balanced.

    Without repulsion and without lubrication the ring reaches the wall at
    ``t = g0 / U_inf`` exactly.  ``nan_below`` makes ``rhs`` return NaN when
    a trial state comes closer than that to the wall (a solver blowing up);
    ``nan_after`` makes it return NaN for ``t > nan_after`` (a failure no
    smaller step avoids).
    """

    def __init__(self, height: float = 3.0, n: int = 16, repulsion: float = 0.0,
                 kappa: float = 10.0, lubrication: float | None = 1.0,
                 stiffness: float = 0.0, perturbation: float = 0.0,
                 nan_below: float | None = None, nan_after: float | None = None):
        self.h0 = float(height)
        self.n = int(n)
        self.repulsion, self.kappa = float(repulsion), float(kappa)
        self.lubrication = lubrication
        self.stiffness, self.perturbation = float(stiffness), float(perturbation)
        self.nan_below, self.nan_after = nan_below, nan_after
        self.theta = np.linspace(0.0, np.pi, self.n)
        self.u_inf = 8.0 / 15.0
        self.resolution = self.n
        self.n_evaluations = 0  # the evaluation counter: right-hand sides computed

    @property
    def equilibrium_gap(self) -> float:
        """``ln(A)/kappa`` (nan without repulsion)."""
        return math.log(self.repulsion) / self.kappa if self.repulsion > 1 else math.nan

    def settling_velocity(self, gap):
        """U(g) above."""
        m = 1.0 if self.lubrication is None else gap / (gap + self.lubrication)
        with np.errstate(over="ignore"):  # a trial through the wall: inf, rejected
            return self.u_inf * m * (-1.0 + self.repulsion * np.exp(-self.kappa * gap))

    def initial_state(self):
        r = 1.0 + self.perturbation * np.cos(2 * self.theta)
        p = np.column_stack([self.h0 + r * np.cos(self.theta), r * np.sin(self.theta)])
        return p.ravel()

    def _parts(self, y):
        p = y.reshape(-1, 2)
        c = p[:, 0].mean()
        d = p - np.array([c, 0.0])
        r = np.hypot(d[:, 0], d[:, 1])
        return p, c, d, r

    def rhs(self, t, y):
        self.n_evaluations += 1
        p, c, d, r = self._parts(y)
        gap = p[:, 0].min()
        if (self.nan_below is not None and gap < self.nan_below) or \
                (self.nan_after is not None and t > self.nan_after):
            return np.full_like(y, np.nan)
        v = np.zeros_like(p)
        v[:, 0] = self.settling_velocity(gap)
        if self.stiffness:
            with np.errstate(invalid="ignore", divide="ignore"):
                er = np.where(r[:, None] > 0, d / r[:, None], 0.0)
            v -= self.stiffness * (r - 1.0)[:, None] * er
        return v.ravel()

    def diagnostics(self, t, y):
        p, c, d, r = self._parts(y)
        gap = float(p[:, 0].min())
        return {"centroid_height": float(c), "velocity": float(self.settling_velocity(gap)),
                "gap": gap, "area_strain": float(np.mean(r) - 1.0), "tension": 0.0,
                "reduced_volume": 1.0, "volume_error": 0.0,
                "force_balance": float(-1.0 + self.repulsion * np.exp(-self.kappa * gap))}

    def remesh(self, y):
        return y

    def correct(self, y):
        return y

    def shape(self, y):
        return y.reshape(-1, 2).copy()

    def check(self, y):
        if not np.all(np.isfinite(y)):
            raise StepFailure("toy state holds NaN")
        gap = float(y.reshape(-1, 2)[:, 0].min())
        if gap <= 0:
            raise ContactError(gap=gap, detail="the toy ring reached z = 0")

    def extra_saved(self):
        return {"theta": self.theta.copy()}
