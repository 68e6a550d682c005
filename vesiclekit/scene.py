"""What a problem contains, and nothing else.

A :class:`Scene` names the vesicle, the fluid, an optional wall, optional
electrostatics, the tension model, the starting height and the numerics.  It is
given either in physical units (``[vesicle] radius_um = ...``) or directly as
dimensionless groups (``[vesicle] g0 = ...``).  Scenes load from TOML files
(:meth:`Scene.from_toml`) or named presets (:meth:`Scene.preset`, the files in
``vesiclekit/presets/``).

:meth:`Scene.terms` decides once which physics is present; the solvers compute
only those terms: no wall means no image kernels, no charge means no
electrostatics, ``viscosity_ratio = 1`` means no double layer.

TOML layout (every table but ``[vesicle]`` and ``[start]`` is optional)::

    name = "my-scene"
    description = "one line"
    [vesicle]          # radius_um (physical) or g0 (dimensionless)
    radius_um = 10.0
    kappa_kT = 40.0
    reduced_volume = 1.0
    shape = "prolate"  # for reduced_volume < 1: prolate (default) or oblate
    tilt_deg = 0.0
    [fluid]
    delta_rho = 35.0          # kg/m^3 (physical scenes; default the paper's)
    viscosity = 1.5e-3        # Pa s (physical scenes; default 1 M glucose, units.py)
    viscosity_ratio = 1.0
    [wall]
    present = true
    [electrostatics]   # leave out for an uncharged scene
    debye_nm = 214.0   # required: or salt_mM; dimensionless: kappa_ie and psi_ie
    sigma_glass_mC = 0.2   # default: the paper's glass
    mode = "normal"    # default; or "vertical", see physics.tractions
    [van_der_waals]    # leave out for no attraction to the glass (as the paper)
    hamaker_J = 1.0e-20  # required: J; dimensionless scenes give hamaker = A/kappa_b
    [tension]          # default: the paper's membrane, as below
    model = "evans-rawicz"   # or "constant", which needs Sigma
    c = 0.1
    K_A = 0.2          # N/m; dimensionless scenes give K_ext (default 1.2e8)
    [start]
    height = 7.0       # centre height above the wall, in R0
    [numerics]
    t_end = 2000.0     # inf: until equilibrium (a draining film: its 1 nm limit)
    [solver.3d]        # options of one solver's model (vesiclekit.solvers.options)
    geometry_method = "meyer"

Every key present is checked, also one the chosen model ignores: numbers must
be TOML numbers (not strings, not booleans) inside the ranges of
:data:`RANGES` and :data:`vesiclekit.units.USER_RANGES`, booleans real
``true``/``false``, tables tables; unknown keys are refused with the allowed
ones.  A dimensionless scene takes ``K_ext``, ``kappa_ie``, ``psi_ie`` and
``hamaker``; a physical one ``K_A``, ``debye_nm`` or ``salt_mM``, ``sigma_glass_mC``
and ``hamaker_J``.  The force tables (``tension``, ``electrostatics``,
``van_der_waals``) and their keys come from the force registry
:data:`vesiclekit.physics.forces.FORCES`: each force reads and writes its own table.
A force table that is present names the keys it cannot do without (the screening of
``[electrostatics]``, the Hamaker constant of ``[van_der_waals]``, ``Sigma`` of a
constant tension); its other keys have the stated defaults of the layout above.

:meth:`Scene.load` reads an argument ending in ``.toml`` as a file, a preset
name as the preset (a file or folder of that name does not shadow it; write
``./name`` for the file), and any other existing file as TOML.
"""
from __future__ import annotations

from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field, fields, replace
from importlib import resources
import os
from pathlib import Path
import tomllib

from .errors import (ParameterError, check_bool, check_choice, check_int, check_number,
                     check_string, _fmt, _kind)
