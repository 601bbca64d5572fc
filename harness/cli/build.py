"""``floatdamp build``: the platform FMUs (Python or native C, FMI 2.0 or 3.0) and, for the
whole turbine, the native Wind and Rotor5MW."""
from __future__ import annotations

from pathlib import Path

from floatdamp.mechanics.networks import CONFIGS

from .options import add_command, fail


def add_parser(sub) -> None:
    bu = add_command(sub, "build", "build the FMUs", parents=("hydro", "quiet"))
    bu.add_argument("--out", default="build", metavar="DIR", help="output folder")
    bu.add_argument("--native", action="store_true",
                    help="build the native C FMUs into DIR/native instead (default: Python "
                         "FMUs); with neither --config nor --network also the native Wind and "
                         "Rotor5MW (Rotor5MW with ROSCO installed)")
    bu.add_argument("--fmi", type=int, choices=(2, 3), default=2,
                    help="FMI version of the native FMUs: 3 writes FMI 3.0 co-simulation "
                         "FMUs of the same models into DIR/native-fmi3 (only with --native; "
                         "default 2)")
    bu.add_argument("--config", nargs="+", choices=CONFIGS,
                    help="build only these platform FMUs (default: all three and "
                         "HarmonicForce)")
    bu.add_argument("--network", action="append", dest="networks", metavar="FILE",
                    help="build the platform FMU of this damper network file (TOML, README "
                         "'Damper networks'), named Semisub<Name in CamelCase>; repeatable, "
                         "with or instead of --config")
    bu.set_defaults(func=run)


def build_native_turbine(folder: Path, fmi: int, say) -> list[Path]:
    """The native Wind and Rotor5MW FMUs in ``folder`` (Rotor5MW only with ROSCO installed:
    said, not refused, as the platform FMUs need no ROSCO)."""
    from floatdamp.aero.rotor import installed_rosco_files
    from floatdamp.harness.fmus.native_rotor import build_native_rotor_fmu
    from floatdamp.harness.fmus.native_wind import build_native_wind_fmu

    paths = [build_native_wind_fmu(folder, fmi)]
    say(f"built {paths[-1]}")
    try:
        installed_rosco_files()
    except FileNotFoundError as exc:
        say(f"Rotor5MW not built: {exc}")
        return paths
    paths.append(build_native_rotor_fmu(folder, fmi))
    say(f"built {paths[-1]}")
    return paths


def run(args) -> int:
    from floatdamp.engine.variables import MODEL_NAMES
    from floatdamp.errors import FloatdampInputError
    from floatdamp.harness.evaluation.backends import record_build

    out = Path(args.out)
    own = []
    if args.networks:
        from floatdamp.mechanics.networks import load_network

        own = [load_network(path).name for path in args.networks]
    configs = tuple(dict.fromkeys((args.config or ([] if own else list(MODEL_NAMES))) + own))
    if args.fmi == 3 and not args.native:
        raise FloatdampInputError("--fmi", 3, "2 without --native (the Python FMUs are FMI 2.0, "
                                  "pythonfmu's); use --native --fmi 3")
    folder = (out / ("native-fmi3" if args.fmi == 3 else "native")) if args.native else out
    created = [p for p in (out, folder) if not p.exists()]
    say = (lambda m: None) if args.quiet else print
    try:
        try:
            folder.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FloatdampInputError("out", args.out, "a folder that can be created "
                                      f"({exc.strerror or exc})") from None
        if args.native:
            from floatdamp.harness.fmus.native import build_native_all

            paths = build_native_all(folder, configs=configs, hydro=args.hydro, progress=say,
                                     fmi=args.fmi)
            if args.config is None and not own:  # the whole turbine: Wind and Rotor5MW too
                paths += build_native_turbine(folder, args.fmi, say)
        else:
            from floatdamp.harness.fmus.build import build_all, build_force_source

            paths = build_all(folder, configs=configs, hydro=args.hydro, progress=say)
            if args.config is None and not own:
                say(f"built {build_force_source(folder)}")
        record_build(folder, paths, auto=False, hydro=args.hydro)
    except RuntimeError as exc:  # a failed pythonfmu or gcc run: its first line
        for p in reversed(created):
            try:
                p.rmdir()
            except OSError:
                pass
        return fail(str(exc).strip().splitlines()[0])
    except BaseException:
        for p in reversed(created):  # leave no empty folder behind
            try:
                p.rmdir()
            except OSError:
                pass
        raise
    return 0
