"""``floatdamp system`` and ``floatdamp cosim``: write the floating-turbine co-simulation
system (SSP 1.0 + OSP) and run it in libcosim.

``harness.cli`` calls :func:`add_parsers` with its sub-command action; the handlers return
exit codes (0 ok, 1 a failed build or run, 2 bad input with one line on stderr naming the
option and its allowed range). Standalone: ``python -m harness.cli_system system ...``.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
from pathlib import Path

from floatdamp.errors import FloatdampInputError
from floatdamp.mechanics.networks import NETWORKS

PROG = "floatdamp"


def _fail(message: str, status: int = 2) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return status


def _bad(exc: FloatdampInputError) -> int:
    return _fail(f"{exc.field} = {exc.value!r} is not allowed: expected {exc.allowed}")


# ---------------------------------------------------------------- system
def spec_from_args(args):
    """The :class:`harness.ssp.SystemSpec` of parsed ``system`` arguments (validated)."""
    from harness.ssp import SystemSpec

    from harness.loadcase import operation_fields

    spec = SystemSpec(config=args.config, native=args.native, model=args.model,
                      mooring=args.mooring, mass_ratio=args.mass_ratio, k=args.k, c=args.c,
                      b=args.b, kd=args.kd, wind=args.wind, ti=args.ti,
                      wind_seed=args.wind_seed, hs=args.hs, tp=args.tp,
                      wave_seed=args.wave_seed, start=args.start,
                      params=tuple((getattr(args, "params", None) or {}).items()),
                      **operation_fields(args))
    return spec.checked()


def cmd_system(args) -> int:
    from harness.ssp import check_ssp, write_system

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
        return _bad(exc)
    except FileNotFoundError as exc:  # ROSCO not installed: the message names the command
        return _fail(str(exc))
    except RuntimeError as exc:  # a failed pythonfmu/gcc build or an FMU without the coupling
        return _fail(str(exc).strip().splitlines()[0], 1)
    problems = check_ssp(files.ssp)
    if problems:
        return _fail(f"{files.ssp} does not check: " + "; ".join(problems[:3]), 1)
    print(f"wrote {files.ssp} (SystemStructure.ssd valid against SSP 1.0, one .ssv per "
          f"component, 3 FMUs)")
    print(f"wrote {files.osp} (beside its FMUs)")
    return 0


# ---------------------------------------------------------------- cosim
def _cosim_progress():
    """Progress lines on stderr: every tenth of the run (and the first after a few s)."""
    state = {"tenth": 0}

    def say(simulated: float, stop: float, wall: float) -> None:
        tenth = int(10 * simulated / stop + 1e-9)
        if tenth > state["tenth"] or (state["tenth"] == 0 and wall > 5.0):
            state["tenth"] = max(tenth, 1)
            left = wall * (stop - simulated) / simulated if simulated > 0 else float("nan")
            print(f"{PROG}: cosim: {simulated:g} of {stop:g} s simulated "
                  f"({100 * simulated / stop:.0f} %), {wall:.0f} s, about {left:.0f} s left",
                  file=sys.stderr, flush=True)

    return say


def cmd_cosim(args) -> int:
    from harness.cosim_system import UNITS, check_transient, run, steps_for

    try:
        n = steps_for(args.stop_time, args.step)
        transient = check_transient(args.transient, args.stop_time)
        result = run(args.system, args.stop_time, args.step, args.engine,
                     progress=None if args.quiet else _cosim_progress())
    except FloatdampInputError as exc:
        return _bad(exc)
    except (RuntimeError, ImportError) as exc:
        return _fail(" ".join(str(exc).split())[:400], 1)
    except KeyboardInterrupt:  # the engine child is gone with its files (cosim_system.run)
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    stats = result.statistics(transient)
    if args.csv:
        result.write_csv(args.csv)
    rtf = args.stop_time / result.wall_time if result.wall_time > 0 else float("inf")
    res = {"system": str(args.system), "engine": result.engine, "stop_time_s": args.stop_time,
           "step_s": args.step, "steps": n, "transient_s": transient,
           "wall_time_s": result.wall_time, "real_time_factor": rtf,
           "units": {k: UNITS[k] for k in stats}, "statistics": stats}
    if args.csv:
        res["csv"] = str(args.csv)
    if args.json:
        print(json.dumps(res, indent=2))
        return 0
    lines = [f"{args.system}: {args.stop_time:g} s in steps of {args.step:g} s ({result.engine}, "
             f"{result.wall_time:.2f} s stepping, {rtf:.0f}x real time); statistics after "
             f"{transient:g} s:",
             f"  {'signal':16s} {'unit':5s} {'mean':>13s} {'std':>13s} {'min':>13s} "
             f"{'max':>13s}"]
    for name, s in stats.items():
        lines.append(f"  {name:16s} {UNITS[name]:5s} {s['mean']:13.6g} {s['std']:13.6g} "
                     f"{s['min']:13.6g} {s['max']:13.6g}")
    if args.csv:
        lines.append(f"wrote {args.csv}")
    print("\n".join(lines))
    return 0


# ---------------------------------------------------------------- loadcase
def case_options(args) -> dict:
    """The LoadCase fields shared by ``loadcase`` and ``dlc`` (mooring, start, operation,
    Woehler exponents) from their flags."""
    from harness.loadcase import parse_wohler

    return {"mooring": args.mooring, "start": args.start, "controller": args.controller,
            "peak_shaving": args.peak_shaving, "rotor": args.rotor,
            "wohler": parse_wohler(args.wohler) if args.wohler else None}


def _del_cell(f: dict) -> str:
    """A DEL and its change against the baseline (none when the baseline has no such load)."""
    red = f.get("del_reduction_pct")
    return f"{f['del']:.4g}" + (f" ({red:+.1f} %)" if red is not None else "")


def check_pool_flags(args) -> None:
    if args.workers is not None and args.scheduler:
        raise FloatdampInputError("--workers", args.workers, "no --workers with --scheduler "
                                  "(the Dask cluster's workers run the cases)")
    if args.workers is not None and args.workers < 1:
        raise FloatdampInputError("--workers", args.workers, "an integer >= 1")


def _damped_tunables():
    """``(config, its damper parameters)`` of the damped configurations (the model's table)."""
    from floatdamp.dynamics.model import TUNABLES

    return [(config, names) for config, names in TUNABLES.items() if names]


def add_damper_flags(parser, default: str) -> None:
    """``--tmd-k`` ... ``--tid-kd`` (SI), their default described by ``default``."""
    for config, names in _damped_tunables():
        for n in names:
            parser.add_argument(f"--{config}-{n}", type=float, dest=f"{config}_{n}",
                                metavar=n.upper(), help=f"{config.upper()} {n} (SI; default: "
                                f"{default})")


def _damper_flags(args) -> dict:
    """``{"tmd": {...}, "tid": {...}}`` from --tmd-*/--tid-* (None where not given)."""
    out = {}
    for config, names in _damped_tunables():
        given = {n: getattr(args, f"{config}_{n}") for n in names
                 if getattr(args, f"{config}_{n}") is not None}
        out[config] = given or None
    return out


def run_reported(compute, interrupted, as_json=False) -> tuple[int | None, dict | None]:
    """``compute()`` with the case commands' reporting: ``(None, summary)`` for the caller
    to print as text, ``(0, summary)`` once printed as JSON (``as_json``), or the exit
    status after one line on stderr (2 bad input or missing ROSCO, 1 a failed run, 130
    Ctrl-C with ``interrupted()`` saying what is kept)."""
    try:
        summary = compute()
        if as_json:
            print(json.dumps(summary, indent=2))
            return 0, summary
        return None, summary
    except FloatdampInputError as exc:
        return _bad(exc), None
    except FileNotFoundError as exc:  # ROSCO not installed: the message names the command
        return _fail(str(exc)), None
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted: {interrupted()}", file=sys.stderr)
        return 130, None
    except RuntimeError as exc:
        return _fail(" ".join(str(exc).split())[:600], 1), None


def cmd_loadcase(args) -> int:
    from harness import loadcase as lcmod

    def compute():
        check_pool_flags(args)
        dampers = _damper_flags(args)
        if args.study:
            if any(dampers.values()):
                raise FloatdampInputError("--study", args.study, "no --tmd-*/--tid-* values "
                                          "with --study (it gives them)")
            if args.mass_ratio is None:
                raise FloatdampInputError("--mass-ratio", None, "the mass ratio of the study "
                                          "rows to take (with --study)")
            dampers = lcmod.dampers_from_study(args.study, args.mass_ratio, args.study_test)
        lc = lcmod.LoadCase(wind=args.wind, ti=args.ti, hs=args.hs, tp=args.tp,
                            duration=args.duration, seeds=args.seeds, transient=args.transient,
                            step=args.step, model=args.model, native=args.native,
                            mass_ratio=args.mass_ratio, tmd=dampers["tmd"], tid=dampers["tid"],
                            **case_options(args))
        progress = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
        return lcmod.run(lc, Path(args.out), workers=args.workers or 1,
                         scheduler=args.scheduler, progress=progress)

    def interrupted():
        done = len(list((Path(args.out) / "cases").glob("*.json")))
        return (f"{done} cases saved in {Path(args.out) / 'cases'}; rerun the same command "
                "to resume")

    status, summary = run_reported(compute, interrupted, args.json)
    if status is not None:
        return status
    from harness.cosim_system import UNITS

    st = summary["statistics"]
    lines = [f"load case in {args.out}: {args.seeds} seeds x (baseline, tmd, tid), "
             f"std after {summary['load_case']['transient']:g} s (reduction vs baseline):",
             f"  {'signal':16s} {'unit':5s} {'baseline std':>12s}  {'tmd std':>20s}  "
             f"{'tid std':>20s}"]
    for sig in ("surge", "heave", "pitch", "hub_velocity", "thrust", "generator_power"):
        cells = [f"{st[c][sig]['std']:.4g} ({st[c][sig]['std_reduction_pct']:+.1f} %)"
                 for c in NETWORKS]
        lines.append(f"  {sig:16s} {UNITS[sig]:5s} {st['baseline'][sig]['std']:12.4g}  "
                     + "  ".join(f"{c:>20s}" for c in cells))
    fat = summary["fatigue"]
    names = sorted({n for c in fat for n in fat[c]})
    if names:
        lines.append("  damage-equivalent loads (1 Hz; reduction vs baseline):")
        for name in names:
            cells = [_del_cell(fat[c][name])
                     if name in fat[c] else "-" for c in NETWORKS]
            unit = summary["units"].get(name, "")
            m = next(fat[c][name]["wohler_exponent"] for c in fat if name in fat[c])
            base = f"{fat['baseline'][name]['del']:12.4g}" if name in fat["baseline"] else \
                f"{'-':>12s}"
            lines.append(f"  {name:18s} {unit:4s} m={m:g} {base}  "
                         + "  ".join(f"{c:>20s}" for c in cells))
    for w in summary["warnings"]:
        lines.append(f"  warning: drift: {w}")
    lines.append("wrote loadcase.csv, loadcase.json, strokes.csv, psd.csv, " + ", ".join(
        Path(p).name for p in summary["figures"]))
    print("\n".join(lines))
    return 0


# ---------------------------------------------------------------- parsers
def add_operation_flags(p) -> None:
    """--controller, --peak-shaving/--no-peak-shaving, --rotor (SystemSpec fields)."""
    p.add_argument("--controller", choices=("land", "floating"), default=None,
                   help="blade-pitch tuning: floating (default: pitch loop below the "
                        "platform pitch mode, floating feedback) or land (ROSCO's shipped "
                        "file, negatively damped above rated on the platform)")
    p.add_argument("--peak-shaving", action=argparse.BooleanOptionalAction, default=True,
                   dest="peak_shaving", help="ROSCO's peak shaving (default: on)")
    p.add_argument("--rotor", choices=("operating", "parked", "idling"), default="operating",
                   help="rotor state (default: operating)")


def add_case_flags(p) -> None:
    """The flags ``loadcase`` and ``dlc`` share beyond their operating condition."""
    from harness.ssp import MOORINGS

    p.add_argument("--mooring", choices=MOORINGS,
                   help="platform mooring, as for system (default: linear with paper, "
                        "moordyn with oc4)")
    p.add_argument("--start", choices=("rest", "equilibrium"), default="equilibrium",
                   help="platform start (default: equilibrium, the static response to the "
                        "mean thrust)")
    add_operation_flags(p)
    p.add_argument("--wohler", metavar="GROUP=M,...",
                   help="Woehler exponents of the DELs: tower (tower_base_moment, default 4), "
                        "lines (fairlead_tension_1..3, default 3), damper (damper_force_2..4, "
                        "default 4), e.g. tower=4,lines=3")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run the cases on a Dask cluster (tcp://host:port)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")


def add_parsers(subparsers) -> None:
    """Add ``system``, ``cosim``, ``loadcase`` and ``install-rosco`` to an argparse sub-command
    action."""
    from harness.rosco_setup import add_parser as add_install_rosco
    from floatdamp.aero.wind import WIND_VARIABLES
    from floatdamp.dynamics.model import DEFAULT_PARAMETERS, MODELS
    from floatdamp.mechanics.networks import CONFIGS
    from harness.ssp import DEFAULT_STOP_TIME, MOORINGS, tp_range
    from harness.cosim_system import DEFAULT_TRANSIENT, ENGINES, MAX_STEP
    from harness.loadcase import DEFAULT_STEP

    tp_lo, tp_hi = tp_range()  # the range the check enforces (JONSWAP on the shipped data)

    wv = {v.name: v for v in WIND_VARIABLES}
    help_ = "write the floating turbine (Wind, Rotor5MW, platform) as an SSP 1.0 archive " \
            "and an OspSystemStructure.xml"
    s = subparsers.add_parser("system", help=help_, description=help_)
    g = s.add_mutually_exclusive_group(required=True)
    g.add_argument("--config", choices=CONFIGS,
                   help="platform: baseline, tmd or tid")
    g.add_argument("--network", metavar="FILE",
                   help="instead of --config: the platform with your own damper network, a "
                        "TOML file (README, 'Damper networks')")
    s.add_argument("--param", action="append", metavar="NAME=VALUE",
                   help="a damper value by name (SI), repeatable: --network FILE's parameters "
                        "(or k, c, b, kd)")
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
    s.add_argument("--mass-ratio", type=float, dest="mass_ratio", metavar="MU",
                   help="total damper mass / platform mass, in [0, 0.5] (default: "
                        f"{DEFAULT_PARAMETERS['mass_ratio']:g})")
    for name, unit in (("k", "N/m"), ("c", "N s/m"), ("b", "kg"), ("kd", "N/m")):
        s.add_argument(f"--{name}", type=float, metavar=name.upper(),
                       help=f"damper {name} ({unit}; default {DEFAULT_PARAMETERS[name]:g})")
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
    s.add_argument("--tp", type=float, help=f"JONSWAP peak period (s), in [{tp_lo:.3g}, "
                   f"{tp_hi:.3g}]; required with --hs > 0, refused without")
    s.add_argument("--wave-seed", type=int, default=1, dest="wave_seed", metavar="N",
                   help="wave seed (default: 1)")
    s.add_argument("--start", choices=("rest", "equilibrium"), default="rest",
                   help="platform start: at rest, or at the linear static response to the "
                        "steady thrust at --wind (default: rest)")
    add_operation_flags(s)
    s.add_argument("--out", dest="ssp_out", metavar="FILE.ssp",
                   help="archive path; OspSystemStructure.xml goes beside it (default: "
                        "build/FloatingTurbine_<config>.ssp)")
    s.set_defaults(func=cmd_system)

    help_ = "run a system written by `floatdamp system` in libcosim (OSP)"
    c = subparsers.add_parser("cosim", help=help_, description=help_)
    c.add_argument("--system", required=True, metavar="FILE",
                   help="the .ssp archive or an OspSystemStructure.xml")
    c.add_argument("--stop-time", type=float, required=True, dest="stop_time", metavar="T",
                   help="simulated time (s), a whole number of steps")
    c.add_argument("--step", type=float, required=True, metavar="H",
                   help=f"communication step (s), in (0, {MAX_STEP:g}] (the coupling holds "
                        "thrust and hub velocity over a step)")
    c.add_argument("--transient", type=float, default=DEFAULT_TRANSIENT, metavar="S",
                   help="statistics over t >= S (s), S < T (default: 600)")
    c.add_argument("--csv", metavar="FILE", help="write the time series (pitch in deg)")
    c.add_argument("--engine", choices=ENGINES, default="libcosim",
                   help="libcosim (OSP) or fmpy (the reference master loop; default: "
                        "libcosim)")
    c.add_argument("--json", action="store_true", help="print the result as JSON")
    c.add_argument("--quiet", action="store_true", help="no progress on stderr")
    c.set_defaults(func=cmd_cosim)

    help_ = ("baseline, TMD and TID in the same wind and sea over several seeds (resumable): "
             "statistics, std reductions, damper strokes, PSD figures")
    lc = subparsers.add_parser("loadcase", help=help_, description=help_)
    lc.add_argument("--wind", type=float, required=True, metavar="U",
                    help=f"mean wind speed at hub height (m/s), in "
                         f"[{wv['mean_wind_speed'].min:g}, {wv['mean_wind_speed'].max:g}]")
    lc.add_argument("--ti", type=float, default=0.0, help="turbulence intensity, in [0, 0.5] (default: 0)")
    lc.add_argument("--hs", type=float, default=0.0, help="JONSWAP Hs (m; default: 0, still water)")
    lc.add_argument("--tp", type=float, help=f"JONSWAP peak period (s), in [{tp_lo:.3g}, "
                    f"{tp_hi:.3g}]; required with --hs > 0, refused without")
    lc.add_argument("--duration", type=float, required=True, metavar="T",
                    help="simulated time per case (s), transient included")
    lc.add_argument("--transient", type=float, default=None, metavar="S",
                    help="statistics after this time (s; default: 3 e-folding times of the "
                         "least-damped thrust-driven platform mode, aerodynamic damping "
                         "included, at most half the duration)")
    lc.add_argument("--step", type=float, default=DEFAULT_STEP, metavar="H",
                    help=f"communication step (s), in (0, {MAX_STEP:g}] (default: "
                         f"{DEFAULT_STEP:g})")
    lc.add_argument("--seeds", type=int, required=True, metavar="N",
                    help="seeds 1..N (wind and wave seed of each case)")
    lc.add_argument("--out", required=True, metavar="DIR", help="output folder (rerun to resume)")
    lc.add_argument("--model", choices=tuple(MODELS), default="paper",
                    help="platform model, as for system (default: paper)")
    lc.add_argument("--native", action="store_true",
                    help="native C FMUs (Wind, Rotor5MW, platform)")
    lc.add_argument("--study", metavar="STUDY_CSV",
                    help="damper values from a floatdamp study result (with --mass-ratio)")
    lc.add_argument("--study-test", choices=("heave", "pitch"), default="pitch",
                    dest="study_test", help="which optimum of the study to take (default: pitch)")
    lc.add_argument("--mass-ratio", type=float, dest="mass_ratio", metavar="MU",
                    help="damper mass ratio")
    add_damper_flags(lc, "the sea optimum of the case's sea state, refused in still water")
    add_case_flags(lc)
    lc.set_defaults(func=cmd_loadcase)

    add_dlc_parser(subparsers)

    add_install_rosco(subparsers)


# ---------------------------------------------------------------- dlc
def cmd_dlc(args) -> int:
    from harness.dlc import DesignLoadSet, parse_speeds, run

    def compute():
        check_pool_flags(args)
        dampers = _damper_flags(args)
        dls = DesignLoadSet(
            wind_speeds=parse_speeds(args.wind_speeds), seeds=args.seeds,
            duration=args.duration, transient=args.transient, step=args.step,
            model=args.model, native=args.native, mass_ratio=args.mass_ratio,
            tmd=dampers["tmd"], tid=dampers["tid"], scatter=args.scatter,
            weibull_k=args.weibull_k, weibull_mean=args.weibull_mean, **case_options(args))
        progress = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr))
        return run(dls, Path(args.out), workers=args.workers or 1,
                   scheduler=args.scheduler, progress=progress)

    status, summary = run_reported(
        compute, lambda: "the finished cases are saved; rerun the same command to resume",
        args.json)
    if status is not None:
        return status
    life = summary["lifetime"]
    lines = [f"design load set in {args.out}: {len(summary['wind_speeds'])} wind speeds x "
             f"{args.seeds} seeds x (baseline, tmd, tid); lifetime DEL (Weibull k "
             f"{args.weibull_k:g}, mean {args.weibull_mean:g} m/s; reduction vs baseline):"]
    for name in sorted({n for c in life for n in life[c]}):
        cells = [_del_cell(life[c][name]) if name in life[c] else "-"
                 for c in NETWORKS]
        base = (f"{life['baseline'][name]['del']:12.4g}" if name in life["baseline"]
                else f"{'-':>12s}")
        lines.append(f"  {name:18s} {base}  " + "  ".join(f"{c:>20s}" for c in cells))
    n_warn = sum(len(ps["warnings"]) for ps in summary["wind_speeds"])
    if n_warn:
        lines.append(f"  warning: {n_warn} drift warnings (see dlc.json)")
    lines.append("wrote dlc.csv, dlc.json, " + ", ".join(Path(p).name
                                                         for p in summary["figures"]))
    print("\n".join(lines))
    return 0


