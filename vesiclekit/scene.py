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
    shape = "prolate"  # for reduced_volume < 1: prolate or oblate
    tilt_deg = 0.0
    [fluid]
    delta_rho = 35.0          # kg/m^3 (physical scenes)
    viscosity = 1.0e-3        # Pa s (physical scenes)
    viscosity_ratio = 1.0
    [wall]
    present = true
    [electrostatics]   # leave out for an uncharged scene
    debye_nm = 214.0   # or salt_mM; dimensionless: kappa_ie and psi_ie
    sigma_glass_mC = 0.2
    mode = "normal"    # or "vertical", see physics.tractions
    [tension]
    model = "evans-rawicz"   # or "constant" with Sigma
    c = 0.1
    K_A = 0.2          # N/m; dimensionless scenes give K_ext
    [start]
    height = 7.0       # centre height above the wall, in R0
    [numerics]
    t_end = 2000.0
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
from importlib import resources
from pathlib import Path
import tomllib

from .errors import ParameterError, check_number, check_choice, check_int
from .physics.tension import EvansRawicz, ConstantTension
from .shapes import spheroid_axes, vertical_half_extent
from .units import PhysicalParameters

PRESET_PACKAGE = "vesiclekit.presets"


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

    def __post_init__(self):
        if self.resolution is not None:
            check_int("numerics.resolution", self.resolution, ge=0)
        check_number("numerics.t_end", self.t_end, gt=0, allow_inf=True)
        check_number("numerics.rtol", self.rtol, gt=0, lt=1)
        check_number("numerics.atol", self.atol, gt=0)
        if self.dt is not None:
            check_number("numerics.dt", self.dt, gt=0)
        check_number("numerics.equilibrium_velocity", self.equilibrium_velocity, gt=0)
        check_number("numerics.equilibrium_time", self.equilibrium_time, ge=0)
        check_number("numerics.save_every", self.save_every, gt=0)
        check_int("numerics.max_steps", self.max_steps, ge=1)


@dataclass(frozen=True)
class Electrostatics:
    r"""The dimensionless Derjaguin pressure :math:`\psi_{ie}/\cosh(\kappa_{ie}h/2)`.

    ``mode`` is "normal" (apply the normal projection :math:`p\,n_z\,n`, as the
    authors' code) or "vertical" (:math:`p\hat z`, paper Eq. 12).
    """
    psi_ie: float
    kappa_ie: float
    mode: str = "normal"

    def __post_init__(self):
        check_number("psi_ie", self.psi_ie, ge=0)
        check_number("kappa_ie", self.kappa_ie, gt=0)
        check_choice("electrostatics.mode", self.mode, ("normal", "vertical"))


@dataclass(frozen=True)
class Terms:
    """The physics a scene contains, decided once and handed to solvers and tractions."""
    g0: float
    wall: bool
    viscosity_ratio: float
    electrostatics: Electrostatics | None
    tension: EvansRawicz | ConstantTension
    bending: bool = True

    @property
    def double_layer(self) -> bool:
        """True when the viscosity ratio differs from 1 (paper Eq. 3's second integral)."""
        return self.viscosity_ratio != 1.0

    @property
    def names(self) -> tuple:
        """The names of the terms present, for listings and logs."""
        out = ["gravity"]
        if self.bending:
            out.append("bending")
        out.append(f"tension ({self.tension.name})")
        if self.wall:
            out.append("wall")
        if self.electrostatics is not None:
            out.append("electrostatics")
        if self.double_layer:
            out.append("double layer")
        return tuple(out)


