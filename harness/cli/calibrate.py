"""``floatdamp calibrate``: the coefficient frequency that reproduces the reference study's
published reductions."""
from __future__ import annotations

import sys

from .options import add_command, emit


def add_parser(sub) -> None:
    ca = add_command(sub, "calibrate", "the coefficient frequency that reproduces the "
                     "reference study's published reductions",
                     parents=("test", "hydro", "json", "quiet"))
    ca.add_argument("--target", metavar="FILE",
                    help="results CSV (test, config, mass_ratio, rms, unit, reduction_pct) "
                         "instead of the published tables")
    ca.set_defaults(func=run)


def run(args) -> int:
    from floatdamp.harness.design.calibrate import calibrate, read_table

    read_table(args.test, args.target)  # a bad target is refused before any work
    progress = None if args.quiet else (lambda m: print(m, file=sys.stderr))
    res = calibrate(args.test, args.target, hydro=args.hydro, progress=progress)
    lo, hi = res["sharpness"]["within_1pp_rad_s"]
    unit = res["baseline_rms"]["unit"]
    lines = [f"{args.test}: coefficient frequency omega = {res['omega_rad_s']:.4f} rad/s "
             f"(RMS residual {res['rms_residual_pp']:.3f} pp; within 1 pp of it for "
             f"{lo:.4f}-{hi:.4f} rad/s)",
             f"  baseline RMS: published {res['baseline_rms']['published']} {unit}, ours "
             f"{res['baseline_rms']['ours']:.4g} {unit}"]
    for config, cells in res["residual_pp"].items():
        lines.append(f"  {config.upper()} residual (ours - published, pp): " + ", ".join(
            f"mu {mu}: {v:+.2f}" for mu, v in cells.items()))
    lines += [f"  note: {s}" for s in res["consistency"]]
    emit(res, args.json, lines)
    return 0
