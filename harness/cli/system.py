"""``floatdamp system``: the floating turbine (Wind, Rotor5MW, platform) as an SSP 1.0
archive and an OspSystemStructure.xml."""
from __future__ import annotations

from pathlib import Path

from floatdamp.errors import FloatdampInputError

from .cases import add_operation_flags
from .options import add_command, add_tp_option, fail, input_error


def add_parser(sub) -> None:
    from floatdamp.aero.wind import WIND_VARIABLES
    from floatdamp.dynamics.model import MODELS
    from floatdamp.harness.system.ssp import DEFAULT_STOP_TIME, MOORINGS, STARTS
    wv = {v.name: v for v in WIND_VARIABLES}
    help_ = "write the floating turbine (Wind, Rotor5MW, platform) as an SSP 1.0 archive " \
            "and an OspSystemStructure.xml"
    # the platform and its dampers: the option groups of the platform commands
    s = add_command(sub, "system", help_, parents=("config", "params", "mass_ratio", "dampers"))
    s.add_argument("--native", action="store_true", help="native C FMUs: Wind, Rotor5MW and "
                   "the platform, no Python in the host (default: Python FMUs)")
    s.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                   help="FMI version of the system's FMUs: 2 (3 is refused, with the reason: "
                        "its engines cannot run FMI 3.0 here)")
    s.add_argument("--stop-time", type=float, default=DEFAULT_STOP_TIME, dest="stop_time",
                   metavar="T", help="the SSD's DefaultExperiment stopTime (s, > 0; default "
                                     f"{DEFAULT_STOP_TIME:g}: one hour)")
    s.add_argument("--model", choices=tuple(MODELS), default="paper",
                   help="paper: constant radiation, no drag; oc4: Cummins radiation, Morison "
                        "drag, MoorDyn mooring, ballast compensation (default: paper)")
    s.add_argument("--mooring", choices=MOORINGS,
                   help="platform mooring: none, linear, moordyn or catenary (quasi-static "
                        "lines; default: linear with paper, moordyn with oc4)")
    s.add_argument("--wind", type=float, default=8.0, metavar="U",
                   help="mean wind speed at hub height (m/s), in "
                        f"{wv['mean_wind_speed'].allowed()} (default: 8)")
    s.add_argument("--ti", type=float, default=0.0,
                   help="turbulence intensity, in "
                        f"{wv['turbulence_intensity'].allowed()} (0: steady; default 0)")
    s.add_argument("--wind-seed", type=int, default=1, dest="wind_seed", metavar="N",
                   help="turbulence seed (default: 1)")
    s.add_argument("--hs", type=float, default=0.0,
                   help="JONSWAP significant wave height (m), 0: still water (default: 0)")
    add_tp_option(s)
    s.add_argument("--wave-seed", type=int, default=1, dest="wave_seed", metavar="N",
                   help="wave seed (default: 1)")
    s.add_argument("--start", choices=STARTS, default="rest",
                   help="platform start: at rest, or at the linear static response to the "
                        "steady thrust at --wind (default: rest)")
    add_operation_flags(s)
    s.add_argument("--out", dest="ssp_out", metavar="FILE.ssp",
                   help="archive path; OspSystemStructure.xml goes beside it (default: "
                        "build/FloatingTurbine_<config>.ssp)")
    s.set_defaults(func=run)


def spec_from_args(args):
    """The :class:`~floatdamp.harness.system.ssp.SystemSpec` of parsed ``system`` arguments
    (validated)."""
    from floatdamp.harness.system.ssp import SystemSpec

    from floatdamp.harness.system.loadcase import operation_fields

    spec = SystemSpec(config=args.config, native=args.native, model=args.model,
                      mooring=args.mooring, mass_ratio=args.mass_ratio, k=args.k, c=args.c,
                      b=args.b, kd=args.kd, wind=args.wind, ti=args.ti,
                      wind_seed=args.wind_seed, hs=args.hs, tp=args.tp,
                      wave_seed=args.wave_seed, start=args.start,
                      params=tuple((getattr(args, "params", None) or {}).items()),
                      **operation_fields(args))
    return spec.checked()


def run(args) -> int:
    from floatdamp.harness.system.ssp import check_ssp, write_system

    try:
        if args.fmi == 3:  # measured: libcosimpy 0.0.6 segfaults adding an FMI 3.0 FMU
            raise FloatdampInputError(
                "--fmi", 3, "2: the system's engine cannot run FMI 3.0 here (libcosim 0.0.6 "
                "crashes loading an FMI 3.0 FMU); the FMUs alone: floatdamp build --native "
                "--fmi 3")
        spec = spec_from_args(args)
        out = Path(args.ssp_out) if args.ssp_out else Path("build") / f"{spec.name}.ssp"
        if out.suffix != ".ssp" or out.is_dir():
            raise FloatdampInputError("--out", str(out), "a file name ending in .ssp")
        files = write_system(spec, out, stop_time=args.stop_time)
    except FloatdampInputError as exc:
        return input_error(exc)
    except FileNotFoundError as exc:  # ROSCO not installed: the message names the command
        return fail(str(exc))
    except RuntimeError as exc:  # a failed pythonfmu/gcc build or an FMU without the coupling
        return fail(str(exc).strip().splitlines()[0], 1)
    problems = check_ssp(files.ssp)
    if problems:
        return fail(f"{files.ssp} does not check: " + "; ".join(problems[:3]), 1)
    print(f"wrote {files.ssp} (SystemStructure.ssd valid against SSP 1.0, one .ssv per "
          f"component, 3 FMUs)")
    print(f"wrote {files.osp} (beside its FMUs)")
    return 0