@dataclass(frozen=True)
class Scene:
    """A sedimentation problem in dimensionless form (REFERENCE.md section 1).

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
    physical: PhysicalParameters | None = None

    def __post_init__(self):
        check_number("g0", self.g0, gt=0)
        check_number("kappa_kT", self.kappa_kT, gt=0, unit="kT")
        check_number("viscosity_ratio", self.viscosity_ratio, gt=0)
        check_number("reduced_volume", self.reduced_volume, gt=0, le=1)
        check_choice("shape", self.shape, ("sphere", "prolate", "oblate"))
        if self.reduced_volume < 1 and self.shape == "sphere":
            object.__setattr__(self, "shape", "prolate")
        check_number("tilt_deg", self.tilt_deg, ge=-180, le=180, unit="degrees")
        check_number("start.height", self.start_height)
        if self.wall:
            half = self.half_extent
            if self.start_height <= half:
                raise ParameterError(
                    f"start.height = {self.start_height:.6g} puts the vesicle inside the wall: "
                    f"must be > {half:.6g} (its vertical half-extent, in R0)")
        if self.electrostatics is not None and not self.wall:
            raise ParameterError("electrostatics needs a wall: set [wall] present = true "
                                 "or remove [electrostatics]")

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
                     electrostatics=self.electrostatics, tension=self.tension)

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
        if isinstance(self.tension, EvansRawicz):
            ten = {"model": "evans-rawicz", "c": self.tension.c, "K_ext": self.tension.K_ext}
        else:
            ten = {"model": "constant", "Sigma": self.tension.Sigma}
        out = {"name": self.name, "description": self.description, "vesicle": ves,
               "fluid": {"viscosity_ratio": self.viscosity_ratio},
               "wall": {"present": self.wall}, "tension": ten,
               "start": {"height": self.start_height},
               "numerics": {f.name: getattr(self.numerics, f.name)
                            for f in fields(Numerics)
                            if getattr(self.numerics, f.name) is not None}}
        if self.electrostatics is not None:
            out["electrostatics"] = {"kappa_ie": self.electrostatics.kappa_ie,
                                     "psi_ie": self.electrostatics.psi_ie,
                                     "mode": self.electrostatics.mode}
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
    def from_dict(cls, data: dict, name: str | None = None) -> "Scene":
        """Build a scene from the TOML layout described in the module docstring."""
        data = dict(data)
        data.pop("physical", None)  # written by to_dict for the record only
        known = {"name", "description", "vesicle", "fluid", "wall", "electrostatics",
                 "tension", "start", "numerics"}
        unknown = set(data) - known
        if unknown:
            raise ParameterError(f"unknown scene table(s) {sorted(unknown)}: allowed are "
                                 f"{sorted(known)}")
        ves = _table(data, "vesicle")
        fluid = _table(data, "fluid")
        wall = _table(data, "wall")
        elec = data.get("electrostatics")
        ten = _table(data, "tension")
        start = _table(data, "start")
        num = _table(data, "numerics")
        _only(ves, "vesicle", {"radius_um", "g0", "kappa_kT", "reduced_volume", "shape",
                               "tilt_deg"})
        _only(fluid, "fluid", {"delta_rho", "viscosity", "viscosity_ratio"})
        _only(wall, "wall", {"present"})
        _only(ten, "tension", {"model", "c", "K_A", "K_ext", "Sigma"})
        _only(start, "start", {"height"})
        _only(num, "numerics", {f.name for f in fields(Numerics)})
        if "height" not in start:
            raise ParameterError("start.height is missing: the centre's height above the "
                                 "wall, in R0")
        kappa_kT = float(ves.get("kappa_kT", 40.0))
        lam = float(fluid.get("viscosity_ratio", 1.0))
        has_wall = bool(wall.get("present", True))
        physical = None
        if "radius_um" in ves:
            if "g0" in ves:
                raise ParameterError("vesicle.radius_um and vesicle.g0 are both given: "
                                     "give one of them")
            if elec is not None:
                _only(elec, "electrostatics", {"debye_nm", "salt_mM", "sigma_glass_mC", "mode"})
            physical = PhysicalParameters.from_user(
                radius_um=ves["radius_um"], kappa_kT=kappa_kT,
                delta_rho=fluid.get("delta_rho"), viscosity=fluid.get("viscosity"),
                viscosity_ratio=lam, K_A=ten.get("K_A"),
                debye_nm=None if elec is None else elec.get("debye_nm"),
                salt_mM=None if elec is None else elec.get("salt_mM"),
                sigma_glass_mC=None if elec is None else elec.get("sigma_glass_mC"),
                charged=elec is not None)
            g0 = physical.g0
            K_ext = physical.K_ext
            es = None
            if elec is not None:
                es = Electrostatics(physical.psi_ie, physical.kappa_ie,
                                    elec.get("mode", "normal"))
        elif "g0" in ves:
            if "delta_rho" in fluid or "viscosity" in fluid:
                raise ParameterError("fluid.delta_rho and fluid.viscosity need a physical "
                                     "scene: give vesicle.radius_um instead of vesicle.g0")
            g0 = check_number("vesicle.g0", ves["g0"], gt=0)
            K_ext = float(ten.get("K_ext", 1.2e8))
            es = None
            if elec is not None:
                _only(elec, "electrostatics", {"kappa_ie", "psi_ie", "mode"})
                for key in ("kappa_ie", "psi_ie"):
                    if key not in elec:
                        raise ParameterError(f"electrostatics.{key} is missing: a "
                                             "dimensionless scene gives kappa_ie and psi_ie")
                es = Electrostatics(float(elec["psi_ie"]), float(elec["kappa_ie"]),
                                    elec.get("mode", "normal"))
        else:
            raise ParameterError("vesicle needs radius_um (physical units) or g0 "
                                 "(dimensionless)")
        model = ten.get("model", "evans-rawicz")
        check_choice("tension.model", model, ("evans-rawicz", "constant"))
        if model == "constant":
            tension = ConstantTension(float(ten.get("Sigma", 0.0)))
        else:
            tension = EvansRawicz(kappa_kT=kappa_kT, c=float(ten.get("c", 0.1)),
                                  K_ext=float(ten.get("K_ext", K_ext)))
        return cls(name=str(data.get("name", name or "scene")), g0=g0,
                   start_height=float(start["height"]),
                   description=str(data.get("description", "")), kappa_kT=kappa_kT,
                   viscosity_ratio=lam, wall=has_wall, electrostatics=es, tension=tension,
                   reduced_volume=float(ves.get("reduced_volume", 1.0)),
                   shape=str(ves.get("shape", "sphere")),
                   tilt_deg=float(ves.get("tilt_deg", 0.0)), numerics=Numerics(**num),
                   physical=physical)

    @classmethod
    def from_toml(cls, path) -> "Scene":
        """Load a scene from a TOML file (raises ValueError on malformed TOML)."""
        path = Path(path)
        try:
            text = path.read_text()
        except FileNotFoundError:
            raise ParameterError(f"scene file {str(path)!r} does not exist") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ParameterError(f"scene file {str(path)!r} is not valid TOML: {exc}") from None
        return cls.from_dict(data, name=path.stem)

    @classmethod
    def preset(cls, name: str) -> "Scene":
        """A named scene shipped with vesiclekit (see :func:`preset_names`)."""
        names = preset_names()
        if name not in names:
            raise ParameterError(f"scene {name!r} is not a preset: choose one of "
                                 + ", ".join(names) + " (or give a .toml file)")
        text = resources.files(PRESET_PACKAGE).joinpath(f"{name}.toml").read_text()
        return cls.from_dict(tomllib.loads(text), name=name)

    @classmethod
    def load(cls, name_or_path: str) -> "Scene":
        """A preset by name, or a TOML file by path."""
        p = Path(name_or_path)
        if p.suffix == ".toml" or p.exists():
            return cls.from_toml(p)
        return cls.preset(name_or_path)


def preset_names() -> list:
    """Names of the shipped presets, sorted."""
    files = resources.files(PRESET_PACKAGE).iterdir()
    return sorted(f.name[:-5] for f in files if f.name.endswith(".toml"))


def _table(data, key):
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ParameterError(f"[{key}] must be a table")
    return value


def _only(table, name, allowed):
    unknown = set(table) - set(allowed)
    if unknown:
        raise ParameterError(f"unknown key(s) {sorted(unknown)} in [{name}]: allowed are "
                             f"{sorted(allowed)}")