from .physics.forces import FORCES, Electrostatics, SceneContext, Tension
from .physics.forces.base import only as _only, value as _value
from .physics.forces.electrostatics import MODES as ELECTROSTATIC_MODES
from .physics.forces.tension import MODELS as TENSION_MODELS
from .physics.tension import EvansRawicz, ConstantTension
from .physics.terms import Terms
from .shapes import spheroid_axes, vertical_half_extent
from .toml_files import read_toml
from .solvers import SOLVERS as _SOLVERS
from .units import PhysicalParameters, USER_RANGES

PRESET_PACKAGE = "vesiclekit.presets"

#: A scene file is a few hundred bytes; anything past this is not one.

#: Allowed ranges of the dimensionless inputs (``check_number`` bounds).  They
#: hold every scene built from physical inputs in :data:`vesiclekit.units.USER_RANGES`
#: and keep every group a finite float.  Below a reduced volume of 0.5 the
#: starting spheroid is a needle (prolate, axis ratio > 8) or a thin disc
#: (oblate, < 0.2) that neither mesh resolves.
_OWN_RANGES = {
    "vesicle.g0": dict(ge=1e-15, le=1e15),
    "vesicle.kappa_kT": dict(ge=USER_RANGES["kappa_kT"][0], le=USER_RANGES["kappa_kT"][1],
                             unit="kT"),
    "vesicle.reduced_volume": dict(ge=0.5, le=1.0),
    "vesicle.tilt_deg": dict(ge=-180.0, le=180.0, unit="degrees"),
    "fluid.viscosity_ratio": dict(ge=USER_RANGES["viscosity_ratio"][0],
                                  le=USER_RANGES["viscosity_ratio"][1]),
    "start.height": dict(ge=-1e3, le=1e3, unit="R0"),
}


class _Live(Mapping):
    """A read-only mapping built from the registries at each use: a force or a solver
    registered later is in it, and nothing is added to module state at import."""

    def __init__(self, build):
        self._build = build

    def __getitem__(self, key):
        return self._build()[key]

    def __iter__(self):
        return iter(self._build())

    def __len__(self) -> int:
        return len(self._build())

    def __repr__(self) -> str:
        return repr(self._build())


#: ... with those of each force's table (electrostatics.kappa_ie, tension.c, ...)
RANGES = _Live(lambda: {**_OWN_RANGES, **{k: v for f in FORCES.values()
                                          for k, v in f.ranges.items()}})

SHAPES = ("sphere", "prolate", "oblate")

#: Resolutions each solver accepts: axi meridian nodes, 3d icosphere level (the registry's).
RESOLUTION_RANGES = _Live(lambda: {name: e.resolution_range for name, e in _SOLVERS.items()})
RESOLUTION_WHAT = _Live(lambda: {name: e.resolution_what for name, e in _SOLVERS.items()})


def check_range(name: str, value) -> float:
    """Check a dimensionless input against :data:`RANGES` (``name`` as in the TOML)."""
    return check_number(name, value, **RANGES[name])


def check_resolution(solver: str, resolution, name: str = "resolution") -> int | None:
    """Check a resolution for ``solver`` against :data:`RESOLUTION_RANGES` (None passes)."""
    if resolution is None:
        return None
    check_choice("solver", solver, tuple(RESOLUTION_RANGES))
    lo, hi = RESOLUTION_RANGES[solver]
    try:
        return check_int(name, resolution, ge=lo, le=hi)
    except ParameterError as exc:
        raise ParameterError(f"{exc} ({solver}: {RESOLUTION_WHAT[solver]})") from None


