"""``floatdamp loadcase``: baseline, TMD and TID in the same wind and sea over several seeds
(resumable): statistics, reductions, damage-equivalent loads, figures."""
from __future__ import annotations

import sys
from pathlib import Path

from floatdamp.errors import FloatdampInputError
from floatdamp.mechanics.networks import NETWORKS

from .cases import (add_case_flags, add_damper_flags, case_options, check_pool_flags,
                    damper_flags, del_cell, run_reported)
from .options import add_tp_option


def add_parser(sub) -> None:
    from floatdamp.aero.wind import WIND_VARIABLES
    from floatdamp.dynamics.model import MODELS
    from floatdamp.harness.system.cosim import MAX_STEP
    from floatdamp.harness.system.loadcase import DEFAULT_STEP
    from floatdamp.harness.results import TESTS
    wv = {v.name: v for v in WIND_VARIABLES}
    help_ = ("baseline, TMD and TID in the same wind and sea over several seeds (resumable): "
             "statistics, std reductions, damper strokes, PSD figures")
    lc = sub.add_parser("loadcase", help=help_, description=help_)
    lc.add_argument("--wind", type=float, required=True, metavar="U",
                    help=f"mean wind speed at hub height (m/s), in "
                         f"[{wv['mean_wind_speed'].min:g}, {wv['mean_wind_speed'].max:g}]")
    lc.add_argument("--ti", type=float, default=0.0, help="turbulence intensity, in [0, 0.5] (default: 0)")
    lc.add_argument("--hs", type=float, default=0.0, help="JONSWAP Hs (m; default: 0, still water)")
    add_tp_option(lc)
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
    lc.add_argument("--study-test", choices=TESTS, default="pitch",
                    dest="study_test", help="which optimum of the study to take (default: pitch)")
    lc.add_argument("--mass-ratio", type=float, dest="mass_ratio", metavar="MU",
                    help="damper mass ratio")
    add_damper_flags(lc, "the sea optimum of the case's sea state, refused in still water")
    add_case_flags(lc)
    lc.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.harness.system import loadcase as lcmod

    def compute():
        check_pool_flags(args)
        dampers = damper_flags(args)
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
    from floatdamp.harness.system.cosim import UNITS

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
            cells = [del_cell(fat[c][name])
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
