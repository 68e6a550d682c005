"""The registry of solvers: one entry per membrane geometry, read by everything else.

Each entry says, for one solver name (``"axi"``, ``"3d"``), which model class the run
loop drives (imported only when asked for), which module computes its validation
cases and which cases it has, its default resolution and the range it accepts, and a
label for tables and plots.  The run loop (:func:`vesiclekit.dynamics.models.make_model`),
``vesiclekit validate``, the command line, the sweeps, the scene checks and the widgets
read this table instead of keeping their own lists.

Adding a solver geometry is one entry here plus its package: a model class that
implements :class:`vesiclekit.protocols.Model` (most easily as a subclass of
:class:`vesiclekit.dynamics.base.MembraneModel`), on a geometry that implements
:class:`vesiclekit.protocols.Geometry`, and a validation module with
``compute(case, height, viscosity_ratio, resolution) -> float``.

Resolution of a run
-------------------
A run given no resolution (neither by the caller nor by the scene's
``numerics.resolution``) uses the larger of the solver's default and the fewest
the scene needs (:func:`choose_resolution`; for the axisymmetric solver
:func:`vesiclekit.axi.clustering.minimum_resolution`, which grows as the Debye layer
thins relative to the vesicle; for the 3D solver's uniform icosphere
:func:`vesiclekit.tri.sizing.minimum_resolution`, from the film and the patch the
weight flattens, unless the model's graded default mesh resolves the film).  A resolution that is given is used as given
(the model warns when it is below what the scene needs).

Options of a model constructor
------------------------------
The keyword-only parameters of a model class's ``__init__`` (beyond ``scene`` and
``resolution``) are its *options*: ``geometry_method`` of the 3D model, the
quadrature controls of either Stokes solver, and so on.  A scene sets them in its
``[solver.<name>]`` table (:class:`vesiclekit.scene.Scene`, ``solver``), and
:func:`options` lists them with their defaults.
"""
from __future__ import annotations

import importlib
import inspect
from collections.abc import Sequence
from dataclasses import dataclass

from vesiclekit.errors import ParameterError, check_choice, check_int