def add_dlc_parser(subparsers) -> None:
    from floatdamp.dynamics.model import MODELS
    from harness import loadcase as _lc
    from harness.cosim_system import MAX_STEP

    help_ = ("design load set of normal operation (IEC 61400-3 DLC 1.2 manner): NTM class B "
             "wind and a sea state per wind speed, baseline/TMD/TID, lifetime DEL (resumable)")
    p = subparsers.add_parser("dlc", help=help_, description=help_)
    p.add_argument("--wind-speeds", required=True, dest="wind_speeds", metavar="A:B:STEP",
                   help="mean wind speeds at hub height (m/s), e.g. 4:24:2 or 4,12,20")
    p.add_argument("--seeds", type=int, required=True, metavar="N",
                   help="seeds 1..N per wind speed (wind and wave seed of each case)")
    p.add_argument("--duration", type=float, required=True, metavar="T",
                   help="simulated time per case (s), transient included")
    p.add_argument("--transient", type=float, default=None, metavar="S",
                   help="statistics after this time (s; default: as loadcase)")
    p.add_argument("--step", type=float, default=_lc.DEFAULT_STEP, metavar="H",
                   help=f"communication step (s), in (0, {MAX_STEP:g}]")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (rerun to resume)")
    p.add_argument("--scatter", metavar="FILE",
                   help="wind-wave table (CSV wind_speed_m_per_s,hs_m,tp_s; default: the "
                        "shipped harness/data/wind_wave_weis_dtu.csv, source in its header)")
    p.add_argument("--weibull-k", type=float, default=2.0, dest="weibull_k", metavar="K",
                   help="Weibull shape of the wind speed (default: 2)")
    p.add_argument("--weibull-mean", type=float, default=10.0, dest="weibull_mean",
                   metavar="U", help="Weibull mean wind speed (m/s; default: 10)")
    p.add_argument("--model", choices=tuple(MODELS), default="paper",
                   help="platform model (default: paper)")
    p.add_argument("--native", action="store_true",
                   help="native C FMUs (Wind, Rotor5MW, platform)")
    p.add_argument("--mass-ratio", type=float, dest="mass_ratio", metavar="MU",
                   help="damper mass ratio")
    add_damper_flags(p, "the sea optimum of each wind speed's sea state")
    add_case_flags(p)
    p.set_defaults(func=cmd_dlc)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # "-1e-3" is a (negative) value, not an option
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)(e[+-]?\d+)?$", re.I)

    def error(self, message):  # one clear line, status 2
        self.exit(2, f"{PROG}: error: {message}\n")


def main(argv=None) -> int:
    from harness.procs import watch_parent

    watch_parent()  # a loadcase's cosim child ends with the worker that started it
    parser = _Parser(prog="python -m harness.cli_system")
    add_parsers(parser.add_subparsers(dest="command", required=True, parser_class=_Parser))
    args = parser.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
