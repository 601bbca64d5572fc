"""``floatdamp design``: one damper set for a scatter diagram of sea states, or the
heave-pitch Pareto front of one sea."""
from __future__ import annotations

import json
import math
from pathlib import Path

from .options import (add_command, check_sea_flags, emit, model_options_of, parse_weights,
                      progress_of, refuse, sea_flags_text, sea_json, sea_result_lines)


def add_parser(sub) -> None:
    dg = add_command(sub, "design", "one damper set for a scatter diagram of sea states "
                     "(probability-weighted sea objective), or the heave-pitch Pareto front",
                     parents=("damped", "mass_ratio_required", "model", "hydro", "sea_design",
                              "json", "quiet"))
    dg.add_argument("--scatter", metavar="FILE",
                    help="CSV of sea states: columns hs (m, > 0), tp (s), probability "
                         "(gamma optional)")
    dg.add_argument("--pareto", action="store_true",
                    help="instead: the front of heave std vs pitch std for one sea (--hs, --tp), "
                         "written to --out as pareto_<config>.csv and pareto_<config>.png")
    dg.add_argument("--hs", type=float, help="significant wave height (m), with --pareto")
    dg.add_argument("--tp", type=float, help="peak period (s), with --pareto")
    dg.add_argument("--points", type=int, default=9, help="weights on the front (with --pareto)")
    dg.add_argument("--out", metavar="DIR",
                    help="output folder: --pareto writes pareto_<config>.csv and .png there "
                         "(default: design); --scatter writes design_<config>.json, the result "
                         "as --json prints it (default: none written)")
    dg.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.harness.design.sea_design import (SeaState, optimize_sea, pareto_front,
                                                    read_scatter, write_pareto)

    weights = parse_weights(args.weights)
    if args.max_stroke is not None:
        from floatdamp.errors import check_range

        check_range("--max-stroke", args.max_stroke, 0.0, math.inf, lo_open=True)
    if args.pareto:
        if args.scatter:
            refuse("--scatter", args.scatter, "no --scatter with --pareto (one sea state)")
        if args.weights:
            refuse("--weights", args.weights, "no --weights with --pareto (it sweeps them)")
        check_sea_flags(args.hs, args.tp, 3.3, args.hydro)
        if not 2 <= args.points <= 50:
            refuse("--points", args.points, "an integer in [2, 50]")
        out = Path(args.out or "design")
        flags = sea_flags_text(args.hs, args.tp, 3.3)
        rows = pareto_front(args.config, args.mass_ratio, SeaState(args.hs, args.tp,
                                                                   source=flags),
                            n=args.points, model=args.model, options=model_options_of(args),
                            hydro=args.hydro, max_stroke=args.max_stroke,
                            progress=progress_of(args))
        created = not out.exists()
        out.mkdir(parents=True, exist_ok=True)  # after the work: a refused run leaves none
        csv_path, png = out / f"pareto_{args.config}.csv", out / f"pareto_{args.config}.png"
        try:
            write_pareto(rows, csv_path, png, f"{args.config.upper()}, μ = {args.mass_ratio:g}: "
                         f"heave-pitch Pareto front ({args.model} model)\nJONSWAP H$_s$ = "
                         f"{args.hs:g} m, T$_p$ = {args.tp:g} s, γ = 3.3")
        except BaseException:
            if created:
                import shutil

                shutil.rmtree(out, ignore_errors=True)
            raise
        res = {"config": args.config, "mass_ratio": args.mass_ratio, "front": rows,
               "csv": str(csv_path), "figure": str(png)}
        emit(res, args.json, [f"{len(rows)} optima on the front: {csv_path}, {png}"] + [
            f"  w_heave {r['weight_heave']:.3f}: heave std {r['heave_std_m']:.4g} m, pitch std "
            f"{r['pitch_std_deg']:.4g} deg" for r in rows])
        return 0
    if not args.scatter:
        refuse("--scatter", None, "a CSV of sea states (hs, tp, probability), or --pareto")
    for flag in ("hs", "tp"):
        if getattr(args, flag) is not None:
            refuse(f"--{flag}", getattr(args, flag), "no value with --scatter (the file "
                   "gives the sea states)")
    out = Path(args.out) if args.out else None
    states = read_scatter(args.scatter)
    for st in states:
        check_sea_flags(st.hs, st.tp, st.gamma, args.hydro, where=st.source)
    res = optimize_sea(args.config, args.mass_ratio, states, weights=weights, model=args.model,
                       options=model_options_of(args), hydro=args.hydro,
                       max_stroke=args.max_stroke, progress=progress_of(args))
    res["model"] = args.model
    lines = sea_result_lines(res)
    res = sea_json(res)
    if out is not None:  # the result, as --json prints it, into DIR
        path = out / f"design_{args.config}.json"
        res["result_json"] = str(path)
        from floatdamp.harness.files import write_text_in

        write_text_in("--out", out, path, json.dumps(res, indent=2, allow_nan=False))
        lines.append(f"  written to {path}")
    emit(res, args.json, lines)
    return 0