@dataclass(frozen=True)
class Numerics:
    """How to solve: resolution, time span, integrator and stopping rules.

    Times are in t0, velocities in R0/t0.  ``resolution`` None lets each solver
    pick its default (axi: number of meridian nodes; 3d: icosphere level).
    """
    resolution: int | None = None
    t_end: float = 2000.0
    integrator: str = "auto"
    rtol: float = 1e-5
    atol: float = 1e-8
    dt: float | None = None
    equilibrium_velocity: float = 1e-5
    equilibrium_time: float = 5.0
    save_every: float = 0.5
    max_steps: int = 1_000_000
    #: bound on |F_z|/(g0 V), the net vertical membrane force over the weight, at
    #: equilibrium (below 1: at 1, a vesicle that nothing holds up would pass)
    equilibrium_force: float = 1e-4

    def __post_init__(self):
        from .dynamics.integrators import INTEGRATORS, MODEL_INTEGRATORS  # lazy: dynamics imports scenes
        lo = min(r[0] for r in RESOLUTION_RANGES.values())
        hi = max(r[1] for r in RESOLUTION_RANGES.values())
        checked = {
            # each solver checks its own range again (see check_resolution)
            "resolution": None if self.resolution is None else
            check_int("numerics.resolution", self.resolution, ge=lo, le=hi),
            "t_end": check_number("numerics.t_end", self.t_end, gt=0, allow_inf=True,
                                  unit="t0"),
            "integrator": check_choice("numerics.integrator", self.integrator,
                                       ("auto",) + tuple(INTEGRATORS) + tuple(MODEL_INTEGRATORS)),
            "rtol": check_number("numerics.rtol", self.rtol, gt=0, lt=1),
            "atol": check_number("numerics.atol", self.atol, gt=0, le=1),
            "dt": None if self.dt is None else
            check_number("numerics.dt", self.dt, gt=0, le=1e6, unit="t0"),
            "equilibrium_velocity": check_number("numerics.equilibrium_velocity",
                                                 self.equilibrium_velocity, gt=0, le=10,
                                                 unit="R0/t0"),
            "equilibrium_time": check_number("numerics.equilibrium_time",
                                             self.equilibrium_time, ge=0, le=1e9, unit="t0"),
            "save_every": check_number("numerics.save_every", self.save_every, gt=0,
                                       unit="t0"),
            "max_steps": check_int("numerics.max_steps", self.max_steps, ge=1, le=10**12),
            "equilibrium_force": check_number("numerics.equilibrium_force",
                                              self.equilibrium_force, gt=0, lt=1),
        }
        for key, value in checked.items():
            object.__setattr__(self, key, value)