@dataclass(frozen=True)
class Solver:
    """One registered solver.

    Attributes
    ----------
    name : str
        What ``--solver`` takes.
    label : str
        Words for tables and plot legends.
    short_label : str
        The label in the report's short row names (default: ``label``).
    study_resolutions, study_full : tuple of int
        Resolutions of the report's convergence studies (with the default), and those
        the full report adds.
    study_cost : (int, int) or None
        From these resolutions on (quick report, full report) a study runs only its
        cases away from contact (a solve there takes minutes); None: all cases at all.
    model : str or class
        ``"module:Class"`` of the model the run loop drives (imported when asked for),
        or the class itself.
    validation : str or module
        Module (or its name) with ``compute(case, height, viscosity_ratio, resolution)
        -> float``.
    cases : tuple of str
        Validation cases the module computes (:mod:`vesiclekit.validation`).
    default_resolution : int
        Resolution when neither the caller nor the scene gives one (for runs and for
        the validation cases alike).
    resolution_range : (int, int)
        Resolutions a scene or the command line may ask for (the model may refuse
        some of them for a given scene, with the reason).
    resolution_what : str
        What the resolution counts, for messages.
    minimum : str or None
        ``"module:function"`` giving, for a scene, the fewest resolution that
        resolves it (None: the default is always enough); see
        :func:`choose_resolution`.
    graded : str or None
        ``"module:function"`` telling, for a scene, whether the model given no
        resolution grades its mesh toward the film (the 3D model's refined start):
        that mesh resolves what the uniform one of ``minimum`` would, so such a run
        keeps the default.
    reference_integrator : str
        The integrator of the converged reference runs (the report's and the paper's):
        the stiff one the model is built for.
    resolution_tag : str
        Prefix of a resolution in the report's row labels ("" gives ``49``, "L" ``L2``).
    resolution_words : str
        A resolution in words for plots, ``{n}`` the resolution and ``{nodes}`` its node
        count (:meth:`describe`).
    node_count : str or None
        ``"module:function"`` giving the node count of a resolution (None: the
        resolution is the node count).
    quick_resolution : int or None
        Resolution of the cheaper runs of the report and the paper's quick sweeps
        (None: the run's own choice, :func:`choose_resolution`).
    paper_resolution : int or None
        Resolution of the comparison with the paper's own code (None: the run's own
        choice; the 3D solver's level 3 is the paper's uniform icosphere).
    """

    name: str
    label: str
    model: object
    validation: object
    cases: tuple
    default_resolution: int
    resolution_range: tuple
    resolution_what: str
    minimum: str | None = None
    graded: str | None = None
    reference_integrator: str = "ros34"
    resolution_tag: str = ""
    resolution_words: str = "{n} nodes"
    node_count: str | None = None
    quick_resolution: int | None = None
    paper_resolution: int | None = None
    short_label: str = ""
    study_resolutions: tuple = ()
    study_full: tuple = ()
    study_cost: tuple | None = None

    def study(self, quick: bool) -> tuple:
        """The resolutions of a convergence study, the default among them."""
        extra = () if quick else self.study_full
        return tuple(sorted({self.default_resolution, *self.study_resolutions, *extra}))

    @property
    def short(self) -> str:
        """The label in the report's short row names ("axi", "3D")."""
        return self.short_label or self.label

    @property
    def min_resolution(self) -> int:
        """The coarsest resolution the model accepts at all."""
        return self.resolution_range[0]

    def tag(self, resolution) -> str:
        """A resolution as the report's row labels write it (``49``, ``L2``)."""
        return f"{self.resolution_tag}{resolution}"

    def describe(self, resolution=None) -> str:
        """A reader's name for the solver at ``resolution`` ("3D, level 3 (642 nodes)")."""
        if resolution is None:
            return self.label
        nodes = resolution
        if self.node_count is not None:
            module_name, func_name = self.node_count.split(":")
            nodes = getattr(importlib.import_module(module_name), func_name)(int(resolution))
        return f"{self.label}, " + self.resolution_words.format(n=resolution, nodes=nodes)

    def model_class(self):
        """The model class, imported now (a ParameterError if it cannot be)."""
        if not isinstance(self.model, str):
            return self.model
        module_name, class_name = self.model.split(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise ParameterError(f"solver {self.name!r} is not available: {module_name} could "
                                 f"not be imported ({type(exc).__name__}: {exc})") from exc
        cls = getattr(module, class_name, None)
        if cls is None:
            raise ParameterError(f"solver {self.name!r} is not available: {module_name} has "
                                 f"no class {class_name}")
        return cls

    def validation_module(self):
        """The module that computes the validation cases."""
        if not isinstance(self.validation, str):
            return self.validation
        try:
            return importlib.import_module(self.validation)
        except ImportError as exc:
            raise ParameterError(f"solver {self.name!r} has no usable validation module "
                                 f"{self.validation} ({type(exc).__name__}: {exc})") from exc


#: solver name -> :class:`Solver`
SOLVERS = {
    "axi": Solver(name="axi", label="axisymmetric", model="vesiclekit.axi.model:AxiModel",
                  validation="vesiclekit.axi.validation", cases=("hr", "brenner", "drop"),
                  default_resolution=49, resolution_range=(9, 1000),
                  resolution_what="meridian nodes",
                  minimum="vesiclekit.axi.clustering:minimum_resolution",
                  reference_integrator="ros34", short_label="axi",
                  study_resolutions=(17, 25, 33, 65)),
    # level 1 (42 nodes) has too few 2-ring neighbours for the quartic jet fit of n, H, K
    "3d": Solver(name="3d", label="3D", model="vesiclekit.tri.model:TriModel",
                 validation="vesiclekit.tri.validation", cases=("hr", "brenner", "drop"),
                 default_resolution=3, resolution_range=(2, 5),
                 resolution_what="icosphere level", reference_integrator="ros34s",
                 minimum="vesiclekit.tri.sizing:minimum_resolution",
                 graded="vesiclekit.tri.graded:refines_scene",
                 resolution_tag="L", resolution_words="level {n} ({nodes} nodes)",
                 node_count="vesiclekit.tri.mesh:icosphere_nodes", quick_resolution=2,
                 paper_resolution=3, study_resolutions=(2, 3, 4), study_full=(5,),
                 study_cost=(4, 5)),
}

class _Names(Sequence):
    """The solver names, in the order of :data:`SOLVERS`, read at each use (so that a
    solver registered later is one of them)."""

    def __getitem__(self, i):
        return tuple(SOLVERS)[i]

    def __len__(self) -> int:
        return len(SOLVERS)

    def __repr__(self) -> str:
        return repr(tuple(SOLVERS))


#: the solver names, in the order of :data:`SOLVERS` (what ``--solver`` offers)
NAMES = _Names()


def register(entry: Solver) -> None:
    """Add ``entry`` to :data:`SOLVERS` (or replace the entry of its name): from then on
    ``run``, ``validate``, the sweeps, the scene checks and the report know it."""
    if not isinstance(entry, Solver):
        raise ParameterError(f"register: {entry!r} is not a vesiclekit.solvers.Solver")
    SOLVERS[entry.name] = entry


def unregister(name: str) -> None:
    """Remove the entry of ``name`` (a ParameterError if there is none)."""
    get(name)
    del SOLVERS[name]


def get(name: str) -> Solver:
    """The entry of ``name``; a ParameterError listing the solvers otherwise."""
    check_choice("solver", name, NAMES)
    return SOLVERS[name]


def model_class(name: str):
    """The model class of solver ``name``, imported lazily."""
    return get(name).model_class()


def default_resolution(name: str) -> int:
    """The resolution solver ``name`` uses when none is given."""
    return get(name).default_resolution


def minimum_resolution(name: str, scene) -> int | None:
    """The fewest resolution of solver ``name`` that resolves ``scene`` (None: no rule)."""
    entry = get(name)
    if entry.minimum is None:
        return None
    module_name, func_name = entry.minimum.split(":")
    return int(getattr(importlib.import_module(module_name), func_name)(scene))


def choose_resolution(name: str, scene, resolution: int | None = None) -> int:
    r"""The resolution a run of solver ``name`` on ``scene`` uses.

    ``resolution`` if given, else the scene's ``numerics.resolution`` if it has
    one: a resolution that is asked for is used as asked if it is within the entry's
    ``resolution_range`` (a ParameterError otherwise; the model warns when it is
    below :func:`minimum_resolution`).  Otherwise

    .. math:: N = \min\big(\max(N_{default}, N_{min}(\text{scene})), N_{max}\big),

    so a scene the default resolves runs at the default, and one that needs
    more (a thin Debye layer under a large vesicle) gets what it needs.
    """
    entry = get(name)
    key = "resolution"
    if resolution is None:   # the scene's: named by its dotted key
        numerics = getattr(scene, "numerics", None)
        resolution, key = getattr(numerics, "resolution", None), "numerics.resolution"
    if resolution is not None:
        lo, hi = entry.resolution_range
        try:
            return check_int(key, resolution, ge=lo, le=hi)
        except ParameterError as exc:
            raise ParameterError(f"{exc} ({name}: {entry.resolution_what})") from None
    need = minimum_resolution(name, scene)
    if need is not None and need > entry.default_resolution and entry.graded is not None:
        module_name, func_name = entry.graded.split(":")
        if getattr(importlib.import_module(module_name), func_name)(scene):
            need = None   # the model's own graded mesh resolves it at the default
    chosen = entry.default_resolution if need is None else max(entry.default_resolution, need)
    return min(chosen, entry.resolution_range[1])


def options(name: str) -> dict:
    """The options of solver ``name``'s model constructor: ``{option: default}``.

    They are the keyword-only parameters of its ``__init__``: what a scene's
    ``[solver.<name>]`` table may set.
    """
    sig = inspect.signature(model_class(name).__init__)
    return {p.name: p.default for p in sig.parameters.values()
            if p.kind is inspect.Parameter.KEYWORD_ONLY}


def check_options(name: str, given, where: str | None = None) -> dict:
    """Check the option names in ``given`` against :func:`options`; return them as a dict.

    Raises a ParameterError naming the first unknown key (as ``solver.<name>.<key>``,
    ``where.<key>``, or the bare key when ``where`` is "") and the options the constructor accepts.  The values are
    checked by the constructor itself.
    """
    where = f"solver.{name}." if where is None else (f"{where}." if where else "")
    given = dict(given or {})
    allowed = options(name)
    for key in given:
        if key not in allowed:
            raise ParameterError(
                f"{where}{key} is not an option of the {get(name).label} solver "
                f"({name!r}): allowed are " + (", ".join(allowed) or "none"))
    return given
