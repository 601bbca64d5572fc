"""``floatdamp study``: the mass-ratio study (resumable, local processes or Dask)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .options import (add_command, backend_name, emit, hydro_name, model_options_of, nonlinear,
                      progress_of, refuse)


def add_parser(sub) -> None:
    st = add_command(sub, "study", "the mass-ratio study (resumable)",
                     parents=("model", "backend", "hydro", "json", "quiet"))
    st.add_argument("--omega-heave", type=float, dest="omega_heave", metavar="W",
                    help="coefficient frequency of the heave test (rad/s; default: the "
                         "baseline heave resonance)")
    st.add_argument("--omega-pitch", type=float, dest="omega_pitch", metavar="W",
                    help="coefficient frequency of the pitch test (rad/s; default: the "
                         "baseline pitch resonance)")
    st.add_argument("--mass-ratios", type=float, nargs="*", dest="mass_ratios", metavar="MU",
                    help="mass ratios, each in (0, 0.5] (default: 0.01 0.03 0.05 0.07)")
    st.add_argument("--out", default="results", metavar="DIR",
                    help="output folder (one study per folder; rerun to resume)")
    st.add_argument("--network", action="append", dest="networks", metavar="FILE",
                    help="also study this damper network file (TOML, README 'Damper "
                         "networks') in the same cells after the TMD and TID; repeatable")
    st.add_argument("--workers", type=int, metavar="N",
                    help="local worker processes (default: 1)")
    st.add_argument("--scheduler", metavar="ADDRESS",
                    help="run the cells on a Dask cluster (tcp://host:port; default: local)")
    st.add_argument("--verify", action=argparse.BooleanOptionalAction, default=None,
                    help="re-run every optimum through the Python FMU (default: on for "
                         "linear models, off with drag or MoorDyn, whose RMS already comes "
                         "from a time simulation)")
    st.add_argument("--preset", choices=("lambert-zuo-2023",),
                    help="the reference study: coefficient frequencies calibrated against its "
                         "published tables (cached in --out), paper model, and a side-by-side "
                         "table published vs ours in report.md")
    st.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.mechanics.networks import load_network
    from floatdamp.harness.study.run import read_rows, run_study

    for path in args.networks or ():
        load_network(path)  # a bad file is refused before any work

    kwargs = {}
    if args.mass_ratios:
        kwargs["mass_ratios"] = args.mass_ratios
    if args.networks:
        kwargs["networks"] = args.networks
    out = Path(args.out)
    if args.preset:
        if args.model != "paper" or args.omega_heave is not None or \
                args.omega_pitch is not None:
            refuse("--preset", args.preset, "the paper model without --omega-heave/"
                   "--omega-pitch (the preset calibrates them)")
        from floatdamp.harness.design.calibrate import preset_frequencies

        cal = preset_frequencies(out, args.hydro, progress_of(args))
        args.omega_heave, args.omega_pitch = cal["heave"], cal["pitch"]
    try:
        rows = run_study(out, omega_heave=args.omega_heave, omega_pitch=args.omega_pitch,
                         backend=backend_name(args), workers=args.workers or 1,
                         scheduler=args.scheduler, build_dir=args.build_dir, hydro=args.hydro,
                         verify=(not nonlinear(model_options_of(args)) if args.verify is None
                                 else args.verify), options=model_options_of(args),
                         progress=not args.quiet,
                         notice=(lambda m: None) if args.quiet else None, **kwargs)
    except KeyboardInterrupt:
        try:
            from floatdamp.harness.study.run import CONFIGS, study_columns

            own = tuple(load_network(p).name for p in args.networks or ())
            n = len(read_rows(out / "study.csv", study_columns(CONFIGS + own)))
        except Exception:
            n = 0
        print(f"floatdamp: interrupted: {n} cells saved in {out / 'study.csv'}; rerun the "
              "same command to resume", file=sys.stderr)
        return 130
    res = {"cells": len(rows), "backend": backend_name(args), "model": args.model,
           "study_csv": str(out / "study.csv"),
           "study_nc": str(out / "study.nc"), "report": str(out / "report.md"),
           "mass_ratios": sorted({r["mass_ratio"] for r in rows}),
           "omega_rad_s": {t: next((r["omega_rad_s"] for r in rows if r["test"] == t), None)
                           for t in ("heave", "pitch")}, "hydro": hydro_name(args.hydro)}
    if args.preset:
        from floatdamp.harness.design.calibrate import append_side_by_side

        append_side_by_side(out, rows)
    emit(res, args.json, [f"{len(rows)} cells in {out / 'study.csv'}; "
                          f"report: {out / 'report.md'}"])
    return 0