@dataclass(frozen=True)
class Scene:
    """A sedimentation problem in dimensionless form (book/reference.md, "Conventions").

    Build one with :meth:`preset`, :meth:`from_toml`, :meth:`from_dict`, or
    directly.  ``physical`` keeps the SI parameters when the scene was given in
    physical units (else None) so results convert back to um and s.
    """
    name: str
    g0: float
    start_height: float
    description: str = ""
    kappa_kT: float = 40.0
    viscosity_ratio: float = 1.0
    wall: bool = True
    electrostatics: Electrostatics | None = None
    tension: EvansRawicz | ConstantTension = field(default_factory=EvansRawicz)
    reduced_volume: float = 1.0
    shape: str = "sphere"
    tilt_deg: float = 0.0
    numerics: Numerics = field(default_factory=Numerics)
    #: options of the solvers' model constructors, ``{solver name: {option: value}}``
    #: (the ``[solver.<name>]`` tables; :func:`vesiclekit.solvers.options`)
    solver: Mapping = field(default_factory=dict, hash=False)
    physical: PhysicalParameters | None = None
    #: further force plug-ins (:data:`vesiclekit.physics.forces.FORCES`), one per name
    extra_forces: tuple = ()
    #: the TOML file the scene was read from (None: a preset or built in code); errors
    #: found later in its values (a resolution the solver refuses) name it
    source: str | None = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        check_string("name", self.name)
        check_string("description", self.description)
        for attr, key in (("g0", "vesicle.g0"), ("kappa_kT", "vesicle.kappa_kT"),
                          ("viscosity_ratio", "fluid.viscosity_ratio"),
                          ("reduced_volume", "vesicle.reduced_volume"),
                          ("tilt_deg", "vesicle.tilt_deg"), ("start_height", "start.height")):
            object.__setattr__(self, attr, check_range(key, getattr(self, attr)))
        check_bool("wall.present", self.wall)
        check_choice("vesicle.shape", self.shape, SHAPES)
        if self.reduced_volume < 1 and self.shape == "sphere":
            object.__setattr__(self, "shape", "prolate")
        Tension.check(self.tension, check_range)
        object.__setattr__(self, "extra_forces", tuple(self.extra_forces))
        extra = [cls for cls in FORCES.values() if cls.scene_field is None and cls.table]
        seen = set()
        for force in self.extra_forces:
            if not isinstance(force, tuple(extra)) or force.name in seen:
                raise ParameterError(f"extra_forces holds {_fmt(force)}: must be at most one "
                                     "each of " + ", ".join(c.__name__ for c in extra))
            seen.add(force.name)
        for attr, cls in (("electrostatics", Electrostatics), ("numerics", Numerics),
                          ("physical", PhysicalParameters)):
            value = getattr(self, attr)
            if not (isinstance(value, cls) or (value is None and attr != "numerics")):
                raise ParameterError(f"{attr} = {_fmt(value)} is {_kind(value)}: must be "
                                     f"a {cls.__name__}")
        if self.wall:
            half = self.half_extent
            if self.start_height <= half:
                raise ParameterError(
                    f"start.height = {self.start_height:.6g} puts the vesicle inside the wall: "
                    f"must be > {half:.6g} (its vertical half-extent, in R0"
                    + (f", for vesicle.reduced_volume = {self.reduced_volume:g} "
                       f"({self.shape}) and vesicle.tilt_deg = {self.tilt_deg:g})"
                       if self.reduced_volume < 1 else ")"))
        object.__setattr__(self, "solver", check_solver_table(self.solver))
        if not self.wall:
            for force in ((self.electrostatics,) if self.electrostatics else ()) \
                    + self.extra_forces:
                if force.needs_wall:
                    raise ParameterError(f"{force.name} needs a wall: set [wall] present = "
                                         f"true or remove [{force.name}]")

    # --- what the solvers use --------------------------------------------------
    @property
    def axes(self) -> tuple:
        """Semi-axes (a along the symmetry axis, b across) of the starting shape."""
        return spheroid_axes(self.reduced_volume, self.shape)

    @property
    def half_extent(self) -> float:
        a, b = self.axes
        return vertical_half_extent(a, b, self.tilt_deg)

    @property
    def start_gap(self) -> float:
        """Initial gap between the membrane and the wall (R0)."""
        return self.start_height - self.half_extent

    @property
    def charged(self) -> bool:
        return self.electrostatics is not None

    def terms(self) -> Terms:
        """The physics present in this scene, decided once."""
        return Terms(g0=self.g0, wall=self.wall, viscosity_ratio=self.viscosity_ratio,
                     electrostatics=self.electrostatics, tension=self.tension,
                     extra_forces=self.extra_forces)

    def force_value(self, cls):
        """What the scene stores for the force class ``cls`` (its law or plug-in), or None."""
        if cls.scene_field is not None:
            return getattr(self, cls.scene_field)
        return next((f for f in self.extra_forces if isinstance(f, cls)), None)

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed (``numerics`` may be a dict of changes)."""
        if isinstance(changes.get("numerics"), dict):
            changes["numerics"] = replace(self.numerics, **changes["numerics"])
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """The scene in the dimensionless TOML layout: ``Scene.from_dict(s.to_dict())``
        gives the same problem (the SI inputs, if any, are kept under ``physical`` for
        the record; they are not read back)."""
        ves = {"g0": self.g0, "kappa_kT": self.kappa_kT,
               "reduced_volume": self.reduced_volume, "shape": self.shape,
               "tilt_deg": self.tilt_deg}
        out = {"name": self.name, "description": self.description, "vesicle": ves,
               "fluid": {"viscosity_ratio": self.viscosity_ratio},
               "wall": {"present": self.wall},
               "start": {"height": self.start_height},
               "numerics": {f.name: getattr(self.numerics, f.name)
                            for f in fields(Numerics)
                            if getattr(self.numerics, f.name) is not None}}
        for cls in FORCES.values():  # each force writes its own table
            stored = self.force_value(cls) if cls.table else None
            if stored is not None:
                out[cls.name] = cls.to_table(stored)
        if self.solver:
            out["solver"] = {name: dict(opts) for name, opts in self.solver.items()}
        if self.physical is not None:
            out["physical"] = self.physical.as_dict()
        return out

    def summary(self) -> str:
        """One line: what is in the scene."""
        bits = [f"g0={self.g0:.4g}", f"h={self.start_height:g}"]
        if self.physical is not None:
            bits.insert(0, f"R0={self.physical.radius * 1e6:g} um")
        if self.electrostatics is not None:
            if self.physical is not None and self.physical.debye_length is not None:
                bits.append(f"Debye {self.physical.debye_length * 1e9:.3g} nm")
            bits.append(f"kappa_ie={self.electrostatics.kappa_ie:.4g}")
        else:
            bits.append("uncharged")
        bits += [f.label for f in self.extra_forces]
        if not self.wall:
            bits.append("no wall")
        if self.viscosity_ratio != 1:
            bits.append(f"lambda={self.viscosity_ratio:g}")
        if self.reduced_volume < 1:
            bits.append(f"v={self.reduced_volume:g} {self.shape}")
        if self.tilt_deg:
            bits.append(f"tilt {self.tilt_deg:g} deg")
        return ", ".join(bits)

    # --- construction -----------------------------------------------------------
    @classmethod
    def from_dict(cls_, data: dict, name: str | None = None) -> "Scene":
        """Build a scene from the TOML layout described in the module docstring.

        Every key that is present is checked, also one the chosen model does not
        use (``tension.c`` with a constant tension); unknown keys and tables are
        refused with the list of allowed ones.  Numbers must be TOML numbers,
        booleans TOML booleans and tables tables.  Raises one
        :class:`~vesiclekit.errors.ParameterError` naming the parameter.
        """
        if not isinstance(data, Mapping):
            raise ParameterError(f"scene = {_fmt(data)} is {_kind(data)}: must be a table "
                                 f"with the tables {', '.join(TABLES)}")
        data = dict(data)
        data.pop("physical", None)  # written by to_dict for the record only
        _only(data, None, ("name", "description") + tuple(TABLES) + ("solver",))
        t = {key: _table(data, key) for key in TABLES}
        ves, fluid, wall, start = (t[k] for k in ("vesicle", "fluid", "wall", "start"))
        for key in ("vesicle", "wall", "start", "numerics"):
            _only(t[key], key, TABLES[key])
        if "radius_um" in ves and "g0" in ves:
            raise ParameterError("vesicle.radius_um and vesicle.g0 are both given: "
                                 "give one of them")
        if "radius_um" not in ves and "g0" not in ves:
            raise ParameterError("vesicle needs radius_um (physical units) or g0 "
                                 "(dimensionless): neither is given")
        physical_scene = "radius_um" in ves
        kind = ("a physical scene (vesicle.radius_um)" if physical_scene
                else "a dimensionless scene (vesicle.g0)")
        if not physical_scene and ("delta_rho" in fluid or "viscosity" in fluid):
            raise ParameterError("fluid.delta_rho and fluid.viscosity need a physical "
                                 "scene: give vesicle.radius_um instead of vesicle.g0")
        _only(fluid, "fluid", TABLES["fluid"] if physical_scene else ("viscosity_ratio",),
              kind)
        # the force tables the scene has (a required one, the tension, even when absent)
        forces = {cls: t[cls.name] for cls in FORCES.values()
                  if cls.table and (cls.required or cls.name in data)}
        for cls, table in forces.items():
            _only(table, cls.name, cls.keys(physical_scene), kind)

        # every value present is checked here, in the order of the layout
        name = check_string("name", data.get("name", name or "scene"))
        description = check_string("description", data.get("description", ""))
        kappa_kT = _value(ves, "vesicle.kappa_kT", 40.0, check_range)
        reduced_volume = _value(ves, "vesicle.reduced_volume", 1.0, check_range)
        shape = _value(ves, "vesicle.shape", "sphere",
                       lambda n, v: check_choice(n, v, SHAPES))
        tilt_deg = _value(ves, "vesicle.tilt_deg", 0.0, check_range)
        lam = _value(fluid, "fluid.viscosity_ratio", 1.0, check_range)
        has_wall = _value(wall, "wall.present", True, check_bool)
        if "height" not in start:
            raise ParameterError("start.height is missing: the centre's height above the "
                                 "wall, in R0")
        height = check_range("start.height", start["height"])
        numerics = Numerics(**{k: v for k, v in t["numerics"].items()})
        solver_options = check_solver_table(data.get("solver", {}))

        context = SceneContext(physical_scene, kind, kappa_kT)
        physical = None
        if physical_scene:
            user = {key: _value(table, f"{tname}.{key}", None, _check_user)
                    for tname, table, keys in (("vesicle", ves, ("radius_um",)),
                                               ("fluid", fluid, ("delta_rho", "viscosity")))
                    for key in keys}
            for cls, table in forces.items():  # SI inputs of the forces (K_A, debye_nm, ...)
                user.update(cls.physical_inputs(table, context))
            charged = user.pop("charged", False)
            physical = PhysicalParameters.from_user(
                kappa_kT=kappa_kT, viscosity_ratio=lam, charged=charged, **user)
            g0 = physical.g0
            context = replace(context, physical=physical)
        else:
            g0 = check_range("vesicle.g0", ves["g0"])
        stored = {"tension": None, "electrostatics": None}
        extra = []
        for cls, table in forces.items():
            value = cls.from_table(table, context)
            if cls.scene_field is not None:
                stored[cls.scene_field] = value
            elif value is not None:
                extra.append(value)
        return cls_(name=name, g0=g0, start_height=height, description=description,
                    kappa_kT=kappa_kT, viscosity_ratio=lam, wall=has_wall,
                    reduced_volume=reduced_volume, shape=shape, tilt_deg=tilt_deg,
                    numerics=numerics, solver=solver_options, physical=physical,
                    extra_forces=tuple(extra),
                    **stored)

    @classmethod
    def from_toml(cls, path) -> "Scene":
        """Load a scene from a TOML file.

        Every problem (a missing or unreadable file, a folder, text that is not
        UTF-8 or not TOML, a bad value) raises one
        :class:`~vesiclekit.errors.ParameterError` that names the file.
        """
        data = read_toml(path, "scene file")
        path = Path(path)
        where = f"scene file {_fmt(str(path))}"
        try:
            return replace(cls.from_dict(data, name=path.stem), source=str(path))
        except ParameterError as exc:
            raise ParameterError(f"{where}: {exc}") from None

    @classmethod
    def preset(cls, name: str) -> "Scene":
        """A named scene shipped with vesiclekit (see :func:`preset_names`)."""
        names = preset_names()
        if not isinstance(name, str) or name not in names:
            raise ParameterError(f"scene {_fmt(name)} is not a preset: choose one of "
                                 + ", ".join(names) + " (or give a .toml file)")
        text = resources.files(PRESET_PACKAGE).joinpath(f"{name}.toml").read_text("utf-8")
        return cls.from_dict(tomllib.loads(text), name=name)

    @classmethod
    def load(cls, name_or_path) -> "Scene":
        """A preset by name, or a TOML file by path.

        The rule, in order: an argument ending in ``.toml`` is a file; else a
        preset name is the preset (a file or folder of that name in the current
        directory does not shadow it: write ``./name`` for the file); else an
        existing file is read as TOML.  A folder is never a scene.
        """
        if isinstance(name_or_path, os.PathLike):
            return cls.from_toml(name_or_path)
        if not isinstance(name_or_path, str):
            raise ParameterError(f"scene = {_fmt(name_or_path)} is {_kind(name_or_path)}: "
                                 "must be a preset name or a path to a .toml file")
        text = name_or_path
        if not text.strip():
            raise ParameterError(f"scene = {text!r} is empty: give a preset name (listed by "
                                 "`vesiclekit scenes`) or a .toml file")
        if text.lower().endswith(".toml"):
            return cls.from_toml(text)
        if text in preset_names():
            return cls.preset(text)
        p = Path(text)
        try:
            is_dir, exists = p.is_dir(), p.exists()
        except (OSError, ValueError):  # a name too long for a path, a NUL byte
            is_dir = exists = False
        if is_dir:
            raise ParameterError(f"scene {_fmt(text)} is a folder, not a preset or a TOML "
                                 "file (presets are listed by `vesiclekit scenes`)")
        if exists:
            return cls.from_toml(p)
        return cls.preset(text)


@contextmanager
def scene_values(scene):
    """Name the scene's file in a :class:`ParameterError` raised inside (a value of the
    file that a solver or the run loop refuses after loading: ``scene file 'x.toml':
    numerics.resolution = 3 is out of range ...``)."""
    try:
        yield
    except ParameterError as exc:
        source = getattr(scene, "source", None)
        if not source or source in str(exc):
            raise
        raise ParameterError(f"scene file {_fmt(source)}: {exc}") from None


def preset_names() -> list:
    """Names of the shipped presets, sorted."""
    files = resources.files(PRESET_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".toml"))


#: The tables of the TOML layout and the keys each may hold (``fluid`` and the
#: force tables allow fewer in a dimensionless scene); the force tables (``tension``,
#: ``electrostatics``, ...) and their keys come from the force registry.
TABLES = _Live(lambda: {
    "vesicle": ("radius_um", "g0", "kappa_kT", "reduced_volume", "shape", "tilt_deg"),
    "fluid": ("delta_rho", "viscosity", "viscosity_ratio"),
    "wall": ("present",),
    **{cls.name: tuple(dict.fromkeys(cls.keys(True) + cls.keys(False)))
       for cls in FORCES.values() if cls.table},
    "start": ("height",),
    "numerics": tuple(f.name for f in fields(Numerics)),
})


def check_solver_table(table) -> dict:
    """Check a ``[solver]`` table: ``{solver name: {option: value}}``, each option one of
    the keyword options of that solver's model constructor
    (:func:`vesiclekit.solvers.options`); a ParameterError names the key otherwise.
    Returns it as plain dicts (the values are checked by the constructor)."""
    if not isinstance(table, Mapping):
        raise ParameterError(f"solver = {_fmt(table)} is {_kind(table)}: [solver] must be a "
                             f"table of solver tables ({', '.join(_SOLVERS)})")
    out = {}
    for name, opts in table.items():
        if name not in _SOLVERS:
            raise ParameterError(f"unknown key(s) {_fmt(name)} in [solver]: allowed are "
                                 f"the solvers {', '.join(_SOLVERS)}")
        if not isinstance(opts, Mapping):
            raise ParameterError(f"solver.{name} = {_fmt(opts)} is {_kind(opts)}: "
                                 f"[solver.{name}] must be a table of that solver's options")
        from .solvers import check_options
        out[name] = check_options(name, opts)
    return out


def _table(data, key):
    value = data.get(key, {})
    if not isinstance(value, Mapping):
        raise ParameterError(f"{key} = {_fmt(value)} is {_kind(value)}: [{key}] must be a "
                             f"table with the keys {', '.join(TABLES[key])}")
    return value


def _check_user(dotted, value):
    # a physical input in the units of the TOML (um, nm, mM), range from USER_RANGES;
    # returned in those units, as PhysicalParameters.from_user takes them
    lo, hi, unit, _ = USER_RANGES[dotted.rsplit(".", 1)[1]]
    return check_number(dotted, value, ge=lo, le=hi, unit=unit)
