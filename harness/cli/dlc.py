"""``floatdamp dlc``: a design load set of normal operation in the manner of IEC 61400-3
DLC 1.2, and the lifetime damage-equivalent loads."""
from __future__ import annotations

import sys
from pathlib import Path

from floatdamp.mechanics.networks import NETWORKS

from .cases import (add_case_flags, add_damper_flags, case_options, check_pool_flags,
                    damper_flags, del_cell, run_reported)


def add_parser(subparsers) -> None:
    from floatdamp.dynamics.model import MODELS
    from floatdamp.harness.system import loadcase as _lc
    from floatdamp.harness.system.cosim import MAX_STEP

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
    p.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.harness.system.dlc import DesignLoadSet, parse_speeds, run

    def compute():
        check_pool_flags(args)
        dampers = damper_flags(args)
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
        cells = [del_cell(life[c][name]) if name in life[c] else "-"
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
