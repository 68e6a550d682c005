"""The command line: parse, call the library, print text or JSON.

Every subcommand is a thin wrapper.  Bad input (a ValueError from the library,
an unknown preset, a malformed TOML file, an unreadable file, any
:class:`~vesiclekit.errors.VesiclekitError`) becomes one line on stderr and exit
status 2, never a traceback; anything else is a bug and keeps its traceback.  The
solver names, their resolutions and validation cases come from
:data:`vesiclekit.solvers.SOLVERS`.  Negative numbers, also in
exponent form (``--strain -1e-3``), are values, not options.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import signal
import sys
import threading
import warnings

from vesiclekit.errors import ParameterError, VesiclekitError, interrupt_behind
from vesiclekit.solvers import NAMES as SOLVER_NAMES, SOLVERS

from ._version import __version__

#: What argparse must read as a (negative) number rather than an option:
#: -1, -1.5, -.5, -1e-3, -2.5E+4, -inf, -nan (the last two so that the value
#: check, not argparse, says why they are refused).
NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$",
                             re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse's own pattern misses the exponent form and takes -1e-3 for an option
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message):  # one line, exit 2 (argparse would add a usage block)
        message = " ".join(str(message).split())
        sys.stderr.write(f"vesiclekit: error: {message}\n")
        raise SystemExit(2)


def _print(obj, as_json: bool, text_lines=None):
    if as_json:
        from .dynamics.output import json_value
        print(json.dumps(json_value(obj)))
    else:
        for line in (text_lines if text_lines is not None else
                     [f"{k:24s} {v}" for k, v in obj.items()]):
            print(line)


# --- subcommands ---------------------------------------------------------------

def cmd_units(args):
    from .units import PhysicalParameters
    p = PhysicalParameters.from_user(radius_um=args.radius_um, debye_nm=args.debye_nm,
                                     salt_mM=args.salt_mM, kappa_kT=args.kappa_kT,
                                     delta_rho=args.delta_rho,
                                     sigma_glass_mC=args.sigma_glass_mC,
                                     viscosity=args.viscosity,
                                     viscosity_ratio=args.viscosity_ratio)
    groups = p.groups()
    if args.json:
        _print(groups, True)
        return 0
    lines = [
        f"R0 = {groups['radius_um']:g} um, kappa_b = {p.kappa_kT:g} kT, "
        f"Debye length = {groups['debye_nm']:.4g} nm, lambda = {p.viscosity_ratio:g}",
        f"  g0       = {groups['g0']:.6g}     (gravity / bending, drho g R0^4 / kappa_b)",
        f"  kappa_ie = {groups['kappa_ie']:.6g}     (R0 / Debye length)",
        f"  psi_ie   = {groups['psi_ie']:.6g}     (electrostatic pressure at contact / f0)",
        f"  K_ext    = {groups['K_ext']:.6g}     (K_A R0^2 / kappa_b)",
        f"  t0       = {groups['t0_s']:.6g} s   (mu (1+lambda) / (drho g R0))",
        f"  R0/t0    = {groups['velocity_scale_um_s']:.6g} um/s",
        f"  glass potential {groups['glass_potential_mV']:.4g} mV, renormalised vesicle "
        f"potential 4kT/e = {groups['vesicle_potential_mV']:.4g} mV",
    ]
    _print(groups, False, lines)
    return 0


def cmd_debye(args):
    from .physics.electrostatics import debye_length
    from .units import check_user
    c = check_user("salt_mM", args.salt_mM) * 1e3  # back to mM for the text
    lam = debye_length(c * 1e-3, temperature=check_user("temperature", args.temperature)) * 1e9
    _print({"debye_nm": lam}, args.json, [f"Debye length {lam:.6g} nm at {c:g} mM (1:1 salt)"])
    return 0


def cmd_tension(args):
    from .errors import check_number
    from .physics.tension import evans_rawicz_tension
    from .scene import check_range
    # a strain of -1 is no membrane left; lipid bilayers tear at a few percent
    strain = check_number("strain", args.strain, gt=-1, le=1)
    area = check_number("area", args.area, gt=0, le=1e6, unit="R0^2")
    sigma = evans_rawicz_tension(strain, area=area,
                                 kappa_kT=check_range("vesicle.kappa_kT", args.kappa_kT),
                                 c=check_range("tension.c", args.c),
                                 K_ext=check_range("tension.K_ext", args.K_ext))
    check_number("Sigma", sigma)  # finite, or the inputs say why not
    _print({"Sigma": sigma}, args.json,
           [f"Sigma = {sigma:.10g}  (reduced tension sigma R0^2/kappa_b at strain {args.strain:g})"])
    return 0


def cmd_scenes(args):
    from .scene import Scene, preset_names
    rows = {}
    for name in preset_names():
        scene = Scene.preset(name)
        rows[name] = {"description": scene.description, "summary": scene.summary(),
                      "terms": list(scene.terms().names)}
    if args.json:
        _print(rows, True)
    else:
        width = max(len(n) for n in rows)
        for name, row in rows.items():
            print(f"{name:{width}s}  {row['description']}")
    return 0


def cmd_validate(args):
    from .errors import check_int, check_number
    from .scene import check_resolution
    from .units import check_user
    from .validation import validate
    check_resolution(args.solver, args.resolution, "--resolution")
    check_user("viscosity_ratio", args.viscosity_ratio)
    if args.height is not None:
        check_number("height", args.height, gt=1, le=1e3, unit="radii")
    check_int("repeat", args.repeat, ge=1, le=1000)
    result = validate(args.case, solver=args.solver, height=args.height,
                      viscosity_ratio=args.viscosity_ratio, resolution=args.resolution,
                      repeat=args.repeat)
    _print(result, args.json, [
        f"{result['case']} ({result['solver']}, h = {result['height']}, "
        f"lambda = {result['viscosity_ratio']}, resolution {result['resolution']}): "
        f"value {result['value']:.10g}, exact {result['reference']:.10g}, "
        f"rel. error {result['rel_error']:.3g}, {result['runtime_s']:.3g} s"])
    return 0


def _run_outcome(summary) -> int:
    """Say on stderr how a run ended, unless it is an ordinary result; the exit status.

    0: equilibrium or end time; 0 and one line for a contact with the wall (a
    physical outcome: the state at contact is the result) or the molecular-film limit
    (the film thinner than a molecule: the last state above it is under
    ``last_good_state``); 1 and ``run failed:
    ...`` for a failed run (its summary holds no result, only ``last_good_state``).
    """
    status = summary.get("status")
    msg = str(summary.get("message") or "").splitlines()
    msg = msg[0] if msg else status
    if status == "failed":
        sys.stderr.write(f"vesiclekit: run failed: {msg}\n")
        return 1
    if status == "contact":
        sys.stderr.write(f"vesiclekit: run ended in contact with the wall: {msg}\n")
    if status == "molecular_film":   # a physical limit of the model, not a failure
        sys.stderr.write(f"vesiclekit: run ended at the molecular-film limit: {msg}\n")
    return 0


def cmd_run(args):
    """``run``: exit 0 with a result (equilibrium, end time, contact -- the last said
    on stderr), 1 for a failed run, 2 for bad input, 130 on Ctrl-C and 143 on SIGTERM
    (both after writing the checkpoint that ``--resume`` continues)."""
    from .scene import Scene
    scene = Scene.load(args.scene)
    try:
        from .dynamics.simulate import run_scene
    except ImportError as exc:
        raise ParameterError(f"the time-stepping layer is not available: {exc}") from None
    if args.t_end is not None:
        scene = scene.replace(numerics={"t_end": args.t_end})
    if args.integrator is not None:   # checked by Numerics against the known integrators
        scene = scene.replace(numerics={"integrator": args.integrator})
    try:
        summary = run_scene(scene, solver=args.solver, out=args.out, resolution=args.resolution,
                            resume=args.resume, force=args.force,
                            progress=not (args.quiet or args.json))
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", None)
        import os
        where = ""
        if args.out and os.path.exists(os.path.join(args.out, "checkpoint.npz")):
            where = f"; checkpoint in {args.out}, continue with --resume"
        elif args.out:
            where = "; it had not reached a first state, nothing to resume"
        sys.stderr.write(f"vesiclekit: run {'terminated' if signum else 'interrupted'}"
                         f"{where}\n")
        return 128 + (signum or 2)
    _print(summary, args.json)
    return _run_outcome(summary)


#: ``--resolution`` for every registered solver: "axi: meridian nodes (9-1000, default 49); ..."
_RESOLUTION_HELP = "; ".join(
    f"{name}: {e.resolution_what} ({e.resolution_range[0]}-{e.resolution_range[1]}, "
    f"default {e.default_resolution})" for name, e in SOLVERS.items())


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m vesiclekit",
                description="Sedimentation of charged lipid vesicles toward a charged wall.")
    p.add_argument("--version", action="version", version=f"vesiclekit {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    u = sub.add_parser("units", help="physical parameters -> dimensionless groups")
    u.add_argument("--radius-um", type=float, default=None, help="R0 in um (default 10)")
    g = u.add_mutually_exclusive_group()
    g.add_argument("--debye-nm", type=float, default=None, help="Debye length in nm (default 214)")
    g.add_argument("--salt-mM", type=float, default=None, help="1:1 salt concentration in mM")
    u.add_argument("--kappa-kT", type=float, default=None, help="bending rigidity in kT (40)")
    u.add_argument("--delta-rho", type=float, default=None, help="density excess kg/m^3 (35)")
    u.add_argument("--sigma-glass-mC", type=float, default=None,
                   help="glass surface charge magnitude in mC/m^2 (0.2)")
    u.add_argument("--viscosity", type=float, default=None, help="outer viscosity Pa s (1.5e-3, 1 M glucose)")
    u.add_argument("--viscosity-ratio", type=float, default=None, help="lambda (1)")
    u.add_argument("--json", action="store_true", help="print one JSON object")
    u.set_defaults(func=cmd_units)

    d = sub.add_parser("debye", help="Debye length of a 1:1 electrolyte")
    d.add_argument("--salt-mM", type=float, required=True, help="concentration in mM")
    d.add_argument("--temperature", type=float, default=298.15, help="K (298.15)")
    d.add_argument("--json", action="store_true")
    d.set_defaults(func=cmd_debye)

    t = sub.add_parser("tension", help="Evans-Rawicz tension from an area strain")
    t.add_argument("--strain", type=float, required=True, help="area strain (A - A0)/A0")
    t.add_argument("--area", type=float, default=4 * math.pi, help="dimensionless area (4 pi)")
    t.add_argument("--kappa-kT", type=float, default=40.0, help="bending rigidity in kT (40)")
    t.add_argument("--c", type=float, default=0.1, help="topology coefficient c (0.1)")
    t.add_argument("--K-ext", type=float, default=1.2e8, help="K_A R0^2/kappa_b (1.2e8)")
    t.add_argument("--json", action="store_true")
    t.set_defaults(func=cmd_tension)

    s = sub.add_parser("scenes", help="list the preset scenes")
    s.add_argument("--json", action="store_true")
    s.set_defaults(func=cmd_scenes)

    r = sub.add_parser("run", help="run a scene to equilibrium (or its end time)")
    r.add_argument("scene", help="preset name (see `scenes`) or a TOML file: an argument "
                   "ending in .toml is a file; a preset name is the preset even if a file or "
                   "folder of that name exists here (write ./NAME for the file); any other "
                   "existing file is read as TOML; a folder is never a scene")
    r.add_argument("--solver", choices=SOLVER_NAMES, default="axi")
    r.add_argument("--out", default=None, help="folder for summary.json, trajectory.npz")
    r.add_argument("--resolution", type=int, default=None,
                   help=_RESOLUTION_HELP)
    r.add_argument("--t-end", type=float, default=None, help="end time in t0 (inf: until "
                   "equilibrium)")
    r.add_argument("--integrator", default=None,
                   help="time integrator (default: the scene's, usually auto; rk21 is the "
                   "paper's RK2 in 3D, ros34s the stiff 3D default, ros34 the axi default)")
    r.add_argument("--resume", action="store_true", help="continue from DIR/checkpoint.npz")
    r.add_argument("--force", action="store_true", help="overwrite results in DIR")
    r.add_argument("--quiet", action="store_true", help="no progress on stderr")
    r.add_argument("--json", action="store_true", help="print the summary as JSON")
    r.set_defaults(func=cmd_run)

    v = sub.add_parser("validate", help="compare a solver with an exact solution")
    v.add_argument("case", choices=tuple(dict.fromkeys(
        c for entry in SOLVERS.values() for c in entry.cases)))
    v.add_argument("--solver", choices=SOLVER_NAMES, default="axi")
    v.add_argument("--height", type=float, default=None,
                   help="centre height over radius (brenner, drop)")
    v.add_argument("--viscosity-ratio", type=float, default=1.0)
    v.add_argument("--resolution", type=int, default=None,
                   help=_RESOLUTION_HELP)
    v.add_argument("--repeat", type=int, default=1,
                   help="report the fastest of N runs (1-1000)")
    v.add_argument("--json", action="store_true")
    v.set_defaults(func=cmd_validate)

    from .book import add_parser as add_book_parser    # `book`: vesiclekit/book.py
    add_book_parser(sub)
    from .sweep import add_parser as add_sweep_parser
    from .paper.cli import add_parsers as add_paper_parsers
    add_sweep_parser(sub)
    add_paper_parsers(sub)
    from .experiment.cli import add_parsers as add_experiment_parsers  # compare, fit
    add_experiment_parsers(sub)
    from .report.cli import add_parser as add_report_parser   # `report`: vesiclekit/report/
    add_report_parser(sub)
    return p


def _one_line(exc: BaseException) -> str:
    msg = " ".join(str(exc).split())
    if isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in msg:
        msg = f"{exc.filename}: {msg}"
    return msg or type(exc).__name__


def _check_args(args):
    """Checks that need more than one argument (the resolution depends on the solver)."""
    if getattr(args, "command", None) == "run":
        from .scene import check_resolution
        check_resolution(args.solver, args.resolution, "--resolution")


def main(argv=None, *, final: bool = False) -> int:
    """Entry point of ``python -m vesiclekit``; returns the exit status (130 on Ctrl-C,
    wherever it lands: one line, no traceback).

    ``final=True`` (the program's own entry, ``__main__``): once the command has ended,
    Ctrl-C is ignored, since the interpreter's shutdown has nothing left to interrupt and an
    interrupt there would end the process by the signal instead of the command's status.
    """
    main_thread = threading.current_thread() is threading.main_thread()
    try:
        if main_thread:
            # from here Ctrl-C is a KeyboardInterrupt again (vesiclekit/__init__ ends the
            # program during the imports), which the run loop turns into a checkpoint
            signal.signal(signal.SIGINT, signal.default_int_handler)
        return _main(argv)
    except KeyboardInterrupt:
        sys.stderr.write("vesiclekit: interrupted\n")
        return 130
    finally:
        if final and main_thread:
            signal.signal(signal.SIGINT, signal.SIG_IGN)


def _main(argv) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 0
    with warnings.catch_warnings(record=True) as caught:
        status = _run(args)
    if status in (0, 1):
        # a warning is news about a result: one line each, after it; a refused or an
        # interrupted command prints only the line that says why
        for text in dict.fromkeys(_one_line(w.message) for w in caught):
            sys.stderr.write(f"vesiclekit: warning: {text}\n")
    return status


def _run(args) -> int:
    """Run the chosen command; user errors become one line on stderr and exit 2."""
    try:
        _check_args(args)
        return args.func(args)
    except (OSError, VesiclekitError) as exc:
        # user errors: bad input (ParameterError), a file that cannot be read or written
        # (OSError), a run the library stops on purpose (every VesiclekitError).  The
        # message is the story, a traceback would only hide it.  Anything else, a plain
        # ValueError included, is a bug in vesiclekit and keeps its traceback.
        sys.stderr.write(f"vesiclekit: error: {_one_line(exc)}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write("vesiclekit: interrupted\n")
        return 130
    except Exception as exc:
        # Ctrl-C or SIGTERM inside a callback of compiled code arrives as that code's
        # SystemError with the interrupt behind it: still the interrupt, not a bug
        interrupt = interrupt_behind(exc)
        if interrupt is None:
            raise
        signum = getattr(interrupt, "signum", None)
        sys.stderr.write(f"vesiclekit: {'terminated' if signum else 'interrupted'}\n")
        return 128 + (signum or 2)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
